"""Tables, the per-round trace CSV and the figures of a swarm study (SPEC 9; issue 17).

Files written into the output directory:

- ``summary.csv``: every run (one row each, the columns of :data:`COLUMNS`; the trace and the
  per-device overhead are in the run store);
- ``summary.md``: per device count, sweep point and method, the mean over seeds with its 95 %
  interval (Student t, ``mean ± t · s / √n``) of gap, bytes, messages, suppressed and lost
  frames, overhead (the fleet's, and the dearest device's own), rounds, staleness, belief
  error, brown-outs, drops and times;
- ``trace.csv``: the per-round trace of every distributed run (pyDCOP's ``--run_metrics``
  shape, plus slot, suppressed and lost);
- ``gap_vs_bytes.png``: mean gap against mean bytes per method with 95 % intervals on both
  axes, one panel per device count (and loss, when swept);
- ``scaling.png``: per-round wall time, per-device local solve time and bytes per round
  against the device count;
- ``sweeps.png``: gap against the swept parameters, when there are any.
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
    "mode": "TEXT",
    "loss": "REAL",
    "status": "TEXT",
    "objective": "INTEGER",
    "reference": "REAL",
    "gap": "REAL",
    "messages": "INTEGER",
    "plan_messages": "INTEGER",
    "gain_messages": "INTEGER",
    "bytes": "INTEGER",
    "frame_bytes": "INTEGER",
    "suppressed": "INTEGER",
    "lost": "INTEGER",
    "rounds": "INTEGER",
    "negotiations": "INTEGER",
    "staleness": "REAL",
    "belief_error": "REAL",
    "overhead_energy": "INTEGER",
    "observations": "INTEGER",
    "brownouts": "INTEGER",
    "dropped": "INTEGER",
    "solve_s": "REAL",
    "round_s": "REAL",
    "bytes_per_round": "REAL",
    "local_solve_median_s": "REAL",
    "local_solve_max_s": "REAL",
    "trace": "TEXT",
}

SUMMARY_COLUMNS = (
    "gap_pct",
    "bytes",
    "messages",
    "suppressed",
    "lost",
    "overhead_energy",
    "overhead_device_max",
    "rounds",
    "staleness",
    "belief_error",
    "brownouts",
    "dropped",
    "round_s",
    "solve_s",
)
WITH_INTERVAL = ("gap_pct", "bytes", "overhead_energy")

# two-sided 95 % Student t quantiles by degrees of freedom (normal beyond 30)
_T95: tuple[float, ...] = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262)
_T95 += (2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080)
_T95 += (2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def mean_ci(values: list) -> tuple[float, float]:
    """Mean and half-width of its 95 % interval (``nan`` half-width for a single value)."""
    vals = [
        float(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))
    ]
    if not vals:
        return float("nan"), float("nan")
    m = sum(vals) / len(vals)
    if len(vals) < 2:
        return m, float("nan")
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))
    t = _T95[len(vals) - 2] if len(vals) - 1 <= len(_T95) else 1.96
    return m, t * sd / math.sqrt(len(vals))


def _value(row: dict, column: str):
    if column == "gap_pct":
        return None if row.get("gap") is None else 100.0 * row["gap"]
    if column == "overhead_device_max":  # the dearest device's own overhead (units)
        per_device = row.get("overhead_per_device")
        return max(per_device) if per_device else None
    return row.get(column)


def aggregate(rows: list[dict], sweep: str = "base") -> list[dict]:
    """Mean and 95 % half-width per (devices, sweep value, label) within one sweep."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        if r["sweep"] == sweep:
            groups[(r.get("devices"), r["sweep_value"], r["label"])].append(r)
    out = []
    for (devices, value, label), rs in groups.items():
        agg: dict = {"devices": devices, "sweep_value": value, "label": label, "runs": len(rs)}
        for c in SUMMARY_COLUMNS:
            agg[c], agg[c + "_ci"] = mean_ci([_value(r, c) for r in rs])
        out.append(agg)
    out.sort(
        key=lambda a: (
            a["devices"] or 0,
            a["sweep_value"] if a["sweep_value"] is not None else -1.0,
            not a["label"].startswith("centralised"),
            a["label"],
        )
    )
    return out


