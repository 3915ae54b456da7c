"""The live preview's worker: a ``freecadcmd`` child process that blends and tessellates.

The task panel must not block the GUI while a preview blends (a whole solid takes 10-60 s). A
worker *thread* in the GUI process does not achieve that: :func:`freecad_blend.blend` is Python
code that holds the GIL between numpy calls, and FreeCAD's Part bindings call OCCT without
releasing the GIL, so a sewing or boolean of several seconds would freeze the event loop all the
same; OCCT also keeps per-thread state (the ``Standard_Failure`` handlers, ``BRepMesh`` caches) that
FreeCAD's Python objects do not expect to be shared across threads. So the preview runs in a
separate ``freecadcmd`` process, as the radiosity run does: the panel writes the base shape as a
BREP, sends one JSON line per request on the child's stdin, and the child answers one JSON line on
stdout after writing the blend faces' triangles to a ``.npz`` file. A newer request while one
runs is served by killing the child (OCCT computations cannot be interrupted) and starting a new
one; the child stays alive between requests so that a corner preview pays no start-up.

This module imports ``FreeCAD``, ``Part`` and numpy only (no GUI), so ``freecadcmd`` can run it::

    freecadcmd -c "import freecad_blend.features.preview_worker as w; w.main()"

Request (one JSON object per line)::

    {"id": 3, "brep": "/tmp/base.brep", "edges": ["Edge1"] or "all", "radius": 2.0 or
     {"Edge1": [2.0, 3.0]}, "setback": null or 1.5, "setbacks": ["Vertex1:3.5"],
     "tolerance": 1e-4, "deflection": 0.04, "out": "/tmp/preview-3.npz"}

Answer (one line, prefixed with :data:`TAG` so that FreeCAD's own output is ignored)::

    {"id": 3, "faces": 7, "triangles": 412, "seconds": 0.41, "cpu_seconds": 0.38,
     "propagated": {"Edge5": "Edge1"}}
    {"id": 3, "error": "Edge1: a 50 mm ball does not fit ..."}
"""

import json
import sys
import time

#: every answer line starts with this, the rest of the child's output is FreeCAD's
TAG = "BLEND_PREVIEW "
#: the face roles the preview shows: the new faces of the blend, not the trimmed base
PREVIEW_ROLES = ("edge_blend", "transitional", "center")

__all__ = ["PREVIEW_ROLES", "TAG", "blend_faces", "main", "serve_one", "tessellate"]


def blend_faces(request, shape):
    """Blend ``shape`` as ``request`` says; return ``(faces, result)`` (Part.Face list)."""
    import freecad_blend
    from freecad_blend.features.blend_feature import parse_setbacks

    radius = request["radius"]
    if isinstance(radius, dict):
        radius = {
            e: tuple(r) if isinstance(r, list) and len(r) == 2 else r for e, r in radius.items()
        }
    setback = request.get("setback")
    if request.get("setbacks"):
        setbacks = dict(parse_setbacks(request["setbacks"], "Blend preview"))
        if setback:
            setbacks["*"] = setback
        setback = setbacks
    result = freecad_blend.blend(
        shape,
        request["edges"],
        radius,
        setback=setback,
        tolerance=request["tolerance"],
        check=False,
    )
    faces = [f for role in PREVIEW_ROLES for f in result.faces.get(role, [])]
    return faces, result


def tessellate(faces, deflection):
    """``(points (n, 3) float64, triangles (m, 3) int32)`` of the faces, one mesh."""
    import numpy as np
    import Part

    if not faces:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int32)
    points, triangles = Part.makeCompound(faces).tessellate(deflection)
    pts = np.array([(p.x, p.y, p.z) for p in points], dtype=np.float64).reshape(-1, 3)
    tris = np.array(triangles, dtype=np.int32).reshape(-1, 3)
    return pts, tris


def serve_one(request):
    """Answer one request (a dict): write the triangles to ``request["out"]``, return the answer."""
    import numpy as np
    import Part

    start, cpu_start = time.perf_counter(), time.process_time()
    answer = {"id": request.get("id")}
    try:
        shape = Part.Shape()
        shape.importBrep(request["brep"])
        faces, result = blend_faces(request, shape)
        points, triangles = tessellate(faces, request["deflection"])
        np.savez(request["out"], points=points, triangles=triangles)
    except ValueError as exc:  # BlendError and the parse errors: the message names the place
        answer["error"] = str(exc)
        return answer
    except Part.OCCError as exc:
        answer["error"] = f"OCCT: {exc}"
        return answer
    answer.update(
        faces=len(faces),
        triangles=int(len(triangles)),
        seconds=time.perf_counter() - start,
        cpu_seconds=time.process_time() - cpu_start,
        propagated={
            name: info["propagated_from"]
            for name, info in result.report.blends.items()
            if info.get("propagated_from")
        },
    )
    return answer


def main(stdin=None, stdout=None):
    """Serve requests from ``stdin`` until it closes; one answer line per request."""
    stdin = stdin or sys.stdin
    stdout = stdout or sys.stdout
    # Import the blender before the first request, so that it is not paid by a corner preview.
    import freecad_blend.occ.blend_api  # noqa: F401
    import freecad_blend.occ.global_blend  # noqa: F401
    import freecad_blend.occ.vertex_blend  # noqa: F401

    stdout.write(TAG + json.dumps({"ready": True}) + "\n")
    stdout.flush()
    for line in stdin:
        line = line.strip()
        if not line:
            continue
        answer = serve_one(json.loads(line))
        stdout.write(TAG + json.dumps(answer) + "\n")
        stdout.flush()


if __name__ == "__main__":
    main()
