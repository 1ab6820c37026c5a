"""``easdst report``: Markdown and HTML from a results store, with CSV and LaTeX of every table.

Sections: runs and references (best known and who found it, best bound and where it came
from, certified gap, proven; then one row per source of the reference when the store has
them); ORE/ARE/WRE per algorithm and size against the true reference
(Eq 32-34) with gap to bound, wall time, evaluations and iterations; the same in the layout of
the source's Tables 2-3, true reference next to paper mode (GA's best); EA versus EU executed
completion time and simulation time over M or N (Fig 14-18); convergence curves; a solver
comparison when exact solvers ran as algorithms (equal wall-time budgets). Runs without a
feasible schedule are counted in every table (``no_schedule``, ``errors``), never dropped.

Outputs in DIR (default: the store's folder): ``report.md``, ``report.html``, ``tables/*.csv``,
``tables/*.tex``, ``figures/*.png`` and ``README.md`` (the commands that made them; a README
written by hand, without the marker line, is left alone).
"""

from __future__ import annotations

import html
import math
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from easdst.bench import figures, study_report
from easdst.bench.metrics import (
    attach_references,
    comparison_table,
    ea_versus_eu,
    error_table,
    gap_label,
    integer_columns,
    paper_layout,
    reference_table,
    runs_frame,
)
from easdst.bench.store import ResultStore

README_MARKER = "<!-- written by easdst report -->"
EXACT_SOLVERS = ("cpsat", "milp", "brute")


@dataclass
class Report:
    """Everything a report shows, as frames; :func:`write_report` renders it."""

    meta: dict[str, str]
    runs: pd.DataFrame
    refs: pd.DataFrame
    true_table: pd.DataFrame
    paper_table: pd.DataFrame
    layouts: dict[str, pd.DataFrame] = field(default_factory=dict)
    comparison: pd.DataFrame = field(default_factory=pd.DataFrame)
    sources: pd.DataFrame = field(default_factory=pd.DataFrame)


def build_report(store_path: str | Path) -> Report:
    """Read a store and compute every table of the report."""
    with ResultStore.open(store_path) as store:
        meta = store.meta()
        refs = store.references()
        sources = store.sources()
        instances = store.instances()
        runs = runs_frame(store.runs(), instances)
    runs = attach_references(runs, refs, paper_solver=_paper_solver(meta), sources=sources)
    true_table = error_table(runs, "ref")
    paper_table = error_table(runs, "paper_ref")
    layouts = {}
    if not true_table.empty:
        for group in sorted(true_table["group"].unique()):
            for energy in ("EA", "EU"):
                lay = paper_layout(true_table, paper_table, group, energy)
                if not lay.empty:
                    layouts[f"{group} {energy}"] = lay
    comparison = pd.DataFrame()
    if not runs.empty and runs["solver"].str.split(":").str[0].isin(EXACT_SOLVERS).any():
        comparison = comparison_table(runs)
    ref_rows = reference_table(runs, refs, sources, instances)
    return Report(
        meta, runs, ref_rows, true_table, paper_table, layouts, comparison, _sources(sources)
    )


def _sources(sources: dict[tuple[str, str], list[Any]]) -> pd.DataFrame:
    """One row per stored reference source, in the order they ran (empty for old stores)."""
    cols = ["instance", "variant", "source", "kind", "status", "objective", "bound"]
    cols += ["runtime_s", "assumes"]
    rows = [{c: getattr(s, c) for c in cols} for key in sorted(sources) for s in sources[key]]
    if not rows:
        return pd.DataFrame()
    return integer_columns(pd.DataFrame(rows, columns=cols), ["objective", "bound"])


def _paper_solver(meta: dict[str, str]) -> str:
    import json

    try:
        return str(json.loads(meta.get("config_normalised", "{}")).get("paper_reference", "ga"))
    except ValueError:
        return "ga"


