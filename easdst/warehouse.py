"""The warehouse: the paper layout, an occupancy grid, and shortest paths (SPEC section 3).

Paper layout (:func:`paper_map`)
--------------------------------
The source's warehouse is 20 m x 14 m with six storage areas of six shelves each, four sorting
stations along the bottom wall and one charger of capacity 2 (Fig 12). It gives the shelves as
5 m x 1 m, but 36 of those with aisles of 1 m need far more than 20 m x 14 m (six stacked 1 m
shelves with five 1 m aisles take 11 m per area). We keep the 36 shelves and the 1 m aisles
and shrink the shelves to **2.0 m x 0.8 m**:

* an area is 2 columns x 3 rows of shelves, 5.0 m x 4.4 m (1 m aisles inside);
* three area columns at x = 1.0, 7.5, 14.0 (1.5 m cross aisles, 1 m along the side walls);
* two area rows at y = 3.0 and 8.6 (a 1.2 m main aisle at y = 8.0, 1 m along the top wall);
* four sorting stations, 1.2 m x 0.6 m against the bottom wall at x = 2.5, 7.5, 12.5, 17.5,
  with their drop points 0.5 m in front (y = 1.1); a 2.4 m corridor runs above them;
* one charger of capacity 2 on the left wall in the main aisle, at (0.5, 8.0);
* pick points sit at the centre of the aisle in front of each long shelf face, at 0.5 m and
  1.5 m along the shelf (96 distinct points; facing shelves share their aisle points);
* robots start parked along the bottom corridor at y = 2.0.

Paths
-----
Obstacles (shelves, station footprints) are inflated by the map's ``clearance`` (the robot's
radius plus a margin) and the walls pushed in by it; a position is *free* if it lies outside
every inflated obstacle and inside the pushed-in walls. :func:`occupancy_grid` rasterises that
free space at ``grid_cell`` resolution (for display, for the harvest map and for tests).

The path between two points is the **Euclidean shortest path through free space**. Among
axis-aligned rectangles it is a polyline whose inner vertices are corners of inflated
obstacles, so we search with networkx (Dijkstra) on the visibility graph of those corners plus
the points of interest. That graph is the exact any-angle version of a shortest path on the
occupancy grid: an 8-connected grid path zig-zags, which would inflate both its length and its
turning angle (Eq 29 counts turns), and smoothing it costs more than the exact search. A leg's
time is then length / v + (sum of turning angles at inner vertices) / omega (Eq 29); the
robot's heading before the first segment is taken as already aligned (the source's Eq 29 sums
over waypoint pairs only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import networkx as nx
import numpy as np

from easdst.schema import MapSpec, Point, Rect, Station

_EPS = 1e-6
_CORNER_OFFSET = 1e-4


# ----------------------------------------------------------------------- paper layout
SHELF_W, SHELF_H = 2.0, 0.8
AREA_X = (1.0, 7.5, 14.0)
AREA_Y = (3.0, 8.6)
SHELF_DX = (0.0, 3.0)
SHELF_DY = (0.0, 1.8, 3.6)
STATION_X = (2.5, 7.5, 12.5, 17.5)
STATION_W, STATION_H = 1.2, 0.6
DROP_OFFSET = 0.5
PICK_OFFSET = 0.5
PICK_ALONG = (0.5, 1.5)
PAPER_CHARGER = (0.5, 8.0)
START_Y = 2.0


def paper_map() -> MapSpec:
    """The 20 m x 14 m paper warehouse with 36 shelves and four sorting stations."""
    shelves = [
        Rect(x=ax + dx, y=ay + dy, width=SHELF_W, height=SHELF_H)
        for ay in AREA_Y
        for ax in AREA_X
        for dy in SHELF_DY
        for dx in SHELF_DX
    ]
    stations = [
        Station(
            id=i,
            footprint=Rect(x=sx - STATION_W / 2, y=0.0, width=STATION_W, height=STATION_H),
            drop=Point(x=sx, y=STATION_H + DROP_OFFSET),
        )
        for i, sx in enumerate(STATION_X)
    ]
    return MapSpec(width=20.0, height=14.0, shelves=shelves, stations=stations)


def shelf_pick_points(spec: MapSpec, offset: float = PICK_OFFSET) -> list[Point]:
    """Pick points in front of both long faces of every shelf, deduplicated and sorted.

    Faces are the two sides parallel to the shelf's longer extent; points lie ``offset`` out
    from the face at 1/4 and 3/4 of its length. Points that are not free are dropped.
    """
    geo = Geometry(spec)
    seen: dict[tuple[float, float], Point] = {}
    for s in spec.shelves:
        if s.width >= s.height:
            fr = (0.25, 0.75)
            cands = [
                (s.x + f * s.width, y) for f in fr for y in (s.y - offset, s.y + s.height + offset)
            ]
        else:
            fr = (0.25, 0.75)
            cands = [
                (x, s.y + f * s.height) for f in fr for x in (s.x - offset, s.x + s.width + offset)
            ]
        for x, y in cands:
            key = (round(x, 6), round(y, 6))
            if key not in seen and geo.is_free(x, y):
                seen[key] = Point(x=key[0], y=key[1])
    return [seen[k] for k in sorted(seen, key=lambda k: (k[1], k[0]))]


def drop_points(spec: MapSpec) -> list[Point]:
    """The drop point of every sorting station, in station order."""
    return [st.drop for st in spec.stations]


# ----------------------------------------------------------------------- geometry
class Geometry:
    """Inflated obstacles of a map, with vectorised free-space and segment tests."""

    def __init__(self, spec: MapSpec) -> None:
        self.spec = spec
        c = spec.clearance
        rects = [*spec.shelves, *(st.footprint for st in spec.stations)]
        raw = np.array([[r.x, r.y, r.x + r.width, r.y + r.height] for r in rects], float)
        self.raw = raw.reshape(-1, 4)
        self.inflated = self.raw + np.array([-c, -c, c, c])
        self.bounds = (c, c, spec.width - c, spec.height - c)

    def inside_obstacle(self, x: float, y: float) -> bool:
        """Whether (x, y) lies inside a shelf or station footprint (not inflated)."""
        r = self.raw
        return bool(((r[:, 0] < x) & (x < r[:, 2]) & (r[:, 1] < y) & (y < r[:, 3])).any())

    def is_free(self, x: float, y: float) -> bool:
        """Whether a robot centred at (x, y) keeps its clearance from obstacles and walls."""
        return bool(self.free_mask(np.array([x]), np.array([y]))[0])

    def free_mask(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`is_free`."""
        x0, y0, x1, y1 = self.bounds
        ok = (xs >= x0 - _EPS) & (xs <= x1 + _EPS) & (ys >= y0 - _EPS) & (ys <= y1 + _EPS)
        r = self.inflated
        inside = (
            (r[None, :, 0] + _EPS < xs[:, None])
            & (xs[:, None] < r[None, :, 2] - _EPS)
            & (r[None, :, 1] + _EPS < ys[:, None])
            & (ys[:, None] < r[None, :, 3] - _EPS)
        ).any(axis=1)
        return ok & ~inside

    def segments_clear(
        self, a: np.ndarray, b: np.ndarray, rects: np.ndarray | None = None
    ) -> np.ndarray:
        """Whether each segment a[i] -> b[i] avoids the interior of every rectangle.

        Liang-Barsky clipping of each segment against each (slightly shrunk) rectangle: the
        segment is blocked if its clipped parameter interval has positive length.
        """
        r = self.inflated if rects is None else rects
        if len(r) == 0:
            return np.ones(len(a), dtype=bool)
        shrink = np.array([_EPS, _EPS, -_EPS, -_EPS])
        r = r + shrink
        d = b - a
        t0 = np.zeros((len(a), len(r)))
        t1 = np.ones((len(a), len(r)))
        blocked_outside = np.zeros((len(a), len(r)), dtype=bool)
        for axis, (lo, hi) in enumerate(((0, 2), (1, 3))):
            p = d[:, axis][:, None]
            q_lo = a[:, axis][:, None] - r[None, :, lo]
            q_hi = r[None, :, hi] - a[:, axis][:, None]
            par = np.abs(p) < 1e-12
            blocked_outside |= par & ((q_lo < 0) | (q_hi < 0))
            with np.errstate(divide="ignore", invalid="ignore"):
                ta = np.where(par, -np.inf, -q_lo / p)
                tb = np.where(par, np.inf, q_hi / p)
            enter = np.minimum(ta, tb)
            leave = np.maximum(ta, tb)
            t0 = np.maximum(t0, enter)
            t1 = np.minimum(t1, leave)
        hit = (~blocked_outside) & (t1 - t0 > 1e-9)
        return np.asarray(~hit.any(axis=1))


