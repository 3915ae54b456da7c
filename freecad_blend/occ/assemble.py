"""Rebuild a solid from trimmed base faces, blend faces and corner faces (no booleans).

Every base face touched by a blend is rebuilt from its own surface and a new boundary: its old
boundary edges, minus the blended edges, with the edges that run into a removed corner split at the
blend's contact points, plus the new pieces (contact curves, end arcs, and the vertex blender's
spring curves). Booleans against the tangent blend surface are avoided on purpose: tangential
intersections are OCCT's worst case. The faces are then sewn (``Shape.sewShape``), made a solid and
fixed. On periodic surfaces the seam edges are dropped and ShapeFix adds them back.

The vertex blender passes ``extra_faces`` (transitional and centre patches) and ``extra_edges``
(base face name -> spring-curve edges closing the face's boundary around a corner hole).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import FreeCAD  # (FreeCAD must be imported before Part)
import numpy as np
import Part

from freecad_blend.errors import BlendError
from freecad_blend.occ.geometry import arr, vec

log = logging.getLogger(__name__)

__all__ = ["AssemblyInput", "assemble", "rebuild_face"]


@dataclass
class AssemblyInput:
    """What to rebuild.

    removed_edges: names of the blended edges (dropped from every face).
    removed_vertices: names of vertices cut away (pieces of edges touching them are dropped).
    cuts: edge name -> list of (3,) points where that edge is split.
    new_edges: face name -> list of Part.Edge added to that face's boundary.
    blend_faces: the edge-blend faces; extra_faces: corner faces from the vertex blender.
    """

    removed_edges: set = field(default_factory=set)
    removed_vertices: set = field(default_factory=set)
    cuts: dict = field(default_factory=dict)
    new_edges: dict = field(default_factory=dict)
    blend_faces: list = field(default_factory=list)
    extra_faces: list = field(default_factory=list)


def _name_index(shape):
    edges = {}
    for i, e in enumerate(shape.Edges):
        edges.setdefault(e.hashCode(), []).append((i, e))
    return edges


def _edge_name(index, e):
    for i, se in index.get(e.hashCode(), ()):
        if se.isSame(e):
            return f"Edge{i + 1}"
    return None


def _split_edge(edge, points, removed_vertex_points, tol):
    """Pieces of ``edge`` between the cut points, without those touching a removed vertex."""
    curve = edge.Curve
    t0, t1 = edge.FirstParameter, edge.LastParameter
    params = sorted(float(edge.Curve.parameter(vec(p))) for p in points)
    # a periodic curve (circle, ellipse) returns parameters in its base period, which an edge
    # across the origin (e.g. [6.02, 6.54] on a circle) does not contain: bring them into
    # [t0, t0 + period) (measured: the cut of a sphere-plane arc at a blend's end was dropped and
    # the end face's new boundary did not close)
    period = t1 - t0 if edge.isClosed() else None
    if period is None and curve.isPeriodic():
        period = float(curve.period())
    if period is not None:
        params = sorted(t0 + ((t - t0) % period) for t in params)
    params = [t for t in params if t0 + 1e-12 < t < t1 - 1e-12]
    knots = [t0] + params + [t1]
    # the cut points come from the blends' contact curves, which lie within the blend fit's
    # tolerance of the face, so off this edge's curve by up to that much (measured: 1.4e-7 mm on
    # a cone's bottom circle, above the 1e-7 vertex tolerance, so the end face's boundary did
    # not close): the pieces carry that distance as their tolerance
    off = max(
        (
            float(np.linalg.norm(arr(curve.value(curve.parameter(vec(p)))) - np.asarray(p)))
            for p in points
        ),
        default=0.0,
    )
    pieces = []
    for a, b in zip(knots[:-1], knots[1:], strict=True):
        if b - a <= 1e-12:
            continue
        ends = (arr(curve.value(a)), arr(curve.value(b)))
        if any(np.linalg.norm(end - vp) < tol for end in ends for vp in removed_vertex_points):
            continue
        piece = Part.Edge(curve, a, b)
        # the piece keeps the input edge's tolerance: its curve may lie off the faces (and the
        # cut points off the curve) by up to that much (an offset shape's edges carry 1e-3 mm)
        if max(edge.Tolerance, 2.0 * off) > piece.Tolerance:
            piece.fixTolerance(max(edge.Tolerance, 2.0 * off))
        pieces.append(piece)
    return pieces


def _chains(edges):
    """Edges (any order and orientation) grouped into connected chains, each in order.

    Unlike ``Part.sortEdges`` (which rebuilds reversed edges and so drops their tolerance) the
    edges are the given objects; ends are matched within the edges' own tolerances.
    """
    ends = []
    for e in edges:
        vs = e.Vertexes
        ends.append((arr(vs[0].Point), arr(vs[-1].Point), max(v.Tolerance for v in vs)))
    left = list(range(len(edges)))
    groups = []
    while left:
        first = left.pop(0)
        chain = [first]
        head, tail = ends[first][0], ends[first][1]
        closed = len(edges[first].Vertexes) == 1 or np.linalg.norm(head - tail) <= ends[first][2]
        while left and not closed:
            found = None
            for i in left:
                a, b, t = ends[i]
                tol = 2.0 * max(t, ends[chain[-1]][2]) + 1e-9
                if np.linalg.norm(a - tail) <= tol:
                    found, nxt = i, b
                    break
                if np.linalg.norm(b - tail) <= tol:
                    found, nxt = i, a
                    break
            if found is None:
                break
            left.remove(found)
            chain.append(found)
            tail = nxt
            closed = np.linalg.norm(tail - head) <= 2.0 * max(ends[first][2], ends[found][2]) + 1e-9
        groups.append([edges[i] for i in chain])
    return groups


def _is_seam(face, edge):
    """True for a periodic face's seam: ``isSeam`` also answers True for a boundary edge that
    merely lies on the parametric seam of a face spanning less than the period (the top line of
    a quarter cylinder at u = 2 pi, measured on the two-cylinder corner: dropping it left the
    cylinder's new boundary open), so the face must also span the whole period there."""
    if not edge.isSeam(face):
        return False
    surf = face.Surface
    u0, u1, v0, v1 = face.ParameterRange
    full_u = surf.isUPeriodic() and abs((u1 - u0) - surf.UPeriod()) < 1e-9
    full_v = surf.isVPeriodic() and abs((v1 - v0) - surf.VPeriod()) < 1e-9
    return bool(full_u or full_v)


def rebuild_face(face, edges, *, tol=1e-7, wires=()):
    """A face on ``face.Surface`` bounded by ``edges`` (any order, one or more loops) and the
    ready ``wires`` (kept unchanged, e.g. an untouched outer loop with its seam).

    The outer loop is the largest; the others are holes. Orientations are tried in turn; the
    first valid face whose area is within a quarter of the original's is taken, else the valid
    one closest to it (a blend moves a face's boundary by about one radius: a convex blend
    shrinks a face, a concave one can grow an end face).
    """
    groups = _chains(edges)
    new_wires = []
    for g in groups:
        w = Part.Wire(g)
        if not w.isClosed():
            ends = [arr(v.Point) for v in w.Vertexes]
            raise BlendError(
                f"the new boundary of a face does not close (open chain of {len(g)} edges, "
                f"ends {np.round(ends[0], 4).tolist()} .. {np.round(ends[-1], 4).tolist()})"
            )
        new_wires.append(w)
    all_wires = [(w, False) for w in new_wires] + [(w, True) for w in wires]
    all_wires.sort(key=lambda x: -x[0].BoundBox.DiagonalLength)
    (outer, outer_kept), holes = all_wires[0], all_wires[1:]
    orig_area = face.Area
    planar = isinstance(face.Surface, Part.Plane)
    turned = None
    if isinstance(face.Surface, Part.Sphere) and not wires:
        turned = _sphere_away_from_poles(face.Surface, edges)
    best = None
    for rev_outer in (False, True) if not outer_kept else (False,):
        for rev_holes in (False, True):
            try:
                w0 = outer.reversed() if rev_outer else outer
                # a fresh surface for every try (measured: reusing one surface object across
                # the tries made a torus face its complement)
                f = Part.Face(face.Surface if turned is None else turned.copy(), w0)
                if holes:
                    f.cutHoles([h.reversed() if rev_holes and not kept else h for h, kept in holes])
                # on a plane OCCT computes the pcurves itself; elsewhere ShapeFix projects them
                # (and adds the seam of a periodic face): the costly step, done only if needed
                valid = planar and f.isValid()
                if not valid:
                    f.fix(tol, tol, tol)
                    if len(f.Faces) != 1:
                        continue
                    f = f.Faces[0]
                    valid = f.isValid()
            except Part.OCCError:
                continue
            area = f.Area
            if valid and area > 0.0:
                score = abs(area - orig_area)
                if best is None or score < best[0]:
                    best = (score, f)
                if score <= 0.25 * orig_area:
                    break
            if not holes:
                break
        if best is not None and best[0] <= 0.25 * orig_area:
            break
    if best is None:
        raise BlendError("a trimmed base face could not be rebuilt from its new boundary")
    f = best[1]
    # keep the original outward orientation (compared at one point of the new face: its surface
    # may be parametrised differently, see _sphere_away_from_poles)
    u0, u1, v0, v1 = f.ParameterRange
    uu, vv = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
    n_new = arr(f.normalAt(uu, vv))
    n_old = arr(face.normalAt(*face.Surface.parameter(f.valueAt(uu, vv))))
    if float(np.dot(n_new, n_old)) < 0:
        f.reverse()
    return f


POLE_ANGLE = 20.0
"""A sphere face's new boundary passing closer than this (degrees) to a pole of its surface, with
no pole edge left in it, is rebuilt on the same sphere parametrised with its poles elsewhere."""


def _sphere_away_from_poles(sphere, edges):
    """None, or the same sphere with its axis turned so that the new boundary ``edges`` stay
    away from its poles and its seam, when they pass near a pole that is no longer a boundary.

    ShapeFix projects the pcurves of the new edges on the sphere's (u, v); near a pole u turns fast
    along a curve and its approximation misses (measured on the sphere octant, whose meridian blend
    runs into the pole: the contact curve passes 6.4 deg from it and its pcurve was 2.6e-3 mm off
    the 3D curve, so ``check(True)`` failed and the checker measured a 5.2e-4 mm gap on that seam).
    The new axis is perpendicular to the boundary's mean direction ``c`` (the one, every 5 deg,
    whose poles are farthest from the boundary) and the seam is the meridian opposite ``c``. None
    (the sphere is kept) where the boundary runs through a pole (a pole edge), is not within one
    hemisphere, or would come no farther from the new poles.
    """
    if any(e.Degenerated for e in edges):
        return None
    centre = arr(sphere.Center)
    axis = arr(sphere.Axis)
    dirs = []
    for e in edges:
        pts = np.array([arr(p) for p in e.discretize(48)]) - centre
        dirs.append(pts / np.linalg.norm(pts, axis=1)[:, None])
    dirs = np.concatenate(dirs)
    old_reach = float(np.abs(dirs @ axis).max())
    if old_reach < np.cos(np.radians(POLE_ANGLE)):
        return None
    c = dirs.mean(axis=0)
    c /= np.linalg.norm(c)
    if float((dirs @ c).min()) <= 0.05:
        return None
    e1 = np.cross(c, axis if abs(float(c @ axis)) < 0.9 else np.array([1.0, 0.0, 0.0]))
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(c, e1)
    angles = np.radians(np.arange(0.0, 180.0, 5.0))
    axes = np.cos(angles)[:, None] * e1 + np.sin(angles)[:, None] * e2
    reach = np.abs(dirs @ axes.T).max(axis=0)
    k = int(np.argmin(reach))
    if reach[k] >= old_reach:
        return None
    z_new = axes[k]
    x_new = -c
    x_old = arr(sphere.value(0.0, 0.0)) - centre
    x_old /= np.linalg.norm(x_old)
    frame_old = np.column_stack([x_old, np.cross(axis, x_old), axis])
    frame_new = np.column_stack([x_new, np.cross(z_new, x_new), z_new])
    rot = frame_new @ frame_old.T
    shift = centre - rot @ centre
    m = np.eye(4)
    m[:3, :3] = rot
    m[:3, 3] = shift
    turned = sphere.copy()
    turned.transform(FreeCAD.Matrix(*(float(x) for x in m.ravel())))
    log.debug(
        "sphere face rebuilt with its axis turned: boundary %.1f deg from a pole, now %.1f deg",
        np.degrees(np.arccos(min(1.0, old_reach))),
        np.degrees(np.arccos(min(1.0, float(reach[k])))),
    )
    return turned


def _without_isolated_poles(edges, tol):
    """Drop degenerated edges (a sphere's or cone's pole) that no other edge of the new boundary
    reaches: a blend whose edge ran into the pole has consumed it (measured on a sphere octant:
    the isolated pole edge made the rebuilt face the sphere's complement, 4533 mm^2 for 628)."""
    ends = [arr(v.Point) for e in edges if not e.Degenerated for v in e.Vertexes]
    out = []
    for e in edges:
        if e.Degenerated:
            point = arr(e.Vertexes[0].Point)
            if not any(np.linalg.norm(point - q) <= tol for q in ends):
                continue
        out.append(e)
    return out


def assemble(shape, data: AssemblyInput, *, tolerance=1e-4):
    """The blended solid. Returns (solid, {face name: rebuilt face}) and raises BlendError if the
    result is not one valid closed solid."""
    index = _name_index(shape)
    removed_pts = []
    for vname in data.removed_vertices:
        removed_pts.append(arr(shape.Vertexes[int(vname[6:]) - 1].Point))
    vtol = 1e-6 * max(1.0, shape.BoundBox.DiagonalLength)
    affected = set(data.new_edges)
    for ename in data.removed_edges:
        e = shape.Edges[int(ename[4:]) - 1]
        for f in shape.ancestorsOfType(e, Part.Face):
            for j, g in enumerate(shape.Faces):
                if g.isSame(f):
                    affected.add(f"Face{j + 1}")
    for ename in data.cuts:
        e = shape.Edges[int(ename[4:]) - 1]
        for f in shape.ancestorsOfType(e, Part.Face):
            for j, g in enumerate(shape.Faces):
                if g.isSame(f):
                    affected.add(f"Face{j + 1}")
    split_cache = {}
    rebuilt = {}
    faces = []
    for j, face in enumerate(shape.Faces):
        fname = f"Face{j + 1}"
        if fname not in affected:
            faces.append(face)
            continue
        periodic = face.Surface.isUPeriodic() or face.Surface.isVPeriodic()
        edges = []
        kept = []
        face_edges = []
        for w in face.Wires:
            if _untouched(w, index, data, removed_pts, vtol):
                kept.append(w)
            else:
                face_edges.extend(w.Edges)
        for e in face_edges:
            ename = _edge_name(index, e)
            if ename in data.removed_edges:
                continue
            if periodic and _is_seam(face, e):
                continue
            if ename in data.cuts:
                if ename not in split_cache:
                    split_cache[ename] = _split_edge(
                        shape.Edges[int(ename[4:]) - 1], data.cuts[ename], removed_pts, vtol
                    )
                edges.extend(split_cache[ename])
            else:
                edges.append(e)
        edges.extend(data.new_edges.get(fname, []))
        edges = _without_isolated_poles(edges, vtol)
        try:
            new = rebuild_face(face, edges, wires=kept)
        except BlendError as err:
            raise BlendError(f"{fname}: {err}", place=fname) from err
        rebuilt[fname] = new
        faces.append(new)
    faces.extend(data.blend_faces)
    faces.extend(data.extra_faces)
    comp = Part.Compound(faces)
    comp.sewShape()
    shells = comp.Shells
    if len(shells) != 1:
        raise BlendError(f"sewing gave {len(shells)} shells instead of one")
    shell = shells[0]
    if not shell.isClosed():
        free = _free_edge_count(shell)
        raise BlendError(f"the sewn shell is open ({free} free edges)")
    solid = _closed_solid(Part.Solid(shell), tolerance)
    if not solid.isValid():
        # one ShapeFix pass where the sewn solid is not valid as it stands
        solid.fix(tolerance * 0.1, 1e-7, tolerance)
        solid = _closed_solid(solid, tolerance)
        if not solid.isValid():
            raise BlendError("the blended solid is not valid")
    return solid, rebuilt


def _closed_solid(solid, tolerance):
    """One solid, outward, with its edges at the fit tolerance at least."""
    # a point beyond the bounding box classifies as inside only if the solid is inside out
    # (cheaper than the sign of the volume integral)
    bb = solid.BoundBox
    far = FreeCAD.Vector(bb.XMax + 1.0, bb.YMax + 1.0, bb.ZMax + 1.0) + bb.DiagonalLength * (
        FreeCAD.Vector(1.0, 0.7, 0.3)
    )
    if solid.isInside(far, 1e-7, True):
        solid.reverse()
    if len(solid.Solids) != 1:
        raise BlendError(f"the result has {len(solid.Solids)} solids instead of one")
    solid = solid.Solids[0]
    # ShapeFix computes the pcurves of the contact edges on the base faces by projection; the
    # contact curves are within the fit tolerance (0.2 * tolerance) of the base surfaces, so the
    # edges carry that tolerance (without it the BOP check reports InvalidCurveOnSurface)
    edge_tol = max(
        0.2 * tolerance, max(e.Tolerance for e in solid.Edges), _pcurve_gap(solid, tolerance)
    )
    solid.fixTolerance(edge_tol, Part.Edge)
    solid.fixTolerance(edge_tol, Part.Vertex)
    return solid


def _pcurve_gap(solid, tolerance, samples=64):
    """The largest distance, below ``tolerance``, between an edge of an analytic curved face
    (sphere, cone, cylinder, torus) and that face's surface along the edge's pcurve, at the same
    parameter (what the BOP check measures against the edge's tolerance).

    ShapeFix approximates those pcurves by a cubic through about 25 projected points: measured on
    the sphere octant at setback 4 mm, 3.3e-5 and 4.7e-5 mm on the two contact curves, above their
    2.3e-5 mm tolerance (``check(True)`` failed). Planes and the B-spline faces' own boundaries
    have exact pcurves and are skipped; a larger gap is left for the check to report.
    """
    worst = 0.0
    for face in solid.Faces:
        surf = face.Surface
        if isinstance(surf, (Part.Plane, Part.BSplineSurface)):
            continue
        for edge in face.Edges:
            if edge.Degenerated:
                continue
            c2d, a, b = face.curveOnSurface(edge)
            gap = 0.0
            for t in np.linspace(a, b, samples):
                uv = c2d.value(float(t))
                gap = max(gap, (surf.value(uv.x, uv.y) - edge.valueAt(float(t))).Length)
            if gap < tolerance:
                worst = max(worst, 1.1 * gap)
    return worst


def _untouched(wire, index, data, removed_pts, vtol):
    """True if no edge of ``wire`` is blended or cut and none of its vertices is removed: the
    wire is kept as it is (with its seam edges, on a periodic face)."""
    for e in wire.Edges:
        name = _edge_name(index, e)
        if name in data.removed_edges or name in data.cuts:
            return False
    for v in wire.Vertexes:
        p = arr(v.Point)
        if any(float(np.linalg.norm(p - q)) < vtol for q in removed_pts):
            return False
    return True


def _free_edge_count(shell):
    count = {}
    for f in shell.Faces:
        for e in f.Edges:
            key = e.hashCode()
            count[key] = count.get(key, 0) + 1
    return sum(1 for c in count.values() if c == 1)
