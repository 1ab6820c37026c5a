"""The results store: one SQLite file per benchmark (stdlib sqlite3, WAL mode).

Tables:

* ``meta``: the config text, its hash, the command that made the store, versions.
* ``instances``: one row per instance (id, name, sizes, digest of the compiled data).
* ``refs``: the reference of each (instance, variant): exact solver, status, objective, bound,
  runtime (SPEC section 7).
* ``runs``: one row per run, primary key the run key (``instance|algorithm|setting|variant|run``),
  with the config hash, seed, status, objective, planned and executed makespan, failures,
  runtime, evaluations, iterations, the convergence history (JSON) and ``verified`` (1: the
  schedule passed :func:`easdst.verify.verify` through :func:`easdst.solvers.solve`; NULL: the
  run returned no schedule).

Durability: every row is its own transaction (``synchronous=FULL`` in WAL mode), written as
the run finishes. Killing the process at any moment loses no committed row, and the primary key
makes a duplicate impossible; ``--resume`` skips the keys already stored. Rows whose status is
``error`` (the solver raised) are retried on resume and replaced.
"""

from __future__ import annotations

import json
import math
import sqlite3
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from easdst.errors import EasdstError

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS instances (
    instance TEXT PRIMARY KEY, name TEXT, n_robots INTEGER, n_tasks INTEGER,
    n_orders INTEGER, digest TEXT, kind TEXT, options TEXT
);
CREATE TABLE IF NOT EXISTS refs (
    instance TEXT, variant TEXT, energy TEXT, solver TEXT, status TEXT,
    objective INTEGER, bound INTEGER, runtime_s REAL, params TEXT, message TEXT,
    PRIMARY KEY (instance, variant)
);
CREATE TABLE IF NOT EXISTS runs (
    key TEXT PRIMARY KEY, config_hash TEXT, instance TEXT, algorithm TEXT, solver TEXT,
    setting TEXT, params TEXT, variant TEXT, energy TEXT, run INTEGER, seed INTEGER,
    status TEXT, objective INTEGER, bound INTEGER, planned_makespan INTEGER,
    executed_makespan INTEGER, failures INTEGER, runtime_s REAL, evaluations INTEGER,
    iterations INTEGER, history TEXT, verified INTEGER, message TEXT, incumbents TEXT,
    worker TEXT
);
"""


class StoreError(EasdstError):
    """A results store that cannot be used as asked (wrong config, not a store, ...)."""


@dataclass
class RunRow:
    """One finished run, as stored in ``runs``."""

    key: str
    config_hash: str
    instance: str
    algorithm: str
    solver: str
    setting: str
    params: dict[str, Any]
    variant: str
    energy: str
    run: int
    seed: int
    status: str
    objective: int | None = None
    bound: int | None = None
    planned_makespan: int | None = None
    executed_makespan: int | None = None
    failures: int | None = None
    runtime_s: float = 0.0
    evaluations: int | None = None
    iterations: int | None = None
    history: dict[str, Any] | None = None
    verified: int | None = None
    message: str | None = None
    incumbents: list[list[float]] | None = None
    worker: str | None = None


@dataclass
class ReferenceRow:
    """The exact solver's answer for one (instance, variant)."""

    instance: str
    variant: str
    energy: str
    solver: str
    status: str
    objective: int | None = None
    bound: int | None = None
    runtime_s: float = 0.0
    params: dict[str, Any] = field(default_factory=dict)
    message: str | None = None

    @property
    def proven(self) -> bool:
        return (
            self.status == "optimal"
            and self.objective is not None
            and (self.bound is None or self.bound >= self.objective)
        )


_JSON_FIELDS = {"params", "history", "incumbents", "options"}


def _encode(value: Any) -> Any:
    if isinstance(value, dict | list):
        return json.dumps(value, default=_json_default)
    return value


def _json_default(obj: Any) -> Any:
    if hasattr(obj, "item"):
        return obj.item()
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


