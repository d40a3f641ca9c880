"""MainWindow checks of the live re-solve in a worker (live.py) and of
cancelling a motion's opening, run by test_editor_async.py in a subprocess on
the xcb platform (see editor_checks.py for why). No timing: the order of
events is forced with events the worker waits on.
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QPushButton

from daskel_app.ui.app import prepare_application
from tests.ui.editor.harness import answer_dialogs

ROOT = Path(__file__).parents[3]
CHA_CHA = ROOT / "scores" / "cha-cha.daskel.json"
WALK = ROOT / "scores" / "two-step-walk.daskel.json"


@pytest.fixture(scope="session")
def qapp():
    """pytest-qt's qapp, made after the OpenGL defaults are set."""
    return prepare_application()


def _window(qtbot, monkeypatch, **switches):
    from daskel_app.ui.main_window import MainWindow

    errors: list[str] = []
    answer_dialogs(monkeypatch, errors)
    for name, value in switches.items():
        monkeypatch.setattr(MainWindow, name, value)
    w = MainWindow()
    w.errors = errors
    w.show()
    qtbot.waitExposed(w)
    return w


@pytest.fixture
def window(qtbot, qapp, monkeypatch):
    """A window whose every solve runs in the worker, the cha-cha open."""
    w = _window(qtbot, monkeypatch, inline_solve_movements=-1, inline_solve_seconds=-1.0)
    assert w.open_path(CHA_CHA, ask=False)
    settle(qtbot, w)
    yield w
    close(qtbot, w)


def close(qtbot, w) -> None:
    w._unsaved_new = False
    w.undo_stack.setClean()
    w.close()
    w.deleteLater()
    qtbot.wait(10)


def settle(qtbot, w) -> None:
    """Until the worker is idle and the window shows the solve of the last edit."""
    qtbot.waitUntil(
        lambda: not w.live.busy and w.shown is not None and w.shown.revision == w.live.revision,
        timeout=30000,
    )


def full_solve(score):
    """The motion and figure a fresh session gives on a copy of `score`."""
    from daskel_app.engine.session import LiveSession
    from daskel_app.ui.viewport.figure import motion_figure

    session = LiveSession(score.copy())
    return session, motion_figure(session.motion)


def assert_shows_the_full_solve(w) -> None:
    session, figure = full_solve(w.score)
    motion = w.session.motion
    assert motion.rotations.shape == session.motion.rotations.shape
    # q and −q are one rotation; the session's cached centre-of-mass blocks agree
    # with a fresh solve to the solver's tolerance (tests/engine/test_session.py)
    dot = np.abs(np.sum(motion.rotations * session.motion.rotations, axis=-1))
    assert np.all(dot > 1 - 1e-9)
    np.testing.assert_allclose(motion.root_positions, session.motion.root_positions, atol=1e-6)
    shown = w.viewport._figure  # what the viewport draws
    assert shown.joint_names == figure.joint_names
    np.testing.assert_allclose(shown.positions, figure.positions, atol=1e-6)
    assert len(w.viewport._footsteps) == len(session.plan.steps)


def rapid_edits(w) -> int:
    """Twelve edits in one go (no event processed between them): codes, a move
    that makes the score longer, an add, a delete, an undo and a redo."""
    from daskel_app.notation.score import Movement
    from daskel_app.ui.commands import push_edit

    stack, score = w.undo_stack, w.score
    count = 0
    for code in (18, 11, 15, 13):
        old = score.for_part("support_left")[0]
        push_edit(stack, score, [old], [Movement(old.part, code, old.start, old.duration)], "e")
        count += 1
    for code in (2, 8, 20):
        column = score.for_part("upper_arm_right")
        old = column[0] if column else None
        new = Movement("upper_arm_right", code, 0.0, 2.0)
        push_edit(stack, score, [old] if old else [], [new], "e")
        count += 1
    last = score.for_part("support_right")[-1]
    moved = Movement(last.part, last.code, last.start + 3.0, last.duration)
    push_edit(stack, score, [last], [moved], "longer")
    push_edit(stack, score, [], [Movement("head", 2, 1.0, 1.0)], "add")
    push_edit(stack, score, [score.for_part("head")[0]], [], "delete")
    stack.undo()
    stack.redo()
    return count + 5


def test_rapid_edits_end_showing_a_full_solve_of_the_last_score(qtbot, window):
    before = window.live.jobs
    length = window.score.length_beats
    edits = rapid_edits(window)
    assert window.live.busy  # handed to the worker: nothing solved on the GUI thread
    assert window.live.revision == edits
    settle(qtbot, window)
    # the first edit's job, then one job for the eleven edits made while it ran
    assert window.live.jobs - before == 2
    assert window.score.length_beats > length
    assert window.viewport.frame_count == window.session.motion.frame_count
    assert_shows_the_full_solve(window)
    assert window.errors == []


