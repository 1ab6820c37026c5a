"""SQLite store of navigation runs: one row per (scenario, method, EH, seed) run (stdlib sqlite3).

A row holds the run's identity, its build / train / test times (Tables 12-13), the summary
metrics of :func:`navigation.evaluate.summarise` and, as JSON, every trial (paths, rewards,
harvest per robot) and the run's extra information (solver status, cache hits). Writing a
run replaces an older row with the same identity, so a study can be rerun into one store.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

COLUMNS = {
    "scenario": "TEXT",
    "family": "TEXT",
    "robots": "INTEGER",
    "method": "TEXT",
    "eh": "INTEGER",
    "seed": "INTEGER",
    "build_s": "REAL",
    "train_s": "REAL",
    "test_s": "REAL",
    "cached": "INTEGER",
    "failures": "INTEGER",
    "successes": "INTEGER",
    "avg_path_length": "REAL",
    "avg_reward": "REAL",
    "avg_eh": "REAL",
    "mean_total_reward": "REAL",
    "trials_json": "TEXT",
    "extra_json": "TEXT",
}


def connect(path: Path) -> sqlite3.Connection:
    """Open (and create if needed) the store at ``path``."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    con = sqlite3.connect(str(path))
    cols = ", ".join(f"{k} {v}" for k, v in COLUMNS.items())
    con.execute(
        f"CREATE TABLE IF NOT EXISTS runs ({cols}, PRIMARY KEY (scenario, method, eh, seed))"
    )
    return con


def write_run(con: sqlite3.Connection, row: dict) -> None:
    """Insert or replace one run row (``trials`` and ``extra`` are stored as JSON)."""
    values = dict(row)
    values["trials_json"] = json.dumps(values.pop("trials"))
    values["extra_json"] = json.dumps(values.pop("extra", {}))
    values["eh"] = int(values["eh"])
    values["cached"] = int(values.get("cached", False))
    names = list(COLUMNS)
    con.execute(
        f"INSERT OR REPLACE INTO runs ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})",
        [values.get(n) for n in names],
    )
    con.commit()


def read_runs(path: Path) -> list[dict]:
    """Every run of the store, with ``trials`` and ``extra`` decoded."""
    con = connect(path)
    con.row_factory = sqlite3.Row
    rows = []
    for r in con.execute("SELECT * FROM runs ORDER BY scenario, method, eh"):
        d = dict(r)
        d["trials"] = json.loads(d.pop("trials_json"))
        d["extra"] = json.loads(d.pop("extra_json"))
        d["eh"] = bool(d["eh"])
        rows.append(d)
    con.close()
    return rows
