"""Runs inside the FreeCAD GUI (``freecad blend_gui_session.py``), driven by test_workbench_gui.py.

It exercises the workbench, writes what it measured to ``$BLEND_GUI_OUT/gui_results.json`` for the
pytest side to assert, saves screenshots next to it, then closes every document (so FreeCAD does
not wait on a save dialog) and the main window. Every step catches its own failure into
``results["errors"]`` so that the JSON is always written and FreeCAD always quits.
"""

import json
import os
import traceback

import FreeCAD as App
import FreeCADGui as Gui
import Part
from PySide import QtCore, QtGui

OUT = os.environ["BLEND_GUI_OUT"]
COMMANDS = ("Blend_Blend", "Blend_CheckContinuity", "Blend_ExportRadiosity", "Blend_Radiosity")
WINDOW_SIZE = (1280, 800)


def process_events(rounds=5):
    for _ in range(rounds):
        QtGui.QApplication.processEvents()


def wait(ms):
    """Run the event loop for ``ms`` milliseconds (timers such as the command update fire)."""
    loop = QtCore.QEventLoop()
    QtCore.QTimer.singleShot(ms, loop.quit)
    loop.exec_()


def is_active(name):
    return bool(Gui.Command.get(name).isActive())


def step(results, name):
    """Decorator-like runner: run ``fn`` and store its failure under ``name`` in ``errors``."""

    def run(fn):
        try:
            fn()
        except Exception:
            results["errors"].append(f"{name}: {traceback.format_exc()}")

    return run


def check_workbench(results):
    mw = Gui.getMainWindow()
    results["workbench_listed"] = "BlendWorkbench" in Gui.listWorkbenches()
    Gui.activateWorkbench("BlendWorkbench")
    process_events()
    results["active_workbench"] = Gui.activeWorkbench().name()
    registered = set(Gui.listCommands())
    results["registered"] = {name: name in registered for name in COMMANDS}
    toolbars = [t for t in mw.findChildren(QtGui.QToolBar) if t.windowTitle() == "Blend"]
    results["toolbar_visible"] = any(t.isVisible() for t in toolbars)
    results["toolbar_actions"] = [a.text() for t in toolbars for a in t.actions() if a.text()]
    menus = [a for a in mw.menuBar().actions() if a.text().replace("&", "") == "Blend"]
    results["menu_actions"] = [
        a.text() for m in menus for a in m.menu().actions() if a.text() and not a.isSeparator()
    ]
    results["menu_text"] = {n: Gui.Command.get(n).getInfo()["menuText"] for n in COMMANDS}
    icons = {}
    for name in COMMANDS:
        pixmap = Gui.Command.get(name).getInfo()["pixmap"]
        icons[name] = {"path": pixmap, "exists": os.path.isfile(pixmap)}
    results["icons"] = icons
    results["active_without_document"] = {name: is_active(name) for name in COMMANDS}


def build_document(results):
    doc = App.newDocument("BlendGui")
    results["active_empty_document"] = {name: is_active(name) for name in COMMANDS}
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = 10.0, 10.0, 10.0
    solid = Part.makeBox(10.0, 10.0, 10.0, App.Vector(15.0, 0.0, 0.0))
    # Edge index 0 of a makeBox is the vertical edge at x = 15, y = 0.
    filleted = doc.addObject("Part::Feature", "Filleted")
    filleted.Shape = solid.makeFillet(2.0, [solid.Edges[0]])
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    results["active_with_solids"] = {name: is_active(name) for name in COMMANDS}
    return doc


