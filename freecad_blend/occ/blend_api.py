"""Batch API: ``blend(shape, edges, radius, ...)`` -> BlendResult (issue 3).

Edge blends are built one by one (:mod:`freecad_blend.occ.edge_blend`); where two or more blended
edges meet at a vertex the ends stop at a setback and the corner goes to the vertex blender
(``freecad_blend.occ.vertex_blend.blend_vertex``); then the solid is rebuilt
(:mod:`freecad_blend.occ.assemble`) and every seam is measured with the continuity checker.
"""

from __future__ import annotations

import importlib
import logging
import re
import time
from dataclasses import dataclass, field

import FreeCAD  # noqa: F401  (FreeCAD must be imported before Part)
import numpy as np
import Part

from freecad_blend.errors import BlendError
from freecad_blend.kernel.rolling_ball import RadiusLaw
from freecad_blend.occ.assemble import AssemblyInput, assemble
from freecad_blend.occ.edge_blend import (
    EdgeBlend,
    build_edge_blend,
    chain_continuations,
    element_name,
    tangent_joint,
    tangent_pairs,
)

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
    #: vertex name -> the setback used there (mm; given, or the default after its search)
    setbacks: dict = field(default_factory=dict)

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
            "setbacks": dict(self.setbacks),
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


#: the keyword options of :func:`blend` (see its docstring)
OPTIONS = ("check", "propagate", "stages", "virtual_vertex")


