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
        histories[(f.stem, alg)] = (res[0].history.best if res[0].history else [])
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

NB03 = [
    ("md", """# 03 · Reproducing the study, against true references

This notebook reads the committed benchmark stores under `results/` (each folder's README says
the exact command that made it) and redraws the source's Tables 2–3 and Fig 14–18. Each table
shows three things side by side:

* **source**: the numbers the study printed (GA's best of 25 runs as the reference, noisy fitness);
* **paper mode**: the same definition on our runs (GA's best as the reference);
* **true**: against the best available reference — CP-SAT's proven optimum, else the best known
  schedule with CP-SAT's bound (SPEC section 7).

Eq 32–34 take absolute values, so in paper mode a heuristic that *beats* GA's best counts as
error: paper mode cannot rank algorithms, the true reference can."""),
    ("code", """import os
from pathlib import Path
import matplotlib.pyplot as plt
import pandas as pd

from easdst.bench.report import build_report
from easdst.paper import CLAIMS, source_table

QUICK = os.environ.get("EASDST_NB_QUICK") == "1"
ROOT = Path.cwd() if (Path.cwd() / "results").exists() else Path.cwd().parent
STORES = {name: ROOT / "results" / name / "results.sqlite"
          for name in ("paper-scenario-a", "paper-scenario-b", "paper-validation", "exact-small")}
reports = {name: build_report(p) for name, p in STORES.items() if p.exists()}
reports = {name: rep for name, rep in reports.items() if not rep.runs.empty}
for name, p in STORES.items():
    print(f"{name:18s}", "loaded" if name in reports else f"missing ({p} not committed yet)",
          f"{len(reports[name].runs)} runs" if name in reports else "")"""),
    ("md", """## Tables 2 and 3: Scenario A, EA, S = 100 and S = 1000"""),
    ("code", """def side_by_side(rep, population):
    key = f"S={population} EA"
    if key not in rep.layouts:
        return None
    ours = rep.layouts[key].set_index("M")
    src = source_table(population).add_prefix("source ")
    cols = [c for c in ours.columns if c.startswith(("true", "paper")) and c.split()[-1] in ("ORE", "ARE", "WRE")]
    return ours[cols].join(src, how="left").round(1)

if "paper-scenario-a" in reports:
    for S in (100, 1000):
        t = side_by_side(reports["paper-scenario-a"], S)
        if t is not None:
            print(f"S = {S}")
            display(t)"""),
    ("md", """## Fig 14 and 17: EA against EU, executed completion time

EU plans are executed with the reactive rule (below 10 % of E_max before a task: charge to
full at the nearest charger); both are compared on executed schedules, as in the source."""),
    ("code", """def executed_over(rep, x, group=None):
    runs = rep.runs
    runs = runs[runs["executed_makespan"].notna()]
    if group is not None:
        runs = runs[runs["group"] == group]
    return (runs.groupby([x, "algorithm", "energy"])["executed_makespan"].mean() / 10).unstack(["algorithm", "energy"])

def plot_lines(table, xlabel, ylabel, title):
    fig, ax = plt.subplots(figsize=(7, 4))
    for (alg, energy), col in table.items():
        ax.plot(table.index, col, ("-" if energy == "EA" else "--"), marker="o", ms=3, label=f"{alg} {energy}")
    ax.set_xlabel(xlabel); ax.set_ylabel(ylabel); ax.set_title(title); ax.legend(fontsize=7, ncol=2)
    plt.show()

if "paper-scenario-a" in reports:
    plot_lines(executed_over(reports["paper-scenario-a"], "n_tasks", "S=100"), "tasks M", "executed makespan (s)", "Fig 14: Scenario A, S = 100")
if "paper-scenario-b" in reports:
    plot_lines(executed_over(reports["paper-scenario-b"], "n_robots"), "robots N", "executed makespan (s)", "Fig 17: Scenario B, M = 100")"""),
    ("md", """## Fig 15, 16 and 18: simulation (run) time"""),
    ("code", """def runtime_over(rep, x, group=None):
    runs = rep.runs if group is None else rep.runs[rep.runs["group"] == group]
    return runs.groupby([x, "algorithm", "energy"])["runtime_s"].mean().unstack(["algorithm", "energy"])

if "paper-scenario-a" in reports:
    for i, S in ((15, 100), (16, 1000)):
        plot_lines(runtime_over(reports["paper-scenario-a"], "n_tasks", f"S={S}"), "tasks M", "wall time per run (s)", f"Fig {i}: Scenario A, S = {S}")
if "paper-scenario-b" in reports:
    plot_lines(runtime_over(reports["paper-scenario-b"], "n_robots"), "robots N", "wall time per run (s)", "Fig 18: Scenario B")"""),
    ("md", """## The study's claims, re-checked with intervals and tests

`easdst report claims` (module `easdst.bench.claims`) gives each claim per scenario: the
numbers, the 95 % bootstrap interval over instances, a one-sided Wilcoxon signed-rank test
over the instances (Holm-adjusted over the pairs of each claim) and the verdict (supported / not
supported / inconclusive; the rules are in the module docstring). It reads the study stores
(`results/study-*`, several generator seeds per size) when they are committed, else the
paper-reproduction stores (one seed per size: the tests then pool the sizes)."""),
    ("code", """from easdst.bench.claims import build_claims, load_values
from easdst.bench import study_figures

STUDY = [ROOT / "results" / n / "results.sqlite" for n in ("study-a", "study-b", "study-validation", "study-c")]
PAPER = [STORES[n] for n in ("paper-scenario-a", "paper-scenario-b", "paper-validation")]
claim_stores = [p for p in STUDY if p.exists()] or [p for p in PAPER if p.exists()]
if QUICK:
    claim_stores = claim_stores[:1]
claims = build_claims(claim_stores)
pd.set_option("display.max_colwidth", 120)
claims"""),
    ("md", """## Certified gap of each method against the size

The certified gap of a method's average run is (run - best bound) / run: how far it can be
from the optimum at most. Bands: 95 % bootstrap interval over the instances of a size."""),
    ("code", """from IPython.display import Image
OUT = Path("nb-out"); OUT.mkdir(exist_ok=True)
for store in claim_stores:
    scenario, values = load_values(store)
    png = study_figures.certified_gap(values, OUT, name=f"certified-gap-{scenario}")
    if png is not None:
        print(scenario)
        display(Image(filename=str(png)))"""),
    ("md", """## The KPI: success of collaborative execution under noise

The greedy plan of the validation case, executed as a Monte Carlo with the source's noise
(static power spread, 5.7 % actuation error, congestion)."""),
    ("code", """from easdst.compile import load_compiled
from easdst.simulate import Noise, simulate
from easdst.solvers import solve

ci = load_compiled(ROOT / "instances" / "paper" / "validation.json")
plan = solve(ci, "greedy")
rep = simulate(ci, plan, trials=50 if QUICK else 1000, noise=Noise.named("paper"), seed=0)
print(f"success rate {100 * rep.success_rate:.1f} % over {rep.trials} trials; depletions {rep.depletions}; deadline-miss trials {rep.deadline_miss_trials}")
pd.DataFrame({label: cells for label, cells in rep.table()}, index=rep.columns).T"""),
]


def build(cells: list[tuple[str, str]]) -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.cells = [new_markdown_cell(src) if kind == "md" else new_code_cell(src) for kind, src in cells]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return nb


def main() -> None:
    for name, cells in (
        ("01-instance.ipynb", NB01),
        ("02-heuristics-vs-exact.ipynb", NB02),
        ("03-paper-reproduction.ipynb", NB03),
    ):
        nbformat.write(build(cells), HERE / name)


if __name__ == "__main__":
    main()
