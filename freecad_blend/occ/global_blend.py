"""Global blending: plan and build the blends of a whole solid (issue 7, item 1).

:func:`plan` looks at the edges to blend as a set, before any surface is built:

1. **Which edges.** ``edges="all"`` takes every sharp edge: an edge shared by two faces whose
   normals differ by more than ``sharp_angle`` (the continuity checker's classification, 9 samples
   per edge). Seams, degenerate, free and non-manifold edges are never blended; smooth edges are
   left alone. An explicit list is checked the same way.
2. **Chains**: blended edges that continue each other tangentially through a vertex (tangents
   within ``chain_angle``) form one chain.
3. **Corners**: every vertex where two or more blended edges meet; they go to the setback vertex
   blender (``freecad_blend.occ.vertex_blend``), which needs every edge at the vertex blended.
   **Ends**: every vertex where one blended edge runs into unblended neighbours (the edge
   blender's end handling).
4. **Interactions**, each handled or refused:

   - *small face / bands meeting*: two blended edges of one face that do not share a vertex, closer
     than the sum of their contact offsets on that face (``r tan(theta/2)``, theta the angle
     between the face normals): refused, naming the face, both edges, the width and the need;
   - *a blend running off its face*: the same with an unblended edge of the face on the far side;
   - *radius too large for a round edge*: an edge that curves towards the inside of one of its
     faces (a boss rim, a disk, the floor of a blind hole) with a contact offset at or beyond its
     radius of curvature: the contact curve would collapse; refused with the largest radius;
   - *setbacks on a short edge*: an edge whose two corner setbacks do not fit on it: the default
     setbacks are shortened (handled) down to the smallest practical setback, below it refused;
   - *a corner where some edges are not blended*: refused (the vertex blender needs every edge
     of the corner);
   - *a tangent joint* between two blended edges: handled where the faces on each side are G1
     across the vertex (the edge blender ends both blends on the same ball, in the vertex's
     normal plane or where their contacts cross the smooth edges there:
     :func:`freecad_blend.occ.edge_blend.tangent_joint`), refused elsewhere (creased faces,
     another blended edge or a sharp edge at the vertex).
   - *a small face consumed*: a face implicated in one of these refusals that can be a corner
     without a vertex (planar, its straight edges all blended, one more blended straight edge
     between planar faces ending at each of its vertices, those edges' lines meeting near one
     point close to the face: ``vertex_blend.virtual_corner_at``) is consumed instead: its own
     edges are left out, and the edges ending on it meet round the virtual vertex
     (``plan.virtual``); the plan is made again without those edges.

:func:`blend_all` executes a plan through ``blend_api.blend`` in one call, so that the edge blends
stop at the corners' setbacks and the vertex blends are made there.
"""

from __future__ import annotations

import importlib
import logging
import math
import time
from dataclasses import dataclass, field

import FreeCAD  # noqa: F401  (FreeCAD must be imported before Part)
import numpy as np
import Part

from freecad_blend.errors import BlendError
from freecad_blend.kernel.rolling_ball import RadiusLaw
from freecad_blend.occ.edge_blend import tangent_joint

log = logging.getLogger(__name__)

__all__ = ["BlendPlan", "Interaction", "blend_all", "expand_all", "plan"]

#: degrees: an edge whose face normals differ by more than this is sharp (the checker's default)
SHARP_ANGLE = 10.0
#: degrees: two blended edges whose tangents at a shared vertex differ by less are one chain
CHAIN_ANGLE = 1.0
#: samples per edge for the sharpness test and the curvature scan
EDGE_SAMPLES = 9
#: default setback = factor x largest radius at the vertex (used when the vertex blender has none)
SETBACK_FACTOR = 1.5
#: smallest practical setback = factor x largest contact offset at the vertex
MINIMUM_SETBACK_FACTOR = 1.1
#: share of a short edge that its two shortened setbacks may take together
SHORT_EDGE_SHARE = 0.9
#: a face must keep at least this width (mm) between two contact bands
MINIMUM_STRIP = 1e-3


