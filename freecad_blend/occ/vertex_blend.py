"""Setback vertex blends on Part shapes: the corner where blended edges meet, as B-spline faces.

``blend_api.blend`` calls :func:`blend_vertex` for every vertex shared by two or more blended edges,
with the ends of those edge blends stopped at the setback (``edge_blend.BlendEnd``). This module
orders the ends around the vertex, wraps the base faces as projectors, runs the kernel construction
(``kernel.setback.build_corner``) and turns its patches into ``Part.Face`` objects: n transitional
faces (each with its IB edge split at x_i), the centre faces (n, or n + 1 with the bridge patch of
a two-stage split: every face of ``corner.center``), and per base face the two halves of its
spring curve, which close that face's new boundary around the corner hole (``assemble`` sews
everything into one solid).

Default setback (the issue asks for "a sensible default when none is given"): the larger of
``DEFAULT_SETBACK_FACTOR`` (1.5) times the largest radius at the vertex and
``DEFAULT_SETBACK_MARGIN`` (1.25) times the smallest practical setback, estimated from the face
normals at the vertex (:func:`smallest_setback`; the construction needs the setback to exceed
the distance of the contact curves from their edge, the radius at a right-angled corner but
3.3 r in the dart's 34 deg groove). ``blend_api`` grows it by ``SETBACK_GROWTH`` while the
corner misses the issue's figures (:func:`misses_figures`), up to :func:`largest_setback`
(docs/vertex-blends.md, "Mixed convexity and the default setback").
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import FreeCAD  # noqa: F401  (FreeCAD must be imported before Part)
import numpy as np
import Part

from freecad_blend.errors import BlendError
from freecad_blend.kernel.setback import (
    CornerEnd,
    CornerFace,
    SetbackCorner,
    SetbackError,
    build_corner,
    measure_corner,
)
from freecad_blend.kernel.setback_analytic import (
    cylinder_projector,
    plane_projector,
    sphere_projector,
)
from freecad_blend.occ.convert import from_part_surface, to_part_curve, to_part_surface

log = logging.getLogger(__name__)

__all__ = [
    "DEFAULT_SETBACK_FACTOR",
    "VertexBlend",
    "blend_vertex",
    "default_setback",
    "largest_setback",
    "smallest_setback",
]

#: default setback = this factor times the largest radius of the edge blends at the vertex
DEFAULT_SETBACK_FACTOR = 1.5
#: smallest practical setback = this factor times the largest contact-curve offset from its edge
MINIMUM_SETBACK_FACTOR = 1.1
#: the default setback is at least this factor times the smallest practical setback
DEFAULT_SETBACK_MARGIN = 1.25
#: each retry of a default setback multiplies it by this factor
SETBACK_GROWTH = 1.5
#: a default setback grows to at most this share of the shortest edge at the vertex
LARGEST_SETBACK_SHARE = 0.95
#: a corner whose sampled seams miss these (deg) is refused rather than returned
MAX_INNER_ANGLE = 0.1
MAX_BASE_ANGLE = 1.0
INNER_SEAMS = (
    "edge-transitional",
    "transitional-transitional",
    "transitional-centre",
    "centre-centre",
)
#: the issue's figures (item 7): a default setback grows until the corner meets them
TARGET_INNER_ANGLE = 0.01
TARGET_BASE_ANGLE = 0.1
TARGET_BASE_GAP = 1e-4


def misses_figures(report: dict) -> str | None:
    """Why a built corner misses the issue's figures (``report["measured"]``), or None."""
    m = report["measured"]
    inner = max(m[k]["angle"] for k in INNER_SEAMS)
    base, gap = m["transitional-base"]["angle"], m["transitional-base"]["gap"]
    if inner <= TARGET_INNER_ANGLE and base <= TARGET_BASE_ANGLE and gap <= TARGET_BASE_GAP:
        return None
    return (
        f"built, but G1 {inner:.3g} deg inside (target {TARGET_INNER_ANGLE}), "
        f"{base:.3g} deg / {gap:.3g} mm against the base faces"
    )


@dataclass
class VertexBlend:
    """One vertex blend.

    faces : {"transitional": [Part.Face] (n; each T_i with its IB edge split at x_i),
    "center": [Part.Face] (n, or n + 1 with the bridge of a two-stage split)}.
    spring_edges : {base face name: [Part.Edge, Part.Edge]}, the two halves of that face's spring.
    report : dict (kernel figures: twist residuals, knots inserted, spring deviations, sampled G0/G1
    per seam kind, seconds).
    """

    vertex: str
    faces: dict
    spring_edges: dict
    report: dict
    corner: SetbackCorner | None = field(default=None, repr=False)


def _vertex(shape, vertex_name: str):
    try:
        return shape.Vertexes[int(vertex_name[6:]) - 1]
    except (ValueError, IndexError):
        raise BlendError(f"{vertex_name}: no such vertex in the shape", place=vertex_name) from None


