"""Console tier: the Blend feature's properties, its file format and the parsing of its lists.

Nothing here recomputes a blend (that is test_feature_blend.py): these tests hold what the saved
``.FCStd`` must contain and how old documents are upgraded.
"""

import zipfile

import FreeCAD as App
import pytest

from freecad_blend.errors import BlendError
from freecad_blend.features import blend_feature
from freecad_blend.features.blend_feature import (
    format_radius_law,
    format_setbacks,
    make_blend,
    parse_radius_law,
    parse_setbacks,
)

pytestmark = pytest.mark.freecad


@pytest.fixture
def doc():
    document = App.newDocument("BlendProps")
    name = document.Name
    yield document
    if name in App.listDocuments():  # a test may have closed it to reopen the file
        App.closeDocument(name)


@pytest.fixture
def box(doc):
    obj = doc.addObject("Part::Box", "Box")
    obj.Length, obj.Width, obj.Height = 10.0, 20.0, 30.0
    doc.recompute()
    return obj


def test_properties_have_groups_units_and_tooltips(doc, box):
    obj = make_blend(box, ["Edge1", "Edge5"], 2.0, radius_end=3.0, tolerance=1e-3)
    expected = {
        "Base": ("App::PropertyLinkSub", "Blend"),
        "Radius": ("App::PropertyLength", "Blend"),
        "RadiusEnd": ("App::PropertyLength", "Blend"),
        "RadiusLaw": ("App::PropertyStringList", "Blend"),
        "EdgeRadii": ("App::PropertyStringList", "Blend"),
        "Tolerance": ("App::PropertyLength", "Blend"),
        "Setback": ("App::PropertyLength", "Corners"),
        "Setbacks": ("App::PropertyStringList", "Corners"),
        "MaxG1Angle": ("App::PropertyAngle", "Result"),
        "MaxG0Gap": ("App::PropertyLength", "Result"),
        "FaceCount": ("App::PropertyInteger", "Result"),
    }
    for name, (type_id, group) in expected.items():
        assert obj.getTypeIdOfProperty(name) == type_id, name
        assert obj.getGroupOfProperty(name) == group, name
        assert len(obj.getDocumentationOfProperty(name)) > 20, name
    for name in ("MaxG1Angle", "MaxG0Gap", "FaceCount"):
        assert obj.getEditorMode(name) == ["ReadOnly"]
    assert obj.Base[0] is box or obj.Base[0].Name == "Box"
    assert list(obj.Base[1]) == ["Edge1", "Edge5"]
    assert obj.Radius.Value == pytest.approx(2.0)
    assert str(obj.Radius.Unit) == str(App.Units.Length)
    assert obj.RadiusEnd.Value == pytest.approx(3.0)
    assert obj.Tolerance.Value == pytest.approx(1e-3)
    assert obj.Setback.Value == 0.0
    assert box.Visibility is False


def test_make_blend_refuses_an_empty_edge_list(doc, box):
    with pytest.raises(BlendError, match="Box: no edges chosen"):
        make_blend(box, [], 1.0)
    assert [o.Name for o in doc.Objects] == ["Box"]


def test_module_and_class_are_stored_in_the_file(doc, box, tmp_path):
    make_blend(box, ["Edge1"], 1.5, radius_law=[(0.0, 1.0), (1.0, 2.0)])
    path = tmp_path / "props.FCStd"
    doc.saveAs(str(path))
    with zipfile.ZipFile(path) as archive:
        xml = archive.read("Document.xml").decode("utf-8")
    # The proxy's module path and class name are the file format (see blend_feature's docstring).
    assert 'module="freecad_blend.features.blend_feature"' in xml
    assert 'class="BlendFeature"' in xml
    assert '<String value="0:1"/>' in xml and '<String value="1:2"/>' in xml


