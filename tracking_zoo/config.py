"""Experiment configs on OmegaConf: composition, overrides, validation.

An experiment file may ``include`` other files (paths relative to itself);
included files merge first, in order, then the file itself, then CLI
``key=value`` overrides. The result is in struct mode: a misspelt key is an
error naming the key, the file it came from and the closest valid key. Each
plugin block (``dataset``, ``detector``, ``tracker``, ``executor``) is
validated against its plugin's ``Config`` dataclass, and filled with its
defaults, before anything heavy is built.

Plugins ship their defaults in their package (:func:`packaged_defaults`): a
``defaults.yaml`` beside the module that defines the plugin class, holding
the plugin's block under its kind (``tracker: {name: ..., ...}``). An
``include`` entry ``<kind>:<name>`` (``detector:antipodal``) names that file,
and an include of ``.../<kind>/<name>.yaml`` that does not exist reads it too.

When an override changes a plugin block's ``name``, the block restarts from
the new plugin's defaults (or just ``{name: ...}``) so that options of the
previous plugin do not leak into the new one.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from . import registry
from .errors import ConfigError, TrackingZooError, closest
from .paths import project_root

PLUGIN_KINDS = ("dataset", "detector", "tracker", "executor")
MODES = ("tracking", "detector_eval", "executor")


@dataclasses.dataclass
class TopLevel:
    """Top-level keys of an experiment (plugin, eval and train blocks are validated separately)."""

    experiment: str = "experiment"
    mode: str = "tracking"
    seed: int = 0
    splits: list[str] = dataclasses.field(default_factory=list)
    device: str = "cpu"


BLOCK_KEYS = PLUGIN_KINDS + ("eval", "train")
TOP_KEYS = tuple(f.name for f in dataclasses.fields(TopLevel)) + BLOCK_KEYS
COMMAND_LINE = "the command line"


# -- loading files with provenance ------------------------------------------------
def _flatten(node: Any, prefix: str = "") -> list[str]:
    if isinstance(node, Mapping):
        out = []
        for k, v in node.items():
            key = f"{prefix}.{k}" if prefix else str(k)
            out.extend(_flatten(v, key) or [key])
        return out
    return []


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    try:
        data = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
    except Exception as exc:  # yaml syntax errors come in several types
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def packaged_defaults(kind: str, name: str) -> Path | None:
    """The defaults file that the registered plugin ``name`` of ``kind`` ships in its package, or None.

    It is ``<folder of the module defining the class>/<cls.defaults_file>`` (``defaults.yaml`` unless
    the class says otherwise); a file whose ``<kind>`` block names another plugin is not this one's.
    """
    try:
        cls = registry.get(kind, name)
    except TrackingZooError:
        return None
    module_file = getattr(sys.modules.get(cls.__module__), "__file__", None)
    if not module_file:
        return None
    path = Path(module_file).resolve().parent / cls.defaults_file
    if not path.is_file():
        return None
    block = (_read_yaml(path).get(kind) or {})
    return path if isinstance(block, dict) and block.get("name", name) == name else None


def _include_path(base: Path, entry: str) -> Path:
    """An ``include`` entry as a file: ``<kind>:<name>`` is the plugin's defaults; a path is relative to ``base``.

    A missing ``.../<kind>/<name>.yaml`` (an experiment written before the plugin's defaults moved into
    its package) reads the packaged defaults.
    """
    kind, sep, name = str(entry).partition(":")
    if sep and kind in PLUGIN_KINDS and "/" not in name:
        found = packaged_defaults(kind, name)
        if found is None:
            raise ConfigError(f"{base}: include '{entry}': {kind} '{name}' ships no defaults file")
        return found
    path = (base / entry).resolve()
    if not path.is_file() and path.suffix == ".yaml" and path.parent.name in PLUGIN_KINDS:
        return packaged_defaults(path.parent.name, path.stem) or path
    return path


def load_file(path: str | Path, origins: dict[str, str] | None = None, _stack: tuple[Path, ...] = ()) -> DictConfig:
    """Load one config file with its ``include`` list merged in; record each key's file in ``origins``."""
    path = _include_path(Path.cwd(), str(path))
    if path in _stack:
        raise ConfigError(f"{path}: include cycle ({' -> '.join(str(p) for p in _stack + (path,))})")
    origins = {} if origins is None else origins
    data = _read_yaml(path)
    includes = data.pop("include", []) or []
    if isinstance(includes, str):
        includes = [includes]
    merged = OmegaConf.create({})
    for inc in includes:
        merged = OmegaConf.merge(merged, load_file(_include_path(path.parent, inc), origins, _stack + (path,)))
    for key in _flatten(data):
        origins[key] = str(path)
    return OmegaConf.merge(merged, OmegaConf.create(data))


