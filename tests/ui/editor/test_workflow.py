"""The editor's file and playback workflow under a real display (Xvfb in the
test command): Export BVH (read back with bvhio), Export Picture, recent files
across a restart, drag and drop, looping a selection, the metronome, the speed
control and the measure:beat display, the exception hook, and the width the
staff gets.

The checks live in workflow_checks.py and run in one subprocess on the xcb
platform (see test_editor.py for why), with private configuration and data
directories so that QSettings, the log and the autosave never touch the user's.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.ui.editor.harness import run_checks

CHECKS = Path(__file__).with_name("workflow_checks.py")
NAMES = [
    "test_export_bvh_writes_the_chosen_fps_and_skeleton[default-names_from0-arm0-hips0]",
    "test_export_bvh_writes_the_chosen_fps_and_skeleton[file-names_from1-arm1-hips1]",
    "test_cancelling_an_export_stops_its_work_and_writes_nothing",
    "test_export_picture_draws_the_staff_to_a_png",
    "test_recent_files_are_newest_first_deduplicated_capped_and_kept",
    "test_a_missing_recent_file_gives_an_error_and_leaves_the_list",
    "test_a_dropped_score_opens",
    "test_a_bad_dropped_file_keeps_the_document_and_shows_the_error",
    "test_looping_a_selection_wraps_playback_inside_it",
    "test_the_metronome_clicks_once_a_beat_only_when_on",
    "test_at_double_speed_the_beat_advances_twice_as_fast",
    "test_the_display_shows_measure_and_beat",
    "test_an_exception_in_a_slot_autosaves_logs_reports_and_keeps_the_document",
    "test_every_staff_column_is_visible_and_the_viewport_takes_the_rest[cha-cha]",
    "test_every_staff_column_is_visible_and_the_viewport_takes_the_rest[turning-sequence]",
    "test_every_staff_column_is_visible_and_the_viewport_takes_the_rest[port-de-bras]",
    "test_every_staff_column_is_visible_and_the_viewport_takes_the_rest[two-step-walk]",
]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    return run_checks(CHECKS, tmp_path_factory.mktemp("workflow"))


@pytest.mark.parametrize("name", NAMES)
def test_editor_workflow_on_the_display(results, name):
    cases, log = results
    assert name in cases, f"the check did not run:\n{log}"
    assert cases[name] is None, cases[name]
