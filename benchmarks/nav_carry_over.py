"""Start a navigation study store with the rows of an earlier store whose runs have not changed.

A store refuses ``--resume`` with another config (:class:`easdst.bench.engine.RunStore`), so a
config that only adds runs (e.g. more PPO seeds) would recompute every run, including the
exact references (the two-robot energy-aware DPs: minutes each). This script creates the new
store exactly as ``easdst navigate study CONFIG -o NEW`` does, copies each row of ``OLD``
whose key (scenario, method, EH, seed) is in the new config's plan, records where they came
from in ``meta["carried_over_from"]``, and leaves the rest to

    easdst navigate study CONFIG -o NEW --resume

Only sound when the code that computed ``OLD`` computes the same rows today (same task keys,
same budgets: a key names scenario, method, EH and seed, not the budget, so a changed budget
must not be carried over: a PPO row stored with other timesteps stops the script).

    python -m benchmarks.nav_carry_over OLD/runs.sqlite bench/navigation-tables.toml NEW
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from easdst.bench.engine import StudyStore
from easdst.bench.studies import _open_store, load_navigation_config
from navigation.study import task_key, tasks_of


def carry_over(old: Path, config: Path, out: Path) -> tuple[int, int]:
    """Copy the reusable rows of ``old`` into a new store in ``out``; (copied, planned)."""
    cfg, text = load_navigation_config(config)
    tasks = {task_key(t): t for t in tasks_of(cfg.plan())}
    with StudyStore.open(old) as src:
        old_hash = src.meta().get("config_hash", "")
        rows = src.select("SELECT key, phase, data FROM runs WHERE status = 'ok'", ())
    command = shlex.join(["python", "-m", "benchmarks.nav_carry_over", *sys.argv[1:]])
    store = _open_store(out, cfg, text, False, command, "navigation")
    copied = 0
    try:
        for r in rows:
            task = tasks.get(r["key"])
            if task is None:
                continue
            if task["method"] == "ppo" and r["data"]["extra"].get("timesteps") != task.get(
                "ppo_timesteps"
            ):
                raise SystemExit(f"{r['key']}: stored with another PPO budget, not carried over")
            store.put(r["key"], r["phase"], r["data"])
            copied += 1
        store.set_meta({"carried_over_from": f"{old} (config hash {old_hash}): {copied} rows"})
    finally:
        store.close()
    return copied, len(tasks)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="the earlier store (runs.sqlite)")
    ap.add_argument("config", type=Path, help="the new study config (TOML)")
    ap.add_argument("out", type=Path, help="the new study's output directory")
    args = ap.parse_args()
    copied, planned = carry_over(args.old, args.config, args.out)
    print(f"{copied} of {planned} runs carried over into {args.out / 'runs.sqlite'}")


if __name__ == "__main__":
    main()
