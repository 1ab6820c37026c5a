"""The batch benchmark end to end: CLI, report, kill-and-resume, backend independence."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from easdst.bench import load_config, run_benchmark
from tests import paths

DATA = paths.DATA
ROOT = paths.ROOT
ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def _easdst(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "easdst.cli", *args]
    return subprocess.run(cmd, cwd=cwd, env=ENV, capture_output=True, text=True, timeout=170)


def _rows(store: Path, sql: str) -> list[tuple]:
    with sqlite3.connect(store) as conn:
        return conn.execute(sql).fetchall()


RESULT_COLUMNS = (
    "key, seed, status, objective, planned_makespan, executed_makespan, failures, "
    "evaluations, iterations, history, verified"
)


def test_bench_then_report_prints_ore_are_wre_and_every_run_is_verified(tmp_path):
    store = tmp_path / "tiny.sqlite"
    bench = _easdst(
        "bench", str(DATA / "bench-tiny.toml"), "-o", str(store), "--workers", "1", cwd=tmp_path
    )
    assert bench.returncode == 0, bench.stderr
    planned = len(load_config(DATA / "bench-tiny.toml").runs())
    assert _rows(store, "SELECT COUNT(*), SUM(verified) FROM runs") == [(planned, planned)]
    assert _rows(store, "SELECT COUNT(*) FROM refs WHERE status = 'optimal'") == [(4,)]
    report = _easdst("report", str(store), "-o", str(tmp_path / "rep"), cwd=tmp_path)
    assert report.returncode == 0, report.stderr
    header = next(line for line in report.stdout.splitlines() if "ORE" in line)
    assert "ARE" in header and "WRE" in header
    for name in ("report.md", "report.html", "README.md", "tables/errors-true-reference.csv"):
        assert (tmp_path / "rep" / name).exists(), name
    assert "tiny.sqlite" in (tmp_path / "rep" / "README.md").read_text()
    assert list((tmp_path / "rep" / "figures").glob("completion-*.png"))


def test_resuming_a_finished_store_runs_nothing_and_a_new_run_into_it_is_refused(tmp_path):
    store = tmp_path / "tiny.sqlite"
    cfg = load_config(DATA / "bench-tiny.toml")
    first = run_benchmark(cfg, store, workers=1)
    again = run_benchmark(cfg, store, workers=1, resume=True)
    assert again.completed == 0 and again.skipped == first.planned
    refused = _easdst("bench", str(DATA / "bench-tiny.toml"), "-o", str(store), cwd=tmp_path)
    assert refused.returncode == 2 and "--resume" in refused.stderr


def test_a_benchmark_killed_mid_run_resumes_to_exactly_one_row_per_planned_run(tmp_path):
    config = DATA / "bench-kill.toml"
    store = tmp_path / "kill.sqlite"
    planned = len(load_config(config).runs())
    cmd = [sys.executable, "-m", "easdst.cli", "bench", str(config), "-o", str(store)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "1", "--quiet"], cwd=tmp_path, env=ENV, stdout=subprocess.DEVNULL
    )
    done = 0
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if store.exists():
            try:
                done = _rows(store, "SELECT COUNT(*) FROM runs")[0][0]
            except sqlite3.OperationalError:
                done = 0
            if done >= 3:
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the benchmark ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed_at = _rows(store, "SELECT COUNT(*) FROM runs")[0][0]
    assert 3 <= killed_at < planned
    resumed = subprocess.run(
        [*cmd, "--workers", "1", "--resume", "--quiet"],
        cwd=tmp_path,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=170,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert f"{killed_at} already stored" in resumed.stdout
    keys = [k for (k,) in _rows(store, "SELECT key FROM runs")]
    assert len(keys) == len(set(keys)) == planned
    assert {k for (k,) in _rows(store, "SELECT key FROM runs")} == {
        r.key for r in load_config(config).runs()
    }


def test_the_same_config_gives_the_same_numbers_in_process_and_on_a_dask_cluster(tmp_path):
    cfg = load_config(DATA / "bench-tiny.toml")
    run_benchmark(cfg, tmp_path / "one.sqlite", workers=1)
    run_benchmark(cfg, tmp_path / "dask.sqlite", workers=2)
    one = _rows(tmp_path / "one.sqlite", f"SELECT {RESULT_COLUMNS} FROM runs ORDER BY key")
    dask = _rows(tmp_path / "dask.sqlite", f"SELECT {RESULT_COLUMNS} FROM runs ORDER BY key")
    assert one == dask and len(one) == len(cfg.runs())
    workers = _rows(tmp_path / "dask.sqlite", "SELECT COUNT(DISTINCT worker) FROM runs")[0][0]
    assert workers >= 1
    refs = "SELECT instance, variant, status, objective, bound FROM refs ORDER BY 1, 2"
    assert _rows(tmp_path / "one.sqlite", refs) == _rows(tmp_path / "dask.sqlite", refs)


@pytest.mark.slow
def test_quick_config_runs_end_to_end_with_the_default_cluster(tmp_path):
    store = tmp_path / "quick.sqlite"
    bench = _easdst(
        "bench", str(ROOT / "bench" / "quick.toml"), "-o", str(store), "--quiet", cwd=ROOT
    )
    assert bench.returncode == 0, bench.stderr
    planned = len(load_config(ROOT / "bench" / "quick.toml").runs())
    assert _rows(store, "SELECT COUNT(*), SUM(verified) FROM runs") == [(planned, planned)]
    report = _easdst("report", str(store), "-o", str(tmp_path / "rep"), cwd=ROOT)
    assert report.returncode == 0, report.stderr
    assert all(m in report.stdout for m in ("ORE", "ARE", "WRE"))


def test_a_run_below_a_proven_optimum_stops_the_benchmark_and_is_not_stored(tmp_path):
    from easdst.bench.reference import BelowOptimumBug
    from easdst.bench.store import ReferenceRow, ResultStore

    cfg = load_config(DATA / "bench-tiny.toml")
    store = tmp_path / "bug.sqlite"
    with ResultStore.create(store, cfg.digest(), {}) as st:
        for inst in cfg.instances:
            for v in cfg.variants():
                energy = "EA" if v.aware else "EU"
                # a (wrong) proven optimum far above anything: every run "beats" it
                st.put_reference(
                    ReferenceRow(inst.id, v.label(), energy, "cpsat", "optimal", 10**9, 10**9)
                )
    with pytest.raises(BelowOptimumBug, match="below the proven optimum"):
        run_benchmark(cfg, store, workers=1, resume=True)
    assert _rows(store, "SELECT COUNT(*) FROM runs") == [(0,)]


def test_known_optima_with_the_same_digest_are_used_and_others_are_ignored(tmp_path):
    import json

    from easdst.bench import parse_config
    from easdst.compiled import synthetic

    ci = synthetic(robots=2, tasks=4, seed=3)
    known = {
        "instances": {
            "syn-n2-m4-s3": {"digest": ci.replace(name="syn-n2-m4-s3").digest(), "variants": {}},
            "syn-n2-m4-s4": {"digest": "not-this-data", "variants": {}},
        }
    }
    for rec in known["instances"].values():
        rec["variants"]["fixed/full/EA"] = {"optimum": 1, "bound": 1}
    path = tmp_path / "optima.json"
    path.write_text(json.dumps(known))
    cfg = parse_config(
        {
            "name": "k",
            "instances": [
                {"synthetic": {"robots": 2, "tasks": 4}, "seeds": [3, 4], "label": "syn"}
            ],
            "algorithms": [{"solver": "greedy", "variants": ["EA"]}],
            "reference": {"solver": "none", "known": str(path)},
        }
    )
    run_benchmark(cfg, tmp_path / "k.sqlite", workers=1)
    refs = _rows(
        tmp_path / "k.sqlite", "SELECT instance, solver, status, objective FROM refs ORDER BY 1"
    )
    assert refs == [("syn-n2-m4-s3", "known", "optimal", 1), ("syn-n2-m4-s4", "none", "none", None)]
