"""Corner solids for the vertex-blend tests and benchmarks/bench_corners.py (not a test module).

Each case returns (label, shape, edge names at the corner, radius spec, convexity text) and, for
a few, a sixth element: the setback (mm) to use instead of the default (the default is the
vertex blender's: from the corner's geometry, grown while the corner misses the figures).
"""

import math

import FreeCAD
import Part

V = FreeCAD.Vector


def edges_at(shape, point):
    """Names of the edges of ``shape`` ending at the vertex at ``point``."""
    vx = [v for v in shape.Vertexes if v.Point.distanceToPoint(point) < 1e-9][0]
    return [
        f"Edge{i + 1}" for i, e in enumerate(shape.Edges) if any(x.isSame(vx) for x in e.Vertexes)
    ]


def pyramid(base_points, apex):
    faces = []
    n = len(base_points)
    for k in range(n):
        faces.append(
            Part.Face(Part.makePolygon([apex, base_points[k], base_points[(k + 1) % n], apex]))
        )
    faces.append(Part.Face(Part.makePolygon(list(base_points) + [base_points[0]])))
    solid = Part.Solid(Part.Shell(faces))
    if solid.Volume < 0:
        solid.reverse()
    return solid


def box_corner():
    box = Part.makeBox(20, 20, 20)
    return "box corner", box, edges_at(box, V(20, 20, 20)), 3.0, "3 convex"


def box_unequal():
    box = Part.makeBox(20, 20, 20)
    names = edges_at(box, V(20, 20, 20))
    return "unequal radii", box, names, dict(zip(names, (2.0, 3.0, 4.0), strict=True)), "3 convex"


def box_variable():
    box = Part.makeBox(20, 20, 20)
    names = edges_at(box, V(20, 20, 20))
    radius = {names[0]: (2.0, 4.0), names[1]: 3.0, names[2]: 3.0}
    return "variable radius", box, names, radius, "3 convex"


def regular_apex(n, height=15.0, size=20.0):
    pts = [
        V(size * math.cos(2 * math.pi * k / n), size * math.sin(2 * math.pi * k / n), 0)
        for k in range(n)
    ]
    apex = V(0, 0, height)
    shape = pyramid(pts, apex)
    return f"apex n={n}", shape, edges_at(shape, apex), 2.0, f"{n} convex"


def dart():
    apex = V(0, 0, 12)
    pts = [V(20, 0, 0), V(0, 15, 0), V(-20, 0, 0), V(0, 4, 0)]
    shape = pyramid(pts, apex)
    return "dart", shape, edges_at(shape, apex), 1.5, "3 convex + 1 concave"


def dart_wide():
    """The dart at a 12 mm setback (its acute faces need room; a sixth element: the setback)."""
    label, shape, names, radius, convexity = dart()
    return "dart (setback 12)", shape, names, radius, convexity, 12.0


def star(points=4):
    apex = V(0, 0, 12)
    pts = []
    for k in range(2 * points):
        r = 20.0 if k % 2 == 0 else 6.0
        a = math.pi * k / points
        pts.append(V(r * math.cos(a), r * math.sin(a), 0))
    shape = pyramid(pts, apex)
    return (
        f"star {2 * points}",
        shape,
        edges_at(shape, apex),
        1.0,
        f"{points} convex + {points} concave",
    )


def l_block():
    outline = Part.makePolygon(
        [V(0, 0, 0), V(30, 0, 0), V(30, 10, 0), V(10, 10, 0), V(10, 30, 0), V(0, 30, 0), V(0, 0, 0)]
    )
    shape = Part.Face(outline).extrude(V(0, 0, 10))
    return "L-block", shape, edges_at(shape, V(10, 10, 10)), 2.0, "2 convex + 1 concave"


def cylinder_corner():
    # a quarter-cylinder sector: the corner at the top of its straight side has a cylindrical face
    shape = Part.makeCylinder(15, 20, V(0, 0, 0), V(0, 0, 1), 90)
    return "cylinder face", shape, edges_at(shape, V(15, 0, 20)), 2.0, "3 convex"


def irregular_apex(n):
    """A pyramid over an irregular n-gon with an off-centre apex (no symmetry at the corner)."""
    outlines = {
        4: [(20, 0), (3, 14), (-18, 2), (-2, -16)],
        5: [(20, 0), (6, 18), (-15, 9), (-14, -12), (8, -17)],
        6: [(20, 0), (9, 17), (-8, 15), (-19, 2), (-9, -15), (10, -14)],
        7: [(20, 0), (12, 15), (-4, 19), (-17, 10), (-18, -7), (-6, -18), (12, -16)],
        8: [(20, 0), (14, 13), (1, 19), (-13, 15), (-20, 1), (-14, -13), (0, -18), (15, -14)],
    }
    apex = V(1, 2, 13)
    shape = pyramid([V(x, y, 0) for x, y in outlines[n]], apex)
    return f"irregular apex n={n}", shape, edges_at(shape, apex), 1.5, f"{n} convex"


def truncated_corner():
    """A box corner cut off by a small triangle: the three blended edges share no vertex."""
    box = Part.makeBox(20, 20, 20)
    pts = [V(17, 20, 20), V(20, 17, 20), V(20, 20, 17), V(20, 20, 20)]
    tri = ((0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3))
    faces = [Part.Face(Part.makePolygon([pts[a], pts[b], pts[c], pts[a]])) for a, b, c in tri]
    shape = box.cut(Part.Solid(Part.Shell(faces))).Solids[0]
    names = []
    for i, e in enumerate(shape.Edges):
        ends = [v.Point for v in e.Vertexes]
        if e.Length > 10 and any(p.distanceToPoint(V(20, 20, 20)) < 3.01 for p in ends):
            names.append(f"Edge{i + 1}")
    return "no vertex (truncated)", shape, names, 2.0, "3 convex, virtual vertex"


ALL = (
    [box_corner, box_unequal, box_variable]
    + [(lambda n=n: regular_apex(n)) for n in (4, 5, 6, 8, 12)]
    + [(lambda n=n: irregular_apex(n)) for n in (4, 5, 6, 7, 8)]
    + [star, (lambda: star(3)), dart, dart_wide, l_block, cylinder_corner, truncated_corner]
)
