"""Training windows from the ``moving_synth`` training stream, with a detector's grasps (and features).

``train.data=moving_synth``: every window is a reference frame and L-1 later
frames (at random gaps) of a sequence generated on the fly from the object
library's ``train`` set (never a benchmark object) by the dataset's training stream
(:meth:`tracking_zoo.interfaces.Dataset.training_sequence`), optionally with the paper's
augmentation (``train.augment``, :mod:`tz_gnn.stream_augment`), and the detector's grasps on each observed
cloud (``train.detector``, antipodal by default): the data the tracker meets at
test time. A detector that reads ground truth (``reads_truth``: the ``oracle``'s public
detections, the dataset's labels as posed in each frame) is called as the runner calls it
(:func:`tracking_zoo.eval.runner.detector_call`), with the window's truth (:func:`window_truth`);
the network still sees only its detections. A grasp's object is the one the object-switch rule of docs/definitions.md gives
(the majority object among the observed points in its closing region; 0 = none,
never labelled). Ground truth (object poses, point ids) is used only for labels
and refinement targets.

Without augmentation each generated sequence is detected once and its detections
(grasps, and the detector's seed and global features when it gives them) are kept
in a feature cache, ``$TRACKING_ZOO_DATA/gnn_features/<detector>-<key>/``, keyed
with the detector's config and identity (``detection_cache.detector_identity``: its
plugin's version and the digests of the files it names) and the stream's
settings and the dataset's ``training_key`` (its generator revision and configuration), so later training stretches on the same sequences cost only the network.
With ``pool`` > 0 (``train.sequences``) the windows come from a fixed set of that many
sequences (indices 0 .. pool-1 of the stream), each generated and detected once and then
kept in memory (about 70 MB a sequence with graspnet's 256-d features at 1024 grasps): the
set the feature cache was filled for (``python -m tz_gnn.prefill``), so a step costs the
network alone. Without a pool every sequence is new, which suits a cheap detector.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tracking_zoo.frames import FrameTruth, ObjectInfo, SequenceTruth
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Dataset, TrainingSequence, TrainingStream

from .stream_augment import WindowSettings, make_window
from .synth import SynthFrame

FORMAT_VERSION = "gnn-moving-synth-2"  # 2: a reference frame + later frames at random gaps


def _name(index: int) -> str:
    """A training-stream sequence's key in the feature cache."""
    return f"stream_{index:010d}"


