"""Thread counts of the libraries underneath: open3d (reproducibility) and BLAS (speed).

open3d runs RANSAC draws and ICP sums on several threads in no fixed order, so on
more than one thread the same inputs give results that differ from run to run
(RANSAC: another plane; ICP: the last bits, which a 40-frame sequence amplifies).
On one thread both are reproducible, seeded RANSAC included. Plugins that call
open3d take a ``threads`` (or ``num_threads``) setting and pass it here.

numpy's BLAS gains nothing on products with an inner dimension of 3 and, on a
shared machine, its spinning threads made them up to 10x slower (measured on 2
busy cores): the grasp geometry code runs them under :func:`single_blas_thread`.
"""

from __future__ import annotations

import contextlib


def single_blas_thread():
    """Context manager limiting BLAS to one thread (a no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional dependency
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def set_open3d_threads(n: int) -> None:
    """Set open3d's process-wide thread count to n (> 0); n = 0 leaves open3d's default."""
    if n < 0:
        from .errors import ConfigError

        raise ConfigError(f"open3d thread count must be >= 0, got {n}")
    if n:
        import open3d as o3d

        o3d.utility.set_max_threads(int(n))