def blend(shape, edges, radius, *, setback=None, tolerance=1e-4, **options):
    """Blend ``edges`` of ``shape`` with rolling-ball blends and return a BlendResult.

    edges: edge names ("Edge3") or Part.Edge objects of ``shape``, or "all" (every sharp edge,
        planned by :func:`freecad_blend.occ.global_blend.plan`, which may leave out the edges of a
        small face it consumes in a corner without a vertex).
    radius: a number, or a mapping edge name -> number, (r_start, r_end) or a list of
        (position 0..1, radius).
    setback: None, a number (mm, every corner), or a mapping whose keys are vertex names ("Vertex8":
        every blended edge there) or (vertex name, edge name) pairs (that edge's end there); used
        where blended edges meet; the key "*" gives the distance of every other corner, the vertex
        blender's default applies where none is given. A key that names no corner of this blend
        raises BlendError.
    tolerance: mm, the fit tolerance of the blend surfaces.
    options: ``check`` (default True) runs the continuity checker on the result;
        ``propagate`` (default True): like Part Fillet, an edge given with a constant radius
        takes along the sharp edges that continue it tangentially (a tangent chain: a slot's
        rim, a filleted outline), each blend ending at the tangent vertex's normal plane
        (:func:`freecad_blend.occ.edge_blend.tangent_joint`); their info has "propagated_from";
        ``virtual_vertex``: None (default) finds corners without a vertex by itself: straight
        blended edges that end on one small unblended face (a truncated corner: their faces share
        no vertex) and whose lines meet in a point are blended round that virtual vertex, the face
        consumed (:func:`freecad_blend.occ.vertex_blend.find_virtual_corners`,
        :func:`~freecad_blend.occ.vertex_blend.blend_round_virtual`); the result's
        ``report.vertices["virtual"]`` names the consumed face(s) and the virtual vertex. True
        forces it where none is found (all the edges round one virtual vertex, or BlendError
        naming the edges or the face and why not); False never looks for one.
        ``stages`` ("auto", 1 or 2) the centre split of the vertex blends (two centre points and
        a bridge patch for an even number >= 6 of edges under "auto", the seed's multi-stage
        setback; :func:`freecad_blend.occ.vertex_blend.blend_vertex`).
    Raises BlendError naming the edge or vertex and the reason.
    """
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise BlendError(
            f"blend: unknown option {', '.join(unknown)}; the options are {', '.join(OPTIONS)}"
        )
    stages = options.get("stages", "auto")
    if stages != "auto" and (isinstance(stages, bool) or stages not in (1, 2)):
        # checked here, before any blend is built (in the corner it would be retried as a
        # failed corner at every setback of the default's search)
        raise BlendError(f'blend: stages must be "auto", 1 or 2, got {stages!r}')
    virtual = options.pop("virtual_vertex", None)
    if isinstance(edges, str) and edges == "all":  # whole solid: the global planner picks edges
        from freecad_blend.occ.global_blend import expand_all

        edges, setback = expand_all(shape, radius, setback=setback)
    if virtual is not False:
        # the seed's corner without a vertex: edges ending on one small face that the corner
        # consumes, blended round the point where their lines meet
        found = _virtual_corners(shape, edges, radius)
        if virtual and not found:
            # forced: all the edges round one virtual vertex, or the reason why not
            from freecad_blend.occ.vertex_blend import blend_virtual_vertex

            return blend_virtual_vertex(
                shape,
                _edge_names(shape, edges),
                radius,
                setback=setback,
                tolerance=tolerance,
                **options,
            )
        if found:
            from freecad_blend.occ.vertex_blend import blend_round_virtual

            names = _edge_names(shape, edges)
            log.info(
                "corners without a vertex: %s",
                ", ".join(f"{c.face} ({', '.join(c.edges)})" for c in found),
            )
            return blend_round_virtual(
                shape, names, radius, found, setback=setback, tolerance=tolerance, **options
            )
    start = time.perf_counter()
    if shape is None or shape.isNull() or not shape.Solids:
        raise BlendError("the shape to blend is not a solid")
    names = _edge_names(shape, edges)
    laws = {n: _radius_law(radius, n) for n in names}
    # tangent chains: like Part Fillet, a blend runs on along the sharp edges that continue a
    # given edge tangentially, with that edge's (constant) radius
    propagated = {}
    if options.pop("propagate", True):
        constant = [n for n in names if laws[n].is_constant]
        propagated = chain_continuations(shape, constant)
        for m, src in propagated.items():
            while src in propagated:
                src = propagated[src]
            propagated[m] = src
            laws[m] = laws[src]
        names = names + sorted(propagated, key=lambda m: int(m[4:]))
    for m, src in chain_continuations(shape, names).items():
        # a blend cannot end where its edge runs on tangentially into a sharp edge left out
        e, other = shape.Edges[int(src[4:]) - 1], shape.Edges[int(m[4:]) - 1]
        vx = next(v for v in e.Vertexes if any(v.isSame(w) for w in other.Vertexes))
        vname = element_name(shape, vx, "Vertex")
        raise BlendError(
            f"{vname}: {src} continues tangentially into {m}, which is not blended; a blend "
            "cannot end at a tangent vertex: blend the whole chain (give "
            f"{m} too, or a constant radius with propagate=True)",
            place=vname,
        )
    # corners: vertices shared by two or more blended edges
    at_vertex = {}
    for n in names:
        e = shape.Edges[int(n[4:]) - 1]
        if e.isClosed():
            continue
        for vx in e.Vertexes:
            at_vertex.setdefault(element_name(shape, vx, "Vertex"), []).append(n)
    # tangent joints: two blended edges continuing each other through a vertex where the faces
    # on each side are G1: the blends meet there at a common section, no corner
    joints = {}
    for vname, pairs in tangent_pairs(shape, names).items():
        if len(at_vertex[vname]) != 2:
            raise BlendError(
                f"{vname}: the blends of {' and '.join(pairs[0])} continue each other "
                f"tangentially there, and {len(at_vertex[vname]) - 2} more blended edges meet "
                "at it; a tangent chain and another blended edge at one vertex are not supported",
                place=vname,
            )
        joints[vname] = tangent_joint(shape, vname, *pairs[0], blended=set(names))
        _check_joint_radius(shape, vname, joints[vname].edges, laws)
    corners = {v: es for v, es in at_vertex.items() if len(es) >= 2 and v not in joints}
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
    defaulted = set()  # corners whose setback nobody gave: the default, grown while it misses
    for vname, es in corners.items():
        if isinstance(setback, dict):
            d = setback.get(vname, setback.get("*"))
            for n in es:
                if (vname, n) in setback:
                    setbacks_by_end[(vname, n)] = float(setback[(vname, n)])
        else:
            d = setback
        if d is None:
            d = float(vertex_module.default_setback(shape, vname, {n: laws[n] for n in es}))
            if not any((vname, n) in setbacks_by_end for n in es):
                defaulted.add(vname)
        setbacks_by_vertex[vname] = float(d)

    def edge_blend_of(n):
        e = shape.Edges[int(n[4:]) - 1]
        sb = {}
        if not e.isClosed():
            for vx in e.Vertexes:
                vname = element_name(shape, vx, "Vertex")
                if (vname, n) in setbacks_by_end:
                    sb[vname] = setbacks_by_end[(vname, n)]
                elif vname in setbacks_by_vertex:
                    sb[vname] = setbacks_by_vertex[vname]
        jn = {}
        if not e.isClosed():
            for vx in e.Vertexes:
                vname = element_name(shape, vx, "Vertex")
                if vname in joints:
                    jn[vname] = joints[vname]
        return build_edge_blend(shape, n, laws[n], tolerance=tolerance, setbacks=sb, joints=jn)

    blends: dict[str, EdgeBlend] = {n: edge_blend_of(n) for n in names}
    for vname, joint in joints.items():
        _check_joint_sections(vname, [blends[n] for n in joint.edges], tolerance)

    def build_corners(reuse=None):
        return _corners(
            shape,
            corners,
            blends,
            setbacks_by_vertex,
            defaulted,
            edge_blend_of,
            vertex_module,
            tolerance,
            options.get("stages", "auto"),
            reuse=reuse,
        )

    vertex_blends, tries = build_corners()

    while True:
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
            for vname, ename, point in b.joint_cuts:
                data.removed_vertices.add(vname)
                known = data.cuts.setdefault(ename, [])
                if not any(float(np.linalg.norm(q - point)) <= 1e-9 for q in known):
                    known.append(point)
            for vname in b.joint_sections:
                data.removed_vertices.add(vname)
            if b.closed:
                e = shape.Edges[int(n[4:]) - 1]
                data.removed_vertices.add(element_name(shape, e.Vertexes[0], "Vertex"))
        roles = {"edge_blend": [b.face for b in blends.values()], "transitional": [], "center": []}
        vertex_reports = {}
        for vname in sorted(corners):
            vb = vertex_blends[vname]
            vb.report["setback"] = setbacks_by_vertex[vname]
            vb.report["setback_source"] = "default" if vname in defaulted else "given"
            vb.report["setback_tries"] = tries[vname]
            vertex_reports[vname] = vb.report
            data.removed_vertices.add(vname)
            for role in ("transitional", "center"):
                faces = list(vb.faces.get(role, []))
                roles[role].extend(faces)
                data.extra_faces.extend(faces)
            for fname, es in vb.spring_edges.items():
                data.new_edges.setdefault(fname, []).extend(es)

        try:
            try:
                solid, rebuilt = assemble(shape, data, tolerance=tolerance)
            except Part.OCCError as exc:
                where = ", ".join(sorted(corners)) or ", ".join(names)
                raise BlendError(
                    f"the blended solid could not be rebuilt around {where} (OCCT: {exc})",
                    place=(sorted(corners) or names)[0],
                ) from exc
            _check_mixed_corners(solid, corners, blends, defaulted)
            break
        except BlendError as err:
            # a default setback whose corner built but whose solid does not (patches that fold
            # into each other or leave the sewn shell open, seen on mixed-convexity stars):
            # those corners' setbacks grow as in _corners, and the corners are built again
            grown = _grow_defaulted(
                shape, corners, blends, setbacks_by_vertex, defaulted, vertex_module, tries, err
            )
            if not grown:
                raise
            # only the grown corners and their neighbours along the rebuilt edge blends are
            # built again; every other corner keeps the vertex blend it has
            affected = set(grown)
            for vname in grown:
                for n in corners[vname]:
                    blends[n] = edge_blend_of(n)
                    affected.update(end.vertex for end in blends[n].ends)
            reuse = {v: vb for v, vb in vertex_blends.items() if v not in affected}
            earlier = tries
            vertex_blends, tries = build_corners(reuse)
            for vname, listed in earlier.items():
                tries[vname] = listed + [t for t in tries[vname] if t not in listed]
    roles["base"] = [solid_face for solid_face in _base_faces(solid, roles)]
    # faces of the result are new objects after sewing: classify them by geometry
    roles = _classify(solid, roles)
    continuity = None
    if options.get("check", True):
        from freecad_blend.occ.continuity import check_continuity

        continuity = check_continuity(solid)
    for m, src in propagated.items():
        blends[m].info["propagated_from"] = src
    report = BlendReport(
        continuity=continuity,
        blends={n: b.info for n, b in blends.items()},
        vertices=vertex_reports,
        seconds=time.perf_counter() - start,
        setbacks=dict(setbacks_by_vertex),
    )
    return BlendResult(shape=solid, faces=roles, report=report, blends=blends)


