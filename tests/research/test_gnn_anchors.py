"""research/scripts/gnn_anchors.py: targets whose detections hold them jittered by 3 mm have anchors inside the gate."""

from __future__ import annotations

import numpy as np

import gnn_anchors
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.testing.scene import box_grasps


def test_the_grasp_cost_picks_the_rotated_twin_that_position_alone_misses():
    targets = box_grasps(count=1)
    R = targets.rotation_matrices[0]
    yawed = R @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about the approach
    dets = GraspGroup.from_parts(np.stack([yawed, R]), targets.translations[[0, 0]] + [[0, 0, 0], [0.01, 0, 0]])
    found = gnn_anchors.anchor_distances(targets, dets)
    dt, dR = found["position only"]
    assert dt[0] == 0.0 and np.rad2deg(dR[0]) > 89
    dt, dR = found["grasp cost (the tracker's)"]
    assert abs(dt[0] - 0.01) < 1e-9 and dR[0] < 1e-6


def test_it_prints_both_rules_per_split(run_script, synth_experiment):
    out = run_script(gnn_anchors, "--config", synth_experiment, "--splits", "test", "--sequences", 1)
    rows = [line.split(" | ") for line in out.splitlines() if line.startswith("| test")]
    assert [r[1] for r in rows] == ["position only", "grasp cost (the tracker's)"]
    assert all(r[-1] == "1.00 |" and float(r[3]) < 1.0 for r in rows)  # oracle detections: 3 mm off each target