def check_continuity(results, doc):
    from freecad_blend.gui.commands import COMMANDS as INSTANCES
    from freecad_blend.gui.continuity_view import CLASS_BY_KEY

    box, filleted = doc.getObject("Box"), doc.getObject("Filleted")
    undo_before = doc.UndoCount
    error = INSTANCES["Blend_CheckContinuity"].check([box, filleted])
    process_events()
    results["continuity_error"] = error
    results["continuity_undo_steps"] = doc.UndoCount - undo_before
    rgb_to_key = {tuple(round(c, 3) for c in cls.rgb): key for key, cls in CLASS_BY_KEY.items()}
    colours = {}
    for obj in (box, filleted):
        keys = []
        for colour in obj.ViewObject.LineColorArray:
            keys.append(rgb_to_key.get(tuple(round(c, 3) for c in colour[:3]), "other"))
        colours[obj.Name] = {"edges": len(obj.Shape.Edges), "classes": keys}
    results["edge_classes"] = colours
    # The colours are one undo step: undo gives back the single default line colour, redo them.
    doc.undo()
    results["colours_after_undo"] = [len(o.ViewObject.LineColorArray) for o in (box, filleted)]
    doc.redo()
    results["colours_after_redo"] = [len(o.ViewObject.LineColorArray) for o in (box, filleted)]
    panel = Gui.getMainWindow().findChild(QtGui.QWidget, "ContinuityTaskPanel")
    table = panel.findChild(QtGui.QTableWidget) if panel is not None else None
    results["continuity_panel_rows"] = table.rowCount() if table is not None else None
    if table is not None:
        rows = []
        for r in range(table.rowCount()):
            rows.append([table.item(r, c).text() for c in range(table.columnCount())])
        results["continuity_panel_table"] = rows


def composite_screenshot(stem):
    """Save ``<stem>_window.png`` (grab()), ``<stem>_view.png`` (saveImage) and ``<stem>.png``.

    The main window's grab() leaves the OpenGL view blank, so the view rendered by saveImage is
    painted over its place. Returns (composite path, view image).
    """
    mw = Gui.getMainWindow()
    view = Gui.ActiveDocument.ActiveView
    widget = view.graphicsView()
    size = widget.size()
    view_png = os.path.join(OUT, stem + "_view.png")
    view.saveImage(view_png, size.width(), size.height(), "White")
    window = mw.grab()
    window.save(os.path.join(OUT, stem + "_window.png"))
    composite = QtGui.QPixmap(window)
    painter = QtGui.QPainter(composite)
    painter.drawImage(widget.mapTo(mw, QtCore.QPoint(0, 0)), QtGui.QImage(view_png))
    painter.end()
    composite_png = os.path.join(OUT, stem + ".png")
    composite.save(composite_png)
    return composite_png, QtGui.QImage(view_png)


def save_screenshots(results, doc):
    """The workbench with the continuity panel, then with the Blend task panel open."""
    mw = Gui.getMainWindow()
    combo = mw.findChild(QtGui.QDockWidget, "Combo View")
    if combo is not None:
        mw.resizeDocks([combo], [420], QtCore.Qt.Horizontal)
    view = Gui.ActiveDocument.ActiveView
    view.viewIsometric()
    view.fitAll()
    Gui.Command.update()  # refresh every command's enabled state now
    wait(800)
    toolbars = [t for t in mw.findChildren(QtGui.QToolBar) if t.windowTitle() == "Blend"]
    results["toolbar_enabled"] = [a.isEnabled() for t in toolbars for a in t.actions() if a.text()]
    composite_png, image = composite_screenshot("blend_workbench")
    # Count non-white pixels of the rendered view: a blank render would have none.
    step_px = 4
    inked = 0
    for y in range(0, image.height(), step_px):
        for x in range(0, image.width(), step_px):
            if QtGui.QColor(image.pixel(x, y)).lightness() < 245:
                inked += 1
    results["screenshot"] = {
        "composite": composite_png,
        "view_size": [image.width(), image.height()],
        "view_dark_fraction": inked
        / max(1, len(range(0, image.width(), step_px)))
        / max(1, len(range(0, image.height(), step_px))),
    }
    blend = doc.getObject(results["command_added"][0])
    Gui.ActiveDocument.setEdit(blend.Name, 0)
    wait(300)
    panel_png, _image = composite_screenshot("blend_task_panel")
    results["panel_screenshot"] = panel_png
    form = Gui.getMainWindow().findChild(QtGui.QWidget, "BlendTaskPanel")
    results["edit_over_continuity_panel"] = form is not None and form.isVisible()
    Gui.Control.closeDialog()
    Gui.ActiveDocument.resetEdit()


