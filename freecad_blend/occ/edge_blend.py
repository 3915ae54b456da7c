"""Rolling-ball edge blends of Part solids as rational B-spline faces.

For one edge between faces A and B (method-blending.md, "Edge blend"):

1. The edge is sampled by normalised arc length ``s``. At each sample the ball (radius ``r(s)``)
   is solved in the section plane by :func:`freecad_blend.kernel.rolling_ball.solve_section`; the
   section plane is the cross plane (normal to the edge tangent) except near an end that meets
   one planar end face containing both face normals (a box end), where the plane normal blends
   smoothly into that face's normal so that the end section lies in the end face exactly.
2. Each section is the exact arc from the contact on A to the contact on B (rational quadratic,
   ``w1 = cos(phi / 2)``).
3. The surface is fitted along the edge by interpolating the arc poles of all sections in
   homogeneous coordinates ``(w P, w)`` at once with the kernel's quintic interpolation (one knot
   vector for every row, so the rows make one rational surface; OCCT's cubic
   ``GeomAPI_Interpolate`` is kept as ``degree=3``). Closed edges give a periodic surface.
4. Refinement: at the midpoint of every interval the true ball is solved and compared with the
   surface: the distance from surface points to the true arc, the distance of the surface's
   boundary to the true contact points, and the angle between the surface normal and the face
   normal at the contact. Intervals over tolerance are split, until all pass.

Special cases:

- Other unblended ends (oblique or curved end faces, or several end faces at the vertex): the
  blend runs on past the end (the edge and the faces extended) until its whole section lies
  beyond the end faces; the end curve is where the surface crosses them (for each u, the v
  where the signed distance to the end faces changes sign), cut at the junctions between end
  faces, each piece a checked cubic interpolation. The blend face is trimmed by it and each end
  face gets its piece as a new boundary edge.
- Closed circular edges between faces of revolution about the circle's axis: every section is
  the first one turned about the axis (confirmed by Newton at 8 positions); the arc is swept on
  a quintic periodic spline of the circle (3 x 12 poles; the earlier cubic fit needed 3 x 48-69).
- Closed edges whose contact curves cross a periodic face's seam away from the edge's vertex:
  the blend's v = 0 is moved to the crossing, so the contact curve starts on the seam.

u runs across the blend (0 on A's contact, 1 on B's contact), v along it (v = s).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import FreeCAD  # (FreeCAD must be imported before Part)
import numpy as np
import Part

from freecad_blend.errors import BlendError
from freecad_blend.kernel.nurbs import (
    NurbsSurface,
    circular_arc,
    interpolate_open,
    interpolate_periodic,
)
from freecad_blend.kernel.rolling_ball import (
    BallSection,
    RadiusLaw,
    RollingBallError,
    ball_side,
    curvature_limit,
    solve_section,
)
from freecad_blend.occ.assemble import rebuild_face
from freecad_blend.occ.convert import from_part_surface
from freecad_blend.occ.geometry import EdgeCurve, FaceEvaluator, arr, vec

log = logging.getLogger(__name__)

__all__ = [
    "BlendEnd",
    "EdgeBlend",
    "EndCut",
    "TangentJoint",
    "build_edge_blend",
    "chain_continuations",
    "element_name",
    "tangent_joint",
    "tangent_pairs",
]

TANGENT_FACES_DEG = 0.5  # below this crease angle the faces count as tangent: nothing to blend
CHAIN_ANGLE_DEG = 1.0  # blended edges whose tangents at a shared vertex differ by less: a chain
JOINT_FACE_DEG = 0.01  # base faces whose normals at a tangent joint differ by less are G1 there
MAX_SECTIONS = 400
MAX_ROUNDS = 8


@dataclass
class BlendEnd:
    """An edge blend stopped at a setback, for the vertex blender (blend-interfaces.md)."""

    edge: str
    vertex: str
    setback: float
    surface: NurbsSurface
    v_end: float
    towards_vertex: int
    face_a: str
    face_b: str
    convex: bool
    radius: float


@dataclass
class EndCut:
    """Where a blend end meets an end face: the cut points on the end face's edges."""

    vertex: str
    cap_face: str
    edge_a: str  # edge shared by face A and the cap, cut at point_a
    edge_b: str
    point_a: np.ndarray
    point_b: np.ndarray
    arc: Part.Edge  # the end section (or end curve piece), the cap's new boundary piece
    trimmed: bool = False  # True where the blend runs past the end and is cut by the cap
    # where the contact lies beyond the vertex on the extension of edge_a (edge_b): that edge is
    # not cut; this segment of its curve, from the contact point to the vertex, joins the
    # boundaries of face A (B) and the cap instead (the cap grows past its old corner)
    extend_a: Part.Edge | None = None
    extend_b: Part.Edge | None = None
    beyond_a: str = ""  # the face on the other side of edge_a (face A, or the previous cap)
    beyond_b: str = ""


@dataclass
class EdgeBlend:
    """One edge blend: its face, contact curves, ends and measured fit."""

    edge: str
    face_a: str
    face_b: str
    convex: bool
    surface: Part.BSplineSurface
    face: Part.Face
    contact_a: Part.Edge
    contact_b: Part.Edge
    v_range: tuple[float, float]
    closed: bool
    positions: np.ndarray
    sections: list[BallSection]
    ends: list[BlendEnd] = field(default_factory=list)
    cuts: list[EndCut] = field(default_factory=list)
    # ends at tangent joints: (vertex name, unblended edge name, (3,) point where it is cut)
    joint_cuts: list = field(default_factory=list)
    joint_sections: dict = field(default_factory=dict)  # vertex name -> the end BallSection
    info: dict = field(default_factory=dict)

    @property
    def nurbs(self) -> NurbsSurface:
        return from_part_surface(self.surface)


def element_name(shape, sub, kind: str) -> str:
    """``"Edge3"``-style name of sub-shape ``sub`` in ``shape`` (kind: Face, Edge, Vertex)."""
    items = {"Face": shape.Faces, "Edge": shape.Edges, "Vertex": shape.Vertexes}[kind]
    for i, item in enumerate(items):
        if item.isSame(sub):
            return f"{kind}{i + 1}"
    raise BlendError(f"{kind} is not part of the shape", place=None)


def _faces_of_edge(shape, edge, name):
    faces = []
    for f in shape.ancestorsOfType(edge, Part.Face):
        if not any(f.isSame(g) for g in faces):
            faces.append(f)
    if len(faces) == 1:
        if edge.isSeam(faces[0]):
            raise BlendError(
                f"{name} is a seam edge of {element_name(shape, faces[0], 'Face')}: "
                "the face is smooth across it, there is nothing to blend",
                place=name,
            )
        raise BlendError(f"{name} is a free edge (it bounds one face only)", place=name)
    if len(faces) != 2:
        raise BlendError(f"{name} bounds {len(faces)} faces; a blend needs exactly two", place=name)
    return faces


def _edge_in_face(face, edge):
    for e in face.Edges:
        if e.isSame(edge):
            return e
    raise BlendError("edge not found in its face")


def _inward_direction(face, edge, point, tangent, normal):
    """Direction from the edge into ``face`` at ``point``: outward normal x oriented tangent
    (the face's material lies to the left of its boundary seen from outside). The edge's
    orientation in ``face.Edges`` already includes the face's own orientation."""
    fe = _edge_in_face(face, edge)
    sign = 1.0 if fe.Orientation == "Forward" else -1.0
    d = np.cross(normal, sign * tangent)
    d = d / np.linalg.norm(d)
    # a check on the face itself, where the face is large enough to tell: probes a small step
    # either side, projected back onto the surface
    step = 1e-3 * max(1.0, float(edge.Length))
    surf = face.Surface

    def on_face(q):
        u, v = surf.parameter(vec(q))
        return bool(face.isInside(surf.value(u, v), 1e-6, True))

    inside = on_face(point + step * d)
    outside = on_face(point - step * d)
    if outside and not inside:
        d = -d
    return d


def _smoothstep(x):
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


