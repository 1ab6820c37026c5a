"""Certified references: the chain (greedy, solvers, bound ladder), its store rows, the best
known / best bound with who found each, old stores, and the config digests (issues 13, 15)."""

from __future__ import annotations

import shutil
import sqlite3
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from easdst.bench import load_config, run_benchmark
from easdst.bench.config import ConfigError, parse_config
from easdst.bench.metrics import reference_table
from easdst.bench.reference import (
    BelowOptimumBug,
    _summary,
    check_run_against_reference,
    true_reference,
)
from easdst.bench.report import build_report
from easdst.bench.store import ReferenceRow, ResultStore, SourceRow
from easdst.result import Variant
from tests import paths

DATA = paths.DATA
EA = "fixed/full/EA"
EU = "fixed/EU"


def _src(source, kind="solver", objective=None, bound=None, step=0, variant=EA, status="feasible"):
    return SourceRow("i", variant, source, kind, step, status, objective, bound)


# ----------------------------------------------------------------------------- the reference
def test_best_known_is_the_minimum_and_best_bound_the_maximum_with_who_gave_each():
    sources = [
        _src("greedy", objective=130, step=0),
        _src("ig", objective=118, step=1),
        _src("lbbd", objective=120, bound=105, step=2),
        _src("bound flow-lp", "bound", bound=110, step=3),
        _src("bound work", "bound", bound=90, step=4),
    ]
    ref = true_reference(None, [(125.0, "run APSO population=100")], sources)
    assert (ref.value, ref.found_by) == (118, "ig")
    assert (ref.bound, ref.bound_from) == (110, "bound flow-lp")
    assert not ref.proven
    assert ref.gap == pytest.approx((118 - 110) / 118 * 100)


def test_a_run_better_than_every_solver_is_named_as_the_finder():
    ref = true_reference(
        None, [(119.0, "run GA population=100"), (None, "run GA x")], [_src("ig", objective=121)]
    )
    assert (ref.value, ref.found_by) == (119, "run GA population=100")


def test_a_tie_goes_to_the_source_that_ran_first_then_to_runs():
    sources = [_src("ig", objective=100, step=1), _src("lbbd", objective=100, bound=100, step=2)]
    ref = true_reference(None, [(100.0, "run APSO")], sources)
    assert (ref.found_by, ref.bound_from, ref.proven, ref.gap) == ("ig", "lbbd", True, 0.0)


def test_an_ea_reference_takes_the_eu_bound_and_names_it():
    eu_sources = [_src("bound dp-partition", "bound", bound=112, variant=EU)]
    ref = true_reference(None, [], [_src("lbbd", objective=120, bound=100)], (None, eu_sources))
    assert (ref.bound, ref.bound_from) == (112, "EU bound dp-partition")


def test_a_schedule_below_a_valid_bound_is_a_bug_in_the_report_and_in_the_run_check():
    sources = [_src("ig", objective=120), _src("bound flow-lp", "bound", bound=110, step=1)]
    with pytest.raises(BelowOptimumBug, match="below the bound 110 of bound flow-lp"):
        true_reference(None, [(109.0, "run PSO")], sources)
    row = _summary("i", Variant(), load_config(DATA / "bench-chain.toml").reference, sources)
    assert (row.objective, row.bound, row.status) == (120, 110, "feasible")
    check_run_against_reference(row, 110, "k")
    with pytest.raises(BelowOptimumBug, match="bound"):
        check_run_against_reference(row, 109, "k")


def test_an_old_refs_row_alone_is_the_source_and_keeps_its_numbers():
    proven = ReferenceRow("i", EA, "EA", "cpsat", "optimal", 100, 100)
    ref = true_reference(proven, [120, 105])
    assert (ref.value, ref.bound, ref.proven, ref.found_by, ref.bound_from) == (
        100,
        100,
        True,
        "cpsat",
        "cpsat",
    )
    known = ReferenceRow("i", EA, "EA", "known", "optimal", 90, 90)
    assert true_reference(known, []).found_by == "known"


# ----------------------------------------------------------------------------- config
def _chain_config(**reference):
    return parse_config(
        {
            "name": "c",
            "instances": [{"synthetic": {"robots": 2, "tasks": 4}}],
            "algorithms": [{"solver": "greedy"}],
            "reference": reference,
        }
    )


