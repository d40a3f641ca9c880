"""Soak: 10,000 random edits, undos and redos through the undo commands.

The edits go through `daskel_app.ui.commands.push_edit` on a QUndoStack (no
widgets), as the editor's staff does. The same 10,000 operations (one seed)
are run twice:
- consistency: at every CHECK_EVERY-th operation and after the last, the
  LiveSession is updated and equals a fresh `score_to_motion` (rotations up
  to quaternion sign to 1e-9, root positions to 1e-6 m): 200 checks spread
  over the whole run. The session is updated only at those steps, so each
  update folds CHECK_EVERY operations' changes; before every
  SINGLE_STEP_EVERY-th check it is also updated one operation earlier, so
  that check's update folds a single change, as in the editor (40 checks).
  Undoing everything then gives back the original Score;
- memory (tracemalloc, from the 1,000th operation to the 10,000th) stays flat
  (the bound is explained at MEMORY_SLACK), the session updated every
  MEMORY_UPDATE_EVERY operations (tracemalloc makes a solve ~5× slower).

Cost: an update or a fresh solve on this score takes ~70 ms, so the 200 checks
take ~30 s; the memory run ~10 s.
"""

from __future__ import annotations

import gc
import os
import random
import tracemalloc
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
from PySide6.QtGui import QUndoStack  # noqa: E402

from daskel_app.engine.laban2skel.solve import score_to_motion  # noqa: E402
from daskel_app.engine.session import LiveSession  # noqa: E402
from daskel_app.errors import ScoreError  # noqa: E402
from daskel_app.notation.formats import load_score  # noqa: E402
from daskel_app.notation.parts import PART_NAMES, part  # noqa: E402
from daskel_app.notation.score import Movement, Score  # noqa: E402
from daskel_app.notation.symbols import ALL_CODES  # noqa: E402
from daskel_app.ui.commands import push_edit  # noqa: E402

SCORES = Path(__file__).parents[1] / "scores"
OPERATIONS = 10_000
SEED = 20261214
CHECK_EVERY = 50
SINGLE_STEP_EVERY = 250
MEMORY_UPDATE_EVERY = 500
#: Beats the edits stay within (half-beat starts 0 … 7.5), and the most
#: movements the score holds (an add becomes a remove): the score stays small,
#: so an update and a fresh solve stay cheap.
BEATS = 8
MAX_MOVEMENTS = 16
#: What the memory may grow between the end of the first thousand operations
#: and the end of the last: the undo history legitimately grows by the
#: commands it holds (a QUndoCommand's Python wrapper and its Movement(s),
#: measured at ~400 bytes each, allowed HISTORY_BYTES_PER_COMMAND, counted per command pushed in
#: between), plus MEMORY_SLACK for allocator and interpreter noise (caches,
#: free lists, the session's arrays being re-made at another frame count:
#: the score is at most 8 beats, (~300 frames × 31 × 4) float64 ≈ 0.3 MB).
#: Measured: 2.2 MiB of 5.3 allowed, so a leak of ~400 bytes per operation (a
#: retained ScoreChange, a listener) over the 9,000 operations, or a motion
#: copy kept per session update (18 × 0.3 MB), exceeds it.
HISTORY_BYTES_PER_COMMAND = 512
MEMORY_SLACK = 2 * 2**20


def assert_same_motion(a, b, step: int | str = "") -> None:
    assert a.rotations.shape == b.rotations.shape, step
    dot = np.abs(np.sum(a.rotations * b.rotations, axis=-1))  # q and −q: one rotation
    assert np.all(dot > 1 - 1e-9), (step, float(dot.min()))
    np.testing.assert_allclose(
        a.root_positions, b.root_positions, atol=1e-6, rtol=0, err_msg=f"step {step}"
    )


