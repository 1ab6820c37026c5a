"""What moved when a store's references were recomputed (issue 32: wall budgets -> work budgets).

``python -m benchmarks.reference_moves OLD.sqlite NEW.sqlite [--label NAME]`` compares the
``refs`` rows (each reference chain's best schedule and best bound, before any run is added)
of two stores of the same instances and prints one Markdown table: how many references, how
many proven optimal in each, how many objectives and bounds went down, stayed or went up, the
largest moves, and the mean certified gap ``(objective - bound) / objective`` in each.
"""

from __future__ import annotations

import argparse
import sqlite3
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Ref:
    status: str
    objective: int | None
    bound: int | None

    @property
    def gap(self) -> float | None:
        if self.objective is None or self.bound is None or self.objective <= 0:
            return None
        return (self.objective - self.bound) / self.objective


def read_refs(store: Path) -> dict[tuple[str, str], Ref]:
    """``(instance, variant) -> Ref`` of a results store (read only)."""
    with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as conn:
        rows = conn.execute("SELECT instance, variant, status, objective, bound FROM refs")
        return {(i, v): Ref(s, o, b) for i, v, s, o, b in rows}


def _count(pairs: list[tuple[int, int]]) -> tuple[int, int, int]:
    down = sum(1 for a, b in pairs if b < a)
    up = sum(1 for a, b in pairs if b > a)
    return down, len(pairs) - down - up, up


def _largest(pairs: list[tuple[int, int]]) -> str:
    moves = [(b - a) / a for a, b in pairs if a]
    if not moves:
        return "-"
    return f"{100 * min(moves):+.2f} / {100 * max(moves):+.2f} %"


def _mean(values: list[float]) -> str:
    return f"{100 * sum(values) / len(values):.2f} %" if values else "-"


def compare(old: dict, new: dict, label: str) -> list[str]:
    """The table's rows (Markdown) for two stores' references."""
    keys = sorted(set(old) & set(new))
    objs = [(old[k].objective, new[k].objective) for k in keys]
    objs = [(a, b) for a, b in objs if a is not None and b is not None]
    bnds = [(old[k].bound, new[k].bound) for k in keys]
    bnds = [(a, b) for a, b in bnds if a is not None and b is not None]
    proven = (
        sum(old[k].status == "optimal" for k in keys),
        sum(new[k].status == "optimal" for k in keys),
    )
    gaps = (
        [g for k in keys if (g := old[k].gap) is not None],
        [g for k in keys if (g := new[k].gap) is not None],
    )
    return [
        f"| {label} | {len(keys)} | {proven[0]} -> {proven[1]} | "
        + " / ".join(map(str, _count(objs)))
        + f" | {_largest(objs)} | "
        + " / ".join(map(str, _count(bnds)))
        + f" | {_largest(bnds)} | {_mean(gaps[0])} -> {_mean(gaps[1])} |"
    ]


HEADER = [
    "| store | references | proven optimal (old -> new) | objective down / same / up | "
    "objective moves (min / max) | bound down / same / up | bound moves (min / max) | "
    "mean certified gap (old -> new) |",
    "|---|---|---|---|---|---|---|---|",
]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--label", default=None)
    args = ap.parse_args(argv)
    label = args.label or args.new.parent.name
    print("\n".join(HEADER + compare(read_refs(args.old), read_refs(args.new), label)))


if __name__ == "__main__":
    main()
