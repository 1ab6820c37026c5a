"""Every navigation table of the study next to ours, with spread and verdict (issue 18).

Input: the rows of a study store (one per scenario, method, EH flag and seed; see
:mod:`navigation.runner`). Per row of the study's Tables 11, 14, 17-20
(:data:`navigation.source_tables.SOURCE`) this module prints the study's value beside our
mean, standard deviation and ``[min, max]`` over seeds, for the failures, the average path
length and the average harvest (Table 18: also the reward), and a verdict:

- **inside** when the study's value lies in our ``[min, max]`` over seeds (with one seed:
  within 5 % or 0.25 steps, and marked ``1 seed``);
- **outside** otherwise, with the likely reason, tested where it can be:
  - *harvest constants*: the study's light tests override ``reward_EH`` and ``EH_power`` in a
    dict that all its tests share (aliasing), so a run may have used another test's
    constants. We re-score our own paths (stored per trial) with each pair of constants found
    in the study's files (:data:`navigation.source_tables.CANDIDATE_EH`) and name the pairs
    that bring the study's value inside our spread;
  - *20x20 layout assumed* on the 20x20 rows (the study does not publish that layout);
  - *a tenth of the study's PPO timesteps* on PPO rows (see the README);
  - otherwise *not explained*.

Table 12-13 times, the Table 15 parameter test (Q-learning, then PPO: the study prints no
results for it, so ours only) with the selection rule of the study (no failure, no anomaly, no
shorter EH path, then the largest trade-off) against Table 16, the energy-aware reward (optimum, learners, detours) and the three-robot reference come
after.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from dataclasses import replace

from navigation.cases import TABLE15_PPO, TABLE15_Q, family_of, get_scenario, table15_ppo_name
from navigation.evaluate import ratio_results
from navigation.source_tables import (
    CANDIDATE_EH,
    SOURCE,
    SOURCE_TABLE16,
    SOURCE_TIMES,
    Row,
)
from navigation.world import harvest_map

TABLE_TITLES = {
    11: "Table 11: base cases (multi-robot)",
    14: "Table 14: grid sizes with the base cases' budgets",
    17: "Table 17: grid sizes with the Table 16 budgets",
    18: "Table 18: light sources",
    19: "Table 19: reward weights (EH runs only)",
    20: "Table 20: EH range",
}


def group_runs(rows: list[dict]) -> dict[tuple[str, str, bool], list[dict]]:
    """Runs by (scenario, method, EH), each list sorted by seed."""
    out: dict[tuple[str, str, bool], list[dict]] = defaultdict(list)
    for r in rows:
        out[(r["scenario"], r["method"], bool(r["eh"]))].append(r)
    for runs in out.values():
        runs.sort(key=lambda r: r["seed"])
    return dict(out)


def spread(values: list[float]) -> dict:
    """Mean, sample standard deviation (0 for one value), min and max."""
    vals = [float(v) for v in values]
    if not vals:
        return {"n": 0, "mean": math.nan, "sd": math.nan, "min": math.nan, "max": math.nan}
    sd = statistics.stdev(vals) if len(vals) > 1 else 0.0
    return {
        "n": len(vals),
        "mean": statistics.fmean(vals),
        "sd": sd,
        "min": min(vals),
        "max": max(vals),
    }


def inside(value: float, s: dict, tol_abs: float) -> bool:
    """Whether ``value`` lies in ``[min, max]`` (one seed: within ``tol_abs`` or 5 %)."""
    if s["n"] == 0 or math.isnan(s["mean"]):
        return False
    if s["n"] == 1:
        return abs(value - s["mean"]) <= max(tol_abs, 0.05 * abs(value))
    return s["min"] - 1e-9 <= value <= s["max"] + 1e-9


def rescored_eh(run: dict, scenario, reward_eh: float, eh_power: float) -> float:
    """A run's average harvest (over successful starts, per robot) with other constants."""
    sc = replace(scenario, reward=replace(scenario.reward, reward_eh=reward_eh, eh_power=eh_power))
    h = harvest_map(sc)
    good = [t for t in run["trials"] if t["success"]]
    if not good:
        return 0.0
    per = [
        sum(sum(h[tuple(c)] for c in path[1:]) for path in t["paths"]) / len(t["paths"])
        for t in good
    ]
    return sum(per) / len(per)