class _SectionSolver:
    """Solves the ball at positions s along the edge, with continuation between samples."""

    def __init__(self, curve, eva, evb, side, law, plane_ends, name):
        self.curve = curve
        self.eva = eva
        self.evb = evb
        self.side = side
        self.law = law
        self.plane_ends = plane_ends  # (m0 or None, m1 or None): end-section plane normals
        self.name = name
        self.t0 = curve.tangent(0.0)
        self.t1 = curve.tangent(1.0)
        self.shift = 0.0

    def plane_normal(self, s):
        t = self.curve.tangent(s)
        m0, m1 = self.plane_ends
        if m0 is not None:
            t = t + (1.0 - _smoothstep(s / 0.5)) * (m0 - self.t0)
        if m1 is not None:
            t = t + (1.0 - _smoothstep((1.0 - s) / 0.5)) * (m1 - self.t1)
        return t / np.linalg.norm(t)

    def solve(self, s, start: BallSection | None = None, radius=None):
        s_blend = s
        if self.curve.closed:
            # closed edges: the blend's v = 0 may be moved to where the contacts cross a seam
            s = (s + self.shift) % 1.0
        p = self.curve.point(s)
        m = self.plane_normal(s)
        r = float(self.law(s)) if radius is None else radius
        s = s_blend
        try:
            if start is None:
                uva = self.eva.parameters(p)
                uvb = self.evb.parameters(p)
                return solve_section(self.eva, self.evb, p, m, r, self.side, uva, uvb)
            try:
                return solve_section(
                    self.eva,
                    self.evb,
                    p,
                    m,
                    r,
                    self.side,
                    start.uv_a,
                    start.uv_b,
                    refine_start=False,
                )
            except RollingBallError:
                uva = self.eva.parameters(p)
                uvb = self.evb.parameters(p)
                return solve_section(self.eva, self.evb, p, m, r, self.side, uva, uvb)
        except RollingBallError as err:
            if err.reason == "degenerate":
                raise BlendError(
                    f"{self.name}: the faces are tangent at {100 * s:.0f}% of the edge; there is "
                    "no crease to blend",
                    place=self.name,
                ) from err
            raise BlendError(
                f"{self.name}: the rolling ball of radius {r:g} mm has no solution at "
                f"{100 * s:.0f}% of the edge ({err})",
                place=self.name,
            ) from err


def _arc_rows(sections):
    """Homogeneous arc poles: (k, 3, 4) float64 = (w P, w) for the 3 poles of each section."""
    rows = np.zeros((len(sections), 3, 4))
    for i, sec in enumerate(sections):
        arc = circular_arc(sec.centre, sec.contact_a, sec.contact_b)
        rows[i, :, :3] = arc.poles * arc.weights[:, None]
        rows[i, :, 3] = arc.weights
    return rows


def _interpolate(points, params, closed):
    c = Part.BSplineCurve()
    pts = [vec(p) for p in points]
    if closed:
        c.interpolate(
            Points=pts, Parameters=list(params) + [1.0], PeriodicFlag=True, Tolerance=1e-9
        )
    else:
        c.interpolate(Points=pts, Parameters=list(params), Tolerance=1e-9)
    return c


FIT_DEGREE = 5  # along the edge; the errors of the fit fall as h^(degree + 1)


def fit_blend_surface(
    positions, sections, closed, length, degree: int = FIT_DEGREE
) -> Part.BSplineSurface:
    """Rational surface through the section arcs: degree 2 across, ``degree`` along (v = s).

    The homogeneous arc poles ``(w P, w)`` of all sections are interpolated at once along v
    (kernel ``interpolate_open`` / ``interpolate_periodic``: one knot vector for every row, so
    the rows make one rational surface). Degree 3 uses OCCT's interpolation instead.
    """
    positions = np.asarray(positions, dtype=float)
    if degree == 3:
        return _fit_cubic_occt(positions, sections, closed, length)
    rows = _arc_rows(sections)  # (k, 3, 4)
    data = rows.reshape(len(sections), 12)
    if closed:
        p = degree if degree % 2 == 1 else degree - 1
        p = min(p, len(positions) - 1 - (len(positions) % 2 == 0))
        hom = interpolate_periodic(positions, data, p).reshape(-1, 3, 4)
        knots = list(positions) + [positions[0] + 1.0]
        mults = [1] * len(knots)
    else:
        full, hom = interpolate_open(positions, data, degree)
        hom = hom.reshape(-1, 3, 4)
        p = len(full) - hom.shape[0] - 1
        knots, mults = [], []
        for x in full:
            if knots and abs(x - knots[-1]) <= 1e-15:
                mults[-1] += 1
            else:
                knots.append(float(x))
                mults.append(1)
    w = hom[:, :, 3]
    if np.any(w <= 0.0):
        raise BlendError("the blend weights turned negative; more samples are needed")
    poles = hom[:, :, :3] / w[:, :, None]
    surf = Part.BSplineSurface()
    surf.buildFromPolesMultsKnots(
        [[vec(poles[i, j]) for i in range(poles.shape[0])] for j in range(3)],
        [3, 3],
        mults,
        [0.0, 1.0],
        knots,
        False,
        closed,
        2,
        p,
        [[float(w[i, j]) for i in range(w.shape[0])] for j in range(3)],
    )
    return surf


def _fit_cubic_occt(positions, sections, closed, length) -> Part.BSplineSurface:
    """The cubic fit with OCCT's interpolation (``GeomAPI_Interpolate``), row by row."""
    rows = _arc_rows(sections)
    pole_rows = []
    weight_rows = []
    ref = None
    for j in range(3):
        cp = _interpolate(rows[:, j, :3], positions, closed)
        wpts = np.stack([rows[:, j, 3], positions * length, np.zeros(len(positions))], axis=1)
        cw = _interpolate(wpts, positions, closed)
        knots = (tuple(cp.getKnots()), tuple(cp.getMultiplicities()), cp.Degree)
        if knots != (tuple(cw.getKnots()), tuple(cw.getMultiplicities()), cw.Degree):
            raise BlendError("internal: the weight and pole interpolations disagree")
        ref = ref or knots
        hp = np.array([arr(p) for p in cp.getPoles()])
        hw = np.array([p.x for p in cw.getPoles()])
        if np.any(hw <= 0.0):
            raise BlendError("the blend weights turned negative; more samples are needed")
        pole_rows.append(hp / hw[:, None])
        weight_rows.append(hw)
    vknots, vmults, vdeg = ref
    surf = Part.BSplineSurface()
    surf.buildFromPolesMultsKnots(
        [[vec(p) for p in row] for row in pole_rows],
        [3, 3],
        list(vmults),
        [0.0, 1.0],
        list(vknots),
        False,
        closed,
        2,
        vdeg,
        [[float(w) for w in row] for row in weight_rows],
    )
    return surf


def _arc_distance(points, sec):
    """Distance of points (k, 3) to the true section arc (full circle of the arc's plane)."""
    c = sec.centre
    ra = sec.contact_a - c
    rb = sec.contact_b - c
    nrm = np.cross(ra, rb)
    nrm /= np.linalg.norm(nrm)
    d = points - c
    inplane = d - np.outer(d @ nrm, nrm)
    length = np.linalg.norm(inplane, axis=1, keepdims=True)
    nearest = c + inplane / np.where(length > 0, length, 1.0) * sec.radius
    return np.linalg.norm(points - nearest, axis=1)


def _measure(surf, v, sec, u_samples=9):
    """(position error mm, contact error mm, G1 angle deg) of the surface at v vs section sec."""
    us = np.linspace(0.0, 1.0, u_samples)
    pts = np.array([arr(surf.value(float(u), float(v))) for u in us])
    pos = float(np.max(_arc_distance(pts, sec)))
    ca = float(np.linalg.norm(pts[0] - sec.contact_a))
    cb = float(np.linalg.norm(pts[-1] - sec.contact_b))
    na = arr(surf.normal(0.0, float(v)))
    nb = arr(surf.normal(1.0, float(v)))
    ang_a = math.degrees(math.acos(min(1.0, abs(float(np.dot(na, sec.normal_a))))))
    ang_b = math.degrees(math.acos(min(1.0, abs(float(np.dot(nb, sec.normal_b))))))
    return pos, max(ca, cb), max(ang_a, ang_b)