@dataclass(frozen=True)
class Interaction:
    """One place where blends affect each other or the topology.

    kind: "small_face", "runs_off", "radius_too_large", "short_edge", "partial_corner",
        "tangent_joint", "not_sharp".
    place: the sub-shape named ("Face7", "Edge4", "Vertex3").
    edges: the blended edges involved.
    message: what the user reads.
    handled: True when the planner resolved it (``action`` says how), False when it refuses.
    suggestion: a value that would work (largest radius, smallest setback) or None.
    """

    kind: str
    place: str
    edges: tuple
    message: str
    handled: bool
    action: str = ""
    suggestion: float | None = None


@dataclass
class BlendPlan:
    """The blends of a solid, decided before any surface is built.

    edges: edge names to blend, in shape order. radius: {edge name: radius spec}.
    offsets: {edge name: largest contact offset from the edge on either face, mm}.
    chains: tuples of edge names that continue each other tangentially (single edges included).
    corners: {vertex name: [edge names]} where two or more blended edges meet.
    ends: {vertex name: edge name} where one blended edge meets unblended neighbours.
    setbacks: {vertex name: mm} for every corner. excluded: {edge name: why it is not blended}.
    interactions: what was found, handled or refused. seconds: planning time.
    virtual: corners without a vertex (``vertex_blend.VirtualCorner``: the small face consumed,
    the blended edges ending on it, the point where their lines meet); the consumed face's own
    edges are in ``excluded`` ("consumed by FaceN").
    """

    edges: list
    radius: dict
    offsets: dict
    chains: list
    corners: dict
    ends: dict
    setbacks: dict
    excluded: dict
    interactions: list = field(default_factory=list)
    seconds: float = 0.0
    virtual: list = field(default_factory=list)

    @property
    def refused(self) -> list:
        return [i for i in self.interactions if not i.handled]

    @property
    def handled(self) -> list:
        return [i for i in self.interactions if i.handled]

    def raise_if_refused(self):
        """Raise BlendError with the first refusal (the count of the others in the message)."""
        refused = self.refused
        if not refused:
            return
        first = refused[0]
        more = f" ({len(refused) - 1} more problems)" if len(refused) > 1 else ""
        raise BlendError(first.message + more, place=first.place, suggestion=first.suggestion)

    def summary(self) -> str:
        """One line: edges, chains, corners, ends, interactions."""
        return (
            f"{len(self.edges)} edges in {len(self.chains)} chains, {len(self.corners)} corners, "
            f"{len(self.ends)} open ends, {len(self.virtual)} corners without a vertex, "
            f"{len(self.handled)} interactions handled, "
            f"{len(self.refused)} refused"
        )


# ---------------------------------------------------------------------------------------------
# helpers on Part shapes


def _index(name: str) -> int:
    return int(name[4:]) - 1 if name.startswith("Edge") else int(name[6:]) - 1


def _vertex_name(shape, vertex) -> str:
    for i, v in enumerate(shape.Vertexes):
        if v.isSame(vertex):
            return f"Vertex{i + 1}"
    raise BlendError("a vertex of an edge is not a vertex of the shape")


def _face_names(shape):
    """{edge index: [face indices]} with each face once per edge (the checker's map)."""
    from freecad_blend.occ.continuity import edge_face_map

    return dict(enumerate(edge_face_map(shape)))


def _edge_names(shape, edges) -> list[str]:
    """Edge names ("EdgeN") of ``edges`` (names or Part.Edge objects of ``shape``)."""
    names = []
    all_edges = shape.Edges
    for e in edges:
        if isinstance(e, Part.Edge):
            match = [i for i, se in enumerate(all_edges) if se.isSame(e)]
            if not match:
                raise BlendError("an edge given is not an edge of the shape")
            names.append(f"Edge{match[0] + 1}")
            continue
        text = str(e)
        if not text.startswith("Edge") or not text[4:].isdigit():
            raise BlendError(f"{e!r} is not an edge name (expected 'EdgeN')", place=text)
        if not 1 <= int(text[4:]) <= len(all_edges):
            raise BlendError(
                f"{text}: the shape has no such edge (it has {len(all_edges)} edges)", place=text
            )
        names.append(text)
    if len(set(names)) != len(names):
        raise BlendError("an edge is given twice")
    return names


