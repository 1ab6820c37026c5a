"""Proven optima of a folder of instances, by CP-SAT and the MILP, checked against each other.

Run as::

    python -m formulation.optima instances/small -o instances/optima/small.json --time-limit 60

For every ``*.json`` instance of the folder (loaded with :func:`easdst.compile.load_compiled`)
and each of the 6 variants (fixed/free x full/partial EA, fixed/free EU), both exact models run
with one worker and seed 0. A variant's ``optimum`` is recorded only when a model proves it
(objective == bound); when both prove one they must agree, else the run stops with a bug report
(exit 1). A model that runs out of time is recorded honestly with its status, best objective and
bound. The output also records the checks of SPEC section 4 between variants (EA >= EU, free <=
fixed, partial <= full) and the command, limits and solver versions, and is written atomically.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from easdst.compiled import CompiledInstance
from easdst.errors import EasdstError
from easdst.options import SolveOptions
from easdst.result import ALL_VARIANTS, Result, Variant, write_atomic
from easdst.verify import check_result
from formulation import cpsat, milp

VARIANTS = ALL_VARIANTS
SOLVERS = {"cpsat": cpsat.solve, "milp": milp.solve}


class DisagreementError(AssertionError):
    """CP-SAT and the MILP proved different optima: a model bug."""


def _summary(res: Result) -> dict[str, Any]:
    return {
        "status": res.status,
        "objective": res.objective,
        "bound": res.bound,
        "runtime_s": round(res.runtime_s, 3),
    }


def solve_variant(
    compiled: CompiledInstance, variant: Variant, time_limit: float
) -> dict[str, Any]:
    """Both models on one variant; the proven optimum (or None) and each model's summary."""
    entry: dict[str, Any] = {"time_limit_s": time_limit}
    proven: dict[str, int] = {}
    for name, model in SOLVERS.items():
        res = model(
            compiled, SolveOptions(variant=variant, time_limit=time_limit, seed=0, workers=1)
        )
        check_result(res, compiled, name)
        entry[name] = _summary(res)
        if res.status == "optimal" and res.objective is not None:
            proven[name] = res.objective
        if res.status == "infeasible":
            proven.setdefault("infeasible", -1)
    values = {v for k, v in proven.items() if k != "infeasible"}
    if len(values) > 1 or (values and "infeasible" in proven):
        raise DisagreementError(f"{compiled.name} {variant.label()}: {entry}")
    entry["optimum"] = values.pop() if values else None
    entry["infeasible"] = "infeasible" in proven and not entry["optimum"]
    bounds = [entry[n]["bound"] for n in SOLVERS if entry[n]["bound"] is not None]
    entry["bound"] = max(bounds) if bounds else None
    return entry


def variant_checks(variants: dict[str, dict[str, Any]]) -> list[str]:
    """Orderings SPEC section 4 implies between proven optima; the ones that fail."""
    opt = {k: v["optimum"] for k, v in variants.items()}
    pairs = []
    for seq in ("fixed", "free"):
        pairs += [(f"{seq}/full/EA", f"{seq}/partial/EA"), (f"{seq}/partial/EA", f"{seq}/EU")]
    for kind in ("full/EA", "partial/EA", "EU"):
        pairs.append((f"fixed/{kind}", f"free/{kind}"))
    return [
        f"{hi} ({opt[hi]}) < {lo} ({opt[lo]})"
        for hi, lo in pairs
        if opt.get(hi) is not None and opt.get(lo) is not None and opt[hi] < opt[lo]
    ]


def optima(
    folder: Path, time_limit: float, log: bool = True, previous: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Solve every instance of ``folder`` (see the module docstring).

    ``previous``: an earlier output; its proven entries (same instance digest) are kept as they
    are and only the others are solved again.
    """
    from importlib.metadata import version

    from easdst.compile import load_compiled

    files = sorted(folder.glob("*.json"))
    out: dict[str, Any] = {
        "command": "python -m formulation.optima " + " ".join(sys.argv[1:]),
        "time_limit_s": time_limit,
        "versions": {"ortools": version("ortools"), "highspy": version("highspy")},
        "instances": {},
    }
    for path in files:
        compiled = load_compiled(path)
        record: dict[str, Any] = {"file": str(path), "digest": compiled.digest(), "variants": {}}
        old = (previous or {}).get("instances", {}).get(path.stem, {})
        for label, variant in VARIANTS.items():
            t0 = time.perf_counter()
            kept = (
                old.get("variants", {}).get(label)
                if old.get("digest") == compiled.digest()
                else None
            )
            if kept is not None and (kept["optimum"] is not None or kept.get("infeasible")):
                record["variants"][label] = kept
            else:
                record["variants"][label] = solve_variant(compiled, variant, time_limit)
            if log:
                e = record["variants"][label]
                print(
                    f"{path.stem:28s} {label:16s} optimum={e['optimum']} "
                    f"cpsat={e['cpsat']['status']}/{e['cpsat']['runtime_s']}s "
                    f"milp={e['milp']['status']}/{e['milp']['runtime_s']}s "
                    f"({time.perf_counter() - t0:.1f}s)",
                    flush=True,
                )
        record["failed_checks"] = variant_checks(record["variants"])
        out["instances"][path.stem] = record
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m formulation.optima", description=__doc__)
    parser.add_argument("folder", type=Path, help="folder of instance files (*.json)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="JSON file to write")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per model run")
    parser.add_argument(
        "--keep-proven",
        action="store_true",
        help="reuse the proven entries of an existing output file; solve only the rest",
    )
    args = parser.parse_args(argv)
    if not args.folder.is_dir():
        print(f"{args.folder}: not a folder of instances", file=sys.stderr)
        return 2
    try:
        previous = None
        if args.keep_proven and args.output.exists():
            previous = json.loads(args.output.read_text())
        data = optima(args.folder, args.time_limit, previous=previous)
    except DisagreementError as exc:
        print(f"BUG: the exact models disagree: {exc}", file=sys.stderr)
        return 1
    except EasdstError as exc:
        print(exc.one_line(), file=sys.stderr)
        return 2
    write_atomic(args.output, json.dumps(data, indent=1) + "\n")
    failed = [f"{k}: {c}" for k, r in data["instances"].items() for c in r["failed_checks"]]
    for line in failed:
        print(f"BUG: variant ordering broken: {line}", file=sys.stderr)
    print(f"wrote {args.output} ({len(data['instances'])} instances)")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
