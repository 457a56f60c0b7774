"""How well the gnn tracker's correspondences survive a gap: match accuracy against the frame gap.

    python research/scripts/bench_gnn_gaps.py [--split val] [--sequences 6] [--gaps 1,3,10,20,39] [key=value ...]

The overrides go to ``configs/experiment/quickstart.yaml`` (for instance ``tracker.pose_code=false``
or ``tracker.checkpoint=...``). For each gap g, the reference frame's context detections (those
the tracker would use, on an object) are matched to frame g's detections by the network's
correspondence scores; a match is right when the matched detection's centre lies within 3 cm of
where the object's true motion took the reference detection's centre. Prints, per gap, the share
of right best matches and the median true displacement. Ground truth is read here only to score.
"""

from __future__ import annotations

import argparse

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", default="val")
    ap.add_argument("--sequences", type=int, default=6)
    ap.add_argument("--gaps", default="1,3,10,20,39")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()

    import torch

    from tracking_zoo.config import build, compose
    from tracking_zoo.eval.detection_cache import DetectionCache
    from tracking_zoo.eval.metrics import object_under

    cfg = compose("configs/experiment/quickstart.yaml", [f"splits=[{args.split}]", "tracker.name=gnn"] + args.overrides)
    dataset = build("dataset", cfg.dataset)
    data_dir = dataset.prepare(args.split)
    cache = DetectionCache.for_split(cfg.detector, cfg.dataset, args.split, data_dir)
    detector = None
    rt = build("tracker", cfg.tracker)._rt
    gaps = [int(g) for g in args.gaps.split(",")]
    right: dict[int, list[float]] = {g: [] for g in gaps}
    moved: dict[int, list[float]] = {g: [] for g in gaps}
    for seq in dataset.sequences(args.split)[: args.sequences]:
        frames, truth = list(seq.frames()), seq.truth()
        hit = cache.load(seq.name, seq.num_frames)
        if hit is None:
            detector = detector or build("detector", cfg.detector)
            dets = [detector.detect(f) if f.index in [0] + gaps else None for f in frames]
        else:
            dets = hit[0]
        f0, t0 = frames[0], truth.frames[0]
        rt.reset(f0, dets[0], seq.references)
        # the context the tracker keeps (its reference side is the targets, then these)
        ref = dets[0].grasps[np.nonzero(~rt._from_below(f0, dets[0].grasps))[0]][: rt.cfg.context_grasps]
        ref_feats = rt.ref[:, len(seq.references):]
        under = object_under(f0.points, t0.point_object_ids, ref)
        pose0 = {int(i): p for i, p in zip(t0.object_ids, t0.object_poses)}
        for g in gaps:
            if g >= len(frames):
                continue
            fr, tg = frames[g], truth.frames[g]
            det = dets[g].grasps[np.nonzero(~rt._from_below(fr, dets[g].grasps))[0]]
            T = rt._to_reference_camera(fr)  # frame g's camera -> the reference camera (None: the same)
            T = np.eye(4) if T is None else T
            det = det.transform(T)
            with torch.inference_mode():
                enc, crop = rt._clouds(fr, T)
                fd = rt._feats(rt.net.features.encode(enc[..., :3], enc[..., 3:]), crop, det)
                best = rt.net.match(ref_feats, fd)[0].argmax(-1).cpu().numpy()
            poseg = {int(i): p for i, p in zip(tg.object_ids, tg.object_poses)}
            for r, c in enumerate(best):
                o = int(under[r])
                if o <= 0 or o not in poseg:
                    continue
                motion = T @ poseg[o] @ np.linalg.inv(pose0[o])  # reference camera -> reference camera
                truth_t = motion[:3, :3] @ ref.translations[r] + motion[:3, 3]
                right[g].append(float(np.linalg.norm(det.translations[c] - truth_t) <= 0.03))
                moved[g].append(float(np.linalg.norm(truth_t - ref.translations[r])))
    print(f"{args.split}, {args.sequences} sequences, overrides: {' '.join(args.overrides) or '-'}")
    print("gap  matches  right<=3cm  median displacement (cm)")
    for g in gaps:
        if right[g]:
            print(f"{g:>3}  {len(right[g]):>7}  {np.mean(right[g]):>10.2f}  {np.median(moved[g]) * 100:>6.1f}")


if __name__ == "__main__":
    main()
