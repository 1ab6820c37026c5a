"""Properties of the distributed per-device variant (SPEC section 9, issue 8)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from formulation.distributed.algorithm import ConfigError, MethodConfig, run_distributed
from formulation.distributed.centralised import solve_centralised
from formulation.distributed.generator import generate
from formulation.distributed.instance import Cell, Device, Edge, Subtask, SwarmInstance
from formulation.distributed.plan import local_violations, score
from formulation.distributed.simulator import execute

OBSERVATIONS = ("full", "periodic", "event", "sensing", "none")
RULES = ("mgm", "dsa", "mgm2", "maxsum")
ALL_METHODS = [(o, r) for o in OBSERVATIONS for r in RULES]
OFFLINE_METHODS = [(o, r) for o, r in ALL_METHODS if o != "sensing"]


def _config(obs: str, rule: str, mode: str = "online", **kw) -> MethodConfig:
    return MethodConfig(observation=obs, rule=rule, mode=mode, period=2, max_rounds=6, **kw)


def _modes(methods):
    return [
        (m, o, r)
        for m in ("online", "offline")
        for o, r in methods
        if m == "online" or o != "sensing"
    ]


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


@pytest.mark.parametrize(("mode", "obs", "rule"), _modes(ALL_METHODS))
def test_every_method_has_zero_gap_with_one_device(mode, obs, rule):
    inst = generate(devices=1, slots=24, seed=7)
    ref = solve_centralised(inst)
    run = run_distributed(inst, _config(obs, rule, mode))
    assert run.execution.objective == ref.objective
    assert sum(run.messages.values()) == 0 and sum(run.overhead) == 0


# The reproduction of issue 17 (`swarm generate --devices 4 --slots 30 --subtasks 4
# --coupling 0 --radius 0.8 --seed 203`): centralised 47, MGM-full 42 and sensing-DSA 32
# before the fix. Default costs: the radio model and obs_energy as generated.
UNCOUPLED = {
    "devices": 4,
    "slots": 30,
    "subtasks_per_device": 4,
    "coupling": 0.0,
    "radius": 0.8,
    "seed": 203,
}


@pytest.fixture(scope="module")
def uncoupled():
    inst = generate(**UNCOUPLED)
    assert inst.neighbours and not inst.coupled_pairs()
    return inst, solve_centralised(inst)


@pytest.mark.parametrize(("mode", "obs", "rule"), _modes(ALL_METHODS))
def test_every_method_has_zero_gap_without_coupling_at_default_costs(uncoupled, mode, obs, rule):
    inst, ref = uncoupled
    assert ref.status == "optimal" and ref.objective == 47
    run = run_distributed(inst, _config(obs, rule, mode))
    assert run.execution.objective == ref.objective
    if obs == "event":
        first = next(row for row in run.trace if row["round"] == 1)
        assert run.trace[-1]["messages"] == first["messages"] == 0


def test_release_leaves_no_affordable_subtask_unplanned():
    # After a negotiation each device re-solves with the energy it actually spent: no single
    # subtask that still fits its battery with the overhead it paid would raise Φ.
    inst = generate(devices=5, slots=24, seed=21, coupling=1.0, harvest=0.6)
    run = run_distributed(inst, _config("full", "mgm", "offline"))
    plan = list(run.plan)
    base = score(inst, plan).objective
    for i in range(len(inst.devices)):
        for k in inst.subtasks_of[i]:
            if plan[k] is not None:
                continue
            for s in inst.subtasks[k].starts():
                trial = list(plan)
                trial[k] = s
                if not local_violations(inst, i, trial, reserve=run.overhead[i]):
                    assert score(inst, trial).objective <= base


@pytest.mark.parametrize("obs", ["sensing", "none"])
def test_sensing_and_none_send_no_plans_and_dsa_sends_nothing(obs):
    inst = generate(devices=5, slots=24, seed=9, coupling=1.0)
    dsa = run_distributed(inst, _config(obs, "dsa"))
    assert sum(dsa.messages.values()) == 0 and sum(dsa.bytes.values()) == 0
    mgm = run_distributed(inst, _config(obs, "mgm"))
    assert mgm.messages["plan"] == 0 and mgm.messages["gain"] > 0


def test_sensing_charges_observation_energy_and_none_charges_nothing():
    inst = generate(devices=5, slots=24, seed=9, coupling=1.0)
    sensing = run_distributed(inst, _config("sensing", "dsa"))
    none = run_distributed(inst, _config("none", "dsa"))
    assert sensing.obs_count > 0
    assert sum(sensing.overhead) == sensing.obs_count * inst.devices[0].obs_energy
    assert sum(none.overhead) == 0


@pytest.mark.parametrize("mode", ["online", "offline"])
@pytest.mark.parametrize("rule", ["mgm", "dsa", "mgm2", "maxsum"])
def test_full_exchange_message_counts_equal_the_formula_when_no_budget_binds(mode, rule):
    inst = generate(devices=5, slots=24, seed=10, coupling=1.0)
    run = run_distributed(inst, _config("full", rule, mode))
    assert run.suppressed == run.suppressed_rx == 0
    directed = 2 * len(inst.coupled_pairs())
    assert run.messages["plan"] == run.rounds * directed
    # MGM and MGM-2 announce a gain to every coupled neighbour every round; DSA sends none.
    assert run.messages["gain"] == (run.rounds * directed if rule in ("mgm", "mgm2") else 0)
    if rule == "maxsum":
        from formulation.distributed.factors import factor_graph

        members = sum(len(f.scope) - 1 for f in factor_graph(inst))
        assert run.messages["utility"] == 2 * run.rounds * members  # one q and one r each
    if rule == "mgm2":
        offers = run.messages["offer"]
        assert (
            run.messages["accept"] <= offers
            and run.messages["confirm"] == 2 * run.messages["accept"]
        )


def test_suppressed_messages_are_counted_when_the_budget_binds():
    # A radio 2,000 times dearer than the default: budgets bind at once.
    base = generate(devices=4, slots=24, seed=2, coupling=1.0)
    inst = replace(base, radio=replace(base.radio, unit_mj=0.0005))
    run = run_distributed(inst, _config("full", "mgm", "offline"))
    directed = 2 * len(inst.coupled_pairs())
    assert run.suppressed > 0
    assert run.messages["plan"] + run.suppressed_by_kind.get("plan", 0) == run.rounds * directed
    assert run.execution.brownouts == 0
    phi = [row["objective"] for row in run.trace]
    assert all(b >= a for a, b in zip(phi, phi[1:], strict=False))


@pytest.mark.parametrize("seed", [11, 12, 13])
@pytest.mark.parametrize("rule", ["mgm", "mgm2"])
def test_mgm_and_mgm2_with_full_exchange_never_decrease_the_potential(seed, rule):
    inst = generate(devices=5, slots=24, seed=seed, coupling=1.0)
    run = run_distributed(inst, _config("full", rule, "offline"))
    phi = [row["objective"] for row in run.trace]
    assert all(b >= a for a, b in zip(phi, phi[1:], strict=False))


@pytest.mark.parametrize("seed", [11, 12])
def test_mgm_never_decreases_the_potential_under_loss_and_asynchrony(seed):
    # A lost or missing gain means "do not move", so two neighbours never move together.
    inst = generate(devices=6, slots=24, seed=seed, coupling=1.0)
    cfg = replace(_config("full", "mgm", "offline", loss=0.3, activation=0.7), max_rounds=10)
    run = run_distributed(inst, replace(cfg, seed=seed))
    assert run.lost > 0
    phi = [row["objective"] for row in run.trace]
    assert all(b >= a for a, b in zip(phi, phi[1:], strict=False))


@pytest.mark.parametrize("seed", [14, 15])
@pytest.mark.parametrize(("mode", "obs", "rule"), _modes(ALL_METHODS))
def test_no_executed_schedule_ever_browns_out_a_device(seed, mode, obs, rule):
    inst = generate(devices=4, slots=24, seed=seed, coupling=0.8, forecast_error=0.3, harvest=0.6)
    cfg = _config(obs, rule, mode, sensing_noise=0.2, loss=0.1, seed=seed)
    ex = run_distributed(inst, cfg).execution
    assert ex.brownouts == 0 and ex.min_margin >= 0


def test_runs_are_pure_functions_of_their_seed():
    inst = generate(devices=6, slots=24, seed=3, coupling=0.8, forecast_error=0.1)
    cfg = _config("event", "mgm2", loss=0.2, activation=0.8, latency=1, seed=5)
    a, b = run_distributed(inst, cfg), run_distributed(inst, cfg)
    assert a.trace[-1] == {**b.trace[-1], "time_s": a.trace[-1]["time_s"]}
    assert a.execution == b.execution and a.overhead_per_slot == b.overhead_per_slot


def test_online_replanning_uses_the_harvest_that_arrived():
    # Uncoupled devices (no overhead): each re-plan starts from the true store, which the
    # derated forecast underestimates, and the current plan stays feasible, so online is never
    # worse than offline; with a 40 % forecast error it is better somewhere.
    gains = []
    for seed in (203, 204, 205):
        inst = generate(**{**UNCOUPLED, "seed": seed, "forecast_error": 0.4, "harvest": 0.6})
        offline = run_distributed(inst, _config("none", "dsa", "offline")).execution
        online = run_distributed(inst, _config("none", "dsa", "online", replan_every=3)).execution
        gains.append(online.objective - offline.objective)
    assert min(gains) >= 0 and max(gains) > 0


def test_online_sensing_never_reveals_a_slot_that_has_not_run():
    from formulation.distributed.algorithm import new_state
    from formulation.distributed.observation import exchange

    inst = generate(devices=5, slots=24, seed=22, coupling=1.0)
    ref = solve_centralised(inst).plan
    cfg = _config("sensing", "dsa", sensing_noise=0.0, sensing_delay=1)
    for now in (0, 5, 12, 23):
        state = new_state(inst, cfg)
        state.plan = list(ref)
        for _ in range(now):
            state.world.step(state.plan, [0] * len(inst.devices))
        state.slot = now
        future = list(ref)  # any future plan must leave the observation unchanged
        for k, s in enumerate(future):
            if s is not None and s >= now - 1:
                future[k] = None if s % 2 else max(now, inst.subtasks[k].release)
        views = []
        for plan in (ref, future):
            state.plan = list(plan)
            state.beliefs = [[None] * len(inst.subtasks) for _ in inst.devices]
            state.round = 1
            exchange(state, 1, [True] * len(inst.devices))
            views.append([list(b) for b in state.beliefs])
        assert views[0] == views[1]
        for i, belief in enumerate(views[0]):
            for j in inst.coupled_sets[i]:
                for k in inst.subtasks_of[j]:
                    assert belief[k] is None or belief[k] < now - 1  # ran before now − delay
        assert all(upto <= slot - 1 for slot, _i, upto in state.observed if slot > 0)
    with pytest.raises(ValueError, match="has not run"):
        state.world.activity(0, state.world.slot + 1)


def test_local_enumeration_equals_the_cpsat_local_model():
    import random

    from formulation.distributed.backends import solve_model
    from formulation.distributed.local import apply_row, best_row, device_plans, evaluate
    from formulation.distributed.model import build_model, plan_from_values

    rng = random.Random(1)
    for seed in (1, 2, 3):
        inst = generate(devices=5, slots=24, seed=seed, coupling=1.0, forecast_error=0.1)
        ref = solve_centralised(inst).plan
        for i in range(len(inst.devices)):
            t0 = rng.choice([0, 6, 12])
            belief = [s if rng.random() < 0.7 else None for s in ref]
            for k in inst.subtasks_of[i]:
                if belief[k] is not None and belief[k] >= t0:
                    belief[k] = None
            reserve = [0] * inst.slots
            reserve[t0] = rng.choice([0, 20])
            store = inst.devices[i].e0 - (rng.choice([0, 30]) if t0 else 0)
            done = frozenset(k for k in inst.subtasks_of[i] if belief[k] is not None)
            m = build_model(
                inst, [i], belief, {i: reserve}, start_slot=t0, store={i: store}, known_done=done
            )
            out = solve_model(m, "cpsat")
            dp = device_plans(inst, i, belief, t0, store, reserve)
            assert dp is not None
            if out.objective is None:
                assert len(dp.plans) == 0
                continue
            values = evaluate(inst, dp.free, dp.plans, belief, done)
            mine = apply_row(dp, best_row(values), belief)
            theirs = plan_from_values(m, out.values, belief)
            assert score(inst, mine).objective == score(inst, theirs).objective


def test_factor_graph_sums_to_the_potential():
    import random

    from formulation.distributed.factors import factor_graph

    inst = generate(devices=6, slots=24, seed=23, coupling=1.0)
    factors = factor_graph(inst)
    assert any(len(f.scope) > 1 for f in factors)
    rng = random.Random(0)
    for _ in range(20):
        plan = [rng.choice([None, *s.starts()]) for s in inst.subtasks]
        assert sum(f.value(inst, plan) for f in factors) == score(inst, plan).objective


def test_radio_charges_the_first_order_model_in_the_slot_it_is_spent():
    from formulation.distributed.messages import PlanMessage, encode
    from formulation.distributed.network import Ledger, Network

    inst = generate(devices=2, slots=16, seed=24, coupling=1.0, radius=2.0, unit_mj=0.001)
    ledger = Ledger(inst)
    ledger.slack = [10**9, 10**9]
    net = Network(inst, ledger, latency=2)
    msg = PlanMessage(0, 1, 1, ((0, 3),))
    assert net.send(msg, slot=4, rnd=1)
    bits = 8 * (len(encode(msg)) + 17)
    ack = 8 * 11
    d = inst.distance_m(0, 1)
    tx = (50e-6 + 100e-9 * d * d) * bits + 50e-6 * ack  # mJ: E_tx(frame) + E_rx(ack)
    assert ledger.charged[0][4] == math.ceil(tx / 0.001 - 1e-9)
    assert net.receive(1, slot=5, rnd=2) == []  # latency 2 slots
    assert net.receive(1, slot=6, rnd=3) == [msg]
    rx = 50e-6 * bits + (50e-6 + 100e-9 * d * d) * ack
    assert ledger.charged[1][6] == math.ceil(rx / 0.001 - 1e-9)


def test_a_lost_frame_costs_its_sender_only_and_is_never_delivered():
    from formulation.distributed.messages import GainMessage
    from formulation.distributed.network import Ledger, Network

    inst = generate(devices=2, slots=16, seed=24, coupling=1.0, radius=2.0, unit_mj=0.001)
    ledger = Ledger(inst)
    ledger.slack = [10**9, 10**9]
    net = Network(inst, ledger, loss=1.0)
    assert net.send(GainMessage(0, 1, 1, 5), slot=0, rnd=1)
    assert net.receive(1, 0, 1) == [] and net.lost == 1
    assert ledger.total(0) > 0 and ledger.total(1) == 0


def test_offline_sensing_is_refused():
    with pytest.raises(ConfigError, match="sensing"):
        MethodConfig(observation="sensing", rule="dsa", mode="offline")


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


def test_centralised_at_a_time_limit_returns_a_feasible_plan_its_value_and_a_bound():
    inst = generate(devices=40, slots=24, seed=25, coupling=0.7, radius=0.18)
    res = solve_centralised(inst, "cpsat", time_limit=1.0)  # usually stops unproven
    assert res.status in ("feasible", "optimal")
    assert all(not local_violations(inst, i, res.plan) for i in range(len(inst.devices)))
    assert score(inst, res.plan).objective == res.objective > 0
    assert res.bound >= res.objective and 0 <= res.gap <= 1
