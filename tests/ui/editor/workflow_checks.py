"""MainWindow workflow checks (export, recent files, drops, loop, metronome, speed,
the exception hook, the staff's width), run by test_workflow.py in a subprocess
on the xcb platform with private XDG folders (see harness.py and
editor_checks.py for why). Playback is driven by a fake clock
(`TransportBar.clock`) and `TransportBar.tick()`: no check waits on wall time.

Expected values are worked out by hand in the comments: frame counts from
the score's length (plus the one beat the dancer holds at the end) × seconds
per beat × fps + 1 (both ends are frames), picture sizes from the staff's
layout constants, measure:beat from beats_per_measure.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import bvhio
import numpy as np
import pytest
from PySide6.QtCore import QMimeData, QPoint, QPointF, Qt, QTimer, QUrl
from PySide6.QtGui import QDragEnterEvent, QDropEvent, QImage
from PySide6.QtWidgets import QApplication, QFileDialog, QMessageBox

from daskel_app.ui.app import prepare_application
from tests.ui.editor.harness import answer_dialogs

ROOT = Path(__file__).parents[3]
SCORES = ROOT / "scores"
CHA_CHA = SCORES / "cha-cha.daskel.json"  # 120 bpm, 4 beats a measure, 8 beats
WALTZ = SCORES / "waltz-box.daskel.json"  # 90 bpm, 3 beats a measure
SHARED_BVH = Path("/work/shared/data/bvh")
MOCAPBANK = SHARED_BVH / "mocapbank_zxy.bvh"  # 19 joints, its own names
CMU31 = SHARED_BVH / "cmu31_pfnn_hierarchy.bvh"  # the default dancer's names


@pytest.fixture(scope="session")
def qapp():
    return prepare_application()


@pytest.fixture
def errors(monkeypatch):
    """Error dialogs answered at once; their texts."""
    seen: list[str] = []
    answer_dialogs(monkeypatch, seen)
    return seen


def make_window(qtbot, path: Path | None = CHA_CHA):
    from daskel_app.ui.main_window import MainWindow

    w = MainWindow()
    w.show()
    qtbot.waitExposed(w)
    if path is not None:
        assert w.open_path(path, ask=False)
    return w


def close_window(qtbot, w) -> None:
    w._unsaved_new = False
    w.undo_stack.setClean()
    w.transport.pause()
    w.close()
    w.deleteLater()
    qtbot.wait(10)


@pytest.fixture
def window(qtbot, qapp, errors):
    w = make_window(qtbot)
    w.errors = errors
    yield w
    close_window(qtbot, w)


class FakeClock:
    """Seconds that move only when told to."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def play_with(window, clock: FakeClock) -> None:
    window.transport.clock = clock
    window.transport.play()
    assert window.transport.playing


def advance(window, clock: FakeClock, seconds: float) -> float:
    clock.now += seconds
    window.transport.tick()
    return window.transport.beat


def answer_modal(qtbot, kind, answer) -> list:
    """Poll for a modal dialog of `kind` and call `answer(dialog)` on it once; the
    list gets the dialog when it was answered."""
    answered: list = []

    def look() -> None:
        dialog = QApplication.activeModalWidget()
        if isinstance(dialog, kind) and not answered:
            answered.append(dialog)
            answer(dialog)
        elif not answered:
            QTimer.singleShot(20, look)

    QTimer.singleShot(0, look)
    return answered


def write_score(path: Path, movements: list[dict], tempo=120, per_measure=4) -> Path:
    path.write_text(
        json.dumps(
            {
                "format": "daskel-score",
                "version": 1,
                "title": path.stem,
                "tempo_bpm": tempo,
                "beats_per_measure": per_measure,
                "movements": movements,
            }
        ),
        encoding="utf-8",
    )
    return path


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def world(root, frame: int) -> dict[str, np.ndarray]:
    root.loadPose(frame)
    return {j.Name: np.array(list(j.PositionWorld)) for j, *_ in root.layout()}


# -- Export BVH ----------------------------------------------------------------------

# The right upper arm forward middle (code 9·1 + 2 = 11) over beats 0–2, at 120 bpm:
# 2 beats + 1 held beat = 1.5 s; at 24 fps 36 frames + the last = 37; beat 2 is frame 24.
ARM_FORWARD = [{"part": "upper_arm_right", "code": 11, "start": 0.0, "duration": 2.0}]


