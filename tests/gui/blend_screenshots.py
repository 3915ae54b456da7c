"""Screenshots of blended real parts with their continuity colouring, for docs/workbench.md.

Not a test (pytest does not collect it): run it in the FreeCAD GUI under Xvfb from the repository
root, with the Blend workbench linked in the FreeCAD user folder::

    HOME=... QTWEBENGINE_DISABLE_SANDBOX=1 xvfb-run -a -s "-screen 0 1600x1000x24" \\
        freecad tests/gui/blend_screenshots.py

Each part is blended through the feature (``make_blend`` and a recompute, as the task panel's OK
does), its edges coloured by Check continuity, and the 3D view saved with
``ActiveView.saveImage`` to ``docs/images/blend_<part>.png`` (640 x 480). The figures of each
blend (recompute time, faces, max G1 and G0 on the smooth seams) go to
``$BLEND_SHOTS_OUT/screenshots.json`` (default ``out/screenshots``).
"""

import json
import os
import time
import traceback

import FreeCAD as App
import FreeCADGui as Gui
import Part
from PySide import QtCore

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IMAGES = os.path.join(ROOT, "docs", "images")
OUT = os.environ.get("BLEND_SHOTS_OUT", os.path.join(ROOT, "out", "screenshots"))
V = App.Vector


def wait(ms):
    loop = QtCore.QEventLoop()
    QtCore.QTimer.singleShot(ms, loop.quit)
    loop.exec_()


def slot_plate():
    """40 x 30 x 10 plate with a blind rounded-end slot 6 deep (a tangent line-arc chain)."""
    cx, cy, half, r, z = 20, 15, 6, 4, 4
    p1, p2 = V(cx - half, cy - r, z), V(cx + half, cy - r, z)
    p3, p4 = V(cx + half, cy + r, z), V(cx - half, cy + r, z)
    wire = Part.Wire(
        [
            Part.LineSegment(p1, p2).toShape(),
            Part.Arc(p2, V(cx + half + r, cy, z), p3).toShape(),
            Part.LineSegment(p3, p4).toShape(),
            Part.Arc(p4, V(cx - half - r, cy, z), p1).toShape(),
        ]
    )
    pocket = Part.Face(wire).extrude(V(0, 0, 7))
    return Part.makeBox(40, 30, 10).cut(pocket).removeSplitter()


def slot_rim(shape):
    """The slot's top rim: one straight edge (the blend runs round the tangent chain)."""
    for i, e in enumerate(shape.Edges):
        on_top = all(abs(v.Point.z - 10) < 1e-9 for v in e.Vertexes)
        inside = all(13 < v.Point.x < 27 and 10 < v.Point.y < 20 for v in e.Vertexes)
        if on_top and inside and e.Curve.TypeId == "Part::GeomLine":
            return [f"Edge{i + 1}"]
    raise ValueError("slot plate: no straight rim edge")


def cases():
    from freecad_blend.occ import parts

    plate = slot_plate()
    return [
        # name, shape, edges (None: whole solid), radius
        ("bracket", parts.bracket(), None, 1.0),
        ("moulded_box", parts.moulded_box(), None, 0.8),
        ("lever", parts.step_lever(), None, 2.0),
        ("slot_plate", plate, slot_rim(plate), 1.0),
    ]


def shoot(name, shape, edges, radius, figures):
    from freecad_blend.features.blend_feature import make_blend
    from freecad_blend.gui import continuity_view

    doc = App.newDocument(f"Shot_{name}")
    base = doc.addObject("Part::Feature", name)
    base.Shape = shape
    doc.recompute()
    blend = make_blend(base, edges or [], radius, whole_solid=edges is None)
    start = time.perf_counter()
    doc.recompute()
    seconds = time.perf_counter() - start
    if not blend.isValid():
        figures[name] = {"error": blend.getStatusString()}
        App.closeDocument(doc.Name)
        return
    ((_obj, report),) = continuity_view.show_continuity([blend], panel=False)
    blend.ViewObject.LineWidth = 2.0
    view = Gui.ActiveDocument.ActiveView
    view.viewIsometric()
    view.fitAll()
    wait(300)
    path = os.path.join(IMAGES, f"blend_{name}.png")
    view.saveImage(path, 640, 480, "White")
    counts = continuity_view.class_counts(report)
    figures[name] = {
        "edges": "all" if edges is None else edges,
        "radius": radius,
        "recompute_s": round(seconds, 2),
        "faces": blend.FaceCount,
        "max_g1_deg": blend.MaxG1Angle.Value,
        "max_g0_mm": blend.MaxG0Gap.Value,
        "edge_classes": counts,
        "png": os.path.relpath(path, ROOT),
        "png_bytes": os.path.getsize(path),
    }
    App.closeDocument(doc.Name)


def main():
    figures = {}
    try:
        os.makedirs(IMAGES, exist_ok=True)
        os.makedirs(OUT, exist_ok=True)
        Gui.getMainWindow().resize(1280, 800)
        Gui.activateWorkbench("BlendWorkbench")
        only = os.environ.get("BLEND_SHOTS_ONLY", "").split(",")
        for name, shape, edges, radius in cases():
            if only != [""] and name not in only:
                continue
            try:
                shoot(name, shape, edges, radius, figures)
            except Exception:
                figures[name] = {"error": traceback.format_exc()}
    finally:
        with open(os.path.join(OUT, "screenshots.json"), "w", encoding="utf-8") as f:
            json.dump(figures, f, indent=1, default=str)
        for doc in list(App.listDocuments()):
            App.closeDocument(doc)
        Gui.getMainWindow().close()
        os._exit(0)


QtCore.QTimer.singleShot(0, main)
