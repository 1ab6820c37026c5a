"""Equal-budget comparison of ``ig`` with APSO, PSO, GA and hinted CP-SAT (issue 14).

Protocol (the full one is the default; ``--quick`` and the size flags shrink it):

* **Instances**: Scenario A (``paper-a``, M = 20, 40, 60, 80), Scenario B (``paper-b``,
  N = 6, 10, 16), three generator seeds per size, and the validation case.
* **Budgets**: the same single-thread wall time per run (``--seconds``, default 1 3 10) and,
  separately, the same number of decoder calls (``--decodes``, default 1e5 1e6; CP-SAT has no
  decodes and is left out there). ``NUMBA_NUM_THREADS=1`` and CP-SAT ``workers=1``.
* **Methods**: ``ig``; APSO, PSO, GA at paper settings (stall rule of 15, random start: they
  usually stop long before the budget, which is the point) and with the stall rule off and the
  greedy seed (``-tuned``, iterations unbounded, the budget stops them); CP-SAT hinted with
  greedy dispatch and with ``ig``'s schedule of the same run index and budget (one run per
  point: it is deterministic up to timing). Greedy dispatch is run once per instance.
* **Runs**: ``--runs`` per point (default 10), seeds from :func:`heuristics.base.spawn_seeds`.
* **Metrics**: ORE / ARE / WRE (SPEC section 7) against the best known objective (the best of
  every run of this benchmark and of the instance's certified reference in the results stores
  ``--references``, default :data:`REFERENCE_STORES`, matched by the compiled instance's
  digest); gap of the best known and of each method's mean to the best certified bound (the
  largest of the runs' CP-SAT bounds and the reference's bound); mean relative difference to
  greedy; a Wilcoxon signed-rank test
  (scipy, two-sided) of ``ig``'s per-instance mean against each other method's, over the
  instances; anytime curves (best so far / best known - 1, mean over runs, per scenario).
* **Warm-up**: before anything is timed, :func:`heuristics.warmup.warm_up` compiles (or loads)
  every heuristic's Numba kernels; its duration is printed and written to ``summary.md``.
  Without it the first runs of a process paid the compilation inside their budget (118-141 s
  for ig and 36-45 s for APSO at a 1 s limit in the first committed run).
* **Quick slice** (``--quick``): Scenario A M = 20, 40 and Scenario B N = 6, 10, generator seed
  0, one run of ``ig`` and ``apso-tuned`` at 1 s, no CP-SAT, no validation case; prints ig's
  mean against greedy as a ratio per instance. About half a minute; written to a temporary
  folder unless ``--out`` is given.
* **Free sequences** (``--free-check``): APSO, PSO, GA with ``--sequence free`` at paper
  settings on every Scenario A and B instance, next to greedy's status.

Every schedule is verified (:func:`easdst.solvers.solve`). Output in ``--out``: ``runs.csv``
(one row per run, with its incumbent trace), ``summary.md`` (tables, tests, the must-show
checks), ``anytime.png``, ``free-sequences.csv``, and ``command.txt``.

Full protocol (10-12 CPU-hours on one core, measured on its first instance)::

    NUMBA_NUM_THREADS=1 python benchmarks/equal_time.py --out results/equal-time-full --free-check

It need not run in one go: ``runs.csv`` is rewritten after every budget of an instance (a kill
loses at most the budget in progress), and the same command with ``--resume`` skips the
instance-budget blocks already in it (the protocol, recorded in ``protocol.json``, must be the
same; within a block, only the methods without rows run, and ``--rerun METHOD ...`` drops a
method's rows first, e.g. after a fix to that solver); each session's wall time (less the time
held by ``PAUSE``) and load are appended to ``sessions.csv``, also when it is stopped by Ctrl-C
or ``kill``, and the summary reports their sum.

Nor on one core: ``--shard K/N`` runs every N-th instance from the K-th (K = 0..N-1), one
process per core, each into its own ``--out``; ``--combine DIR ...`` then merges the shards'
``runs.csv`` (the protocols must agree but for the shard) into ``--out`` and analyses them
(the best known is taken over every shard, as over one run); while shards are unfinished it
writes only an interim ``summary.md`` of the instances whose every block is done, headed as
such. The free-sequence table runs in
shard 0 only. On a shared machine, a file ``OUT/PAUSE`` holds the run between two runs (none
is cut; nothing is timed while it waits) until the file is removed::

    NUMBA_NUM_THREADS=1 python benchmarks/equal_time.py --out results/equal-time-full/shard-0 \
        --shard 0/2 --free-check --resume        # and, beside it, --shard 1/2 into shard-1
    python benchmarks/equal_time.py --out results/equal-time-full \
        --combine results/equal-time-full/shard-0 results/equal-time-full/shard-1
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root

from easdst.bench.reference import Reference  # noqa: E402
from easdst.bench.stats import bootstrap_mean, holm, wilcoxon_paired  # noqa: E402
from easdst.compile import compile_instance  # noqa: E402
from easdst.compiled import CompiledInstance  # noqa: E402
from easdst.generate import generate  # noqa: E402
from easdst.metrics import gap_to_bound, relative_errors  # noqa: E402
from easdst.result import Result, Variant  # noqa: E402
from easdst.solvers import solve  # noqa: E402
from heuristics.base import spawn_seeds  # noqa: E402
from heuristics.warmup import warm_up  # noqa: E402

HEURISTICS = ("apso", "pso", "ga")
METHODS = ["ig"] + list(HEURISTICS) + [f"{h}-tuned" for h in HEURISTICS]
QUICK = {
    "seconds": [1.0],
    "decodes": [],
    "runs": 1,
    "seeds": 1,
    "a_sizes": [20, 40],
    "b_sizes": [6, 10],
    "no_validation": True,
    "no_cpsat": True,
    "methods": ["ig", "apso-tuned"],
}
TUNED = {"stall": 0, "seed_greedy": True, "iterations": 10**9}


@dataclass(frozen=True)
class Case:
    """One benchmark instance."""

    scenario: str  # A, B or V
    size: int  # M for A, N for B, 50 for V
    seed: int
    compiled: CompiledInstance

    @property
    def name(self) -> str:
        return f"{self.scenario}-{self.size}-s{self.seed}"


def case_of(scenario: str, size: int, seed: int) -> Case:
    """The benchmark's instance: ``paper-a`` with M = size, ``paper-b`` with N = size (both at
    the generator's default deadline slack, 2.0), or the validation case (``V``)."""
    if scenario == "A":
        inst = generate("paper-a", tasks=size, seed=seed)
    elif scenario == "B":
        inst = generate("paper-b", robots=size, seed=seed)
    else:
        inst = generate("paper-validation")
    return Case(scenario, size, seed, compile_instance(inst))


