"""The study configs (bench/study-*.toml): several seeds per size and the issue's methods."""

from __future__ import annotations

import tomllib
from collections import Counter

import pytest

from easdst.bench import load_config
from tests import paths

BENCH = paths.ROOT / "bench"
LOADABLE = ["study-a.toml", "study-b.toml", "study-validation.toml", "study-c.toml"]


@pytest.mark.parametrize("name", LOADABLE)
def test_every_size_has_at_least_five_instances_and_the_issues_methods(name):
    cfg = load_config(BENCH / name)
    sizes = Counter((i.options.get("robots"), i.options.get("tasks")) for i in cfg.instances)
    assert min(sizes.values()) >= 5
    algs = {a.name: a for a in cfg.algorithms}
    methods = {"APSO", "PSO", "GA", "APSO-fair", "PSO-fair", "GA-fair", "IG", "GREEDY", "CP-SAT"}
    # and lbbd at the same wall time (issue 15) in every study
    assert set(algs) == methods | {"LBBD"}
    for base in ("APSO", "PSO", "GA"):
        paper, fair = algs[base].params, algs[f"{base}-fair"].params
        assert (paper["iterations"], paper["stall"]) == (100, 15)
        assert fair["stall"] == 0 and fair["seed_greedy"] is True
    timed = {"APSO-fair", "PSO-fair", "GA-fair", "IG", "CP-SAT", "LBBD"} & set(algs)
    assert len({algs[n].time_limit for n in timed}) == 1  # equal wall time
    chain = [step.solver for step in cfg.reference.steps()]
    assert chain[:2] == ["ig", "lbbd"]
    if name == "study-c.toml":  # then CP-SAT for M <= 10, lbbd again and CP-SAT (EU) for M <= 16
        assert [(s.key, s.max_tasks, s.energy) for s in cfg.reference.steps()[2:]] == [
            ("cpsat", 10, None),
            ("lbbd-600", 16, None),
            ("cpsat-eu", 16, "unaware"),
        ]
    else:
        assert len(chain) == 2
    assert cfg.reference.bounds  # the bound ladder: certified gaps, not a solver's own bound
    assert all(
        {v.label() for v in a.variants} == {"fixed/full/EA", "fixed/EU"} for a in cfg.algorithms
    )


def test_scenario_c_names_the_preset_and_leaves_its_knobs_to_it():
    data = tomllib.loads((BENCH / "study-c.toml").read_text())
    (block,) = data["instances"]
    assert block["preset"] == "paper-c" and "knobs" not in block
    assert block["robots"] == [4, 6]
    assert min(block["tasks"]) == 10 and max(block["tasks"]) == 40 and 16 in block["tasks"]
    assert len(block["seeds"]) >= 5


#: Committed configs whose references are still wall-bound, with why (issue 32): their stores
#: were made by these configs and have not been rerun under work budgets yet.
WALL_BOUND_REFERENCES = {
    "study-c.toml": "its 41.6-min store not rerun yet (lbbd-600 and cpsat-eu steps)",
    "equal-time-refs.toml": "the equal-time protocol's reference store not rerun yet",
}


def _deterministic(step) -> bool:
    """A work budget without a wall cap, or CP-SAT's deterministic time with a wall cap at
    least five times above it (the paper configs: their caps never bound, results/README.md)."""
    if step.work is not None:
        return step.time_limit is None
    det = step.params.get("max_deterministic_time")
    return det is not None and (step.time_limit is None or step.time_limit >= 5 * det)


def test_every_committed_reference_runs_under_a_deterministic_budget():
    wall_bound = set()
    for path in sorted(BENCH.glob("*.toml")):
        try:
            cfg = load_config(path)
        except Exception:  # noqa: BLE001 - navigation and swarm configs have their own format
            continue
        steps = cfg.reference.steps()
        ladder_ok = not cfg.reference.bounds or cfg.reference.bounds_work is not None
        if not ladder_ok or not all(_deterministic(s) for s in steps):
            wall_bound.add(path.name)
    assert wall_bound == set(WALL_BOUND_REFERENCES)
