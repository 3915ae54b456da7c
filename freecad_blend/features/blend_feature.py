"""The parametric "Blend" feature: a ``Part::FeaturePython`` that blends edges of a base object.

The module path ``freecad_blend.features.blend_feature`` and the class name ``BlendFeature`` are
stored in every ``.FCStd`` that holds a Blend: they are a file format and must not change.

``execute()`` only resolves the link, converts the properties into the arguments of
:func:`freecad_blend.blend` and assigns the shape; a :class:`freecad_blend.BlendError` (a
``ValueError``) propagates, so FreeCAD marks the object invalid with the message as its status and
the rest of the document keeps its shapes.

This layer imports ``FreeCAD`` and ``Part`` only; the view provider lives in
``freecad_blend.gui.view_blend`` and registers itself here with :func:`set_view_provider_factory`
when the GUI loads the workbench, so the import direction stays ``features -> occ -> kernel``.
"""

import FreeCAD as App

from freecad_blend.errors import BlendError

__all__ = [
    "BlendFeature",
    "make_blend",
    "parse_edge_radii",
    "parse_radius_law",
    "parse_setbacks",
    "format_edge_radii",
    "format_radius_law",
    "format_setbacks",
    "set_view_provider_factory",
]

FORMAT_VERSION = 1

# (type, name, group, tooltip, attributes). Attribute 8 is Prop_Output: assigning a result does not
# touch the object again. Result properties are also read-only in the property editor.
_PROP_OUTPUT = 8
_INPUT_PROPERTIES = (
    (
        "App::PropertyLinkSub",
        "Base",
        "Blend",
        "The object to blend and the names of its edges to blend (Edge1, Edge7, ...).",
        0,
    ),
    (
        "App::PropertyBool",
        "WholeSolid",
        "Blend",
        "Blend every sharp edge of the base (the global planner picks the edges and the corner "
        "setbacks); the edge names in Base, RadiusEnd and RadiusLaw are then not used.",
        0,
    ),
    (
        "App::PropertyLength",
        "Radius",
        "Blend",
        "Rolling-ball radius; with RadiusEnd, the radius at the start of each edge.",
        0,
    ),
    (
        "App::PropertyLength",
        "RadiusEnd",
        "Blend",
        "Radius at the end of each edge for a blend of variable radius; 0 keeps the radius "
        "constant.",
        0,
    ),
    (
        "App::PropertyStringList",
        "RadiusLaw",
        "Blend",
        "Radius law along every edge as 'position:radius' entries, position from 0 (start) to 1 "
        "(end), radius in mm, e.g. 0:2, 0.5:3, 1:2. When set it overrides Radius and RadiusEnd.",
        0,
    ),
    (
        "App::PropertyStringList",
        "EdgeRadii",
        "Blend",
        "Radii of single edges as 'Edge:radius' (Edge3:2.5) or 'Edge:start:end' (Edge3:2:3, "
        "linear along the edge) entries; they override Radius, RadiusEnd and RadiusLaw for those "
        "edges, which must be in Base.",
        0,
    ),
    (
        "App::PropertyLength",
        "Setback",
        "Corners",
        "Distance from a corner vertex where the edge blends stop and the vertex blend begins; "
        "0 lets the vertex blender choose it from the radii.",
        0,
    ),
    (
        "App::PropertyStringList",
        "Setbacks",
        "Corners",
        "Setbacks per corner as 'Vertex:distance' (Vertex2:4.5) or per edge end as "
        "'Vertex:Edge:distance' (Vertex2:Edge3:4.5) entries; they override Setback there.",
        0,
    ),
    (
        "App::PropertyLength",
        "Tolerance",
        "Blend",
        "Largest distance between the B-spline blend surfaces and the true rolling-ball surfaces.",
        0,
    ),
)
_RESULT_PROPERTIES = (
    (
        "App::PropertyAngle",
        "MaxG1Angle",
        "Result",
        "Largest angle between the face normals across a smooth seam, measured after the last "
        "recompute.",
        _PROP_OUTPUT,
    ),
    (
        "App::PropertyLength",
        "MaxG0Gap",
        "Result",
        "Largest gap between the faces across a smooth seam, measured after the last recompute.",
        _PROP_OUTPUT,
    ),
    (
        "App::PropertyInteger",
        "FaceCount",
        "Result",
        "Number of faces of the blended solid.",
        _PROP_OUTPUT,
    ),
)
_DEFAULTS = {"Radius": 1.0, "RadiusEnd": 0.0, "Setback": 0.0, "Tolerance": 1e-4}

