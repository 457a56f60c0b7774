"""Process settings for the numeric libraries, made before they load: one BLAS kernel on
every machine, and OpenMP threads that sleep rather than spin when they wait.

OpenBLAS (numpy's and scipy's BLAS) picks a kernel for the CPU it finds (Haswell,
SkylakeX, Zen, Sandybridge, ...), and the kernels round differently in the last
bit. The generated benchmark data turns those bits into other choices: the same
quickstart split generated with OpenBLAS's Sandybridge kernel instead of its
Haswell one had other reference grasps in all three sequences and 1660 of 34579
candidate presences flipped (docs/reliability.md). With the kernel pinned to
Haswell (AVX2 + FMA, on every x86-64 CPU since 2013), machines that have it agree.

OpenMP (torch's and open3d's thread pools) spins a waiting thread by default. On a
shared machine with more runnable threads than cores the spinning threads take
the cores the working ones need: gnn's update on 2 threads took 8.1 s per frame,
and 1.0 s with ``OMP_WAIT_POLICY=PASSIVE`` (``tz bench detector.name=antipodal
tracker.name=gnn --ms 1024``, two runs minutes apart, load average 18-20 on 2 cores). :func:`passive_omp_wait` sets it unless the
environment already does; results are unchanged (only idle threads behave
differently).

Both must run before numpy / torch are first imported (``tracking_zoo/__init__.py`` calls them
first); an ``OPENBLAS_CORETYPE`` already set is kept, and
``TRACKING_ZOO_PORTABLE_BLAS=0`` turns the pin off. Child processes (Ray workers,
subprocesses) inherit it through the environment.
"""

from __future__ import annotations

import os
import platform

ENV = "TRACKING_ZOO_PORTABLE_BLAS"
KERNEL = "Haswell"
NEEDS = ("avx2", "fma")


def cpu_flags() -> set[str]:
    """The CPU's feature flags (Linux: ``/proc/cpuinfo``); empty where unknown."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def pin_openblas_kernel() -> str | None:
    """Set ``OPENBLAS_CORETYPE`` to the portable kernel where the CPU runs it; returns the kernel in force
    (None: left to OpenBLAS, on a CPU without AVX2 + FMA, a non-x86 machine, or with the pin turned off)."""
    if os.environ.get(ENV, "1") == "0":
        return os.environ.get("OPENBLAS_CORETYPE")
    if "OPENBLAS_CORETYPE" in os.environ:
        return os.environ["OPENBLAS_CORETYPE"]
    if platform.machine().lower() not in ("x86_64", "amd64") or not set(NEEDS) <= cpu_flags():
        return None
    os.environ["OPENBLAS_CORETYPE"] = KERNEL
    return KERNEL


def passive_omp_wait() -> str:
    """Set ``OMP_WAIT_POLICY=PASSIVE`` unless the environment sets a policy; returns the policy in force."""
    return os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
