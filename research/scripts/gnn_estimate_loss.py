"""Where and why the hybrid's estimate leaves its target (the pick placed at it, ``tracker.pick.place=hybrid``).

    python research/scripts/gnn_estimate_loss.py [--config configs/experiment/table1_public.yaml]
        [--split seen] [--sequences 4] [--out rows.npz] [key=value ...]

Runs the pick pipeline as the overrides have it (``place=hybrid`` expected: each target placed at the
hybrid's estimate, the follow step's votes then ICP of its reference neighbourhood) and records, per
present target-frame, what each stage of the estimate did against the truth (the gate: 3 cm / 30 deg
of an equivalent truth pose), plus probes that do not feed back into the run: ICP of the same
neighbourhood started at the truth, at the last estimate, at the last estimate carried on by the
last motion (constant velocity) and at each of the 8 best-scoring follow detections (both gripper
flips), each with its fit (share of its points within 5 mm of the cloud), and the estimate's and the truth
pose's colour fit (of those points, the share whose nearest cloud point lies within COLOUR_TOL in RGB).
It prints the shares and, for each target's first loss of the gate, the stage that lost it.

Ground truth is read here, by the analysis only: the runtime's own state is never set from it.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from gnn_ceilings import detections_for, in_gate, reference_from_camera, truth_sets
from tracking_zoo.geometry import grasp_rotation_distance

FIELDS = ("seq", "frame", "target", "prev_in", "votes", "voted_in", "start_in", "icp_in", "taken", "est_in", "fit",
          "out_in", "truth_icp_in", "truth_fit", "truth_icp_fit", "prev_icp_in", "prev_icp_fit", "cv_in", "cv_fit",
          "cv_start_in", "re_fit", "re_in", "re_any_in", "truth0_in", "truth_icp_cm", "truth_icp_deg", "move_cm",
          "move_deg", "est_cm", "est_deg", "visible", "own_share", "colour_fit", "truth_colour_fit")
FIT_CHECK = 0.005  # m; a fit is the share of the aligned neighbourhood this near the cloud (pick.py's)
COLOUR_TOL = 0.3  # a colour fit counts the points this near in RGB too (pick.place_colour_tol's default)


def probe_runtime(cfg):
    """The pick pipeline as ``cfg`` has it (never lost) that keeps, per update, each target's stages
    (``stages``) and runs the truth / last-estimate / constant-velocity ICP probes (``motions``: each
    present target's true neighbourhood motion since the reference frame, set before each update)."""
    from tz_gnn.pick import PickRuntime

    class Probed(PickRuntime):
        motions: dict = {}
        stages: dict = {}

        def start(self, frame):
            super().start(frame)
            self.before = list(self.estimate)  # each target's estimate a frame earlier (constant velocity)

        def _hybrid_estimates(self, view, det):
            K, v = len(self.targets), self.cfg.hybrid.votes
            prev = [e.copy() for e in self.estimate]
            vm = self._voted_motions(det, self.local)
            voted = {k: T @ prev[k] for k, (T, n) in vm.items() if n >= v.min_inliers}
            out = super()._hybrid_estimates(view, det)
            al = self.reference_aligner(view.frame)
            inv_ref = np.linalg.inv(self.ref_poses[:K])
            pts = view.points
            ks = np.arange(K)
            cv = np.stack([prev[k] @ np.linalg.inv(self.before[k]) @ prev[k] for k in ks])
            probes = {}
            for name, starts in (("prev", np.stack(prev)), ("cv", cv)):
                a = al.align(pts, ks, starts @ inv_ref)
                probes[name] = (a.T @ self.ref_poses[:K], al.check(pts, ks, a.T, FIT_CHECK), starts)
            probes["re"] = self._reacquire_probe(view, det, al)
            tk = np.array(sorted(self.motions), dtype=int)
            if len(tk):
                M = np.stack([self.motions[k] for k in tk])
                a = al.align(pts, tk, M)
                probes["truth"] = (dict(zip(tk, a.T @ self.ref_poses[tk])), dict(zip(tk, al.check(pts, tk, a.T, FIT_CHECK))),
                                   dict(zip(tk, al.check(pts, tk, M, FIT_CHECK))))
            est = [k for k in ks if k in out]
            probes["colour"] = dict(zip(est, al.check(pts, np.array(est, dtype=int), np.stack(
                [out[k][0] for k in est]) @ inv_ref[est], FIT_CHECK, colors=view.frame.colors, colour_tol=COLOUR_TOL)
            )) if est else {}
            if len(tk):
                probes["truth_colour"] = dict(zip(tk, al.check(pts, tk, M, FIT_CHECK, colors=view.frame.colors,
                                                               colour_tol=COLOUR_TOL)))
            self.stages = {"prev": prev, "votes": {k: n for k, (T, n) in vm.items()}, "voted": voted, "out": out,
                           "probes": probes}
            self.before = prev
            return out

        def _reacquire_probe(self, view, det, al, n: int = 8) -> dict:
            """{target: (fits (2n,), poses (2n, 4, 4))} of ICP from its n best-scoring follow detections,
            both gripper flips (a re-acquisition probe; nothing feeds back)."""
            from tracking_zoo.geometry import flip_grasp_rotation, make_pose

            out = {}
            for k, entry in enumerate(self.local):
                if entry is None:
                    continue
                _, cols, _, sc = entry
                top = np.argsort(-sc, kind="stable")[:n]
                G = det[cols[top]].poses
                starts = np.concatenate([G, make_pose(flip_grasp_rotation(G[:, :3, :3]), G[:, :3, 3])])
                ks = np.full(len(starts), k)
                a = al.align(view.points, ks, starts @ np.linalg.inv(self.ref_poses[k]))
                fit = al.check(view.points, ks, a.T, FIT_CHECK)
                out[k] = (fit, a.T @ self.ref_poses[k])
            return out

    return Probed(cfg.with_options({"pipeline": "pick", "pick.lost_threshold": -1e9}))


def own_shares(seq, rt) -> np.ndarray:
    """Per target (K,): the share of its reference neighbourhood's points (reference frame, table off,
    not voxelised) on its own object."""
    frame = next(iter(seq.frames()))
    tr = seq.truth().frames[0]
    al = rt.reference_aligner(frame)
    pts, ids = np.asarray(frame.points, float), tr.point_object_ids
    if al.plane is not None:
        n, d, tol = al.plane
        off = np.abs(pts @ n + d) > tol
        pts, ids = pts[off], ids[off]
    out = []
    for k in range(len(rt.targets)):
        near = np.linalg.norm(pts - rt.targets.translations[k], axis=1) <= rt.cfg.inputs.neighbourhood_radius
        oid = int(tr.targets.object_ids[k])
        out.append(float((ids[near] == oid).mean()) if near.any() else np.nan)
    return np.array(out)


def probe_sequence(seq, dets: list, trk_cfg, steps: int, index: int) -> np.ndarray:
    """Rows (F, len(FIELDS)) of one sequence's present target-frames."""
    truth, K = seq.truth(), len(seq.references)
    rt, rows, cams = probe_runtime(trk_cfg), [], []
    objs = truth.frames[0].targets.object_ids[:K]
    share = None

    def obj_in_ref(i: int, oid: int) -> np.ndarray:
        return reference_from_camera(rt, cams[i]) @ truth.frames[i].pose_of(int(oid))

    def err(ref: np.ndarray, P) -> tuple[float, float]:
        if P is None:
            return np.nan, np.nan
        i = np.argmin(np.linalg.norm(ref[:, :3, 3] - P[:3, 3], axis=1))
        return 100 * np.linalg.norm(ref[i, :3, 3] - P[:3, 3]), np.degrees(float(grasp_rotation_distance(ref[i, :3, :3], P[:3, :3])))

    def reacq(ref: np.ndarray, entry) -> tuple[float, float, float]:
        if entry is None:
            return np.nan, np.nan, np.nan
        fit, P = entry
        ins = in_gate(ref, P)
        b = int(np.argmax(fit))
        return float(fit[b]), float(ins[b]), float(ins.any())

    for j, frame in enumerate(seq.frames()):
        cams.append(np.asarray(frame.camera_pose, dtype=np.float64))
        if j == 0:
            rt.reset(frame, dets[0], seq.references)
            share = own_shares(seq, rt)
            continue
        sets = truth_sets(truth, j, K, steps)
        present = [k for k in range(K) if sets[k] is not None]
        rt.motions = {k: obj_in_ref(j, objs[k]) @ np.linalg.inv(obj_in_ref(0, objs[k])) for k in present}
        rt.stages = {}
        out = rt.update(frame, dets[j])
        st = rt.stages
        if not st:
            continue
        T = reference_from_camera(rt, frame.camera_pose)
        pid = truth.frames[j].point_object_ids
        pr = st["probes"]
        for k in present:
            ref = T @ sets[k]

            def gate(P) -> float:
                return float(in_gate(ref, np.asarray(P)[None])[0]) if P is not None else np.nan

            est = st["out"].get(k, (None, None))
            E = rt.estimate[k]  # where the next frame starts (the estimate, else the output)
            start = st["voted"].get(k, st["prev"][k])
            icp_in = gate(est[0]) if est[0] is not None else np.nan
            o = out.poses[out.track_ids == k]
            mv = obj_in_ref(j, objs[k]) @ np.linalg.inv(obj_in_ref(j - 1, objs[k]))
            tr_T, tr_fit, tr_fit0 = pr.get("truth", ({}, {}, {}))
            rows.append((index, j, k, gate(st["prev"][k]), st["votes"].get(k, 0), gate(st["voted"].get(k)), gate(start),
                         icp_in, float(est[1] is not None), gate(E), np.nan if est[1] is None else est[1],
                         float(in_gate(sets[k], o[:1])[0]) if len(o) else np.nan, gate(tr_T.get(k)), tr_fit0.get(k, np.nan), tr_fit.get(k, np.nan),
                         gate(pr["prev"][0][k]), pr["prev"][1][k], gate(pr["cv"][0][k]), pr["cv"][1][k], gate(pr["cv"][2][k]), *reacq(ref, pr["re"].get(k)),
                         gate(rt.motions[k] @ rt.ref_poses[k]), *err(ref, tr_T.get(k)),
                         100 * np.linalg.norm(mv[:3, 3]),
                         np.degrees(np.arccos(np.clip((np.trace(mv[:3, :3]) - 1) / 2, -1, 1))),
                         *err(ref, E),
                         float((pid == int(objs[k])).sum()), share[k], pr["colour"].get(k, np.nan),
                         pr.get("truth_colour", {}).get(k, np.nan)))
    return np.array(rows, dtype=float).reshape(-1, len(FIELDS))


def report(a: np.ndarray) -> str:
    """The shares of the rows (:data:`FIELDS`) and the first losses' causes, as Markdown."""
    c = {f: a[:, i] for i, f in enumerate(FIELDS)}
    lines = ["| present target-frames | share |", "|---|---|"]

    def add(label, mask, of=None):
        of = np.ones(len(a), bool) if of is None else of
        lines.append(f"| {label} | {np.nanmean(mask[of]) if of.any() else float('nan'):.3f} (of {int(of.sum())}) |")

    add("estimate in the gate", c["est_in"] == 1)
    add("output in the gate", c["out_in"] == 1)
    pin = c["prev_in"] == 1
    add("estimate in the gate, last estimate in it", c["est_in"] == 1, pin)
    add("estimate in the gate, last estimate not (comes back)", c["est_in"] == 1, ~pin)
    add("enough votes", c["voted_in"] >= 0, pin)
    add("voted pose in the gate (last in, voted)", c["voted_in"] == 1, pin & (c["voted_in"] >= 0))
    add("ICP start in the gate, ICP result in it (last in)", c["icp_in"] == 1, pin & (c["start_in"] == 1) & (c["icp_in"] >= 0))
    add("ICP from the truth in the gate", c["truth_icp_in"] == 1)
    add("ICP from the truth in the gate (last estimate out)", c["truth_icp_in"] == 1, ~pin)
    add("ICP from the last estimate in the gate (last out)", c["prev_icp_in"] == 1, ~pin)
    add("ICP from constant velocity in the gate (last in)", c["cv_in"] == 1, pin)
    add("truth pose's fit >= 0.5 (neighbourhood visible)", c["truth_fit"] >= 0.5)
    lines.append(f"| median true motion a frame: cm / deg | {np.median(c['move_cm']):.2f} / {np.median(c['move_deg']):.1f} |")
    lines.append(f"| median own-object share of the neighbourhood | {np.nanmedian(c['own_share']):.2f} |")
    # first loss per (sequence, target): last estimate in, estimate out
    loss = pin & (c["est_in"] == 0)
    firsts = []
    for s, k in {(int(x), int(y)) for x, y in zip(c["seq"][loss], c["target"][loss])}:
        i = np.nonzero(loss & (c["seq"] == s) & (c["target"] == k))[0][0]
        firsts.append(i)
    firsts = np.array(sorted(firsts), dtype=int)
    lines += ["", "| first loss of the gate (per target) | count |", "|---|---|"]

    def cause(i: int) -> str:
        if c["visible"][i] < 50 or c["truth_fit"][i] < 0.3:
            view = "the neighbourhood mostly unseen (truth fit < 0.3)"
        else:
            view = None
        if c["voted_in"][i] == 0:
            what = "votes moved it out"
        elif c["voted_in"][i] == 1 and c["icp_in"][i] == 0:
            what = "votes right, ICP moved it out" + (" (ICP from the truth also out)" if c["truth_icp_in"][i] == 0 else "")
        elif np.isnan(c["voted_in"][i]) and c["taken"][i] == 1:
            what = "no votes, ICP from the last estimate out" + (" (from the truth also out)" if c["truth_icp_in"][i] == 0 else "")
        elif np.isnan(c["voted_in"][i]):
            what = "no votes, ICP not taken: left behind"
        else:
            what = "other"
        return what + ("; " + view if view else "")

    from collections import Counter

    for what, n in Counter(cause(i) for i in firsts).most_common():
        lines.append(f"| {what} | {n} |")
    if len(firsts):
        lines.append(f"| first losses: median frame; true motion there cm / deg (median over all) | "
                     f"{np.median(c['frame'][firsts]):.0f}; {np.median(c['move_cm'][firsts]):.2f} / "
                     f"{np.median(c['move_deg'][firsts]):.1f} ({np.median(c['move_cm']):.2f} / {np.median(c['move_deg']):.1f}) |")
        lines.append(f"| first losses: ICP from constant velocity in the gate | {np.nanmean(c['cv_in'][firsts] == 1):.2f} |")
        lines.append(f"| first losses: ICP from the truth in the gate | {np.nanmean(c['truth_icp_in'][firsts] == 1):.2f} |")
        lines.append(f"| first losses: median truth fit / estimate fit | {np.nanmedian(c['truth_fit'][firsts]):.2f} / "
                     f"{np.nanmedian(c['fit'][firsts]):.2f} |")
        lost = (c["est_in"] == 0) & np.isfinite(c["fit"]) & np.isfinite(c["truth_fit"])
        lines.append(f"| estimate out of the gate: it fits better than the truth pose, shape / colour | "
                     f"{np.mean(c['fit'][lost] > c['truth_fit'][lost]):.2f} / "
                     f"{np.mean(c['colour_fit'][lost] > c['truth_colour_fit'][lost]):.2f} |")
        lines.append(f"| targets lost at least once / targets | {len(firsts)} / "
                     f"{len({(int(x), int(y)) for x, y in zip(c['seq'], c['target'])})} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/table1_public.yaml")
    ap.add_argument("--split", default="seen")
    ap.add_argument("--sequences", type=int, default=4)
    ap.add_argument("--out", default=None, help="write the rows here (.npz, with the field names)")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from tracking_zoo.config import build, compose, plugin_config
    from tracking_zoo.eval.settings import EvalConfig

    cfg = compose(args.config, args.overrides + [f"dataset.splits.{args.split}.sequences={args.sequences}"])
    trk_cfg = plugin_config("tracker", cfg.tracker)[1]
    dataset = build("dataset", cfg.dataset)
    t0 = time.time()
    dataset.prepare(args.split)
    seqs = dataset.sequences(args.split)[: args.sequences]
    dets = detections_for(cfg, dataset, args.split, seqs)
    steps = EvalConfig().revolution_steps
    parts = []
    for i, seq in enumerate(seqs):
        parts.append(probe_sequence(seq, dets[seq.name], trk_cfg, steps, i))
        p = parts[-1]
        print(f"{seq.name}: estimate in the gate {np.mean(p[:, FIELDS.index('est_in')] == 1):.3f}, "
              f"output {np.nanmean(p[:, FIELDS.index('out_in')] == 1):.3f}", flush=True)
    a = np.concatenate(parts)
    if args.out:
        np.savez(args.out, rows=a, fields=np.array(FIELDS))
    print(f"{args.split}, {len(seqs)} sequences, {(time.time() - t0) / 60:.1f} min")
    print(report(a))


if __name__ == "__main__":
    sys.exit(main())