class ResultStore:
    """A benchmark's SQLite file. Open with :meth:`create`, :meth:`resume` or :meth:`open`."""

    def __init__(self, path: str | Path, *, must_exist: bool = False) -> None:
        self.path = Path(path)
        if must_exist and not self.path.exists():
            raise StoreError("no such results store", file=str(self.path))
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=FULL")
            self.conn.executescript(SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"not a results store ({exc})", file=str(self.path)) from None

    # --------------------------------------------------------------- opening
    @classmethod
    def create(cls, path: str | Path, config_hash: str, meta: dict[str, str]) -> ResultStore:
        """A new store for a config; refuses a store that already holds results."""
        store = cls(path)
        if store.count_runs() or store.references():
            store.close()
            raise StoreError(
                "results store exists already",
                file=str(path),
                fix="pass --resume to continue it, or -o a new path",
            )
        store.set_meta({**meta, "config_hash": config_hash})
        return store

    @classmethod
    def resume(cls, path: str | Path, config_hash: str, meta: dict[str, str]) -> ResultStore:
        """An existing store of the same config (or a new one if the file does not exist)."""
        store = cls(path)
        stored = store.meta().get("config_hash")
        if stored and stored != config_hash:
            store.close()
            raise StoreError(
                f"results store was made by a different config (hash {stored}, "
                f"this config {config_hash})",
                file=str(path),
                fix="resume with the config that made it, or -o a new path",
            )
        if not stored:
            store.set_meta({**meta, "config_hash": config_hash})
        else:
            store.set_meta({"resumed_with": meta.get("command", "")})
        return store

    @classmethod
    def open(cls, path: str | Path) -> ResultStore:
        """An existing store, for reading (the report)."""
        store = cls(path, must_exist=True)
        if not store.meta().get("config_hash"):
            store.close()
            raise StoreError(
                "not a benchmark results store (no config hash)",
                file=str(path),
                fix="pass the file written by `easdst bench -o`",
            )
        return store

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --------------------------------------------------------------- meta
    def set_meta(self, values: dict[str, str]) -> None:
        with self.conn:
            self.conn.execute("BEGIN")
            self.conn.executemany(
                "INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)",
                [(k, str(v)) for k, v in values.items()],
            )

    def meta(self) -> dict[str, str]:
        return dict(self.conn.execute("SELECT key, value FROM meta").fetchall())

    # --------------------------------------------------------------- instances
    def put_instance(self, instance: str, info: dict[str, Any]) -> None:
        """Record an instance; refuse one whose compiled data changed since the store began."""
        row = self.conn.execute(
            "SELECT digest FROM instances WHERE instance = ?", (instance,)
        ).fetchone()
        if row is not None:
            if row[0] != info["digest"]:
                raise StoreError(
                    f"instance {instance} compiles to different data than when the store "
                    "was made (the generator or the file changed)",
                    file=str(self.path),
                    fix="start a new store with -o",
                )
            return
        cols = ["instance", "name", "n_robots", "n_tasks", "n_orders", "digest", "kind", "options"]
        values = [instance] + [_encode(info.get(c)) for c in cols[1:]]
        with self.conn:
            self.conn.execute("BEGIN")
            self.conn.execute(
                f"INSERT INTO instances({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})",
                values,
            )

    def instances(self) -> list[dict[str, Any]]:
        return self._rows("SELECT * FROM instances ORDER BY n_robots, n_tasks, instance")

    # --------------------------------------------------------------- references
    def put_reference(self, ref: ReferenceRow) -> None:
        data = asdict(ref)
        cols = list(data)
        with self.conn:
            self.conn.execute("BEGIN")
            self.conn.execute(
                f"INSERT OR REPLACE INTO refs({', '.join(cols)}) "
                f"VALUES ({', '.join('?' * len(cols))})",
                [_encode(data[c]) for c in cols],
            )

    def references(self) -> dict[tuple[str, str], ReferenceRow]:
        out = {}
        for row in self._rows("SELECT * FROM refs"):
            ref = ReferenceRow(**row)
            out[(ref.instance, ref.variant)] = ref
        return out

    # --------------------------------------------------------------- runs
    def put_run(self, row: RunRow) -> None:
        """Write one finished run in its own transaction.

        A row with the same key is replaced only if the stored one is an ``error`` row (a retry);
        a finished run is never duplicated nor overwritten.
        """
        data = asdict(row)
        cols = list(data)
        placeholders = ", ".join("?" * len(cols))
        values = [_encode(data[c]) for c in cols]
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute("DELETE FROM runs WHERE key = ? AND status = 'error'", (row.key,))
            self.conn.execute(
                f"INSERT INTO runs({', '.join(cols)}) VALUES ({placeholders})", values
            )

    def done_keys(self) -> set[str]:
        """Keys of finished runs (error rows excluded: they are retried)."""
        rows = self.conn.execute("SELECT key FROM runs WHERE status != 'error'").fetchall()
        return {r[0] for r in rows}

    def count_runs(self) -> int:
        return int(self.conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])

    def runs(self) -> list[dict[str, Any]]:
        return self._rows("SELECT * FROM runs ORDER BY key")

    # --------------------------------------------------------------- helpers
    def _rows(self, sql: str) -> list[dict[str, Any]]:
        cur = self.conn.execute(sql)
        names = [d[0] for d in cur.description]
        out = []
        for values in cur.fetchall():
            row = dict(zip(names, values, strict=True))
            for key in _JSON_FIELDS & set(row):
                if row[key] is not None:
                    row[key] = json.loads(row[key])
            out.append(row)
        return out


def finite_or_none(value: Any) -> int | None:
    """An integer objective, or None for missing / infinite values."""
    if value is None:
        return None
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return int(round(f)) if math.isfinite(f) else None