#: mixed corners with this many edges or more get the solid's BOP check at a default setback:
#: the folds it catches were measured on the dart (4 edges, 6-9 mm) and the stars (6 and 8
#: edges); on three-edge mixed corners (the L-block, the bracket's) none was seen, and the check
#: cost 60 % of the L-block's blend (115-190 ms), so they keep the face-by-face check only
MIXED_CHECK_EDGES = 4


def _mixed(corner_edges, blends) -> bool:
    return len({bool(blends[n].info.get("convex", True)) for n in corner_edges}) > 1


def _check_mixed_corners(solid, corners, blends, defaulted):
    """BOP check of the solid where a corner at its default setback mixes convex and concave
    edges (and has MIXED_CHECK_EDGES or more): there the patches of a corner that meets every
    seam figure can still fold into each other (measured: the 8-edge star at 3.5 mm, G1 1.3e-5
    deg, 'BOPAlgo SelfIntersect' on four centre faces), which only the check of the whole solid
    shows. Raises BlendError naming the
    corners; other results are not checked here (the check costs about as much as the blend)."""
    suspects = sorted(
        v
        for v in defaulted
        if v in corners and len(corners[v]) >= MIXED_CHECK_EDGES and _mixed(corners[v], blends)
    )
    if not suspects:
        return
    try:
        solid.check(True)
    except ValueError as exc:
        first = str(exc).strip().splitlines()[1:2] or [str(exc)]
        raise BlendError(
            f"{', '.join(suspects)}: the blended solid fails OCCT's check ({first[0].strip()})",
            place=suspects[0],
        ) from None