def _origin(origins: Mapping[str, str], key: str) -> str:
    probe = key
    while probe:
        if probe in origins:
            return origins[probe]
        probe = probe.rpartition(".")[0]
    return "the config"


# -- overrides ----------------------------------------------------------------------
def _plugin_defaults(kind: str, name: str, origins: dict[str, str]) -> DictConfig:
    default = packaged_defaults(kind, name)
    if default is not None:
        block = load_file(default, sub := {})
        for k, v in sub.items():
            origins[k] = v
        if kind in block:
            block = block[kind]
        block = OmegaConf.merge(block, {"name": name})
        return block
    return OmegaConf.create({"name": name})


def _is_name_override(item: str) -> bool:
    parts = item.partition("=")[0].strip().split(".")
    return len(parts) == 2 and parts[0] in PLUGIN_KINDS and parts[1] == "name"


def _first_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line, without OmegaConf's ``full_key: ...`` trailer."""
    lines = []
    for line in str(exc).splitlines():
        if line.strip().startswith(("full_key:", "object_type=", "reference_type=")):
            break
        lines.append(line.strip())
    return " ".join(x for x in lines[:3] if x) or type(exc).__name__


def _spaced_flow(value: str) -> str:
    """A YAML flow value with a space after each ``:`` outside quotes (``{seen:[100,100]}`` ->
    ``{seen: [100,100]}``), the form YAML needs to read a mapping."""
    out, quote = [], ""
    for i, ch in enumerate(value):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        out.append(ch)
        if not quote and ch == ":" and i + 1 < len(value) and value[i + 1] not in " \t":
            out.append(" ")
    return "".join(out)


def _parse_override(key: str, value: str, item: str) -> DictConfig:
    """The one-key config of ``key=value``; the value is read as YAML, a ``{k:v}`` mapping written
    without spaces too. A ConfigError naming the key when it cannot be read."""
    if value.lstrip().startswith(("{", "[{")):
        value = _spaced_flow(value)  # else YAML reads {a:1} as {"a:1": null}
    try:
        return OmegaConf.from_dotlist([f"{key}={value}"])
    except Exception as exc:  # yaml's ScannerError, OmegaConf's errors, ...
        raise ConfigError(f"override '{item}': cannot read the value of '{key}': {_first_line(exc)}") from None


def apply_overrides(cfg: DictConfig, overrides: list[str], origins: dict[str, str]) -> DictConfig:
    """Apply ``key=value`` overrides; a changed plugin ``name`` restarts that block from its defaults.

    ``<kind>.name`` overrides apply first (in their given order), then the rest in theirs, so that
    ``tracker.max_cost=0.5 tracker.name=nearest`` keeps the option whichever way round it is written.
    """
    names = [o for o in overrides if _is_name_override(o)]
    for item in names + [o for o in overrides if not _is_name_override(o)]:
        if "=" not in item:
            raise ConfigError(f"override '{item}' is not of the form key=value")
        key, _, value = item.partition("=")
        key = key.strip()
        if not key:
            raise ConfigError(f"override '{item}' has an empty key")
        parts = key.split(".")
        if _is_name_override(item):
            current = OmegaConf.select(cfg, key)
            if current != value:
                cfg[parts[0]] = _plugin_defaults(parts[0], value, origins)
            origins[key] = COMMAND_LINE
            continue
        parsed = _parse_override(key, value, item)
        try:
            cfg = OmegaConf.merge(cfg, parsed)
        except Exception as exc:  # OmegaConf's and the libraries' under it alike
            raise ConfigError(f"override '{item}': cannot set '{key}': {_first_line(exc)}") from None
        origins[key] = COMMAND_LINE
    return cfg


# -- validation -----------------------------------------------------------------------
def _schema_keys(schema: DictConfig, path: list[str]) -> list[str]:
    node: Any = schema
    for p in path:
        try:
            node = node[p]
        except Exception:
            return []
    return list(node.keys()) if isinstance(node, DictConfig) else []


