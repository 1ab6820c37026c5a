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
  - *reduced PPO budget* on PPO rows (fewer seeds and timesteps than the study, see the
    README);
  - otherwise *not explained*.

Table 12-13 times, the Table 15 parameter test (Q-learning) with the selection rule of the
study (no failure, no anomaly, no shorter EH path, then the largest trade-off) against Table
16, the energy-aware reward (optimum, learners, detours) and the three-robot reference come
after.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from dataclasses import replace

from navigation.cases import TABLE15_Q, family_of, get_scenario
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


def _reasons(key, src: Row, runs: list[dict], path_ok: bool, eh_ok: bool, fail_ok: bool) -> str:
    table, name, method, _ = key
    if path_ok and eh_ok and fail_ok:
        return ""
    reasons = []
    sc = get_scenario(name)
    if not eh_ok and src.successes:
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
        reasons.append("reduced PPO budget")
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
        if src.successes == 0:  # nothing to average: the study's path and EH print as 0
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
                "reason": _reasons(key, src, mine, path_ok, eh_ok, fail_ok) if mine else "not run",
            }
        )
    return out


def _verdict(ok: bool) -> str:
    return "inside" if ok else "**outside**"


def study_tables(rows: list[dict]) -> list[str]:
    """Markdown of Tables 11, 14, 17-20: study value, our mean ± sd [min, max], verdict."""
    lines: list[str] = []
    comp = comparison_rows(rows)
    counts = {m: [0, 0, 0, 0] for m in ("qlearning", "ppo")}  # rows, path in, EH in, fail in
    for c in comp:
        k = counts[c["method"]]
        k[0] += 1
        k[1] += c["verdict"]["path"]
        k[2] += c["verdict"]["eh"]
        k[3] += c["verdict"]["failures"]
    lines += [
        "## Summary of the verdicts",
        "",
        "| Method | Rows | Failures inside | Path inside | EH inside |",
        "|---|---|---|---|---|",
    ]
    for m, (n, p, e, f) in counts.items():
        lines.append(f"| {m} | {n} | {f} | {p} | {e} |")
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
            mean = [
                {
                    "avg_eh": statistics.fmean([r["avg_eh"] for r in p]),
                    "avg_path_length": statistics.fmean([r["avg_path_length"] for r in p]),
                }
                for p in pair
            ]
            r = ratio_results(mean[0], mean[1])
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


def table15(rows: list[dict]) -> list[str]:
    """Table 15's Q-learning grid, the study's selection rule, and Table 16's choice."""
    runs = group_runs(rows)
    lines = [
        "## Tables 15-16: the grid parameter test (Q-learning)",
        "",
        "Every (episodes, max steps) pair of Table 15, with and without EH, over our seeds. The "
        "study's rule: drop combinations with a failure, an anomaly (EH harvest <= no-EH "
        "harvest) or an EH path shorter than the no-EH path; then take the largest trade-off "
        "(EH ratio / path ratio). PPO's half of Table 15 was not rerun (budget, see README).",
        "",
        "| Grid | Robots | Episodes | Max steps | Seeds | Failures (no EH / EH) | Path no EH | Path EH | EH no EH | EH with EH | Trade-off % | Kept |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    chosen: dict[tuple[int, int], tuple[float, int, int] | None] = {}
    for (size, robots), (episodes, steps) in TABLE15_Q.items():
        best: tuple[float, int, int] | None = None
        for e in episodes:
            for m in steps:
                base = "grid5" if size == 5 else "grid20"
                name = f"t15-{base}-r{robots}-e{e}-m{m}"
                pair = [runs.get((name, "qlearning", eh), []) for eh in (False, True)]
                if not all(pair):
                    continue
                fails = [sum(r["failures"] for r in p) for p in pair]
                mean = [
                    {k: statistics.fmean([r[k] for r in p]) for k in ("avg_eh", "avg_path_length")}
                    for p in pair
                ]
                ratio = ratio_results(mean[0], mean[1])
                kept = (
                    sum(fails) == 0
                    and not ratio["anomaly"]
                    and mean[1]["avg_path_length"] >= mean[0]["avg_path_length"]
                )
                if kept and (best is None or ratio["trade_off"] > best[0]):
                    best = (ratio["trade_off"], e, m)
                lines.append(
                    f"| {size} | {robots} | {e} | {m} | {len(pair[0])} | {fails[0]} / {fails[1]} "
                    f"| {_fmt(mean[0]['avg_path_length'])} | {_fmt(mean[1]['avg_path_length'])} "
                    f"| {_fmt(mean[0]['avg_eh'])} | {_fmt(mean[1]['avg_eh'])} | {_fmt(ratio['trade_off'], 1)} | {'yes' if kept else 'no'} |"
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


def families(rows: list[dict]) -> set[str]:
    """Scenario families present in ``rows``."""
    return {family_of(r["scenario"]) for r in rows}
