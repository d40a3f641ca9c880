"""GUI-thread stalls: the longest time the editor's event loop went unserved.

Run from the repository root under a display (Xvfb: `xvfb-run -a -s "-screen 0
1280x800x24" .venv/bin/python -m benchmarks.bench_gui_stall`); without DISPLAY
it re-runs itself under xvfb-run when that exists. Prints figures; not a test.

A 5 ms precise QTimer ticks on the GUI thread the whole time; a stall is the
longest gap between two of its ticks (a gap of 5 ms means no stall; anything
the GUI thread does in one go, an edit's re-solve, a figure upload, shows as a
longer gap). Measured, each on a fresh window:

- opening a score (the cha-cha, 8 beats; `benchmarks.scores.busy_score`, 5
  minutes with every column busy) until the dancer is drawn: the time, and
  the longest stall;
- 30 edits through the command layer (`push_edit`), alternately a support's
  symbol and an arm gesture's symbol changed (the length kept), each waited
  for until the new pose is drawn: edit → frame median and max, and the
  longest stall of each edit, median and max;
- opening a 2-minute BVH capture (the busy score danced and written out):
  reading, Skel2Laban, the solve and the comparison, until the dancer is
  drawn; then 10 edits, each followed by 0.4 s for the comparison timeline's
  update.

First, without a window: the longest gap while a worker thread re-solves
the 5-minute score (`live.LiveState.solve`, 10 edits) and the GUI thread
does nothing but tick: how long a single call in the worker (or a garbage
collection) holds the GIL.

`--runs N` measures N times (the machine is shared and noisy) and prints the
medians. Target (issue #6): no stall over 50 ms. Where the window has the switch
`MainWindow.solve_in_worker`, the routings are measured side by side
(--mode): `auto`, the default (a short score like the cha-cha on the GUI
thread, a long one in the worker; docs/editor.md), `gui` (everything on the
GUI thread, as before the worker came), `worker` (every solve in the worker).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.display import rerun_under_xvfb

ROOT = Path(__file__).parents[1]
CHA_CHA = ROOT / "scores" / "cha-cha.daskel.json"
TICK_MS = 5


class StallMeter:
    """The longest gap, seconds, between the ticks of a 5 ms timer on the GUI thread."""

    def __init__(self) -> None:
        from PySide6.QtCore import Qt, QTimer

        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.setInterval(TICK_MS)
        self.timer.timeout.connect(self._tick)
        self.reset()
        self.timer.start()

    def _tick(self) -> None:
        now = time.perf_counter()
        self.worst = max(self.worst, now - self.last)
        self.last = now

    def reset(self) -> None:
        self.last = time.perf_counter()
        self.worst = 0.0

    def take(self) -> float:
        """The longest gap since the last reset (the time since the last tick counts)."""
        self._tick()
        worst = self.worst
        self.reset()
        return worst


def wait_until(predicate, timeout: float = 120.0) -> None:
    """Run the event loop until `predicate()` (looked at every 2 ms) or `timeout` s.

    An event loop that sleeps between events: a loop of processEvents calls
    would keep the GIL busy and slow a worker down."""
    from PySide6.QtCore import QEventLoop, QTimer

    if predicate():
        return
    loop = QEventLoop()
    end = time.perf_counter() + timeout

    def look() -> None:
        if predicate() or time.perf_counter() > end:
            loop.quit()

    timer = QTimer()
    timer.setInterval(2)
    timer.timeout.connect(look)
    timer.start()
    loop.exec()
    timer.stop()


def _idle(seconds: float) -> None:
    wait_until(lambda: False, seconds)


class Probe:
    """Counts the window's motionUpdated and the frames drawn after it."""

    def __init__(self, window) -> None:
        self.updates = 0
        self.drawn = 0
        self._armed = False
        window.motionUpdated.connect(self._updated)
        window.viewport.frameRendered.connect(self._frame)

    def _updated(self) -> None:
        self.updates += 1
        self._armed = True

    def _frame(self, _seconds: float) -> None:
        if self._armed:
            self._armed = False
            self.drawn += 1


