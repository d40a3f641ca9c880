"""Autosave and crash recovery in the editor window, under a real display (Xvfb).

A crash is an editor process killed with SIGKILL after it autosaved; the next
start is `app.start_editor`, its recovery dialog answered from a QTimer.
The checks live in recovery_checks.py and run in one subprocess on the xcb
platform (an OpenGL widget cannot live on the offscreen platform that the
other UI tests use; one process has one Qt platform), with a private
configuration directory so that QSettings does not touch the user's.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.ui.editor.harness import run_checks

CHECKS = Path(__file__).with_name("recovery_checks.py")
NAMES = [
    "test_the_next_start_offers_every_recovery_a_crash_left",
    "test_a_restored_score_leaves_its_file_untouched_until_saved",
    "test_a_notated_capture_comes_back_with_its_comparison",
    "test_restoring_a_capture_shows_its_progress_and_cancel_keeps_the_notation",
    "test_a_notated_capture_is_autosaved_before_any_edit",
    "test_a_notated_capture_whose_file_is_gone_comes_back_without_it",
    "test_an_untitled_document_killed_after_edits_is_restored_with_its_movements",
    "test_a_file_named_at_start_opens_in_the_first_window_and_restored_ones_in_others",
    "test_a_restored_copy_of_the_file_named_at_start_is_in_the_first_window",
    "test_deciding_later_keeps_every_recovery_for_the_next_start",
    "test_discard_all_deletes_every_recovered_copy",
    "test_a_running_editors_recovery_is_neither_offered_nor_deleted",
    "test_a_document_open_in_another_window_is_refused_too",
    "test_closing_normally_leaves_no_recovery",
    "test_an_unexpected_exception_autosaves_before_the_report",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_checks(CHECKS, tmp_path_factory.mktemp("recovery"))


@pytest.mark.parametrize("name", NAMES)
def test_recovery_in_the_editor_window(results, name):
    cases, log = results
    assert name in cases, f"the check did not run:\n{log}"
    assert cases[name] is None, cases[name]
