"""CAD stage of the main job. Run by ``freecadcmd scripts/demo_cad.py`` with DEMO_OUT set.

It runs in FreeCAD's own Python (Debian's python3 and numpy 1.24), as a user's batch macro would:
builds the bundled sample part, fillets it with OCCT for reference, blends it with the workbench,
measures every seam with the continuity checker, and exports the blended part standing in a lit
room as the radiosity scene. freecadcmd exits 0 even when a script raises, so failures exit 1 here.
"""

import json
import math
import os
import sys
import time
import traceback

import FreeCAD as App
import Part

import freecad_blend

OUT = os.environ.get("DEMO_OUT") or os.path.join(os.getcwd(), "out", "demo")
REPORT_LINES = []


def say(text=""):
    REPORT_LINES.append(text)
    print(text, flush=True)


def sample_part():
    """The bundled sample part: a 60 x 40 x 20 mm block with a 10 mm cylindrical boss on top."""
    block = Part.makeBox(60, 40, 20)
    boss = Part.makeCylinder(8, 10, App.Vector(40, 20, 20))
    return block.fuse(boss).removeSplitter()


def edge_named(shape, predicate):
    for i, edge in enumerate(shape.Edges, start=1):
        if predicate(edge):
            return f"Edge{i}"
    raise LookupError("sample part: no edge matches")


def is_vertical_at(x, y):
    def test(edge):
        a, b = edge.Vertexes[0].Point, edge.Vertexes[-1].Point
        return (
            abs(a.x - x) < 1e-6
            and abs(a.y - y) < 1e-6
            and abs(b.x - x) < 1e-6
            and abs(b.y - y) < 1e-6
        )

    return test


def edges_at(shape, point):
    """Names of the edges of ``shape`` with an end at ``point`` (x, y, z) mm."""
    p = App.Vector(*point)
    return [
        f"Edge{i}"
        for i, edge in enumerate(shape.Edges, start=1)
        if any((v.Point - p).Length < 1e-6 for v in edge.Vertexes)
    ]


def pentagonal_pyramid(radius=20.0, height=18.0):
    ring = [
        App.Vector(
            radius * math.cos(2 * math.pi * k / 5), radius * math.sin(2 * math.pi * k / 5), 0
        )
        for k in range(5)
    ]
    apex = App.Vector(0, 0, height)
    faces = [Part.Face(Part.makePolygon(ring + [ring[0]]))]
    faces += [
        Part.Face(Part.makePolygon([ring[k], ring[(k + 1) % 5], apex, ring[k]])) for k in range(5)
    ]
    return Part.makeSolid(Part.makeShell(faces))


def star_pyramid(points=4, outer=20.0, inner=6.0, height=12.0):
    """A star-shaped pyramid: its apex has 2 x points edges, alternately convex and concave."""
    ring = [
        App.Vector(
            (outer if k % 2 == 0 else inner) * math.cos(math.pi * k / points),
            (outer if k % 2 == 0 else inner) * math.sin(math.pi * k / points),
            0,
        )
        for k in range(2 * points)
    ]
    apex = App.Vector(0, 0, height)
    n = len(ring)
    faces = [Part.Face(Part.makePolygon(ring + [ring[0]]))]
    faces += [
        Part.Face(Part.makePolygon([ring[k], ring[(k + 1) % n], apex, ring[k]])) for k in range(n)
    ]
    return Part.makeSolid(Part.makeShell(faces))


def face_roles(result):
    """The role ("base", "edge_blend", "transitional", "center") of each face of result.shape."""
    roles = []
    for face in result.shape.Faces:
        role = "base"
        for name, faces in result.faces.items():
            if any(face.isSame(f) or face.isPartner(f) for f in faces):
                role = name
                break
        roles.append(role)
    return roles


