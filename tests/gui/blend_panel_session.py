"""Runs inside the FreeCAD GUI (``freecad blend_panel_session.py``) for test_blend_panel_gui.py.

It drives the Blend task panel on whole solids and corners: the preview runs in a child process
while the event loop keeps ticking, a newer change supersedes it, Cancel stops it and leaves the
document as it was, OK while it runs makes one feature in one undo step, a bad radius is refused
with the message in the panel and the report view, a corner gets a per-vertex setback from the
panel's table, and one edge of a tangent chain names the rest of the chain. What it measures goes
to ``$BLEND_GUI_OUT/panel_results.json``; every step records its own failure in ``errors``.
"""

import json
import os
import time
import traceback

import FreeCAD as App
import FreeCADGui as Gui
import Part
from PySide import QtCore, QtGui

OUT = os.environ["BLEND_GUI_OUT"]
V = App.Vector


def process_events():
    QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 20)


def wait(ms):
    loop = QtCore.QEventLoop()
    QtCore.QTimer.singleShot(ms, loop.quit)
    loop.exec_()


def wait_until(predicate, timeout_s):
    """Run the event loop until ``predicate()`` holds; False after ``timeout_s``."""
    end = time.perf_counter() + timeout_s
    while not predicate():
        if time.perf_counter() > end:
            return False
        wait(20)
    return True


class Ticker:
    """A 20 ms QTimer that counts its ticks and the longest gap between two (GUI responsiveness)."""

    def __init__(self):
        self.count = 0
        self.last = None
        self.max_gap = 0.0
        self.samples = []
        self.sample = None
        self.timer = QtCore.QTimer()
        self.timer.setInterval(20)
        self.timer.timeout.connect(self._tick)

    def _tick(self):
        now = time.perf_counter()
        if self.last is not None:
            self.max_gap = max(self.max_gap, now - self.last)
        self.last = now
        self.count += 1
        if self.sample is not None:
            self.samples.append(self.sample())

    def start(self, sample=None):
        self.count, self.last, self.max_gap, self.samples = 0, None, 0.0, []
        self.sample = sample
        self.timer.start()

    def stop(self):
        self.timer.stop()


def step(results, name):
    def run(fn):
        try:
            fn()
        except Exception:
            results["errors"].append(f"{name}: {traceback.format_exc()}")

    return run


def add_part(doc, name, shape):
    obj = doc.addObject("Part::Feature", name)
    obj.Shape = shape
    doc.recompute()
    return obj


def state(doc):
    return {"objects": sorted(o.Name for o in doc.Objects), "undo": doc.UndoCount}


def open_panel(**kwargs):
    from freecad_blend.gui.task_blend import BlendTaskPanel

    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
    panel = BlendTaskPanel(**kwargs)
    Gui.Control.showDialog(panel)
    process_events()
    return panel


def in_graph(node):
    graph = Gui.ActiveDocument.ActiveView.getSceneGraph()
    return node is not None and graph.findChild(node) >= 0


def pid_alive(pid):
    if not pid:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A killed child that its parent has not reaped yet is a zombie: not running.
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        return f.read().split(")")[-1].split()[0] != "Z"