def random_edit(rng: random.Random, score: Score, stack: QUndoStack) -> bool:
    """One random edit through push_edit; False if the score refused it."""
    name = rng.choice(PART_NAMES)
    column = score.for_part(name)
    kind = rng.choice(["add", "add", "remove", "move", "code", "duration", "group"])
    if kind == "add" and len(score) >= MAX_MOVEMENTS:
        kind = "remove"
    codes = [c for c in ALL_CODES if part(name).allows(c)]
    try:
        if kind == "add" or not column:
            m = Movement(
                name, rng.choice(codes), rng.randrange(2 * BEATS) / 2, rng.choice([0.5, 1])
            )
            push_edit(stack, score, [], [m], "Add")
        elif kind == "remove":
            push_edit(stack, score, [rng.choice(column)], [], "Delete")
        elif kind == "move":
            m = rng.choice(column)
            push_edit(stack, score, [m], [replace(m, start=rng.randrange(2 * BEATS) / 2)], "Move")
        elif kind == "code":
            m = rng.choice(column)
            push_edit(stack, score, [m], [replace(m, code=rng.choice(codes))], "Code")
        elif kind == "duration":
            m = rng.choice(column)
            push_edit(stack, score, [m], [replace(m, duration=rng.choice([0.5, 1, 1.5]))], "Time")
        else:  # a group move of every movement of the part (one macro)
            shift = rng.choice([-0.5, 0.5])
            moved = [replace(m, start=m.start + shift) for m in column]
            push_edit(stack, score, column, moved, "Group move")
    except ScoreError:
        return False
    return True


def operations(rng: random.Random, score: Score, stack: QUndoStack, counts: dict):
    """Run OPERATIONS random edits, undos and redos; yield the number of each
    (from 1) after it is done. A refused edit is not counted."""
    done = 0
    while done < OPERATIONS:
        r = rng.random()
        if r < 0.2 and stack.canUndo():
            stack.undo()
            counts["undo"] += 1
        elif r < 0.35 and stack.canRedo():
            stack.redo()
            counts["redo"] += 1
        elif random_edit(rng, score, stack):
            counts["edit"] += 1
        else:
            counts["refused"] += 1
            continue
        done += 1
        yield done


def new_counts() -> dict:
    return {"edit": 0, "undo": 0, "redo": 0, "refused": 0, "updates": 0}


def traced_after_collect() -> int:
    gc.collect()
    return tracemalloc.get_traced_memory()[0]


def test_the_session_equals_a_fresh_solve_at_every_50th_of_10000_operations():
    rng = random.Random(SEED)
    score = load_score(SCORES / "cha-cha.daskel.json")
    original = score.copy()
    stack = QUndoStack()
    session = LiveSession(score)
    counts = new_counts()
    checked, single = [], []
    for done in operations(rng, score, stack, counts):
        if (done + 1) % SINGLE_STEP_EVERY == 0:
            session.update()  # so that the next check's update folds one operation
            counts["updates"] += 1
            single.append(done + 1)
        if done % CHECK_EVERY == 0 or done == OPERATIONS:
            session.update()
            counts["updates"] += 1
            assert_same_motion(session.motion, score_to_motion(score), done)
            checked.append(done)
    print(f"soak: {counts}; checked {len(checked)} steps, {len(single)} after one operation")
    assert checked == list(range(CHECK_EVERY, OPERATIONS + 1, CHECK_EVERY))
    assert len(single) == OPERATIONS // SINGLE_STEP_EVERY == 40
    assert counts["edit"] > 5000 and counts["undo"] > 1000 and counts["redo"] > 200

    while stack.canUndo():
        stack.undo()
    assert score == original
    session.update()
    assert_same_motion(session.motion, score_to_motion(score), "after undoing all")
    session.close()


def test_memory_stays_flat_over_10000_operations():
    rng = random.Random(SEED)  # the same operations as above
    score = load_score(SCORES / "cha-cha.daskel.json")
    stack = QUndoStack()
    session = LiveSession(score)
    counts = new_counts()
    pushed_at: dict[int, int] = {}
    memory: dict[int, int] = {}
    try:
        for done in operations(rng, score, stack, counts):
            if done % MEMORY_UPDATE_EVERY == 0:
                session.update()
                counts["updates"] += 1
            if done == 1000:
                gc.collect()
                tracemalloc.start()  # what is traced from here on is the growth
            if done in (1000, OPERATIONS):
                memory[done] = traced_after_collect()
                pushed_at[done] = counts["edit"]
        grown = memory[OPERATIONS] - memory[1000]
        allowed = MEMORY_SLACK + HISTORY_BYTES_PER_COMMAND * (
            pushed_at[OPERATIONS] - pushed_at[1000]
        )
    finally:
        tracemalloc.stop()
        session.close()
    print(f"soak: {counts}; memory grew {grown / 2**20:.2f} MiB (allowed {allowed / 2**20:.2f})")
    assert counts["updates"] == OPERATIONS // MEMORY_UPDATE_EVERY
    assert grown <= allowed, (grown, allowed)
