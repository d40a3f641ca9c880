"""Skel2Laban on jumps: scores with gaps in both support columns (DESIGN.md: the
body is in the air), danced by Laban2Skel at 30 fps and notated back at the
score's tempo.

The four forms of a flight: a jump (two feet to two feet: sautés, a
changement's rhythm), a hop (one foot to the same foot), a leap (one foot to
the other) and an assemblé (one foot to both). Beats are written on the
notation's 1/8-beat grid (`BEAT_GRID`), and a takeoff or a landing is read to
about a frame (1/30 s: 1/15 beat at 120 bpm), so in place every support comes
back within one grid step, start and end, in place and travelling (the
pelvis flies ballistically from the takeoff to over the landing, so the feet
land on the beat); a travelling landing is also checked against where the
dance's foot touches the floor, measured here from the joint positions."""

from __future__ import annotations

from functools import cache
from types import SimpleNamespace

import numpy as np
import pytest

from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.engine.skel2laban.notate import BEAT_GRID
from daskel_app.engine.skel2laban.supports import flights
from daskel_app.notation.score import Movement, Score

GRID = 1.0 / BEAT_GRID  # one step of the beat grid the notation writes on
BOTH, LEFT, RIGHT = ("left", "right"), ("left",), ("right",)
FPS = 30


def jumps(feet: list[tuple[str, ...]], codes: list[int], bpm: float, support=0.5, gap=0.5):
    """A score of supports on `feet` with `codes`, each `support` beats long and
    followed by a gap of `gap` beats (the flight), the first at beat 0."""
    moves = []
    for k, (sides, c) in enumerate(zip(feet, codes, strict=True)):
        for s in sides:
            moves.append(Movement(f"support_{s}", c, k * (support + gap), support))
    return Score("jumps", bpm, 4, moves)


# in place: place middle (10), low (19, a plié) and high (1, relevé)
IN_PLACE = {
    "sautes": ([BOTH] * 5, [10] * 5),
    "sautes in plie": ([BOTH] * 4, [19] * 4),
    "hops": ([LEFT] * 5, [10] * 5),
    "hops in releve": ([LEFT] * 4, [1] * 4),
    "leaps": ([LEFT, RIGHT, LEFT, RIGHT, LEFT], [10] * 5),
    "leaps in plie": ([LEFT, RIGHT, LEFT, RIGHT], [19] * 4),
    "assembles": ([LEFT, BOTH, LEFT, BOTH], [10] * 4),
    "assembles into plie": ([LEFT, BOTH, LEFT, BOTH], [10, 19, 10, 19]),
}
# forward (11) after a start in place
TRAVELLING = {
    "sautes forward": ([BOTH] * 5, [10] + [11] * 4),
    "hops forward": ([LEFT] * 5, [10] + [11] * 4),
    "leaps forward": ([LEFT, RIGHT, LEFT, RIGHT, LEFT], [10] + [11] * 4),
    "assembles forward": ([LEFT, BOTH, LEFT, BOTH], [10] + [11] * 3),
}


def score_of(name: str, bpm: float) -> Score:
    feet, codes = {**IN_PLACE, **TRAVELLING}[name]
    return jumps(feet, codes, bpm)


@cache
def danced(name: str, bpm: float):
    score = score_of(name, bpm)
    motion = score_to_motion(score, fps=FPS)
    return score, motion, motion_to_score(motion, bpm=bpm)


def supports(score: Score) -> list[tuple[str, int, float, float]]:
    """(side, code, start, end) of every support symbol, by start then side."""
    out = [
        (m.part.rsplit("_", 1)[1], m.code, m.start, m.end)
        for m in score
        if m.part.startswith("support_")
    ]
    return sorted(out, key=lambda x: (x[2], x[0]))


def assert_same_supports(want, got, start_tol: float) -> None:
    assert [(s, c) for s, c, _, _ in got] == [(s, c) for s, c, _, _ in want]
    last = max(w[2] for w in want)
    for (_, _, a, b), (_, _, x, y) in zip(want, got, strict=True):
        assert abs(x - a) <= start_tol
        if a < last:
            assert abs(y - b) <= GRID
        else:
            # the last support holds while the dancer stands on to the end of
            # the motion (Laban2Skel adds a beat): a hold lengthens its symbol
            assert y >= b - GRID


@pytest.mark.parametrize("bpm", [60, 120])
@pytest.mark.parametrize("name", IN_PLACE)
def test_jumps_in_place_come_back_with_their_feet_codes_and_beats(name, bpm):
    score, _, notated = danced(name, bpm)
    assert_same_supports(supports(score), supports(notated), GRID)


@pytest.mark.parametrize("name", ["sautes", "leaps", "assembles", "hops in releve"])
def test_a_flight_is_a_gap_in_both_support_columns(name):
    score, _, notated = danced(name, 120)
    got = supports(notated)
    want = supports(score)
    ends = sorted({b for *_, b in want})[:-1]
    starts = sorted({a for _, _, a, _ in want})[1:]
    for takeoff, landing in zip(ends, starts, strict=True):
        inside = [m for m in got if m[3] > takeoff + GRID and m[2] < landing - GRID]
        assert inside == []


@pytest.mark.parametrize("shape", ["jump", "leap"])
def test_the_issues_one_beat_flights_come_back(shape):
    # docs/skel2laban.md once: "both feet 0-1, a gap, both 2-3, a gap, both 4-5 ...
    # gives 0.125-beat forward-high supports on both feet at beat 2.375"
    feet = [BOTH] * 3 if shape == "jump" else [LEFT, RIGHT, LEFT]
    score = jumps(feet, [10] * 3, 60, support=1.0, gap=1.0)
    notated = motion_to_score(score_to_motion(score, fps=FPS), bpm=60)
    assert_same_supports(supports(score), supports(notated), GRID)


