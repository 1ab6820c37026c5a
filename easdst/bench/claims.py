"""The study's claims re-checked on result stores: numbers, 95 % interval, test, verdict (issue 15).

``easdst report claims STORE [STORE...] -o FILE.md`` writes one Markdown table: a line per
claim and scenario (a store is a scenario; its name is the config name) and, for claims about
pairs of methods, a line per pair. Each line gives the numbers (means over instances), the
95 % bootstrap interval of the claimed quantity (:func:`easdst.bench.stats.bootstrap_mean`),
the Wilcoxon signed-rank test over the instances (n, Holm-adjusted p) and the verdict.

The unit is the **instance**: each method's runs on an instance are first reduced to one value
(:func:`easdst.bench.study_tables.instance_values`); all instances of a scenario (every size
and seed) are pooled, because the claims are about the scenario, and five seeds of one size
cannot make a signed-rank test significant (:mod:`easdst.bench.stats`).

The claims of the source:

(a) **EA ~15 % shorter**: per instance, (EU - EA) / EU of the mean *executed* makespan, in %,
    of the study's heuristics at paper settings (APSO, PSO, GA with the stall rule on; the
    instance's value is the mean over them).
(b) **GA most accurate**: GA's ARE (mean run against the reference) is below APSO's and PSO's;
    one test per pair (other - GA > 0); an instance's value is the mean of its EA and EU
    values (and of the population groups, if several).
(c) **APSO fastest**: APSO's wall time per run (the median over an instance's runs, so that the
    numba compilation paid by a fresh worker's first run does not count) is below PSO's and
    GA's; one test per pair.
(d) **> 99 % success**: the fraction of EA runs of the paper heuristics with a verified
    schedule whose stochastic execution had no failure (no robot ran flat); one-sample test of
    rate - 0.99 > 0.
(e) **EA finishes sooner when energy binds**: (EU - EA) / EU of the executed makespan, every
    method that ran both variants (per instance the mean over them). In (a) and (e) an
    execution in which a robot ran flat did not finish: its makespan is infinite and the
    instance's gain 100 % (the time at which it stopped is not a makespan). It is the claim of
    Scenario C (``paper-c``); it is printed for every scenario so that the reader sees where
    it holds.

New claims the workbench can make:

(f) **Distance from the certified reference**: per method, the mean certified gap (%) of its
    best run and of its average run to the reference's best bound (an upper bound on the
    distance from the optimum); the line tests "method farther than the closest method"
    (one-sided, per method against the one with the smallest mean gap of the average run).
(g) **How much of the error is the decoder**: on the instances whose reference is a proven
    optimum, ``ig``'s best run (the best of the decoder space it searches; ``ig`` decodes with
    the exact per-robot charging DP and the wait repair, so its space is at least the study
    decoder's) against the optimum is the decoder's share; each paper heuristic's ORE minus
    that is its search's share. Test: heuristic ORE - ig ORE > 0 (the search loses more than
    the decoder). Proofs are per (instance, variant), so here the paired values are
    (instance, variant) pairs with a proven optimum. Share printed as ig's mean ORE / the heuristic's mean ORE.

Verdict rules (written here, applied by :func:`verdict`):

* **supported** iff the 95 % interval of the claimed quantity lies entirely on the claimed
  side of its threshold (0 for differences, 99 % for (d)) AND the one-sided Wilcoxon p,
  Holm-adjusted over the pairs of that claim in that scenario (GA against APSO and PSO are
  one family of two; (f) one family of every method against the closest), is < 0.05. A claim
  is one question and corrects for its own pairs; the scenarios are separate studies. For (a) also 15 % must lie
  in the interval (the claim is a size); an interval entirely above 0 but not containing 15
  is **not supported** (the direction holds, the size does not; the numbers say which).
* **not supported** iff the interval lies entirely on the other side of the threshold (the
  opposite holds), or for (a) it excludes 15.
* **inconclusive** otherwise: an interval across the threshold, p >= 0.05 after Holm, or all
  differences zero; and always with fewer than five instances ("too few instances"), whatever
  the interval says (one instance gives a zero-width interval).
* Executed makespans are those of the stochastic execution whether or not a robot ran flat
  (as in the report's EA-versus-EU table); runs with a failure are what (d) counts.
* (f) rows without a pair test (the closest method itself) say **measured**.

Runs are classified by their stored parameters, not their names: a paper-protocol run is
``apso``/``pso``/``ga`` with ``stall`` > 0 (default 15); ``stall = 0`` is the fair protocol.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from easdst.bench.stats import TOO_FEW, Interval, PairedTest, bootstrap_mean, holm
from easdst.bench.stats import wilcoxon_paired as _wilcoxon

STUDY = ("apso", "pso", "ga")
ALPHA = 0.05
CLAIMED_GAIN = 15.0
SUCCESS_TARGET = 99.0


@dataclass
class Claim:
    """One line of the claims table before the Holm step (``test`` gets ``p_holm`` later)."""

    scenario: str
    claim: str
    numbers: str
    interval: Interval
    threshold: float
    direction: str  # "above" or "below" the threshold is what the claim says
    test: PairedTest | None
    size: float | None = None  # (a): the claimed size must lie in the interval

    def verdict(self) -> str:
        return verdict(self.interval, self.threshold, self.direction, self.test, self.size)


def verdict(
    interval: Interval,
    threshold: float,
    direction: str,
    test: PairedTest | None,
    size: float | None = None,
) -> str:
    """The verdict of one line (rules in the module docstring)."""
    if test is None:
        return "measured"
    if interval.n == 0 or math.isnan(interval.low) or test.note == TOO_FEW:
        return "inconclusive"  # one or two instances: a degenerate interval decides nothing
    above, below = interval.low > threshold, interval.high < threshold
    claimed, opposite = (above, below) if direction == "above" else (below, above)
    if opposite:
        return "not supported"
    if size is not None and claimed and not interval.low <= size <= interval.high:
        return "not supported"
    significant = test.p_holm is not None and test.p_holm < ALPHA
    return "supported" if claimed and significant else "inconclusive"


# ----------------------------------------------------------------------------- inputs
def load_values(store_path: str | Path) -> tuple[str, pd.DataFrame]:
    """The scenario name and the per-instance values of a store (every method and variant)."""
    from easdst.bench.metrics import attach_references, runs_frame
    from easdst.bench.report import _paper_solver
    from easdst.bench.store import ResultStore
    from easdst.bench.study_tables import instance_values

    with ResultStore.open(store_path) as store:
        meta = store.meta()
        runs = runs_frame(store.runs(), store.instances())
        refs = store.references()
    if runs.empty:
        return meta.get("name", Path(store_path).stem), pd.DataFrame()
    runs = attach_references(runs, refs, paper_solver=_paper_solver(meta))
    runs["protocol"] = [
        _protocol(s, p) for s, p in zip(runs["solver"], runs["params"], strict=True)
    ]
    values = instance_values(runs)
    proto = runs.drop_duplicates(["algorithm", "setting"]).set_index(["algorithm", "setting"])
    values["protocol"] = [
        proto.loc[(a, s), "protocol"]
        for a, s in zip(values["algorithm"], values["setting"], strict=True)
    ]
    values["solver"] = [
        str(proto.loc[(a, s), "solver"]).split(":")[0]
        for a, s in zip(values["algorithm"], values["setting"], strict=True)
    ]
    return meta.get("name", Path(store_path).stem), values


def _protocol(solver: str, params: Any) -> str:
    base = str(solver).split(":")[0]
    if base not in STUDY:
        return base
    stall = (params or {}).get("stall", 15)
    return "paper" if stall and int(stall) > 0 else "fair"


def _paper(values: pd.DataFrame) -> pd.DataFrame:
    return values[values["protocol"] == "paper"]


def _method_label(row: Any) -> str:
    return row["algorithm"] + (f" ({row['setting']})" if row["setting"] else "")


# ----------------------------------------------------------------------------- claims
def _executed_by_energy(values: pd.DataFrame) -> pd.DataFrame:
    """Mean executed makespan per instance (rows) and energy (columns), over the methods."""
    return values.groupby(["instance", "energy"])["executed"].mean().unstack("energy")


def _ea_gain(values: pd.DataFrame) -> pd.Series:
    """(EU - EA) / EU of the mean executed makespan per instance (mean over methods), in %.

    An execution that did not finish (a robot ran flat) has an infinite makespan
    (:func:`easdst.bench.study_tables.instance_values`): where EU's does not finish and EA's
    does, the gain is its limit, 100 %; an instance whose EA execution does not finish is
    left out (it is counted by claim (d))."""
    ex = _executed_by_energy(values)
    if not {"EA", "EU"} <= set(ex.columns):
        return pd.Series(dtype=float)
    ea, eu = ex["EA"], ex["EU"]
    gain = (eu - ea) / eu * 100.0
    gain[np.isinf(eu) & np.isfinite(ea)] = 100.0
    return gain[np.isfinite(ea)].dropna()


def _eu_unfinished(values: pd.DataFrame) -> int:
    """Instances where some EU execution did not finish."""
    ex = _executed_by_energy(values)
    return int(np.isinf(ex["EU"]).sum()) if "EU" in ex else 0


def claim_ea_gain(scenario: str, values: pd.DataFrame, *, paper_only: bool) -> Claim:
    """(a) with ``paper_only`` (the study's heuristics, size 15 %), else (e)."""
    sub = _paper(values) if paper_only else _both_variants(values)
    gain = _ea_gain(sub)
    unfinished = _eu_unfinished(sub)
    iv = bootstrap_mean(gain)
    test = _wilcoxon(
        gain.tolist(), [0.0] * len(gain), names=("EA gain", "0"), alternative="greater"
    )
    methods = ", ".join(sorted(sub["algorithm"].unique())) or "none"
    if paper_only:
        name = "(a) EA ~15 % shorter executed makespan than EU"
    else:
        name = "(e) EA makes the swarm finish sooner (executed makespan)"
    return Claim(
        scenario,
        name,
        f"EA shorter by {iv.text()} % ({methods}; {iv.n} instances"
        + (f"; on {unfinished} an EU execution ran a robot flat: 100 %" if unfinished else "")
        + ")",
        iv,
        0.0,
        "above",
        test,
        CLAIMED_GAIN if paper_only else None,
    )


def _both_variants(values: pd.DataFrame) -> pd.DataFrame:
    energies = values.groupby(["algorithm", "setting"])["energy"].nunique()
    keep = energies[energies >= 2].index
    idx = pd.MultiIndex.from_arrays([values["algorithm"], values["setting"]])
    return values[idx.isin(keep)]


def _pairs(
    scenario: str,
    values: pd.DataFrame,
    column: str,
    best: str,
    claim: str,
    unit: str,
) -> list[Claim]:
    """One line per other paper heuristic: ``other - best > 0`` per instance (EA, EU mean)."""
    sub = _paper(values)
    out: list[Claim] = []
    if sub.empty:
        return out
    table = sub.pivot_table(index="instance", columns="algorithm", values=column)
    if best not in table.columns:
        return out
    for other in sorted(c for c in table.columns if c != best):
        pair = table[[best, other]].dropna()
        diff = pair[other] - pair[best]
        iv = bootstrap_mean(diff)
        test = _wilcoxon(
            pair[other].tolist(), pair[best].tolist(), names=(other, best), alternative="greater"
        )
        mb, mo = bootstrap_mean(pair[best]), bootstrap_mean(pair[other])
        out.append(
            Claim(
                scenario,
                f"{claim}: {best} vs {other}",
                f"{best} {mb.text()} {unit}, {other} {mo.text()} {unit}; "
                f"{other} - {best} = {iv.text()}",
                iv,
                0.0,
                "above",
                test,
            )
        )
    return out


def claim_success(scenario: str, values: pd.DataFrame) -> Claim:
    """(d): the fraction of EA runs of the paper heuristics without failure, in %."""
    sub = _paper(values)
    sub = sub[sub["energy"] == "EA"]
    weighted = (sub["success"] * sub["runs"]).groupby(sub["instance"]).sum()
    rate = (100.0 * weighted / sub.groupby("instance")["runs"].sum()).dropna()
    iv = bootstrap_mean(rate)
    runs = int(sub["runs"].sum())
    test = _wilcoxon(
        rate.tolist(),
        [SUCCESS_TARGET] * len(rate),
        names=("success", "99 %"),
        alternative="greater",
    )
    return Claim(
        scenario,
        "(d) > 99 % success (feasible, no failure in execution)",
        f"success {iv.text()} % of {runs} EA runs ({iv.n} instances)",
        iv,
        SUCCESS_TARGET,
        "above",
        test,
    )


def claim_certified_gap(scenario: str, values: pd.DataFrame) -> list[Claim]:
    """(f): per method (EA and EU pooled), the certified gap of its best and average run."""
    keyed = values.assign(method=[_method_label(r) for _, r in values.iterrows()])
    means = keyed.groupby("method")["gap_mean"].mean().dropna()
    if means.empty:
        return []
    closest = str(means.idxmin())
    table = keyed.pivot_table(index="instance", columns="method", values="gap_mean")
    out = []
    for method in sorted(means.index, key=lambda m: (means[m], m)):
        sub = keyed[keyed["method"] == method]
        per_inst = sub.groupby("instance")[["gap_best", "gap_mean"]].mean()
        best, avg = bootstrap_mean(per_inst["gap_best"]), bootstrap_mean(per_inst["gap_mean"])
        numbers = f"best run {best.text()} %, average run {avg.text()} % ({avg.n} instances)"
        if method == closest:
            out.append(
                Claim(
                    scenario,
                    f"(f) certified gap: {method} (closest)",
                    numbers,
                    avg,
                    0.0,
                    "above",
                    None,
                )
            )
            continue
        pair = table[[closest, method]].dropna()
        iv = bootstrap_mean(pair[method] - pair[closest])
        test = _wilcoxon(
            pair[method].tolist(),
            pair[closest].tolist(),
            names=(method, closest),
            alternative="greater",
        )
        out.append(
            Claim(
                scenario,
                f"(f) certified gap: {method} farther than {closest}",
                f"{numbers}; difference {iv.text()}",
                iv,
                0.0,
                "above",
                test,
            )
        )
    return out


def claim_decoder_share(scenario: str, values: pd.DataFrame) -> list[Claim]:
    """(g): ig's ORE on proven optima (the decoder's share) against each paper heuristic's."""
    proven = values[values["ref_proven"].astype(bool)]
    ig = proven[proven["solver"] == "ig"]
    if ig.empty:
        return []
    ig_ore = ig.groupby(["instance", "energy"])["ORE"].min()
    out = []
    paper = _paper(proven)
    for alg in sorted(paper["algorithm"].unique()):
        h = paper[paper["algorithm"] == alg].groupby(["instance", "energy"])["ORE"].mean()
        pair = pd.concat({"h": h, "ig": ig_ore}, axis=1).dropna()
        iv = bootstrap_mean(pair["h"] - pair["ig"])
        test = _wilcoxon(
            pair["h"].tolist(), pair["ig"].tolist(), names=(alg, "ig"), alternative="greater"
        )
        mh, mi = bootstrap_mean(pair["h"]), bootstrap_mean(pair["ig"])
        share = mi.mean / mh.mean * 100.0 if mh.n and mh.mean > 0 else math.nan
        share_text = "n/a" if math.isnan(share) else f"{share:.0f} %"
        out.append(
            Claim(
                scenario,
                f"(g) {alg}'s error is more search than decoder",
                f"ORE on {mh.n} proven optima (instance x variant): {alg} {mh.text()} %, "
                f"ig {mi.text()} %; decoder share {share_text}",
                iv,
                0.0,
                "above",
                test,
            )
        )
    return out


def scenario_claims(scenario: str, values: pd.DataFrame) -> list[Claim]:
    """Every claim of one scenario, with Holm's adjustment within each claim's pairs."""
    if values.empty:
        return []
    claims: list[Claim] = [claim_ea_gain(scenario, values, paper_only=True)]
    claims += _pairs(scenario, values, "ARE", "GA", "(b) GA most accurate (ARE %)", "%")
    claims += _pairs(scenario, values, "time_med", "APSO", "(c) APSO fastest (s per run)", "s")
    claims.append(claim_success(scenario, values))
    claims.append(claim_ea_gain(scenario, values, paper_only=False))
    claims += claim_certified_gap(scenario, values)
    claims += claim_decoder_share(scenario, values)
    return _holm(claims)


def _holm(claims: list[Claim]) -> list[Claim]:
    """Holm's adjustment within each claim's family of pairs (the claim's letter, ``(b)``)."""
    families: dict[str, list[Claim]] = {}
    for c in claims:
        if c.test is not None:
            families.setdefault(c.claim.split(")")[0], []).append(c)
    for members in families.values():
        tests = [c.test for c in members if c.test is not None]
        for c, adjusted in zip(members, holm(tests), strict=True):
            c.test = adjusted
    return claims


# ----------------------------------------------------------------------------- output
COLUMNS = ["scenario", "claim", "numbers", "95 % interval", "test", "verdict"]


def claims_frame(claims: Sequence[Claim]) -> pd.DataFrame:
    """The claims as a table (the Markdown file's rows)."""
    rows = []
    for c in claims:
        rows.append(
            {
                "scenario": c.scenario,
                "claim": c.claim,
                "numbers": c.numbers,
                "95 % interval": c.interval.text(),
                "test": _test_text(c.test),
                "verdict": c.verdict(),
            }
        )
    return pd.DataFrame(rows, columns=COLUMNS)


def _test_text(test: PairedTest | None) -> str:
    if test is None:
        return "-"
    if test.p is None:
        return f"n = {test.n}: {test.note or TOO_FEW}"
    side = {"greater": "one-sided", "less": "one-sided", "two-sided": "two-sided"}[test.alternative]
    return f"Wilcoxon {side}, n = {test.n}, p = {test.p:.3g}, Holm p = {test.p_holm:.3g}"


def build_claims(stores: Sequence[str | Path]) -> pd.DataFrame:
    """The claims table of several stores (one scenario each), in the order given."""
    claims: list[Claim] = []
    for path in stores:
        scenario, values = load_values(path)
        claims += scenario_claims(scenario, values)
    return claims_frame(claims)


def write_claims(stores: Sequence[str | Path], output: str | Path) -> pd.DataFrame:
    """Write the claims table as Markdown to ``output``; return it."""
    from easdst.bench.report import markdown_table

    table = build_claims(stores)
    text = [
        "# The study's claims, re-checked",
        "",
        "Made by `easdst report claims " + " ".join(str(Path(s)) for s in stores) + "`. "
        "Means over instances with 95 % percentile bootstrap intervals (B = 10,000, seeded); "
        "Wilcoxon signed-rank over instances, Holm-adjusted over each claim's pairs; verdict rules in "
        "`easdst/bench/claims.py`.",
        "",
        markdown_table(table),
    ]
    out = Path(output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(text))
    return table
