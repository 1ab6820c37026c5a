"""Markdown report of a navigation study: Tables 11-20 plus the gap to the exact optimum.

For each scenario family (the source's Table 11, 17, 18, 19, 20) and robot count, one table
with a row per learner and EH setting: failures, successes, average path length, reward and
harvest (over successful starts, per robot), and for the EH row the anomaly, EH ratio, path
ratio and trade-off against the no-EH row (the study's ``generate_ratio_results``). The
columns beyond the study compare each run with the exact optimum of the *same* reward
(:mod:`navigation.optimal`): the optimum's mean total reward per start, the learner's mean
reward gap in % of it, how many starts the learner's reward exceeds the optimum (a bug if not
0), and the optimum's average harvest and path length. A second table gives the build / train
/ test times of Tables 12-13.
"""

from __future__ import annotations

import math
from pathlib import Path

from navigation.cases import FAMILY_TABLE, get_scenario
from navigation.evaluate import ratio_results
from navigation.render import render_png, render_text

#: The source's Table 11 (base cases): (failures, successes, path, EH) per method / EH / robots.
SOURCE_TABLE_11 = {
    (1, "qlearning", False): (0, 10, 6.8, 3.61),
    (1, "qlearning", True): (0, 10, 8.6, 10.12),
    (1, "ppo", False): (0, 10, 6.8, 3.09),
    (1, "ppo", True): (0, 10, 10.6, 13.15),
    (2, "qlearning", False): (0, 10, 7.9, 3.66),
    (2, "qlearning", True): (0, 10, 7.9, 3.67),
    (2, "ppo", False): (0, 10, 13.15, 3.62),
    (2, "ppo", True): (0, 10, 12.55, 8.27),
}


def _fmt(x, digits: int = 2) -> str:
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        return "nan" if math.isnan(x) else f"{x:.{digits}f}"
    return str(x)


def gap_to_optimum(run: dict, exact: dict | None) -> dict:
    """Mean reward gap (%), starts above the optimum, and the optimum's averages."""
    if exact is None:
        return {
            "opt_reward": float("nan"),
            "gap_pct": float("nan"),
            "above_opt": "-",
            "opt_eh": float("nan"),
            "opt_path": float("nan"),
        }
    gaps, above = [], 0
    for mine, best in zip(run["trials"], exact["trials"], strict=True):
        opt = best["total_reward"]
        gaps.append((opt - mine["total_reward"]) / abs(opt) * 100 if opt else 0.0)
        above += mine["total_reward"] > opt + 1e-6
    return {
        "opt_reward": exact["mean_total_reward"],
        "gap_pct": sum(gaps) / len(gaps),
        "above_opt": above,
        "opt_eh": exact["avg_eh"],
        "opt_path": exact["avg_path_length"],
    }


HEAD = (
    "| Method | EH | Failures | Successes | Avg path | Avg reward | Avg EH | Anomaly | EH ratio % "
    "| Path ratio % | Trade-off % | Opt reward | Gap % | Above opt | Opt EH | Opt path |"
)


def _scenario_table(runs: dict, name: str) -> list[str]:
    lines = [HEAD, "|" + "---|" * (HEAD.count("|") - 1)]
    for method in ("qlearning", "ppo", "exact"):
        pair = {eh: runs.get((name, method, eh)) for eh in (False, True)}
        no_eh, with_eh = pair[False], pair[True]
        ratios = ratio_results(no_eh, with_eh) if no_eh and with_eh else None
        for eh in (False, True):
            run = pair[eh]
            if run is None:
                continue
            gap = gap_to_optimum(run, runs.get((name, "exact", eh))) if method != "exact" else {}
            r = ratios if (eh and ratios) else {}
            cells = [
                method,
                "EH" if eh else "No EH",
                run["failures"],
                run["successes"],
                run["avg_path_length"],
                run["avg_reward"],
                run["avg_eh"],
                r.get("anomaly", ""),
                r.get("eh_ratio", ""),
                r.get("path_ratio", ""),
                r.get("trade_off", ""),
                gap.get("opt_reward", ""),
                gap.get("gap_pct", ""),
                gap.get("above_opt", ""),
                gap.get("opt_eh", ""),
                gap.get("opt_path", ""),
            ]
            lines.append("| " + " | ".join(_fmt(c) for c in cells) + " |")
    return lines


