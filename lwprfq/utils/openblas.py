"""One set of OpenBLAS kernels on every x86-64 CPU, so LSPI's records do not depend on the CPU.

OpenBLAS picks its kernels for the CPU it loads on (SkylakeX on Intel CPUs
with AVX-512, Haswell on AMD's Zen), and they round matrix products
differently.  LSPI's solves amplify the last digit into different
policies: its records made on an Intel CPU with AVX-512 and recomputed on
an AMD EPYC differed in 56 of 1136 (all LSPI's), Table II's 4-noise mean
balance time 639 steps on the Intel CPU and 1100 on the AMD one.  lwprfq
therefore asks for OpenBLAS's Haswell kernels (AVX2 and FMA) on every
x86-64 CPU that has AVX2 and FMA.  (numpy's float64 ``exp``, which is
CPU-dispatched too, is kept out of LSPI's features: see
``lwprfq.fitted_q.baselines.lspi._gaussians``.)

OpenBLAS reads the choice, ``OPENBLAS_CORETYPE``, once, when numpy or
scipy first loads it, so it has to be in the environment before that:
importing lwprfq sets it (:func:`pin_kernels`) for its own process, if
numpy is not loaded yet, and for every process started after it (joblib's
workers, the notebooks' kernels under the test-suite).  A value already in
the environment is the user's choice and is kept.  A process whose
OpenBLAS runs other kernels gets a warning from :func:`check_kernels`
when it runs an experiment: its LSPI records may differ from the
committed ones.
"""

from __future__ import annotations

import functools
import os
import platform
import warnings

#: The kernels the committed records were computed with.
KERNELS = "Haswell"


def _has_avx2_fma() -> bool:
    """Whether the CPU has AVX2 and FMA, from /proc/cpuinfo (False where it cannot tell)."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
                    return {"avx2", "fma"} <= flags
    except OSError:
        pass
    return False


def pin_kernels() -> None:
    """Put ``OPENBLAS_CORETYPE=Haswell`` in the environment, unless it is set or the CPU cannot run them."""
    if "OPENBLAS_CORETYPE" in os.environ:
        return
    if platform.machine().lower() in ("x86_64", "amd64") and _has_avx2_fma():
        os.environ["OPENBLAS_CORETYPE"] = KERNELS


@functools.cache
def check_kernels() -> None:
    """Warn, once per process, if a loaded OpenBLAS runs other kernels than the records'."""
    from threadpoolctl import threadpool_info

    others = sorted({str(info.get("architecture")) for info in threadpool_info()
                     if info.get("internal_api") == "openblas" and info.get("architecture") != KERNELS})
    if others:
        warnings.warn(f"OpenBLAS runs its {', '.join(others)} kernels, not the {KERNELS} kernels the committed "
                      "records were computed with, so LSPI's records may differ from them; set "
                      f"OPENBLAS_CORETYPE={KERNELS} in the environment before numpy is imported "
                      "(importing lwprfq first does it)", RuntimeWarning, stacklevel=2)
