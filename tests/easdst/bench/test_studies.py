"""The swarm and navigation studies on the one study engine: a SIGKILL mid-study and
``--resume`` end with exactly one row per planned case; a bad config is one line, exit 2."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from easdst.bench.engine import ConfigError
from easdst.bench.studies import load_navigation_config, load_swarm_config
from formulation.distributed.study import case_key, cases
from navigation.study import task_key, tasks_of
from tests import paths

ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


def _planned_swarm(config: Path) -> set[str]:
    refs, runs = cases(load_swarm_config(config)[0])
    return {case_key(c) for c in refs + runs}


def _planned_navigation(config: Path) -> set[str]:
    return {task_key(t) for t in tasks_of(load_navigation_config(config)[0].plan())}


def _count(store: Path) -> int:
    try:
        with sqlite3.connect(store) as conn:
            return int(conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
    except sqlite3.OperationalError:
        return 0


def _kill_after(cmd: list[str], store: Path, rows: int, cwd: Path) -> int:
    proc = subprocess.Popen(cmd, cwd=cwd, env=ENV, stdout=subprocess.DEVNULL)
    deadline = time.monotonic() + 150
    while time.monotonic() < deadline and proc.poll() is None:
        if store.exists() and _count(store) >= rows:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the study ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return _count(store)


STUDIES = {
    "swarm": (
        ["swarm", "compare", str(paths.DATA / "swarm-kill.toml"), "-o"],
        lambda: _planned_swarm(paths.DATA / "swarm-kill.toml"),
    ),
    "navigation": (
        ["navigate", "study", str(paths.DATA / "navigation-kill.toml"), "--workers", "1", "-o"],
        lambda: _planned_navigation(paths.DATA / "navigation-kill.toml"),
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("study", sorted(STUDIES))
def test_a_study_killed_mid_run_resumes_to_exactly_one_row_per_planned_case(tmp_path, study):
    args, planned_keys = STUDIES[study]
    out = tmp_path / "out"
    store = out / "runs.sqlite"
    cmd = [sys.executable, "-m", "easdst.cli", *args, str(out)]
    planned = planned_keys()
    killed_at = _kill_after(cmd, store, 3, tmp_path)
    assert 3 <= killed_at < len(planned)
    refused = subprocess.run(cmd, cwd=tmp_path, env=ENV, capture_output=True, text=True)
    assert refused.returncode == 2 and "--resume" in refused.stderr
    resumed = subprocess.run(
        [*cmd, "--resume"], cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300
    )
    assert resumed.returncode == 0, resumed.stderr
    with sqlite3.connect(store) as conn:
        keys = [k for (k,) in conn.execute("SELECT key FROM runs")]
    assert len(keys) == len(set(keys)) == len(planned)
    assert set(keys) == planned


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[study]\nscenarios = ['nowhere']\n", "study.scenarios"),
        ("[study]\nepisodez = 3\n", "study.episodez"),
        ("[ppo]\ntimesteps = -1\n", "ppo.timesteps"),
    ],
)
def test_a_bad_navigation_config_names_the_field(tmp_path, text, field):
    path = tmp_path / "n.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_navigation_config(path)
    assert info.value.field == field and str(path) in str(info.value)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[instances]\nseeds = []\n", "instances.seeds"),
        ("[instances]\nseeds = [1]\ndevicez = 3\n", "instances.devicez"),
        ("[instances]\nseeds = [1]\n[centralised]\nsolver = 'gurobi'\n", "centralised.solver"),
    ],
)
def test_a_bad_swarm_config_names_the_field(tmp_path, text, field):
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_swarm_config(path)
    assert info.value.field == field


def test_a_bad_study_config_on_the_command_line_is_one_line_and_exit_2(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[instances]\nseeds = [1]\n[algorithm]\nmax_roundz = 3\n")
    res = subprocess.run(
        [sys.executable, "-m", "easdst.cli", "swarm", "compare", str(path), "-o", str(tmp_path)],
        capture_output=True,
        text=True,
        env=ENV,
    )
    assert res.returncode == 2 and "max_roundz" in res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