# ----------------------------------------------------------------------- occupancy grid
@dataclass(frozen=True)
class OccupancyGrid:
    """Free cells of a map: ``free[i, j]`` is cell row i (y), column j (x)."""

    free: np.ndarray
    cell: float
    xs: np.ndarray
    ys: np.ndarray


def occupancy_grid(spec: MapSpec) -> OccupancyGrid:
    """Rasterise free space at the map's ``grid_cell`` (a cell is free if its centre is)."""
    geo = Geometry(spec)
    c = spec.grid_cell
    xs = (np.arange(math.ceil(spec.width / c - 1e-9)) + 0.5) * c
    ys = (np.arange(math.ceil(spec.height / c - 1e-9)) + 0.5) * c
    gx, gy = np.meshgrid(xs, ys)
    free = geo.free_mask(gx.ravel(), gy.ravel()).reshape(gy.shape)
    return OccupancyGrid(free=free, cell=c, xs=xs, ys=ys)


def grid_graph(grid: OccupancyGrid) -> nx.Graph:
    """8-connected networkx graph of the free cells ``(i, j)``, edges weighted by length (m).

    A diagonal step is allowed only if both cells it cuts past are free. Used to cross-check
    the exact planner (an 8-connected path is at most ~8 % longer than the true shortest path).
    """
    g = nx.Graph()
    free = grid.free
    rows, cols = free.shape
    c = grid.cell
    for i, j in zip(*np.nonzero(free), strict=True):
        for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
            a, b = i + di, j + dj
            if not (0 <= a < rows and 0 <= b < cols and free[a, b]):
                continue
            if di and dj and not (free[i, b] and free[a, j]):
                continue
            g.add_edge((int(i), int(j)), (int(a), int(b)), weight=c * math.hypot(di, dj))
    return g


