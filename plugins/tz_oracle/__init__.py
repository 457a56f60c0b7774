"""Detector plugin ``oracle``: public detections made from the ground truth. It READS GROUND TRUTH.

For comparing trackers apart from detectors (a public-detections track, as multi-object tracking
benchmarks have): every frame's detections are the dataset's annotated grasps on the objects as
they are posed in that frame, kept where a contact is visible, with knobs for density, recall,
false positives and pose noise (:mod:`tz_oracle.detect`). Two presets (``detector.preset``):
``clean`` (the default: dense labels, small noise) and ``realistic`` (recall, false positives and
noise as ``contact_graspnet`` measures against the labels on val; plugins/tz_oracle/presets.yaml).

Truth reaches it only through the runner's one truth path for detectors
(:func:`tracking_zoo.eval.runner.detector_call`: a detector with ``reads_truth = True`` gets the
frame's :class:`tracking_zoo.FrameTruth` and the objects). Trackers see only its detections, which
name no object (object id -1) and carry no learned features (``seed_features`` / ``global_feature``
are None: the gnn tracker uses its own encoder's, ``tracker.features=encoder``, as with
``antipodal``). Outside a dataset run (``tz detect``, ``tz bench``, an executor) there is no truth,
and ``detect`` refuses.
"""

from __future__ import annotations

from typing import ClassVar

import tracking_zoo as tz
from tracking_zoo.errors import InputError

from .settings import OracleConfig, resolve


class OracleDetector(tz.Detector):
    """Public detections, READS GROUND TRUTH: the dataset's labels as posed in each frame (``reads_truth``).

    See the module docstring."""

    name: ClassVar[str] = "oracle"
    Config: ClassVar[type] = OracleConfig
    summary_keys: ClassVar[tuple[str, ...]] = ("num_grasps", "preset")
    #: The runner hands this detector each frame's ground truth (tracking_zoo.eval.runner.detector_call).
    reads_truth: ClassVar[bool] = True

    def __init__(self, cfg: OracleConfig | None = None) -> None:
        super().__init__(cfg)
        self.resolved = resolve(self.cfg)  # the options with the preset's values filled in

    def detect(self, frame: tz.Frame) -> tz.Detections:
        """Refused: the oracle needs the frame's ground truth (``detect_from_truth``)."""
        raise InputError(
            "the oracle detector reads ground truth: it runs only on a dataset's sequences (tz run / tz sweep), "
            "not on a bare point cloud (tz detect, tz bench, an executor)"
        )

    def detect_from_truth(self, frame: tz.Frame, truth: tz.FrameTruth, objects) -> tz.Detections:
        """Detections for ``frame`` from its ground truth ``truth`` and the sequence's ``objects``
        ({object id: ObjectInfo}); camera frame, best first, no features."""
        from .detect import detect_from_truth

        return tz.Detections(detect_from_truth(frame, truth, objects, self.resolved))


@tz.hookimpl
def register_detectors(register) -> None:
    register(OracleDetector)