def test_reload_restores_the_proxy_and_adds_missing_properties(doc, box, tmp_path):
    obj = make_blend(box, ["Edge2"], 4.0, setbacks={("Vertex1", "Edge2"): 5.0})
    # A document written before a property existed: remove it, save, reload.
    obj.removeProperty("Setbacks")
    obj.removeProperty("FaceCount")
    path = tmp_path / "old.FCStd"
    doc.saveAs(str(path))
    App.closeDocument(doc.Name)
    reopened = App.openDocument(str(path))
    try:
        restored = reopened.getObject("Blend")
        assert isinstance(restored.Proxy, blend_feature.BlendFeature)
        assert restored.Proxy.version == blend_feature.FORMAT_VERSION
        assert restored.Setbacks == []
        assert restored.FaceCount == 0
        assert restored.getGroupOfProperty("Setbacks") == "Corners"
        assert restored.Radius.Value == pytest.approx(4.0)
        assert restored.Base[0].Name == "Box"
        assert list(restored.Base[1]) == ["Edge2"]
    finally:
        App.closeDocument(reopened.Name)


def test_radius_law_round_trips_and_sorts():
    law = parse_radius_law(["1:2.5", "0:1", "0.5:3"])
    assert law == [(0.0, 1.0), (0.5, 3.0), (1.0, 2.5)]
    assert parse_radius_law(format_radius_law(law)) == law


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("0.5", "is not 'position:radius'"),
        ("a:1", "is not 'position:radius'"),
        ("1.5:2", "position outside 0..1"),
        ("0.5:0", "radius that is not > 0"),
    ],
)
def test_radius_law_errors_name_the_entry(entry, message):
    with pytest.raises(BlendError, match=message) as info:
        parse_radius_law([entry], "Blend001")
    assert str(info.value).startswith(f"Blend001: RadiusLaw entry '{entry}'")


def test_setbacks_round_trip():
    setbacks = parse_setbacks(["Vertex2:Edge3:4.5", "Vertex7:Edge1:1", "Vertex4:2.25"])
    assert setbacks == {("Vertex2", "Edge3"): 4.5, ("Vertex7", "Edge1"): 1.0, "Vertex4": 2.25}
    assert parse_setbacks(format_setbacks(setbacks)) == setbacks


def test_setback_argument_keeps_edge_ends(doc, box):
    # The batch blender takes None, a number, or a mapping of vertex names and (vertex, edge)
    # pairs, with "*" for every other corner; the feature converts its lists to that.
    obj = make_blend(box, ["Edge1"], 1.0)
    assert blend_feature._setback_argument(obj, box.Shape) is None
    obj.Setback = 3.0
    assert blend_feature._setback_argument(obj, box.Shape) == 3.0
    obj.Setbacks = ["Vertex2:Edge1:4", "Vertex2:Edge3:5", "Vertex5:1.5"]
    assert blend_feature._setback_argument(obj, box.Shape) == {
        ("Vertex2", "Edge1"): 4.0,
        ("Vertex2", "Edge3"): 5.0,
        "Vertex5": 1.5,
        "*": 3.0,
    }
    obj.Setback = 0.0
    assert blend_feature._setback_argument(obj, box.Shape) == {
        ("Vertex2", "Edge1"): 4.0,
        ("Vertex2", "Edge3"): 5.0,
        "Vertex5": 1.5,
    }


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("Vertex2:Edge3", "is not 'Vertex:distance' or 'Vertex:Edge:distance'"),
        ("Vertex2:Edge3:x", "is not 'Vertex:distance' or 'Vertex:Edge:distance'"),
        ("V:E:F:1", "is not 'Vertex:distance' or 'Vertex:Edge:distance'"),
        ("Edge3:Vertex2:1", "must name a vertex"),
        ("Vertex2:Edge3:-1", "distance that is not > 0"),
    ],
)
def test_setback_errors_name_the_entry(entry, message):
    with pytest.raises(BlendError, match=message) as info:
        parse_setbacks([entry], "Blend")
    assert str(info.value).startswith(f"Blend: Setbacks entry '{entry}'")


def test_edge_radii_parse_and_format():
    from freecad_blend.features.blend_feature import format_edge_radii, parse_edge_radii

    radii = parse_edge_radii(["Edge3:2.5", "Edge4:2:3"])
    assert radii == {"Edge3": 2.5, "Edge4": (2.0, 3.0)}
    assert format_edge_radii(radii) == ["Edge3:2.5", "Edge4:2:3"]
    for entry in ("Edge3", "Face1:2", "Edge3:a", "Edge3:1:2:3"):
        with pytest.raises(BlendError, match=f"Blend: EdgeRadii entry '{entry}' is not"):
            parse_edge_radii([entry])
    with pytest.raises(BlendError, match="'Edge3:0' has a radius that is not > 0"):
        parse_edge_radii(["Edge3:0"])