_view_provider_factory = None


def set_view_provider_factory(factory):
    """Let the GUI layer give new Blend objects their view provider.

    ``factory(view_object)`` is called by :func:`make_blend` when the GUI is up. The GUI layer
    registers it when the workbench loads; in the console nothing is registered.
    """
    global _view_provider_factory
    _view_provider_factory = factory


class BlendFeature:
    """Proxy of a ``Part::FeaturePython`` whose shape is its base with the chosen edges blended."""

    def __init__(self, obj):
        self.version = FORMAT_VERSION
        obj.Proxy = self
        _add_missing_properties(obj)

    def onDocumentRestored(self, obj):
        """Documents written by earlier versions get the properties added since, with defaults."""
        _add_missing_properties(obj)

    def execute(self, obj):
        """Blend the linked edges of the base shape and store the measured continuity."""
        import freecad_blend

        base, edges = _resolve_base(obj)
        if getattr(obj, "WholeSolid", False):
            edges, radius = "all", float(obj.Radius.Value)
            if radius <= 0.0:
                raise BlendError(f"{obj.Label}: Radius must be greater than 0 mm")
        else:
            radius = _radius_argument(obj, edges)
        setback = _setback_argument(obj, base.Shape)
        result = freecad_blend.blend(
            base.Shape, edges, radius, setback=setback, tolerance=float(obj.Tolerance.Value)
        )
        obj.Shape = result.shape
        # Kept in memory (not saved) for the view provider's edge colours after a recompute.
        self.last_report = result.report.continuity
        report = result.report
        obj.MaxG1Angle = float(report.max_angle(kind="smooth"))
        obj.MaxG0Gap = float(report.max_gap(kind="smooth"))
        obj.FaceCount = len(result.shape.Faces)

    def dumps(self):
        return {"version": self.version}

    last_report = None

    def loads(self, state):
        self.version = state.get("version", FORMAT_VERSION) if state else FORMAT_VERSION

    __getstate__ = dumps
    __setstate__ = loads


def make_blend(
    base,
    edges,
    radius,
    *,
    radius_end=None,
    radius_law=None,
    edge_radii=None,
    setbacks=None,
    setback=None,
    tolerance=1e-4,
    whole_solid=False,
    name="Blend",
):
    """Add a Blend feature on ``edges`` of ``base`` to the base's document and return it.

    Args:
        base: a document object with a ``Shape`` (``Part::Feature`` or any derived type).
        edges: edge names of ``base.Shape`` (``["Edge1", "Edge5"]``).
        radius: rolling-ball radius in mm (the start radius when ``radius_end`` is given).
        radius_end: radius at the end of each edge in mm, for a linearly varying blend.
        radius_law: ``[(position, radius), ...]`` with positions from 0 to 1 along each edge;
            overrides ``radius``/``radius_end`` in the blend.
        edge_radii: ``{edge_name: radius or (r_start, r_end)}`` in mm for single edges; overrides
            the radii above for those edges.
        setbacks: ``{vertex_name: distance}`` or ``{(vertex_name, edge_name): distance}`` in mm
            for chosen corners or edge ends.
        setback: one setback in mm for every corner; ``None`` lets the vertex blender choose.
        tolerance: fitting tolerance of the blend surfaces in mm.
        whole_solid: blend every sharp edge of the base (``freecad_blend.blend(shape, "all",
            radius)``); ``edges`` may then be empty.
        name: the object's name in the document.

    The object is not recomputed here: call ``doc.recompute()``, as the GUI command does, so that
    an error marks the object instead of raising into the caller's transaction.
    """
    edges = list(edges)
    if not edges and not whole_solid:
        raise BlendError(f"{base.Label}: no edges chosen to blend")
    doc = base.Document
    obj = doc.addObject("Part::FeaturePython", name)
    BlendFeature(obj)
    obj.Base = (base, edges)
    obj.Radius = float(radius)
    obj.RadiusEnd = float(radius_end) if radius_end else 0.0
    obj.RadiusLaw = format_radius_law(radius_law) if radius_law else []
    obj.EdgeRadii = format_edge_radii(edge_radii) if edge_radii else []
    obj.Setback = float(setback) if setback else 0.0
    obj.Setbacks = format_setbacks(setbacks) if setbacks else []
    obj.Tolerance = float(tolerance)
    obj.WholeSolid = bool(whole_solid)
    # The base's shape is inside the blend: show the blend only, like Part Fillet does.
    base.Visibility = False
    if App.GuiUp and _view_provider_factory is not None:
        _view_provider_factory(obj.ViewObject)
    return obj


