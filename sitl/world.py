"""The 2-D world: obstacles, line of sight, ray casting and collisions.

Coordinates are NED on a flat plane: x north, y east, metres. Obstacles are circles or convex or
concave polygons. A *large* obstacle blocks line of sight (a link through it loses the radio's
`los_loss_db`, enough to cut it); a *small* one leaves the link up but blocks motion, so a rover
must steer round it with its sonar (the paper's Sec. 5.2.2).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

Vec = tuple[float, float]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Circle:
    centre: Vec
    radius_m: float
    blocks_los: bool = True

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        (x, y), r = self.centre, self.radius_m
        return (x - r, y - r, x + r, y + r)

    def contains(self, p: Vec, margin_m: float = 0.0) -> bool:
        return math.dist(p, self.centre) < self.radius_m + margin_m

    def segment_hits(self, a: Vec, b: Vec) -> bool:
        return _segment_point_distance(a, b, self.centre) < self.radius_m

    def ray_distance(self, origin: Vec, angle_rad: float) -> float:
        dx, dy = math.cos(angle_rad), math.sin(angle_rad)
        ox, oy = origin[0] - self.centre[0], origin[1] - self.centre[1]
        b = ox * dx + oy * dy
        c = ox * ox + oy * oy - self.radius_m**2
        disc = b * b - c
        if disc < 0:
            return math.inf
        root = math.sqrt(disc)
        for t in (-b - root, -b + root):
            if t >= 0:
                return t
        return math.inf


@dataclass(frozen=True, slots=True)
class Polygon:
    vertices: tuple[Vec, ...]
    blocks_los: bool = True
    # (min x, min y, max x, max y): most segments and rays miss it, and say so cheaply
    bbox: tuple[float, float, float, float] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.vertices) < 3:
            raise ValueError("a polygon needs at least 3 vertices")
        xs, ys = [v[0] for v in self.vertices], [v[1] for v in self.vertices]
        object.__setattr__(self, "bbox", (min(xs), min(ys), max(xs), max(ys)))

    @property
    def edges(self) -> Iterable[tuple[Vec, Vec]]:
        v = self.vertices
        return ((v[i], v[(i + 1) % len(v)]) for i in range(len(v)))

    def contains(self, p: Vec, margin_m: float = 0.0) -> bool:
        inside = False
        x, y = p
        for (x1, y1), (x2, y2) in self.edges:
            if (y1 > y) != (y2 > y) and x < (x2 - x1) * (y - y1) / (y2 - y1) + x1:
                inside = not inside
        if inside or margin_m <= 0:
            return inside
        return any(_segment_point_distance(a, b, p) < margin_m for a, b in self.edges)

    def segment_hits(self, a: Vec, b: Vec) -> bool:
        x0, y0, x1, y1 = self.bbox
        if max(a[0], b[0]) < x0 or min(a[0], b[0]) > x1:
            return False
        if max(a[1], b[1]) < y0 or min(a[1], b[1]) > y1:
            return False
        return self.contains(a) or any(segments_cross(a, b, c, d) for c, d in self.edges)

    def ray_distance(self, origin: Vec, angle_rad: float) -> float:
        far = (origin[0] + 1e6 * math.cos(angle_rad), origin[1] + 1e6 * math.sin(angle_rad))
        best = math.inf
        for c, d in self.edges:
            t = _segment_intersection_t(origin, far, c, d)
            if t is not None:
                best = min(best, t * 1e6)
        return best


Obstacle = Circle | Polygon


def _cross(o: Vec, a: Vec, b: Vec) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def segments_cross(a: Vec, b: Vec, c: Vec, d: Vec) -> bool:
    """Do segments ab and cd properly intersect?"""
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    return d1 * d2 < 0 and d3 * d4 < 0


def _segment_intersection_t(a: Vec, b: Vec, c: Vec, d: Vec) -> float | None:
    """Parameter t in [0, 1] along ab where it meets cd, if it does."""
    rx, ry = b[0] - a[0], b[1] - a[1]
    sx, sy = d[0] - c[0], d[1] - c[1]
    denom = rx * sy - ry * sx
    if abs(denom) < 1e-15:
        return None
    qx, qy = c[0] - a[0], c[1] - a[1]
    t = (qx * sy - qy * sx) / denom
    u = (qx * ry - qy * rx) / denom
    return t if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0 else None


def _segment_point_distance(a: Vec, b: Vec, p: Vec) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / length2))
    return math.hypot(p[0] - (ax + t * dx), p[1] - (ay + t * dy))


@dataclass(frozen=True, slots=True)
class World:
    obstacles: tuple[Obstacle, ...] = field(default=())

    def line_of_sight(self, a: Vec, b: Vec) -> bool:
        return not any(o.blocks_los and o.segment_hits(a, b) for o in self.obstacles)

    def line_of_sight_many(self, a: FloatArray, b: FloatArray) -> npt.NDArray[np.bool_]:
        """`line_of_sight` for n segments at once (a, b: n x 2 arrays of end points)."""
        if len(a) < 24:  # numpy's overhead outweighs a few segments
            return np.array(
                [self.line_of_sight((p[0], p[1]), (q[0], q[1])) for p, q in zip(a, b, strict=True)],
                dtype=bool,
            )
        clear = np.ones(len(a), dtype=bool)
        for o in self.obstacles:
            if o.blocks_los and len(a):
                hits = _circle_hits(a, b, o) if isinstance(o, Circle) else _polygon_hits(a, b, o)
                clear &= ~hits
        return clear

    def collides(self, p: Vec, radius_m: float) -> bool:
        return any(o.contains(p, radius_m) for o in self.obstacles)

    def ray(
        self, origin: Vec, angle_rad: float, max_m: float, others: Sequence[Circle] = ()
    ) -> float:
        """Distance to the first obstacle (or other rover's disc) along a ray, capped at max_m."""
        return self.rays(origin, (angle_rad,), max_m, others)[0]

    def rays(
        self,
        origin: Vec,
        angles_rad: Sequence[float],
        max_m: float,
        others: Sequence[Circle] = (),
    ) -> list[float]:
        """`ray` for several angles, from the obstacles within max_m of the origin only."""
        near = [o for o in (*self.obstacles, *others) if _bbox_distance(o.bbox, origin) < max_m]
        angles = np.asarray(angles_rad, dtype=float)
        best = np.full(len(angles), max_m)
        circles = [o for o in near if isinstance(o, Circle)]
        if circles:
            best = np.minimum(best, _circle_rays(origin, angles, circles))
        for o in near:
            if isinstance(o, Polygon):
                best = np.minimum(best, _polygon_rays(origin, angles, o))
        return [float(d) for d in best]


def _circle_hits(a: FloatArray, b: FloatArray, circle: Circle) -> npt.NDArray[np.bool_]:
    """Circle.segment_hits over arrays of segments."""
    cx, cy = circle.centre
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    length2 = dx * dx + dy * dy
    safe = np.where(length2 == 0, 1.0, length2)
    t = np.where(length2 == 0, 0.0, ((cx - a[:, 0]) * dx + (cy - a[:, 1]) * dy) / safe)
    t = np.clip(t, 0.0, 1.0)
    hits: npt.NDArray[np.bool_] = (
        np.hypot(cx - (a[:, 0] + t * dx), cy - (a[:, 1] + t * dy)) < circle.radius_m
    )
    return hits


def _polygon_hits(a: FloatArray, b: FloatArray, poly: Polygon) -> npt.NDArray[np.bool_]:
    """Polygon.segment_hits over arrays of segments: a inside, or an edge properly crossed."""
    x0, y0, x1, y1 = poly.bbox
    hits = np.zeros(len(a), dtype=bool)
    maybe = ~(
        (np.maximum(a[:, 0], b[:, 0]) < x0)
        | (np.minimum(a[:, 0], b[:, 0]) > x1)
        | (np.maximum(a[:, 1], b[:, 1]) < y0)
        | (np.minimum(a[:, 1], b[:, 1]) > y1)
    )
    if not maybe.any():
        return hits
    pa, pb = a[maybe], b[maybe]
    ax, ay, bx, by = pa[:, 0], pa[:, 1], pb[:, 0], pb[:, 1]
    inside = np.zeros(len(pa), dtype=bool)
    crossed = np.zeros(len(pa), dtype=bool)
    for (ex1, ey1), (ex2, ey2) in poly.edges:
        straddles = (ey1 > ay) != (ey2 > ay)
        with np.errstate(divide="ignore", invalid="ignore"):
            at_x = (ex2 - ex1) * (ay - ey1) / (ey2 - ey1) + ex1
        inside ^= straddles & (ax < at_x)
        d1 = (ex2 - ex1) * (ay - ey1) - (ey2 - ey1) * (ax - ex1)
        d2 = (ex2 - ex1) * (by - ey1) - (ey2 - ey1) * (bx - ex1)
        d3 = (bx - ax) * (ey1 - ay) - (by - ay) * (ex1 - ax)
        d4 = (bx - ax) * (ey2 - ay) - (by - ay) * (ex2 - ax)
        crossed |= (d1 * d2 < 0) & (d3 * d4 < 0)
    hits[maybe] = inside | crossed
    return hits


def _circle_rays(origin: Vec, angles: FloatArray, circles: Sequence[Circle]) -> FloatArray:
    """Circle.ray_distance over every (angle, circle) pair at once; the nearest per angle."""
    dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
    centres = np.array([c.centre for c in circles], dtype=float)
    radii = np.array([c.radius_m for c in circles], dtype=float)
    ox, oy = origin[0] - centres[:, 0], origin[1] - centres[:, 1]
    b = ox * dx + oy * dy
    c = ox * ox + oy * oy - radii**2
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    near, far = -b - root, -b + root
    t = np.where(near >= 0, near, np.where(far >= 0, far, np.inf))
    t = np.where(disc < 0, np.inf, t)
    nearest: FloatArray = t.min(axis=1)
    return nearest


def _polygon_rays(origin: Vec, angles: FloatArray, poly: Polygon) -> FloatArray:
    """Polygon.ray_distance for every angle at once."""
    rx, ry = (1e6 * np.cos(angles))[:, None], (1e6 * np.sin(angles))[:, None]
    edges = list(poly.edges)
    c = np.array([e[0] for e in edges], dtype=float)
    d = np.array([e[1] for e in edges], dtype=float)
    sx, sy = d[:, 0] - c[:, 0], d[:, 1] - c[:, 1]
    qx, qy = c[:, 0] - origin[0], c[:, 1] - origin[1]
    denom = rx * sy - ry * sx
    ok = np.abs(denom) >= 1e-15
    safe = np.where(ok, denom, 1.0)
    t = (qx * sy - qy * sx) / safe
    u = (qx * ry - qy * rx) / safe
    hit = ok & (t >= 0.0) & (t <= 1.0) & (u >= 0.0) & (u <= 1.0)
    nearest: FloatArray = np.where(hit, t * 1e6, np.inf).min(axis=1)
    return nearest


def _bbox_distance(bbox: tuple[float, float, float, float], p: Vec) -> float:
    x0, y0, x1, y1 = bbox
    dx = max(x0 - p[0], 0.0, p[0] - x1)
    dy = max(y0 - p[1], 0.0, p[1] - y1)
    return math.hypot(dx, dy)
