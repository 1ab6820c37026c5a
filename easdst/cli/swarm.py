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

from easdst.cli._values import SEED_MAX, choice, finite

swarm_app = typer.Typer(
    help="Distributed per-device scheduling: generate, solve, compare (SPEC section 9).",
    no_args_is_help=True,
)


@swarm_app.command("generate")
def generate_cmd(
    output: Path = typer.Option(..., "-o", "--output", help="instance JSON to write"),
    devices: int = typer.Option(6, help="number of devices", min=1, max=10_000),
    slots: int = typer.Option(48, help="horizon in slots (one day)", min=4, max=100_000),
    subtasks: int = typer.Option(3, "--subtasks", help="subtasks per device", min=1, max=1000),
    coupling: float = typer.Option(
        0.5, help="probability a neighbour pair is coupled", callback=finite(low=0, high=1)
    ),
    obs_energy: int = typer.Option(
        5, help="energy units per observation of a neighbour", min=0, max=10**9
    ),
    area_m: float = typer.Option(
        100.0,
        help="side of the square in metres (radio distances)",
        callback=finite(low=0, open_low=True, high=1e7),
    ),
    unit_mj: float = typer.Option(
        1.0,
        help="millijoules per energy unit (radio pricing)",
        callback=finite(low=0, open_low=True, high=1e9),
    ),
    harvest: float = typer.Option(1.0, help="harvest scale", callback=finite(low=0, high=1e6)),
    forecast_error: float = typer.Option(
        0.0, help="relative forecast error bound", callback=finite(low=0, high=10)
    ),
    profile: str = typer.Option(
        "solar", help="solar or lighting", callback=choice("solar", "lighting")
    ),
    radius: float = typer.Option(
        0.6, help="neighbourhood radius (unit square)", callback=finite(low=0, high=2)
    ),
    seed: int = typer.Option(0, help="random seed", min=0, max=SEED_MAX),
) -> None:
    """Write a random instance."""
    from easdst.files import check_output_file

    check_output_file(output)
    from formulation.distributed.generator import generate
    from formulation.distributed.schema import save_instance

    inst = generate(
        devices,
        slots,
        subtasks,
        coupling,
        harvest,
        forecast_error,
        seed,
        profile,
        radius,
        obs_energy=obs_energy,
        area_m=area_m,
        unit_mj=unit_mj,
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
        "centralised",
        help="centralised, full, periodic, event, sensing or none",
        callback=choice("centralised", "full", "periodic", "event", "sensing", "none"),
    ),
    rule: str = typer.Option(
        "mgm",
        help="update rule: mgm, dsa, mgm2 or maxsum",
        callback=choice("mgm", "dsa", "mgm2", "maxsum"),
    ),
    mode: str = typer.Option(
        "online",
        help="online (receding horizon) or offline",
        callback=choice("online", "offline"),
    ),
    replan_every: int = typer.Option(6, help="slots between online negotiations", min=1),
    solver: str = typer.Option(
        "cpsat", help="centralised solver: cpsat or milp", callback=choice("cpsat", "milp")
    ),
    time_limit: float = typer.Option(
        60.0, help="centralised time limit (s)", callback=finite(low=0, open_low=True)
    ),
    max_rounds: int = typer.Option(10, help="cap on rounds per negotiation", min=1, max=1_000_000),
    period: int = typer.Option(3, help="exchange period P (periodic)", min=1),
    threshold: int = typer.Option(
        0, help="event: send when more subtasks changed than this", min=0
    ),
    p: float = typer.Option(
        0.7, "--p", help="DSA move probability", callback=finite(low=0, high=1)
    ),
    noise: float = typer.Option(
        0.05, help="sensing noise (flip probability per slot)", callback=finite(low=0, high=1)
    ),
    delay: int = typer.Option(1, help="sensing delay (slots)", min=0),
    latency: int = typer.Option(0, help="message latency (slots online, rounds offline)", min=0),
    loss: float = typer.Option(
        0.0, help="probability a frame is lost", callback=finite(low=0, high=1)
    ),
    activation: float = typer.Option(
        1.0,
        help="probability a device takes part in a round",
        callback=finite(low=0, high=1),
    ),
    seed: int = typer.Option(
        0, help="seed of DSA, offers, asynchrony, loss and noise", min=0, max=SEED_MAX
    ),
    output: Path | None = typer.Option(None, "-o", "--output", help="result JSON to write"),
) -> None:
    """Solve one instance with one method and print the executed result.

    The JSON (``-o``) carries, per device, the battery bounds, the true harvest, the draw and
    the overhead charged in every slot, and the store after each draw, plus every subtask's
    device, energy, duration and executed start, so a reader can re-check each battery.
    """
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
            "brownouts": ex.brownouts,
            "dropped": ex.dropped,
            "overhead_energy": 0,
        }
    else:
        cfg = MethodConfig(
            observation=method,
            rule=rule,
            mode=mode,
            replan_every=replan_every,
            period=period,
            event_threshold=threshold,
            dsa_probability=p,
            max_rounds=max_rounds,
            sensing_noise=noise,
            sensing_delay=delay,
            latency=latency,
            loss=loss,
            activation=activation,
            seed=seed,
        )
        run = run_distributed(inst, cfg)
        ex = run.execution
        out = {
            "method": cfg.label,
            "mode": cfg.mode,
            "status": "converged" if run.converged else "round_cap",
            "objective": ex.objective,
            "rounds": run.rounds,
            "negotiations": run.epochs,
            "messages": run.messages,
            "bytes": run.bytes,
            "frame_bytes": run.frame_bytes,
            "suppressed": run.suppressed,
            "suppressed_rx": run.suppressed_rx,
            "suppressed_by_kind": run.suppressed_by_kind,
            "lost": run.lost,
            "observations": run.obs_count,
            "staleness": run.staleness,
            "belief_error": run.belief_error,
            "overhead_energy": sum(run.overhead),
            "overhead_per_device": run.overhead,
            "brownouts": ex.brownouts,
            "dropped": ex.dropped,
            "runtime_s": round(time.perf_counter() - t0, 3),
            "trace": run.trace,
        }
    out["plan"] = list(ex.executed)
    out["subtasks"] = [
        {"id": s.id, "device": s.device, "energy": s.energy, "duration": s.duration}
        for s in inst.subtasks
    ]
    out["devices"] = _device_books(inst, ex)
    text = json.dumps(out, indent=1)
    if output:
        tmp = output.with_suffix(output.suffix + ".tmp")
        tmp.write_text(text)
        tmp.replace(output)
    summary = {k: v for k, v in out.items() if k not in ("plan", "trace", "subtasks", "devices")}
    typer.echo(json.dumps(summary))


def _device_books(inst, ex) -> list[dict]:
    """Per device: what a reader needs to re-check its battery slot by slot."""
    return [
        {
            "id": d.id,
            "e_min": d.e_min,
            "e_max": d.e_max,
            "e0": d.e0,
            "idle": d.idle,
            "harvest": list(d.harvest),
            "overhead_energy": sum(ex.overhead[d.id]),
            "overhead": list(ex.overhead[d.id]),
            "draw": list(ex.task_draw[d.id]),
            "store_after_draw": list(ex.store_after_draw[d.id]),
        }
        for d in inst.devices
    ]


@swarm_app.command("compare")
def compare_cmd(
    config: Path = typer.Argument(..., help="study config (bench/swarm-*.toml)"),
    output: Path = typer.Option(..., "-o", "--output", help="directory for the results"),
    workers: int = typer.Option(1, help="Dask workers (1 = in process)", min=1, max=256),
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
