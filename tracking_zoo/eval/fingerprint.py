"""Fingerprints of sweep runs: what makes a run the same run.

A run's fingerprint document holds its fully resolved config (flattened to
``dotted.key: value``), the versions of the plugins it names
(``plugins.<kind>.<name>``) and the keys of the data it reads
(``data.<split>``: the name of the split's prepared folder, which the dataset
derives from its config and generator revision). Its id is a 16-hex-digit
sha256 of that document. A sweep records each run's document in ``sweep.json``
and its id in the run's ``fingerprint.json``; ``--resume`` trusts a finished
run only when the ids agree, and names the first key that differs when they
do not.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from typing import Any

FILE = "fingerprint.json"
PLUGIN_KINDS = ("dataset", "detector", "tracker", "executor")


def flatten(node: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a.b.c": leaf}`` of a nested mapping (lists are leaves)."""
    if isinstance(node, Mapping):
        out: dict[str, Any] = {}
        for k, v in node.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out if out or not prefix else {prefix: {}}
    return {prefix: node}


def plugin_versions(config: Mapping) -> dict[str, str | None]:
    """``{"<kind>.<name>": distribution version}`` of the plugins a plain config names."""
    from .. import registry

    out = {}
    for kind in PLUGIN_KINDS:
        block = config.get(kind)
        if isinstance(block, Mapping) and "name" in block:
            info = registry.available(kind).get(str(block["name"]))
            out[f"{kind}.{block['name']}"] = None if info is None else info.version
    return out


def document(config: Mapping, data_keys: Mapping[str, str]) -> dict:
    """The fingerprint document of a run: takes its plain resolved config and
    ``{split: data key}``; returns ``{"config", "plugins", "data"}`` (flat mappings)."""
    return {"config": flatten(config), "plugins": plugin_versions(config), "data": dict(data_keys)}


def fingerprint_id(doc: Mapping) -> str:
    """16 hex digits of the sha256 of a fingerprint document."""
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]


def first_difference(old: Mapping, new: Mapping) -> tuple[str, Any, Any] | None:
    """``(key, old value, new value)`` of the first key (``config.x``, ``plugins.x``, ``data.x``)
    where two fingerprint documents differ, or None when they are equal."""
    for part in ("config", "plugins", "data"):
        a, b = old.get(part) or {}, new.get(part) or {}
        for key in sorted(set(a) | set(b)):
            if a.get(key, "<absent>") != b.get(key, "<absent>"):
                label = key if part == "config" else f"{part}.{key}"
                return label, a.get(key, "<absent>"), b.get(key, "<absent>")
    return None
