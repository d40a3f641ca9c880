"""Autosave and crash recovery for the open documents (docs/reliability.md).

Each open document is written, in DASKEL's own format, to a recovery file in
the user's data directory (`QStandardPaths.AppDataLocation/recovery/`):
- every `autosave/interval_seconds` seconds (QSettings, default 60) while it
  has edits not yet written there, and
- `autosave/debounce_seconds` (default 2) after the last of a burst of edits,
- and at once when an unexpected exception reaches the top (`wrap_exception_hook`).

Files, for a document with key K (`<sha1 of its absolute path>`, or
`untitled-<random>` for a document never saved, a notated capture included):
- `K.daskel.json`: the recovered score (written atomically, daskel_app.atomic);
- `K.about.json`: `{"document": path or null, "capture": path or null}`;
- `K.lock`: a QLockFile held by the running editor that has the document open,
  from the moment it is opened (edited or not) until it is closed.

A normal save or close removes the recovery file and releases the lock. A
recovery file whose lock nobody holds (no lock, or a stale one: its process
is gone, or it was written before the last boot) was left by a DASKEL that did
not end normally: `find_recoveries` returns those, and the editor offers them
at its next start (`ask_recoveries`, a RecoveryDialog). A recovery whose lock
a running editor holds is that editor's: never offered, never deleted. The
lock also tells a second editor that a document is open elsewhere
(`Autosaver.holder`).
"""

from __future__ import annotations

import datetime
import hashlib
import json
import os
import secrets
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from PySide6.QtCore import QLockFile, QObject, QSettings, QStandardPaths, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QHeaderView,
    QLabel,
    QPushButton,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from daskel_app.atomic import write_text_atomic
from daskel_app.errors import DaskelError
from daskel_app.notation.score import Score

INTERVAL_KEY = "autosave/interval_seconds"
DEBOUNCE_KEY = "autosave/debounce_seconds"
DEFAULT_INTERVAL_SECONDS = 60.0
DEFAULT_DEBOUNCE_SECONDS = 2.0
UNTITLED = "untitled"
SCORE_SUFFIX = ".daskel.json"
ABOUT_SUFFIX = ".about.json"
LOCK_SUFFIX = ".lock"
# DASKEL before the locks (and before untitled documents had keys of their own)
# wrote `K.daskel.json` with `K.daskel.source` beside it, holding the document's
# path ("" for one never saved, K "untitled"); `migrate_legacy` turns the sidecar
# into `K.about.json`
LEGACY_SUFFIX = ".daskel.source"


def recovery_directory() -> Path:
    """`QStandardPaths.AppDataLocation/recovery` (created when first written)."""
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".daskel") / "recovery"


def recovery_key(document: Path | None) -> str:
    """The name of a document's recovery files: the sha1 of its absolute path, or a
    new `untitled-<random>` for a document that has no file (each its own)."""
    if document is None:
        return f"{UNTITLED}-{secrets.token_hex(8)}"
    return hashlib.sha1(str(Path(document).resolve()).encode("utf-8")).hexdigest()[:16]


def new_lock(directory: Path, key: str) -> QLockFile:
    """The QLockFile of `key`: stale only when its process is gone (or after a
    reboot), never by age, as an editor keeps a document open for hours."""
    lock = QLockFile(str(directory / f"{key}{LOCK_SUFFIX}"))
    lock.setStaleLockTime(0)
    return lock


def lock_holder(directory: Path, key: str) -> int | None:
    """The pid of the running DASKEL (this process included, for another window)
    that holds `key`'s lock; None when none does (a stale lock is removed)."""
    lock = new_lock(directory, key)
    if lock.tryLock(0):
        lock.unlock()
        return None
    if lock.error() != QLockFile.LockError.LockFailedError:
        return None  # cannot even be read (no folder, no permission): nobody holds it
    info = lock.getLockInfo()
    return int(info[0]) if info and info[0] else -1


