"""The study's tables beside ours (navigation.tables, navigation.source_tables, table_plan)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from navigation.cases import get_scenario
from navigation.runner import run_one
from navigation.source_tables import SOURCE
from navigation.table_plan import TablePlan, table_tasks
from navigation.tables import comparison_rows, inside, rescored_eh, spread


def test_spread_and_inside_use_the_range_over_seeds():
    s = spread([6.6, 7.0, 7.4])
    assert (s["min"], s["max"], s["n"]) == (6.6, 7.4, 3)
    assert inside(6.8, s, 0.25) and not inside(7.6, s, 0.25)
    one = spread([6.6])
    assert inside(6.8, one, 0.25) and not inside(7.0, one, 0.25)


def test_rescoring_with_the_scenarios_own_constants_gives_the_measured_harvest(tmp_path):
    row = run_one("base1", "qlearning", True, cache_dir=tmp_path, episodes=300)
    sc = get_scenario("base1")
    same = rescored_eh(row, sc, sc.reward.reward_eh, sc.reward.eh_power)
    assert same == pytest.approx(row["avg_eh"], abs=1e-9)
    assert row["avg_eh"] > 0  # the paths pass within range 3 of a light
    assert rescored_eh(row, sc, 5.0, 1.0) > row["avg_eh"]  # 1/d harvests more than 1/d**2


def _fake(scenario, method, eh, seed, path, harvest, failures=0):
    return {
        "scenario": scenario, "method": method, "eh": eh, "seed": seed, "failures": failures,
        "successes": 10 - failures, "avg_path_length": path, "avg_eh": harvest,
        "avg_reward": 0.0, "trials": [], "extra": {}, "cached": False,
        "build_s": 0.0, "train_s": 0.0, "test_s": 0.0,
    }  # fmt: skip


def test_a_row_is_inside_when_our_seeds_bracket_the_study_value_and_outside_otherwise():
    src = SOURCE[(11, "base1", "qlearning", False)]  # path 6.8, EH 3.61
    rows = [
        _fake("base1", "qlearning", False, 0, src.path - 0.2, src.eh + 5),
        _fake("base1", "qlearning", False, 1, src.path + 0.2, src.eh + 6),
    ]
    (row,) = [c for c in comparison_rows(rows) if c["table"] == 11 and c["scenario"] == "base1"
              and c["method"] == "qlearning" and not c["eh"]]  # fmt: skip
    assert row["verdict"] == {"failures": True, "path": True, "eh": False}
    assert row["seeds"] == 2 and row["reason"]


def test_the_plan_runs_every_study_row_with_the_promised_seeds():
    plan = TablePlan()
    tasks = table_tasks(plan)
    keys = {(t["scenario"], t["method"], t["use_eh"]) for t in tasks}
    for _, name, method, eh in SOURCE:
        assert (name, method, eh) in keys
        seeds = {
            t["seed"]
            for t in tasks
            if (t["scenario"], t["method"], t["use_eh"]) == (name, method, eh)
        }
        assert len(seeds) == (plan.q_seeds if method == "qlearning" else plan.ppo_seeds)
    ppo = [t for t in tasks if t["method"] == "ppo"]
    base1 = next(t for t in ppo if t["scenario"] == "base1")
    assert base1["ppo_timesteps"] == int(
        get_scenario("base1").train.ppo_timesteps * plan.ppo_fraction
    )
    assert replace(plan, ppo_seeds=2) != plan


def test_the_plan_trains_10_ppo_seeds_on_every_ppo_row_and_every_table15_ppo_budget():
    from navigation.cases import TABLE15_PPO, all_scenarios, table15_ppo_name

    tasks = table_tasks(TablePlan())
    ppo: dict[tuple[str, bool], list[dict]] = {}
    for t in tasks:
        if t["method"] == "ppo":
            ppo.setdefault((t["scenario"], t["use_eh"]), []).append(t)
    assert all(sorted(t["seed"] for t in ts) == list(range(10)) for ts in ppo.values())
    study = {(name, eh) for _, name, method, eh in SOURCE if method == "ppo"}
    extras = {(n, True) for n in ("energy-base1", "energy-base2", "energy-grid5-r1")}
    extras |= {("energy-grid5-r2", True), ("energy-r3-grid5", True)}
    extras |= {("r3-grid5", False), ("r3-grid5", True)}
    t15 = set()
    for (size, robots), budgets in TABLE15_PPO.items():
        for budget in budgets:
            name = table15_ppo_name(size, robots, budget)
            assert all_scenarios()[name].train.ppo_timesteps == budget
            for eh in (False, True):
                t15.add((name, eh))
                (first, *_) = ppo[(name, eh)]
                assert first["ppo_timesteps"] == max(2048, budget // 10)
    assert len(t15) == 2 * 10  # 10 budgets of Table 15's PPO column, with and without EH
    assert set(ppo) == study | extras | t15
    # Table 16's budgets are Table 17's rows, planned once; the other budgets have no
    # exact run of their own (the optimum does not depend on the budget)
    assert table15_ppo_name(5, 1, 20_000) == "grid5-r1"
    assert table15_ppo_name(20, 2, 50_000) == "t15-grid20-r2-t50000"
    keys = [(t["scenario"], t["method"], t["use_eh"], t["seed"]) for t in tasks]
    assert len(keys) == len(set(keys))
    assert not [t for t in tasks if t["method"] == "exact" and t["scenario"].startswith("t15")]


def test_write_tables_prints_every_study_table_and_the_energy_detours(tmp_path):
    from navigation.tables import write_tables

    rows = [run_one("energy-grid5-r1", "exact", True)]
    rows += [
        run_one("energy-grid5-r1", "qlearning", True, seed=s, cache_dir=tmp_path, episodes=300)
        for s in range(2)
    ]
    rows += [
        run_one("grid5-r1", m, e, cache_dir=tmp_path)
        for m in ("qlearning", "exact")
        for e in (False, True)
    ]
    text = write_tables(rows, tmp_path).read_text()
    assert "| qlearning | 46 | 0 | " in text  # 46 Q-learning rows, none with 10 seeds here
    for table in (11, 14, 15, 17, 18, 19, 20):
        assert f"Table {table}" in text or f"Tables {table}" in text
    line = next(x for x in text.splitlines() if x.startswith("| energy-grid5-r1 |"))
    assert "exact DP | 10/10" in line and "10/10 robots, 10/10 starts | False" in line
    assert (tmp_path / "runs.csv").read_text().count("\n") == len(rows) + 1


def test_table15_ppo_applies_the_selection_rule_to_every_budget_of_the_ppo_column():
    from navigation.tables import table15_ppo

    def runs(name, paths, harvests, failures=(0, 0)):
        return [
            {**_fake(name, "ppo", eh, s, paths[eh], harvests[eh], failures[eh]),
             "extra": {"timesteps": 2048}}
            for eh in (0, 1)
            for s in range(2)
        ]  # fmt: skip

    # one failure per no-EH seed: dropped
    rows = runs("t15-grid5-r1-t10000", (3.0, 3.0), (1.0, 3.0), failures=(1, 0))
    rows += runs("grid5-r1", (3.0, 3.0), (1.0, 1.5))  # kept, trade-off 150 %
    rows += runs("t15-grid5-r1-t50000", (3.0, 4.0), (1.0, 2.4))  # kept, trade-off 180 %
    rows += runs("grid5-r2", (3.0, 2.0), (1.0, 2.0))  # EH path shorter: dropped
    text = "\n".join(table15_ppo(rows))
    assert "| 5 | 1 | 20000 | 50000 | 180.0 | 20000 (0.0 per seed) |" in text
    assert "| 5 | 2 | 50000 | none kept | - | 50000 (0.0 per seed) |" in text
    assert "| 20 | 1 | 20000 | none kept | - | - |" in text  # not run
    assert "| 20 | 1 | 100000 | - | 0 / 0 | not run |" in text
    line = next(x for x in text.splitlines() if x.startswith("| 5 | 1 | 10000 |"))
    assert "| 2048 | 2 / 2 | 1.0 / 0.0 |" in line and line.endswith("| no |")


@pytest.mark.rl
def test_table15_ppo_renders_real_runs_with_their_trained_timesteps(tmp_path):
    pytest.importorskip("stable_baselines3", reason="PPO needs the rl extra")
    from navigation.tables import table15_ppo

    rows = [
        run_one("t15-grid5-r1-t10000", "ppo", eh, cache_dir=tmp_path, ppo_timesteps=64)
        for eh in (False, True)
    ]
    line = next(x for x in table15_ppo(rows) if x.startswith("| 5 | 1 | 10000 |"))
    assert "| 10000 | 64 | 1 / 1 |" in line
