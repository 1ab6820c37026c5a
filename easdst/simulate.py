"""Execution simulator: replay a plan deterministically or as a Monte Carlo (``easdst simulate``).

SPEC sections 5, 8 (Table 1, the KPI of > 95 % successful executions). A plain discrete-event
loop, not SimPy: the plan already fixes every robot's order of work, so the only interaction
between robots is the charger, and a short loop shows exactly which rule decides who charges
when. (SimPy's FIFO resource would reorder the charger queue against the plan.)

**How a plan is replayed**

* An **energy-aware** plan (``variant.energy == "aware"``) is replayed *as planned*
  (:func:`replay_plan`): the robots do the plan's travel legs, tasks and charges in the plan's
  order. Each charger slot serves the charges the plan put in it, in the plan's order (slots are
  recovered from the planned intervals by interval partitioning), so a charge starts when the
  robot has arrived and the previous charge of its slot has really ended; planned waits stretch
  or shrink to whatever that takes. A charge refills to the planned level (E_max with
  ``charging=full``) at the charger's rate. A wait that names no charger (a plan may delay a task,
  e.g. for the order sequence) lasts until its planned end, or not at all if the robot is late.
* An **energy-unaware** plan is executed with the source's reactive rule
  (:func:`easdst.decoder.execute.run_reactive`): below 10 % of E_max before a task, charge to
  full at the nearest charger.
* A robot whose battery falls below 0 is **depleted**: it stops, its remaining tasks fail.

With ``noise=none`` the replay reproduces the plan exactly (EA: event for event; EU: the same
result as :func:`easdst.decoder.execute_eu`); the tests check it.

**Noise** (``noise=paper``, :class:`Noise`), drawn per trial from one seeded generator:

* static power ``P_s ~ Normal(6.357 W, 0.343 W)`` (Eq 25), drawn afresh for every leg and task
  (the source gives it as the spread of the measured power, not as a per-robot calibration
  bias; ``Noise(static_power_per_robot=True)`` draws it once per robot and trial instead, a
  systematic error that accumulates between charges); the planned energies used the mean, so
  the leg's or task's energy is scaled by ``P_s / 6.357`` (the compiled energy is not split into
  static and actuation parts, so the whole of it is scaled);
* actuation power error: each leg's and task's energy times ``1 + eps``,
  ``eps ~ Normal(0, s)`` with ``s = 0.057 * sqrt(pi / 2)`` so that ``E|eps| = 5.7 %`` (the MAPE
  of the source's actuation model, Fig 8);
* congestion: each leg (and each task's loaded drive) takes an extra
  ``Exponential(mean = congestion * time)`` with ``congestion = 0.05`` (our choice: the source
  blames moving obstacles and ROS delays for its errors but gives no figure); energy and harvest
  grow in proportion to the longer duration (the robot keeps running while it waits its turn).

**Report** (:class:`SimulationReport`, in the form of the source's Table 1): success rate (all
tasks done and no depletion), trials with a deadline miss, depletions, and the prediction error
of completion time (``|real end - planned end| / planned end`` per task) and of energy
(``|real drain - planned drain| / planned drain`` per task, drain = energy before - after), as
mean and standard deviation over trials, per robot and over all robots (the column the source
reports for a plan with that many robots).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from easdst import constants as K
from easdst.compiled import CompiledInstance
from easdst.decoder.execute import (
    Actuals,
    Executed,
    _until_depleted,
    run_reactive,
    summarise,
    travel_event,
)
from easdst.errors import EasdstError
from easdst.result import Event, Result, RobotSchedule, Schedule, Variant

STATIC_POWER_MEAN_W = K.STATIC_POWER_W  # the planning value (Eq 25), one place: constants.py
STATIC_POWER_SD_W = K.STATIC_POWER_SD_W
ACTUATION_MAPE = 0.057
CONGESTION = 0.05


@dataclass(frozen=True)
class Noise:
    """Execution noise (see the module docstring); all zero means deterministic replay."""

    static_power_mean_w: float = STATIC_POWER_MEAN_W
    static_power_sd_w: float = STATIC_POWER_SD_W
    actuation_mape: float = ACTUATION_MAPE
    congestion: float = CONGESTION
    static_power_per_robot: bool = False

    @classmethod
    def named(cls, name: str) -> Noise | None:
        """``paper`` (the defaults) or ``none`` (deterministic: returns None)."""
        if name == "none":
            return None
        if name == "paper":
            return cls()
        raise EasdstError(f"unknown noise {name!r}", field="--noise", fix="use paper or none")


class NoisyActuals(Actuals):
    """Legs and tasks with sampled static power, actuation error and congestion delay."""

    def __init__(self, compiled: CompiledInstance, noise: Noise, rng: np.random.Generator):
        super().__init__(compiled)
        self.noise = noise
        self.rng = rng
        self.robot_ratio = self._power_ratio(compiled.n_robots)
        self.sigma = noise.actuation_mape * math.sqrt(math.pi / 2)

    def _power_ratio(self, size: int) -> np.ndarray:
        noise = self.noise
        static = self.rng.normal(noise.static_power_mean_w, noise.static_power_sd_w, size)
        return np.maximum(static, 0.0) / noise.static_power_mean_w

    def _perturb(self, robot: int, duration: int, spent: int, gained: int) -> tuple[int, int, int]:
        noise = self.noise
        if noise.static_power_per_robot:
            ratio = float(self.robot_ratio[robot])
        else:
            ratio = float(self._power_ratio(1)[0])
        delay = self.rng.exponential(noise.congestion * duration) if duration > 0 else 0.0
        stretch = (duration + delay) / duration if duration > 0 else 1.0
        actuation = max(0.0, 1.0 + self.rng.normal(0.0, self.sigma))
        real_spent = spent * ratio * actuation * stretch
        return (
            int(round(duration + delay)),
            int(round(real_spent)),
            int(round(gained * stretch)),
        )

    def travel(self, robot: int, a: int, b: int) -> tuple[int, int, int]:
        return self._perturb(robot, *super().travel(robot, a, b))

    def task(self, robot: int, o: int) -> tuple[int, int, int]:
        return self._perturb(robot, *super().task(robot, o))


# --------------------------------------------------------------------------- EA replay
def _charge_slots(plan: Schedule, compiled: CompiledInstance) -> dict[tuple[int, int], int]:
    """Slot of each planned charge (robot, event index), by interval partitioning per charger."""
    slot_of: dict[tuple[int, int], int] = {}
    by_charger: dict[int, list[tuple[int, int, int, int]]] = {}
    for rs in plan.robots:
        for i, ev in enumerate(rs.events):
            if ev.kind == "charge" and ev.end > ev.start:
                by_charger.setdefault(int(ev.charger), []).append((ev.start, ev.end, rs.robot, i))  # type: ignore[arg-type]
    for c, charges in by_charger.items():
        ends = [0] * int(compiled.capacity[c])
        for start, end, robot, i in sorted(charges):
            slot = next((k for k, e in enumerate(ends) if e <= start), None)
            if slot is None:
                raise EasdstError(
                    f"the plan charges more than {len(ends)} robots at charger {c} at {start} ds",
                    field="schedule",
                    fix="run `easdst check` on the solution",
                )
            ends[slot] = end
            slot_of[(robot, i)] = slot
    return slot_of


def replay_plan(
    compiled: CompiledInstance, plan: Schedule, actuals: Actuals | None = None
) -> Executed:
    """Replay an energy-aware plan as planned (module docstring); deterministic by default."""
    actuals = actuals or Actuals(compiled)
    slot_of = _charge_slots(plan, compiled)
    order = sorted((ev.start, rs.robot, i) for rs in plan.robots for i, ev in enumerate(rs.events))
    planned = {rs.robot: rs.events for rs in plan.robots}
    state = {
        r: (int(compiled.start_node[r]), 0, int(compiled.e0[r])) for r in range(compiled.n_robots)
    }
    done: dict[int, list[Event]] = {r: [] for r in range(compiled.n_robots)}
    slot_free: dict[tuple[int, int], int] = {}
    failed: list[int] = []
    for _, r, i in order:
        if r in failed:
            continue
        ev = planned[r][i]
        node, time, energy = state[r]
        if ev.kind == "wait":
            if ev.charger is not None or ev.end <= time:
                continue  # a wait for a charger slot: replaced by the wait the slot imposes
            step = [Event("wait", time, ev.end, energy, energy, node, node)]
        elif ev.kind == "travel":
            step = travel_event(actuals, r, int(ev.from_node), int(ev.to_node), time, energy)  # type: ignore[arg-type]
        elif ev.kind == "task":
            o = int(ev.task)  # type: ignore[arg-type]
            duration, spent, gained = actuals.task(r, o)
            pick, drop = int(compiled.pick_node[o]), int(compiled.drop_node[o])
            step = [
                Event("task", time, time + duration, energy, energy - spent + gained, pick, drop, o)
            ]
        else:
            step = _replay_charge(compiled, ev, r, i, time, energy, slot_of, slot_free)
        ok = _until_depleted(step)
        done[r].extend(ok)
        if ok:
            last = ok[-1]
            state[r] = (
                int(last.to_node) if last.to_node is not None else node,
                last.end,
                last.energy_after,
            )
        if len(ok) < len(step):
            failed.append(r)
    schedule = Schedule([RobotSchedule(r, done[r]) for r in range(compiled.n_robots)])
    return summarise(
        compiled, schedule, failed, sum(e.kind == "charge" for r in done for e in done[r])
    )


def _replay_charge(
    compiled: CompiledInstance,
    ev: Event,
    r: int,
    i: int,
    time: int,
    energy: int,
    slot_of: dict[tuple[int, int], int],
    slot_free: dict[tuple[int, int], int],
) -> list[Event]:
    """Wait for the planned slot to be really free, then charge to the planned level."""
    c = int(ev.charger)  # type: ignore[arg-type]
    at = int(compiled.charger_node[c])
    key = (c, slot_of.get((r, i), -1))
    begin = max(time, slot_free.get(key, 0)) if key[1] >= 0 else time
    step: list[Event] = []
    if begin > time:
        step.append(Event("wait", time, begin, energy, energy, at, at, None, c))
    target = min(max(ev.energy_after, energy), int(compiled.e_max[r]))
    end = begin + compiled.charge_time(c, target - energy)
    step.append(Event("charge", begin, end, energy, target, at, at, None, c))
    if key[1] >= 0:
        slot_free[key] = end
    return step


# --------------------------------------------------------------------------- Monte Carlo
def execute(
    compiled: CompiledInstance,
    plan: Schedule,
    variant: Variant,
    noise: Noise | None = None,
    rng: np.random.Generator | None = None,
) -> Executed:
    """One execution of ``plan``: as planned (EA) or with the reactive rule (EU)."""
    actuals: Actuals
    if noise is None:
        actuals = Actuals(compiled)
    else:
        actuals = NoisyActuals(compiled, noise, rng or np.random.default_rng(0))
    if variant.aware:
        return replay_plan(compiled, plan, actuals)
    sequences = [[] for _ in range(compiled.n_robots)]  # type: list[list[int]]
    for rs in plan.robots:
        sequences[rs.robot] = rs.tasks()
    return run_reactive(compiled, sequences, actuals)


@dataclass
class SimulationReport:
    """Monte Carlo outcome of a plan (module docstring; the form of the source's Table 1)."""

    trials: int
    successes: int
    deadline_miss_trials: int
    depletions: int
    time_error: dict[str, tuple[float, float]] = field(default_factory=dict)
    energy_error: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def success_rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0

    def table(self) -> list[tuple[str, list[str]]]:
        """Rows of Table 1: label, then one cell per column of :attr:`columns`."""
        rows = []
        for label, data in (
            ("Task completion time", self.time_error),
            ("Task energy", self.energy_error),
        ):
            rows.append((f"{label} average error (%)", [f"{data[c][0]:.2f}" for c in self.columns]))
            rows.append(
                (f"{label} standard deviation (%)", [f"{data[c][1]:.2f}" for c in self.columns])
            )
        return rows

    @property
    def columns(self) -> list[str]:
        """Per-robot columns in robot order, then the all-robots column."""
        return sorted(self.time_error, key=lambda c: (not c.startswith("robot"), len(c), c))


def simulate(
    compiled: CompiledInstance,
    result: Result,
    trials: int = 100,
    noise: Noise | None = None,
    seed: int = 0,
) -> SimulationReport:
    """Execute ``result``'s plan ``trials`` times and compare with the plan."""
    if result.schedule is None:
        raise EasdstError("the solution has no schedule to simulate", field="schedule")
    if trials < 1:
        raise EasdstError(
            "need at least one trial", field="--trials", fix="pass --trials 1 or more"
        )
    plan = result.schedule
    planned = _task_table(plan)
    rng = np.random.default_rng(seed)
    per_trial_time: dict[str, list[float]] = {}
    per_trial_energy: dict[str, list[float]] = {}
    successes = misses = depletions = 0
    for _ in range(trials):
        run = execute(compiled, plan, result.variant, noise, rng)
        successes += int(run.completed and run.failures == 0)
        misses += int(run.deadline_misses > 0)
        depletions += run.failures
        real = _task_table(run.schedule)
        for column, (t_err, e_err) in _errors(planned, real, compiled.n_robots).items():
            per_trial_time.setdefault(column, []).append(t_err)
            per_trial_energy.setdefault(column, []).append(e_err)
    return SimulationReport(
        trials=trials,
        successes=successes,
        deadline_miss_trials=misses,
        depletions=depletions,
        time_error={c: _mean_sd(v) for c, v in per_trial_time.items()},
        energy_error={c: _mean_sd(v) for c, v in per_trial_energy.items()},
    )


def _task_table(schedule: Schedule) -> dict[int, tuple[int, int, int]]:
    """Task -> (robot, end, energy drained)."""
    return {
        int(e.task): (rs.robot, e.end, e.energy_before - e.energy_after)  # type: ignore[arg-type]
        for rs in schedule.robots
        for e in rs.events
        if e.kind == "task"
    }


def _errors(
    planned: dict[int, tuple[int, int, int]],
    real: dict[int, tuple[int, int, int]],
    n_robots: int,
) -> dict[str, tuple[float, float]]:
    """Mean relative error (%) of completion time and energy, per robot and over all tasks."""
    groups: dict[str, tuple[list[float], list[float]]] = {
        f"robot {r}": ([], []) for r in range(n_robots)
    }
    for o, (r, end, drain) in sorted(planned.items()):
        if o not in real:
            continue
        _, real_end, real_drain = real[o]
        t_err = 100.0 * abs(real_end - end) / end if end else 0.0
        e_err = 100.0 * abs(real_drain - drain) / drain if drain else 0.0
        for key in (f"robot {r}", all_column(n_robots)):
            groups.setdefault(key, ([], []))[0].append(t_err)
            groups[key][1].append(e_err)
    return {k: (float(np.mean(t)), float(np.mean(e))) for k, (t, e) in groups.items() if t}


def all_column(n_robots: int) -> str:
    """Name of the all-robots column (the source's Table 1 column for a plan this size)."""
    return f"{n_robots} robot" + ("s" if n_robots != 1 else "")


def _mean_sd(values: list[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0
