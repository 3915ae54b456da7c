"""Real test parts for global blending (issue 7, item 1).

Each builder returns a valid ``Part.Solid`` in millimetres. The parts are chosen so that together
they exercise what a whole-solid blend meets in practice:

- :func:`bracket`: an L-bracket (base plate and upright flange) with two bosses that have through
  holes, two plain holes in the base and two horizontal holes in the flange: closed convex and
  concave circular edges on planes and cylinders, a long concave edge between base and flange,
  and box corners.
- :func:`stepped_shaft`: three coaxial cylinders of decreasing radius with flat (chamfer-free)
  shoulders: closed circular edges only; the shoulders are narrow annuli, so large radii make the
  blends of a shoulder's inner and outer edge meet on it.
- :func:`moulded_box`: an open box shelled with ``makeThickness`` (2 mm walls): outer convex and
  inner concave edges, a 2 mm wide rim.
- :func:`lever`: a different construction (a polygon profile extruded, a hole cut) that is written
  to STEP and read back through ``Part.read`` (:func:`step_lever`), so its faces and edges are
  what OCCT's STEP reader makes of them.

Edges are picked by geometry (``edges_where``), never by number: ``EdgeN`` names depend on the
construction order of OCCT's booleans.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from dataclasses import dataclass

import FreeCAD  # noqa: F401  (FreeCAD must be imported before Part)
import Part
from FreeCAD import Vector

__all__ = [
    "PART_BUILDERS",
    "bracket",
    "chamfered_block",
    "describe",
    "edges_where",
    "fem_mesh",
    "fixture_dir",
    "is_axis_line",
    "is_circle",
    "lever",
    "moulded_box",
    "separate_blend_set",
    "step_lever",
    "stepped_shaft",
    "write_step",
]


def bracket() -> Part.Solid:
    """L-bracket: base 70 x 50 x 8, flange 70 x 8 x 32 on the back (y 42..50), two bosses
    (r 7, 6 high) with through holes (r 3), two base holes (r 2.5), two flange holes (r 4)."""
    base = Part.makeBox(70, 50, 8)
    flange = Part.makeBox(70, 8, 32, Vector(0, 42, 8))
    bosses = [Part.makeCylinder(7, 6, Vector(x, 20, 8)) for x in (20, 50)]
    body = base.fuse([flange] + bosses).removeSplitter()
    tools = [Part.makeCylinder(3, 20, Vector(x, 20, -1)) for x in (20, 50)]
    tools += [Part.makeCylinder(2.5, 10, Vector(x, 8, -1)) for x in (8, 62)]
    tools += [Part.makeCylinder(4, 10, Vector(x, 40, 28), Vector(0, 1, 0)) for x in (20, 50)]
    return _one_solid(body.cut(tools).removeSplitter(), "bracket")


def stepped_shaft() -> Part.Solid:
    """Shaft end along +z: r 10 (0..30), r 7 (30..45), r 4 (45..55); flat shoulders 3 mm wide."""
    steps = [(10.0, 0.0, 30.0), (7.0, 30.0, 15.0), (4.0, 45.0, 10.0)]
    cylinders = [Part.makeCylinder(r, h, Vector(0, 0, z)) for r, z, h in steps]
    return _one_solid(cylinders[0].fuse(cylinders[1:]).removeSplitter(), "stepped shaft")


def moulded_box() -> Part.Solid:
    """Open box shell: 40 x 30 x 20 outside, top face removed, walls 2 mm thick inwards
    (``makeThickness``), so the rim is 2 mm wide."""
    box = Part.makeBox(40, 30, 20)
    top = next(f for f in box.Faces if abs(f.CenterOfMass.z - 20) < 1e-9)
    shell = box.makeThickness([top], -2.0, 1e-3)
    return _one_solid(shell, "moulded box")


#: the lever's outline in the xy plane (mm), counter-clockwise; a convex hexagon
LEVER_PROFILE = [(0, 0), (60, 8), (70, 20), (60, 32), (0, 40), (-8, 20)]
#: the lever's thickness and its hole (centre x, centre y, radius), mm
LEVER_HEIGHT = 10.0
LEVER_HOLE = (10.0, 20.0, 5.0)


def lever() -> Part.Solid:
    """A lever plate: a six-sided profile (oblique ends, no right angles at two corners) extruded
    10 mm, with a 5 mm hole through its wide end."""
    pts = LEVER_PROFILE
    wire = Part.makePolygon([Vector(x, y, 0) for x, y in pts + pts[:1]])
    prism = Part.Face(wire).extrude(Vector(0, 0, LEVER_HEIGHT))
    hx, hy, hr = LEVER_HOLE
    hole = Part.makeCylinder(hr, LEVER_HEIGHT + 2, Vector(hx, hy, -1))
    return _one_solid(prism.cut(hole).removeSplitter(), "lever")


def chamfered_block(size=(40.0, 30.0, 20.0), cut=3.0, opposite=False) -> Part.Solid:
    """A block ``size`` (mm) with its corner at (x, y, z) = size cut off ``cut`` mm down each of
    its three edges (and, ``opposite``, the corner at the origin too): a small triangular face
    where the three edges' lines meet at no vertex of the part (a corner without a vertex for
    ``blend(shape, "all", r)``)."""
    x, y, z = size

    def tip(corner, step):
        cx, cy, cz = corner
        pts = [
            Vector(cx + step[0] * cut, cy, cz),
            Vector(cx, cy + step[1] * cut, cz),
            Vector(cx, cy, cz + step[2] * cut),
            Vector(cx, cy, cz),
        ]
        tri = ((0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3))
        faces = [Part.Face(Part.makePolygon([pts[a], pts[b], pts[c], pts[a]])) for a, b, c in tri]
        return Part.Solid(Part.Shell(faces))

    tools = [tip((x, y, z), (-1, -1, -1))]
    if opposite:
        tools.append(tip((0.0, 0.0, 0.0), (1, 1, 1)))
    return _one_solid(Part.makeBox(x, y, z).cut(tools).removeSplitter(), "chamfered block")


def fixture_dir() -> str:
    """The folder of the parts' STEP files: ``shared/fixtures/parts`` of the repository."""
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(os.path.join(here, "..", "..", "shared", "fixtures", "parts"))


