"""The tracking runner: a dataset split x detector x tracker -> the run folder.

Per split and sequence, every frame is detected (timed; or read from the
detection cache together with the time it took when it was computed) and
tracked (timed separately: ``reset`` on frame 0, ``update`` after), and the
metrics are accumulated frame by frame. The first detection, and the first
``reset`` and ``update`` of a run, are done once untimed before the timed calls,
so that import and first-call costs do not count as per-frame time. Writes ``per_sequence.csv``,
``recording.rrd``, ``per_output.csv`` (with ``eval.per_output``), ``outputs.npz``
(with ``eval.export``) and, last,
``summary.json`` (its keys: docs/definitions.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import asdict
from itertools import chain
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ..detector_output import DetectorOutput
from ..errors import ConfigError, PluginError
from ..frames import SequenceTruth
from ..grasps import GraspGroup
from ..interfaces import Detections
from ..progress import track
from ..timing import timed
from .metrics import SequenceEvaluator, SequenceResult, summarize_split
from .published import PublishedSequence, check_protocol, select_protocol, summarize_published
from .settings import EvalConfig

CSV_COLUMNS = [
    "split", "sequence", "frames", "targets", "mgta", "num_gt", "tp", "fp", "fn", "idsw", "coverage",
    "detector_recall", "trans_err_cm", "rot_err_deg", "object_switches", "switched_targets",
    "detector_ms_per_frame", "tracker_ms_per_frame", "detections_cached",
    "mgta_published", "trans_err_cm_published", "rot_err_deg_published",
]
TARGET_FRAME_COLUMNS = [
    "split", "sequence", "frame", "target", "present", "output", "score", "trans_err_cm", "rot_err_deg",
    "within_gate", "matched_to", "on_object",
]


def eval_settings(cfg: DictConfig) -> EvalConfig:
    """The run's :class:`EvalConfig` (defaults where ``cfg.eval`` is absent)."""
    block = cfg.get("eval", None) if isinstance(cfg, DictConfig) else None
    merged = OmegaConf.merge(OmegaConf.structured(EvalConfig), block or {})
    return OmegaConf.to_object(merged)


def clean(obj: Any) -> Any:
    """Replace NaN / inf floats by None (JSON has no NaN) in nested dicts and lists."""
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def detector_call(detector, truth: SequenceTruth, j: int):
    """What the runner calls on frame j: ``detector.detect``, or for a detector that reads ground
    truth (class attribute ``reads_truth = True``: the ``oracle``'s public detections) its
    ``detect_from_truth(frame, truth.frames[j], truth.objects)``. This is the one path by which
    truth reaches a detector; trackers get only the returned Detections. The output gets the core's
    treatment (:mod:`tracking_zoo.detector_output`) either way."""
    if not getattr(detector, "reads_truth", False):
        return detector.detect
    from_truth = lambda frame: detector.detect_from_truth(frame, truth.frames[j], truth.objects)  # noqa: E731
    core = detector.detect  # a DetectorOutput when the detector came from config.build
    return DetectorOutput(from_truth, core.min_score) if isinstance(core, DetectorOutput) else from_truth


