"""Power, energy and harvest (Eq 25-31) and their compiled integers."""

from __future__ import annotations

import numpy as np
import pytest

from easdst import constants as K
from easdst.compile import compile_instance
from easdst.energy import driving_power, leg_cost, turning_power
from easdst.generate import generate
from easdst.harvest import (
    harvest_map,
    harvest_power,
    mean_profile_factor,
    path_harvest_j,
    profile_factor,
)
from easdst.schema import Lighting, Platform, ProfileStep
from easdst.warehouse import Path, occupancy_grid

PLATFORM = Platform()
INST = generate("paper-validation")
LIGHT = INST.lighting


def test_driving_power_is_about_seven_watts_and_above_static():
    p = driving_power(PLATFORM)
    assert K.STATIC_POWER_W < p < 8.0
    assert K.STATIC_POWER_W < turning_power(PLATFORM) < 8.0


@pytest.mark.parametrize("length", [0.5, 3.0, 12.0])
def test_leg_energy_grows_with_length_and_with_payload(length):
    base = leg_cost(PLATFORM, length, 0.5)
    assert leg_cost(PLATFORM, length + 1.0, 0.5).energy_j > base.energy_j
    assert leg_cost(PLATFORM, length, 0.5, payload_kg=2.0).energy_j > base.energy_j
    assert leg_cost(PLATFORM, length, 1.5).time_s > base.time_s  # turning costs time (Eq 29)


def test_leg_time_is_length_over_v_plus_turn_over_omega():
    cost = leg_cost(PLATFORM, 2.2, np.pi)
    assert cost.time_s == pytest.approx(2.2 / 0.22 + np.pi / 2.84)


def test_compiled_task_energy_grows_with_payload():
    light = generate("random", tasks=4, seed=3, payload_min=0.0, payload_max=0.0)
    heavy = generate("random", tasks=4, seed=3, payload_min=5.0, payload_max=5.0)
    cl, ch = compile_instance(light), compile_instance(heavy)
    assert (ch.task_energy > cl.task_energy).all()
    assert (ch.task_time == cl.task_time).all()


def test_harvest_is_non_negative_and_largest_under_a_bulb():
    grid = occupancy_grid(INST.map)
    hmap = harvest_map(LIGHT, PLATFORM, grid.xs, grid.ys)
    assert (hmap >= 0).all()
    i, j = np.unravel_index(np.argmax(hmap), hmap.shape)
    peak = np.array([grid.xs[j], grid.ys[i]])
    bulbs = np.array([[b.x, b.y] for b in LIGHT.bulbs])
    assert np.linalg.norm(bulbs - peak, axis=1).min() <= 0.5
    under = harvest_power(LIGHT, PLATFORM, bulbs[:, 0], bulbs[:, 1])
    corners = harvest_power(LIGHT, PLATFORM, np.array([0.0, 20.0]), np.array([0.0, 14.0]))
    assert under.min() > corners.max()


def test_indoor_harvest_is_microwatts_to_a_milliwatt():
    bulbs = np.array([[b.x, b.y] for b in LIGHT.bulbs])
    under = harvest_power(LIGHT, PLATFORM, bulbs[:, 0], bulbs[:, 1])
    assert 1e-5 < under.max() < 1e-3  # 10 uW .. 1 mW
    assert under.max() < 1e-4 * driving_power(PLATFORM)


def test_harvest_along_a_path_scales_with_time_and_light():
    path = Path(np.array([[2.0, 2.0], [10.0, 2.0], [10.0, 8.0]]))
    h = path_harvest_j(path, LIGHT, PLATFORM)
    assert h > 0
    doubled = LIGHT.model_copy(update={"scale": 2.0})
    assert path_harvest_j(path, doubled, PLATFORM) == pytest.approx(2 * h)
    slow = PLATFORM.model_copy(update={"speed": 0.11})
    assert path_harvest_j(path, LIGHT, slow) > 1.9 * h


def test_time_profile_is_piecewise_constant_and_its_mean_is_used():
    light = Lighting(
        profile=[ProfileStep(t_s=0, factor=1.0), ProfileStep(t_s=100, factor=0.0)],
        profile_period_s=200,
    )
    assert profile_factor(light, np.array([50.0, 150.0, 250.0])).tolist() == [1.0, 0.0, 1.0]
    assert mean_profile_factor(light, 400.0) == pytest.approx(0.5, abs=1e-3)


def test_compiled_units_are_rounded_once_and_harvest_never_exceeds_drain():
    c = compile_instance(INST)
    assert c.e_max.tolist() == [72_000_000] * 4
    assert (c.leg_harvest <= c.leg_energy).all() and (c.task_harvest <= c.task_energy).all()
    assert (np.diag(c.leg_time) == 0).all()
    assert (c.leg_time == c.leg_time.T).all()
    net = c.leg_energy - c.leg_harvest
    assert (c.reserve == net[np.ix_(c.drop_node, c.charger_node)].min(axis=1)).all()
    hand = (PLATFORM.t_pick_s + PLATFORM.t_drop_s) * K.DS_PER_S
    assert (c.task_time >= hand).all()


def test_too_much_harvest_is_refused_naming_the_scale():
    from easdst.errors import InstanceError

    inst = generate("random", tasks=3, seed=1)
    bright = inst.model_copy(update={"lighting": inst.lighting.model_copy(update={"scale": 1e6})})
    with pytest.raises(InstanceError, match="lighting.scale"):
        compile_instance(bright)
    with pytest.raises(InstanceError, match="lighting.scale"):
        generate("random", tasks=3, seed=1, harvest_scale=1e6)


def test_compile_is_deterministic_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("EASDST_CACHE_DIR", str(tmp_path))
    from easdst import compile as comp

    inst = generate("random", tasks=5, seed=21)
    comp._MEMORY.clear()
    comp._GEOMETRY.clear()
    first = comp.compile_instance(inst)
    assert len(list(tmp_path.glob("compiled/*.json"))) == 1
    assert comp.compile_instance(inst) is first  # memory cache
    comp._MEMORY.clear()
    again = comp.compile_instance(inst)  # disk cache
    assert again is not first and again.to_json() == first.to_json()
    comp._MEMORY.clear()
    comp._GEOMETRY.clear()
    monkeypatch.setenv("EASDST_NO_DISK_CACHE", "1")
    assert comp.compile_instance(inst).to_json() == first.to_json()  # recomputed