# ----------------------------------------------------------------------------- rendering
SUMMARY_COLUMNS = [
    "group",
    "algorithm",
    "variant",
    "n_robots",
    "n_tasks",
    "runs",
    "feasible",
    "no_schedule",
    "errors",
    "ORE",
    "ARE",
    "WRE",
    "ref gap %",
    "gap_bound",
    "time_s",
    "evaluations",
    "iterations",
]


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if value is pd.NA:
        return "n/a"
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        if math.isinf(value):
            return "not reached"
        if value == 0 or abs(value) >= 1000:
            return f"{value:.0f}"
        return f"{value:.2g}" if abs(value) < 0.01 else f"{value:.2f}"
    return str(value)


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub-flavoured Markdown table (no tabulate dependency)."""
    if df.empty:
        return "_(no rows)_\n"
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(_fmt(v) for v in row) + " |")
    return "\n".join(lines) + "\n"


def latex_table(df: pd.DataFrame) -> str:
    """LaTeX via pandas (needs jinja2); a hand-written tabular if jinja2 is missing."""
    try:
        return df.to_latex(index=False, float_format="%.2f", na_rep="n/a", escape=True)
    except ImportError:
        cols = " & ".join(str(c).replace("_", r"\_") for c in df.columns)
        body = [
            " & ".join(_fmt(v).replace("_", r"\_") for v in row) + r" \\"
            for row in df.itertuples(index=False)
        ]
        spec = "l" * len(df.columns)
        return "\n".join(
            [rf"\begin{{tabular}}{{{spec}}}", r"\toprule", cols + r" \\", r"\midrule"]
            + body
            + [r"\bottomrule", r"\end{tabular}", ""]
        )


def _save_table(df: pd.DataFrame, name: str, out: Path) -> None:
    tables = out / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    df.to_csv(tables / f"{name}.csv", index=False)
    (tables / f"{name}.tex").write_text(latex_table(df))


def _sections(rep: Report, out: Path, figures_too: bool = True) -> list[tuple[str, str, Any]]:
    """(title, text, payload) where payload is a DataFrame, a figure path or None."""
    meta = rep.meta
    secs: list[tuple[str, str, Any]] = []
    runs = rep.runs
    n = len(runs)
    feas = int(runs["objective"].notna().sum()) if n else 0
    err = int((runs["status"] == "error").sum()) if n else 0
    planned = meta.get("planned_runs", "?")
    secs.append(
        (
            "Runs",
            f"{n} runs stored of {planned} planned; {feas} with a feasible schedule, "
            f"{n - feas - err} without one, {err} errors. Every stored schedule went through "
            f"`easdst.solvers.solve` (verified: "
            f"{int((runs['verified'] == 1).sum()) if n else 0} of "
            f"{int(runs['verified'].notna().sum()) if n else 0} schedules).",
            None,
        )
    )
    if not rep.refs.empty:
        _save_table(rep.refs, "references", out)
        secs.append(
            (
                "References",
                "Per (instance, variant): the best known makespan and who found it (a reference "
                "solver, a run, or a known optimum), the best valid lower bound and which "
                "source gave it (a solver, a rung of the bound ladder; `EU ...`: the EU "
                "relaxation of an EA variant), the certified gap (best known - best bound) / "
                "best known in %, and whether that proves the optimum; then the stored "
                "reference solver's own answer. Times in ds.",
                rep.refs,
            )
        )
    if not rep.sources.empty:
        _save_table(rep.sources, "reference-sources", out)
        secs.append(
            (
                "Reference sources",
                "Every source of every reference, in the order it ran: greedy, the chain's "
                "solvers (each warm-started by the best schedule so far), the bound ladder's "
                "rungs (value in `bound`, what each assumes). Times in ds, runtime in s.",
                rep.sources,
            )
        )
    if not rep.true_table.empty:
        tab = _with_gap_label(rep.true_table)[SUMMARY_COLUMNS]
        _save_table(rep.true_table, "errors-true-reference", out)
        _save_table(rep.paper_table, "errors-paper-mode", out)
        secs.append(
            (
                "Relative errors against the true reference",
                "ORE, ARE, WRE in % (Eq 32-34) against the best known solution; `ref gap %`: "
                "the certified gap of that reference to the best bound (mean over instances; "
                "`opt`: every reference is a proven optimum, so the errors are against the "
                "optimum); gap_bound: best run versus the best proven bound (%); time_s: wall "
                "time per run.",
                tab,
            )
        )
    secs += study_report.sections(runs, out, _save_table, figures_too, meta)  # seeds/size
    for name, lay in rep.layouts.items():
        _save_table(lay, f"tables23-{name.replace('=', '').replace(' ', '-')}", out)
        secs.append(
            (
                f"Tables 2-3 layout, {name}",
                "Left: true reference (`certified gap %`: how far the size's references may lie "
                "above the optimum, mean over its instances; `opt`: all proven). Right (`paper`): the "
                "source's definition, GA's best of the same population group as the reference.",
                lay,
            )
        )
    eaeu = ea_versus_eu(runs)
    if not eaeu.empty:
        _save_table(eaeu, "ea-versus-eu", out)
        secs.append(
            (
                "EA versus EU: executed completion time",
                "Mean executed completion time (s) of the plans; EU plans are executed with the "
                "reactive rule (charge below 10 % of E_max). `EA shorter %`: the source reports "
                "about 15 %. `EU failures`: robots that ran flat, per run.",
                eaeu,
            )
        )
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    groups = sorted(runs["group"].unique()) if n and figures_too else []
    for group in groups:
        for title, fn in (
            ("EA versus EU: executed completion time (Fig 14, 17)", figures.completion_time),
            ("Simulation time (Fig 15, 16, 18)", figures.simulation_time),
            ("Convergence", figures.convergence),
        ):
            path = fn(runs, group, figs)
            if path is not None:
                secs.append((f"{title}, {group}", "", path))
    if not rep.comparison.empty:
        _save_table(rep.comparison, "solver-comparison", out)
        secs.append(
            (
                "Solver comparison (equal wall-time budgets)",
                "Objective and gap to the best bound (%) per solver on the same instances; "
                "time_to_1pct_s: seconds until the solver's incumbent trace is within 1 % of the "
                "reference (n/a: the solver records no trace; not reached: some run never got "
                "there).",
                rep.comparison,
            )
        )
    return secs


def _header(meta: dict[str, str]) -> list[str]:
    return [
        f"# Benchmark report: {meta.get('name', '?')}",
        "",
        meta.get("description", ""),
        "",
        f"- config: `{meta.get('config_path', '')}` (hash `{meta.get('config_hash', '')}`)",
        f"- made by: `{meta.get('command', '')}`",
        f"- created: {meta.get('created', '')}; last bench wall time {meta.get('last_wall_s', '?')} s",
        f"- machine: {meta.get('machine', '')}; easdst {meta.get('easdst_version', '')}",
        *_budget_lines(meta),
        "",
    ]


def _budget_lines(meta: dict[str, str]) -> list[str]:
    """What budget each reference step and algorithm ran under (stores written since issue 32
    record it; older stores print nothing here, so their reports are unchanged)."""
    import json

    if not meta.get("budgets"):
        return []
    budgets = json.loads(meta["budgets"])
    return ["- budgets (SPEC 13):", *(f"    - {k}: {v}" for k, v in budgets.items())]


def write_report(
    store_path: str | Path, out_dir: str | Path | None = None, *, figures_too: bool = True
) -> tuple[Path, Report]:
    """Write report.md, report.html, tables and figures (not with ``figures_too=False``, which
    the tests use to compare tables fast); return the folder and the Report."""
    from easdst.bench.engine import StoreError

    store_path = Path(store_path)
    out = Path(out_dir) if out_dir is not None else store_path.parent
    rep = build_report(store_path)  # the input is known good before the folder is made
    if out.exists() and not out.is_dir():
        raise StoreError("the report folder is a file", file=str(out), field="-o")
    out.mkdir(parents=True, exist_ok=True)
    secs = _sections(rep, out, figures_too)
    md = _header(rep.meta)
    body_html = [f"<h1>Benchmark report: {html.escape(rep.meta.get('name', '?'))}</h1>"]
    body_html += [f"<pre>{html.escape(chr(10).join(_header(rep.meta)[2:]))}</pre>"]
    for title, text, payload in secs:
        md += [f"## {title}", "", text, ""] if text else [f"## {title}", ""]
        body_html += [f"<h2>{html.escape(title)}</h2>", f"<p>{html.escape(text)}</p>"]
        if isinstance(payload, pd.DataFrame):
            md += [markdown_table(payload)]
            body_html.append(payload.to_html(index=False, na_rep="n/a", float_format=_fmt))
        elif isinstance(payload, Path):
            rel = payload.relative_to(out)
            md += [f"![{title}]({rel.as_posix()})", ""]
            body_html.append(f'<img src="{rel.as_posix()}" alt="{html.escape(title)}">')
    (out / "report.md").write_text("\n".join(md))
    (out / "report.html").write_text(_html_page(rep.meta.get("name", "report"), body_html))
    _write_readme(out, store_path, rep.meta)
    return out, rep


def _html_page(title: str, body: list[str]) -> str:
    style = (
        "body{font-family:sans-serif;max-width:1200px;margin:2em auto}"
        "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px}"
        "img{max-width:640px}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
        f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n"
    )


def _write_readme(out: Path, store_path: Path, meta: dict[str, str]) -> None:
    readme = out / "README.md"
    if readme.exists() and README_MARKER not in readme.read_text():
        return
    store_arg = shlex.quote(str(store_path))
    text = [
        README_MARKER,
        f"# {meta.get('name', 'benchmark')}",
        "",
        meta.get("description", ""),
        "",
        "Made by:",
        "",
        "```",
        meta.get("command", f"easdst bench {meta.get('config_path', 'CONFIG')}"),
        f"easdst report {store_arg} -o {shlex.quote(str(out))}",
        "```",
        "",
        f"Config hash `{meta.get('config_hash', '')}`, created {meta.get('created', '')}, "
        f"on {meta.get('machine', '')}. See `report.md` (or `report.html`); every table is also "
        "in `tables/` as CSV and LaTeX.",
        "",
        f"Wall time of the last `easdst bench` invocation on this store: "
        f"{float(meta.get('last_wall_s', 'nan')):.0f} s (references included).",
        "",
    ]
    readme.write_text("\n".join(text))


def console_summary(rep: Report) -> pd.DataFrame:
    """The table ``easdst report`` prints: one row per point, with ORE, ARE and WRE."""
    if rep.true_table.empty:
        return pd.DataFrame()
    cols = ["group", "algorithm", "variant", "n_robots", "n_tasks", "runs", "feasible"]
    return _with_gap_label(rep.true_table)[cols + ["ORE", "ARE", "WRE", "ref gap %", "time_s"]]


def _with_gap_label(table: pd.DataFrame) -> pd.DataFrame:
    """The error table with ``ref gap %``: ``opt`` where every reference of the row is proven,
    else the mean certified gap of its references (:func:`~easdst.bench.metrics.gap_label`)."""
    labels = [
        gap_label(g, p, i)
        for g, p, i in zip(table["ref_gap"], table["proven_refs"], table["instances"], strict=True)
    ]
    return table.assign(**{"ref gap %": labels})
