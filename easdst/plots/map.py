"""The warehouse map over its harvest heat map (``easdst show``; Fig 9 and Fig 12 of the source).

Draws the harvest power (mW, per grid cell) as a heat map, shelves and stations as solid
rectangles, bulbs as stars, chargers as green squares, robot starts as circles and each task as
its loaded shortest path from pick point to drop point, coloured by order. Uses the Agg back end.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from easdst.harvest import harvest_map
from easdst.schema import Instance
from easdst.warehouse import PathPlanner, occupancy_grid


def plot_instance(inst: Instance, output: str | os.PathLike[str], dpi: int = 120) -> Path:
    """Write a PNG of the instance; return its path."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    spec = inst.map
    grid = occupancy_grid(spec)
    power_mw = harvest_map(inst.lighting, inst.platform, grid.xs, grid.ys) * 1e3
    fig, ax = plt.subplots(figsize=(10, 10 * spec.height / spec.width + 0.8))
    im = ax.imshow(
        power_mw,
        origin="lower",
        extent=(0, spec.width, 0, spec.height),
        cmap="YlOrBr",
        interpolation="nearest",
    )
    fig.colorbar(im, ax=ax, fraction=0.03, pad=0.02, label="harvest power (mW)")
    for s in spec.shelves:
        ax.add_patch(Rectangle((s.x, s.y), s.width, s.height, color="0.35", zorder=2))
    for st in spec.stations:
        f = st.footprint
        ax.add_patch(Rectangle((f.x, f.y), f.width, f.height, color="tab:blue", zorder=2))
        ax.text(
            f.x + f.width / 2,
            f.y + f.height / 2,
            f"S{st.id}",
            color="w",
            ha="center",
            va="center",
            fontsize=7,
            zorder=3,
        )
    if inst.lighting.bulbs:
        ax.scatter(
            [b.x for b in inst.lighting.bulbs],
            [b.y for b in inst.lighting.bulbs],
            marker="*",
            s=120,
            c="gold",
            edgecolors="k",
            zorder=4,
            label="bulb",
        )
    ax.scatter(
        [c.position.x for c in inst.chargers],
        [c.position.y for c in inst.chargers],
        marker="s",
        s=110,
        c="tab:green",
        edgecolors="k",
        zorder=5,
        label="charger",
    )
    ax.scatter(
        [r.start.x for r in inst.robots],
        [r.start.y for r in inst.robots],
        marker="o",
        s=50,
        c="tab:red",
        edgecolors="k",
        zorder=5,
        label="robot start",
    )
    _tasks(ax, inst, plt)
    ax.set_xlim(0, spec.width)
    ax.set_ylim(0, spec.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    peak = float(np.max(power_mw)) if power_mw.size else 0.0
    ax.set_title(
        f"{inst.name}: {len(inst.robots)} robots, {len(inst.tasks)} tasks, {len(inst.orders)} orders (peak harvest {peak:.3f} mW)"
    )
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return out


def _tasks(ax, inst: Instance, plt) -> None:
    """Each task's loaded path (the planner's shortest path), coloured by order."""
    order_ids = sorted(o.id for o in inst.orders)
    cmap = plt.get_cmap("tab10")
    colour = {oid: cmap(k % 10) for k, oid in enumerate(order_ids)}
    ends = [(t.pick.x, t.pick.y) for t in inst.tasks] + [(t.drop.x, t.drop.y) for t in inst.tasks]
    uniq, pos = np.unique(np.round(np.array(ends), 9), axis=0, return_inverse=True)
    pos = np.asarray(pos).ravel()
    paths = PathPlanner(inst.map).all_paths(uniq)
    m = len(inst.tasks)
    for k, t in enumerate(inst.tasks):
        pts = paths[pos[k]][pos[m + k]].points
        ax.plot(pts[:, 0], pts[:, 1], color=colour[t.order], alpha=0.55, lw=0.9, zorder=3)
        if len(pts) >= 2:
            ax.annotate(
                "",
                xy=tuple(pts[-1]),
                xytext=tuple(pts[-2]),
                arrowprops={"arrowstyle": "->", "color": colour[t.order], "alpha": 0.7, "lw": 0.9},
                zorder=3,
            )
    ax.scatter(
        [t.pick.x for t in inst.tasks],
        [t.pick.y for t in inst.tasks],
        s=14,
        c=[colour[t.order] for t in inst.tasks],
        edgecolors="k",
        linewidths=0.3,
        zorder=4,
    )
