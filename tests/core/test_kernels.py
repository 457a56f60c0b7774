"""The OpenBLAS kernel pin: set before numpy loads, kept when the user set one, off on request."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tracking_zoo import kernels

PROBE = ("import tracking_zoo, os, threadpoolctl; "
         "print(os.environ.get('OPENBLAS_CORETYPE'), "
         "sorted({i.get('architecture') for i in threadpoolctl.threadpool_info() if i['internal_api'] == 'openblas'}))")


def _probe(**env) -> str:
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", kernels.ENV)}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**clean, **env}, capture_output=True, text=True, check=True)
    return out.stdout.strip()


needs_avx2 = pytest.mark.skipif(not set(kernels.NEEDS) <= kernels.cpu_flags(), reason="the CPU lacks AVX2 + FMA")


@needs_avx2
def test_importing_tracking_zoo_pins_openblas_to_the_portable_kernel():
    assert _probe() == f"{kernels.KERNEL} ['{kernels.KERNEL}']"


@needs_avx2
def test_a_kernel_the_user_chose_is_kept():
    assert _probe(OPENBLAS_CORETYPE="Sandybridge") == "Sandybridge ['Sandybridge']"


def test_the_pin_can_be_turned_off():
    assert _probe(**{kernels.ENV: "0"}).startswith("None ")


def test_no_pin_on_a_cpu_without_avx2(monkeypatch):
    monkeypatch.delenv("OPENBLAS_CORETYPE", raising=False)
    monkeypatch.delenv(kernels.ENV, raising=False)
    monkeypatch.setattr(kernels, "cpu_flags", lambda: {"sse4_2"})
    assert kernels.pin_openblas_kernel() is None and "OPENBLAS_CORETYPE" not in os.environ


def test_openmp_threads_wait_passively_unless_told_otherwise():
    probe = "import tracking_zoo, os; print(os.environ['OMP_WAIT_POLICY'])"
    clean = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    run = lambda env: subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,  # noqa: E731
                                     check=True).stdout.strip()
    assert run(clean) == "PASSIVE"
    assert run({**clean, "OMP_WAIT_POLICY": "ACTIVE"}) == "ACTIVE"