def _tangent_at(edge, vertex) -> np.ndarray:
    """Unit tangent of ``edge`` at ``vertex``, pointing away from the vertex."""
    p = vertex.Point
    first = (edge.valueAt(edge.FirstParameter) - p).Length
    last = (edge.valueAt(edge.LastParameter) - p).Length
    t = edge.FirstParameter if first <= last else edge.LastParameter
    d = edge.tangentAt(t)
    v = np.array([d.x, d.y, d.z])
    v /= max(np.linalg.norm(v), 1e-300)
    return v if first <= last else -v


def _inward(face, edge, t) -> tuple[np.ndarray, np.ndarray] | None:
    """(point, unit direction) from the edge point at parameter ``t`` into ``face``, in the face's
    tangent plane, or None where it cannot be told (a singular point)."""
    p = edge.valueAt(t)
    u, v = face.Surface.parameter(p)
    n = face.normalAt(u, v)
    tg = edge.tangentAt(t)
    d = n.cross(tg)
    if d.Length < 1e-12:
        return None
    d.normalize()
    step = 1e-4 * max(1.0, edge.Length)
    for sign in (1.0, -1.0):
        q = p + d * (sign * step)
        uq, vq = face.Surface.parameter(q)
        if face.isPartOfDomain(uq, vq):
            return np.array([p.x, p.y, p.z]), sign * np.array([d.x, d.y, d.z])
    return None


def _edge_curvature_towards(edge, face, samples=EDGE_SAMPLES) -> float:
    """Largest curvature (1/mm) with which ``edge`` bends towards the inside of ``face``; 0 for an
    edge that is straight or bends away from the face (a hole's rim seen from the plate)."""
    if isinstance(edge.Curve, Part.Line):
        return 0.0
    worst = 0.0
    for t in np.linspace(edge.FirstParameter, edge.LastParameter, samples):
        k = float(edge.curvatureAt(float(t)))
        if k < 1e-12:
            continue
        inward = _inward(face, edge, float(t))
        if inward is None:
            continue
        centre = edge.centerOfCurvatureAt(float(t))
        p = edge.valueAt(float(t))
        to_centre = np.array([centre.x - p.x, centre.y - p.y, centre.z - p.z])
        to_centre /= max(np.linalg.norm(to_centre), 1e-300)
        towards = k * float(to_centre @ inward[1])
        worst = max(worst, towards)
    return worst


def _bbox_gap(a, b) -> float:
    ba, bb = a.BoundBox, b.BoundBox
    dx = max(0.0, max(ba.XMin, bb.XMin) - min(ba.XMax, bb.XMax))
    dy = max(0.0, max(ba.YMin, bb.YMin) - min(ba.YMax, bb.YMax))
    dz = max(0.0, max(ba.ZMin, bb.ZMin) - min(ba.ZMax, bb.ZMax))
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def _law(radius, name) -> RadiusLaw:
    spec = radius.get(name) if isinstance(radius, dict) else radius
    if spec is None:
        raise BlendError(f"{name}: no radius given for it", place=name)
    try:
        return RadiusLaw(spec)
    except (ValueError, TypeError) as err:
        raise BlendError(f"{name}: {err}", place=name) from err


def _vertex_module():
    try:
        return importlib.import_module("freecad_blend.occ.vertex_blend")
    except ImportError:
        return None


# ---------------------------------------------------------------------------------------------
# the planner


