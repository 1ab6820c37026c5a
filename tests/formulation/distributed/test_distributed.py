"""Properties of the distributed per-device variant (SPEC section 9, issue 8)."""

from __future__ import annotations

import pytest

from formulation.distributed.algorithm import ConfigError, MethodConfig, run_distributed
from formulation.distributed.centralised import solve_centralised
from formulation.distributed.generator import generate
from formulation.distributed.instance import Cell, Device, Edge, Subtask, SwarmInstance
from formulation.distributed.plan import local_violations, score
from formulation.distributed.simulator import execute

ALL_METHODS = [
    ("full", "mgm"),
    ("full", "dsa"),
    ("periodic", "mgm"),
    ("periodic", "dsa"),
    ("event", "mgm"),
    ("event", "dsa"),
    ("sensing", "dsa"),
    ("none", "dsa"),
]


def _config(obs: str, rule: str, **kw) -> MethodConfig:
    return MethodConfig(
        observation=obs, rule=rule, period=2, max_rounds=6, local_time_limit=5.0, **kw
    )


@pytest.mark.parametrize(
    "knobs",
    [
        {"devices": 3, "slots": 24, "seed": 1},
        {"devices": 4, "slots": 24, "seed": 2, "coupling": 1.0},
        {"devices": 4, "slots": 24, "seed": 3, "forecast_error": 0.2},
        {"devices": 1, "slots": 24, "seed": 4},
    ],
)
def test_centralised_cpsat_and_milp_optima_agree(knobs):
    inst = generate(**knobs)
    cp = solve_centralised(inst, "cpsat", time_limit=60)
    mi = solve_centralised(inst, "milp", time_limit=60)
    assert cp.status == mi.status == "optimal"
    assert cp.objective == mi.objective
    assert score(inst, cp.plan).objective == cp.objective


def test_centralised_plan_is_locally_feasible_and_runs_as_planned():
    inst = generate(devices=4, slots=24, seed=5, coupling=1.0)
    ref = solve_centralised(inst)
    assert all(not local_violations(inst, i, ref.plan) for i in range(len(inst.devices)))
    ex = execute(inst, ref.plan)
    assert (ex.objective, ex.dropped, ex.brownouts) == (ref.objective, 0, 0)


@pytest.mark.parametrize(("obs", "rule"), ALL_METHODS)
def test_every_method_has_zero_gap_with_one_device(obs, rule):
    inst = generate(devices=1, slots=24, seed=7)
    ref = solve_centralised(inst)
    run = run_distributed(inst, _config(obs, rule))
    assert execute(inst, run.plan, run.overhead).objective == ref.objective
    assert sum(run.messages.values()) == 0


@pytest.mark.parametrize(("obs", "rule"), ALL_METHODS)
def test_every_method_has_zero_gap_without_coupling(obs, rule):
    # Free radio and observation: without coupling the only thing a method can lose is the
    # energy its overhead costs, and that is what this test removes.
    inst = generate(devices=4, slots=24, seed=8, coupling=0.0, tx_energy_per_kib=0, obs_energy=0)
    assert inst.neighbours and not inst.coupled_pairs()
    ref = solve_centralised(inst)
    run = run_distributed(inst, _config(obs, rule))
    assert execute(inst, run.plan, run.overhead).objective == ref.objective
    if obs == "event":
        after_first = run.trace[-1]["messages"] - run.trace[1]["messages"]
        assert after_first == 0


@pytest.mark.parametrize("obs", ["sensing", "none"])
def test_sensing_and_none_send_no_messages_and_no_bytes(obs):
    inst = generate(devices=5, slots=24, seed=9, coupling=1.0)
    run = run_distributed(inst, _config(obs, "dsa"))
    assert run.messages == {"plan": 0, "gain": 0}
    assert run.bytes == {"plan": 0, "gain": 0}


def test_sensing_charges_observation_energy_and_none_charges_nothing():
    inst = generate(devices=5, slots=24, seed=9, coupling=1.0)
    sensing = run_distributed(inst, _config("sensing", "dsa"))
    none = run_distributed(inst, _config("none", "dsa"))
    assert sensing.obs_count > 0
    assert sum(sensing.overhead) == sensing.obs_count * inst.devices[0].obs_energy
    assert sum(none.overhead) == 0


@pytest.mark.parametrize("rule", ["mgm", "dsa"])
def test_full_exchange_sends_rounds_times_directed_pairs_plan_messages(rule):
    inst = generate(devices=5, slots=24, seed=10, coupling=1.0)
    run = run_distributed(inst, _config("full", rule))
    pairs = 2 * len(inst.neighbours)
    assert run.messages["plan"] == run.rounds * pairs
    # MGM-full also announces its gain to every neighbour every round; DSA sends no gains.
    assert run.messages["gain"] == (run.rounds * pairs if rule == "mgm" else 0)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_mgm_with_full_exchange_never_decreases_the_potential(seed):
    inst = generate(devices=5, slots=24, seed=seed, coupling=1.0)
    run = run_distributed(inst, _config("full", "mgm"))
    phi = [row["objective"] for row in run.trace]
    assert all(b >= a for a, b in zip(phi, phi[1:], strict=False))