def test_a_changed_step_moves_the_later_frames_along_in_the_figure(qtbot, window):
    from daskel_app.notation.score import Movement
    from daskel_app.ui.commands import push_edit

    for code in (12, 15):  # a step forward, then one to the right-backward
        old = window.score.for_part("support_left")[0]
        assert old.code != code
        new = Movement(old.part, code, old.start, old.duration)
        push_edit(window.undo_stack, window.score, [old], [new], "e")
        settle(qtbot, window)
        report = window.session.report
        assert not report.full and report.translated_frames > 0  # the later steps shift
        assert_shows_the_full_solve(window)


def hold_solves(monkeypatch) -> tuple[threading.Event, threading.Event]:
    """Make the worker's solves wait: `entered` is set when one starts, and it
    goes on once `gate` is set."""
    from daskel_app.ui import live

    gate, entered = threading.Event(), threading.Event()
    solve = live.LiveState.solve

    def held_solve(state, snapshot, revision):
        entered.set()
        assert gate.wait(20)
        return solve(state, snapshot, revision)

    monkeypatch.setattr(live.LiveState, "solve", held_solve)
    return gate, entered


def test_results_are_shown_in_order_and_a_stale_one_never(qtbot, window, monkeypatch):
    from daskel_app.ui import live

    gate, entered = hold_solves(monkeypatch)
    shown: list[int] = []
    window.motionUpdated.connect(lambda: shown.append(window.shown.revision))
    rapid_edits(window)
    assert entered.wait(20)  # the first edit's solve is under way, held
    qtbot.wait(50)
    assert shown == []  # nothing shown while it is held
    gate.set()
    settle(qtbot, window)
    assert shown == sorted(set(shown)) and shown[-1] == window.live.revision
    assert_shows_the_full_solve(window)
    # an older result handed over now is dropped
    newest = window.shown
    older = live.LiveResult(
        newest.revision - 1, newest.motion, [], newest.report, newest.figure, None, 0.0
    )
    window.live._show(window.live._state, older)
    assert window.shown is newest and shown[-1] == newest.revision


def test_a_solve_of_a_closed_document_never_reaches_the_next(qtbot, window, monkeypatch):
    from daskel_app.notation.score import Movement
    from daskel_app.ui.commands import push_edit

    gate, entered = hold_solves(monkeypatch)
    old = window.score.for_part("support_left")[0]
    push_edit(window.undo_stack, window.score, [old], [Movement(old.part, 18, 0.0, 1.0)], "e")
    assert entered.wait(20)
    old_live = window.live
    window.undo_stack.setClean()
    assert window.open_path(WALK, ask=False)  # while the cha-cha's solve is held
    settle(qtbot, window)
    walk_result = window.shown
    gate.set()
    qtbot.waitUntil(lambda: old_live._job is None, timeout=20000)
    qtbot.wait(50)
    assert window.shown is walk_result
    assert_shows_the_full_solve(window)  # the walk's dancer, not the cha-cha's


def test_a_long_score_is_solved_off_the_gui_thread(qtbot, qapp, monkeypatch, tmp_path):
    from benchmarks.scores import busy_score
    from daskel_app.notation.formats import save_score
    from daskel_app.notation.score import Movement
    from daskel_app.ui.commands import push_edit

    path = tmp_path / "long.daskel.json"
    save_score(busy_score(0.5), path)  # 30 seconds, every column busy
    from daskel_app.ui import live

    w = _window(qtbot, monkeypatch)  # the default switches
    gate = threading.Event()
    build_session = live.build_session

    def held_build(*args, **kwargs):  # the opening solve waits in the worker
        assert gate.wait(20)
        return build_session(*args, **kwargs)

    monkeypatch.setattr(live, "build_session", held_build)
    try:
        assert w.open_path(path, ask=False)
        assert w.shown is None and w.live.busy  # the opening solve is in the worker
        assert w.latency_label.text() == "Solving the dance…"
        # no motion until the worker's solve comes: the old dancer goes at the next
        # event-loop pass (its 3-D frame is not drawn with the new staff's first),
        # the pass in which the solve starts
        assert w.viewport.frame_count > 0  # the empty score's, still
        qtbot.waitUntil(lambda: w.viewport.frame_count == 0)
        assert w.shown is None and w.live.busy
        gate.set()
        settle(qtbot, w)
        old = w.score.for_part("upper_arm_left")[3]
        push_edit(w.undo_stack, w.score, [old], [Movement(old.part, 4, old.start, 1.0)], "e")
        assert w.live.busy and w.shown.revision == 0  # the edit is in the worker too
        settle(qtbot, w)
        assert_shows_the_full_solve(w)
    finally:
        gate.set()
        close(qtbot, w)