def _select_edges(shape, edges, sharp_angle, report, owners):
    """(names to blend, {name: reason} excluded, [not-sharp interactions])."""
    measured = {e.name: e for e in report.edges}
    skipped = {s.name: s.reason for s in report.skipped}
    excluded = {}
    problems = []
    if isinstance(edges, str):
        if edges != "all":
            raise BlendError(f"edges {edges!r}: give 'all' or a list of edge names")
        names = []
        for i in range(len(shape.Edges)):
            n = f"Edge{i + 1}"
            if n in skipped:
                excluded[n] = skipped[n]
            elif n in measured and measured[n].max_angle > sharp_angle:
                names.append(n)
            else:
                excluded[n] = "smooth"
        return names, excluded, problems
    names = _edge_names(shape, edges)
    for n in names:
        if n in skipped:
            problems.append(
                Interaction(
                    "not_sharp",
                    n,
                    (n,),
                    f"{n} is a {skipped[n]} edge; only edges between two faces can be blended",
                    False,
                )
            )
        elif n in measured and measured[n].max_angle <= sharp_angle:
            problems.append(
                Interaction(
                    "not_sharp",
                    n,
                    (n,),
                    f"{n}: {measured[n].face_a} and {measured[n].face_b} meet at "
                    f"{measured[n].max_angle:.3g} deg (at most {sharp_angle:g} deg); the edge is "
                    "smooth, there is nothing to blend",
                    False,
                )
            )
    return names, excluded, problems


def plan(
    shape,
    edges,
    radius,
    *,
    setback=None,
    sharp_angle: float = SHARP_ANGLE,
    chain_angle: float = CHAIN_ANGLE,
    strict: bool = True,
) -> BlendPlan:
    """Plan the blends of ``edges`` ("all" or edge names / Part.Edge objects) of ``shape``.

    radius: a number, or {edge name: number | (r_start, r_end) | [(position, radius), ...]}.
    setback: None (the vertex blender's default, shortened on short edges), a number (mm, every
        corner) or {vertex name: mm}; a given setback is never changed.
    strict: raise BlendError on the first refused interaction (default); False returns the plan
        with its refusals listed in ``interactions``.

    A small face whose blends are refused (its edges too short for their corners' setbacks, or
    its contact bands meeting) is consumed instead where it can be: a planar face with straight
    edges, all of them blended, each vertex the end of one more blended straight edge between
    planar faces, and those edges' lines meeting near one point (``vertex_blend``'s
    ``virtual_corner_at``). Its own edges are then left out and the edges ending on it meet in a
    corner without a vertex (``plan.virtual``, an interaction ``consumed_face``, handled).
    """
    start = time.perf_counter()
    first = _plan(shape, edges, radius, setback, sharp_angle, chain_angle, ())
    virtual = _faces_to_consume(shape, first)
    if virtual:
        consumed = {n: c.face for c in virtual for n in _own_edges(shape, c.face)}
        kept = [n for n in first.edges if n not in consumed]
        radius_kept = {n: first.radius[n] for n in kept}
        result = _plan(shape, kept, radius_kept, setback, sharp_angle, chain_angle, virtual)
        result.excluded = dict(first.excluded)
        for n, face in consumed.items():
            result.excluded[n] = f"consumed by {face}"
        result.interactions = [
            Interaction(
                "consumed_face",
                c.face,
                c.edges,
                f"{c.face} is consumed: {', '.join(c.edges)} meet round the virtual vertex "
                f"({', '.join(f'{x:.4g}' for x in c.apex)}) where their lines meet, "
                f"{c.reach:.3g} mm from the face's farthest vertex",
                True,
                action=f"corner without a vertex; {', '.join(_own_edges(shape, c.face))} "
                "not blended",
            )
            for c in virtual
        ] + result.interactions
    else:
        result = first
    result.seconds = time.perf_counter() - start
    log.info("global blend plan: %s (%.3f s)", result.summary(), result.seconds)
    if strict:
        result.raise_if_refused()
    return result


def _own_edges(shape, face_name) -> list[str]:
    face = shape.Faces[int(face_name[4:]) - 1]
    return [
        f"Edge{i + 1}" for i, e in enumerate(shape.Edges) if any(e.isSame(g) for g in face.Edges)
    ]