def _fmt(x, digits: int = 2) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and math.isnan(x):
        return "nan"
    return f"{x:.{digits}f}" if isinstance(x, float) else str(x)


def _cell(s: dict, digits: int = 2) -> str:
    if s["n"] == 0:
        return "-"
    if s["n"] == 1:
        return f"{_fmt(s['mean'], digits)} (1 seed)"
    return f"{_fmt(s['mean'], digits)} ± {_fmt(s['sd'], digits)} [{_fmt(s['min'], digits)}, {_fmt(s['max'], digits)}]"


def _reasons(
    key, src: Row, runs: list[dict], path_ok: bool, eh_ok: bool, fail_ok: bool, exact
) -> str:
    table, name, method, eh = key
    if path_ok and eh_ok and fail_ok:
        return ""
    reasons = []
    sc = get_scenario(name)
    if not path_ok and src.successes and not eh and exact:
        opt = exact[0]["avg_path_length"]
        mean = statistics.fmean(
            [r["avg_path_length"] for r in runs if r["successes"]] or [math.nan]
        )
        if abs(mean - opt) < 0.05 and src.path > opt:
            reasons.append(
                f"ours is the shortest path (the exact optimum's, {opt:.2f}); the study's "
                f"learner was {src.path - opt:.2f} steps longer"
            )
    if not any(r["successes"] for r in runs):
        reasons.append("every start failed in every seed: nothing to compare")
    elif not eh_ok and src.successes:
        hits = []
        for a, b in CANDIDATE_EH:
            if (a, b) == (sc.reward.reward_eh, sc.reward.eh_power):
                continue
            s = spread([rescored_eh(r, sc, a, b) for r in runs])
            if inside(src.eh, s, 0.05):
                hits.append(f"{a:g}/{b:g}")
        if hits:
            reasons.append(
                "EH inside if our paths are scored with reward_EH/power "
                + ", ".join(hits)
                + " (shared-dict aliasing)"
            )
        else:
            reasons.append("EH not matched by any of the study's harvest constants")
    if sc.size == 20:
        reasons.append("20x20 layout assumed")
    if method == "ppo":
        reasons.append("a tenth of the study's PPO timesteps")
    if not reasons:
        reasons.append("not explained")
    return "; ".join(reasons)


def comparison_rows(rows: list[dict]) -> list[dict]:
    """One dict per study row with our spread and the verdicts (the Markdown's content)."""
    runs = group_runs(rows)
    out = []
    for key, src in SOURCE.items():
        table, name, method, eh = key
        mine = runs.get((name, method, eh), [])
        fails = spread([r["failures"] for r in mine])
        path = spread([r["avg_path_length"] for r in mine if r["successes"]])
        harvest = spread([r["avg_eh"] for r in mine if r["successes"]])
        reward = spread([r["avg_reward"] for r in mine if r["successes"]])
        fail_ok = inside(src.failures, fails, 0.5)
        if not mine:
            path_ok = eh_ok = fail_ok = False
        elif src.successes == 0:  # nothing to average: the study's path and EH print as 0
            path_ok = eh_ok = path["n"] == 0
        else:
            path_ok, eh_ok = inside(src.path, path, 0.25), inside(src.eh, harvest, 0.05)
        out.append(
            {
                "table": table,
                "scenario": name,
                "method": method,
                "eh": eh,
                "seeds": len(mine),
                "source": src,
                "failures": fails,
                "path": path,
                "harvest": harvest,
                "reward": reward,
                "verdict": {"failures": fail_ok, "path": path_ok, "eh": eh_ok},
                "reason": (
                    _reasons(key, src, mine, path_ok, eh_ok, fail_ok, runs.get((name, "exact", eh)))
                    if mine
                    else "not run"
                ),
            }
        )
    return out


