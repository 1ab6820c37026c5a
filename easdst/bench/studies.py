"""The swarm and navigation studies on the one study engine (:mod:`easdst.bench.engine`).

Each study keeps its config model, its cases and its row functions in its own package
(:mod:`formulation.distributed.study`, :mod:`navigation.study`); here they are loaded with the
engine's config loader, stored in a :class:`~easdst.bench.engine.StudyStore` (``--resume``
continues a killed study with exactly one row per planned case) and run phase by phase on the
benchmark's executor with the benchmark's progress bar.
"""

from __future__ import annotations

import json
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from easdst.bench.engine import (
    ConfigError,
    StudyStore,
    load_config_file,
    model_digest,
    run_phase,
)
from easdst.bench.executor import make_executor
from easdst.errors import EasdstError
from formulation.distributed.study import (
    SwarmStudyConfig,
    _ref_key,
    case_key,
    cases,
    run_case,
    run_reference,
)
from navigation.runner import run_one
from navigation.study import NavigationStudyConfig, task_key, tasks_of

STORE_NAME = "runs.sqlite"


def _open_store(
    out: Path, config: Any, text: str, resume: bool, command: str, study: str
) -> StudyStore:
    out.mkdir(parents=True, exist_ok=True)
    meta = {
        "study": study,
        "config_text": text,
        "config_normalised": json.dumps(config.model_dump(mode="json"), sort_keys=True),
        "command": command,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    opener = StudyStore.resume if resume else StudyStore.create
    return opener(out / STORE_NAME, model_digest(config), meta)


def _raise_on_errors(store: StudyStore) -> None:
    errors = store.errors()
    if errors:
        first = errors[0]
        message = str(first["data"].get("message", "")).strip().splitlines()
        raise EasdstError(
            f"{len(errors)} case(s) failed; first {first['key']}: {message[-1] if message else ''}",
            file=str(store.path),
            fix="fix the cause and rerun with --resume (failed cases are retried)",
        )


# ----------------------------------------------------------------------------- swarm
def load_swarm_config(path: str | Path) -> tuple[SwarmStudyConfig, str]:
    """A swarm study TOML file, validated (one-line errors naming the field)."""
    return load_config_file(path, SwarmStudyConfig)


def _swarm_run(payload: tuple[dict, float]) -> dict:
    case, reference = payload
    return run_case(case, reference)


def run_swarm_study(
    cfg: SwarmStudyConfig,
    out: str | Path,
    workers: int = 1,
    *,
    text: str = "",
    resume: bool = False,
    command: str = "",
    progress: Any = None,
) -> list[dict]:
    """Run every case of ``cfg`` into ``out/runs.sqlite``; return the rows (references first)."""
    out = Path(out)
    store = _open_store(out, cfg, text, resume, command, "swarm")
    refs, runs = cases(cfg)
    try:
        with make_executor(workers=max(workers, 1)) as ex:
            ref_rows = run_phase(
                store, ex, "reference", [(case_key(c), c) for c in refs], run_reference, progress
            )
            found = {r["ref_key"]: float(r["reference"]) for r in ref_rows}
            if len(found) < len({_ref_key(c) for c in refs}):
                _raise_on_errors(store)
            run_rows = run_phase(
                store,
                ex,
                "run",
                [(case_key(c), (c, found[_ref_key(c)])) for c in runs],
                _swarm_run,
                progress,
            )
        _raise_on_errors(store)
    finally:
        store.close()
    return ref_rows + run_rows


def swarm_rows(path: str | Path) -> list[dict]:
    """The rows of a swarm study store, references first (as :func:`run_swarm_study` returns)."""
    with StudyStore.open(path) as store:
        return store.rows("reference") + store.rows("run")


# ----------------------------------------------------------------------------- navigation
def load_navigation_config(path: str | Path) -> tuple[NavigationStudyConfig, str]:
    """A navigation study TOML file, validated (one-line errors naming the field)."""
    return load_config_file(path, NavigationStudyConfig)


def _navigation_run(payload: tuple[dict, dict]) -> dict:
    task, common = payload
    return run_one(**task, **common)


def run_navigation_study(
    cfg: NavigationStudyConfig,
    out: str | Path,
    *,
    workers: int | None = None,
    cache_dir: Path | None = None,
    text: str = "",
    resume: bool = False,
    command: str = "",
    progress: Any = None,
) -> Path:
    """Run every task of ``cfg`` into ``out/runs.sqlite``; returns the store's path."""
    out = Path(out)
    plan = cfg.plan()
    tasks = tasks_of(plan)
    common: dict = {
        "cache_dir": str(cache_dir) if cache_dir else None,
        "qtable_dir": str(out / "qtables"),
    }
    store = _open_store(out, cfg, text, resume, command, "navigation")
    t0 = time.perf_counter()
    try:
        with make_executor(workers=workers or plan["workers"]) as ex:
            cases_ = [(task_key(t), (t, common)) for t in tasks]
            run_phase(store, ex, "run", cases_, _navigation_run, progress)
        _raise_on_errors(store)
    finally:
        store.close()
    wall = time.perf_counter() - t0
    (out / "wall_time.txt").write_text(f"{wall:.1f} s for {len(tasks)} runs\n")
    return out / STORE_NAME


def navigation_rows(path: str | Path) -> list[dict]:
    """The rows of a navigation store, sorted by scenario, method, EH setting and seed."""
    with StudyStore.open(path) as store:
        rows = store.rows("run")
    return sorted(rows, key=lambda r: (r["scenario"], r["method"], bool(r["eh"]), r["seed"]))


def add_navigation_run(path: str | Path, row: dict) -> None:
    """Store one run of ``easdst navigate run`` (a store of single runs, replaced by key)."""
    store = StudyStore(path)
    try:
        if not store.meta().get("config_hash"):
            store.set_meta({"config_hash": "single-runs", "study": "navigation"})
        key = task_key({**row, "use_eh": row["eh"]})
        store.conn.execute("DELETE FROM runs WHERE key = ?", (key,))
        store.put(key, "run", row)
    finally:
        store.close()


__all__ = [
    "ConfigError",
    "add_navigation_run",
    "load_navigation_config",
    "load_swarm_config",
    "navigation_rows",
    "run_navigation_study",
    "run_swarm_study",
    "swarm_rows",
]
