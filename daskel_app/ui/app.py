"""The editor's entry: `run_editor(path=None, screenshot=None, beat=None) -> int`.

Sets the OpenGL surface format (3.3 core, depth 24) and context sharing before
the QApplication exists, installs an exception hook (a dialog, and a log in
the user's data directory: QStandardPaths.AppDataLocation/daskel.log), shows
the MainWindow (`start_editor`: first the recoveries left by a DASKEL that did
not end normally are offered, docs/reliability.md) and runs the event loop.
With `screenshot` it opens `path` (asking nothing, offering no recovery),
moves to `beat`, waits for the dancer to be drawn, saves a picture of the
whole window and exits.
"""

from __future__ import annotations

import datetime
import os
import sys
import traceback
from pathlib import Path

APP_NAME = "daskel"
ORGANISATION = "DASKEL"


def prepare_application():
    """The QApplication, made after the OpenGL defaults are set (or the running one)."""
    from PySide6.QtCore import QCoreApplication, Qt
    from PySide6.QtGui import QSurfaceFormat
    from PySide6.QtWidgets import QApplication

    from daskel_app.ui.viewport.widget import default_surface_format

    app = QApplication.instance()
    if app is not None:
        return app
    QSurfaceFormat.setDefaultFormat(default_surface_format())
    QCoreApplication.setAttribute(Qt.ApplicationAttribute.AA_ShareOpenGLContexts)
    QCoreApplication.setOrganizationName(ORGANISATION)
    QCoreApplication.setApplicationName(APP_NAME)
    app = QApplication(sys.argv[:1])
    app.setApplicationDisplayName("DASKEL")
    return app


def log_path() -> Path:
    """Where unexpected errors are logged: the user's data directory."""
    from PySide6.QtCore import QStandardPaths

    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".daskel") / "daskel.log"


def append_log(title: str, text: str) -> Path | None:
    """Add an entry to the log in the user's data directory; its path, or None
    when it cannot be written (the caller still shows its dialog)."""
    where = log_path()
    try:
        where.parent.mkdir(parents=True, exist_ok=True)
        with open(where, "a", encoding="utf-8") as f:
            f.write(f"--- {datetime.datetime.now().isoformat()} {title}\n{text}\n")
    except OSError:
        return None
    return where


def install_exception_hook(parent_of_dialogs=None, unattended: bool = False) -> None:
    """Unexpected exceptions in slots: logged to `log_path()` and shown in a dialog;
    `unattended` (a screenshot run: no one to close a dialog), one line on
    stderr and the process ends with status 2 instead of waiting."""

    def hook(kind, value, tb) -> None:
        text = "".join(traceback.format_exception(kind, value, tb))
        where = append_log("unexpected error", text)
        if unattended:
            details = f" (details in {where})" if where else ""
            sys.stderr.write(f"daskel: unexpected error: {kind.__name__}: {value}{details}\n")
            sys.stderr.flush()
            os._exit(2)
        sys.stderr.write(text)
        from PySide6.QtWidgets import QApplication, QMessageBox

        if QApplication.instance() is None:
            return
        box = QMessageBox(
            QMessageBox.Icon.Critical,
            "DASKEL: unexpected error",
            f"{kind.__name__}: {value}\n\nThe document is still open; save it under a new "
            f"name if in doubt." + (f"\n\nDetails were written to {where}." if where else ""),
            parent=parent_of_dialogs() if callable(parent_of_dialogs) else None,
        )
        box.setDetailedText(text)
        box.exec()

    sys.excepthook = hook


_WINDOWS: list = []  # the editor's windows: Qt does not keep a parentless window alive


def open_windows() -> list:
    """The editor windows of this process that are still open."""
    return [w for w in _WINDOWS if w.isVisible()]


def new_window():
    """A new editor window, shown (offset from the last one), whose document is
    autosaved first when an unexpected exception reaches the top."""
    from PySide6.QtCore import QPoint

    from daskel_app.ui.main_window import MainWindow

    window = MainWindow()
    window.autosave.wrap_exception_hook()  # the recovery file is written first
    others = open_windows()
    _WINDOWS[:] = [*others, window]
    if others:
        window.move(others[-1].pos() + QPoint(40, 40))
    window.show()
    return window


