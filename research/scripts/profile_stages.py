"""Where a learned plugin's frame goes: py-spy samples of detect (or the tracker's update), by stage.

    python research/scripts/profile_stages.py contact_graspnet|graspnet|gnn [--threads 1] [--frames 6]
        [--num-grasps 1024] [--rate 200] [key=value ...]

Runs itself under ``py-spy record --format raw`` (pip package py-spy) on the quickstart split's first
sequence: for a detector, ``detect`` on each frame (one untimed call first); for ``gnn``, antipodal
detections at M are computed first, then ``reset`` and ``update`` on each frame (only update is
counted). key=value overrides go to the profiled plugin's block (e.g. ``pipeline=pick``). Only
samples taken inside the profiled loop count. Each sample goes to the stage of the innermost frame
of this repository's code on its stack (the stage rules below; library frames such as torch's
Module.__call__ are skipped past, so a matmul counts for the layer that called it); samples with no
such frame count as ``other``. Prints the share of each stage, the top unassigned functions, the
wall ms per frame and the load average.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

SAMPLING = "sampling"
GROUPING = "grouping (neighbour search, gather)"
NETWORK = "network (MLPs, heads)"
ICP = "ICP (align.py)"


def _fn(*names: str) -> str:
    """A regex for py-spy's function names (qualified: ``Class.method``, ``f.<locals>.g``) of ``names``."""
    return r"(^|\.)(" + "|".join(names) + r")(\.|$)"


def rules() -> list[tuple[str, str, str]]:
    """The stage rules (file suffix, function-name regex, stage), checked in order; the first match wins."""
    return [
        # contact_graspnet
        ("tz_contact_graspnet/model.py", _fn("farthest_points"), SAMPLING),
        ("tz_contact_graspnet/model.py", _fn("ball_groups", "first_pairs_kdtree", "pairs_dense", "interpolation", "neighbourhoods"), GROUPING),
        ("tz_contact_graspnet/onnx_backend.py", r"", NETWORK),
        ("tz_contact_graspnet/model.py", r"", NETWORK),
        ("tz_contact_graspnet/convert.py", r"", "decoding (to the graspnet layout)"),
        ("tracking_zoo/live/camera.py", r"", "table plane fit"),
        ("tz_contact_graspnet/detector.py", r"", "detect's own lines (shuffle, sort, copies)"),
        # graspnet
        ("tracking_zoo/pointnet/ops.py", r"^(furthest_point_sample|_fps)", SAMPLING),
        ("tracking_zoo/pointnet/ops.py", r"^(ball_query|cylinder_query|three_nn|_ball_lists|_?first_k|_flatten|"
         r"index_points|grouping_operation|gather_operation)", GROUPING),
        ("tracking_zoo/pointnet/", r"", NETWORK),
        ("tz_graspnet/model.py", r"", NETWORK),
        ("tz_graspnet/onnx_backend.py", r"", NETWORK),
        ("tz_graspnet/decode.py", r"", "decoding"),
        ("tz_graspnet/views.py", r"", "decoding"),
        ("tz_graspnet/collision.py", r"", "collision filter"),
        ("tracking_zoo/geometry.py", _fn("nms_indices"), "NMS"),
        ("tz_graspnet/detector.py", _fn("sample_indices"), SAMPLING),
        ("tz_graspnet/detector.py", r"", "detect's own lines (sort, copies)"),
        # gnn
        ("tz_gnn/encoder.py", _fn("farthest_point_sample"), SAMPLING),
        ("tz_gnn/encoder.py", _fn("gather", "knn", "knn_in_radius", "interpolate"), GROUPING),
        ("tz_gnn/features.py", _fn("cylinder_crop"), GROUPING),
        ("tz_gnn/encoder.py", r"", "network: point encoder"),
        ("tz_gnn/features.py", r"", "network: grasp features"),
        ("tz_gnn/attention.py", r"", "network: attention and matching"),
        ("tz_gnn/model.py", r"", "network: attention and matching"),
        ("tz_gnn/hybrid.py", _fn("_voted_motions"), "votes"),
        ("tz_gnn/transfer.py", r"", "votes"),
        ("tz_gnn/hybrid.py", _fn("_align"), ICP),
        ("tz_gnn/align.py", r"", ICP),
        ("tz_gnn/hybrid.py", _fn("_reacquire"), "re-acquisition"),
        ("tz_gnn/refine.py", r"", "refinement"),
        ("tz_gnn/refiners.py", r"", "refinement"),
        ("tz_gnn/geo_refine.py", r"", "refinement"),
        ("tz_gnn/core.py", _fn("_clouds"), "cloud crop / voxel"),
        ("tz_gnn/core.py", _fn("_follow_scores"), "scoring and selection"),
        ("tracking_zoo/grasps.py", r"", "grasp-group bookkeeping"),
        ("tracking_zoo/geometry.py", r"", "grasp-group bookkeeping"),
    ]


