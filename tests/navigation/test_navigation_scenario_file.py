"""Scenario files (navigation.scenario_file) and ``easdst navigate run --scenario FILE.json``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest

from easdst.bench.studies import navigation_rows as read_runs
from navigation.scenario import ScenarioError
from navigation.scenario_file import SCHEMA_PATH, load_scenario, schema_text
from tests import paths

EXAMPLE = paths.ROOT / "bench" / "navigation-scenario-example.json"


def _easdst(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    code = "import sys; from easdst.cli import main; main(sys.argv[1:])"
    return subprocess.run(
        [sys.executable, "-c", code, *args], cwd=cwd, capture_output=True, text=True
    )


def test_shipped_json_schema_is_up_to_date():
    assert SCHEMA_PATH.read_text() == schema_text()


def test_example_scenario_file_validates_against_the_json_schema_and_loads():
    data = json.loads(EXAMPLE.read_text())
    jsonschema.validate(data, json.loads(SCHEMA_PATH.read_text()))
    sc = load_scenario(EXAMPLE)
    assert sc.size == 6 and sc.battery is not None and sc.objective == "energy"


def _write(tmp_path, **changes) -> Path:
    data = json.loads(EXAMPLE.read_text())
    for key, value in changes.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"size": 1}, "size"),
        ({"goals": None}, "goals"),
        ({"goals": [[9, 9]]}, "goals"),
        ({"starts": [[[0, 5], [0, 4]]]}, "starts"),
        ({"battery": {"capacity": 3, "initial": 5}}, "battery.initial"),
        ({"batery": {}}, "batery"),
        ({"objective": "fast"}, "objective"),
        ({"objective": "energy", "battery": None}, "battery"),
        ({"lights": [[0, "a"]]}, "lights[0][1]"),
    ],
)
def test_a_malformed_scenario_file_names_the_field(tmp_path, changes, field):
    with pytest.raises(ScenarioError) as info:
        load_scenario(_write(tmp_path, **changes))
    assert info.value.field == field
    assert str(tmp_path / "bad.json") in str(info.value)


def test_navigate_run_on_a_scenario_file_runs_the_users_grid(tmp_path):
    out = tmp_path / "out"
    res = _easdst(
        "navigate", "run", "--scenario", str(EXAMPLE), "--method", "qlearning",
        "--episodes", "400", "--cache", str(tmp_path / "cache"), "-o", str(out), cwd=tmp_path,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    rows = read_runs(out / "runs.sqlite")
    assert {(r["scenario"], r["method"]) for r in rows} == {
        ("corridor", "qlearning"),
        ("corridor", "exact"),
    }
    exact = next(r for r in rows if r["method"] == "exact")
    assert exact["successes"] == 4
    assert "corridor" in (out / "report.md").read_text()


def test_navigate_run_on_a_malformed_file_exits_2_naming_the_field(tmp_path):
    bad = _write(tmp_path, battery={"capacity": 3, "initial": 5})
    res = _easdst(
        "navigate", "run", "--scenario", str(bad), "-o", str(tmp_path / "o"), cwd=tmp_path
    )
    assert res.returncode == 2
    assert "battery.initial" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()
    broken = tmp_path / "broken.json"
    broken.write_text("{ not json")
    res = _easdst("navigate", "run", "--scenario", str(broken), cwd=tmp_path)
    assert res.returncode == 2 and "malformed JSON" in res.stderr
