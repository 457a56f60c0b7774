"""The gnn tracker gives the outputs it gave before its options were nested and its refinement became one
strategy object shared by both pipelines (golden.py: the variants, and how the golden file was made)."""

import numpy as np

from .golden import GOLDEN, VARIANTS, record


def test_every_pipeline_and_refiner_gives_its_golden_outputs(tmp_path, tiny, window):
    golden = np.load(GOLDEN)
    now = record(window, tiny, tmp_path)
    assert sorted(now) == sorted(golden.files)
    for name in VARIANTS:  # each variant outputs something, or the comparison would prove little
        assert sum(len(v) for k, v in now.items() if k.startswith(f"{name}/") and k.endswith("/ids")) > 0, name
    for key, value in now.items():
        expected = golden[key]
        if key.endswith("/ids"):
            assert np.array_equal(value, expected), key
        else:
            # float32 networks and ICP: on another CPU their last bits differ (at most 2.6e-7 on a second
            # machine, every id the same); a change of behaviour moves outputs by far more
            assert value.shape == expected.shape and np.allclose(value, expected, rtol=0, atol=1e-6), key