def build_edge_blend(
    shape,
    edge_name: str,
    radius_law: RadiusLaw,
    *,
    tolerance: float = 1e-4,
    setbacks: dict | None = None,
    angle_tolerance_deg: float = 0.01,
    joints: dict | None = None,
) -> EdgeBlend:
    """Build the rolling-ball blend of ``edge_name`` of ``shape``.

    setbacks: {vertex name: setback mm} for the ends that stop at a setback (the vertex blender's
    ends); the other ends of an open edge meet their end face.
    joints: {vertex name: TangentJoint} for the ends where the blend continues into the blend of
    the next edge of a tangent chain (:func:`tangent_joint`): no setback; the blend ends on the
    ball it shares with the next piece, exactly at the vertex's cross-section plane (normal to
    the common tangent) where the smooth edges at the vertex lie in that plane, else where its
    contact crosses them (:func:`_joint_position`). Raises BlendError naming the edge and the
    reason.
    """
    setbacks = setbacks or {}
    joints = joints or {}
    index = int(edge_name[4:]) - 1
    edge = shape.Edges[index]
    face_a, face_b = _faces_of_edge(shape, edge, edge_name)
    name_a = element_name(shape, face_a, "Face")
    name_b = element_name(shape, face_b, "Face")
    curve = EdgeCurve(edge)
    closed = curve.closed
    eva = FaceEvaluator(face_a, name_a)
    evb = FaceEvaluator(face_b, name_b)

    # convexity and crease angle at the middle of the edge
    s_mid = 0.5
    p_mid = curve.point(s_mid)
    t_mid = curve.tangent(s_mid)
    na = eva.normal(*eva.parameters(p_mid))
    nb = evb.normal(*evb.parameters(p_mid))
    crease = math.degrees(math.acos(min(1.0, max(-1.0, float(np.dot(na, nb))))))
    if crease < TANGENT_FACES_DEG:
        raise BlendError(
            f"{edge_name}: {name_a} and {name_b} are tangent along it (crease {crease:.3f} deg); "
            "there is nothing to blend",
            place=edge_name,
        )
    d_b = _inward_direction(face_b, edge, p_mid, t_mid, nb)
    side = ball_side(na, d_b)
    convex = side < 0

    # ends: "setback" (the vertex blender's), "cap" (one planar end face containing both face
    # normals: the end section lies in it exactly) or "trim" (anything else: the blend runs past
    # the end and is trimmed by the end faces)
    plane_ends = [None, None]
    end_info = [None, None]
    s_range = [0.0, 1.0]
    verts = []
    if not closed:
        for t_end in (edge.FirstParameter, edge.LastParameter):
            p_end = edge.valueAt(t_end)
            verts.append(min(edge.Vertexes, key=lambda vx, p=p_end: (vx.Point - p).Length))
        for k, vx in enumerate(verts):
            vname = element_name(shape, vx, "Vertex")
            if vname in joints:
                end_info[k] = ("joint", vname, joints[vname])
                continue
            if vname in setbacks:
                end_info[k] = ("setback", vname, float(setbacks[vname]))
                continue
            end_info[k] = _classify_end(
                shape,
                edge_name,
                vx,
                vname,
                k,
                face_a,
                face_b,
                eva,
                evb,
                curve,
                convex,
                radius_law,
            )
            if end_info[k][0] == "cap":
                plane_ends[k] = end_info[k][3]
        for k in (0, 1):
            if end_info[k][0] == "setback":
                s_range[k] = _setback_position(curve, verts[k], end_info[k][2], k, edge_name)
    solver = _SectionSolver(curve, eva, evb, side, radius_law, plane_ends, edge_name)
    for k in (0, 1):
        if end_info[k] is not None and end_info[k][0] == "trim":
            s_range[k] = _extension(solver, end_info[k][2], k, edge_name)
        elif end_info[k] is not None and end_info[k][0] == "joint":
            s_range[k] = _joint_position(
                solver, shape, end_info[k][2], k, name_a, name_b, radius_law, edge_name
            )

    def inside(sec):
        """True where the section lies before every trimmed end (on the base faces)."""
        for k in (0, 1):
            info = end_info[k]
            if info is not None and info[0] == "trim":
                g = info[2].g
                if max(g(x) for x in _section_points(sec)) >= 0.0:
                    return False
        return True

    fit_tol = 0.2 * tolerance
    revolved = None
    if closed and radius_law.is_constant:
        axis = _common_axis(edge, face_a, face_b)
        if axis is not None:
            revolved = _revolved_blend(
                solver,
                axis,
                edge_name,
                fit_tol,
                angle_tolerance_deg,
                shape,
                eva,
                evb,
                face_a,
                face_b,
                end_info,
                radius_law,
            )
    if revolved is not None:
        surf, positions, sections, worst = revolved
    else:
        # initial samples
        span = s_range[1] - s_range[0]
        # about one sample per two radii to start with (the quintic fit and the refinement
        # add what the surface needs); every final section is checked against the faces below
        r_max = max(radius_law.max_radius, 1e-9)
        n0 = max(5, int(math.ceil(span * curve.length / (2.0 * r_max))) + 1)
        n0 = min(n0, 25)
        if closed:
            n0 = max(n0, 10)
            positions = list(np.linspace(0.0, 1.0, n0 + 1)[:-1])
        else:
            positions = list(np.linspace(s_range[0], s_range[1], n0))
        sections = []
        prev = None
        for s in positions:
            prev = solver.solve(s, prev)
            sections.append(prev)
        if closed:
            shift = _seam_crossing(solver, positions, sections, edge_name)
            if shift is not None:
                solver.shift = shift
                sections = []
                prev = None
                for s in positions:
                    prev = solver.solve(s, prev)
                    sections.append(prev)
        _check_fit(
            shape,
            edge_name,
            solver,
            sections,
            positions,
            eva,
            evb,
            face_a,
            face_b,
            closed,
            end_info,
            radius_law,
            inside,
        )

        surf = None
        worst = (0.0, 0.0, 0.0)
        for _round in range(MAX_ROUNDS):
            surf = fit_blend_surface(np.array(positions), sections, closed, curve.length)
            bounds = list(positions) + ([1.0] if closed else [])
            new_pos = []
            new_sec = []
            worst = (0.0, 0.0, 0.0)
            for i in range(len(bounds) - 1):
                s = 0.5 * (bounds[i] + bounds[i + 1])
                sec = solver.solve(s, sections[i])
                err = _measure(surf, s, sec)
                worst = tuple(max(a, b) for a, b in zip(worst, err, strict=True))
                if err[0] > fit_tol or err[1] > fit_tol or err[2] > angle_tolerance_deg:
                    new_pos.append(s)
                    new_sec.append(sec)
            if not new_pos:
                break
            if len(positions) + len(new_pos) > MAX_SECTIONS:
                log.warning("%s: stopped refining at %d sections", edge_name, len(positions))
                break
            merged = sorted(
                zip(positions + new_pos, sections + new_sec, strict=True), key=lambda x: x[0]
            )
            positions = [x[0] for x in merged]
            sections = [x[1] for x in merged]
        if len(sections) > n0:
            _check_fit(
                shape,
                edge_name,
                solver,
                sections,
                positions,
                eva,
                evb,
                face_a,
                face_b,
                closed,
                end_info,
                radius_law,
                inside,
            )

    # trimmed ends: the blend's end curves on the end faces, and where the contacts stop
    trims = [None, None]
    contact_v = [[positions[0], positions[-1]], [positions[0], positions[-1]]]  # [a|b][end]
    for k in (0, 1):
        if end_info[k] is not None and end_info[k][0] == "trim":
            v_in = _last_inside(positions, sections, inside, k)
            trims[k] = _trim_end(surf, end_info[k][2], v_in, positions[-k], tolerance, edge_name)
            contact_v[0][k] = trims[k].v_a
            contact_v[1][k] = trims[k].v_b
    if closed:
        v0, v1 = 0.0, 1.0
        contact_a = Part.Edge(surf.uIso(0.0))
        contact_b = Part.Edge(surf.uIso(1.0))
    else:
        v0 = min(contact_v[0][0], contact_v[1][0])
        v1 = max(contact_v[0][1], contact_v[1][1])
        contact_a = Part.Edge(surf.uIso(0.0), contact_v[0][0], contact_v[0][1])
        contact_b = Part.Edge(surf.uIso(1.0), contact_v[1][0], contact_v[1][1])
    if any(t is not None for t in trims):
        boundary = [contact_a, contact_b]
        for k in (0, 1):
            if trims[k] is not None:
                boundary.extend(trims[k].pieces)
            else:
                boundary.append(Part.Edge(surf.vIso(positions[-k])))
        try:
            face = rebuild_face(Part.Face(surf), boundary)
        except BlendError as err:
            raise BlendError(
                f"{edge_name}: the blend face could not be trimmed by its end faces ({err})",
                place=edge_name,
            ) from err
    else:
        face = Part.Face(surf)
    blend = EdgeBlend(
        edge=edge_name,
        face_a=name_a,
        face_b=name_b,
        convex=convex,
        surface=surf,
        face=face,
        contact_a=contact_a,
        contact_b=contact_b,
        v_range=(v0, v1),
        closed=closed,
        positions=np.array(positions),
        sections=sections,
        info={
            "poles": (surf.NbUPoles, surf.NbVPoles),
            "degree": (surf.UDegree, surf.VDegree),
            "sections": len(positions),
            "fit_error_mm": worst[0],
            "contact_error_mm": worst[1],
            "contact_angle_deg": worst[2],
            "convex": convex,
            "ends": [None if e is None else e[0] for e in end_info],
            "closed_start": solver.shift,  # edge position of v = 0 (closed edges)
        },
    )
    if not closed:
        nurbs = None
        for k in (0, 1):
            kind = end_info[k][0]
            sec = sections[0] if k == 0 else sections[-1]
            if kind == "cap":
                vname, cap = end_info[k][1], end_info[k][2]
                arc_edge = Part.Edge(surf.vIso(positions[0] if k == 0 else positions[-1]))
                ea = _shared_edge(shape, face_a, cap, verts[k])
                eb = _shared_edge(shape, face_b, cap, verts[k])
                extend = []
                for e, pt, fname in ((ea, sec.contact_a, name_a), (eb, sec.contact_b, name_b)):
                    ext = _extension_segment(e, pt, verts[k], tolerance)
                    if ext is None:
                        _check_on_edge(e, pt, verts[k], edge_name, fname, radius_law, tolerance)
                    extend.append(ext)
                blend.cuts.append(
                    EndCut(
                        vertex=vname,
                        cap_face=element_name(shape, cap, "Face"),
                        edge_a=element_name(shape, ea, "Edge"),
                        edge_b=element_name(shape, eb, "Edge"),
                        point_a=sec.contact_a,
                        point_b=sec.contact_b,
                        arc=arc_edge,
                        extend_a=extend[0],
                        extend_b=extend[1],
                        beyond_a=name_a,
                        beyond_b=name_b,
                    )
                )
            elif kind == "trim":
                trim = trims[k]
                end = end_info[k][2]
                names = [name_a] + [c.name for c in end.caps] + [name_b]
                extend = []
                for i, (e, pt) in enumerate(zip(end.edges, trim.points, strict=True)):
                    ext = _extension_segment(e, pt, verts[k], tolerance)
                    if ext is None:
                        _check_on_edge(e, pt, verts[k], edge_name, names[i], radius_law, tolerance)
                    extend.append(ext)
                for i, cap in enumerate(end.caps):
                    blend.cuts.append(
                        EndCut(
                            vertex=end_info[k][1],
                            cap_face=cap.name,
                            edge_a=element_name(shape, end.edges[i], "Edge"),
                            edge_b=element_name(shape, end.edges[i + 1], "Edge"),
                            point_a=trim.points[i],
                            point_b=trim.points[i + 1],
                            arc=trim.pieces[i],
                            trimmed=True,
                            extend_a=extend[i],
                            extend_b=extend[i + 1],
                            beyond_a=names[i],
                            beyond_b=names[i + 2],
                        )
                    )
            elif kind == "joint":
                joint = end_info[k][2]
                vname = end_info[k][1]
                blend.joint_sections[vname] = sec
                for ename, faces in joint.smooth_edges:
                    if name_a in faces:
                        blend.joint_cuts.append((vname, ename, sec.contact_a))
                    elif name_b in faces:
                        blend.joint_cuts.append((vname, ename, sec.contact_b))
            else:
                nurbs = nurbs or blend.nurbs
                blend.ends.append(
                    BlendEnd(
                        edge=edge_name,
                        vertex=end_info[k][1],
                        setback=end_info[k][2],
                        surface=nurbs,
                        v_end=positions[0] if k == 0 else positions[-1],
                        towards_vertex=-1 if k == 0 else 1,
                        face_a=name_a,
                        face_b=name_b,
                        convex=convex,
                        radius=sec.radius,
                    )
                )
    log.info("%s: %s", edge_name, blend.info)
    return blend


