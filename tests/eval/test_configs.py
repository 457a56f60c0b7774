"""Every shipped config file composes, and the sweeps users run keep their variant names.

The files are found by globbing ``configs/``, ``research/configs/`` and the plugins' packaged defaults, so a new file is
covered without editing this test. A sweep file composes each of its variants; any other file
composes on its own (plugin blocks validated against their plugins' ``Config``).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

from tracking_zoo.config import compose, load_sweep
from tracking_zoo.paths import project_root

ROOT = project_root()
CONFIG_FILES = (sorted(ROOT.glob("configs/**/*.yaml")) + sorted(ROOT.glob("research/configs/*.yaml"))
                + sorted(ROOT.glob("plugins/*/defaults.yaml")))

#: Variant names users and scripts rely on (docs/definitions.md, "Config files").
SWEEPS = {
    "quickstart": ["nearest", "pose6d", "gnn"],
    "table1": ["nearest", "pose6d", "gnn_no_refine", "gnn_m512", "gnn_m1024", "gnn_m2048", "paper_pick",
               "paper_pick_no_refine"],
    "global_features": ["gnn", "gnn_no_global"],
    "gnn_parts": ["gnn", "align_only"],
    "executor": ["nearest", "pose6d", "gnn"],
    "stress_speed": ["nearest", "pose6d", "gnn"],
    "stress_rate": ["nearest", "pose6d", "gnn"],
    "stress_occlusion": ["nearest", "pose6d", "gnn"],
}


def _is_sweep(path: Path) -> bool:
    data = OmegaConf.to_container(OmegaConf.load(path), resolve=False) or {}
    return isinstance(data, dict) and "base" in data and "variants" in data


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def test_the_glob_finds_the_shipped_files():
    names = {_rel(p) for p in CONFIG_FILES}
    assert {"configs/experiment/quickstart.yaml", "configs/sweep/quickstart.yaml", "configs/sweep/table1.yaml"} <= names


@pytest.mark.parametrize("path", CONFIG_FILES, ids=_rel)
def test_config_file_composes(path):
    if _is_sweep(path):
        sweep, base, variants, common = load_sweep(path)
        assert sweep == path.stem and base.is_file()
        for variant, ovr in variants.items():
            cfg = compose(base, common + ovr)
            assert cfg.mode in ("tracking", "executor", "detector_eval"), variant
        return
    cfg = compose(path)
    assert OmegaConf.is_struct(cfg)


@pytest.mark.parametrize("name", sorted(SWEEPS))
def test_user_sweeps_keep_their_variant_names(name):
    sweep, _, variants, _ = load_sweep(ROOT / "configs" / "sweep" / f"{name}.yaml")
    assert sweep == name and set(SWEEPS[name]) <= set(variants), sorted(variants)


def test_studies_say_what_they_answer():
    studies = sorted((ROOT / "research" / "configs").glob("*.yaml"))
    assert studies
    for path in studies:
        first = path.read_text().splitlines()[0]
        assert first.startswith("# ") and len(first) > 20, f"{_rel(path)}: needs a one-line header saying what it answers"


@pytest.mark.parametrize("name", ["nearest_val", "pose6d_val"])
def test_threshold_studies_use_val_only(name):
    _, _, variants, common = load_sweep(ROOT / "research" / "configs" / f"{name}.yaml")
    assert "splits=[val]" in common and len(variants) >= 3


def test_variants_set_what_their_names_say():
    _, base, variants, common = load_sweep(ROOT / "configs" / "sweep" / "table1.yaml")
    for variant, ovr in variants.items():
        cfg = compose(base, common + ovr)
        if variant in ("nearest", "pose6d"):
            assert cfg.tracker.name == variant and "refine" not in cfg.tracker
        if variant.startswith("gnn_m"):
            assert cfg.detector.num_grasps == int(variant[5:])
        if variant == "gnn_no_refine":
            assert cfg.tracker.refine is False
    _, base, variants, common = load_sweep(ROOT / "configs" / "sweep" / "global_features.yaml")
    assert compose(base, common + variants["gnn_no_global"]).tracker.global_features is False


@pytest.mark.parametrize("axis,key", [("speed", "speed_scale"), ("rate", "fps"), ("occlusion", "occlusion_frames")])
def test_stress_sweeps_vary_one_setting_over_shared_scenes(axis, key):
    from tracking_zoo.eval.plots import STRESS_AXES

    _, base, variants, common = load_sweep(ROOT / "configs" / "sweep" / f"stress_{axis}.yaml")
    cfg = compose(base, common + variants["gnn"])
    settings = {s: cfg.dataset.splits[s] for s in cfg.splits}
    assert "stress_base" in settings and len(settings) >= 4
    varying = {k for k in STRESS_AXES if len({v[k] for v in settings.values()}) > 1}
    assert varying == {key}
    assert {v.scenes_from for v in settings.values()} == {"stress"}
