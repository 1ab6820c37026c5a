"""``benchmarks.reference_moves``: the counts and moves of two stores' references."""

from __future__ import annotations

from benchmarks.reference_moves import Ref, compare


def test_moves_count_objectives_and_bounds_down_same_up_and_proofs_on_both_sides():
    old = {("a", "EA"): Ref("feasible", 100, 90), ("b", "EA"): Ref("optimal", 50, 50)}
    new = {("a", "EA"): Ref("optimal", 95, 95), ("b", "EA"): Ref("optimal", 50, 50)}
    (row,) = compare(old, new, "x")
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:4] == ["x", "2", "1 -> 2", "1 / 1 / 0"]
    assert cells[5] == "0 / 1 / 1"  # a's bound rose from 90 to 95
    assert cells[7] == "5.00 % -> 0.00 %"
