"""The verifier cannot be talked round, the cache cannot vouch for a tampered instance, and a
store cannot be corrupted by two writers (issue 16)."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from easdst.cli import main
from tests.paths import ROOT

SMALL = ROOT / "instances" / "small" / "charger-cap1-r2-t6-s6.json"
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def _run(argv: list[str]) -> int:
    try:
        main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def _solution(tmp_path: Path) -> Path:
    from easdst.compile import load_compiled
    from easdst.solvers import solve

    out = tmp_path / "sol.json"
    solve(load_compiled(SMALL), "greedy").save(out)
    return out


# ----------------------------------------------------------------------------- check
def test_check_energy_aware_rejects_a_relabelled_ea_violation(tmp_path, capsys):
    sol = _solution(tmp_path)
    data = json.loads(sol.read_text())
    robot = next(r for r in data["schedule"] if r["events"])
    for event in robot["events"]:  # the battery runs 823 J below empty from the first event on
        event["energy_before"] -= 823_000 + 10**8
        event["energy_after"] -= 823_000 + 10**8
    data["variant"]["energy"] = "unaware"  # ... and the file claims the EU rules
    sol.write_text(json.dumps(data))
    capsys.readouterr()

    assert _run(["check", str(SMALL), str(sol)]) == 0  # EU rules: no energy rule, it passes
    relabelled = capsys.readouterr().out
    rules = relabelled.splitlines()[0]
    assert rules.startswith("rules of fixed/EU (from the file)") and "energy" not in rules

    assert _run(["check", str(SMALL), str(sol), "--energy", "aware"]) == 1
    text = capsys.readouterr().out
    assert "rules of fixed/full/EA (forced: energy)" in text
    assert "energy, capacity" in text.splitlines()[0]
    assert "[energy]" in text


def test_check_rejects_a_bound_above_the_makespan_and_optimal_with_a_gap(tmp_path, capsys):
    sol = _solution(tmp_path)
    data = json.loads(sol.read_text())
    for change in ({"bound": data["objective"] + 1}, {"status": "optimal", "bound": 0}):
        sol.write_text(json.dumps({**data, **change}))
        assert _run(["check", str(SMALL), str(sol)]) == 1
        assert "[bound]" in capsys.readouterr().out


# ----------------------------------------------------------------------------- the cache
def test_a_tampered_cache_file_is_detected_and_check_does_not_trust_it(tmp_path, monkeypatch):
    from easdst import compile as comp
    from easdst.instance import load_instance

    monkeypatch.setenv("EASDST_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("EASDST_NO_DISK_CACHE", raising=False)
    inst = load_instance(SMALL)
    comp._MEMORY.clear()
    honest = comp.compile_instance(inst)
    (cached,) = (tmp_path / "cache" / "compiled").glob("*.json")
    assert comp._disk_get(cached.stem).to_json() == honest.to_json()

    wrapper = json.loads(cached.read_text())
    body = json.loads(wrapper["compiled"])
    assert body["capacity"] == [1]
    body["capacity"] = [2]  # the charger now takes two robots at once
    wrapper["compiled"] = json.dumps(body)
    cached.write_text(json.dumps(wrapper))

    assert comp._disk_get(cached.stem) is None  # hash mismatch: detected, not trusted
    comp._MEMORY.clear()
    again = comp.compile_instance(inst)
    assert again.to_json() == honest.to_json() and list(again.capacity) == [1]
    assert json.loads(json.loads(cached.read_text())["compiled"])["capacity"] == [1]  # rewritten

    # Even a forger who also fixes the hash cannot vouch for a schedule: check compiles afresh.
    body["capacity"] = [2]
    forged = json.dumps(body)
    cached.write_text(
        json.dumps({"key": cached.stem, "sha256": comp._sha(forged), "compiled": forged})
    )
    comp._MEMORY.clear()
    assert list(comp.compile_instance(inst).capacity) == [2]  # the forgery fools the cache ...
    assert list(comp.load_compiled(SMALL, use_cache=False).capacity) == [1]  # ... not check
    comp._MEMORY.clear()


# ----------------------------------------------------------------------------- the store
_CONFIG = """
name = "two-writers"
seed = 3
runs = 8
[reference]
solver = "none"
[[instances]]
synthetic = { robots = 3, tasks = 8, battery = 0.6 }
seeds = [1, 2]
[[algorithms]]
solver = "apso"
variants = ["EA", "EU"]
params = { population = 30, iterations = 60, stall = 0 }
"""


@pytest.mark.slow
def test_two_concurrent_bench_runs_on_one_store_end_with_one_refusal(tmp_path):
    config = tmp_path / "two.toml"
    config.write_text(_CONFIG)
    store = tmp_path / "store.sqlite"
    cmd = [sys.executable, "-m", "easdst.cli", "bench", str(config), "-o", str(store)]
    cmd += ["--workers", "1", "--quiet", "--resume"]
    first = subprocess.Popen(
        cmd, cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and first.poll() is None:  # the first holds the store
        if store.exists() and store.stat().st_size > 0:
            break
        time.sleep(0.05)
    second = subprocess.run(cmd, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    assert first.poll() is None, "the first run ended before the second started: make it longer"
    out, err = first.communicate(timeout=300)

    assert first.returncode == 0, err[-2000:]
    assert second.returncode == 2, second.stderr[-2000:]
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in second.stderr, second.stderr
    assert "in use by another easdst process" in lines[0] and str(store) in lines[0]

    with sqlite3.connect(store) as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        keys = [k for (k,) in conn.execute("SELECT key FROM runs")]
        planned = int(
            conn.execute("SELECT value FROM meta WHERE key = 'planned_runs'").fetchone()[0]
        )
    assert len(keys) == len(set(keys)) == planned == 2 * 2 * 8
    assert not Path(str(store) + "-wal").exists() or Path(str(store) + "-wal").stat().st_size == 0
