"""Task panel of the Blend feature: pick edges, set the radii, setback and tolerance.

The panel changes nothing in the document while it is open: a live preview (the blend faces of the
chosen edges only, computed a moment after the last change and shown as a Coin node over the base)
lets the user judge the radius first. The preview is computed by a ``freecadcmd`` child process
(:mod:`freecad_blend.gui.preview_process`), so the GUI stays responsive even for a whole solid; the
panel shows a busy bar and the elapsed time, a newer change supersedes a running preview, Cancel
stops it and OK stops it before the blend is computed in the document. OK writes the whole edit
as recorded macro lines in one transaction (create the feature, or set the properties of the
edited one, then recompute); if the recompute leaves the feature invalid the transaction is
aborted, the document is as it was, and the message is shown in the panel and the report view
with the place named. Cancel aborts any open transaction of the panel and closes it.
"""

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from freecad_blend.features.blend_feature import (
    format_edge_radii,
    format_radius_law,
    parse_edge_radii,
    parse_radius_law,
    parse_setbacks,
)
from freecad_blend.gui import preview_process
from freecad_blend.gui.icons import icon
from freecad_blend.gui.recording import object_ref, run_in_transaction, verify_valid

PREFERENCES = "User parameter:BaseApp/Preferences/Mod/Blend"


def translate(text):
    return QtGui.QApplication.translate("Blend", text)


def default_radius():
    """The radius new blends start with (preference ``DefaultRadius``, 1 mm)."""
    return App.ParamGet(PREFERENCES).GetFloat("DefaultRadius", 1.0)


def default_tolerance():
    """The fitting tolerance new blends start with (preference ``DefaultTolerance``, 1e-4 mm)."""
    return App.ParamGet(PREFERENCES).GetFloat("DefaultTolerance", 1e-4)


def default_setback(radius):
    """Setback of a new blend: preference ``SetbackFactor`` times ``radius`` (0: automatic)."""
    return App.ParamGet(PREFERENCES).GetFloat("SetbackFactor", 0.0) * float(radius)


#: the preview waits this long after the last change before it recomputes (debounce)
PREVIEW_DELAY_MS = 350
PREVIEW_RGB = (1.0, 0.55, 0.1)


def selected_edges():
    """``(object, [edge names])`` of the first object with edges in the 3D selection, or None."""
    for sel in Gui.Selection.getSelectionEx():
        edges = [name for name in sel.SubElementNames if name.startswith("Edge")]
        if edges:
            return sel.Object, edges
    return None


