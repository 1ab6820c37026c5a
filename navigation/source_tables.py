"""The study's published navigation results, Tables 11-20, as data (the source's section 7.4).

``SOURCE[(table, scenario, method, eh)] = Row(failures, successes, path, eh, reward)``, with
``reward = None`` where the table does not print it (all but Table 18). Scenario names are ours
(:mod:`navigation.cases`): Table 14 is ``t14-*`` (grid sizes with the base budgets), Table 17
``grid*`` (Table 16 budgets). Table 19 prints only the EH runs (the weight changes nothing
without EH). Tables 12-13 (times) are :data:`SOURCE_TIMES`; Table 16 (the budgets the grid
parameter test chose) is :data:`SOURCE_TABLE16`.
"""

from __future__ import annotations

from typing import NamedTuple


class Row(NamedTuple):
    """One printed row: failures, successes, average path length, average EH, average reward."""

    failures: int
    successes: int
    path: float
    eh: float
    reward: float | None = None


Q, P = "qlearning", "ppo"

SOURCE: dict[tuple[int, str, str, bool], Row] = {
    # Table 11: base cases
    (11, "base1", Q, False): Row(0, 10, 6.8, 3.61),
    (11, "base1", Q, True): Row(0, 10, 8.6, 10.12),
    (11, "base1", P, False): Row(0, 10, 6.8, 3.09),
    (11, "base1", P, True): Row(0, 10, 10.6, 13.15),
    (11, "base2", Q, False): Row(0, 10, 7.9, 3.66),
    (11, "base2", Q, True): Row(0, 10, 7.9, 3.67),
    (11, "base2", P, False): Row(0, 10, 13.15, 3.62),
    (11, "base2", P, True): Row(0, 10, 12.55, 8.27),
    # Table 14: grid sizes with the base cases' budgets
    (14, "t14-grid5-r1", Q, False): Row(0, 10, 2.9, 0.97),
    (14, "t14-grid5-r1", Q, True): Row(0, 10, 2.9, 1.45),
    (14, "t14-grid5-r1", P, False): Row(0, 10, 5.3, 1.47),
    (14, "t14-grid5-r1", P, True): Row(0, 10, 5.7, 1.59),
    (14, "t14-grid5-r2", Q, False): Row(1, 9, 2.45, 0.73),
    (14, "t14-grid5-r2", Q, True): Row(0, 10, 2.9, 1.13),
    (14, "t14-grid5-r2", P, False): Row(0, 10, 8.5, 3.87),
    (14, "t14-grid5-r2", P, True): Row(0, 10, 4.9, 2.8),
    (14, "t14-grid20-r1", Q, False): Row(0, 10, 6.8, 1.55),
    (14, "t14-grid20-r1", Q, True): Row(0, 10, 7.8, 6.01),
    (14, "t14-grid20-r1", P, False): Row(0, 10, 6.8, 2.66),
    (14, "t14-grid20-r1", P, True): Row(8, 2, 3.1, 0.44),
    (14, "t14-grid20-r2", Q, False): Row(0, 10, 8.7, 4.19),
    (14, "t14-grid20-r2", Q, True): Row(0, 10, 8.3, 7.22),
    (14, "t14-grid20-r2", P, False): Row(1, 9, 10.55, 3.0),
    (14, "t14-grid20-r2", P, True): Row(1, 9, 12.1, 1.73),
    # Table 17: grid sizes with the Table 16 budgets
    (17, "grid5-r1", Q, False): Row(0, 10, 2.9, 2.6),
    (17, "grid5-r1", Q, True): Row(0, 10, 2.9, 2.7),
    (17, "grid5-r1", P, False): Row(0, 10, 4.9, 3.7),
    (17, "grid5-r1", P, True): Row(0, 10, 3.4, 3.2),
    (17, "grid5-r2", Q, False): Row(0, 10, 2.9, 0.82),
    (17, "grid5-r2", Q, True): Row(0, 10, 2.8, 0.98),
    (17, "grid5-r2", P, False): Row(0, 10, 7.45, 3.24),
    (17, "grid5-r2", P, True): Row(0, 10, 7.8, 6.94),
    (17, "grid20-r1", Q, False): Row(0, 10, 7.2, 5.3),
    (17, "grid20-r1", Q, True): Row(0, 10, 7.8, 10.1),
    (17, "grid20-r1", P, False): Row(6, 4, 10.0, 9.9),
    (17, "grid20-r1", P, True): Row(0, 10, 13.7, 14.1),
    (17, "grid20-r2", Q, False): Row(0, 10, 8.4, 2.44),
    (17, "grid20-r2", Q, True): Row(0, 10, 8.9, 7.76),
    (17, "grid20-r2", P, False): Row(0, 10, 14.1, 5.78),
    (17, "grid20-r2", P, True): Row(1, 9, 11.9, 9.39),
    # Table 18: light sources (the only table that prints the reward)
    (18, "lights1-r1", Q, False): Row(0, 10, 7.0, 4.96, 99.4),
    (18, "lights1-r1", Q, True): Row(0, 10, 8.4, 14.83, 50.89),
    (18, "lights1-r1", P, False): Row(0, 10, 6.8, 5.94, 99.42),
    (18, "lights1-r1", P, True): Row(0, 10, 7.6, 10.56, 50.41),
    (18, "lights1-r2", Q, False): Row(0, 10, 6.6, 11.48, 998.62),
    (18, "lights1-r2", Q, True): Row(0, 10, 6.8, 33.93, 501.51),
    (18, "lights1-r2", P, False): Row(0, 10, 13.4, 35.55, 985.7),
    (18, "lights1-r2", P, True): Row(0, 10, 15.5, 40.89, 492.12),
    (18, "lights7s-r1", Q, False): Row(0, 10, 7.4, 22.43, 99.36),
    (18, "lights7s-r1", Q, True): Row(0, 10, 7.4, 29.66, 52.23),
    (18, "lights7s-r1", P, False): Row(0, 10, 7.1, 20.67, 99.2),
    (18, "lights7s-r1", P, True): Row(3, 7, 6.8, 44.94, 37.34),
    (18, "lights7s-r2", Q, False): Row(0, 10, 6.6, 57.1, 998.62),
    (18, "lights7s-r2", Q, True): Row(0, 10, 6.6, 113.73, 508.09),
    (18, "lights7s-r2", P, False): Row(0, 10, 17.2, 618.28, 970.7),
    (18, "lights7s-r2", P, True): Row(0, 10, 15.0, 214.92, 504.85),
    (18, "lights7c-r1", Q, False): Row(0, 10, 7.6, 52.47, 99.34),
    (18, "lights7c-r1", Q, True): Row(0, 10, 8.0, 66.6, 55.92),
    (18, "lights7c-r1", P, False): Row(0, 10, 6.9, 40.54, 99.22),
    (18, "lights7c-r1", P, True): Row(10, 0, 0.0, 0.0, 0.0),
    (18, "lights7c-r2", Q, False): Row(0, 10, 6.6, 58.24, 998.62),
    (18, "lights7c-r2", Q, True): Row(0, 10, 6.6, 209.23, 513.24),
    (18, "lights7c-r2", P, False): Row(0, 10, 17.0, 361.51, 985.62),
    (18, "lights7c-r2", P, True): Row(0, 10, 17.7, 361.77, 500.71),
    # Table 19: reward weights (EH runs only)
    (19, "weight40-r1", Q, True): Row(0, 10, 9.0, 12.3),
    (19, "weight40-r1", P, True): Row(10, 0, 0.0, 0.0),
    (19, "weight40-r2", Q, True): Row(0, 10, 7.9, 5.13),
    (19, "weight40-r2", P, True): Row(0, 10, 12.2, 5.51),
    (19, "weight60-r1", Q, True): Row(0, 10, 8.8, 12.1),
    (19, "weight60-r1", P, True): Row(0, 10, 8.4, 10.9),
    (19, "weight60-r2", Q, True): Row(0, 10, 7.9, 4.4),
    (19, "weight60-r2", P, True): Row(0, 10, 12.1, 4.23),
    (19, "weight80-r1", Q, True): Row(0, 10, 7.4, 8.7),
    (19, "weight80-r1", P, True): Row(0, 10, 6.7, 6.9),
    (19, "weight80-r2", Q, True): Row(0, 10, 7.9, 3.66),
    (19, "weight80-r2", P, True): Row(0, 10, 13.4, 10.28),
    # Table 20: EH range
    (20, "range2-r1", Q, False): Row(0, 10, 7.2, 1.32),
    (20, "range2-r1", Q, True): Row(0, 10, 8.6, 9.53),
    (20, "range2-r1", P, False): Row(0, 10, 6.6, 3.12),
    (20, "range2-r1", P, True): Row(0, 10, 9.2, 9.93),
    (20, "range2-r2", Q, False): Row(0, 10, 7.9, 3.55),
    (20, "range2-r2", Q, True): Row(0, 10, 7.9, 5.31),
    (20, "range2-r2", P, False): Row(0, 10, 13.7, 3.05),
    (20, "range2-r2", P, True): Row(0, 10, 11.7, 5.86),
    (20, "range5-r1", Q, False): Row(0, 10, 7.6, 3.4),
    (20, "range5-r1", Q, True): Row(0, 10, 7.8, 8.65),
    (20, "range5-r1", P, False): Row(0, 10, 7.6, 4.36),
    (20, "range5-r1", P, True): Row(0, 10, 15.0, 17.72),
    (20, "range5-r2", Q, False): Row(0, 10, 7.9, 3.79),
    (20, "range5-r2", Q, True): Row(0, 10, 7.9, 5.79),
    (20, "range5-r2", P, False): Row(0, 10, 11.65, 6.95),
    (20, "range5-r2", P, True): Row(0, 10, 17.3, 13.05),
}

