"""A benchmark under work budgets reproduces its references and rows bit for bit on a quiet and
on a loaded machine (issue 32, SPEC section 13); only wall times may differ."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from easdst.bench import load_config, run_benchmark
from tests import paths
from tests.load import cpu_burners

#: what a work budget fixes; runtimes, histories' wall times and incumbents' times are excluded
REFS = "SELECT instance, variant, solver, status, objective, bound FROM refs ORDER BY 1, 2"
SOURCES = (
    "SELECT instance, variant, source, kind, step, status, objective, bound FROM ref_sources "
    "ORDER BY 1, 2, 5"
)
RUNS = (
    "SELECT key, seed, status, objective, bound, planned_makespan, executed_makespan, failures, "
    "evaluations, iterations, verified FROM runs ORDER BY key"
)


def _view(store: Path) -> dict[str, list[tuple]]:
    with sqlite3.connect(store) as conn:
        return {
            name: conn.execute(sql).fetchall()
            for name, sql in (("refs", REFS), ("sources", SOURCES), ("runs", RUNS))
        }


def test_work_budgeted_references_and_rows_are_identical_beside_two_cpu_burners(tmp_path):
    config = load_config(paths.DATA / "bench-work.toml")
    assert all(s.time_limit is None for s in config.reference.steps())
    assert all(a.time_limit is None for a in config.algorithms)
    run_benchmark(config, tmp_path / "quiet.sqlite", workers=1)
    with cpu_burners(2):
        run_benchmark(config, tmp_path / "loaded.sqlite", workers=1)
    quiet, loaded = _view(tmp_path / "quiet.sqlite"), _view(tmp_path / "loaded.sqlite")
    assert quiet["refs"] and quiet["runs"]
    assert all(row[-1] == 1 for row in quiet["runs"])  # every schedule verified
    assert quiet == loaded


def test_a_work_budget_alone_adds_no_wall_cap_and_leaves_older_digests_alone():
    config = load_config(paths.DATA / "bench-work.toml")
    ig = next(s for s in config.reference.steps() if s.solver == "ig")
    assert (ig.work, ig.time_limit) == (20000, None)
    tiny = load_config(paths.DATA / "bench-kill.toml")  # no work keys: hashed as before
    assert "'work'" not in str(tiny.normalised()) and "bounds_work" not in str(tiny.normalised())
