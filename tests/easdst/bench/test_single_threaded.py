"""A ``--workers 1`` bench keeps numba to one thread without breaking later compilations."""

from __future__ import annotations

import os
import subprocess
import sys

SCRIPT = """
import numba
from numba import njit
from easdst.bench.runner import _single_threaded
assert numba.config.NUMBA_NUM_THREADS == 2
_single_threaded()

@njit  # compiled after the call: numba re-reads NUMBA_* then
def twice(x):
    return 2 * x

assert twice(21) == 42
assert numba.get_num_threads() == 1
print("ok")
"""


def test_numba_compiles_after_the_process_is_made_single_threaded() -> None:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_NUM_THREADS"}
    env["NUMBA_NUM_THREADS"] = "2"  # as on a 2-core machine without the variable
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok"
