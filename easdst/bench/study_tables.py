"""Per-size study tables: means over instances with 95 % bootstrap intervals (issue 15).

A study has several instances (generator seeds) per size. :func:`instance_values` reduces the
runs of each (method, variant, instance) to one row of per-instance values (Eq 32-34 against
the reference the metrics layer attached in column ``ref``, and the certified gap of the best
and of the average run against ``ref_bound``); :func:`per_size_table` then averages them over
the instances of each size with :func:`easdst.bench.stats.bootstrap_mean`.

Decisions:

* A **method** is ``(algorithm, setting)`` with its population group; EA and EU are separate
  rows (``energy``), as in the source's tables.
* **Certified gap** of a run value v: ``(v - bound) / v`` in % (:func:`easdst.metrics.gap_to_bound`)
  with ``bound`` the reference's best valid bound (``ref_bound``): an upper bound on how far v
  is from the optimum, which no unproven reference can understate. ``gap_best`` uses the
  instance's best run, ``gap_mean`` its mean run.
* The reference's own certified gap is shown when the store's reference layer provides the
  column ``cert_gap`` (the certified-references work); without it the column is left out, not
  faked.
* The per-size section (:mod:`easdst.bench.study_report`) appears only when some size has at
  least two instances made from generator seeds: with one instance an interval says nothing,
  and the per-instance table (the report's error table) already shows it; a set of instance
  files (``instances/small/``) is not a family of seeds. So the committed stores (one seed per
  size, or files) report exactly what they did before.
* ``time_med`` is the median wall time of the instance's runs: the first run in a fresh worker
  process pays numba's compilation (measured: 90 s for APSO, 20-186 s for ig under load 7,
  against 0.05 s and the 1-2 s budget of the other runs), which a mean would report as speed.
* Runs without a feasible schedule have no error value; a method that found no schedule on an
  instance contributes nothing there (``instances`` counts the instances that did).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from easdst.bench.metrics import size_axis
from easdst.bench.stats import bootstrap_mean
from easdst.metrics import gap_to_bound, relative_errors

METHOD = ["group", "algorithm", "setting", "energy"]
VALUES = ("ORE", "ARE", "WRE", "gap_best", "gap_mean")


def _num(value: Any) -> float | None:
    if value is None:
        return None
    try:
        out = float(value)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(out) else out


def instance_values(runs: pd.DataFrame, ref_col: str = "ref") -> pd.DataFrame:
    """One row per (method, variant, instance): ORE/ARE/WRE, certified gaps, times.

    Parameters
    ----------
    runs
        The report's runs frame after :func:`easdst.bench.metrics.attach_references`
        (columns ``ref``, ``ref_bound``; ``cert_gap`` optional).
    ref_col
        The reference column the relative errors are taken against.
    """
    if runs.empty:
        return pd.DataFrame()
    keys = [*METHOD, "variant", "n_robots", "n_tasks", "instance"]
    rows = []
    for point, sub in runs.groupby(keys, sort=True):
        feas = pd.to_numeric(sub["objective"], errors="coerce").dropna()
        ref = _num(sub[ref_col].iloc[0])
        bound = _num(sub["ref_bound"].iloc[0]) if "ref_bound" in sub else None
        errs = relative_errors(feas.tolist(), ref)
        best = float(feas.min()) if len(feas) else None
        mean = float(feas.mean()) if len(feas) else None
        executed = pd.to_numeric(sub["executed_makespan"], errors="coerce")
        failures = pd.to_numeric(
            sub.get("failures", pd.Series(0, index=sub.index)), errors="coerce"
        )
        ok = sub["objective"].notna().to_numpy() & (failures.fillna(0).to_numpy() == 0)
        rows.append(
            {
                **dict(zip(keys, point, strict=True)),
                "runs": len(sub),
                "feasible": len(feas),
                "success": float(ok.mean()) if len(sub) else math.nan,
                "ref": ref,
                "ref_bound": bound,
                "ref_proven": bool(sub["ref_proven"].iloc[0]) if "ref_proven" in sub else False,
                "cert_gap": _num(sub["cert_gap"].iloc[0]) if "cert_gap" in sub else None,
                "best": best,
                "mean": mean,
                "ORE": errs.ore,
                "ARE": errs.are,
                "WRE": errs.wre,
                "gap_best": gap_to_bound(best, bound),
                "gap_mean": gap_to_bound(mean, bound),
                "executed": _executed(executed, failures, sub["objective"]),
                "time_s": float(pd.to_numeric(sub["runtime_s"], errors="coerce").mean()),
                "time_med": float(pd.to_numeric(sub["runtime_s"], errors="coerce").median()),
            }
        )
    return pd.DataFrame(rows)


def _executed(executed: pd.Series, failures: pd.Series, objective: pd.Series) -> float:
    """Mean executed makespan of the runs with a schedule; ``inf`` if any of them did not
    finish (a robot ran flat: the time at which its execution stopped is not a makespan, and
    counting it would make a swarm that never completes the work look fast); NaN without one."""
    planned = objective.notna().to_numpy()
    if not planned.any():
        return math.nan
    if (failures.fillna(0).to_numpy()[planned] > 0).any():
        return math.inf
    done = executed[planned].dropna()
    return float(done.mean()) if len(done) else math.nan


def per_size_table(values: pd.DataFrame, *, seed: int = 20261217) -> pd.DataFrame:
    """Mean over the instances of each size, with the 95 % bootstrap interval of each value.

    Columns per value V: ``V`` (mean), ``V_lo``, ``V_hi``; ``instances`` counts the instances
    with a feasible run. ``cert_gap`` (the reference's) appears when the input has it.
    """
    if values.empty:
        return pd.DataFrame()
    axis = size_axis(values)
    rows = []
    for point, sub in values.groupby([*METHOD, axis], sort=True):
        row: dict[str, Any] = dict(zip([*METHOD, axis], point, strict=True))
        row["instances"] = int(sub["feasible"].gt(0).sum())
        row["proven_refs"] = int(sub["ref_proven"].astype(bool).sum())
        for name in VALUES:
            iv = bootstrap_mean(sub[name], seed=seed)
            row.update({name: iv.mean, f"{name}_lo": iv.low, f"{name}_hi": iv.high})
        if sub["cert_gap"].notna().any():
            row["ref_cert_gap"] = float(np.nanmean(sub["cert_gap"].astype(float)))
        rows.append(row)
    return pd.DataFrame(rows)


def display_table(table: pd.DataFrame) -> pd.DataFrame:
    """The per-size table with ``mean [low, high]`` text cells (Markdown and HTML)."""
    if table.empty:
        return table
    axis = "n_tasks" if "n_tasks" in table else "n_robots"  # per_size_table keeps one axis
    out = table[[*METHOD, axis, "instances", "proven_refs"]].copy()
    for name in VALUES:
        out[name] = [
            _cell(m, lo, hi)
            for m, lo, hi in zip(table[name], table[f"{name}_lo"], table[f"{name}_hi"], strict=True)
        ]
    if "ref_cert_gap" in table:
        out["ref cert_gap"] = table["ref_cert_gap"]
    return out.rename(columns={axis: {"n_tasks": "M", "n_robots": "N"}[axis]})


def _cell(mean: float, low: float, high: float) -> str:
    if mean is None or math.isnan(mean):
        return "n/a"
    return f"{mean:.2f} [{low:.2f}, {high:.2f}]"


def several_instances_per_size(values: pd.DataFrame) -> bool:
    """True when some size of the store has at least two instances."""
    if values.empty:
        return False
    axis = size_axis(values)
    return bool(values.groupby(axis)["instance"].nunique().max() >= 2)