@pytest.mark.parametrize("shape", ["jump", "leap"])
def test_the_issues_one_beat_flights_travelling_forward_come_back(shape):
    # the same flights with the landings forward: the feet land on the beat, flat
    feet = [BOTH] * 3 if shape == "jump" else [LEFT, RIGHT, LEFT]
    score = jumps(feet, [10, 11, 11], 60, support=1.0, gap=1.0)
    notated = motion_to_score(score_to_motion(score, fps=FPS), bpm=60)
    assert_same_supports(supports(score), supports(notated), GRID)


@pytest.mark.parametrize("bpm", [60, 120])
@pytest.mark.parametrize("name", TRAVELLING)
def test_travelling_jumps_come_back_with_their_feet_and_codes(name, bpm):
    score, _, notated = danced(name, bpm)
    want = [(side, code) for side, code, *_ in supports(score)]
    assert [(side, code) for side, code, *_ in supports(notated)] == want


@pytest.mark.parametrize("name", TRAVELLING)
def test_travelling_jumps_come_back_forward_within_a_grid_step(name):
    score, _, notated = danced(name, 60)
    assert_same_supports(supports(score), supports(notated), GRID)


def touchdowns(motion, bpm: float, takeoffs: list[float]) -> list[float]:
    """The beat, after each takeoff beat, at which a foot's ankle or ball is first
    back within 3 cm of its height at rest (frame 0), from the joint positions."""
    xyz = motion.world_positions()
    names = motion.joint_names
    heights = []
    for joint in ("LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase"):
        y = xyz[:, names.index(joint), 1]
        heights.append(y - y[0])
    low = np.min(heights, axis=0)
    out = []
    for t in takeoffs:
        f0 = int(round(t * 60.0 / bpm * motion.fps)) + 1
        up = f0 + int(np.argmax(low[f0:] > 0.03))  # in the air
        down = up + int(np.argmax(low[up:] <= 0.03))
        out.append(down / motion.fps * bpm / 60.0)
    return out


@pytest.mark.parametrize("name", ["sautes forward", "leaps forward"])
def test_a_travelling_landing_starts_where_the_foot_touches_the_floor(name):
    # the support starts where the dance's foot is down again
    score, motion, notated = danced(name, 120)
    want = supports(score)
    takeoffs = sorted({b for *_, b in want})[:-1]
    landings = sorted({a for _, _, a, _ in supports(notated)})[1:]
    for got, down in zip(landings, touchdowns(motion, 120, takeoffs), strict=True):
        assert abs(got - down) <= GRID


@pytest.mark.parametrize("name", ["sautes", "leaps"])
def test_leg_gestures_of_a_flight_stay_inside_its_gap(name):
    # the legs bend in the air (Laban2Skel tucks the feet 10 cm); a leg gesture
    # read across a flight never overlaps that leg's own supports
    _, _, notated = danced(name, 120)
    for s in ("left", "right"):
        held = [(m.start, m.end) for m in notated.for_part(f"support_{s}")]
        for part in (f"leg_{s}", f"lower_leg_{s}"):
            for m in notated.for_part(part):
                assert all(m.end <= a + 1e-9 or m.start >= b - 1e-9 for a, b in held)


def test_a_flight_runs_from_the_first_frame_in_the_air_to_the_first_frame_down():
    # neither foot near the floor at frames 3, 5-6 and 9; at frame 4 the right
    # foot is down, which splits 3-6 in two. Frame 0 (in the air before the
    # motion shows a support) and 12-13 (still in the air at its end) are no
    # flights whose supports the motion shows
    n = 14
    left = np.ones(n, dtype=bool)
    left[[0, 3, 4, 5, 6, 9, 12, 13]] = False
    right = left.copy()
    right[4] = True
    feet = SimpleNamespace(near={"left": left, "right": right})
    assert flights(feet) == [(3, 4), (5, 7), (9, 10)]


@pytest.mark.parametrize(
    ("support", "gap", "bpm"),
    [(0.5, 0.5, 120), (0.75, 0.25, 120), (0.5, 0.25, 160)],
)
def test_runs_come_back_step_for_step(support, gap, bpm):
    # running forward, off one foot onto the other: the foot that took off stays
    # in the air through the other's support, so even an eighth of a second in
    # the air (the quicker two) is a flight, a gap in both columns
    score = jumps([LEFT, RIGHT] * 4, [10] + [11] * 7, bpm, support=support, gap=gap)
    notated = motion_to_score(score_to_motion(score, fps=FPS), bpm=bpm)
    assert_same_supports(supports(score), supports(notated), GRID)


def test_a_low_landing_reads_low_from_its_first_frame():
    """Found by review: a plié on the left foot, a small jump onto both feet
    landing low forward. The legs meet the floor nearly straight, then sink
    into the landing's give, which Skel2Laban discounts (a jump's own plié):
    the first 1/8 beat read as a middle step forward, then a low support in
    place. A support's frames in a give read low where its held part does."""
    moves = [
        Movement("support_left", 19, 0.0, 2.0),
        Movement("support_left", 20, 2.25, 2.0),
        Movement("support_right", 20, 2.25, 2.0),
    ]
    score = Score("a low landing", 60, 4, moves)
    back = motion_to_score(score_to_motion(score, fps=30), bpm=60)
    got = [(m.part, m.code) for m in back if m.part.startswith("support_")]
    assert got == [("support_left", 19), ("support_left", 20), ("support_right", 20)]
