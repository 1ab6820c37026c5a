"""The generator: paper presets as published, determinism, shipped files reproducible."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from easdst.cli import main
from easdst.compile import compile_instance, load_compiled
from easdst.errors import EasdstError
from easdst.generate import SCENARIO_A_CHARGES, deadlines_by_rule, generate
from easdst.instance import dump_instance
from tests import paths

ROOT = paths.ROOT


def test_validation_preset_compiles_to_the_published_numbers(tmp_path, capsys):
    path = tmp_path / "v.json"
    main(["generate", "--preset", "paper-validation", "-o", str(path)])
    capsys.readouterr()
    main(["compile", str(path), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert len(data["task_time"]) == 50 and data["n_tasks"] == 50
    assert data["deadline"] == [5500, 8500, 12000, 17000]
    assert data["e_max"] == [72_000_000] * 4
    assert data["e0"] == [18_000_000, 18_720_000, 7_920_000, 12_960_000]
    sizes = np.bincount(data["order_of"]).tolist()
    assert sizes == [13, 8, 15, 14]
    # a full charge takes 1350 s, up to the one rounding of the rate
    full = -(-data["e_max"][0] // data["charge_rate"][0])
    assert abs(full - 13500) <= 1
    assert data["capacity"] == [2]
    for key in ("nodes", "start_node", "pick_node", "drop_node", "charger_node", "ordered_orders"):
        assert key in data


def test_same_seed_gives_the_same_bytes_and_another_seed_does_not():
    a = dump_instance(generate("random", robots=3, tasks=6, orders=2, seed=4))
    b = dump_instance(generate("random", robots=3, tasks=6, orders=2, seed=4))
    c = dump_instance(generate("random", robots=3, tasks=6, orders=2, seed=5))
    assert a == b and a != c


def test_generate_cli_is_deterministic_across_processes(tmp_path):
    outs = []
    for k in range(2):
        out = tmp_path / f"g{k}.json"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "easdst.cli",
                "generate",
                "--preset",
                "paper-a",
                "--tasks",
                "15",
                "--seed",
                "3",
                "-o",
                str(out),
            ],
            check=True,
            capture_output=True,
        )
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_paper_a_has_six_robots_with_the_published_charges_and_orders_of_ten():
    inst = generate("paper-a", tasks=40, seed=1)
    assert [r.initial_charge for r in inst.robots] == list(SCENARIO_A_CHARGES)
    assert len(inst.tasks) == 40 and len(inst.orders) == 4
    assert all(r.battery_wh == 20.0 for r in inst.robots)


def test_paper_b_has_a_hundred_tasks():
    inst = generate("paper-b", robots=9)
    assert len(inst.robots) == 9 and len(inst.tasks) == 100 and len(inst.orders) == 10


def test_rule_deadlines_grow_with_orders_and_with_slack():
    inst = generate("random", robots=2, tasks=6, orders=3, seed=2)
    tight = deadlines_by_rule(inst, 1.0)
    loose = deadlines_by_rule(inst, 2.0)
    assert tight == sorted(tight)
    assert all(b >= 2 * a - 1 for a, b in zip(tight, loose, strict=True))
    c = compile_instance(inst)
    # the first order cannot end before its longest task does
    first = c.tasks_of_order(0)
    assert tight[0] * 10 >= c.task_time[first].max()


def test_deadline_scale_multiplies_the_published_deadlines():
    inst = generate("paper-validation", deadline_scale=2.0)
    assert [o.deadline_s for o in inst.orders] == [1100.0, 1700.0, 2400.0, 3400.0]


def test_payload_range_is_respected():
    inst = generate("random", tasks=8, payload_min=2.0, payload_max=3.0, seed=9)
    assert all(2.0 <= t.payload_kg <= 3.0 for t in inst.tasks)


def test_picks_are_at_shelf_faces_and_drops_at_stations():
    inst = generate("paper-a", tasks=30)
    drops = {(s.drop.x, s.drop.y) for s in inst.map.stations}
    assert {(t.drop.x, t.drop.y) for t in inst.tasks} <= drops
    for t in inst.tasks:
        gaps = [
            max(
                s.x - t.pick.x,
                t.pick.x - (s.x + s.width),
                s.y - t.pick.y,
                t.pick.y - (s.y + s.height),
            )
            for s in inst.map.shelves
        ]
        assert min(gaps) == pytest.approx(0.5)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"preset": "nope"},
        {"preset": "paper-validation", "robots": 3},
        {"preset": "random", "tasks": 2, "orders": 3},
        {"preset": "random", "colour": 1},
    ],
)
def test_bad_generator_requests_are_user_errors(kwargs):
    with pytest.raises(EasdstError):
        generate(**kwargs)


def test_bad_generator_request_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["generate", "--preset", "nope", "-o", str(tmp_path / "x.json")])
    assert exc.value.code == 2
    assert "unknown preset" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()


@pytest.mark.slow
@pytest.mark.parametrize("script", ["make_small.py", "make_paper.py"])
def test_shipped_instances_regenerate_byte_for_byte(script):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "instances" / script), "--check"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr


def test_small_instances_are_small_and_two_force_charging():
    sys.path.insert(0, str(ROOT / "instances"))
    try:
        from make_small import MUST_CHARGE, first_task_need
    finally:
        sys.path.pop(0)
    files = sorted((ROOT / "instances" / "small").glob("*.json"))
    assert 6 <= len(files) <= 8
    forced = 0
    for f in files:
        c = load_compiled(f)
        assert c.n_robots <= 3 and c.n_tasks <= 8
        if (c.e0 < first_task_need(c)).all():
            forced += 1
    assert forced >= len(MUST_CHARGE) >= 2


# ----------------------------------------------------------------------------- paper-c (issue 15)
def test_paper_c_is_deterministic_per_seed_and_differs_across_seeds():
    one = dump_instance(generate("paper-c", robots=4, tasks=16, seed=3))
    assert one == dump_instance(generate("paper-c", robots=4, tasks=16, seed=3))
    assert one != dump_instance(generate("paper-c", robots=4, tasks=16, seed=4))


def test_paper_c_has_small_batteries_and_fewer_charger_slots_than_robots():
    for n in (4, 6):
        inst = generate("paper-c", robots=n, tasks=12, seed=0)
        c = compile_instance(inst)
        assert c.n_robots == n and c.n_tasks == 12
        assert int(c.capacity.sum()) < n
        # no robot can do two average tasks and keep its reserve without charging
        assert c.e0.max() < 2 * c.task_energy.mean() + c.reserve.mean()


def test_paper_c_deadlines_scale_with_slack_and_count_charging():
    from easdst.generate import charging_deadline_base

    inst = generate("paper-c", robots=4, tasks=20, seed=1)
    base = charging_deadline_base(inst)
    assert [o.deadline_s for o in inst.orders] == [float(np.ceil(2.0 * b)) for b in base]
    # the charging term is there: a battery as large as the paper's removes it
    rich = generate(
        "paper-c", robots=4, tasks=20, seed=1, battery_wh=20.0, charge_min=0.9, charge_max=0.9
    )
    assert charging_deadline_base(rich)[-1] < base[-1]


def test_paper_c_small_instance_is_feasible_and_its_best_schedule_charges():
    from easdst.result import Variant
    from easdst.solvers import solve

    c = compile_instance(generate("paper-c", robots=4, tasks=10, seed=0))
    variant = Variant("fixed", "full", "aware")
    greedy = solve(c, "greedy", variant)
    assert greedy.feasible
    best = solve(c, "ig", variant, params={"iterations": 100}, warm_start=greedy)
    assert best.feasible and best.objective <= greedy.objective
    charged = [any(e.kind == "charge" for e in rs.events) for rs in best.schedule.robots]
    assert sum(charged) >= 1


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"robots": 1}, "robots"),
        ({"robots": 4, "capacity": 4}, "capacity"),
        ({"robots": 4, "chargers": 2, "capacity": 2}, "capacity"),
        ({"tasks": 3, "orders": 4}, "orders"),
        ({"charge_min": 0.5}, "charge_min"),
    ],
)
def test_paper_c_refuses_knobs_that_break_its_promise(kwargs, field):
    with pytest.raises(EasdstError) as exc:
        generate("paper-c", **kwargs)
    assert exc.value.field == field


def test_paper_c_refusals_come_before_generating_as_a_config_load_does():
    from easdst.generate import check_request

    with pytest.raises(EasdstError) as exc:
        check_request("paper-c", robots=6, knobs={"capacity": 3})
    assert exc.value.field == "capacity"
    check_request("paper-c", robots=6, tasks=40, seed=0)  # the defaults are accepted
