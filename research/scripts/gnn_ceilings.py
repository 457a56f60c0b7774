"""What perfect parts would be worth to the gnn tracker: ceilings measured with the ground truth.

    python research/scripts/gnn_ceilings.py [--config configs/experiment/table1.yaml] [--splits val seen ...]
                                      [--sequences N] [--rows default votes_ceiling ...]
                                      [--out ceilings.json] [--pick-diagnosis] [key=value ...]

(``key=value`` overrides may also come after ``--rows``.)

Per split (the experiment's detector and tracker config; detections shared with ``tz run``
through the detection cache), every row is the MGTA, errors and coverage of:

- ``default``: the gnn tracker's hybrid pipeline with the experiment's tracker settings, as it runs;
- ``reacquire``: the same, but each time a present target's output falls outside the gate
  (3 cm / 30 deg) its estimate is put back on the truth once, after that frame's output; the
  frames until it fails again are counted (what a perfect re-acquisition is worth);
- ``pick_ceiling``: every present target outputs its truth-nearest detection (the best any
  correspondence could pick from these detections; ``pick_ceiling_gated``: only where that
  detection is inside the gate, i.e. a perfect lost state too);
- ``refine_on_ceiling``: the paper's pipeline whose pick is the truth-nearest detection, refined
  with the memory as the tracker does (what the refiner does with perfect picks; compare with
  ``pick_ceiling``);
- ``align_only``: the hybrid without votes or re-acquisition (ICP from the last estimate), and
  ``votes_ceiling``: the hybrid whose voted motion is, for every present target, its object's true
  motion since the frame the target was last found in (what perfect correspondences could add to the ICP that follows;
  compare with ``default`` and ``align_only``);
- ``pick``: the paper's pipeline as it runs, never lost, refinement off; ``pick_refined``: the same,
  refined as the tracker config has it (``tracker.refiner``), and ``refine_perfect``: the same whose
  refinement puts every output within the refinement loss's gate (``train.refine_gate``) of the truth
  onto it (what a refiner trained as ours could add at most). With ``tracker.pick.match_to=follow
  tracker.refiner.kind=geometry`` among the overrides, ``pick`` / ``pick_refined`` are the sweeps'
  ``paper_pick_no_refine`` / ``paper_pick``.

``--pick-diagnosis`` replaces the rows with where the pick pipeline's picks go wrong (never lost,
refined as configured): the shares of present target-frames whose pick / output is in the gate, split
by whether the frame before's output was, whether any scored detection was, and the score rank of the
first right one behind a wrong pick.

Ground truth is read here, by the analysis, never by the tracker in a normal run: the
reacquire run writes the truth into the tracker's state from outside, and the oracle pick
replaces the pick pipeline's scores in a subclass that only this script builds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from tracking_zoo.eval.metrics import GATE_R, GATE_T, SequenceEvaluator, set_distances, summarize_split
from tracking_zoo.grasps import GraspGroup

#: the measurements, in the table's order, with their row labels
LABELS = {
    "default": "default: the hybrid pipeline as it runs",
    "reacquire": "reacquire: each gross failure put back on the truth once",
    "pick_ceiling": "pick_ceiling: the truth-nearest detection, every present target-frame",
    "pick_ceiling_gated": "pick_ceiling_gated: the same, only where it is inside the gate",
    "refine_on_ceiling": "refine_on_ceiling: the truth-nearest detection, then the refiner",
    "align_only": "align_only: the hybrid, ICP from the last estimate only",
    "votes_ceiling": "votes_ceiling: the hybrid, each voted motion the object's true one",
    "pick": "pick: the paper's pipeline, never lost, no refinement",
    "pick_refined": "pick_refined: the same, refined",
    "refine_perfect": "refine_perfect: the same, each output within the refiner's gate put on the truth",
}
ROWS = tuple(LABELS)


def truth_sets(truth, j: int, K: int, steps: int) -> list:
    """Per target k < K its equivalent ground-truth poses (S, 4, 4) in frame j's camera, None when absent."""
    present = np.asarray(truth.frames[j].presence, bool)[:K]
    return [truth.target_poses(j, k, steps) if present[k] else None for k in range(K)]


