"""The claims table: numbers, intervals, tests and verdicts on a store with known answers."""

from __future__ import annotations

import subprocess
import sys

import pytest

from easdst.bench.claims import build_claims, verdict, write_claims
from easdst.bench.stats import Interval, PairedTest
from tests import paths
from tests.easdst.bench.study_store import make_study_store


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return make_study_store(tmp_path_factory.mktemp("claims") / "s.sqlite", seeds=5, runs=2)


def _line(table, start):
    rows = table[table["claim"].str.startswith(start)]
    assert len(rows) >= 1, start
    return rows.iloc[0]


def test_the_claims_built_into_the_store_are_supported(study):
    table = build_claims([study])
    assert set(table["scenario"]) == {"study-t"}
    gain = _line(table, "(a)")
    assert gain["verdict"] == "supported", gain.to_dict()
    assert "15." in gain["numbers"]  # about 15 % by construction
    for start in (
        "(b) GA most accurate (ARE %): GA vs APSO",
        "(b) GA most accurate (ARE %): GA vs PSO",
    ):
        assert _line(table, start)["verdict"] == "supported"
    assert _line(table, "(c) APSO fastest (s per run): APSO vs GA")["verdict"] == "supported"
    assert _line(table, "(d)")["verdict"] == "supported"
    assert "n = 10" in _line(table, "(d)")["test"]  # 2 sizes x 5 seeds, pooled


def test_new_claims_name_the_closest_method_and_the_decoders_share(study):
    table = build_claims([study])
    closest = _line(table, "(f) certified gap: IG (closest)")
    assert closest["verdict"] == "measured"
    greedy = _line(table, "(f) certified gap: GREEDY farther than IG")
    assert greedy["verdict"] == "supported"
    dec = _line(table, "(g) GA's error")
    assert "proven optima" in dec["numbers"] and dec["verdict"] == "supported"


def test_verdicts_follow_the_written_rules():
    def test(p):
        return PairedTest("x", "y", 10, 1.0, p, 1.0, "greater", "", p)

    up = Interval(5.0, 2.0, 8.0, 10)
    across = Interval(1.0, -1.0, 3.0, 10)
    down = Interval(-5.0, -8.0, -2.0, 10)
    assert verdict(up, 0.0, "above", test(0.01)) == "supported"
    assert verdict(up, 0.0, "above", test(0.2)) == "inconclusive"
    assert verdict(across, 0.0, "above", test(0.01)) == "inconclusive"
    assert verdict(down, 0.0, "above", test(0.01)) == "not supported"
    assert verdict(up, 0.0, "above", test(0.01), size=15.0) == "not supported"
    assert verdict(up, 0.0, "above", PairedTest("x", "y", 4, None, None, 1.0)) == "inconclusive"
    assert verdict(up, 0.0, "above", None) == "measured"


def test_too_few_instances_give_inconclusive_lines_not_p_values(tmp_path):
    store = make_study_store(tmp_path / "few.sqlite", seeds=1, runs=1)
    table = build_claims([store])  # 2 instances in all
    gain = _line(table, "(a)")
    assert "too few instances" in gain["test"] and gain["verdict"] == "inconclusive"
    assert set(table["verdict"]) <= {"inconclusive", "measured"}  # never decided on 2 instances


@pytest.mark.slow
def test_the_cli_writes_the_markdown_table(study, tmp_path):
    out = tmp_path / "claims.md"
    cmd = [sys.executable, "-m", "easdst.cli", "report", "claims", str(study), "-o", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=paths.ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert "| scenario | claim | numbers | 95 % interval | test | verdict |" in text
    assert "supported" in text
    missing = subprocess.run(
        [*cmd[:5], str(tmp_path / "nope.sqlite"), "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=paths.ROOT,
        timeout=120,
    )
    assert missing.returncode == 2 and "no such store" in missing.stderr


def test_write_claims_returns_what_it_wrote(study, tmp_path):
    table = write_claims([study], tmp_path / "c.md")
    assert len(table) == (tmp_path / "c.md").read_text().count("| study-t |")


def test_holm_corrects_within_a_claims_pairs_not_across_claims(study):
    from easdst.bench.claims import load_values, scenario_claims

    claims = scenario_claims(*load_values(study))
    (a,) = [c for c in claims if c.claim.startswith("(a)")]
    assert a.test is not None and a.test.p_holm == a.test.p  # a family of one
    b = [c.test for c in claims if c.claim.startswith("(b)")]
    assert len(b) == 2 and all(t is not None and t.p is not None for t in b)
    smaller = min(t.p for t in b)
    assert min(t.p_holm for t in b) == pytest.approx(min(1.0, 2 * smaller))  # m = 2, not all


def test_an_eu_execution_that_runs_a_robot_flat_never_counts_as_finishing_sooner():
    """Scenario C: EU plans run robots flat and stop early; that stop is not a makespan."""
    import math

    import pandas as pd

    from easdst.bench.claims import _ea_gain, _eu_unfinished

    values = pd.DataFrame(
        {
            "instance": ["i1", "i1", "i2", "i2", "i3", "i3"],
            "energy": ["EA", "EU", "EA", "EU", "EA", "EU"],
            # i1: EU ran flat (infinite); i2: both finish; i3: EA did not finish (left out)
            "executed": [8000.0, math.inf, 900.0, 1000.0, math.inf, 700.0],
        }
    )
    gain = _ea_gain(values)
    assert gain.to_dict() == {"i1": 100.0, "i2": 10.0}
    assert _eu_unfinished(values) == 1


def test_instance_values_marks_an_execution_with_a_failure_as_unfinished():
    import math

    import pandas as pd

    from easdst.bench.study_tables import _executed

    ok = pd.Series([0, 0])
    assert _executed(pd.Series([700.0, 900.0]), ok, pd.Series([1, 1])) == 800.0
    assert _executed(pd.Series([700.0, 900.0]), pd.Series([0, 2]), pd.Series([1, 1])) == math.inf
    assert math.isnan(_executed(pd.Series([None, None]), ok, pd.Series([None, None])))
