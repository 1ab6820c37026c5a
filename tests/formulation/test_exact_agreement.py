"""CP-SAT and the MILP agree on tiny instances, and the variants' optima are ordered.

Tiny synthetic instances (N <= 2, M <= 5), each solved for the 6 variants by both exact models
with one worker and a fixed seed. Every schedule goes through ``easdst.solvers.solve``, which
verifies it (SPEC section 6).
"""

from __future__ import annotations

from functools import cache

import pytest

from easdst.compiled import CompiledInstance, synthetic
from easdst.result import Result, Variant
from easdst.solvers import solve
from easdst.verify import verify

VARIANTS = {
    "fixed-full": Variant("fixed", "full"),
    "fixed-partial": Variant("fixed", "partial"),
    "free-full": Variant("free", "full"),
    "free-partial": Variant("free", "partial"),
    "fixed-EU": Variant("fixed", "full", "unaware"),
    "free-EU": Variant("free", "full", "unaware"),
}

INSTANCES = {
    # one charger of capacity 1 that binds (capacity 2 gives 1053 < 1087 on fixed/full)
    "capacity-binds": dict(seed=1, robots=2, tasks=5, capacity=1, battery=0.12),
    "two-chargers": dict(seed=4, robots=2, tasks=4, chargers=2, capacity=1, battery=0.2, orders=3),
    "one-robot": dict(seed=2, robots=1, tasks=4, battery=0.3),
    "free-orders": dict(seed=7, robots=2, tasks=5, battery=0.15, ordered_orders=False),
}


@cache
def instance(name: str) -> CompiledInstance:
    return synthetic(**INSTANCES[name])  # type: ignore[arg-type]


@cache
def solved(name: str, variant: str, solver: str) -> Result:
    # deterministic budgets (SPEC 13): CP-SAT deterministic seconds, HiGHS nodes
    work = {"milp": 1_000_000}.get(solver, 60.0)
    return solve(instance(name), solver, VARIANTS[variant], work=work, seed=1, workers=1)


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("name", list(INSTANCES))
def test_cpsat_and_milp_prove_the_same_optimum(name: str, variant: str) -> None:
    cp, mip = solved(name, variant, "cpsat"), solved(name, variant, "milp")
    assert cp.status == "optimal" and mip.status == "optimal"
    assert cp.objective == mip.objective == cp.bound == mip.bound
    for res in (cp, mip):
        assert res.verified is True
        assert verify(res.schedule, instance(name), VARIANTS[variant]).ok  # type: ignore[arg-type]


@pytest.mark.parametrize("name", list(INSTANCES))
def test_variant_optima_are_ordered(name: str) -> None:
    opt = {v: solved(name, v, "cpsat").objective for v in VARIANTS}
    assert all(value is not None for value in opt.values())
    for seq in ("fixed", "free"):
        # energy awareness only adds constraints (SPEC section 4: EU is a lower bound for EA)
        assert opt[f"{seq}-full"] >= opt[f"{seq}-partial"] >= opt[f"{seq}-EU"]  # type: ignore[operator]
    for kind in ("full", "partial", "EU"):
        assert opt[f"free-{kind}"] <= opt[f"fixed-{kind}"]  # type: ignore[operator]


@pytest.mark.parametrize("name", list(INSTANCES))
def test_fixed_full_optimum_is_at_most_the_decoder_space_optimum(name: str) -> None:
    brute = solve(instance(name), "brute", VARIANTS["fixed-full"])
    assert brute.stats.get("decoder_space_optimal") is True
    exact = solved(name, "fixed-full", "cpsat")
    assert exact.objective is not None and brute.objective is not None
    assert exact.objective <= brute.objective


def test_capacity_constraint_changes_the_optimum() -> None:
    tight = solved("capacity-binds", "fixed-full", "cpsat")
    loose = solve(
        synthetic(**{**INSTANCES["capacity-binds"], "capacity": 2}),  # type: ignore[arg-type]
        "cpsat",
        VARIANTS["fixed-full"],
        seed=1,
    )
    assert loose.objective is not None and tight.objective is not None
    assert loose.objective < tight.objective


SPEC_FAMILIES = [
    "_assignment",
    "_sequence",
    "_travel",
    "_energy",
    "_reserve",
    "_charging",
    "_charger_capacity",
    "_deadlines",
    "_order_sequence",
    "_makespan",
]


def _families(cls: type) -> list[str]:
    """The ``self._name`` methods that ``cls.add_constraints`` calls or lists, in order."""
    import ast
    import inspect
    import textwrap

    tree = ast.parse(textwrap.dedent(inspect.getsource(cls.add_constraints)))
    return [
        node.attr
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id == "self"
        and node.attr.startswith("_")
        and callable(getattr(cls, node.attr, None))
    ]


def test_both_exact_models_list_the_spec_families_in_the_same_order() -> None:
    import inspect

    from formulation.cpsat import CpSatModel
    from formulation.milp import MilpModel

    for cls in (CpSatModel, MilpModel):
        names = _families(cls)
        assert names[: len(SPEC_FAMILIES)] == SPEC_FAMILIES, cls.__name__
        assert not set(names[len(SPEC_FAMILIES) :]) & set(SPEC_FAMILIES), cls.__name__
        for name in SPEC_FAMILIES:  # each family opens with its SPEC reference
            body = inspect.getsource(getattr(cls, name)).splitlines()
            assert body[1].strip().startswith("# SPEC 4"), f"{cls.__name__}.{name}"
        lines = [inspect.getsourcelines(getattr(cls, name))[1] for name in SPEC_FAMILIES]
        assert lines == sorted(lines), f"{cls.__name__}: the file lists them in another order"


@pytest.mark.parametrize("variant", ["fixed-full", "free-partial", "fixed-EU"])
@pytest.mark.parametrize("name", ["capacity-binds", "two-chargers"])
def test_posted_root_bound_never_cuts_off_the_optimum(name: str, variant: str) -> None:
    from ortools.sat.python import cp_model

    from formulation.common import root_bound
    from formulation.cpsat import CpSatModel

    compiled = instance(name)
    proven = solved(name, variant, "cpsat")
    assert root_bound(compiled, VARIANTS[variant]) <= proven.objective  # type: ignore[operator]
    model = CpSatModel(compiled, VARIANTS[variant], int(compiled.deadline.max()), 0)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = 30
    assert solver.solve(model.model) == cp_model.OPTIMAL
    assert int(solver.objective_value) == proven.objective  # the same optimum with bound 0