def _make_window(mode: str | None):
    from daskel_app.ui.main_window import MainWindow

    w = MainWindow()
    w.settings.clear()
    if mode is not None:
        w.solve_in_worker = mode != "gui"
    if mode == "worker":
        w.inline_solve_movements, w.inline_solve_seconds = -1, -1.0
    w.resize(1280, 800)
    w.show()
    _idle(0.3)
    return w


def _close(w) -> None:
    w._unsaved_new = False
    w.undo_stack.setClean()
    w.close()
    w.deleteLater()
    _idle(0.2)


def _open(meter: StallMeter, w, probe: Probe, path: Path, motion: bool) -> tuple[float, float]:
    """Open `path`; seconds until the dancer is drawn, and the longest stall."""
    from PySide6.QtCore import QTimer

    drawn = probe.drawn
    ready = [not motion]
    if motion:
        w.documentReady.connect(lambda: ready.__setitem__(0, True))
    meter.reset()
    start = time.perf_counter()
    QTimer.singleShot(0, lambda: w.open_path(path, ask=False))
    wait_until(lambda: ready[0] and probe.drawn > drawn and w.viewport.frame_count > 0)
    seconds = time.perf_counter() - start
    _idle(0.4 if motion else 0.05)  # the comparison's first update
    return seconds, meter.take()