def contact_offset_estimate(shape, vertex_name: str, edge_name: str, radius: float) -> float:
    """How far the contact curves of a rolling ball of ``radius`` lie from ``edge_name`` next to
    the vertex (mm), from the two faces' normals there: r tan(phi / 2), phi the angle between
    the outward normals. The ball sits in a wedge of pi - phi on either kind of edge (convex:
    inside the material; concave: outside it), so this holds for both."""
    edge = shape.Edges[int(edge_name[4:]) - 1]
    point = _vertex(shape, vertex_name).Point
    normals = []
    for face in shape.ancestorsOfType(edge, Part.Face):
        u, v = face.Surface.parameter(point)
        n = face.normalAt(u, v)
        normals.append(np.array([n.x, n.y, n.z]))
    if len(normals) != 2:
        return float(radius)
    phi = float(np.arccos(np.clip(normals[0] @ normals[1], -1.0, 1.0)))
    return float(radius) * float(np.tan(0.5 * min(phi, np.radians(179.0))))


def smallest_setback(shape, vertex_name: str, laws: dict) -> float:
    """``MINIMUM_SETBACK_FACTOR`` x the largest estimated contact offset at the vertex (mm), the
    estimate of the smallest practical setback before any blend is built."""
    return MINIMUM_SETBACK_FACTOR * max(
        contact_offset_estimate(shape, vertex_name, name, float(law.max_radius))
        for name, law in laws.items()
    )


def default_setback(shape, vertex_name: str, laws: dict) -> float:
    """The first setback tried at ``vertex_name`` when the user gives none (mm): the larger of
    ``DEFAULT_SETBACK_FACTOR`` x the largest radius and ``DEFAULT_SETBACK_MARGIN`` x the smallest
    practical setback of the corner's geometry (``smallest_setback``). ``blend_api`` grows it
    (``SETBACK_GROWTH``) while the corner misses the figures (see ``largest_setback``)."""
    r_max = max(float(law.max_radius) for law in laws.values())
    return max(
        DEFAULT_SETBACK_FACTOR * r_max,
        DEFAULT_SETBACK_MARGIN * smallest_setback(shape, vertex_name, laws),
    )


def largest_setback(shape, vertex_name: str, edge_names, other_ends: dict) -> float:
    """The largest setback the edges at ``vertex_name`` allow (mm): ``LARGEST_SETBACK_SHARE`` of
    each edge's length, less the setback at its other end where that is a corner too
    (``other_ends``: edge name -> setback there)."""
    out = float("inf")
    for name in edge_names:
        length = float(shape.Edges[int(name[4:]) - 1].Length)
        out = min(out, LARGEST_SETBACK_SHARE * length - float(other_ends.get(name, 0.0)))
    return out


def _face(shape, name: str):
    try:
        return shape.Faces[int(name[4:]) - 1]
    except (ValueError, IndexError):
        raise BlendError(f"{name}: no such face in the shape", place=name) from None


def _cone_projector(apex, axis, semi_angle):
    """Closest point and unit normal on the (one-nappe, infinite) cone with ``apex``, unit
    ``axis`` and ``semi_angle`` (rad, OCCT's sign: negative when the radius shrinks along the
    axis from the reference circle towards the apex side)."""
    apex = np.asarray(apex, dtype=float)
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    # generator direction in (axial, radial) coordinates from the apex: the radius grows along
    # sign(semi_angle) * axis
    along = np.array([np.cos(semi_angle), abs(np.sin(semi_angle))])
    if semi_angle < 0.0:
        along[0] = -along[0]
    across = np.array([-along[1], along[0]])

    def project(points):
        points = np.atleast_2d(np.asarray(points, dtype=float))
        d = points - apex
        h = d @ axis
        radial = d - np.outer(h, axis)
        rho = np.linalg.norm(radial, axis=1)
        e_r = radial / np.maximum(rho, 1e-300)[:, None]
        t = h * along[0] + rho * along[1]
        closest = apex + np.outer(t * along[0], axis) + (t * along[1])[:, None] * e_r
        normal = np.outer(np.full_like(t, across[0]), axis) + across[1] * e_r
        if across[1] < 0.0:
            normal = -normal  # outward (away from the axis)
        return closest, normal

    return project


#: Newton steps of the closest-point search on spline surfaces; the start is the nearest of a
#: SPLINE_GRID x SPLINE_GRID net of surface points over the face's parameter range
SPLINE_NEWTON = 12
SPLINE_GRID = 24