def check_whole_solid_preview(results, doc):
    """A whole box: the preview runs while a 20 ms timer keeps ticking; a change supersedes it."""
    # a stepped block (24 sharp edges, 16 corners, four of them mixed): its whole-solid blend
    # takes long enough (1.5 s in-process on 2 cores) for a change to catch it running
    stepped = Part.makeBox(20, 20, 10).fuse(Part.makeBox(10, 10, 8, V(5, 5, 10)))
    box = add_part(doc, "WholeBox", stepped.removeSplitter())
    before = state(doc)
    panel = open_panel(base=box)
    answers = []
    original = panel.preview_process.on_answer
    panel.preview_process.on_answer = lambda a, m: (answers.append(a.get("id")), original(a, m))
    ticker = Ticker()
    ticker.start(lambda: (panel.preview_busy, panel.preview_label.text()))
    panel.radius.setValue(1.0)
    panel.whole_solid.setChecked(True)
    results["whole_busy_started"] = wait_until(lambda: panel.preview_busy, 5)
    # Let it run a moment, then change the radius: the running preview is superseded.
    wait(150)
    first = panel.preview_process.serial
    results["whole_ticks_first_600ms"] = ticker.count
    panel.radius.setValue(0.8)
    results["whole_done"] = wait_until(lambda: panel.preview_result is not None, 120)
    ticker.stop()
    busy_samples = [text for busy, text in ticker.samples if busy]
    results["whole_ticks_while_busy"] = len(busy_samples)
    results["whole_max_tick_gap_s"] = ticker.max_gap
    results["whole_busy_labels"] = sorted(
        {t.split(" ")[0] + " " + t.split(" ")[1] for t in busy_samples}
    )[:3]
    results["whole_elapsed_label_changes"] = len(set(busy_samples))
    results["whole_superseded"] = panel.preview_process.killed
    results["whole_answers"] = answers
    results["whole_first_serial"] = first
    results["whole_final_serial"] = panel.preview_process.serial
    results["whole_result"] = panel.preview_result
    results["whole_label"] = panel.preview_label.text()
    results["whole_node_in_graph"] = in_graph(panel.preview_node)
    results["whole_bar_hidden"] = panel.preview_bar.isHidden()
    results["whole_doc_unchanged"] = state(doc) == before
    # Cancel while a preview runs: the child is killed, nothing reaches the document.
    panel.radius.setValue(1.2)
    results["cancel_busy"] = wait_until(lambda: panel.preview_busy, 5)
    wait(300)
    process = panel.preview_process.process
    pid = int(process.processId()) if process is not None else 0
    results["cancel_child_alive_before"] = pid_alive(pid)
    results["cancel_returned"] = panel.reject()
    process_events()
    results["cancel_child_alive_after"] = pid_alive(pid)
    results["cancel_doc_unchanged"] = state(doc) == before
    results["cancel_dialog_open"] = bool(Gui.Control.activeDialog())
    results["cancel_node_in_graph"] = in_graph(panel.preview_node)


def check_ok_while_preview_runs(results, doc):
    """OK while the whole-solid preview runs: one valid feature, one undo step; undo removes it."""
    box = add_part(doc, "OkBox", Part.makeBox(10, 10, 10))
    before = state(doc)
    panel = open_panel(base=box)
    panel.radius.setValue(1.0)
    panel.whole_solid.setChecked(True)
    results["ok_busy"] = wait_until(lambda: panel.preview_busy, 5)
    wait(300)
    results["ok_returned"] = panel.accept()
    process_events()
    results["ok_preview_busy_after"] = panel.preview_busy
    added = [o for o in doc.Objects if o.Name not in before["objects"]]
    results["ok_added"] = [o.Name for o in added]
    results["ok_undo_steps"] = doc.UndoCount - before["undo"]
    if added:
        blend = added[0]
        results["ok_blend"] = {
            "valid": blend.isValid(),
            "status": blend.getStatusString(),
            "whole": bool(blend.WholeSolid),
            "faces": blend.FaceCount,
            "g1": blend.MaxG1Angle.Value,
            "g0": blend.MaxG0Gap.Value,
            "volume": blend.Shape.Volume,
        }
    results["ok_dialog_open"] = bool(Gui.Control.activeDialog())
    doc.undo()
    results["ok_after_undo"] = state(doc)["objects"] == before["objects"]
    results["ok_status_bar"] = Gui.getMainWindow().statusBar().currentMessage()


def report_view_text():
    view = Gui.getMainWindow().findChild(QtGui.QTextEdit, "Report view")
    return view.toPlainText() if view is not None else ""