class SequenceRun:
    """Runs one sequence frame by frame (a generator yielding once per frame)."""

    def __init__(self, seq, split: str, get_detector, tracker, cache, recorder, ecfg: EvalConfig, log, warmup: dict,
                 export=None) -> None:
        self.export = export  # an OutputsExport (eval.export) or None
        self.published = None
        self.seq, self.split = seq, split
        self.warmup = warmup  # shared by the run: one untimed first call of detector and tracker
        self.get_detector, self.tracker = get_detector, tracker
        self.cache, self.recorder, self.ecfg, self.log = cache, recorder, ecfg, log
        self.result: SequenceResult | None = None
        self.det_ms: list[float] = []
        self.trk_ms: list[float] = []
        self.cached = False

    def frames(self) -> Iterator[None]:
        seq = self.seq
        truth = seq.truth()
        ev = SequenceEvaluator(truth, seq.name, self.ecfg.revolution_steps)
        pub = PublishedSequence(truth.frames[0].targets.object_ids, seq.name)
        exp = self.export.sequence(self.split, seq.name, truth, self.ecfg.revolution_steps) if self.export is not None else None
        n = seq.num_frames
        hit = self.cache.load(seq.name, n) if self.cache is not None else None
        self.cached = hit is not None
        computed: list[Detections] = []
        tname = type(self.tracker).__name__
        for j, frame in enumerate(seq.frames()):
            if hit is not None:
                dets, ms = hit[0][j], hit[1][j]
            else:
                detect = detector_call(self.get_detector(), truth, j)
                if self.warmup.get("detector", True):
                    detect(frame)  # untimed: first-call costs (imports, caches) are not per frame
                    self.warmup["detector"] = False
                dets, ms = timed(detect, frame)
                computed.append(dets)
            self.det_ms.append(ms)
            if j == 0 and self.warmup.get("tracker", True):
                # Untimed warm-up of reset and update (first-call costs: a network's lazy set-up); the
                # timed reset starts afresh, since a tracker's reset forgets everything before it.
                self.tracker.reset(frame, dets, seq.references)
                self.tracker.update(frame, dets)
                self.warmup["tracker"] = False
            t0 = time.perf_counter()
            if j == 0:
                self.tracker.reset(frame, dets, seq.references)
                out = seq.references
            else:
                out = self.tracker.update(frame, dets)
            self.trk_ms.append((time.perf_counter() - t0) * 1e3)
            if not isinstance(out, GraspGroup):
                raise PluginError(f"tracker {tname}.update returned {type(out).__name__}, expected a GraspGroup")
            stats = ev.add(j, frame.points, out, dets.grasps)
            pub.add(truth.frames[j], out)
            if exp is not None:
                exp.add(j, out)
            if self.recorder is not None:
                ft = truth.frames[j]
                truth_g = ft.targets[np.nonzero(np.asarray(ft.presence, bool))[0]]
                scalars = {} if stats is None else {
                    "tp": stats.tp, "fp": stats.fp, "fn": stats.fn, "idsw": stats.idsw,
                    "coverage": stats.covered / stats.num_gt if stats.num_gt else float("nan"),
                    "trans_err_cm": stats.trans_err_cm, "rot_err_deg": stats.rot_err_deg,
                    "detector_ms": ms, "tracker_ms": self.trk_ms[-1],
                }
                self.recorder.frame(self.split, seq.name, j, frame.points, frame.colors,
                                    seq.references if j == 0 else None, truth_g, out, scalars,
                                    intrinsics=frame.intrinsics, image_size=frame.image_size)
            yield
        if hit is None and self.cache is not None and len(computed) == n:
            self.cache.save(seq.name, computed, self.det_ms)
        self.result = ev.result()
        self.published = pub.result()
        self.log(
            f"{self.split}/{seq.name}: MGTA {self.result.mgta:.3f}, {n} frames, detections "
            f"{'from cache' if self.cached else 'computed'}, detector {np.mean(self.det_ms):.1f} ms/frame, "
            f"tracker {np.mean(self.trk_ms):.1f} ms/frame"
        )

    def row(self) -> dict:
        r = self.result.row()
        r["sequence"] = r.pop("name")
        r.update(split=self.split, detector_ms_per_frame=float(np.mean(self.det_ms)),
                 tracker_ms_per_frame=float(np.mean(self.trk_ms)), detections_cached=self.cached,
                 mgta_published=self.published.mgta, trans_err_cm_published=self.published.trans_err_cm,
                 rot_err_deg_published=self.published.rot_err_deg)
        return r


def split_summary(runs: list[SequenceRun], ecfg: EvalConfig, seed: int) -> dict:
    """The summary of one split from its finished sequence runs: both protocols' metrics (the
    headline keys those of ``ecfg.protocol``) and the mean detector and tracker times per frame."""
    summary = summarize_split([r.result for r in runs], ecfg.bootstrap_samples, seed)
    summary.update(summarize_published([r.published for r in runs], ecfg.bootstrap_samples, seed))
    summary = select_protocol(summary, ecfg.protocol)
    det_ms = [m for r in runs for m in r.det_ms]
    trk_ms = [m for r in runs for m in r.trk_ms]
    summary["detector_ms_per_frame"] = float(np.mean(det_ms)) if det_ms else float("nan")
    summary["tracker_ms_per_frame"] = float(np.mean(trk_ms)) if trk_ms else float("nan")
    return summary