def _spline_projector(face):
    """Closest point and normal on a B-spline surface, vectorised: nearest grid point, then Newton
    on (S(u, v) - p) . S_u = (S(u, v) - p) . S_v = 0 with the kernel's NURBS evaluation; points
    where Newton leaves the parameter range or does not settle go through ``surf.parameter``.
    About 40x fewer OCCT calls than one ``parameter`` per point (measured 0.9 ms each on the
    B-spline corner's top face)."""
    surf = face.Surface
    nurbs = from_part_surface(surf)
    u0, u1, v0, v1 = surf.bounds()
    fu0, fu1, fv0, fv1 = face.ParameterRange
    gu = np.linspace(fu0, fu1, SPLINE_GRID)
    gv = np.linspace(fv0, fv1, SPLINE_GRID)
    uu, vv = (a.ravel() for a in np.meshgrid(gu, gv, indexing="ij"))
    net = nurbs.evaluate(uu, vv)

    def project(points):
        points = np.atleast_2d(np.asarray(points, dtype=float))
        d2 = np.sum((points[:, None, :] - net[None, :, :]) ** 2, axis=2)
        pick = np.argmin(d2, axis=1)
        u, v = uu[pick].copy(), vv[pick].copy()
        for _ in range(SPLINE_NEWTON):
            der = nurbs.derivatives(u, v, 2)
            r = der[:, 0, 0] - points
            su, sv = der[:, 1, 0], der[:, 0, 1]
            suu, suv, svv = der[:, 2, 0], der[:, 1, 1], der[:, 0, 2]
            f = np.stack([np.sum(r * su, axis=1), np.sum(r * sv, axis=1)], axis=1)
            a = np.sum(su * su, axis=1) + np.sum(r * suu, axis=1)
            b = np.sum(su * sv, axis=1) + np.sum(r * suv, axis=1)
            c = np.sum(sv * sv, axis=1) + np.sum(r * svv, axis=1)
            det = a * c - b * b
            det = np.where(np.abs(det) < 1e-300, 1e-300, det)
            du = (c * f[:, 0] - b * f[:, 1]) / det
            dv = (a * f[:, 1] - b * f[:, 0]) / det
            u = np.clip(u - du, u0, u1)
            v = np.clip(v - dv, v0, v1)
            if max(np.abs(du).max(), np.abs(dv).max()) <= 1e-14 * max(u1 - u0, v1 - v0):
                break
        der = nurbs.derivatives(u, v, 1)
        closest = der[:, 0, 0]
        normal = np.cross(der[:, 1, 0], der[:, 0, 1])
        length = np.linalg.norm(normal, axis=1)
        r = points - closest
        # settled: the offset is along the normal (to 1e-9 of the distance, or 1e-12 mm)
        tangential = np.linalg.norm(np.cross(r, normal), axis=1) / np.maximum(length, 1e-300)
        bad = (length < 1e-12) | (tangential > 1e-9 * np.linalg.norm(r, axis=1) + 1e-12)
        normal = normal / np.maximum(length, 1e-300)[:, None]
        for k in np.flatnonzero(bad):
            closest[k], normal[k] = _occt_foot(surf, points[k])
        return closest, normal

    return project


def _occt_foot(surf, point):
    """OCCT's closest point on ``surf`` to ``point`` and the unit normal there (two 3-tuples)."""
    u, v = surf.parameter(FreeCAD.Vector(*point))
    q = surf.value(u, v)
    nn = surf.normal(u, v)
    return (q.x, q.y, q.z), (nn.x, nn.y, nn.z)


def _projector(face):
    """Closest point and unit normal on the (untrimmed) surface of ``face``, as a vectorised
    callable (k, 3) -> ((k, 3), (k, 3)).

    Planes, cylinders, cones and spheres are projected in closed form (exact, no parameters, so
    periodic seams play no part; the normals of one surface have one orientation); B-spline
    surfaces by a vectorised Newton search (:func:`_spline_projector`); any other surface point
    by point through OCCT's ``parameter``.
    """
    surf = face.Surface
    if isinstance(surf, Part.Plane):
        n = surf.Axis
        return plane_projector(np.array(surf.Position), np.array([n.x, n.y, n.z]))
    if isinstance(surf, Part.Cylinder):
        return cylinder_projector(np.array(surf.Center), np.array(surf.Axis), float(surf.Radius))
    if isinstance(surf, Part.Sphere):
        return sphere_projector(np.array(surf.Center), float(surf.Radius))
    if isinstance(surf, Part.Cone):
        return _cone_projector(np.array(surf.Apex), np.array(surf.Axis), float(surf.SemiAngle))
    if isinstance(surf, Part.BSplineSurface) and not (surf.isUPeriodic() or surf.isVPeriodic()):
        return _spline_projector(face)

    def project(points):
        points = np.atleast_2d(np.asarray(points, dtype=float))
        closest = np.zeros_like(points)
        normals = np.zeros_like(points)
        for k, p in enumerate(points):
            closest[k], normals[k] = _occt_foot(surf, p)
        return closest, normals

    return project


def _order_ends(vertex_name: str, ends: list):
    """Cyclic order: end i between faces[i] and faces[i + 1]; returns (ends, flips, faces)."""
    remaining = list(ends)
    first = remaining.pop(0)
    ordered, flips, faces = [first], [False], [first.face_a, first.face_b]
    while remaining:
        current = faces[-1]
        nxt = [e for e in remaining if current in (e.face_a, e.face_b)]
        if not nxt:
            break
        e = nxt[0]
        remaining.remove(e)
        flip = e.face_b == current
        ordered.append(e)
        flips.append(flip)
        faces.append(e.face_a if flip else e.face_b)
    if remaining or faces[-1] != faces[0]:
        names = ", ".join(sorted({e.edge for e in ends}))
        raise BlendError(
            f"{vertex_name}: the blended edges {names} do not go all the way round the vertex; a "
            "setback vertex blend needs every edge at the vertex blended",
            place=vertex_name,
        )
    return ordered, flips, faces[:-1]