@pytest.mark.parametrize(
    "skeleton, names_from, arm, hips",
    [
        ("default", CMU31, ("RightArm", "RightForeArm"), ("LeftUpLeg", "RightUpLeg")),
        ("file", MOCAPBANK, ("RightShoulder", "RightElbow"), ("LeftHip", "RightHip")),
    ],
)
def test_export_bvh_writes_the_chosen_fps_and_skeleton(
    qtbot, qapp, errors, tmp_path, monkeypatch, skeleton, names_from, arm, hips
):
    from daskel_app.ui.main_window import ExportBvhDialog

    score = write_score(tmp_path / "arm-forward.daskel.json", ARM_FORWARD)
    w = make_window(qtbot, score)
    out = tmp_path / "out.bvh"
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (str(out), "BVH (*.bvh)"))
    )
    monkeypatch.setattr(
        QFileDialog,
        "getOpenFileName",
        staticmethod(lambda *a, **k: (str(MOCAPBANK), "BVH (*.bvh)")),
    )

    def fill(dialog):
        dialog.fps_box.setValue(24.0)
        dialog.skeleton_box.setCurrentIndex(dialog.skeleton_box.findData(skeleton))
        dialog.accept()

    answered = answer_modal(qtbot, ExportBvhDialog, fill)
    w.export_bvh_action.trigger()
    assert answered
    qtbot.waitUntil(lambda: "Exported" in w.statusBar().currentMessage(), timeout=30000)
    assert not errors

    container = bvhio.readAsBvh(str(out))
    assert container.FrameCount == 37
    assert container.FrameTime == pytest.approx(1 / 24)
    root = bvhio.readAsHierarchy(str(out))
    expected = [j.Name for j, *_ in bvhio.readAsHierarchy(str(names_from)).layout()]
    assert [j.Name for j, *_ in root.layout()] == expected
    # at beat 2 the right upper arm points forward: horizontal, square to the hips' line
    p = world(root, 24)
    up = np.array([0.0, 1.0, 0.0])
    forward = unit(np.cross(p[hips[0]] - p[hips[1]], up))  # +x left × +y up = +z forward
    angle = math.degrees(math.acos(np.clip(unit(p[arm[1]] - p[arm[0]]) @ forward, -1, 1)))
    assert angle < 15.0
    # and at beat 0 it still hangs (the starting position): far from forward
    p0 = world(root, 0)
    assert unit(p0[arm[1]] - p0[arm[0]]) @ up < -0.8
    close_window(qtbot, w)


