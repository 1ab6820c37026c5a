"""Gantt chart of a schedule, like the source's Fig 13 (SPEC section 10, ``easdst gantt``).

Top panel: one lane per robot; task bars coloured by order (labelled with the task id),
charging bars (white with green hatching, unlike any order colour), waiting bars (grey), empty
travel (thin light bars); a dashed vertical line at each order's deadline in the order's colour.
Bottom panel: each robot's battery level in % of E_max over time, linear within travel, task and
charge events, flat while waiting. Times are shown in seconds (the schedule is in ds).
"""

from __future__ import annotations

import os
from typing import Any

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from easdst.compiled import CompiledInstance
from easdst.result import Schedule

CHARGE_COLOUR = "#ffffff"
WAIT_COLOUR = "#b0b0b0"
TRAVEL_COLOUR = "#dcdcdc"


def order_colour(order: int) -> Any:
    """Colour of an order (tab10, cycling)."""
    return plt.get_cmap("tab10")(order % 10)


def battery_trace(
    schedule: Schedule, compiled: CompiledInstance, robot: int
) -> tuple[list[float], list[float]]:
    """Times (s) and battery (% of E_max) at every event boundary of one robot."""
    e_max = float(compiled.e_max[robot])
    times = [0.0]
    level = [100.0 * float(compiled.e0[robot]) / e_max]
    for rs in schedule.robots:
        if rs.robot != robot:
            continue
        for ev in rs.events:
            times += [ev.start / 10, ev.end / 10]
            level += [100.0 * ev.energy_before / e_max, 100.0 * ev.energy_after / e_max]
    return times, level


def plot_gantt(
    schedule: Schedule,
    compiled: CompiledInstance,
    path: str | os.PathLike[str] | None = None,
    title: str | None = None,
) -> Any:
    """Draw the Gantt chart and battery traces; save to ``path`` (PNG, SVG, PDF) if given.

    Parameters
    ----------
    schedule
        The events to draw.
    compiled
        The instance (orders, deadlines, E_max).
    path
        Where to save the figure (the figure is closed after saving); None: just return it.
    title
        Text put before the instance name and makespan in the title (e.g. solver and variant).

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = compiled.n_robots
    fig, (ax, bx) = plt.subplots(
        2,
        1,
        figsize=(12, 2.0 + 0.6 * n + 3),
        sharex=True,
        gridspec_kw={"height_ratios": [max(n, 1), 3]},
    )
    for rs in schedule.robots:
        _draw_lane(ax, rs.robot, rs.events, compiled)
    for m in range(compiled.n_orders):
        ax.axvline(compiled.deadline[m] / 10, color=order_colour(m), ls="--", lw=1.2)
    ax.set_yticks(range(n), [f"robot {r}" for r in range(n)])
    ax.set_ylim(-0.6, n - 0.4)
    ax.invert_yaxis()
    handles: list[Any] = [
        Patch(color=order_colour(m), label=f"order {m}") for m in range(compiled.n_orders)
    ]
    handles += [
        Patch(facecolor=CHARGE_COLOUR, hatch="////", edgecolor="#1a7f1a", label="charging"),
        Patch(color=WAIT_COLOUR, label="waiting"),
        Patch(color=TRAVEL_COLOUR, label="travel"),
        Line2D([], [], color="black", ls="--", lw=1.2, label="deadline"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    head = f"{title}: " if title else ""
    ax.set_title(f"{head}{compiled.name}, makespan {schedule.makespan() / 10:.1f} s")
    for r in range(n):
        times, level = battery_trace(schedule, compiled, r)
        bx.plot(times, level, label=f"robot {r}")
    bx.set_ylabel("battery (% of E_max)")
    bx.set_xlabel("time (s)")
    bx.set_ylim(bottom=min(0.0, bx.get_ylim()[0]))
    bx.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    bx.grid(alpha=0.3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def _draw_lane(ax: Any, robot: int, events: list[Any], compiled: CompiledInstance) -> None:
    for ev in events:
        left, width = ev.start / 10, (ev.end - ev.start) / 10
        if ev.kind == "task":
            ax.barh(
                robot,
                width,
                left=left,
                height=0.6,
                color=order_colour(int(compiled.order_of[ev.task])),
                edgecolor="black",
                lw=0.5,
            )
            if width > 0:
                ax.text(left + width / 2, robot, str(ev.task), ha="center", va="center", fontsize=7)
        elif ev.kind == "charge":
            ax.barh(
                robot,
                width,
                left=left,
                height=0.6,
                facecolor=CHARGE_COLOUR,
                hatch="////",
                edgecolor="#1a7f1a",
                lw=0.5,
            )
        elif ev.kind == "wait":
            ax.barh(robot, width, left=left, height=0.4, color=WAIT_COLOUR)
        else:
            ax.barh(robot, width, left=left, height=0.2, color=TRAVEL_COLOUR)
