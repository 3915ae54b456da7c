"""Console tier: the task panel's preview worker (``freecad_blend.features.preview_worker``).

The GUI's preview runs in a ``freecadcmd`` child that reads a BREP and JSON requests and answers
with the blend faces' triangles. Here the worker serves requests in-process (the same faces as
``freecad_blend.blend`` gives, the JSON forms of radius laws and setbacks converted right, errors
named) and as the child process the panel starts (ready line, answers in order, FreeCAD's own
output ignored).
"""

import json
import math
import os
import shutil
import subprocess
from pathlib import Path

import FreeCAD as App  # noqa: F401  (FreeCAD must be imported before Part)
import numpy as np
import Part
import pytest

import freecad_blend
from freecad_blend.features import preview_worker
from freecad_blend.features.preview_worker import TAG, serve_one

pytestmark = pytest.mark.freecad

ROOT = Path(__file__).resolve().parents[2]
CORNER_EDGES = ["Edge1", "Edge2", "Edge10"]  # the three edges at Vertex1 (the origin) of a box


@pytest.fixture
def box_brep(tmp_path):
    path = tmp_path / "box.brep"
    Part.makeBox(10, 10, 10).exportBrep(str(path))
    return path


def _request(brep, tmp_path, **changes):
    request = {
        "id": 7,
        "brep": str(brep),
        "edges": CORNER_EDGES,
        "radius": 2.0,
        "setback": None,
        "setbacks": [],
        "tolerance": 1e-4,
        "deflection": 0.04,
        "out": str(tmp_path / "preview.npz"),
    }
    request.update(changes)
    return request


def _area(faces):
    return sum(f.Area for f in faces)


def _blend_area(shape, edges, radius, **options):
    result = freecad_blend.blend(shape, edges, radius, check=False, **options)
    return _area(f for role in preview_worker.PREVIEW_ROLES for f in result.faces.get(role, []))


def test_corner_request_gives_the_blend_faces_as_triangles(box_brep, tmp_path):
    answer = serve_one(_request(box_brep, tmp_path))
    assert answer["id"] == 7
    assert "error" not in answer, answer.get("error")
    assert answer["faces"] == 3 + 3 + 3  # edge blends, transitional and centre faces
    assert answer["propagated"] == {}
    with np.load(tmp_path / "preview.npz") as data:
        points, triangles = data["points"], data["triangles"]
    assert points.shape[1] == 3 and points.dtype == np.float64
    assert triangles.shape == (answer["triangles"], 3)
    assert 0 <= triangles.min() and triangles.max() < len(points)
    # The mesh covers the faces: its area is within 1 % of the faces' area.
    a, b, c = (points[triangles[:, k]] for k in range(3))
    mesh_area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    assert mesh_area == pytest.approx(
        _blend_area(Part.makeBox(10, 10, 10), CORNER_EDGES, 2.0), rel=0.01
    )
    # Nothing of the blend lies outside the cube.
    assert points.min() >= -1e-6 and points.max() <= 10 + 1e-6


def test_setbacks_and_radius_laws_come_through_json(box_brep, tmp_path):
    box = Part.makeBox(10, 10, 10)
    shape = Part.Shape()
    shape.importBrep(str(box_brep))
    request = _request(box_brep, tmp_path, setbacks=["Vertex1:3.5"])
    faces, _result = preview_worker.blend_faces(request, shape)
    assert _area(faces) == pytest.approx(
        _blend_area(box, CORNER_EDGES, 2.0, setback={"Vertex1": 3.5}), rel=1e-9
    )
    assert _area(faces) != pytest.approx(_blend_area(box, CORNER_EDGES, 2.0), rel=1e-4)
    # [r_start, r_end] from JSON is a linear law: the blend of one edge from 2 to 3 mm.
    request = _request(box_brep, tmp_path, edges=["Edge1"], radius={"Edge1": [2.0, 3.0]})
    faces, _result = preview_worker.blend_faces(request, shape)
    assert _area(faces) == pytest.approx(
        _blend_area(box, ["Edge1"], {"Edge1": (2.0, 3.0)}), rel=1e-9
    )
    # A quarter cylinder of 2 mm would be pi * 2 / 2 * 10; the 2..3 mm blend is larger.
    assert _area(faces) > math.pi * 10


def test_refusals_name_the_place(box_brep, tmp_path):
    answer = serve_one(_request(box_brep, tmp_path, edges=["Edge1"], radius=50.0))
    assert answer["id"] == 7
    assert answer["error"].startswith("Edge1: radius 50 mm does not fit")
    assert not (tmp_path / "preview.npz").exists()
    answer = serve_one(_request(box_brep, tmp_path, setbacks=["Vertex1:x"]))
    assert "'Vertex1:x'" in answer["error"]


def test_the_child_process_answers_each_request_in_order(box_brep, tmp_path):
    program = shutil.which("freecadcmd")
    assert program, "freecadcmd is not installed"
    requests = [
        _request(box_brep, tmp_path, id=1, edges=["Edge1"], out=str(tmp_path / "one.npz")),
        _request(box_brep, tmp_path, id=2, edges=["Edge1"], radius=50.0),
        _request(box_brep, tmp_path, id=3, out=str(tmp_path / "three.npz")),
    ]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run(
        [program, "-c", "import freecad_blend.features.preview_worker as w; w.main()"],
        input="".join(json.dumps(r) + "\n" for r in requests),
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=str(tmp_path),
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    answers = [
        json.loads(line[len(TAG) :]) for line in proc.stdout.splitlines() if line.startswith(TAG)
    ]
    assert answers[0] == {"ready": True}
    assert [a["id"] for a in answers[1:]] == [1, 2, 3]
    assert answers[1]["faces"] == 1
    assert "does not fit" in answers[2]["error"]
    assert answers[3]["faces"] == 9
    assert (tmp_path / "one.npz").exists() and (tmp_path / "three.npz").exists()
