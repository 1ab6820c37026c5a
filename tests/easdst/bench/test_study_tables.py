"""Per-size tables: means over instances with bootstrap intervals, and the report hook."""

from __future__ import annotations

import pytest

from easdst.bench.metrics import attach_references, runs_frame
from easdst.bench.report import build_report, write_report
from easdst.bench.store import ResultStore
from easdst.bench.study_tables import display_table, instance_values, per_size_table
from tests.easdst.bench.study_store import make_study_store


def _values(tmp_path, **kw):
    path = make_study_store(tmp_path / "s.sqlite", **kw)
    with ResultStore.open(path) as store:
        runs = attach_references(runs_frame(store.runs(), store.instances()), store.references())
    return instance_values(runs)


def test_instance_values_are_eq_32_to_34_per_instance_and_the_certified_gap_uses_the_bound(
    tmp_path,
):
    vals = _values(tmp_path, seeds=5)
    row = vals[(vals["algorithm"] == "GREEDY") & (vals["instance"] == "paper-a-m20-s1")]
    row = row[row["energy"] == "EA"].iloc[0]
    opt = 20000 + 37
    assert row["ref"] == row["best"] or row["ref"] < row["best"]
    assert row["ORE"] == pytest.approx(100 * (row["best"] - row["ref"]) / row["ref"])
    bound = int(opt * 0.9)
    assert row["ref_bound"] == bound
    assert row["gap_best"] == pytest.approx(100 * (row["best"] - bound) / row["best"])
    assert row["success"] == 1.0


def test_the_per_size_mean_lies_in_its_interval_and_counts_the_instances(tmp_path):
    table = per_size_table(_values(tmp_path, seeds=6))
    assert set(table["n_tasks"]) == {10, 20}
    assert (table["instances"] == 6).all()
    for name in ("ORE", "ARE", "WRE", "gap_best", "gap_mean"):
        assert (table[f"{name}_lo"] <= table[name]).all()
        assert (table[name] <= table[f"{name}_hi"]).all()
    m10 = table[table["n_tasks"] == 10]
    assert (m10["proven_refs"] == 6).all()
    assert "ref_cert_gap" not in table  # the refs layer's column is absent here: not faked


def test_the_report_gains_the_interval_section_only_with_several_seeds_per_size(tmp_path):
    many = make_study_store(tmp_path / "many.sqlite", seeds=5)
    out, _ = write_report(many, tmp_path / "rep-many", figures_too=False)
    assert "95 % bootstrap intervals" in (out / "report.md").read_text()
    assert (out / "tables" / "per-size-intervals.csv").exists()
    one = make_study_store(tmp_path / "one.sqlite", seeds=1)
    out1, _ = write_report(one, tmp_path / "rep-one", figures_too=False)
    assert not (out1 / "tables" / "per-size-intervals.csv").exists()
    assert build_report(one).true_table is not None


def test_instance_files_are_not_a_family_of_seeds_and_get_no_interval_section(tmp_path):
    files = make_study_store(tmp_path / "files.sqlite", seeds=5, runs=1, kind="file")
    out, _ = write_report(files, tmp_path / "rep", figures_too=False)
    assert not (out / "tables" / "per-size-intervals.csv").exists()


def test_one_size_with_several_seeds_gets_the_section_too(tmp_path):
    path = make_study_store(tmp_path / "s.sqlite", seeds=3, runs=1)
    with ResultStore.open(path) as store:
        runs = attach_references(runs_frame(store.runs(), store.instances()), store.references())
    runs = runs[runs["n_tasks"] == 20]
    table = display_table(per_size_table(instance_values(runs)))
    assert list(table["M"].unique()) == [20] and (table["instances"] == 3).all()
