"""Re-score a run's ``outputs.npz`` with numpy and scipy only (no tracking_zoo import).

    python tests/eval/rescore_outputs.py RUN_FOLDER/outputs.npz

Prints, per split, the strict MGTA and errors and the published MGTA and errors,
computed from the file alone as docs/data-format.md and docs/evaluation.md
describe them. The export test checks these against the run's summary.json.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy.optimize import linear_sum_assignment

GATE_T, GATE_R = 0.03, np.deg2rad(30.0)  # strict
PUB_T, PUB_R = 0.10, np.deg2rad(30.0)  # published


def _angle(tr):
    return np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0))


def pose(g):
    """(N, 17) grasp rows -> (N, 4, 4) poses."""
    T = np.tile(np.eye(4), (len(g), 1, 1))
    T[:, :3, :3] = g[:, 4:13].reshape(-1, 3, 3)
    T[:, :3, 3] = g[:, 13:16]
    return T


def strict_distance(truth_set, out_pose):
    """Cost (inf when inadmissible), dt, dR of one output to one truth set (S, 4, 4), flip-symmetric."""
    dt = np.linalg.norm(truth_set[:, :3, 3] - out_pose[:3, 3], axis=-1)
    M = np.einsum("sji,jk->sik", truth_set[:, :3, :3], out_pose[:3, :3])
    dR = _angle(np.maximum(np.trace(M, axis1=1, axis2=2), M[:, 0, 0] - M[:, 1, 1] - M[:, 2, 2]))
    c = dt / GATE_T + dR / GATE_R
    b = int(np.argmin(c))
    ok = (dt <= GATE_T) & (dR <= GATE_R)
    return (c[ok].min() if ok.any() else np.inf), dt[b], dR[b]


def strict_sequence(frames, K):
    """frames: per frame (present ids, {id: truth set}, out ids, out poses). Returns errors, num_gt, mean dt, mean dR."""
    last = {k: k for k in range(K)}  # frame 0 fixes target k <-> output k
    errors = gt = 0
    dts, dRs = [], []
    for ids, sets, oids, opos in frames[1:]:
        keep = [i for i, o in enumerate(oids) if o in sets]  # outputs of absent targets: don't-care
        oids, opos = [oids[i] for i in keep], [opos[i] for i in keep]
        cost = np.full((len(ids), len(oids)), np.inf)
        for a, k in enumerate(ids):
            for b, o in enumerate(oids):
                cost[a, b], dt, dR = strict_distance(sets[k], opos[b])
                if o == k:
                    dts.append(dt)
                    dRs.append(dR)
        mo, mh = set(), set()
        for a, k in enumerate(ids):  # keep still-admissible previous pairs
            if last[k] in oids and np.isfinite(cost[a, oids.index(last[k])]):
                mo.add(a)
                mh.add(oids.index(last[k]))
        rest = [(a, b) for a in range(len(ids)) for b in range(len(oids)) if a not in mo and b not in mh]
        switches = 0
        if rest:
            sub = cost.copy()
            sub[list(mo), :] = np.inf
            sub[:, list(mh)] = np.inf
            ok = np.isfinite(sub)
            if ok.any():
                big = (sub[ok].max() + 1.0) * (2 * min(sub.shape) + 1)
                for a, b in zip(*linear_sum_assignment(np.where(ok, sub, big))):
                    if ok[a, b]:
                        switches += last[ids[a]] != oids[b]
                        last[ids[a]] = oids[b]
                        mo.add(a)
                        mh.add(b)
        errors += (len(ids) - len(mo)) + (len(oids) - len(mh)) + switches
        gt += len(ids)
    mean = lambda v: float(np.mean(v)) if v else float("nan")  # noqa: E731
    return errors, gt, mean(dts) * 100, np.degrees(mean(dRs))


def published_sequence(frames, K):
    """frames: per frame (ids with a pose, their poses, out ids, out poses). Returns MOTA, mean dt (cm), mean dR (deg)."""
    tp = fp = fn = idsw = 0
    last, prev = np.full(K, -1), np.full(K, -1)
    fdt, fdR = [], []
    for ids, gpos, oids, opos in frames:
        if len(ids) and len(oids):
            dt = np.linalg.norm(gpos[:, None, :3, 3] - opos[None, :, :3, 3], axis=-1)
            tr = np.einsum("gij,hij->gh", gpos[:, :3, :3], opos[:, :3, :3])
            sim = (dt <= PUB_T) & (np.arccos((np.clip(tr, 1, 3) - 1) / 2) <= PUB_R)
            score = np.where(sim, 1.0 + 1000.0 * (oids[None] == prev[ids][:, None]), 0.0)
            r, c = linear_sum_assignment(-score)
            r, c = r[score[r, c] > 0], c[score[r, c] > 0]
            idsw += int(np.sum((last[ids[r]] >= 0) & (last[ids[r]] != oids[c])))
            last[ids[r]] = oids[c]
            prev[:] = -1
            prev[ids[r]] = oids[c]
            tp += len(r)
            fn += len(ids) - len(r)
            fp += len(oids) - len(r)
            both = [(a, list(oids).index(k)) for a, k in enumerate(ids) if k in oids]
            if both:
                a, b = map(list, zip(*both))
                fdt.append(np.linalg.norm(gpos[a, :3, 3] - opos[b, :3, 3], axis=-1).mean())
                M = np.einsum("nji,njk->nik", gpos[a, :3, :3], opos[b, :3, :3])
                fdR.append(np.degrees(_angle(np.trace(M, axis1=1, axis2=2))).mean())
        else:
            fn, fp = fn + len(ids), fp + len(oids)
    mota = (tp - fp - idsw) / max(1, tp + fn) if tp + fn else 0.0
    return mota, (np.mean(fdt) * 100 if fdt else np.nan), (np.mean(fdR) if fdR else np.nan)


def rescore(path) -> dict:
    """{split: {mgta, trans_err_cm, rot_err_deg, mgta_published, trans_err_cm_published, rot_err_deg_published}}."""
    z = np.load(path)
    sets: dict[int, list] = {}
    for row, p in zip(z["truth_set_row"], z["truth_set_pose"]):
        sets.setdefault(int(row), []).append(p)
    per_split: dict[str, list] = {}
    for s, (split, K, T) in enumerate(zip(z["sequence_split"], z["sequence_targets"], z["sequence_frames"])):
        strict, pub = [], []
        for j in range(T):
            o = np.nonzero((z["output_sequence"] == s) & (z["output_frame"] == j))[0]
            t = np.nonzero((z["truth_sequence"] == s) & (z["truth_frame"] == j))[0]
            oids, opos = z["output_track_id"][o], pose(z["output_grasp"][o])
            present = t[z["truth_present"][t] & z["truth_has_pose"][t]]
            strict.append(([int(k) for k in z["truth_target"][present]],
                           {int(z["truth_target"][r]): np.stack(sets[int(r)]) for r in present},
                           [int(k) for k in oids], list(opos)))
            posed = t[z["truth_has_pose"][t]]
            pub.append((z["truth_target"][posed], pose(z["truth_grasp"][posed]), oids, opos))
        per_split.setdefault(str(split), []).append((strict_sequence(strict, int(K)), published_sequence(pub, int(K))))
    out = {}
    for split, seqs in per_split.items():
        errors = sum(a[0] for a, _ in seqs)
        gt = sum(a[1] for a, _ in seqs)
        out[split] = {
            "mgta": 1 - errors / gt,
            "trans_err_cm": float(np.nanmean([a[2] for a, _ in seqs])),
            "rot_err_deg": float(np.nanmean([a[3] for a, _ in seqs])),
            "mgta_published": float(np.mean([b[0] for _, b in seqs])),
            "trans_err_cm_published": float(np.nanmean([b[1] for _, b in seqs])),
            "rot_err_deg_published": float(np.nanmean([b[2] for _, b in seqs])),
        }
    return out


if __name__ == "__main__":
    print(json.dumps(rescore(sys.argv[1]), indent=1))
