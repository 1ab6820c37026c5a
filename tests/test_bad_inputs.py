"""Every bad input ends with one line on stderr and exit status 2, never a traceback (issue 16).

A table of bad inputs across instance files, solution files, CLI flags, generator knobs,
benchmark / swarm / navigation configs and result stores. Each case runs in-process through
:func:`easdst.cli.main` (so the whole table stays fast) under a 10 s alarm (none may hang) and
must:

* exit with status 2 (or 1 for a schedule that ``easdst check`` rejects);
* print exactly one line on stderr (no traceback, no numpy warning before it), starting with
  ``error:`` and naming the file or the flag at fault (``mention``);
* with ``untouched``, leave that file byte for byte as it was.
"""

from __future__ import annotations

import io
import json
import shutil
import signal
import sqlite3
import warnings
from collections.abc import Callable
from contextlib import chdir, redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from easdst.cli import main
from tests.paths import ROOT

SMALL = ROOT / "instances" / "small" / "r3-t6-s3.json"


# ----------------------------------------------------------------------------- harness
class _Hang(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Hang


def run_cli(argv: list[str], cwd: Path, seconds: int = 10) -> tuple[int, str, str]:
    """``easdst ARGV`` in-process: (exit status, stdout, stderr, warnings counted as lines)."""
    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    try:
        with (
            warnings.catch_warnings(record=True) as caught,
            redirect_stdout(out),
            redirect_stderr(err),
            chdir(cwd),
        ):
            warnings.simplefilter("always")
            try:
                main(argv)
                rc = 0
            except SystemExit as exc:
                rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except _Hang:
        pytest.fail(f"easdst {' '.join(argv)} did not finish within {seconds} s")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    text = err.getvalue() + "".join(f"warning: {w.message}\n" for w in caught)
    return rc, out.getvalue(), text


@dataclass
class World:
    """The files the cases start from, in one folder."""

    root: Path
    instance: Path
    solution: Path
    data: dict

    def path(self, name: str) -> Path:
        return self.root / name

    def write(self, name: str, text: str | bytes) -> str:
        p = self.root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            p.write_bytes(text)
        else:
            p.write_text(text, encoding="utf-8", errors="surrogateescape")
        return str(p)

    def instance_with(self, name: str, change: Callable[[dict], Any]) -> str:
        """A copy of the instance with ``change`` applied (NaN and Infinity written as JSON5)."""
        data = json.loads(json.dumps(self.data))
        change(data)
        return self.write(name, json.dumps(data, allow_nan=True))

    def solution_with(self, name: str, change: Callable[[dict], Any]) -> str:
        data = json.loads(self.solution.read_text())
        change(data)
        return self.write(name, json.dumps(data, allow_nan=True))


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> World:
    from easdst.compile import load_compiled
    from easdst.solvers import solve

    root = tmp_path_factory.mktemp("bad")
    inst = root / "inst.json"
    shutil.copy(SMALL, inst)
    sol = root / "sol.json"
    solve(load_compiled(inst), "greedy").save(sol)
    (root / "adir.json").mkdir()
    (root / "loop.json").symlink_to(root / "loop.json")
    (root / "latin1.json").write_bytes(b'{"name": "caf\xe9"}')
    (root / "list.json").write_text("[1, 2, 3]")
    (root / "empty.json").write_text("")
    (root / "bad.json").write_text("{not json")
    (root / "plain.txt").write_text("hello\n")
    return World(root, inst, sol, json.loads(inst.read_text()))


@dataclass(frozen=True)
class Case:
    """One bad input: ``argv(world)`` is the command line; ``mention`` must be in the error."""

    id: str
    argv: Callable[[World], list[str]]
    mention: str | Callable[[World], str]
    rc: int = 2
    untouched: str | None = None


CASES: list[Case] = []


def case(
    id: str,
    argv: Callable[[World], list[str]],
    mention: str | Callable[[World], str],
    rc: int = 2,
    untouched: str | None = None,
) -> None:
    CASES.append(Case(id, argv, mention, rc, untouched))


# ----------------------------------------------------------------------------- unreadable files
_UNREADABLE = ("adir.json", "loop.json", "latin1.json", "list.json", "empty.json", "bad.json")
_MISSING = "missing.json"

for _f in (*_UNREADABLE, _MISSING):
    case(f"instance-{_f}-compile", lambda w, f=_f: ["compile", str(w.path(f))], _f)
    case(
        f"instance-{_f}-solve",
        lambda w, f=_f: ["solve", str(w.path(f)), "--solver", "greedy"],
        _f,
    )
    case(f"solution-{_f}-check", lambda w, f=_f: ["check", str(w.instance), str(w.path(f))], _f)
    case(
        f"solution-{_f}-gantt",
        lambda w, f=_f: ["gantt", str(w.instance), str(w.path(f)), "-o", str(w.path("g.png"))],
        _f,
    )
    case(
        f"solution-{_f}-simulate",
        lambda w, f=_f: ["simulate", str(w.instance), str(w.path(f)), "--trials", "1"],
        _f,
    )
    case(
        f"warm-start-{_f}",
        lambda w, f=_f: [
            "solve",
            str(w.instance),
            "--solver",
            "cpsat",
            "--time-limit",
            "1",
            "--warm-start",
            str(w.path(f)),
        ],
        _f,
    )
    case(f"bench-config-{_f}", lambda w, f=_f: ["bench", str(w.path(f)), "--workers", "1"], _f)
    case(f"swarm-instance-{_f}", lambda w, f=_f: ["swarm", "solve", str(w.path(f))], _f)
    case(
        f"swarm-config-{_f}",
        lambda w, f=_f: ["swarm", "compare", str(w.path(f)), "-o", str(w.path("swo"))],
        _f,
    )
    case(f"report-store-{_f}", lambda w, f=_f: ["report", str(w.path(f))], _f)
    if _f == "empty.json":  # an empty study file is the default study: not a bad input
        continue
    case(
        f"navigation-config-{_f}",
        lambda w, f=_f: ["navigate", "study", str(w.path(f)), "-o", str(w.path("nvo"))],
        _f,
    )


# ----------------------------------------------------------------------------- instance numbers
def _set(path: str, value: Any) -> Callable[[dict], None]:
    """Set a dotted path (``robots.0.start.x``) in the instance data."""

    def change(data: dict) -> None:
        keys = path.split(".")
        node: Any = data
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node[k]
        last = keys[-1]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value

    return change


_NUMBERS = [
    ("map.shelves.0.x", float("nan"), "map.shelves[0].x"),
    ("map.shelves.0.x", float("inf"), "map.shelves[0].x"),
    ("map.width", float("inf"), "map.width"),
    ("map.width", 1e30, "map.width"),
    ("map.height", float("nan"), "map.height"),
    ("map.grid_cell", 1e-6, "map"),
    ("map.clearance", float("nan"), "map.clearance"),
    ("orders.0.deadline_s", float("inf"), "orders[0].deadline_s"),
    ("orders.0.deadline_s", float("nan"), "orders[0].deadline_s"),
    ("orders.0.deadline_s", 1e30, "orders[0].deadline_s"),
    ("orders.0.deadline_s", True, "orders[0].deadline_s"),
    ("robots.0.start.x", True, "robots[0].start.x"),
    ("robots.0.start.x", float("nan"), "robots[0].start.x"),
    ("robots.0.start.y", float("-inf"), "robots[0].start.y"),
    ("robots.0.battery_wh", 1e30, "robots[0].battery_wh"),
    ("robots.0.battery_wh", float("inf"), "robots[0].battery_wh"),
    ("robots.0.battery_wh", float("nan"), "robots[0].battery_wh"),
    ("robots.0.initial_charge", float("nan"), "robots[0].initial_charge"),
    ("robots.0.initial_charge", True, "robots[0].initial_charge"),
    ("tasks.0.pick.x", float("nan"), "tasks[0].pick.x"),
    ("tasks.0.payload_kg", 1e30, "tasks[0].payload_kg"),
    ("tasks.0.payload_kg", float("inf"), "tasks[0].payload_kg"),
    ("chargers.0.power_w", 1e30, "chargers[0].power_w"),
    ("chargers.0.power_w", float("nan"), "chargers[0].power_w"),
    ("chargers.0.capacity", 1e30, "chargers[0].capacity"),
    ("chargers.0.capacity", True, "chargers[0].capacity"),
    ("chargers.0.position.x", float("inf"), "chargers[0].position.x"),
    ("platform.speed", 1e-30, "platform.speed"),
    ("platform.speed", float("nan"), "platform.speed"),
    ("platform.mass_kg", 1e30, "platform.mass_kg"),
    ("platform.t_pick_s", 1e30, "platform.t_pick_s"),
    ("platform.power.static_w", 1e30, "platform.power.static_w"),
    ("platform.power.wheels", True, "platform.power.wheels"),
    ("lighting.scale", float("nan"), "lighting.scale"),
    ("lighting.bulbs.0.lumens", 1e30, "lighting.bulbs[0].lumens"),
    ("lighting.ambient_w_m2", float("inf"), "lighting.ambient_w_m2"),
    ("robots.0.id", 2**70, "robots[0].id"),
    ("tasks.0.id", 1e30, "tasks[0].id"),
]
for _path, _value, _field in _NUMBERS:
    case(
        f"number-{_path}={_value}",
        lambda w, p=_path, v=_value: [
            "compile",
            w.instance_with(f"num-{p}-{v}.json", _set(p, v)),
        ],
        _field,
    )


def _impossible_deadline(data: dict) -> None:
    for o in data["orders"]:
        o["deadline_s"] = 1.0


def _no_charger_reachable(data: dict) -> None:
    for r in data["robots"]:
        r["initial_charge"] = 0.0


def _huge(data: dict) -> None:
    task = data["tasks"][0]
    data["tasks"] = [{**task, "id": i} for i in range(200_000)]


case(
    "impossible-deadline",
    lambda w: ["solve", w.instance_with("tight.json", _impossible_deadline), "--solver", "greedy"],
    "deadline",
)
case(
    "no-charger-reachable",
    lambda w: ["solve", w.instance_with("flat.json", _no_charger_reachable), "--solver", "greedy"],
    "initial_charge",
)
case("instance-too-large", lambda w: ["compile", w.instance_with("huge.json", _huge)], "GiB")
case(
    "instance-lone-surrogate-name",
    lambda w: ["compile", w.instance_with("sur.json", _set("name", "bad\udcffname"))],
    "name",
)


# ----------------------------------------------------------------------------- solutions
def _tamper_energy(data: dict) -> None:
    """Drain the battery of the first robot below zero (and relabel the file as EU)."""
    for r in data["schedule"]:
        for e in r["events"]:
            e["energy_after"] -= 10**9
            e["energy_before"] -= 10**9
    data["variant"]["energy"] = "unaware"


_SOLUTIONS = [
    ("string", lambda d: d.update(schedule="x"), "schedule"),
    ("events-int", lambda d: d["schedule"][0].update(events=3), "schedule"),
    ("event-missing-start", lambda d: d["schedule"][0]["events"][0].pop("start"), "start"),
    ("event-start-text", lambda d: d["schedule"][0]["events"][0].update(start="abc"), "start"),
    (
        "event-start-nan",
        lambda d: d["schedule"][0]["events"][0].update(start=float("nan")),
        "start",
    ),
    ("event-start-float", lambda d: d["schedule"][0]["events"][0].update(start=1.5), "start"),
    ("event-start-bool", lambda d: d["schedule"][0]["events"][0].update(start=True), "start"),
    ("variant-bogus", lambda d: d["variant"].update(energy="bogus"), "energy"),
    ("variant-list", lambda d: d.update(variant=[1]), "variant"),
    ("status-bogus", lambda d: d.update(status="great"), "status"),
    ("objective-text", lambda d: d.update(objective="fast"), "objective"),
    ("objective-inf", lambda d: d.update(objective=float("inf")), "objective"),
    ("no-solver", lambda d: d.pop("solver"), "solver"),
    ("other-instance-name", lambda d: d.update(instance="another"), "instance"),
    ("other-instance-digest", lambda d: d.update(instance_digest="0123456789abcdef"), "digest"),
    ("robot-bogus", lambda d: d["schedule"][0].update(robot="r0"), "robot"),
]
for _name, _change, _mention in _SOLUTIONS:
    case(
        f"solution-{_name}",
        lambda w, n=_name, c=_change: ["check", str(w.instance), w.solution_with(f"s-{n}.json", c)],
        _mention,
    )
case(
    "check-bound-above-objective",
    lambda w: [
        "check",
        str(w.instance),
        w.solution_with("above.json", lambda d: d.update(bound=d["objective"] + 10)),
    ],
    "[bound]",
    rc=1,
)
case(
    "check-optimal-with-gap",
    lambda w: [
        "check",
        str(w.instance),
        w.solution_with("gap.json", lambda d: d.update(status="optimal", bound=d["objective"] - 5)),
    ],
    "[bound]",
    rc=1,
)
case(
    "check-relabelled-ea-violation",
    lambda w: [
        "check",
        str(w.instance),
        w.solution_with("relabel.json", _tamper_energy),
        "--energy",
        "aware",
    ],
    "energy",
    rc=1,
)


def _tamper_time(data: dict) -> None:
    """Make the first task of the first robot end too early."""
    task = next(e for r in data["schedule"] for e in r["events"] if e["kind"] == "task")
    task["end"] -= 5


case(
    "simulate-tampered-schedule",
    lambda w: ["simulate", str(w.instance), w.solution_with("tamp.json", _tamper_time)],
    "breaks",
)
case(
    "warm-start-other-instance",
    lambda w: [
        "solve",
        str(ROOT / "instances" / "small" / "r2-t4-s1.json"),
        "--solver",
        "greedy",
        "--warm-start",
        str(w.solution),
    ],
    "instance",
)
case(
    "simulate-other-instance",
    lambda w: [
        "simulate",
        str(ROOT / "instances" / "small" / "r2-t4-s1.json"),
        str(w.solution),
        "--trials",
        "1",
    ],
    "instance",
)


# ----------------------------------------------------------------------------- CLI flags
def _solve(*flags: str) -> Callable[[World], list[str]]:
    return lambda w: ["solve", str(w.instance), *flags]


_SOLVE_FLAGS = [
    (("--solver", "greedy", "--seed", "-1"), "--seed"),
    (("--solver", "greedy", "--time-limit", "-1"), "--time-limit"),
    (("--solver", "greedy", "--time-limit", "0"), "--time-limit"),
    (("--solver", "greedy", "--time-limit", "nan"), "--time-limit"),
    (("--solver", "greedy", "--time-limit", "inf"), "--time-limit"),
    (("--solver", "cpsat", "--workers", "0"), "--workers"),
    (("--solver", "cpsat", "--workers", "-2"), "--workers"),
    (("--solver", "cpsat", "--workers", "100000"), "--workers"),
    (("--solver", "apso", "--population", "1000000000"), "--population"),
    (("--solver", "apso", "--population", "0"), "--population"),
    (("--solver", "apso", "--population", "-5"), "--population"),
    (("--solver", "apso", "--iterations", "0"), "--iterations"),
    (("--solver", "apso", "--iterations", "-1"), "--iterations"),
    (
        (
            "--solver",
            "bogus",
        ),
        "--solver",
    ),
    (
        (
            "--solver",
            "milp:gurobi",
        ),
        "gurobi",
    ),
    (
        (
            "--solver",
            "milp:bogus",
        ),
        "bogus",
    ),
    (("--solver", "greedy", "--sequence", "bogus"), "--sequence"),
    (("--solver", "greedy", "--charging", "bogus"), "--charging"),
    (("--solver", "greedy", "--energy", "bogus"), "--energy"),
    (("--solver", "greedy", "--warm-start", "nowhere.json"), "--warm-start"),
    (("--solver", "greedy", "--seed", "abc"), "--seed"),
    (("--solver", "greedy", "--seed", "99999999999999999999"), "--seed"),
    (("--solver", "greedy", "--param", "safety_factor"), "--param"),
    (("--solver", "greedy", "--param", "safety_factor=abc"), "safety_factor"),
    (("--solver", "greedy", "--param", "safety_factor=nan"), "safety_factor"),
    (("--solver", "greedy", "--param", "population=10"), "population"),
    (("--solver", "brute", "--param", "wait_repair=maybe"), "wait_repair"),
    (("--solver", "cpsat", "--param", "symmetry=maybe"), "symmetry"),
    (("--solver", "cpsat", "--param", "num_workers=two"), "num_workers"),
    (("--solver", "cpsat", "--param", "num_workers=1e12"), "num_workers"),
    (("--solver", "cpsat", "--param", "search_branching=SIDEWAYS"), "search_branching"),
    (("--solver", "cpsat", "--param", "subsolvers=core"), "subsolvers"),
    (("--solver", "cpsat", "--param", "max_time=1"), "max_time"),
    (("--solver", "milp", "--param", "mip_rel_gap=-1"), "mip_rel_gap"),
    (("--solver", "lbbd", "--param", "warm_ig=-1"), "warm_ig"),
    (("--solver", "lbbd", "--param", "rush=perhaps"), "rush"),
    (("--solver", "ig", "--param", "temperature=nan"), "temperature"),
    (("--solver", "ig", "--param", "iterations=-1"), "iterations"),
    (("--solver", "ig", "--param", "ruin_min=9"), "ruin_min"),
    (("--solver", "apso", "--param", "v_max=0"), "v_max"),
    (("--solver", "pso", "--param", "form=sideways"), "form"),
    (("--solver", "ga", "--param", "elite=100"), "elite"),
    (("--solver", "ga", "--param", "mutation=inf"), "mutation"),
]
for _flags, _mention in _SOLVE_FLAGS:
    case(f"solve{'_'.join(_flags)}", _solve(*_flags), _mention)
case(
    "solve-output-directory",
    lambda w: ["solve", str(w.instance), "--solver", "greedy", "-o", str(w.path("adir.json"))],
    "adir.json",
)

_SIM_FLAGS = [
    (("--trials", "0"), "--trials"),
    (("--trials", "-3"), "--trials"),
    (("--trials", "1000000000"), "--trials"),
    (("--noise", "bogus"), "--noise"),
    (("--seed", "-1"), "--seed"),
]
for _flags, _mention in _SIM_FLAGS:
    case(
        f"simulate{'_'.join(_flags)}",
        lambda w, f=_flags: ["simulate", str(w.instance), str(w.solution), *f],
        _mention,
    )

for _ext in ("m.xyz", "adir.json", "noext"):
    case(
        f"gantt-output-{_ext}",
        lambda w, e=_ext: ["gantt", str(w.instance), str(w.solution), "-o", str(w.path(e))],
        _ext,
    )
    case(
        f"show-output-{_ext}",
        lambda w, e=_ext: ["show", str(w.instance), "-o", str(w.path(e))],
        _ext,
    )

case(
    "check-bad-energy-flag",
    lambda w: ["check", str(w.instance), str(w.solution), "--energy", "x"],
    "--energy",
)


# ----------------------------------------------------------------------------- generator knobs
def _gen(*flags: str, preset: str = "random") -> Callable[[World], list[str]]:
    return lambda w: ["generate", "--preset", preset, "-o", str(w.path("gen.json")), *flags]


_KNOBS = [
    (("--capacity", "0"), "--capacity"),
    (("--capacity", "-1"), "--capacity"),
    (("--battery-wh", "0"), "--battery-wh"),
    (("--battery-wh", "-20"), "--battery-wh"),
    (("--battery-wh", "nan"), "--battery-wh"),
    (("--battery-wh", "1e30"), "--battery-wh"),
    (("--full-charge-s", "0"), "--full-charge-s"),
    (("--full-charge-s", "inf"), "--full-charge-s"),
    (("--deadline-slack", "-1"), "--deadline-slack"),
    (("--deadline-slack", "0"), "--deadline-slack"),
    (("--deadline-slack", "nan"), "--deadline-slack"),
    (("--deadline-scale", "nan"), "--deadline-scale"),
    (("--deadline-scale", "-2"), "--deadline-scale"),
    (("--deadline-scale", "inf"), "--deadline-scale"),
    (("--harvest-scale", "-1"), "--harvest-scale"),
    (("--harvest-scale", "nan"), "--harvest-scale"),
    (("--payload-min", "-1"), "--payload-min"),
    (("--payload-max", "nan"), "--payload-max"),
    (("--payload-min", "5", "--payload-max", "1"), "--payload-min"),
    (("--charge-min", "-0.5"), "--charge-min"),
    (("--charge-max", "2"), "--charge-max"),
    (("--charge-min", "0.9", "--charge-max", "0.1"), "--charge-min"),
    (("--robots", "0"), "--robots"),
    (("--robots", "-4"), "--robots"),
    (("--tasks", "0"), "--tasks"),
    (("--tasks", "200000"), "--tasks"),
    (("--orders", "0"), "--orders"),
    (("--orders", "50"), "--orders"),
    (("--chargers", "0"), "--chargers"),
    (("--chargers", "99"), "--chargers"),
    (("--seed", "-1"), "--seed"),
    (("--name", "a/b"), "--name"),
    (("--name", ""), "--name"),
    (("--preset", "bogus"), "--preset"),
]
for _flags, _mention in _KNOBS:
    case(f"generate{'_'.join(_flags)}", _gen(*_flags), _mention)
case(
    "generate-output-directory",
    lambda w: ["generate", "--preset", "random", "-o", str(w.path("adir.json"))],
    "adir.json",
)
case(
    "generate-lone-surrogate-name",
    lambda w: ["generate", "--preset", "random", "-o", str(w.path("g.json")), "--name", "x\udcff"],
    "--name",
)
case("generate-paper-b-tasks", _gen("--tasks", "10", preset="paper-b"), "--tasks")
case("generate-paper-a-too-many", _gen("--tasks", "100000", preset="paper-a"), "--tasks")
case("generate-paper-c-one-robot", _gen("--robots", "1", preset="paper-c"), "--robots")
case(
    "generate-paper-c-capacity-of-the-fleet",
    _gen("--robots", "4", "--capacity", "4", preset="paper-c"),
    "--capacity",
)
case("generate-paper-c-charge-range", _gen("--charge-min", "0.5", preset="paper-c"), "--charge-min")

# ----------------------------------------------------------------------------- navigation / swarm
_NAV_RUN = [
    (("--episodes", "-5"), "--episodes"),
    (("--timesteps", "-1"), "--timesteps"),
    (("--exact", "bogus"), "--exact"),
    (("--method", "bogus"), "--method"),
    (("--scenario", "bogus"), "bogus"),
    (("--seed", "-1"), "--seed"),
    (("--episodes", "10000000000"), "--episodes"),
]
for _flags, _mention in _NAV_RUN:
    case(
        f"navigate-run{'_'.join(_flags)}",
        lambda w, f=_flags: ["navigate", "run", *f, "-o", str(w.path("nav"))],
        _mention,
    )
case("navigate-show-start", lambda w: ["navigate", "show", "--start", "99"], "--start")
case("navigate-show-start-negative", lambda w: ["navigate", "show", "--start", "-1"], "--start")
case("navigate-show-scenario", lambda w: ["navigate", "show", "--scenario", "nope"], "nope")
case(
    "navigate-show-output",
    lambda w: ["navigate", "show", "-o", str(w.path("m.xyz"))],
    "m.xyz",
)
case(
    "navigate-show-store",
    lambda w: ["navigate", "show", "--store", str(w.path("plain.txt"))],
    "plain.txt",
)

_SWARM_GEN = [
    (("--devices", "0"), "--devices"),
    (("--devices", "-1"), "--devices"),
    (("--devices", "10000000"), "--devices"),
    (("--slots", "0"), "--slots"),
    (("--subtasks", "0"), "--subtasks"),
    (("--coupling", "2"), "--coupling"),
    (("--coupling", "nan"), "--coupling"),
    (("--harvest", "-1"), "--harvest"),
    (("--forecast-error", "-1"), "--forecast-error"),
    (("--profile", "bogus"), "--profile"),
    (("--radius", "-1"), "--radius"),
    (("--seed", "-1"), "--seed"),
]
for _flags, _mention in _SWARM_GEN:
    case(
        f"swarm-generate{'_'.join(_flags)}",
        lambda w, f=_flags: ["swarm", "generate", "-o", str(w.path("sw.json")), *f],
        _mention,
    )


def _swarm_instance(w: World) -> str:
    p = w.path("swarm-ok.json")
    if not p.exists():
        from formulation.distributed.generator import generate
        from formulation.distributed.schema import save_instance

        save_instance(generate(3, 8, 2, 0.5, 1.0, 0.0, 0, "solar", 0.6), p)
    return str(p)


_SWARM_SOLVE = [
    (("--method", "bogus"), "--method"),
    (("--rule", "bogus"), "--rule"),
    (("--solver", "bogus"), "--solver"),
    (("--time-limit", "-1"), "--time-limit"),
    (("--max-rounds", "0"), "--max-rounds"),
    (("--period", "0"), "--period"),
    (("--p", "2"), "--p"),
    (("--noise", "-0.5"), "--noise"),
    (("--delay", "-1"), "--delay"),
    (("--seed", "-1"), "--seed"),
]
for _flags, _mention in _SWARM_SOLVE:
    case(
        f"swarm-solve{'_'.join(_flags)}",
        lambda w, f=_flags: ["swarm", "solve", _swarm_instance(w), *f],
        _mention,
    )


# ----------------------------------------------------------------------------- configs
_BENCH = """
name = "{name}"
seed = 1
runs = 1
[reference]
solver = "none"
[[instances]]
synthetic = {{ robots = 2, tasks = 4 }}
seeds = [1]
[[algorithms]]
solver = "{solver}"
params = {params}
{extra}
"""


def _bench(
    name: str = "b", solver: str = "greedy", params: str = "{}", extra: str = "", head: str = ""
) -> Callable[[World], list[str]]:
    def argv(w: World) -> list[str]:
        text = head + _BENCH.format(name=name, solver=solver, params=params, extra=extra)
        file = w.write(f"bench-{abs(hash(text))}.toml", text)
        return ["bench", file, "--workers", "1", "--quiet", "-o", str(w.path("bo") / "s.sqlite")]

    return argv


_CONFIGS = [
    ("unknown-solver", _bench(solver="bogus"), "algorithms[0].solver"),
    ("unavailable-backend", _bench(solver="milp:gurobi"), "gurobi"),
    ("misspelled-param", _bench(solver="apso", params="{ populaton = 10 }"), "populaton"),
    ("param-wrong-type", _bench(solver="apso", params='{ population = "many" }'), "population"),
    ("param-too-small", _bench(solver="apso", params="{ population = 1 }"), "population"),
    ("param-too-large", _bench(solver="apso", params="{ population = 1000000000 }"), "population"),
    ("greedy-param", _bench(solver="greedy", params="{ population = 10 }"), "population"),
    ("cpsat-param", _bench(solver="cpsat", params="{ max_time = 1 }"), "max_time"),
    ("cpsat-param-type", _bench(solver="cpsat", params='{ num_workers = "two" }'), "num_workers"),
    ("cpsat-param-list", _bench(solver="cpsat", params='{ subsolvers = ["core"] }'), "subsolvers"),
    ("ig-param-nan", _bench(solver="ig", params="{ temperature = nan }"), "temperature"),
    ("ga-param-range", _bench(solver="ga", params="{ mutation = 1.5 }"), "mutation"),
    ("empty-grid", _bench(solver="apso", extra="grid = { population = [] }"), "grid"),
    ("grid-unknown", _bench(solver="apso", extra="grid = { popul = [1, 2] }"), "popul"),
    ("name-escapes", _bench(name="../../escaped"), "name"),
    ("name-slash", _bench(name="a/b"), "name"),
    ("name-backslash", _bench(name="a\\\\b"), "name"),
    ("name-empty", _bench(name=""), "name"),
    ("name-dotdot", _bench(name=".."), "name"),
    ("unknown-key", _bench(head="colour = 1\n"), "colour"),
    ("runs-negative", _bench(extra="runs = -1"), "runs"),
    ("variant-bogus", _bench(extra='variants = ["XX"]'), "variants"),
    ("time-limit-negative", _bench(extra="time_limit = -1"), "time_limit"),
    ("time-limit-nan", _bench(extra="time_limit = nan"), "time_limit"),
    ("time-limit-inf", _bench(extra="time_limit = inf"), "time_limit"),
]
for _name, _argv, _mention in _CONFIGS:
    case(f"bench-{_name}", _argv, _mention)


def _bench_text(w: World, name: str, text: str) -> str:
    return w.write(name, text)


_BENCH_RAW = [
    ("no-instances", 'name = "x"\n[[algorithms]]\nsolver = "greedy"\n', "instances"),
    (
        "reference-bogus",
        _BENCH.format(name="r", solver="greedy", params="{}", extra="").replace(
            'solver = "none"', 'solver = "bogus"'
        ),
        "reference.solver",
    ),
    (
        "reference-param",
        _BENCH.format(name="r", solver="greedy", params="{}", extra="").replace(
            'solver = "none"', 'solver = "cpsat"\nparams = { nope = 1 }'
        ),
        "nope",
    ),
    (
        "preset-bogus",
        'name = "p"\n[[instances]]\npreset = "bogus"\n[[algorithms]]\nsolver = "greedy"\n',
        "preset",
    ),
    (
        "preset-knob-bogus",
        'name = "p"\n[[instances]]\npreset = "random"\nknobs = { colour = 1 }\n[[algorithms]]\nsolver = "greedy"\n',
        "colour",
    ),
    (
        "preset-knob-zero",
        'name = "p"\n[[instances]]\npreset = "random"\nknobs = { capacity = 0 }\n[[algorithms]]\nsolver = "greedy"\n',
        "capacity",
    ),
    (
        "preset-too-large",
        'name = "p"\n[[instances]]\npreset = "random"\ntasks = 200000\n[[algorithms]]\nsolver = "greedy"\n',
        "tasks",
    ),
    (
        "files-missing",
        'name = "p"\n[[instances]]\nfiles = "nowhere/*.json"\n[[algorithms]]\nsolver = "greedy"\n',
        "files",
    ),
]
for _name, _text, _mention in _BENCH_RAW:
    case(
        f"bench-{_name}",
        lambda w, n=_name, t=_text: [
            "bench",
            w.write(f"raw-{n}.toml", t),
            "--workers",
            "1",
            "--quiet",
            "-o",
            str(w.path("bo2") / "s.sqlite"),
        ],
        _mention,
    )
case(
    "bench-workers-zero",
    lambda w: ["bench", str(ROOT / "tests/data/bench-tiny.toml"), "--workers", "0"],
    "--workers",
)
case(
    "bench-workers-negative",
    lambda w: ["bench", str(ROOT / "tests/data/bench-tiny.toml"), "--workers", "-1"],
    "--workers",
)
case(
    "bench-store-not-sqlite",
    lambda w: [
        "bench",
        str(ROOT / "tests/data/bench-tiny.toml"),
        "--workers",
        "1",
        "--quiet",
        "-o",
        str(w.path("plain.txt")),
    ],
    "plain.txt",
    untouched="plain.txt",
)
case(
    "bench-store-directory",
    lambda w: [
        "bench",
        str(ROOT / "tests/data/bench-tiny.toml"),
        "--workers",
        "1",
        "--quiet",
        "-o",
        str(w.path("adir.json")),
    ],
    "adir.json",
)

_SWARM_CFG = [
    ("unknown-key", "colour = 1\n[instances]\nseeds = [1]\n", "colour"),
    ("unknown-nested", "[instances]\nseeds = [1]\ncolor = 2\n", "color"),
    ("no-seeds", "[instances]\nseeds = []\n", "seeds"),
    ("bad-method", 'methods = [["bogus", "mgm"]]\n[instances]\nseeds = [1]\n', "bogus"),
    ("bad-rule", 'methods = [["full", "xyz"]]\n[instances]\nseeds = [1]\n', "xyz"),
    ("bad-algorithm-key", "[instances]\nseeds = [1]\n[algorithm]\nmax_round = 3\n", "max_round"),
    ("bad-solver", '[instances]\nseeds = [1]\n[centralised]\nsolver = "gurobi"\n', "solver"),
    ("negative-time", "[instances]\nseeds = [1]\n[centralised]\ntime_limit = -1\n", "time_limit"),
    ("name-escapes", 'name = "../x"\n[instances]\nseeds = [1]\n', "name"),
    ("devices-zero", "[instances]\nseeds = [1]\ndevices = 0\n", "devices"),
    ("seed-negative", "[instances]\nseeds = [-1]\n", "seeds"),
]
for _name, _text, _mention in _SWARM_CFG:
    case(
        f"swarm-config-{_name}",
        lambda w, n=_name, t=_text: [
            "swarm",
            "compare",
            w.write(f"swarm-{n}.toml", t),
            "-o",
            str(w.path(f"swo-{n}")),
        ],
        _mention,
    )
case(
    "swarm-compare-workers-zero",
    lambda w: [
        "swarm",
        "compare",
        str(ROOT / "tests/data/swarm-kill.toml"),
        "-o",
        str(w.path("swo")),
        "--workers",
        "0",
    ],
    "--workers",
)

_NAV_CFG = [
    ("unknown-key", "[study]\ncolour = 1\n", "colour"),
    ("unknown-table", "[studdy]\nscenarios = []\n", "studdy"),
    ("bad-scenario", '[study]\nscenarios = ["nope"]\n', "nope"),
    ("bad-method", '[study]\nmethods = ["nope"]\n', "nope"),
    ("episodes-negative", "[study]\nepisodes = -5\n", "episodes"),
    ("workers-zero", "[study]\nworkers = 0\n", "workers"),
    ("seed-negative", "[study]\nseed = -1\n", "seed"),
    ("eh-text", '[study]\neh = ["yes"]\n', "eh"),
]
for _name, _text, _mention in _NAV_CFG:
    case(
        f"navigation-config-{_name}",
        lambda w, n=_name, t=_text: [
            "navigate",
            "study",
            w.write(f"nav-{n}.toml", t),
            "-o",
            str(w.path(f"nvo-{n}")),
        ],
        _mention,
    )
case(
    "navigate-study-workers-negative",
    lambda w: [
        "navigate",
        "study",
        str(ROOT / "tests/data/navigation-kill.toml"),
        "-o",
        str(w.path("nvo")),
        "--workers",
        "-1",
    ],
    "--workers",
)


# ----------------------------------------------------------------------------- stores
def _foreign_sqlite(w: World) -> str:
    p = w.path("foreign.sqlite")
    if not p.exists():
        with sqlite3.connect(p) as conn:
            conn.execute("CREATE TABLE t (a INTEGER)")
            conn.execute("INSERT INTO t VALUES (1)")
    return str(p)


def _study_store(w: World) -> str:
    """A store of the swarm study kind (not a benchmark store)."""
    p = w.path("study.sqlite")
    if not p.exists():
        from easdst.bench.engine import StudyStore

        StudyStore.create(p, "abc", {"study": "swarm"}).close()
    return str(p)


case(
    "report-foreign-sqlite",
    lambda w: ["report", _foreign_sqlite(w), "-o", str(w.path("rep1"))],
    "foreign.sqlite",
    untouched="foreign.sqlite",
)
case(
    "report-text-file",
    lambda w: ["report", str(w.path("plain.txt")), "-o", str(w.path("rep2"))],
    "plain.txt",
    untouched="plain.txt",
)
case(
    "report-study-store",
    lambda w: ["report", _study_store(w), "-o", str(w.path("rep3"))],
    "study.sqlite",
)
case(
    "report-output-is-file",
    lambda w: ["report", _foreign_sqlite(w), "-o", str(w.path("plain.txt"))],
    "sqlite",
)
case(
    "navigate-show-foreign-store",
    lambda w: ["navigate", "show", "--store", _foreign_sqlite(w)],
    "foreign.sqlite",
    untouched="foreign.sqlite",
)


def test_the_table_holds_at_least_150_distinct_bad_inputs() -> None:
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids)), sorted({i for i in ids if ids.count(i) > 1})
    assert len(CASES) >= 150


@pytest.mark.parametrize("bad", CASES, ids=[c.id for c in CASES])
def test_bad_input_ends_with_one_line_naming_the_culprit(bad: Case, world: World) -> None:
    argv = bad.argv(world)
    before = None
    if bad.untouched:
        before = world.path(bad.untouched).read_bytes()
    rc, _out, err = run_cli(argv, world.root)
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == bad.rc, f"exit {rc}, stderr: {err[-1500:]}"
    mention = bad.mention(world) if callable(bad.mention) else bad.mention
    if bad.rc == 2:
        assert len(lines) == 1, f"stderr has {len(lines)} lines: {err[-1500:]}"
        assert lines[0].startswith("error: "), lines[0]
        assert mention.lower() in lines[0].lower(), lines[0]
    else:
        assert mention.lower() in (err + _out).lower()
    if before is not None:
        assert world.path(bad.untouched).read_bytes() == before, f"{bad.untouched} was changed"
    for leftover in ("-wal", "-shm"):
        if bad.untouched:
            assert not Path(str(world.path(bad.untouched)) + leftover).exists()
    assert not (world.root / "results").exists(), "a default output folder appeared"