def nearest(sets: np.ndarray, grasps: GraspGroup) -> tuple[int, bool, int]:
    """(index of the grasp nearest a truth set (S, 4, 4) by dt / 3 cm + dR / 30 deg, whether it is in
    the gate, index of the nearest set element) for grasps (M,) in the same frame; (-1, False, 0) without grasps."""
    if len(grasps) == 0:
        return -1, False, 0
    cost, dt, dR = set_distances([sets], grasps.translations, grasps.rotation_matrices)
    i = int(np.argmin(dt[0] / GATE_T + dR[0] / GATE_R))
    t, R = grasps.translations[i], grasps.rotation_matrices[i]
    _, dte, dRe = set_distances([s[None] for s in sets], t[None], R[None])
    return i, bool(np.isfinite(cost[0, i])), int(np.argmin(dte[:, 0] / GATE_T + dRe[:, 0] / GATE_R))


def oracle_runtime(cfg):
    """The pick pipeline whose scores single out each present target's truth-nearest detection
    (``truth`` must be set to :func:`truth_sets` of the frame before each update)."""
    from tz_gnn.pick import PickRuntime

    class OraclePick(PickRuntime):
        truth: list = []

        def _scores(self, fd, det, T_cam):
            S = np.full((len(self.targets), len(det)), -np.inf)
            for k, sets in enumerate(self.truth):
                if sets is not None and len(det):
                    i, _, _ = nearest(sets if T_cam is None else T_cam @ sets, det)
                    S[k, i] = 0.0
            return S

        def _follow(self, view, det):  # match_to=follow scores through here, not _scores
            return self._scores(None, det, view.T_cam)

    return OraclePick(cfg.with_options({"pipeline": "pick", "pick.lost_threshold": -1e9, "inputs.drop_from_below": False,
                                        "refine": True}))


def reference_from_camera(rt, camera_pose: np.ndarray) -> np.ndarray:
    """The move (4, 4) from a frame's camera (its pose (4, 4)) into runtime ``rt``'s reference camera's
    frame, where the runtime keeps its estimates (the identity without camera compensation)."""
    return np.linalg.inv(rt.cam0) @ camera_pose if rt.cfg.inputs.camera_compensation else np.eye(4)


def oracle_votes_runtime(cfg):
    """The hybrid pipeline whose voted motion of each target is ``motions[k]`` (4, 4) (set to
    :func:`true_motions` before each update; absent targets get no vote)."""
    from tz_gnn.hybrid import HybridRuntime

    class OracleVotes(HybridRuntime):
        motions: dict = {}

        def _voted_motions(self, det, local):
            votes = max(self.cfg.hybrid.votes.min_inliers, self.cfg.hybrid.votes.output_inliers)
            return {k: (T, votes) for k, T in self.motions.items()}

    return OracleVotes(cfg)


def true_motions(rt, truth, j: int, cameras: list) -> dict:
    """{target: its object's motion (4, 4) from the frame of its last estimate in runtime ``rt`` (the
    frame it was last found in; the reference frame before that) to frame j, in the reference camera's
    frame} for the targets present in frame j: what perfect votes would move the estimate by.
    cameras: the camera poses (4, 4) of frames 0..j."""
    K = len(rt.targets)
    present = np.asarray(truth.frames[j].presence, bool)[:K]
    objs = truth.frames[0].targets.object_ids[:K]

    def in_reference(i: int, oid: int) -> np.ndarray:
        return reference_from_camera(rt, cameras[i]) @ truth.frames[i].pose_of(int(oid))

    base = np.maximum(j - 1 - rt.lost_for[:K], 0)  # lost_for counts the frames since each was last found
    return {k: in_reference(j, objs[k]) @ np.linalg.inv(in_reference(int(base[k]), objs[k]))
            for k in np.nonzero(present)[0]}