def _faces_to_consume(shape, first) -> list:
    """Small faces implicated in a refusal of ``first`` that can be corners without a vertex."""
    vertex_module = _vertex_module()
    if vertex_module is None or not hasattr(vertex_module, "virtual_corner_at"):
        return []
    blended = set(first.edges)
    refused = first.refused
    out = []
    for j, face in enumerate(shape.Faces):
        name = f"Face{j + 1}"
        own = _own_edges(shape, name)
        if not own or not set(own) <= blended or not isinstance(face.Surface, Part.Plane):
            continue
        own_vertices = {_vertex_name(shape, v) for v in face.Vertexes}
        places = {name} | set(own) | own_vertices
        if not any(i.place in places or set(i.edges) & set(own) for i in refused):
            continue
        corner, why = vertex_module.virtual_corner_at(shape, name, blended - set(own), first.radius)
        if corner is None:
            log.debug("%s cannot be consumed: %s", name, why)
            continue
        if any(set(corner.edges) & set(c.edges) for c in out):
            continue
        out.append(corner)
    return out


def _plan(shape, edges, radius, setback, sharp_angle, chain_angle, virtual) -> BlendPlan:
    """The plan of ``edges`` with the corners without a vertex ``virtual`` already decided (their
    faces' own edges left out of ``edges``); refusals listed, not raised."""
    start = time.perf_counter()
    if shape is None or shape.isNull() or not shape.Solids:
        raise BlendError("the shape to blend is not a solid")
    from freecad_blend.occ.continuity import check_continuity

    report = check_continuity(shape, samples=EDGE_SAMPLES, sharp_angle=sharp_angle)
    owners = _face_names(shape)
    names, excluded, interactions = _select_edges(shape, edges, sharp_angle, report, owners)
    measured = {e.name: e for e in report.edges}
    laws = {n: _law(radius, n) for n in names}
    specs = {n: (radius.get(n) if isinstance(radius, dict) else radius) for n in names}
    blended = set(names)
    sharp = {e.name for e in report.edges if e.max_angle > sharp_angle}

    # contact offsets: r tan(theta / 2) with theta the largest angle between the face normals
    offsets = {}
    for n in names:
        theta = measured[n].max_angle if n in measured else 90.0
        theta = min(theta, 179.0)
        offsets[n] = laws[n].max_radius * math.tan(math.radians(theta) / 2.0)

    # vertices of the blended edges
    at_vertex: dict[str, list[str]] = {}
    vertex_of: dict[str, object] = {}
    for n in names:
        e = shape.Edges[_index(n)]
        if e.isClosed():
            continue
        for vx in e.Vertexes:
            vn = _vertex_name(shape, vx)
            vertex_of[vn] = vx
            at_vertex.setdefault(vn, [])
            if n not in at_vertex[vn]:
                at_vertex[vn].append(n)

    # chains through tangent vertices (union-find)
    parent = {n: n for n in names}

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    tangent_joints = {}
    for vn, es in at_vertex.items():
        vx = vertex_of[vn]
        for i in range(len(es)):
            for j in range(i + 1, len(es)):
                ta = _tangent_at(shape.Edges[_index(es[i])], vx)
                tb = _tangent_at(shape.Edges[_index(es[j])], vx)
                angle = math.degrees(math.acos(max(-1.0, min(1.0, float(-ta @ tb)))))
                if angle < chain_angle:
                    parent[root(es[i])] = root(es[j])
                    tangent_joints.setdefault(vn, []).append((es[i], es[j]))
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(root(n), []).append(n)
    chains = [tuple(g) for g in groups.values()]
    joints = set()  # tangent joints the edge blender runs through (no corner there)
    for vn, pairs in sorted(tangent_joints.items(), key=lambda kv: _index(kv[0])):
        a, b = pairs[0]
        others = len(at_vertex[vn]) - 2
        if others:
            interactions.append(
                Interaction(
                    "tangent_joint",
                    vn,
                    tuple(at_vertex[vn]),
                    f"{vn}: the blends of {a} and {b} continue each other tangentially there, "
                    f"and {others} more blended edges meet at it; a tangent chain and another "
                    "blended edge at one vertex are not supported (leave one of them sharp, or "
                    "blend it in a separate feature)",
                    False,
                )
            )
            continue
        try:
            joint = tangent_joint(shape, vn, a, b, blended=blended)
        except BlendError as err:
            interactions.append(Interaction("tangent_joint", vn, (a, b), str(err), False))
            continue
        joints.add(vn)
        interactions.append(
            Interaction(
                "tangent_joint",
                vn,
                (a, b),
                f"{vn}: the blends of {a} and {b} continue each other tangentially there",
                True,
                action="one chain: both blends end on the same ball at the joint"
                + (
                    ", " + ", ".join(e for e, _ in joint.smooth_edges) + " cut at the contacts"
                    if joint.smooth_edges
                    else ""
                ),
            )
        )

    corners = {vn: es for vn, es in at_vertex.items() if len(es) >= 2 and vn not in joints}
    at_virtual = set()  # vertices of consumed faces: the edge there runs on to a virtual vertex
    for c in virtual:
        face = shape.Faces[int(c.face[4:]) - 1]
        at_virtual |= {_vertex_name(shape, v) for v in face.Vertexes}
    ends = {vn: es[0] for vn, es in at_vertex.items() if len(es) == 1 and vn not in at_virtual}

    # corners: every edge of the vertex blended, and a vertex blender to make them
    vertex_module = _vertex_module() if corners else None
    for vn in sorted(corners, key=_index):
        es = corners[vn]
        vx = vertex_of[vn]
        at = [
            f"Edge{i + 1}"
            for i, e in enumerate(shape.Edges)
            if any(v.isSame(vx) for v in e.Vertexes)
        ]
        sharp_unblended = [n for n in at if n not in blended and n in sharp]
        if sharp_unblended:
            interactions.append(
                Interaction(
                    "partial_corner",
                    vn,
                    tuple(es),
                    f"{vn}: blended edges {', '.join(es)} meet there but "
                    f"{', '.join(sharp_unblended)} is not blended; a setback vertex blend needs "
                    "every sharp edge at the vertex blended (add it, or blend the edges apart)",
                    False,
                )
            )
        elif vertex_module is None:
            interactions.append(
                Interaction(
                    "partial_corner",
                    vn,
                    tuple(es),
                    f"{vn}: blended edges {', '.join(es)} meet there; vertex blends need "
                    "freecad_blend.occ.vertex_blend, which is not available",
                    False,
                )
            )

    # setbacks at the corners
    corners_of_virtual: dict = {}
    setbacks, given = {}, set()
    minimum = {}
    factor_min = getattr(vertex_module, "MINIMUM_SETBACK_FACTOR", MINIMUM_SETBACK_FACTOR)
    for vn, es in corners.items():
        minimum[vn] = factor_min * max(offsets[n] for n in es)
        d = setback.get(vn) if isinstance(setback, dict) else setback
        if d is not None:
            setbacks[vn] = float(d)
            given.add(vn)
            continue
        default = getattr(vertex_module, "default_setback", None)
        if default is None:
            setbacks[vn] = SETBACK_FACTOR * max(laws[n].max_radius for n in es)
        else:
            setbacks[vn] = float(default(shape, vn, {n: laws[n] for n in es}))
    # a virtual corner takes its setback (the face's reach + 1.5 r from the virtual vertex) off
    # each of its edges, measured from the face; it is fixed like a given setback
    for c in virtual:
        label = f"virtual {c.face}"
        r_max = max(laws[n].max_radius for n in c.edges)
        factor = getattr(vertex_module, "DEFAULT_SETBACK_FACTOR", SETBACK_FACTOR)
        reach = c.reach + factor * r_max
        for n in c.edges:
            e = shape.Edges[_index(n)]
            near = min(
                float(np.linalg.norm(np.array(v.Point) - np.array(c.apex))) for v in e.Vertexes
            )
            corners_of_virtual.setdefault(n, []).append((label, reach - near))
    interactions.extend(
        _short_edges(shape, names, corners, setbacks, given, minimum, corners_of_virtual)
    )

    interactions.extend(_round_edges(shape, names, laws, offsets, measured, owners))
    meeting = {frozenset((a, b)) for c in virtual for a in c.edges for b in c.edges if a != b}
    interactions.extend(_face_widths(shape, names, offsets, owners, blended, meeting))

    result = BlendPlan(
        edges=sorted(names, key=_index),
        radius=specs,
        offsets=offsets,
        chains=chains,
        corners=corners,
        ends=ends,
        setbacks=setbacks,
        excluded=excluded,
        interactions=interactions,
        seconds=time.perf_counter() - start,
        virtual=list(virtual),
    )
    return result


