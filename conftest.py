"""Test-session setup shared by tests/ and the notebooks run by nbval.

The notebooks run the paper's experiments; under the test-suite they must
recompute them, not reload the records committed under data/results.  Unless
the caller chose a folder, every session therefore gets an empty one, which
the notebooks' kernels inherit through the environment.

The suite runs on two pytest-xdist workers (``-n 2`` in pyproject.toml):
all notebooks go to one worker, in order, since later notebooks read the
records earlier ones computed; the tests share the other.  The tests'
single process (most of it numba compiling kernels) then overlaps the
notebooks' experiments instead of leaving a core idle.  The workers
inherit the results folder chosen here, before they start, and the
OpenBLAS kernels that importing lwprfq pins (see ``lwprfq._openblas``).
"""

import os
import tempfile

import pytest

import lwprfq  # noqa: F401 -- pins OpenBLAS's kernels in the environment the workers and kernels inherit

if not os.environ.get("LWPRFQ_RESULTS"):
    os.environ["LWPRFQ_RESULTS"] = tempfile.mkdtemp(prefix="lwprfq-results-")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group("notebooks"))
