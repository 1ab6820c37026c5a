"""Instance commands: ``easdst generate``, ``easdst compile``, ``easdst show`` (SPEC section 10)."""

from __future__ import annotations

from pathlib import Path

import typer

from easdst.cli._values import SEED_MAX
from easdst.compiled import CompiledInstance
from easdst.generate import PRESETS


def generate_cmd(
    preset: str = typer.Option(..., "--preset", help=f"one of: {', '.join(PRESETS)}"),
    output: Path = typer.Option(..., "-o", "--output", help="instance file to write"),
    robots: int | None = typer.Option(None, "--robots", help="robots N (paper-b, paper-c, random)"),
    tasks: int | None = typer.Option(None, "--tasks", help="tasks M (paper-a, paper-c, random)"),
    orders: int | None = typer.Option(None, "--orders", help="orders (paper-c, random)"),
    seed: int = typer.Option(
        0, "--seed", help="random seed (same seed, same file)", min=0, max=SEED_MAX
    ),
    chargers: int | None = typer.Option(
        None, "--chargers", help="number of chargers (paper-c, random)"
    ),
    capacity: int | None = typer.Option(None, "--capacity", help="robots per charger"),
    deadline_slack: float | None = typer.Option(
        None, "--deadline-slack", help="slack on the deadline bound"
    ),
    deadline_scale: float | None = typer.Option(
        None, "--deadline-scale", help="multiply all deadlines"
    ),
    payload_min: float | None = typer.Option(None, "--payload-min", help="kg"),
    payload_max: float | None = typer.Option(None, "--payload-max", help="kg"),
    harvest_scale: float | None = typer.Option(None, "--harvest-scale", help="multiply harvest"),
    battery_wh: float | None = typer.Option(None, "--battery-wh", help="battery capacity (Wh)"),
    full_charge_s: float | None = typer.Option(
        None, "--full-charge-s", help="full charge time (s)"
    ),
    charge_min: float | None = typer.Option(
        None, "--charge-min", help="initial charge lower bound"
    ),
    charge_max: float | None = typer.Option(
        None, "--charge-max", help="initial charge upper bound"
    ),
    unordered: bool = typer.Option(
        False, "--unordered", help="orders need not complete in sequence"
    ),
    name: str | None = typer.Option(None, "--name", help="instance name"),
) -> None:
    """Write an instance file (presets of SPEC section 8, or random)."""
    from easdst.compile import compile_instance
    from easdst.files import check_output_file
    from easdst.generate import GeneratorError, generate
    from easdst.instance import save_instance

    check_output_file(output)
    try:
        inst = generate(
            preset,
            robots=robots,
            tasks=tasks,
            orders=orders,
            seed=seed,
            chargers=chargers,
            capacity=capacity,
            deadline_slack=deadline_slack,
            deadline_scale=deadline_scale,
            payload_min=payload_min,
            payload_max=payload_max,
            harvest_scale=harvest_scale,
            battery_wh=battery_wh,
            full_charge_s=full_charge_s,
            charge_min=charge_min,
            charge_max=charge_max,
            ordered_orders=False if unordered else None,
            name=name,
        )
    except GeneratorError as exc:  # name the command-line flag of the knob
        flag = "--" + str(exc.field or "preset").replace("_", "-")
        raise GeneratorError(exc.detail, field=flag, fix=exc.fix) from None
    compile_instance(inst, file=str(output))  # refuse to write an instance that cannot compile
    save_instance(inst, output)
    typer.echo(
        f"wrote {output} ({len(inst.robots)} robots, {len(inst.tasks)} tasks, {len(inst.orders)} orders)"
    )


def compile_cmd(
    file: Path = typer.Argument(..., help="instance file"),
    as_json: bool = typer.Option(
        False, "--json", help="print the compiled arrays as one JSON object"
    ),
) -> None:
    """Print the compiled integer arrays (ds, mJ) of an instance."""
    from easdst.compile import load_compiled

    compiled = load_compiled(file)
    if as_json:
        typer.echo(compiled.to_json())
        return
    _summary(compiled)


def _summary(c: CompiledInstance) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    head = Table(title=f"{c.name}  (digest {c.digest()})", show_header=False)
    net = c.task_net()
    rows = [
        (
            "robots / tasks / orders / chargers",
            f"{c.n_robots} / {c.n_tasks} / {c.n_orders} / {c.n_chargers}",
        ),
        ("nodes", str(c.n_nodes)),
        ("task time (s) min / mean / max", _triple(c.task_time / 10)),
        ("task net energy (J) min / mean / max", _triple(net / 1000)),
        ("task harvest (mJ) min / mean / max", _triple(c.task_harvest)),
        ("empty leg time (s) max", f"{c.leg_time.max() / 10:.1f}"),
        ("reserve (J) min / max", f"{c.reserve.min() / 1000:.1f} / {c.reserve.max() / 1000:.1f}"),
        ("all tasks, net energy (Wh)", f"{net.sum() / 3.6e6:.3f}"),
        ("ordered orders", str(c.ordered_orders)),
    ]
    for label, value in rows:
        head.add_row(label, value)
    console.print(head)
    robots = Table(title="robots")
    for col in ("robot", "start node", "e_max (Wh)", "e0 (Wh)", "e0 (%)"):
        robots.add_column(col, justify="right")
    for r in range(c.n_robots):
        robots.add_row(
            str(r),
            str(int(c.start_node[r])),
            f"{c.e_max[r] / 3.6e6:.3f}",
            f"{c.e0[r] / 3.6e6:.3f}",
            f"{100 * c.e0[r] / c.e_max[r]:.1f}",
        )
    console.print(robots)
    orders = Table(title="orders")
    for col in ("order", "tasks", "deadline (s)"):
        orders.add_column(col, justify="right")
    for m in range(c.n_orders):
        ts = c.tasks_of_order(m)
        orders.add_row(
            str(m), f"{ts.min()}-{ts.max()}" if len(ts) else "-", f"{c.deadline[m] / 10:.1f}"
        )
    console.print(orders)
    chargers = Table(title="chargers")
    for col in ("charger", "node", "capacity", "rate (mJ/ds)", "full charge of robot 0 (s)"):
        chargers.add_column(col, justify="right")
    for k in range(c.n_chargers):
        full_s = c.charge_time(k, int(c.e_max[0])) / 10
        chargers.add_row(
            str(k),
            str(int(c.charger_node[k])),
            str(int(c.capacity[k])),
            str(int(c.charge_rate[k])),
            f"{full_s:.1f}",
        )
    console.print(chargers)


def _triple(a) -> str:
    return f"{a.min():.1f} / {a.mean():.1f} / {a.max():.1f}"


def show_cmd(
    file: Path = typer.Argument(..., help="instance file"),
    output: Path = typer.Option(..., "-o", "--output", help="PNG to write"),
) -> None:
    """Draw the map, shelves, stations, chargers, robots and tasks over the harvest heat map."""
    from easdst.compile import load_feasible_instance
    from easdst.files import check_output_file
    from easdst.plots.map import plot_instance

    check_output_file(output, image=True)
    inst = load_feasible_instance(file)
    plot_instance(inst, output)
    typer.echo(f"wrote {output}")


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("generate")(generate_cmd)
    app.command("compile")(compile_cmd)
    app.command("show")(show_cmd)