def test_a_config_without_the_new_fields_hashes_as_before():
    old = _chain_config(solver="cpsat", time_limit=5.0)
    assert set(old.normalised()["reference"]) == {
        "solver",
        "time_limit",
        "params",
        "workers",
        "warm_start",
        "known",
    }
    chained = _chain_config(chain=[{"solver": "ig"}], bounds=True)
    assert chained.digest() != old.digest()
    assert chained.digest() != _chain_config(chain=[{"solver": "ig"}]).digest()


@pytest.mark.parametrize("store", sorted(paths.ROOT.glob("results/*/results.sqlite")))
def test_every_committed_config_still_has_the_digest_its_store_recorded(store):
    with sqlite3.connect(store) as conn:
        meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
    config = paths.ROOT / "bench" / Path(meta["config_path"]).name
    if not config.is_file():
        pytest.skip(f"{config.name} is not a committed config")
    assert load_config(config).digest() == meta["config_hash"]


@pytest.mark.parametrize(
    ("reference", "field"),
    [
        ({"solver": "cpsat", "chain": [{"solver": "ig"}]}, "reference.solver"),
        ({"chain": [{"solver": "ig"}, {"solver": "ig"}]}, "reference.chain[1].solver"),
        (
            {"chain": [{"solver": "ig", "name": "x"}, {"solver": "lbbd", "name": "x"}]},
            "reference.chain[1].name",
        ),
        ({"chain": [{"solver": "nope"}]}, "reference.chain[0].solver"),
        ({"chain": [{"solver": "ig", "params": {"bogus": 1}}]}, "reference.chain[0].params.bogus"),
        ({"chain": [{"solver": "ig", "time_limit": -1}]}, "reference.chain[0].time_limit"),
        ({"bounds_time_limit": True}, "reference.bounds_time_limit"),
    ],
)
def test_a_bad_chain_is_refused_with_a_one_line_error_naming_the_field(reference, field):
    with pytest.raises(ConfigError) as err:
        _chain_config(**reference)
    assert field in err.value.one_line() and "\n" not in err.value.one_line()


def test_the_single_solver_form_is_a_chain_of_one():
    policy = _chain_config(solver="cpsat", time_limit=5.0, params={"max_deterministic_time": 1.0})
    (step,) = policy.reference.steps()
    assert (step.solver, step.time_limit, step.params) == (
        "cpsat",
        5.0,
        {"max_deterministic_time": 1.0},
    )
    assert policy.reference.label == "cpsat"
    assert _chain_config(
        chain=[{"solver": "ig"}, {"solver": "lbbd"}], bounds=True
    ).reference.label == ("ig>lbbd>bounds")


def test_a_chain_solver_that_raises_is_stored_as_an_error_source_and_the_chain_goes_on(
    monkeypatch,
):
    import easdst.bench.reference as reference
    from easdst.bench.runner import build_instance
    from easdst.solvers import warm_up

    # as every solve does: lbbd's kernels compiled before its clock starts (on a cold Numba
    # cache their compilation ate the budget and lbbd stopped short of the proof)
    warm_up("lbbd")
    config = load_config(DATA / "bench-chain.toml")
    real = reference._chain_solve

    def failing(compiled, variant, step, workers, warm):
        if step.solver == "ig":
            raise RuntimeError("ig broke")
        return real(compiled, variant, step, workers, warm)

    monkeypatch.setattr(reference, "_chain_solve", failing)
    compiled = build_instance(config.instances[0])
    row, sources = reference.compute_reference(compiled, "i", Variant(), config.reference)
    by_name = {s.source: s for s in sources}
    assert by_name["ig"].status == "error" and "ig broke" in (by_name["ig"].message or "")
    assert by_name["lbbd"].objective is not None and row.objective == min(
        s.objective for s in sources if s.objective is not None
    )
    assert "ig broke" in (row.message or "") and row.status == "optimal"

    def broken(compiled, variant, step, workers, warm):
        raise RuntimeError(f"{step.solver} broke")

    monkeypatch.setattr(reference, "_chain_solve", broken)
    row, sources = reference.compute_reference(compiled, "i", Variant(), config.reference)
    assert row.status == "error"  # retried on resume
    assert row.objective == sources[0].objective  # greedy's schedule is kept as a source