def _fmt(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "–"
        return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def _cell(a: dict, c: str) -> str:
    if c in WITH_INTERVAL and not math.isnan(a.get(c + "_ci", float("nan"))):
        return f"{_fmt(a[c])} ± {_fmt(a[c + '_ci'])}"
    return _fmt(a[c])


SWEEPS = ("base", "loss", "period", "sensing_noise", "forecast_error")


def markdown(rows: list[dict]) -> str:
    """The summary tables as Markdown (± is the 95 % interval over seeds)."""
    lines = []
    for sweep in SWEEPS:
        agg = aggregate(rows, sweep)
        if not agg:
            continue
        cols = ("devices",) + (("sweep_value",) if sweep != "base" else ()) + ("label", "runs")
        cols += SUMMARY_COLUMNS
        lines += [f"### {sweep}", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(_cell(a, c) for c in cols) + " |" for a in agg]
        lines.append("")
    return "\n".join(lines)


TRACE_COLUMNS: tuple[str, ...] = ("round", "time_s", "objective", "violations", "messages")
TRACE_COLUMNS += ("bytes", "slot", "suppressed", "lost")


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
        tw.writerow(["run", "instance", "label", "sweep", "sweep_value", *TRACE_COLUMNS])
        for n, r in enumerate(rows):
            for t in r.get("trace") or []:
                head = [n, r["instance"], r["label"], r["sweep"], r["sweep_value"]]
                tw.writerow(head + [t.get(c, "") for c in TRACE_COLUMNS])
    paths.append(_plot_gap_vs_bytes(rows, out / "gap_vs_bytes.png"))
    paths.append(_plot_scaling(rows, out / "scaling.png"))
    sweeps = _plot_sweeps(rows, out / "sweeps.png")
    if sweeps:
        paths.append(sweeps)
    return paths


def _plt():
    import matplotlib.pyplot as plt

    return plt


_MARKERS = {"full": "o", "periodic": "s", "event": "^", "sensing": "D", "none": "x"}
_COLOURS = {"mgm": "tab:blue", "dsa": "tab:orange", "mgm2": "tab:green", "maxsum": "tab:red"}


def _panels(rows: list[dict]) -> list[tuple[int | None, str, float | None]]:
    """(devices, sweep, loss) of each gap-versus-bytes panel: base, and each loss point."""
    out = []
    for a in aggregate(rows, "base"):
        out.append((a["devices"], "base", None))
    for a in aggregate(rows, "loss"):
        out.append((a["devices"], "loss", a["sweep_value"]))
    return sorted(set(out), key=lambda p: (p[1] != "base", p[2] or 0.0, p[0] or 0))


def _plot_gap_vs_bytes(rows: list[dict], path: Path) -> Path:
    plt = _plt()
    panels = _panels(rows)
    cols = min(4, max(1, len(panels)))
    nrows = math.ceil(len(panels) / cols) if panels else 1
    fig, axes = plt.subplots(nrows, cols, figsize=(3.6 * cols, 3.0 * nrows), squeeze=False)
    for ax, (devices, sweep, loss) in zip(axes.flat, panels, strict=False):
        for a in aggregate(rows, sweep):
            if a["devices"] != devices or a["sweep_value"] != loss or a["label"].startswith("cent"):
                continue
            obs, rule = a["label"].split("/")[:2]
            x = max(a["bytes"], 1.0)  # log axis: 0 bytes drawn at 1
            xerr = 0.0 if math.isnan(a["bytes_ci"]) else a["bytes_ci"]
            yerr = 0.0 if math.isnan(a["gap_pct_ci"]) else a["gap_pct_ci"]
            offline = a["label"].endswith("/offline")
            ax.errorbar(
                x,
                a["gap_pct"],
                xerr=min(xerr, x * 0.999),
                yerr=yerr,
                fmt=_MARKERS.get(obs.split("-")[0], "o"),
                color=_COLOURS.get(rule, "k"),
                mfc="none" if offline else _COLOURS.get(rule, "k"),
                ms=5,
                capsize=2,
                lw=0.8,
            )
        title = f"N = {devices}" + (f", loss {loss:g}" if sweep == "loss" else ", loss 0")
        ax.set_title(title, fontsize=8)
        ax.set_xscale("log")
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("payload bytes per run", fontsize=7)
        ax.set_ylabel("gap to reference (%)", fontsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.axis("off")
    handles = [
        plt.Line2D([], [], ls="", marker=m, color="k", label=o) for o, m in _MARKERS.items()
    ] + [plt.Line2D([], [], ls="", marker="o", color=c, label=r) for r, c in _COLOURS.items()]
    fig.legend(handles=handles, loc="lower center", ncol=9, fontsize=7, frameon=False)
    fig.suptitle("Accuracy versus communication (95 % intervals over seeds; hollow = offline)")
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _plot_scaling(rows: list[dict], path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    by_label: dict[str, list[dict]] = defaultdict(list)
    for a in aggregate(rows, "base"):
        if not a["label"].startswith("centralised"):
            by_label[a["label"]].append(a)
    spec = (
        ("round_s", "wall time per round (s)"),
        ("local_solve", "local solve per device (ms, median, cached incl.)"),
        ("bytes_per_round", "payload bytes per round"),
    )
    medians: dict[tuple, list] = defaultdict(list)
    for r in rows:
        if r["sweep"] == "base" and not r["label"].startswith("centralised"):
            medians[(r["label"], r.get("devices"))].append(r)
    for label, aggs in sorted(by_label.items()):
        aggs.sort(key=lambda a: a["devices"] or 0)
        xs = [a["devices"] for a in aggs]
        obs, rule = label.split("/")[:2]
        style = {
            "marker": _MARKERS.get(obs.split("-")[0], "o"),
            "color": _COLOURS.get(rule, "k"),
            "ms": 4,
            "lw": 0.8,
            "ls": "--" if label.endswith("/offline") else "-",
        }
        for ax, (col, _) in zip(axes, spec, strict=True):
            if col == "local_solve":
                ys = [
                    1000 * _mean([r["local_solve_median_s"] for r in medians[(label, x)]])
                    for x in xs
                ]
            else:
                ys = [_mean([r.get(col) for r in medians[(label, x)]]) for x in xs]
            ax.plot(xs, ys, label=label, **style)
    for ax, (_, name) in zip(axes, spec, strict=True):
        ax.set_xlabel("devices N")
        ax.set_ylabel(name)
        ax.set_xscale("log")
        ax.set_yscale("symlog" if name.startswith("payload") else "log")
        if name.startswith("payload"):
            ax.set_ylim(bottom=0)  # sensing/none with DSA send nothing
        ax.grid(alpha=0.3)
    axes[2].legend(fontsize=5, ncol=2)
    fig.suptitle("Scaling with the number of devices (means over seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _mean(values: list) -> float:
    m, _ = mean_ci(values)
    return m


def _plot_sweeps(rows: list[dict], path: Path) -> Path | None:
    plt = _plt()
    sweeps = [s for s in ("period", "sensing_noise", "forecast_error") if aggregate(rows, s)]
    if not sweeps:
        return None
    fig, axes = plt.subplots(1, len(sweeps), figsize=(4 * len(sweeps), 3.2), squeeze=False)
    for ax, sweep in zip(axes[0], sweeps, strict=True):
        by_label: dict[str, list[tuple[float, float, float]]] = defaultdict(list)
        for a in aggregate(rows, sweep):
            label = a["label"].split("-P")[0] if sweep == "period" else a["label"]
            label = f"{label} N={a['devices']}"
            ci = 0.0 if math.isnan(a["gap_pct_ci"]) else a["gap_pct_ci"]
            by_label[label].append((a["sweep_value"], a["gap_pct"], ci))
        for label, pts in sorted(by_label.items()):
            pts.sort()
            ax.errorbar(
                [p[0] for p in pts],
                [p[1] for p in pts],
                yerr=[p[2] for p in pts],
                marker="o",
                label=label,
                capsize=2,
            )
        ax.set_xlabel(sweep)
        ax.set_ylabel("gap (%)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
