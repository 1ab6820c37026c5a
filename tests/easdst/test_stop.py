"""The one stop rule (SPEC section 13, :mod:`easdst.stop`): its parts, their refusals, their
combination, and the clock a solve measures itself by."""

from __future__ import annotations

import math

import pytest

from easdst.errors import SolverError
from easdst.stop import (
    MAX_TIME_LIMIT,
    Clock,
    FirstFeasible,
    MaxRuntime,
    MaxWork,
    Meter,
    NoImprovement,
    Stop,
    StopReason,
)


@pytest.mark.parametrize(
    ("parts", "named"),
    [
        ({"time_limit": 1e12}, "time_limit"),
        ({"time_limit": math.nan}, "time_limit"),
        ({"time_limit": math.inf}, "time_limit"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"work": 0.0}, "work"),
        ({"work": 1e13}, "work"),
        ({"work": math.nan}, "work"),
        ({"no_improvement": 0}, "no_improvement"),
    ],
)
def test_an_absurd_or_invalid_limit_is_refused_with_one_line_naming_the_part(parts, named):
    with pytest.raises(SolverError) as err:
        Stop.make(**parts)
    line = err.value.one_line()
    assert "\n" not in line and named in line


def test_a_week_is_the_longest_wall_limit_accepted():
    assert Stop.make(time_limit=MAX_TIME_LIMIT).time_limit == MAX_TIME_LIMIT


def test_combined_rules_keep_the_tighter_of_each_part():
    rule = MaxWork(5) | MaxRuntime(60) | MaxRuntime(30) | NoImprovement(10) | FirstFeasible()
    assert (rule.work, rule.time_limit, rule.no_improvement, rule.first_feasible) == (
        5.0,
        30.0,
        10,
        True,
    )
    assert not rule.deterministic and MaxWork(5).deterministic
    assert rule.label() == "work 5 | wall 30 s | no improvement 10 | first feasible"


def test_the_clock_names_the_part_that_binds():
    clock = Clock(Stop(work=3), t0=0.0)
    assert clock.reason() is None and clock.work_left() == 3
    clock.spend(3)
    assert clock.reason() is StopReason.WORK
    late = Clock(Stop(time_limit=1.0), t0=-10.0)  # started ten seconds "ago"
    assert late.reason() is StopReason.TIME and late.time_left() == 0.0


def test_a_share_of_the_clock_is_a_share_of_each_part_left():
    clock = Clock(Stop(work=10, time_limit=100.0))
    clock.spend(4)
    sub = clock.share(0.5)
    assert sub.work == pytest.approx(3.0)
    assert sub.time_limit is not None and 0 < sub.time_limit <= 50.0


def test_a_meter_under_a_work_rule_counts_only_charged_work_not_wall_time():
    meter = Meter(Clock(Stop(work=2.0)))
    assert meter.virtual and meter.now() == 0.0 and meter.limit(60) == 2.0
    meter.charge(0.5)
    assert meter.now() == 0.5 and meter.clock.work_done == 0.5
    wall = Meter(Clock(Stop(time_limit=5.0)))
    assert not wall.virtual and wall.limit(60) == 5.0
    wall.charge(1.0)  # a no-op on the wall clock
    assert wall.clock.work_done == 0.0
