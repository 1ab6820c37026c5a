"""``easdst navigate``: energy-harvesting-aware path planning (SPEC section 11, navigation/).

- ``easdst navigate list``: the Table 10 scenarios.
- ``easdst navigate run --scenario base1 --method qlearning|ppo|exact [--eh/--no-eh] -o DIR``:
  one run (both EH settings with ``--both``), its trials and a report in DIR.
- ``easdst navigate study CONFIG.toml -o DIR [--workers N] [--cache DIR]``: a batch study
  through Dask into ``DIR/runs.sqlite`` and ``DIR/report.md``.
- ``easdst navigate tables DIR/runs.sqlite [-o DIR]``: ``tables.md``, every table of the
  study beside ours (mean, spread over seeds, verdict; :mod:`navigation.tables`).
- ``easdst navigate show --scenario base1 [--store DIR/runs.sqlite --method M --eh --start K]
  [-o PNG]``: the grid (and a stored path) as text, or as a PNG.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer

from easdst.cli._values import SEED_MAX, choice

nav = typer.Typer(
    help="Energy-harvesting-aware grid navigation: Q-learning, PPO, exact optimum.",
    no_args_is_help=True,
)


@nav.command("list")
def list_scenarios() -> None:
    """List the named scenarios (Table 10, Table 14, three robots, energy-aware variants)."""
    from navigation.cases import all_scenarios

    for name, sc in all_scenarios().items():
        battery = f" battery={sc.battery.initial}/{sc.battery.capacity}" if sc.battery else ""
        typer.echo(
            f"{name:22s} {sc.size}x{sc.size} robots={sc.n_robots} lights={len(sc.lights)} "
            f"w={sc.reward_weight} range={sc.eh_range} episodes={sc.train.episodes} "
            f"ppo={sc.train.ppo_timesteps} objective={sc.objective}{battery}"
        )


@nav.command("run")
def run(
    scenario: str = typer.Option(
        "base1", help="A scenario name (see `navigate list`) or a scenario file FILE.json."
    ),
    method: str = typer.Option(
        "qlearning", help="qlearning, ppo or exact.", callback=choice("qlearning", "ppo", "exact")
    ),
    eh: bool = typer.Option(True, "--eh/--no-eh", help="Harvest in the reward."),
    both: bool = typer.Option(False, help="Run with and without EH (for the ratio columns)."),
    seed: int = typer.Option(0, help="Training seed.", min=0, max=SEED_MAX),
    episodes: int = typer.Option(
        0, help="Override the Q-learning episodes (0: the scenario's).", min=0, max=10_000_000
    ),
    timesteps: int = typer.Option(
        0, help="Override the PPO timesteps (0: the scenario's).", min=0, max=100_000_000
    ),
    exact: str = typer.Option(
        "auto",
        help="Reference: auto, dp, bounds or cpsat.",
        callback=choice("auto", "dp", "bounds", "cpsat"),
    ),
    cache: Path = typer.Option(None, help="Model cache (default ~/.cache/easdst/navigation)."),
    out: Path = typer.Option(Path("nav-out"), "-o", "--out", help="Output directory."),
) -> None:
    """Train and evaluate one method on one scenario; with the exact optimum for the gap.

    ``--scenario FILE.json`` runs a grid of one's own (JSON Schema:
    ``navigation/scenario.schema.json``); a malformed file exits 2 naming the field.
    """
    from easdst.bench.studies import add_navigation_run, navigation_rows
    from navigation.cases import get_scenario
    from navigation.report import write_report
    from navigation.runner import run_one

    sc = get_scenario(scenario)  # a bad name or file fails here, before any output
    if sc.objective == "energy":
        both = False  # the energy objective always counts the battery's energy
    settings = (False, True) if both else (eh,)
    methods = [method] if method == "exact" else [method, "exact"]
    for m in methods:
        for e in settings:
            t0 = time.perf_counter()
            row = run_one(
                sc,
                m,
                e,
                seed=seed,
                cache_dir=cache,
                episodes=episodes or None,
                ppo_timesteps=timesteps or None,
                exact_method=exact,
                qtable_dir=out / "qtables",
            )
            add_navigation_run(out / "runs.sqlite", row)
            typer.echo(
                f"{sc.name} {m} {'EH' if e else 'no EH'}: {row['successes']}/{row['successes'] + row['failures']} "
                f"successes, path {row['avg_path_length']:.2f}, EH {row['avg_eh']:.2f}, "
                f"mean reward {row['mean_total_reward']:.3f} ({time.perf_counter() - t0:.2f} s)"
            )
    report = write_report(navigation_rows(out / "runs.sqlite"), out, known={sc.name: sc})
    typer.echo(f"report: {report}")


@nav.command("study")
def study(
    config: Path = typer.Argument(..., help="Study TOML (see bench/navigation-*.toml)."),
    out: Path = typer.Option(Path("nav-study"), "-o", "--out", help="Output directory."),
    workers: int = typer.Option(
        0, help="Dask workers (0: the config's; 1: in-process).", min=0, max=256
    ),
    cache: Path = typer.Option(None, help="Model cache (default ~/.cache/easdst/navigation)."),
    resume: bool = typer.Option(
        False, "--resume", help="continue the store in the output directory (same config)"
    ),
) -> None:
    """Run a batch study and write its SQLite store and report."""
    import shlex
    import sys

    from easdst.bench.progress import BenchProgress
    from easdst.bench.studies import load_navigation_config, navigation_rows, run_navigation_study
    from navigation.report import write_report

    cfg, text = load_navigation_config(config)
    plan = cfg.plan()
    if workers:
        plan["workers"] = workers
    t0 = time.perf_counter()
    command = shlex.join(["easdst", *sys.argv[1:]])
    with BenchProgress() as bar:
        db = run_navigation_study(
            cfg,
            out,
            workers=plan["workers"],
            cache_dir=cache,
            text=text,
            resume=resume,
            command=command,
            progress=bar,
        )
    report = write_report(navigation_rows(db), out)
    (out / "config.json").write_text(json.dumps(plan, indent=1))
    typer.echo(f"{db}, {report} ({time.perf_counter() - t0:.1f} s)")


@nav.command("tables")
def tables(
    store: Path = typer.Argument(..., help="A navigation study's runs.sqlite."),
    out: Path = typer.Option(None, "-o", "--out", help="Output directory (default: the store's)."),
) -> None:
    """Write tables.md: every table of the study beside ours, with spread and verdicts."""
    from easdst.bench.studies import navigation_rows
    from navigation.tables import write_tables

    rows = navigation_rows(store)
    path = write_tables(rows, out or Path(store).parent)
    typer.echo(str(path))


@nav.command("show")
def show(
    scenario: str = typer.Option("base1", help="A scenario name or a scenario file FILE.json."),
    store: Path = typer.Option(None, help="A runs.sqlite to take a path from."),
    method: str = typer.Option("qlearning", help="Method of the stored path."),
    eh: bool = typer.Option(True, "--eh/--no-eh", help="EH setting of the stored path."),
    start: int = typer.Option(0, help="Index of the start position.", min=0),
    out: Path = typer.Option(None, "-o", "--out", help="Write a PNG instead of text."),
) -> None:
    """Print the grid (and one stored path) as text, or draw it to a PNG."""
    from easdst.bench.studies import navigation_rows
    from easdst.errors import EasdstError
    from easdst.files import check_output_file
    from navigation.cases import get_scenario
    from navigation.render import render_png, render_text
    from navigation.scenario import ScenarioError

    if out is not None:
        check_output_file(out, image=True)
    sc = get_scenario(scenario)
    if sc.starts and start >= len(sc.starts):
        raise EasdstError(
            f"scenario {scenario} has {len(sc.starts)} start positions (0..{len(sc.starts) - 1})",
            field="--start",
        )
    paths: list = [[s] for s in sc.starts[start]] if sc.starts else []
    if store is not None:
        match = [
            r
            for r in navigation_rows(store)
            if (r["scenario"], r["method"], r["eh"]) == (sc.name, method, eh)
        ]
        if not match:
            raise ScenarioError(f"no {method} run with eh={eh} for {scenario}", file=str(store))
        trial = match[0]["trials"][start]
        paths = trial["paths"]
        typer.echo(
            f"reward {trial['total_reward']:.3f}, EH {sum(trial['eh']):.3f}, steps {trial['steps']}"
        )
    if out is not None:
        render_png(sc, paths, out, title=f"{scenario} {method} {'EH' if eh else 'no EH'}")
        typer.echo(str(out))
    else:
        typer.echo(render_text(sc, paths), nl=False)


def register(app: typer.Typer) -> None:
    """Add the ``navigate`` sub-app."""
    app.add_typer(nav, name="navigate")
