"""Compact a results store written before histories were thinned: ``python -m easdst.bench.compact STORE...``.

Applies to every stored run exactly what :mod:`easdst.bench.runner` now does at write time:
the incumbent trace keeps only the points where the value changes and its last point
(:func:`~easdst.bench.runner.incumbent_trace`; lossless for step curves and times to a target),
and a per-iteration history longer than ``HISTORY_POINTS`` is thinned with its stride recorded
(:func:`~easdst.bench.runner.thin_history`). Objectives, bounds, statuses, runtimes and the
config hash are untouched, so every table of the report is unchanged; then ``VACUUM``.
Idempotent: compacting a compacted store changes nothing.
"""

from __future__ import annotations

import json
import sqlite3
import sys
from pathlib import Path

from easdst.bench.runner import incumbent_trace, thin_history


def compact_store(path: str | Path) -> tuple[int, int]:
    """Compact one store in place; return its size in bytes before and after."""
    path = Path(path)
    before = path.stat().st_size
    con = sqlite3.connect(path)
    try:
        rows = con.execute("SELECT key, history, incumbents FROM runs").fetchall()
        with con:
            for key, history, incumbents in rows:
                h = json.loads(history) if history else None
                if isinstance(h, dict):
                    h = thin_history(h.get("best"), h.get("mean"), int(h.get("stride", 1)))
                inc = incumbent_trace(json.loads(incumbents)) if incumbents else None
                con.execute(
                    "UPDATE runs SET history = ?, incumbents = ? WHERE key = ?",
                    (json.dumps(h) if h else None, json.dumps(inc) if inc else None, key),
                )
        con.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        con.execute("VACUUM")
    finally:
        con.close()
    return before, path.stat().st_size


def main(argv: list[str] | None = None) -> int:
    for name in argv if argv is not None else sys.argv[1:]:
        before, after = compact_store(name)
        print(f"{name}: {before / 1e6:.1f} MB -> {after / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