def check_export(results, doc):
    """Export the whole document without a file dialog, then a path that cannot be written."""
    from freecad_blend.gui.commands import COMMANDS as INSTANCES

    command = INSTANCES["Blend_ExportRadiosity"]
    Gui.Selection.clearSelection()
    path = os.path.join(OUT, "blend_gui_scene.glb")
    if os.path.exists(path):
        os.remove(path)
    undo_before = doc.UndoCount
    results["export_error"] = command.export(path)
    results["export_path"] = path
    results["export_undo_steps"] = doc.UndoCount - undo_before
    results["export_bad_path_error"] = command.export(os.path.join(OUT, "no-such-dir", "x.glb"))


def check_task_panel(results, doc):
    """Open Blend edges with no selection, pick an edge, try a radius that cannot fit, cancel."""
    from freecad_blend.gui.task_blend import BlendTaskPanel

    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
    process_events()
    names_before = sorted(o.Name for o in doc.Objects)
    undo_before = doc.UndoCount
    Gui.Selection.clearSelection()
    Gui.runCommand("Blend_Blend")
    process_events()
    results["panel_opened"] = bool(Gui.Control.activeDialog())
    form = Gui.getMainWindow().findChild(QtGui.QWidget, "BlendTaskPanel")
    results["panel_form_found"] = form is not None
    Gui.Control.closeDialog()
    process_events()
    # Gui.Control does not hand back the command's panel instance: show one we can drive.
    panel = BlendTaskPanel()
    Gui.Control.showDialog(panel)
    Gui.Selection.addSelection(doc.Name, "Box", "Edge1")
    Gui.Selection.addSelection(doc.Name, "Box", "Edge3")
    panel.add_selected()
    results["panel_edges"] = panel.edges()
    results["panel_base"] = panel.base.Name if panel.base is not None else None
    panel.edge_list.item(1).setSelected(True)
    panel.remove_chosen()
    results["panel_edges_after_remove"] = panel.edges()
    # A 50 mm ball cannot roll along a 10 mm cube's edge: OK must fail and leave the document.
    panel.radius.setValue(50.0)
    results["panel_accept_returned"] = panel.accept()
    results["panel_status"] = panel.status.text()
    results["panel_objects_after_bad_ok"] = sorted(o.Name for o in doc.Objects)
    results["panel_undo_steps_after_bad_ok"] = doc.UndoCount - undo_before
    results["panel_open_after_bad_ok"] = bool(Gui.Control.activeDialog())
    panel.reject()
    process_events()
    results["panel_objects_before"] = names_before
    results["panel_objects_after_cancel"] = sorted(o.Name for o in doc.Objects)
    results["panel_undo_steps_after_cancel"] = doc.UndoCount - undo_before
    results["panel_closed"] = not Gui.Control.activeDialog()


def check_view_provider(results, doc):
    """A Blend made by the macro API: its view provider, edit panel and delete behaviour."""
    from freecad_blend.features.blend_feature import make_blend

    box = doc.getObject("Box")
    blend = make_blend(box, ["Edge1", "Edge2"], 1.0, radius_end=2.0)
    doc.recompute()
    process_events()
    vp = blend.ViewObject.Proxy
    results["vp_class"] = f"{type(vp).__module__}.{type(vp).__name__}"
    results["vp_icon"] = vp.getIcon()
    results["vp_children"] = [o.Name for o in vp.claimChildren()]
    results["vp_base_hidden"] = not box.ViewObject.Visibility
    Gui.ActiveDocument.setEdit(blend.Name, 0)
    process_events()
    form = Gui.getMainWindow().findChild(QtGui.QWidget, "BlendTaskPanel")
    edges = form.findChild(QtGui.QListWidget) if form is not None else None
    items = [edges.item(i) for i in range(edges.count())] if edges is not None else []
    results["vp_edit_edges"] = [item.text() for item in items]
    checks = form.findChildren(QtGui.QCheckBox) if form is not None else []
    results["vp_edit_checks"] = {c.text(): c.isChecked() for c in checks}
    results["vp_edit_base_shown"] = bool(box.ViewObject.Visibility)
    cancel = [
        b
        for b in Gui.getMainWindow().findChildren(QtGui.QPushButton)
        if b.isVisible() and b.text().replace("&", "") == "Cancel"
    ]
    results["vp_cancel_buttons"] = len(cancel)
    if cancel:
        cancel[0].click()
    process_events()
    results["vp_dialog_open_after_cancel"] = bool(Gui.Control.activeDialog())
    results["vp_in_edit_after_cancel"] = Gui.ActiveDocument.getInEdit() is not None
    results["vp_after_cancel_visible"] = {
        "Box": bool(box.ViewObject.Visibility),
        "Blend": bool(blend.ViewObject.Visibility),
    }
    blend_name = blend.Name
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(blend)
    Gui.runCommand("Std_Delete")  # the tree's Delete: goes through the view provider's onDelete
    process_events()
    results["vp_deleted"] = doc.getObject(blend_name) is None
    results["vp_base_visible_after_delete"] = bool(box.ViewObject.Visibility)


