"""Thread counts that keep runs bit-reproducible.

open3d runs RANSAC draws and ICP sums on several threads in no fixed order, so on
more than one thread the same inputs give results that differ from run to run
(RANSAC: another plane; ICP: the last bits, which a 40-frame sequence amplifies).
On one thread both are reproducible, seeded RANSAC included. Plugins that call
open3d take a ``threads`` (or ``num_threads``) setting and pass it here.
"""

from __future__ import annotations


def set_open3d_threads(n: int) -> None:
    """Set open3d's process-wide thread count to n (> 0); n = 0 leaves open3d's default."""
    if n < 0:
        from .errors import ConfigError

        raise ConfigError(f"open3d thread count must be >= 0, got {n}")
    if n:
        import open3d as o3d

        o3d.utility.set_max_threads(int(n))
