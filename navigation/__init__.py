"""Energy-harvesting-aware grid navigation (SPEC section 11; the source's section 7).

One grid logic (:mod:`navigation.world`) with two faces: plain per-robot stepping for the
Q-learning agents (:mod:`navigation.qlearning`) and a gymnasium environment for PPO
(:mod:`navigation.gym_env`, :mod:`navigation.ppo`, optional ``rl`` extra, imported lazily).
The exact optimum under the same reward and step limit (:mod:`navigation.optimal`,
:mod:`navigation.optimal_cpsat`) gives every learner a gap. Scenarios of Table 10 come from
:mod:`navigation.cases`; :mod:`navigation.runner`, :mod:`navigation.study`,
and :mod:`navigation.report` define, run and tabulate studies (stored by the study engine,
:mod:`easdst.bench.engine`).

Main finding the reference run documents: under the study's reward, with EH on, the exact
optimum *loiters* next to a light (moving back and forth, or bumping into an obstacle) for
most of the 50 steps and reaches the goal on the last ones; the learners' short EH paths are
far from optimal for the reward they were trained on. Without EH, Q-learning is optimal.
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
