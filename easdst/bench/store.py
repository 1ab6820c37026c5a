"""The results store: one SQLite file per benchmark (stdlib sqlite3, WAL mode).

Tables:

* ``meta``: the config text, its hash, the command that made the store, versions.
* ``instances``: one row per instance (id, name, sizes, digest of the compiled data).
* ``refs``: the reference of each (instance, variant): exact solver (or the chain's summary:
  best objective, best bound, ``solver`` the chain joined by ``>``), status, objective, bound,
  runtime (SPEC section 7).
* ``ref_sources``: one row per (instance, variant, source) of the reference: every solver of
  the chain (``kind = solver``: status, objective, bound, runtime, params) and every rung of
  the bound ladder (``kind = bound``: value in ``bound``, seconds, ``assumes``). Stores made
  before the chain existed have no such table; they open and report as before (the table is
  created only when a store is opened for writing, and an empty one means "no sources").
* ``runs``: one row per run, primary key the run key (``instance|algorithm|setting|variant|run``),
  with the config hash, seed, status, objective, planned and executed makespan, failures,
  runtime, evaluations, iterations, the convergence history (JSON) and ``verified`` (1: the
  schedule passed :func:`easdst.verify.verify` through :func:`easdst.solvers.solve`; NULL: the
  run returned no schedule).

Durability (the study engine's :class:`~easdst.bench.engine.RunStore`): every row is its own
transaction (``synchronous=FULL`` in WAL mode), written as the run finishes. Killing the process at any moment loses no committed row, and the primary key
makes a duplicate impossible; ``--resume`` skips the keys already stored. Rows whose status is
``error`` (the solver raised) are retried on resume and replaced.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from easdst.bench.engine import RunStore, StoreError, encode_value

__all__ = [
    "ReferenceRow",
    "ResultStore",
    "RunRow",
    "SourceRow",
    "StoreError",
    "finite_or_none",
]

SCHEMA = """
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

# not in SCHEMA: RunStore.open (read-only) requires every SCHEMA table, and old stores lack it
SOURCES_SCHEMA = """
CREATE TABLE IF NOT EXISTS ref_sources (
    instance TEXT, variant TEXT, source TEXT, kind TEXT, step INTEGER, status TEXT,
    objective INTEGER, bound INTEGER, runtime_s REAL, params TEXT, assumes TEXT, message TEXT,
    PRIMARY KEY (instance, variant, source)
);
"""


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


@dataclass
class SourceRow:
    """One source of a reference, as stored in ``ref_sources``.

    ``kind`` is ``solver`` (a chain solver, or ``greedy`` for the first hint: ``objective`` is
    its schedule's makespan, ``bound`` its proven bound) or ``bound`` (a rung of the bound
    ladder: ``bound`` is its value, ``assumes`` what it relaxes). ``step`` orders the sources
    as they ran. Times in ds.
    """

    instance: str
    variant: str
    source: str
    kind: str
    step: int
    status: str
    objective: int | None = None
    bound: int | None = None
    runtime_s: float = 0.0
    params: dict[str, Any] = field(default_factory=dict)
    assumes: str | None = None
    message: str | None = None


class ResultStore(RunStore):
    """A benchmark's SQLite file (tables in the module docstring), on the study engine's
    :class:`~easdst.bench.engine.RunStore`. Open with :meth:`create`, :meth:`resume`, :meth:`open`."""

    KIND = "benchmark"
    SCHEMA = SCHEMA
    JSON_COLUMNS = frozenset({"params", "history", "incumbents", "options"})

    def __init__(self, path: Any, *, must_exist: bool = False, readonly: bool = False) -> None:
        super().__init__(path, must_exist=must_exist, readonly=readonly)
        if not readonly:
            self.conn.executescript(SOURCES_SCHEMA)

    def holds_results(self) -> bool:
        return self.count("runs") > 0 or self.count("refs") > 0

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
        cols = ["name", "n_robots", "n_tasks", "n_orders", "digest", "kind", "options"]
        self.insert("instances", {"instance": instance, **{c: info.get(c) for c in cols}})

    def instances(self) -> list[dict[str, Any]]:
        return self.select("SELECT * FROM instances ORDER BY n_robots, n_tasks, instance")

    # --------------------------------------------------------------- references
    def put_reference(self, ref: ReferenceRow) -> None:
        self.upsert("refs", asdict(ref))

    def references(self) -> dict[tuple[str, str], ReferenceRow]:
        out = {}
        for row in self.select("SELECT * FROM refs"):
            ref = ReferenceRow(**row)
            out[(ref.instance, ref.variant)] = ref
        return out

    def put_reference_with_sources(self, ref: ReferenceRow, sources: list[SourceRow]) -> None:
        """The reference and its sources in one transaction: a resume sees all or none."""
        rows = [("refs", asdict(ref))] + [("ref_sources", asdict(s)) for s in sources]
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute(
                "DELETE FROM ref_sources WHERE instance = ? AND variant = ?",
                (ref.instance, ref.variant),
            )
            for table, data in rows:
                cols = list(data)
                self.conn.execute(
                    f"INSERT OR REPLACE INTO {table}({', '.join(cols)}) "
                    f"VALUES ({', '.join('?' * len(cols))})",
                    [encode_value(data[c]) for c in cols],
                )

    def sources(self) -> dict[tuple[str, str], list[SourceRow]]:
        """Every reference source by (instance, variant), in the order they ran (empty for a
        store made before ``ref_sources`` existed)."""
        if "ref_sources" not in self._tables():
            return {}
        out: dict[tuple[str, str], list[SourceRow]] = {}
        for row in self.select("SELECT * FROM ref_sources ORDER BY instance, variant, step"):
            src = SourceRow(**row)
            out.setdefault((src.instance, src.variant), []).append(src)
        return out

    # --------------------------------------------------------------- runs
    def put_run(self, row: RunRow) -> None:
        """Write one finished run in its own transaction.

        A row with the same key is replaced only if the stored one is an ``error`` row (a retry);
        a finished run is never duplicated nor overwritten.
        """
        self.insert("runs", asdict(row), retry_key=row.key)

    def count_runs(self) -> int:
        return self.count("runs")

    def runs(self) -> list[dict[str, Any]]:
        return self.select("SELECT * FROM runs ORDER BY key")


def finite_or_none(value: Any) -> int | None:
    """An integer objective, or None for missing / infinite values."""
    if value is None:
        return None
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return int(round(f)) if math.isfinite(f) else None
