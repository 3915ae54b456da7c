"""Corner solids with curved base faces (cone, sphere, B-spline, two cylinders) for the
vertex-blend tests and benchmarks/bench_corners.py (not a test module).

Each case returns (label, shape, edge names at the corner, radius, convexity text), the shape of
``vertex_blend_cases``: one vertex where three blended edges meet, at least one of its base faces
of the named kind.
"""

import FreeCAD
import Part
from vertex_blend_cases import edges_at

V = FreeCAD.Vector


def cone_corner():
    """A quarter frustum (radius 15 at the bottom, 10 at the top): the corner at the top of its
    straight side, where the cone meets the top plane and the side plane."""
    shape = Part.makeCone(15, 10, 20, V(0, 0, 0), V(0, 0, 1), 90)
    return "cone face", shape, edges_at(shape, V(10, 0, 20)), 2.0, "3 convex"


def cone_hole_corner():
    """A block with a conical hole (a concave cone face; the three edges are convex): the corner
    where the hole's wall meets the top plane and a side plane of the block (the hole is cut in
    half by that side)."""
    block = Part.makeBox(30, 20, 20, V(-15, 0, 0))
    hole = Part.makeCone(6, 10, 20, V(0, 0, 0), V(0, 0, 1))
    shape = block.cut(hole).Solids[0]
    return "cone hole", shape, edges_at(shape, V(10, 0, 20)), 1.5, "3 convex, concave cone"


def sphere_corner():
    """A 30 x 30 block with a spherical dome (radius 60) for its top face: the corner where the
    sphere meets two side planes."""
    box = Part.makeBox(30, 30, 30)
    # poles along x and the parametric seam below the centre, both outside the block
    ball = Part.makeSphere(60, V(0, 0, 0))
    ball.rotate(V(0, 0, 0), V(0, 1, 0), 90)
    ball.translate(V(15, 15, 20 - 60))
    shape = box.common(ball).Solids[0]
    top = next(
        v.Point for v in shape.Vertexes if v.Point.x > 29.9 and v.Point.y > 29.9 and v.Point.z > 1
    )
    return "sphere face", shape, edges_at(shape, top), 2.0, "3 convex"


def sphere_octant():
    """A sphere octant (radius 20): the vertex on the equator where the sphere meets the
    equatorial plane and a meridian plane (its parametric seam runs along that plane)."""
    shape = Part.makeSphere(20, V(0, 0, 0), V(0, 0, 1), 0, 90, 90)
    return "sphere octant", shape, edges_at(shape, V(20, 0, 0)), 2.0, "3 convex"


def bump_surface(size=30.0, height=20.0, bump=2.5):
    """A gentle doubly curved B-spline surface z = height + bump * b(x) b(y) over a margin."""
    lo, hi = -5.0, size + 5.0
    n = 6
    poles = []
    for i in range(n):
        row = []
        for j in range(n):
            x = lo + (hi - lo) * i / (n - 1)
            y = lo + (hi - lo) * j / (n - 1)
            wx = 1.0 - abs(2.0 * i / (n - 1) - 1.0)
            wy = 1.0 - abs(2.0 * j / (n - 1) - 1.0)
            row.append(V(x, y, height + bump * (wx + 0.4 * wy + 0.6 * wx * wy)))
        poles.append(row)
    surf = Part.BSplineSurface()
    surf.buildFromPolesMultsKnots(
        poles, [4, 1, 1, 4], [4, 1, 1, 4], [0, 1, 2, 3], [0, 1, 2, 3], False, False, 3, 3
    )
    return surf


def bspline_top_corner():
    """A 30 x 30 block whose top face is a doubly curved B-spline bump: the corner where it meets
    two side planes."""
    surf = bump_surface()
    slab = Part.Face(surf).extrude(V(0, 0, -40))
    shape = Part.makeBox(30, 30, 40, V(0, 0, -10)).common(slab).Solids[0]
    top = next(
        v.Point
        for v in shape.Vertexes
        if abs(v.Point.x - 30) < 1e-7 and abs(v.Point.y - 30) < 1e-7 and v.Point.z > 10
    )
    return "B-spline face", shape, edges_at(shape, top), 2.0, "3 convex"


def two_cylinders_corner():
    """Two crossing rounds: a block (20 x 30 x 30) under two cylinders, radius 20 about the x axis
    and radius 25 about the y axis; the corner where both cylinders meet the end plane x = 20."""
    block = Part.makeBox(20, 30, 30)
    round_x = Part.makeCylinder(20, 40, V(-10, 0, 0), V(1, 0, 0))
    round_y = Part.makeCylinder(25, 40, V(0, -10, 0), V(0, 1, 0))
    shape = block.common(round_x).common(round_y).Solids[0]
    corner = V(20, (20.0**2 - 15.0**2) ** 0.5, 15)
    return "two cylinders", shape, edges_at(shape, corner), 2.0, "3 convex"


ALL = [
    cone_corner,
    cone_hole_corner,
    sphere_corner,
    sphere_octant,
    bspline_top_corner,
    two_cylinders_corner,
]
