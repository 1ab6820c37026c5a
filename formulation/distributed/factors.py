"""Φ as a factor graph over devices (Max-Sum; SPEC 9 coupling constraints as factors).

Φ is a sum of *terms*: the weighted coverage of one cell, and the utility of one subtask. A
term depends on the plans of the devices owning its subtasks and their ancestors along the
dependency edges: its *scope*. Terms with the same scope are one :class:`Factor`; scopes of a
single device are its unary utility, the others are the coupling factors (a shared cell, a
cross-device edge). ``Σ_f f(plans of its scope) = Φ`` exactly (tested), so Max-Sum maximises
the same objective as everything else. Each factor is hosted by the lowest device of its scope,
which must be a neighbour of every other device in it (the radio carries its messages).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

from formulation.distributed.instance import SwarmInstance


@dataclass(frozen=True)
class Factor:
    """Terms of Φ sharing one scope.

    Parameters
    ----------
    id
        Index of the factor.
    scope
        Devices it depends on, ascending; ``scope[0]`` hosts it.
    cells, utilities
        The coverage cells and the subtasks with utility it sums.
    order
        Subtasks whose completion it needs (terms' subtasks and their ancestors), in
        topological order.
    """

    id: int
    scope: tuple[int, ...]
    cells: tuple[int, ...]
    utilities: tuple[int, ...]
    order: tuple[int, ...]

    @property
    def host(self) -> int:
        return self.scope[0]

    def value(self, inst: SwarmInstance, plan: Sequence[int | None]) -> int:
        """The factor's terms of Φ under ``plan`` (only its scope's subtasks are read)."""
        done: dict[int, bool] = {}
        for k in self.order:
            s = plan[k]
            done[k] = s is not None and all(
                done.get(e.before, False)
                and (sp := plan[e.before]) is not None
                and sp + inst.subtasks[e.before].duration + e.lag <= s
                for e in inst.predecessors[k]
            )
        total = sum(inst.subtasks[k].utility for k in self.utilities if done[k])
        for c in self.cells:
            cell = inst.cells[c]
            active = [False] * inst.slots
            for k in cell.sensors:
                s = plan[k]
                if done[k] and s is not None:
                    for t in range(s, s + inst.subtasks[k].duration):
                        active[t] = True
            total += sum(w for w, a in zip(cell.weight, active, strict=True) if a)
        return total


def _ancestors(inst: SwarmInstance, ks: Sequence[int]) -> set[int]:
    seen = set(ks)
    stack = list(ks)
    while stack:
        for e in inst.predecessors[stack.pop()]:
            if e.before not in seen:
                seen.add(e.before)
                stack.append(e.before)
    return seen


def factor_graph(inst: SwarmInstance) -> list[Factor]:
    """Every factor of Φ (module docstring), unary ones included."""
    terms: dict[tuple[int, ...], dict[str, list[int]]] = defaultdict(
        lambda: {"cells": [], "utilities": []}
    )
    for cell in inst.cells:
        scope = tuple(sorted({inst.subtasks[k].device for k in _ancestors(inst, cell.sensors)}))
        terms[scope]["cells"].append(cell.id)
    for sub in inst.subtasks:
        if sub.utility:
            scope = tuple(sorted({inst.subtasks[k].device for k in _ancestors(inst, [sub.id])}))
            terms[scope]["utilities"].append(sub.id)
    out = []
    for n, (scope, t) in enumerate(sorted(terms.items())):
        needed = _ancestors(
            inst, [*t["utilities"], *(k for c in t["cells"] for k in inst.cells[c].sensors)]
        )
        order = tuple(k for k in inst.topological_order if k in needed)
        out.append(Factor(n, scope, tuple(t["cells"]), tuple(t["utilities"]), order))
    return out


def unreachable_scopes(inst: SwarmInstance, factors: Sequence[Factor]) -> list[tuple[int, ...]]:
    """Scopes whose host is not a neighbour of every other device in them."""
    nbrs = inst.neighbour_sets
    return [f.scope for f in factors if any(d not in nbrs[f.host] for d in f.scope[1:])]
