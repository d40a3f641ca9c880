"""The properties panel: blank when nothing (or several) is selected, the movement otherwise."""

from daskel_app.notation.score import Movement
from daskel_app.ui.staff.properties import MovementPanel


def test_with_nothing_selected_the_fields_are_blank_and_disabled():
    panel = MovementPanel()
    panel.show_movement(Movement("upper_arm_right", 20, 1.5, 2.0))
    panel.show_movement(None)  # the selection was cleared
    assert panel.part_box.currentText() == "" and panel.code_box.currentText() == ""
    assert panel.start_box.text().strip() == "beats"  # no number: only the suffix
    assert panel.duration_box.text().strip() == "beats"
    assert not any(
        b.isEnabled() for b in (panel.part_box, panel.code_box, panel.start_box, panel.duration_box)
    )


def test_a_selected_movement_is_shown_again_after_a_blank_and_edits_emit():
    panel = MovementPanel()
    m = Movement("support_left", 11, 0.0, 1.0)
    panel.show_movement(m)
    panel.show_movement(None)
    panel.show_movement(m)  # the same values as before the blank: the text comes back
    assert panel.start_box.text() == "0.000 beats" and panel.duration_box.text() == "1.000 beats"
    assert panel.part_box.currentData() == "support_left" and panel.code_box.currentData() == 11
    edits = []
    panel.edited.connect(lambda old, new: edits.append((old, new)))
    panel.duration_box.setValue(2.0)
    assert edits == [(m, Movement("support_left", 11, 0.0, 2.0))]
