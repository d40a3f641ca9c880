"""For the benchmarks that open the editor's window: a display, or xvfb-run."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]


def rerun_under_xvfb(module: str, argv: list[str] | None) -> int | None:
    """Without a DISPLAY, run `python -m module argv` again under xvfb-run (a
    1280×800 screen) and return its exit status (2 without xvfb-run); with one,
    None: the caller goes on, on the xcb platform."""
    if os.environ.get("DISPLAY"):
        os.environ["QT_QPA_PLATFORM"] = "xcb"
        return None
    xvfb = shutil.which("xvfb-run")
    name = module.rsplit(".", 1)[-1]
    if xvfb is None:
        print(f"{name}: needs a display (DISPLAY) or xvfb-run", file=sys.stderr)
        return 2
    cmd = [xvfb, "-a", "-s", "-screen 0 1280x800x24", sys.executable, "-m", module]
    cmd += argv if argv is not None else sys.argv[1:]
    return subprocess.call(cmd, cwd=ROOT)
