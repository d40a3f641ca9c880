"""MainWindow autosave and crash recovery checks, run by test_recovery.py in a
subprocess on the xcb platform (see editor_checks.py for why).

A crash is real here: this file, run as a script (`python recovery_checks.py
score:PATH untitled motion:PATH notated:PATH`), is an editor started as the user
starts it (`app.start_editor`), with one window per document named, an edit in
each (but a `notated:` capture, opened and not edited);
once every window has autosaved it prints AUTOSAVED and waits, and the check
kills it with SIGKILL. The checks then start the editor again in this process
(`start_editor`, as `daskel edit` does) and answer the recovery dialog from a
QTimer, as a user would click it.

Each check has its own data folder (XDG_DATA_HOME: the recovery folder is
QStandardPaths.AppDataLocation/recovery under it). The three-document crash is
made once (`crash`) and its recovery folder copied into each check's, file
times and the dead editor's lock files included. Pictures of the dialog go
to $DASKEL_RECOVERY_SHOTS when it is set.
"""

from __future__ import annotations

import json
import math
import os
import select
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

from daskel_app.notation.formats import load_score
from daskel_app.notation.score import Movement, Score
from daskel_app.ui.app import prepare_application

ROOT = Path(__file__).parents[3]
CHA_CHA = ROOT / "scores" / "cha-cha.daskel.json"
DEBOUNCE_S = 0.2


def edits_for(score: Score) -> list[Movement]:
    """What the crashing editor adds to each document: two movements after its end."""
    at = math.ceil(score.length_beats) + 1.0
    return [Movement("head", 2, at, 2.0), Movement("upper_arm_left", 20, at, 1.0)]


# -- the editor that crashes (this file run as a script) ---------------------------


def crashing_editor(specs: list[str]) -> None:
    from PySide6.QtCore import QSettings

    from daskel_app.ui.app import new_window, start_editor
    from daskel_app.ui.autosave import DEBOUNCE_KEY
    from daskel_app.ui.commands import push_edit

    app = prepare_application()
    QSettings().setValue(DEBOUNCE_KEY, DEBOUNCE_S)
    windows = []
    for i, spec in enumerate(specs):
        kind, _, path = spec.partition(":")
        w = start_editor(None, offer_recoveries=False) if i == 0 else new_window()
        if kind in ("score", "motion", "notated"):
            ready = []
            w.documentReady.connect(lambda ready=ready: ready.append(1))
            assert w.open_path(path, ask=False)
            deadline = time.monotonic() + 60
            while not ready and time.monotonic() < deadline:
                app.processEvents()
                time.sleep(0.01)
        if kind != "notated":  # a notated capture, not edited: its notation alone
            push_edit(w.undo_stack, w.score, [], edits_for(w.score), "Add")
        windows.append(w)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not all(
        w.autosave.recovery_file().exists() and not w.autosave.dirty for w in windows
    ):
        app.processEvents()
        time.sleep(0.01)
    report = {"pid": os.getpid(), "keys": [w.autosave.key for w in windows]}
    print("AUTOSAVED", json.dumps(report), flush=True)
    app.exec()  # until killed