def _recording_chain(monkeypatch, statuses):
    """``_chain_solve`` replaced by a recorder returning greedy's schedule with given statuses."""
    import easdst.bench.reference as reference

    ran: list[str] = []

    def fake(compiled, variant, step, workers, warm):
        ran.append(step.solver)
        return replace(warm, solver=step.solver, status=statuses[step.solver], bound=warm.objective)

    monkeypatch.setattr(reference, "_chain_solve", fake)
    return ran


def test_a_chain_step_after_a_proof_and_a_step_sized_for_fewer_tasks_are_skipped(monkeypatch):
    import easdst.bench.reference as reference
    from easdst.bench.runner import build_instance

    def policy(*chain):
        return _chain_config(chain=list(chain)).reference

    compiled = build_instance(_chain_config(chain=[{"solver": "ig"}]).instances[0])
    ran = _recording_chain(monkeypatch, {"lbbd": "optimal", "cpsat": "feasible", "ig": "feasible"})
    reference.compute_reference(
        compiled, "i", Variant(), policy({"solver": "lbbd"}, {"solver": "cpsat"})
    )
    assert ran == ["lbbd"]  # nothing can beat a proven optimum
    ran.clear()
    small = {"solver": "cpsat", "max_tasks": compiled.n_tasks - 1}
    reference.compute_reference(compiled, "i", Variant(), policy({"solver": "ig"}, small))
    assert ran == ["ig"]
    ran.clear()
    fits = {"solver": "cpsat", "max_tasks": compiled.n_tasks}
    reference.compute_reference(compiled, "i", Variant(), policy({"solver": "ig"}, fits))
    assert ran == ["ig", "cpsat"]


def test_a_chain_step_with_an_energy_runs_only_on_that_variant(monkeypatch):
    import easdst.bench.reference as reference
    from easdst.bench.runner import build_instance

    chain = [{"solver": "ig"}, {"solver": "cpsat", "energy": "unaware"}]
    config = _chain_config(chain=chain)
    compiled = build_instance(config.instances[0])
    ran = _recording_chain(monkeypatch, {"cpsat": "feasible", "ig": "feasible"})
    reference.compute_reference(compiled, "i", Variant(), config.reference)
    assert ran == ["ig"]  # EA: the EU-only step is skipped
    ran.clear()
    eu = Variant("fixed", "full", "unaware")
    reference.compute_reference(compiled, "i", eu, config.reference)
    assert ran == ["ig", "cpsat"]
    assert "energy" not in _chain_config(chain=chain[:1]).normalised()["reference"]["chain"][0]
    with pytest.raises(ConfigError) as err:
        _chain_config(chain=[{"solver": "ig", "energy": "EA"}])
    assert "reference.chain[0].energy" in err.value.one_line()


def test_one_solver_may_run_twice_under_two_names_and_each_is_its_own_source(monkeypatch):
    import easdst.bench.reference as reference
    from easdst.bench.runner import build_instance

    chain = [{"solver": "lbbd"}, {"solver": "lbbd", "name": "lbbd-long", "time_limit": 60.0}]
    config = _chain_config(chain=chain)
    assert config.reference.label == "lbbd>lbbd-long"
    ran = _recording_chain(monkeypatch, {"lbbd": "feasible"})
    compiled = build_instance(config.instances[0])
    _, sources = reference.compute_reference(compiled, "i", Variant(), config.reference)
    assert ran == ["lbbd", "lbbd"]
    assert [s.source for s in sources if s.kind == "solver"][-2:] == ["lbbd", "lbbd-long"]
    assert "name" not in _chain_config(chain=chain[:1]).normalised()["reference"]["chain"][0]


def test_max_tasks_enters_the_digest_only_when_set():
    plain = _chain_config(chain=[{"solver": "ig"}])
    assert "max_tasks" not in plain.normalised()["reference"]["chain"][0]
    sized = _chain_config(chain=[{"solver": "ig", "max_tasks": 16}])
    assert sized.digest() != plain.digest()
    with pytest.raises(ConfigError) as err:
        _chain_config(chain=[{"solver": "ig", "max_tasks": 0}])
    assert "reference.chain[0].max_tasks" in err.value.one_line()