def _source_comparison(runs: dict) -> list[str]:
    lines = [
        "## Base cases next to the source's Table 11",
        "",
        "| Robots | Method | EH | Source fail/succ | Ours fail/succ | Source path | Ours path | Source EH | Ours EH |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (robots, method, eh), (sf, ss, sp, se) in SOURCE_TABLE_11.items():
        run = runs.get((f"base{robots}", method, eh))
        if run is None:
            continue
        lines.append(
            f"| {robots} | {method} | {'EH' if eh else 'No EH'} | {sf}/{ss} | {run['failures']}/{run['successes']} "
            f"| {sp} | {_fmt(run['avg_path_length'])} | {se} | {_fmt(run['avg_eh'])} |"
        )
    return lines + [""]


def _times_table(rows: list[dict]) -> list[str]:
    lines = [
        "## Build / train / test times (Tables 12-13), seconds",
        "",
        "| Scenario | Method | EH | Build | Train | Test | From cache (trained in) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cached = f"yes ({_fmt(r['extra'].get('trained_s', 0.0))})" if r["cached"] else "no"
        lines.append(
            f"| {r['scenario']} | {r['method']} | {'EH' if r['eh'] else 'No EH'} | {r['build_s']:.2e} "
            f"| {r['train_s']:.3f} | {r['test_s']:.2e} | {cached} |"
        )
    return lines + [""]


def _lookup(scenarios: dict | None):
    def find(name: str):
        if scenarios and name in scenarios:
            return scenarios[name]
        return get_scenario(name)

    return find


def write_report(
    rows: list[dict],
    out: Path,
    pictures: tuple[str, ...] = ("base1", "base2"),
    known: dict | None = None,
) -> Path:
    """Write ``report.md``, ``paths/*.txt`` (every trial) and a few ``paths/*.png``.

    With several seeds per run only the lowest seed's run enters these per-scenario tables
    and path files (the spread over seeds is :mod:`navigation.tables`' job), and Table 15's
    ``t15-*`` budget variants are left out of the path files. ``known`` maps names to :class:`Scenario` objects not known by name (scenario files).
    """
    stored = {}
    for r in rows:
        if r["scenario"] not in stored and "scenario" in r.get("extra", {}):
            from navigation.scenario_file import scenario_from_dict

            stored[r["scenario"]] = scenario_from_dict(r["extra"]["scenario"])
    find = _lookup({**stored, **(known or {})})
    first = min((r["seed"] for r in rows), default=0)
    rows = [r for r in rows if r["seed"] == first or r["method"] == "exact"]
    runs = {(r["scenario"], r["method"], r["eh"]): r for r in rows}
    scenarios = sorted({r["scenario"] for r in rows}, key=lambda s: (_family_rank(s), s))
    lines = ["# Energy-harvesting-aware navigation: results", ""]
    lines += _source_comparison(runs)
    current = None
    for name in scenarios:
        family = r_family(name)
        if family != current:
            lines += [f"## {FAMILY_TABLE.get(family, family)}", ""]
            current = family
        sc = find(name)
        lines += [
            f"### {name}: {sc.size}x{sc.size}, {sc.n_robots} robot(s), {len(sc.lights)} lights, w={sc.reward_weight}, range {sc.eh_range}",
            "",
        ]
        lines += _scenario_table(runs, name) + [""]
    lines += _times_table(rows)
    out.mkdir(parents=True, exist_ok=True)
    (out / "report.md").write_text("\n".join(lines) + "\n")
    _write_paths(rows, out / "paths", pictures, find)
    return out / "report.md"


def _family_rank(name: str) -> int:
    family = r_family(name)
    return list(FAMILY_TABLE).index(family) if family in FAMILY_TABLE else len(FAMILY_TABLE)


def r_family(name: str) -> str:
    """The family of a scenario name (``base``, ``grid``, ...)."""
    from navigation.cases import family_of

    return family_of(name)


def _write_paths(rows: list[dict], out: Path, pictures: tuple[str, ...], find) -> None:
    out.mkdir(parents=True, exist_ok=True)
    by_scenario: dict[str, list[dict]] = {}
    for r in rows:
        if not r["scenario"].startswith("t15-"):
            by_scenario.setdefault(r["scenario"], []).append(r)
    for name, runs in by_scenario.items():
        sc = find(name)
        text = []
        for r in sorted(runs, key=lambda r: (r["method"], r["eh"])):
            for k, trial in enumerate(r["trials"][:3]):
                text.append(
                    f"== {r['method']} {'EH' if r['eh'] else 'No EH'} start {trial['start']} "
                    f"reward {trial['total_reward']:.3f} EH {sum(trial['eh']):.3f} steps {trial['steps']}"
                )
                text.append(render_text(sc, trial["paths"]))
                if name in pictures and k == 0 and r["method"] in ("qlearning", "exact"):
                    tag = f"{name}-{r['method']}-{'eh' if r['eh'] else 'noeh'}"
                    render_png(sc, trial["paths"], out / f"{tag}.png", title=tag)
        (out / f"{name}.txt").write_text("\n".join(text))
