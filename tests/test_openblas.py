"""The OpenBLAS kernels pinned for the experiments (lwprfq.utils.openblas)."""

import math
import os
import platform
import warnings

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from lwprfq.fitted_q.baselines.lspi import _gaussians
from lwprfq.utils import openblas as _openblas


@pytest.fixture
def no_choice(monkeypatch):
    monkeypatch.delenv("OPENBLAS_CORETYPE", raising=False)
    monkeypatch.setattr(_openblas.platform, "machine", lambda: "x86_64")
    monkeypatch.setattr(_openblas, "_has_avx2_fma", lambda: True)


def test_pin_sets_the_records_kernels_on_x86_with_avx2(no_choice):
    _openblas.pin_kernels()
    assert os.environ["OPENBLAS_CORETYPE"] == _openblas.KERNELS


def test_pin_keeps_the_users_choice(no_choice, monkeypatch):
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Sandybridge")
    _openblas.pin_kernels()
    assert os.environ["OPENBLAS_CORETYPE"] == "Sandybridge"


@pytest.mark.parametrize("machine, avx2", [("aarch64", True), ("x86_64", False)])
def test_pin_leaves_cpus_without_the_kernels_alone(no_choice, monkeypatch, machine, avx2):
    monkeypatch.setattr(_openblas.platform, "machine", lambda: machine)
    monkeypatch.setattr(_openblas, "_has_avx2_fma", lambda: avx2)
    _openblas.pin_kernels()
    assert "OPENBLAS_CORETYPE" not in os.environ


def test_check_warns_once_about_other_kernels(monkeypatch):
    import threadpoolctl

    monkeypatch.setattr(threadpoolctl, "threadpool_info",
                        lambda: [{"internal_api": "openblas", "architecture": "SkylakeX"}])
    _openblas.check_kernels.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="SkylakeX kernels"):
            _openblas.check_kernels()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            _openblas.check_kernels()  # once per process
    finally:
        _openblas.check_kernels.cache_clear()


@pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64") or not _openblas._has_avx2_fma(),
                    reason="the kernels are pinned on x86-64 CPUs with AVX2 and FMA only")
def test_this_process_runs_the_pinned_kernels():
    # the test-suite's workers inherit the pin from conftest.py's import of lwprfq
    kernels = {info.get("architecture") for info in threadpool_info() if info.get("internal_api") == "openblas"}
    assert kernels == {_openblas.KERNELS}


def test_gaussians_are_the_c_librarys_exp():
    sq = np.random.default_rng(0).uniform(0.0, 50.0, (300, 7))
    expected = np.array([[math.exp(-0.5 * v) for v in row] for row in sq])
    assert np.array_equal(_gaussians(sq), expected)


def test_a_plain_import_leaves_the_process_alone_and_the_command_line_pins():
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    probe = ("import os, sys; import lwprfq; from lwprfq import LWPR; "
             "print(os.environ.get('OPENBLAS_CORETYPE'), 'numpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True).stdout
    assert out.split() == ["None", "True"]  # LWPR loads numpy, and nothing sets the variable
    probe = "import os, sys; import lwprfq.__main__; print(os.environ.get('OPENBLAS_CORETYPE'), 'numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True).stdout
    pinned = platform.machine().lower() in ("x86_64", "amd64") and _openblas._has_avx2_fma()
    assert out.split() == [_openblas.KERNELS if pinned else "None", "False"]  # pinned before numpy loads