def check_blend_command(results, doc):
    """Blend edges on a selected edge: a refused radius first, then the default; edit it with OK."""
    from freecad_blend.gui.task_blend import PREFERENCES, BlendTaskPanel

    box = doc.getObject("Box")
    params = App.ParamGet(PREFERENCES)

    def run_blend_command():
        names = {o.Name for o in doc.Objects}
        undo = doc.UndoCount
        Gui.Selection.clearSelection()
        Gui.Selection.addSelection(doc.Name, "Box", "Edge1")
        Gui.runCommand("Blend_Blend")
        process_events()
        added = sorted(o.Name for o in doc.Objects if o.Name not in names)
        return added, doc.UndoCount - undo

    params.SetFloat("DefaultRadius", 50.0)  # does not fit on the 10 mm cube
    added, steps = run_blend_command()
    results["command_bad_added"] = added
    results["command_bad_undo_steps"] = steps
    results["command_bad_box_visible"] = bool(box.ViewObject.Visibility)
    params.SetFloat("DefaultRadius", 2.0)
    added, steps = run_blend_command()
    results["command_added"] = added
    results["command_undo_steps"] = steps
    blend = doc.getObject(added[0])
    results["command_blend"] = {
        "valid": blend.isValid(),
        "status": blend.getStatusString(),
        "radius": blend.Radius.Value,
        "edges": list(blend.Base[1]),
        "volume": blend.Shape.Volume,
        "faces": blend.FaceCount,
        "box_visible": bool(box.ViewObject.Visibility),
    }
    # Edit through the panel: radius 3 mm, OK; one more undo step.
    undo = doc.UndoCount
    panel = BlendTaskPanel(obj=blend)
    Gui.Control.showDialog(panel)
    process_events()
    panel.radius.setValue(3.0)
    results["edit_accept_returned"] = panel.accept()
    process_events()
    from freecad_blend.gui.continuity_view import CLASS_BY_KEY as _KEYS

    _rgb = {tuple(round(c, 3) for c in cls.rgb): key for key, cls in _KEYS.items()}
    results["edit_colours_after_recompute"] = [
        _rgb.get(tuple(round(c, 3) for c in colour[:3]), "other")
        for colour in blend.ViewObject.LineColorArray
    ]
    results["edit_blend"] = {
        "valid": blend.isValid(),
        "radius": blend.Radius.Value,
        "volume": blend.Shape.Volume,
        "undo_steps": doc.UndoCount - undo,
        "dialog_open": bool(Gui.Control.activeDialog()),
        "blend_visible": bool(blend.ViewObject.Visibility),
        "box_visible": bool(box.ViewObject.Visibility),
    }
    Gui.Selection.clearSelection()
    from freecad_blend.gui.commands import COMMANDS as INSTANCES

    results["blend_continuity_error"] = INSTANCES["Blend_CheckContinuity"].check([blend])
    process_events()
    from freecad_blend.gui.continuity_view import CLASS_BY_KEY

    rgb_to_key = {tuple(round(c, 3) for c in cls.rgb): key for key, cls in CLASS_BY_KEY.items()}
    results["blend_edge_classes"] = [
        rgb_to_key.get(tuple(round(c, 3) for c in colour[:3]), "other")
        for colour in blend.ViewObject.LineColorArray
    ]