@dataclass
class Recovery:
    """A recovery file left by a DASKEL that did not end normally. `lock` is held
    by this process (so that no other editor offers it meanwhile) until
    `release`, `discard`, or an Autosaver adopts it."""

    key: str
    file: Path  # the recovered score
    document: Path | None  # the document it is a copy of; None: never saved
    capture: Path | None  # the motion capture it was notated from, if any
    saved_at: float  # when it was last written (seconds since the epoch)
    movements: int | None  # None when it cannot be read
    title: str = ""
    error: str = ""  # why it cannot be read
    lock: QLockFile | None = field(default=None, repr=False, compare=False)

    @property
    def name(self) -> str:
        """What the document is called in the dialog."""
        if self.document is not None:
            return self.document.name
        if self.capture is not None:
            return f"Notation of {self.capture.name}"
        named = self.title and self.title != "Untitled"
        return f"Untitled “{self.title}”" if named else "Untitled"

    @property
    def where(self) -> str:
        """Its folder, or what it comes from."""
        if self.document is not None:
            return str(self.document.parent)
        if self.capture is not None:
            gone = "" if self.capture.exists() else " (the capture is gone)"
            return f"capture {self.capture}{gone}"
        return "never saved"

    @property
    def readable(self) -> bool:
        return self.movements is not None

    def load(self) -> Score:
        from daskel_app.notation.formats import daskel_json

        return daskel_json.load(self.file)

    def release(self) -> None:
        """Keep the files for a later start; let other editors see them."""
        if self.lock is not None:
            self.lock.unlock()
            self.lock = None

    def discard(self) -> None:
        """Delete the recovered copy (the user declined it)."""
        _remove_files(self.file.parent, self.key)
        self.release()


def _about_file(directory: Path, key: str) -> Path:
    return directory / f"{key}{ABOUT_SUFFIX}"


def _remove_files(directory: Path, key: str) -> None:
    for p in (
        directory / f"{key}{SCORE_SUFFIX}",
        _about_file(directory, key),
        directory / f"{key}{LEGACY_SUFFIX}",
    ):
        try:
            p.unlink()
        except OSError:
            pass  # gone already, or cannot be removed: nothing else to do


