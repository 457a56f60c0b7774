"""Checkpoint files with a manifest: save (atomic) and load (sha256, truncation and architecture checks).

A checkpoint ``X.pt`` holds ``{"format", "version", "net", "state_dict"}``; its
manifest is ``manifest.json`` in the same folder when that names ``X.pt`` (the
shipped one), else ``X.json``. The manifest records the training config, data
format version, project commit, steps, wall time, final losses, val AP and the
file's sha256, which :func:`load` checks before unpickling anything.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from tracking_zoo.atomic import atomic_path, atomic_write_text, sha256_file
from tracking_zoo.errors import CheckpointError

from . import ARCHITECTURE_KEYS, NetConfig

FORMAT = "tz-graspnet-checkpoint"
VERSION = 1


def manifest_path(ckpt: Path) -> Path:
    """Where the manifest of ``ckpt`` lives (see the module docstring)."""
    shared = ckpt.parent / "manifest.json"
    if shared.exists():
        try:
            if json.loads(shared.read_text()).get("file") == ckpt.name:
                return shared
        except (OSError, ValueError):
            pass
    return ckpt.with_suffix(".json")


def save(path: Path, state_dict: dict, net: NetConfig, manifest: dict[str, Any], shared_manifest: bool = False,
         extra: dict[str, Any] | None = None) -> Path:
    """Write checkpoint ``path`` and its manifest (both via temp + rename); returns the manifest path.

    ``manifest`` gets ``file``, ``sha256``, ``bytes``, ``format``, ``version`` and ``net`` added;
    ``extra`` (e.g. optimizer state) goes into the checkpoint file only.
    With ``shared_manifest`` the manifest is ``manifest.json`` in the folder.
    """
    import torch

    path = Path(path)
    blob = {"format": FORMAT, "version": VERSION, "net": dataclasses.asdict(net), "state_dict": state_dict}
    blob.update(extra or {})
    with atomic_path(path) as tmp:
        torch.save(blob, tmp)
    info = dict(manifest)
    info.update(file=path.name, sha256=sha256_file(path), bytes=path.stat().st_size, format=FORMAT, version=VERSION,
                net=dataclasses.asdict(net))
    mpath = path.parent / "manifest.json" if shared_manifest else path.with_suffix(".json")
    atomic_write_text(mpath, json.dumps(info, indent=2) + "\n")
    return mpath


def load(path: Path, expected: NetConfig | None = None) -> tuple[dict, NetConfig, dict]:
    """Read and verify a checkpoint -> (blob, its NetConfig, manifest).

    Raises :class:`CheckpointError` when the file or manifest is missing, the sha256
    differs (e.g. a truncated or replaced file), the file cannot be unpickled, or
    ``expected``'s architecture fields differ from the checkpoint's.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    mpath = manifest_path(path)
    try:
        manifest = json.loads(mpath.read_text())
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path} has no manifest (looked for {mpath})") from None
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"manifest {mpath} of checkpoint {path} is unreadable: {exc}") from None
    want = manifest.get("sha256")
    got = sha256_file(path)
    if want != got:
        size = path.stat().st_size
        hint = f" (file has {size} bytes, manifest says {manifest.get('bytes')}: truncated?)" if size != manifest.get("bytes") else ""
        raise CheckpointError(f"checkpoint {path} fails its sha256 check: manifest {mpath} says {want}, file is {got}{hint}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means a corrupt file
        raise CheckpointError(f"checkpoint {path} cannot be read: {exc}") from None
    if not isinstance(blob, dict) or blob.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a graspnet checkpoint (format {blob.get('format') if isinstance(blob, dict) else type(blob).__name__})")
    if blob.get("version", 0) > VERSION:
        raise CheckpointError(f"checkpoint {path} has format version {blob['version']}, this code reads <= {VERSION}")
    try:
        net = NetConfig(**blob["net"])
    except TypeError as exc:
        raise CheckpointError(f"checkpoint {path}: network config does not fit this code: {exc}") from None
    if expected is not None:
        check_architecture(net, expected, str(path))
    return blob, net, manifest


def check_architecture(found: NetConfig, expected: NetConfig, where: str) -> None:
    """CheckpointError naming the first architecture field that differs."""
    for key in ARCHITECTURE_KEYS:
        a, b = getattr(found, key), getattr(expected, key)
        if list(a) != list(b) if isinstance(a, (list, tuple)) else a != b:
            raise CheckpointError(f"checkpoint {where} has {key}={a}, the network expects {key}={b}")


def load_into(net_module, blob: dict, where: str) -> None:
    """Load ``blob['state_dict']`` strictly into a module; CheckpointError on any mismatch."""
    try:
        net_module.load_state_dict(blob["state_dict"], strict=True)
    except (RuntimeError, KeyError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise CheckpointError(f"checkpoint {where} does not fit the graspnet architecture: {first}") from None
