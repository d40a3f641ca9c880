"""Autosave, recovery files and their locks (daskel_app/ui/autosave.py), without the window."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from PySide6.QtCore import QSettings, QTimer
from PySide6.QtWidgets import QApplication

from daskel_app.notation.formats import daskel_json
from daskel_app.notation.score import Movement
from daskel_app.ui import autosave
from daskel_app.ui.autosave import (
    Autosaver,
    RecoveryDialog,
    ask_recoveries,
    find_recoveries,
    lock_holder,
    recovery_key,
)

HOLD_LOCK = """
import sys, time
from PySide6.QtCore import QLockFile
lock = QLockFile(sys.argv[1])
lock.setStaleLockTime(0)
print("locked" if lock.tryLock(0) else "refused", flush=True)
time.sleep(120)
"""


@pytest.fixture
def settings(tmp_path):
    s = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    s.setValue(autosave.DEBOUNCE_KEY, 0.05)
    s.setValue(autosave.INTERVAL_KEY, 600)
    return s


@pytest.fixture
def document(tmp_path, walk):
    path = tmp_path / "walk.daskel.json"
    daskel_json.save(walk, path)
    return path


@pytest.fixture
def folder(tmp_path):
    return tmp_path / "recovery"


@pytest.fixture
def savers():
    """Autosavers made by a test, closed after it (their locks released)."""
    made: list[Autosaver] = []
    yield made
    for s in made:
        s.close()


def make(savers, walk, document, settings, folder) -> Autosaver:
    saver = Autosaver(lambda: walk, lambda: document, settings, folder)
    saver.attach(document)
    savers.append(saver)
    return saver


@pytest.fixture
def holder_process():
    """Start a process that holds a QLockFile (as a running editor does); kill it."""
    started: list[subprocess.Popen] = []

    def start(lock_path):
        p = subprocess.Popen(
            [sys.executable, "-c", HOLD_LOCK, str(lock_path)], stdout=subprocess.PIPE, text=True
        )
        started.append(p)
        assert p.stdout.readline().strip() == "locked"
        return p

    yield start
    for p in started:
        if p.poll() is None:
            os.kill(p.pid, signal.SIGKILL)
            p.wait()


def crashed_recovery(folder, walk, document) -> str:
    """The files an editor leaves when killed after autosaving `walk` of `document`."""
    folder.mkdir(exist_ok=True)
    key = recovery_key(document)
    daskel_json.save(walk, folder / f"{key}.daskel.json")
    about = {"document": str(document) if document else None, "capture": None}
    (folder / f"{key}.about.json").write_text(json.dumps(about))
    return key


# -- when it writes ----------------------------------------------------------------


def test_a_burst_of_edits_is_saved_once_shortly_after_the_last(
    qtbot, walk, document, settings, folder, savers
):
    saver = make(savers, walk, document, settings, folder)
    written = []
    saver.saved.connect(written.append)
    for beat in range(3):
        walk.add(Movement("head", 2, 4.0 + beat, 1.0))
        saver.edited()
    qtbot.waitUntil(lambda: bool(written), timeout=2000)
    qtbot.wait(150)
    assert len(written) == 1
    assert daskel_json.load(saver.recovery_file()) == walk
    about = json.loads((folder / f"{saver.key}.about.json").read_text())
    assert about == {"document": str(document.resolve()), "capture": None}


def test_edits_are_saved_every_interval_from_the_settings(
    qtbot, walk, document, settings, folder, savers
):
    settings.setValue(autosave.DEBOUNCE_KEY, 600)
    settings.setValue(autosave.INTERVAL_KEY, 0.1)
    saver = make(savers, walk, document, settings, folder)
    assert saver.interval_s == pytest.approx(0.1)
    walk.add(Movement("head", 2, 4.0, 1.0))
    saver.edited()
    qtbot.waitUntil(lambda: saver.recovery_file().exists(), timeout=2000)
    assert not saver.dirty


def test_the_interval_defaults_to_60_seconds(walk, document, tmp_path, folder, savers):
    empty = QSettings(str(tmp_path / "empty.ini"), QSettings.Format.IniFormat)
    saver = make(savers, walk, document, empty, folder)
    assert saver.interval_s == 60.0 and saver.debounce_s == 2.0


def test_nothing_is_written_without_edits(walk, document, settings, folder, savers):
    saver = make(savers, walk, document, settings, folder)
    assert not saver.save_if_dirty()
    assert not saver.recovery_file().exists()


def test_an_unwritable_recovery_folder_is_reported_not_raised(
    walk, document, settings, tmp_path, savers
):
    blocker = tmp_path / "file"
    blocker.write_text("")
    saver = make(savers, walk, document, settings, blocker / "recovery")
    assert not saver.save_now()
    assert "recovery" in saver.last_error


def test_an_unexpected_exception_autosaves_first_then_reports(
    walk, document, settings, folder, savers, monkeypatch
):
    saver = make(savers, walk, document, settings, folder)
    seen = []
    monkeypatch.setattr(
        sys,
        "excepthook",
        lambda *args: seen.append(saver.recovery_file().exists()),
    )
    saver.wrap_exception_hook()
    saver.edited()  # an edit not yet written (the debounce has not fired)
    try:
        raise RuntimeError("boom")
    except RuntimeError:
        sys.excepthook(*sys.exc_info())
    assert seen == [True]


def test_a_closed_autosaver_writes_nothing_more(walk, document, settings, folder, savers):
    saver = make(savers, walk, document, settings, folder)
    saver.edited()
    saver.close()
    assert not saver.save_now()
    assert not saver.recovery_file().exists()


# -- what a save and a close remove -------------------------------------------------


def test_a_normal_save_removes_the_recovery_file(walk, document, settings, folder, savers):
    saver = make(savers, walk, document, settings, folder)
    assert saver.save_now()
    file = saver.recovery_file()
    saver.document_saved(document, document)
    assert not file.exists() and not (folder / f"{saver.key}.about.json").exists()


def test_saving_an_untitled_document_moves_its_lock_to_the_file(
    walk, document, settings, folder, savers
):
    saver = Autosaver(lambda: walk, lambda: None, settings, folder)
    savers.append(saver)
    saver.attach(None)
    untitled = saver.key
    assert untitled.startswith("untitled-")
    assert saver.save_now()
    saver.document_saved(None, document)
    assert saver.key == recovery_key(document)
    assert not (folder / f"{untitled}.daskel.json").exists()
    assert lock_holder(folder, untitled) is None  # released
    assert lock_holder(folder, saver.key) == os.getpid()


def test_reopening_the_document_drops_its_discarded_edits_but_keeps_the_lock(
    walk, document, settings, folder, savers
):
    saver = make(savers, walk, document, settings, folder)
    assert saver.save_now()
    saver.attach(document)  # File > Open of the same file, its edits discarded
    assert not saver.recovery_file().exists()
    assert lock_holder(folder, saver.key) == os.getpid()


def test_closing_removes_the_recovery_and_releases_the_lock(
    walk, document, settings, folder, savers
):
    saver = make(savers, walk, document, settings, folder)
    assert saver.save_now()
    key = saver.key
    saver.close()
    assert os.listdir(folder) == []
    assert lock_holder(folder, key) is None


# -- the locks -----------------------------------------------------------------------


def test_an_open_document_is_locked_until_it_is_closed(walk, document, settings, folder, savers):
    first = make(savers, walk, document, settings, folder)
    assert first.holder(document) is None  # its own
    second = Autosaver(lambda: walk, lambda: document, settings, folder)
    savers.append(second)
    assert second.holder(document) == os.getpid()
    assert second.attach(document) == os.getpid()  # refused: it keeps a key of its own
    assert second.key != first.key and second.key.startswith("untitled-")
    first.close()
    assert second.holder(document) is None


def test_untitled_documents_each_have_their_own_recovery(walk, settings, folder, savers):
    a = Autosaver(lambda: walk, lambda: None, settings, folder)
    b = Autosaver(lambda: walk, lambda: None, settings, folder)
    savers.extend([a, b])
    a.attach(None)
    b.attach(None)
    assert a.save_now() and b.save_now()
    assert a.recovery_file() != b.recovery_file()
    assert a.recovery_file().exists() and b.recovery_file().exists()


def test_a_lock_held_for_hours_by_a_running_editor_is_not_stale(
    walk, document, folder, holder_process
):
    key = crashed_recovery(folder, walk, document)
    lock = folder / f"{key}.lock"
    p = holder_process(lock)
    hours_ago = time.time() - 5 * 3600
    # QLockFile's default calls a lock stale after 30 s; new_lock sets no age limit (on
    # Linux the holder's flock() would also keep it, so this holds either way here)
    os.utime(lock, (hours_ago, hours_ago))
    assert lock_holder(folder, key) == p.pid
    assert find_recoveries(folder) == []


# -- after a crash -----------------------------------------------------------------


def test_a_running_editors_recovery_is_not_offered_then_is_once_it_was_killed(
    walk, document, folder, holder_process
):
    key = crashed_recovery(folder, walk, document)
    p = holder_process(folder / f"{key}.lock")
    assert find_recoveries(folder) == []
    assert (folder / f"{key}.daskel.json").exists()  # not deleted either
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    (entry,) = find_recoveries(folder)
    assert entry.key == key and entry.document == document
    assert entry.movements == len(walk) == 4 and entry.title == "walk"
    assert entry.name == "walk.daskel.json" and entry.where == str(document.parent)
    assert entry.load() == walk
    assert lock_holder(folder, key) == os.getpid()  # held while it is being offered
    entry.discard()
    assert not (folder / f"{key}.daskel.json").exists()
    assert not (folder / f"{key}.about.json").exists()
    assert lock_holder(folder, key) is None


def test_this_editors_own_recoveries_are_not_offered(walk, document, settings, folder, savers):
    saver = make(savers, walk, document, settings, folder)
    assert saver.save_now()
    assert find_recoveries(folder) == []


def test_recoveries_are_listed_newest_first_and_released_ones_stay(walk, document, folder):
    older = crashed_recovery(folder, walk, document)
    untitled = "untitled-0123456789abcdef"
    daskel_json.save(walk, folder / f"{untitled}.daskel.json")
    now = time.time()
    os.utime(folder / f"{older}.daskel.json", (now - 600, now - 600))
    entries = find_recoveries(folder)
    assert [e.key for e in entries] == [untitled, older]
    assert entries[0].document is None and entries[0].name == "Untitled “walk”"
    for e in entries:
        e.release()
    assert [e.key for e in find_recoveries(folder)] == [untitled, older]


def test_an_unreadable_recovery_is_listed_as_such(folder):
    folder.mkdir()
    (folder / "untitled-00000000aaaaaaaa.daskel.json").write_text('{"movements": [')
    (entry,) = find_recoveries(folder)
    assert entry.movements is None and not entry.readable
    assert "untitled-00000000aaaaaaaa.daskel.json" in entry.error
    dialog = RecoveryDialog([entry])
    assert dialog.table.item(0, 3).text() == "cannot be read"
    assert dialog.choices() == [False]  # it can only be discarded
    entry.release()


def test_stale_leftovers_without_a_recovery_file_are_cleared(folder, holder_process):
    folder.mkdir()
    (folder / "untitled-1111111111111111.about.json").write_text("{}")
    (folder / "untitled-2222222222222222.lock").write_text("999999999\npython\nvm\n")
    holder_process(folder / "untitled-3333333333333333.lock")  # a running editor's
    assert find_recoveries(folder) == []
    assert sorted(os.listdir(folder)) == ["untitled-3333333333333333.lock"]


def old_version_recovery(folder, score, document) -> str:
    """What DASKEL before the locks left after a crash: `K.daskel.json` and a
    `K.daskel.source` holding the document's path ("" and K "untitled" for a
    document never saved), as its Autosaver.save_now wrote them."""
    folder.mkdir(exist_ok=True)
    key = recovery_key(document) if document is not None else "untitled"
    daskel_json.save(score, folder / f"{key}.daskel.json")
    (folder / f"{key}.daskel.source").write_text(str(document or ""))
    return key


def test_an_old_versions_recoveries_are_listed_with_their_documents(
    walk, document, folder, settings, savers
):
    keyed = old_version_recovery(folder, walk, document)
    untitled_score = walk.copy()
    untitled_score.add(Movement("head", 2, 4.0, 1.0))
    untitled = old_version_recovery(folder, untitled_score, None)
    stamp = (folder / f"{keyed}.daskel.json").stat().st_mtime
    entries = {e.key: e for e in find_recoveries(folder)}
    assert set(entries) == {keyed, untitled}
    assert entries[keyed].document == document and entries[keyed].name == "walk.daskel.json"
    assert entries[keyed].movements == 4 and entries[keyed].saved_at == stamp
    assert entries[untitled].document is None and entries[untitled].capture is None
    assert entries[untitled].name == "Untitled “walk”" and entries[untitled].movements == 5
    assert not list(folder.glob("*.source"))  # migrated: the new format's about files
    assert json.loads((folder / f"{keyed}.about.json").read_text())["document"] == str(document)
    # restored, it goes on in the same files, and a normal close removes them all
    saver = Autosaver(lambda: untitled_score, lambda: None, settings, folder)
    savers.append(saver)
    saver.attach(None, adopt=entries[untitled])
    assert saver.key == untitled and saver.save_now()
    assert daskel_json.load(folder / "untitled.daskel.json") == untitled_score
    saver.close()
    entries[keyed].discard()
    assert sorted(os.listdir(folder)) == []


def test_an_old_versions_sidecar_without_its_recovery_is_removed(folder):
    folder.mkdir()
    (folder / "untitled.daskel.source").write_text("")
    assert find_recoveries(folder) == []
    assert os.listdir(folder) == []


# -- the dialog ----------------------------------------------------------------------


@pytest.fixture
def two_entries(walk, document, folder):
    crashed_recovery(folder, walk, document)
    walk.add(Movement("head", 2, 4.0, 1.0))
    daskel_json.save(walk, folder / "untitled-0123456789abcdef.daskel.json")
    entries = find_recoveries(folder)
    yield entries
    for e in entries:
        e.release()


def test_the_dialog_lists_name_place_time_and_movements(two_entries, document):
    dialog = RecoveryDialog(two_entries)
    rows = [
        [dialog.table.item(r, c).text() for c in range(4)] for r in range(dialog.table.rowCount())
    ]
    assert sorted(rows) == sorted(
        [
            ["walk.daskel.json", str(document.parent), _at(two_entries, "walk.daskel.json"), "4"],
            ["Untitled “walk”", "never saved", _at(two_entries, "Untitled “walk”"), "5"],
        ]
    )
    for entry in two_entries:  # the time of the last autosave, to the second
        assert time.strftime("%H:%M:%S", time.localtime(entry.saved_at)) in _at(
            two_entries, entry.name
        )
    assert dialog.choices() == [True, True]  # Restore is the default


def _at(entries, name):
    (entry,) = [e for e in entries if e.name == name]
    return autosave._time_text(entry.saved_at)


def test_each_row_can_be_restored_or_discarded(qtbot, two_entries):
    dialog = RecoveryDialog(two_entries)
    qtbot.addWidget(dialog)
    dialog.choice_boxes[1].setCurrentIndex(1)  # "Discard"
    qtbot.mouseClick(dialog.ok_button, _left())
    assert dialog.result() == dialog.DialogCode.Accepted
    assert dialog.choices() == [True, False]


@pytest.mark.parametrize(
    "button, expected", [("restore_all_button", True), ("discard_all_button", False)]
)
def test_restore_all_and_discard_all_decide_every_row(qtbot, two_entries, button, expected):
    dialog = RecoveryDialog(two_entries)
    qtbot.addWidget(dialog)
    dialog.choose(0, not expected)
    qtbot.mouseClick(getattr(dialog, button), _left())
    assert dialog.result() == dialog.DialogCode.Accepted
    assert dialog.choices() == [expected, expected]


def test_deciding_later_answers_none(qtbot, two_entries):
    def later():
        dialog = QApplication.activeModalWidget()
        assert isinstance(dialog, RecoveryDialog)
        dialog.later_button.click()

    QTimer.singleShot(50, later)
    assert ask_recoveries(None, two_entries) is None


def test_without_later_closing_the_dialog_restores(qtbot, two_entries):
    def close():
        dialog = QApplication.activeModalWidget()
        assert isinstance(dialog, RecoveryDialog) and dialog.later_button is None
        dialog.reject()  # Escape, or the window's close button

    QTimer.singleShot(50, close)
    assert ask_recoveries(None, two_entries, later=False) == [True, True]


def _left():
    from PySide6.QtCore import Qt

    return Qt.MouseButton.LeftButton
