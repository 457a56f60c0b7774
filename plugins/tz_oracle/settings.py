"""The oracle's options and presets (light: no heavy imports)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Optional

from tracking_zoo.errors import ConfigError

#: The options a preset sets.
PRESET_KEYS = ("per_object", "recall", "false_positives", "table_share", "noise_t", "noise_deg")


@dataclass
class OracleConfig:
    """The ``detector:`` block of the oracle (name: oracle). Null options take the preset's value."""

    num_grasps: int = 1024  # M: at most this many grasps per frame (a random subset when more)
    preset: str = "clean"  # clean | realistic (a section of ``presets``)
    # the presets' values (repo-relative or absolute); a file the block names, so its contents are part
    # of the detection cache's key and a changed preset is never served old detections
    presets: str = "plugins/tz_oracle/presets.yaml"
    per_object: Optional[int] = None  # density: grasps drawn per object among its visible labels (0 = all)
    recall: Optional[float] = None  # share of the drawn grasps kept (each dropped at random with 1 - recall)
    false_positives: Optional[float] = None  # share of the output that is false (other objects' labels, the table)
    table_share: Optional[float] = None  # of the false positives, the share placed on the table
    noise_t: Optional[float] = None  # RMS translation error added to every grasp (m)
    noise_deg: Optional[float] = None  # RMS rotation error added to every grasp (deg)
    visible_dist: float = 0.005  # a contact is visible within this distance of an observed point of its object (m)
    max_mu: float = 0.0  # labels with mu <= max_mu (0: every force-closure label)
    annotation_points: int = 300  # label lattice; the dataset's (moving_synth: annotation_points / _views)
    annotation_views: int = 300
    seed: int = 0


def load_presets(path: str) -> dict[str, dict]:
    """{preset name: {option: value}} from the presets file ``path``; ConfigError when it cannot be read."""
    from omegaconf import OmegaConf

    from tracking_zoo.paths import resolve_path

    file = resolve_path(path)
    try:
        presets = OmegaConf.to_container(OmegaConf.load(file), resolve=True)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"detector.presets={path}: cannot read {file} ({exc})") from None
    bad = [name for name, values in (presets or {}).items() if not isinstance(values, dict) or set(PRESET_KEYS) - set(values)]
    if not presets or bad:
        raise ConfigError(f"detector.presets={path}: every preset must set {', '.join(PRESET_KEYS)} ({', '.join(bad) or 'none given'})")
    return presets


def resolve(cfg: OracleConfig) -> OracleConfig:
    """``cfg`` with its null options filled from its preset; ConfigError for unknown presets or bad values."""
    presets = load_presets(cfg.presets)
    if cfg.preset not in presets:
        raise ConfigError(f"detector.preset={cfg.preset!r}: choose one of {', '.join(map(repr, presets))}")
    values = {f.name: getattr(cfg, f.name) for f in fields(cfg)}
    for key in PRESET_KEYS:
        if values[key] is None:
            values[key] = presets[cfg.preset][key]
    out = OracleConfig(**values)
    checks = [
        (out.num_grasps >= 1, f"detector.num_grasps must be >= 1, got {out.num_grasps}"),
        (out.per_object >= 0, f"detector.per_object must be >= 0 (0 = all), got {out.per_object}"),
        (0.0 <= out.recall <= 1.0, f"detector.recall must be in [0, 1], got {out.recall}"),
        (0.0 <= out.false_positives < 1.0, f"detector.false_positives must be in [0, 1), got {out.false_positives}"),
        (0.0 <= out.table_share <= 1.0, f"detector.table_share must be in [0, 1], got {out.table_share}"),
        (out.noise_t >= 0.0, f"detector.noise_t must be >= 0 m, got {out.noise_t}"),
        (out.noise_deg >= 0.0, f"detector.noise_deg must be >= 0 deg, got {out.noise_deg}"),
        (out.visible_dist >= 0.0, f"detector.visible_dist must be >= 0 m, got {out.visible_dist}"),
        (out.annotation_points >= 1 and out.annotation_views >= 1, "detector.annotation_points / _views must be >= 1"),
    ]
    for ok, message in checks:
        if not ok:
            raise ConfigError(message)
    return out
