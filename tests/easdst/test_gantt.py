"""Gantt chart: one lane per robot, charge/wait bars, deadlines, battery traces."""

from __future__ import annotations

from easdst.compiled import synthetic
from easdst.plots.gantt import battery_trace, plot_gantt
from easdst.solvers import solve


def test_gantt_draws_every_event_and_a_battery_trace_per_robot(tmp_path):
    ci = synthetic(2, robots=3, tasks=10, orders=3, chargers=1, capacity=1, deadline_slack=30)
    result = solve(ci, "greedy")
    fig = plot_gantt(result.schedule, ci)
    lanes, battery = fig.axes
    n_events = sum(len(rs.events) for rs in result.schedule.robots)
    assert len(lanes.patches) == n_events
    assert len(lanes.lines) == ci.n_orders  # one deadline line per order
    assert len(battery.lines) == ci.n_robots
    path = tmp_path / "g.png"
    plot_gantt(result.schedule, ci, path)
    assert path.stat().st_size > 1000


def test_battery_trace_follows_the_events():
    ci = synthetic(2, robots=2, tasks=6, deadline_slack=30)
    result = solve(ci, "greedy")
    times, level = battery_trace(result.schedule, ci, 0)
    events = result.schedule.robots[0].events
    assert len(times) == 1 + 2 * len(events)
    assert level[-1] == 100.0 * events[-1].energy_after / ci.e_max[0]
    assert times == sorted(times)