class BlendTaskPanel:
    """Create a Blend (``obj`` None, optionally with ``base`` and ``edges``) or edit ``obj``."""

    def __init__(self, obj=None, base=None, edges=()):
        self.obj = obj
        if obj is not None:
            self.doc = obj.Document
        else:
            self.doc = base.Document if base is not None else App.ActiveDocument
        if obj is not None:
            base, edges = obj.Base if obj.Base else (None, ())
        self.base = base
        self.preview_node = None
        self.preview_result = None
        self.preview_error = None
        self.edge_radii = {}  # edge name -> radius or (r_start, r_end): the list's own radii
        self.preview_process = preview_process.shared(self._preview_answer)
        self.form = self._build_form()
        self._load(obj, edges)
        if self.base is not None and self.preview_check.isChecked():
            self.preview_process.warm_up()
        # While editing, the user picks edges on the base: show it and hide the blend.
        self._shown_base = False
        if obj is not None and base is not None and base.ViewObject is not None:
            self._shown_base = not base.ViewObject.Visibility
            base.ViewObject.show()
            obj.ViewObject.hide()

    # ---- form -------------------------------------------------------------------------------

    def _build_form(self):
        form = QtGui.QWidget()
        form.setObjectName("BlendTaskPanel")
        form.setWindowTitle(translate("Blend edges"))
        form.setWindowIcon(QtGui.QIcon(icon("Blend_Blend")))
        layout = QtGui.QVBoxLayout(form)

        edges_box = QtGui.QGroupBox(translate("Edges"))
        edges_layout = QtGui.QVBoxLayout(edges_box)
        self.base_label = QtGui.QLabel()
        self.base_label.setToolTip(translate("The object whose edges are blended"))
        edges_layout.addWidget(self.base_label)
        self.edge_list = QtGui.QListWidget()
        self.edge_list.setSelectionMode(QtGui.QAbstractItemView.ExtendedSelection)
        self.edge_list.setMaximumHeight(160)
        self.edge_list.setToolTip(translate("Edges of the base object to blend"))
        edges_layout.addWidget(self.edge_list)
        buttons = QtGui.QHBoxLayout()
        self.add_button = QtGui.QPushButton(translate("Add selected"))
        self.add_button.setToolTip(translate("Add the edges selected in the 3D view"))
        self.remove_button = QtGui.QPushButton(translate("Remove"))
        self.remove_button.setToolTip(translate("Remove the edges selected in the list"))
        buttons.addWidget(self.add_button)
        buttons.addWidget(self.remove_button)
        edges_layout.addLayout(buttons)
        own_buttons = QtGui.QHBoxLayout()
        self.own_radius_button = QtGui.QPushButton(translate("Own radius"))
        self.own_radius_button.setToolTip(
            translate(
                "Give the edges selected in the list the radius (and end radius) set below; "
                "the list shows it after the edge name"
            )
        )
        self.common_radius_button = QtGui.QPushButton(translate("Common radius"))
        self.common_radius_button.setToolTip(
            translate("Let the edges selected in the list use the common radius again")
        )
        own_buttons.addWidget(self.own_radius_button)
        own_buttons.addWidget(self.common_radius_button)
        edges_layout.addLayout(own_buttons)
        self.whole_solid = QtGui.QCheckBox(translate("Whole solid (every sharp edge)"))
        self.whole_solid.setToolTip(
            translate(
                "Blend every sharp edge of the base: the global planner chooses the edges and "
                "the corner setbacks; the edge list is not used"
            )
        )
        edges_layout.addWidget(self.whole_solid)
        self.chain_label = QtGui.QLabel()
        self.chain_label.setWordWrap(True)
        self.chain_label.setToolTip(
            translate(
                "Edges that continue a chosen edge tangentially are blended with it, as Part "
                "Fillet does; the preview lists them here"
            )
        )
        edges_layout.addWidget(self.chain_label)
        layout.addWidget(edges_box)

        radius_box = QtGui.QGroupBox(translate("Radius"))
        grid = QtGui.QGridLayout(radius_box)
        self.radius = _length_box(0.001, 1e4, 3, translate("Rolling-ball radius"))
        self.variable = QtGui.QCheckBox(translate("Variable radius, end radius:"))
        self.variable.setToolTip(translate("Vary the radius linearly along each edge"))
        self.radius_end = _length_box(0.001, 1e4, 3, translate("Radius at the end of each edge"))
        self.radius_law = QtGui.QLineEdit()
        self.radius_law.setObjectName("RadiusLaw")
        self.radius_law.setPlaceholderText("0:2, 0.5:3, 1:2")
        self.radius_law.setToolTip(
            translate(
                "Radius law along every edge as position:radius entries (position 0 at the "
                "start, 1 at the end, radius in mm); when given it overrides the radii above"
            )
        )
        grid.addWidget(_label(translate("Radius:"), self.radius.toolTip()), 0, 0)
        grid.addWidget(self.radius, 0, 1)
        grid.addWidget(self.variable, 1, 0)
        grid.addWidget(self.radius_end, 1, 1)
        grid.addWidget(_label(translate("Radius law:"), self.radius_law.toolTip()), 2, 0)
        grid.addWidget(self.radius_law, 2, 1)
        layout.addWidget(radius_box)

        options_box = QtGui.QGroupBox(translate("Corners and tolerance"))
        grid = QtGui.QGridLayout(options_box)
        self.setback = _length_box(
            0.0, 1e4, 3, translate("Setback at corners; 0 lets the vertex blender choose")
        )
        self.setback.setSpecialValueText(translate("automatic"))
        self.tolerance = _length_box(
            1e-6, 1.0, 6, translate("Largest distance of the blend surface to the rolling ball")
        )
        grid.addWidget(_label(translate("Setback:"), self.setback.toolTip()), 0, 0)
        grid.addWidget(self.setback, 0, 1)
        self.setback_table = QtGui.QTableWidget(0, 3)
        self.setback_table.setObjectName("Setbacks")
        self.setback_table.setHorizontalHeaderLabels(
            [translate("Vertex"), translate("Edge"), translate("Setback (mm)")]
        )
        self.setback_table.horizontalHeader().setStretchLastSection(True)
        self.setback_table.verticalHeader().setVisible(False)
        self.setback_table.setMaximumHeight(120)
        corner = self.setback_table.findChild(QtGui.QAbstractButton)
        if corner is not None:  # Qt's select-all button in the table's corner
            corner.setToolTip(translate("Select every row"))
        self.setback_table.setToolTip(
            translate(
                "Setbacks of single corners: the distance from the vertex where the edge blends "
                "stop; leave Edge empty for every blended edge at the vertex, or name one edge "
                "for that edge's end only. They override Setback there"
            )
        )
        grid.addWidget(self.setback_table, 1, 0, 1, 2)
        setback_buttons = QtGui.QHBoxLayout()
        self.add_vertex_button = QtGui.QPushButton(translate("Add selected vertices"))
        self.add_vertex_button.setToolTip(
            translate(
                "Add a row for each vertex selected in the 3D view, with the Setback above "
                "(or twice the radius when it is automatic)"
            )
        )
        self.remove_vertex_button = QtGui.QPushButton(translate("Remove rows"))
        self.remove_vertex_button.setToolTip(translate("Remove the rows selected in the table"))
        setback_buttons.addWidget(self.add_vertex_button)
        setback_buttons.addWidget(self.remove_vertex_button)
        grid.addLayout(setback_buttons, 2, 0, 1, 2)
        grid.addWidget(_label(translate("Tolerance:"), self.tolerance.toolTip()), 3, 0)
        grid.addWidget(self.tolerance, 3, 1)
        layout.addWidget(options_box)

        preview_box = QtGui.QGroupBox(translate("Preview"))
        preview_layout = QtGui.QVBoxLayout(preview_box)
        preview_row = QtGui.QHBoxLayout()
        self.preview_check = QtGui.QCheckBox(translate("Live preview"))
        self.preview_check.setChecked(True)
        self.preview_check.setToolTip(
            translate(
                "Show the blend faces of the chosen edges in orange as the radius or the edges "
                "change; a separate process computes them, so FreeCAD stays responsive (the "
                "document is not changed until OK)"
            )
        )
        self.preview_bar = QtGui.QProgressBar()
        self.preview_bar.setRange(0, 0)  # busy: no steps are known
        self.preview_bar.setTextVisible(False)
        self.preview_bar.setMaximumHeight(12)
        self.preview_bar.setToolTip(translate("The preview is being computed"))
        self.preview_bar.hide()
        self.stop_button = QtGui.QPushButton(translate("Stop"))
        self.stop_button.setToolTip(
            translate("Stop computing the preview (a new change starts it again)")
        )
        self.stop_button.setEnabled(False)
        preview_row.addWidget(self.preview_check)
        preview_row.addWidget(self.preview_bar, 1)
        preview_row.addWidget(self.stop_button)
        preview_layout.addLayout(preview_row)
        self.preview_label = QtGui.QLabel()
        self.preview_label.setWordWrap(True)
        self.preview_label.setToolTip(
            translate("What the preview shows: the number of blend faces and the time it took")
        )
        preview_layout.addWidget(self.preview_label)
        layout.addWidget(preview_box)

        self.status = QtGui.QLabel()
        self.status.setWordWrap(True)
        self.status.setStyleSheet("color: #b00020;")
        self.status.setToolTip(translate("Why the last action was refused"))
        layout.addWidget(self.status)

        self.add_button.clicked.connect(self.add_selected)
        self.remove_button.clicked.connect(self.remove_chosen)
        self.own_radius_button.clicked.connect(self.set_own_radius)
        self.common_radius_button.clicked.connect(self.clear_own_radius)
        self.add_vertex_button.clicked.connect(self.add_selected_vertices)
        self.remove_vertex_button.clicked.connect(self.remove_setback_rows)
        self.stop_button.clicked.connect(self.stop_preview)
        self.variable.toggled.connect(self.radius_end.setEnabled)
        self.whole_solid.toggled.connect(self._whole_solid_toggled)
        self.preview_timer = QtCore.QTimer(form)
        self.preview_timer.setSingleShot(True)
        self.preview_timer.setInterval(PREVIEW_DELAY_MS)
        self.preview_timer.timeout.connect(self.update_preview)
        self.elapsed_timer = QtCore.QTimer(form)
        self.elapsed_timer.setInterval(100)
        self.elapsed_timer.timeout.connect(self._show_elapsed)
        for signal in (
            self.radius.valueChanged,
            self.radius_end.valueChanged,
            self.setback.valueChanged,
            self.tolerance.valueChanged,
        ):
            signal.connect(self.schedule_preview)
        for signal in (self.variable.toggled, self.whole_solid.toggled, self.preview_check.toggled):
            signal.connect(self.schedule_preview)
        self.radius_law.editingFinished.connect(self.schedule_preview)
        self.setback_table.itemChanged.connect(self.schedule_preview)
        return form

    def _load(self, obj, edges):
        if obj is not None:
            self.radius.setValue(obj.Radius.Value)
            end = obj.RadiusEnd.Value
            self.variable.setChecked(end > 0.0)
            self.radius_end.setValue(end if end > 0.0 else obj.Radius.Value)
            self.setback.setValue(obj.Setback.Value)
            self.tolerance.setValue(obj.Tolerance.Value)
            self.whole_solid.setChecked(bool(getattr(obj, "WholeSolid", False)))
            self.radius_law.setText(", ".join(obj.RadiusLaw))
            try:
                self.edge_radii = parse_edge_radii(obj.EdgeRadii, obj.Label)
            except ValueError as exc:  # shown, and the entries are dropped when OK rewrites them
                App.Console.PrintWarning(f"{exc}\n")
            for entry in obj.Setbacks:
                # Kept as text: a malformed entry shows as it is and is refused on OK, named.
                *names, distance = entry.split(":")
                names = names or [""]
                self._add_setback_row(names[0], names[1] if len(names) > 1 else "", distance)
        else:
            self.radius.setValue(default_radius())
            self.radius_end.setValue(default_radius())
            self.setback.setValue(default_setback(default_radius()))
            self.tolerance.setValue(default_tolerance())
        self.radius_end.setEnabled(self.variable.isChecked())
        for name in edges:
            self._add_edge_item(name)
        self._show_base()
        self.schedule_preview()

    def _show_base(self):
        if self.base is None:
            self.base_label.setText(translate("Select edges of a solid and press 'Add selected'"))
        else:
            self.base_label.setText(translate("Base:") + " " + self.base.Label)

    # ---- edge picking -----------------------------------------------------------------------

    def edges(self):
        return [
            self.edge_list.item(i).data(QtCore.Qt.UserRole) for i in range(self.edge_list.count())
        ]

    def _add_edge_item(self, name):
        item = QtGui.QListWidgetItem()
        item.setData(QtCore.Qt.UserRole, name)
        self.edge_list.addItem(item)
        self._show_edge_radius(item)

    def _show_edge_radius(self, item):
        name = item.data(QtCore.Qt.UserRole)
        radius = self.edge_radii.get(name)
        if radius is None:
            item.setText(name)
        elif isinstance(radius, tuple):
            item.setText(f"{name}: {radius[0]:g} \u2192 {radius[1]:g} mm")
        else:
            item.setText(f"{name}: {radius:g} mm")

    def set_own_radius(self):
        """The edges selected in the list get the radius (and end radius) of the form."""
        items = self.edge_list.selectedItems()
        if not items:
            self.status.setText(translate("Select edges in the list first"))
            return
        radius = self.radius.value()
        if self.variable.isChecked() and self.radius_end.value() != radius:
            value = (radius, self.radius_end.value())
        else:
            value = radius
        for item in items:
            self.edge_radii[item.data(QtCore.Qt.UserRole)] = value
            self._show_edge_radius(item)
        self.status.clear()
        self.schedule_preview()

    def clear_own_radius(self):
        for item in self.edge_list.selectedItems():
            self.edge_radii.pop(item.data(QtCore.Qt.UserRole), None)
            self._show_edge_radius(item)
        self.schedule_preview()

    def own_radii(self):
        """The own radii of the edges still in the list."""
        present = set(self.edges())
        return {e: r for e, r in self.edge_radii.items() if e in present}

    def add_selected(self):
        """Add the edges selected in the 3D view (of the base, or of the first object picked)."""
        picked = selected_edges()
        if picked is None:
            self.status.setText(translate("No edge is selected in the 3D view"))
            return
        base, names = picked
        if self.base is None:
            self.base = base
            self._show_base()
        elif base != self.base:
            other = f" ({self.base.Label}, not {base.Label})"
            self.status.setText(translate("Edges must belong to the base") + other)
            return
        present = set(self.edges())
        for name in names:
            if name not in present:
                self._add_edge_item(name)
        self.status.clear()
        self.schedule_preview()

    def remove_chosen(self):
        for item in self.edge_list.selectedItems():
            self.edge_radii.pop(item.data(QtCore.Qt.UserRole), None)
            self.edge_list.takeItem(self.edge_list.row(item))
        self.schedule_preview()

    def _whole_solid_toggled(self, checked):
        # The planner picks the edges: the list and its buttons give way to the rest of the panel.
        for widget in (
            self.edge_list,
            self.add_button,
            self.remove_button,
            self.own_radius_button,
            self.common_radius_button,
        ):
            widget.setVisible(not checked)
        for widget in (self.variable, self.radius_law):
            widget.setEnabled(not checked)
        self.radius_end.setEnabled(not checked and self.variable.isChecked())

    # ---- corner setbacks --------------------------------------------------------------------

    def _add_setback_row(self, vertex, edge, distance):
        row = self.setback_table.rowCount()
        self.setback_table.blockSignals(True)
        self.setback_table.insertRow(row)
        if isinstance(distance, (int, float)):
            distance = f"{float(distance):g}"
        for column, text in enumerate((vertex, edge, distance)):
            self.setback_table.setItem(row, column, QtGui.QTableWidgetItem(text))
        self.setback_table.blockSignals(False)

    def add_selected_vertices(self):
        """Add a setback row for every vertex of the base selected in the 3D view."""
        vertices = []
        for sel in Gui.Selection.getSelectionEx():
            if self.base is not None and sel.Object != self.base:
                continue
            vertices += [name for name in sel.SubElementNames if name.startswith("Vertex")]
        if not vertices:
            self.status.setText(translate("No vertex of the base is selected in the 3D view"))
            return
        present = {key for key in self.setback_entries_raw()}
        distance = self.setback.value() or 2.0 * self.radius.value()
        for name in vertices:
            if (name, "") not in present:
                self._add_setback_row(name, "", distance)
        self.status.clear()
        self.schedule_preview()

    def remove_setback_rows(self):
        rows = sorted({index.row() for index in self.setback_table.selectedIndexes()}, reverse=True)
        for row in rows:
            self.setback_table.removeRow(row)
        self.schedule_preview()

    def setback_entries_raw(self):
        """``{(vertex, edge or ""): distance text}`` of the table's rows."""
        entries = {}
        for row in range(self.setback_table.rowCount()):
            cells = [self.setback_table.item(row, c) for c in range(3)]
            vertex, edge, distance = (c.text().strip() if c is not None else "" for c in cells)
            if vertex:
                entries[(vertex, edge)] = distance
        return entries

    def setback_entries(self):
        """The table as the feature's ``Setbacks`` entries (``"Vertex2:4.5"``,
        ``"Vertex2:Edge3:4.5"``); raises BlendError naming a malformed row."""
        entries = [
            ":".join([vertex] + ([edge] if edge else []) + [distance])
            for (vertex, edge), distance in self.setback_entries_raw().items()
        ]
        parse_setbacks(entries, translate("Setbacks"))  # names the bad entry
        return entries

    def radius_law_entries(self):
        """The radius law field as ``RadiusLaw`` entries; raises BlendError for a bad entry."""
        entries = [e.strip() for e in self.radius_law.text().replace(";", ",").split(",")]
        entries = [e for e in entries if e]
        parse_radius_law(entries, translate("Radius law"))
        return entries

    # ---- live preview -----------------------------------------------------------------------

    def schedule_preview(self, *_args):
        """(Re)start the debounce timer: the preview recomputes once the user pauses."""
        self.preview_timer.start()

    @property
    def preview_busy(self):
        """True while the preview process computes (or starts for) the latest change."""
        return self.preview_process.busy

    def preview_arguments(self):
        """``(edges, radius, setback, setbacks, tolerance)`` of the preview, from the form.

        ``radius`` is JSON-ready: a number, or edge -> ``[r_start, r_end]`` or a radius law.
        Raises BlendError for a malformed radius law or setback row."""
        radius = self.radius.value()
        law = self.radius_law_entries()
        if self.whole_solid.isChecked():
            edges = "all"
        else:
            edges = self.edges()
            if law:
                radius = {e: [list(p) for p in parse_radius_law(law)] for e in edges}
            elif self.variable.isChecked() and self.radius_end.value() != radius:
                radius = {e: [radius, self.radius_end.value()] for e in edges}
            own = self.own_radii()
            if own:
                if not isinstance(radius, dict):
                    radius = {e: radius for e in edges}
                radius.update({e: list(r) if isinstance(r, tuple) else r for e, r in own.items()})
        setback = self.setback.value() or None
        return edges, radius, setback, self.setback_entries(), self.tolerance.value()

    def update_preview(self):
        """Send the chosen edges of the base (not the document) to the preview process.

        The answer arrives through the event loop (:meth:`_preview_answer`); until then the
        panel shows a busy bar and the elapsed time. A running preview is superseded."""
        self.clear_preview()
        self.preview_result = None
        self.preview_error = None
        if not self.preview_check.isChecked() or self.base is None:
            self.stop_preview()
            self.preview_label.clear()
            return
        try:
            edges, radius, setback, setbacks, tolerance = self.preview_arguments()
        except ValueError as exc:
            self.stop_preview()
            self._show_preview_error(str(exc))
            return
        if not edges:
            self.stop_preview()
            self.preview_label.clear()
            return
        # A coarse mesh is enough to judge a blend: a deflection of 2 % of the radius.
        self.preview_process.request(
            self.base.Shape,
            edges,
            radius,
            setback=setback,
            setbacks=setbacks,
            tolerance=tolerance,
            deflection=max(0.02 * float(self.radius.value()), 1e-3),
        )
        self.preview_bar.show()
        self.stop_button.setEnabled(True)
        self.elapsed_timer.start()
        self._show_elapsed()

    def stop_preview(self):
        """Stop a running preview (the Stop button, Cancel and OK)."""
        self.preview_timer.stop()
        was_busy = self.preview_process.busy
        self.preview_process.cancel()
        self._idle()
        if was_busy:
            self.preview_label.setText(translate("Preview stopped"))

    def _idle(self):
        self.elapsed_timer.stop()
        self.preview_bar.hide()
        self.stop_button.setEnabled(False)

    def _show_elapsed(self):
        if self.preview_process.busy:
            self.preview_label.setText(
                translate("Computing the preview...") + f" {self.preview_process.elapsed():.1f} s"
            )

    def _show_preview_error(self, message):
        self.preview_error = message
        self.preview_label.setText(translate("Preview:") + f" {message}")

    def _preview_answer(self, answer, mesh):
        """The preview process answered: show the faces, or say why there are none."""
        import time

        start = time.perf_counter()
        self._idle()
        self.clear_preview()
        if "error" in answer:
            self.chain_label.clear()
            self._show_preview_error(answer["error"])
            return
        points, triangles = mesh
        self.preview_result = {
            "id": answer["id"],
            "faces": answer["faces"],
            "seconds": answer["seconds"],
            "cpu_seconds": answer["cpu_seconds"],
            "elapsed": answer["elapsed"],
            "triangles": int(len(triangles)),
            "propagated": answer["propagated"],
        }
        self.preview_node = _preview_node(points, triangles)
        view = _active_view()
        if view is not None and self.preview_node is not None:
            view.getSceneGraph().addChild(self.preview_node)
        # The time the GUI spends on the answer: the only part of a preview that blocks it.
        self.preview_result["show_seconds"] = time.perf_counter() - start
        self.preview_label.setText(
            translate("Preview:")
            + f" {answer['faces']} "
            + translate("blend faces")
            + f", {answer['elapsed']:.2f} s"
        )
        self._show_chains(answer["propagated"])

    def _show_chains(self, propagated):
        """Name the edges blended because they continue a chosen edge tangentially."""
        if not propagated or self.whole_solid.isChecked():
            self.chain_label.clear()
            return
        by_source = {}
        for edge, source in sorted(propagated.items(), key=lambda kv: _edge_key(kv[0])):
            by_source.setdefault(source, []).append(edge)
        parts = [
            f"{', '.join(edges)} ({translate('tangent to')} {source})"
            for source, edges in sorted(by_source.items(), key=lambda kv: _edge_key(kv[0]))
        ]
        self.chain_label.setText(
            translate("Also blended along the tangent chain:") + " " + "; ".join(parts)
        )

    def clear_preview(self):
        if self.preview_node is not None:
            view = _active_view()
            if view is not None:
                view.getSceneGraph().removeChild(self.preview_node)
            self.preview_node = None

    # ---- OK / Cancel ------------------------------------------------------------------------

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def macro_lines(self):
        """The recorded lines that create or update the feature, then recompute.

        Raises BlendError for a malformed radius law or setback row (named)."""
        radius = self.radius.value()
        radius_end = self.radius_end.value() if self.variable.isChecked() else 0.0
        setback = self.setback.value()
        tolerance = self.tolerance.value()
        law = self.radius_law_entries()
        setbacks = self.setback_entries()
        base = object_ref(self.base)
        doc = f"App.getDocument({self.doc.Name!r})"
        if self.obj is None:
            # Only the options that differ from make_blend's defaults, so the macro reads well.
            options = "".join(
                f", {name}={value!r}"
                for name, value in (("radius_end", radius_end), ("setback", setback))
                if value > 0.0
            )
            if law:
                options += f", radius_law={parse_radius_law(law)!r}"
            if self.own_radii() and not self.whole_solid.isChecked():
                options += f", edge_radii={self.own_radii()!r}"
            if setbacks:
                options += f", setbacks={parse_setbacks(setbacks)!r}"
            if self.whole_solid.isChecked():
                options += ", whole_solid=True"
            return [
                "import freecad_blend.features.blend_feature as blend_feature",
                f"blend_feature.make_blend({base}, {self.edges()!r}, {radius!r}{options}, "
                f"tolerance={tolerance!r})",
                f"{doc}.recompute()",
            ]
        obj = object_ref(self.obj)
        return [
            f"{obj}.Base = ({base}, {self.edges()!r})",
            f"{obj}.Radius = {radius!r}",
            f"{obj}.RadiusEnd = {radius_end!r}",
            f"{obj}.RadiusLaw = {format_radius_law(parse_radius_law(law)) if law else []!r}",
            f"{obj}.EdgeRadii = {format_edge_radii(self.own_radii())!r}",
            f"{obj}.Setback = {setback!r}",
            f"{obj}.Setbacks = {setbacks!r}",
            f"{obj}.Tolerance = {tolerance!r}",
            f"{obj}.WholeSolid = {self.whole_solid.isChecked()!r}",
            f"{doc}.recompute()",
        ]

    def accept(self):
        """Apply the edit in one transaction; on failure keep the panel open with the message.

        A running preview is stopped first; the blend is then computed in the document (the GUI
        waits for it, as for Part Fillet) with a busy cursor and a message in the status bar."""
        if self.base is None or not (self.edges() or self.whole_solid.isChecked()):
            self.status.setText(translate("Choose at least one edge to blend"))
            return False
        try:
            lines = self.macro_lines()
        except ValueError as exc:
            message = f"{translate('Blend edges')}: {exc}"
            App.Console.PrintError(message + "\n")
            self.status.setText(message)
            return False
        self.stop_preview()
        before = {o.Name for o in self.doc.Objects}
        names = [self.obj.Name] if self.obj is not None else []
        what = (
            translate("whole solid")
            if self.whole_solid.isChecked()
            else (f"{len(self.edges())} " + translate("edges"))
        )
        Gui.getMainWindow().statusBar().showMessage(
            translate("Blending") + f" {self.base.Label} ({what})..."
        )
        QtGui.QApplication.setOverrideCursor(QtCore.Qt.WaitCursor)
        progress = App.Base.ProgressIndicator()
        progress.start(translate("Blending") + f" {self.base.Label}...", 0)
        try:
            error = run_in_transaction(
                self.doc,
                "Blend edges",
                lines,
                place="Blend edges",
                verify=verify_valid(self.doc, names, new_since=before),
            )
        finally:
            progress.stop()
            QtGui.QApplication.restoreOverrideCursor()
            Gui.getMainWindow().statusBar().clearMessage()
        if error is not None:
            self.status.setText(error)
            return False
        self._close()
        return True

    def reject(self):
        """Stop a running preview and close without changing the document."""
        self.stop_preview()
        if self.doc.HasPendingTransaction:
            self.doc.abortTransaction()
        self._close()
        return True

    def _close(self):
        self.preview_timer.stop()
        self.elapsed_timer.stop()
        self.preview_process.release(self._preview_answer)
        self.clear_preview()
        if self.obj is not None and self.obj.ViewObject is not None:
            self.obj.ViewObject.show()
            if self.base is not None and self.base.ViewObject is not None:
                self.base.ViewObject.hide()
        Gui.Control.closeDialog()
        if Gui.ActiveDocument is not None and Gui.ActiveDocument.getInEdit() is not None:
            Gui.ActiveDocument.resetEdit()


