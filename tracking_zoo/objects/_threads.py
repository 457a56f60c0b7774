"""Run numpy's BLAS single-threaded inside the objects code.

The products here have an inner dimension of 3; a multi-threaded BLAS gains nothing on them and,
on a shared machine, its spinning threads made them up to 10x slower (measured on 2 busy cores).
Uses threadpoolctl when installed, else does nothing.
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
