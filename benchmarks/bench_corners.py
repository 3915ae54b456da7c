"""Corner suite: the same corners through OCCT's fillet and through the setback vertex blend.

For every case both results are measured with the shared continuity checker (50 samples per
edge): the largest G1 angle and G0 gap over the smooth seams, validity (``isValid()``, BOP
``check(True)``, one solid), the corner's faces and poles, and the time (best of ``REPEATS``).
OCCT gets the same edges and radii through a ``Part::Fillet`` feature (per-edge and variable
radii); "faces/poles" for OCCT counts the faces that are neither in the input nor cylinders/tori
of the edge stripes, i.e. its corner patches.

"corner (ms)" is the setback corner alone (``report["seconds"]`` of ``blend_vertex``, best run);
"time (ms)" is the whole ``blend()`` call (edge blends, corner, rebuild).

Run: .venv/bin/python benchmarks/bench_corners.py [--json out.json] [--repeats N]
[--cases "box corner,apex n=6"] (labels as in the table, comma-separated; a name that is no
label selects the labels starting with it, e.g. ``--cases apex`` for every regular apex,
``--cases cone,sphere,B-spline`` for the curved base faces of ``vertex_blend_curved_cases``).

The machine's BLAS threads matter on a shared machine: with 2 OpenBLAS threads on 2 busy cores
a 100 ms solve was measured at 450-600 ms; ``OPENBLAS_NUM_THREADS=1`` gives repeatable figures.

.venv/bin/python benchmarks/bench_corners.py --stages   (one stage against two, per seam class)
"""

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "freecad"))
sys.path.append("/usr/lib/freecad-python3/lib")

import FreeCAD  # noqa: E402
import Part  # noqa: E402, F401
import vertex_blend_cases as cases  # noqa: E402
import vertex_blend_curved_cases as curved_cases  # noqa: E402

import freecad_blend  # noqa: E402
from freecad_blend.errors import BlendError  # noqa: E402
from freecad_blend.occ.vertex_blend import blend_virtual_vertex  # noqa: E402

REPEATS = 3
#: the corner suite: the planar cases, then the curved base faces
CASES = list(cases.ALL) + list(curved_cases.ALL)


def _valid(shape):
    if shape is None or shape.isNull() or not shape.isValid() or len(shape.Solids) != 1:
        return False
    try:
        shape.check(True)
    except (ValueError, RuntimeError, Part.OCCError):
        return False
    return True


def _poles(face):
    s = face.Surface
    return s.NbUPoles * s.NbVPoles if hasattr(s, "NbUPoles") else 0


def _occt(shape, names, radius):
    doc = FreeCAD.newDocument("bench")
    try:
        base = doc.addObject("Part::Feature", "Base")
        base.Shape = shape
        fil = doc.addObject("Part::Fillet", "Fillet")
        fil.Base = base
        spec = []
        for n in names:
            r = radius[n] if isinstance(radius, dict) else radius
            r1, r2 = (r, r) if not isinstance(r, tuple) else r
            spec.append((int(n[4:]), float(r1), float(r2)))
        fil.Edges = spec
        start = time.perf_counter()
        doc.recompute()
        seconds = time.perf_counter() - start
        out = fil.Shape.copy() if not fil.Shape.isNull() else None
    finally:
        FreeCAD.closeDocument(doc.Name)
    return out, seconds


def _corner_faces_occt(result, original):
    keep = []
    for f in result.Faces:
        kind = type(f.Surface).__name__
        if kind in ("Plane", "Cylinder", "Toroid", "Cone", "Sphere"):
            # planes are base faces; cylinders/tori/cones are the stripes (a sphere is an exact
            # corner) -- only B-spline plates count as corner patches
            if kind == "Sphere":
                keep.append(f)
            continue
        keep.append(f)
    return keep


def _measure(shape):
    rep = freecad_blend.check_continuity(shape)
    return rep.max_angle(kind="smooth"), rep.max_gap(kind="smooth")