def cases(a_sizes: list[int], b_sizes: list[int], seeds: int, validation: bool) -> list[Case]:
    out = [case_of("A", m, s) for m in a_sizes for s in range(seeds)]
    out += [case_of("B", n, s) for n in b_sizes for s in range(seeds)]
    return out + ([case_of("V", 50, 0)] if validation else [])


# --------------------------------------------------------------------------- references
#: Stores whose references (``easdst bench``'s certified chain) are matched to this
#: benchmark's instances by the digest of the compiled instance: Scenario A and the validation
#: case are the studies' instances; Scenario B's (slack 2.0) are only in the last store
#: (``bench/equal-time-refs.toml``). A store that is missing is skipped.
ROOT = Path(__file__).resolve().parents[1]
REFERENCE_STORES = [
    ROOT / "results/study-a/results.sqlite",
    ROOT / "results/study-validation/results.sqlite",
    ROOT / "results/equal-time-full/references.sqlite",
]
VARIANT = Variant().label()  # every run of this benchmark: fixed sequences, full charging, EA


@dataclass(frozen=True)
class StoredReference:
    """The certified reference of one instance in a results store: ``easdst bench``'s
    :func:`~easdst.bench.reference.true_reference` (the best of the chain and of every run of
    the store; the best bound of the chain, the bound ladder and, the runs being EA, the EU
    variant's), and the store it came from."""

    ref: Reference
    store: str

    def text(self) -> str:
        kind = "optimal" if self.ref.proven else "feasible"
        return f"{self.ref.value:.0f} ({kind}; {self.ref.found_by}; {self.ref.bound_from})"


def references(names: list[str], stores: list[Path]) -> dict[str, StoredReference]:
    """The stores' references of these instances (by digest; the first store that has one)."""
    from easdst.bench.metrics import references_by_key, runs_frame
    from easdst.bench.store import ResultStore

    digests: dict[str, str] = {}
    for name in names:
        scenario, size, seed = _instance_key(name)
        digests[case_of(scenario, size, int(seed[1:])).compiled.digest()] = name
    out: dict[str, StoredReference] = {}
    for path in stores:
        if not path.is_file():
            continue
        store = ResultStore(path, must_exist=True, readonly=True)
        instances = store.instances()
        ids = {r["instance"]: r["digest"] for r in instances}
        table = references_by_key(
            runs_frame(store.runs(), instances), store.references(), store.sources()
        )
        shown = path.resolve()
        shown = shown.relative_to(ROOT) if shown.is_relative_to(ROOT) else shown
        for (inst, variant), ref in table.items():
            found = digests.get(ids.get(inst) or "")
            if found and variant == VARIANT and found not in out and ref.value is not None:
                out[found] = StoredReference(ref, str(shown))
    return out


