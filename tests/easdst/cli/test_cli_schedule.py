"""``easdst solve``, ``check``, ``gantt``, ``simulate``: exit codes, files, messages."""

from __future__ import annotations

import json

import pytest

from easdst.cli import main
from easdst.compiled import synthetic
from easdst.result import Result


def _run(argv: list[str]) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


@pytest.fixture()
def instance_file(tmp_path):
    path = tmp_path / "inst.json"
    ci = synthetic(2, robots=3, tasks=8, orders=2, chargers=1, capacity=1, deadline_slack=30)
    path.write_text(ci.to_json())
    return path


def test_solve_writes_a_verified_result_and_check_accepts_it(instance_file, tmp_path, capsys):
    out = tmp_path / "sol.json"
    assert _run(["solve", str(instance_file), "--solver", "greedy", "-o", str(out)]) == 0
    result = Result.load(out)
    assert result.status == "feasible" and result.verified
    assert "greedy" in capsys.readouterr().out
    assert _run(["check", str(instance_file), str(out)]) == 0
    assert "ok" in capsys.readouterr().out


def test_check_exits_1_and_lists_every_broken_rule(instance_file, tmp_path, capsys):
    out = tmp_path / "sol.json"
    _run(["solve", str(instance_file), "--solver", "greedy", "-o", str(out)])
    data = json.loads(out.read_text())
    task = next(e for r in data["schedule"] for e in r["events"] if e["kind"] == "task")
    task["energy_after"] += 1
    data["objective"] += 5
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert _run(["check", str(instance_file), str(out)]) == 1
    text = capsys.readouterr().out
    assert "[energy]" in text and "[objective]" in text


def test_solve_eu_and_warm_start_and_brute(instance_file, tmp_path):
    eu = tmp_path / "eu.json"
    assert (
        _run(
            ["solve", str(instance_file), "--solver", "brute", "--energy", "unaware", "-o", str(eu)]
        )
        == 0
    )
    result = Result.load(eu)
    assert result.variant.energy == "unaware" and result.execution is not None
    warm = tmp_path / "warm.json"
    args = [
        "solve",
        str(instance_file),
        "--solver",
        "greedy",
        "--warm-start",
        str(eu),
        "-o",
        str(warm),
    ]
    assert _run(args) == 0


def test_solve_refusal_is_one_line_with_exit_2_and_writes_nothing(instance_file, tmp_path, capsys):
    out = tmp_path / "never.json"
    args = ["solve", str(instance_file), "--solver", "brute", "--sequence", "free", "-o", str(out)]
    assert _run(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert _run(["solve", str(instance_file), "--solver", "nope", "-o", str(out)]) == 2
    assert (
        _run(["solve", str(instance_file), "--solver", "greedy", "--sequence", "x", "-o", str(out)])
        == 2
    )


def test_gantt_writes_a_png(instance_file, tmp_path):
    sol = tmp_path / "sol.json"
    _run(["solve", str(instance_file), "--solver", "greedy", "-o", str(sol)])
    png = tmp_path / "g.png"
    assert _run(["gantt", str(instance_file), str(sol), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_prints_success_rate_and_table_1(instance_file, tmp_path, capsys):
    sol = tmp_path / "sol.json"
    _run(["solve", str(instance_file), "--solver", "greedy", "-o", str(sol)])
    capsys.readouterr()
    assert _run(["simulate", str(instance_file), str(sol), "--trials", "5", "--seed", "3"]) == 0
    text = capsys.readouterr().out
    assert "success rate" in text and "3 robots" in text and "energy" in text
    assert _run(["simulate", str(instance_file), str(sol), "--noise", "loud"]) == 2


def test_check_on_a_missing_solution_file_is_a_user_error(instance_file, tmp_path):
    assert _run(["check", str(instance_file), str(tmp_path / "none.json")]) == 2