def validate_block(kind: str, block: DictConfig | Mapping, schema_cls: type, origins: Mapping[str, str], label: str) -> DictConfig:
    """Merge ``block`` into ``schema_cls``'s structured config; a clear ConfigError on a bad key or value."""
    schema = OmegaConf.structured(schema_cls)
    body = OmegaConf.create(OmegaConf.to_container(block, resolve=False) if isinstance(block, DictConfig) else dict(block))
    body.pop("name", None)
    try:
        return OmegaConf.merge(schema, body)
    except OmegaConfBaseException as exc:
        rel = (getattr(exc, "full_key", None) or "").strip(".")
        full = f"{kind}.{rel}" if rel else kind
        where = _origin(origins, full)
        msg = str(exc).splitlines()[0]
        if "not in" in msg or "Key '" in msg and "not" in msg:
            moved = getattr(schema_cls, "moved_key_message", None)
            moved = moved(rel) if callable(moved) else None
            if moved:
                raise ConfigError(f"unknown key '{full}' (from {where}): {moved}.") from None
            parts = rel.split(".")
            candidates = _schema_keys(schema, parts[:-1])
            best = closest(parts[-1], candidates)
            hint = f" Did you mean '{'.'.join([kind] + parts[:-1] + [best])}'?" if best else ""
            valid = ", ".join(candidates)
            raise ConfigError(f"unknown key '{full}' (from {where}): {label} has no option '{parts[-1]}'.{hint} Valid keys: {valid}.") from None
        raise ConfigError(f"invalid value for '{full}' (from {where}): {msg}") from None
    except Exception as exc:  # raised by a library under OmegaConf: no key of its own
        raise ConfigError(f"invalid value in '{kind}' (from {_origin(origins, kind)}): {_first_line(exc)}") from None


def _eval_schema() -> type | None:
    try:
        from .eval.settings import EvalConfig
    except ImportError:
        return None
    return EvalConfig


def validate_plugin_block(kind: str, block: Any, origins: Mapping[str, str]) -> DictConfig:
    """One plugin block checked against its plugin's ``Config``: ``{"name", every option}`` with
    defaults filled in; a ConfigError naming the key (and its file) for an unknown plugin or option."""
    if not isinstance(block, DictConfig) or "name" not in block:
        raise ConfigError(f"'{kind}' (from {_origin(origins, kind)}) must be a mapping with a 'name'")
    name = str(block.name)
    try:
        cls = registry.get(kind, name)
    except TrackingZooError as exc:
        raise ConfigError(f"{kind}.name = '{name}' (from {_origin(origins, kind + '.name')}): {exc}") from None
    core, body = _core_keys(kind, cls, block, origins)
    merged = validate_block(kind, body, cls.Config, origins, f"{kind} '{name}'")
    return OmegaConf.merge({"name": name}, OmegaConf.to_container(merged), core)


#: Keys of a plugin block that the core handles for every plugin of that kind, with their defaults
#: (:mod:`tracking_zoo.detector_output`); a plugin's ``Config`` need not declare them.
CORE_KEYS: dict[str, dict[str, float]] = {"detector": {"min_score": 0.0}}


def _core_keys(kind: str, cls: type, block: DictConfig | Mapping, origins: Mapping[str, str]) -> tuple[dict, DictConfig]:
    """(the core's keys of ``block`` with their defaults filled in, the block without those its
    plugin's ``Config`` does not declare itself); a ConfigError naming a bad value."""
    body = OmegaConf.create(OmegaConf.to_container(block, resolve=False) if isinstance(block, DictConfig) else dict(block))
    own = {f.name for f in dataclasses.fields(cls.Config)} if dataclasses.is_dataclass(cls.Config) else set()
    core: dict[str, float] = {}
    for key, default in CORE_KEYS.get(kind, {}).items():
        raw = body.get(key, default)
        if key not in own:
            body.pop(key, None)
        try:
            value = float(raw)
        except (TypeError, ValueError):
            value = float("nan")
        if not value >= 0:
            raise ConfigError(f"invalid value for '{kind}.{key}' (from {_origin(origins, kind + '.' + key)}): "
                              f"{raw!r}; a number >= 0 (0 keeps all)")
        core[key] = value
    return core, body


def validate(cfg: DictConfig, origins: Mapping[str, str]) -> DictConfig:
    """Check top-level keys and every plugin block; return the config with all defaults filled in."""
    for key in cfg.keys():
        if key not in TOP_KEYS:
            best = closest(str(key), TOP_KEYS)
            hint = f" Did you mean '{best}'?" if best else ""
            raise ConfigError(f"unknown key '{key}' (from {_origin(origins, str(key))}).{hint} Valid top-level keys: {', '.join(TOP_KEYS)}.")
    top = {k: cfg[k] for k in cfg.keys() if k not in BLOCK_KEYS}
    out = validate_block("top-level", top, TopLevel, origins, "an experiment")
    out = OmegaConf.create(OmegaConf.to_container(out))
    if "executor" in cfg and "mode" not in cfg:
        out.mode = "executor"
    if out.mode not in MODES:
        raise ConfigError(f"invalid value for 'mode' (from {_origin(origins, 'mode')}): '{out.mode}'; one of {', '.join(MODES)}")
    for kind in PLUGIN_KINDS:
        if kind not in cfg:
            continue
        out[kind] = validate_plugin_block(kind, cfg[kind], origins)
    if "eval" in cfg or (out.mode == "tracking" and _eval_schema() is not None):
        schema = _eval_schema()
        if schema is not None:
            out["eval"] = OmegaConf.to_container(validate_block("eval", cfg.get("eval", {}) or {}, schema, origins, "the eval block"))
        elif "eval" in cfg:
            out["eval"] = cfg["eval"]
    if "train" in cfg:
        out["train"] = cfg["train"]  # validated by the trainable plugin's TrainConfig (tz train)
    OmegaConf.set_struct(out, True)
    return out


