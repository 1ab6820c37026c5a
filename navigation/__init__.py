"""Energy-harvesting-aware grid navigation (SPEC section 11; the source's section 7).

One grid logic (:mod:`navigation.world`, with an optional battery per robot) with two faces:
plain per-robot stepping for the Q-learning agents (:mod:`navigation.qlearning`) and a
gymnasium environment for PPO (:mod:`navigation.gym_env`, :mod:`navigation.ppo`, optional
``rl`` extra, imported lazily); :mod:`navigation.kernel` compiles the same step rule with numba
for the exact DP and the fast Q-learning trainer (checked against the plain logic). The exact
optimum under the same reward and step limit (:mod:`navigation.optimal`: a joint DP over
(cell, battery level) for up to three robots, bounds beyond; :mod:`navigation.optimal_cpsat`)
gives every learner a gap. Scenarios come from :mod:`navigation.cases` (Tables 10, 14, 15, the
energy-aware variants, three robots) or from a user's JSON file
(:mod:`navigation.scenario_file`); :mod:`navigation.runner`, :mod:`navigation.study`,
:mod:`navigation.table_plan`, :mod:`navigation.report` and :mod:`navigation.tables` (the
study's published values in :mod:`navigation.source_tables`) define, run and tabulate
studies (stored by the study engine, :mod:`easdst.bench.engine`). :mod:`navigation.detours`
shows why the energy-aware optimum is a path, not a loiter.

Main finding the reference run documents: under the study's reward, with EH on, the exact
optimum *loiters* next to a light (moving back and forth, or bumping into an obstacle) for
most of the 50 steps and reaches the goal on the last ones; the learners' short EH paths are
far from optimal for the reward they were trained on. Without EH, Q-learning is optimal.
The energy-aware objective (a battery that can run flat; reach the goal with the most energy
left, each step costing) removes the loophole: its optimum reaches the goal on every start of
every scenario, with detours that pay for themselves.
"""

from navigation.cases import base_case, get_scenario, table10_scenarios
from navigation.evaluate import Trial, replay, rollout, summarise
from navigation.optimal import optimal_joint_dp, optimal_single, optimal_trials
from navigation.qlearning import QAgent, train_qlearning
from navigation.scenario import RewardParams, Scenario, ScenarioError, TrainParams
from navigation.world import GridWorld

__all__ = [
    "GridWorld",
    "QAgent",
    "RewardParams",
    "Scenario",
    "ScenarioError",
    "TrainParams",
    "Trial",
    "base_case",
    "get_scenario",
    "optimal_joint_dp",
    "optimal_single",
    "optimal_trials",
    "replay",
    "rollout",
    "summarise",
    "table10_scenarios",
    "train_qlearning",
]