def _largest_setback(shape, vname, corners, blends, setbacks, vertex_module) -> float:
    """The largest setback the edges at ``vname`` allow, less the setbacks at their other ends
    where those are corners too (``vertex_blend.largest_setback``)."""
    others = {}
    for n in corners[vname]:
        for end in blends[n].ends:
            if end.vertex != vname and end.vertex in setbacks:
                others[n] = setbacks[end.vertex]
    return vertex_module.largest_setback(shape, vname, corners[vname], others)


def _grow_defaulted(shape, corners, blends, setbacks, defaulted, vertex_module, tries, err):
    """After the solid failed to build (``err``), grow the default setbacks of the corners it
    names (all defaulted corners when it names no vertex, none when it names only corners whose
    setbacks were given) by ``SETBACK_GROWTH``, up to the largest the edges allow; returns the
    vertices grown (empty when none can grow: the caller raises)."""
    places = set(re.findall(r"\bVertex\d+\b", str(err)))
    named = places & set(defaulted)
    if places and not named:
        return []  # the failure is at corners whose setbacks were given: nothing to grow
    candidates = sorted(named or defaulted)
    grown = []
    for vname in candidates:
        top = _largest_setback(shape, vname, corners, blends, setbacks, vertex_module)
        d = setbacks[vname]
        if d >= top * (1.0 - 1e-9):
            continue
        setbacks[vname] = min(vertex_module.SETBACK_GROWTH * d, top)
        tries[vname].append((d, f"the solid failed: {err}"))
        log.info(
            "%s: default setback %.4g mm: the solid failed (%s); trying %.4g mm",
            vname,
            d,
            err,
            setbacks[vname],
        )
        grown.append(vname)
    return grown