def start_crashing_editor(data: Path, *specs: str) -> tuple[subprocess.Popen, dict]:
    """Run the crashing editor with XDG_DATA_HOME=`data` until it has autosaved."""
    env = dict(os.environ, XDG_DATA_HOME=str(data))
    log = open(data.parent / f"child-{time.monotonic_ns()}.log", "w")  # noqa: SIM115
    p = subprocess.Popen(
        [sys.executable, "-X", "faulthandler", __file__, *specs],  # a crash prints its stack
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=log,
        text=True,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        ready, _, _ = select.select([p.stdout], [], [], max(deadline - time.monotonic(), 0))
        line = p.stdout.readline() if ready else ""
        if line.startswith("AUTOSAVED"):
            return p, json.loads(line.split(" ", 1)[1])
        if not line and p.poll() is not None:
            break
    kill(p)
    log.close()
    raise AssertionError(
        f"the editor did not autosave (exit status {p.returncode}): "
        f"{Path(log.name).read_text()[-3000:]}"
    )


def kill(p: subprocess.Popen) -> None:
    if p.poll() is None:
        os.kill(p.pid, signal.SIGKILL)  # a crash: no close, no cleanup
    p.wait()


# -- fixtures -----------------------------------------------------------------------


@pytest.fixture(scope="session")
def qapp():
    return prepare_application()


@pytest.fixture(scope="module")
def documents(tmp_path_factory):
    """A score file and a motion capture, at paths that stay for the whole module."""
    from daskel_app import api

    folder = tmp_path_factory.mktemp("documents")
    doc = folder / "cha-cha.daskel.json"
    shutil.copy(CHA_CHA, doc)
    bvh = folder / "capture.bvh"
    api.save_motion(api.score_to_motion(load_score(CHA_CHA)), bvh)
    other = folder / "other.daskel.json"
    shutil.copy(CHA_CHA, other)
    return {"score": doc, "motion": bvh, "other": other}


@pytest.fixture(scope="module")
def expected(documents):
    """What each document holds after the crashing editor's edit, computed here."""
    from daskel_app import api

    score = load_score(documents["score"])
    notated = api.motion_to_score(api.load_motion(documents["motion"]))
    if not notated.title or notated.title == "Untitled":
        notated.title = documents["motion"].stem
    untitled = Score("Untitled")
    out = {}
    for kind, s in (("score", score), ("motion", notated), ("untitled", untitled)):
        for m in edits_for(s):
            s.add(m)
        out[kind] = s
    return out


@pytest.fixture(scope="module")
def crash(tmp_path_factory, documents):
    """The recovery folder an editor with three windows (a score file, a notated
    capture, an untitled score), each edited and autosaved, left when killed."""
    tmp = tmp_path_factory.mktemp("crash")
    data = tmp / "data"
    p, report = start_crashing_editor(
        data, f"score:{documents['score']}", f"motion:{documents['motion']}", "untitled"
    )
    kill(p)
    (folder,) = data.glob("*/*/recovery")  # AppDataLocation: <org>/<app>/recovery
    keys = dict(zip(["score", "motion", "untitled"], report["keys"], strict=True))
    return {"folder": folder, "keys": keys, "pid": report["pid"]}


@pytest.fixture
def answers(monkeypatch):
    """Questions other than the recovery dialog: what they asked, and the answers to give."""
    state = {"answers": [], "asked": [], "errors": []}

    def question(parent, title, text, *a):
        state["asked"].append(text)
        return state["answers"].pop(0)

    # (imported here: this file also runs as the crashing editor's script,
    # where the tests package is not on the path)
    from tests.ui.editor.harness import answer_dialogs

    answer_dialogs(monkeypatch, state["errors"])
    monkeypatch.setattr(QMessageBox, "question", staticmethod(question))
    return state


@pytest.fixture
def home(tmp_path, monkeypatch, qapp, documents):
    """A private data folder for this check; every window closed after it, the
    documents as they were."""
    from daskel_app.ui import app

    data = tmp_path / "data"
    monkeypatch.setenv("XDG_DATA_HOME", str(data))
    yield data
    for w in app.open_windows():
        w._unsaved_new = False
        w.undo_stack.setClean()
        w.close()
    app._WINDOWS.clear()
    shutil.copy(CHA_CHA, documents["score"])
    QApplication.processEvents()


def recovery_folder() -> Path:
    from daskel_app.ui.autosave import recovery_directory

    return recovery_directory()


@pytest.fixture
def crashed(home, crash):
    """This check's data folder holds what the three-document crash left."""
    shutil.copytree(crash["folder"], recovery_folder())
    return crash


def restore_only(key: str):
    """A recovery dialog answer: restore the recovery `key`, discard the others."""

    def act(dialog):
        for row, entry in enumerate(dialog.entries):
            dialog.choose(row, entry.key == key)
        dialog.ok_button.click()

    return act


def restore_all_but(key: str):
    """A recovery dialog answer: restore every recovery but `key`."""

    def act(dialog):
        for row, entry in enumerate(dialog.entries):
            dialog.choose(row, entry.key != key)
        dialog.ok_button.click()

    return act


def answer_dialog(act, shots: list | None = None, name: str = "recovery"):
    """When the recovery dialog opens: note its rows, take its picture, then
    `act(dialog)`. Returns what was seen (filled in when the dialog opened)."""
    seen: dict = {}

    def poll(tries=[0]):  # noqa: B006 - a counter shared by the retries
        from daskel_app.ui.autosave import RecoveryDialog

        dialog = QApplication.activeModalWidget()
        if not isinstance(dialog, RecoveryDialog):
            tries[0] += 1
            if tries[0] < 500:
                QTimer.singleShot(20, poll)
            return
        QApplication.processEvents()
        table = dialog.table
        seen["rows"] = [
            [table.item(r, c).text() for c in range(4)] for r in range(table.rowCount())
        ]
        seen["entries"] = list(dialog.entries)
        seen["later"] = dialog.later_button is not None
        folder = os.environ.get("DASKEL_RECOVERY_SHOTS")
        if folder:
            Path(folder).mkdir(parents=True, exist_ok=True)
            dialog.grab().save(str(Path(folder) / f"{name}-dialog.png"))
            QApplication.primaryScreen().grabWindow(0).save(
                str(Path(folder) / f"{name}-screen.png")
            )
        act(dialog)

    QTimer.singleShot(0, poll)
    return seen


def row_of(seen, kind_name: str) -> int:
    return [r[0] for r in seen["rows"]].index(kind_name)


def windows():
    from daskel_app.ui.app import open_windows

    return open_windows()


def recovery_files() -> list[str]:
    return sorted(p.name for p in recovery_folder().glob("*.daskel.json"))


def restored(w) -> bool:
    return w.modified and w.autosave._owns_file


NAMES = {
    "score": "cha-cha.daskel.json",
    "motion": "Notation of capture.bvh",
    "untitled": "Untitled",
}


# -- after a crash -------------------------------------------------------------------


def test_the_next_start_offers_every_recovery_a_crash_left(
    qtbot, crashed, documents, expected, answers
):
    from daskel_app.ui.app import start_editor

    seen = answer_dialog(lambda d: d.restore_all_button.click(), name="three")
    first = start_editor(None)
    assert sorted(r[0] for r in seen["rows"]) == sorted(NAMES.values())
    for kind, name in NAMES.items():
        row = seen["rows"][row_of(seen, name)]
        file = crashed["folder"] / f"{crashed['keys'][kind]}.daskel.json"
        stamp = time.strftime("%H:%M:%S", time.localtime(file.stat().st_mtime))
        assert stamp in row[2], (row, stamp)  # the time of the last autosave
        assert row[3] == str(len(expected[kind]))  # its movements
    assert seen["rows"][row_of(seen, NAMES["score"])][1] == str(documents["score"].parent)
    # the first window took the first row, new windows the others
    shown = windows()
    assert len(shown) == 3 and shown[0] is first
    for w in shown:  # a capture is read again in a worker
        qtbot.waitUntil(lambda w=w: restored(w), timeout=30000)
    assert first.autosave.key == seen["entries"][0].key
    by_key = {w.autosave.key: w for w in shown}
    score_w = by_key[crashed["keys"]["score"]]
    motion_w = by_key[crashed["keys"]["motion"]]
    untitled_w = by_key[crashed["keys"]["untitled"]]
    assert score_w.score == expected["score"] and score_w.path == documents["score"]
    assert motion_w.score == expected["motion"] and motion_w.path is None
    assert motion_w.capture is not None
    assert untitled_w.score == expected["untitled"] and untitled_w.path is None
    assert all(w.isWindowModified() for w in shown)
    assert not answers["errors"]


def test_a_restored_score_leaves_its_file_untouched_until_saved(
    qtbot, crashed, documents, expected, answers
):
    from daskel_app.ui.app import start_editor

    answer_dialog(restore_only(crashed["keys"]["score"]))
    w = start_editor(None)
    assert w.score == expected["score"] and w.modified and w.path == documents["score"]
    assert load_score(documents["score"]) == load_score(CHA_CHA)  # untouched so far
    assert recovery_files() == [f"{crashed['keys']['score']}.daskel.json"]  # others discarded
    assert w.save()
    assert load_score(documents["score"]) == expected["score"]
    assert recovery_files() == [] and not w.modified


def test_a_notated_capture_comes_back_with_its_comparison(
    qtbot, crashed, documents, expected, answers
):
    from daskel_app.ui.app import start_editor

    seen = answer_dialog(restore_only(crashed["keys"]["motion"]))
    w = start_editor(None)
    row = seen["rows"][row_of(seen, NAMES["motion"])]
    assert row[1] == f"capture {documents['motion']}"
    qtbot.waitUntil(lambda: w.capture is not None, timeout=30000)
    assert w.score == expected["motion"] and w.path is None and w.modified
    assert w.capture_path == documents["motion"]
    # read and solved behind the progress dialog of a capture's opening, to its last stage
    assert w._motion_progress.windowTitle() == f"Restore {NAMES['motion']}"
    assert w._motion_progress.labelText() == "Comparing the capture with its notation…"
    assert not w._motion_progress.isVisible()
    assert w.compare_dock.isVisible()
    # computed in a worker; the timeline is made and filled in later turns
    qtbot.waitUntil(lambda: w.timeline is not None and len(w.timeline.beats) > 0, timeout=30000)
    assert w.autosave.key == crashed["keys"]["motion"]  # it goes on in the same file


def test_restoring_a_capture_shows_its_progress_and_cancel_keeps_the_notation(
    qtbot, crashed, documents, expected, answers, monkeypatch
):
    import threading

    from PySide6.QtWidgets import QPushButton

    from daskel_app.skeleton import bvh
    from daskel_app.ui.app import start_editor

    reached, go = threading.Event(), threading.Event()
    read_bvh = bvh.read_bvh

    def held_read(*args, **kwargs):  # the capture is read in the worker, held here
        reached.set()
        assert go.wait(20)
        return read_bvh(*args, **kwargs)

    monkeypatch.setattr(bvh, "read_bvh", held_read)

    answer_dialog(restore_only(crashed["keys"]["motion"]))
    ready = []
    w = start_editor(None)
    w.documentReady.connect(lambda: ready.append(True))
    assert reached.wait(20)
    progress = w._motion_progress
    assert progress.windowTitle() == f"Restore {NAMES['motion']}"
    qtbot.waitUntil(lambda: progress.labelText() == "Reading capture.bvh again…")
    progress.show()  # (it shows itself after 300 ms)
    qtbot.waitExposed(progress)
    shots = os.environ.get("DASKEL_RECOVERY_SHOTS")
    if shots:
        w.grab().save(str(Path(shots) / "restore-progress-window.png"))
        progress.grab().save(str(Path(shots) / "restore-progress.png"))
    assert not restored(w) and len(w.score) == 0  # nothing shown until it is ready
    qtbot.mouseClick(progress.findChild(QPushButton), Qt.MouseButton.LeftButton)
    go.set()
    qtbot.waitUntil(lambda: bool(ready), timeout=30000)
    assert not progress.isVisible()
    # the notation is restored all the same, without its comparison, still recoverable
    assert w.score == expected["motion"] and w.modified and w.capture is None
    assert "cancelled" in w.statusBar().currentMessage()
    assert w.autosave.key == crashed["keys"]["motion"] and restored(w)
    assert not w.compare_dock.isVisible() and not answers["errors"]


def test_a_notated_capture_is_autosaved_before_any_edit(qtbot, home, documents):
    p, report = start_crashing_editor(home, f"notated:{documents['motion']}")
    kill(p)
    (key,) = report["keys"]
    assert recovery_files() == [f"{key}.daskel.json"]
    from daskel_app import api

    notation = api.motion_to_score(api.load_motion(documents["motion"]))  # here, independently
    if not notation.title or notation.title == "Untitled":
        notation.title = documents["motion"].stem
    saved = load_score(recovery_folder() / f"{key}.daskel.json")
    assert (saved.title, saved.tempo_bpm, list(saved)) == (
        notation.title,
        notation.tempo_bpm,
        list(notation),
    )
    assert saved == notation
    about = json.loads((recovery_folder() / f"{key}.about.json").read_text())
    assert about == {"document": None, "capture": str(documents["motion"])}


def test_a_notated_capture_whose_file_is_gone_comes_back_without_it(
    qtbot, crashed, documents, expected, answers, tmp_path
):
    from daskel_app.ui.app import start_editor

    moved = tmp_path / "elsewhere.bvh"
    shutil.move(documents["motion"], moved)
    try:
        seen = answer_dialog(restore_only(crashed["keys"]["motion"]))
        w = start_editor(None)
        assert seen["rows"][row_of(seen, NAMES["motion"])][1].endswith("(the capture is gone)")
        assert w.score == expected["motion"] and w.modified and w.capture is None
        assert "is gone" in w.statusBar().currentMessage()
    finally:
        shutil.move(moved, documents["motion"])


def test_an_untitled_document_killed_after_edits_is_restored_with_its_movements(
    qtbot, crashed, expected, answers
):
    from daskel_app.ui.app import start_editor
    from daskel_app.ui.commands import push_edit

    answer_dialog(restore_only(crashed["keys"]["untitled"]))
    w = start_editor(None)
    assert w.path is None and w.modified and "Untitled" in w.windowTitle()
    assert list(w.score) == list(expected["untitled"]) and len(w.score) == 2
    # it goes on being autosaved in the same recovery file, not in a second one
    push_edit(w.undo_stack, w.score, [], [Movement("head", 11, 0.0, 1.0)], "Add")
    assert w.autosave.save_now()
    assert recovery_files() == [f"{crashed['keys']['untitled']}.daskel.json"]
    assert len(load_score(w.autosave.recovery_file())) == 3


def test_a_file_named_at_start_opens_in_the_first_window_and_restored_ones_in_others(
    qtbot, crashed, documents, expected, answers
):
    from daskel_app.ui.app import start_editor

    answer_dialog(restore_only(crashed["keys"]["untitled"]))
    first = start_editor(documents["other"])
    assert first.path == documents["other"] and not first.modified
    assert first.score == load_score(documents["other"])
    (second,) = [w for w in windows() if w is not first]
    assert second.score == expected["untitled"] and second.modified


def test_a_restored_copy_of_the_file_named_at_start_is_in_the_first_window(
    qtbot, crashed, documents, expected, answers
):
    from daskel_app.ui.app import start_editor

    answer_dialog(restore_all_but(crashed["keys"]["motion"]))
    first = start_editor(documents["score"])
    assert first.path == documents["score"] and first.score == expected["score"]
    assert first.modified and not answers["asked"]  # asked once, in the dialog
    (second,) = [w for w in windows() if w is not first]
    assert second.score == expected["untitled"]


def test_deciding_later_keeps_every_recovery_for_the_next_start(
    qtbot, crashed, documents, expected, answers
):
    from daskel_app.ui.app import start_editor

    before = recovery_files()
    answer_dialog(lambda d: d.later_button.click())
    w = start_editor(None)
    assert not w.modified and len(w.score) == 0
    assert recovery_files() == before and len(before) == 3
    # opening one of them later asks about it alone: Restore or Discard, no "later"
    seen = answer_dialog(lambda d: d.restore_all_button.click(), name="one")
    assert w.open_path(documents["score"], ask=False)
    assert [r[0] for r in seen["rows"]] == [NAMES["score"]] and not seen["later"]
    assert w.score == expected["score"] and w.modified and w.path == documents["score"]
    seen = answer_dialog(lambda d: d.discard_all_button.click())
    start_editor(None)  # the next start offers the other two again
    assert sorted(r[0] for r in seen["rows"]) == [NAMES["motion"], NAMES["untitled"]]
    assert recovery_files() == [f"{crashed['keys']['score']}.daskel.json"]  # w's, now


def test_discard_all_deletes_every_recovered_copy(qtbot, crashed, answers):
    from daskel_app.ui.app import start_editor

    answer_dialog(lambda d: d.discard_all_button.click())
    w = start_editor(None)
    assert not w.modified and recovery_files() == []
    assert len(windows()) == 1


# -- another editor still running ----------------------------------------------------


def test_a_running_editors_recovery_is_neither_offered_nor_deleted(
    qtbot, home, documents, answers, monkeypatch
):
    from daskel_app.ui import autosave
    from daskel_app.ui.app import start_editor

    p, report = start_crashing_editor(home, f"score:{documents['other']}")
    try:
        (key,) = report["keys"]
        asked = []
        real = autosave.ask_recoveries
        monkeypatch.setattr(autosave, "ask_recoveries", lambda *a, **k: asked.append(a) or None)
        w = start_editor(None)
        assert asked == []  # nothing to offer: the only recovery is a running editor's
        assert recovery_files() == [f"{key}.daskel.json"]

        # the document it has open: refused, or opened as a copy
        answers["answers"] += [QMessageBox.StandardButton.Cancel, QMessageBox.StandardButton.Open]
        assert not w.open_path(documents["other"], ask=False)
        assert f"already open in another DASKEL (pid {p.pid})" in answers["asked"][0]
        assert w.path is None and len(w.score) == 0
        assert w.open_path(documents["other"], ask=False)
        assert w.path is None and w.copy_of == documents["other"]
        assert w.score == load_score(documents["other"])  # the file, not the other's edits
        assert "other.daskel.json (copy)" in w.windowTitle()
        assert not w.save_to(documents["other"])  # it stays that editor's
        assert f"pid {p.pid}" in answers["errors"][-1]
        assert recovery_files() == [f"{key}.daskel.json"]
    finally:
        kill(p)
    monkeypatch.setattr(autosave, "ask_recoveries", real)
    seen = answer_dialog(lambda d: d.discard_all_button.click())
    start_editor(None)  # the editor is gone: its recovery is offered now
    assert [r[0] for r in seen["rows"]] == ["other.daskel.json"]
    assert recovery_files() == []


def test_a_document_open_in_another_window_is_refused_too(qtbot, home, documents, answers):
    from daskel_app.ui.app import new_window, start_editor

    first = start_editor(documents["other"])
    second = new_window()
    answers["answers"].append(QMessageBox.StandardButton.Cancel)
    assert not second.open_path(documents["other"], ask=False)
    assert "already open in another window of this DASKEL" in answers["asked"][0]
    assert first.path == documents["other"]


# -- normal ends -----------------------------------------------------------------------


def test_closing_normally_leaves_no_recovery(qtbot, home, documents, answers):
    from daskel_app.ui.app import start_editor
    from daskel_app.ui.commands import push_edit

    w = start_editor(documents["other"])
    push_edit(w.undo_stack, w.score, [], [Movement("head", 2, 0.0, 2.0)], "Add")
    assert w.autosave.save_now()
    assert recovery_files() != []
    assert w.close()  # "Discard" (QMessageBox.warning is patched)
    assert list(recovery_folder().iterdir()) == []  # no recovery file, no lock


def test_an_unexpected_exception_autosaves_before_the_report(
    qtbot, home, documents, answers, monkeypatch
):
    from daskel_app.ui.app import start_editor
    from daskel_app.ui.commands import push_edit

    seen = []
    monkeypatch.setattr(sys, "excepthook", lambda *a: seen.append(recovery_files()))
    w = start_editor(documents["other"])  # its window wraps the hook
    push_edit(w.undo_stack, w.score, [], [Movement("head", 2, 0.0, 2.0)], "Add")
    try:
        raise RuntimeError("boom")
    except RuntimeError:
        sys.excepthook(*sys.exc_info())
    assert seen == [[w.autosave.recovery_file().name]]
    assert load_score(w.autosave.recovery_file()) == w.score


if __name__ == "__main__":
    crashing_editor(sys.argv[1:])
