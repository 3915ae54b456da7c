"""Batch API: ``blend(shape, edges, radius, ...)`` -> BlendResult (issue 3).

Edge blends are built one by one (:mod:`freecad_blend.occ.edge_blend`); where two or more blended
edges meet at a vertex the ends stop at a setback and the corner goes to the vertex blender
(``freecad_blend.occ.vertex_blend.blend_vertex``); then the solid is rebuilt
(:mod:`freecad_blend.occ.assemble`) and every seam is measured with the continuity checker.
"""

from __future__ import annotations

import importlib
import logging
import time
from dataclasses import dataclass, field

import FreeCAD  # noqa: F401  (FreeCAD must be imported before Part)
import Part

from freecad_blend.errors import BlendError
from freecad_blend.kernel.rolling_ball import RadiusLaw
from freecad_blend.occ.assemble import AssemblyInput, assemble
from freecad_blend.occ.edge_blend import EdgeBlend, build_edge_blend, element_name

log = logging.getLogger(__name__)

__all__ = ["BlendResult", "blend"]


@dataclass
class BlendResult:
    """shape: the blended solid. faces: role -> list of Part.Face ("edge_blend", "base",
    "transitional", "center"). report: continuity report of the seams (``.continuity``) plus
    per-blend data (``.blends``: edge name -> dict). blends: the EdgeBlend objects."""

    shape: Part.Shape
    faces: dict
    report: object
    blends: dict = field(default_factory=dict)


@dataclass
class BlendReport:
    continuity: object
    blends: dict
    vertices: dict
    seconds: float

    def max_angle(self, kind="smooth"):
        return self.continuity.max_angle(kind=kind)

    def max_gap(self, kind="smooth"):
        return self.continuity.max_gap(kind=kind)

    def to_dict(self):
        return {
            "continuity": self.continuity.to_dict(),
            "blends": self.blends,
            "vertices": {k: str(v) for k, v in self.vertices.items()},
            "seconds": self.seconds,
        }


def _edge_names(shape, edges):
    names = []
    for e in edges:
        if isinstance(e, str):
            if not e.startswith("Edge") or not e[4:].isdigit():
                raise BlendError(f"{e!r} is not an edge name (expected 'EdgeN')", place=str(e))
            i = int(e[4:])
            if not 1 <= i <= len(shape.Edges):
                raise BlendError(
                    f"{e}: the shape has no such edge (it has {len(shape.Edges)} edges)", place=e
                )
            names.append(e)
        elif isinstance(e, Part.Edge):
            try:
                names.append(element_name(shape, e, "Edge"))
            except BlendError as err:
                raise BlendError("an edge given is not an edge of the shape") from err
        else:
            raise BlendError(f"{e!r} is neither an edge name nor a Part.Edge")
    if len(set(names)) != len(names):
        raise BlendError("an edge is given twice")
    return names


def _radius_law(radius, name):
    spec = radius.get(name) if isinstance(radius, dict) else radius
    if spec is None:
        raise BlendError(f"{name}: no radius given for it", place=name)
    try:
        return RadiusLaw(spec)
    except (ValueError, TypeError) as err:
        raise BlendError(f"{name}: {err}", place=name) from err


def _check_setback_keys(setback, corners):
    """Refuse setbacks that would be ignored: a vertex where no two blended edges meet, or an
    edge that is not blended at that vertex."""
    if not isinstance(setback, dict):
        if setback is not None and float(setback) <= 0:
            raise BlendError(f"setback {setback} mm: a setback must be positive")
        return
    for key, value in setback.items():
        if key == "*":
            if float(value) <= 0:
                raise BlendError(f"default setback {value} mm must be positive")
            continue
        vname, ename = key if isinstance(key, tuple) else (key, None)
        if vname not in corners:
            where = ", ".join(sorted(corners)) or "none"
            raise BlendError(
                f"{vname}: a setback is given there, but no two blended edges meet at it "
                f"(corners of this blend: {where})",
                place=str(vname),
            )
        if ename is not None and ename not in corners[vname]:
            raise BlendError(
                f"{vname}: a setback is given for {ename}, which is not a blended edge there "
                f"(blended edges at {vname}: {', '.join(corners[vname])})",
                place=str(vname),
            )
        if float(value) <= 0:
            raise BlendError(f"{vname}: setback {value} mm must be positive", place=str(vname))