# --------------------------------------------------------------------------- one run
def run_heuristic(
    case: Case, method: str, budget: tuple[str, float], seed: int, warm: Result | None = None
) -> Result:
    """One run of ``method`` under a wall-time or decode budget."""
    kind, value = budget
    name = method.split("-")[0]
    params: dict[str, Any] = {}
    time_limit: float | None = None
    if name in HEURISTICS:
        if method.endswith("-tuned"):
            params.update(TUNED)
        if kind == "decodes":
            # one iteration evaluates the population (100): the same number of decoder calls
            params["iterations"] = max(1, int(value) // 100)
        else:
            time_limit = value
    elif name == "ig":
        if kind == "decodes":
            params["evaluations"] = int(value)
        else:
            time_limit = value
    elif name == "cpsat":
        time_limit = value
    return solve(
        case.compiled, name, Variant(), time_limit=time_limit, seed=seed, params=params,
        warm_start=warm, workers=1,
    )  # fmt: skip


def row_of(case: Case, method: str, budget: tuple[str, float], run: int, res: Result) -> dict:
    # the improving incumbents only (a population search logs every iteration)
    trace: list[tuple[float, float]] = []
    for t, v in res.trace or []:
        if not trace or v < trace[-1][1]:
            trace.append((t, v))
    return {
        "instance": case.name,
        "scenario": case.scenario,
        "size": case.size,
        "gen_seed": case.seed,
        "method": method,
        "budget_kind": budget[0],
        "budget": budget[1],
        "run": run,
        "status": res.status,
        "objective": res.objective if res.objective is not None else "",
        "bound": res.bound if res.bound is not None else "",
        "runtime_s": round(res.runtime_s, 3),
        "evaluations": res.evaluations if res.evaluations is not None else "",
        "iterations": res.iterations if res.iterations is not None else "",
        "trace": json.dumps([[round(t, 3), v] for t, v in trace]),
    }


def protocol_of(args: argparse.Namespace) -> dict[str, Any]:
    """What a resumed run must share with the rows already in ``runs.csv``."""
    return {
        "seconds": list(args.seconds),
        "decodes": list(args.decodes),
        "runs": args.runs,
        "seeds": args.seeds,
        "a_sizes": list(args.a_sizes),
        "b_sizes": list(args.b_sizes),
        "validation": not args.no_validation,
        "cpsat": not args.no_cpsat,
        "methods": list(args.methods),
        **({"shard": args.shard} if args.shard else {}),
    }


def _shard(text: str | None) -> tuple[int, int]:
    """``"K/N"`` as (K, N), checked; None as (0, 1)."""
    if not text:
        return 0, 1
    try:
        k, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise SystemExit(f"--shard {text!r}: expected K/N, e.g. 0/2") from None
    if not 0 <= k < n:
        raise SystemExit(f"--shard {text!r}: K must be in 0..N-1")
    return k, n


def selected_cases(args: argparse.Namespace) -> list[Case]:
    """The protocol's instances, or this shard's every N-th of them (``--shard K/N``)."""
    k, n = _shard(args.shard)
    every = cases(args.a_sizes, args.b_sizes, args.seeds, not args.no_validation)
    return every[k::n]


def _block(row: dict) -> tuple[str, str, float]:
    return row["instance"], row["budget_kind"], float(row["budget"])


def done_rows(args: argparse.Namespace, out: Path) -> list[dict]:
    """With ``--resume``: the rows of ``runs.csv`` (only whole instance-budget blocks are ever
    written, so every block in it is complete); the protocol must be the one that wrote them."""
    protocol = protocol_of(args)
    path = out / "protocol.json"
    runs = out / "runs.csv"
    if not args.resume or not runs.is_file():
        path.write_text(json.dumps(protocol, indent=1) + "\n")
        (out / "sessions.csv").unlink(missing_ok=True)  # a new protocol run starts the log
        return []
    if not path.is_file() or json.loads(path.read_text()) != protocol:
        raise SystemExit(
            f"--resume: {path} is missing or records another protocol than this command's "
            "(same --seconds/--decodes/--runs/--seeds/sizes/methods, or a new --out)"
        )
    with runs.open() as fh:
        return list(csv.DictReader(fh))


def run_all(args: argparse.Namespace, out: Path) -> list[dict]:
    """Every instance and budget in turn; ``runs.csv`` is rewritten after each block (a kill
    loses at most the block in progress). ``--resume`` runs, in each instance-budget block,
    only the methods that have no rows there; ``--rerun METHOD ...`` first drops the rows of
    those methods (``ig`` with ``cpsat-ig``, which starts from ig's schedule of run 0), so
    that they run again, e.g. after a fix to one solver (``sessions.csv`` logs the session)."""
    rows: list[dict] = done_rows(args, out)
    rerun = set(args.rerun or [])
    if "ig" in rerun:
        rerun.add("cpsat-ig")
    rows = [r for r in rows if r["method"] not in rerun]
    done = {(*_block(r), r["method"]) for r in rows}
    budgets = [("seconds", s) for s in args.seconds] + [("decodes", d) for d in args.decodes]
    all_cases = selected_cases(args)
    seeds = spawn_seeds(2026, args.runs)
    t_start = time.perf_counter()
    for ci, case in enumerate(all_cases):
        todo = {b: _todo(args, done, case.name, b) for b in budgets}
        todo = {b: ms for b, ms in todo.items() if ms}
        if not todo:
            print(f"[{ci + 1}/{len(all_cases)}] {case.name} in runs.csv, skipped", flush=True)
            continue
        greedy = solve(case.compiled, "greedy")  # deterministic: the same on a resume
        if (case.name, "seconds", 0.0, "greedy") not in done:
            rows.append(row_of(case, "greedy", ("seconds", 0.0), 0, greedy))
        for budget, methods in todo.items():
            key = (case.name, budget[0], float(budget[1]))  # a method run here replaces its rows
            rows = [r for r in rows if not (_block(r) == key and r["method"] in methods)]
            ig_runs = []
            for method in [m for m in args.methods if m in methods]:
                for k in range(args.runs):
                    wait_while_paused(out)
                    res = run_heuristic(case, method, budget, seeds[k])
                    rows.append(row_of(case, method, budget, k, res))
                    if method == "ig":
                        ig_runs.append(res)
            for method, warm in (
                ("cpsat-greedy", greedy),
                ("cpsat-ig", ig_runs[0] if ig_runs else None),
            ):
                if method in methods and warm is not None:
                    wait_while_paused(out)
                    res = run_heuristic(case, "cpsat", budget, 0, warm=warm)
                    rows.append(row_of(case, method, budget, 0, res))
            _write_csv(out / "runs.csv", rows)
        took = time.perf_counter() - t_start
        print(f"[{ci + 1}/{len(all_cases)}] {case.name} done, {took / 60:.1f} min", flush=True)
    return rows


def _todo(args: argparse.Namespace, done: set, name: str, budget: tuple[str, float]) -> set:
    """The methods of one instance-budget block that have no rows yet (CP-SAT: wall-time
    budgets only, and hinted with ig's schedule only when ig runs in the block too)."""
    key = (name, budget[0], float(budget[1]))
    methods = {m for m in args.methods if (*key, m) not in done}
    if budget[0] == "seconds" and not args.no_cpsat and "ig" in args.methods:
        methods |= {m for m in ("cpsat-greedy", "cpsat-ig") if (*key, m) not in done}
        if "cpsat-ig" in methods:
            methods.add("ig")  # its run 0 is the hint; its rows are replaced
    return methods


#: Seconds this process has waited on ``PAUSE`` (left out of the session's wall time).
_PAUSED = [0.0]


def wait_while_paused(out: Path, poll_s: float = 5.0) -> None:
    """Hold between two runs while ``out/PAUSE`` exists (module docstring)."""
    announced = False
    t0 = time.perf_counter()
    try:
        while (out / "PAUSE").exists():
            if not announced:
                print(f"{out / 'PAUSE'} exists: waiting between runs", flush=True)
                announced = True
            time.sleep(poll_s)
    finally:
        _PAUSED[0] += time.perf_counter() - t0


def _stop_on_sigterm() -> None:
    """``kill`` (SIGTERM) stops like Ctrl-C: the session is logged before the process exits."""
    import signal

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)


