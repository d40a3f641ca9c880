"""Crossing steps: a foot stepping across the other's line passes the other leg
instead of going through it (issue #3), and Skel2Laban still reads the step.

The legs are the polylines hip → knee → ankle of the solved motion. The
default figure draws a knee 0.046 m in radius (ui/viewport/figure.py), so two
legs whose centre lines come closer than about 0.09 m overlap on screen; before
crossing steps were routed, a left foot stepping to the right of the right
one brought the shins to 1 mm of each other."""

import numpy as np
import pytest

from daskel_app.engine.laban2skel.footsteps import SWING_KIND, foot_arrays, plan_footsteps
from daskel_app.engine.laban2skel.rig import Rig
from daskel_app.engine.laban2skel.solve import frame_beats, score_to_motion
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import Direction, Level, direction_code
from daskel_app.skeleton.dancer import map_parts

LEG_CLEARANCE = 0.09  # metres between the legs' centre lines: two knee radii


def leg_distance(motion) -> np.ndarray:
    """Per frame, the least distance between the two legs' centre lines."""
    parts = map_parts(motion.skeleton)
    pos = motion.world_positions()
    s = np.linspace(0.0, 1.0, 21)[None, :, None]

    def leg(side: str) -> np.ndarray:
        hip = pos[:, parts[f"leg_{side}"].base]
        knee = pos[:, parts[f"lower_leg_{side}"].base]
        ankle = pos[:, parts[f"lower_leg_{side}"].end]
        upper = hip[:, None] + (knee - hip)[:, None] * s
        lower = knee[:, None] + (ankle - knee)[:, None] * s
        return np.concatenate([upper, lower], axis=1)

    left, right = leg("left"), leg("right")
    gaps = np.linalg.norm(left[:, :, None] - right[:, None, :], axis=3)
    return gaps.min(axis=(1, 2))


def crossing(first: str, direction: Direction) -> Score:
    """`first` foot steps `direction`, the other foot follows it, then `first`
    steps `direction` again: the second step crosses."""
    other = "right" if first == "left" else "left"
    code = direction_code(direction, Level.MIDDLE)
    moves = [(first, 0.0), (other, 1.0), (first, 2.0)]
    return Score("crossing", 60, 4, [Movement(f"support_{s}", code, t, 1.0) for s, t in moves])


CASES = [
    ("right", Direction.LEFT),  # the right foot crosses to the left: both ways round
    ("left", Direction.RIGHT),
    ("left", Direction.RIGHT_BACKWARD),
    ("right", Direction.LEFT_FORWARD),
]


@pytest.mark.parametrize(("first", "direction"), CASES, ids=lambda c: getattr(c, "name", c))
def test_the_legs_pass_each_other_in_a_crossing_step(first, direction):
    motion = score_to_motion(crossing(first, direction), fps=30)
    assert leg_distance(motion).min() >= LEG_CLEARANCE


@pytest.mark.parametrize(
    ("direction", "in_front"), [(Direction.RIGHT, True), (Direction.RIGHT_BACKWARD, False)]
)
def test_a_crossing_foot_lands_in_front_or_behind_the_other(direction, in_front):
    # a side step crosses in front; a step with a backward part crosses behind
    motion = score_to_motion(crossing("left", direction), fps=30)
    parts = map_parts(motion.skeleton)
    end = motion.world_positions()[-1]
    left = end[parts["lower_leg_left"].end]
    right = end[parts["lower_leg_right"].end]
    assert left[0] < right[0]  # crossed: the left ankle is right of the right one (+x is left)
    ahead = left[2] - right[2]  # the dancer faces +z
    assert (ahead > 0.1) if in_front else (ahead < -0.1)


def test_skel2laban_reads_a_crossing_side_step_as_a_side_step():
    score = crossing("left", Direction.RIGHT)
    notated = motion_to_score(score_to_motion(score, fps=30), bpm=60)
    crossed = notated.at("support_left", 2.5)
    assert crossed is not None
    assert crossed.code == direction_code(Direction.RIGHT, Level.MIDDLE)


ZIGZAGS = {
    # every step to the diagonal across the other foot's line, both feet ending
    # up on one line: each swing passes the other leg
    "forward": [("support_left", 12), ("support_right", 18)] * 3,
    "backward": [("support_left", 14), ("support_right", 16)] * 3,
}


@pytest.mark.parametrize("bpm", [90, 120, 160])
@pytest.mark.parametrize("name", sorted(ZIGZAGS))
def test_a_swinging_leg_passes_the_other_in_a_walk_of_crossing_diagonals(name, bpm):
    # each swing bowed toward the other leg (the side of a 1.6 cm offset between
    # the feet): the legs' centre lines came within 2-24 mm of each other. (With
    # both feet down, crossed, the legs touch as a dancer's do: not asserted.)
    moves = [Movement(p, c, float(i), 1.0) for i, (p, c) in enumerate(ZIGZAGS[name])]
    score = Score("zigzag", bpm, 4, moves)
    motion = score_to_motion(score, fps=60)
    beats = frame_beats(score, 60)
    plan = plan_footsteps(score, Rig(motion.skeleton))
    swinging = np.zeros(beats.size, bool)
    for side in ("left", "right"):
        seg = foot_arrays(plan, side)
        for t0, t1 in zip(*(seg[k][seg["kind"] == SWING_KIND] for k in ("t0", "t1")), strict=True):
            swinging |= (beats > t0) & (beats < t1)
    assert swinging.sum() > beats.size / 3  # most of a walk of steps
    assert leg_distance(motion)[swinging].min() >= LEG_CLEARANCE


SHIN_RADIUS = 0.034  # the default figure's shin at the ankle, its thinnest (ui/viewport/figure.py)


def sideways_run(code: int, bpm: float) -> Score:
    """A run sideways, the feet in turn: half-beat supports, quarter-beat flights.
    Each foot lands across the line of the other, which has just left the floor."""
    moves = [
        Movement(("support_left", "support_right")[i % 2], code, 0.75 * i, 0.5) for i in range(6)
    ]
    return Score("sideways run", bpm, 4, moves)


@pytest.mark.parametrize("bpm", [100, 140])
@pytest.mark.parametrize("code", [13, 17])
def test_a_sideways_run_crosses_in_front_of_where_the_other_foot_took_off(code, bpm):
    # the landing foot went through the place the other had just left, and that
    # foot swung through the landing leg: the legs' centre lines met (0.1-0.7
    # cm). Now each crossing foot lands in front, and neither leg's centre line
    # comes inside the other leg (the legs may still touch: two knee radii,
    # LEG_CLEARANCE, is not kept)
    score = sideways_run(code, bpm)
    motion = score_to_motion(score, fps=60)
    assert leg_distance(motion).min() > SHIN_RADIUS


@pytest.mark.parametrize("code", [13, 17])
def test_skel2laban_reads_a_sideways_run_as_sideways_steps(code):
    # the steps after the first, which starts from standing (at 140 bpm the
    # first left support of the run to the left is too brief, 0.09 s, for
    # Skel2Laban to see the foot down: the right foot crossing in front of where
    # it took off is then taken for travel, and the next step reads left-backward)
    back = motion_to_score(score_to_motion(sideways_run(code, 100), fps=60))
    steps = sorted((m for m in back if m.part.startswith("support_")), key=lambda m: m.start)
    assert [m.code for m in steps[-5:]] == [code] * 5
