"""Figures of a study with several instances per size (issue 15): small PNGs, matplotlib Agg.

* :func:`certified_gap` - per scenario, the certified gap (%) of each method's average run to
  the reference's best bound, against M (or N), mean over instances with the 95 % bootstrap
  band; EA left, EU right.
* :func:`anytime` - anytime curves at equal time: from the stored ``incumbents`` traces
  (``[[t, objective], ...]``), the mean over runs of the incumbent's relative error (%) to the
  reference at each time, on the largest size; a run counts from its first feasible incumbent
  on (as in :func:`easdst.bench.figures.convergence`, a value above three times the reference
  is an infeasible incumbent on the decoder's penalty scale, not drawn).
  Methods without traces (the study's heuristics store per-iteration histories, not timed
  traces) are not drawn.
* :func:`ea_versus_eu` - mean executed makespan (s) of EA and EU plans per method against the
  size axis, with bands: where charging binds (Scenario C) this is the energy-aware claim.

Each function takes the per-instance values of :func:`easdst.bench.study_tables.instance_values`
(or the runs frame, for :func:`anytime`) and returns the PNG's path, or None when there is
nothing to draw.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from easdst.bench.metrics import size_axis
from easdst.bench.stats import bootstrap_mean
from easdst.bench.study_tables import per_size_table

_AXIS = {"n_tasks": "number of tasks M", "n_robots": "number of robots N"}
DPI = 90
PENALTY_FACTOR = 3.0  # a trace value above 3 x the reference is the decoder's penalty scale


def _label(alg: str, setting: str) -> str:
    return alg + (f" ({setting})" if setting and "population" not in setting else "")


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def certified_gap(values: pd.DataFrame, out: Path, name: str = "certified-gap") -> Path | None:
    """Certified gap of the average run against the size axis, with 95 % bands (module doc)."""
    table = per_size_table(values)
    if table.empty or table["gap_mean"].notna().sum() == 0:
        return None
    axis = size_axis(values)
    energies = [e for e in ("EA", "EU") if e in set(table["energy"])]
    fig, axes = plt.subplots(1, len(energies), figsize=(5.2 * len(energies), 3.6), squeeze=False)
    methods = sorted({(a, s) for a, s in zip(table["algorithm"], table["setting"], strict=True)})
    for ax, energy in zip(axes[0], energies, strict=True):
        for i, (alg, setting) in enumerate(methods):
            sub = table[
                (table["algorithm"] == alg)
                & (table["setting"] == setting)
                & (table["energy"] == energy)
            ].sort_values(axis)
            sub = sub[sub["gap_mean"].notna()]
            if sub.empty:
                continue
            color = f"C{i % 10}"
            ax.plot(sub[axis], sub["gap_mean"], "-o", ms=3, color=color, label=_label(alg, setting))
            ax.fill_between(
                sub[axis], sub["gap_mean_lo"], sub["gap_mean_hi"], color=color, alpha=0.15
            )
        ax.set_xlabel(_AXIS[axis])
        ax.set_ylabel("certified gap of the average run (%)")
        ax.set_title(energy)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=6)
    out.mkdir(parents=True, exist_ok=True)
    return _save(fig, out / f"{name}.png")


def _trace_at(trace: list[list[float]], grid: np.ndarray) -> np.ndarray:
    """The incumbent of a trace at each time of ``grid`` (NaN before the first incumbent)."""
    times = np.asarray([t for t, _ in trace], dtype=float)
    objs = np.minimum.accumulate(np.asarray([v for _, v in trace], dtype=float))
    idx = np.searchsorted(times, grid, side="right") - 1
    return np.where(idx >= 0, objs[np.clip(idx, 0, None)], np.nan)


def anytime_curves(runs: pd.DataFrame) -> tuple[str, int, np.ndarray, dict[str, np.ndarray]]:
    """The curves :func:`anytime` draws: (size axis, size, time grid, {method: mean error %}).

    Empty dict when no run has a trace and a reference.
    """
    empty: dict[str, np.ndarray] = {}
    if runs.empty or "incumbents" not in runs:
        return "n_tasks", 0, np.zeros(0), empty
    traced = runs[runs["incumbents"].map(lambda t: isinstance(t, list) and len(t) > 0)]
    traced = traced[traced["energy"] == "EA"] if (traced["energy"] == "EA").any() else traced
    if traced.empty:
        return "n_tasks", 0, np.zeros(0), empty
    axis = size_axis(traced)
    size = int(traced[axis].max())
    traced = traced[traced[axis] == size]
    horizon = float(pd.to_numeric(traced["runtime_s"], errors="coerce").max())
    if not math.isfinite(horizon) or horizon <= 0:
        return axis, size, np.zeros(0), empty
    grid = np.linspace(0.0, horizon, 200)
    out: dict[str, np.ndarray] = {}
    for (alg, setting), sub in traced.groupby(["algorithm", "setting"]):
        curves = []
        for trace, ref in zip(sub["incumbents"], sub["ref"], strict=True):
            if ref is None or pd.isna(ref) or float(ref) <= 0:
                continue
            value = _trace_at(trace, grid)
            value = np.where(value > PENALTY_FACTOR * float(ref), np.nan, value)
            curves.append((value - float(ref)) / float(ref) * 100.0)
        if not curves:
            continue
        stack = np.vstack(curves)
        counts = np.isfinite(stack).sum(axis=0)
        total = np.where(np.isfinite(stack), stack, 0.0).sum(axis=0)
        out[_label(str(alg), str(setting))] = np.where(
            counts > 0, total / np.maximum(counts, 1), np.nan
        )
    return axis, size, grid, out


def anytime(runs: pd.DataFrame, out: Path, name: str = "anytime") -> Path | None:
    """Mean relative error (%) of the incumbent over time, largest size, EA (module doc)."""
    axis, size, grid, curves = anytime_curves(runs)
    if not curves:
        return None
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    for i, (label, mean) in enumerate(curves.items()):
        ax.plot(grid, mean, color=f"C{i % 10}", label=label)
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel("incumbent vs reference (%), mean over runs")
    ax.set_title(f"Anytime, EA, {'M' if axis == 'n_tasks' else 'N'} = {size}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    out.mkdir(parents=True, exist_ok=True)
    return _save(fig, out / f"{name}.png")


def ea_versus_eu(values: pd.DataFrame, out: Path, name: str = "ea-eu-executed") -> Path | None:
    """Executed makespan (s) of EA (solid) and EU (dashed) plans per method, with bands."""
    if values.empty or values["energy"].nunique() < 2:
        return None
    axis = size_axis(values)
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    methods = sorted({(a, s) for a, s in zip(values["algorithm"], values["setting"], strict=True)})
    for i, (alg, setting) in enumerate(methods):
        for energy, style in (("EA", "-"), ("EU", "--")):
            sub = values[
                (values["algorithm"] == alg)
                & (values["setting"] == setting)
                & (values["energy"] == energy)
            ]
            pts = []
            for size, g in sub.groupby(axis):
                done = g["executed"].replace([np.inf, -np.inf], np.nan)  # finished only
                iv = bootstrap_mean(done / 10.0)
                if iv.n:
                    pts.append((size, iv.mean, iv.low, iv.high))
            if not pts:
                continue
            x, m, lo, hi = (np.asarray(v) for v in zip(*pts, strict=True))
            color = f"C{i % 10}"
            ax.plot(
                x, m, style, color=color, marker="o", ms=3, label=f"{_label(alg, setting)} {energy}"
            )
            ax.fill_between(x, lo, hi, color=color, alpha=0.1)
    if not ax.lines:
        plt.close(fig)
        return None
    ax.set_xlabel(_AXIS[axis])
    ax.set_ylabel("executed makespan (s)")
    ax.set_title("EA (solid) versus EU (dashed), executed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=5, ncol=2)
    out.mkdir(parents=True, exist_ok=True)
    return _save(fig, out / f"{name}.png")
