"""GUI tier: the Blend task panel on whole solids and corners, inside FreeCAD under Xvfb.

One FreeCAD session runs ``blend_panel_session.py`` and writes what it measured as JSON; the tests
assert it. The preview runs in a ``freecadcmd`` child process: while a whole box (12 edges, 8
corners) is previewed a 20 ms QTimer in the GUI keeps ticking, a newer change supersedes the
running preview, Cancel kills the child and leaves the document as it was, and OK pressed while a
preview runs makes one valid feature in one undo step. The session takes about 45 s.
"""

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(__file__).with_name("blend_panel_session.py")
ARTIFACTS = ROOT / "out" / "test-artifacts"
TIMEOUT_S = 150

pytestmark = pytest.mark.gui


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    for tool in ("freecad", "freecadcmd", "xvfb-run"):
        assert shutil.which(tool), f"{tool} is not installed (scripts/setup.sh installs it)"
    home = tmp_path_factory.mktemp("freecad-home")
    (home / "Mod").mkdir()
    (home / "Mod" / "Blend").symlink_to(ROOT, target_is_directory=True)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    results_path = ARTIFACTS / "panel_results.json"
    if results_path.exists():
        results_path.unlink()
    env = dict(
        os.environ,
        FREECAD_USER_HOME=str(home),
        BLEND_GUI_OUT=str(ARTIFACTS),
        QTWEBENGINE_DISABLE_SANDBOX="1",
    )
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", "freecad", str(SCRIPT)]
    try:
        proc = subprocess.run(
            cmd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, start_new_session=True
        )
    except subprocess.TimeoutExpired as exc:
        pytest.fail(f"FreeCAD GUI did not quit within {TIMEOUT_S} s; output:\n{exc.stdout}")
    log = proc.stdout + proc.stderr
    (ARTIFACTS / "panel_session.log").write_text(log, encoding="utf-8")
    assert results_path.exists(), f"the GUI script wrote no results (rc {proc.returncode}):\n{log}"
    return json.loads(results_path.read_text(encoding="utf-8"))


def test_session_ran_without_errors(session):
    assert session["errors"] == [], "\n".join(session["errors"])


def test_whole_solid_preview_runs_while_the_event_loop_keeps_going(session):
    assert session["whole_busy_started"] is True
    assert session["whole_done"] is True
    # The 20 ms timer kept firing while the child blended: hundreds of ticks, not a handful.
    assert session["whole_ticks_while_busy"] >= 50
    # ... and the panel's elapsed-time label changed as it ran.
    assert session["whole_busy_labels"] == ["Computing the"]
    assert session["whole_elapsed_label_changes"] >= 5
    result = session["whole_result"]
    # The stepped block, every edge: 24 edge blends, 16 three-edged corners of 3 transitional
    # and 3 centre faces each.
    assert result["faces"] == 24 + 16 * (3 + 3)
    assert result["triangles"] > 1000
    assert session["whole_label"].startswith("Preview: 120 blend faces, ")
    assert session["whole_node_in_graph"] is True
    assert session["whole_bar_hidden"] is True
    assert session["whole_doc_unchanged"] is True


def test_a_newer_change_supersedes_the_running_preview(session):
    # The radius changed while the first preview ran: it was killed, only the second answered.
    assert session["whole_superseded"] == 1
    assert session["whole_first_serial"] == 1
    assert session["whole_final_serial"] == 2
    assert session["whole_answers"] == [2]
    assert session["whole_result"]["id"] == 2


def test_cancel_while_a_preview_runs_stops_it_and_leaves_the_document(session):
    assert session["cancel_busy"] is True
    assert session["cancel_child_alive_before"] is True
    assert session["cancel_returned"] is True
    assert session["cancel_child_alive_after"] is False
    assert session["cancel_doc_unchanged"] is True
    assert session["cancel_dialog_open"] is False
    assert session["cancel_node_in_graph"] is False


def test_ok_while_a_preview_runs_makes_one_feature_in_one_undo_step(session):
    assert session["ok_busy"] is True
    assert session["ok_returned"] is True
    assert session["ok_preview_busy_after"] is False
    assert len(session["ok_added"]) == 1
    assert session["ok_undo_steps"] == 1
    blend = session["ok_blend"]
    assert blend["valid"] is True, blend["status"]
    assert blend["whole"] is True
    assert blend["faces"] == 60 + 6  # the blend faces and the six trimmed box faces
    assert blend["g1"] <= 0.01
    assert blend["g0"] <= 1e-4
    # A ball of 1 mm rolled round every edge and corner of the 10 mm cube removes
    # 12 (1 - pi/4) 8 + 8 (1 - pi/6) = 24.41 mm^3; setback corners are flatter than the ball's
    # sphere octants, so they remove more, but not a quarter more.
    pi = 3.141592653589793
    rolling_ball = 12 * (1 - pi / 4) * 8 + 8 * (1 - pi / 6)
    removed = 1000.0 - blend["volume"]
    assert rolling_ball < removed < 1.25 * rolling_ball
    assert session["ok_dialog_open"] is False
    assert session["ok_after_undo"] is True


