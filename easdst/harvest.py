"""Indoor light harvesting (Eq 31, SPEC section 3; Fig 9).

H = F * eta * A * G(x, y) * scale * profile(t), with G the irradiance on the robot's
horizontal panel. Each bulb is a Lambertian emitter facing down with flux Phi (lm): its
intensity is (Phi / pi) cos(theta) cd, so a panel at horizontal distance rho and height
difference h below it receives E = (Phi / pi) h^2 / (rho^2 + h^2)^2 lux. Lux become W/m^2
through the luminous efficacy of the LED spectrum (320 lm/W by default); ``ambient_w_m2`` adds a
uniform irradiance (daylight, or a stronger study). Shelves cast no shadows (not modelled).

How much that is: six 10,000 lm bulbs on a 4 m ceiling give at most ~240 lux on the panel,
~0.8 W/m^2, so a 20 cm^2 panel at 11 % behind a 95 % MPPT harvests **about 0.17 mW** under a
bulb, 0.11 mW in the middle of the floor and 0.026 mW in its corners. A TurtleBot3 burger draws ~7.3 W while driving:
indoor harvest covers about 2e-5 of it, i.e. a 100 s task harvests ~15 mJ of the ~730 J it
spends. In the compiled integers (mJ) harvest is a rounding-size correction; the ``scale``
knob (or ``ambient_w_m2``) exists to study sources that matter (outdoor sun is ~1000 W/m^2, a
~0.2 W harvest for the same panel).

Time profile: the light is multiplied by a piecewise-constant ``profile`` (optionally periodic).
The compiled instance is time-independent, so compilation uses the profile's mean over the
planning horizon (the latest deadline); :func:`profile_factor` gives the instantaneous factor
for a simulator.

Integration along a path: the robot drives each segment at speed v and turns in place at
omega at each inner vertex; harvest power is sampled at the midpoints of sub-segments no longer
than ``step`` (default 0.05 m) and multiplied by the time spent there.
"""

from __future__ import annotations

import math

import numpy as np

from easdst.schema import Lighting, Platform
from easdst.warehouse import Path


def paper_bulbs(width: float = 20.0, height: float = 14.0) -> list[tuple[float, float]]:
    """Six bulbs on a regular 3 x 2 grid over the floor (the paper gives only their number)."""
    return [(width * fx, height * fy) for fy in (0.25, 0.75) for fx in (1 / 6, 0.5, 5 / 6)]


def irradiance(
    lighting: Lighting, panel_height: float, xs: np.ndarray, ys: np.ndarray
) -> np.ndarray:
    """Irradiance on a horizontal panel at (xs, ys), W/m^2 (before scale and profile)."""
    xs = np.asarray(xs, float)
    ys = np.asarray(ys, float)
    h = lighting.ceiling_height_m - panel_height
    lux = np.zeros(np.broadcast(xs, ys).shape)
    if h > 0:
        for b in lighting.bulbs:
            d2 = (xs - b.x) ** 2 + (ys - b.y) ** 2 + h * h
            lux = lux + (b.lumens / math.pi) * h * h / (d2 * d2)
    return lux / lighting.efficacy_lm_per_w + lighting.ambient_w_m2


def panel_gain(platform: Platform) -> float:
    """Electrical W per W/m^2 of irradiance: F * eta * A (Eq 31)."""
    p = platform.panel
    return p.mppt * p.efficiency * p.area_cm2 * 1e-4


def profile_factor(lighting: Lighting, t: float | np.ndarray) -> np.ndarray:
    """Instantaneous light factor of the time profile at time(s) t (s)."""
    t = np.asarray(t, float)
    if not lighting.profile:
        return np.ones_like(t)
    steps = sorted(lighting.profile, key=lambda s: s.t_s)
    starts = np.array([s.t_s for s in steps])
    factors = np.array([s.factor for s in steps])
    tt = np.mod(t, lighting.profile_period_s) if lighting.profile_period_s else t
    idx = np.searchsorted(starts, tt, side="right") - 1
    # before the first step the light is at factor 1
    return np.where(idx >= 0, factors[np.clip(idx, 0, None)], 1.0)


