"""Checkpoint files of the gnn tracker: ``<name>.pt`` + ``manifest.json`` beside it.

The manifest records the architecture and training config, the data format
version, the git commit, steps, wall time, final losses, val figures and the
sha256 of the weights file. Loading verifies size, sha256 and architecture and
raises :class:`tracking_zoo.errors.CheckpointError` on any mismatch or
truncation. Files are written to a temp name and renamed into place.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path
from typing import Any

from tracking_zoo.atomic import atomic_write_bytes, sha256_file
from tracking_zoo.errors import CheckpointError

FORMAT = "tz-gnn-checkpoint"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"


def save_checkpoint(path: Path, payload: dict[str, Any], manifest: dict[str, Any], manifest_path: Path | None = None) -> dict:
    """Write ``payload`` (torch-serialisable: ``state_dict``, ``arch`` ...) and its manifest.

    The manifest gets format, file name, bytes and sha256 added; returns it.
    ``manifest_path`` defaults to ``manifest.json`` beside the weights. A folder holds one
    checkpoint: a manifest there that describes another file is a CheckpointError, nothing written.
    """
    import torch

    mpath = manifest_path or path.with_name(MANIFEST)
    if mpath.is_file():
        try:
            other = json.loads(mpath.read_text()).get("file")
        except (ValueError, AttributeError):
            other = None
        if other not in (None, path.name):
            raise CheckpointError(f"{mpath} is the manifest of {other}: give checkpoint {path.name} a folder of its own")
    buf = io.BytesIO()
    torch.save(payload, buf)
    data = buf.getvalue()
    atomic_write_bytes(path, data)
    full = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "file": path.name,
        "bytes": len(data),
        "sha256": hashlib.sha256(data).hexdigest(),
        **manifest,
    }
    atomic_write_bytes(mpath, (json.dumps(full, indent=2) + "\n").encode())
    return full


def read_manifest(path: Path) -> dict:
    """The manifest beside the weights file ``path``; CheckpointError when missing or not for this file."""
    mpath = path.with_name(MANIFEST)
    if not mpath.is_file():
        raise CheckpointError(f"checkpoint {path}: no {MANIFEST} beside it")
    try:
        manifest = json.loads(mpath.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{mpath}: cannot read the manifest ({exc})") from None
    if manifest.get("format") != FORMAT:
        raise CheckpointError(f"{mpath}: not a gnn checkpoint manifest (format {manifest.get('format')!r})")
    if manifest.get("format_version", 0) > FORMAT_VERSION:
        raise CheckpointError(f"{mpath}: format_version {manifest['format_version']} is newer than this code ({FORMAT_VERSION})")
    if manifest.get("file") != path.name:
        raise CheckpointError(f"{mpath}: describes {manifest.get('file')!r}, not {path.name!r}")
    return manifest


def load_checkpoint(path: Path, arch: dict | None = None) -> tuple[dict, dict]:
    """Verify and load a checkpoint; returns (payload, manifest).

    Raises CheckpointError when the file is missing, truncated, fails its sha256,
    or (when ``arch`` is given) was built with a different architecture.
    """
    import torch

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist (train one with 'tz train tracker configs/train/gnn.yaml')")
    manifest = read_manifest(path)
    size = path.stat().st_size
    if size != manifest.get("bytes"):
        raise CheckpointError(f"checkpoint {path}: {size} bytes, the manifest says {manifest.get('bytes')} (truncated?)")
    digest = sha256_file(path)
    if digest != manifest.get("sha256"):
        raise CheckpointError(f"checkpoint {path}: sha256 {digest[:12]}... does not match the manifest's {str(manifest.get('sha256'))[:12]}...")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for corrupt files
        raise CheckpointError(f"checkpoint {path}: cannot be read ({type(exc).__name__}: {exc})") from None
    if arch is not None:
        diff = arch_mismatch(payload.get("arch", {}), arch)
        if diff:
            desc = ", ".join(f"{k}: checkpoint {a!r} vs config {b!r}" for k, (a, b) in diff.items())
            raise CheckpointError(f"checkpoint {path} does not fit tracker.model ({desc})")
    return payload, manifest


def arch_mismatch(stored: dict, arch: dict) -> dict:
    """The keys whose value differs between a checkpoint's ``stored`` architecture and ``arch``, as
    {key: (stored value, arch value)}. An option added after a checkpoint was written is absent
    from it and counts as off (0 / False), which is what every such option defaults to; an option
    the checkpoint has and this code no longer knows must be off in it (value None here)."""
    out = {k: (stored.get(k), v) for k, v in arch.items() if (stored[k] if k in stored else type(v)()) != v}
    out.update({k: (v, None) for k, v in stored.items() if k not in arch and v})
    return out


def update_manifest(path: Path, **fields: Any) -> dict:
    """Merge ``fields`` into the manifest beside weights ``path`` (e.g. val figures measured later).

    The weights and their sha256 are untouched; the manifest is rewritten atomically.
    """
    path = Path(path)
    manifest = read_manifest(path)
    for key, value in fields.items():
        if isinstance(value, dict) and isinstance(manifest.get(key), dict):
            manifest[key] = {**manifest[key], **value}
        else:
            manifest[key] = value
    atomic_write_bytes(path.with_name(MANIFEST), (json.dumps(manifest, indent=2) + "\n").encode())
    return manifest