def check_bad_radius(results, doc):
    """A 50 mm radius on a 10 mm cube: OK refuses, message in the panel and the report view."""
    box = add_part(doc, "BadBox", Part.makeBox(10, 10, 10))
    before = state(doc)
    panel = open_panel(base=box, edges=["Edge1"])
    panel.radius.setValue(50.0)
    results["bad_preview_done"] = wait_until(lambda: panel.preview_error is not None, 30)
    results["bad_preview_label"] = panel.preview_label.text()
    results["bad_returned"] = panel.accept()
    process_events()
    results["bad_status"] = panel.status.text()
    results["bad_report_view"] = [
        line for line in report_view_text().splitlines() if "does not fit" in line
    ]
    results["bad_doc_unchanged"] = state(doc) == before
    results["bad_dialog_open"] = bool(Gui.Control.activeDialog())
    # A malformed setback row is refused with the row named, before anything is computed.
    panel.radius.setValue(1.0)
    panel._add_setback_row("Vertex1", "", 2.0)
    panel.setback_table.item(0, 2).setText("x")
    results["bad_row_returned"] = panel.accept()
    results["bad_row_status"] = panel.status.text()
    results["bad_row_doc_unchanged"] = state(doc) == before
    panel.reject()
    process_events()


def check_own_radius(results, doc):
    """Edge3 gets its own 3 mm in the list, Edge1 keeps the common 2 mm; OK makes that Blend."""
    box = add_part(doc, "OwnBox", Part.makeBox(10, 10, 10))
    before = state(doc)
    panel = open_panel(base=box, edges=["Edge1", "Edge3"])
    panel.radius.setValue(3.0)
    panel.edge_list.item(1).setSelected(True)
    panel.own_radius_button.click()
    panel.radius.setValue(2.0)
    results["own_items"] = [panel.edge_list.item(i).text() for i in range(panel.edge_list.count())]
    serial = panel.preview_process.serial
    wait(400)
    results["own_done"] = wait_until(
        lambda: panel.preview_process.serial > serial and not panel.preview_busy, 30
    )
    results["own_preview"] = panel.preview_result
    results["own_macro"] = panel.macro_lines()
    results["own_returned"] = panel.accept()
    process_events()
    added = [o for o in doc.Objects if o.Name not in before["objects"]]
    results["own_undo_steps"] = doc.UndoCount - before["undo"]
    if added:
        blend = added[0]
        results["own_blend"] = {
            "valid": blend.isValid(),
            "status": blend.getStatusString(),
            "edge_radii": list(blend.EdgeRadii),
            "volume": blend.Shape.Volume,
        }
        edit = open_panel(obj=blend)
        results["own_edit_items"] = [
            edit.edge_list.item(i).text() for i in range(edit.edge_list.count())
        ]
        edit.reject()
        process_events()


def corner_edges(shape, index):
    vertex = shape.Vertexes[index]
    return [
        f"Edge{i + 1}"
        for i, e in enumerate(shape.Edges)
        if any(v.isSame(vertex) for v in e.Vertexes)
    ]


