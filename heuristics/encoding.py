"""Encodings shared by APSO, PSO and GA: how a search vector becomes a decoder input.

A candidate is always handed to the batch decoder (SPEC section 5) as an integer matrix
``assign[S, M]`` (the robot of each task, Fig 4) plus, for ``sequence=free``, a float matrix
``priority[S, M]`` (random keys, Bean 1994: the decoder sorts tasks by key).

Continuous swarms (PSO, APSO)
    A particle is a real vector in the box ``[0, N]^D`` with ``D = M`` (``sequence=fixed``) or
    ``D = 2M`` (``sequence=free``: M robot coordinates, then M keys, all in the same box so that
    the distances of APSO's evolutionary state estimation weigh them alike; the decoder only
    uses the order of the keys, so their scale does not matter).

    **Eq 24 and equal shares.** The source discretises by absolute value,
    ``p = Abs(p + v) in [0, N]``. Rounding ``|x|`` would make robots 0 and N half-width bins and
    robot N out of range (notes/metaheuristics.md section 1.5). Here the absolute value is read
    as a *reflection at 0*, and the box is closed by the same reflection at N:
    ``fold(x) = N - | N - (|x| mod 2N) |``, a triangle wave that is the identity on ``[0, N]``.
    The robot id is then ``min(floor(p), N - 1)``: N **equal-width bins** ``[r, r + 1)``
    (the single point ``p = N`` joins bin N - 1). A position drawn uniformly in ``[0, N)``
    gives each robot probability exactly 1/N, and because ``fold`` maps every interval
    ``[k N, (k + 1) N)`` onto ``[0, N]`` by a measure-preserving reflection, a uniform spread of
    ``p + v`` over any whole number of such intervals keeps equal shares too
    (``tests/test_heuristics_encoding.py`` checks both).

Integer genomes (GA)
    An individual is ``assign[M]`` (robot ids) plus, for ``sequence=free``, ``keys[M]`` drawn
    from ``U[0, 1)``; operators act on both directly.
"""

from __future__ import annotations

import numpy as np


def fold(x: np.ndarray, upper: float) -> np.ndarray:
    """Reflect ``x`` into ``[0, upper]`` (Eq 24's absolute value, closed at ``upper`` too).

    Parameters
    ----------
    x
        Positions of any shape (any real values).
    upper
        Upper end of the box (the number of robots N).
    """
    period = 2.0 * upper
    y = np.mod(np.abs(x), period)
    return upper - np.abs(upper - y)


def robots_of(positions: np.ndarray, n_robots: int) -> np.ndarray:
    """Robot id of each coordinate: ``min(floor(p), N - 1)`` on ``p`` in ``[0, N]`` (Eq 24).

    Parameters
    ----------
    positions
        Robot coordinates, already folded into ``[0, N]``.
    n_robots
        N, the number of robots.
    """
    ids = np.floor(positions).astype(np.int64)
    np.clip(ids, 0, n_robots - 1, out=ids)
    return ids


def split_particles(
    x: np.ndarray, n_tasks: int, n_robots: int, free: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """Decoder input of a swarm ``x[S, D]``: ``(assign[S, M], priority[S, M] or None)``."""
    assign = robots_of(x[:, :n_tasks], n_robots)
    priority = np.ascontiguousarray(x[:, n_tasks:]) if free else None
    return assign, priority


def particles_of(
    assign: np.ndarray, priority: np.ndarray | None, n_robots: int, rng: np.random.Generator
) -> np.ndarray:
    """Continuous particles that decode to ``assign`` (a warm start): the bin's interior.

    Each robot coordinate is placed uniformly inside its bin ``[r, r + 1)``; keys in ``[0, 1)``
    are scaled into ``[0, N)`` keeping their order (so the decoded priority order is kept).
    """
    s, m = assign.shape
    coords = assign.astype(np.float64) + rng.uniform(0.0, 1.0, size=(s, m))
    if priority is None:
        return coords
    keys = np.asarray(priority, dtype=np.float64)
    lo, hi = float(keys.min()), float(keys.max())
    scaled = (keys - lo) / (hi - lo) * (n_robots * 0.999) if hi > lo else np.zeros_like(keys)
    return np.concatenate([coords, scaled], axis=1)


def random_particles(
    rng: np.random.Generator, size: int, n_tasks: int, n_robots: int, free: bool
) -> np.ndarray:
    """``size`` particles uniform in ``[0, N)^D`` (each robot id equally likely per task)."""
    dims = 2 * n_tasks if free else n_tasks
    return rng.uniform(0.0, float(n_robots), size=(size, dims))


def random_genomes(
    rng: np.random.Generator, size: int, n_tasks: int, n_robots: int, free: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """``size`` GA individuals: uniform robot ids, and ``U[0, 1)`` keys when ``free``."""
    assign = rng.integers(0, n_robots, size=(size, n_tasks), dtype=np.int64)
    keys = rng.uniform(0.0, 1.0, size=(size, n_tasks)) if free else None
    return assign, keys