def _short_edges(shape, names, corners, setbacks, given, minimum, virtual=None):
    """Shorten default setbacks that do not fit on their edge; refuse where that is not enough.

    virtual: {edge name: [(label, mm)]}: the length a corner without a vertex takes off the edge
    (fixed, like a given setback).
    """
    out = []
    corner_of = {}
    for vn, es in corners.items():
        for n in es:
            corner_of.setdefault(n, []).append(vn)
    setbacks_all = setbacks
    setbacks = dict(setbacks)
    given = set(given)
    minimum = dict(minimum)
    for n, taken in (virtual or {}).items():
        for label, mm in taken:
            corner_of.setdefault(n, []).append(label)
            setbacks[label] = mm
            minimum[label] = mm
            given.add(label)
    for n in sorted(names, key=_index):
        vs = corner_of.get(n, [])
        if not vs:
            continue
        length = shape.Edges[_index(n)].Length
        need = sum(setbacks[v] for v in vs)
        room = SHORT_EDGE_SHARE * length
        if need <= room * (1.0 + 1e-9):
            continue
        asked = " + ".join(f"{setbacks[v]:.3g}" for v in vs)
        left = f"{1.0 - SHORT_EDGE_SHARE:.0%}"
        free = [v for v in vs if v not in given]
        fixed = sum(setbacks[v] for v in vs if v in given)
        if free and fixed < room:
            scale = (room - fixed) / sum(setbacks[v] for v in free)
            new = {v: setbacks[v] * scale for v in free}
            if all(new[v] >= minimum[v] for v in free):
                for v, d in new.items():
                    setbacks[v] = d
                    setbacks_all[v] = d
                out.append(
                    Interaction(
                        "short_edge",
                        n,
                        (n,),
                        f"{n} is {length:.3g} mm long; the setbacks at {' and '.join(vs)} "
                        f"({asked} mm) would leave less than {left} of it to its edge blend",
                        True,
                        action="setbacks shortened to "
                        + ", ".join(f"{v} {d:.3g} mm" for v, d in new.items()),
                    )
                )
                continue
        smallest = sum(minimum[v] for v in vs)
        out.append(
            Interaction(
                "short_edge",
                n,
                (n,),
                f"{n} is {length:.3g} mm long; the setbacks at {' and '.join(vs)} need at least "
                f"{smallest:.3g} mm (the smallest practical setbacks for the radii there)",
                False,
                suggestion=smallest,
            )
        )
    return out


