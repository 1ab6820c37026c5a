"""``easdst swarm``: the distributed per-device variant (SPEC section 9).

``generate`` writes an instance, ``solve`` runs one method on it (the centralised reference or
a distributed method, executed by the simulator), ``compare`` runs a TOML study through Dask
into SQLite with tables, a trace CSV and plots, ``schema`` prints the instance JSON Schema.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer

swarm_app = typer.Typer(
    help="Distributed per-device scheduling: generate, solve, compare (SPEC section 9).",
    no_args_is_help=True,
)


@swarm_app.command("generate")
def generate_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="instance JSON to write"),
    devices: int = typer.Option(6, help="number of devices"),
    slots: int = typer.Option(48, help="horizon in slots (one day)"),
    subtasks: int = typer.Option(3, "--subtasks", help="subtasks per device"),
    coupling: float = typer.Option(0.5, help="probability a neighbour pair is coupled"),
    harvest: float = typer.Option(1.0, help="harvest scale"),
    forecast_error: float = typer.Option(0.0, help="relative forecast error bound"),
    profile: str = typer.Option("solar", help="solar or lighting"),
    radius: float = typer.Option(0.6, help="neighbourhood radius (unit square)"),
    seed: int = typer.Option(0, help="random seed"),
) -> None:
    """Write a random instance."""
    from formulation.distributed.generator import generate
    from formulation.distributed.schema import save_instance

    inst = generate(
        devices, slots, subtasks, coupling, harvest, forecast_error, seed, profile, radius
    )
    save_instance(inst, output)
    typer.echo(
        f"wrote {output}: {len(inst.devices)} devices, {len(inst.subtasks)} subtasks, "
        f"{len(inst.edges)} edges, {len(inst.cells)} cells, {len(inst.neighbours)} neighbour pairs"
    )


@swarm_app.command("schema")
def schema_cmd() -> None:
    """Print the JSON Schema of instance files."""
    from formulation.distributed.schema import swarm_json_schema

    typer.echo(json.dumps(swarm_json_schema(), indent=1))


@swarm_app.command("solve")
def solve_cmd(
    file: Path = typer.Argument(..., help="instance JSON"),
    method: str = typer.Option(
        "centralised", help="centralised, full, periodic, event, sensing or none"
    ),
    rule: str = typer.Option("mgm", help="update rule: mgm or dsa"),
    solver: str = typer.Option("cpsat", help="centralised solver: cpsat or milp"),
    time_limit: float = typer.Option(60.0, help="centralised time limit (s)"),
    max_rounds: int = typer.Option(20, help="cap on rounds"),
    period: int = typer.Option(3, help="exchange period P (periodic)"),
    p: float = typer.Option(0.7, "--p", help="DSA move probability"),
    noise: float = typer.Option(0.05, help="sensing noise (flip probability per slot)"),
    delay: int = typer.Option(1, help="sensing delay (rounds)"),
    seed: int = typer.Option(0, help="seed of DSA and sensing noise"),
    output: Path | None = typer.Option(None, "-o", "--output", help="result JSON to write"),
) -> None:
    """Solve one instance with one method and print the executed result."""
    from formulation.distributed.algorithm import MethodConfig, run_distributed
    from formulation.distributed.centralised import solve_centralised
    from formulation.distributed.schema import load_instance
    from formulation.distributed.simulator import execute

    inst = load_instance(file)
    t0 = time.perf_counter()
    if method == "centralised":
        res = solve_centralised(inst, solver, time_limit)
        ex = execute(inst, res.plan)
        out = {
            "method": "centralised",
            "solver": solver,
            "status": res.status,
            "objective": ex.objective,
            "bound": res.bound,
            "gap": res.gap,
            "runtime_s": round(res.runtime_s, 3),
            "plan": list(res.plan),
            "brownouts": ex.brownouts,
            "dropped": ex.dropped,
        }
    else:
        cfg = MethodConfig(
            observation=method,
            rule=rule,
            period=period,
            dsa_probability=p,
            max_rounds=max_rounds,
            sensing_noise=noise,
            sensing_delay=delay,
            seed=seed,
        )
        run = run_distributed(inst, cfg)
        ex = execute(inst, run.plan, run.overhead)
        out = {
            "method": cfg.label,
            "status": "converged" if run.converged else "round_cap",
            "objective": ex.objective,
            "rounds": run.rounds,
            "messages": run.messages,
            "bytes": run.bytes,
            "staleness": run.staleness,
            "belief_error": run.belief_error,
            "overhead_energy": sum(run.overhead),
            "brownouts": ex.brownouts,
            "dropped": ex.dropped,
            "runtime_s": round(time.perf_counter() - t0, 3),
            "plan": list(ex.executed),
            "trace": run.trace,
        }
    text = json.dumps(out, indent=1)
    if output:
        tmp = output.with_suffix(output.suffix + ".tmp")
        tmp.write_text(text)
        tmp.replace(output)
    summary = {k: v for k, v in out.items() if k not in ("plan", "trace")}
    typer.echo(json.dumps(summary))


@swarm_app.command("compare")
def compare_cmd(
    config: Path = typer.Argument(..., help="study config (bench/swarm-*.toml)"),
    output: Path = typer.Option(..., "-o", "--output", help="directory for the results"),
    workers: int = typer.Option(1, help="Dask workers (1 = in process)"),
    resume: bool = typer.Option(
        False, "--resume", help="continue the store in the output directory (same config)"
    ),
) -> None:
    """Run a study: every method on every instance, with sweeps; tables, trace and plots."""
    import shlex
    import sys

    from easdst.bench.progress import BenchProgress
    from easdst.bench.studies import load_swarm_config, run_swarm_study
    from formulation.distributed.report import markdown, write_report

    cfg, text = load_swarm_config(config)
    t0 = time.perf_counter()
    command = shlex.join(["easdst", *sys.argv[1:]])
    with BenchProgress() as bar:
        rows = run_swarm_study(
            cfg, output, workers, text=text, resume=resume, command=command, progress=bar
        )
    write_report(rows, output)
    wall = time.perf_counter() - t0
    (output / "wall_time.txt").write_text(f"{wall:.1f} s, {len(rows)} runs, workers={workers}\n")
    typer.echo(markdown(rows))
    typer.echo(f"{len(rows)} runs in {wall:.1f} s; results in {output}")


def register(app: typer.Typer) -> None:
    """Add the ``swarm`` sub-app."""
    app.add_typer(swarm_app, name="swarm")
