"""benchmarks/detector_ap.py: detector_eval summaries (summary.json's shape) become one row per detector."""

from __future__ import annotations

import detector_ap


def test_one_row_per_detector_with_ap_at_both_frictions_per_split():
    split = {"ap_mu04": 0.1234, "ap_mu08": 0.5, "detector_ms_per_frame": 3.0, "frames": 6}
    summaries = {"a": {"splits": {"seen": split, "novel": {**split, "frames": 4}}},
                 "b": {"splits": {"seen": {**split, "ap_mu08": 0.25}, "novel": split}}}
    lines = detector_ap.markdown(summaries).splitlines()
    assert lines[0] == "| detector | seen AP0.4 / AP0.8 | novel AP0.4 / AP0.8 | frames per split |"
    assert lines[2:] == ["| a | 0.123 / 0.500 | 0.123 / 0.500 | 6 / 4 |",
                         "| b | 0.123 / 0.250 | 0.123 / 0.500 | 6 / 6 |"]