def _round_edges(shape, names, laws, offsets, measured, owners):
    """Refuse contact offsets at or beyond the radius with which an edge bends into its face."""
    out = []
    for n in sorted(names, key=_index):
        edge = shape.Edges[_index(n)]
        if isinstance(edge.Curve, Part.Line):
            continue
        for fi in owners.get(_index(n), []):
            face = shape.Faces[fi]
            k = _edge_curvature_towards(edge, face)
            if k <= 0.0:
                continue
            rho = 1.0 / k
            if offsets[n] < rho - MINIMUM_STRIP:
                continue
            largest = 0.99 * rho * laws[n].max_radius / offsets[n]
            out.append(
                Interaction(
                    "radius_too_large",
                    n,
                    (n,),
                    f"{n}: radius {laws[n].max_radius:.4g} mm is too large for Face{fi + 1}: the "
                    f"edge bends into that face with a radius of {rho:.4g} mm and the blend's "
                    f"contact curve, {offsets[n]:.4g} mm in from the edge, would collapse; the "
                    f"largest radius that fits is about {largest:.4g} mm",
                    False,
                    suggestion=largest,
                )
            )
    return out


def _face_widths(shape, names, offsets, owners, blended, meeting=frozenset()):
    """Contact bands that meet on a face, or run off its far side. ``meeting``: pairs of edges
    (frozensets) that meet at a corner without a vertex (the vertex blend's business)."""
    found = {}  # (face index, kind) -> (width - need, Interaction): the tightest place per face
    edges_of_face: dict[int, list[int]] = {}
    for ei, fis in owners.items():
        for fi in fis:
            edges_of_face.setdefault(fi, []).append(ei)
    for fi in sorted(edges_of_face):
        eis = edges_of_face[fi]
        mine = [ei for ei in eis if f"Edge{ei + 1}" in blended]
        if not mine:
            continue
        for a_pos, ea in enumerate(mine):
            na = f"Edge{ea + 1}"
            edge_a = shape.Edges[ea]
            for eb in eis:
                if eb == ea:
                    continue
                nb = f"Edge{eb + 1}"
                both = nb in blended
                if both and mine.index(eb) < a_pos:
                    continue  # each blended pair once
                edge_b = shape.Edges[eb]
                if any(va.isSame(vb) for va in edge_a.Vertexes for vb in edge_b.Vertexes):
                    continue  # a corner or an end: the vertex blend or the end handling
                if frozenset((na, nb)) in meeting:
                    continue  # they meet at a virtual vertex
                need = offsets[na] + (offsets[nb] if both else 0.0)
                if _bbox_gap(edge_a, edge_b) > need + MINIMUM_STRIP:
                    continue
                width = float(edge_a.distToShape(edge_b)[0])
                if width > need + MINIMUM_STRIP:
                    continue
                if both:
                    message = (
                        f"Face{fi + 1} is {width:.3g} mm wide between {na} and {nb}; the blends "
                        f"of {na} and {nb} need {need:.3g} mm ({offsets[na]:.3g} + "
                        f"{offsets[nb]:.3g} mm of contact band)"
                    )
                    kind = "small_face"
                else:
                    message = (
                        f"Face{fi + 1} is {width:.3g} mm wide between {na} and {nb}; the blend of "
                        f"{na} needs {need:.3g} mm of it and would run off the face"
                    )
                    kind = "runs_off"
                key = (fi, kind)
                if key in found and found[key][0] <= width - need:
                    continue
                found[key] = (
                    width - need,
                    Interaction(
                        kind,
                        f"Face{fi + 1}",
                        (na, nb) if both else (na,),
                        message,
                        False,
                        suggestion=width,
                    ),
                )
    return [interaction for _, interaction in found.values()]


# ---------------------------------------------------------------------------------------------
# execution


def expand_all(shape, radius, *, setback=None):
    """(edge names, setbacks) for ``blend(shape, "all", radius)``: the hook of ``blend_api``.
    Raises BlendError on the first refused interaction."""
    p = plan(shape, "all", radius, setback=setback)
    return p.edges, (p.setbacks or setback)


def blend_all(shape, edges="all", radius=1.0, *, setback=None, tolerance=1e-4, **options):
    """Plan (see :func:`plan`) and build the blends in one ``blend_api.blend`` call.

    Returns the BlendResult with the plan attached as ``result.plan``. Raises BlendError naming
    the place: a refused interaction of the plan, or the edge/vertex blender's error.
    """
    from freecad_blend.occ.blend_api import blend

    p = plan(shape, edges, radius, setback=setback)
    if not p.edges:
        raise BlendError("the shape has no sharp edge to blend")
    result = blend(
        shape, p.edges, p.radius, setback=p.setbacks or setback, tolerance=tolerance, **options
    )
    result.plan = p
    return result
