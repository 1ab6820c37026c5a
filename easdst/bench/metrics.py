"""Benchmark tables: ORE/ARE/WRE and friends, per algorithm and instance size (SPEC section 7).

Input: the rows of a results store (:class:`easdst.bench.store.ResultStore`). Everything here
is a pure function of pandas frames, so the report and the tests share it.

Conventions:

* A **point** is (population group, algorithm, variant, N, M). With several instances per
  point (several generator seeds), ORE/ARE/WRE are computed per instance over its runs
  (Eq 32-34) and averaged over the instances.
* **True reference** (:func:`easdst.bench.reference.true_reference`): the best known makespan
  over the reference sources (greedy, the chain of solvers) and every run of the store, with
  who found it, the best valid bound (rungs of the bound ladder, solvers' bounds, the EU
  variant's for EA) with where it came from, and the **certified gap** (best known - best
  bound) / best known in %, 0 where proven. Every ORE/ARE/WRE row carries the mean certified
  gap of its references (``ref_gap``) beside it.
* **Paper mode** (Tables 2-3 of the source): the reference is the best of GA's runs on the
  same instance, variant and population group ("GA's optimal solution is considered as the
  reference"), so GA's ORE is 0 by construction.
* The **population group** of a run is ``S=<population>`` when its parameters name one, else
  ``all``; Tables 2 and 3 of the source are the groups S=100 and S=1000.
* Runs without a feasible schedule (status no_solution or infeasible, time limit without
  incumbent, error)
  are counted in ``no_schedule`` / ``errors`` and never scored.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from easdst.bench.reference import Reference, true_reference
from easdst.bench.store import ReferenceRow, SourceRow
from easdst.metrics import gap_to_bound, relative_errors

POINT = ["group", "algorithm", "setting", "variant", "energy", "n_robots", "n_tasks"]


def population_group(params: dict[str, Any] | None) -> str:
    if params and "population" in params:
        return f"S={params['population']}"
    return "all"


def runs_frame(runs: list[dict[str, Any]], instances: list[dict[str, Any]]) -> pd.DataFrame:
    """One row per stored run, with the instance sizes and the population group."""
    df = pd.DataFrame(runs)
    if df.empty:
        return df
    sizes = pd.DataFrame(instances)[["instance", "n_robots", "n_tasks"]]
    df = df.merge(sizes, on="instance", how="left")
    df["group"] = [population_group(p) for p in df["params"]]
    df["objective"] = pd.to_numeric(df["objective"], errors="coerce")
    return df


def attach_references(
    df: pd.DataFrame,
    refs: dict[tuple[str, str], ReferenceRow],
    paper_solver: str = "ga",
    sources: dict[tuple[str, str], list[SourceRow]] | None = None,
) -> pd.DataFrame:
    """Add ``ref``, ``ref_bound``, ``ref_proven``, ``ref_source``, ``ref_found_by``,
    ``ref_bound_from``, ``ref_gap`` (certified gap, %) and ``paper_ref`` columns."""
    if df.empty:
        return df
    df = df.copy()
    table = references_by_key(df, refs, sources or {})
    keys = list(zip(df["instance"], df["variant"], strict=True))
    df["ref"] = [table[k].value for k in keys]
    df["ref_bound"] = [table[k].bound for k in keys]
    df["ref_proven"] = [table[k].proven for k in keys]
    df["ref_source"] = [table[k].source for k in keys]
    df["ref_found_by"] = [table[k].found_by for k in keys]
    df["ref_bound_from"] = [table[k].bound_from for k in keys]
    df["ref_gap"] = [_nan_if_none(table[k].gap) for k in keys]
    ga = df[df["solver"].str.split(":").str[0] == paper_solver]
    paper = ga.groupby(["instance", "variant", "group"])["objective"].min()
    df["paper_ref"] = [
        paper.get((i, v, g), math.nan)
        for i, v, g in zip(df["instance"], df["variant"], df["group"], strict=True)
    ]
    return df


def references_by_key(
    df: pd.DataFrame,
    refs: dict[tuple[str, str], ReferenceRow],
    sources: dict[tuple[str, str], list[SourceRow]],
) -> dict[tuple[str, str], Reference]:
    """The certified reference of every (instance, variant) with a stored reference or a run."""
    groups = {}
    if not df.empty:
        for (inst, var), sub in df.groupby(["instance", "variant"]):
            groups[(inst, var)] = [
                (obj, _run_name(alg, setting))
                for obj, alg, setting in zip(
                    sub["objective"], sub["algorithm"], sub["setting"], strict=True
                )
            ]
    out = {}
    for key in sorted(set(groups) | set(refs)):
        inst, var = key
        eu = _eu_label(var)
        relaxation = None if eu == var else (refs.get((inst, eu)), sources.get((inst, eu), []))
        out[key] = true_reference(
            refs.get(key), groups.get(key, []), sources.get(key, []), relaxation
        )
    return out


def _run_name(algorithm: Any, setting: Any) -> str:
    return f"run {algorithm} {setting}".strip() if setting else f"run {algorithm}"


def _nan_if_none(value: float | None) -> float:
    return math.nan if value is None else float(value)


def _eu_label(variant: str) -> str:
    """The EU variant with the same sequence rule: a relaxation of an EA variant (SPEC 4)."""
    return f"{variant.split('/')[0]}/EU"


def reference_table(
    df: pd.DataFrame,
    refs: dict[tuple[str, str], ReferenceRow],
    sources: dict[tuple[str, str], list[SourceRow]],
    instances: list[dict[str, Any]],
) -> pd.DataFrame:
    """One row per (instance, variant): best known and who found it, best bound and where it
    came from, certified gap (%), proven; then the stored ``refs`` row (solver, status,
    objective, bound, runtime, message) as before."""
    table = references_by_key(df, refs, sources)
    sizes = {i["instance"]: (i["n_robots"], i["n_tasks"]) for i in instances}
    rows = []
    for (inst, var), ref in table.items():
        row = refs.get((inst, var))
        n, m = sizes.get(inst, (None, None))
        rows.append(
            {
                "instance": inst,
                "n_robots": n,
                "n_tasks": m,
                "variant": var,
                "best known": ref.value,
                "found by": ref.found_by,
                "best bound": ref.bound,
                "bound from": ref.bound_from,
                "certified gap %": _nan_if_none(ref.gap),
                "proven": ref.proven,
                "solver": row.solver if row else "none",
                "status": row.status if row else "none",
                "objective": row.objective if row else None,
                "bound": row.bound if row else None,
                "runtime_s": row.runtime_s if row else None,
                "message": row.message if row else None,
            }
        )
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    out = integer_columns(out, ["best known", "best bound", "objective", "bound"])
    return out.sort_values(["n_robots", "n_tasks", "instance", "variant"]).reset_index(drop=True)


def integer_columns(df: pd.DataFrame, cols: list[str]) -> pd.DataFrame:
    """Makespans and bounds are whole ds: nullable integers, whatever went missing."""
    return df.astype({c: "Int64" for c in cols if c in df.columns})


def gap_label(gap: float, proven: int, instances: int) -> str:
    """``opt`` where every reference is proven, else the mean certified gap (%, 2 decimals)."""
    if instances and proven >= instances:
        return "opt"
    return "n/a" if gap is None or math.isnan(gap) else f"{gap:.2f}"


def _instance_errors(sub: pd.DataFrame, ref_col: str) -> dict[str, float]:
    ref = sub[ref_col].iloc[0]
    ref = None if ref is None or (isinstance(ref, float) and math.isnan(ref)) else float(ref)
    errs = relative_errors(sub["objective"].tolist(), ref)
    feas = sub["objective"].dropna()
    bound = sub["ref_bound"].iloc[0]
    best = float(feas.min()) if len(feas) else None
    bound_f = None if bound is None or pd.isna(bound) else float(bound)
    return {
        "ORE": errs.ore,
        "ARE": errs.are,
        "WRE": errs.wre,
        "gap_bound": gap_to_bound(best, bound_f),
    }


def error_table(df: pd.DataFrame, ref_col: str = "ref") -> pd.DataFrame:
    """ORE/ARE/WRE (%), gap to bound, counts, time, evaluations, iterations per point."""
    if df.empty:
        return pd.DataFrame()
    rows = []
    for point, sub in df.groupby(POINT, sort=True):
        per_inst = [_instance_errors(s, ref_col) for _, s in sub.groupby("instance")]
        feasible = sub["objective"].notna()
        rows.append(
            {
                **dict(zip(POINT, point, strict=True)),
                "instances": sub["instance"].nunique(),
                "runs": len(sub),
                "feasible": int(feasible.sum()),
                "no_schedule": int((~feasible & (sub["status"] != "error")).sum()),
                "errors": int((sub["status"] == "error").sum()),
                "proven_refs": int(
                    sub.drop_duplicates("instance")["ref_proven"].astype(bool).sum()
                ),
                **{k: _nanmean([e[k] for e in per_inst]) for k in ("ORE", "ARE", "WRE")},
                "ref_gap": _nanmean(sub.drop_duplicates("instance")["ref_gap"]),
                "gap_bound": _nanmean([e["gap_bound"] for e in per_inst]),
                "best": _nanmin(sub["objective"]),
                "mean": _nanmean(sub["objective"]),
                "time_s": _nanmean(sub["runtime_s"]),
                "evaluations": _nanmean(sub["evaluations"]),
                "iterations": _nanmean(sub["iterations"]),
            }
        )
    return pd.DataFrame(rows)


def size_axis(df: pd.DataFrame) -> str:
    """``n_tasks`` if M varies in the store (Scenario A), else ``n_robots`` (Scenario B)."""
    if df.empty:
        return "n_tasks"
    if df["n_tasks"].nunique() == 1 and df["n_robots"].nunique() > 1:
        return "n_robots"
    return "n_tasks"


def paper_layout(table_true: pd.DataFrame, table_paper: pd.DataFrame, group: str, energy: str):
    """Tables 2-3 layout: one row per size, ORE/ARE/WRE per algorithm, true then paper mode."""
    axis = size_axis(table_true)
    label = {"n_tasks": "M", "n_robots": "N"}[axis]
    blocks = []
    for name, table in (("true", table_true), ("paper", table_paper)):
        sub = table[(table["group"] == group) & (table["energy"] == energy)]
        if sub.empty:
            continue
        wide = sub.pivot_table(index=axis, columns="algorithm", values=["ORE", "ARE", "WRE"])
        order = sorted(wide.columns.get_level_values(1).unique(), key=_paper_order)
        cols = [(m, a) for a in order for m in ("ORE", "ARE", "WRE")]
        wide = wide.reindex(columns=cols)
        wide.columns = [f"{name} {a} {m}" for m, a in cols]
        blocks.append(wide)
    if not blocks:
        return pd.DataFrame()
    out = pd.concat(blocks, axis=1)
    sub = table_true[(table_true["group"] == group) & (table_true["energy"] == energy)]
    proven = sub.groupby(axis)[["proven_refs", "instances"]].min()
    gaps = sub.groupby(axis)["ref_gap"].mean()  # the same for every algorithm of a size
    out.insert(0, "certified gap %", [_size_gap(proven, gaps, m) for m in out.index])
    out.insert(0, "true ref", [_ref_kind(proven, m) for m in out.index])
    out.index.name = label
    return out.reset_index()


def _ref_kind(proven: pd.DataFrame, size: Any) -> str:
    if size not in proven.index:
        return "n/a"
    row = proven.loc[size]
    if row["proven_refs"] >= row["instances"]:
        return "optimum"
    return "best known" if row["proven_refs"] == 0 else "mixed"


def _size_gap(proven: pd.DataFrame, gaps: pd.Series, size: Any) -> str:
    if size not in proven.index:
        return "n/a"
    row = proven.loc[size]
    return gap_label(float(gaps.get(size, math.nan)), row["proven_refs"], row["instances"])


def _paper_order(name: str) -> tuple[int, str]:
    """GA, PSO, APSO first, in the source's column order; others after, alphabetically."""
    rank = {"GA": 0, "PSO": 1, "APSO": 2}
    return (rank.get(name.upper(), 3), name)


