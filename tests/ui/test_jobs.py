"""Background jobs: results on the GUI thread, progress, and a cancel that stops the work."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from daskel_app import api
from daskel_app.engine.skel2laban.notate import motion_to_score
from daskel_app.notation.formats import load_score
from daskel_app.skeleton import kinect
from daskel_app.skeleton.bvh import read_bvh
from daskel_app.ui.jobs import start_job

ROOT = Path(__file__).parents[2]
KINECT = ROOT.parent / "shared" / "data" / "labanotation-suite" / "kinect" / "Ges01_wavehand.csv"


class Outcome:
    def __init__(self) -> None:
        self.done: list = []
        self.errors: list = []
        self.stopped = 0
        self.progress: list[tuple[str, float]] = []

    def start(self, fn, **kw):
        kw.setdefault("on_stopped", self._stopped)
        return start_job(fn, self.done.append, self.errors.append, **kw)

    def _stopped(self) -> None:
        self.stopped += 1


def test_a_job_hands_its_result_to_the_gui_thread(qtbot):
    out = Outcome()
    job = out.start(lambda: threading.current_thread() is threading.main_thread())
    qtbot.waitUntil(lambda: job.finished)
    assert out.done == [False]  # it ran in a worker, and its result came back


def test_cancel_stops_a_cancellable_job_at_its_next_check(qtbot):
    out = Outcome()
    reached, go = threading.Event(), threading.Event()
    steps: list[int] = []

    def work(control):
        for i in range(1000):
            control.progress("counting", i / 1000)
            steps.append(i)
            if i == 5:
                reached.set()
                go.wait(10)
        return "finished"

    job = out.start(work, cancellable=True)
    assert reached.wait(10)
    job.cancel()
    go.set()
    qtbot.waitUntil(lambda: job.finished)
    assert steps == list(range(6))  # the check after step 5 unwound it
    assert job.stopped_early and out.stopped == 1
    assert out.done == [] and out.errors == []


def test_a_job_that_cannot_stop_runs_on_and_its_result_is_dropped(qtbot):
    out = Outcome()
    go = threading.Event()
    ran: list[bool] = []

    def work():
        go.wait(10)
        ran.append(True)
        return 1

    job = out.start(work)
    job.cancel()
    go.set()
    qtbot.waitUntil(lambda: job.finished)
    assert ran == [True] and out.done == [] and not job.stopped_early


def test_progress_reaches_the_gui_thread_stage_by_stage(qtbot):
    out = Outcome()

    def work(control):
        for stage in ("reading", "notating"):
            for k in range(3):
                control.progress(stage, k / 2)
        return "ok"

    job = out.start(work, cancellable=True, on_progress=lambda *a: out.progress.append(a))
    qtbot.waitUntil(lambda: job.finished)
    assert out.done == ["ok"]
    stages = [s for s, _ in out.progress]
    assert stages[0] == "reading" and stages[-1] == "notating"
    assert stages == sorted(stages, key=["reading", "notating"].index)
    assert ("notating", 1.0) in out.progress  # a stage's end is always told


def test_an_error_in_a_job_reaches_on_error(qtbot):
    out = Outcome()

    def work(control):
        control.check()
        raise ValueError("bad")

    job = out.start(work, cancellable=True)
    qtbot.waitUntil(lambda: job.finished)
    assert [str(e) for e in out.errors] == ["bad"] and not job.stopped_early


@pytest.fixture(scope="module")
def capture(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("jobs") / "walk.bvh"
    score = load_score(ROOT / "scores" / "two-step-walk.daskel.json")
    api.save_motion(api.score_to_motion(score), path)
    return path


def test_notating_reports_its_progress_up_to_the_end(capture):
    seen: list[float] = []
    motion_to_score(read_bvh(capture), progress=seen.append)
    assert seen[0] == 0.0 and seen[-1] == 1.0
    assert seen == sorted(seen) and len(seen) >= 4


def test_cancelling_stops_skel2laban_inside_its_work(qtbot, capture):
    motion = read_bvh(capture)
    out = Outcome()
    calls: list[float] = []

    def work(control):
        report = control.reporter("notating")

        def progress(fraction: float) -> None:
            calls.append(fraction)
            if fraction >= 0.5:
                control.cancel()  # as the dialog's Cancel would (Job.cancel), mid-way
            report(fraction)

        return motion_to_score(motion, progress=progress)

    job = out.start(work, cancellable=True)
    qtbot.waitUntil(lambda: job.finished)
    assert job.stopped_early and out.done == [] and out.errors == []
    assert calls[-1] == 0.5  # no step after the one where it was cancelled


def test_cancelling_stops_reading_a_kinect_capture(qtbot, monkeypatch):
    monkeypatch.setattr(kinect, "PROGRESS_LINES", 10)
    out = Outcome()
    calls: list[int] = []

    def work(control):
        report = control.reporter("reading")

        def progress(done: int, total: int) -> None:
            calls.append(done)
            if done >= 30:
                control.cancel()  # what Job.cancel does
            report(done, total)

        return kinect.read_kinect_csv(KINECT, progress=progress)

    job = out.start(work, cancellable=True)
    qtbot.waitUntil(lambda: job.finished)
    assert job.stopped_early and out.done == []
    assert calls == [10, 20, 30]  # it read no further than line 30 of 154


def test_reading_a_kinect_capture_reports_the_end(monkeypatch):
    seen: list[tuple[int, int]] = []
    motion = kinect.read_kinect_csv(KINECT, progress=lambda d, t: seen.append((d, t)))
    lines = len(KINECT.read_text(encoding="utf-8").splitlines())
    assert seen[-1] == (lines, lines) and motion.frame_count > 100
