"""The warehouse: the paper layout and shortest paths through free space."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from easdst.schema import MapSpec, Rect
from easdst.warehouse import (
    Geometry,
    PathPlanner,
    drop_points,
    grid_cell_of,
    grid_graph,
    occupancy_grid,
    paper_map,
    shelf_pick_points,
)

SPEC = paper_map()
PLANNER = PathPlanner(SPEC)
GEO = Geometry(SPEC)


def _free_points(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts: list[tuple[float, float]] = []
    while len(pts) < n:
        x, y = rng.uniform(0, SPEC.width), rng.uniform(0, SPEC.height)
        if GEO.is_free(x, y):
            pts.append((x, y))
    return np.array(pts)


def _crosses_a_shelf(points: np.ndarray, step: float = 0.01) -> bool:
    for a, b in itertools.pairwise(points):
        k = max(2, int(np.linalg.norm(b - a) / step))
        f = np.linspace(0, 1, k)[:, None]
        xy = a + f * (b - a)
        for x, y in xy:
            if GEO.inside_obstacle(float(x), float(y)):
                return True
    return False


def test_paper_layout_has_36_shelves_four_stations_and_one_metre_aisles():
    assert (SPEC.width, SPEC.height) == (20.0, 14.0)
    assert len(SPEC.shelves) == 36 and len(SPEC.stations) == 4
    assert all(s.drop.y < 2.0 for s in SPEC.stations)  # along the bottom wall
    rects = [(s.x, s.y, s.x + s.width, s.y + s.height) for s in SPEC.shelves]
    for a, b in itertools.combinations(rects, 2):
        gap = max(b[0] - a[2], a[0] - b[2], b[1] - a[3], a[1] - b[3])
        assert gap >= 1.0 - 1e-9
    for x0, y0, x1, y1 in rects:
        assert min(x0, y0, SPEC.width - x1, SPEC.height - y1) >= 1.0 - 1e-9


def test_pick_and_drop_points_are_free():
    picks = shelf_pick_points(SPEC)
    assert len(picks) == 96
    for p in [*picks, *drop_points(SPEC)]:
        assert GEO.is_free(p.x, p.y)


def test_every_path_is_at_least_the_straight_line_and_never_crosses_a_shelf():
    pts = np.concatenate([_free_points(12, seed=1), [[p.x, p.y] for p in drop_points(SPEC)]])
    paths = PLANNER.all_paths(pts)
    for i, j in itertools.permutations(range(len(pts)), 2):
        path = paths[i][j]
        assert np.allclose(path.points[0], pts[i]) and np.allclose(path.points[-1], pts[j])
        assert path.length >= np.linalg.norm(pts[j] - pts[i]) - 1e-9
        assert not _crosses_a_shelf(path.points)
        assert path.length == pytest.approx(paths[j][i].length)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_random_paths_stay_in_free_space(seed):
    a, b = _free_points(2, seed)
    path = PLANNER.path(tuple(a), tuple(b))
    assert path.length >= np.linalg.norm(b - a) - 1e-9
    assert not _crosses_a_shelf(path.points, step=0.02)
    inner = path.points[1:-1]
    if len(inner):
        assert GEO.free_mask(inner[:, 0], inner[:, 1]).all()


def test_a_path_around_a_wall_turns_and_an_open_path_is_straight():
    spec = MapSpec(
        width=10, height=10, shelves=[Rect(x=4, y=0.0, width=1, height=8)], clearance=0.2
    )
    planner = PathPlanner(spec)
    around = planner.path((2.0, 2.0), (7.0, 2.0))
    # over the wall's end: two diagonals to the inflated corners (3.8, 8.2), (5.2, 8.2)
    assert around.length == pytest.approx(2 * np.hypot(1.8, 6.2) + 1.4, abs=1e-3)
    assert around.turn > np.pi / 2
    straight = planner.path((2.0, 9.0), (7.0, 9.0))
    assert straight.length == pytest.approx(5.0) and straight.turn == 0.0


def test_occupancy_grid_marks_shelves_occupied_and_aisles_free():
    grid = occupancy_grid(SPEC)
    assert grid.free.shape == (140, 200)
    s = SPEC.shelves[0]
    j = int((s.x + s.width / 2) / grid.cell)
    i = int((s.y + s.height / 2) / grid.cell)
    assert not grid.free[i, j]
    assert grid.free[int(8.0 / grid.cell), int(10.0 / grid.cell)]  # the main aisle
    assert 0.5 < grid.free.mean() < 0.9


def test_exact_paths_are_never_longer_than_occupancy_grid_paths():
    """Cross-check with networkx on the 8-connected occupancy grid (SPEC section 3)."""
    import networkx as nx

    grid = occupancy_grid(SPEC)
    g = grid_graph(grid)
    pts = _free_points(8, seed=5)
    paths = PLANNER.all_paths(pts)
    checked = 0
    for i, j in itertools.combinations(range(len(pts)), 2):
        a, b = grid_cell_of(grid, *pts[i]), grid_cell_of(grid, *pts[j])
        if a not in g or b not in g:
            continue
        checked += 1
        on_grid = nx.astar_path_length(g, a, b, weight="weight")
        exact = paths[i][j].length
        slack = 2 * grid.cell * np.sqrt(2)  # the ends snap to cell centres
        assert exact <= on_grid + slack
        assert on_grid <= 1.09 * exact + slack
    assert checked >= 20
