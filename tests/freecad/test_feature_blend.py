"""Console tier: the parametric Blend feature recomputes through freecad_blend.blend (issue 3 #6).

Known answers: a rolling ball of radius r between two perpendicular planes removes, per unit length
of a straight edge, the corner square minus the quarter disc, ``(1 - pi/4) r^2``. So blending one
10 mm edge of a 10 mm cube removes ``(1 - pi/4) r^2 * 10`` mm^3, and a radius law ``r(s)``
removes ``(1 - pi/4) * 10 * integral of r(s)^2 ds``.
"""

import math
import re

import FreeCAD as App
import numpy as np
import pytest

from freecad_blend.features.blend_feature import BlendFeature, make_blend
from freecad_blend.kernel.rolling_ball import RadiusLaw

pytestmark = pytest.mark.freecad

SIDE = 10.0
CORNER = 1.0 - math.pi / 4.0  # area outside the quarter disc, per r^2


@pytest.fixture
def doc():
    document = App.newDocument("BlendFeature")
    name = document.Name
    yield document
    if name in App.listDocuments():
        App.closeDocument(name)


@pytest.fixture
def box(doc):
    obj = doc.addObject("Part::Box", "Box")
    obj.Length = obj.Width = obj.Height = SIDE
    doc.recompute()
    return obj


def _vertical_edge(box):
    """Name of a box edge parallel to z (its length is the box Height)."""
    for index, edge in enumerate(box.Shape.Edges, start=1):
        a, b = (v.Point for v in edge.Vertexes)
        if abs(a.x - b.x) < 1e-9 and abs(a.y - b.y) < 1e-9:
            return f"Edge{index}"
    raise AssertionError("a box has vertical edges")


def test_constant_radius_blend_recomputes_to_the_known_volume(doc, box):
    blend = make_blend(box, ["Edge1"], 2.0)
    doc.recompute()
    assert blend.isValid(), blend.getStatusString()
    shape = blend.Shape
    assert shape.isValid()
    assert len(shape.Solids) == 1
    assert shape.Volume == pytest.approx(SIDE**3 - CORNER * 2.0**2 * SIDE, rel=1e-7)
    assert blend.FaceCount == 7 == len(shape.Faces)
    assert blend.MaxG1Angle.Value < 0.05  # degrees, issue 3's figure
    assert blend.MaxG0Gap.Value < 1e-4  # mm
    assert blend.MaxG1Angle.Value >= 0.0


def test_variable_radius_and_radius_law(doc, box):
    linear = make_blend(box, ["Edge1"], 2.0, radius_end=3.0, name="Linear")
    law = [(0.0, 2.0), (0.5, 3.0), (1.0, 2.0)]
    curved = make_blend(box, ["Edge1"], 1.0, radius_law=law, name="Law")
    doc.recompute()
    for obj in (linear, curved):
        assert obj.isValid(), obj.getStatusString()
        assert obj.Shape.isValid() and len(obj.Shape.Solids) == 1
        assert obj.MaxG1Angle.Value < 0.05
    # Linear radius: integral of r^2 over [0, 1] is (r0^2 + r0 r1 + r1^2) / 3.
    removed = CORNER * SIDE * (4.0 + 6.0 + 9.0) / 3.0
    assert linear.Shape.Volume == pytest.approx(SIDE**3 - removed, rel=1e-6)
    # The law goes through the feature's "position:radius" strings to the same RadiusLaw.
    assert list(curved.RadiusLaw) == ["0:2", "0.5:3", "1:2"]
    s = np.linspace(0.0, 1.0, 4001)
    r = np.array([float(RadiusLaw(law)(t)) for t in s])
    integral = float(np.sum((r[1:] ** 2 + r[:-1] ** 2) * np.diff(s)) / 2.0)
    assert curved.Shape.Volume == pytest.approx(SIDE**3 - CORNER * SIDE * integral, rel=1e-5)


def test_edge_radii_give_single_edges_their_own_radius(doc, box):
    # Edge1 and Edge3 of a box share no vertex: two independent blends, 2 mm and 3 mm.
    own = make_blend(box, ["Edge1", "Edge3"], 2.0, edge_radii={"Edge3": 3.0}, name="Own")
    ramp = make_blend(box, ["Edge1", "Edge3"], 2.0, edge_radii={"Edge3": (2.0, 3.0)}, name="Ramp")
    doc.recompute()
    for obj in (own, ramp):
        assert obj.isValid(), obj.getStatusString()
        assert obj.MaxG1Angle.Value < 0.05
    assert list(own.EdgeRadii) == ["Edge3:3"]
    assert list(ramp.EdgeRadii) == ["Edge3:2:3"]
    assert own.Shape.Volume == pytest.approx(SIDE**3 - CORNER * SIDE * (4.0 + 9.0), rel=1e-7)
    linear = CORNER * SIDE * (4.0 + 6.0 + 9.0) / 3.0
    assert ramp.Shape.Volume == pytest.approx(SIDE**3 - CORNER * 4.0 * SIDE - linear, rel=1e-6)


