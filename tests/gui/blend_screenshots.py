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
from PySide import QtCore, QtGui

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


def window_shot(path, width=960):
    """The main window (grab) with the 3D view (saveImage) painted in, scaled to ``width``."""
    mw = Gui.getMainWindow()
    view = Gui.ActiveDocument.ActiveView
    widget = view.graphicsView()
    size = widget.size()
    view_png = os.path.join(OUT, "view.png")
    view.saveImage(view_png, size.width(), size.height(), "White")
    window = mw.grab()
    painter = QtGui.QPainter(window)
    painter.drawImage(widget.mapTo(mw, QtCore.QPoint(0, 0)), QtGui.QImage(view_png))
    painter.end()
    window.scaledToWidth(width, QtCore.Qt.SmoothTransformation).save(path)
    return os.path.getsize(path)


def shoot_panel(figures):
    """The task panel on the whole bracket: while the preview runs, and once it is shown."""
    from freecad_blend.gui.task_blend import BlendTaskPanel
    from freecad_blend.occ import parts

    doc = App.newDocument("Shot_panel")
    base = doc.addObject("Part::Feature", "Bracket")
    base.Shape = parts.bracket()
    doc.recompute()
    mw = Gui.getMainWindow()
    combo = mw.findChild(QtGui.QDockWidget, "Combo View")
    if combo is not None:
        mw.resizeDocks([combo], [420], QtCore.Qt.Horizontal)
    report = mw.findChild(QtGui.QDockWidget, "Report view")
    if report is not None:
        report.hide()
    view = Gui.ActiveDocument.ActiveView
    view.viewIsometric()
    view.fitAll()
    panel = BlendTaskPanel(base=base)
    Gui.Control.showDialog(panel)
    panel.radius.setValue(1.0)
    panel.whole_solid.setChecked(True)
    view.fitAll()
    end = time.perf_counter() + 10
    while not panel.preview_busy and time.perf_counter() < end:
        wait(50)
    wait(2500)
    busy = os.path.join(IMAGES, "blend_panel_busy.png")
    busy_bytes = window_shot(busy)
    end = time.perf_counter() + 120
    while panel.preview_busy and time.perf_counter() < end:
        wait(100)
    wait(300)
    done = os.path.join(IMAGES, "blend_panel_preview.png")
    done_bytes = window_shot(done)
    figures["panel"] = {
        "preview": panel.preview_result,
        "label": panel.preview_label.text(),
        "png_bytes": [busy_bytes, done_bytes],
    }
    panel.reject()
    App.closeDocument(doc.Name)


def main():
    figures = {}
    try:
        os.makedirs(IMAGES, exist_ok=True)
        os.makedirs(OUT, exist_ok=True)
        Gui.getMainWindow().resize(1280, 900)
        Gui.activateWorkbench("BlendWorkbench")
        only = os.environ.get("BLEND_SHOTS_ONLY", "").split(",")
        for name, shape, edges, radius in cases():
            if only != [""] and name not in only:
                continue
            try:
                shoot(name, shape, edges, radius, figures)
            except Exception:
                figures[name] = {"error": traceback.format_exc()}
        if only == [""] or "panel" in only:
            try:
                shoot_panel(figures)
            except Exception:
                figures["panel"] = {"error": traceback.format_exc()}
    finally:
        with open(os.path.join(OUT, "screenshots.json"), "w", encoding="utf-8") as f:
            json.dump(figures, f, indent=1, default=str)
        for doc in list(App.listDocuments()):
            App.closeDocument(doc)
        Gui.getMainWindow().close()
        os._exit(0)


QtCore.QTimer.singleShot(0, main)