def run_case(factory):
    label, shape, names, radius, convexity, *rest = factory()
    setback = rest[0] if rest else None  # a case may give its setback (else the default)
    options = rest[1] if len(rest) > 1 else {}  # and options of blend() (stages=...)
    row = {"case": label, "edges": len(names), "convexity": convexity}
    # OCCT
    best = None
    out = None
    for _ in range(REPEATS):
        out, sec = _occt(shape, names, radius)
        best = sec if best is None else min(best, sec)
    ok = _valid(out)
    row["occt"] = {"success": ok, "ms": 1e3 * best}
    if out is not None and not out.isNull() and out.Faces:
        g1, g0 = _measure(out)
        corner = _corner_faces_occt(out, shape)
        row["occt"].update(g1=g1, g0=g0, faces=len(corner), poles=sum(_poles(f) for f in corner))
    # setback vertex blend (round a virtual vertex where the edges share none)
    engine = blend_virtual_vertex if "virtual vertex" in convexity else freecad_blend.blend
    best = None
    corner_best = None
    result = None
    error = None
    for _ in range(REPEATS):
        start = time.perf_counter()
        try:
            result = engine(shape, names, radius, setback=setback, check=False, **options)
        except (BlendError, Part.OCCError) as err:
            error = f"{type(err).__name__}: {err}"
            break
        sec = time.perf_counter() - start
        best = sec if best is None else min(best, sec)
        corner_sec = next(v for k, v in result.report.vertices.items() if k != "virtual")["seconds"]
        corner_best = corner_sec if corner_best is None else min(corner_best, corner_sec)
    if error is not None:
        row["setback"] = {"success": False, "error": error}
    else:
        g1, g0 = _measure(result.shape)
        vrep = next(v for k, v in result.report.vertices.items() if k != "virtual")
        row["setback"] = {
            "success": _valid(result.shape),
            "g1": g1,
            "g0": g0,
            "faces": vrep["faces"]["transitional"] + vrep["faces"]["center"],
            "poles": vrep["poles"],
            "ms": 1e3 * best,
            "corner_ms": 1e3 * corner_best,
            "setback_mm": vrep.get("setback"),
            "setback_tries": vrep.get("setback_tries", []),
        }
    return row


def _fmt(v, spec):
    return format(v, spec) if isinstance(v, int | float) else "-"


