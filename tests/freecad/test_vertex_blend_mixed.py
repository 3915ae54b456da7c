"""Mixed-convexity corners and the default setback (issue 5, items 2 and 8).

The dart (three convex edges and one concave edge in a 34 deg groove) through
``freecad_blend.blend``: at an explicit setback that gives its acute faces room, every exactly-G1
seam <= 0.01 deg, transitional-base <= 0.1 deg and 1e-4 mm, one valid solid; a given setback
below the smallest practical one is refused with that setback as the suggestion and is never
grown. The default setback follows the corner's geometry (at least 1.25 x the smallest practical
setback estimated from the face normals) and is reported per vertex; the search that grows it
x1.5 while the corner misses the figures, and keeps the best built try when none meets them, is
tested on real box corners with the figures made to miss. The issue's mixed cases (the dart, the
8-edge star 4 + 4, the 6-edge star 3 + 3) blend through the default: the search also grows a
default setback whose corner meets the seam figures but whose solid fails OCCT's check.
"""

import math
import sys
from pathlib import Path

import pytest

pytest.importorskip("FreeCAD")

sys.path.insert(0, str(Path(__file__).parent))
import vertex_blend_cases as cases  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.errors import BlendError  # noqa: E402
from freecad_blend.kernel.rolling_ball import RadiusLaw  # noqa: E402
from freecad_blend.occ import vertex_blend  # noqa: E402

INNER = ("edge-transitional", "transitional-transitional", "transitional-centre", "centre-centre")


def _apex(shape):
    names = [f"Vertex{i + 1}" for i, v in enumerate(shape.Vertexes) if v.Point.z > 11.9]
    assert len(names) == 1
    return names[0]


def _check(result):
    solid = result.shape
    assert solid.isValid()
    solid.check(True)
    assert len(solid.Solids) == 1
    (rep,) = result.report.vertices.values()
    m = rep["measured"]
    assert max(m[k]["angle"] for k in INNER) <= 0.01, m
    assert m["transitional-base"]["angle"] <= 0.1, m
    assert m["transitional-base"]["gap"] <= 1e-4, m
    assert result.report.max_angle(kind="smooth") <= 0.1
    assert result.report.max_gap(kind="smooth") <= 1e-4
    return rep


@pytest.mark.freecad
def test_contact_offset_estimate_matches_the_built_blend():
    # the concave edge lies in a groove of 34 deg: r / tan(17 deg) = 4.9 mm at r = 1.5, from the
    # face normals alone, against the contact points of the edge blend stopped at 12 mm
    label, shape, names, radius, _ = cases.dart()
    vname = _apex(shape)
    estimates = {n: vertex_blend.contact_offset_estimate(shape, vname, n, radius) for n in names}
    result = freecad_blend.blend(shape, names, radius, setback=12.0, check=False)
    for n in names:
        (end,) = [e for e in result.blends[n].ends if e.vertex == vname]
        measured = vertex_blend._contact_offset(shape, end)
        assert estimates[n] == pytest.approx(measured, rel=0.02), (n, estimates[n], measured)
    assert max(estimates.values()) == pytest.approx(1.5 / math.tan(math.radians(17.0)), rel=0.05)


@pytest.mark.freecad
def test_default_setback_follows_the_geometry():
    # the dart: 1.5 r = 2.25 mm would be below the smallest practical setback (5.35 mm); the
    # default is 1.25 x that. The box corner keeps 1.5 r (its smallest practical is 1.1 r)
    label, shape, names, radius, _ = cases.dart()
    laws = {n: RadiusLaw(radius) for n in names}
    vname = _apex(shape)
    smallest = vertex_blend.smallest_setback(shape, vname, laws)
    assert smallest == pytest.approx(5.35, abs=0.05)
    assert vertex_blend.default_setback(shape, vname, laws) == pytest.approx(1.25 * smallest)
    label, box, names, radius, _ = cases.box_corner()
    laws = {n: RadiusLaw(radius) for n in names}
    vname = [f"Vertex{i + 1}" for i, v in enumerate(box.Vertexes) if v.Point.Length > 34][0]
    assert vertex_blend.default_setback(box, vname, laws) == pytest.approx(4.5)


@pytest.mark.freecad
def test_box_corner_reports_the_default_setback_used():
    label, shape, names, radius, _ = cases.box_corner()
    result = freecad_blend.blend(shape, names, radius)
    rep = _check(result)
    (vname,) = result.report.vertices
    assert result.report.setbacks == {vname: pytest.approx(4.5)}
    assert rep["setback_source"] == "default"
    assert rep["setback_tries"] == [(pytest.approx(4.5), "ok")]


@pytest.mark.freecad
def test_dart_at_an_explicit_setback():
    label, shape, names, radius, _ = cases.dart()
    result = freecad_blend.blend(shape, names, radius, setback=12.0)
    rep = _check(result)
    assert rep["setback_source"] == "given"
    assert result.report.setbacks[_apex(shape)] == 12.0
    assert result.shape.Volume < shape.Volume
    assert len(result.faces["transitional"]) == 4 and len(result.faces["center"]) == 4


