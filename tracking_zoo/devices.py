"""One rule for ``device`` options: ``auto``, ``cpu``, ``cuda`` or ``cuda:N``."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from .errors import ConfigError

if TYPE_CHECKING:
    import torch

DeviceSpec = Literal["auto", "cpu", "cuda"] | str


def resolve_device(spec: str, key: str = "device") -> "torch.device":
    """The torch device a ``device`` option names.

    ``auto`` is the first CUDA device when torch sees one, else the CPU; ``cpu``, ``cuda`` and
    ``cuda:N`` are taken as they are. Raises :class:`ConfigError` naming ``key`` for anything else,
    and for a CUDA device on a machine without one.
    """
    import torch

    value = str(spec).strip().lower()
    if value == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if value == "cpu":
        return torch.device("cpu")
    if value == "cuda" or (value.startswith("cuda:") and value[5:].isdigit()):
        if not torch.cuda.is_available():
            raise ConfigError(f"{key}={spec}: no CUDA device is available here (use auto or cpu)")
        return torch.device(value)
    raise ConfigError(f"{key}={spec}: expected auto, cpu, cuda or cuda:N")
