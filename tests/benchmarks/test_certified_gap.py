"""``benchmarks.certified_gap``: its parameter parsing and the merge of run files."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.certified_gap import main, solver_params


def test_param_pairs_become_typed_per_solver_dicts() -> None:
    got = solver_params(["lbbd:warm_ig=5", "lbbd:rush=false", "cpsat:name=x"])
    assert got == {"lbbd": {"warm_ig": 5.0, "rush": False}, "cpsat": {"name": "x"}}


def test_merge_keeps_the_larger_ladder_bound_of_each_instance(tmp_path: Path) -> None:
    row = {"part": "b", "instance": "I", "robots": 2, "tasks": 3, "solver": "lbbd"}
    row |= {"status": "time_limit", "objective": 110, "bound": 90}
    first = {"rows": [row], "ladder": {"I": {"part": "b", "best": 100}}}
    second = {"rows": [], "ladder": {"I": {"part": "b", "best": 95}}}
    (tmp_path / "a.json").write_text(json.dumps(first))
    (tmp_path / "b.json").write_text(json.dumps(second))
    out = tmp_path / "table.md"
    main(["--merge", str(tmp_path / "a.json"), str(tmp_path / "b.json"), "--report", str(out)])
    line = next(x for x in out.read_text().splitlines() if x.startswith("| I |"))
    assert "| 100 |" in line and "110 / 18.18 / 9.09" in line