def test_cancelling_an_export_stops_its_work_and_writes_nothing(
    qtbot, window, tmp_path, monkeypatch
):
    """The worker is held in the keyframes (on an event, no timing); Cancel is
    clicked; released, the export stops before its next stage."""
    import threading

    from PySide6.QtWidgets import QPushButton

    from daskel_app.engine.laban2skel import footsteps, solve
    from daskel_app.ui.main_window import ExportBvhDialog

    out = tmp_path / "out.bvh"
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (str(out), "BVH (*.bvh)"))
    )
    reached, go = threading.Event(), threading.Event()
    later: list[str] = []
    solve_keyframes = solve.solve_keyframes

    def held_keyframes(*args, **kwargs):
        reached.set()
        assert go.wait(20)
        return solve_keyframes(*args, **kwargs)

    def counted(name, fn):
        def wrapper(*args, **kwargs):
            later.append(name)
            return fn(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(solve, "solve_keyframes", held_keyframes)
    monkeypatch.setattr(footsteps, "plan_footsteps", counted("footsteps", footsteps.plan_footsteps))
    monkeypatch.setattr(solve, "animate", counted("posing", solve.animate))
    answered = answer_modal(qtbot, ExportBvhDialog, lambda dialog: dialog.accept())
    window.export_bvh_action.trigger()
    assert answered
    try:
        assert reached.wait(20)  # the export is under way in the worker, held
        dialog, job = window._export_progress, window._export
        qtbot.waitUntil(lambda: "keyframes" in dialog.labelText())  # the stage it is at
        dialog.show()
        qtbot.mouseClick(dialog.findChild(QPushButton), Qt.MouseButton.LeftButton)
    finally:
        go.set()
    qtbot.waitUntil(lambda: job.finished, timeout=20000)
    assert job.stopped_early  # the worker's function returned early
    assert later == []  # no footstep was planned, no frame posed
    assert not out.exists() and list(tmp_path.iterdir()) == []
    assert "cancelled" in window.statusBar().currentMessage()
    assert not dialog.isVisible() and window.errors == []


# -- Export the staff as a picture ------------------------------------------------------


def test_export_picture_draws_the_staff_to_a_png(window, tmp_path, monkeypatch):
    out = tmp_path / "staff.png"
    monkeypatch.setattr(
        QFileDialog, "getSaveFileName", staticmethod(lambda *a, **k: (str(out), "PNG (*.png)"))
    )
    window.export_picture_action.trigger()
    image = QImage(str(out))
    assert not image.isNull()
    # scene: 7 + 8 columns of 24 units, 40 left and 12 right margin = 412 units wide;
    # 8 beats of 48 units, 40 above, 126 below (start position, headers) = 550 high;
    # drawn at twice the scene width
    assert (image.width(), image.height()) == (824, 1100)
    gray = image.convertToFormat(QImage.Format.Format_Grayscale8)
    data = np.frombuffer(gray.constBits(), np.uint8, count=gray.bytesPerLine() * 1100)
    px = data.reshape(1100, gray.bytesPerLine())[:, :824]
    dark = px < 96
    assert 0.005 < dark.mean() < 0.5  # ink on white paper
    # the centre line (scene x 0 → pixel 2 · 208 = 416) runs from beat 0 (scene y 0 →
    # pixel 2 · 424 = 848) up to beat 8 (scene y −384 → pixel 80)
    centre = dark[100:840, 414:419].any(axis=1)
    assert centre.mean() > 0.95
    assert not dark[100:840, 812:].any()  # the right margin is blank
    assert str(out) in window.statusBar().currentMessage()


# -- Recent files -------------------------------------------------------------------------


def recent_menu_paths(w) -> list[str]:
    return [a.toolTip() for a in w.recent_menu.actions()]


def test_recent_files_are_newest_first_deduplicated_capped_and_kept(qtbot, qapp, errors, tmp_path):
    from daskel_app.ui.main_window import MAX_RECENT

    copies = []
    for i in range(MAX_RECENT + 2):
        copies.append(tmp_path / f"dance-{i}.daskel.json")
        shutil.copy(CHA_CHA, copies[-1])
    w = make_window(qtbot, None)
    for path in copies[:3]:
        assert w.open_path(path, ask=False)
    assert w.open_path(copies[0], ask=False)  # again: moves to the top, once
    names = [str(p.resolve()) for p in copies]
    # the recent files are written at a turn after each document's first paint
    qtbot.waitUntil(lambda: recent_menu_paths(w)[:3] == [names[0], names[2], names[1]])
    for path in copies[3:]:
        assert w.open_path(path, ask=False)
    qtbot.waitUntil(lambda: recent_menu_paths(w)[:1] == [names[-1]])
    listed = recent_menu_paths(w)
    assert len(listed) == MAX_RECENT
    assert listed[0] == names[-1] and listed[1] == names[-2]
    assert names[1] not in listed and names[2] not in listed  # the oldest fell off
    assert len(set(listed)) == len(listed)
    close_window(qtbot, w)  # saves the settings
    # a restart: another process reads the same private settings
    code = (
        "import json; from daskel_app.ui.app import prepare_application;"
        "app = prepare_application(); from daskel_app.ui.main_window import MainWindow;"
        "w = MainWindow(); print(json.dumps([a.toolTip() for a in w.recent_menu.actions()]))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code],
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout.strip().splitlines()[-1]) == listed


def test_a_missing_recent_file_gives_an_error_and_leaves_the_list(window, qtbot, tmp_path):
    gone = tmp_path / "gone.daskel.json"
    shutil.copy(CHA_CHA, gone)
    assert window.open_path(gone, ask=False)
    assert window.open_path(CHA_CHA, ask=False)
    gone.unlink()
    name = str(gone.resolve())
    # the recent files are written at a turn after the document's first paint
    qtbot.waitUntil(lambda: window.recent_files()[:2] == [str(CHA_CHA.resolve()), name])
    action = next(a for a in window.recent_menu.actions() if a.toolTip() == name)
    score = window.score
    action.trigger()
    qtbot.waitUntil(lambda: bool(window.errors))
    assert name in window.errors[0] and "no longer exists" in window.errors[0]
    assert name not in window.recent_files()
    assert name not in recent_menu_paths(window)
    assert window.score is score and "cha-cha" in window.windowTitle()


# -- Drag and drop ---------------------------------------------------------------------------


def drop(window, path: Path) -> tuple[bool, bool]:
    """Drag `path` onto the window and drop it: (enter accepted, drop accepted)."""
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(path))])
    left, none = Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier
    enter = QDragEnterEvent(QPoint(200, 200), Qt.DropAction.CopyAction, mime, left, none)
    QApplication.sendEvent(window, enter)
    event = QDropEvent(QPointF(200, 200), Qt.DropAction.CopyAction, mime, left, none)
    QApplication.sendEvent(window, event)
    return enter.isAccepted(), event.isAccepted()


