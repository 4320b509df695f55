"""Test-session setup shared by tests/ and the notebooks run by nbval.

The notebooks run the paper's experiments; under the test-suite they must
recompute them, not reload the records committed under data/results.  Unless
the caller chose a folder, every session therefore gets an empty one, which
the notebooks' kernels inherit through the environment.
"""

import os
import tempfile

if not os.environ.get("LWPRFQ_RESULTS"):
    os.environ["LWPRFQ_RESULTS"] = tempfile.mkdtemp(prefix="lwprfq-results-")