def check_preferences(results):
    """The preferences page: registered class, load and save through the parameter group."""
    from freecad_blend.gui.preferences import PREFERENCES, BlendPreferencePage

    params = App.ParamGet(PREFERENCES)
    params.SetFloat("SetbackFactor", 1.25)
    page = BlendPreferencePage()
    page.loadSettings()
    results["prefs_loaded_setback_factor"] = page.boxes["SetbackFactor"].value()
    page.boxes["DefaultTolerance"].setValue(0.0005)
    page.executable.setText("/opt/radiosity/bin/radiosity")
    page.saveSettings()
    results["prefs_saved"] = {
        "DefaultTolerance": params.GetFloat("DefaultTolerance", 0.0),
        "RadiosityExecutable": params.GetString("RadiosityExecutable", ""),
    }
    tips = [w.toolTip() for w in page.form.findChildren(QtGui.QWidget) if w.isWidgetType()]
    inputs = page.form.findChildren(QtGui.QDoubleSpinBox) + page.form.findChildren(QtGui.QLineEdit)
    results["prefs_inputs_without_tooltip"] = [w.objectName() for w in inputs if not w.toolTip()]
    results["prefs_tooltips"] = len([t for t in tips if t])
    # Back to the values the rest of the session expects.
    params.SetFloat("DefaultTolerance", 1e-4)
    params.SetFloat("SetbackFactor", 0.0)
    params.SetString("RadiosityExecutable", "")


def wait_for_preview(panel, timeout_ms=30_000):
    """Run the event loop until the panel's preview process has answered (it runs in a child)."""
    waited = 0
    while panel.preview_busy and waited < timeout_ms:
        wait(20)
        waited += 20


def check_preview(results, doc):
    """The task panel's live preview: debounced, only the chosen edges, removed on Cancel."""
    from freecad_blend.gui.task_blend import PREVIEW_DELAY_MS, BlendTaskPanel

    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
    box = doc.getObject("Box")
    names_before = sorted(o.Name for o in doc.Objects)
    panel = BlendTaskPanel(base=box, edges=["Edge1"])
    Gui.Control.showDialog(panel)
    panel.radius.setValue(2.5)
    panel.radius.setValue(3.0)  # two quick changes: one recompute after the pause
    results["preview_before_delay"] = panel.preview_result
    wait(PREVIEW_DELAY_MS + 100)
    wait_for_preview(panel)
    results["preview_after_delay"] = panel.preview_result
    graph = Gui.ActiveDocument.ActiveView.getSceneGraph()
    results["preview_node_in_graph"] = (
        panel.preview_node is not None and graph.findChild(panel.preview_node) >= 0
    )
    results["preview_label"] = panel.preview_label.text()
    Gui.Selection.addSelection(doc.Name, "Box", "Edge3")
    panel.add_selected()
    wait(PREVIEW_DELAY_MS + 100)
    wait_for_preview(panel)
    results["preview_two_edges"] = panel.preview_result
    panel.radius.setValue(50.0)
    wait(PREVIEW_DELAY_MS + 100)
    wait_for_preview(panel)
    results["preview_refused_label"] = panel.preview_label.text()
    results["preview_refused_node"] = panel.preview_node is not None
    panel.radius.setValue(2.0)
    wait(PREVIEW_DELAY_MS + 100)
    wait_for_preview(panel)
    node = panel.preview_node
    composite_screenshot("blend_preview")
    widgets = panel.form.findChildren(QtGui.QAbstractButton) + panel.form.findChildren(
        QtGui.QAbstractSpinBox
    )
    results["panel_inputs_without_tooltip"] = [
        w.text() if hasattr(w, "text") else w.objectName() for w in widgets if not w.toolTip()
    ]
    panel.reject()
    process_events()
    results["preview_node_after_cancel"] = node is not None and graph.findChild(node) >= 0
    results["preview_objects_unchanged"] = sorted(o.Name for o in doc.Objects) == names_before
    Gui.Selection.clearSelection()


