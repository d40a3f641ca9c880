"""The editor window under a real display (Xvfb in the test command).

The checks live in editor_checks.py and run in one subprocess on the xcb
platform (an OpenGL widget cannot live on the offscreen platform that the
other UI tests use; one process has one Qt platform), with a private
configuration directory so that QSettings does not touch the user's.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.ui.editor.harness import run_checks

CHECKS = Path(__file__).with_name("editor_checks.py")
NAMES = [
    "test_opening_a_score_shows_it",
    "test_an_edit_on_the_staff_changes_the_dancer",
    "test_the_title_marks_a_modified_score",
    "test_space_plays_and_the_cursor_advances",
    "test_dragging_the_staff_cursor_scrubs_the_dancer",
    "test_the_timeline_slider_scrubs_the_staff_and_the_dancer",
    "test_saving_and_reopening_gives_the_edited_score",
    "test_a_bad_file_leaves_the_document_open_with_an_error",
    "test_an_error_with_details_is_shown_and_the_document_stays",
    "test_closing_a_modified_score_asks_to_save",
    "test_a_motion_opens_with_its_notation_and_the_comparison",
    "test_a_kinect_capture_opens_with_its_notation_its_ghost_and_the_comparison",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_checks(CHECKS, tmp_path_factory.mktemp("editor"))


@pytest.mark.parametrize("name", NAMES)
def test_editor_window_on_the_display(results, name):
    cases, log = results
    assert name in cases, f"the check did not run:\n{log}"
    assert cases[name] is None, cases[name]