def time_to_target(incumbents: list[list[float]] | None, target: float | None) -> float:
    """Seconds until the incumbent trace ``[[t, objective], ...]`` first reaches ``target``."""
    if not incumbents or target is None or math.isnan(target):
        return math.nan
    for t, value in incumbents:
        if value <= target:
            return float(t)
    return math.inf


def comparison_table(df: pd.DataFrame, tolerance: float = 0.01) -> pd.DataFrame:
    """Solvers on the same instances: objective, gap to bound, time to reach 1 % of the ref."""
    if df.empty:
        return pd.DataFrame()
    rows = []
    keys = ["instance", "variant", "algorithm", "setting"]
    for point, sub in df.groupby(keys, sort=True):
        ref = sub["ref"].iloc[0]
        target = None if ref is None or pd.isna(ref) else float(ref) * (1 + tolerance)
        reach = [time_to_target(inc, target) for inc in sub["incumbents"]]
        traced = [r for r in reach if not math.isnan(r)]
        bound = sub["ref_bound"].iloc[0]
        bound_f = None if bound is None or pd.isna(bound) else float(bound)
        own_bound = pd.to_numeric(sub["bound"], errors="coerce").max()
        best = _nanmin(sub["objective"])
        rows.append(
            {
                **dict(zip(keys, point, strict=True)),
                "runs": len(sub),
                "feasible": int(sub["objective"].notna().sum()),
                "best": best,
                "mean": _nanmean(sub["objective"]),
                "ref": ref,
                "gap_bound": gap_to_bound(None if math.isnan(best) else best, bound_f),
                "own_bound": own_bound,
                "time_s": _nanmean(sub["runtime_s"]),
                "time_to_1pct_s": _mean_or_inf(traced),
                "traced": bool(traced),
            }
        )
    return pd.DataFrame(rows)


