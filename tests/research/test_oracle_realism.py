"""research/scripts/oracle_realism.py: each detection is matched to its nearest admissible label (the whole
measurement needs a generated split and a detector pass, minutes; the smoke test feeds the matching a few
grasps)."""

from __future__ import annotations

import numpy as np
import pytest
from oracle_realism import nearest_label
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation


def test_detections_match_their_nearest_admissible_label():
    rng = np.random.default_rng(0)
    lt = rng.uniform(-0.2, 0.2, (50, 3))
    lR = Rotation.random(50, random_state=1).as_matrix()
    turn = Rotation.from_rotvec([0.0, 0.0, np.radians(10)]).as_matrix()
    t = np.stack([lt[3] + [0.01, 0, 0], lt[7] + [0.0, 0.004, 0], [5.0, 5.0, 5.0], lt[9]])
    R = np.stack([lR[3], lR[7] @ turn, lR[0], lR[9] @ Rotation.from_rotvec([np.radians(60), 0, 0]).as_matrix()])
    adm, dt, dR = nearest_label(t, R, lt, lR, cKDTree(lt))
    # 1 cm off; 4 mm and 10 deg off; nowhere near a label; on a label's spot but turned 60 deg
    assert adm.tolist() == [True, True, False, False]
    assert dt[0] == pytest.approx(0.01) and dR[0] == pytest.approx(0.0, abs=1e-6)
    assert dt[1] == pytest.approx(0.004) and np.degrees(dR[1]) == pytest.approx(10.0, abs=1e-4)
    assert np.isnan(dt[2]) and np.isnan(dR[3])