# ---------------------------------------------------------------------------------------------
# tangent chains


@dataclass
class TangentJoint:
    """A vertex where two blended edges continue each other tangentially and the base faces on
    each side are tangent-continuous (G1) across it: the two blends share a cross-section there
    (in the vertex's normal plane, or where the contacts cross the smooth edges between the
    paired faces), so each ends on it and they meet G1 without a corner.

    pairs: ((face of edges[0], face of edges[1]), ...) the faces on each side, paired (the same
        face twice where one face carries both edges). angles: normal angle (deg) across each
        pair at the vertex. smooth_edges: [(edge name, (face, face))] the unblended edges at the
        vertex (the smooth edges between the paired faces): each is cut where the contact curve
        on its faces crosses it.
    """

    vertex: str
    edges: tuple
    pairs: tuple
    angles: tuple
    smooth_edges: list


def _unit_tangent_away(edge, vertex) -> np.ndarray:
    """Unit tangent of ``edge`` at its end ``vertex``, pointing away from the vertex."""
    p = vertex.Point
    first = (edge.valueAt(edge.FirstParameter) - p).Length
    last = (edge.valueAt(edge.LastParameter) - p).Length
    t = edge.FirstParameter if first <= last else edge.LastParameter
    d = arr(edge.tangentAt(t))
    d /= max(float(np.linalg.norm(d)), 1e-300)
    return d if first <= last else -d


def tangent_pairs(shape, names, angle_deg: float = CHAIN_ANGLE_DEG) -> dict:
    """{vertex name: [(edge, edge), ...]} for the vertices where two of the open edges ``names``
    continue each other (tangents within ``angle_deg``)."""
    at_vertex = {}
    for n in names:
        e = shape.Edges[int(n[4:]) - 1]
        if e.isClosed():
            continue
        for vx in e.Vertexes:
            vname = element_name(shape, vx, "Vertex")
            at_vertex.setdefault(vname, (vx, []))[1].append(n)
    out = {}
    for vname, (vx, es) in at_vertex.items():
        for i in range(len(es)):
            for j in range(i + 1, len(es)):
                ta = _unit_tangent_away(shape.Edges[int(es[i][4:]) - 1], vx)
                tb = _unit_tangent_away(shape.Edges[int(es[j][4:]) - 1], vx)
                angle = math.degrees(math.acos(max(-1.0, min(1.0, float(-ta @ tb)))))
                if angle < angle_deg:
                    out.setdefault(vname, []).append((es[i], es[j]))
    return out


def chain_continuations(shape, names, angle_deg: float = CHAIN_ANGLE_DEG) -> dict:
    """{edge name: the edge of ``names`` it continues} for the sharp edges that continue the
    edges ``names`` tangentially through a vertex, followed along the chain as Part Fillet does
    (an edge is taken where it is the only edge at the vertex tangent to the one before, and
    the faces on each side are G1 across the vertex: :func:`tangent_joint`)."""
    names = list(names)
    taken = set(names)
    out = {}
    todo = list(names)
    while todo:
        n = todo.pop()
        e = shape.Edges[int(n[4:]) - 1]
        if e.isClosed():
            continue
        for vx in e.Vertexes:
            t = _unit_tangent_away(e, vx)
            found = []
            for other in _unique_edges(shape, vx):
                if other.isSame(e) or other.isClosed():
                    continue
                to = _unit_tangent_away(other, vx)
                angle = math.degrees(math.acos(max(-1.0, min(1.0, float(-t @ to)))))
                if angle < angle_deg:
                    found.append(element_name(shape, other, "Edge"))
            if len(found) != 1 or found[0] in taken or not _is_sharp(shape, found[0]):
                continue
            try:  # only through joints a chain can be blended through (G1 faces across)
                tangent_joint(shape, element_name(shape, vx, "Vertex"), n, found[0])
            except BlendError:
                continue
            taken.add(found[0])
            out[found[0]] = n
            todo.append(found[0])
    return out


def _unique_edges(shape, vertex):
    out = []
    for e in shape.ancestorsOfType(vertex, Part.Edge):
        if not any(e.isSame(g) for g in out):
            out.append(e)
    return out


def _is_sharp(shape, name) -> bool:
    """True if the faces of edge ``name`` meet at a crease of TANGENT_FACES_DEG or more (at the
    edge's middle); False for seams, free edges and smooth edges."""
    edge = shape.Edges[int(name[4:]) - 1]
    try:
        faces = _faces_of_edge(shape, edge, name)
    except BlendError:
        return False
    p = edge.valueAt(0.5 * (edge.FirstParameter + edge.LastParameter))
    na, nb = (_normal_at(f, p) for f in faces)
    crease = math.degrees(math.acos(max(-1.0, min(1.0, float(na @ nb)))))
    return crease >= TANGENT_FACES_DEG