def table(rows):
    head = (
        "| case | edges | convexity | engine | success | max G1 (°) | max G0 (mm) | faces / poles "
        "| corner (ms) | time (ms) | ratio |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        o, s = r["occt"], r["setback"]
        ratio = s.get("ms", 0) / o["ms"] if s.get("ms") and o.get("ms") else None
        for name, d in (("OCCT", o), ("setback", s)):
            fp = f"{d['faces']} / {d['poles']}" if "faces" in d else "-"
            lines.append(
                f"| {r['case']} | {r['edges']} | {r['convexity']} | {name} | "
                f"{'yes' if d['success'] else 'no'} | {_fmt(d.get('g1'), '.2e')} | "
                f"{_fmt(d.get('g0'), '.1e')} | {fp} | {_fmt(d.get('corner_ms'), '.0f')} | "
                f"{_fmt(d.get('ms'), '.0f')} | "
                f"{_fmt(ratio, '.1f') if name == 'setback' else ''} |"
            )
    return "\n".join(lines)


def select(factories, wanted):
    """The factories whose case label is one of ``wanted`` (or starts with it), in suite order."""
    labels = [f()[0] for f in factories]
    out = []
    for name in (w.strip() for w in wanted):
        hits = [i for i, lab in enumerate(labels) if lab == name]
        hits = hits or [i for i, lab in enumerate(labels) if lab.startswith(name)]
        if not hits:
            raise SystemExit(f"bench_corners: no case {name!r}; the cases are {', '.join(labels)}")
        out.extend(i for i in hits if i not in out)
    return [factories[i] for i in sorted(out)]


def _single_stage(make):
    """A corner-suite case with one centre point (``stages=1``) instead of the default."""

    def factory():
        label, shape, names, radius, convexity, *rest = make()
        return (
            f"{label} (1 stage)",
            shape,
            names,
            radius,
            convexity,
            (rest or [None])[0],
            {"stages": 1},
        )

    return factory


#: the even n >= 6 corners (multi-stage under the default stages="auto") with one stage beside
MULTISTAGE = [_single_stage(lambda n=n: cases.regular_apex(n)) for n in (6, 8, 12)] + [
    _single_stage(lambda n=n: cases.irregular_apex(n)) for n in (6, 8)
]

#: --stages: (label, factory, setback) measured with stages=1 and stages=2 per seam class
STAGE_CASES = [(f"apex n={n}", lambda n=n: cases.regular_apex(n), None) for n in (6, 8, 12)] + [
    ("irregular apex n=6", lambda: cases.irregular_apex(6), None),
    ("irregular apex n=8", lambda: cases.irregular_apex(8), None),
    ("irregular apex n=8, setback 3", lambda: cases.irregular_apex(8), 3.0),
    ("irregular apex n=8, setback 4", lambda: cases.irregular_apex(8), 4.0),
]
SEAM_CLASSES = (
    "edge-transitional",
    "transitional-transitional",
    "transitional-centre",
    "centre-centre",
    "transitional-base",
)


def stage_table():
    """One stage against two on the same corners: max G1 per seam class, corner time, poles."""
    head = (
        "| case | stages | success | E-T (°) | T-T (°) | T-C (°) | C-C (°) | T-base (°) "
        "| T-base G0 (mm) | centre faces | poles | corner (ms) | blend (ms) |"
    )
    lines = [head, "|" + "---|" * 13]
    errors = []
    for label, make, setback in STAGE_CASES:
        _, shape, names, radius, _ = make()
        for stages in (1, 2):
            start = time.perf_counter()
            try:
                result = freecad_blend.blend(
                    shape, names, radius, setback=setback, check=False, stages=stages
                )
            except (BlendError, Part.OCCError) as err:
                lines.append(f"| {label} | {stages} | no |" + " - |" * 10)
                errors.append(f"- {label}, stages={stages}: {err}")
                continue
            ms = 1e3 * (time.perf_counter() - start)
            (rep,) = result.report.vertices.values()
            meas = rep["measured"]
            cells = " | ".join(f"{meas[k]['angle']:.2e}" for k in SEAM_CLASSES)
            lines.append(
                f"| {label} | {rep['stages']} | {'yes' if _valid(result.shape) else 'no'} | "
                f"{cells} | {meas['transitional-base']['gap']:.1e} | {rep['faces']['center']} | "
                f"{rep['poles']} | {1e3 * rep['seconds']:.0f} | {ms:.0f} |"
            )
            print(label, stages, "done", file=sys.stderr)
    return "\n".join(lines + [""] + errors)


def main(argv):
    global REPEATS
    if "--repeats" in argv:
        REPEATS = int(argv[argv.index("--repeats") + 1])
    if "--stages" in argv:
        print(stage_table())
        return
    factories = list(CASES) + MULTISTAGE
    if "--cases" in argv:
        factories = select(factories, argv[argv.index("--cases") + 1].split(","))
    rows = []
    for factory in factories:
        rows.append(run_case(factory))
        print(rows[-1]["case"], "done", file=sys.stderr)
    print(table(rows))
    for r in rows:
        if "error" in r["setback"]:
            print(f"- {r['case']}: {r['setback']['error']}")
        elif len(r["setback"].get("setback_tries", [])) > 1:
            tried = ", ".join(f"{d:.3g}" for d, _ in r["setback"]["setback_tries"])
            print(f"- {r['case']}: default setback searched: {tried} mm")
    if "--json" in argv:
        Path(argv[argv.index("--json") + 1]).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
