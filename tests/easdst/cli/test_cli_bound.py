"""``easdst bound``: the ladder table, the best bound, the certified gap of a schedule."""

from __future__ import annotations

from pathlib import Path

import pytest

from easdst.compiled import synthetic
from tests.easdst.cli import run_cli

_run = run_cli


@pytest.fixture()
def instance_file(tmp_path: Path) -> Path:
    path = tmp_path / "inst.json"
    path.write_text(synthetic(3, robots=2, tasks=6, capacity=1, battery=0.2).to_json())
    return path


def test_bound_prints_every_rung_the_best_and_greedys_gap(
    instance_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _run(["bound", str(instance_file)]) == 0
    out = capsys.readouterr().out
    for name in ("single-task", "work", "flow-lp", "dp-partition", "eu-work"):
        assert name in out
    assert "best bound" in out and "schedule of greedy" in out and "certified gap" in out


def test_bound_reports_the_gap_of_a_given_solution(
    instance_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sol = tmp_path / "sol.json"
    assert _run(["solve", str(instance_file), "--solver", "lbbd", "-o", str(sol)]) == 0
    capsys.readouterr()
    assert _run(["bound", str(instance_file), "--solution", str(sol)]) == 0
    out = capsys.readouterr().out
    assert f"schedule of {sol}" in out and "certified gap 0.00 %" in out


def test_bound_refuses_a_solution_of_another_variant(
    instance_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sol = tmp_path / "sol.json"
    assert _run(["solve", str(instance_file), "--solver", "greedy", "-o", str(sol)]) == 0
    code = _run(["bound", str(instance_file), "--solution", str(sol), "--charging", "partial"])
    assert code == 2
    assert "not fixed/partial/EA" in capsys.readouterr().err