def _verdict(ok: bool) -> str:
    return "inside" if ok else "**outside**"


def study_tables(rows: list[dict]) -> list[str]:
    """Markdown of Tables 11, 14, 17-20: study value, our mean ± sd [min, max], verdict."""
    lines: list[str] = []
    comp = comparison_rows(rows)
    # rows, path in, EH in, failures in, rows with >= 10 seeds
    counts = {m: [0, 0, 0, 0, 0] for m in ("qlearning", "ppo")}
    for c in comp:
        k = counts[c["method"]]
        k[0] += 1
        k[1] += c["verdict"]["path"]
        k[2] += c["verdict"]["eh"]
        k[3] += c["verdict"]["failures"]
        k[4] += c["seeds"] >= 10
    lines += [
        "## Summary of the verdicts",
        "",
        "| Method | Rows | Rows with >= 10 seeds | Failures inside | Path inside | EH inside |",
        "|---|---|---|---|---|---|",
    ]
    for m, (n, p, e, f, full) in counts.items():
        lines.append(f"| {m} | {n} | {full} | {f} | {p} | {e} |")
    lines.append("")
    for table, title in TABLE_TITLES.items():
        lines += [f"## {title}", ""]
        head = "| Scenario | Method | EH | Seeds | Fail study / ours | Path study | Path ours | Path | EH study | EH ours | EH |"
        if table == 18:
            head += " Reward study | Reward ours |"
        head += " Likely reason |"
        lines += [head, "|" + "---|" * (head.count("|") - 1)]
        for c in comp:
            if c["table"] != table:
                continue
            src, v = c["source"], c["verdict"]
            cells = [
                c["scenario"],
                c["method"],
                "EH" if c["eh"] else "No EH",
                str(c["seeds"]),
                f"{src.failures} / {_fmt(c['failures']['mean'], 1)}"
                + ("" if v["failures"] else " (**outside**)"),
                _fmt(src.path),
                _cell(c["path"]),
                _verdict(v["path"]),
                _fmt(src.eh),
                _cell(c["harvest"]),
                _verdict(v["eh"]),
            ]
            if table == 18:
                cells += [_fmt(src.reward), _cell(c["reward"])]
            cells.append(c["reason"])
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        lines += _ratio_lines(table, rows)
    return lines


def _ratio_lines(table: int, rows: list[dict]) -> list[str]:
    """The study's anomaly / EH ratio / path ratio / trade-off, from our seed means."""
    runs = group_runs(rows)
    names = sorted({k[1] for k in SOURCE if k[0] == table})
    out = ["Ratios from our seed means (anomaly, EH ratio %, path ratio %, trade-off %):", ""]
    for name in names:
        for method in ("qlearning", "ppo"):
            pair = [runs.get((name, method, eh), []) for eh in (False, True)]
            if not all(pair):
                continue
            r = ratio_results(seed_means(pair[0]), seed_means(pair[1]))
            out.append(
                f"- {name} {method}: anomaly {r['anomaly']}, EH {_fmt(r['eh_ratio'], 1)} %, "
                f"path {_fmt(r['path_ratio'], 1)} %, trade-off {_fmt(r['trade_off'], 1)} %"
            )
    return out + [""]