def log_session(out: Path, started: str, minutes: float, load: str, rows: int) -> float:
    """Append this session to ``sessions.csv`` and return the total wall time of all of them
    in minutes (a resumed protocol runs in several sessions)."""
    path = out / "sessions.csv"
    new = not path.is_file()
    with path.open("a", newline="") as fh:
        w = csv.writer(fh)
        if new:
            w.writerow(["started_utc", "minutes", "load_start_end", "rows_after"])
        w.writerow([started, f"{minutes:.2f}", load, rows])
    with path.open() as fh:
        return sum(float(r["minutes"]) for r in csv.DictReader(fh))


def combine(
    shards: list[Path], out: Path, stores: list[Path] | None = None, command: str = ""
) -> str:
    """Merge the shard folders' ``runs.csv`` into ``out`` and write its ``summary.md``.

    The shards' protocols must agree but for ``shard``, and together hold every shard 0..N-1
    once. The wall time reported is the longest shard's (they run side by side); each
    shard's sessions are kept in ``out/sessions.csv`` with the shard named; ``command.txt``
    lists the shards' commands, then ``command`` (this combine's), when given.
    """
    protocols = [json.loads((d / "protocol.json").read_text()) for d in shards]
    labels = [pr.pop("shard", None) for pr in protocols]
    if any(pr != protocols[0] for pr in protocols):
        raise SystemExit("--combine: the shards ran different protocols (protocol.json)")
    parts = sorted(_shard(x) for x in labels) if None not in labels else []
    if not parts or parts != [(k, parts[0][1]) for k in range(parts[0][1])]:
        raise SystemExit(f"--combine: expected shards 0..N-1 of one N once each, got {labels}")
    out.mkdir(parents=True, exist_ok=True)
    rows, sessions, totals, commands = [], [], [], []
    for d, label in zip(shards, labels, strict=True):
        with (d / "runs.csv").open() as fh:
            rows += list(csv.DictReader(fh))
        with (d / "sessions.csv").open() as fh:
            mine = [{"shard": label, **r} for r in csv.DictReader(fh)]
        sessions += mine
        totals.append(sum(float(r["minutes"]) for r in mine))
        cmd = d / "command.txt"  # written when a session starts (older runs: when it ended)
        commands.append(cmd.read_text().strip() if cmd.is_file() else f"(shard {label}: ?)")
        free = d / "free-sequences.csv"
        if free.is_file():
            (out / "free-sequences.csv").write_bytes(free.read_bytes())
    complete, expected = _complete(rows, protocols[0])
    interim = len(complete) < expected
    if interim:  # the shards' files are the data; here only the analysis of what is done
        rows = [r for r in rows if r["instance"] in complete]
    else:
        _write_csv(out / "runs.csv", rows)
        _write_csv(out / "sessions.csv", sessions)
        (out / "protocol.json").write_text(json.dumps(protocols[0], indent=1) + "\n")
    command = " ; ".join(commands)
    load = (
        f"{len(shards)} shards side by side, one process each (shard totals "
        + " / ".join(f"{t:.1f}" for t in totals)
        + " min; every session's load: sessions.csv)"
    )
    (out / "command.txt").write_text(
        "\n".join([*commands, command] if command else commands) + "\n"
    )
    text = analyse(rows, out, command, max(totals), load, stores=stores)
    if interim:
        text = (
            f"**Interim, not the result**: the {len(complete)} of {expected} instances whose "
            f"every block is done ({', '.join(sorted(complete, key=_instance_key))}); the wall "
            "time is the longer shard's so far. The runs are in the shards' `runs.csv`.\n\n" + text
        )
    (out / "summary.md").write_text(text)
    return text


def _complete(rows: list[dict], protocol: dict[str, Any]) -> tuple[set[str], int]:
    """The instances with every (budget, method) of the protocol in ``rows``, and how many
    instances the protocol has."""
    args = argparse.Namespace(methods=protocol["methods"], no_cpsat=not protocol["cpsat"])
    budgets = [("seconds", float(t)) for t in protocol["seconds"]]
    budgets += [("decodes", float(d)) for d in protocol["decodes"]]
    done = {(*_block(r), r["method"]) for r in rows}
    sizes = len(protocol["a_sizes"]) + len(protocol["b_sizes"])
    expected = sizes * protocol["seeds"] + int(protocol["validation"])
    complete = {
        i
        for i in {r["instance"] for r in rows}
        if (i, "seconds", 0.0, "greedy") in done
        and not any(_todo(args, done, i, b) for b in budgets)
    }
    return complete, expected