def _transitional_face(surface) -> Part.Face:
    """T_i as one face whose internal-boundary edge is split at x_i (u = 1/2).

    The seed splits T_i at u = 1/2 so that its IB side matches the two centre surfaces; in the
    B-rep it is enough to split the edge, which keeps the profile edge whole against the edge
    blend's single end edge (sewing does not cut edges).
    """
    bs = to_part_surface(surface)
    profile = bs.vIso(0.0)
    inner = bs.vIso(1.0)
    edges = [
        profile.toShape(0.0, 1.0),
        bs.uIso(1.0).toShape(0.0, 1.0),
        inner.toShape(0.5, 1.0),
        inner.toShape(0.0, 0.5),
        bs.uIso(0.0).toShape(0.0, 1.0),
    ]
    face = Part.Face(bs, Part.Wire(Part.__sortEdges__(edges)))
    face.validate()
    if not face.isValid():
        raise BlendError("a transitional face could not be built")
    return face


def _folds(faces) -> bool:
    """True when OCCT's BOP check finds a face of ``faces`` intersecting itself."""
    for face in faces:
        try:
            face.check(True)
        except ValueError:
            return True
    return False


def _contact_offset(shape, end) -> float:
    """Distance of the blend's contact points at its stopped end from the blended edge (mm)."""
    edge = shape.Edges[int(end.edge[4:]) - 1]
    lo, hi = end.surface.domain_u
    pts = end.surface.evaluate(np.array([lo, hi]), np.full(2, end.v_end))
    return max(float(edge.distToShape(Part.Vertex(FreeCAD.Vector(*p)))[0]) for p in pts)