def times_table(rows: list[dict]) -> list[str]:
    """Tables 12-13: build / train / test seconds, the study's beside our mean over seeds."""
    runs = group_runs(rows)
    lines = [
        "## Tables 12-13: build / train / test times (s)",
        "",
        "Ours are means over seeds of runs trained in this study (not loaded from the cache); "
        "the machine was shared (load in the README).",
        "",
        "| Scenario | Method | EH | Study build | Ours build | Study train | Ours train | Study test | Ours test |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (name, method, eh), (b, t, s) in SOURCE_TIMES.items():
        mine = [r for r in runs.get((name, method, eh), []) if not r["cached"]]
        trained = [
            r["extra"].get("trained_s", r["train_s"]) for r in runs.get((name, method, eh), [])
        ]
        build = spread([r["build_s"] for r in mine] or [math.nan])
        test = spread([r["test_s"] for r in runs.get((name, method, eh), [])] or [math.nan])
        train = spread(trained or [math.nan])
        lines.append(
            f"| {name} | {method} | {'EH' if eh else 'No EH'} | {b:.2e} | {build['mean']:.2e} | {t:.3f} "
            f"| {_fmt(train['mean'], 3)} | {s:.2e} | {test['mean']:.2e} |"
        )
    return lines + [""]


def seed_means(runs: list[dict]) -> dict[str, float]:
    """Mean path and harvest over the seeds with at least one success (as in the tables)."""
    good = [r for r in runs if r["successes"]] or runs
    return {k: statistics.fmean([r[k] for r in good]) for k in ("avg_eh", "avg_path_length")}


def selection(pair: list[list[dict]]) -> dict:
    """Table 15's selection rule on the (no EH, EH) runs of one budget, from our seed means.

    ``kept`` when no seed fails from any start, the EH run harvests more than the no-EH run
    (no anomaly) and the EH path is not shorter; the study then takes the largest trade-off.
    """
    fails = [sum(r["failures"] for r in p) for p in pair]
    mean = [seed_means(p) for p in pair]
    ratio = ratio_results(mean[0], mean[1])
    kept = (
        sum(fails) == 0
        and not ratio["anomaly"]
        and mean[1]["avg_path_length"] >= mean[0]["avg_path_length"]
    )
    return {"fails": fails, "mean": mean, "ratio": ratio, "kept": kept}


def _best(best: tuple | None, sel: dict, budget: tuple) -> tuple | None:
    if sel["kept"] and (best is None or sel["ratio"]["trade_off"] > best[0]):
        return (sel["ratio"]["trade_off"], *budget)
    return best


_RULE = (
    "The study's rule: drop combinations with a failure, an anomaly (EH harvest <= no-EH "
    "harvest) or an EH path shorter than the no-EH path; then take the largest trade-off "
    "(EH ratio / path ratio), here from our means over seeds (path and harvest over the "
    "seeds with a success; failures summed over seeds)."
)


def table15(rows: list[dict]) -> list[str]:
    """Table 15's Q-learning grid, the study's selection rule, and Table 16's choice."""
    runs = group_runs(rows)
    lines = [
        "## Tables 15-16: the grid parameter test (Q-learning)",
        "",
        "Every (episodes, max steps) pair of Table 15, with and without EH, over our seeds. "
        + _RULE,
        "",
        "| Grid | Robots | Episodes | Max steps | Seeds | Failures (no EH / EH) | Path no EH | Path EH | EH no EH | EH with EH | Trade-off % | Kept |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    chosen: dict[tuple[int, int], tuple[float, int, int] | None] = {}
    for (size, robots), (episodes, steps) in TABLE15_Q.items():
        best: tuple | None = None
        for e in episodes:
            for m in steps:
                base = "grid5" if size == 5 else "grid20"
                name = f"t15-{base}-r{robots}-e{e}-m{m}"
                pair = [runs.get((name, "qlearning", eh), []) for eh in (False, True)]
                if not all(pair):
                    continue
                sel = selection(pair)
                best = _best(best, sel, (e, m))
                fails, mean, ratio = sel["fails"], sel["mean"], sel["ratio"]
                lines.append(
                    f"| {size} | {robots} | {e} | {m} | {len(pair[0])} | {fails[0]} / {fails[1]} "
                    f"| {_fmt(mean[0]['avg_path_length'])} | {_fmt(mean[1]['avg_path_length'])} "
                    f"| {_fmt(mean[0]['avg_eh'])} | {_fmt(mean[1]['avg_eh'])} | {_fmt(ratio['trade_off'], 1)} | {'yes' if sel['kept'] else 'no'} |"
                )
        chosen[(size, robots)] = best
    lines += [
        "",
        "| Grid | Robots | Table 16 (episodes, max steps) | Our rule's choice | Trade-off % |",
        "|---|---|---|---|---|",
    ]
    for key, (_, e, m) in SOURCE_TABLE16.items():
        got = chosen.get(key)
        ours = f"{got[1]}, {got[2]}" if got else "none kept"
        lines.append(
            f"| {key[0]} | {key[1]} | {e}, {m} | {ours} | {_fmt(got[0], 1) if got else '-'} |"
        )
    return lines + [""]


def table15_ppo(rows: list[dict]) -> list[str]:
    """Table 15's PPO column: every total-timesteps budget, the rule, Table 16's choice.

    The study's Table 15 lists the budgets it tried, not their results, so only ours are
    shown. Each budget is trained at the fraction of it that the runs record
    (``extra["timesteps"]``); the Table 16 budget is the Table 17 scenario itself.
    """
    runs = group_runs(rows)
    lines = [
        "## Tables 15-16: the grid parameter test (PPO)",
        "",
        "Every total-timesteps budget of Table 15's PPO column, with and without EH, over "
        "our seeds; each trained at the timesteps in the `Trained` column (a tenth of the "
        "study's budget, at least one 2048-step SB3 rollout: so 10k and 20k both train 2048 "
        "steps; see the README). The study's Table 15 prints the budgets it tried but none of "
        "their results, so there is no study value to set beside ours. " + _RULE,
        "",
        "| Grid | Robots | Study timesteps | Trained | Seeds | Failures per seed (no EH / EH) | Path no EH | Path EH | EH no EH | EH with EH | Trade-off % | Kept |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    chosen: dict[tuple[int, int], tuple | None] = {}
    fewest: dict[tuple[int, int], tuple[float, int] | None] = {}
    for (size, robots), budgets in TABLE15_PPO.items():
        best: tuple | None = None
        least: tuple[float, int] | None = None
        for t in budgets:
            name = table15_ppo_name(size, robots, t)
            pair = [runs.get((name, "ppo", eh), []) for eh in (False, True)]
            if not all(pair):
                lines.append(
                    f"| {size} | {robots} | {t} | - | {len(pair[0])} / {len(pair[1])} "
                    "| not run |  |  |  |  |  |  |"
                )
                continue
            sel = selection(pair)
            best = _best(best, sel, (t,))
            fails = [spread([r["failures"] for r in p]) for p in pair]
            total = fails[0]["mean"] + fails[1]["mean"]
            if least is None or total < least[0]:
                least = (total, t)
            good = [[r for r in p if r["successes"]] for p in pair]
            cells = [
                _cell(spread([r[k] for r in g]))
                for k in ("avg_path_length", "avg_eh")
                for g in good
            ]
            trained = sorted({r["extra"].get("timesteps") for r in pair[0] + pair[1]})
            lines.append(
                f"| {size} | {robots} | {t} | {', '.join(str(x) for x in trained)} "
                f"| {len(pair[0])} / {len(pair[1])} "
                f"| {_fmt(fails[0]['mean'], 1)} / {_fmt(fails[1]['mean'], 1)} "
                f"| {cells[0]} | {cells[1]} | {cells[2]} | {cells[3]} "
                f"| {_fmt(sel['ratio']['trade_off'], 1)} | {'yes' if sel['kept'] else 'no'} |"
            )
        chosen[(size, robots)] = best
        fewest[(size, robots)] = least
    lines += [
        "",
        "`Fewest failures`: the budget with the fewest failures per seed (no EH + EH), the "
        "rule's first criterion alone, for when no budget is kept.",
        "",
        "| Grid | Robots | Table 16 (timesteps) | Our rule's choice | Trade-off % | Fewest failures |",
        "|---|---|---|---|---|---|",
    ]
    for key, (t16, _, _) in SOURCE_TABLE16.items():
        got, least = chosen.get(key), fewest.get(key)
        lines.append(
            f"| {key[0]} | {key[1]} | {t16} | {got[1] if got else 'none kept'} "
            f"| {_fmt(got[0], 1) if got else '-'} "
            f"| {f'{least[1]} ({_fmt(least[0], 1)} per seed)' if least else '-'} |"
        )
    return lines + [""]


def families(rows: list[dict]) -> set[str]:
    """Scenario families present in ``rows``."""
    return {family_of(r["scenario"]) for r in rows}


# ------------------------------------------------------------------ beyond the study
def _trial(d: dict):
    from navigation.evaluate import Trial

    fields = {k: v for k, v in d.items() if k not in ("success", "total_reward")}
    fields["start"] = [tuple(c) for c in fields["start"]]
    return Trial(**fields)


def gap_pct(run: dict, reference: dict, key: str = "claimed") -> float:
    """Mean over starts of (reference - ours) / |reference|, in % (reference per start)."""
    refs = reference["extra"].get(key) or [t["total_reward"] for t in reference["trials"]]
    gaps = [
        (ref - mine["total_reward"]) / abs(ref) * 100 if ref else 0.0
        for mine, ref in zip(run["trials"], refs, strict=True)
    ]
    return sum(gaps) / len(gaps)


def _learner_cells(runs: dict, name: str, eh: bool, exact: dict, key: str = "claimed") -> list[str]:
    cells = []
    for method in ("qlearning", "ppo"):
        mine = runs.get((name, method, eh), [])
        if not mine:
            cells.append("-")
            continue
        succ = spread([r["successes"] for r in mine])
        gap = spread([gap_pct(r, exact, key) for r in mine])
        flat = sum(
            r["extra"].get("flat", 0) or sum(sum(t.get("flat", [])) for t in r["trials"])
            for r in mine
        )
        cells.append(
            f"{len(mine)} seed(s): succ {_fmt(succ['mean'], 1)}, gap {_cell(gap, 1)} %, flat {flat}"
        )
    return cells


def energy_section(rows: list[dict]) -> list[str]:
    """The energy-aware reward on every study scenario: optimum, detours, learners."""
    from navigation.detours import detour_rows

    runs = group_runs(rows)
    names = sorted({r["scenario"] for r in rows if r["scenario"].startswith("energy-")})
    lines = [
        "## The energy-aware reward on every scenario of the study",
        "",
        "Objective `energy` with a battery (12 units, 8 at the start, 1 per step, charge = the "
        "study's harvest rounded down): reward 100 at the goal, -1 per step, +1 per unit gained "
        "(-1 per unit spent), -100 for running flat. Per scenario: the optimum's successes, "
        "its mean path `L` and the study-reward optimum's mean path (EH on) for contrast; "
        "`L0` the plain shortest path (BFS), `LS` the shortest path that never runs flat; "
        "`max L-LS` the longest detour, which must be paid for by the energy it leaves at the "
        "goal, `c (L - LS) <= v (B - BS)` (`pays`: per robot and start, then summed over the "
        "robots of each start whose S paths do not meet; with several robots only the sum "
        "is implied by optimality: the joint optimum may lengthen one robot's path to "
        "shorten another's; `meet`: some start's S paths meet, where neither check is "
        "implied).",
        "",
        "| Scenario | Reference | Opt succ | Opt L | Study-reward opt L | L0 | LS | max L-LS | Pays | S paths meet | Q-learning | PPO |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in names:
        exact = runs.get((name, "exact", True), [None])[0]
        if exact is None:
            continue
        sc = get_scenario(name)
        trials = [_trial(t) for t in exact["trials"]]
        det = detour_rows(sc, trials)
        study = runs.get((name.removeprefix("energy-"), "exact", True), [None])[0]
        statuses = exact["extra"].get("status", [])
        proven = sum(st == "optimal" for st in statuses)
        ref = "exact DP" if exact["extra"].get("solver") == "dp" else f"bounds ({proven}/10 proven)"
        key = "claimed" if exact["extra"].get("solver") == "dp" else "upper"
        ls = [d["LS"] for d in det if d["LS"] is not None]
        extra = [d["L"] - d["LS"] for d in det if d["LS"] is not None and d["reached"]]
        pays = [d["pays"] for d in det if d["pays"] is not None]
        c, v = sc.energy.step_cost, sc.energy.energy_value
        totals = []  # per start whose S paths do not meet: the summed inequality
        for k in {d["start"] for d in det}:
            ds = [d for d in det if d["start"] == k]
            if any(d["meet"] or d["LS"] is None or not d["reached"] for d in ds):
                continue
            lhs = sum(c * (d["L"] - d["LS"]) for d in ds)
            totals.append(lhs <= sum(v * (d["B"] - d["BS"]) for d in ds) + 1e-9)
        lines.append(
            "| "
            + " | ".join(
                [
                    name,
                    ref,
                    f"{exact['successes']}/10",
                    _fmt(exact["avg_path_length"]),
                    _fmt(study["avg_path_length"]) if study else "-",
                    _fmt(statistics.fmean([d["L0"] for d in det])),
                    _fmt(statistics.fmean(ls)) if ls else "-",
                    str(max(extra)) if extra else "-",
                    f"{sum(pays)}/{len(pays)} robots, {sum(totals)}/{len(totals)} starts",
                    str(any(d["meet"] for d in det)),
                    *_learner_cells(runs, name, True, exact, key),
                ]
            )
            + " |"
        )
    return lines + [""]


def three_robot_section(rows: list[dict]) -> list[str]:
    """Three robots: the exact joint DP (study reward) and the bounds (energy reward)."""
    runs = group_runs(rows)
    lines = [
        "## Three robots (beyond the study)",
        "",
        "`r3-grid5`: the 5x5 case with a third robot; the reference is the exact joint DP over "
        "(cell, cell, cell) x step (13,824 joint states). `energy-r3-grid5` adds the battery: "
        "(24 cells x 13 levels)^3 = 30M joint states are beyond the exact DP, so the reference "
        "is the pair of bounds (upper: the sum of each robot's relaxed single-robot optimum; "
        "lower: the robots' separate optimal plans executed together). Gaps are to the "
        "optimum (DP) or to the upper bound (bounds; the gap to the optimum is at most this).",
        "",
        "| Scenario | EH | Reference | Ref. mean reward | Upper bound mean | Q-learning | PPO |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, eh in (("r3-grid5", False), ("r3-grid5", True), ("energy-r3-grid5", True)):
        exact = runs.get((name, "exact", eh), [None])[0]
        if exact is None:
            continue
        upper = exact["extra"].get("upper") or exact["extra"]["claimed"]
        status = set(exact["extra"].get("status", []))
        key = "claimed" if status == {"optimal"} else "upper"
        lines.append(
            f"| {name} | {'EH' if eh else 'No EH'} | {'exact DP' if key == 'claimed' else 'bounds'} "
            f"| {_fmt(exact['mean_total_reward'])} | {_fmt(statistics.fmean(upper))} | "
            + " | ".join(_learner_cells(runs, name, eh, exact, key))
            + " |"
        )
    return lines + [""]


CSV_COLUMNS = (
    "scenario", "method", "eh", "seed", "failures", "successes", "avg_path_length", "avg_eh",
    "avg_reward", "mean_total_reward", "train_s", "cached",
)  # fmt: skip


def write_csv(rows: list[dict], path) -> None:
    """One line per run with its summary metrics (the compact companion of the store)."""
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([*CSV_COLUMNS, "flat", "trained_s", "solver"])
        for r in rows:
            flat = sum(sum(t.get("flat", [])) for t in r["trials"])
            extra = r.get("extra", {})
            w.writerow(
                [r[c] for c in CSV_COLUMNS]
                + [flat, extra.get("trained_s", ""), extra.get("solver", "")]
            )


def write_tables(rows: list[dict], out, header: list[str] | None = None):
    """Write ``tables.md`` (every table of the study, then the additions) and ``runs.csv``;
    returns the path of ``tables.md``."""
    from pathlib import Path

    lines = ["# Navigation: every table of the study, with spread and verdicts", ""]
    lines += header or []
    lines += study_tables(rows) + times_table(rows) + table15(rows) + table15_ppo(rows)
    lines += energy_section(rows) + three_robot_section(rows)
    path = Path(out) / "tables.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    write_csv(rows, Path(out) / "runs.csv")
    return path