def corners(doc):
    """Setback vertex blends at three kinds of corner; returns the table rows and face roles."""
    cases = [
        ("box corner, 3 convex", Part.makeBox(30, 30, 30), (30, 30, 30), 4.0),
        (
            "L-block vertex, 2 convex + 1 concave",
            Part.makeBox(40, 20, 20).fuse(Part.makeBox(20, 20, 40)).removeSplitter(),
            (20, 20, 20),
            3.0,
        ),
        ("pentagonal apex, 5 convex", pentagonal_pyramid(), (0, 0, 18), 2.0),
        # mixed convexity and the seed's multi-stage split (two centre points and a bridge patch)
        ("star apex, 4 convex + 4 concave", star_pyramid(), (0, 0, 12), 1.0),
    ]
    rows, roles = [], {}
    for k, (title, shape, point, radius) in enumerate(cases):
        names = edges_at(shape, point)
        t0 = time.perf_counter()
        result = freecad_blend.blend(shape, names, radius)
        seconds = time.perf_counter() - t0
        report = freecad_blend.check_continuity(result.shape)
        obj = doc.addObject("Part::Feature", f"Corner{k + 1}")
        obj.Label = title
        obj.Shape = result.shape
        obj.Placement.Base = App.Vector(70 * k, 0, 0)
        roles[obj.Name] = face_roles(result)
        counts = {role: len(faces) for role, faces in result.faces.items()}
        poles = sum(
            f.Surface.NbUPoles * f.Surface.NbVPoles
            for role in ("edge_blend", "transitional", "center")
            for f in result.faces.get(role, [])
        )
        rows.append(
            (
                title,
                len(names),
                radius,
                result.shape.isValid(),
                report.max_angle(kind="smooth"),
                report.max_gap(kind="smooth"),
                counts,
                poles,
                seconds,
            )
        )
    return rows, roles


def summarise(title, report):
    smooth = report.smooth()
    say(
        f"{title}: {len(report.edges)} edges measured, {len(smooth)} smooth-intended; "
        f"max G1 {report.max_angle(kind='smooth'):.4f} deg, "
        f"max G0 {report.max_gap(kind='smooth'):.2e} mm"
    )