@pytest.mark.freecad
def test_given_setback_below_the_smallest_practical_is_refused_not_grown():
    label, shape, names, radius, _ = cases.dart()
    with pytest.raises(BlendError) as err:
        freecad_blend.blend(shape, names, radius, setback=3.0)
    vname = _apex(shape)
    assert err.value.place == vname and vname in str(err.value)
    assert "setback 3 mm is too small" in str(err.value)
    assert err.value.suggestion == pytest.approx(5.35, abs=0.05)


@pytest.mark.freecad
def test_default_setback_grows_until_the_corner_meets_the_figures(monkeypatch):
    # the search itself, on real box corners: the figures are made to fail below 6 mm, so the
    # default 4.5 mm (1.5 r) is tried, then 6.75 mm (x1.5), which is kept
    real = vertex_blend.misses_figures

    def strict(report):
        return "made to miss below 6 mm" if report["setback_wanted"] < 6.0 else real(report)

    original_blend_vertex = vertex_blend.blend_vertex

    def tagged(shape, vname, ends, **kw):
        vb = original_blend_vertex(shape, vname, ends, **kw)
        vb.report["setback_wanted"] = min(e.setback for e in ends)
        return vb

    monkeypatch.setattr(vertex_blend, "misses_figures", strict)
    monkeypatch.setattr(vertex_blend, "blend_vertex", tagged)
    label, shape, names, radius, _ = cases.box_corner()
    result = freecad_blend.blend(shape, names, radius)
    rep = _check(result)
    (vname,) = result.report.vertices
    assert [t for t, _ in rep["setback_tries"]] == [pytest.approx(4.5), pytest.approx(6.75)]
    assert rep["setback_tries"][0][1] == "made to miss below 6 mm"
    assert rep["setback_tries"][1][1] == "ok"
    assert result.report.setbacks[vname] == pytest.approx(6.75)
    # the edge blends were rebuilt at the grown setback
    for n in names:
        (end,) = [e for e in result.blends[n].ends if e.vertex == vname]
        assert end.setback == pytest.approx(6.75)
    # a given setback is kept even when it misses
    result = freecad_blend.blend(shape, names, radius, setback=4.5)
    (rep,) = result.report.vertices.values()
    assert rep["setback_source"] == "given"
    assert [t for t, _ in rep["setback_tries"]] == [pytest.approx(4.5)]


@pytest.mark.freecad
def test_without_a_setback_meeting_the_figures_the_best_built_try_is_kept(monkeypatch):
    # every try is made to miss, and the largest setback is cut to 0.35 x 20 mm = 7 mm: the
    # search tries 4.5, 6.75 and 7 mm, then builds its best try again and keeps it
    monkeypatch.setattr(vertex_blend, "misses_figures", lambda report: "made to miss")
    monkeypatch.setattr(vertex_blend, "LARGEST_SETBACK_SHARE", 0.35)
    label, shape, names, radius, _ = cases.box_corner()
    result = freecad_blend.blend(shape, names, radius)
    assert result.shape.isValid() and len(result.shape.Solids) == 1
    result.shape.check(True)
    (vname,) = result.report.vertices
    tries = result.report.vertices[vname]["setback_tries"]
    assert [t for t, _ in tries[:3]] == [pytest.approx(x) for x in (4.5, 6.75, 7.0)]
    # the best try is built again at the end (a fourth entry), or it was the last try itself
    assert len(tries) in (3, 4) and tries[-1][1] == "kept as the best try: made to miss"
    assert result.report.setbacks[vname] == tries[-1][0]
    assert tries[-1][0] in (tries[0][0], tries[1][0], tries[2][0])


@pytest.mark.freecad
@pytest.mark.parametrize(
    "make, edges, centre_faces",
    [
        # the dart: 3 convex + 1 concave, one centre point
        (cases.dart, 4, 4),
        # the 8-edge star: 4 convex + 4 concave alternating, two centre points and a bridge
        (lambda: cases.star(4), 8, 9),
        # the 6-edge star: 3 + 3, two centre points and a bridge
        (lambda: cases.star(3), 6, 7),
    ],
    ids=["dart", "star 8", "star 6"],
)
def test_mixed_corner_through_the_default_setback(make, edges, centre_faces):
    """The issue's mixed-convexity cases with no setback given: the default search ends at a
    setback whose corner meets the figures and whose solid passes OCCT's check (the star's first
    corner that meets the seam figures folds into itself, which only the solid's check shows)."""
    label, shape, names, radius, _ = make()
    result = freecad_blend.blend(shape, names, radius)
    rep = _check(result)
    assert rep["edges"] == edges
    assert rep["faces"]["center"] == centre_faces
    assert rep["setback_source"] == "default"
    # the setback used is above the smallest practical one, and the search is reported
    (vname,) = result.report.vertices
    smallest = vertex_blend.smallest_setback(shape, vname, {n: RadiusLaw(radius) for n in names})
    assert rep["setback"] > smallest
    assert rep["setback_tries"][-1] == (pytest.approx(rep["setback"]), "ok")
    assert result.report.setbacks[vname] == pytest.approx(rep["setback"])