def framebuffer(w) -> np.ndarray:
    image = w.viewport.grabFramebuffer()
    image = image.convertToFormat(image.Format.Format_RGB888)
    width, height = image.width(), image.height()
    data = np.frombuffer(image.constBits(), np.uint8, count=image.bytesPerLine() * height)
    rows = data.reshape(height, image.bytesPerLine())[:, : width * 3]
    return rows.reshape(height, width, 3).astype(int)  # a copy: the image goes


def coloured(image: np.ndarray) -> int:
    """How many pixels are strongly coloured: the dancer's sides and her footsteps
    (orange, blue), beside the floor's greys (and its two thin axis lines)."""
    return int((np.ptp(image, axis=2) > 80).sum())


def test_until_a_long_score_is_solved_the_viewport_shows_no_dancer_not_the_last_pose(
    qtbot, window, monkeypatch, tmp_path
):
    from benchmarks.scores import busy_score
    from daskel_app.notation.formats import save_score
    from daskel_app.ui import live

    path = tmp_path / "long.daskel.json"
    save_score(busy_score(0.5), path)
    window.seek(5.0)  # the cha-cha's dancer mid-dance, her footsteps on the floor
    viewport = window.viewport
    renderer = viewport.renderer
    frames: list[float] = []
    viewport.frameRendered.connect(frames.append)
    qtbot.waitUntil(lambda: bool(frames))
    assert renderer._figures["dancer"]["bones"].count > 0 and renderer._step_instances.count > 0
    before = framebuffer(window)
    gate = threading.Event()
    build_session = live.build_session

    def held_build(*args, **kwargs):  # the opening solve waits in the worker
        assert gate.wait(20)
        return build_session(*args, **kwargs)

    monkeypatch.setattr(live, "build_session", held_build)
    try:
        window.undo_stack.setClean()
        assert window.open_path(path, ask=False)
        qtbot.waitUntil(lambda: viewport.waiting is not None)
        assert viewport.waiting == "Solving the dance…" and viewport.waiting_label.isVisible()
        assert window.shown is None and viewport.frame_count == 0
        drawn = len(frames)
        viewport.update()
        qtbot.waitUntil(lambda: len(frames) > drawn)
        for figure in ("dancer", "ghost"):  # nothing of the cha-cha's last pose is drawn
            assert all(part.count == 0 for part in renderer._figures[figure].values())
        assert renderer._step_instances.count == 0
        # in the picture: the floor's greys, and of the colours only its axis lines
        shown = framebuffer(window)
        assert coloured(before) > 4000  # the cha-cha's dancer and footsteps
        assert coloured(shown) < coloured(before) / 4
        axes = 3 * (shown.shape[0] + shown.shape[1])  # two lines, a few pixels wide at most
        assert coloured(shown) < axes
        gate.set()
        settle(qtbot, window)
        assert viewport.waiting is None and not viewport.waiting_label.isVisible()
        assert viewport.frame_count == window.session.motion.frame_count
        assert_shows_the_full_solve(window)
    finally:
        gate.set()


def test_a_short_score_is_solved_at_once(qtbot, qapp, monkeypatch):
    w = _window(qtbot, monkeypatch)
    try:
        assert w.open_path(CHA_CHA, ask=False)
        assert w.shown is not None and not w.live.busy
        assert w.viewport.frame_count == w.session.motion.frame_count > 0
    finally:
        close(qtbot, w)


