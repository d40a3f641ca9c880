"""Editor speed: start-up to the dancer on screen, and an edit to the new pose on screen.

Run from the repository root under a display (Xvfb: `xvfb-run -a -s "-screen 0
1280x800x24" .venv/bin/python -m benchmarks.bench_editor`); without DISPLAY it
re-runs itself under xvfb-run when that exists.

- start-up: a fresh Python process is started (`daskel edit` code path:
  run the app's setup, the MainWindow, open scores/cha-cha.daskel.json, show);
  the time from starting the process to the viewport's first frameRendered,
  measured by the parent (median of --starts runs). Target: at most 2 s.
- edit → frame: in this process, --edits edits of the cha-cha through the
  command layer (`push_edit`: a support's symbol changed, the length kept),
  and --edits of an arm gesture's symbol, each timed by the window from the
  edit to the viewport's next frameRendered (engine update in the worker
  thread, the result handed back, new figure to the viewport, paint, GPU
  finish). Target: median at most 33 ms. --modes picks where the window
  solves (comma-separated, side by side): `auto` (the default: a short score
  like the cha-cha on the GUI thread, a long one in the worker; docs/editor.md),
  `gui` (everything on the GUI thread: `MainWindow.solve_in_worker` False),
  `worker` (every solve in the worker). GUI-thread stalls:
  benchmarks/bench_gui_stall.py.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.display import rerun_under_xvfb

ROOT = Path(__file__).parents[1]
CHA_CHA = ROOT / "scores" / "cha-cha.daskel.json"

_CHILD = """
import sys
from daskel_app.ui.app import prepare_application
app = prepare_application()
from daskel_app.ui.main_window import MainWindow
w = MainWindow()
w.viewport.frameRendered.connect(lambda s: (print("FRAME", flush=True), app.exit(0)))
w.open_path(sys.argv[1], ask=False)
w.show()
app.exec()
w.undo_stack.setClean()
"""


def startup_seconds(runs: int, env: dict) -> list[float]:
    out = []
    for _ in range(runs):
        start = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD, str(CHA_CHA)],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        for line in proc.stdout:
            if line.startswith("FRAME"):
                out.append(time.perf_counter() - start)
                break
        proc.wait(timeout=30)
    return out


def edit_latencies(edits: int, part: str, mode: str = "auto") -> tuple[list[float], list[str]]:
    from PySide6.QtCore import QEventLoop, QTimer

    from daskel_app.ui.app import prepare_application

    prepare_application()
    from daskel_app.notation.score import Movement
    from daskel_app.ui.commands import push_edit
    from daskel_app.ui.main_window import MainWindow

    w = MainWindow()
    w.settings.clear()
    w.solve_in_worker = mode != "gui"
    if mode == "worker":
        w.inline_solve_movements, w.inline_solve_seconds = -1, -1.0
    w.resize(1280, 800)
    w.open_path(CHA_CHA, ask=False)
    w.show()
    w.seek(3.0)
    codes = [18, 11, 15, 13, 17, 12]
    reports = []

    def wait_frame() -> None:
        loop = QEventLoop()
        w.viewport.frameRendered.connect(loop.quit)
        QTimer.singleShot(3000, loop.quit)
        loop.exec()
        w.viewport.frameRendered.disconnect(loop.quit)

    def wait_edit_on_screen(count: int) -> None:
        """Until the window timed edit `count` (its solve drawn), or 3 s."""
        from benchmarks.bench_gui_stall import wait_until

        wait_until(lambda: len(w.edit_latencies) >= count, 3.0)

    if not w.score.for_part(part):
        push_edit(w.undo_stack, w.score, [], [Movement(part, 11, 2.0, 2.0)], "bench")
        # the warm-up edit's solve is deferred: wait until it is timed, so that it
        # is not counted among the measured edits
        wait_edit_on_screen(1)
    wait_frame()
    w.edit_latencies.clear()
    for i in range(edits):
        old = w.score.for_part(part)[0]
        new = Movement(old.part, codes[i % len(codes)], old.start, old.duration)
        if new == old:
            new = Movement(old.part, codes[(i + 1) % len(codes)], old.start, old.duration)
        push_edit(w.undo_stack, w.score, [old], [new], "bench")
        wait_edit_on_screen(i + 1)
        reports.append(str(w.session.report))
    lat = list(w.edit_latencies)
    w.undo_stack.setClean()
    w.close()
    return lat, reports


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_editor")
    parser.add_argument("--starts", type=int, default=5)
    parser.add_argument("--edits", type=int, default=40)
    parser.add_argument(
        "--modes", default="auto", help="where to solve: auto, gui, worker (comma-separated)"
    )
    args = parser.parse_args(argv)
    status = rerun_under_xvfb("benchmarks.bench_editor", argv)
    if status is not None:
        return status
    env = dict(os.environ, QT_QPA_PLATFORM="xcb")
    starts = startup_seconds(args.starts, env)
    print(
        f"start-up to the first frame: median {statistics.median(starts):.2f} s "
        f"(min {min(starts):.2f}, max {max(starts):.2f}; {len(starts)} runs; target <= 2 s)"
    )
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    for part, what in (("support_left", "a support"), ("upper_arm_right", "an arm gesture")):
        for mode in modes:
            lat, reports = edit_latencies(args.edits, part, mode)
            ms = sorted(x * 1000 for x in lat)
            p90 = ms[int(0.9 * (len(ms) - 1))]
            print(
                f"edit -> frame on screen, {what}, --modes {mode}: "
                f"median {statistics.median(ms):.1f} ms, p90 {p90:.1f} ms, max {ms[-1]:.1f} ms "
                f"({len(ms)} edits of the cha-cha; target median <= 33 ms)"
            )
            print(f"  last engine update: {reports[-1] if reports else '-'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