def parse_radius_law(entries, label="Blend"):
    """``["0:2", "1:3"]`` -> ``[(0.0, 2.0), (1.0, 3.0)]``, sorted by position.

    Raises BlendError naming the object and the entry when an entry is malformed, a position is
    outside [0, 1] or a radius is not positive.
    """
    law = []
    for entry in entries:
        parts = entry.split(":")
        try:
            position, value = (float(p) for p in parts)
        except ValueError:
            raise BlendError(
                f"{label}: RadiusLaw entry '{entry}' is not 'position:radius' (e.g. 0.5:3)"
            ) from None
        if not 0.0 <= position <= 1.0:
            raise BlendError(f"{label}: RadiusLaw entry '{entry}' has a position outside 0..1")
        if value <= 0.0:
            raise BlendError(f"{label}: RadiusLaw entry '{entry}' has a radius that is not > 0")
        law.append((position, value))
    law.sort()
    return law


def parse_edge_radii(entries, label="Blend"):
    """``["Edge3:2.5", "Edge4:2:3"]`` -> ``{"Edge3": 2.5, "Edge4": (2.0, 3.0)}``.

    Raises BlendError naming the object and the entry when an entry is malformed, does not name
    an edge, or a radius is not positive.
    """
    radii = {}
    for entry in entries:
        name, *values = entry.split(":")
        try:
            numbers = [float(v) for v in values]
        except ValueError:
            numbers = []
        if not name.startswith("Edge") or len(numbers) not in (1, 2):
            raise BlendError(
                f"{label}: EdgeRadii entry '{entry}' is not 'Edge:radius' or 'Edge:start:end' "
                "(e.g. Edge3:2.5, Edge3:2:3)"
            )
        if min(numbers) <= 0.0:
            raise BlendError(f"{label}: EdgeRadii entry '{entry}' has a radius that is not > 0")
        radii[name] = numbers[0] if len(numbers) == 1 else tuple(numbers)
    return radii


def format_edge_radii(radii):
    """``{"Edge3": 2.5, "Edge4": (2, 3)}`` -> ``["Edge3:2.5", "Edge4:2:3"]``."""
    entries = []
    for name, value in radii.items():
        values = value if isinstance(value, (tuple, list)) else (value,)
        entries.append(":".join([name] + [f"{float(v):g}" for v in values]))
    return entries


def format_radius_law(law):
    """``[(0, 2), (1, 3)]`` -> ``["0:2", "1:3"]`` (inverse of :func:`parse_radius_law`)."""
    return [f"{float(p):g}:{float(r):g}" for p, r in law]


def parse_setbacks(entries, label="Blend"):
    """``["Vertex2:4", "Vertex5:Edge3:4.5"]`` -> ``{"Vertex2": 4.0, ("Vertex5", "Edge3"): 4.5}``.

    A ``Vertex:distance`` entry sets the setback of every blended edge at that corner; a
    ``Vertex:Edge:distance`` entry sets it for one edge end. Raises BlendError naming the object and
    the entry when an entry is malformed or a distance is not positive.
    """
    setbacks = {}
    for entry in entries:
        parts = entry.split(":")
        try:
            distance = float(parts[-1])
        except ValueError:
            distance = None
        names = parts[:-1]
        if distance is None or len(names) not in (1, 2):
            raise BlendError(
                f"{label}: Setbacks entry '{entry}' is not 'Vertex:distance' or "
                "'Vertex:Edge:distance' (e.g. Vertex2:4.5, Vertex2:Edge3:4.5)"
            )
        if not names[0].startswith("Vertex") or (
            len(names) == 2 and not names[1].startswith("Edge")
        ):
            raise BlendError(
                f"{label}: Setbacks entry '{entry}' must name a vertex (and optionally an edge)"
            )
        if distance <= 0.0:
            raise BlendError(f"{label}: Setbacks entry '{entry}' has a distance that is not > 0")
        setbacks[names[0] if len(names) == 1 else tuple(names)] = distance
    return setbacks


