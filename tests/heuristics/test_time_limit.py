"""A time limit is a promise: after a warm-up (:func:`heuristics.warmup.warm_up`, the Numba
compilation), a heuristic run with ``time_limit=T`` returns within T plus a small constant, also
where ig's Python-side DP-scored moves run (a short-battery instance)."""

from __future__ import annotations

import time

import pytest

from easdst.compile import compile_instance
from easdst.generate import generate
from easdst.solvers import solve
from heuristics.warmup import warm_up

LIMIT = 0.2
# the machine is shared; without the deadline in ig's DP-scored moves, a warm ig run with seed 1
# on the short-battery instance took 3.5 s at this limit (0.22 s with it)
SLACK = 1.0
UNTIL_BUDGET = {"stall": 0, "seed_greedy": True, "iterations": 10**9}


@pytest.fixture(scope="module")
def instances():
    warm_up()
    return {
        "paper-a-40": compile_instance(generate("paper-a", tasks=40, seed=0)),
        "short-battery-60": compile_instance(
            generate(
                "random",
                robots=4,
                tasks=30,
                orders=3,
                battery_wh=0.8,
                full_charge_s=300.0,
                charge_min=0.1,
                charge_max=0.5,
                deadline_slack=20.0,
                seed=3,
            )
        ),  # fmt: skip
    }


@pytest.mark.parametrize("name", ["paper-a-40", "short-battery-60"])
@pytest.mark.parametrize("method", ["ig", "apso", "pso", "ga"])
def test_a_warm_run_returns_within_its_time_limit_plus_a_small_constant(instances, method, name):
    params = {} if method == "ig" else UNTIL_BUDGET  # the stall rule would stop them early
    t0 = time.perf_counter()
    result = solve(instances[name], method, time_limit=LIMIT, seed=1, params=params)
    wall = time.perf_counter() - t0
    assert result.status == "feasible" and result.verified
    assert wall < LIMIT + SLACK, f"{method} on {name}: {wall:.2f} s at a {LIMIT} s limit"
    assert result.runtime_s >= LIMIT * 0.5  # it did search until (about) the limit