def mean_profile_factor(lighting: Lighting, horizon_s: float, samples: int = 20_000) -> float:
    """Mean of the profile over [0, horizon_s] (exact enough: a fine Riemann sum)."""
    if not lighting.profile or horizon_s <= 0:
        return 1.0
    t = (np.arange(samples) + 0.5) * (horizon_s / samples)
    return float(profile_factor(lighting, t).mean())


def harvest_power(
    lighting: Lighting, platform: Platform, xs: np.ndarray, ys: np.ndarray, factor: float = 1.0
) -> np.ndarray:
    """Harvested electrical power at (xs, ys), W, including scale and a profile factor."""
    g = irradiance(lighting, platform.panel.height_m, xs, ys)
    return g * panel_gain(platform) * lighting.scale * factor


def harvest_map(
    lighting: Lighting, platform: Platform, xs: np.ndarray, ys: np.ndarray, factor: float = 1.0
) -> np.ndarray:
    """Harvest power (W) on the grid of cell centres ``xs`` x ``ys``: shape (len(ys), len(xs))."""
    gx, gy = np.meshgrid(xs, ys)
    return harvest_power(lighting, platform, gx, gy, factor)


def _samples(path: Path, platform: Platform, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Sample points of a path and the seconds spent at each (driving and turning in place)."""
    pts = path.points
    if len(pts) < 2:
        return np.zeros((0, 2)), np.zeros(0)
    seg = np.diff(pts, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    ks = np.maximum(1, np.ceil(lengths / step).astype(int))
    seg_of = np.repeat(np.arange(len(seg)), ks)
    first = np.concatenate([[0], np.cumsum(ks)[:-1]])
    frac = (np.arange(len(seg_of)) - first[seg_of] + 0.5) / ks[seg_of]
    xy = pts[:-1][seg_of] + frac[:, None] * seg[seg_of]
    dt = (lengths / ks / platform.speed)[seg_of]
    angles = path.turning_angles()
    if len(angles):
        # turning in place at the inner vertices between non-degenerate segments
        verts = pts[:-1][lengths > 1e-9][1:]
        xy = np.concatenate([xy, verts])
        dt = np.concatenate([dt, angles / platform.omega])
    return xy, dt


def path_harvest_j(
    path: Path,
    lighting: Lighting,
    platform: Platform,
    factor: float = 1.0,
    step: float = 0.05,
) -> float:
    """Energy (J) harvested while driving ``path`` at v and turning at omega (Eq 31)."""
    return float(paths_harvest_j([path], lighting, platform, factor, step)[0])


def paths_harvest_j(
    paths: list[Path],
    lighting: Lighting,
    platform: Platform,
    factor: float = 1.0,
    step: float = 0.05,
) -> np.ndarray:
    """Vectorised :func:`path_harvest_j` over many paths (J each)."""
    if not paths:
        return np.zeros(0)
    parts = [_samples(p, platform, step) for p in paths]
    owner = np.repeat(np.arange(len(paths)), [len(dt) for _, dt in parts])
    xy = np.concatenate([xy for xy, _ in parts])
    dt = np.concatenate([dt for _, dt in parts])
    power = harvest_power(lighting, platform, xy[:, 0], xy[:, 1], factor)
    return np.bincount(owner, weights=power * dt, minlength=len(paths))


def point_harvest_j(
    x: float, y: float, seconds: float, lighting: Lighting, platform: Platform, factor: float = 1.0
) -> float:
    """Energy (J) harvested standing still at (x, y) for ``seconds``."""
    return (
        float(harvest_power(lighting, platform, np.array([x]), np.array([y]), factor)[0]) * seconds
    )
