"""Options of ``tz detect``, ``tz track`` and :class:`tracking_zoo.live.LiveTracker`, composed from
``key=value`` overrides the way experiments are (:mod:`tracking_zoo.config`).

The config starts from the default detector's (and tracker's) packaged defaults; a changed
``detector.name`` / ``tracker.name`` restarts that block from the new plugin's defaults. Top-level
keys are those of :class:`LiveOptions`; a misspelt key is an error naming the closest valid one.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from omegaconf import DictConfig, OmegaConf

from ..config import COMMAND_LINE, apply_overrides, validate_block, validate_plugin_block
from ..errors import ConfigError, did_you_mean
from .clouds import MAX_EXTENT

#: The plugins used when no ``detector.name`` / ``tracker.name`` is given (the quickstart's).
DEFAULT_PLUGINS = {"detector": "antipodal", "tracker": "gnn"}


@dataclass
class LiveOptions:
    """Top-level options.

    experiment: the folder under ``runs/`` (``detect`` / ``track`` by default); seed: seeds numpy,
    Python and torch; max_extent: a cloud wider than this (m) is refused (millimetres?);
    drop_nonfinite: drop NaN / inf points instead of refusing the cloud; record_points: points of
    each cloud kept in ``recording.rrd`` (random subsample); picture_grasps: grasps drawn in
    ``tz detect``'s picture and recording (the best ones).
    """

    experiment: str = "live"
    seed: int = 0
    max_extent: float = MAX_EXTENT
    drop_nonfinite: bool = False
    record_points: int = 20000
    picture_grasps: int = 50


def compose_live(overrides: list[str] | None = None, kinds: tuple[str, ...] = ("detector", "tracker"),
                 experiment: str = "live") -> DictConfig:
    """The validated config (struct mode) for plugin blocks ``kinds`` and :class:`LiveOptions`."""
    origins: dict[str, str] = {}
    base = OmegaConf.create({"experiment": experiment})
    defaults = [f"{kind}.name={DEFAULT_PLUGINS[kind]}" for kind in kinds]
    cfg = apply_overrides(base, defaults, origins)
    cfg = apply_overrides(cfg, list(overrides or []), origins)
    option_keys = [f.name for f in fields(LiveOptions)]
    for key in cfg.keys():
        if key not in kinds and key not in option_keys:
            raise ConfigError(f"unknown key '{key}' (from {COMMAND_LINE}).{did_you_mean(str(key), option_keys + list(kinds))} "
                              f"Valid top-level keys: {', '.join(option_keys + list(kinds))}.")
    top = {k: cfg[k] for k in cfg.keys() if k in option_keys}
    out = OmegaConf.create(OmegaConf.to_container(validate_block("top-level", top, LiveOptions, origins, "the live options")))
    for kind in kinds:
        out[kind] = validate_plugin_block(kind, cfg[kind], origins)
    if out.max_extent <= 0:
        raise ConfigError(f"max_extent must be > 0 m, got {out.max_extent}")
    if out.record_points < 1 or out.picture_grasps < 0:
        raise ConfigError("record_points must be >= 1 and picture_grasps >= 0")
    OmegaConf.set_struct(out, True)
    return out


def options(cfg: DictConfig) -> LiveOptions:
    """The :class:`LiveOptions` of a composed config."""
    return LiveOptions(**{f.name: cfg[f.name] for f in fields(LiveOptions)})
