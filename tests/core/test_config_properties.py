"""Property test of config composition: the order of overrides on disjoint keys does not matter."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from tracking_zoo.config import compose
from tracking_zoo.paths import project_root

QUICKSTART = project_root() / "configs" / "experiment" / "quickstart.yaml"


@st.composite
def override_sets(draw) -> list[str]:
    """A set of overrides of the quickstart experiment, each key at most once, all valid together."""
    out = []
    if draw(st.booleans()):
        out.append(f"seed={draw(st.integers(0, 99))}")
    if draw(st.booleans()):
        out.append(f"detector.num_grasps={draw(st.sampled_from([256, 512, 2048]))}")
    if draw(st.booleans()):
        out.append(f"eval.bootstrap_samples={draw(st.integers(10, 500))}")
    if draw(st.booleans()):
        out.append(f"eval.record={draw(st.sampled_from(['true', 'false']))}")
    tracker = draw(st.sampled_from(["gnn", "nearest", "pose6d"]))
    if tracker != "gnn" or draw(st.booleans()):
        out.append(f"tracker.name={tracker}")
    if tracker == "nearest" and draw(st.booleans()):
        out.append(f"tracker.max_cost={draw(st.floats(0.1, 5.0)):.3f}")
    if tracker == "gnn" and draw(st.booleans()):
        out.append(f"tracker.refine={draw(st.sampled_from(['true', 'false']))}")
    if tracker == "pose6d" and draw(st.booleans()):
        out.append(f"tracker.icp_dist={draw(st.floats(0.005, 0.05)):.4f}")
    return out


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(override_sets(), st.randoms(use_true_random=False))
def test_disjoint_overrides_compose_the_same_in_any_order(overrides, rnd):
    shuffled = list(overrides)
    rnd.shuffle(shuffled)
    a = OmegaConf.to_container(compose(QUICKSTART, overrides))
    b = OmegaConf.to_container(compose(QUICKSTART, shuffled))
    assert a == b
    for item in overrides:  # and every override took effect
        key, _, value = item.partition("=")
        assert str(OmegaConf.select(OmegaConf.create(a), key)).lower() == value.lower() or float(OmegaConf.select(OmegaConf.create(a), key)) == float(value)


def test_an_option_written_before_its_plugins_name_is_kept():
    a = compose(QUICKSTART, ["tracker.max_cost=0.5", "tracker.name=nearest"])
    b = compose(QUICKSTART, ["tracker.name=nearest", "tracker.max_cost=0.5"])
    assert a.tracker.max_cost == b.tracker.max_cost == 0.5
