"""SQLite store of swarm runs: one row per run, written as runs finish (stdlib ``sqlite3``).

Table ``runs`` (one row per (instance, method, update rule, sweep point); the centralised
reference is a row with ``method = 'centralised'``):

| column | meaning |
|---|---|
| ``id`` | row id |
| ``study`` | study name from the config |
| ``instance`` | instance name; ``seed``, ``devices``, ``slots`` its generator knobs |
| ``sweep``, ``sweep_value`` | swept parameter (``base``, ``period``, ``sensing_noise``, ``forecast_error``) and its value |
| ``method``, ``rule``, ``label`` | observation method, update rule, printable label |
| ``status`` | centralised solver status, or ``converged`` / ``round_cap`` |
| ``objective`` | realised Φ of the executed plans |
| ``reference``, ``gap`` | centralised optimum (or bound) and ``(reference − objective) / reference`` |
| ``messages``, ``plan_messages``, ``gain_messages``, ``bytes`` | real serialised messages |
| ``rounds``, ``staleness``, ``belief_error`` | rounds after round 0, mean age of beliefs in rounds, share of wrong believed starts |
| ``overhead_energy``, ``observations`` | energy spent on communication and observation, observations made |
| ``brownouts``, ``dropped`` | skipped for energy (must be 0), dropped for a missing input |
| ``solve_s``, ``local_solve_median_s``, ``local_solve_max_s`` | wall time of the run, local solve times |
| ``trace`` | per-round trace as JSON |
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

COLUMNS = {
    "study": "TEXT",
    "instance": "TEXT",
    "seed": "INTEGER",
    "devices": "INTEGER",
    "slots": "INTEGER",
    "sweep": "TEXT",
    "sweep_value": "REAL",
    "method": "TEXT",
    "rule": "TEXT",
    "label": "TEXT",
    "status": "TEXT",
    "objective": "INTEGER",
    "reference": "REAL",
    "gap": "REAL",
    "messages": "INTEGER",
    "plan_messages": "INTEGER",
    "gain_messages": "INTEGER",
    "bytes": "INTEGER",
    "rounds": "INTEGER",
    "staleness": "REAL",
    "belief_error": "REAL",
    "overhead_energy": "INTEGER",
    "observations": "INTEGER",
    "brownouts": "INTEGER",
    "dropped": "INTEGER",
    "solve_s": "REAL",
    "local_solve_median_s": "REAL",
    "local_solve_max_s": "REAL",
    "trace": "TEXT",
}


class RunStore:
    """Append-only SQLite table ``runs`` (schema in the module docstring)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.conn = sqlite3.connect(self.path)
        cols = ", ".join(f"{k} {v}" for k, v in COLUMNS.items())
        self.conn.execute(f"CREATE TABLE IF NOT EXISTS runs (id INTEGER PRIMARY KEY, {cols})")
        self.conn.commit()

    def add(self, row: dict[str, Any]) -> None:
        """Insert one run and commit at once (a crash loses no finished run)."""
        values = {k: row.get(k) for k in COLUMNS}
        if isinstance(values["trace"], list):
            values["trace"] = json.dumps(values["trace"])
        names = ", ".join(values)
        marks = ", ".join("?" for _ in values)
        self.conn.execute(f"INSERT INTO runs ({names}) VALUES ({marks})", list(values.values()))
        self.conn.commit()

    def rows(self) -> list[dict[str, Any]]:
        cur = self.conn.execute("SELECT * FROM runs ORDER BY id")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, r, strict=True)) for r in cur.fetchall()]

    def close(self) -> None:
        self.conn.close()