def _check_joint_radius(shape, vname, edges, laws):
    """The two blends of a tangent joint must have the same radius at the vertex."""
    vx = shape.Vertexes[int(vname[6:]) - 1]
    radii = []
    for n in edges:
        e = shape.Edges[int(n[4:]) - 1]
        at_start = (e.valueAt(e.FirstParameter) - vx.Point).Length <= (
            e.valueAt(e.LastParameter) - vx.Point
        ).Length
        radii.append(float(laws[n](0.0 if at_start else 1.0)))
    if abs(radii[0] - radii[1]) > 1e-9 * max(1.0, max(radii)):
        raise BlendError(
            f"{vname}: the blends of {edges[0]} ({radii[0]:g} mm) and {edges[1]} "
            f"({radii[1]:g} mm) continue each other tangentially there with different radii; "
            "give them the same radius at the vertex",
            place=vname,
        )


def _check_joint_sections(vname, pair, tolerance):
    """Both blends of a tangent joint end on the same ball section (centre and contacts within
    the fit tolerance), else the chain cannot be sewn there."""
    s1, s2 = (b.joint_sections[vname] for b in pair)
    c2 = [s2.contact_a, s2.contact_b]
    gap = float(np.linalg.norm(s1.centre - s2.centre))
    for p in (s1.contact_a, s1.contact_b):
        gap = max(gap, min(float(np.linalg.norm(p - q)) for q in c2))
    if gap > 0.2 * tolerance:
        raise BlendError(
            f"{vname}: the blends of {pair[0].edge} and {pair[1].edge} end on different balls "
            f"there ({gap:.3g} mm apart); the chain cannot be handed over from one blend to "
            "the other at one section (the faces on each side are not tangent along the "
            "hand-over)",
            place=vname,
        )


def _virtual_corners(shape, edges, radius):
    """Corners without a vertex among the blended ``edges`` (an empty list if ``shape`` is no
    solid: the normal path says so)."""
    if shape is None or shape.isNull() or not shape.Solids:
        return []
    from freecad_blend.occ.vertex_blend import find_virtual_corners

    return find_virtual_corners(shape, _edge_names(shape, edges), radius)


