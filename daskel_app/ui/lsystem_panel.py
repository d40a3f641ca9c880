"""LSystemPanel: a dock showing the pose at the current beat as an L-system string.

The text is `format_lsystem` of the Labanotation pose at the transport's
beat as the dancer moves through it (`engine.laban_lsystem.ScorePoses.moving`:
where the symbols have arrived, exactly the codes' directions; between, where
Laban2Skel's tracks have the parts), read-only and monospace, with a button
that copies it (it is a valid `.lsys` file). The window calls `set_score` when
a document opens and `set_beat` whenever the time moves; edits of the Score
arrive through its listener. All three only schedule an update: a
single-shot timer (`UPDATE_MS`) runs it once for any burst of calls, the
Score's tracks are read again only for the parts an edit touched, and the
string is rebuilt only when the pose changed. Nothing is computed while the
dock is hidden.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QTimer, Slot
from PySide6.QtGui import QFontDatabase, QGuiApplication
from PySide6.QtWidgets import (
    QDockWidget,
    QHBoxLayout,
    QLabel,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from daskel_app.engine.laban_lsystem import LabanPose, ScorePoses, pose_to_lsystem
from daskel_app.notation.ew.lsystem import format_lsystem
from daskel_app.notation.score import Score, ScoreChange

#: Milliseconds from the first request to the update that answers all requests since.
UPDATE_MS = 40


class LSystemPanel(QDockWidget):
    """The pose at the current beat as the paper's L-system (docs/ew.md)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__("L-system pose", parent)
        self.setObjectName("lsystemDock")
        body = QWidget(self)
        layout = QVBoxLayout(body)
        layout.setContentsMargins(4, 2, 4, 4)
        self.text_edit = QPlainTextEdit(body)
        self.text_edit.setObjectName("lsystemText")
        self.text_edit.setReadOnly(True)
        self.text_edit.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        self.text_edit.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        self.text_edit.setToolTip(
            "The dancer's pose at the cursor (gesture parts, body-facing) as the "
            "L-system of Eshkol-Wachman notation; a valid .lsys file"
        )
        row = QHBoxLayout()
        self.beat_label = QLabel("", body)
        self.copy_button = QPushButton("Copy", body)
        self.copy_button.setToolTip("Copy the L-system text to the clipboard")
        self.copy_button.clicked.connect(self.copy)
        row.addWidget(self.beat_label, 1)
        row.addWidget(self.copy_button)
        layout.addLayout(row)
        layout.addWidget(self.text_edit, 1)
        self.setWidget(body)

        self.updates = 0  # how many times the text was rebuilt (a pose changed)
        self._score: Score | None = None
        self._poses: ScorePoses | None = None
        self._changed: set[str] = set()  # parts edited since the last update
        self._start: dict[str, int] = {}  # the starting position the poses were read with
        self._beat = 0.0
        self._key: bytes | None = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(UPDATE_MS)
        self._timer.timeout.connect(self.refresh)
        self.visibilityChanged.connect(lambda visible: visible and self._schedule())

    # -- what the window calls ---------------------------------------------------------

    def set_score(self, score: Score) -> None:
        """Show the poses of `score` (it is listened to for edits)."""
        if self._score is not None:
            self._score.remove_listener(self._score_changed)
        self._score = score
        score.add_listener(self._score_changed)
        self._poses = None
        self._changed = set()
        self._schedule()

    def set_beat(self, beat: float) -> None:
        """Show the pose at `beat` (beats)."""
        self._beat = max(float(beat), 0.0)
        self._schedule()

    def text(self) -> str:
        return self.text_edit.toPlainText()

    @Slot()
    def copy(self) -> None:
        QGuiApplication.clipboard().setText(self.text())

    # -- updating ----------------------------------------------------------------------

    def _score_changed(self, change: ScoreChange) -> None:
        self._changed |= change.parts
        self._schedule()

    def _schedule(self) -> None:
        if not self._timer.isActive():
            self._timer.start()

    @Slot()
    def refresh(self) -> None:
        """Bring the text up to date now (the timer calls it)."""
        self._timer.stop()
        if self._score is None or not self.isVisible():
            return
        start = self._score.starting_position  # its edits tell no listener
        if self._poses is None or start != self._start:
            self._poses = ScorePoses(self._score)
            self._start = dict(start)
        elif self._changed:
            self._poses.update(self._changed)  # only the tracks the edits touched
        self._changed = set()
        pose = self._poses.moving(self._beat)
        self.beat_label.setText(f"Pose at beat {self._beat:.2f}")
        key = _pose_key(pose)
        if key == self._key:
            return
        self._key = key
        text = format_lsystem(pose_to_lsystem(pose))
        if text != self.text_edit.toPlainText():
            bar = self.text_edit.verticalScrollBar()
            scroll = bar.value()
            self.text_edit.setPlainText(text)
            bar.setValue(scroll)
        self.updates += 1


def _pose_key(pose: LabanPose) -> bytes:
    """The pose as bytes: equal for equal directions and twists."""
    names = sorted(pose.directions)
    values = [np.asarray(pose.directions[n], dtype=float) for n in names]
    values.append(np.array([pose.twists.get(n, 0.0) for n in names]))
    return np.concatenate(values).tobytes()
