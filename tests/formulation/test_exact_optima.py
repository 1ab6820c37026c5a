"""The shipped optima (instances/optima/small.json) are re-proven by CP-SAT and the MILP.

Each entry was proven by ``python -m formulation.optima`` (CP-SAT and the MILP agreeing where
both finished). Here each model that proved an entry proves the same value again: the quick
entries (under a second when the file was made) in every run, the rest marked slow; MILP
entries that took longer than :data:`MILP_MAX_S` are left to the file's own record.
"""

from __future__ import annotations

import json

import pytest

from easdst.compile import load_compiled
from formulation.optima import VARIANTS, variant_checks
from tests import paths

ROOT = paths.ROOT
OPTIMA = ROOT / "instances" / "optima" / "small.json"
QUICK_S = 1.0
MILP_MAX_S = 15.0


def _entries() -> list:
    if not OPTIMA.exists():
        return []
    data = json.loads(OPTIMA.read_text())
    out = []
    for stem, record in sorted(data["instances"].items()):
        for label, entry in record["variants"].items():
            for solver in ("cpsat", "milp"):
                run = entry[solver]
                if entry["optimum"] is None or run["status"] != "optimal":
                    continue
                if solver == "milp" and run["runtime_s"] > MILP_MAX_S:
                    continue
                marks = [] if run["runtime_s"] < QUICK_S else [pytest.mark.slow]
                name = f"{solver}-{stem}-{label}"
                out.append(
                    pytest.param(solver, stem, label, entry["optimum"], id=name, marks=marks)
                )
    return out


def _record(stem: str) -> dict:
    return json.loads(OPTIMA.read_text())["instances"][stem]


def test_shipped_optima_cover_every_small_instance() -> None:
    data = json.loads(OPTIMA.read_text())
    files = sorted(p.stem for p in (ROOT / "instances" / "small").glob("*.json"))
    assert sorted(data["instances"]) == files
    for stem, record in data["instances"].items():
        assert load_compiled(ROOT / record["file"]).digest() == record["digest"], stem
        assert set(record["variants"]) == set(VARIANTS)
        assert variant_checks(record["variants"]) == []
        for entry in record["variants"].values():
            if entry["optimum"] is not None:
                assert entry["bound"] == entry["optimum"]


@pytest.mark.parametrize(("solver", "stem", "label", "optimum"), _entries())
def test_exact_model_re_proves_the_shipped_optimum(
    solver: str, stem: str, label: str, optimum: int
) -> None:
    from easdst.solvers import solve

    ci = load_compiled(ROOT / _record(stem)["file"])
    # deterministic budgets (SPEC 13): CP-SAT/lbbd deterministic seconds, HiGHS nodes
    work = {"milp": 1_000_000}.get(solver.partition(":")[0], 120.0)
    res = solve(ci, solver, VARIANTS[label], work=work, seed=0, workers=1)
    assert res.status == "optimal"
    assert res.objective == res.bound == optimum


@pytest.mark.parametrize(
    "stem", sorted(json.loads(OPTIMA.read_text())["instances"]) if OPTIMA.exists() else []
)
def test_shipped_fixed_full_optimum_is_at_most_the_decoder_space_optimum(stem: str) -> None:
    from easdst.solvers import solve

    record = _record(stem)
    ci = load_compiled(ROOT / record["file"])
    optimum = record["variants"]["fixed/full/EA"]["optimum"]
    brute = solve(ci, "brute", VARIANTS["fixed/full/EA"])
    if brute.objective is None:  # no particle is feasible: the decoder space is empty
        assert brute.status == "no_solution"  # no proof: the decoder space is not the problem
        return
    assert optimum is not None and optimum <= brute.objective