def _corners(
    shape,
    corners,
    blends,
    setbacks,
    defaulted,
    edge_blend_of,
    vertex_module,
    tol,
    stages="auto",
    reuse=None,
):
    """Build the vertex blend of every corner; returns ({vertex: VertexBlend}, {vertex: tries}).

    ``reuse``: vertex blends already built (their corners and edge blends unchanged since), kept
    as they are unless a neighbouring corner's setback moves.

    Where the setback is the default (``defaulted``) and the corner fails (refused: a spring
    turns back, the patches miss G1 or fold, OCCT refuses a face) or is built but misses the
    issue's figures (``vertex_blend.misses_figures``), the setback grows by ``SETBACK_GROWTH``
    (or to the refusal's smallest practical setback, if larger) up to ``largest_setback``; the
    edge blends at that vertex are rebuilt (``blends`` is updated in place) and the corners
    sharing those edges are built again. Every try is logged and listed in tries as
    (setback mm, "ok" or the reason). When the largest setback is reached and no try met the
    figures, the try that built with the smallest inner G1 angle is built again and kept (a
    warning; its tries end with "kept as the best try: ..."); when no try built, BlendError lists
    every try. A setback the user gave is never changed: its failure is raised as it is.
    """
    vb_mod = vertex_module
    built: dict = dict(reuse or {})
    tries: dict = {v: [] for v in corners}
    pending = sorted(v for v in corners if v not in built)
    fallback: dict = {}  # vertex -> (inner angle, setback) of its best try that built
    settled = set()  # vertices back at their fallback setback: kept as they build

    def largest(vname):
        return _largest_setback(shape, vname, corners, blends, setbacks, vb_mod)

    def grow(vname, why, suggestion=0.0):
        d = setbacks[vname]
        move(vname, min(max(vb_mod.SETBACK_GROWTH * d, suggestion), largest(vname)))
        log.info("%s: default setback %.4g mm: %s; trying %.4g mm", vname, d, why, setbacks[vname])

    def move(vname, d):
        # the corner at vname goes to setback d: its edge blends are rebuilt, and the corners
        # at their other ends are built again
        setbacks[vname] = d
        for n in corners[vname]:
            try:
                blends[n] = edge_blend_of(n)
            except BlendError as err:
                listed = "; ".join(f"{t:.4g} mm: {w}" for t, w in tries[vname])
                raise BlendError(
                    f"{vname}: the default setback could not move to {setbacks[vname]:.4g} mm "
                    f"({err}; tried {listed})",
                    place=vname,
                ) from err
            for end in blends[n].ends:
                if end.vertex != vname and end.vertex in built:
                    del built[end.vertex]
                    pending.append(end.vertex)
        pending.insert(0, vname)

    def back_to(vname):
        # no try met the figures: the best one that built is kept, and said so
        inner, d = fallback[vname]
        log.warning(
            "%s: no default setback meets the figures; keeping %.4g mm (G1 %.3g deg inside)",
            vname,
            d,
            inner,
        )
        settled.add(vname)
        move(vname, d)

    while pending:
        vname = pending.pop(0)
        d = setbacks[vname]
        at_top = d >= largest(vname) * (1.0 - 1e-9)
        ends = [end for n in corners[vname] for end in blends[n].ends if end.vertex == vname]
        try:
            try:
                built[vname] = vb_mod.blend_vertex(shape, vname, ends, tolerance=tol, stages=stages)
            except Part.OCCError as exc:  # OCCT's own failures get the place named, like ours
                raise BlendError(
                    f"{vname}: the corner of {', '.join(corners[vname])} could not be built "
                    f"(OCCT: {exc}); try another setback or radius",
                    place=vname,
                ) from exc
        except BlendError as err:
            tries[vname].append((d, str(err)))
            if vname not in defaulted or vname in settled:
                raise
            if at_top:
                if vname in fallback:
                    back_to(vname)
                    continue
                listed = "; ".join(f"{t:.4g} mm: {why}" for t, why in tries[vname])
                raise BlendError(
                    f"{vname}: no default setback up to the largest the edges allow "
                    f"({d:.4g} mm) gives a corner (tried {listed})",
                    place=vname,
                ) from err
            grow(vname, str(err), float(err.suggestion or 0.0))
            continue
        why = vb_mod.misses_figures(built[vname].report) if vname in defaulted else None
        if vname in settled:
            tries[vname].append((d, f"kept as the best try: {why}"))
            continue
        tries[vname].append((d, why or "ok"))
        if why is None:
            continue
        inner = max(built[vname].report["measured"][k]["angle"] for k in vb_mod.INNER_SEAMS)
        if vname not in fallback or inner < fallback[vname][0]:
            fallback[vname] = (inner, d)
        if at_top:
            if fallback[vname][1] != d:
                del built[vname]
                back_to(vname)
                continue
            # the last try is the best one that built: it is kept as it is, and said so
            log.warning("%s: at the largest setback %.4g mm the corner is %s", vname, d, why)
            tries[vname][-1] = (d, f"kept as the best try: {why}")
            continue
        del built[vname]
        grow(vname, why)
    return built, tries


def _base_faces(solid, roles):
    return []


def _classify(solid, roles):
    """Map every face of ``solid`` to its role by its underlying surface (same B-spline poles)."""
    out = {"edge_blend": [], "base": [], "transitional": [], "center": []}
    sources = []
    for role in ("edge_blend", "transitional", "center"):
        for f in roles.get(role, []):
            key = _surface_key(f.Surface)
            if key is not None:
                sources.append((role, key))
    for f in solid.Faces:
        key = _surface_key(f.Surface)
        role = "base"
        if key is not None:
            role = next((r for r, k in sources if _same_key(key, k)), "base")
        out[role].append(f)
    return out


def _surface_key(surface):
    """A B-spline surface's pole counts and its poles in the first, middle and last columns
    ((nu, 3, 3) array), read once; None for any other surface (never a role's)."""
    if not isinstance(surface, Part.BSplineSurface):
        return None
    poles = surface.getPoles()
    nv = len(poles[0])
    cols = (0, nv // 2, nv - 1)
    return (
        surface.NbUPoles,
        surface.NbVPoles,
        np.array([[tuple(row[j]) for j in cols] for row in poles], dtype=float),
    )


def _same_key(a, b) -> bool:
    if a[0] != b[0] or a[1] != b[1]:
        return False
    return bool(np.linalg.norm(a[2] - b[2], axis=-1).max() < 1e-9)