@pytest.mark.parametrize("seed", [14, 15])
@pytest.mark.parametrize(("obs", "rule"), ALL_METHODS)
def test_no_executed_schedule_ever_browns_out_a_device(seed, obs, rule):
    inst = generate(devices=4, slots=24, seed=seed, coupling=0.8, forecast_error=0.3, harvest=0.6)
    run = run_distributed(inst, _config(obs, rule, sensing_noise=0.2))
    ex = execute(inst, run.plan, run.overhead)
    assert ex.brownouts == 0 and ex.min_margin >= 0


def test_simulator_drops_a_subtask_whose_input_did_not_arrive():
    inst = _two_device_chain()
    # device 1 infers at slot 2 from device 0's sensing, which does not run
    ex = execute(inst, (None, 2, 4))
    assert ex.executed == (None, None, None)
    assert ex.dropped == 2  # the infer, and then the transmit whose input was the infer
    full = execute(inst, (0, 2, 4))
    assert full.dropped == 0 and full.objective == score(inst, (0, 2, 4)).objective > 0


def test_lag_is_respected_by_the_completion_rule():
    inst = _two_device_chain(lag=2)
    assert score(inst, (0, 2, 4)).dropped == 2  # sense ends at 2, infer may start at 4
    assert score(inst, (0, 4, 6)).dropped == 0


def test_mgm_is_refused_with_sensing_or_none():
    with pytest.raises(ConfigError):
        MethodConfig(observation="sensing", rule="mgm")


def _two_device_chain(lag: int = 0) -> SwarmInstance:
    H = 10
    dev = [Device(i, 0, 50, 40, 0, (1,) * H, (1,) * H, position=(0.1 * i, 0.0)) for i in range(2)]
    subs = [
        Subtask(0, 0, "sense", 2, 2, 0, H - 1),
        Subtask(1, 1, "infer", 1, 3, 0, H - 1),
        Subtask(2, 1, "transmit", 1, 3, 0, H - 1, utility=10),
    ]
    return SwarmInstance(
        slots=H,
        devices=tuple(dev),
        subtasks=tuple(subs),
        edges=(Edge(0, 1, lag), Edge(1, 2, 0)),
        cells=(Cell(0, (0,), (1,) * H),),
        neighbours=((0, 1),),
    )


@pytest.mark.parametrize("error", [0.05, 0.2, 0.5])
def test_derated_forecast_never_exceeds_the_true_harvest(error):
    inst = generate(devices=6, slots=48, seed=16, forecast_error=error)
    for i, dev in enumerate(inst.devices):
        assert all(p <= h for p, h in zip(inst.planning_harvest(i), dev.harvest, strict=True))


def test_forecast_error_changes_only_the_forecast():
    a = generate(devices=5, slots=24, seed=17)
    b = generate(devices=5, slots=24, seed=17, forecast_error=0.3)
    assert a.subtasks == b.subtasks and a.cells == b.cells and a.edges == b.edges
    assert [d.harvest for d in a.devices] == [d.harvest for d in b.devices]
    assert [d.forecast for d in a.devices] != [d.forecast for d in b.devices]


def _own_plans(inst, device, base):
    """Every plan of ``device``'s subtasks (start or idle each) on top of ``base``."""
    import itertools

    ks = inst.subtasks_of[device]
    options = [[None, *inst.subtasks[k].starts()] for k in ks]
    for combo in itertools.product(*options):
        plan = list(base)
        for k, s in zip(ks, combo, strict=True):
            plan[k] = s
        yield plan


def test_local_model_objective_is_the_exact_marginal_contribution():
    from formulation.distributed.backends import solve_model
    from formulation.distributed.model import build_model, plan_from_values

    inst = generate(devices=5, slots=24, seed=18, coupling=1.0)
    ref = solve_centralised(inst)
    rng = __import__("random").Random(0)
    for i in range(len(inst.devices)):
        belief = [s if rng.random() < 0.7 else None for s in ref.plan]
        m = build_model(inst, [i], fixed=belief)
        out = solve_model(m, "cpsat")
        cand = plan_from_values(m, out.values, belief)
        idle = list(belief)
        for k in inst.subtasks_of[i]:
            idle[k] = None
        assert out.status == "optimal"
        assert out.objective == score(inst, cand).objective - score(inst, idle).objective


def test_local_best_response_matches_brute_force_on_a_tiny_instance():
    from formulation.distributed.backends import solve_model
    from formulation.distributed.model import build_model, plan_from_values

    inst = generate(devices=3, slots=9, subtasks_per_device=3, seed=19, coupling=1.0)
    assert any(inst.subtasks[e.before].device != inst.subtasks[e.after].device for e in inst.edges)
    belief = list(solve_centralised(inst).plan)
    for i in range(len(inst.devices)):
        m = build_model(inst, [i], fixed=belief)
        cand = plan_from_values(m, solve_model(m, "cpsat").values, belief)
        best = max(
            score(inst, p).objective
            for p in _own_plans(inst, i, belief)
            if not local_violations(inst, i, p)
        )
        assert score(inst, cand).objective == best


def test_centralised_optimum_matches_brute_force_on_a_tiny_instance():
    import itertools

    inst = generate(devices=2, slots=8, subtasks_per_device=2, seed=20, coupling=1.0)
    options = [[None, *s.starts()] for s in inst.subtasks]
    best = max(
        score(inst, p).objective
        for p in itertools.product(*options)
        if all(not local_violations(inst, i, p) for i in range(len(inst.devices)))
    )
    assert solve_centralised(inst, "cpsat").objective == best
    assert solve_centralised(inst, "milp").objective == best
