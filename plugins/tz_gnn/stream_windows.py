"""Training windows from the ``moving_synth`` training stream, with the ``antipodal`` detector's grasps.

``train.data=moving_synth``: every window is a reference frame and L-1 later
frames (at random gaps) of a sequence generated on the fly from the object
library's ``train`` set (never a benchmark object) by
:mod:`tz_moving_synth.stream`, optionally with its
augmentation (``train.augment``), and the detector's grasps on each observed
cloud: the data the tracker meets at test time. A grasp's object is the one
the contract's object-switch rule gives (the majority object among the observed
points in its closing region; 0 = none, never labelled). Ground truth (object
poses, point ids) is used only for labels and refinement targets.
"""

from __future__ import annotations

import numpy as np

from .synth import SynthFrame

FORMAT_VERSION = "gnn-moving-synth-2"  # 2: a reference frame + later frames at random gaps


class StreamWindows:
    """Windows of ``length`` frames (list[SynthFrame]) with ``grasps`` detections each.

    seed: which stream of sequences (val windows use another seed than training);
    augment: scale of the stream's augmentation (1 = the paper's ranges, 0 = none); frames: length
    of each generated sequence (windows are drawn from it, so gaps reach frames - 1).
    """

    def __init__(self, length: int = 4, grasps: int = 256, detector_grasps: int = 1024, seed: int = 0,
                 augment: float = 0.0, frames: int = 16) -> None:
        from tz_moving_synth import Config
        from tz_moving_synth.stream import StreamSettings, TrainingStream

        self.grasps, self.augment = grasps, augment
        s = StreamSettings(objects="train", window=length, frames=max(frames, length), seed=seed, augment=augment > 0,
                           max_object_shift=0.2 * augment, max_object_rot_deg=30.0 * augment,
                           max_scene_rot_deg=30.0 * augment)
        self.stream = TrainingStream(Config(), s)
        self._queue: list[list[SynthFrame]] = []
        self._models: list | None = None  # the object set, loaded once
        self._detector = None
        self._detector_grasps = detector_grasps

    def window(self, rng: np.random.Generator) -> list[SynthFrame]:
        """The next window; a new sequence (index drawn from ``rng``) is generated when the last is used up."""
        if not self._queue:
            self._queue = self._cut(int(rng.integers(0, 2**31 - 1)), rng)
        return self._queue.pop(0)

    def _cut(self, index: int, rng: np.random.Generator) -> list[list[SynthFrame]]:
        """All windows of one generated sequence, in a random order.

        Without augmentation each frame is detected once and frames/2 windows are drawn, each a
        reference frame and L-1 later frames at random gaps (up to the whole sequence: the gaps the
        tracker meets between a reference and the current frame); with it, consecutive windows are
        augmented one by one and detected again.
        """
        import dataclasses

        from tz_moving_synth.generate import generate_sequence
        from tz_moving_synth.objects_io import models_by_name
        from tz_moving_synth.stream import make_window

        s = self.stream.settings
        if self._models is None:
            self._models = list(models_by_name(s.objects).values())
        arrays, _ = generate_sequence(self.stream.cfg, "stream", index, self._models, with_references=False)
        L = s.window
        if self.augment > 0:
            windows = [self._frames(make_window(arrays, start, s, rng), arrays, rng)
                       for start in range(0, s.frames - L + 1, max(1, L - 1))]
        else:
            whole = self._frames(make_window(arrays, 0, dataclasses.replace(s, window=s.frames), rng), arrays, rng)
            windows = []
            for _ in range(max(1, s.frames // 2)):  # a reference frame and L-1 later frames at random gaps
                start = int(rng.integers(0, s.frames - L + 1))
                later = np.sort(rng.choice(np.arange(start + 1, s.frames), L - 1, replace=False))
                windows.append([whole[start]] + [whole[i] for i in later])
        return [windows[i] for i in rng.permutation(len(windows))]

    def _frames(self, w: dict, arrays: dict, rng: np.random.Generator) -> list[SynthFrame]:
        from tracking_zoo.eval.metrics import object_under
        from tracking_zoo.frames import Frame

        if self._detector is None:
            from tz_antipodal import AntipodalDetector

            self._detector = AntipodalDetector(AntipodalDetector.Config(num_grasps=self._detector_grasps))
        K = np.asarray(arrays["intrinsics"], dtype=np.float64)
        cfg = self.stream.cfg
        out = []
        ids = w["object_ids"].numpy()
        for i in range(len(w["points"])):
            pts, cols = w["points"][i].numpy(), w["colors"][i].numpy()
            pids = w["point_object_ids"][i].numpy()
            cam = w["camera_poses"][i].numpy()
            frame = Frame(pts, cols, i / cfg.fps, K, cam, (int(cfg.width), int(cfg.height)), i)
            g = self._detector.detect(frame).grasps
            if len(g) == 0:
                raise RuntimeError("the detector found no grasp")
            g = g[rng.choice(len(g), self.grasps, replace=len(g) < self.grasps)]
            obj = object_under(pts, pids, g)
            poses = {int(o): w["object_poses"][i, k].numpy() for k, o in enumerate(ids) if o > 0}
            out.append(SynthFrame(pts, cols, g.rotation_matrices.copy(), g.translations.copy(), obj, poses, cam))
        return out