def test_edge_radii_refuse_an_edge_not_blended(doc, box):
    stray = make_blend(box, ["Edge1"], 2.0, edge_radii={"Edge3": 3.0}, name="Stray")
    bad = make_blend(box, ["Edge1"], 2.0, name="Bad")
    bad.EdgeRadii = ["Edge1:-1"]
    doc.recompute()
    assert not stray.isValid()
    assert "Stray: EdgeRadii names Edge3, which is not among the edges to blend" in (
        stray.getStatusString()
    )
    assert not bad.isValid()
    assert "Bad: EdgeRadii entry 'Edge1:-1' has a radius that is not > 0" in bad.getStatusString()


def test_blend_follows_its_base(doc, box):
    edge = _vertical_edge(box)
    blend = make_blend(box, [edge], 2.0)
    doc.recompute()
    box.Height = 25.0
    doc.recompute()
    assert blend.isValid(), blend.getStatusString()
    assert blend.Shape.Volume == pytest.approx(SIDE * SIDE * 25.0 - CORNER * 4.0 * 25.0, rel=1e-7)


def test_save_reload_restores_the_proxy_and_recomputes(doc, box, tmp_path):
    make_blend(box, ["Edge1"], 2.0, radius_end=3.0, tolerance=1e-4)
    doc.recompute()
    path = tmp_path / "blend.FCStd"
    doc.saveAs(str(path))
    App.closeDocument(doc.Name)
    reopened = App.openDocument(str(path))
    try:
        blend = reopened.getObject("Blend")
        assert isinstance(blend.Proxy, BlendFeature)
        expected = SIDE**3 - CORNER * SIDE * (4.0 + 6.0 + 9.0) / 3.0
        assert blend.Shape.Volume == pytest.approx(expected, rel=1e-6)  # the stored shape
        blend.Radius = 1.0
        reopened.recompute()
        assert blend.isValid(), blend.getStatusString()
        removed = CORNER * SIDE * (1.0 + 3.0 + 9.0) / 3.0
        assert blend.Shape.Volume == pytest.approx(SIDE**3 - removed, rel=1e-6)
    finally:
        App.closeDocument(reopened.Name)


def test_creation_undoes_in_one_step(doc, box):
    doc.UndoMode = 1
    undo_before = doc.UndoCount
    doc.openTransaction("Blend edges")
    make_blend(box, ["Edge1"], 2.0)
    doc.recompute()
    doc.commitTransaction()
    assert doc.UndoCount == undo_before + 1
    assert [o.Name for o in doc.Objects] == ["Box", "Blend"]
    assert box.Visibility is False
    doc.undo()
    assert [o.Name for o in doc.Objects] == ["Box"]
    assert box.Visibility is True
    doc.redo()
    blend = doc.getObject("Blend")
    doc.recompute()
    assert blend.isValid(), blend.getStatusString()
    assert blend.Shape.Volume == pytest.approx(SIDE**3 - CORNER * 4.0 * SIDE, rel=1e-7)


def test_bad_radius_marks_only_the_blend_invalid_with_the_message(doc, box):
    other = doc.addObject("Part::Cylinder", "Cylinder")
    doc.recompute()
    good = make_blend(box, ["Edge1"], 2.0, name="Good")
    doc.recompute()
    volumes = {o.Name: o.Shape.Volume for o in (box, other, good)}
    bad = make_blend(box, ["Edge1"], 50.0, name="Bad")
    doc.recompute()
    assert not bad.isValid()
    message = bad.getStatusString()
    assert message.startswith("Edge1: radius 50 mm does not fit")
    assert "the largest that fits is" in message
    largest = float(re.search(r"largest that fits is (?:about )?([0-9.]+) mm", message)[1])
    assert 9.0 < largest <= SIDE  # a ball wider than the 10 mm faces cannot fit
    for obj in (box, other, good):
        assert obj.isValid(), obj.Name
        assert obj.Shape.Volume == pytest.approx(volumes[obj.Name], rel=1e-12)
    bad.Radius = 0.0
    doc.recompute()
    assert bad.getStatusString() == "Bad: Radius must be greater than 0 mm"


def test_missing_edge_names_the_base(doc, box):
    blend = make_blend(box, ["Edge40"], 1.0)
    doc.recompute()
    assert not blend.isValid()
    assert blend.getStatusString() == (
        "Blend: Box has 12 edges, so Edge40 does not exist (did the base change?)"
    )
