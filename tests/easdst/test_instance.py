"""Instance files: schema, round trip, and one-line errors for every kind of bad input."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from easdst.cli import main
from easdst.compile import load_feasible_instance
from easdst.errors import InstanceError
from easdst.generate import generate
from easdst.instance import (
    SCHEMA_PATH,
    dump_instance,
    load_instance,
    save_instance,
    schema_text,
)
from easdst.schema import Instance
from tests import paths

ROOT = paths.ROOT


@pytest.fixture(scope="module")
def small_instance() -> Instance:
    return generate("random", robots=2, tasks=4, orders=2, seed=11)


@pytest.fixture()
def small_data(small_instance: Instance) -> dict:
    return json.loads(dump_instance(small_instance))


def _write(tmp_path: Path, data: object, name: str = "bad.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def _cli_error(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as exc:
        main(list(argv))
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


def test_published_schema_is_up_to_date():
    assert SCHEMA_PATH.read_text() == schema_text(), "run: python -m easdst.instance --write-schema"


def test_shipped_instances_validate_against_published_schema():
    schema = json.loads(SCHEMA_PATH.read_text())
    files = [f for f in sorted((ROOT / "instances").rglob("*.json")) if "optima" not in f.parts]
    assert len(files) >= 10
    for f in files:
        jsonschema.validate(json.loads(f.read_text()), schema)


def test_schema_round_trip_is_lossless(tmp_path, small_instance):
    path = tmp_path / "a.json"
    save_instance(small_instance, path)
    again = load_instance(path)
    assert again == small_instance
    save_instance(again, tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_save_leaves_no_temporary_files(tmp_path, small_instance):
    save_instance(small_instance, tmp_path / "x.json")
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]


# (mutation, expected field path in the message)
BAD_INPUTS = {
    "missing field": (lambda d: d["robots"][0].pop("initial_charge"), "robots[0].initial_charge"),
    "negative capacity": (lambda d: d["chargers"][0].update(capacity=-1), "chargers[0].capacity"),
    "negative payload": (lambda d: d["tasks"][1].update(payload_kg=-2), "tasks[1].payload_kg"),
    "charge above 100 %": (
        lambda d: d["robots"][1].update(initial_charge=1.5),
        "robots[1].initial_charge",
    ),
    "pick inside a shelf": (
        lambda d: d["tasks"][2].update(pick={"x": 2.0, "y": 3.4}),
        "tasks[2].pick",
    ),
    "start inside a shelf": (
        lambda d: d["robots"][0].update(start={"x": 8.5, "y": 3.4}),
        "robots[0].start",
    ),
    "pick off the floor": (
        lambda d: d["tasks"][0].update(pick={"x": 25.0, "y": 3.0}),
        "tasks[0].pick",
    ),
    "order with no tasks": (
        lambda d: d["orders"].append({"id": 9, "deadline_s": 100.0}),
        "orders[2]",
    ),
    "unknown order": (lambda d: d["tasks"][0].update(order=7), "tasks[0].order"),
    "duplicate task id": (lambda d: d["tasks"][1].update(id=d["tasks"][0]["id"]), "tasks[1].id"),
    "unknown field": (lambda d: d.update(colour="red"), "colour"),
    "no tasks": (lambda d: d.update(tasks=[]), "tasks"),
    "tiny battery": (lambda d: [r.update(battery_wh=0.01) for r in d["robots"]], "tasks["),
    "zero deadline": (lambda d: d["orders"][0].update(deadline_s=0), "orders[0].deadline_s"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_invalid_input_exits_2_naming_the_field(tmp_path, capsys, small_data, case):
    mutate, field = BAD_INPUTS[case]
    mutate(small_data)
    path = _write(tmp_path, small_data)
    with pytest.raises(InstanceError) as exc:
        load_feasible_instance(path)
    assert str(path) in str(exc.value) and field in str(exc.value)
    assert "fix:" in str(exc.value)
    err = _cli_error(capsys, "compile", str(path))
    assert field in err and str(path) in err


def test_malformed_json_exits_2_with_line_and_column(tmp_path, capsys):
    path = _write(tmp_path, '{"name": "x", "robots": [}')
    err = _cli_error(capsys, "compile", str(path))
    assert "line 1 column" in err and "malformed JSON" in err


def test_missing_file_exits_2(tmp_path, capsys):
    err = _cli_error(capsys, "compile", str(tmp_path / "nope.json"))
    assert "file not found" in err


def test_infeasible_task_is_an_instance_error_naming_the_task(tmp_path, small_data):
    for r in small_data["robots"]:
        r["battery_wh"] = 0.02
    path = _write(tmp_path, small_data)
    with pytest.raises(InstanceError, match=r"tasks\[\d\].*needs .* Wh"):
        load_feasible_instance(path)


def test_show_writes_a_png(tmp_path, small_instance):
    path = tmp_path / "i.json"
    save_instance(small_instance, path)
    out = tmp_path / "map.png"
    main(["show", str(path), "-o", str(out)])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
