"""Write the notebooks from the cell sources below (outputs cleared, so the repo stays small).

Run ``python notebooks/build.py`` after editing a notebook's cells here; the tests execute every
notebook with ``EASDST_NB_QUICK=1`` (smaller parameters) through nbclient.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).parent

NB01 = [
    ("md", """# 01 · An EASDST instance, its physics and one schedule

This notebook walks through what easdst knows about a problem before any solver runs: the
warehouse and its harvest map, the tasks and orders, the **compiled instance** (the integer
arrays in deciseconds and millijoules that every solver reads, SPEC section 2), one schedule and
its Gantt chart, and what changes when the batteries are low."""),
    ("code", """import os
import numpy as np
import matplotlib.pyplot as plt
from IPython.display import Image, display

from easdst.generate import generate
from easdst.compile import compile_instance
from easdst.plots.map import plot_instance
from easdst.plots.gantt import plot_gantt
from easdst.solvers import solve
from easdst.result import Variant
from easdst.verify import verify

QUICK = os.environ.get("EASDST_NB_QUICK") == "1"
from pathlib import Path
OUT = Path("nb-out")
OUT.mkdir(exist_ok=True)"""),
    ("md", """## The validation case of the source (Fig 13)

4 robots, 50 tasks in 4 orders, initial charges 25/26/11/18 % of 20 Wh, deadlines 550, 850, 1200,
1700 s. The task positions are not published, so the generator draws them from a seed."""),
    ("code", """inst = generate("paper-validation", seed=0)
ci = compile_instance(inst)
print(f"{ci.n_robots} robots, {ci.n_tasks} tasks, {ci.n_orders} orders, {ci.n_nodes} nodes")
print("deadlines (ds):", ci.deadline.tolist())
print("initial charge (% of E_max):", np.round(100 * ci.e0 / ci.e_max, 1).tolist())
display(Image(plot_instance(inst, OUT / "validation-map.png")))"""),
    ("md", """## The compiled arrays

`leg_time[a, b]` (ds) and `leg_energy[a, b]` (mJ) are empty drives between nodes, `leg_harvest`
the light harvested on the way; `task_time[o]` covers pick, loaded drive and drop; `reserve[o]`
is the energy needed to reach the nearest charger from the task's drop point (Eq 16). Indoor
harvest is tiny next to a 7 W robot: compare the two columns."""),
    ("code", """import pandas as pd
tasks = pd.DataFrame({
    "order": ci.order_of, "task_time_s": ci.task_time / 10, "task_energy_J": ci.task_energy / 1000,
    "task_harvest_mJ": ci.task_harvest, "reserve_J": ci.reserve / 1000,
})
print(tasks.describe().round(2))
ratio = ci.leg_harvest.sum() / max(ci.leg_energy.sum(), 1)
print(f"harvest / consumption over all legs: {ratio:.2e}")"""),
    ("md", """## One schedule: greedy dispatch

Each task in global order goes to the robot that would finish it earliest under the decoder
(SPEC section 5). Every schedule any solver returns is checked by the one verifier."""),
    ("code", """res = solve(ci, "greedy")
print(res.status, "makespan", None if res.objective is None else res.objective / 10, "s")
if res.schedule is not None:
    print("verify:", verify(res.schedule, ci).ok)
    fig = plot_gantt(res.schedule, ci, OUT / "validation-greedy.png", title="greedy dispatch")
    plt.show()"""),
    ("md", """## When the battery is low

The same tasks with batteries of 1 Wh instead of 20 Wh: robots now detour to the charger (of
capacity 2) and wait for a free slot; the makespan grows."""),
    ("code", """small = dict(robots=3, tasks=8 if QUICK else 12, orders=2, seed=1, deadline_slack=4.0)
full = compile_instance(generate("random", **small))
low = compile_instance(generate("random", battery_wh=0.6, full_charge_s=300.0, **small))
for label, c in (("20 Wh", full), ("0.6 Wh", low)):
    r = solve(c, "greedy")
    charges = sum(ev.kind == "charge" for rs in (r.schedule.robots if r.schedule else []) for ev in rs.events)
    print(f"{label}: status {r.status}, makespan {None if r.objective is None else r.objective / 10} s, charging stops {charges}")
    if r.schedule is not None and label != "20 Wh":
        plot_gantt(r.schedule, c, OUT / "low-battery.png", title="low battery: greedy")
        plt.show()"""),
]

NB02 = [
    ("md", """# 02 · Heuristics against exact optima

