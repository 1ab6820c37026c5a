"""Figures of a benchmark report (PNG, matplotlib Agg), in the style of Fig 14-18 of the source.

* completion time: mean *executed* makespan over M (Fig 14) or N (Fig 17), EA solid, EU dashed;
* simulation time: mean wall time per run over M (Fig 15, 16) or N (Fig 18);
* convergence: mean best-so-far makespan per iteration, on the largest instance size.

Makespans are plotted in seconds (the store holds ds).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from easdst.bench.metrics import size_axis

_AXIS_LABEL = {"n_tasks": "number of tasks M", "n_robots": "number of robots N"}


def _safe(group: str) -> str:
    return group.replace("=", "").replace("/", "-").replace(" ", "")


def _lines(ax, df: pd.DataFrame, value: str, axis: str) -> bool:
    drawn = False
    names = sorted(df["algorithm"].unique())
    for (alg, setting, energy), sub in df.groupby(["algorithm", "setting", "energy"]):
        series = sub.groupby(axis)[value].mean().dropna()
        if series.empty:
            continue
        style = "-" if energy == "EA" else "--"
        label = f"{alg}{energy}" + (
            f" ({setting})" if setting and "population" not in setting else ""
        )
        color = f"C{names.index(alg) % 10}"
        ax.plot(series.index, series.values, style, color=color, marker="o", ms=3, label=label)
        drawn = True
    return drawn


def completion_time(df: pd.DataFrame, group: str, out: Path) -> Path | None:
    """Executed completion time (s) over the size axis: EA solid, EU dashed (Fig 14, 17)."""
    axis = size_axis(df)
    sub = df[df["group"] == group].copy()
    sub["executed_s"] = pd.to_numeric(sub["executed_makespan"], errors="coerce") / 10.0
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    if not _lines(ax, sub, "executed_s", axis):
        plt.close(fig)
        return None
    ax.set_xlabel(_AXIS_LABEL[axis])
    ax.set_ylabel("executed completion time (s)")
    ax.set_title(f"Completion time, {group}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    path = out / f"completion-{_safe(group)}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def simulation_time(df: pd.DataFrame, group: str, out: Path) -> Path | None:
    """Mean wall time per run (s) over the size axis (Fig 15, 16, 18)."""
    axis = size_axis(df)
    sub = df[df["group"] == group]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    if not _lines(ax, sub, "runtime_s", axis):
        plt.close(fig)
        return None
    ax.set_xlabel(_AXIS_LABEL[axis])
    ax.set_ylabel("wall time per run (s)")
    ax.set_title(f"Simulation time, {group}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    path = out / f"runtime-{_safe(group)}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def convergence(df: pd.DataFrame, group: str, out: Path) -> Path | None:
    """Mean best-so-far makespan (s) per iteration on the largest size of the group.

    Histories are on the decoder's penalty scale: an infeasible incumbent scores at least
    ``compiled.horizon()``, far above any feasible makespan. Values above three times the
    instance's reference are such penalties and are not drawn; each point is the mean over the
    runs whose incumbent is feasible at that iteration (so a curve starts where the first run
    finds a feasible schedule).
    """
    axis = size_axis(df)
    sub = df[(df["group"] == group) & df["history"].notna()]
    if sub.empty:
        return None
    largest = sub[axis].max()
    sub = sub[sub[axis] == largest]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    drawn = False
    names = sorted(sub["algorithm"].unique())
    for (alg, energy), runs in sub.groupby(["algorithm", "energy"]):
        curves = _history_curves(runs["history"])
        if not curves:
            continue
        length = max(len(c) for c in curves)
        padded = np.full((len(curves), length), np.nan)
        for i, c in enumerate(curves):
            padded[i, : len(c)] = c
            padded[i, len(c) :] = c[-1]
        ref = float(runs["ref"].max()) if "ref" in runs and runs["ref"].notna().any() else np.inf
        feasible = np.isfinite(padded) & (padded <= 3.0 * ref)
        counts = feasible.sum(axis=0)
        sums = np.where(feasible, padded, 0.0).sum(axis=0)
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
        style = "-" if energy == "EA" else "--"
        color = f"C{names.index(alg) % 10}"
        ax.plot(np.arange(length), mean / 10.0, style, color=color, label=f"{alg}{energy}")
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("iteration")
    ax.set_ylabel("best makespan so far (s), mean over runs")
    ax.set_title(f"Convergence, {group}, {'M' if axis == 'n_tasks' else 'N'} = {largest}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    path = out / f"convergence-{_safe(group)}.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _history_curves(histories: pd.Series) -> list[list[float]]:
    """Best-so-far curves of the runs; values of infeasible iterations become NaN."""
    out: list[list[float]] = []
    for h in histories:
        best = h.get("best") if isinstance(h, dict) else None
        if not best:
            continue
        curve = [float(v) if v is not None else float("nan") for v in best]
        stride = int(h.get("stride", 1))
        if stride > 1:  # a thinned history (runner.thin_history): back to one value per iteration
            curve = list(np.repeat(curve, stride))
        out.append(curve)
    return out