def start_editor(path: str | Path | None = None, offer_recoveries: bool = True):
    """The editor's first window, shown. First, every recovery file left by a
    DASKEL that did not end normally (`autosave.find_recoveries`: none of a
    running editor) is offered in one dialog; then `path` is opened.

    Who shows what: a restored copy of `path` goes to the first window, else
    `path` does; restored documents go to the first window while it has
    nothing else, the others to new windows (one document a window). Discarded
    ones are deleted; with "decide at the next start" all are kept. Returns the
    first window (all of them: `open_windows()`)."""
    from daskel_app.ui.autosave import ask_recoveries, find_recoveries

    window = new_window()
    entries = find_recoveries(window.autosave.directory) if offer_recoveries else []
    choices = ask_recoveries(window, entries) if entries else None
    restore = []
    for entry, choice in zip(entries, choices or [None] * len(entries), strict=True):
        if choice is None:
            entry.release()
        elif choice:
            restore.append(entry)
        else:
            entry.discard()
    target = Path(path).resolve() if path else None
    own = next((e for e in restore if target is not None and e.document == target), None)
    if own is not None:
        restore.remove(own)
        window.restore(own)
    elif path:
        window.open_path(path, ask=False)
    elif restore:
        window.restore(restore.pop(0))
    for entry in restore:
        new_window().restore(entry)
    return window


def grab_window(window, out: str | Path) -> bool:
    """Save a picture of the whole window (the 3-D view included)."""
    return window.grab().save(str(out))


def wait_for_frame(window, timeout_ms: int = 5000) -> None:
    """Process events until the viewport drew a frame (or the timeout)."""
    from PySide6.QtCore import QEventLoop, QTimer

    loop = QEventLoop()
    window.viewport.frameRendered.connect(loop.quit)
    QTimer.singleShot(timeout_ms, loop.quit)
    window.viewport.update()
    loop.exec()
    window.viewport.frameRendered.disconnect(loop.quit)


def has_display() -> bool:
    """Whether Qt can open a window here (an X or Wayland display, or a platform
    chosen explicitly with QT_QPA_PLATFORM)."""
    return any(os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM"))


def run_editor(
    path: str | None = None, screenshot: str | None = None, beat: float | None = None
) -> int:
    """Open the editor (on `path`); with `screenshot`, save the window's picture and exit.

    Returns the exit status: 0, or 2 when the file cannot be opened for a screenshot
    or there is no display to open a window on."""
    if not has_display():
        sys.stderr.write(
            "daskel: the editor needs a display; on a machine without one run it under "
            'Xvfb: xvfb-run -a -s "-screen 0 1280x800x24" daskel edit ...\n'
        )
        return 2
    app = prepare_application()
    from PySide6.QtCore import QEventLoop, QTimer
    from PySide6.QtWidgets import QApplication

    from daskel_app.ui.main_window import is_motion_file

    install_exception_hook(
        lambda: QApplication.activeWindow() or (open_windows() or [None])[0],
        unattended=bool(screenshot),
    )
    if not screenshot:
        start_editor(path)
        return app.exec()
    window = start_editor(None, offer_recoveries=False)
    window.unattended = True  # no questions: no recovery offered, nothing asked
    if path:
        errors: list[str] = []
        loop = QEventLoop()

        def error(title: str, text: str, details: str = "") -> None:  # no dialogs
            errors.append(text)
            loop.quit()  # a motion that cannot be opened: no need to wait on

        window._error = error
        window.documentReady.connect(loop.quit)
        opened = window.open_path(path, ask=False)
        if opened and is_motion_file(path):
            QTimer.singleShot(120_000, loop.quit)
            loop.exec()  # a motion: wait for its notation
        if errors or not opened:
            print(f"daskel: {errors[0] if errors else path}", file=sys.stderr)
            return 2
    window.seek(beat or 0.0)
    wait_for_frame(window)
    for _ in range(5):
        app.processEvents()
    if not grab_window(window, screenshot):
        print(f"daskel: {screenshot}: cannot write the picture", file=sys.stderr)
        return 2
    print(f"{screenshot}: {window.width()} × {window.height()} window")
    window._unsaved_new = False
    window.undo_stack.setClean()
    window.close()
    return 0