def test_a_dropped_score_opens(window, qtbot):
    assert drop(window, WALTZ) == (True, True)
    qtbot.waitUntil(lambda: window.path == WALTZ)
    assert "waltz-box.daskel.json" in window.windowTitle()
    assert window.score.beats_per_measure == 3 and len(window.editor.score) == len(window.score)
    assert not window.errors


def test_a_bad_dropped_file_keeps_the_document_and_shows_the_error(window, qtbot, tmp_path):
    bad = tmp_path / "bad.daskel.json"
    bad.write_text('{"format": "daskel-score", "version": 1, "movements": [{"part": "tail"}]}')
    score = window.score
    drop(window, bad)
    qtbot.waitUntil(lambda: bool(window.errors))
    assert str(bad) in window.errors[0]
    assert window.score is score and window.path == CHA_CHA
    assert "cha-cha.daskel.json" in window.windowTitle()


# -- Transport: loop, metronome, speed, measure:beat --------------------------------------------


def click_symbol(qtbot, window, part: str, start: float, duration: float, shift=False):
    from daskel_app.ui.staff import layout as L

    view = window.editor.view
    rect = L.symbol_rect_at(part, start, duration)
    view.ensureVisible(rect)
    pos = view.mapFromScene(rect.center())
    mods = Qt.KeyboardModifier.ShiftModifier if shift else Qt.KeyboardModifier.NoModifier
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, mods, pos)


def test_looping_a_selection_wraps_playback_inside_it(window, qtbot):
    # cha-cha: support R 1.0–2.0 and support L 2.0–2.5: the selection spans beats 1–2.5
    click_symbol(qtbot, window, "support_right", 1.0, 1.0)
    click_symbol(qtbot, window, "support_left", 2.0, 0.5, shift=True)
    assert len(window.editor.view.selected_movements()) == 2
    assert not window.modified  # selecting is no edit
    window.transport.loop_action.setChecked(True)
    window.seek(0.0)
    clock = FakeClock()
    play_with(window, clock)
    assert window.transport.beat == 1.0  # playback starts at the loop's start
    beats = [advance(window, clock, 0.0625) for _ in range(64)]  # 4 s: 8 beats at 120 bpm
    assert min(beats) >= 1.0 and max(beats) < 2.5
    assert max(beats) == pytest.approx(2.375)  # 1/8-beat steps: the last before the wrap
    wraps = sum(b < a for a, b in zip(beats, beats[1:], strict=False))
    assert wraps == 5  # 1 + 8 beats passes the loop's end 2.5 five times (1.5-beat loop)
    assert beats[-1] == pytest.approx(1.0 + 8.0 % 1.5)  # 1.5
    assert window.editor.view.cursor_beat == pytest.approx(beats[-1])
    assert window.viewport.frame == window.frame_of(beats[-1])


def test_the_metronome_clicks_once_a_beat_only_when_on(window, qtbot, monkeypatch):
    bells: list[int] = []
    monkeypatch.setattr(QApplication, "beep", staticmethod(lambda: bells.append(1)))
    clicks: list[int] = []
    window.transport.beatClicked.connect(clicks.append)
    clock = FakeClock()
    window.transport.metronome_action.setChecked(True)
    window.seek(0.0)
    play_with(window, clock)
    for _ in range(24):
        advance(window, clock, 0.125)  # 3 s at 120 bpm: to beat 6, in quarter beats
    assert window.transport.beat == 6.0
    assert clicks == [0, 1, 2, 3, 4, 5, 6] and len(bells) == 7
    window.transport.pause()
    # from the middle of a beat, the first click is on the next whole beat
    clicks.clear()
    window.seek(1.5)
    play_with(window, clock)
    for _ in range(11):
        advance(window, clock, 0.125)  # to beat 1.5 + 11 · 0.25 = 4.25
    assert clicks == [2, 3, 4]
    window.transport.pause()
    # switched off: no click at all
    clicks.clear()
    bells.clear()
    window.transport.metronome_action.setChecked(False)
    window.seek(0.0)
    play_with(window, clock)
    for _ in range(24):
        advance(window, clock, 0.125)
    assert window.transport.beat == 6.0
    assert clicks == [] and bells == []


def test_at_double_speed_the_beat_advances_twice_as_fast(window):
    clock = FakeClock()
    window.seek(0.0)
    play_with(window, clock)
    assert advance(window, clock, 0.5) == pytest.approx(1.0)  # 120 bpm: 2 beats a second
    window.transport.set_speed(2.0)
    assert window.transport.speed_box.currentText() == "2×"
    assert advance(window, clock, 0.5) == pytest.approx(3.0)  # now 4 beats a second
    window.transport.set_speed(0.5)
    assert advance(window, clock, 0.5) == pytest.approx(3.5)
    assert window.viewport.frame == window.frame_of(3.5)