def write_step(shape, path) -> str:
    """Write ``shape`` to a STEP file (AP214, millimetres) and return the path."""
    shape.exportStep(str(path))
    return str(path)


def step_lever(path=None) -> Part.Solid:
    """The lever as OCCT's STEP reader returns it.

    path: a STEP file to read; None reads ``shared/fixtures/parts/lever.step`` when it exists,
    otherwise writes the lever to a temporary STEP file first and reads that back.
    """
    if path is None:
        path = os.path.join(fixture_dir(), "lever.step")
        if not os.path.exists(path):
            with tempfile.TemporaryDirectory() as tmp:
                return _read_one_solid(write_step(lever(), os.path.join(tmp, "lever.step")))
    return _read_one_solid(str(path))


def edges_where(shape, predicate) -> list[str]:
    """Names (``"EdgeN"``) of the edges of ``shape`` for which ``predicate(edge)`` holds."""
    return [f"Edge{i + 1}" for i, e in enumerate(shape.Edges) if predicate(e)]


def is_circle(edge, radius=None, z=None, tol=1e-6) -> bool:
    """True for a circular edge, optionally of this radius and centre height."""
    if not isinstance(edge.Curve, Part.Circle):
        return False
    if radius is not None and abs(edge.Curve.Radius - radius) > tol:
        return False
    return z is None or abs(edge.Curve.Center.z - z) <= tol


def is_axis_line(edge, axis: int, tol=1e-9) -> bool:
    """True for a straight edge parallel to coordinate axis 0 (x), 1 (y) or 2 (z)."""
    if not isinstance(edge.Curve, Part.Line):
        return False
    d = edge.Vertexes[1].Point - edge.Vertexes[0].Point
    comps = (d.x, d.y, d.z)
    return all(abs(c) <= tol * max(1.0, d.Length) for k, c in enumerate(comps) if k != axis)


def _read_one_solid(path):
    shape = Part.read(path)
    solids = shape.Solids
    if len(solids) != 1:
        raise ValueError(f"{path}: expected one solid, the file holds {len(solids)}")
    return _one_solid(solids[0], os.path.basename(path))


def _one_solid(shape, name):
    solids = shape.Solids
    if len(solids) != 1 or not solids[0].isValid():
        raise ValueError(f"{name}: the construction did not give one valid solid")
    solid = solids[0]
    if solid.Volume < 0:
        solid.reverse()
    return solid