def training_dataset(name: str = "moving_synth") -> Dataset:
    """The dataset ``name`` (its default config) built through the registry, to draw training sequences from."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build

    return build("dataset", OmegaConf.create({"name": name}))


def reads_truth(detector: dict) -> bool:
    """Whether the detector a ``train.detector`` block names reads ground truth (its class's ``reads_truth``)."""
    from tracking_zoo import registry

    return bool(getattr(registry.get("detector", str(detector.get("name", ""))), "reads_truth", False))


def detector_description(detector: dict) -> str:
    """How a manifest names the detector of a ``train.detector`` block: its name, and for one that reads
    ground truth (the oracle) that it does."""
    name = str(detector.get("name", "antipodal"))
    if not reads_truth(detector):
        return name
    preset = f", preset {detector['preset']}" if detector.get("preset") else ""
    return f"{name} (READS GROUND TRUTH: the dataset's annotated grasps as posed in each frame{preset})"


def window_truth(w: dict, object_names: list[str], objects: dict[str, ObjectInfo]) -> SequenceTruth:
    """The ground truth of a window ``w`` (:func:`tz_gnn.stream_augment.make_window`) as the runner hands it
    to a detector that reads it: per frame the objects' ids, camera-from-object poses and the observed
    points' object ids (no targets), and the objects ({id: ObjectInfo}); ``object_names`` in the order of
    the sequence's object ids, ``objects`` {name: ObjectInfo} of the stream's object set."""
    k = np.nonzero(w["object_ids"] > 0)[0]
    ids = w["object_ids"][k]
    frames = [FrameTruth(ids, w["object_poses"][i, k], w["point_object_ids"][i], GraspGroup.empty(), np.zeros(0, bool))
              for i in range(len(w["points"]))]
    return SequenceTruth(frames, {int(o): objects[n] for o, n in zip(ids, object_names)})


def feature_cache(detector: dict, stream_doc: dict):
    """The :class:`tracking_zoo.eval.detection_cache.DetectionCache` of ``detector`` (a detector block)
    on the training stream described by ``stream_doc`` (its settings and generator revision)."""
    from tracking_zoo.eval.detection_cache import DetectionCache
    from tracking_zoo.paths import data_root

    return DetectionCache(detector, {"name": "moving_synth_stream", **stream_doc}, "train_stream",
                          root=data_root() / "gnn_features", data_id=FORMAT_VERSION)


class StreamWindows:
    """Windows of ``length`` frames (list[SynthFrame]) with ``grasps`` detections each.

    seed: which stream of sequences (val windows use another seed than training);
    augment: scale of the stream's augmentation (1 = the paper's ranges, 0 = none); frames: length
    of each generated sequence (windows are drawn from it, so gaps reach frames - 1); detector: the
    detector block (default: antipodal with ``detector_grasps``); cache: keep the detections of
    unaugmented sequences in the feature cache; pool: > 0 draws every window from sequences
    0 .. pool-1 (unaugmented only), each generated and detected once per process; consecutive: the
    later frames of an unaugmented window are a run of consecutive frames (at a random distance from
    the reference frame), as a tracker meets them (``train.rollout``).
    """

    def __init__(self, length: int = 4, grasps: int = 256, detector_grasps: int = 1024, seed: int = 0,
                 augment: float = 0.0, frames: int = 16, detector: dict | None = None, cache: bool = True,
                 pool: int = 0, consecutive: bool = False, dataset: str = "moving_synth") -> None:
        if pool > 0 and augment > 0:
            raise ValueError("a fixed pool of sequences (train.sequences > 0) needs train.augment=0")
        if length < 2:
            raise ValueError(f"a training window needs at least 2 frames, got {length}")
        self.grasps, self.augment, self.pool, self.consecutive = grasps, augment, pool, consecutive
        self._memo: dict[int, tuple[dict, list]] = {}  # pool index -> (whole-sequence window, detections)
        self.settings = s = WindowSettings(objects="train", window=length, frames=max(frames, length), seed=seed,
                                           augment=augment > 0, max_object_shift=0.2 * augment,
                                           max_object_rot_deg=30.0 * augment, max_scene_rot_deg=30.0 * augment)
        self.dataset = training_dataset(dataset)
        self.stream = TrainingStream(objects=s.objects, frames=s.frames, seed=s.seed)
        self._queue: list[list[SynthFrame]] = []
        self._detector = None
        self._infos: dict[str, ObjectInfo] = {}  # the object set's, for a detector that reads ground truth
        self.detector_block = dict(detector or {"name": "antipodal", "num_grasps": detector_grasps})
        doc = {"stream": dataclasses.asdict(dataclasses.replace(s, window=s.frames)), **self.dataset.training_key(self.stream)}
        self.cache = feature_cache(self.detector_block, doc) if cache and augment <= 0 else None

    def window(self, rng: np.random.Generator) -> list[SynthFrame]:
        """The next window; a new sequence (index drawn from ``rng``) is generated when the last is used up."""
        if not self._queue:
            self._queue = self._cut(int(rng.integers(0, self.pool if self.pool > 0 else 2**31 - 1)), rng)
        return self._queue.pop(0)

    def fill(self, indices) -> int:
        """Generate and detect the sequences ``indices`` into the feature cache (those not cached yet);
        returns how many were detected. Needs the cache (unaugmented windows)."""
        if self.cache is None:
            raise ValueError("nothing to fill: the feature cache is off (train.feature_cache=false or train.augment > 0)")
        done = 0
        for index in indices:
            if self.cache.load(_name(int(index)), self.settings.frames) is None:
                self._sequence(int(index), np.random.default_rng(0), keep=False)
                done += 1
        return done

    def _sequence(self, index: int, rng: np.random.Generator, keep: bool = True) -> tuple[dict, list]:
        """Sequence ``index`` as one whole-length window and its detections (cached, and kept in memory
        when a pool is used and ``keep``)."""
        if index in self._memo:
            return self._memo[index]
        s = self.settings
        seq = self.dataset.training_sequence(self.stream, index)
        w = make_window(seq, 0, dataclasses.replace(s, window=s.frames), rng)
        name = _name(index)
        hit = None if self.cache is None else self.cache.load(name, s.frames)
        if hit is not None:
            dets = hit[0]
        else:
            dets = self._detections(w, seq)
            if self.cache is not None:
                self.cache.save(name, dets, [0.0] * len(dets))
        if self.pool > 0 and keep:
            self._memo[index] = (w, dets)
        return w, dets

    def _cut(self, index: int, rng: np.random.Generator) -> list[list[SynthFrame]]:
        """All windows of one generated sequence, in a random order.

        Without augmentation each frame is detected once (or read from the feature cache) and
        frames/2 windows are drawn, each a reference frame and L-1 later frames at random gaps (up
        to the whole sequence: the gaps the tracker meets between a reference and the current
        frame); with it, consecutive windows are augmented one by one and detected again.
        """
        s = self.settings
        L = s.window
        if self.augment > 0:
            seq = self.dataset.training_sequence(self.stream, index)
            windows = []
            for start in range(0, s.frames - L + 1, max(1, L - 1)):
                w = make_window(seq, start, s, rng)
                windows.append(self._frames(w, self._detections(w, seq), rng))
        else:
            w, dets = self._sequence(index, rng)
            whole = self._frames(w, dets, rng)
            windows = []
            for _ in range(max(1, s.frames // 2)):  # a reference frame and L-1 later frames at random gaps
                start = int(rng.integers(0, s.frames - L + 1))
                if self.consecutive:  # a run of consecutive frames, at a random distance from the reference
                    later = int(rng.integers(start + 1, s.frames - L + 2)) + np.arange(L - 1)
                else:
                    later = np.sort(rng.choice(np.arange(start + 1, s.frames), L - 1, replace=False))
                windows.append([whole[start]] + [whole[i] for i in later])
        return [windows[i] for i in rng.permutation(len(windows))]

    def _observed(self, w: dict, seq: TrainingSequence) -> list:
        """The :class:`tracking_zoo.frames.Frame` of every frame of a window ``w`` of ``seq`` (its
        timestamps from the window's first frame)."""
        from tracking_zoo.frames import Frame

        t = seq.timestamps[w["frame_index"]]
        return [Frame(w["points"][i], w["colors"][i], float(t[i] - t[0]), seq.intrinsics, w["camera_poses"][i],
                      tuple(seq.image_size), i) for i in range(len(w["points"]))]

    def _frames(self, w: dict, dets: list, rng: np.random.Generator) -> list[SynthFrame]:
        """SynthFrames of a window ``w`` and its detections, ``grasps`` of them drawn per frame."""
        from tracking_zoo.eval.metrics import object_under

        ids = w["object_ids"]
        out = []
        for i, d in enumerate(dets):
            if len(d.grasps) == 0:
                raise RuntimeError("the detector found no grasp")
            points = w["points"][i]
            pick = rng.choice(len(d.grasps), self.grasps, replace=len(d.grasps) < self.grasps)
            g = d.grasps[pick]
            obj = object_under(points, w["point_object_ids"][i], g)
            poses = {int(o): w["object_poses"][i, k] for k, o in enumerate(ids) if o > 0}
            seeds = None if d.seed_features is None else np.asarray(d.seed_features)[pick]
            out.append(SynthFrame(points, w["colors"][i], g.rotation_matrices.copy(), g.translations.copy(), obj,
                                  poses, w["camera_poses"][i], seeds, d.global_feature))
        return out

    def _detections(self, w: dict, seq: TrainingSequence) -> list:
        """The detector's Detections on every frame of a window ``w`` of ``seq``, each called as the runner
        calls it (``detector_call``: with the window's truth for a detector that reads it)."""
        from tracking_zoo.eval.runner import detector_call

        if self._detector is None:
            from omegaconf import OmegaConf

            from tracking_zoo.config import build

            self._detector = build("detector", OmegaConf.create(self.detector_block))
        truth = None
        if getattr(self._detector, "reads_truth", False):
            if not self._infos:
                from tracking_zoo.objects.library import load_object_set

                self._infos = {m.name: m.info() for m in load_object_set(self.settings.objects)}
            truth = window_truth(w, seq.truth.object_names, self._infos)
        return [detector_call(self._detector, truth, i)(f) for i, f in enumerate(self._observed(w, seq))]
