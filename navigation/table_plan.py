"""The runs behind every table of the study and the issue-18 additions (``bench/navigation-tables.toml``).

:func:`table_tasks` expands a :class:`TablePlan` into keyword dicts for
:func:`navigation.runner.run_one`, one per (scenario, method, EH, seed):

- every (scenario, method, EH) row of Tables 11, 14, 17-20
  (:data:`navigation.source_tables.SOURCE`): Q-learning with ``q_seeds`` seeds, PPO with
  ``ppo_seeds`` seeds at ``ppo_fraction`` of the study's timesteps; Table 19 has EH runs only;
- Table 15's Q-learning grid (:func:`navigation.cases.table15_scenarios`) with ``t15_seeds``
  seeds (``t15_seeds_big`` for the 20x20 two-robot block, the costliest);
- Table 15's PPO column (:data:`navigation.cases.TABLE15_PPO`, every total-timesteps budget
  with and without EH) with ``ppo_seeds`` seeds at ``ppo_fraction`` of each budget; the
  budget Table 16 chose is the Table 17 row itself (:func:`navigation.cases.table15_ppo_name`),
  planned once;
- the exact optimum of every scenario and EH setting (seed-independent, one run);
- the energy-aware variant of every Table 10 scenario (``energy-*``): exact, Q-learning with
  ``energy_q_seeds`` seeds, PPO on ``energy_ppo`` scenarios;
- the three-robot case ``r3-grid5`` (with and without EH) and ``energy-r3-grid5``.

Decisions: PPO's budget is a fraction of the study's per-scenario timesteps (not one number for
all), so the ratios between scenarios stay the study's; at least 2048 timesteps, SB3's default
rollout, since ``learn`` collects one whole rollout whatever the budget (so at a tenth, Table
15's 10k and 20k budgets both train one 2048-step rollout). The default is the committed
study: 10 PPO seeds per row at a tenth of the study's timesteps.
"""

from __future__ import annotations

from dataclasses import dataclass

from navigation.cases import TABLE15_PPO, all_scenarios, table15_ppo_name, table15_scenarios
from navigation.source_tables import SOURCE


@dataclass(frozen=True)
class TablePlan:
    """Seeds and budgets of the tables study (see the module docstring)."""

    q_seeds: int = 10
    ppo_seeds: int = 10
    ppo_fraction: float = 0.1
    t15_seeds: int = 10
    t15_seeds_big: int = 3
    energy_q_seeds: int = 5
    energy_ppo: tuple[str, ...] = (
        "energy-base1",
        "energy-base2",
        "energy-grid5-r1",
        "energy-grid5-r2",
        "energy-r3-grid5",
    )
    three_robot_ppo: bool = True


def _ppo_timesteps(name: str, fraction: float) -> int:
    return max(2048, int(all_scenarios()[name].train.ppo_timesteps * fraction))


def table_tasks(plan: TablePlan = TablePlan()) -> list[dict]:
    """Every run of the plan: PPO first (Table 15's column, then the smallest budgets first),
    then Q-learning, then the exact ones."""
    ppo: list[dict] = []
    q: list[dict] = []
    exact: set[tuple[str, bool]] = set()

    def add_q(name: str, eh: bool, seeds: int) -> None:
        q.extend(
            {"scenario": name, "method": "qlearning", "use_eh": eh, "seed": s} for s in range(seeds)
        )
        exact.add((name, eh))

    planned_ppo: set[tuple[str, bool]] = set()

    def add_ppo(name: str, eh: bool, reference: bool = True) -> None:
        if (name, eh) in planned_ppo:  # Table 15's chosen budget is Table 17's row
            return
        planned_ppo.add((name, eh))
        steps = _ppo_timesteps(name, plan.ppo_fraction)
        ppo.extend(
            {"scenario": name, "method": "ppo", "use_eh": eh, "seed": s, "ppo_timesteps": steps}
            for s in range(plan.ppo_seeds)
        )
        if reference:
            exact.add((name, eh))

    for _, name, method, eh in SOURCE:
        if method == "qlearning":
            add_q(name, eh, plan.q_seeds)
        else:
            add_ppo(name, eh)
    for name in table15_scenarios():
        seeds = plan.t15_seeds_big if name.startswith("t15-grid20-r2") else plan.t15_seeds
        for eh in (False, True):
            q.extend(
                {"scenario": name, "method": "qlearning", "use_eh": eh, "seed": s}
                for s in range(seeds)
            )
    for (size, robots), budgets in TABLE15_PPO.items():
        for t in budgets:
            for eh in (False, True):
                # no exact run: the optimum does not depend on the budget (Table 17's has it)
                add_ppo(table15_ppo_name(size, robots, t), eh, reference=False)
    for name in [n for n in all_scenarios() if n.startswith("energy-")]:
        add_q(name, True, plan.energy_q_seeds)
        if name in plan.energy_ppo:
            add_ppo(name, True)
    for eh in (False, True):
        add_q("r3-grid5", eh, plan.q_seeds)
        if plan.three_robot_ppo:
            add_ppo("r3-grid5", eh)
    exact_tasks = [
        {"scenario": name, "method": "exact", "use_eh": eh, "seed": 0, "exact_method": "auto"}
        for name, eh in sorted(exact)
    ]
    # Table 15's PPO column first (never run before; its Table 16 budgets are the grid rows of
    # Table 17), then the cheapest budgets first: a study stopped for time has that table and
    # the most rows complete
    t15 = {table15_ppo_name(g, r, t) for (g, r), ts in TABLE15_PPO.items() for t in ts}
    ppo.sort(key=lambda t: (t["scenario"] not in t15, t["ppo_timesteps"]))
    return ppo + q + exact_tasks