def separate_blend_set(part: str, shape) -> tuple[list[str], dict]:
    """Edges of a real part that blend with no two blended edges meeting at a vertex (edge
    blends only, no vertex blend), and their radii: (edge names, {edge name: radius mm}).

    bracket: every circular edge (hole rims, boss rims, boss bases) at 1 mm and the concave edge
    between base and flange at 2 mm; stepped_shaft: every circular edge at 1 mm; moulded_box: the
    four outer (convex) and four inner (concave) vertical edges at 1 mm; step_lever: the six
    vertical edges of the outline at 2 mm and the two rims of its hole at 1 mm.
    """
    radius = {}
    if part == "bracket":
        for n in edges_where(shape, is_circle):
            radius[n] = 1.0
        for n in edges_where(
            shape,
            lambda e: is_axis_line(e, 0)
            and abs(e.BoundBox.YMin - 42.0) < 1e-6
            and abs(e.BoundBox.ZMin - 8.0) < 1e-6,
        ):
            radius[n] = 2.0
    elif part == "stepped_shaft":
        radius = {n: 1.0 for n in edges_where(shape, is_circle)}
    elif part == "moulded_box":
        radius = {n: 1.0 for n in edges_where(shape, lambda e: is_axis_line(e, 2))}
    elif part == "step_lever":
        corners = [Vector(x, y, 0) for x, y in LEVER_PROFILE]
        for n in edges_where(shape, lambda e: is_axis_line(e, 2)):
            p = shape.Edges[int(n[4:]) - 1].Vertexes[0].Point
            if any(abs(p.x - c.x) < 1e-6 and abs(p.y - c.y) < 1e-6 for c in corners):
                radius[n] = 2.0
        for n in edges_where(shape, is_circle):
            radius[n] = 1.0
    else:
        raise ValueError(f"no such part {part!r}; the parts are {', '.join(PART_BUILDERS)}")
    names = sorted(radius, key=lambda n: int(n[4:]))
    return names, radius


PART_BUILDERS = {
    "bracket": bracket,
    "stepped_shaft": stepped_shaft,
    "moulded_box": moulded_box,
    "step_lever": step_lever,
}


def _circle_count(shape):
    return sum(1 for e in shape.Edges if isinstance(e.Curve, Part.Circle))


def describe(shape) -> str:
    """One line: faces, edges (circles), vertices, volume."""
    return (
        f"{len(shape.Faces)} faces, {len(shape.Edges)} edges ({_circle_count(shape)} circular), "
        f"{len(shape.Vertexes)} vertices, volume {shape.Volume:.3f} mm^3"
    )


#: FreeCAD's FEM workbench (Debian layout); its gmsh driver is imported from there
FEM_MODULE_DIR = "/usr/share/freecad/Mod/Fem"


@dataclass
class FemResult:
    """A tetrahedral FEM mesh of a solid, made by FreeCAD's FEM workbench with gmsh.

    mesh: the ``Fem.FemMesh`` (second-order tetrahedra). nodes: {node id: FreeCAD.Vector}.
    surface_nodes: {face index of the solid: set of node ids gmsh put on that face}.
    volume: the mesh volume (mm^3). log: what gmsh said (warnings), "" when silent.
    """

    mesh: object
    nodes: dict
    surface_nodes: dict
    volume: float
    log: str


def fem_mesh(solid, max_size: float = 2.0, curvature: int = 4) -> FemResult:
    """Mesh ``solid`` into tetrahedra through FreeCAD's FEM workbench and gmsh, as a user would
    (``ObjectsFem.makeMeshGmsh``, ``GmshTools.create_mesh``) in a scratch document.

    max_size: the largest element edge (mm, ``CharacteristicLengthMax``). curvature: elements per
    2 pi of surface curvature (``MeshSizeFromCurvature``; 0 switches curvature sizing off).
    Raises RuntimeError naming the missing piece when gmsh or the FEM workbench is not there, and
    gmsh's own message when it makes no volume elements.
    """
    if shutil.which("gmsh") is None:
        raise RuntimeError("FEM meshing needs the gmsh program (apt install gmsh)")
    if FEM_MODULE_DIR not in sys.path:
        sys.path.append(FEM_MODULE_DIR)
    try:
        import ObjectsFem
        from femmesh.gmshtools import GmshTools
    except ImportError as err:
        raise RuntimeError(f"FreeCAD's FEM workbench is not importable: {err}") from err
    doc = FreeCAD.newDocument("BlendFemMesh")
    try:
        obj = doc.addObject("Part::Feature", "Blended")
        obj.Shape = solid
        mesh_obj = ObjectsFem.makeMeshGmsh(doc, "Mesh")
        mesh_obj.Part = obj
        mesh_obj.CharacteristicLengthMax = float(max_size)
        mesh_obj.MeshSizeFromCurvature = int(curvature)
        doc.recompute()
        said = GmshTools(mesh_obj).create_mesh() or ""
        fem = mesh_obj.FemMesh
        if fem.VolumeCount == 0:
            raise RuntimeError(f"gmsh made no tetrahedra of the solid: {said.strip()}")
        surface = {}
        for i, face in enumerate(obj.Shape.Faces):
            surface[i] = set(fem.getNodesByFace(face))
        return FemResult(
            mesh=fem,
            nodes=dict(fem.Nodes),
            surface_nodes=surface,
            volume=float(fem.Volume),
            log=said,
        )
    finally:
        FreeCAD.closeDocument(doc.Name)