def _joint_position(solver, shape, joint, k, name_a, name_b, law, name) -> float:
    """Position s near end k where this blend hands over to the next piece of its chain: where
    its contact curve crosses the smooth edge between the paired faces at the joint (there the
    ball touching one face touches the other at the same point, so both pieces share it). That
    is s = k exactly where the smooth edge lies in the vertex's normal plane (an extruded slot or
    outline); elsewhere (a variable-radius fillet's seam, leaning off the normal plane) the piece
    ends a little before the vertex or runs on past it on its extended edge and faces. Every
    smooth edge of the joint must be crossed at the same place."""
    crossings = []
    for ename, faces in joint.smooth_edges:
        if name_a in faces:
            key = "contact_a"
        elif name_b in faces:
            key = "contact_b"
        else:
            continue
        curve = shape.Edges[int(ename[4:]) - 1].Curve

        def side(s, key=key, curve=curve):
            sec = solver.solve(s)
            c = getattr(sec, key)
            n = sec.normal_a if key == "contact_a" else sec.normal_b
            t = float(curve.parameter(vec(c)))
            q = arr(curve.value(t))
            h = 1e-6 * max(1.0, abs(t))
            et = arr(curve.value(t + h)) - arr(curve.value(t - h))
            across = np.cross(n, et / np.linalg.norm(et))
            return float((c - q) @ across)

        f0 = side(float(k))
        scale = 1e-9 * max(1.0, float(law(float(k))))
        if abs(f0) <= scale:
            crossings.append(float(k))
            continue
        step = 0.125 * float(law(float(k))) / solver.curve.length
        found = None
        for _ in range(6):
            for s in (k - step if k == 1 else k + step, k + step if k == 1 else k - step):
                if not -0.5 <= s <= 1.5 or (k == 0 and s >= 0.5) or (k == 1 and s <= 0.5):
                    continue
                fs = side(s)
                if fs * f0 <= 0.0:
                    found = _illinois(side, float(k), s, f0, fs, tol=1e-14)
                    break
            if found is not None:
                break
            step *= 2.0
        if found is None:
            raise BlendError(
                f"{joint.vertex}: the contact of the {name} blend does not cross the smooth "
                f"edge {ename} near the tangent joint; the chain cannot be handed over there",
                place=joint.vertex,
            )
        crossings.append(found)
    if not crossings:
        return float(k)
    if max(crossings) - min(crossings) > 1e-9:
        edges = ", ".join(e for e, _ in joint.smooth_edges)
        raise BlendError(
            f"{joint.vertex}: the contacts of the {name} blend cross the smooth edges {edges} at "
            "different places near the tangent joint; the chain cannot be handed over at one "
            "section there",
            place=joint.vertex,
        )
    return crossings[0]


def _normal_at(face, point) -> np.ndarray:
    u, v = face.Surface.parameter(point)
    return arr(face.normalAt(u, v))


def tangent_joint(shape, vname: str, edge1: str, edge2: str, blended=()) -> TangentJoint:
    """Check that the blends of ``edge1`` and ``edge2`` (tangent at ``vname``) can run through
    the vertex as one chain, and return the joint; raise BlendError naming the vertex if not.

    Needs: the faces of the two edges pair up across the vertex (the same face, or two faces
    whose normals at the vertex differ by less than JOINT_FACE_DEG); every other edge at the
    vertex unblended and between the two faces of a pair (a smooth edge); ``blended`` names the
    blended edges (another blended edge at the vertex is refused).
    """
    vx = shape.Vertexes[int(vname[6:]) - 1]
    e1 = shape.Edges[int(edge1[4:]) - 1]
    e2 = shape.Edges[int(edge2[4:]) - 1]
    f1 = _faces_of_edge(shape, e1, edge1)
    f2 = _faces_of_edge(shape, e2, edge2)
    n1 = [_normal_at(f, vx.Point) for f in f1]
    n2 = [_normal_at(f, vx.Point) for f in f2]

    def angle(a, b):
        return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b)))))

    best = None
    for order in ((0, 1), (1, 0)):
        angles = []
        for i, j in zip((0, 1), order, strict=True):
            angles.append(0.0 if f1[i].isSame(f2[j]) else angle(n1[i], n2[j]))
        if best is None or max(angles) < max(best[1]):
            best = (order, angles)
    order, angles = best
    names1 = [element_name(shape, f, "Face") for f in f1]
    names2 = [element_name(shape, f2[j], "Face") for j in order]
    lead = f"{vname}: the blends of {edge1} and {edge2} continue each other tangentially there"
    for i in (0, 1):
        if angles[i] > JOINT_FACE_DEG:
            raise BlendError(
                f"{lead}, but {names1[i]} and {names2[i]} are not tangent across it (their "
                f"normals differ by {angles[i]:.3g} deg); a chain is blended through a vertex "
                "only where the faces on each side continue each other smoothly (blend the "
                "edges in separate features, or leave one of them sharp)",
                place=vname,
            )
    pairs = tuple((names1[i], names2[i]) for i in (0, 1))
    smooth = []
    for i, e in enumerate(shape.Edges):
        ename = f"Edge{i + 1}"
        if ename in (edge1, edge2) or not any(v.isSame(vx) for v in e.Vertexes):
            continue
        if ename in blended:
            raise BlendError(
                f"{lead}, and the blended edge {ename} meets them there; a tangent chain and "
                "another blended edge at one vertex are not supported",
                place=vname,
            )
        faces = {element_name(shape, f, "Face") for f in _unique_faces(shape, e)}
        pair = next((p for p in pairs if faces == set(p) and p[0] != p[1]), None)
        if pair is None:
            raise BlendError(
                f"{lead}, but {ename} ({', '.join(sorted(faces))}) also meets there; a tangent "
                "joint needs the vertex to hold only the two edges and the smooth edges between "
                "their faces",
                place=vname,
            )
        smooth.append((ename, pair))
    return TangentJoint(
        vertex=vname,
        edges=(edge1, edge2),
        pairs=pairs,
        angles=tuple(angles),
        smooth_edges=smooth,
    )


# ---------------------------------------------------------------------------------------------
# ends


class _CapSide:
    """Signed distance to an end face's surface, positive beyond the end (outside the blend)."""

    def __init__(self, face, name, inner_point, edge_name, vname):
        self.face = face
        self.name = name
        self.surface = face.Surface
        self.plane = isinstance(self.surface, Part.Plane)
        self.kind = "plane" if self.plane else None
        if self.plane:
            self.origin = arr(self.surface.Position)
            self.axis = arr(self.surface.Axis)
        elif isinstance(self.surface, (Part.Cylinder, Part.Sphere)):
            # analytic signed distances (up to the sign fixed below by the inner point)
            self.kind = "cylinder" if isinstance(self.surface, Part.Cylinder) else "sphere"
            self.origin = arr(self.surface.Center)
            self.axis = arr(self.surface.Axis)
            self.axis /= np.linalg.norm(self.axis)
            self.r = float(self.surface.Radius)
        self.sign = 1.0
        g0 = self.g(inner_point)
        if abs(g0) < 1e-9:
            raise BlendError(
                f"{edge_name}: the edge runs along the end face {name} at {vname}",
                place=vname,
            )
        self.sign = -1.0 if g0 > 0.0 else 1.0

    def g(self, x) -> float:
        x = np.asarray(x, dtype=float)
        if self.kind == "plane":
            return self.sign * float((x - self.origin) @ self.axis)
        if self.kind is not None:
            d = x - self.origin
            if self.kind == "cylinder":
                d = d - float(d @ self.axis) * self.axis
            return self.sign * (math.sqrt(float(d @ d)) - self.r)
        u, v = self._foot(x)
        p = arr(self.surface.value(u, v))
        n = arr(self.surface.normal(u, v))
        return self.sign * float((x - p) @ n)

    _uv = None

    def _foot(self, x):
        """Parameters of the foot of x on the cap surface: Gauss-Newton from the last foot (the
        points asked for lie along the end curve, close to each other); OCCT's projection for
        the first point and wherever the iteration does not settle."""
        s = self.surface
        if self._uv is not None:
            u, v = self._uv
            for _ in range(40):
                p = arr(s.value(u, v))
                du = arr(s.getDN(u, v, 1, 0))
                dv = arr(s.getDN(u, v, 0, 1))
                d = x - p
                a11, a12, a22 = float(du @ du), float(du @ dv), float(dv @ dv)
                det = a11 * a22 - a12 * a12
                if det <= 1e-300:
                    break
                b1, b2 = float(du @ d), float(dv @ d)
                su = (a22 * b1 - a12 * b2) / det
                sv = (a11 * b2 - a12 * b1) / det
                u, v = u + su, v + sv
                if math.sqrt(max(a11 * su * su + 2 * a12 * su * sv + a22 * sv * sv, 0.0)) < 1e-12:
                    self._uv = (u, v)
                    return u, v
        u, v = s.parameter(vec(x))
        self._uv = (u, v)
        return u, v