def _active_view():
    doc = Gui.ActiveDocument
    view = doc.ActiveView if doc is not None else None
    return view if view is not None and hasattr(view, "getSceneGraph") else None


def _edge_key(name):
    digits = name[4:]
    return (int(digits) if digits.isdigit() else 0, name)


def _label(text, tooltip):
    label = QtGui.QLabel(text)
    label.setToolTip(tooltip)
    return label


def _preview_node(points, triangles):
    """A Coin separator drawing the mesh (``(n, 3)`` points, ``(m, 3)`` triangles), or None."""
    if len(triangles) == 0:
        return None
    import numpy as np
    from pivy import coin

    # An annotation is drawn after the scene over a fresh depth buffer: a convex blend lies
    # inside the base's corner, which would hide it.
    root = coin.SoAnnotation()
    root.setName("BlendPreview")
    material = coin.SoMaterial()
    material.diffuseColor.setValue(*PREVIEW_RGB)
    material.emissiveColor.setValue(*(0.35 * c for c in PREVIEW_RGB))
    coords = coin.SoCoordinate3()
    coords.point.setValues(0, len(points), points.tolist())
    faceset = coin.SoIndexedFaceSet()
    # Each triangle as (a, b, c, -1), the -1 closing the face.
    indices = np.hstack([triangles, -np.ones((len(triangles), 1), dtype=triangles.dtype)])
    flat = indices.ravel().tolist()
    faceset.coordIndex.setValues(0, len(flat), flat)
    hints = coin.SoShapeHints()
    hints.vertexOrdering = coin.SoShapeHints.COUNTERCLOCKWISE
    for node in (hints, material, coords, faceset):
        root.addChild(node)
    return root


def _length_box(minimum, maximum, decimals, tooltip):
    box = QtGui.QDoubleSpinBox()
    box.setRange(minimum, maximum)
    box.setDecimals(decimals)
    box.setSingleStep(10.0 ** (1 - decimals) if decimals > 3 else 0.5)
    box.setSuffix(" mm")
    box.setToolTip(tooltip)
    box.setAlignment(QtCore.Qt.AlignRight)
    return box


__all__ = ["BlendTaskPanel", "default_radius", "default_tolerance", "selected_edges"]