#: Tables 12 (Q-learning) and 13 (PPO): (build, train, test) seconds per base case and EH.
SOURCE_TIMES: dict[tuple[str, str, bool], tuple[float, float, float]] = {
    ("base1", Q, False): (5.48e-05, 0.6817, 0.0008869),
    ("base1", Q, True): (0.0006337, 2.1972, 0.0028450),
    ("base2", Q, False): (0.0002930, 17.8919, 0.0049081),
    ("base2", Q, True): (0.0002639, 19.6207, 0.0047820),
    ("base1", P, False): (1.3543, 188.6143, 0.6185),
    ("base1", P, True): (0.2887, 195.3210, 0.2676),
    ("base2", P, False): (0.2553, 444.4896, 0.5017),
    ("base2", P, True): (0.2047, 473.9146, 0.5313),
}

#: Table 16: the budgets the grid parameter test chose, (PPO timesteps, episodes, max steps).
SOURCE_TABLE16: dict[tuple[int, int], tuple[int, int, int]] = {
    (5, 1): (20_000, 2000, 100),
    (5, 2): (50_000, 3000, 100),
    (20, 1): (20_000, 1000, 100),
    (20, 2): (100_000, 5000, 200),
}

#: The harvest constants (reward_eh, eh_power) that appear in the study's test files; the
#: light tests' overrides write them into one shared dict (notes/seed-code.md 2), so any of
#: them may be what a given run really used. The verdicts re-score our paths with each.
CANDIDATE_EH: tuple[tuple[float, float], ...] = (
    (5.0, 2.0),
    (3.0, 2.0),
    (2.0, 2.0),
    (10.0, 2.0),
    (5.0, 1.0),
    (2.0, 1.0),
    (0.0, 0.0),
)
