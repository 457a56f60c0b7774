"""research/scripts/profile_stages.py: py-spy's raw samples are counted by stage (the profiling run itself
needs py-spy and minutes, so the smoke test feeds the counting a small raw file)."""

from __future__ import annotations

import pytest
from profile_stages import GROUPING, ICP, NETWORK, summarise

from tracking_zoo.paths import project_root


def _frame(func: str, rel: str, line: int = 1) -> str:
    return f"{func} ({project_root() / rel}:{line})"


def test_samples_go_to_the_innermost_project_frame_inside_the_loop(tmp_path):
    loop = _frame("profiled_loop", "research/scripts/profile_stages.py")
    torch_call = "Module.__call__ (/x/.venv/lib/python3.11/site-packages/torch/nn/modules/module.py:1)"
    raw = tmp_path / "raw.txt"
    raw.write_text("\n".join([
        f"main (x.py:1);{loop};{_frame('ball_groups', 'plugins/tz_contact_graspnet/model.py')} 6",
        f"main (x.py:1);{loop};{_frame('ContactGraspNet.dense', 'plugins/tz_contact_graspnet/model.py')};{torch_call} 3",
        f"main (x.py:1);{loop};{_frame('align', 'plugins/tz_gnn/align.py')} 1",
        f"main (x.py:1);{_frame('setup', 'plugins/tz_contact_graspnet/model.py')} 50",  # outside the loop: not counted
    ]) + "\n")
    shares = summarise(raw)
    assert shares["_samples"] == 10
    assert shares[GROUPING] == pytest.approx(0.6)
    assert shares[NETWORK] == pytest.approx(0.3)  # the torch frame is skipped past to the layer that called it
    assert shares[ICP] == pytest.approx(0.1)
