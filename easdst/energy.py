"""Power and energy of the robots (Eq 25-30, SPEC section 3).

P_r = P_s + P_act (Eq 26), with

    P_act = P_standby + sum_wheels(sigma0 + sigma1 * thetadot^2 + sigma2 * |thetadot|) + sigma3 * m

(Eq 28; the source writes sigma2 * sgn(thetadot) * thetadot = sigma2 * |thetadot|), m the robot
plus payload mass. The wheel speeds come from the differential-drive kinematics: driving
straight at v, both wheels turn at v / r; turning in place at omega, they turn at
+-(L / 2) * omega / r (r the wheel radius, L the axle track).

A leg is driven at constant speed (the source's Eq 29 assumption): its time is
length / v + turn / omega (Eq 29) and its energy the integral of P_r over that time (Eq 30).
A task adds T_pick and T_drop, during which only the static power P_s runs (E_pick and E_drop
are neglected, as in the source). The default coefficients are in :mod:`easdst.constants`.
"""

from __future__ import annotations

from dataclasses import dataclass

from easdst.schema import Platform, PowerModel


def actuation_power(power: PowerModel, wheel_speeds: tuple[float, ...], mass_kg: float) -> float:
    """P_act (W) for the given wheel speeds (rad/s) and total mass (Eq 28)."""
    wheels = sum(power.sigma0 + power.sigma1 * w * w + power.sigma2 * abs(w) for w in wheel_speeds)
    return power.standby_w + wheels + power.sigma3 * mass_kg


def driving_power(platform: Platform, payload_kg: float = 0.0) -> float:
    """P_r (W) while driving straight at the cruising speed."""
    w = platform.speed / platform.wheel_radius
    speeds = (w,) * platform.power.wheels
    return platform.power.static_w + actuation_power(
        platform.power, speeds, platform.mass_kg + payload_kg
    )


def turning_power(platform: Platform, payload_kg: float = 0.0) -> float:
    """P_r (W) while turning in place at the turning speed."""
    w = 0.5 * platform.axle_track * platform.omega / platform.wheel_radius
    n = platform.power.wheels
    speeds = tuple(w if i % 2 == 0 else -w for i in range(n))
    return platform.power.static_w + actuation_power(
        platform.power, speeds, platform.mass_kg + payload_kg
    )


@dataclass(frozen=True)
class LegCost:
    """Time (s) and energy (J) of driving one path."""

    time_s: float
    energy_j: float


def leg_cost(
    platform: Platform, length_m: float, turn_rad: float, payload_kg: float = 0.0
) -> LegCost:
    """Eq 29-30 for a path of ``length_m`` with total turning ``turn_rad``."""
    t_lin = length_m / platform.speed
    t_rot = turn_rad / platform.omega
    energy = t_lin * driving_power(platform, payload_kg) + t_rot * turning_power(
        platform, payload_kg
    )
    return LegCost(time_s=t_lin + t_rot, energy_j=energy)


def handling_cost(platform: Platform) -> LegCost:
    """T_pick + T_drop at static power (E_pick and E_drop neglected)."""
    t = platform.t_pick_s + platform.t_drop_s
    return LegCost(time_s=t, energy_j=t * platform.power.static_w)