def blend_vertex(
    shape,
    vertex_name: str,
    ends: list,
    *,
    tolerance: float = 1e-4,
    spring_tolerance: float = 1e-4,
    stages="auto",
) -> VertexBlend:
    """Fill the corner at ``vertex_name`` where the edge blends ``ends`` stop at their setbacks.

    ends : list of ``edge_blend.BlendEnd`` (one per blended edge at the vertex, >= 3).
    tolerance : mm, profile fit and G0 tolerance. spring_tolerance : mm, the largest distance of a
    spring curve from its base surface. stages : "auto" (two centre points joined by a bridge
    patch for an even number >= 6 of edges, the seed's multi-stage split; one centre otherwise),
    1 or 2 (``kernel.setback_centre``). Raises BlendError naming the vertex (with the smallest
    practical setback as ``suggestion`` when the setback is too small for the radii).
    """
    start = time.perf_counter()
    if len(ends) < 3:
        names = ", ".join(e.edge for e in ends)
        raise BlendError(
            f"{vertex_name}: only {len(ends)} blended edges ({names}) meet there; a setback vertex "
            "blend needs every edge at the vertex blended (at least 3)",
            place=vertex_name,
        )
    ordered, flips, face_names = _order_ends(vertex_name, ends)
    corner_ends = [
        CornerEnd(e.surface, float(e.v_end), int(e.towards_vertex), bool(f))
        for e, f in zip(ordered, flips, strict=True)
    ]
    corner_faces = [CornerFace(_projector(_face(shape, n)), n) for n in face_names]
    try:
        corner = build_corner(
            corner_ends,
            corner_faces,
            tolerance=tolerance,
            spring_tolerance=spring_tolerance,
            stages=stages,
        )
    except SetbackError as err:
        smallest = MINIMUM_SETBACK_FACTOR * max(_contact_offset(shape, e) for e in ordered)
        given = min(float(e.setback) for e in ordered)
        log.debug(
            "%s: %s (end %s, convex %s)", vertex_name, err, err.end, [e.convex for e in ordered]
        )
        if err.reason == "setback too small" and given < smallest:
            raise BlendError(
                f"{vertex_name}: setback {given:.4g} mm is too small for the radii of "
                f"{', '.join(e.edge for e in ordered)}; the smallest practical setback is "
                f"{smallest:.4g} mm",
                place=vertex_name,
                suggestion=smallest,
            ) from None
        if err.reason == "setback too small" and err.end is not None:
            # the setback clears the contact curves, but on this face the spring curve between
            # the two contact curves turns back against the internal boundary directions (an
            # acute face next to a blend with a large contact offset, e.g. the deep groove of a
            # dart's concave edge): a longer setback gives the spring room
            before, after = ordered[err.end - 1], ordered[err.end]
            kinds = "/".join("convex" if e.convex else "concave" for e in (before, after))
            raise BlendError(
                f"{vertex_name}: at setback {given:.4g} mm the spring curve on "
                f"{face_names[err.end]} between the blends of {before.edge} and {after.edge} "
                f"({kinds}) turns back past the internal boundary curves, so the corner cannot be "
                "split there; the setback must grow (it is above the smallest practical setback "
                f"for the contact offsets, {smallest:.4g} mm, but not enough for this face)",
                place=vertex_name,
            ) from None
        raise BlendError(f"{vertex_name}: {err}", place=vertex_name) from None
    built = None
    refused = []
    mixed = len({bool(e.convex) for e in ordered}) > 1
    for candidate in [corner] + list(corner.alternatives):
        measured = candidate.measured or measure_corner(candidate, corner_ends, corner_faces)
        worst_inner = max(measured[k][1] for k in INNER_SEAMS)
        worst_base = measured["transitional-base"][1]
        if worst_inner > MAX_INNER_ANGLE or worst_base > MAX_BASE_ANGLE:
            refused.append((worst_inner, worst_base))
            continue
        if not candidate.report.get("well_shaped", True):
            # seams fine, but a patch folds or leaves the corner (see setback._well_shaped)
            refused.append((float("inf"), float("inf")))
            continue
        try:
            transitional = [_transitional_face(s) for s in candidate.network["transitional_full"]]
        except (BlendError, Part.OCCError):
            # (OCCT answers a face whose wire does not bound it with "NULL shape")
            # another solve of the same corner (degree, pass) may build; the best is tried first
            log.debug("%s: a transitional face of one solve is invalid; next solve", vertex_name)
            continue
        center = [Part.Face(to_part_surface(s)) for s in candidate.center]
        if (mixed or candidate.report.get("fanned")) and _folds(transitional + center):
            # on mixed corners a patch can fold over itself with every seam G1 (measured on the
            # dart at 6 mm with fanned internal boundary directions: 1e-7 deg and four
            # self-intersecting faces; at 12.02 mm 0.08 deg and a failing check); OCCT's own
            # check decides
            refused.append((float("inf"), float("inf")))
            log.debug("%s: a patch of one solve intersects itself; next solve", vertex_name)
            continue
        built = candidate
        break
    if built is None:
        if refused and min(refused)[0] == float("inf"):
            raise BlendError(
                f"{vertex_name}: every solve of the corner that meets the G1 figures gave a "
                "patch that folds over or leaves the corner; a larger setback may help",
                place=vertex_name,
            )
        if refused:
            worst_inner, worst_base = min(refused)
            raise BlendError(
                f"{vertex_name}: the corner patches miss G1 by {worst_inner:.3g} deg inside and "
                f"{worst_base:.3g} deg against the base faces (best of {len(refused)} solves)"
                + ("; the apex mixes convex and concave edges" if mixed else "")
                + "; a larger setback may help",
                place=vertex_name,
            )
        raise BlendError(
            f"{vertex_name}: no solve of the corner gave valid transitional faces",
            place=vertex_name,
        )
    corner = built
    spring_edges: dict = {}
    for name, spring in zip(face_names, corner.springs, strict=True):
        curve = to_part_curve(spring.curve)
        spring_edges.setdefault(name, []).extend([curve.toShape(0.0, 0.5), curve.toShape(0.5, 1.0)])
    report = dict(corner.report)
    report["vertex"] = vertex_name
    # the base faces in the corner's cyclic order (spring i, knots_inserted[i] lie on face i)
    report["base_faces"] = list(face_names)
    report["faces"] = {"transitional": len(transitional), "center": len(center)}
    report["poles"] = int(
        sum(s.poles.shape[0] * s.poles.shape[1] for s in corner.transitional + corner.center)
    )
    report["measured"] = {k: {"gap": g, "angle": a} for k, (g, a) in measured.items()}
    report["seconds"] = time.perf_counter() - start
    log.info("%s: %d-sided setback corner in %.3f s", vertex_name, len(ordered), report["seconds"])
    return VertexBlend(
        vertex_name, {"transitional": transitional, "center": center}, spring_edges, report, corner
    )


# ---------------------------------------------------------------------------------------------
# corners without a vertex

#: the edges' lines meet "in a point" when the least-squares point is this close to every line
#: (mm, plus ``LINE_MEET_SHARE`` of the consumed face's distance from it): the faces are extended
#: by a pyramid with its top at that point, whose sides must lie in the base faces' planes for the
#: fused solid to keep one face per plane, so "nearly" is within a modelling tolerance
LINE_MEET_TOLERANCE = 1e-6
LINE_MEET_SHARE = 1e-6
#: a face is small enough to be consumed when its vertices lie within this share of the shortest
#: blended edge's length from the virtual vertex, and (radius given) within this many times the
#: largest radius: the corner then stays of the size of the blends around it
SMALL_FACE_SHARE = 0.5
SMALL_FACE_RADII = 3.0


@dataclass(frozen=True)
class VirtualCorner:
    """Straight blended edges ending on one small face, whose lines meet near one point.

    face : the consumed face's name. edges : the blended edges ending on it (names in the
    shape). apex : (3,) the virtual vertex (least-squares meeting point of the edge lines, mm).
    reach : largest distance of the face's vertices from the apex (mm). miss : largest distance
    of the apex from an edge line (mm).
    """

    face: str
    edges: tuple
    apex: tuple
    reach: float
    miss: float


