"""Setback vertex blends on Part shapes: the corner where blended edges meet, as B-spline faces.

``blend_api.blend`` calls :func:`blend_vertex` for every vertex shared by two or more blended edges,
with the ends of those edge blends stopped at the setback (``edge_blend.BlendEnd``). This module
orders the ends around the vertex, wraps the base faces as projectors, runs the kernel construction
(``kernel.setback.build_corner``) and turns its patches into ``Part.Face`` objects: n transitional
faces (each with its IB edge split at x_i), the centre faces (n, or n + 1 with the bridge patch of
a two-stage split: every face of ``corner.center``), and per base face the two halves of its
spring curve, which close that face's new boundary around the corner hole (``assemble`` sews
everything into one solid).

Default setback (the issue leaves it open): ``DEFAULT_SETBACK_FACTOR`` (1.5) times the largest
radius at the vertex. The construction needs the setback to exceed the distance of the contact
curves from their edge (about the radius at a right-angled corner); 1.5 r leaves the transitional
surfaces a comfortable width without making the corner much larger than a rolling-ball corner.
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
from freecad_blend.kernel.setback_analytic import plane_projector
from freecad_blend.occ.convert import to_part_curve, to_part_surface

log = logging.getLogger(__name__)

__all__ = ["DEFAULT_SETBACK_FACTOR", "VertexBlend", "blend_vertex", "default_setback"]

#: default setback = this factor times the largest radius of the edge blends at the vertex
DEFAULT_SETBACK_FACTOR = 1.5
#: smallest practical setback = this factor times the largest contact-curve offset from its edge
MINIMUM_SETBACK_FACTOR = 1.1
#: a corner whose sampled seams miss these (deg) is refused rather than returned
MAX_INNER_ANGLE = 0.1
MAX_BASE_ANGLE = 1.0
INNER_SEAMS = (
    "edge-transitional",
    "transitional-transitional",
    "transitional-centre",
    "centre-centre",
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


def default_setback(shape, vertex_name: str, laws: dict) -> float:
    """The setback used at ``vertex_name`` when the user gives none (mm)."""
    return DEFAULT_SETBACK_FACTOR * max(float(law.max_radius) for law in laws.values())


def _face(shape, name: str):
    try:
        return shape.Faces[int(name[4:]) - 1]
    except (ValueError, IndexError):
        raise BlendError(f"{name}: no such face in the shape", place=name) from None


def _projector(face):
    """Closest point and unit normal on the (untrimmed) surface of ``face``."""
    surf = face.Surface
    if isinstance(surf, Part.Plane):
        n = surf.Axis
        return plane_projector(np.array(surf.Position), np.array([n.x, n.y, n.z]))

    def project(points):
        points = np.atleast_2d(np.asarray(points, dtype=float))
        closest = np.zeros_like(points)
        normals = np.zeros_like(points)
        for k, p in enumerate(points):
            u, v = surf.parameter(FreeCAD.Vector(*p))
            q = surf.value(u, v)
            nn = surf.normal(u, v)
            closest[k] = (q.x, q.y, q.z)
            normals[k] = (nn.x, nn.y, nn.z)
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
    for candidate in [corner] + list(corner.alternatives):
        measured = measure_corner(candidate, corner_ends, corner_faces)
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
        except BlendError:
            # another solve of the same corner (degree, pass) may build; the best is tried first
            log.debug("%s: a transitional face of one solve is invalid; next solve", vertex_name)
            continue
        built = candidate
        break
    if built is None:
        mixed = len({bool(e.convex) for e in ordered}) > 1
        if refused and min(refused)[0] == float("inf"):
            raise BlendError(
                f"{vertex_name}: every solve of the corner gave a patch that folds over or "
                "leaves the corner; a larger setback may help",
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
    center = [Part.Face(to_part_surface(s)) for s in corner.center]
    spring_edges: dict = {}
    for name, spring in zip(face_names, corner.springs, strict=True):
        curve = to_part_curve(spring.curve)
        spring_edges.setdefault(name, []).extend([curve.toShape(0.0, 0.5), curve.toShape(0.5, 1.0)])
    report = dict(corner.report)
    report["vertex"] = vertex_name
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
    from freecad_blend.occ.blend_api import blend as blend_edges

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
            consumed = (f"Face{j + 1}", f)
    if consumed is None:
        raise BlendError(
            f"{', '.join(names)}: the edges do not end on one common face; no virtual vertex"
        )
    cname, cface = consumed
    reach = max(float(np.linalg.norm(np.array(v.Point) - apex)) for v in cface.Vertexes)
    r_max = max(
        (max(r) if isinstance(r, tuple | list) else float(r))
        for r in (radius.values() if isinstance(radius, dict) else [radius])
    )
    if setback is None:
        setback = reach + DEFAULT_SETBACK_FACTOR * r_max
    if setback <= reach * 1.05:
        raise BlendError(
            f"{cname}: the setback {setback:.4g} mm from the virtual vertex does not clear the "
            f"face it consumes ({reach:.4g} mm away); use at least {1.05 * reach + r_max:.4g} mm",
            place=cname,
            suggestion=1.05 * reach + r_max,
        )
    # extend the base faces to the virtual vertex: fill the truncated corner with the pyramid
    # over the consumed face and fuse it back (planar faces meet the virtual vertex exactly)
    ring = [FreeCAD.Vector(*np.array(v.Point)) for v in cface.OuterWire.OrderedVertexes]
    top = FreeCAD.Vector(*apex)
    sides = [
        Part.Face(Part.makePolygon([ring[k], ring[(k + 1) % len(ring)], top, ring[k]]))
        for k in range(len(ring))
    ]
    filler = Part.Solid(Part.Shell(sides + [Part.Face(Part.makePolygon(ring + [ring[0]]))]))
    restored = shape.fuse(filler).removeSplitter()
    if len(restored.Solids) != 1:
        raise BlendError(f"{cname}: the base faces could not be extended to the virtual vertex")
    restored = restored.Solids[0]
    mapped = []
    for e in objs:
        mid = e.valueAt(0.5 * (e.FirstParameter + e.LastParameter))
        hit = [
            f"Edge{i + 1}"
            for i, g in enumerate(restored.Edges)
            if g.distToShape(Part.Vertex(mid))[0] < 1e-7 and isinstance(g.Curve, Part.Line)
        ]
        if len(hit) != 1:
            raise BlendError(f"{', '.join(names)}: the extended edges could not be matched")
        mapped.append(hit[0])
    if isinstance(radius, dict):
        radius = {m: radius[n] for m, n in zip(mapped, names, strict=True)}
    result = blend_edges(restored, mapped, radius, setback=setback, tolerance=tolerance, **options)
    result.report.vertices["virtual"] = {"apex": apex.tolist(), "consumed_face": cname}
    return result