def check_radiosity(results):
    """Render with radiosity on a box in a lit room: processes, progress, results, import."""
    from freecad_blend.gui.commands import COMMANDS as INSTANCES

    doc = App.newDocument("RadiosityGui")
    outer = Part.makeBox(1200, 1200, 1000, App.Vector(-600, -600, -10))
    inner = Part.makeBox(1180, 1180, 980, App.Vector(-590, -590, 0))
    room = doc.addObject("Part::Feature", "Room")
    room.Shape = outer.cut(inner)
    box = doc.addObject("Part::Feature", "Box")
    box.Shape = Part.makeBox(300, 300, 300, App.Vector(-150, -150, 0))
    lamp = doc.addObject("Part::Feature", "Lamp")
    lamp.Shape = Part.makeBox(300, 300, 10, App.Vector(-150, -150, 960))
    lamp.addProperty("App::PropertyVector", "RadiosityEmission")
    lamp.RadiosityEmission = App.Vector(10.0, 10.0, 10.0)
    doc.recompute()
    results["radiosity_active"] = is_active("Blend_Radiosity")
    out_dir = os.path.join(OUT, "radiosity-gui")
    command = INSTANCES["Blend_Radiosity"]
    # A bad executable: refused at once, with the preference named.
    bad = command.render(out_dir, executable="/nonexistent/radiosity")
    results["radiosity_bad_error"] = bad.error
    run = command.render(
        out_dir, solve_options={"unshot": 0.05}, walkthrough_frames=3, image_size=(320, 240)
    )
    values = []
    loop = QtCore.QEventLoop()
    run.finished.connect(loop.quit)
    sampler = QtCore.QTimer()
    sampler.timeout.connect(lambda: values.append(run.dialog.value() if run.dialog else None))
    sampler.start(100)
    QtCore.QTimer.singleShot(90_000, loop.quit)
    if run.error is None and run.outputs is None:
        loop.exec_()
    sampler.stop()
    results["radiosity_error"] = run.error
    results["radiosity_outputs"] = run.outputs
    results["radiosity_progress_values"] = [v for v in values if v is not None]
    process_events()
    dialog = run.results_dialog
    results["radiosity_dialog_images"] = (
        [lbl.pixmap().width() for lbl in dialog.image_labels] if dialog is not None else []
    )
    results["radiosity_dialog_text"] = dialog.folder_label.text() if dialog is not None else ""
    result_doc = run.result_document
    meshes = {}
    if result_doc is not None:
        for obj in result_doc.Objects:
            meshes[obj.Label] = {
                "points": obj.Mesh.CountPoints,
                "colours": len(obj.VertexColors),
                "coloring": bool(obj.ViewObject.Coloring),
                "mean": sum(sum(c[:3]) for c in obj.VertexColors)
                / max(1, 3 * len(obj.VertexColors)),
                "zmax": obj.Mesh.BoundBox.ZMax,
            }
        # The room's outside is unlit (black): hide it to see the lit box, lamp and floor.
        result_doc.getObject("Room").ViewObject.Visibility = False
        Gui.ActiveDocument.ActiveView.viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        wait(300)
        composite_screenshot("radiosity_result")
        if dialog is not None:
            dialog.grab().save(os.path.join(OUT, "radiosity_dialog.png"))
            dialog.close()
    results["radiosity_meshes"] = meshes


def main():
    results = {"errors": []}
    doc = None
    try:
        Gui.getMainWindow().resize(*WINDOW_SIZE)
        step(results, "workbench")(lambda: check_workbench(results))
        doc = build_document(results)
        step(results, "continuity")(lambda: check_continuity(results, doc))
        step(results, "export")(lambda: check_export(results, doc))
        step(results, "task panel")(lambda: check_task_panel(results, doc))
        step(results, "view provider")(lambda: check_view_provider(results, doc))
        step(results, "blend command")(lambda: check_blend_command(results, doc))
        step(results, "screenshot")(lambda: save_screenshots(results, doc))
        step(results, "preferences")(lambda: check_preferences(results))
        step(results, "preview")(lambda: check_preview(results, doc))
        step(results, "radiosity")(lambda: check_radiosity(results))
        console = Gui.getMainWindow().findChild(QtGui.QPlainTextEdit, "Python console")
        results["python_console"] = console.toPlainText() if console is not None else ""
    except Exception:
        results["errors"].append(traceback.format_exc())
    finally:
        with open(os.path.join(OUT, "gui_results.json"), "w", encoding="utf-8") as f:
            json.dump(results, f, indent=1)
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        for name in list(App.listDocuments()):
            App.closeDocument(name)
        Gui.getMainWindow().close()


# Echo every doCommand line in the Python console, as the macro recorder gets them, to check them.
App.ParamGet("User parameter:BaseApp/Preferences/Macro").SetBool("ScriptToPyConsole", True)
# Run once the event loop is up, so that the 3D view has a GL context when it renders.
QtCore.QTimer.singleShot(0, main)