def run():
    os.makedirs(OUT, exist_ok=True)
    doc = App.newDocument("BlendDemo")
    part = sample_part()
    say(
        f"sample part: {len(part.Faces)} faces, {len(part.Edges)} edges, "
        f"volume {part.Volume:.1f} mm^3"
    )

    # 1. Reference: OCCT's fillet of the four vertical block edges and the boss's root circle.
    vertical = [
        edge_named(part, is_vertical_at(x, y)) for x, y in ((0, 0), (60, 0), (60, 40), (0, 40))
    ]
    occt = part.makeFillet(3.0, [part.getElement(n) for n in vertical])
    report = freecad_blend.check_continuity(occt)
    summarise("OCCT makeFillet r=3 on the 4 vertical edges", report)
    report.to_json(os.path.join(OUT, "continuity-occt.json"))

    # 2. The workbench's rolling-ball edge blends: constant radius, and a variable-radius edge.
    t0 = time.perf_counter()
    radius = {vertical[0]: 3.0, vertical[1]: (2.0, 5.0), vertical[2]: 3.0, vertical[3]: 4.0}
    result = freecad_blend.blend(part, vertical, radius)
    seconds = time.perf_counter() - t0
    blended = result.shape
    say(
        f"workbench blend of {len(vertical)} edges (one variable 2 -> 5 mm) in {seconds:.2f} s: "
        f"valid={blended.isValid()}, solids={len(blended.Solids)}, "
        f"volume change {blended.Volume - part.Volume:+.2f} mm^3"
    )
    report = freecad_blend.check_continuity(blended)
    summarise("workbench blend", report)
    report.to_json(os.path.join(OUT, "continuity-blend.json"))
    say(report.format_table())

    # 2b. The whole solid: every sharp edge at 2 mm (edge blends, the boss's concave root and convex
    # rim, and a setback vertex blend at each of the block's 8 corners).
    t0 = time.perf_counter()
    whole = freecad_blend.blend(part, "all", 2.0)
    seconds = time.perf_counter() - t0
    blended = whole.shape
    counts = {role: len(faces) for role, faces in whole.faces.items()}
    say(
        f"workbench blend of the whole part ('all', r = 2 mm) in {seconds:.2f} s: "
        f"valid={blended.isValid()}, solids={len(blended.Solids)}, faces {counts}, "
        f"volume change {blended.Volume - part.Volume:+.2f} mm^3"
    )
    report = freecad_blend.check_continuity(blended)
    summarise("whole-part blend", report)
    t0 = time.perf_counter()
    try:
        occt_all = part.makeFillet(2.0, part.Edges)
        occt_seconds = time.perf_counter() - t0
        occt_report = freecad_blend.check_continuity(occt_all)
        title = f"OCCT makeFillet of the whole part (r = 2 mm, {occt_seconds:.2f} s)"
        summarise(title, occt_report)
    except Part.OCCError as exc:
        say(f"OCCT makeFillet of the whole part (r = 2 mm) failed: {exc}")
    report.to_json(os.path.join(OUT, "continuity-whole.json"))

    obj = doc.addObject("Part::Feature", "BlendedPart")
    obj.Shape = blended
    doc.saveAs(os.path.join(OUT, "part.FCStd"))
    blended.exportStep(os.path.join(OUT, "part.step"))

    # 3. Setback vertex blends: corners of three kinds, laid out side by side for the pictures.
    corner_doc = App.newDocument("BlendCorners")
    rows, roles = corners(corner_doc)
    say("")
    say("setback vertex blends (edges, radius, valid, max G1 deg and max G0 mm over every")
    say("smooth seam, faces by role, poles of the blend faces, seconds):")
    for title, n, radius, valid, g1, g0, counts, poles, seconds in rows:
        say(
            f"  {title:38s} n={n} r={radius:g}  valid={valid}  G1 {g1:.2e}  G0 {g0:.1e}  "
            f"{counts}  poles {poles}  {seconds:.2f} s"
        )
    whole_obj = corner_doc.addObject("Part::Feature", "WholePart")
    whole_obj.Label = "sample part, all edges"
    whole_obj.Shape = whole.shape
    whole_obj.Placement.Base = App.Vector(0, -90, 0)
    roles[whole_obj.Name] = face_roles(whole)
    corner_doc.saveAs(os.path.join(OUT, "corners.FCStd"))
    with open(os.path.join(OUT, "corner-roles.json"), "w", encoding="utf-8") as fh:
        json.dump(roles, fh, indent=1)
    App.closeDocument(corner_doc.Name)

    # 4. The scene for the radiosity service: the blended part standing in a lit room.
    room_outer = Part.makeBox(400, 400, 300, App.Vector(-170, -180, -1))
    room_inner = Part.makeBox(380, 380, 280, App.Vector(-160, -170, 0))
    room = doc.addObject("Part::Feature", "Room")
    room.Shape = room_outer.cut(room_inner)
    lamp = doc.addObject("Part::Feature", "Lamp")
    lamp.Shape = Part.makeBox(120, 120, 4, App.Vector(-30, -40, 240))  # 36 mm under the ceiling
    materials = {
        "BlendedPart": {"reflectance": (0.75, 0.45, 0.25), "emission": (0, 0, 0)},
        "Room": {"reflectance": (0.7, 0.7, 0.7), "emission": (0, 0, 0)},
        "Lamp": {"reflectance": (0.5, 0.5, 0.5), "emission": (20.0, 20.0, 18.0)},
    }
    summary = freecad_blend.export_scene(
        [obj, room, lamp], os.path.join(OUT, "scene.glb"), tolerance=0.2, materials=materials
    )
    say(f"exported {os.path.join(OUT, 'scene.glb')}: {summary}")
    App.closeDocument(doc.Name)


def main():
    try:
        run()
    except Exception:  # freecadcmd would swallow it and exit 0
        traceback.print_exc()
        sys.exit(1)
    finally:
        with open(os.path.join(OUT, "cad-report.txt"), "w", encoding="utf-8") as fh:
            fh.write("\n".join(REPORT_LINES) + "\n")
    with open(os.path.join(OUT, "cad-summary.json"), "w", encoding="utf-8") as fh:
        json.dump({"lines": REPORT_LINES}, fh, indent=1)
    sys.exit(0)


main()
