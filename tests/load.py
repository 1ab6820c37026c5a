"""CPU burners for the tests that a deterministic budget must not notice (SPEC section 13)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def cpu_burners(n: int = 2) -> Iterator[None]:
    """``n`` processes spinning on a core each while the block runs (killed after it)."""
    procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
        for p in procs:
            p.wait()