def _line_meeting_point(edges) -> np.ndarray:
    """Least-squares point closest to the lines of straight ``edges`` (the virtual vertex)."""
    lhs = np.zeros((3, 3))
    rhs = np.zeros(3)
    for e in edges:
        a = np.array(e.Vertexes[0].Point)
        d = np.array(e.Vertexes[-1].Point) - a
        d /= np.linalg.norm(d)
        proj = np.eye(3) - np.outer(d, d)
        lhs += proj
        rhs += proj @ a
    return np.linalg.solve(lhs, rhs)


def _line_distance(edge, point) -> float:
    a = np.array(edge.Vertexes[0].Point)
    d = np.array(edge.Vertexes[-1].Point) - a
    d /= np.linalg.norm(d)
    r = point - a
    return float(np.linalg.norm(r - (r @ d) * d))


def _planar_faces_of(shape, edge) -> bool:
    faces = [f for f in shape.Faces if any(edge.isSame(g) for g in f.Edges)]
    return len(faces) == 2 and all(isinstance(f.Surface, Part.Plane) for f in faces)


def virtual_corner_at(shape, face_name: str, names, radius=None) -> tuple:
    """(VirtualCorner or None, why not): whether the blended edges ``names`` that end on face
    ``face_name`` make a corner without a vertex there (``radius``: the blend's radius spec, a
    number or {edge name: spec}, or None).

    The conditions (the seed's truncated corner, the case the construction handles): the face
    is a planar polygon (straight edges, no hole) and none of its own edges is blended; each of
    its vertices is the end of exactly one blended edge, which is straight between two planar
    faces (at least three of them); the edges' lines meet in one point (within
    ``LINE_MEET_TOLERANCE`` + ``LINE_MEET_SHARE`` of the face's distance from it) on the far
    side of the face; and the face is small: its vertices lie within ``SMALL_FACE_SHARE`` of the
    shortest of those edges from that point (and within ``SMALL_FACE_RADII`` times the largest
    radius of those edges, when ``radius`` is given).
    """
    face = shape.Faces[int(face_name[4:]) - 1]
    blended = set(names)
    if not isinstance(face.Surface, Part.Plane):
        return None, f"{face_name} is not planar"
    own = {
        f"Edge{i + 1}" for i, e in enumerate(shape.Edges) if any(e.isSame(g) for g in face.Edges)
    }
    if own & blended:
        return None, f"{face_name} has blended edges of its own: {', '.join(sorted(own & blended))}"
    if len(face.Wires) != 1 or any(not isinstance(e.Curve, Part.Line) for e in face.Edges):
        return None, f"{face_name} is not a polygon (curved edges or a hole)"
    arriving = []
    for vx in face.Vertexes:
        here = [
            n
            for n in blended
            if n not in own and any(vx.isSame(v) for v in shape.Edges[int(n[4:]) - 1].Vertexes)
        ]
        if len(here) != 1:
            return None, f"{len(here)} blended edges end at a vertex of {face_name}"
        arriving.append(here[0])
    if len(arriving) < 3 or len(set(arriving)) != len(arriving):
        return None, f"fewer than three blended edges end on {face_name}"
    objs = [shape.Edges[int(n[4:]) - 1] for n in arriving]
    if any(not isinstance(e.Curve, Part.Line) for e in objs):
        return None, f"an edge ending on {face_name} is not straight"
    if any(not _planar_faces_of(shape, e) for e in objs):
        return None, f"an edge ending on {face_name} is not between two planar faces"
    try:
        apex = _line_meeting_point(objs)
    except np.linalg.LinAlgError:
        return None, f"the lines of the edges ending on {face_name} are parallel"
    reach = max(float(np.linalg.norm(np.array(v.Point) - apex)) for v in face.Vertexes)
    miss = max(_line_distance(e, apex) for e in objs)
    if miss > LINE_MEET_TOLERANCE + LINE_MEET_SHARE * reach:
        return None, (
            f"the lines of {', '.join(arriving)} miss one another by {miss:.3g} mm near {face_name}"
        )
    if shape.isInside(FreeCAD.Vector(*apex), 1e-7, True):
        return None, f"the lines of the edges ending on {face_name} meet inside the solid"
    shortest = min(e.Length for e in objs)
    if reach > SMALL_FACE_SHARE * shortest:
        return None, (
            f"{face_name} is not small: its vertices lie up to {reach:.3g} mm from the point "
            f"where {', '.join(arriving)} meet, more than {SMALL_FACE_SHARE:g} of the shortest "
            f"of them ({shortest:.3g} mm)"
        )
    if radius is not None:
        r_max = _max_radius(radius, arriving)
        if reach > SMALL_FACE_RADII * r_max:
            return None, (
                f"{face_name} is not small: its vertices lie up to {reach:.3g} mm from the point "
                f"where {', '.join(arriving)} meet, more than {SMALL_FACE_RADII:g} times the "
                f"largest radius ({r_max:.3g} mm)"
            )
    return VirtualCorner(face_name, tuple(arriving), tuple(apex.tolist()), reach, miss), ""


