"""Suite-wide setup: the on-disk design cache (delta_sim.design_cache) of this test session
lives in a fresh temporary folder, removed at the end, so tests neither read a user's cache
nor write into it (subprocesses inherit the variable); a run with DELTA_SIM_CACHE_DIR
already set keeps it. The numba caches of the tests' own compiled helpers (reference loops
that call the package's kernels) are dropped when the package's compiled sources changed:
numba keys a cache on its own file only, and a stale helper compares against old code.
"""

import os
import shutil
import tempfile
from pathlib import Path

from delta_sim._numba_cache import drop_stale_caches_of

# numba names a cache folder after the absolute, unresolved path of the source (os.path.abspath)
drop_stale_caches_of(Path(os.path.abspath(__file__)).parent)

_made = None


def pytest_configure(config):
    global _made
    if "DELTA_SIM_CACHE_DIR" not in os.environ:
        _made = tempfile.mkdtemp(prefix="delta-sim-test-cache-")
        os.environ["DELTA_SIM_CACHE_DIR"] = _made


def pytest_unconfigure(config):
    if _made is not None:
        shutil.rmtree(_made, ignore_errors=True)
