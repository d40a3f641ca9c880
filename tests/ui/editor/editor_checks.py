"""MainWindow checks, run by test_editor.py in a subprocess on the xcb platform.

Not collected by the normal test run (the name does not start with test_):
the window holds a QOpenGLWidget, which needs a real display (Xvfb here),
while tests/ui/conftest.py may put the test process on the offscreen
platform. test_editor.py runs this file with `--noconftest`,
QT_QPA_PLATFORM=xcb and a private XDG_CONFIG_HOME (QSettings).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtWidgets import QMessageBox

from daskel_app.ui.app import prepare_application
from tests.ui.editor.harness import answer_dialogs

ROOT = Path(__file__).parents[3]
CHA_CHA = ROOT / "scores" / "cha-cha.daskel.json"


@pytest.fixture(scope="session")
def qapp():
    """pytest-qt's qapp, made after the OpenGL defaults are set."""
    return prepare_application()


@pytest.fixture
def window(qtbot, qapp, monkeypatch):
    from daskel_app.ui.main_window import MainWindow

    errors: list[str] = []
    answer_dialogs(monkeypatch, errors)
    w = MainWindow()
    w.errors = errors
    w.show()
    qtbot.waitExposed(w)
    assert w.open_path(CHA_CHA, ask=False)
    yield w
    w._unsaved_new = False
    w.undo_stack.setClean()
    w.close()
    w.deleteLater()
    qtbot.wait(10)


def pixels(window) -> np.ndarray:
    image = window.viewport.grabFramebuffer().convertToFormat(
        window.viewport.grabFramebuffer().Format.Format_RGB888
    )
    w, h = image.width(), image.height()
    data = np.frombuffer(image.constBits(), np.uint8, count=image.bytesPerLine() * h)
    return data.reshape(h, image.bytesPerLine())[:, : w * 3].reshape(h, w, 3).astype(int)


def click_staff(qtbot, window, part: str, beat: float) -> None:
    from daskel_app.ui.staff import layout as L

    view = window.editor.view
    rect = L.symbol_rect_at(part, beat, 0.5)
    view.ensureVisible(rect)
    pos = view.mapFromScene(rect.center())
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=pos)


def test_opening_a_score_shows_it(window):
    assert "cha-cha.daskel.json" in window.windowTitle()
    assert len(window.editor.score) == 10
    assert window.viewport.frame_count == window.session.motion.frame_count > 0
    assert not window.isWindowModified()


def test_an_edit_on_the_staff_changes_the_dancer(qtbot, window):
    window.viewport.follow_action.setChecked(False)
    window.viewport.footsteps_action.setChecked(False)
    window.seek(1.5)
    qtbot.waitUntil(lambda: window.viewport.frame == window.frame_of(1.5))
    before = pixels(window)
    window.editor.palette_widget.codeChosen.emit(2)  # forward high
    window.editor.view.palette_code = 2
    click_staff(qtbot, window, "upper_arm_right", 0.0)
    assert [m.code for m in window.score.for_part("upper_arm_right")] == [2]
    qtbot.waitUntil(lambda: bool(window.edit_latencies), timeout=3000)
    after = pixels(window)
    changed = np.abs(after - before).sum(axis=2) > 30
    assert changed.sum() > 200  # the right arm rose: many pixels of the dancer changed
    assert "ms" in window.latency_label.text()


def test_the_title_marks_a_modified_score(qtbot, window):
    assert "[*]" in window.windowTitle()
    click_staff(qtbot, window, "head", 0.0)
    assert window.isWindowModified()
    window.undo_stack.undo()
    assert not window.isWindowModified()


def test_space_plays_and_the_cursor_advances(qtbot, window):
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow)
    window.editor.view.setFocus()
    qtbot.keyClick(window.editor.view, Qt.Key.Key_Space)
    assert window.transport.playing
    qtbot.wait(350)
    qtbot.keyClick(window.editor.view, Qt.Key.Key_Space)
    assert not window.transport.playing
    beat = window.editor.view.cursor_beat
    assert 0.3 < beat < 2.0  # 120 bpm: two beats a second
    assert window.viewport.frame == window.frame_of(window.transport.beat)


