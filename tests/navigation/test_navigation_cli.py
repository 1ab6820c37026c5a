"""``easdst navigate`` and the study runner (easdst.cli.navigate, navigation.study)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from easdst.bench.studies import load_navigation_config, navigation_rows
from easdst.bench.studies import run_navigation_study as run_study
from navigation.report import write_report
from navigation.study import tasks_of
from tests import paths

ROOT = paths.ROOT


def _easdst(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    code = "import sys; from easdst.cli import main; main(sys.argv[1:])"
    return subprocess.run(
        [sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True
    )


def test_navigate_run_writes_one_store_row_per_run_and_a_report(tmp_path):
    out = tmp_path / "out"
    res = _easdst(
        "navigate",
        "run",
        "--scenario",
        "grid5-r1",
        "--method",
        "qlearning",
        "--both",
        "--episodes",
        "300",
        "--cache",
        str(tmp_path / "cache"),
        "-o",
        str(out),
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    rows = navigation_rows(out / "runs.sqlite")
    assert {(r["method"], r["eh"]) for r in rows} == {
        (m, e) for m in ("qlearning", "exact") for e in (False, True)
    }
    report = (out / "report.md").read_text()
    assert "Gap %" in report and "grid5-r1" in report
    assert (out / "qtables" / "grid5-r1-eh.npy").exists()


def test_navigate_show_prints_the_grid_with_obstacles(tmp_path):
    res = _easdst("navigate", "show", "--scenario", "base1", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("X") == 3 and "G" in res.stdout


def test_an_unknown_scenario_is_one_line_and_exit_status_2(tmp_path):
    res = _easdst("navigate", "run", "--scenario", "nope", "-o", str(tmp_path), cwd=tmp_path)
    assert res.returncode == 2
    assert "unknown scenario" in res.stderr and "Traceback" not in res.stderr


def test_quick_study_runs_in_process_into_sqlite(tmp_path):
    cfg, _ = load_navigation_config(ROOT / "bench" / "navigation-quick.toml")
    # PPO has its own rl-marked test
    cfg.study.methods = ["qlearning", "exact"]
    db = run_study(cfg, tmp_path, workers=1, cache_dir=tmp_path / "cache")
    rows = navigation_rows(db)
    assert len(rows) == len(tasks_of(cfg.plan())) == 8
    text = write_report(rows, tmp_path).read_text()
    assert text.count("\n| qlearning | EH |") == 2


def test_study_config_runs_every_row_once_per_seed_and_the_exact_once(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        '[study]\nscenarios = ["grid5-r1"]\nmethods = ["qlearning", "exact"]\nseeds = 3\n'
    )
    tasks = tasks_of(load_navigation_config(path)[0].plan())
    q = [t for t in tasks if t["method"] == "qlearning"]
    assert sorted((t["use_eh"], t["seed"]) for t in q) == [
        (e, s) for e in (False, True) for s in range(3)
    ]
    assert len([t for t in tasks if t["method"] == "exact"]) == 2


def test_energy_objective_with_a_battery_override_runs_the_energy_variants(tmp_path):
    path = tmp_path / "e.toml"
    path.write_text(
        '[study]\nscenarios = ["grid5-r1"]\nmethods = ["qlearning", "exact"]\n'
        'objective = "energy"\nepisodes = 200\n[battery]\ncapacity = 6\ninitial = 4\n'
    )
    cfg, text = load_navigation_config(path)
    tasks = tasks_of(cfg.plan())
    assert {t["scenario"] for t in tasks} == {"energy-grid5-r1"}
    assert {t["use_eh"] for t in tasks} == {True}
    db = run_study(cfg, tmp_path / "out", workers=1, cache_dir=tmp_path / "cache", text=text)
    rows = navigation_rows(db)
    assert all(r["extra"]["scenario"]["battery"]["capacity"] == 6 for r in rows)
    exact = next(r for r in rows if r["method"] == "exact")
    assert all(max(t["battery"]) <= 6 for t in exact["trials"])


def test_a_bad_battery_override_names_the_field(tmp_path):
    import pytest

    from easdst.bench.engine import ConfigError

    path = tmp_path / "b.toml"
    path.write_text('[study]\nobjective = "energy"\n[battery]\ncapacity = 0\n')
    with pytest.raises(ConfigError, match="battery.capacity"):
        load_navigation_config(path)
