"""The world's batched geometry (line of sight over many segments, sonar rays over many
angles) says exactly what the one-at-a-time versions say, on random segments and rays
through circles and polygons (convex and concave)."""

from __future__ import annotations

import math

import numpy as np

from sitl.world import Circle, Polygon, World

WORLD = World(
    (
        Circle((3.0, 2.0), 1.0),
        Circle((-2.0, -1.0), 0.5, blocks_los=False),
        Polygon(((0.0, -4.0), (2.0, -4.0), (2.0, -3.6), (0.0, -3.6))),
        Polygon(((-4.0, 2.0), (-1.0, 2.0), (-1.0, 5.0), (-2.5, 3.0), (-4.0, 5.0))),  # concave
    )
)


def test_line_of_sight_many_matches_line_of_sight() -> None:
    rng = np.random.default_rng(7)
    a = rng.uniform(-6.0, 6.0, (3000, 2))
    b = rng.uniform(-6.0, 6.0, (3000, 2))
    one = [WORLD.line_of_sight(tuple(p), tuple(q)) for p, q in zip(a, b, strict=True)]
    assert WORLD.line_of_sight_many(a, b).tolist() == one  # in numpy
    assert WORLD.line_of_sight_many(a[:10], b[:10]).tolist() == one[:10]  # a few: one by one
    assert 0 < sum(one) < len(one)  # some blocked, some clear


def test_rays_match_one_ray_at_a_time() -> None:
    rng = np.random.default_rng(8)
    crowd = [
        Circle((float(x), float(y)), 0.3, blocks_los=False)
        for x, y in rng.uniform(-4.0, 4.0, (12, 2))
    ]
    for k, origin in enumerate(rng.uniform(-5.0, 5.0, (200, 2))):
        o = (float(origin[0]), float(origin[1]))
        others = crowd if k % 2 else crowd[:1]
        angles = [float(x) for x in rng.uniform(-math.pi, math.pi, 19)]
        batch = WORLD.rays(o, angles, 6.0, others)
        for angle, got in zip(angles, batch, strict=True):
            want = 6.0
            for ob in (*WORLD.obstacles, *others):
                want = min(want, ob.ray_distance(o, angle))
            assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9)