def grid_cell_of(grid: OccupancyGrid, x: float, y: float) -> tuple[int, int]:
    """The grid cell containing (x, y)."""
    j = min(max(int(x / grid.cell), 0), len(grid.xs) - 1)
    i = min(max(int(y / grid.cell), 0), len(grid.ys) - 1)
    return i, j


# ----------------------------------------------------------------------- paths
@dataclass(frozen=True)
class Path:
    """A polyline from one point of interest to another."""

    points: np.ndarray  # shape (k, 2), k >= 1

    @property
    def length(self) -> float:
        if len(self.points) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())

    def turning_angles(self) -> np.ndarray:
        """Absolute heading change (rad, in [0, pi]) at each inner vertex."""
        seg = np.diff(self.points, axis=0)
        seg = seg[np.linalg.norm(seg, axis=1) > 1e-9]
        if len(seg) < 2:
            return np.zeros(0)
        h = np.arctan2(seg[:, 1], seg[:, 0])
        d = np.abs(np.diff(h))
        return np.minimum(d, 2 * np.pi - d)

    @property
    def turn(self) -> float:
        return float(self.turning_angles().sum())


class PathPlanner:
    """Shortest free-space paths between points, on the visibility graph of inflated corners."""

    def __init__(self, spec: MapSpec) -> None:
        self.geo = Geometry(spec)
        self._corners = self._corner_nodes()
        self._graph = self._visibility_graph(self._corners)

    def _corner_nodes(self) -> np.ndarray:
        r = self.geo.inflated
        o = _CORNER_OFFSET
        pts = [
            (r[:, 0] - o, r[:, 1] - o),
            (r[:, 2] + o, r[:, 1] - o),
            (r[:, 0] - o, r[:, 3] + o),
            (r[:, 2] + o, r[:, 3] + o),
        ]
        xy = np.concatenate([np.stack(p, axis=1) for p in pts]) if len(r) else np.zeros((0, 2))
        keep = self.geo.free_mask(xy[:, 0], xy[:, 1]) if len(xy) else np.zeros(0, bool)
        return np.unique(np.round(xy[keep], 9), axis=0)

    def _visible_pairs(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Boolean matrix: a[i] sees b[j]."""
        ia, ib = np.meshgrid(np.arange(len(a)), np.arange(len(b)), indexing="ij")
        ok = self.geo.segments_clear(a[ia.ravel()], b[ib.ravel()])
        return ok.reshape(len(a), len(b))

    def _visibility_graph(self, corners: np.ndarray) -> nx.Graph:
        g = nx.Graph()
        n = len(corners)
        g.add_nodes_from(range(n))
        if n:
            vis = self._visible_pairs(corners, corners)
            dist = np.linalg.norm(corners[:, None, :] - corners[None, :, :], axis=2)
            ii, jj = np.nonzero(np.triu(vis, 1))
            g.add_weighted_edges_from(
                zip(ii.tolist(), jj.tolist(), dist[ii, jj].tolist(), strict=True)
            )
        return g

    def all_paths(self, points: np.ndarray) -> list[list[Path]]:
        """Shortest path between every ordered pair of ``points`` (shape (p, 2)).

        ``result[i][j]`` runs from ``points[i]`` to ``points[j]``; ``result[j][i]`` is its reverse.
        """
        pts = np.asarray(points, float).reshape(-1, 2)
        p, n = len(pts), len(self._corners)
        g = self._graph.copy()
        poi = [("poi", i) for i in range(p)]
        g.add_nodes_from(poi)
        vis_c = self._visible_pairs(pts, self._corners) if n else np.zeros((p, 0), bool)
        for i in range(p):
            js = np.flatnonzero(vis_c[i])
            d = np.linalg.norm(self._corners[js] - pts[i], axis=1)
            g.add_weighted_edges_from(
                (poi[i], int(j), float(w)) for j, w in zip(js, d, strict=True)
            )
        vis_p = self._visible_pairs(pts, pts)
        coords: dict[object, np.ndarray] = {k: self._corners[k] for k in range(n)}
        coords.update({poi[i]: pts[i] for i in range(p)})
        out: list[list[Path]] = [[Path(pts[[i]]) for _ in range(p)] for i in range(p)]
        for i in range(p):
            dist, route = nx.single_source_dijkstra(g, poi[i], weight="weight")
            for j in range(p):
                if j == i:
                    continue
                direct = float(np.linalg.norm(pts[j] - pts[i]))
                if vis_p[i, j] and direct <= dist.get(poi[j], math.inf) + 1e-12:
                    out[i][j] = Path(pts[[i, j]])
                elif poi[j] in route:
                    out[i][j] = Path(np.array([coords[k] for k in route[poi[j]]]))
                else:
                    raise ValueError(
                        f"no free path between {pts[i].tolist()} and {pts[j].tolist()}"
                    )
        return out

    def path(self, a: Point | tuple[float, float], b: Point | tuple[float, float]) -> Path:
        """Shortest path from a to b."""
        pa = (a.x, a.y) if isinstance(a, Point) else a
        pb = (b.x, b.y) if isinstance(b, Point) else b
        return self.all_paths(np.array([pa, pb], float))[0][1]