def blend(shape, edges, radius, *, setback=None, tolerance=1e-4, **options):
    """Blend ``edges`` of ``shape`` with rolling-ball blends and return a BlendResult.

    edges: edge names ("Edge3") or Part.Edge objects of ``shape``, or "all" (every sharp edge,
        planned by :func:`freecad_blend.occ.global_blend.plan`).
    radius: a number, or a mapping edge name -> number, (r_start, r_end) or a list of
        (position 0..1, radius).
    setback: None, a number (mm, every corner), or a mapping whose keys are vertex names ("Vertex8":
        every blended edge there) or (vertex name, edge name) pairs (that edge's end there); used
        where blended edges meet; the key "*" gives the distance of every other corner, the vertex
        blender's default applies where none is given. A key that names no corner of this blend
        raises BlendError.
    tolerance: mm, the fit tolerance of the blend surfaces.
    options: ``check`` (default True) runs the continuity checker on the result;
        ``virtual_vertex=True`` blends straight edges that end on one small face (a truncated
        corner, their faces share no vertex) round the virtual vertex where their lines meet,
        consuming that face (:func:`freecad_blend.occ.vertex_blend.blend_virtual_vertex`);
        ``stages`` ("auto", 1 or 2) the centre split of the vertex blends (two centre points and
        a bridge patch for an even number >= 6 of edges under "auto", the seed's multi-stage
        setback; :func:`freecad_blend.occ.vertex_blend.blend_vertex`).
    Raises BlendError naming the edge or vertex and the reason.
    """
    if options.pop("virtual_vertex", False):
        # the seed's corner without a vertex: edges ending on one small face that the corner
        # consumes, blended round the point where their lines meet
        from freecad_blend.occ.vertex_blend import blend_virtual_vertex

        return blend_virtual_vertex(
            shape, list(edges), radius, setback=setback, tolerance=tolerance, **options
        )
    start = time.perf_counter()
    if isinstance(edges, str) and edges == "all":  # whole solid: the global planner picks edges
        from freecad_blend.occ.global_blend import expand_all

        edges, setback = expand_all(shape, radius, setback=setback)
    if shape is None or shape.isNull() or not shape.Solids:
        raise BlendError("the shape to blend is not a solid")
    names = _edge_names(shape, edges)
    laws = {n: _radius_law(radius, n) for n in names}
    # corners: vertices shared by two or more blended edges
    at_vertex = {}
    for n in names:
        e = shape.Edges[int(n[4:]) - 1]
        if e.isClosed():
            continue
        for vx in e.Vertexes:
            at_vertex.setdefault(element_name(shape, vx, "Vertex"), []).append(n)
    corners = {v: es for v, es in at_vertex.items() if len(es) >= 2}
    vertex_module = None
    if corners:
        try:
            vertex_module = importlib.import_module("freecad_blend.occ.vertex_blend")
        except ImportError:
            vname = sorted(corners)[0]
            raise BlendError(
                f"{vname}: blended edges {', '.join(corners[vname])} meet there; vertex blends "
                "need freecad_blend.occ.vertex_blend, which is not available",
                place=vname,
            ) from None
    _check_setback_keys(setback, corners)
    setbacks_by_vertex = {}  # vertex -> the distance for its edges without their own
    setbacks_by_end = {}  # (vertex, edge) -> distance, where the caller gave one
    for vname, es in corners.items():
        if isinstance(setback, dict):
            d = setback.get(vname, setback.get("*"))
            for n in es:
                if (vname, n) in setback:
                    setbacks_by_end[(vname, n)] = float(setback[(vname, n)])
        else:
            d = setback
        if d is None:
            default = getattr(vertex_module, "default_setback", None)
            if default is None:
                d = 1.5 * max(laws[n].max_radius for n in es)
            else:
                d = float(default(shape, vname, {n: laws[n] for n in es}))
        setbacks_by_vertex[vname] = float(d)

    blends: dict[str, EdgeBlend] = {}
    for n in names:
        e = shape.Edges[int(n[4:]) - 1]
        sb = {}
        if not e.isClosed():
            for vx in e.Vertexes:
                vname = element_name(shape, vx, "Vertex")
                if (vname, n) in setbacks_by_end:
                    sb[vname] = setbacks_by_end[(vname, n)]
                elif vname in setbacks_by_vertex:
                    sb[vname] = setbacks_by_vertex[vname]
        blends[n] = build_edge_blend(shape, n, laws[n], tolerance=tolerance, setbacks=sb)

    data = AssemblyInput(removed_edges=set(names))
    for n, b in blends.items():
        data.blend_faces.append(b.face)
        data.new_edges.setdefault(b.face_a, []).append(b.contact_a)
        data.new_edges.setdefault(b.face_b, []).append(b.contact_b)
        for cut in b.cuts:
            data.removed_vertices.add(cut.vertex)
            for edge, point, ext, beyond in (
                (cut.edge_a, cut.point_a, cut.extend_a, cut.beyond_a),
                (cut.edge_b, cut.point_b, cut.extend_b, cut.beyond_b),
            ):
                if ext is None:
                    if not any(q is point for q in data.cuts.get(edge, [])):
                        data.cuts.setdefault(edge, []).append(point)
                else:
                    # the end face grows along the extension of its edge with the face beyond
                    # (a base face here; another end face adds it from its own cut)
                    data.new_edges.setdefault(cut.cap_face, []).append(ext)
                    if beyond in (b.face_a, b.face_b):
                        data.new_edges.setdefault(beyond, []).append(ext)
            data.new_edges.setdefault(cut.cap_face, []).append(cut.arc)
        if b.closed:
            e = shape.Edges[int(n[4:]) - 1]
            data.removed_vertices.add(element_name(shape, e.Vertexes[0], "Vertex"))
    roles = {"edge_blend": [b.face for b in blends.values()], "transitional": [], "center": []}
    vertex_reports = {}
    for vname in sorted(corners):
        ends = [end for n in corners[vname] for end in blends[n].ends if end.vertex == vname]
        try:
            vb = vertex_module.blend_vertex(
                shape, vname, ends, tolerance=tolerance, stages=options.get("stages", "auto")
            )
        except Part.OCCError as exc:  # OCCT's own failures get the place named, like ours
            raise BlendError(
                f"{vname}: the corner of {', '.join(corners[vname])} could not be built "
                f"(OCCT: {exc}); try another setback or radius",
                place=vname,
            ) from exc
        vertex_reports[vname] = vb.report
        data.removed_vertices.add(vname)
        for role in ("transitional", "center"):
            faces = list(vb.faces.get(role, []))
            roles[role].extend(faces)
            data.extra_faces.extend(faces)
        for fname, es in vb.spring_edges.items():
            data.new_edges.setdefault(fname, []).extend(es)

    try:
        solid, rebuilt = assemble(shape, data, tolerance=tolerance)
    except Part.OCCError as exc:
        where = ", ".join(sorted(corners)) or ", ".join(names)
        raise BlendError(
            f"the blended solid could not be rebuilt around {where} (OCCT: {exc})",
            place=(sorted(corners) or names)[0],
        ) from exc
    roles["base"] = [solid_face for solid_face in _base_faces(solid, roles)]
    # faces of the result are new objects after sewing: classify them by geometry
    roles = _classify(solid, roles)
    continuity = None
    if options.get("check", True):
        from freecad_blend.occ.continuity import check_continuity

        continuity = check_continuity(solid)
    report = BlendReport(
        continuity=continuity,
        blends={n: b.info for n, b in blends.items()},
        vertices=vertex_reports,
        seconds=time.perf_counter() - start,
    )
    return BlendResult(shape=solid, faces=roles, report=report, blends=blends)


def _base_faces(solid, roles):
    return []


def _classify(solid, roles):
    """Map every face of ``solid`` to its role by its underlying surface."""
    out = {"edge_blend": [], "base": [], "transitional": [], "center": []}
    sources = []
    for role in ("edge_blend", "transitional", "center"):
        for f in roles.get(role, []):
            sources.append((role, f.Surface))
    for f in solid.Faces:
        role = "base"
        for r, surf in sources:
            if f.Surface.isSame(surf) if hasattr(f.Surface, "isSame") else False:
                role = r
                break
        else:
            for r, src in ((r, s) for r, s in sources):
                if _same_surface(f.Surface, src):
                    role = r
                    break
        out[role].append(f)
    return out


def _same_surface(a, b):
    if type(a) is not type(b) or not isinstance(a, Part.BSplineSurface):
        return False
    if a.NbUPoles != b.NbUPoles or a.NbVPoles != b.NbVPoles:
        return False
    pa, pb = a.getPoles(), b.getPoles()
    return all(
        (pa[i][j] - pb[i][j]).Length < 1e-9
        for i in range(len(pa))
        for j in (0, len(pa[0]) // 2, len(pa[0]) - 1)
    )