def run_tracking(cfg: DictConfig, run_dir) -> dict:
    """Evaluate ``cfg.tracker`` with ``cfg.detector`` on ``cfg.dataset``'s ``cfg.splits``.

    Writes per_sequence.csv, recording.rrd (when ``eval.record``), per_output.csv (when
    ``eval.per_output``) and finally
    summary.json into ``run_dir`` (a :class:`tracking_zoo.runs.RunDir`); returns the summary.
    """
    from ..config import build, plugin_summary
    from .detection_cache import DetectionCache

    ecfg = eval_settings(cfg)
    check_protocol(ecfg.protocol)
    for key in ("dataset", "detector", "tracker"):
        if key not in cfg:
            raise ConfigError(f"a tracking experiment needs a '{key}' block (experiment '{cfg.experiment}')")
    if not cfg.splits:
        raise ConfigError(f"experiment '{cfg.experiment}' names no splits (set 'splits: [...]')")
    dataset = build("dataset", cfg.dataset)
    export = None
    if ecfg.export:
        from .export import OutputsExport

        export = OutputsExport(object_id_offset=dataset.exported_object_id_offset)
    tracker = build("tracker", cfg.tracker)
    detector_box: list = []

    def get_detector():  # built only when some detections are not cached
        if not detector_box:
            detector_box.append(build("detector", cfg.detector))
        return detector_box[0]

    recorder = None
    if ecfg.record:
        from .recording import Recorder

        recorder = Recorder(run_dir.recording_path, max_points=ecfg.record_points, seed=int(cfg.seed))
    rows: list[dict] = []
    target_rows: list[dict] = []
    splits: dict[str, dict] = {}
    warmup: dict[str, bool] = {}
    available = dataset.splits()
    try:
        for split in cfg.splits:
            if split not in available:
                raise ConfigError(f"dataset '{cfg.dataset.name}' has no split '{split}'; it has: {', '.join(available)}")
            data_dir = dataset.prepare(split)
            seqs = dataset.sequences(split)
            cache = DetectionCache.for_split(cfg.detector, cfg.dataset, split, data_dir) if ecfg.detection_cache else None
            runs = []
            for i, seq in enumerate(seqs):
                rec = recorder if recorder is not None and (ecfg.record_sequences < 0 or i < ecfg.record_sequences) else None
                runs.append(SequenceRun(seq, split, get_detector, tracker, cache, rec, ecfg, run_dir.log, warmup, export))
            total = sum(s.num_frames for s in seqs)
            for _ in track(chain.from_iterable(r.frames() for r in runs), f"{cfg.tracker.name} on {split}", total=total):
                pass
            summary = split_summary(runs, ecfg, int(cfg.seed))
            splits[split] = summary
            rows.extend(r.row() for r in runs)
            if ecfg.per_output:
                target_rows.extend({"split": split, "sequence": r.result.name, **asdict(tf)}
                                   for r in runs for tf in r.result.target_frames)
            run_dir.log(f"split {split}: MGTA {summary['mgta']:.3f} over {len(seqs)} sequences")
    finally:
        if recorder is not None:
            recorder.close()
    run_dir.write_csv("per_sequence.csv", [clean(r) for r in rows], CSV_COLUMNS)
    if ecfg.per_output:
        run_dir.write_csv("per_output.csv", [clean(r) for r in target_rows], TARGET_FRAME_COLUMNS)
    if export is not None:
        export.write(run_dir.path)
    summary = {
        "experiment": str(cfg.experiment),
        "dataset": {"name": str(cfg.dataset.name)},
        "detector": plugin_summary("detector", cfg.detector),
        "tracker": plugin_summary("tracker", cfg.tracker),
        "splits": clean(splits),
    }
    run_dir.write_summary(summary)
    return summary
