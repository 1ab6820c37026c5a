"""The distributed per-device variant (SPEC section 9, ``notes/distributed.md`` section 4).

One concept per module:

- :mod:`.instance` — the immutable integer instance (devices, subtasks, edges, cells,
  neighbours) and its consistency checks; :mod:`.schema` — the JSON file and its errors;
  :mod:`.generator` — random instances with a researcher's knobs.
- :mod:`.plan` — plans and Φ, the swarm-wide objective (weighted coverage plus utility of
  completed chains), which is also the potential of the distributed game.
- :mod:`.model` — the time-indexed model (centralised, or one device's local model with its
  neighbours' believed plans fixed); :mod:`.backends` — CP-SAT and Pyomo + HiGHS;
  :mod:`.centralised` — the reference optimum or bound.
- :mod:`.local` — exact best responses by enumeration (CP-SAT above a size);
  :mod:`.factors` — Φ as a factor graph (Max-Sum).
- :mod:`.messages` — real msgpack messages of every algorithm; :mod:`.network` — the radio
  (first-order energy, loss, latency, budgets) and the energy books; :mod:`.observation` —
  full, periodic, event-triggered, sensing (executed activity only), none; :mod:`.rules` —
  MGM, DSA, MGM-2, Max-Sum; :mod:`.algorithm` — negotiations, offline or online (receding
  horizon); :mod:`.simulator` — execution of the true plans, slot by slot.
- :mod:`.study`, :mod:`.store`, :mod:`.report` — ``easdst swarm compare``: TOML config, Dask,
  SQLite, tables, trace CSV, plots.
"""

from formulation.distributed.algorithm import MethodConfig, run_distributed
from formulation.distributed.centralised import solve_centralised
from formulation.distributed.generator import generate
from formulation.distributed.instance import Cell, Device, Edge, Radio, Subtask, SwarmInstance
from formulation.distributed.plan import score
from formulation.distributed.schema import load_instance, save_instance
from formulation.distributed.simulator import execute

__all__ = [
    "Cell",
    "Device",
    "Edge",
    "MethodConfig",
    "Radio",
    "Subtask",
    "SwarmInstance",
    "execute",
    "generate",
    "load_instance",
    "run_distributed",
    "save_instance",
    "score",
    "solve_centralised",
]