def _edits(meter: StallMeter, w, probe: Probe, count: int, after: float) -> tuple[list, list]:
    """`count` edits; per edit the seconds to the new frame and the longest stall."""
    from PySide6.QtCore import QTimer

    from daskel_app.notation.score import Movement
    from daskel_app.ui.commands import push_edit

    codes = [18, 11, 15, 13, 17, 12]
    latencies, stalls = [], []
    for i in range(count):
        name = ("support_left", "upper_arm_right")[i % 2]
        column = w.score.for_part(name)
        if not column:
            name = "upper_arm_right"
            column = w.score.for_part(name)
        if not column:
            push_edit(w.undo_stack, w.score, [], [Movement(name, 11, 0.0, 1.0)], "bench")
            wait_until(lambda: False, 0.2)
            column = w.score.for_part(name)
        old = column[len(column) // 2]
        code = codes[i % len(codes)]
        if code == old.code:
            code = codes[(i + 1) % len(codes)]
        new = Movement(old.part, code, old.start, old.duration)
        drawn = probe.drawn
        meter.reset()
        start = time.perf_counter()
        done = [0.0]

        def edit(old=old, new=new) -> None:
            push_edit(w.undo_stack, w.score, [old], [new], "bench")

        QTimer.singleShot(0, edit)

        def arrived(drawn=drawn, done=done) -> bool:
            if probe.drawn > drawn and not done[0]:
                done[0] = time.perf_counter()
            return bool(done[0])

        wait_until(arrived, 30.0)
        latencies.append((done[0] or time.perf_counter()) - start)
        if after:
            _idle(after)
        stalls.append(meter.take())
    return latencies, stalls


def _ms(values: list[float]) -> str:
    ms = [v * 1000 for v in values]
    return f"median {statistics.median(ms):6.1f} ms, max {max(ms):6.1f} ms"


def gil_hold(edits: int = 10) -> float:
    """The longest tick gap, seconds, while a worker re-solves the busy score."""
    import threading

    from benchmarks.scores import busy_score
    from daskel_app.notation.score import Movement
    from daskel_app.ui.live import LiveState, freeze_start_up_heap, snapshot_of

    freeze_start_up_heap()  # as the first window does
    score = busy_score(5.0)
    state = LiveState(snapshot_of(score))
    state.result(0)
    finished = threading.Event()

    def work() -> None:
        try:
            for i in range(edits):
                column = score.for_part(("support_left", "upper_arm_right")[i % 2])
                old = column[len(column) // 2 + i]
                new = Movement(old.part, 18 if old.code != 18 else 11, old.start, old.duration)
                score.replace(old, new)
                state.solve(snapshot_of(score), i + 1)
        finally:
            finished.set()

    meter = StallMeter()
    thread = threading.Thread(target=work)
    meter.reset()
    thread.start()
    wait_until(finished.is_set)
    thread.join()
    worst = meter.take()
    meter.timer.stop()
    return worst


def run(mode: str | None, edits: int, capture: Path, only: list[str]) -> dict[str, tuple]:
    """One window per document; per document (open stall, edits' median stall,
    edits' max stall), seconds."""
    from benchmarks.scores import busy_score
    from daskel_app.notation.formats import save_score

    label = f" [--mode {mode}]" if mode else ""
    figures: dict[str, tuple] = {}
    tmp = Path(tempfile.mkdtemp(prefix="daskel-stall-"))
    busy = tmp / "busy.daskel.json"
    save_score(busy_score(5.0), busy)
    for key, path, what, motion, count, after in (
        ("cha-cha", CHA_CHA, "the cha-cha", False, edits, 0.0),
        ("busy", busy, "the 5-minute busy score", False, edits, 0.0),
        ("capture", capture, "a 2-minute BVH capture", True, max(edits // 3, 1), 0.4),
    ):
        if key not in only:
            continue
        meter = StallMeter()
        w = _make_window(mode)
        probe = Probe(w)
        seconds, stall = _open(meter, w, probe, path, motion)
        print(
            f"{what}{label}: open → dancer drawn {seconds:.2f} s, "
            f"longest stall {stall * 1000:.0f} ms",
            flush=True,
        )
        lat, stalls = _edits(meter, w, probe, count, after)
        print(f"  {len(lat)} edits: edit → frame {_ms(lat)}; longest stall {_ms(stalls)}")
        meter.timer.stop()
        _close(w)
        figures[key] = (stall, statistics.median(stalls), max(stalls))
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_gui_stall")
    parser.add_argument("--edits", type=int, default=30)
    parser.add_argument(
        "--runs", type=int, default=1, help="measure this many times; then print the medians"
    )
    parser.add_argument(
        "--switch-ms", type=float, default=None, help="the GIL switch interval to run with"
    )
    parser.add_argument(
        "--only",
        choices=["cha-cha", "busy", "capture"],
        action="append",
        help="the documents to measure (all by default)",
    )
    parser.add_argument(
        "--mode",
        default="auto,gui",
        help="where the window solves, comma-separated: auto, gui, worker",
    )
    args = parser.parse_args(argv)
    status = rerun_under_xvfb("benchmarks.bench_gui_stall", argv)
    if status is not None:
        return status
    from daskel_app import api
    from daskel_app.ui.app import prepare_application

    prepare_application()
    from benchmarks.scores import busy_score
    from daskel_app.ui.main_window import MainWindow

    capture = Path(tempfile.mkdtemp(prefix="daskel-stall-")) / "capture.bvh"
    api.save_motion(api.score_to_motion(busy_score(2.0)), capture)
    if args.switch_ms is not None:
        sys.setswitchinterval(args.switch_ms / 1000)
    print(f"GIL switch interval {sys.getswitchinterval() * 1000:g} ms; timer tick {TICK_MS} ms")
    if hasattr(MainWindow, "solve_in_worker"):
        print(
            "a worker re-solving the 5-minute score, the GUI thread idle: longest stall "
            f"{gil_hold() * 1000:.0f} ms"
        )
    if not hasattr(MainWindow, "solve_in_worker"):
        modes: list[str | None] = [None]
    else:
        modes = [m.strip() for m in args.mode.split(",") if m.strip()]
    only = args.only or ["cha-cha", "busy", "capture"]
    runs: dict[str | None, list[dict]] = {mode: [] for mode in modes}
    for _ in range(max(args.runs, 1)):
        for mode in modes:
            runs[mode].append(run(mode, args.edits, capture, only))
    if args.runs > 1:
        print(f"medians of {args.runs} runs (ms): the open's longest stall; the edits' stalls")
        for mode, figures in runs.items():
            for key in figures[0]:
                rows = [f[key] for f in figures]
                med = [statistics.median(r[i] for r in rows) * 1000 for i in range(3)]
                opens = ", ".join(f"{r[0] * 1000:.0f}" for r in rows)
                print(
                    f"  {key} [--mode {mode}]: open {med[0]:.0f} ({opens}); "
                    f"edits {med[1]:.0f}, max {med[2]:.0f}"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