@dataclass
class _TrimSpec:
    """An end met by one or more end faces: caps ordered from face A's side to face B's, and
    the shape edges the end curve crosses: [A|cap0, cap0|cap1, ..., cap_last|B]."""

    caps: list
    edges: list
    mode: str = "max"  # "max": the end faces meet at convex edges, "min": at concave edges

    def g(self, x) -> float:
        """> 0 beyond the end: beyond any end face where they meet at convex edges (the solid is
        the intersection of their half-spaces there, and the single-face case), beyond all of
        them where they meet at concave edges (the union)."""
        values = [c.g(x) for c in self.caps]
        return max(values) if self.mode == "max" else min(values)


@dataclass
class _Trim:
    v_a: float  # v where the contact on A meets the end
    v_b: float
    pieces: list  # Part.Edge per cap, in cap order (from A's side to B's)
    points: list  # (3,) points on spec.edges: the contact ends and the cap-cap junctions


def _unique_faces(shape, sub):
    out = []
    for f in shape.ancestorsOfType(sub, Part.Face):
        if not any(f.isSame(g) for g in out):
            out.append(f)
    return out


def _edge_between(shape, f1, f2, vertex):
    for e in f1.Edges:
        if any(v.isSame(vertex) for v in e.Vertexes) and any(e.isSame(g) for g in f2.Edges):
            for se in shape.Edges:
                if se.isSame(e):
                    return se
    return None


def _classify_end(shape, edge_name, vx, vname, k, face_a, face_b, eva, evb, curve, convex, law):
    """("cap", vname, face, plane normal) or ("trim", vname, _TrimSpec) for an unblended end."""
    caps = [f for f in _unique_faces(shape, vx) if not f.isSame(face_a) and not f.isSame(face_b)]
    if not caps:
        raise BlendError(f"{edge_name}: its end at {vname} meets no end face", place=vname)
    pv = arr(vx.Point)
    t_end = curve.tangent(float(k))
    if len(caps) == 1 and _is_planar(caps[0]):
        cap = caps[0]
        m = arr(cap.normalAt(*cap.Surface.parameter(vx.Point)))
        na = eva.normal(*eva.parameters(pv))
        nb = evb.normal(*evb.parameters(pv))
        if abs(float(m @ na)) < 1e-7 and abs(float(m @ nb)) < 1e-7:
            if float(m @ t_end) < 0:
                m = -m
            if float(m @ t_end) >= 0.2:
                return ("cap", vname, cap, m)
    # the caps in order around the vertex, from the one sharing an edge with A to B's
    chain = []
    edges = []
    current = face_a
    left = list(caps)
    while left:
        nxt = None
        for c in left:
            e = _edge_between(shape, current, c, vx)
            if e is not None:
                nxt = (c, e)
                break
        if nxt is None:
            break
        chain.append(nxt[0])
        edges.append(nxt[1])
        left = [c for c in left if not c.isSame(nxt[0])]
        current = nxt[0]
    e_last = _edge_between(shape, current, face_b, vx) if chain else None
    if left or e_last is None:
        raise BlendError(
            f"{edge_name}: the {len(caps)} end faces at {vname} do not form one chain from "
            f"{eva.name} to {evb.name} around the vertex",
            place=vname,
        )
    edges.append(e_last)
    mode = "max"
    if len(chain) > 1:
        kinds = {_is_convex(shape, e, chain[i], chain[i + 1]) for i, e in enumerate(edges[1:-1])}
        if len(kinds) > 1:
            raise BlendError(
                f"{edge_name}: the end faces at {vname} meet at both convex and concave edges; "
                "such ends are not supported",
                place=vname,
            )
        mode = "max" if kinds == {True} else "min"
    r_end = float(law(float(k)))
    d_in = min(r_end, 0.5 * curve.length)
    inner = curve.point(d_in / curve.length if k == 0 else 1.0 - d_in / curve.length)
    sides = [_CapSide(c, element_name(shape, c, "Face"), inner, edge_name, vname) for c in chain]
    return ("trim", vname, _TrimSpec(sides, edges, mode))


def _is_convex(shape, edge, f1, f2) -> bool:
    """True if the edge between faces f1 and f2 is convex (at its middle)."""
    curve = EdgeCurve(edge)
    p = curve.point(0.5)
    t = curve.tangent(0.5)
    ev1 = FaceEvaluator(f1)
    ev2 = FaceEvaluator(f2)
    n1 = ev1.normal(*ev1.parameters(p))
    n2 = ev2.normal(*ev2.parameters(p))
    return ball_side(n1, _inward_direction(f2, edge, p, t, n2)) < 0


def _section_points(sec, n=9):
    arc = circular_arc(sec.centre, sec.contact_a, sec.contact_b)
    return arc.evaluate(np.linspace(0.0, 1.0, n))


def _extension(solver, spec, k, name):
    """Position beyond end k where the whole ball section lies past the end faces."""
    r = float(solver.law(float(k)))
    length = solver.curve.length
    ext = 2.0 * r
    for _ in range(5):
        s = -ext / length if k == 0 else 1.0 + ext / length
        sec = solver.solve(s)
        if min(spec.g(x) for x in _section_points(sec)) > 0.0:
            return s
        ext *= 2.0
    raise BlendError(
        f"{name}: the blend does not leave its end faces ({', '.join(c.name for c in spec.caps)})"
        f" within {ext / 2:.4g} mm past the end",
        place=name,
    )


def _last_inside(positions, sections, inside, k):
    """The v of the section nearest end k whose arc lies before the end faces."""
    order = range(len(positions) - 1, -1, -1) if k == 1 else range(len(positions))
    for i in order:
        if inside(sections[i]):
            return positions[i]
    raise BlendError("internal: no blend section lies inside the end faces")


def _illinois(f, a, b, fa=None, fb=None, tol=1e-13, max_iter=100):
    """Root of f in [a, b] (f(a), f(b) of opposite signs) by the Illinois false position."""
    fa = f(a) if fa is None else fa
    fb = f(b) if fb is None else fb
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if fa * fb > 0.0:
        raise BlendError("internal: the end curve root is not bracketed")
    side = 0
    x = a
    for _ in range(max_iter):
        x = (a * fb - b * fa) / (fb - fa)
        fx = f(x)
        if fx == 0.0 or abs(b - a) < tol:
            break
        if fx * fb < 0.0:
            a, fa = b, fb
            b, fb = x, fx
            side = 0
        else:
            b, fb = x, fx
            if side == 1:
                fa *= 0.5
            side = 1
        if abs(b - a) < tol * max(1.0, abs(x)):
            break
    return x


def _trim_end(surf, spec, v_in, v_out, tolerance, name):
    """The end curve of the blend on the end faces: for each u the v where the surface crosses
    the ends (``spec.g = 0``), cut into one piece per cap at the junctions, each piece a cubic
    interpolation checked at its midpoints (0.1 tolerance)."""

    def point(u, v):
        return arr(surf.value(float(u), float(v)))

    g_in_cache = {}

    def v_end(u, g=spec.g):
        key = (u, g)
        if key not in g_in_cache:
            g_in_cache[key] = _illinois(lambda v: g(point(u, v)), v_in, v_out)
        return g_in_cache[key]

    def x_end(u):
        return point(u, v_end(u))

    caps = spec.caps
    # junctions between successive caps along u
    us = [0.0]
    for i in range(len(caps) - 1):
        ci, cj = caps[i], caps[i + 1]

        def h(u, ci=ci, cj=cj):
            x = x_end(u)
            return ci.g(x) - cj.g(x)

        us.append(_illinois(h, us[-1], 1.0, tol=1e-12))
    us.append(1.0)
    pieces = []
    for i in range(len(caps)):
        ua, ub = us[i], us[i + 1]
        n = 9
        while True:
            uu = np.linspace(ua, ub, n)
            pts = [x_end(u) for u in uu]
            c = Part.BSplineCurve()
            c.interpolate(Points=[vec(p) for p in pts], Parameters=list(uu), Tolerance=1e-10)
            mids = 0.5 * (uu[:-1] + uu[1:])
            err = max(float(np.linalg.norm(arr(c.value(float(u))) - x_end(u))) for u in mids)
            if err <= 0.1 * tolerance or n >= 257:
                break
            n = 2 * n - 1
        if err > 0.1 * tolerance:
            raise BlendError(
                f"{name}: the end curve on {caps[i].name} could not be fitted within "
                f"{0.1 * tolerance:g} mm ({err:.3g} mm)",
                place=name,
            )
        pieces.append(Part.Edge(c, ua, ub))
    points = [x_end(u) for u in us]
    return _Trim(v_a=v_end(0.0), v_b=v_end(1.0), pieces=pieces, points=points)