def free_check(args: argparse.Namespace) -> list[dict]:
    """APSO, PSO, GA with --sequence free at paper settings on every Scenario A / B case."""
    rows = []
    for case in cases(args.a_sizes, args.b_sizes, args.seeds, False):  # every shard's
        greedy = solve(case.compiled, "greedy")
        for h in HEURISTICS:
            res = solve(case.compiled, h, Variant(sequence="free"), seed=0)
            rows.append(
                {
                    "instance": case.name,
                    "greedy": greedy.status,
                    "method": h,
                    "status": res.status,
                    "objective": res.objective if res.objective is not None else "",
                    "greedy_objective": greedy.objective,
                }
            )
    return rows


# --------------------------------------------------------------------------- analysis
def _write_csv(path: Path, rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(rows[0])
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def _num(x: Any) -> float | None:
    return None if x in ("", None) else float(x)


def ratio_lines(rows: list[dict]) -> list[str]:
    """ig's mean objective over greedy's, per instance and budget (< 1: ig is better)."""
    greedy = {r["instance"]: _num(r["objective"]) for r in rows if r["method"] == "greedy"}
    lines = [
        "| instance | budget | greedy | ig mean | ig / greedy |",
        "|---|---|---|---|---|",
    ]
    keys = sorted(
        {
            (r["instance"], r["budget_kind"], float(r["budget"]))
            for r in rows
            if r["method"] == "ig"
        },
        key=lambda k: (_instance_key(k[0]), k[1], k[2]),
    )
    for inst, kind, value in keys:
        vals = [
            float(r["objective"])
            for r in rows
            if r["method"] == "ig"
            and r["instance"] == inst
            and r["budget_kind"] == kind
            and float(r["budget"]) == value
            and _num(r["objective"]) is not None
        ]
        g = greedy.get(inst)
        label = f"{value:g} s" if kind == "seconds" else f"{value:.0e} decodes"
        if not vals or not g:
            lines.append(f"| {inst} | {label} | {g} | - | - |")
            continue
        mean = float(np.mean(vals))
        lines.append(f"| {inst} | {label} | {g:.0f} | {mean:.0f} | {mean / g:.4f} |")
    return lines


def analyse(
    rows: list[dict],
    out: Path,
    command: str,
    wall_min: float,
    load: str,
    warm: str = "",
    stores: list[Path] | None = None,
) -> str:
    inst = sorted({r["instance"] for r in rows}, key=_instance_key)
    refs = references(inst, REFERENCE_STORES if stores is None else stores)
    best_run = {
        i: min(
            float(r["objective"])
            for r in rows
            if r["instance"] == i and _num(r["objective"]) is not None
        )
        for i in inst
    }
    best_known = {
        i: min(x for x in (best_run[i], refs[i].ref.value if i in refs else None) if x)
        for i in inst
    }
    bound = {
        i: max(
            [float(r["bound"]) for r in rows if r["instance"] == i and _num(r["bound"])]
            + [x for x in [refs[i].ref.bound if i in refs else None] if x],
            default=None,
        )
        for i in inst
    }
    greedy = {r["instance"]: _num(r["objective"]) for r in rows if r["method"] == "greedy"}
    lines = [
        "# Equal-budget comparison (issue 14)",
        "",
        f"Command: `{command}`",
        "",
        f"Wall time {wall_min:.1f} min; load average at the start / end: {load}. "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}. "
        "Time budgets are wall-clock on a shared 2-core machine: under load each run got less "
        "than one core, alike for every method." + (f" {warm}" if warm else ""),
        "",
        "Best known = the best objective of every run of this benchmark and of the instance's "
        "certified reference (`easdst bench`'s: the best of its chain, ig then lbbd, and of "
        "every run of its store; its bound the best of lbbd, the bound ladder and the EU "
        "variant's, a relaxation; matched by the compiled instance's digest in "
        + ", ".join(f"`{p}`" for p in sorted({r.store for r in refs.values()}) or ["no store"])
        + "); bound = the largest of the CP-SAT bounds of the runs and the reference's bound. "
        "ORE/ARE/WRE in % (SPEC section 7) against the best known; 'gap' = mean over instances "
        "of the gap of the method's mean to the bound, (mean - bound) / mean in %; 'vs greedy' "
        "= mean relative difference of the method's runs to greedy dispatch; 'feas' = runs with "
        "a feasible schedule / runs.",
        "",
        "## Instances",
        "",
        "| instance | greedy | best run | reference (status; found by; bound from) | best known "
        "| bound "
        "| gap of best known to bound % |",
        "|---|---|---|---|---|---|---|",
    ]
    for i in inst:
        b = bound[i]
        gap = "" if b is None else f"{gap_to_bound(best_known[i], b):.2f}"
        ref = refs.get(i)
        ref_text = ref.text() if ref else "-"
        lines.append(
            f"| {i} | {_fmt(greedy.get(i))} | {best_run[i]:.0f} | {ref_text} | {best_known[i]:.0f} "
            f"| {_fmt(b)} | {gap} |"
        )
    budgets = sorted(
        {(r["budget_kind"], float(r["budget"])) for r in rows if r["method"] != "greedy"}
    )
    for kind, value in budgets:
        sel = [r for r in rows if r["budget_kind"] == kind and float(r["budget"]) == value]
        methods = sorted({r["method"] for r in sel}, key=_method_key)
        label = f"{value:g} s per run" if kind == "seconds" else f"{value:.0e} decodes per run"
        lines += ["", f"## {label}", ""]
        lines += _error_table(sel, methods, inst, best_known, bound, greedy)
        lines += ["", f"ARE % by size ({label}; mean over the generator seeds):", ""]
        lines += _are_by_size(sel, methods, inst, best_known)
        lines += ["", f"ig against each method over instances ({label}):", ""]
        lines += _wilcoxon_table(sel, methods, inst)
    lines += ["", "## ig against greedy dispatch", ""] + ratio_lines(rows)
    lines += ["", "## Must-show checks (issue 14)", ""] + _checks(rows, inst, greedy)
    lines += _free_check_lines(out / "free-sequences.csv")
    _anytime_plot(rows, best_known, out / "anytime.png")
    lines += ["", "![anytime curves](anytime.png)", ""]
    return "\n".join(lines) + "\n"


