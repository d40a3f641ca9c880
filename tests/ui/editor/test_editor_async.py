"""The editor's live re-solve in a worker, and cancelling a motion's opening,
under a real display (Xvfb in the test command).

The checks live in editor_async_checks.py and run in one subprocess on the xcb
platform, like test_editor.py's (harness.py).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.ui.editor.harness import run_checks

CHECKS = Path(__file__).with_name("editor_async_checks.py")
NAMES = [
    "test_rapid_edits_end_showing_a_full_solve_of_the_last_score",
    "test_a_changed_step_moves_the_later_frames_along_in_the_figure",
    "test_results_are_shown_in_order_and_a_stale_one_never",
    "test_a_solve_of_a_closed_document_never_reaches_the_next",
    "test_a_long_score_is_solved_off_the_gui_thread",
    "test_until_a_long_score_is_solved_the_viewport_shows_no_dancer_not_the_last_pose",
    "test_a_short_score_is_solved_at_once",
    "test_cancelling_a_motion_open_stops_the_work_and_keeps_the_document",
    "test_a_long_score_file_is_read_in_a_worker_while_the_document_stays",
    "test_a_bad_long_score_file_gets_the_error_and_the_document_stays",
    "test_a_closed_long_document_is_freed_by_reference_counting",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_checks(CHECKS, tmp_path_factory.mktemp("editor-async"))


@pytest.mark.parametrize("name", NAMES)
def test_live_editing_on_the_display(results, name):
    cases, log = results
    assert name in cases, f"the check did not run:\n{log}"
    assert cases[name] is None, cases[name]
