"""Laban2Skel speed: full solves and the live session's incremental re-solve.

Run from the repository root: `.venv/bin/python -m benchmarks.bench_solve`.
Prints medians (and p95 for the incremental re-solve) over repeated runs;
the machines are noisy, so compare medians.

Targets (the Laban2Skel issue): a full solve of the cha-cha ≤ 50 ms; a full
solve of a generated 5-minute score at 120 bpm with every column busy ≤ 1 s;
after one edit of that score, the incremental re-solve has a median ≤ 10 ms
and a p95 ≤ 16 ms.
"""

from __future__ import annotations

import argparse
import platform
import random
import statistics
import time
from pathlib import Path

import numpy as np

from benchmarks.scores import busy_score
from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.session import LiveSession
from daskel_app.errors import ScoreError
from daskel_app.notation.formats import load_score
from daskel_app.notation.parts import PART_NAMES
from daskel_app.notation.symbols import DIRECTION_CODES

ROOT = Path(__file__).parents[1]


def timed(fn, repeat: int) -> list[float]:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


TURN_CODES = [*range(31, 39), *range(41, 49)]


def edit_times(
    score, session, parts, count: int, rng: random.Random, turns: bool = False
) -> list[float]:
    """Seconds per edit + update, for `count` code changes in the given parts:
    of direction symbols to another direction, or (turns) of turn symbols to
    another turn."""
    out = []
    while len(out) < count:
        name = rng.choice(parts)
        column = score.for_part(name)
        m = column[rng.randrange(len(column))]
        if (m.code > 27) != turns:
            continue
        choices = TURN_CODES if turns else DIRECTION_CODES
        code = rng.choice([c for c in choices if c != m.code])
        t = time.perf_counter()
        try:
            score.change_code(m, code)
        except ScoreError:
            continue
        session.update()
        out.append(time.perf_counter() - t)
    return out


def ms(x: float) -> str:
    return f"{x * 1000:8.1f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--edits", type=int, default=60)
    args = parser.parse_args()
    print(f"Python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")

    cha = load_score(ROOT / "scores" / "cha-cha.daskel.json")
    score_to_motion(cha)  # warm caches (the default dancer, imports)
    cha_t = timed(lambda: score_to_motion(cha), args.repeat * 3)

    busy = busy_score(minutes=5, bpm=120)
    busy_t = timed(lambda: score_to_motion(busy), args.repeat)
    frames = score_to_motion(busy).frame_count

    rng = random.Random(1)
    session = LiveSession(busy)
    gestures = [p for p in PART_NAMES if not p.startswith("support_")]
    gesture_edits = edit_times(busy, session, gestures, args.edits, rng)
    supports = ["support_left", "support_right"]
    support_edits = edit_times(busy, session, supports, args.edits // 3, rng)
    turn_edits = edit_times(busy, session, supports, args.edits // 6, rng, turns=True)
    # the mix of the busy score: 12 gesture columns to 2 support columns, and
    # among the supports' symbols its share of turns
    symbols = [m for name in supports for m in busy.for_part(name)]
    turn_share = sum(m.code > 27 for m in symbols) / len(symbols)
    per_support = round(len(support_edits) * turn_share / (1 - turn_share))
    all_edits = gesture_edits + support_edits + turn_edits[:per_support]

    def p95(xs):
        return float(np.percentile(xs, 95))

    print(f"\nscore: cha-cha ({len(cha)} movements); busy: {len(busy)} movements, {frames} frames")
    print(f"{'what':48s}{'median':>11s}{'p95':>11s}  target")
    print(f"{'full solve, cha-cha':48s}{ms(statistics.median(cha_t))}{ms(p95(cha_t))}  ≤ 50 ms")
    busy_med, busy_p95 = ms(statistics.median(busy_t)), ms(p95(busy_t))
    print(f"{'full solve, 5-minute busy score':48s}{busy_med}{busy_p95}  ≤ 1 s")
    print(
        f"{'one edit + re-solve, gesture columns':48s}"
        f"{ms(statistics.median(gesture_edits))}{ms(p95(gesture_edits))}  median ≤ 10, p95 ≤ 16"
    )
    print(
        f"{'one edit + re-solve, support columns':48s}"
        f"{ms(statistics.median(support_edits))}{ms(p95(support_edits))}"
    )
    print(
        f"{'one edit + re-solve, support turns':48s}"
        f"{ms(statistics.median(turn_edits))}{ms(p95(turn_edits))}"
    )
    print(
        f"{'one edit + re-solve, all, as mixed in the score':48s}"
        f"{ms(statistics.median(all_edits))}{ms(p95(all_edits))}  median ≤ 10, p95 ≤ 16"
    )
    print(
        f"  (the mix: {len(gesture_edits)} gesture, {len(support_edits)} support and "
        f"{per_support} turn edits; turns are {turn_share:.0%} of the support symbols)"
    )
    ratio = statistics.median(busy_t) / statistics.median(all_edits)
    print(f"speed-up of an edit over a full solve: {ratio:.0f}×")


if __name__ == "__main__":
    main()
