"""Where the tests find the project's files (tests live in sub-packages mirroring the code)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
BENCH = ROOT / "bench"
