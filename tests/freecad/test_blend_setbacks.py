"""Setbacks through the batch API: per corner, per edge end, the "*" default, and refusals of keys
that would otherwise be ignored silently."""

import FreeCAD  # noqa: F401  (before Part)
import Part
import pytest

import freecad_blend
from freecad_blend import BlendError

CORNER = ["Edge6", "Edge7", "Edge12"]  # the three edges of a 30 mm box at (30, 30, 30)


@pytest.fixture(scope="module")
def box():
    shape = Part.makeBox(30, 30, 30)
    corner = [
        i + 1
        for i, v in enumerate(shape.Vertexes)
        if (v.Point - FreeCAD.Vector(30, 30, 30)).Length < 1e-9
    ]
    assert corner == [7]
    return shape


def stop_distances(box, result):
    """edge name -> how far from (30, 30, 30) its edge blend face stops, measured on the face."""
    out = {}
    for name in CORNER:
        axis = [abs(c) for c in box.getElement(name).Curve.Direction].index(1.0)
        along = [
            f
            for f in result.faces["edge_blend"]
            if getattr(f.BoundBox, "XYZ"[axis] + "Length") > 10
        ]
        # the edge blend of this edge is the one face long along its axis and near the two others
        (face,) = [
            f
            for f in along
            if all(getattr(f.BoundBox, f"{a}Max") > 29.9 for a in "XYZ" if a != "XYZ"[axis])
        ]
        out[name] = 30.0 - getattr(face.BoundBox, "XYZ"[axis] + "Max")
    return out


def test_per_corner_and_per_end_setbacks_are_applied(box):
    result = freecad_blend.blend(
        box, CORNER, 4.0, setback={"Vertex7": 6.0, ("Vertex7", "Edge12"): 8.0}
    )
    stops = stop_distances(box, result)
    assert stops["Edge6"] == pytest.approx(6.0, abs=1e-6)
    assert stops["Edge7"] == pytest.approx(6.0, abs=1e-6)
    assert stops["Edge12"] == pytest.approx(8.0, abs=1e-6)
    assert result.shape.isValid() and len(result.shape.Solids) == 1
    assert result.report.max_angle() < 0.01 and result.report.max_gap() < 1e-4


def test_star_default_fills_corners_without_their_own(box):
    result = freecad_blend.blend(box, CORNER, 4.0, setback={"*": 7.0, ("Vertex7", "Edge6"): 9.0})
    stops = stop_distances(box, result)
    assert stops == pytest.approx({"Edge6": 9.0, "Edge7": 7.0, "Edge12": 7.0}, abs=1e-6)


@pytest.mark.parametrize(
    ("setback", "message"),
    [
        ({"Vertex1": 7.0}, "Vertex1: a setback is given there, but no two blended edges meet"),
        ({"Vertex99": 3.0}, "Vertex99: a setback is given there"),
        (
            {("Vertex7", "Edge1"): 7.0},
            "Vertex7: a setback is given for Edge1, which is not a blended",
        ),
        ({"Vertex7": -1.0}, "Vertex7: setback -1.0 mm must be positive"),
        (-2.0, "setback -2.0 mm: a setback must be positive"),
    ],
)
def test_setbacks_that_would_be_ignored_are_refused(box, setback, message):
    with pytest.raises(BlendError, match=message):
        freecad_blend.blend(box, CORNER, 4.0, setback=setback)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"setbak": 3.0}, "unknown option setbak"),
        ({"stages": 3}, 'stages must be "auto", 1 or 2, got 3'),
        ({"stages": "two"}, "stages must be"),
    ],
)
def test_bad_options_are_refused_before_any_blend_is_built(box, options, message):
    # a misspelt option would otherwise be ignored silently, and a bad stages value would be
    # retried as a failed corner at every setback of the default's search
    with pytest.raises(BlendError, match=message) as err:
        freecad_blend.blend(box, CORNER, 2.0, **options)
    assert "tried" not in str(err.value)
