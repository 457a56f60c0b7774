"""Progress bars for long work; silenced globally by ``tz --quiet``."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")
_quiet = False


def set_quiet(quiet: bool) -> None:
    """Silence (True) or enable (False) every progress bar and status line."""
    global _quiet
    _quiet = quiet


def is_quiet() -> bool:
    """Whether progress output is silenced."""
    return _quiet


def track(items: Iterable[T], description: str, total: int | None = None) -> Iterator[T]:
    """Iterate ``items`` with a rich progress bar on stderr (nothing when quiet)."""
    if _quiet:
        yield from items
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
    from rich.console import Console

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=False) as bar:
        yield from bar.track(items, total=total, description=description)


def status(message: str) -> None:
    """Print one status line on stderr (nothing when quiet)."""
    if not _quiet:
        import sys

        print(message, file=sys.stderr, flush=True)
