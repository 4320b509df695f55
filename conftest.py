"""Test-session setup shared by tests/ and the notebooks run by nbval.

The notebooks read the committed records; under the test-suite they must
compute nothing.  Every session therefore gets a scratch copy of
``data/results`` (so that nothing the notebooks do can write into the
repository) and ``LWPRFQ_REQUIRE_RECORDS=1``: a notebook that asks for a
record missing from that copy fails, naming the record and the command
that computes it (``lwprfq.experiments.runner.MissingRecordsError``).
The notebooks' kernels and the xdist workers inherit both variables, and
the OpenBLAS kernels pinned here before numpy loads.  A caller that sets
``LWPRFQ_RESULTS`` keeps its own folder.

The recomputation lives in one test, ``tests/test_check_tiers.py``: the
quick tier of ``reproduce --check``, or the full tier with
``LWPRFQ_FULL_CHECK=1``.

The suite runs on two pytest-xdist workers (``-n 2`` in pyproject.toml):
all notebooks go to one worker, in order; the tests share the other.
"""

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from lwprfq.utils.openblas import pin_kernels

pin_kernels()  # before numpy loads, for this process, the workers and the notebooks' kernels

COMMITTED = Path(__file__).resolve().parent / "data" / "results"

if not os.environ.get("LWPRFQ_RESULTS"):
    scratch = Path(tempfile.mkdtemp(prefix="lwprfq-results-")) / "results"
    shutil.copytree(COMMITTED, scratch)
    os.environ["LWPRFQ_RESULTS"] = str(scratch)
os.environ.setdefault("LWPRFQ_REQUIRE_RECORDS", "1")


def pytest_configure(config):
    """Compile LWPR's kernels into numba's on-disk cache once, in the controlling process, before the workers start.

    On a fresh clone the cache is empty, and every process that needs a kernel first (the two xdist workers, the
    notebooks' kernels, the check tier's and the Dask cluster's workers) would compile it at the same time on the
    same two cores; compiled here once (about 30 s), they all load it.
    """
    if os.environ.get("PYTEST_XDIST_WORKER") is None:
        _compile_kernels()


def _compile_kernels():
    import numpy as np

    from lwprfq import LWPR, FittedQ, LWPRRegressor, MountainCar, OnlineFittedQ, random_trajectories

    data = random_trajectories(MountainCar(), 5, 50, rng=np.random.default_rng(0))
    for learner in (FittedQ(LWPRRegressor(d=25.0), max_iterations=2),
                    FittedQ(LWPRRegressor(d=25.0, update_D=True, penalty=1e-4), max_iterations=2),
                    OnlineFittedQ(LWPRRegressor(d=25.0), max_iterations=2)):
        learner.fit(data)
    X = np.random.default_rng(0).normal(size=(50, 2))
    LWPR(2).fit(X, X[:, 0]).predict(X[:3])


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group("notebooks"))