On small instances CP-SAT and the Pyomo MILP (HiGHS) prove optima; brute force over all N^M
particles gives the **decoder-space optimum**. Their order tells two errors apart:

* optimum ≤ decoder-space optimum: the gap is the *decoder's restriction* (charge to full, tasks
  in global order, the charger rule);
* decoder-space optimum ≤ heuristic: the gap is the heuristic's *search error*."""),
    ("code", """import os
from pathlib import Path
import matplotlib.pyplot as plt
import pandas as pd

from easdst.compile import load_compiled
from easdst.solvers import solve
from easdst.result import Variant

QUICK = os.environ.get("EASDST_NB_QUICK") == "1"
ROOT = Path.cwd() if (Path.cwd() / "instances").exists() else Path.cwd().parent
files = sorted((ROOT / "instances" / "small").glob("*.json"))[: 2 if QUICK else 4]
RUNS = 3 if QUICK else 10
print([f.name for f in files])"""),
    ("code", """rows = []
histories = {}
for f in files:
    ci = load_compiled(f)
    v = Variant("fixed", "full", "aware")
    cp = solve(ci, "cpsat", v, time_limit=30)
    milp = solve(ci, "milp", v, time_limit=30)
    brute = solve(ci, "brute", v)
    row = {"instance": f.stem, "cpsat": cp.objective, "cpsat status": cp.status,
           "milp": milp.objective, "milp status": milp.status, "brute (decoder opt)": brute.objective}
    for alg in ("apso", "pso", "ga"):
        res = [solve(ci, alg, v, seed=k) for k in range(RUNS)]
        vals = [r.objective for r in res if r.objective is not None]
        row[f"{alg} best"] = min(vals) if vals else None
        row[f"{alg} mean"] = sum(vals) / len(vals) if vals else None
        histories[(f.stem, alg)] = res[0].stats.get("history_best", [])
    rows.append(row)
table = pd.DataFrame(rows).set_index("instance")
table"""),
    ("md", """The two checks every row must pass (a failure would be a bug, not a result):"""),
    ("code", """for name, r in table.iterrows():
    if r["cpsat status"] == "optimal" and r["milp status"] == "optimal":
        assert r["cpsat"] == r["milp"], name
    if r["brute (decoder opt)"] is not None and r["cpsat status"] == "optimal":
        assert r["cpsat"] <= r["brute (decoder opt)"], name
        for alg in ("apso", "pso", "ga"):
            if r[f"{alg} best"] is not None:
                assert r[f"{alg} best"] >= r["brute (decoder opt)"], (name, alg)
restriction = 100 * (table["brute (decoder opt)"] - table["cpsat"]) / table["cpsat"]
search = {alg: 100 * (table[f"{alg} mean"] - table["brute (decoder opt)"]) / table["brute (decoder opt)"] for alg in ("apso", "pso", "ga")}
print("decoder restriction (%):", restriction.round(2).to_dict())
print("mean search error (%):", {k: v.round(2).to_dict() for k, v in search.items()})"""),
    ("md", """## Convergence

Best makespan per iteration of the first run of each heuristic (the stall rule stops a run after
15 identical bests)."""),
    ("code", """fig, axes = plt.subplots(1, len(files), figsize=(5 * len(files), 3.5), squeeze=False)
for ax, f in zip(axes[0], files):
    for alg in ("apso", "pso", "ga"):
        h = histories.get((f.stem, alg)) or []
        ax.plot([x / 10 if x is not None else float('nan') for x in h], label=alg)
    ax.set_title(f.stem); ax.set_xlabel("iteration"); ax.set_ylabel("best makespan (s)")
axes[0][0].legend()
plt.tight_layout()
plt.show()"""),
]


def build(cells: list[tuple[str, str]]) -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.cells = [new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in cells]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return nb


def main() -> None:
    for name, cells in (("01-instance.ipynb", NB01), ("02-heuristics-vs-exact.ipynb", NB02)):
        nbformat.write(build(cells), HERE / name)


if __name__ == "__main__":
    main()
