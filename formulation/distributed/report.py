"""Tables, the per-round trace CSV and the gap-versus-bytes plot of a swarm study (SPEC 9).

Files written into the output directory:

- ``summary.csv``: every run (one row each, the store's columns without the trace);
- ``summary.md``: mean over seeds per method and update rule, for the base instances and for
  each sweep point;
- ``trace.csv``: the per-round trace of every distributed run (``run, instance, label, sweep,
  sweep_value, round, time_s, objective, violations, messages, bytes``; pyDCOP's
  ``--run_metrics`` shape);
- ``gap_vs_bytes.png``: mean gap (%) against mean bytes per method (matplotlib Agg);
- ``sweeps.png``: gap against the exchange period, the sensing noise and the forecast error.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

# The columns of summary.csv, in order (one per field of a study row; the trace is separate).
COLUMNS = {
    "study": "TEXT",
    "instance": "TEXT",
    "seed": "INTEGER",
    "devices": "INTEGER",
    "slots": "INTEGER",
    "sweep": "TEXT",
    "sweep_value": "REAL",
    "method": "TEXT",
    "rule": "TEXT",
    "label": "TEXT",
    "status": "TEXT",
    "objective": "INTEGER",
    "reference": "REAL",
    "gap": "REAL",
    "messages": "INTEGER",
    "plan_messages": "INTEGER",
    "gain_messages": "INTEGER",
    "bytes": "INTEGER",
    "rounds": "INTEGER",
    "staleness": "REAL",
    "belief_error": "REAL",
    "overhead_energy": "INTEGER",
    "observations": "INTEGER",
    "brownouts": "INTEGER",
    "dropped": "INTEGER",
    "solve_s": "REAL",
    "local_solve_median_s": "REAL",
    "local_solve_max_s": "REAL",
    "trace": "TEXT",
}

SUMMARY_COLUMNS = (
    "label",
    "objective",
    "gap_pct",
    "messages",
    "bytes",
    "rounds",
    "staleness",
    "belief_error",
    "overhead_energy",
    "brownouts",
    "dropped",
    "solve_s",
)


def _mean(values: list) -> float:
    vals = [
        float(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))
    ]
    return sum(vals) / len(vals) if vals else float("nan")


def aggregate(rows: list[dict], sweep: str = "base") -> list[dict]:
    """Mean over seeds of each label within one sweep (``base`` by default)."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        if r["sweep"] == sweep:
            groups[(r["label"], r["sweep_value"])].append(r)
    out = []
    for (label, value), rs in groups.items():
        agg = {"label": label, "sweep_value": value, "runs": len(rs)}
        for c in SUMMARY_COLUMNS[1:]:
            src = "gap" if c == "gap_pct" else c
            agg[c] = _mean([r[src] for r in rs]) * (100.0 if c == "gap_pct" else 1.0)
        out.append(agg)
    order = {"centralised": 0}
    out.sort(
        key=lambda a: (
            order.get(a["label"].split("/")[0], 1),
            a["sweep_value"] if a["sweep_value"] is not None else 0.0,
            a["label"],
        )
    )
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        return "–" if math.isnan(v) else f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def markdown(rows: list[dict]) -> str:
    """The summary tables as Markdown."""
    lines = []
    for sweep in ("base", "period", "sensing_noise", "forecast_error"):
        agg = aggregate(rows, sweep)
        if not agg:
            continue
        cols = (("sweep_value",) if sweep != "base" else ()) + ("runs",) + SUMMARY_COLUMNS
        lines += [f"### {sweep}", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(_fmt(a[c]) for c in cols) + " |" for a in agg]
        lines.append("")
    return "\n".join(lines)


def write_report(rows: list[dict], out: str | Path) -> list[Path]:
    """Write the files of the module docstring into ``out``; return their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "summary.csv", out / "summary.md", out / "trace.csv"]
    cols = [c for c in COLUMNS if c != "trace"]
    with open(paths[0], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    paths[1].write_text(markdown(rows))
    with open(paths[2], "w", newline="") as fh:
        tw = csv.writer(fh)
        tw.writerow(
            [
                "run",
                "instance",
                "label",
                "sweep",
                "sweep_value",
                "round",
                "time_s",
                "objective",
                "violations",
                "messages",
                "bytes",
            ]
        )
        for n, r in enumerate(rows):
            for t in r["trace"] or []:
                tw.writerow(
                    [
                        n,
                        r["instance"],
                        r["label"],
                        r["sweep"],
                        r["sweep_value"],
                        t["round"],
                        t["time_s"],
                        t["objective"],
                        t["violations"],
                        t["messages"],
                        t["bytes"],
                    ]
                )
    paths.append(_plot_gap_vs_bytes(rows, out / "gap_vs_bytes.png"))
    sweeps = _plot_sweeps(rows, out / "sweeps.png")
    if sweeps:
        paths.append(sweeps)
    return paths


def _plot_gap_vs_bytes(rows: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agg = [a for a in aggregate(rows) if not a["label"].startswith("centralised")]
    fig, ax = plt.subplots(figsize=(6, 4))
    for a in agg:
        x = max(a["bytes"], 1.0)  # log axis: 0 bytes drawn at 1
        ax.scatter(x, a["gap_pct"], s=40)
        ax.annotate(
            a["label"], (x, a["gap_pct"]), fontsize=7, xytext=(3, 3), textcoords="offset points"
        )
    ax.set_xscale("log")
    ax.set_xlabel("bytes sent per run (mean; 0 drawn at 1)")
    ax.set_ylabel("gap to centralised optimum (%)")
    ax.set_title("Accuracy versus communication")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot_sweeps(rows: list[dict], path: Path) -> Path | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweeps = [s for s in ("period", "sensing_noise", "forecast_error") if aggregate(rows, s)]
    if not sweeps:
        return None
    fig, axes = plt.subplots(1, len(sweeps), figsize=(4 * len(sweeps), 3.2), squeeze=False)
    for ax, sweep in zip(axes[0], sweeps, strict=True):
        by_label: dict[str, list[tuple[float, float]]] = defaultdict(list)
        for a in aggregate(rows, sweep):
            label = a["label"].split("-P")[0] if sweep == "period" else a["label"]
            by_label[label].append((a["sweep_value"], a["gap_pct"]))
        for label, pts in sorted(by_label.items()):
            pts.sort()
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
        ax.set_xlabel(sweep)
        ax.set_ylabel("gap (%)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
