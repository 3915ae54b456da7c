"""The workbench runs inside FreeCAD's own Python (Debian's python3 and numpy 1.24), not only in
the venv (numpy 2.4). This runs the batch API there, in a subprocess, and checks its figures."""

import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DEBIAN_PYTHON = "/usr/bin/python3"

SCRIPT = r"""
import json, sys
sys.path.insert(0, {root!r})
sys.path.append("/usr/lib/freecad-python3/lib")
import FreeCAD  # before Part, or Part crashes in a plain interpreter
import Part
import numpy
import freecad_blend
from freecad_blend.kernel import nurbs

arc = nurbs.circular_arc(numpy.zeros(3), numpy.array([1.0, 0, 0]), numpy.array([0, 1.0, 0]))
radii = numpy.linalg.norm(arc.evaluate(numpy.linspace(0, 1, 11)), axis=1)
box = Part.makeBox(10, 10, 10)
report = freecad_blend.check_continuity(box)
result = freecad_blend.blend(box, ["Edge1"], 2.0)
seams = freecad_blend.check_continuity(result.shape)
print(json.dumps({{
    "numpy": numpy.__version__,
    "arc_radius_error": float(abs(radii - 1).max()),
    "box_edges": len(report.edges),
    "box_min_angle": min(e.max_angle for e in report.edges),
    "volume": result.shape.Volume,
    "valid": result.shape.isValid(),
    "smooth_max_angle": seams.max_angle(kind="smooth"),
}}))
"""


def test_batch_api_in_freecads_python():
    proc = subprocess.run(
        [DEBIAN_PYTHON, "-c", SCRIPT.format(root=str(ROOT))],
        capture_output=True,
        text=True,
        timeout=300,
        cwd="/",
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    assert data["numpy"].startswith("1."), "Debian's python3 should carry numpy 1.x"
    assert data["arc_radius_error"] < 1e-12
    assert data["box_edges"] == 12
    assert abs(data["box_min_angle"] - 90.0) < 1e-6
    # One 2 mm blend on a 10 mm box edge removes (1 - pi/4) r^2 L = 8.584 mm^3.
    assert abs(data["volume"] - (1000 - (1 - 3.141592653589793 / 4) * 4 * 10)) < 1e-6
    assert data["valid"] is True
    assert data["smooth_max_angle"] < 0.05