def _mean_or_inf(values: list[float]) -> float:
    """Mean time to target; inf if some run never reached it; NaN if no run had a trace."""
    if not values:
        return math.nan
    return math.inf if any(math.isinf(v) for v in values) else float(np.mean(values))


def _nanmean(values: Any) -> float:
    arr = pd.to_numeric(pd.Series(list(values), dtype="object"), errors="coerce").to_numpy(float)
    arr = arr[np.isfinite(arr)] if arr.size else arr
    return float(arr.mean()) if arr.size else math.nan


def _nanmin(values: Any) -> float:
    arr = pd.to_numeric(pd.Series(list(values), dtype="object"), errors="coerce").to_numpy(float)
    arr = arr[~np.isnan(arr)] if arr.size else arr
    return float(arr.min()) if arr.size else math.nan


def ea_versus_eu(df: pd.DataFrame) -> pd.DataFrame:
    """Mean executed completion time (s) of EA and EU plans per algorithm and size (Fig 14, 17).

    ``EA shorter %`` is (EU - EA) / EU: the source claims about 15 %. ``EU failures`` is the
    mean number of robots that ran flat while executing an EU plan with the reactive rule.
    """
    if df.empty or df["energy"].nunique() < 2:
        return pd.DataFrame()
    axis = size_axis(df)
    data = df.assign(executed_s=pd.to_numeric(df["executed_makespan"], errors="coerce") / 10.0)
    keys = ["group", "algorithm", "setting", axis]
    ex = data.pivot_table(index=keys, columns="energy", values="executed_s", aggfunc="mean")
    if not {"EA", "EU"} <= set(ex.columns):
        return pd.DataFrame()
    fails = data[data["energy"] == "EU"].groupby(keys)["failures"].mean()
    out = pd.DataFrame(
        {
            "EA executed s": ex["EA"],
            "EU executed s": ex["EU"],
            "EA shorter %": (ex["EU"] - ex["EA"]) / ex["EU"] * 100.0,
            "EU failures": fails.reindex(ex.index),
        }
    )
    return out.reset_index()
