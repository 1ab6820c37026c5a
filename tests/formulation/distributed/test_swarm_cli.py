"""``easdst swarm``: generate, solve, compare, the instance schema errors and the run store."""

from __future__ import annotations

import json
import tomllib

import pytest

from easdst.bench.engine import ConfigError
from easdst.bench.studies import load_swarm_config, swarm_rows
from easdst.bench.studies import run_swarm_study as run_study
from easdst.cli import main
from easdst.errors import InstanceError
from formulation.distributed.generator import generate
from formulation.distributed.schema import instance_to_dict, load_instance, save_instance
from formulation.distributed.study import SwarmStudyConfig, cases
from tests import paths

QUICK = paths.BENCH / "swarm-quick.toml"


def load_config(path):
    return load_swarm_config(path)[0]


TINY = """
name = "tiny"
methods = [["full", "mgm"], ["sensing", "dsa"]]
[instances]
devices = 3
slots = 16
coupling = 1.0
seeds = [1]
[algorithm]
max_rounds = 3
[sweep]
period = [2]
"""


def _exit_code(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return int(exc.value.code or 0)


def test_generated_instance_round_trips_through_its_json_file(tmp_path):
    inst = generate(devices=3, slots=16, seed=3, forecast_error=0.1)
    path = tmp_path / "i.json"
    save_instance(inst, path)
    assert load_instance(path) == inst


def test_bad_instance_field_is_reported_with_file_path_and_fix(tmp_path):
    data = instance_to_dict(generate(devices=2, slots=16, seed=1))
    data["subtasks"][1]["duration"] = 0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(InstanceError) as exc:
        load_instance(bad)
    text = exc.value.one_line()
    assert str(bad) in text and "subtasks[1].duration" in text and "fix" in text


def test_inconsistent_instance_names_the_field(tmp_path):
    data = instance_to_dict(generate(devices=3, slots=16, seed=1, coupling=1.0))
    data["neighbours"] = []
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(InstanceError, match="neighbours"):
        load_instance(bad)


def test_cli_exits_2_on_a_bad_instance_file(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert _exit_code(["swarm", "solve", str(bad)]) == 2
    assert "bad.json" in capsys.readouterr().err


def test_cli_generate_then_solve_centralised_and_distributed(tmp_path, capsys):
    path = tmp_path / "s.json"
    main(["swarm", "generate", "--devices", "3", "--slots", "16", "--seed", "2", "-o", str(path)])
    main(["swarm", "solve", str(path), "--method", "centralised", "--solver", "milp"])
    central = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    out = tmp_path / "r.json"
    main(["swarm", "solve", str(path), "--method", "full", "--rule", "mgm", "-o", str(out)])
    dist = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert central["status"] == "optimal"
    assert dist["objective"] <= central["objective"]
    assert dist["brownouts"] == 0
    assert json.loads(out.read_text())["trace"][0]["round"] == 0


def test_unknown_method_is_a_user_error(tmp_path):
    path = tmp_path / "s.json"
    save_instance(generate(devices=2, slots=16, seed=1), path)
    assert _exit_code(["swarm", "solve", str(path), "--method", "telepathy"]) == 2
    assert _exit_code(["swarm", "solve", str(path), "--method", "none", "--rule", "mgm"]) == 2


def test_bad_study_config_is_reported_before_anything_runs(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(TINY.replace("max_rounds", "max_roundz"))
    with pytest.raises(ConfigError, match="max_roundz"):
        load_config(cfg)


def test_quick_config_is_valid():
    refs, runs = cases(load_config(QUICK))
    assert refs and runs


def test_study_writes_one_store_row_per_run_and_the_report(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(TINY)
    out = tmp_path / "out"
    main(["swarm", "compare", str(cfg), "-o", str(out)])
    refs, runs = cases(load_config(cfg))
    rows = [
        (r["method"], r["gap"], r["brownouts"], r["bytes"]) for r in swarm_rows(out / "runs.sqlite")
    ]
    assert len(rows) == len(refs) + len(runs)
    assert all(r[2] == 0 for r in rows)
    assert {r[0] for r in rows} == {"centralised", "full", "sensing", "periodic"}
    assert [r[3] for r in rows if r[0] == "sensing"] == [0]
    for name in ("summary.md", "summary.csv", "trace.csv", "gap_vs_bytes.png", "sweeps.png"):
        assert (out / name).stat().st_size > 0
    header = (out / "trace.csv").read_text().splitlines()[0]
    assert header.startswith("run,instance,label,sweep,sweep_value,round,time_s,objective")


@pytest.mark.slow
def test_dask_cluster_and_in_process_give_the_same_numbers(tmp_path):
    cfg = SwarmStudyConfig.model_validate(tomllib.loads(TINY))
    keys = ("label", "objective", "gap", "messages", "bytes", "rounds", "belief_error")

    def numbers(workers: int) -> list[tuple]:
        rows = run_study(cfg, tmp_path / f"w{workers}", workers=workers)
        return sorted(tuple(r[k] for k in keys) for r in rows)

    assert numbers(1) == numbers(2)
