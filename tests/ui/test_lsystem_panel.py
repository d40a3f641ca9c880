"""The L-system panel: the pose at the cursor as the paper's L-system text."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QFontInfo, QGuiApplication

from daskel_app.notation.ew.lsystem import LSystem, format_lsystem
from daskel_app.notation.score import Movement, Score
from daskel_app.ui.lsystem_panel import LSystemPanel


def _lsystem(**deltas) -> str:
    """The text of an L-system with the given δ_i (XYZ degrees), the rest zero."""
    d = np.zeros((18, 3))
    for key, xyz in deltas.items():
        d[int(key[1:]) - 1] = xyz
    return format_lsystem(LSystem(d))


# by hand (docs/ew.md): an upper arm forward middle is ^90 from hanging, to the
# left side /90 (left arm), to the right side \90 (right arm)
ARMS_FORWARD = _lsystem(d2=(90, 0, 0), d6=(90, 0, 0))
LEFT_SIDE_RIGHT_FORWARD = _lsystem(d2=(0, 0, 90), d6=(90, 0, 0))
ZERO = _lsystem()
HALF_WAY = _lsystem(d2=(45, 0, 0), d6=(45, 0, 0))


@pytest.fixture
def score() -> Score:
    return Score(
        "arms",
        movements=[
            Movement("upper_arm_left", 11, 0.0, 1.0),
            Movement("upper_arm_right", 11, 0.0, 1.0),
        ],
    )


@pytest.fixture
def panel(qtbot, score):
    p = LSystemPanel()
    qtbot.addWidget(p)
    p.show()
    qtbot.waitExposed(p)
    p.set_score(score)
    p.set_beat(1.0)
    qtbot.waitUntil(lambda: p.text() == ARMS_FORWARD)
    return p


def test_the_panel_shows_the_pose_at_the_beat_as_read_only_monospace_text(panel):
    assert panel.text() == ARMS_FORWARD
    assert panel.text_edit.isReadOnly()
    assert QFontInfo(panel.text_edit.font()).fixedPitch()
    assert panel.objectName() == "lsystemDock"


def test_seeking_shows_the_pose_at_the_new_beat(qtbot, panel):
    panel.set_beat(0.0)  # before the arms move: the zero position
    qtbot.waitUntil(lambda: panel.text() == ZERO)
    panel.set_beat(0.5)  # half way to forward middle: the paper's figure 5
    qtbot.waitUntil(lambda: panel.text() == HALF_WAY)
    panel.set_beat(3.0)  # held after the symbols end
    qtbot.waitUntil(lambda: panel.text() == ARMS_FORWARD)


def test_an_edit_of_the_score_changes_the_text(qtbot, panel, score):
    score.replace(
        Movement("upper_arm_left", 11, 0.0, 1.0), Movement("upper_arm_left", 17, 0.0, 1.0)
    )
    qtbot.waitUntil(lambda: panel.text() == LEFT_SIDE_RIGHT_FORWARD)
    # another document: its edits are the ones shown now
    other = Score("empty")
    panel.set_score(other)
    qtbot.waitUntil(lambda: panel.text() == ZERO)
    other.add(Movement("upper_arm_left", 17, 0.0, 1.0))
    qtbot.waitUntil(lambda: panel.text() == _lsystem(d2=(0, 0, 90)))


def test_a_new_starting_position_shows_even_though_no_listener_is_told(qtbot, panel, score):
    panel.set_beat(0.0)
    qtbot.waitUntil(lambda: panel.text() == ZERO)
    # a Score tells its listeners of movements only, not of its starting position
    score.starting_position.update({"upper_arm_left": 11, "upper_arm_right": 11})
    panel.set_beat(0.0)  # before the arms' symbols arrive: the starting position
    qtbot.waitUntil(lambda: panel.text() == ARMS_FORWARD)


def test_a_burst_of_seeks_is_answered_by_one_update(qtbot, panel):
    before = panel.updates
    for i in range(200):  # as playback or a drag would: the pose changes many times
        panel.set_beat(0.5 if i % 2 else 1.0)
    panel.set_beat(0.0)
    qtbot.waitUntil(lambda: panel.text() == ZERO)
    qtbot.wait(3 * 40)
    assert panel.updates == before + 1


def test_copy_puts_the_text_on_the_clipboard(qtbot, panel):
    QGuiApplication.clipboard().clear()
    qtbot.mouseClick(panel.copy_button, Qt.MouseButton.LeftButton)
    assert QGuiApplication.clipboard().text() == ARMS_FORWARD
