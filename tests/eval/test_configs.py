"""The shipped experiment and sweep files of the evaluation (variant names are contract)."""

from __future__ import annotations

import pytest

from tracking_zoo import registry
from tracking_zoo.config import compose, load_sweep
from tracking_zoo.paths import project_root

SWEEPS = {
    "quickstart": ["nearest", "pose6d", "gnn"],
    "table1": ["nearest", "pose6d", "gnn_no_refine", "gnn_m512", "gnn_m1024", "gnn_m2048"],
    "global_features": ["gnn", "gnn_no_global"],
    "global_features_pick": ["pick", "pick_no_global"],
}


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_sweep_variants(name):
    sweep, base, variants, _ = load_sweep(project_root() / "configs" / "sweep" / f"{name}.yaml")
    assert sweep == name and list(variants) == SWEEPS[name]
    assert base.is_file()


@pytest.mark.parametrize("name", ["nearest_val", "pose6d_val"])
def test_tuning_sweeps_use_val_only(name):
    _, _, variants, common = load_sweep(project_root() / "configs" / "sweep" / f"{name}.yaml")
    assert "splits=[val]" in common and len(variants) >= 3


def _have(kind, name):
    return name in registry.available(kind)


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_variants_compose(name):
    if not (_have("dataset", "moving_synth") and _have("detector", "antipodal") and _have("tracker", "gnn")):
        pytest.skip("moving_synth, antipodal and gnn are needed to compose the shipped experiments")
    if not (project_root() / "configs" / "dataset" / "moving_synth.yaml").is_file():
        pytest.skip("configs/dataset/moving_synth.yaml is not there yet")
    _, base, variants, common = load_sweep(project_root() / "configs" / "sweep" / f"{name}.yaml")
    for variant, ovr in variants.items():
        cfg = compose(base, common + ovr)
        assert cfg.mode == "tracking"
        if variant in ("nearest", "pose6d"):
            assert cfg.tracker.name == variant and "refine" not in cfg.tracker
        if variant.startswith("gnn_m"):
            assert cfg.detector.num_grasps == int(variant[5:])
        if variant == "gnn_no_refine":
            assert cfg.tracker.refine is False
        if variant in ("gnn_no_global", "pick_no_global"):
            assert cfg.tracker.global_features is False
        if variant.startswith("pick"):
            assert cfg.tracker.output == "pick" and not cfg.tracker.follow and cfg.tracker.align_dist == 0