def check_corner_setback(results, doc):
    """A box corner of three 2 mm blends with a 3.5 mm setback at Vertex1 set in the table."""
    import freecad_blend

    shape = Part.makeBox(10, 10, 10)
    box = add_part(doc, "CornerBox", shape)
    edges = corner_edges(shape, 0)
    results["corner_edges"] = edges
    before = state(doc)
    panel = open_panel(base=box, edges=edges)
    panel.radius.setValue(2.0)
    results["corner_first_done"] = wait_until(lambda: panel.preview_result is not None, 30)
    results["corner_first"] = panel.preview_result
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.Name, box.Name, "Vertex1")
    panel.add_selected_vertices()
    results["corner_rows_default"] = panel.setback_entries()
    # A setback too small for the radii: the preview and OK name the vertex and the smallest one.
    serial = panel.preview_process.serial
    panel.setback_table.item(0, 2).setText("0.5")
    wait_until(lambda: panel.preview_process.serial > serial and not panel.preview_busy, 30)
    results["corner_small_preview"] = panel.preview_label.text()
    results["corner_small_returned"] = panel.accept()
    process_events()
    results["corner_small_status"] = panel.status.text()
    results["corner_small_doc_unchanged"] = state(doc) == before
    serial = panel.preview_process.serial
    panel.setback_table.item(0, 2).setText("3.5")  # the user types 3.5 in the Setback cell
    results["corner_rows"] = panel.setback_entries()
    results["corner_done"] = wait_until(
        lambda: panel.preview_process.serial > serial
        and panel.preview_result is not None
        and not panel.preview_busy,
        30,
    )
    results["corner_setback_preview"] = panel.preview_result
    # Three more corner previews on the warm child: the radius typed in.
    starts = panel.preview_process.starts
    warm = []
    for radius in (2.2, 2.4, 2.0):
        serial = panel.preview_process.serial
        panel.radius.setValue(radius)
        wait_until(
            lambda s=serial: panel.preview_process.serial > s
            and panel.preview_result is not None
            and not panel.preview_busy,
            30,
        )
        warm.append(panel.preview_result)
    results["corner_warm_previews"] = warm
    results["corner_children_started"] = panel.preview_process.starts - starts
    results["corner_macro"] = panel.macro_lines()
    results["corner_returned"] = panel.accept()
    process_events()
    added = [o for o in doc.Objects if o.Name not in before["objects"]]
    results["corner_undo_steps"] = doc.UndoCount - before["undo"]
    results["corner_added"] = [o.Name for o in added]
    if added:
        blend = added[0]
        # The same blends in the GUI process, timed in the same minute as the previews.
        start, cpu = time.perf_counter(), time.process_time()
        ref = freecad_blend.blend(shape, edges, 2.0, setback={"Vertex1": 3.5}, check=False)
        results["corner_in_process_s"] = [time.perf_counter() - start, time.process_time() - cpu]
        start, cpu = time.perf_counter(), time.process_time()
        auto = freecad_blend.blend(shape, edges, 2.0, check=False)
        results["corner_in_process_auto_s"] = [
            time.perf_counter() - start,
            time.process_time() - cpu,
        ]
        results["corner_blend"] = {
            "valid": blend.isValid(),
            "status": blend.getStatusString(),
            "setbacks": list(blend.Setbacks),
            "volume": blend.Shape.Volume,
            "faces": blend.FaceCount,
            "g1": blend.MaxG1Angle.Value,
            "g0": blend.MaxG0Gap.Value,
            "ref_volume": ref.shape.Volume,
            "auto_volume": auto.shape.Volume,
        }
        # Edit the feature: the table is loaded from its Setbacks.
        edit = open_panel(obj=blend)
        results["corner_edit_rows"] = edit.setback_entries()
        edit.reject()
        process_events()


def stadium(cx, cy, half, r, z):
    p1, p2 = V(cx - half, cy - r, z), V(cx + half, cy - r, z)
    p3, p4 = V(cx + half, cy + r, z), V(cx - half, cy + r, z)
    return Part.Wire(
        [
            Part.LineSegment(p1, p2).toShape(),
            Part.Arc(p2, V(cx + half + r, cy, z), p3).toShape(),
            Part.LineSegment(p3, p4).toShape(),
            Part.Arc(p4, V(cx - half - r, cy, z), p1).toShape(),
        ]
    )


def slot_plate():
    """40 x 30 x 10 plate with a blind rounded-end slot 6 deep: its top rim is a tangent chain."""
    plate = Part.makeBox(40, 30, 10)
    pocket = Part.Face(stadium(20, 15, 6, 4, 4)).extrude(V(0, 0, 7))
    return plate.cut(pocket).removeSplitter()


