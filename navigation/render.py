"""Text and PNG pictures of a grid with robot paths (the style of the source's Fig 24-26).

A path is the list of cells a robot occupies at steps 0, 1, 2, ...; a robot stops at its goal
(trailing repeats of the goal are ignored). In the text picture each cell shows the steps at
which a robot stood there (``3`` for one robot; ``a3 b5`` for robots a, b; ``7..43(19)`` for 19 visits between steps 7 and 43), ``X`` an obstacle,
``G`` / ``Ga`` a goal and ``*`` a light with nothing else on it. Row 0 is the top line.
"""

from __future__ import annotations

from pathlib import Path

from navigation.scenario import Cell, Scenario


def _trim(path: list[Cell], goal: Cell) -> list[Cell]:
    if goal in path:
        return path[: path.index(goal) + 1]
    return path


def _cell_labels(scenario: Scenario, paths: list[list[Cell]]) -> dict[Cell, list[str]]:
    many = len(paths) > 1
    labels: dict[Cell, list[str]] = {}
    for i, path in enumerate(paths):
        prefix = chr(ord("a") + i) if many else ""
        visits: dict[Cell, list[int]] = {}
        for t, cell in enumerate(_trim([(int(r), int(c)) for r, c in path], scenario.goals[i])):
            visits.setdefault(cell, []).append(t)
        for cell, steps in visits.items():
            # a robot that loiters on a cell: first..last step and the number of visits
            text = (
                ",".join(map(str, steps))
                if len(steps) <= 2
                else f"{steps[0]}..{steps[-1]}({len(steps)})"
            )
            labels.setdefault(cell, []).append(prefix + text)
    return labels


def render_text(scenario: Scenario, paths: list[list[Cell]]) -> str:
    """The grid as text: step numbers along each path, X obstacles, G goals, * lights."""
    labels = _cell_labels(scenario, paths)
    many = scenario.n_robots > 1
    grid: list[list[str]] = []
    for r in range(scenario.size):
        row = []
        for c in range(scenario.size):
            cell = (r, c)
            parts = list(labels.get(cell, []))
            if cell in scenario.obstacles:
                parts = ["X"]
            elif cell in scenario.goals:
                i = scenario.goals.index(cell)
                parts.append("G" + (chr(ord("a") + i) if many else ""))
            elif not parts and cell in scenario.lights:
                parts = ["*"]
            row.append(" ".join(parts) if parts else ".")
        grid.append(row)
    width = max(len(text) for row in grid for text in row)
    return "\n".join(" ".join(text.rjust(width) for text in row) for row in grid) + "\n"


def render_png(scenario: Scenario, paths: list[list[Cell]], out: Path, title: str = "") -> Path:
    """Draw the grid, lights, obstacles, goals and numbered paths to a small PNG."""
    import matplotlib.pyplot as plt

    n = scenario.size
    fig, ax = plt.subplots(figsize=(min(6, 1 + 0.4 * n), min(6, 1 + 0.4 * n)), dpi=80)
    ax.set_xlim(-0.5, n - 0.5)
    ax.set_ylim(n - 0.5, -0.5)
    ax.set_xticks(range(n))
    ax.set_yticks(range(n))
    ax.grid(True, color="0.85")
    ax.tick_params(labelsize=6)
    for r, c in scenario.obstacles:
        ax.add_patch(plt.Rectangle((c - 0.5, r - 0.5), 1, 1, color="black"))
    for r, c in scenario.lights:
        ax.plot(c, r, marker="*", color="gold", markersize=14, markeredgecolor="orange")
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for i, path in enumerate(paths):
        goal = scenario.goals[i]
        colour = colours[i % len(colours)]
        ax.add_patch(
            plt.Rectangle((goal[1] - 0.5, goal[0] - 0.5), 1, 1, fill=False, ec=colour, lw=2)
        )
        trimmed = _trim([(int(r), int(c)) for r, c in path], goal)
        offset = 0.12 * (i - (len(paths) - 1) / 2)
        ax.plot(
            [c + offset for _, c in trimmed], [r + offset for r, _ in trimmed], color=colour, lw=1.5
        )
        for t, (r, c) in enumerate(trimmed):
            ax.text(
                c + offset, r + offset, str(t), fontsize=6, color=colour, ha="center", va="center"
            )
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out