def _common_axis(edge, face_a, face_b):
    """(centre (3,), unit axis (3,)) when the edge is a circle and both faces are symmetric
    about its axis (planes normal to it; cylinders, cones, spheres, tori and surfaces of
    revolution on it), else None: the rolling-ball blend is then a surface of revolution."""
    circle = edge.Curve
    if not isinstance(circle, Part.Circle):
        return None
    c = arr(circle.Center)
    a = arr(circle.Axis)
    a /= np.linalg.norm(a)
    scale = max(1.0, float(circle.Radius))

    def on_axis(point, direction=None):
        d = arr(point) - c
        if float(np.linalg.norm(d - (d @ a) * a)) > 1e-9 * scale:
            return False
        if direction is None:
            return True
        u = arr(direction)
        return float(np.linalg.norm(np.cross(u / np.linalg.norm(u), a))) < 1e-12

    for face in (face_a, face_b):
        surf = face.Surface
        if isinstance(surf, Part.Plane):
            ok = float(np.linalg.norm(np.cross(arr(surf.Axis), a))) < 1e-12
        elif isinstance(surf, (Part.Cylinder, Part.Cone, Part.Toroid)):
            ok = on_axis(surf.Center, surf.Axis)
        elif isinstance(surf, Part.Sphere):
            ok = on_axis(surf.Center)
        elif isinstance(surf, Part.SurfaceOfRevolution):
            ok = on_axis(surf.Location, surf.Direction)
        else:
            ok = False
        if not ok:
            return None
    return c, a


