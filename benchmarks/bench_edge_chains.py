"""Tangent chains: time, sections, poles, seams and volume beside OCCT's makeFillet on the same
edges (the cases of tests/freecad/test_edge_blend_chains.py).

Each time is the best of ``REPEATS`` runs (ours with ``check=False``; the machine is shared: the
minimum is the least disturbed figure). G1/G0 are the largest over the seams between the chain's
pieces ("joints") and over every smooth seam, from the continuity checker (50 samples per edge).

Run: .venv/bin/python benchmarks/bench_edge_chains.py
"""

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "freecad"))
sys.path.append("/usr/lib/freecad-python3/lib")

import FreeCAD  # noqa: E402
import Part  # noqa: E402
import test_edge_blend_chains as chains  # noqa: E402

import freecad_blend  # noqa: E402

REPEATS = 3
V = FreeCAD.Vector


def _boss():
    plate = Part.makeBox(40, 30, 4)
    boss = Part.Face(chains._stadium(20, 15, 6, 4, 4)).extrude(V(0, 0, 6))
    return plate.fuse(boss).removeSplitter()


def _tapered():
    lower = chains._stadium(20, 15, 6, 3.0, 3.0)
    upper = chains._stadium(20, 15, 6, 4.0, 11.0)
    return Part.makeBox(40, 30, 10).cut(Part.makeLoft([lower, upper], True, True)).removeSplitter()


def _variable_fillets():
    box = Part.makeBox(30, 20, 10)
    upright = [e for e in box.Edges if abs(e.tangentAt(e.FirstParameter).z) > 0.99]
    return box.makeFillet(2.0, 4.0, upright)


def cases():
    slot = chains._slot_plate()
    block = chains._filleted_block()
    boss = _boss()
    tapered = _tapered()
    yield "slot top rim (convex)", slot, chains._edges_at_height(slot, 10.0, chains._in_slot)
    yield "slot floor rim (concave)", slot, chains._edges_at_height(slot, 4.0)
    yield "filleted block top outline", block, chains._edges_at_height(block, 10.0)
    yield "stadium boss top rim", boss, chains._edges_at_height(boss, 10.0, chains._in_middle)
    yield "stadium boss base (concave)", boss, chains._edges_at_height(boss, 4.0, chains._in_middle)
    yield (
        "tapered slot rim (cones)",
        tapered,
        chains._edges_at_height(tapered, 10.0, chains._in_middle),
    )
    variable = _variable_fillets()
    yield "outline after variable fillets", variable, chains._edges_at_height(variable, 10.0)


def best(fn):
    times = []
    out = None
    for _ in range(REPEATS):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main():
    print(
        "| case | edges | ours ms | makeFillet ms | ratio | sections | poles | joints G1 deg "
        "| joints G0 mm | all G1 deg | all G0 mm | volume rel. diff |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, shape, edges in cases():
        objs = [shape.Edges[int(e[4:]) - 1] for e in edges]
        t_ours, _ = best(lambda s=shape, e=edges: freecad_blend.blend(s, e, 1.0, check=False))
        t_occt, ref = best(lambda s=shape, o=objs: s.makeFillet(1.0, o))
        res = freecad_blend.blend(shape, edges, 1.0)
        solid = res.shape
        faces = {
            next(f"Face{i + 1}" for i, g in enumerate(solid.Faces) if g.isSame(f))
            for f in res.faces["edge_blend"]
        }
        rep = res.report.continuity
        joints = [s for s in rep.edges if s.face_a in faces and s.face_b in faces]
        sections = sum(b.info["sections"] for b in res.blends.values())
        poles = "+".join(f"{b.info['poles'][0]}x{b.info['poles'][1]}" for b in res.blends.values())
        dv = solid.Volume - shape.Volume
        dref = ref.Volume - shape.Volume
        print(
            f"| {name} | {len(edges)} | {1e3 * t_ours:.1f} | {1e3 * t_occt:.1f} | "
            f"{t_ours / t_occt:.1f} | {sections} | {poles} | "
            f"{max(s.max_angle for s in joints):.4f} | {max(s.max_gap for s in joints):.1e} | "
            f"{rep.max_angle(kind='smooth'):.4f} | {rep.max_gap(kind='smooth'):.1e} | "
            f"{abs(dv - dref) / abs(dref):.1e} |"
        )


if __name__ == "__main__":
    main()