def check_tangent_chain(results, doc):
    """One straight edge of the slot's rim picked: the panel names the three that continue it."""
    shape = slot_plate()
    plate = add_part(doc, "SlotPlate", shape)
    rim = [
        f"Edge{i + 1}"
        for i, e in enumerate(shape.Edges)
        if all(abs(v.Point.z - 10) < 1e-9 for v in e.Vertexes)
        and all(13 < v.Point.x < 27 and 10 < v.Point.y < 20 for v in e.Vertexes)
    ]
    picked = next(n for n in rim if shape.Edges[int(n[4:]) - 1].Curve.TypeId == "Part::GeomLine")
    results["chain_rim"] = rim
    results["chain_picked"] = picked
    panel = open_panel(base=plate)
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.Name, plate.Name, picked)
    panel.radius.setValue(1.0)
    panel.add_selected()
    results["chain_done"] = wait_until(
        lambda: panel.preview_result is not None and not panel.preview_busy, 30
    )
    results["chain_result"] = panel.preview_result
    results["chain_label"] = panel.chain_label.text()
    panel.reject()
    process_events()


def check_tooltips_and_translation(results, doc):
    """Every widget of the panel has a tooltip; its texts go through translate()."""
    from freecad_blend.gui.task_blend import BlendTaskPanel

    class Marker(QtCore.QTranslator):
        def translate(self, context, text, disambiguation=None, n=-1):
            return f"[{text}]" if context == "Blend" else ""

    box = doc.getObject("WholeBox")
    panel = open_panel(base=box)
    kinds = (
        QtGui.QAbstractButton,
        QtGui.QAbstractSpinBox,
        QtGui.QListWidget,
        QtGui.QTableWidget,
        QtGui.QLineEdit,
        QtGui.QLabel,
        QtGui.QProgressBar,
    )
    widgets = [w for kind in kinds for w in panel.form.findChildren(kind)]
    results["tooltip_widgets"] = len(widgets)
    results["widgets_without_tooltip"] = [
        f"{type(w).__name__}:{w.objectName() or getattr(w, 'text', lambda: '')()}"
        for w in widgets
        if not w.toolTip() and w.objectName() != "qt_spinbox_lineedit"
    ]
    panel.reject()
    process_events()
    marker = Marker()
    QtGui.QApplication.installTranslator(marker)
    try:
        panel = BlendTaskPanel(base=box)
        texts = [g.title() for g in panel.form.findChildren(QtGui.QGroupBox)]
        texts += [b.text() for b in panel.form.findChildren(QtGui.QAbstractButton)]
        texts += [
            w.toolTip() for kind in kinds for w in panel.form.findChildren(kind) if w.toolTip()
        ]
        results["untranslated_texts"] = [t for t in texts if t and not t.startswith("[")]
        results["translated_texts"] = len(texts)
        panel.preview_timer.stop()
        panel.preview_process.release(panel._preview_answer)
    finally:
        QtGui.QApplication.removeTranslator(marker)


def main():
    results = {"errors": []}
    try:
        Gui.getMainWindow().resize(1280, 800)
        Gui.activateWorkbench("BlendWorkbench")
        doc = App.newDocument("PanelGui")
        process_events()
        for name, fn in (
            ("whole solid preview", check_whole_solid_preview),
            ("ok while preview", check_ok_while_preview_runs),
            ("bad radius", check_bad_radius),
            ("own radius", check_own_radius),
            ("corner setback", check_corner_setback),
            ("tangent chain", check_tangent_chain),
            ("tooltips", check_tooltips_and_translation),
        ):
            start = time.perf_counter()
            step(results, name)(lambda fn=fn: fn(results, doc))
            results.setdefault("step_seconds", {})[name] = round(time.perf_counter() - start, 2)
    except Exception:
        results["errors"].append(traceback.format_exc())
    finally:
        with open(os.path.join(OUT, "panel_results.json"), "w", encoding="utf-8") as f:
            json.dump(results, f, indent=1)
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        for name in list(App.listDocuments()):
            App.closeDocument(name)
        Gui.getMainWindow().close()
        os._exit(0)


QtCore.QTimer.singleShot(0, main)