def find_virtual_corners(shape, names, radius=None) -> list:
    """Every face of ``shape`` on which blended edges ``names`` make a corner without a vertex
    (:func:`virtual_corner_at`, ``radius`` as there), in face order."""
    blended = set(names)
    touched = set()
    for n in blended:
        for v in shape.Edges[int(n[4:]) - 1].Vertexes:
            for j, f in enumerate(shape.Faces):
                if j not in touched and any(v.isSame(fv) for fv in f.Vertexes):
                    touched.add(j)
    out = []
    for j in sorted(touched):
        corner, _ = virtual_corner_at(shape, f"Face{j + 1}", names, radius)
        if corner is not None:
            out.append(corner)
    return out


def _max_radius(radius, names) -> float:
    """Largest radius (mm) of the specs of ``names``; 0 where none is given or a spec is invalid
    (``blend_api`` then refuses it, naming the edge)."""
    from freecad_blend.kernel.rolling_ball import RadiusLaw

    specs = [radius.get(n) for n in names] if isinstance(radius, dict) else [radius]
    try:
        laws = [RadiusLaw(s) for s in specs if s is not None]
    except (ValueError, TypeError):
        return 0.0
    return max((float(law.max_radius) for law in laws), default=0.0)


def _extended(shape, corners):
    """``shape`` with the corner over each consumed face filled back to its virtual vertex: the
    pyramid over the face fused on (planar faces meet the virtual vertex exactly)."""
    restored = shape
    for c in corners:
        cface = shape.Faces[int(c.face[4:]) - 1]
        ring = [FreeCAD.Vector(*np.array(v.Point)) for v in cface.OuterWire.OrderedVertexes]
        top = FreeCAD.Vector(*c.apex)
        sides = [
            Part.Face(Part.makePolygon([ring[k], ring[(k + 1) % len(ring)], top, ring[k]]))
            for k in range(len(ring))
        ]
        filler = Part.Solid(Part.Shell(sides + [Part.Face(Part.makePolygon(ring + [ring[0]]))]))
        restored = restored.fuse(filler)
    restored = restored.removeSplitter()
    if len(restored.Solids) != 1:
        faces = ", ".join(c.face for c in corners)
        raise BlendError(
            f"{faces}: the base faces could not be extended to the virtual vertex", place=faces
        )
    return restored.Solids[0]


def _same_edge(restored, edge) -> str:
    """Name of the edge of ``restored`` that holds ``edge`` (the same kind of curve through its
    midpoint and both ends: an edge extended to a virtual vertex holds its old segment)."""
    points = [edge.valueAt(0.5 * (edge.FirstParameter + edge.LastParameter))]
    points += [v.Point for v in edge.Vertexes]
    hit = [
        f"Edge{i + 1}"
        for i, g in enumerate(restored.Edges)
        if type(g.Curve) is type(edge.Curve)
        and all(g.distToShape(Part.Vertex(p))[0] < 1e-7 for p in points)
    ]
    return hit[0] if len(hit) == 1 else ""


def blend_virtual_vertex(shape, edges, radius, *, setback=None, tolerance=1e-4, **options):
    """Blend straight edges whose faces meet no common vertex, round a virtual vertex.

    The seed's extension of the setback idea: the edges ``edges`` (names) end on one small face
    (a truncated corner), so their base faces share no vertex. The base faces are extended to the
    point where the edge lines meet (the virtual vertex, found by least squares); the small face
    between them is consumed by the corner, which is then built exactly as at a real vertex, with
    the setback measured from the virtual vertex. Needs the setback to exceed the consumed face's
    distance from the virtual vertex. Returns the ``blend_api`` result.
    Raises BlendError naming the face or the edges when the configuration does not fit.
    """
    names = [e if isinstance(e, str) else None for e in edges]
    if any(n is None for n in names):
        raise BlendError('blend_virtual_vertex takes edge names ("Edge3")')
    objs = [shape.Edges[int(n[4:]) - 1] for n in names]
    if any(not isinstance(e.Curve, Part.Line) for e in objs):
        raise BlendError(f"{', '.join(names)}: a virtual vertex needs straight edges")
    apex = _line_meeting_point(objs)
    # the end of each edge next to the virtual vertex, and the face holding all those ends
    near = [min(e.Vertexes, key=lambda v: np.linalg.norm(np.array(v.Point) - apex)) for e in objs]
    consumed = None
    for j, f in enumerate(shape.Faces):
        if all(any(v.isSame(fv) for fv in f.Vertexes) for v in near) and not any(
            any(e.isSame(fe) for fe in f.Edges) for e in objs
        ):
            consumed = f"Face{j + 1}"
    if consumed is None:
        raise BlendError(
            f"{', '.join(names)}: the edges do not end on one common face; no virtual vertex"
        )
    cface = shape.Faces[int(consumed[4:]) - 1]
    reach = max(float(np.linalg.norm(np.array(v.Point) - apex)) for v in cface.Vertexes)
    miss = max(_line_distance(e, apex) for e in objs)
    corner = VirtualCorner(consumed, tuple(names), tuple(apex.tolist()), reach, miss)
    if isinstance(setback, dict):
        raise BlendError("blend_virtual_vertex takes one setback (mm) for the virtual vertex")
    return blend_round_virtual(
        shape,
        names,
        radius,
        [corner],
        setback=None if setback is None else {consumed: float(setback)},
        tolerance=tolerance,
        **options,
    )


