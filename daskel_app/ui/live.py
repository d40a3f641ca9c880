"""The live re-solve, off the GUI thread (docs/editor.md, "Threading").

The editor's Score lives on the GUI thread, where the staff and the undo
commands edit it. The engine's LiveSession lives with a private *mirror* of
it, which only a worker job touches:

- on an edit the GUI thread takes a snapshot of the score (`snapshot_of`:
  O(movements), the immutable movements shared) and hands it to a job;
- the job brings the mirror to the snapshot with `Score.assign`, which tells
  the session only the movements that differ, calls `LiveSession.update()`
  (or solves everything again when the tempo, metre or starting position
  changed), brings the viewport's figure up to date (forward kinematics of the
  frames whose rotations changed; a frame only moved along is translated), and
  returns a `LiveResult` of *copies*: the session writes its Motion's arrays in
  place, and the GUI thread never reads an array a worker may write;
- one job runs at a time; edits that arrive meanwhile are coalesced into one
  follow-up job, on a snapshot taken when it starts; a result is shown only if
  it is newer than the one on screen (results come back in order, and a
  document's results never outlive it: `close()` drops them).

The opening solve of a short score (`is_short`: the cha-cha) runs on the GUI
thread, so the dancer is there when the window first paints, and so do its
edits while its last solve took at most `INLINE_SECONDS` (~20 ms an edit on
the cha-cha): a worker would only make the solve wait for the GUI thread's
share of the GIL (painting the staff), and the edit would reach the screen
later. Everything else runs in the worker (`in_worker=False` runs all of it
on the GUI thread, for benchmarks and comparisons).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QTimer

from daskel_app.errors import DaskelError
from daskel_app.notation.score import Score
from daskel_app.skeleton.motion import Motion, PositionMotion
from daskel_app.ui.jobs import Job, JobControl, start_job

FPS = 30.0
# A short score, at most INLINE_MOVEMENTS movements and INLINE_FRAMES frames, is
# solved on the GUI thread when it is opened (the cha-cha, 10 and 136: ~30 ms for
# all of it; a busy 10-second score, 170 and 331, takes ~80), and so are its
# edits while its last solve took at most INLINE_SECONDS of CPU (the cha-cha:
# ~20 ms; with the paint after it, the GUI thread stays well under 50 ms).
INLINE_MOVEMENTS = 16
INLINE_FRAMES = 600
INLINE_SECONDS = 0.025
# a step deferred to a later turn of the event loop runs this many ms later: a
# timer, so that the timers and input waiting meanwhile are served in between (a
# 0 ms single shot is a posted event, run in the same batch as the paint before it)
TURN_MS = 2


def is_short(score: Score, fps: float = FPS, movements: int = INLINE_MOVEMENTS) -> bool:
    """Whether solving all of `score` is quick: few movements over few frames."""
    frames = score.length_beats * score.seconds_per_beat * fps
    return len(score) <= movements and frames <= INLINE_FRAMES


def build_session(
    score: Score, capture=None, fps: float = FPS, check: Callable[[], None] | None = None
):
    """The engine session for `score`: on the capture's own skeleton when it is a
    BVH whose body parts can be mapped, else on the default dancer. `check` is
    called between the stages of its solve (a Cancel raises there)."""
    from daskel_app.engine.session import LiveSession

    skeleton = None
    if capture is not None and hasattr(capture, "skeleton"):
        from daskel_app.skeleton.dancer import map_parts

        try:
            map_parts(capture.skeleton)
            skeleton = capture.skeleton
        except DaskelError:
            skeleton = None
    return LiveSession(score, skeleton=skeleton, fps=fps, check=check)


_start_up_frozen = False


def freeze_start_up_heap() -> None:
    """Once per process, when the first window exists: keep the garbage collector
    off everything start-up made (`gc.freeze`: the modules, classes and functions
    of Python, numpy, scipy, Qt and DASKEL, the window's wrappers), which lives
    as long as the process anyway.

    A full collection walks every tracked object with the GIL held, in
    whichever thread it strikes: with the start-up heap in it (~120,000
    objects) that is ~50 ms, with a 5-minute score open ~70–100 ms; without it
    a few ms, the open document's objects included (measured: 2–5 ms with the
    5-minute score and the comparison's pyqtgraph open). Documents are never
    frozen: a closed one's objects go by reference counting, its cycles (if
    any) at the next collection. `gc.freeze` itself costs nothing (it moves
    the generations' lists)."""
    global _start_up_frozen
    import gc

    if _start_up_frozen:
        return
    import daskel_app.engine.session  # noqa: F401  (the first solve's: frozen with the rest)

    gc.freeze()
    _start_up_frozen = True


def snapshot_of(score: Score) -> Score:
    """A copy of `score` to hand to a worker (header, starting position, movements)."""
    snapshot = Score()
    snapshot.assign(score)
    return snapshot


@dataclass(frozen=True)
class LiveResult:
    """What one solve gave, owned by the GUI thread (nothing in it is written later).

    revision: the edit count of the snapshot it solved. motion: the Motion
    (its own arrays). steps: footstep marks, `(position (3,), facing, side)`.
    report: the engine's UpdateReport. figure: the viewport's joints
    `(frames, joints', 3)` world metres as a PositionMotion (End Sites and the
    face marker included). ghost: the capture resampled at the motion's
    frames when they changed in number (else None: the one shown stands).
    seconds: the solve's CPU time in its thread (`time.thread_time`: what it
    costs, without the waits for the GIL that a worker's wall time has)."""

    revision: int
    motion: Motion
    steps: list
    report: object
    figure: PositionMotion
    ghost: PositionMotion | None
    seconds: float


class LiveState:
    """The worker's side: the mirror Score, its LiveSession and the figure kept
    in step with it. Not thread-safe: one job at a time uses it."""

    def __init__(
        self,
        snapshot: Score,
        capture=None,
        fps: float = FPS,
        check: Callable[[], None] | None = None,
        session=None,
    ) -> None:
        """`session`: one already solved that follows `snapshot`; else one is
        solved here."""
        self.mirror = snapshot  # this state's own: no one else holds it
        self.capture = capture
        self.fps = fps
        self._check = check or (lambda: None)
        if session is None:
            session = build_session(snapshot, capture, fps, self._check)
        self.session = session
        self._check()
        self._figure: np.ndarray | None = None
        self._parents: np.ndarray | None = None
        self._names: list[str] = []
        self._rotations: np.ndarray | None = None  # the arrays the figure shows
        self._root: np.ndarray | None = None
        self._ghost_frames = -1

    def solve(self, snapshot: Score | None, revision: int) -> LiveResult:
        """Bring the mirror to `snapshot` (None: as it is), re-solve, and the result."""
        start = time.thread_time()
        if snapshot is not None:
            mirror = self.mirror
            same_header = (
                mirror.tempo_bpm == snapshot.tempo_bpm
                and mirror.beats_per_measure == snapshot.beats_per_measure
                and mirror.starting_position == snapshot.starting_position
            )
            mirror.assign(snapshot)
            try:
                if self.session is None or not same_header:
                    # the session hears no header change: solve it all again
                    if self.session is not None:
                        self.session.close()
                    self.session = None
                    self.session = build_session(mirror, self.capture, self.fps, self._check)
                else:
                    self.session.update()
            except BaseException:
                if self.session is not None:
                    self.session.close()
                self.session = None  # half-updated: solved again next time
                raise
        return self.result(revision, start)

    def close(self) -> None:
        """The document went: the session stops following the mirror (which breaks
        their reference cycle, so both go by reference counting at once)."""
        if self.session is not None:
            self.session.close()

    def result(self, revision: int, start: float | None = None) -> LiveResult:
        """The session's state now, as copies the GUI thread can keep."""
        start = time.thread_time() if start is None else start
        session = self.session
        live = session.motion
        motion = Motion(
            live.skeleton,
            live.rotations.copy(),
            live.root_positions.copy(),
            live.fps,
            {j: t.copy() for j, t in live.translations.items()},
            live.frame_time,
        )
        self._update_figure(motion)
        self._check()
        figure = PositionMotion(list(self._names), self._parents, self._figure.copy(), motion.fps)
        steps = [
            (np.array(s.position, dtype=float), float(s.facing), s.side) for s in session.plan.steps
        ]
        ghost = None
        if self.capture is not None and motion.frame_count != self._ghost_frames:
            from daskel_app.ui.compare import ghost_of

            ghost = ghost_of(self.capture, motion)
            self._ghost_frames = motion.frame_count
        return LiveResult(
            revision,
            motion,
            steps,
            session.last_report,
            figure,
            ghost,
            time.thread_time() - start,
        )

    def _update_figure(self, motion: Motion) -> None:
        """The figure's joints for `motion`: forward kinematics again only for the
        frames whose rotations changed; a frame whose root alone moved is moved."""
        from daskel_app.ui.viewport.figure import motion_figure

        rotations, root = motion.rotations, motion.root_positions
        old_rotations, old_root = self._rotations, self._root
        if (
            self._figure is None
            or old_rotations.shape != rotations.shape
            or motion.translations  # a joint other than the root moves along too
        ):
            figure = motion_figure(motion)
            self._figure, self._parents, self._names = (
                figure.positions,
                figure.parents,
                figure.joint_names,
            )
        else:
            turned = np.any(rotations != old_rotations, axis=(1, 2))
            moved = ~turned & np.any(root != old_root, axis=1)
            if turned.any():
                frames = np.flatnonzero(turned)
                part = Motion(motion.skeleton, rotations[frames], root[frames], motion.fps)
                self._figure[frames] = motion_figure(part).positions
            if moved.any():
                # every joint is the root's translation plus what the rotations give
                self._figure[moved] += (root[moved] - old_root[moved])[:, None, :]
        self._rotations, self._root = rotations, root  # copies: no one writes them


class LiveSolver:
    """The GUI thread's side of the live re-solve of one document's score.

    It solves the score at once (on the GUI thread when it is short or
    `in_worker` is False, else in a job), or takes a `prepared` state and
    result (`solve_prepared`, run in a worker), or adopts a LiveSession
    `session` solved elsewhere for a score equal to `score`. Call `edited()`
    after every change of `score`; `on_result(LiveResult)` and
    `on_error(exception)` are called on the GUI thread. `close()` when the
    document goes: a job still running finishes, and its result is dropped."""

    def __init__(
        self,
        score: Score,
        on_result: Callable[[LiveResult], None],
        on_error: Callable[[BaseException], None],
        *,
        capture=None,
        fps: float = FPS,
        in_worker: bool = True,
        inline_movements: int = INLINE_MOVEMENTS,
        inline_seconds: float = INLINE_SECONDS,
        prepared: tuple[LiveState, LiveResult] | None = None,
        session=None,
    ) -> None:
        self.score = score
        self.capture = capture
        self.fps = fps
        self.in_worker = in_worker
        self.inline_seconds = inline_seconds
        self.inline_movements = inline_movements
        self.last_seconds = math.inf  # the last solve's CPU time
        self.on_result, self.on_error = on_result, on_error
        self.revision = 0  # edits seen
        self.shown = -1  # the revision of the last result handed on
        self.jobs = 0  # jobs started (each may cover several edits)
        self._state: LiveState | None = None
        self._adopted = None  # (snapshot, session): a session solved elsewhere, to adopt
        if session is not None:
            snapshot = snapshot_of(score)
            session.rebind(snapshot)  # from now on it follows the snapshot, the mirror
            self._adopted = (snapshot, session)
        self._job: Job | None = None
        self._again = False  # an edit came while a job ran
        self._closed = False
        if prepared is not None:  # solved in a worker before the score was shown
            self._show(*prepared)
        elif not in_worker or is_short(score, fps, inline_movements):
            self._inline()
        else:
            # the opening solve starts at the next event-loop pass, once the new
            # staff is drawn: painting it while a worker contends for the GIL
            # takes twice as long
            self._again = True
            QTimer.singleShot(0, self._start_opening)

    @property
    def busy(self) -> bool:
        """A job is running (or an edit waits for one)."""
        return self._job is not None or self._again

    def _start_opening(self) -> None:
        if not self._closed and self._job is None and self._again:
            self._start()

    def edited(self) -> None:
        """The score changed: solve it again (now, or after the running job)."""
        if self._closed:
            return
        self.revision += 1
        if self._job is not None:
            self._again = True  # coalesced: one job after this one, on the latest score
        elif self.in_worker and not self._quick():
            self._start()
        else:
            # a short score is solved at once, in the edit's own turn, and drawn
            # with the staff in one composition of the window: deferring it to a
            # turn of its own split the work into two shorter stalls, but put a
            # whole-window repaint between the edit and its frame (edit -> frame
            # ~36 ms against ~25, over the 33 ms target)
            self._inline()

    def _quick(self) -> bool:
        """Whether the next solve cannot take long: a short score (`is_short`)
        whose last solve was quick (`inline_seconds`)."""
        if self._state is None:
            return False
        short = is_short(self.score, self.fps, self.inline_movements)
        return short and self.last_seconds <= self.inline_seconds

    def close(self) -> None:
        """The document goes: no more jobs, and no result from a running one."""
        self._closed = True
        self._again = False
        if self._adopted is not None:
            self._adopted[1].close()
            self._adopted = None
        if self._job is None:  # else the running job's state is closed when it ends
            self._release()

    def _release(self) -> None:
        if self._state is not None:
            self._state.close()
            self._state = None

    # -- running -----------------------------------------------------------------

    def _work(self) -> Callable[[], tuple[LiveState, LiveResult]]:
        """The solve of a snapshot of the score taken now, as a function to run."""
        revision, state, capture, fps = self.revision, self._state, self.capture, self.fps
        session = None
        if self._adopted is not None and state is None:
            (snapshot, session), self._adopted = self._adopted, None
        else:
            snapshot = snapshot_of(self.score)
        self.jobs += 1

        def work() -> tuple[LiveState, LiveResult]:
            if state is None:  # the opening solve (or one after a failed one)
                fresh = LiveState(snapshot, capture, fps, session=session)
                return fresh, fresh.result(revision)
            return state, state.solve(snapshot, revision)

        return work

    def _start(self) -> None:
        self._again = False
        self._job = start_job(self._work(), self._done, self._failed)

    def _inline(self) -> None:
        try:
            done = self._work()()
        except Exception as e:
            self.on_error(e)
        else:
            self._show(*done)

    def _done(self, done: tuple[LiveState, LiveResult]) -> None:
        self._job = None
        if self._closed:
            self._state = done[0]
            self._release()
            return
        self._show(*done)
        if self._again:
            self._start()

    def _failed(self, error: BaseException) -> None:
        self._job = None
        if self._closed:
            self._release()
            return
        self.on_error(error)
        if self._again:
            self._start()

    def _show(self, state: LiveState, result: LiveResult) -> None:
        self._state = state
        self.last_seconds = result.seconds
        if result.revision <= self.shown:
            return  # an older solve than the one on screen
        self.shown = result.revision
        self.on_result(result)


def solve_prepared(
    score: Score, capture, control: JobControl | None = None, fps: float = FPS
) -> tuple[LiveState, LiveResult]:
    """In a worker: the LiveState of a score not yet shown (a notated capture),
    and its first result; `control.check()` between the steps."""
    check = control.check if control is not None else None
    state = LiveState(snapshot_of(score), capture, fps, check)
    return state, state.result(0)


# the stages of opening a motion capture, in order: (what the dialog says, share of the work)
OPEN_STAGES = {
    "reading": ("Reading {name}…", 0.25),
    "notating": ("Notating {name} (Skel2Laban)…", 0.45),
    "solving": ("Solving the dance (Laban2Skel)…", 0.25),
    "comparing": ("Comparing the capture with its notation…", 0.05),
}
# restoring a notated capture after a crash: its notation is the recovered score
RESTORE_STAGES = {
    "reading": ("Reading {name} again…", 0.45),
    "solving": ("Solving the recovered notation (Laban2Skel)…", 0.45),
    "comparing": ("Comparing the capture with its notation…", 0.10),
}


def stage_percent(stage: str, fraction: float, stages: dict = OPEN_STAGES) -> int:
    """How far, 0–100, opening a capture is at `fraction` (0–1; negative: not
    known, its start) of `stage`, one of `stages` (OPEN_STAGES, RESTORE_STAGES)."""
    done = 0.0
    for name, (_, share) in stages.items():
        if name == stage:
            return round(100 * (done + share * min(max(fraction, 0.0), 1.0)))
        done += share
    return 100


@dataclass(frozen=True)
class OpenedCapture:
    """A motion capture read, notated and solved in a worker, ready to show."""

    motion: object  # Motion (BVH) or PositionMotion (Kinect CSV)
    score: Score
    prepared: tuple[LiveState, LiveResult]
    difference: tuple  # capture_difference's (beats, values, unit, travel)


def read_capture(path, control: JobControl):
    """A BVH or Kinect v2 CSV capture, read with progress reports ("reading")."""
    control.progress("reading", 0.0)
    suffix = path.suffix.lower()
    if suffix == ".bvh":
        from daskel_app.skeleton.bvh import read_bvh

        return read_bvh(path, progress=control.reporter("reading"))
    if suffix == ".csv":
        from daskel_app.skeleton.kinect import read_kinect_csv

        return read_kinect_csv(path, progress=control.reporter("reading"))
    from daskel_app import api

    return api.load_motion(path)  # refuses it, naming the known formats


def _solved_and_compared(motion, score: Score, control: JobControl) -> OpenedCapture:
    control.progress("solving", -1.0)
    prepared = solve_prepared(score, motion, control)
    control.progress("comparing", 0.0)
    import pyqtgraph  # noqa: F401  (the timeline's; importing it takes ~0.3 s: not on the GUI thread)

    from daskel_app.ui.compare import capture_difference

    difference = capture_difference(motion, prepared[1].motion, score.tempo_bpm)
    control.progress("comparing", 1.0)
    return OpenedCapture(motion, score, prepared, difference)


def open_capture(path, control: JobControl) -> OpenedCapture:
    """In a worker: read a BVH or Kinect v2 CSV capture, notate it (Skel2Laban),
    solve its dance and compare. Reports each stage (OPEN_STAGES) through
    `control` and stops (unwinds) at its next check once cancelled.
    DaskelError names the file."""
    from pathlib import Path

    from daskel_app.engine.skel2laban.notate import motion_to_score

    path = Path(path)
    motion = read_capture(path, control)
    control.progress("notating", 0.0)
    try:
        score = motion_to_score(motion, progress=control.reporter("notating"))
    except DaskelError as e:
        raise e.located(path=path) from None
    if not score.title or score.title == "Untitled":
        score.title = path.stem
    return _solved_and_compared(motion, score, control)


def reopen_capture(path, score: Score, control: JobControl) -> OpenedCapture:
    """In a worker: read again the capture that the recovered notation `score`
    (not shown yet: this job's) was made from, solve `score` on it and compare
    (RESTORE_STAGES, cancellable as `open_capture`)."""
    from pathlib import Path

    return _solved_and_compared(read_capture(Path(path), control), score, control)