FRAME = re.compile(r"^(?P<func>.*) \((?P<file>[^()]*?)(?::(?P<line>\d+))?\)$")
LOOP = "profiled_loop"


def stage_of(stack: list[str], table) -> str | None:
    """The stage of one sample's stack (outermost first), None when it lies outside the profiled loop."""
    frames = [FRAME.match(f) for f in stack]
    depth = next((i for i, m in enumerate(frames) if m and m["func"] == LOOP), None)
    if depth is None:
        return None
    unassigned = None
    for m in reversed(frames[depth + 1:]):
        if m is None or str(ROOT) not in m["file"] or "/.venv/" in m["file"]:
            continue
        for suffix, func, stage in table:
            if suffix in m["file"] and re.search(func, m["func"]):
                return stage
        unassigned = unassigned or f"other: {m['func']} ({Path(m['file']).name})"
    return unassigned or "other (no project frame)"


def summarise(raw: Path) -> dict[str, float]:
    """Shares per stage of a py-spy raw file (``stack count`` lines)."""
    table = rules()
    counts: collections.Counter = collections.Counter()
    for text in raw.read_text().splitlines():
        stack, _, n = text.rpartition(" ")
        st = stage_of(stack.split(";"), table)
        if st is not None:
            counts[st] += int(n)
    total = sum(counts.values()) or 1
    return {k: v / total for k, v in counts.most_common()} | {"_samples": total}


def profiled_loop(step, items) -> list[float]:
    """Call ``step`` on each item; ms each (the function py-spy's samples are filtered by)."""
    out = []
    for x in items:
        t = time.perf_counter()
        step(x)
        out.append((time.perf_counter() - t) * 1e3)
    return out


def child(args) -> None:
    """The profiled run (under py-spy)."""
    from tracking_zoo.config import build, compose
    from tracking_zoo.eval.bench import bench_frames, plugin_block, thread_limits

    kind = "tracker" if args.plugin == "gnn" else "detector"
    over = [f"{kind}.name={args.plugin}", f"detector.num_grasps={args.num_grasps}"]
    over += ["tracker.name=nearest"] if kind == "detector" else []  # the experiment's gnn is not needed
    over += [f"{kind}.{o}" for o in args.overrides]
    cfg = compose("configs/experiment/quickstart.yaml", over)
    frames, truth, refs, _ = bench_frames(cfg, "quickstart", args.frames + 1)
    with thread_limits(args.threads):
        if kind == "detector":
            det = build("detector", plugin_block(cfg, "detector", args.threads, device="cpu"))
            det.detect(frames[0])
            ms = profiled_loop(det.detect, frames[1:])
        else:
            det = build("detector", plugin_block(cfg, "detector", args.threads))
            dets = [det.detect(f) for f in frames]
            trk = build("tracker", plugin_block(cfg, "tracker", args.threads))
            trk.reset(frames[0], dets[0], refs)
            trk.update(frames[1], dets[1])
            trk.reset(frames[0], dets[0], refs)
            ms = profiled_loop(lambda j: trk.update(frames[j], dets[j]), range(1, len(frames)))
    Path(args.times).write_text(json.dumps(ms))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plugin", choices=["contact_graspnet", "graspnet", "gnn"])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--num-grasps", type=int, default=1024)
    ap.add_argument("--rate", type=int, default=200, help="py-spy samples per second")
    ap.add_argument("--raw", default="", help="also keep py-spy's raw samples in this file")
    ap.add_argument("--times", default="", help=argparse.SUPPRESS)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("overrides", nargs="*", help="plugin keys, key=value")
    args = ap.parse_intermixed_args()
    if args.child:
        child(args)
        return
    with tempfile.TemporaryDirectory() as tmp:
        raw, times = Path(tmp) / "raw.txt", Path(tmp) / "ms.json"
        cmd = [sys.executable, __file__, args.plugin, "--child", "--threads", str(args.threads), "--frames",
               str(args.frames), "--num-grasps", str(args.num_grasps), "--times", str(times), *args.overrides]
        spy = [str(Path(sys.executable).with_name("py-spy")), "record", "--format", "raw", "--full-filenames", "--nonblocking", "-r", str(args.rate),
               "-o", str(raw), "--", *cmd]
        subprocess.run(spy, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
        shares = summarise(raw)
        if args.raw:
            Path(args.raw).write_bytes(raw.read_bytes())
        ms = json.loads(times.read_text())
    load = os.getloadavg()
    ms.sort()
    print(f"{args.plugin}, M = {args.num_grasps}, {args.threads} thread(s), {len(ms)} frames: median "
          f"{ms[len(ms) // 2]:.0f} ms/frame wall; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"{shares.pop('_samples')} samples")
    for stage, share in shares.items():
        print(f"  {share * 100:5.1f} %  {stage}")


if __name__ == "__main__":
    main()