def test_cancelling_a_motion_open_stops_the_work_and_keeps_the_document(
    qtbot, window, monkeypatch, tmp_path
):
    from daskel_app import api
    from daskel_app.engine.skel2laban import notate
    from daskel_app.ui import live

    bvh = tmp_path / "capture.bvh"
    api.save_motion(api.score_to_motion(window.score), bvh)
    reached, go = threading.Event(), threading.Event()
    keyframes_of = notate.keyframes_of
    after: list[str] = []

    def held_keyframes(*args, **kwargs):
        reached.set()
        assert go.wait(20)
        return keyframes_of(*args, **kwargs)

    def counted(name, fn):
        def wrapper(*args, **kwargs):
            after.append(name)
            return fn(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(notate, "keyframes_of", held_keyframes)
    monkeypatch.setattr(notate, "_notate_gestures", counted("gestures", notate._notate_gestures))
    monkeypatch.setattr(live, "solve_prepared", counted("solve", live.solve_prepared))
    score, copy, title = window.score, window.score.copy(), window.windowTitle()
    opened: list[bool] = []
    window.documentReady.connect(lambda: opened.append(True))

    assert window.open_path(bvh, ask=False)
    assert reached.wait(20)  # Skel2Laban is under way in the worker, held
    dialog = window._motion_progress
    # the dialog shows the real stage: the capture was read, the notation started
    qtbot.waitUntil(lambda: "Notating" in dialog.labelText() and dialog.value() >= 25)
    dialog.show()
    cancel = dialog.findChild(QPushButton)
    qtbot.mouseClick(cancel, qtbot_left())
    go.set()
    job = window._motion_job
    qtbot.waitUntil(lambda: job.finished, timeout=20000)
    assert job.stopped_early  # the worker's function returned early
    assert after == []  # no gesture was notated, nothing was solved
    assert not dialog.isVisible()
    qtbot.wait(50)
    assert opened == [] and window.errors == []
    assert window.score is score and window.score == copy
    assert window.capture is None and window.windowTitle() == title
    assert not window.isWindowModified()


def qtbot_left():
    from PySide6.QtCore import Qt

    return Qt.MouseButton.LeftButton


def test_a_long_score_file_is_read_in_a_worker_while_the_document_stays(
    qtbot, window, monkeypatch, tmp_path
):
    from benchmarks.scores import busy_score
    from daskel_app.notation import formats
    from daskel_app.notation.formats import save_score
    from daskel_app.ui.main_window import LARGE_SCORE_BYTES

    path = tmp_path / "long.daskel.json"
    save_score(busy_score(1.0), path)
    assert path.stat().st_size > LARGE_SCORE_BYTES
    reached, go = threading.Event(), threading.Event()
    load_score = formats.load_score

    def held_load(*args, **kwargs):
        reached.set()
        assert go.wait(20)
        return load_score(*args, **kwargs)

    monkeypatch.setattr(formats, "load_score", held_load)
    score, title = window.score, window.windowTitle()
    opened: list[bool] = []
    window.documentReady.connect(lambda: opened.append(True))
    assert window.open_path(path, ask=False)  # started
    assert reached.wait(20)  # the file is read in the worker, held there
    qtbot.wait(50)
    assert window.score is score and window.windowTitle() == title and opened == []
    go.set()
    qtbot.waitUntil(lambda: bool(opened), timeout=20000)
    assert window.path == path and window.score == load_score(path) and not window.modified
    assert "long.daskel.json" in window.windowTitle()
    staff = window.editor.view.staff
    qtbot.waitUntil(lambda: staff.filled, timeout=20000)  # its items, a slice at a time
    assert len(staff.symbol_items()) == len(window.score)
    settle(qtbot, window)
    assert_shows_the_full_solve(window)


def test_a_bad_long_score_file_gets_the_error_and_the_document_stays(qtbot, window, tmp_path):
    from daskel_app.ui.main_window import LARGE_SCORE_BYTES

    path = tmp_path / "broken.daskel.json"
    path.write_text('{"movements": [' + '{"part": "head", "code": 11},' * 4000)
    assert path.stat().st_size > LARGE_SCORE_BYTES
    score = window.score
    assert window.open_path(path, ask=False)
    qtbot.waitUntil(lambda: bool(window.errors), timeout=20000)
    assert "broken.daskel.json" in window.errors[0]
    assert window.score is score and window.path == CHA_CHA


def test_a_closed_long_document_is_freed_by_reference_counting(qtbot, qapp, monkeypatch, tmp_path):
    import gc
    import weakref

    from benchmarks.scores import busy_score
    from daskel_app.notation.formats import save_score

    path = tmp_path / "long.daskel.json"
    save_score(busy_score(0.5), path)
    w = _window(qtbot, monkeypatch)
    try:
        assert w.open_path(path, ask=False)
        settle(qtbot, w)
        state = w.live._state
        gone = [weakref.ref(o) for o in (w.score, state.mirror, state.session, state)]
        del state
        gc.disable()  # the window never collects garbage: refcounting alone must free it
        try:
            w.new_document()
            settle(qtbot, w)
            qtbot.wait(50)  # the old staff is deleted later
            assert [ref() for ref in gone] == [None] * len(gone)
        finally:
            gc.enable()
    finally:
        close(qtbot, w)