def _read_about(directory: Path, key: str) -> dict:
    try:
        about = json.loads(_about_file(directory, key).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return about if isinstance(about, dict) else {}


def _path_or_none(value: object) -> Path | None:
    return Path(value) if isinstance(value, str) and value else None


def migrate_legacy(directory: Path, names: list[str]) -> None:
    """Recovery files of the DASKEL before the locks: a `K.daskel.source` sidecar
    (the document's path, "" for an untitled one) becomes `K.about.json`, so the
    recovery is listed with its document; a sidecar without its recovery file
    is removed. The old version never locked: a key whose lock a running editor
    holds is left alone."""
    for name in names:
        if not name.endswith(LEGACY_SUFFIX):
            continue
        key = name[: -len(LEGACY_SUFFIX)]
        lock = new_lock(directory, key)
        if not lock.tryLock(0):
            continue
        try:
            sidecar = directory / name
            if (directory / f"{key}{SCORE_SUFFIX}").is_file() and not _about_file(
                directory, key
            ).exists():
                try:
                    document = sidecar.read_text(encoding="utf-8").strip()
                except (OSError, ValueError):
                    document = ""
                about = {"document": document or None, "capture": None}
                write_text_atomic(_about_file(directory, key), json.dumps(about))
            sidecar.unlink()
        except OSError:
            pass  # left as it is: listed as an untitled recovery
        finally:
            lock.unlock()


def find_recoveries(directory: Path | None = None) -> list[Recovery]:
    """The recovery files in `directory` that no running DASKEL holds, newest
    first, each locked by this process (see Recovery). Leftover lock and about
    files without a recovery file are removed when stale; the old version's
    recovery files are migrated first (`migrate_legacy`)."""
    directory = directory if directory is not None else recovery_directory()
    try:
        names = sorted(os.listdir(directory))
        if any(n.endswith(LEGACY_SUFFIX) for n in names):
            migrate_legacy(directory, names)
            names = sorted(os.listdir(directory))
    except OSError:
        return []
    found: list[Recovery] = []
    keys = {n[: -len(SCORE_SUFFIX)] for n in names if n.endswith(SCORE_SUFFIX)}
    for name in names:  # the litter of editors that ended without a recovery file
        for suffix in (LOCK_SUFFIX, ABOUT_SUFFIX):
            if name.endswith(suffix) and name[: -len(suffix)] not in keys:
                lock = new_lock(directory, name[: -len(suffix)])
                if lock.tryLock(0):
                    if suffix == ABOUT_SUFFIX:
                        _remove_files(directory, name[: -len(suffix)])
                    lock.unlock()
    for key in sorted(keys):
        lock = new_lock(directory, key)
        if not lock.tryLock(0):
            continue  # a running editor's: not ours to offer or delete
        file = directory / f"{key}{SCORE_SUFFIX}"
        about = _read_about(directory, key)
        try:
            saved_at = file.stat().st_mtime
        except OSError:
            lock.unlock()
            continue
        entry = Recovery(
            key,
            file,
            _path_or_none(about.get("document")),
            _path_or_none(about.get("capture")),
            saved_at,
            None,
            lock=lock,
        )
        try:
            score = entry.load()
            entry.movements, entry.title = len(score), score.title
        except DaskelError as e:
            entry.error = str(e)
        except OSError as e:
            entry.error = f"{file}: {e.strerror or e}"
        found.append(entry)
    found.sort(key=lambda e: -e.saved_at)
    return found


class Autosaver(QObject):
    """Keeps a recovery copy of one window's document, and its lock.

    Call `attach(document)` whenever the window shows another document,
    `edited()` after every change of the score, `document_saved(old, new)`
    after a save, and `close()` when the window closes."""

    saved = Signal(str)  # the recovery file just written

    def __init__(
        self,
        score: Callable[[], Score],
        path: Callable[[], Path | None],
        settings: QSettings | None = None,
        directory: Path | None = None,
        parent: QObject | None = None,
    ) -> None:
        super().__init__(parent)
        self._score, self._path = score, path
        self.directory = directory if directory is not None else recovery_directory()
        settings = settings if settings is not None else QSettings()
        self.interval_s = _seconds(settings.value(INTERVAL_KEY), DEFAULT_INTERVAL_SECONDS)
        self.debounce_s = _seconds(settings.value(DEBOUNCE_KEY), DEFAULT_DEBOUNCE_SECONDS)
        self.dirty = False
        self.active = True
        self.last_error = ""
        self.key: str | None = None
        self.document: Path | None = None
        self.capture: Path | None = None
        self._lock: QLockFile | None = None
        self._owns_file = False  # the recovery file was written (or adopted) here
        self._debounce = QTimer(self)
        self._debounce.setSingleShot(True)
        self._debounce.setInterval(round(self.debounce_s * 1000))
        self._debounce.timeout.connect(self.save_if_dirty)
        self._periodic = QTimer(self)
        self._periodic.setInterval(round(self.interval_s * 1000))
        self._periodic.timeout.connect(self.save_if_dirty)
        self._periodic.start()

    # -- which document, and its lock ------------------------------------------------

    def attach(
        self,
        document: Path | None,
        capture: Path | None = None,
        adopt: Recovery | None = None,
    ) -> int | None:
        """Keep `document` (notated from `capture`) from now on. The document
        shown before was saved or discarded: its recovery file is removed and
        its lock released. With `adopt` (a restored Recovery), its files and lock
        become this document's. Returns the pid of another DASKEL that holds
        `document`'s lock (the recovery then goes to a new untitled key), else None."""
        document = Path(document).resolve() if document is not None else None
        capture = Path(capture).resolve() if capture is not None else None
        if adopt is not None and adopt.key == self.key:
            adopt.lock = None  # the same files: this autosaver holds them already
            self._owns_file = True
            self.document, self.capture = document, capture
            return None
        if (
            adopt is None
            and document is not None
            and self._lock is not None
            and self.key == recovery_key(document)
        ):
            self._debounce.stop()  # reopened (its edits saved or discarded): same lock
            self.dirty = False
            self.discard()
            self.document, self.capture = document, capture
            return None
        self._debounce.stop()
        self.dirty = False
        self._drop()
        self.document, self.capture = document, capture
        if adopt is not None:
            self.key, self._lock, self._owns_file = adopt.key, adopt.lock, True
            adopt.lock = None
            return None
        holder = None
        key = recovery_key(document)
        lock = self._take(key)
        if lock is None and document is not None:
            holder = lock_holder(self.directory, key)
            key = recovery_key(None)
            lock = self._take(key)
        self.key, self._lock, self._owns_file = key, lock, False
        return holder

    def _take(self, key: str) -> QLockFile | None:
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            self.last_error = f"{self.directory}: {e.strerror or e}"
            return None
        lock = new_lock(self.directory, key)
        return lock if lock.tryLock(0) else None

    def _drop(self) -> None:
        """Remove this document's recovery file (if it is ours) and release its lock."""
        if self.key is not None and self._owns_file:
            _remove_files(self.directory, self.key)
        self._owns_file = False
        if self._lock is not None:
            self._lock.unlock()
            self._lock = None
        self.key = None

    def _attached(self) -> str:
        if self.key is None:
            self.attach(self._path())
        return self.key

    def holder(self, document: Path) -> int | None:
        """The pid of another DASKEL (or of this one, for another window) that
        has `document` open; None when none has, or this autosaver itself."""
        key = recovery_key(document)
        if key == self.key and self._lock is not None:
            return None
        return lock_holder(self.directory, key)

    def recovery_file(self) -> Path:
        """The open document's recovery file."""
        return self.directory / f"{self._attached()}{SCORE_SUFFIX}"

    def orphan(self) -> Recovery | None:
        """A recovery file under the open document's key that this editor did not
        write: left by a DASKEL that did not end normally (we hold the lock)."""
        if self._owns_file or self._lock is None:
            return None
        file = self.recovery_file()
        try:
            saved_at = file.stat().st_mtime
        except OSError:
            return None
        about = _read_about(self.directory, self.key)
        entry = Recovery(
            self.key,
            file,
            _path_or_none(about.get("document")) or self.document,
            _path_or_none(about.get("capture")),
            saved_at,
            None,
        )
        try:
            score = entry.load()
            entry.movements, entry.title = len(score), score.title
        except (DaskelError, OSError) as e:
            entry.error = str(e)
        return entry

    # -- when -----------------------------------------------------------------------

    def edited(self, *_: object) -> None:
        """The score changed: write it `debounce_s` after the last of a burst."""
        self.dirty = True
        self._debounce.start()

    def save_if_dirty(self) -> bool:
        return self.save_now() if self.dirty else False

    def save_now(self) -> bool:
        """Write the recovery file now; False (and `last_error`) if it cannot be."""
        from daskel_app.notation.formats import daskel_json

        self._debounce.stop()
        if not self.active:
            return False
        target = self.recovery_file()
        about = {
            "document": str(self.document) if self.document is not None else None,
            "capture": str(self.capture) if self.capture is not None else None,
        }
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            # the about file first: a kill between the two leaves it beside the older score
            write_text_atomic(_about_file(self.directory, self.key), json.dumps(about))
            write_text_atomic(target, daskel_json.dumps(self._score()))
        except (OSError, DaskelError) as e:
            self.last_error = f"{target}: {e}"
            return False
        self._owns_file = True
        self.dirty = False
        self.saved.emit(str(target))
        return True

    def document_saved(self, old: Path | None, new: Path | None) -> None:
        """The document was saved (from `old` to `new`): no recovery is needed."""
        self._debounce.stop()
        self.dirty = False
        if new is not None and recovery_key(new) != self.key:
            self.attach(new, self.capture)  # removes the old key's files, takes the new lock
        else:
            self.discard()

    def discard(self) -> None:
        """Remove the open document's recovery file (if this editor wrote it)."""
        if self.key is not None and self._owns_file:
            _remove_files(self.directory, self.key)
        self._owns_file = False

    def stop(self) -> None:
        self._debounce.stop()
        self._periodic.stop()

    def close(self) -> None:
        """The window closed normally (saved or discarded): remove the recovery
        file, release the lock, write nothing more."""
        self.stop()
        self.active = False
        self._drop()

    # -- unexpected exceptions ---------------------------------------------------------

    def wrap_exception_hook(self) -> None:
        """Make `sys.excepthook` write the recovery file (if there are edits not yet
        in it) first, then do what it did."""
        previous = sys.excepthook

        def hook(kind, value, tb) -> None:
            try:
                self.save_if_dirty()
            except Exception:  # noqa: BLE001 - the report below must still happen
                pass
            previous(kind, value, tb)

        sys.excepthook = hook


class RecoveryDialog(QDialog):
    """The recoveries left by a DASKEL that did not end normally, one row each
    (document, folder, last autosave, movements) with Restore / Discard; buttons
    to restore or discard all at once, and (with `later`) to decide at the next start."""

    COLUMNS = ("Document", "Where", "Last autosave", "Movements", "Choice")

    def __init__(
        self, entries: list[Recovery], parent: QWidget | None = None, later: bool = True
    ) -> None:
        super().__init__(parent)
        self.setObjectName("recoveryDialog")
        self.setWindowTitle("DASKEL: recover unsaved work")
        self.entries = entries
        self._all: bool | None = None
        n = len(entries)
        text = QLabel(
            "DASKEL did not close normally. "
            + (
                f"These {n} documents have changes that were not saved."
                if n > 1
                else "This document has changes that were not saved."
            )
            + "\nRestore opens a document as it was at its last autosave; the file on disk"
            " changes only when you save it. Discard deletes the recovered copy.",
            self,
        )
        text.setWordWrap(True)
        self.table = QTableWidget(n, len(self.COLUMNS), self)
        self.table.setObjectName("recoveryTable")
        self.table.setHorizontalHeaderLabels(self.COLUMNS)
        self.table.verticalHeader().hide()
        self.table.setSelectionMode(QAbstractItemView.SelectionMode.NoSelection)
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.choice_boxes: list[QComboBox] = []
        for row, entry in enumerate(entries):
            cells = [
                entry.name,
                entry.where,
                _time_text(entry.saved_at),
                str(entry.movements) if entry.readable else "cannot be read",
            ]
            for column, value in enumerate(cells):
                item = QTableWidgetItem(value)
                item.setToolTip(entry.error or str(entry.document or entry.capture or entry.file))
                self.table.setItem(row, column, item)
            box = QComboBox(self.table)
            box.addItems(["Restore", "Discard"])
            if not entry.readable:
                box.setCurrentIndex(1)
                box.setEnabled(False)
            self.table.setCellWidget(row, len(cells), box)
            self.choice_boxes.append(box)
        header = self.table.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(1, QHeaderView.ResizeMode.Stretch)
        self.table.setMinimumWidth(720)
        row_height = QComboBox().sizeHint().height() + 4
        self.table.verticalHeader().setDefaultSectionSize(row_height)
        self.table.setFixedHeight(
            header.sizeHint().height() + row_height * min(n, 8) + 2 * self.table.frameWidth()
        )

        buttons = QDialogButtonBox(self)
        self.restore_all_button = QPushButton("Restore all", self)
        self.discard_all_button = QPushButton("Discard all", self)
        buttons.addButton(self.restore_all_button, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.addButton(self.discard_all_button, QDialogButtonBox.ButtonRole.ActionRole)
        self.ok_button = buttons.addButton(QDialogButtonBox.StandardButton.Ok)
        self.ok_button.setText("Apply")
        self.ok_button.setDefault(True)
        self.later_button = None
        if later:
            self.later_button = QPushButton("Decide at the next start", self)
            buttons.addButton(self.later_button, QDialogButtonBox.ButtonRole.RejectRole)
            self.later_button.clicked.connect(self.reject)
        if n == 1:  # one document: its buttons say what they do to it
            self.restore_all_button.setText("Restore")
            self.discard_all_button.setText("Discard")
            self.restore_all_button.setDefault(True)
            self.ok_button.hide()
            self.table.hideColumn(len(self.COLUMNS) - 1)
        self.restore_all_button.clicked.connect(lambda: self._choose_all(True))
        self.discard_all_button.clicked.connect(lambda: self._choose_all(False))
        self.ok_button.clicked.connect(self.accept)

        layout = QVBoxLayout(self)
        layout.addWidget(text)
        layout.addWidget(self.table)
        layout.addWidget(buttons)

    def _choose_all(self, restore: bool) -> None:
        for box in self.choice_boxes:
            if box.isEnabled():
                box.setCurrentIndex(0 if restore else 1)
        self.accept()

    def choose(self, row: int, restore: bool) -> None:
        """Set one row's choice (what its combo box does)."""
        if self.choice_boxes[row].isEnabled():
            self.choice_boxes[row].setCurrentIndex(0 if restore else 1)

    def choices(self) -> list[bool]:
        """True (restore) or False (discard), per entry."""
        return [box.currentIndex() == 0 and box.isEnabled() for box in self.choice_boxes]


def ask_recoveries(
    parent: QWidget | None, entries: list[Recovery], later: bool = True
) -> list[bool] | None:
    """Ask what to do with each recovery: True restore, False discard, per entry;
    None: decide at the next start (only offered with `later`; without it, closing
    the dialog restores, which loses nothing)."""
    dialog = RecoveryDialog(entries, parent, later=later)
    accepted = dialog.exec() == QDialog.DialogCode.Accepted
    if not accepted:
        return None if later else [e.readable for e in entries]
    return dialog.choices()


def _time_text(seconds: float) -> str:
    when = datetime.datetime.fromtimestamp(seconds)
    if when.date() == datetime.date.today():
        return when.strftime("today %H:%M:%S")
    return when.strftime("%Y-%m-%d %H:%M:%S")


def _seconds(value: object, default: float) -> float:
    try:
        seconds = float(value)  # QSettings gives text from an ini file
    except (TypeError, ValueError):
        return default
    return seconds if seconds > 0 else default
