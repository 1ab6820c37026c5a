"""``easdst solve``, ``check``, ``gantt``, ``simulate``: exit codes, files, messages."""

from __future__ import annotations

import json

import pytest

from easdst.compiled import synthetic
from easdst.result import Result
from tests.easdst.cli import run_cli

_run = run_cli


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


def test_solve_param_sets_heuristic_settings_and_refuses_a_malformed_pair(
    instance_file, tmp_path, capsys
):
    out = tmp_path / "ga.json"
    argv = ["solve", str(instance_file), "--solver", "ga", "-o", str(out)]
    assert _run([*argv, "--param", "stall=0", "--param", "seed_greedy=true",
                 "--param", "iterations=7", "--param", "mutation=0.05"]) == 0  # fmt: skip
    result = Result.load(out)
    assert result.iterations == 7 and result.stats["stall"] == 0
    assert result.stats["seed_greedy"] is True and result.stats["mutation"] == 0.05
    capsys.readouterr()
    assert _run([*argv, "--param", "stall"]) == 2
    printed = capsys.readouterr()
    assert "KEY=VALUE" in printed.err + printed.out
    assert _run([*argv, "--param", "mutaton=0.1"]) == 2  # a typo is refused, not ignored


def test_solve_ig_with_a_paper_charge_rule(instance_file, tmp_path):
    out = tmp_path / "ig.json"
    argv = ["solve", str(instance_file), "--solver", "ig", "-o", str(out)]
    assert _run([*argv, "--param", "evaluations=500", "--param", "charge_rule=paper"]) == 0
    result = Result.load(out)
    assert result.status == "feasible" and result.verified
    assert result.stats["charge_rule"] == "paper"


def _subprocess_solve(args: list[str], env: dict[str, str], cwd) -> tuple[int, str, str, float]:
    import subprocess
    import sys
    import time

    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "easdst.cli", "solve", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    return done.returncode, done.stdout, done.stderr, time.perf_counter() - t0


@pytest.mark.slow
def test_the_first_solve_on_an_empty_kernel_cache_compiles_before_its_clock(tmp_path):
    """Issue 32: on an empty ``EASDST_CACHE_DIR`` the compilation (a minute on this machine)
    happens before the clock, is reported, and the limit of 4 s is still kept."""
    import os

    from easdst.generate import generate
    from easdst.instance import save_instance

    inst = tmp_path / "a.json"
    save_instance(generate("paper-a", tasks=20, seed=1), inst)
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env |= {"EASDST_CACHE_DIR": str(tmp_path / "cache"), "NUMBA_NUM_THREADS": "1"}
    out = tmp_path / "r.json"
    argv = [str(inst), "--solver", "ig", "--time-limit", "4", "-o", str(out)]
    rc, _, err, _ = _subprocess_solve(argv, env, tmp_path)
    assert rc == 0, err
    assert "kernels in" in err and "not counted in its time" in err
    result = Result.load(out)
    assert result.verified and result.runtime_s <= 1.25 * 4 + 1


def test_a_limit_of_a_trillion_seconds_is_refused_in_one_line(instance_file, capsys):
    rc = _run(["solve", str(instance_file), "--solver", "ig", "--time-limit", "1e12"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--time-limit" in err[0]


def test_a_work_budget_from_the_command_line_reaches_the_solver(instance_file, tmp_path):
    out = tmp_path / "w.json"
    rc = _run(["solve", str(instance_file), "--solver", "ig", "--work", "3000", "-o", str(out)])
    result = Result.load(out)
    assert rc == 0 and result.stop_reason == "work"
    assert result.evaluations is not None and 3000 <= result.evaluations <= 3000 + 200