def test_dragging_the_staff_cursor_scrubs_the_dancer(qtbot, window):
    from daskel_app.ui.staff import layout as L

    view = window.editor.view
    frame = window.viewport.frame
    x = L.staff_left() - 20
    start = view.mapFromScene(x, L.y_of(0.2))
    end = view.mapFromScene(x, L.y_of(3.0))
    qtbot.mousePress(view.viewport(), Qt.MouseButton.LeftButton, pos=start)
    qtbot.mouseMove(view.viewport(), QPoint(start.x(), (start.y() + end.y()) // 2))
    qtbot.mouseMove(view.viewport(), end)
    qtbot.mouseRelease(view.viewport(), Qt.MouseButton.LeftButton, pos=end)
    assert window.viewport.frame != frame
    assert abs(window.transport.beat - 3.0) < 0.1
    assert window.viewport.frame == window.frame_of(window.transport.beat)


def test_the_timeline_slider_scrubs_the_staff_and_the_dancer(window):
    window.transport.slider.setValue(250)  # beat 2.5
    assert window.viewport.frame == window.frame_of(2.5)
    assert abs(window.editor.view.cursor_beat - 2.5) < 1e-9
    assert window.transport.position_label.text() == "1:3.50"


def test_saving_and_reopening_gives_the_edited_score(qtbot, window, tmp_path):
    from daskel_app.notation.formats import load_score

    click_staff(qtbot, window, "head", 1.0)
    assert window.isWindowModified()
    out = tmp_path / "edited.daskel.json"
    assert window.save_to(out)
    assert not window.isWindowModified()
    assert load_score(out) == window.score
    edited = window.score
    assert window.open_path(out, ask=False)
    assert window.score == edited and window.score is not edited


def test_a_bad_file_leaves_the_document_open_with_an_error(window, tmp_path):
    bad = tmp_path / "bad.daskel.json"
    bad.write_text('{"format": "daskel-score", "version": 1, "tempo_bpm": "fast"}')
    score = window.score
    assert not window.open_path(bad, ask=False)
    assert window.score is score
    assert window.errors and str(bad) in window.errors[0]
    assert "cha-cha.daskel.json" in window.windowTitle()
    # and the details went to the log in the user's data directory
    from daskel_app.ui.app import log_path

    assert str(bad) in log_path().read_text(encoding="utf-8")


def test_an_error_with_details_is_shown_and_the_document_stays(window):
    # the box with details runs its own event loop (exec): the checks answer
    # it, so a check that meets one fails on its assertions and does not hang
    score = window.score
    window._error("Cannot open the file", "what went wrong", details="where it went wrong")
    assert window.errors == ["what went wrong"]
    assert window.score is score
    assert window.statusBar().currentMessage() == "what went wrong"


def test_closing_a_modified_score_asks_to_save(qtbot, window, monkeypatch):
    click_staff(qtbot, window, "head", 2.0)
    answers = [QMessageBox.StandardButton.Cancel, QMessageBox.StandardButton.Discard]
    asked = []

    def warning(*args):
        asked.append(args)
        return answers[len(asked) - 1]

    monkeypatch.setattr(QMessageBox, "warning", staticmethod(warning))
    assert not window.close()
    assert window.isVisible()
    assert window.close()
    assert len(asked) == 2


def test_a_motion_opens_with_its_notation_and_the_comparison(qtbot, window, tmp_path):
    from daskel_app import api

    bvh = tmp_path / "capture.bvh"
    api.save_motion(api.score_to_motion(window.score), bvh)
    viewport, staff = window.viewport.size(), window.editor.height()
    with qtbot.waitSignal(window.documentReady, timeout=30000):
        assert window.open_path(bvh, ask=False)
    assert window.capture is not None and len(window.score) > 0
    assert window.isWindowModified()
    assert window.compare_dock.isVisible()
    t = window.timeline
    assert t.unit == "m" and len(t.beats) > 4 and np.isfinite(t.values).any()
    assert window.compare_panel.showing_timeline and t.isVisible()
    # the comparison dock took its height from the staff: the dancer's dock reaches
    # the window's bottom, and the 3-D view kept its size
    assert window.viewport.size() == viewport and window.editor.height() < staff
    dock = window.viewport_dock.geometry()
    assert dock.bottom() >= window.compare_dock.geometry().bottom()
    assert window.compare_dock.geometry().right() < dock.left()


def test_a_kinect_capture_opens_with_its_notation_its_ghost_and_the_comparison(qtbot, window):
    # joint positions only, in the Kinect's own joint order (a parent after its child)
    kinect = ROOT.parent / "shared" / "data" / "labanotation-suite" / "kinect"
    path = kinect / "Ges01_wavehand.csv"
    with qtbot.waitSignal(window.documentReady, timeout=30000):
        assert window.open_path(path, ask=False)
    assert not window.errors, window.errors
    assert window.capture is not None and len(window.score) > 0
    assert "SpineShoulder" in window.capture.joint_names
    # the waving arm is notated: Skel2Laban's own reading of the file
    assert window.score.for_part("upper_arm_right") or window.score.for_part("lower_arm_right")
    # the ghost is the capture's 25 joints, on the synthesis' frames
    ghost = window.viewport._ghost
    assert ghost is not None and ghost.positions.shape[1] == 25
    assert ghost.positions.shape[0] == window.viewport.frame_count
    # the comparison: the angle between the parts' directions, each within 0–180°
    t = window.timeline
    qtbot.waitUntil(lambda: t.unit == "°" and len(t.beats) > 4, timeout=10000)
    values = np.asarray(t.values)
    assert np.all(np.isfinite(values)) and np.all((values >= 0) & (values <= 180))