def test_the_display_shows_measure_and_beat(qtbot, qapp, errors):
    w = make_window(qtbot, WALTZ)  # 3 beats a measure, 90 bpm
    label = w.transport.position_label
    for beat, text in [(0.0, "1:1.00"), (2.0, "1:3.00"), (3.0, "2:1.00"), (4.5, "2:2.50")]:
        w.seek(beat)
        assert label.text() == text
    w.seek(0.0)
    clock = FakeClock()
    play_with(w, clock)
    advance(w, clock, 2.5)  # 90 bpm: 3.75 beats = measure 2, beat 1.75
    assert label.text() == "2:1.75"
    close_window(qtbot, w)


# -- An unexpected exception ---------------------------------------------------------------------


def test_an_exception_in_a_slot_autosaves_logs_reports_and_keeps_the_document(
    qtbot, qapp, tmp_path, monkeypatch
):
    from daskel_app.notation.formats import load_score
    from daskel_app.notation.score import Movement
    from daskel_app.ui.app import install_exception_hook, log_path
    from daskel_app.ui.commands import push_edit

    monkeypatch.setattr(sys, "excepthook", sys.excepthook)  # put back afterwards
    doc = tmp_path / "cha-cha.daskel.json"
    shutil.copy(CHA_CHA, doc)
    w = make_window(qtbot, doc)
    install_exception_hook(lambda: w)  # as run_editor does
    w.autosave.wrap_exception_hook()
    push_edit(w.undo_stack, w.score, [], [Movement("head", 2, 0.0, 2.0)], "Add")
    score = w.score
    seen: dict = {}

    def ok(box):
        seen["recovered"] = load_score(w.autosave.recovery_file())
        seen["log"] = log_path().read_text(encoding="utf-8")
        seen["text"], seen["details"] = box.text(), box.detailedText()
        box.accept()

    answered = answer_modal(qtbot, QMessageBox, ok)

    def boom():
        raise RuntimeError("boom in a slot")

    QTimer.singleShot(0, boom)
    qtbot.waitUntil(lambda: bool(answered) and "text" in seen, timeout=5000)
    assert seen["recovered"] == score  # the edits were saved before the dialog
    assert "RuntimeError: boom in a slot" in seen["log"] and "Traceback" in seen["log"]
    assert "boom in a slot" in seen["text"] and str(log_path()) in seen["text"]
    assert "Traceback" in seen["details"]
    qtbot.waitUntil(lambda: QApplication.activeModalWidget() is None)
    assert w.isVisible() and w.score is score and w.modified
    assert "cha-cha.daskel.json" in w.windowTitle()
    w.undo_stack.undo()  # and it still works
    assert len(w.score) == 10
    close_window(qtbot, w)


# -- The staff gets the width its columns need ---------------------------------------------


def visible_scene_x(view) -> tuple[float, float]:
    r = view.mapToScene(view.viewport().rect()).boundingRect()
    return r.left(), r.right()


@pytest.mark.parametrize("name", ["cha-cha", "turning-sequence", "port-de-bras", "two-step-walk"])
def test_every_staff_column_is_visible_and_the_viewport_takes_the_rest(qtbot, qapp, errors, name):
    from daskel_app.ui.staff import layout as L

    w = make_window(qtbot, SCORES / f"{name}.daskel.json")
    left = L.staff_left() - L.MARGIN
    right = L.staff_right() + L.RIGHT_MARGIN
    widths = {}
    view = w.editor.view

    def fitted() -> bool:
        a, b = visible_scene_x(view)
        bar = view.horizontalScrollBar()
        all_shown = bar.maximum() == bar.minimum() and a <= left and b >= right
        return all_shown and b - a < (right - left) + 40  # not much blank paper beside

    for size in [(1280, 800), (1920, 1080), (1280, 800)]:
        w.resize(*size)
        qtbot.waitUntil(lambda s=size: w.width() == s[0])
        qtbot.waitUntil(fitted)
        widths[size] = (w.editor.width(), w.viewport_dock.width())
    (e1, d1), (e2, d2) = widths[(1280, 800)], widths[(1920, 1080)]
    assert e1 == e2  # the staff keeps its width
    assert d2 - d1 >= 600  # the viewport takes the other 640 pixels
    close_window(qtbot, w)