def compose(path: str | Path, overrides: list[str] | None = None) -> DictConfig:
    """Load an experiment file, apply overrides, validate; returns a resolved, struct-mode DictConfig."""
    origins: dict[str, str] = {}
    cfg = load_file(path, origins)
    cfg = apply_overrides(cfg, list(overrides or []), origins)
    try:
        OmegaConf.resolve(cfg)
    except Exception as exc:  # OmegaConf's errors and the resolvers' own
        key = (getattr(exc, "full_key", None) or "").strip(".")
        at = f" '{key}'" if key else ""
        raise ConfigError(f"{path}: cannot resolve the interpolation{at}: {_first_line(exc)}") from None
    if "experiment" not in cfg:
        cfg.experiment = Path(str(path).rpartition(":")[2]).stem
    return validate(cfg, origins)


def plugin_config(kind: str, block: DictConfig) -> tuple[type, Any]:
    """The plugin class for ``block`` and its ``Config`` instance."""
    cls = registry.get(kind, str(block.name))
    merged = validate_block(kind, _core_keys(kind, cls, block, {})[1], cls.Config, {}, f"{kind} '{block.name}'")
    return cls, OmegaConf.to_object(merged)


def plugin_summary(kind: str, block: DictConfig) -> dict:
    """``{"name", <the plugin's summary_keys present in block>}``: the plugin's entry in summary.json.

    The keys are the plugin class's ``summary_keys``; a plugin that declares none (None) and an
    unregistered name get just the name.
    """
    out: dict[str, Any] = {"name": str(block.name)}
    try:
        keys = registry.get(kind, str(block.name)).summary_keys
    except TrackingZooError:
        return out
    if not keys:
        return out
    plain = OmegaConf.to_container(block, resolve=True) if isinstance(block, DictConfig) else dict(block)
    for key in keys:
        if key in plain:
            out[key] = plain[key]
    return out


def build(kind: str, block: DictConfig) -> Any:
    """Construct the plugin named by ``block.name`` with the block as its ``Config``; a detector
    gets the core's treatment of its output (:mod:`tracking_zoo.detector_output`)."""
    cls, cfg = plugin_config(kind, block)
    plugin = cls(cfg)
    if kind == "detector":
        from .detector_output import MIN_SCORE, attach

        core = _core_keys(kind, cls, block, {})[0]
        attach(plugin, core[MIN_SCORE])
    return plugin


def validate_train_block(cfg: DictConfig, schema_cls: type) -> Any:
    """Validate ``cfg.train`` against a plugin's ``TrainConfig``; returns the dataclass instance."""
    merged = validate_block("train", cfg.get("train", {}) or {}, schema_cls, {}, "the train block")
    return OmegaConf.to_object(merged)


def load_sweep(path: str | Path) -> tuple[str, Path, dict[str, list[str]], list[str]]:
    """Read a sweep file: returns (sweep name, base experiment path, {variant: overrides}, common overrides)."""
    path = Path(path).resolve()
    data = _read_yaml(path)
    allowed = {"sweep", "base", "variants", "overrides"}
    for key in data:
        if key not in allowed:
            best = closest(str(key), allowed)
            raise ConfigError(f"unknown key '{key}' in sweep file {path}." + (f" Did you mean '{best}'?" if best else "") + f" Valid keys: {', '.join(sorted(allowed))}.")
    if "base" not in data:
        raise ConfigError(f"sweep file {path} has no 'base' experiment")
    variants = data.get("variants") or {}
    if not isinstance(variants, dict) or not variants:
        raise ConfigError(f"sweep file {path}: 'variants' must be a non-empty mapping of name -> list of overrides")
    out: dict[str, list[str]] = {}
    for name, ovr in variants.items():
        ovr = ovr or []
        if not isinstance(ovr, (list, ListConfig)) or not all(isinstance(o, str) for o in ovr):
            raise ConfigError(f"sweep file {path}: variant '{name}' must be a list of key=value strings")
        out[str(name)] = list(ovr)
    common = list(data.get("overrides") or [])
    return str(data.get("sweep", path.stem)), path.parent / data["base"], out, common
