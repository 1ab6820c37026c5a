"""``easdst export``: a bag or a queue file from a solution; a bad solution file exits 2."""

from __future__ import annotations

import json

import pytest

from tests.easdst.cli import run_cli
from tests.paths import ROOT

INSTANCE = ROOT / "instances" / "small" / "r2-t4-s1.json"


_run = run_cli


@pytest.fixture(scope="module")
def solution(tmp_path_factory):
    out = tmp_path_factory.mktemp("sol") / "sol.json"
    assert _run(["solve", str(INSTANCE), "--solver", "greedy", "-o", str(out)]) == 0
    return out


def test_export_rosbag2_writes_a_bag_directory(solution, tmp_path, capsys):
    out = tmp_path / "plan.bag"
    args = ["export", str(INSTANCE), str(solution), "--format", "rosbag2", "-o", str(out)]
    assert _run(args) == 0
    assert (out / "metadata.yaml").is_file() and (out / "plan.bag.db3").is_file()
    assert "wrote" in capsys.readouterr().out
    assert _run(args) == 2  # no silent overwrite
    assert _run([*args, "--force"]) == 0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no scratch left


def test_export_queues_writes_json(solution, tmp_path):
    out = tmp_path / "queues.json"
    assert _run(["export", str(INSTANCE), str(solution), "--format", "queues", "-o", str(out)]) == 0
    assert json.loads(out.read_text())["format"] == "easdst-queues/1"


def _bad_files(tmp_path, solution):
    good = json.loads(solution.read_text())
    no_schedule = dict(good, schedule=None, status="error")
    broken = json.loads(solution.read_text())
    broken["schedule"][0]["events"][0]["end"] += 1  # travel no longer meets the next event
    cases = {
        "not-json.json": "{",
        "not-a-result.json": json.dumps({"hello": 1}),
        "no-schedule.json": json.dumps(no_schedule),
        "broken.json": json.dumps(broken),
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
    return [tmp_path / name for name in cases]


@pytest.mark.parametrize("fmt", ["rosbag2", "queues"])
def test_a_bad_solution_file_exits_2_with_one_line_and_writes_nothing(
    solution, tmp_path, capsys, fmt
):
    for bad in _bad_files(tmp_path, solution):
        out = tmp_path / f"out-{bad.stem}"
        capsys.readouterr()
        assert _run(["export", str(INSTANCE), str(bad), "--format", fmt, "-o", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error:") and "\n" not in err and str(bad) in err
        assert not out.exists()


def test_an_unknown_format_exits_2(solution, tmp_path, capsys):
    out = tmp_path / "x"
    assert _run(["export", str(INSTANCE), str(solution), "--format", "bag1", "-o", str(out)]) == 2
    assert "--format" in capsys.readouterr().err
