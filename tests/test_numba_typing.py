"""The memoised operator typing (delta_sim._numba_typing) changes nothing numba decides.

Two checks: every stored entry, re-resolved by numba's own (unwrapped) resolution, gives the
same signature; and a kernel compiled with the memo and without it (in fresh processes) has
byte-identical LLVM IR."""

import os
import subprocess
import sys
import textwrap

import numba
import numpy as np
import pytest

import delta_sim  # noqa: F401  (installs the memo)
from delta_sim import _numba_typing as memo

pytestmark = pytest.mark.skipif(not memo.installed(), reason="memo not installed for this numba version")


def test_every_memoised_resolution_matches_numba():
    @numba.njit(cache=False, error_model="numpy")
    def exercise(a, i, x):
        s = 0.0
        for k in range(a.shape[0]):
            s += a[k] * x - i / (k + 1) + (k % 3) ** 2
            if s > 10.0 or k == i:
                a[k] = -s
        return s, s >= x, i // 2, -x

    exercise(np.ones(5), 2, 0.5)
    before = memo.stats["hits"]
    exercise(np.ones(5, dtype=np.int64), 2, 0.5)  # new specialisation: repeats hit the memo
    assert memo.stats["hits"] > before
    assert memo.replay() >= 20


_IR_HASH = textwrap.dedent("""
    import hashlib, numba
    from numba import types as nt
    import delta_sim
    from delta_sim._numba_typing import installed
    from delta_sim.slosh import models
    f = numba.njit(cache=False, error_model="numpy")(models.slosh_accel.py_func)
    sig = (nt.int64,) + (nt.float64,) * 12
    f.compile(sig)
    print(installed(), hashlib.sha256(f.inspect_llvm(sig).encode()).hexdigest())
""")


def _ir_hash(memo_on: bool, cache_dir) -> tuple[str, str]:
    # an empty cache of its own: both processes compile every callee themselves (a callee
    # loaded from a cache is linked in differently named, which would differ for that reason)
    env = dict(os.environ, DELTA_SIM_NUMBA_TYPING_MEMO="1" if memo_on else "0", NUMBA_CACHE_DIR=str(cache_dir))
    out = subprocess.run([sys.executable, "-c", _IR_HASH], env=env, check=True, capture_output=True, text=True)
    return tuple(out.stdout.split())


def test_compiled_code_is_identical_with_and_without_the_memo(tmp_path):
    on = _ir_hash(True, tmp_path / "on")
    off = _ir_hash(False, tmp_path / "off")
    assert on[0] == "True" and off[0] == "False"
    assert on[1] == off[1]