def _mean(xs: list[float]) -> float:
    """The mean, NaN for no values (a method without a feasible run in a table)."""
    return float(np.mean(xs)) if xs else float("nan")


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.0f}"


def _instance_key(name: str) -> tuple[str, int, str]:
    s, size, seed = name.split("-")
    return s, int(size), seed


def _method_key(m: str) -> tuple[int, str]:
    order = ["ig", "apso", "pso", "ga", "apso-tuned", "pso-tuned", "ga-tuned", "cpsat-greedy"]
    return (order.index(m) if m in order else len(order), m)


def _per_instance(sel: list[dict], method: str, inst: list[str]) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {i: [] for i in inst}
    for r in sel:
        if r["method"] == method and _num(r["objective"]) is not None:
            out[r["instance"]].append(float(r["objective"]))
    return out


def _error_table(sel, methods, inst, best_known, bound, greedy) -> list[str]:
    lines = [
        "| method | ORE % | ARE % | WRE % | gap % | vs greedy % | feas | mean runtime s "
        "| mean decodes |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for m in methods:
        errors, gaps, vsg = [], [], []
        runs = [r for r in sel if r["method"] == m]
        feas = sum(1 for r in runs if _num(r["objective"]) is not None)
        for i, vals in _per_instance(sel, m, inst).items():
            if not vals:
                continue
            errors.append(relative_errors(vals, best_known[i]))
            if bound[i]:
                gaps.append(gap_to_bound(float(np.mean(vals)), bound[i]))
            if greedy.get(i):
                vsg.append(100 * (np.mean(vals) - greedy[i]) / greedy[i])
        rt = np.mean([float(r["runtime_s"]) for r in runs]) if runs else float("nan")
        ev = [float(r["evaluations"]) for r in runs if _num(r["evaluations"]) is not None]
        ore, are, wre = (_mean([getattr(e, k) for e in errors]) for k in ("ore", "are", "wre"))
        lines.append(
            f"| {m} | {ore:.2f} | {are:.2f} | {wre:.2f} | {_mean(gaps):.2f} | "
            f"{_mean(vsg):+.2f} | {feas}/{len(runs)} | {rt:.2f} | "
            f"{f'{np.mean(ev):.3g}' if ev else '-'} |"
        )
    return lines


def _wilcoxon_table(sel, methods, inst) -> list[str]:
    """ig against each method: per instance, the relative difference of the two means; its mean
    over instances with a 95 % bootstrap interval, and a two-sided Wilcoxon signed-rank test of
    it against 0 (:mod:`easdst.bench.stats`: Pratt's zeros, at least 5 instances), Holm-adjusted
    over the methods of the table."""
    lines = [
        "| ig vs | instances | ig better | mean diff % [95 % CI] | median diff % | W | p "
        "| p (Holm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    ig = _per_instance(sel, "ig", inst)
    rows, tests = [], []
    for m in methods:
        other = _per_instance(sel, m, inst)
        pairs = [(_mean(ig[i]), _mean(other[i])) for i in inst if ig[i] and other[i]]
        if m == "ig" or not pairs:
            continue
        diff = [100 * (a - b) / b for a, b in pairs]
        rows.append((m, len(pairs), sum(d < 0 for d in diff), bootstrap_mean(diff), diff))
        tests.append(wilcoxon_paired(diff, [0.0] * len(diff), names=("ig", m)))
    for (m, n, better, ci, diff), t in zip(rows, holm(tests), strict=True):
        w = "-" if t.statistic is None else f"{t.statistic:.1f}"
        p, ph = ("-", "-") if t.p is None else (f"{t.p:.2g}", f"{t.p_holm:.2g}")
        note = f" ({t.note})" if t.note else ""
        lines.append(
            f"| {m} | {n} | {better} | {ci.text()} | {np.median(diff):+.2f} | {w} | {p}{note} "
            f"| {ph} |"
        )
    return lines


def _are_by_size(sel, methods, inst, best_known) -> list[str]:
    """ARE (%) per method and instance size: the mean over the size's generator seeds."""
    sizes = sorted({i.rsplit("-", 1)[0] for i in inst}, key=lambda g: _instance_key(g + "-s0"))
    lines = ["| method | " + " | ".join(sizes) + " |", "|---" * (len(sizes) + 1) + "|"]
    for m in methods:
        per = _per_instance(sel, m, inst)
        cells = []
        for g in sizes:
            are = [
                relative_errors(v, best_known[i]).are
                for i, v in per.items()
                if v and i.startswith(g + "-")
            ]
            cells.append(f"{_mean(are):.2f}" if are else "-")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return lines


def _checks(rows, inst, greedy) -> list[str]:
    lines = []
    at3 = [r for r in rows if r["budget_kind"] == "seconds" and float(r["budget"]) == 3.0]
    if not at3:
        return ["No 3 s budget in this run: the checks need it."]
    ig = _per_instance(at3, "ig", inst)
    sizes = sorted({int(i.split("-")[1]) for i in inst if i.startswith("B-")})
    lines.append("At 3 s per run, ig's mean against greedy per Scenario B size (target <= -8 %):")
    lines.append("")
    for n in sizes:
        rel = [
            100 * (np.mean(ig[i]) - greedy[i]) / greedy[i]
            for i in inst
            if i.startswith(f"B-{n}-") and ig[i]
        ]
        verdict = "met" if rel and max(rel) <= -8.0 else "NOT met"
        lines.append(f"- N = {n}: {', '.join(f'{x:+.2f} %' for x in rel)} -> {verdict} (each seed)")
    lines += ["", "At 3 s per run, ig's mean below every APSO/PSO/GA run on every instance:", ""]
    bad = []
    for i in inst:
        if not ig[i]:
            bad.append(f"{i} (no ig run)")
            continue
        others = [
            float(r["objective"])
            for r in at3
            if r["instance"] == i
            and r["method"].split("-")[0] in HEURISTICS
            and _num(r["objective"]) is not None
        ]
        if others and np.mean(ig[i]) >= min(others):
            bad.append(f"{i} (ig mean {np.mean(ig[i]):.0f}, best other run {min(others):.0f})")
    lines.append("- met on every instance" if not bad else "- NOT met on: " + "; ".join(bad))
    return lines


def _free_check_lines(path: Path) -> list[str]:
    """The free-sequence must-show, from ``--free-check``'s table when this run has one."""
    if not path.is_file():
        return []
    with path.open() as fh:
        table = list(csv.DictReader(fh))
    cases = sorted({r["instance"] for r in table}, key=_instance_key)
    bad = sorted(
        {
            f"{r['instance']} {r['method']} ({r['status']})"
            for r in table
            if r["greedy"] == "feasible" and r["status"] not in ("feasible", "optimal")
        }
    )
    return [
        "",
        f"APSO, PSO and GA with `--sequence free` (paper settings, `free-sequences.csv`) find a "
        f"feasible schedule wherever greedy does ({len(cases)} instances):",
        "",
        "- met on every instance" if not bad else "- NOT met: " + "; ".join(bad),
    ]


def _anytime_plot(rows: list[dict], best_known: dict[str, float], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    timed = [r for r in rows if r["budget_kind"] == "seconds" and r["method"] != "greedy"]
    if not timed:
        return
    top = max(float(r["budget"]) for r in timed)
    timed = [r for r in timed if float(r["budget"]) == top]
    grid = np.linspace(0.0, top, 60)
    scenarios = sorted({r["scenario"] for r in timed})
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4 * len(scenarios), 3.2), squeeze=False)
    for ax, sc in zip(axes[0], scenarios, strict=True):
        for m in sorted({r["method"] for r in timed}, key=_method_key):
            curves = []
            for r in timed:
                if r["scenario"] != sc or r["method"] != m:
                    continue
                ref = best_known[r["instance"]]
                # feasible incumbents only: an infeasible one is a penalty, not a makespan
                trace = [(t, v) for t, v in json.loads(r["trace"]) if v < 3 * ref]
                if not trace:
                    continue
                y = np.full(len(grid), np.nan)
                for t, v in trace:
                    y[grid >= t] = 100 * (v - ref) / ref
                curves.append(y)
            if curves:
                with np.errstate(all="ignore"):
                    import warnings

                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        mean = np.nanmean(np.array(curves), axis=0)
                ax.plot(grid, mean, label=m, lw=1.2, color=f"C{_method_key(m)[0]}")
        ax.set_title(
            (f"Scenario {sc}" if sc != "V" else "validation case") + f", {top:g} s per run",
            fontsize=9,
        )
        ax.set_xlabel("seconds")
        ax.set_ylabel("% above best known")
        ax.set_ylim(bottom=-0.5)
        ax.grid(alpha=0.3)
    handles: dict[str, Any] = {}
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(lab, h)
    axes[0][-1].legend(handles.values(), handles.keys(), fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


ACCEPTANCE_RULES: dict[str, dict[str, Any]] = {
    "constant T=0.5": {"acceptance": "constant", "temperature": 0.5},
    "constant T=2": {"acceptance": "constant", "temperature": 2.0},
    "better": {"acceptance": "better"},
    "late L=50": {"acceptance": "late", "late_length": 50},
}


def tune(args: argparse.Namespace) -> str:
    """ig's acceptance rules at the same decode budget (load-independent), per instance."""
    budget = int(args.decodes[0]) if args.decodes else 300_000
    chosen = cases(args.a_sizes, args.b_sizes, 1, not args.no_validation)
    seeds = spawn_seeds(7, args.runs)
    lines = [
        f"# ig acceptance rules, {budget:.0e} decodes per run, {args.runs} runs, generator seed 0",
        "",
        "| instance | " + " | ".join(ACCEPTANCE_RULES) + " |",
        "|---|" + "---|" * len(ACCEPTANCE_RULES),
    ]
    means: dict[str, list[float]] = {k: [] for k in ACCEPTANCE_RULES}
    for case in chosen:
        row = []
        for name, params in ACCEPTANCE_RULES.items():
            vals = [
                solve(
                    case.compiled, "ig", seed=s, params={**params, "evaluations": budget}
                ).objective
                for s in seeds
            ]
            mean = float(np.mean([v for v in vals if v is not None]))
            means[name].append(mean)
            row.append(f"{mean:.0f}")
        lines.append(f"| {case.name} | " + " | ".join(row) + " |")
    best = {
        k: np.mean(
            [
                v / min(col)
                for v, col in zip(means[k], zip(*means.values(), strict=True), strict=True)
            ]
        )
        for k in means
    }
    lines += [
        "| mean ratio to the best rule | "
        + " | ".join(f"{best[k]:.4f}" for k in ACCEPTANCE_RULES)
        + " |",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("results/equal-time"))
    p.add_argument("--seconds", type=float, nargs="*", default=[1.0, 3.0, 10.0])
    p.add_argument("--decodes", type=float, nargs="*", default=[1e5, 1e6])
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--seeds", type=int, default=3, help="generator seeds per size")
    p.add_argument("--a-sizes", type=int, nargs="*", default=[20, 40, 60, 80])
    p.add_argument("--b-sizes", type=int, nargs="*", default=[6, 10, 16])
    p.add_argument("--no-validation", action="store_true")
    p.add_argument("--no-cpsat", action="store_true")
    p.add_argument("--free-check", action="store_true", help="also the free-sequence table")
    p.add_argument("--analyse-only", action="store_true", help="re-read runs.csv")
    p.add_argument("--resume", action="store_true", help="skip the blocks already in OUT/runs.csv")
    p.add_argument(
        "--rerun", nargs="+", choices=METHODS, metavar="METHOD",
        help="with --resume: drop these methods' rows and run them again (ig: with cpsat-ig)",
    )  # fmt: skip
    p.add_argument("--free-only", action="store_true", help="only the free-sequence table")
    p.add_argument("--tune", action="store_true", help="only ig's acceptance rules")
    p.add_argument("--methods", nargs="*", default=METHODS, choices=METHODS)
    p.add_argument("--quick", action="store_true", help="a one-minute slice (module docstring)")
    p.add_argument("--shard", help="K/N: run every N-th instance from the K-th (docstring)")
    p.add_argument("--combine", type=Path, nargs="+", help="merge these shard folders into OUT")
    p.add_argument(
        "--references", type=Path, nargs="*",
        help="results stores whose certified references join the analysis (default: "
        "REFERENCE_STORES; none with an empty list)",
    )  # fmt: skip
    args = p.parse_args(argv)
    _shard(args.shard)
    if args.quick:
        for key, value in QUICK.items():
            setattr(args, key, value)
        if args.out == p.get_default("out"):
            args.out = Path(tempfile.gettempdir()) / "easdst-equal-time-quick"
    args.out.mkdir(parents=True, exist_ok=True)
    command = "NUMBA_NUM_THREADS=1 python benchmarks/equal_time.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    load0 = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    started = time.strftime("%Y-%m-%d %H:%M", time.gmtime())
    t0 = time.perf_counter()
    if args.tune:
        text = tune(args)
        (args.out / "tune-acceptance.md").write_text(
            text + f"\nCommand: `{command}`; {(time.perf_counter() - t0) / 60:.1f} min, "
            f"load at start {load0}\n"
        )
        print(text)
        return
    if args.free_only:
        _write_csv(args.out / "free-sequences.csv", free_check(args))
        (args.out / "command.txt").write_text(command + "\n")
        print(f"free-sequence check: {(time.perf_counter() - t0) / 60:.1f} min, load {load0}")
        return
    if args.combine:
        text = combine(args.combine, args.out, args.references, command)
        print(text)
        return
    if args.analyse_only:
        with (args.out / "runs.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        # keep the command, wall time and load of the run that made runs.csv
        old = (args.out / "summary.md").read_text().splitlines()
        command = next(x for x in old if x.startswith("Command: "))[10:-1]
        wall_line = next(x for x in old if x.startswith("Wall time "))
        wall = float(wall_line.split()[2])
        load = wall_line.split("start / end: ")[1].split(". ")[0]
        (args.out / "summary.md").write_text(
            analyse(rows, args.out, command, wall, load, stores=args.references)
        )
        print((args.out / "summary.md").read_text())
        return
    else:
        (args.out / "command.txt").write_text(command + "\n")
        took = warm_up()
        warm = "Numba warm-up before timing (not in any run): " + ", ".join(
            f"{k} {v:.1f} s" for k, v in took.items()
        )
        print(warm, flush=True)
        if not args.quick:
            _stop_on_sigterm()
        try:
            rows = [{k: str(v) for k, v in r.items()} for r in run_all(args, args.out)]
            if args.free_check and _shard(args.shard)[0] == 0:
                _write_csv(args.out / "free-sequences.csv", free_check(args))
        except (KeyboardInterrupt, Exception) as stop:
            if not args.quick:  # the blocks written so far stay; log this session's time
                kept = 0
                if (args.out / "runs.csv").is_file():
                    with (args.out / "runs.csv").open() as fh:
                        kept = sum(1 for _ in csv.DictReader(fh))
                minutes = (time.perf_counter() - t0 - _PAUSED[0]) / 60
                how = "stopped" if isinstance(stop, KeyboardInterrupt) else "failed"
                log_session(args.out, started, minutes, f"{load0} / {how}", kept)
                print(f"{how}: {kept} rows kept, {minutes:.1f} min logged", flush=True)
            if isinstance(stop, KeyboardInterrupt):
                raise SystemExit(130) from None
            raise
    wall = (time.perf_counter() - t0 - _PAUSED[0]) / 60
    load = f"{load0} / " + ", ".join(f"{x:.1f}" for x in os.getloadavg())
    if not args.quick:
        wall = log_session(args.out, started, wall, load, len(rows))
        if args.resume:
            load += " (this session; every session's wall time and load: sessions.csv)"
    text = analyse(rows, args.out, command, wall, load, warm, args.references)
    (args.out / "summary.md").write_text(text)
    if args.quick:
        print("\n".join(ratio_lines(rows)))
        print(f"{wall:.1f} min, load {load}; output in {args.out}")
        return
    print((args.out / "summary.md").read_text())


if __name__ == "__main__":
    main()
