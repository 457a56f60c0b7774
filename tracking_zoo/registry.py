"""Plugin discovery and lookup on pluggy.

Plugins are found through the entry-point group ``tracking_zoo`` (built-ins
use the same path as third-party packages). ``TRACKING_ZOO_PLUGINS`` selects
which entry points load: unset = all, empty = none, a comma list = only those.
A broken entry point is caught and recorded (see :func:`failed`), never fatal.
"""

from __future__ import annotations

import dataclasses
import os
import traceback
from dataclasses import dataclass
from importlib import metadata
from typing import Any

import pluggy

from . import hookspecs
from .errors import DuplicatePluginError, PluginError, UnknownPluginError, did_you_mean
from .interfaces import Dataset, Detector, Executor, Plugin, Tracker

KINDS: dict[str, tuple[str, type[Plugin]]] = {
    "detector": ("register_detectors", Detector),
    "tracker": ("register_trackers", Tracker),
    "executor": ("register_executors", Executor),
    "dataset": ("register_datasets", Dataset),
}
ENV_VAR = "TRACKING_ZOO_PLUGINS"


@dataclass(frozen=True)
class PluginInfo:
    """A registered plugin class with where it came from."""

    kind: str
    name: str
    cls: type
    distribution: str
    version: str

    @property
    def description(self) -> str:
        """The first line of the plugin class's docstring ("" without one)."""
        doc = (self.cls.__doc__ or "").strip()
        return doc.splitlines()[0].strip() if doc else ""


@dataclass(frozen=True)
class FailedPlugin:
    """An entry point that could not be loaded or registered."""

    entry_point: str
    distribution: str
    error: str


pm = pluggy.PluginManager(hookspecs.PROJECT)
pm.add_hookspecs(hookspecs)
_loaded = False
_failed: list[FailedPlugin] = []
_dist_of_plugin: dict[int, tuple[str, str]] = {}


def _selected() -> set[str] | None:
    value = os.environ.get(ENV_VAR)
    if value is None:
        return None
    return {v.strip() for v in value.split(",") if v.strip()}


def load_plugins() -> None:
    """Load every selected entry point once; record failures instead of raising."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    selected = _selected()
    for ep in metadata.entry_points(group=hookspecs.PROJECT):
        if selected is not None and ep.name not in selected:
            continue
        dist = ep.dist.name if ep.dist is not None else "<unknown>"
        version = ep.dist.version if ep.dist is not None else "?"
        if pm.has_plugin(ep.name):
            continue
        try:
            module = ep.load()
            pm.register(module, name=ep.name)
        except Exception as exc:  # a broken plugin must not take down the host
            err = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            _failed.append(FailedPlugin(f"{ep.name} = {ep.value}", dist, err))
            continue
        _dist_of_plugin[id(module)] = (dist, version)
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        _failed.append(FailedPlugin(str(exc.plugin), "<unknown>", str(exc)))


def failed() -> list[FailedPlugin]:
    """Entry points that failed to load, with their errors."""
    load_plugins()
    return list(_failed)


def _origin(plugin: object) -> tuple[str, str]:
    if id(plugin) in _dist_of_plugin:
        return _dist_of_plugin[id(plugin)]
    module = getattr(plugin, "__module__", None) or getattr(plugin, "__name__", "?")
    return (f"<registered: {module}>", "?")


def available(kind: str) -> dict[str, PluginInfo]:
    """All registered plugins of ``kind`` ("detector", "tracker", ...), by name."""
    if kind not in KINDS:
        raise PluginError(f"unknown plugin kind '{kind}'; kinds are: {', '.join(KINDS)}")
    load_plugins()
    hook_name, base = KINDS[kind]
    found: dict[str, PluginInfo] = {}
    for impl in getattr(pm.hook, hook_name).get_hookimpls():
        dist, version = _origin(impl.plugin)

        def register(cls: type, _dist: str = dist, _version: str = version) -> None:
            _check_class(kind, base, cls, _dist)
            if cls.name in found and found[cls.name].cls is not cls:
                other = found[cls.name].distribution
                raise DuplicatePluginError(
                    f"two plugins register the {kind} name '{cls.name}': {other} and {_dist}. "
                    f"Uninstall one, or select plugins with {ENV_VAR}."
                )
            found[cls.name] = PluginInfo(kind, cls.name, cls, _dist, _version)

        impl.function(register=register)
    return dict(sorted(found.items()))


def _check_class(kind: str, base: type, cls: Any, dist: str) -> None:
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise PluginError(f"{dist} registered {cls!r} as a {kind}, but it does not subclass {base.__name__}")
    if not isinstance(getattr(cls, "name", None), str) or not cls.name:
        raise PluginError(f"{dist}: {kind} class {cls.__name__} has no 'name'")
    if not dataclasses.is_dataclass(getattr(cls, "Config", None)):
        raise PluginError(f"{dist}: {kind} '{cls.name}' has no dataclass 'Config'")
    _check_trainable(kind, cls, dist)


def _check_trainable(kind: str, cls: type, dist: str) -> None:
    """A trainable class declares both halves of :meth:`Plugin.train`'s interface, or neither."""
    schema = getattr(cls, "TrainConfig", None)
    overrides = getattr(cls.train, "__func__", None) is not Plugin.train.__func__
    if schema is not None and not dataclasses.is_dataclass(schema):
        raise PluginError(f"{dist}: {kind} '{cls.name}': TrainConfig must be a dataclass, got {schema!r}")
    if (schema is not None) != overrides:
        have, lack = ("TrainConfig", "a train classmethod") if schema is not None else ("a train method", "TrainConfig")
        raise PluginError(f"{dist}: {kind} '{cls.name}' declares {have} but not {lack}; a trainable plugin needs both")


def get(kind: str, name: str) -> type:
    """The plugin class of ``kind`` registered as ``name``; a helpful error if none."""
    plugins = available(kind)
    if name in plugins:
        return plugins[name].cls
    names = ", ".join(plugins) or "(none)"
    msg = f"Unknown {kind} '{name}'.{did_you_mean(name, plugins)} Available {kind}s: {names}."
    broken = failed()
    if broken:
        msg += " Failed to load: " + "; ".join(f"{f.entry_point} ({f.error})" for f in broken) + "."
    msg += " See 'tz plugins'."
    raise UnknownPluginError(msg)


def describe(descriptions: bool = False) -> dict[str, list[dict[str, str]]]:
    """The ``tz plugins --json`` document; with ``descriptions`` each plugin also has its
    ``description`` (its class docstring's first line), which the plain listing prints."""
    out: dict[str, list[dict[str, str]]] = {}
    for kind in KINDS:
        out[kind] = [
            {"name": p.name, "distribution": p.distribution, "version": p.version}
            | ({"description": p.description} if descriptions else {})
            for p in available(kind).values()
        ]
    out["failed"] = [dataclasses.asdict(f) for f in failed()]
    return out


def reset_for_tests() -> None:
    """Forget loaded entry points and failures (tests only)."""
    global _loaded
    for name, plugin in list(pm.list_name_plugin()):
        pm.unregister(plugin)
    _failed.clear()
    _dist_of_plugin.clear()
    _loaded = False