def perfect_refiner_runtime(cfg, gate: float):
    """The pick pipeline as ``cfg`` has it, whose refinement puts each output within ``gate`` m of the
    truth onto its nearest truth pose (``truth`` must be set to :func:`truth_sets` of the frame before each update)."""
    from tz_gnn.pick import PickRuntime
    from tz_gnn.refiners import NoRefinement

    class PerfectRefinement(NoRefinement):
        """The refinement strategy that puts each output near the truth (``core.truth``) onto it."""

        def refine(self, core, view, found, R, t, current):
            T = reference_from_camera(core, view.frame.camera_pose)
            R, t = R.copy(), t.copy()
            for j, k in enumerate(found):
                sets = core.truth[k]
                if sets is None:
                    continue
                ref = T @ sets  # the truth in the reference camera's frame
                _, _, e = nearest(ref, GraspGroup.from_parts(R[j : j + 1], t[j : j + 1]))
                if np.linalg.norm(ref[e, :3, 3] - t[j]) <= gate:
                    R[j], t[j] = ref[e, :3, :3], ref[e, :3, 3]
            return R, t

    rt = PickRuntime(cfg.with_options({"pipeline": "pick", "refine": True}))
    rt.truth, rt.refinement = [], PerfectRefinement()
    return rt


def diagnosis_runtime(cfg):
    """The pick pipeline as ``cfg`` has it, never lost, that keeps what each update scored: ``seen`` is
    set to (detections (M, 4, 4), scores (K, M), the outputs (K, 4, 4) of the frame before, the move of
    the frame into the reference camera's frame or None), all in the reference camera's frame."""
    from tz_gnn.pick import PickRuntime

    class Diagnosed(PickRuntime):
        seen: tuple = ()

        def _keep(self, S, det, T_cam):
            self.seen = (det.poses, S.copy(), np.stack(self.estimate), T_cam)
            return S

        def _scores(self, fd, det, T_cam):
            return self._keep(super()._scores(fd, det, T_cam), det, T_cam)

        def _follow(self, view, det):
            return self._keep(super()._follow(view, det), det, view.T_cam)

    return Diagnosed(cfg.with_options({"pipeline": "pick", "pick.lost_threshold": -1e9}))