def test_bad_radius_is_refused_in_the_panel_and_the_report_view(session):
    assert session["bad_preview_done"] is True
    assert "does not fit" in session["bad_preview_label"]
    assert session["bad_returned"] is False
    assert session["bad_status"].startswith("Blend edges: Blend: Edge1: radius 50 mm does not fit")
    assert any(line.endswith(session["bad_status"]) for line in session["bad_report_view"])
    assert session["bad_doc_unchanged"] is True
    assert session["bad_dialog_open"] is True
    assert session["bad_row_returned"] is False
    assert "'Vertex1:x'" in session["bad_row_status"]
    assert session["bad_row_doc_unchanged"] is True


def test_an_edge_with_its_own_radius(session):
    assert session["own_items"] == ["Edge1", "Edge3: 3 mm"]
    assert session["own_done"] is True
    assert session["own_preview"]["faces"] == 2
    assert any("edge_radii={'Edge3': 3.0}" in line for line in session["own_macro"])
    assert session["own_returned"] is True
    assert session["own_undo_steps"] == 1
    blend = session["own_blend"]
    assert blend["valid"] is True, blend["status"]
    assert blend["edge_radii"] == ["Edge3:3"]
    # Two independent rolling-ball blends on a 10 mm cube: (1 - pi/4) * 10 * (2^2 + 3^2).
    corner = 1.0 - 3.141592653589793 / 4.0
    assert blend["volume"] == pytest.approx(1000.0 - corner * 10.0 * (4.0 + 9.0), rel=1e-7)
    assert session["own_edit_items"] == ["Edge1", "Edge3: 3 mm"]


def test_corner_setback_set_in_the_panel_reaches_the_feature(session):
    assert session["corner_edges"] == ["Edge1", "Edge2", "Edge10"]
    assert session["corner_first"]["faces"] == 3 + 3 + 3
    # Add selected vertices: the row starts at twice the radius (Setback automatic).
    assert session["corner_rows_default"] == ["Vertex1:4"]
    # 0.5 mm is too small for three 2 mm blends: the vertex and the smallest setback are named.
    small = "Vertex1: setback 0.5 mm is too small for the radii of Edge1, Edge10, Edge2"
    assert session["corner_small_preview"].startswith("Preview: " + small)
    assert "smallest practical setback is" in session["corner_small_preview"]
    assert session["corner_small_returned"] is False
    assert small in session["corner_small_status"]
    assert session["corner_small_doc_unchanged"] is True
    assert session["corner_rows"] == ["Vertex1:3.5"]
    assert session["corner_done"] is True
    assert session["corner_setback_preview"]["faces"] == 9
    # Three more previews on the warm child; no child was started for them.
    assert [p["faces"] for p in session["corner_warm_previews"]] == [9, 9, 9]
    assert session["corner_children_started"] == 0
    assert any("setbacks={'Vertex1': 3.5}" in line for line in session["corner_macro"])
    assert session["corner_returned"] is True
    assert session["corner_undo_steps"] == 1
    blend = session["corner_blend"]
    assert blend["valid"] is True, blend["status"]
    assert blend["setbacks"] == ["Vertex1:3.5"]
    assert blend["faces"] == 9 + 6
    assert blend["g1"] <= 0.01 and blend["g0"] <= 1e-4
    # The same solid as the API gives for that setback, and not the default setback's.
    assert blend["volume"] == pytest.approx(blend["ref_volume"], rel=1e-9)
    assert abs(blend["volume"] - blend["auto_volume"]) > 1e-3
    assert session["corner_edit_rows"] == ["Vertex1:3.5"]


def test_one_edge_of_a_tangent_chain_names_the_chain(session):
    assert len(session["chain_rim"]) == 4
    picked = session["chain_picked"]
    others = [e for e in session["chain_rim"] if e != picked]
    result = session["chain_result"]
    assert result["faces"] == 4
    assert result["propagated"] == {e: picked for e in others}
    assert session["chain_label"] == (
        f"Also blended along the tangent chain: {', '.join(others)} (tangent to {picked})"
    )


def test_every_widget_has_a_tooltip_and_every_text_is_translated(session):
    assert session["tooltip_widgets"] >= 25
    assert session["widgets_without_tooltip"] == []
    # With a translator that brackets every "Blend" string, no title, button or tooltip is left
    # in the source language.
    assert session["translated_texts"] >= 30
    assert session["untranslated_texts"] == []