# ----------------------------------------------------------------------------- end to end
@pytest.fixture(scope="module")
def chain_store(tmp_path_factory) -> Path:
    store = tmp_path_factory.mktemp("chain") / "chain.sqlite"
    run_benchmark(load_config(DATA / "bench-chain.toml"), store, workers=1)
    return store


def test_a_chain_reference_stores_one_row_per_source_and_summarises_them(chain_store):
    with ResultStore.open(chain_store) as store:
        refs = store.references()
        sources = store.sources()
        runs = store.runs()
    assert set(refs) == {("synthetic-n2-m5-s1", EA), ("synthetic-n2-m5-s1", EU)}
    for key, row in refs.items():
        names = [s.source for s in sources[key]]
        assert names[:3] == ["greedy", "ig", "lbbd"]
        rungs = [s for s in sources[key] if s.kind == "bound"]
        assert {"bound work", "bound flow-lp"} <= {s.source for s in rungs}
        assert ("bound eu-work" in names) == (key[1] == EA)
        assert len(names) == len(set(names))
        solvers = [s for s in sources[key] if s.kind == "solver" and s.objective is not None]
        assert row.objective == min(s.objective for s in solvers)
        assert row.bound == max(s.bound for s in sources[key] if s.bound is not None)
        assert row.solver == "ig>lbbd>bounds"
        assert all(r["verified"] == 1 for r in runs if r["objective"] is not None)


def test_the_report_names_who_found_the_reference_and_which_source_bounds_it(chain_store):
    rep = build_report(chain_store)
    with ResultStore.open(chain_store) as store:
        sources = store.sources()
    for row in rep.refs.itertuples(index=False):
        key = (row.instance, row.variant)
        finders = {s.source for s in sources[key] if s.objective == row[4]}
        runs = rep.runs[(rep.runs["instance"] == key[0]) & (rep.runs["variant"] == key[1])]
        assert row[4] <= runs["objective"].min()
        assert row[5] in finders or row[5].startswith("run ")
        bounders = {s.source for s in sources[key] if s.bound == row[6]}
        assert row[7] in bounders or row[7].startswith("EU ")
        assert row.proven == (row[6] >= row[4])
    assert "ref_gap" in rep.true_table.columns
    assert not rep.sources.empty


def test_resuming_a_chain_store_recomputes_no_reference(chain_store, tmp_path):
    copy = tmp_path / "again.sqlite"
    shutil.copy(chain_store, copy)
    before = sqlite3.connect(copy).execute("SELECT COUNT(*) FROM ref_sources").fetchone()
    again = run_benchmark(load_config(DATA / "bench-chain.toml"), copy, workers=1, resume=True)
    assert again.references == 0 and again.completed == 0
    assert sqlite3.connect(copy).execute("SELECT COUNT(*) FROM ref_sources").fetchone() == before


# ----------------------------------------------------------------------------- old stores
def test_an_old_store_without_sources_still_reports_and_is_not_changed(tmp_path):
    committed = paths.ROOT / "results" / "exact-small" / "results.sqlite"
    copy = tmp_path / "old.sqlite"
    shutil.copy(committed, copy)
    data = copy.read_bytes()
    with sqlite3.connect(copy) as conn:
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert "ref_sources" not in tables
    rep = build_report(copy)
    assert copy.read_bytes() == data
    assert not rep.refs.empty and rep.sources.empty
    with ResultStore.open(copy) as store:
        refs = store.references()
        table = reference_table(rep.runs, refs, {}, store.instances())
    for row in table.itertuples(index=False):
        stored = refs[(row.instance, row.variant)]
        assert row[5] == stored.solver or row[5].startswith("run ")
        assert row.proven == (not pd.isna(row[6]) and row[6] >= row[4])
    assert list(table.columns)[4:10] == [
        "best known",
        "found by",
        "best bound",
        "bound from",
        "certified gap %",
        "proven",
    ]
