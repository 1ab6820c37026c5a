"""``easdst solve --param`` for every solver (issue 32): a valid string takes effect, a bad one
is one line and exit status 2; ``easdst params`` and ``solve --help`` list the models.

Every case runs in-process through :func:`easdst.cli.main` on one tiny generated instance
(2 robots, 4 tasks) with small budgets, so the table stays fast.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from easdst.solvers import SOLVERS
from tests.easdst.cli import run_cli

_run = run_cli


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("params") / "x.json"
    argv = ["generate", "--preset", "random", "--robots", "2", "--tasks", "4", "--seed", "1"]
    assert _run([*argv, "-o", str(path)]) == 0
    return path


#: solver, extra flags, a valid --param, and what the Result must then show.
VALID = [
    ("cpsat", ["--time-limit", "5"], ["symmetry=false", "num_workers=2"],
     {"params": {"symmetry": False, "num_workers": 2}}),
    ("cpsat", ["--time-limit", "5"], ["search_branching=FIXED_SEARCH", "max_presolve_iterations=3"],
     {"params": {"search_branching": "FIXED_SEARCH", "max_presolve_iterations": 3}}),
    ("milp", ["--time-limit", "5"], ["mip_heuristic_effort=0.1"],
     {"params": {"mip_heuristic_effort": 0.1}}),
    ("lbbd", ["--time-limit", "2"], ["rush=false"], {"params": {"rush": False}}),
    ("brute", [], ["wait_repair=true"], {"wait_repair": True}),
    ("greedy", [], ["safety_factor=1.2"], {"safety_factor": 1.2}),
    ("ig", [], ["ruin_max=4", "iterations=20"], {"ruin_max": 4, "iterations": 20}),
    ("apso", ["--population", "6", "--iterations", "3"], ["sigma_min=0.2"], {"sigma_min": 0.2}),
    ("pso", ["--population", "6", "--iterations", "3"], ["w=0.7"], {"w": 0.7}),
    ("ga", ["--population", "6", "--iterations", "3"], ["mutation=0.05", "elite=2"],
     {"mutation": 0.05, "elite": 2}),
]  # fmt: skip


def test_the_valid_table_covers_every_solver() -> None:
    assert {row[0] for row in VALID} == set(SOLVERS)


@pytest.mark.parametrize(
    ("solver", "flags", "pairs", "shown"), VALID, ids=[f"{r[0]}-{r[2][0]}" for r in VALID]
)
def test_a_valid_param_string_reaches_the_solver_converted(
    solver: str, flags: list[str], pairs: list[str], shown: dict, tiny: Path, tmp_path: Path
) -> None:
    out = tmp_path / "r.json"
    argv = ["solve", str(tiny), "--solver", solver, *flags, "-o", str(out)]
    for pair in pairs:
        argv += ["--param", pair]
    assert _run(argv) == 0
    stats = json.loads(out.read_text())["stats"]
    for key, value in shown.items():
        assert stats[key] == value, (key, stats.get(key))
        assert type(stats[key]) is type(value)  # converted, not the string of --param


#: solver, a bad --param, the key the one line must name.
INVALID = [
    *[(s, "nosuch_key=1", "nosuch_key") for s in SOLVERS],  # unknown key
    ("cpsat", "num_workers=two", "num_workers"),  # wrong type
    ("cpsat", "symmetry=maybe", "symmetry"),
    ("cpsat", "search_branching=SIDEWAYS", "search_branching"),
    ("cpsat", "subsolvers=core", "subsolvers"),  # repeated field
    ("cpsat", "num_workers=99999999999", "num_workers"),  # out of int32
    ("cpsat", "max_deterministic_time=nan", "max_deterministic_time"),  # NaN
    ("milp", "mip_heuristic_effort=abc", "mip_heuristic_effort"),
    ("milp", "mip_rel_gap=-1", "mip_rel_gap"),
    ("lbbd", "rush=perhaps", "rush"),
    ("lbbd", "warm_ig=-1", "warm_ig"),
    ("lbbd", "warm_ig=nan", "warm_ig"),
    ("brute", "wait_repair=maybe", "wait_repair"),
    ("brute", "safety_factor=0", "safety_factor"),
    ("greedy", "safety_factor=abc", "safety_factor"),
    ("greedy", "safety_factor=-1", "safety_factor"),
    ("greedy", "safety_factor=nan", "safety_factor"),
    ("greedy", "safety_factor=inf", "safety_factor"),
    ("ig", "iterations=many", "iterations"),
    ("ig", "iterations=-1", "iterations"),
    ("ig", "temperature=nan", "temperature"),
    ("ig", "acceptance=greedy", "acceptance"),
    ("ig", "ruin_min=7", "ruin_min"),  # above ruin_max (6)
    ("apso", "population=many", "population"),
    ("apso", "v_max=0", "v_max"),
    ("apso", "sigma_max=nan", "sigma_max"),
    ("pso", "population=1", "population"),
    ("pso", "form=sideways", "form"),
    ("ga", "tournament=1.5", "tournament"),
    ("ga", "mutation=2", "mutation"),
    ("ga", "elite=100", "elite"),  # not below population (100)
    ("ga", "stall=nan", "stall"),
]


@pytest.mark.parametrize(
    ("solver", "pair", "key"), INVALID, ids=[f"{s}-{p}" for s, p, _ in INVALID]
)
def test_a_bad_param_is_one_line_naming_the_solver_and_the_key_with_exit_2(
    solver: str, pair: str, key: str, tiny: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _run(["solve", str(tiny), "--solver", solver, "--param", pair]) == 2
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("error: ") and f"params.{key}:" in lines[0]
    assert solver in lines[0] and key in lines[0]


@pytest.mark.parametrize("solver", list(SOLVERS))
def test_easdst_params_lists_every_field_of_the_solvers_model(
    solver: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from easdst.solvers import params_model

    assert _run(["params", solver]) == 0
    text = capsys.readouterr().out
    for name in params_model(solver).own_fields():
        assert name in text
    if solver == "cpsat":
        assert "max_presolve_iterations" in text and "SatParameters" in text


def test_solve_help_ends_with_every_solvers_parameters(capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["solve", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for solver in SOLVERS:
        assert f"{solver}: " in text
    assert "symmetry=true (bool)" in text and "passes through" in text
    assert "safety_factor=1.0 (float > 0)" in text