def blend_round_virtual(shape, names, radius, corners, *, setback=None, tolerance=1e-4, **options):
    """Blend the edges ``names`` of ``shape``, some of them meeting at corners without a vertex.

    corners : VirtualCorner list (from :func:`find_virtual_corners`), each consumed face's
    blended edges among ``names``. The solid is extended over every consumed face to its virtual
    vertex (:func:`_extended`), the edge names are carried over to the extended solid, and
    ``blend_api.blend`` blends it, with the setback of each virtual corner measured from its
    virtual vertex. The consumed faces disappear into the corners.

    setback : None, a number (mm, every corner, the virtual ones included), or a mapping of
    vertex names of ``shape`` (as for ``blend``), consumed face names ("Face7": the setback at its
    virtual vertex) and "*". Where none is given, a virtual corner's setback is its face's
    distance from the virtual vertex plus ``DEFAULT_SETBACK_FACTOR`` times the largest radius.
    The result's ``report.vertices`` has the real corners under the vertex names of ``shape``,
    the virtual ones under "Virtual1", ... and the list of consumed faces under "virtual".
    Raises BlendError naming the consumed face when its setback does not clear it.
    """
    from freecad_blend.occ.blend_api import blend as blend_edges

    restored = _extended(shape, corners)
    mapped = {}
    for n in names:
        m = _same_edge(restored, shape.Edges[int(n[4:]) - 1])
        if not m:
            raise BlendError(f"{n}: the edge could not be found on the extended solid", place=n)
        mapped[n] = m
    # vertices: the virtual ones by their apex, the others by their point
    virtual_names = {}
    for k, c in enumerate(corners):
        top = FreeCAD.Vector(*c.apex)
        hit = [
            f"Vertex{i + 1}"
            for i, v in enumerate(restored.Vertexes)
            if (v.Point - top).Length < 1e-6 + LINE_MEET_SHARE * c.reach
        ]
        if len(hit) != 1:
            raise BlendError(
                f"{c.face}: the virtual vertex of {', '.join(c.edges)} is not a vertex of the "
                "extended solid",
                place=c.face,
            )
        virtual_names[hit[0]] = (f"Virtual{k + 1}", c)
    back = {}  # vertex of the extended solid -> vertex of ``shape``
    for i, v in enumerate(restored.Vertexes):
        for j, w in enumerate(shape.Vertexes):
            if (v.Point - w.Point).Length < 1e-7:
                back[f"Vertex{i + 1}"] = f"Vertex{j + 1}"
                break
    fwd = {b: a for a, b in back.items()}
    # setbacks in the extended solid's names; every virtual corner's checked against its face
    given = setback if isinstance(setback, dict) else {}
    sb: dict = {}
    if setback is not None and not isinstance(setback, dict):
        sb["*"] = float(setback)
    for key, value in given.items():
        vname, ename = key if isinstance(key, tuple) else (key, None)
        if vname == "*":
            sb["*"] = float(value)
            continue
        if str(vname).startswith("Face"):
            continue
        if vname not in fwd:
            raise BlendError(f"{vname}: a setback is given there, but it is consumed", place=vname)
        new = fwd[vname] if ename is None else (fwd[vname], mapped.get(ename, ename))
        sb[new] = float(value)
    for vname, (_, c) in virtual_names.items():
        r_max = _max_radius(radius, c.edges)
        d = given.get(c.face, sb.get("*")) if isinstance(setback, dict) else setback
        d = c.reach + DEFAULT_SETBACK_FACTOR * r_max if d is None else float(d)
        if d <= c.reach * 1.05:
            raise BlendError(
                f"{c.face}: the setback {d:.4g} mm from the virtual vertex does not clear the "
                f"face it consumes ({c.reach:.4g} mm away); use at least "
                f"{1.05 * c.reach + r_max:.4g} mm",
                place=c.face,
                suggestion=1.05 * c.reach + r_max,
            )
        sb[vname] = d
    if isinstance(radius, dict):
        radius = {mapped[n]: radius[n] for n in names if n in radius}
    result = blend_edges(
        restored,
        [mapped[n] for n in names],
        radius,
        setback=sb or None,
        tolerance=tolerance,
        virtual_vertex=False,
        **options,
    )
    renamed = {}
    for vname, rep in result.report.vertices.items():
        if vname in virtual_names:
            label, c = virtual_names[vname]
            renamed[label] = rep
        else:
            renamed[back.get(vname, vname)] = rep
    info = [
        {
            "apex": list(c.apex),
            "consumed_face": c.face,
            "edges": list(c.edges),
            "vertex": label,
            "reach": c.reach,
            "miss": c.miss,
            "setback": sb[vname],
        }
        for vname, (label, c) in virtual_names.items()
    ]
    renamed["virtual"] = dict(info[0], corners=info)
    result.report.vertices = renamed
    return result
