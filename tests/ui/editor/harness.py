"""Running window checks in a subprocess on the xcb platform (an OpenGL widget
cannot live on the offscreen platform the other UI tests use, and one process
has one Qt platform), with private configuration and data directories so that
QSettings and the autosave never touch the user's."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[3]


def answer_dialogs(monkeypatch, errors: list[str]) -> None:
    """Make the editor's message boxes return at once in a check: the texts of
    error boxes (`QMessageBox.critical`, and boxes run with `exec`, such as an
    error with details or the unexpected-error box) go to `errors`, warnings
    (save before closing?) are answered Discard and an unexpected question
    Cancel, its text in `errors` too. A check that meets a dialog it did not
    expect then fails on its assertions, instead of waiting for a click until
    the run's timeout."""
    from PySide6.QtWidgets import QMessageBox

    def critical(parent, title, text, *a):
        errors.append(text)
        return QMessageBox.StandardButton.Ok

    def question(parent, title, text, *a):
        errors.append(f"unexpected question: {text}")
        return QMessageBox.StandardButton.Cancel

    def run(box):
        errors.append(box.text())
        return int(QMessageBox.StandardButton.Ok.value)

    monkeypatch.setattr(QMessageBox, "critical", staticmethod(critical))
    monkeypatch.setattr(QMessageBox, "question", staticmethod(question))
    monkeypatch.setattr(
        QMessageBox, "warning", staticmethod(lambda *a: QMessageBox.StandardButton.Discard)
    )
    monkeypatch.setattr(QMessageBox, "exec", run)


def run_checks(checks: Path, tmp: Path) -> tuple[dict[str, str | None], str]:
    """Run the pytest checks in `checks` under the display; each check's failure
    text (None when it passed) by name, and the tail of the run's output."""
    if not os.environ.get("DISPLAY"):
        pytest.skip("no DISPLAY: the editor's OpenGL view needs an X server (run under xvfb-run)")
    report = tmp / "report.xml"
    env = dict(
        os.environ,
        QT_QPA_PLATFORM="xcb",
        XDG_CONFIG_HOME=str(tmp / "config"),
        XDG_DATA_HOME=str(tmp / "data"),
    )
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "--noconftest",
            "-p",
            "no:cacheprovider",
            f"--junitxml={report}",
            f"--basetemp={tmp / 'checks'}",
            str(checks),
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    out: dict[str, str | None] = {}
    if report.exists():
        for case in ET.parse(report).getroot().iter("testcase"):
            problem = case.find("failure")
            if problem is None:
                problem = case.find("error")
            out[case.get("name")] = None if problem is None else (problem.text or "")[-4000:]
    return out, run.stdout[-3000:] + run.stderr[-2000:]