def format_setbacks(setbacks):
    """``{"Vertex2": 4, ("Vertex5", "Edge3"): 4.5}`` -> ``["Vertex2:4", "Vertex5:Edge3:4.5"]``."""
    entries = []
    for key, distance in setbacks.items():
        names = key if isinstance(key, tuple) else (key,)
        entries.append(":".join(names) + f":{float(distance):g}")
    return entries


def _add_missing_properties(obj):
    present = set(obj.PropertiesList)
    for type_name, name, group, tooltip, attributes in _INPUT_PROPERTIES + _RESULT_PROPERTIES:
        if name in present:
            continue
        obj.addProperty(type_name, name, group, tooltip, attributes)
        if name in _DEFAULTS:
            setattr(obj, name, _DEFAULTS[name])
    for _type_name, name, *_rest in _RESULT_PROPERTIES:
        obj.setEditorMode(name, 1)


def _resolve_base(obj):
    if obj.Base is None:
        raise BlendError(f"{obj.Label}: Base is empty; link an object and the edges to blend")
    base, subs = obj.Base
    edges = [s for s in subs if s]
    if getattr(obj, "WholeSolid", False):
        shape = getattr(base, "Shape", None)
        if shape is None or shape.isNull() or not shape.Solids:
            raise BlendError(f"{obj.Label}: {base.Label} has no solid to blend")
        return base, [f"Edge{i}" for i in range(1, len(shape.Edges) + 1)]
    if not edges:
        raise BlendError(f"{obj.Label}: no edges of {base.Label} chosen to blend")
    not_edges = [s for s in edges if not s.startswith("Edge")]
    if not_edges:
        raise BlendError(
            f"{obj.Label}: Base lists {', '.join(not_edges)}, which are not edges of {base.Label}"
        )
    shape = getattr(base, "Shape", None)
    if shape is None or shape.isNull():
        raise BlendError(f"{obj.Label}: {base.Label} has no shape to blend")
    count = len(shape.Edges)
    missing = [e for e in edges if not 1 <= _edge_index(e) <= count]
    if missing:
        raise BlendError(
            f"{obj.Label}: {base.Label} has {count} edges, so {', '.join(missing)} does not exist "
            "(did the base change?)"
        )
    return base, edges


def _edge_index(name):
    """``"Edge12"`` -> 12; 0 for a name that is not ``Edge<number>``."""
    digits = name[4:]
    return int(digits) if digits.isdigit() else 0


def _radius_argument(obj, edges):
    """The ``radius`` argument of :func:`freecad_blend.blend` for the object's radius settings."""
    common = _common_radius_argument(obj, edges)
    entries = getattr(obj, "EdgeRadii", [])
    if not entries:
        return common
    own = parse_edge_radii(entries, obj.Label)
    stray = [e for e in own if e not in edges]
    if stray:
        raise BlendError(
            f"{obj.Label}: EdgeRadii names {', '.join(stray)}, which is not among the edges to "
            "blend in Base"
        )
    radius = common if isinstance(common, dict) else {e: common for e in edges}
    radius.update(own)
    return radius


def _common_radius_argument(obj, edges):
    if obj.RadiusLaw:
        law = parse_radius_law(obj.RadiusLaw, obj.Label)
        return {edge: law for edge in edges}
    radius = float(obj.Radius.Value)
    if radius <= 0.0:
        raise BlendError(f"{obj.Label}: Radius must be greater than 0 mm")
    radius_end = float(obj.RadiusEnd.Value)
    if radius_end > 0.0 and radius_end != radius:
        return {edge: (radius, radius_end) for edge in edges}
    return radius


def _setback_argument(obj, shape):
    """The ``setback`` argument of :func:`freecad_blend.blend`: None, a number, or a mapping whose
    keys are vertex names and (vertex, edge) pairs, with ``"*"`` for every other corner when
    ``Setback`` is also given."""
    default = float(obj.Setback.Value)
    if not obj.Setbacks:
        return default if default > 0.0 else None
    setbacks = dict(parse_setbacks(obj.Setbacks, obj.Label))
    if default > 0.0:
        setbacks["*"] = default
    return setbacks
