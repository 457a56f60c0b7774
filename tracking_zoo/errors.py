"""Exception types for user-facing errors.

Every error a user can cause (bad config, unknown plugin, corrupt file) is a
:class:`TrackingZooError`; the CLI prints its message as one paragraph and
exits non-zero, and shows a traceback only under ``--debug``.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class TrackingZooError(Exception):
    """Base class of every error caused by user input, not by a bug."""


class ConfigError(TrackingZooError):
    """A config file or override is invalid (unknown key, wrong type, missing file)."""


class PluginError(TrackingZooError):
    """A plugin could not be found, loaded or registered."""


class UnknownPluginError(PluginError, LookupError):
    """No plugin of the requested kind has the requested name."""


class DuplicatePluginError(PluginError):
    """Two distributions register a plugin of the same kind under the same name."""


class DataError(TrackingZooError):
    """A data file or folder is missing, incomplete, corrupt or from a newer format."""


class DataWarning(UserWarning):
    """Something in the user's data was skipped or repaired, and the run goes on (named in the message)."""


class InputError(TrackingZooError):
    """An array given to the library is malformed (shape, NaN, non-orthonormal rotation)."""


class CheckpointError(TrackingZooError):
    """A checkpoint is truncated, fails its sha256, or does not fit the architecture."""


def closest(name: str, candidates: Iterable[str]) -> str | None:
    """Return the candidate closest to ``name`` (difflib ratio >= 0.6), or None."""
    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return match[0] if match else None


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """Return " Did you mean 'x'?" for the closest candidate, or an empty string."""
    best = closest(name, candidates)
    return f" Did you mean '{best}'?" if best else ""