def _rotation(axis_point, axis, angle):
    """(R (3, 3), t (3,)) of the rotation by ``angle`` about the line (axis_point, axis)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    rot = np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)
    return rot, axis_point - rot @ axis_point


def _rotated_section(sec, axis_point, axis, angle, eva=None, evb=None):
    rot, t = _rotation(axis_point, axis, angle)
    ca = rot @ sec.contact_a + t
    cb = rot @ sec.contact_b + t
    return BallSection(
        centre=rot @ sec.centre + t,
        contact_a=ca,
        contact_b=cb,
        uv_a=sec.uv_a if eva is None else eva.parameters(ca),
        uv_b=sec.uv_b if evb is None else evb.parameters(cb),
        normal_a=rot @ sec.normal_a,
        normal_b=rot @ sec.normal_b,
        radius=sec.radius,
        angle=sec.angle,
        residual=sec.residual,
        iterations=0,
    )


def _revolved_blend(
    solver, axis, name, fit_tol, angle_tol, shape, eva, evb, face_a, face_b, end_info, law
):
    """The blend of a closed circular edge between faces of revolution about its axis.

    Every section is the start section turned about the axis: the ball is solved (Newton) at 8
    positions only, to confirm the symmetry, and the fitted sections are rotations of the
    first, so refinement costs no solves. The surface is the section's arc swept on a quintic
    periodic spline of the circle (an exact rational revolved surface needs double knots, i.e.
    C0, which OCCT's BOP check rejects), with spans added until a span meets the fit criteria
    at its quarter points.
    Returns None (the general fit) when the solved sections are not rotations of each other.
    """
    centre, a = axis
    probe = [k / 8.0 for k in range(8)]
    sections = []
    prev = None
    for s in probe:
        prev = solver.solve(s, prev)
        sections.append(prev)
    shift = _seam_crossing(solver, probe, sections, name)
    if shift is not None:
        solver.shift = shift
        sections = []
        prev = None
        for s in probe:
            prev = solver.solve(s, prev)
            sections.append(prev)
    start = sections[0]
    t0 = solver.curve.tangent(solver.shift % 1.0)
    radial = start.centre - centre
    if float(np.cross(a, radial) @ t0) < 0.0:
        a = -a
    scale = 1e-9 * max(1.0, float(np.linalg.norm(radial)) + start.radius)
    for s, sec in zip(probe, sections, strict=True):
        rot = _rotated_section(start, centre, a, 2.0 * math.pi * s)
        for p, q in ((rot.centre, sec.centre), (rot.contact_a, sec.contact_a)):
            if float(np.linalg.norm(p - q)) > scale * 1e3:
                solver.shift = 0.0
                return None
    _check_fit(
        shape,
        name,
        solver,
        sections,
        probe,
        eva,
        evb,
        face_a,
        face_b,
        True,
        end_info,
        law,
        lambda sec: True,
    )
    e = radial - (radial @ a) * a
    e /= np.linalg.norm(e)
    f = np.cross(a, e)
    arc = circular_arc(start.centre, start.contact_a, start.contact_b)
    rel = arc.poles - centre
    if float(np.max(np.abs(rel @ f))) > 1e-9 * max(1.0, float(np.max(np.abs(rel)))):
        solver.shift = 0.0
        return None  # the section is not in the meridian plane
    n = 12
    while True:
        surf = _swept_arc(centre, a, e, f, rel @ a, rel @ e, arc.weights, n)
        worst = (0.0, 0.0, 0.0)
        # the surface is the arc swept on a uniform periodic spline of the unit circle: every
        # span is the same up to a rotation, so one span is measured (at 1/4, 1/2, 3/4)
        for q in (0.25, 0.5, 0.75):
            s = q / n
            err = _measure(surf, s, _rotated_section(start, centre, a, 2.0 * math.pi * s))
            worst = tuple(max(x, y) for x, y in zip(worst, err, strict=True))
        excess = max(worst[0] / fit_tol, worst[1] / fit_tol, worst[2] / angle_tol) / 0.9
        if excess <= 1.0:
            break
        if n >= MAX_SECTIONS:
            log.warning("%s: stopped refining at %d spans", name, n)
            break
        # the quintic's errors fall as h^6: aim just under the tolerance (at most doubling)
        grow = min(2.0, 1.03 * excess ** (1.0 / 6.0))
        n = min(MAX_SECTIONS, max(n + 1, int(math.ceil(n * grow))))
    positions = [k / n for k in range(n)]
    secs = [_rotated_section(start, centre, a, 2.0 * math.pi * s, eva, evb) for s in positions]
    return surf, positions, secs, worst


CIRCLE_DEGREE = 5
_CIRCLE_POLES = {}


def _unit_circle_poles(n: int) -> np.ndarray:
    """(n, 2) poles of the uniform periodic B-spline of degree CIRCLE_DEGREE (knots k / n) that
    interpolates the unit circle at v = k / n (angle 2 pi v). The collocation matrix is taken
    from OCCT's own periodic basis (one unit pole at a time), so the poles follow its indexing.
    """
    if n not in _CIRCLE_POLES:
        knots = [k / n for k in range(n + 1)]
        mults = [1] * (n + 1)
        colloc = np.zeros((n, n))
        for j in range(n):
            c = Part.BSplineCurve()
            poles = [FreeCAD.Vector(1.0 if i == j else 0.0, 0.0, 0.0) for i in range(n)]
            c.buildFromPolesMultsKnots(poles, mults, knots, True, CIRCLE_DEGREE)
            colloc[:, j] = [c.value(k / n).x for k in range(n)]
        angles = 2.0 * math.pi * np.arange(n) / n
        target = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        _CIRCLE_POLES[n] = np.linalg.solve(colloc, target)
    return _CIRCLE_POLES[n]


def _swept_arc(centre, a, e, f, h, rho, weights, n):
    """The arc (poles at height h, radius rho in the meridian plane (e, a), weights (3,))
    swept about the axis on the periodic spline circle of n spans: degree 2 x CIRCLE_DEGREE,
    3 x n poles, periodic (C4) in v, rational in u only."""
    q = _unit_circle_poles(n)
    poles = (
        centre[None, None, :]
        + h[:, None, None] * a[None, None, :]
        + rho[:, None, None] * (q[None, :, 0:1] * e + q[None, :, 1:2] * f)
    )
    surf = Part.BSplineSurface()
    surf.buildFromPolesMultsKnots(
        [[vec(p) for p in row] for row in poles],
        [3, 3],
        [1] * (n + 1),
        [0.0, 1.0],
        [k / n for k in range(n + 1)],
        False,
        True,
        2,
        CIRCLE_DEGREE,
        [[float(w)] * n for w in weights],
    )
    return surf


def _seam_crossing(solver, positions, sections, name):
    """Where the contact curves of a closed edge cross the seams of periodic base faces.

    Returns None when every crossing is at the edge's own vertex (v = 0, as for a circle whose
    vertex sits on the seam), else the position s where they all cross: the blend's v = 0 is
    moved there, so that each contact curve starts and ends on its face's seam (ShapeFix then
    closes the face along the seam). Contacts that cross seams at several places are refused.
    """
    crossings = []
    for ev, key in ((solver.eva, "uv_a"), (solver.evb, "uv_b")):
        u0, _, v0, _ = ev.face.ParameterRange
        for d, period, seam in ((0, ev.u_period, u0), (1, ev.v_period, v0)):
            if not period:
                continue
            w = np.array([getattr(sec, key)[d] for sec in sections])
            w = np.concatenate([w, w[:1]])
            steps = np.diff(w)
            steps -= period * np.round(steps / period)  # unwrap by continuity
            w = w[0] + np.concatenate([[0.0], np.cumsum(steps)])
            idx = np.floor((w - seam) / period + 1e-12)
            for i in np.nonzero(np.diff(idx))[0]:
                s_lo = positions[i]
                s_hi = positions[i + 1] if i + 1 < len(positions) else 1.0
                level = seam + period * max(idx[i], idx[i + 1])
                w_lo = w[i]
                # a crossing at a sample (the usual case: the edge's vertex on the seam)
                if abs(w[i + 1] - level) < 1e-9 * period:
                    crossings.append(s_hi % 1.0)
                    continue
                if abs(w[i] - level) < 1e-9 * period:
                    crossings.append(s_lo % 1.0)
                    continue

                def f(s, d=d, key=key, level=level, w_lo=w_lo, s_lo=s_lo, period=period):
                    sec = solver.solve(s, sections[positions.index(s_lo)])
                    val = getattr(sec, key)[d]
                    val -= period * np.round((val - w_lo) / period)
                    return float(val - level)

                crossings.append(_illinois(f, s_lo, s_hi, tol=1e-12) % 1.0)
    if not crossings:
        return None
    dist = [min(c, 1.0 - c) for c in crossings]
    if max(dist) < 1e-9:
        return None
    ref = crossings[int(np.argmax(dist))]
    if any(min(abs(c - ref), 1.0 - abs(c - ref)) > 1e-7 for c in crossings):
        where = ", ".join(f"{100 * c:.1f}%" for c in sorted(crossings))
        raise BlendError(
            f"{name}: the contact curves cross the seams of the base faces at several places "
            f"along the edge ({where}); a closed blend can start at one seam crossing only",
            place=name,
        )
    return ref


def _is_planar(face):
    surf = face.Surface
    if isinstance(surf, Part.Plane):
        return True
    try:
        return bool(surf.isPlanar(1e-9))
    except (AttributeError, TypeError, Part.OCCError):
        return False


def _setback_position(curve, vertex, setback, k, name):
    """Position s where the edge point is at distance ``setback`` from the end vertex."""
    vp = arr(vertex.Point)
    if setback <= 0.0:
        raise BlendError(f"{name}: the setback {setback:g} mm must be positive", place=name)
    lo, hi = (0.0, 1.0)
    # distance from the vertex grows monotonically away from it on a reasonable edge
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        d = float(np.linalg.norm(curve.point(mid) - vp))
        near = d < setback
        if k == 0:
            lo, hi = (mid, hi) if near else (lo, mid)
        else:
            lo, hi = (lo, mid) if near else (mid, hi)
    s = 0.5 * (lo + hi)
    if not 0.0 < s < 1.0 or abs(float(np.linalg.norm(curve.point(s) - vp)) - setback) > 1e-6:
        raise BlendError(f"{name}: the setback {setback:g} mm is longer than the edge", place=name)
    return s


def _shared_edge(shape, f1, f2, vertex):
    for e in f1.Edges:
        if any(e.isSame(g) for g in f2.Edges) and any(v.isSame(vertex) for v in e.Vertexes):
            for se in shape.Edges:
                if se.isSame(e):
                    return se
    raise BlendError("the end face does not share an edge with the blended faces at the vertex")


def _extension_segment(edge, point, vertex, tolerance):
    """The segment of ``edge``'s curve from ``point`` to ``vertex`` when ``point`` lies on that
    curve beyond the vertex (outside the edge, on the vertex's side), else None.

    This is the end of a blend whose base face continues past the vertex (a convex edge running
    into a flange whose side is flush with it): the end section lies in the cap's plane and on
    the base face, so on the extension of their shared edge, and the cap grows to meet it."""
    d_edge = edge.distToShape(Part.Vertex(vec(point)))[0]
    reach = float(np.linalg.norm(point - arr(vertex.Point)))
    if d_edge <= 10 * tolerance or abs(reach - d_edge) > 10 * tolerance:
        return None  # on the edge, or not beyond this vertex
    curve = edge.Curve
    t = float(curve.parameter(vec(point)))
    if float(np.linalg.norm(arr(curve.value(t)) - point)) > 0.2 * tolerance:
        return None  # not on the curve's extension
    t_v = float(curve.parameter(vertex.Point))
    lo, hi = (t, t_v) if t < t_v else (t_v, t)
    inside = edge.FirstParameter + 1e-12 < 0.5 * (lo + hi) < edge.LastParameter - 1e-12
    if hi - lo <= 1e-12 or inside:
        return None
    seg = Part.Edge(curve, lo, hi)
    if edge.Tolerance > seg.Tolerance:
        seg.fixTolerance(edge.Tolerance)
    return seg


def _check_on_edge(edge, point, vertex, name, face_name, law, tolerance):
    """The end contact point must lie on ``edge`` strictly between its vertices."""
    d = edge.distToShape(Part.Vertex(vec(point)))[0]
    far = [v for v in edge.Vertexes if not v.isSame(vertex)]
    reach = float(np.linalg.norm(point - arr(vertex.Point)))
    length = float(edge.Length)
    if d > 10 * tolerance and abs(reach - d) <= 10 * tolerance:
        # the nearest point of the edge is the vertex itself: the contact lies beyond the
        # vertex, where no end face bounds the blend (the end face would have to be extended
        # past its own edges, e.g. a convex edge running into an L-shaped face)
        raise BlendError(
            f"{name}: its end section leaves the end faces: the contact on {face_name} lies "
            f"{d:.4g} mm beyond the end of the edge it should cut; ends where the end faces "
            "would have to grow past their own edges are not supported",
            place=name,
        )
    if d > 10 * tolerance or reach >= length - 10 * tolerance or (far and reach <= 0):
        largest = law.max_radius * length / max(reach, 1e-12) * 0.99
        raise BlendError(
            f"{name}: radius {law.max_radius:g} mm does not fit: the blend runs off {face_name} "
            f"past its edge of length {length:.4g} mm; the largest that fits is about "
            f"{largest:.4g} mm",
            place=name,
            suggestion=largest,
        )


def _check_fit(
    shape, name, solver, sections, positions, eva, evb, fa, fb, closed, end_info, law, inside
):
    """The contact curves must stay on their faces and inside the curvature limits (sections
    past a trimmed end are not on the faces and are left out)."""
    if closed:
        keep = list(range(len(sections)))
    else:
        keep = [i for i in range(1, len(sections) - 1) if inside(sections[i])]
    limit = float("inf")
    for i in keep or range(len(sections)):
        sec = sections[i]
        for ev, uv in ((eva, sec.uv_a), (evb, sec.uv_b)):
            limit = min(limit, curvature_limit(ev(*uv), solver.side))
    r_max = law.max_radius
    if r_max >= limit:
        raise BlendError(
            f"{name}: radius {r_max:g} mm does not fit: a face curves tighter than the ball "
            f"(radius of curvature {limit:.4g} mm); the largest that fits is {0.99 * limit:.4g} mm",
            place=name,
            suggestion=0.99 * limit,
        )
    # interior sections: the contact points must lie on the faces
    tol = 1e-6 * max(1.0, solver.curve.length)
    for i in keep:
        sec = sections[i]
        for ev, pt, face in ((eva, sec.contact_a, fa), (evb, sec.contact_b, fb)):
            if not ev.contains(pt, tol):
                pos = [positions[j] for j in keep]
                largest = _largest_fitting(solver, pos, eva, evb, law)
                raise BlendError(
                    f"{name}: radius {r_max:g} mm does not fit: the blend runs off "
                    f"{element_name(shape, face, 'Face')}; the largest that fits is about "
                    f"{largest:.4g} mm",
                    place=name,
                    suggestion=largest,
                )


def _largest_fitting(solver, pos, eva, evb, law):
    """Bisection on a factor of the radius law for contacts inside both faces at ``pos``."""
    tol = 1e-6 * max(1.0, solver.curve.length)

    def fits(f):
        prev = None
        for s in pos:
            try:
                sec = solver.solve(s, prev, radius=float(law(s)) * f)
            except BlendError:
                return False
            prev = sec
            if not (eva.contains(sec.contact_a, tol) and evb.contains(sec.contact_b, tol)):
                return False
        return True

    lo, hi = 0.0, 1.0
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        if fits(mid):
            lo = mid
        else:
            hi = mid
    return lo * law.max_radius