def in_gate(sets: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Whether each of poses (F, 4, 4) lies within the gate of a pose of sets (S, 4, 4)."""
    return np.isfinite(set_distances([sets], poses[:, :3, 3], poses[:, :3, :3])[0][0])


def diagnose_sequence(seq, dets: list, trk_cfg, steps: int) -> np.ndarray:
    """Per present target-frame of the pick pipeline (never lost, refined as ``trk_cfg`` has it): the pick
    in the gate, the frame before's output in the gate, some scored detection in the gate, the score rank
    of the best-scoring one in the gate (-1: none), the output (refined) in the gate: (F, 5)."""
    truth, K = seq.truth(), len(seq.references)
    rt, rows = diagnosis_runtime(trk_cfg), []
    for j, frame in enumerate(seq.frames()):
        if j == 0:
            rt.reset(frame, dets[0], seq.references)
            continue
        rt.seen = ()
        out = rt.update(frame, dets[j])
        if not rt.seen:
            continue
        D, S, before, T = rt.seen
        for k, sets in enumerate(truth_sets(truth, j, K, steps)):
            if sets is None or k not in set(out.track_ids.tolist()):
                continue
            ref = sets if T is None else T @ sets
            order = np.argsort(-S[k], kind="stable")
            order = order[np.isfinite(S[k, order])]
            good = in_gate(ref, D[order] @ rt.offset[k])
            first = np.nonzero(good)[0]
            o = out.poses[np.nonzero(out.track_ids == k)[0][:1]]
            rows.append((good[0], in_gate(ref, before[k][None])[0], good.any(), first[0] if len(first) else -1,
                         in_gate(sets, o)[0]))
    return np.array(rows, dtype=float).reshape(-1, 5)


def diagnosis_table(a: np.ndarray) -> str:
    """The pick diagnosis (rows of :func:`diagnose_sequence`) as a Markdown table."""
    prev, wrong = a[:, 1] == 1, (a[:, 0] == 0) & (a[:, 2] == 1)
    lines = ["| pick diagnosis (present target-frames) | share |", "|---|---|",
             f"| pick in the gate | {a[:, 0].mean():.3f} |",
             f"| output (refined) in the gate | {a[:, 4].mean():.3f} |",
             f"| frame before's output in the gate | {prev.mean():.3f} |",
             f"| pick in the gate, frame before's output in it | {a[prev, 0].mean():.3f} |",
             f"| pick in the gate, frame before's output not | {a[~prev, 0].mean():.3f} |",
             f"| some scored detection in the gate | {a[:, 2].mean():.3f} |",
             f"| wrong pick with one in the gate: median (p75) rank of the first | "
             f"{np.median(a[wrong, 3]):.0f} ({np.percentile(a[wrong, 3], 75):.0f}) |" if wrong.any() else "| - | - |",
             f"| target-frames | {len(a)} |"]
    return "\n".join(lines)


def put_back(rt, frame, sets: np.ndarray, element: int, k: int) -> None:
    """Set target k's estimate in the hybrid runtime ``rt`` onto truth pose ``sets[element]`` (frame's camera)."""
    rt.estimate[k] = reference_from_camera(rt, frame.camera_pose) @ sets[element]
    rt.lost_for[k] = 0


def outside(sets, out: GraspGroup, i: int) -> bool:
    """Whether output i of ``out`` lies outside the gate of every truth pose in sets (S, 4, 4)."""
    cost, _, _ = set_distances([sets], out.translations[i : i + 1], out.rotation_matrices[i : i + 1])
    return not np.isfinite(cost[0, 0])


def runtimes(trk_cfg, rows: tuple) -> dict:
    """{row: a fresh runtime} for the rows that run a tracker (the pick ceilings need none)."""
    from tz_gnn.hybrid import HybridRuntime
    from tz_gnn.pick import PickRuntime
    from tz_gnn.settings import TrainConfig

    never_lost = trk_cfg.with_options({"pipeline": "pick", "pick.lost_threshold": -1e9})
    make = {
        "default": lambda: HybridRuntime(trk_cfg),
        "reacquire": lambda: HybridRuntime(trk_cfg),
        "refine_on_ceiling": lambda: oracle_runtime(trk_cfg),
        "align_only": lambda: HybridRuntime(trk_cfg.with_options({"hybrid.votes.min_inliers": 10**6,
                                                                   "hybrid.reacquire.detections": 0})),
        "votes_ceiling": lambda: oracle_votes_runtime(trk_cfg),
        "pick": lambda: PickRuntime(never_lost.with_options({"refine": False})),
        "pick_refined": lambda: PickRuntime(never_lost.with_options({"refine": True})),
        "refine_perfect": lambda: perfect_refiner_runtime(never_lost, TrainConfig().refine_gate),
    }
    return {r: make[r]() for r in rows if r in make}


def run_sequence(seq, dets: list, trk_cfg, steps: int, rows: tuple = ROWS) -> tuple[dict, dict]:
    """One sequence: {row: SequenceResult} of the rows asked for and the re-acquisition counts."""
    truth = seq.truth()
    refs = seq.references
    K = len(refs)
    ev = {r: SequenceEvaluator(truth, seq.name, steps) for r in rows}
    rts = runtimes(trk_cfg, rows)
    since = {}  # target -> frame it was last put back at
    runs, corrections = [], 0  # frames from a put-back to the next failure; put-backs
    cameras = []
    for j, frame in enumerate(seq.frames()):
        d = dets[j]
        cameras.append(np.asarray(frame.camera_pose, dtype=np.float64))
        if j == 0:
            for rt in rts.values():
                rt.reset(frame, d, refs)
            for e in ev.values():
                e.add(0, frame.points, refs, d.grasps)
            continue
        sets = truth_sets(truth, j, K, steps)
        for r in ("refine_on_ceiling", "refine_perfect"):
            if r in rts:
                rts[r].truth = sets
        if "votes_ceiling" in rts:
            rts["votes_ceiling"].motions = true_motions(rts["votes_ceiling"], truth, j, cameras)
        for r, rt in rts.items():
            if r != "reacquire":
                ev[r].add(j, frame.points, rt.update(frame, d), d.grasps)
        if "reacquire" in rts:
            corrections += _reacquire_step(rts["reacquire"], frame, d, sets, j, ev["reacquire"], since, runs)
        if "pick_ceiling" not in ev and "pick_ceiling_gated" not in ev:
            continue
        picks, gated = [], []
        for k, s in enumerate(sets):
            if s is None:
                continue
            i, inside, _ = nearest(s, d.grasps)
            if i >= 0:
                picks.append((k, i))
                if inside:
                    gated.append((k, i))
        for row, chosen in (("pick_ceiling", picks), ("pick_ceiling_gated", gated)):
            if row not in ev:
                continue
            g = d.grasps[np.array([i for _, i in chosen], dtype=int)]
            g = g.with_columns(track_ids=np.array([k for k, _ in chosen], dtype=int)) if len(chosen) else GraspGroup.empty()
            ev[row].add(j, frame.points, g, d.grasps)
    return {r: e.result() for r, e in ev.items()}, {"corrections": corrections, "runs": runs}


def _reacquire_step(reacq, frame, d, sets: list, j: int, ev, since: dict, runs: list) -> int:
    """One frame of the ``reacquire`` row: update, evaluate, put each present target whose output is
    outside the gate back on the truth (recording the frames since its last put-back). Returns the put-backs."""
    corrections = 0
    out = reacq.update(frame, d)
    ev.add(j, frame.points, out, d.grasps)
    for i, k in enumerate(out.track_ids):
        k = int(k)
        if sets[k] is None or not outside(sets[k], out, i):
            continue
        if k in since:
            runs.append(j - since[k])
        _, _, element = nearest(sets[k], out[np.array([i])])
        put_back(reacq, frame, sets[k], element, k)
        since[k] = j
        corrections += 1
    return corrections


def detections_for(cfg, dataset, split: str, seqs) -> dict:
    """{sequence name: [Detections per frame]} from the detection cache, computed and stored when missing."""
    from tracking_zoo.config import build
    from tracking_zoo.eval.detection_cache import DetectionCache
    from tracking_zoo.eval.runner import detector_call

    data_dir = dataset.prepare(split)
    cache = DetectionCache.for_split(cfg.detector, cfg.dataset, split, data_dir)
    detector, out = None, {}
    for seq in seqs:
        hit = cache.load(seq.name, seq.num_frames)
        if hit is None:
            detector = detector or build("detector", cfg.detector)
            truth = seq.truth() if getattr(detector, "reads_truth", False) else None  # the oracle's public detections
            dets, ms = [], []
            for j, f in enumerate(seq.frames()):
                t0 = time.perf_counter()
                dets.append(detector_call(detector, truth, j)(f))
                ms.append(1e3 * (time.perf_counter() - t0))
            cache.save(seq.name, dets, ms)
            hit = (dets, ms)
        out[seq.name] = hit[0]
    return out


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line; ``key=value`` overrides may also follow ``--rows`` (they are not rows)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/table1.yaml")
    ap.add_argument("--splits", nargs="*", default=None, help="default: the experiment's splits")
    ap.add_argument("--sequences", type=int, default=None, help="the first N sequences of each split (default: all)")
    ap.add_argument("--rows", nargs="*", default=list(ROWS), help=f"the measurements to run, of {', '.join(ROWS)} (default: all)")
    ap.add_argument("--pick-diagnosis", action="store_true",
                    help="instead of the rows: where the pick pipeline's picks go wrong (never lost, refined as configured)")
    ap.add_argument("--out", default=None, help="write the figures as JSON here")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args(argv)
    args.overrides = args.overrides + [r for r in args.rows if "=" in r]
    args.rows = [r for r in args.rows if "=" not in r]
    unknown = [r for r in args.rows if r not in ROWS]
    if unknown:
        ap.error(f"argument --rows: invalid choice: {', '.join(map(repr, unknown))} (choose from {', '.join(ROWS)})")
    return args


def main() -> None:
    args = parse_args()
    from tracking_zoo.config import build, compose, plugin_config

    from tracking_zoo.eval.settings import EvalConfig

    cfg = compose(args.config, args.overrides)
    splits = args.splits or list(cfg.splits)
    if args.sequences:  # generate only the sequences used
        cfg = compose(args.config, args.overrides + [f"dataset.splits.{s}.sequences={args.sequences}" for s in splits])
    steps = EvalConfig().revolution_steps
    trk_cfg = plugin_config("tracker", cfg.tracker)[1]
    dataset = build("dataset", cfg.dataset)
    report = {"config": args.config, "overrides": args.overrides, "sequences": args.sequences, "splits": {}}
    for split in splits:
        t0 = time.time()
        dataset.prepare(split)
        seqs = dataset.sequences(split)[: args.sequences]
        dets = detections_for(cfg, dataset, split, seqs)
        if args.pick_diagnosis:
            a = np.concatenate([diagnose_sequence(seq, dets[seq.name], trk_cfg, steps) for seq in seqs])
            print(f"{split}, {len(seqs)} sequences, {(time.time() - t0) / 60:.1f} min")
            print(diagnosis_table(a), flush=True)
            continue
        rows_asked = tuple(r for r in ROWS if r in args.rows)
        results = {r: [] for r in rows_asked}
        runs, corr, failed = [], 0, 0
        for seq in seqs:
            res, re = run_sequence(seq, dets[seq.name], trk_cfg, steps, rows_asked)
            for r in rows_asked:
                results[r].append(res[r])
            runs += re["runs"]
            corr += re["corrections"]
            print(f"{split}/{seq.name}: " + ", ".join(f"{r} {res[r].mgta:.3f}" for r in rows_asked), flush=True)
        rows = {}
        for r in rows_asked:
            s = summarize_split(results[r], 200, 0)
            rows[r] = {k: s[k] for k in ("mgta", "rot_err_deg", "trans_err_cm", "coverage", "detector_recall")}
        if "reacquire" in rows_asked:
            rows["reacquisition"] = {"corrections": corr, "failed_again": len(runs),
                                 "median_frames_to_next_failure": float(np.median(runs)) if runs else None,
                                 "mean_frames_to_next_failure": float(np.mean(runs)) if runs else None}
        rows["sequences"] = len(seqs)
        rows["minutes"] = round((time.time() - t0) / 60, 1)
        report["splits"][split] = rows
        print(json.dumps({split: rows}), flush=True)
        if args.out:
            Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
    if report["splits"]:
        print(table(report))


def table(report: dict) -> str:
    """The report as a Markdown table: a row per measurement run (MGTA with the mean rotation error),
    the detector recall and, with ``reacquire``, its counts; a column per split."""
    splits = list(report["splits"])
    first = report["splits"][splits[0]]
    run = [r for r in ROWS if r in first]
    lines = ["| | " + " | ".join(f"{s} ({report['splits'][s]['sequences']} seq.)" for s in splits) + " |",
             "|---|" + "---|" * len(splits)]
    for r in run:
        cells = [f"{report['splits'][s][r]['mgta']:.3f} ({report['splits'][s][r]['rot_err_deg']:.1f} deg)" for s in splits]
        lines.append(f"| {LABELS[r]} | " + " | ".join(cells) + " |")
    lines.append("| detector recall | " + " | ".join(f"{report['splits'][s][run[0]]['detector_recall']:.2f}"
                                                   for s in splits) + " |")
    if "reacquisition" in first:
        cells = []
        for s in splits:
            q = report["splits"][s]["reacquisition"]
            med, mean = q["median_frames_to_next_failure"], q["mean_frames_to_next_failure"]
            cells.append(f"{q['corrections']} / {q['failed_again']} / "
                         + ("-" if med is None else f"{med:.0f} ({mean:.1f})"))
        lines.append("| reacquire: put back / failed again / median (mean) frames until it did | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
