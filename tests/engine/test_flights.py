"""Laban2Skel flights: a gap in both support columns (DESIGN.md) is the body in
the air, and a body in the air is a projectile. Its centre of mass (the
pelvis here) keeps the horizontal velocity it took off with and falls under
gravity, g = 9.81 m/s², so its height is a parabola whose apex the time in the
air gives (g t²/8 above the line from takeoff to landing). The landing foot
is on the floor at the scored landing beat, and feet that bear weight do not
slide.

The scores are the jumps of tests/engine/test_skel2laban_jumps.py (a jump, a
hop, a leap and an assemblé, in place and travelling forward), at 60 and 120
bpm, danced at 30 fps."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from daskel_app.engine.laban2skel.footsteps import (
    MAX_FLIGHT_RISE,
    bearing,
    plan_footsteps,
    sample_plan,
)
from daskel_app.engine.laban2skel.rig import SIDES, Rig
from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.session import LiveSession
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import turn_code
from daskel_app.skeleton.dancer import default_skeleton
from tests.engine.test_foot_smoothness import knee_bends
from tests.engine.test_session import assert_same_motion
from tests.engine.test_skel2laban_jumps import (
    BOTH,
    IN_PLACE,
    LEFT,
    RIGHT,
    TRAVELLING,
    jumps,
    score_of,
)

FPS = 30
G = 9.81
FOOT_JOINTS = {"left": ("LeftFoot", "LeftToeBase"), "right": ("RightFoot", "RightToeBase")}
NAMES = [*TRAVELLING, "sautes", "hops", "leaps", "assembles"]
CASES = [(name, bpm) for name in NAMES for bpm in (60, 120)]


@cache
def danced(name: str, bpm: float):
    score = score_of(name, bpm)
    return score, score_to_motion(score, fps=FPS)


def gaps(score) -> list[tuple[float, float, list[str]]]:
    """The flights of a score: (takeoff, landing) beats and the landing feet,
    read off its support symbols (a gap in both columns)."""
    supports = sorted(
        (m.start, m.end, m.part.rsplit("_", 1)[1]) for m in score if m.part.startswith("support_")
    )
    starts = sorted({a for a, _, _ in supports})
    out = []
    for a in starts[1:]:
        before = max(b for x, b, _ in supports if x < a)
        if before < a - 1e-9:
            out.append((before, a, [s for x, _, s in supports if abs(x - a) < 1e-9]))
    return out


def inside(score, motion, t0: float, t1: float) -> np.ndarray:
    """The frames strictly inside a flight from beat t0 to t1."""
    beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
    return np.flatnonzero((beats > t0 + 1e-9) & (beats < t1 - 1e-9))


def clearance(motion, side: str) -> np.ndarray:
    """How high `(frames,)` metres the lowest of a foot's joints (ankle, ball) is
    above where it is standing at rest (frame 0): 0 on the floor, flat or on
    its ball."""
    p = motion.world_positions()
    heights = []
    for joint in FOOT_JOINTS[side]:
        y = p[:, motion.joint_names.index(joint), 1]
        heights.append(y - y[0])
    return np.min(heights, axis=0)


def test_a_score_of_jumps_has_its_gaps():
    # the test's own reading of the scores: four flights, the landing feet
    score, _ = danced("leaps forward", 60)
    assert gaps(score) == [
        (0.5, 1.0, ["right"]),
        (1.5, 2.0, ["left"]),
        (2.5, 3.0, ["right"]),
        (3.5, 4.0, ["left"]),
    ]


@pytest.mark.parametrize(("name", "bpm"), CASES)
def test_in_the_air_the_pelvis_keeps_its_horizontal_velocity(name, bpm):
    # nothing pushes the body along the floor in the air: between two frames
    # the pelvis moves by the same vector, to rounding (1 mm/s, against speeds
    # of 0.5-2 m/s travelling: a pelvis that eases in or out of the flight, as
    # a spline through the takeoff and landing keys does, changes its speed by
    # tens of per cent)
    score, motion = danced(name, bpm)
    pelvis = motion.root_positions[:, [0, 2]]
    for t0, t1, _ in gaps(score):
        frames = inside(score, motion, t0, t1)
        velocity = np.diff(pelvis[frames], axis=0) * FPS
        assert np.abs(velocity - velocity.mean(axis=0)).max() < 1e-3, (t0, velocity)
        if name in TRAVELLING and t0 > 0.5:
            # after the first support (in place, code 10), every landing is
            # a step forward: the body flies forward, at least 0.3 m/s
            forward = velocity.mean(axis=0)[1]
            assert forward > 0.3, (t0, forward)


@pytest.mark.parametrize(("name", "bpm"), CASES)
def test_in_the_air_the_pelvis_rises_and_falls_under_gravity(name, bpm):
    # a parabola fitted to the pelvis' height in the air has the curvature of
    # g (within 10%) and fits it to a millimetre
    score, motion = danced(name, bpm)
    y = motion.root_positions[:, 1]
    for t0, t1, _ in gaps(score):
        frames = inside(score, motion, t0, t1)
        seconds = frames / FPS
        fit = np.polyfit(seconds, y[frames], 2)
        g = -2.0 * fit[0]
        assert abs(g - G) < 0.1 * G, (t0, g)
        assert np.abs(np.polyval(fit, seconds) - y[frames]).max() < 1e-3


@pytest.mark.parametrize(("name", "bpm"), CASES)
def test_the_legs_give_into_a_takeoff_and_out_of_a_landing(name, bpm):
    """The body leaves the floor rising at the speed its arc starts with and
    lands falling at g t/2 (t the time in the air: 2.45 m/s after half a
    second). Stiff legs stopped that fall dead in a frame and started the rise
    from a standstill (at 60 fps, 15 g after half a second in the air, 7.5 g
    after a quarter); a dancer's legs take it up in a plié. Around every
    takeoff and landing the pelvis speeds up or slows down at under 4 g (a
    dancer's landings meet ground reactions of some 3-5 times the body's
    weight), and it dips below where it stands before the takeoff and after
    the landing, by less than the arc rises."""
    score, _ = danced(name, bpm)
    fps = 60
    motion = score_to_motion(score, fps=fps)
    y = motion.root_positions[:, 1]
    speed = np.diff(y) * fps
    beats = np.arange(motion.frame_count) / fps / score.seconds_per_beat
    spb = score.seconds_per_beat
    for t0, t1, _ in gaps(score):
        seconds = (t1 - t0) * spb
        fall = G * seconds / 2.0  # m/s
        near = np.flatnonzero((beats > t0 - (t1 - t0)) & (beats < t1 + (t1 - t0)))
        accel = np.abs(np.diff(speed[near[:-1]])).max() * fps
        assert accel < 4.0 * G, (t0, accel / G, fall)
        f0, f1 = np.searchsorted(beats, [t0, t1])
        before = y[np.flatnonzero((beats > t0 - (t1 - t0)) & (beats < t0))]
        after = y[np.flatnonzero((beats > t1) & (beats < t1 + (t1 - t0)))]
        rise = min(G * seconds * seconds / 8.0, MAX_FLIGHT_RISE)
        for stand, around in ((y[f0], before), (y[f1], after)):
            dip = stand - around.min()
            assert 0.1 * rise < dip < rise, (t0, dip, rise)


@pytest.mark.parametrize("bpm", [60, 120])
def test_the_rise_is_what_the_time_in_the_air_gives(bpm):
    # half a beat in the air: 0.5 s at 60 bpm, 0.25 s at 120; at the flight's
    # middle the pelvis is g t²/8 (0.307 m, 0.077 m) over the line from where
    # it took off to where it lands (at 40 fps every takeoff, landing and
    # middle of these flights is a frame)
    score = score_of("sautes", bpm)
    fps = 40
    y = score_to_motion(score, fps=fps).root_positions[:, 1]
    spb = score.seconds_per_beat
    for t0, t1, _ in gaps(score):
        f0, f1 = round(t0 * spb * fps), round(t1 * spb * fps)
        arc = G * ((t1 - t0) * spb) ** 2 / 8.0
        assert y[(f0 + f1) // 2] - 0.5 * (y[f0] + y[f1]) == pytest.approx(arc, abs=0.003)


def test_a_flight_longer_than_a_dancer_can_stay_up_rises_no_higher_than_the_cap():
    # a whole second in the air would take a 1.23 m rise (g t²/8): the dancer
    # goes up MAX_FLIGHT_RISE (0.6 m) and floats, and still lands on the beat
    score = jumps([BOTH] * 3, [10, 11, 11], 60, support=1.0, gap=1.0)
    motion = score_to_motion(score, fps=FPS)
    y = motion.root_positions[:, 1]
    for t0, t1, _ in gaps(score):
        f0, f1 = round(t0 * FPS), round(t1 * FPS)
        rise = y[(f0 + f1) // 2] - 0.5 * (y[f0] + y[f1])
        assert rise == pytest.approx(MAX_FLIGHT_RISE, abs=0.003)
        for side in SIDES:
            h = clearance(motion, side)
            assert h[f1 - 3] > 0.05 and h[f1] <= 0.005


@pytest.mark.parametrize(("name", "bpm"), CASES)
def test_the_landing_foot_touches_the_floor_at_the_scored_landing(name, bpm):
    # the first frame a landing foot is back on the floor (its lowest joint
    # within 5 mm of where it stands at rest) is within 2 frames of the landing
    # beat, and it is still there two frames later
    score, motion = danced(name, bpm)
    spb = score.seconds_per_beat
    for t0, t1, feet in gaps(score):
        frames = inside(score, motion, t0, t1)
        for side in feet:
            h = clearance(motion, side)
            assert h[frames[len(frames) // 2]] > 0.05  # in the air
            start = frames[len(frames) // 2]
            down = start + int(np.argmax(h[start:] <= 0.005))
            want = t1 * spb * FPS
            assert abs(down - want) <= 2.0, (t1, side, down, want, h[start : start + 12])
            assert h[int(np.ceil(want)) + 2] <= 0.005


@pytest.mark.parametrize(("name", "bpm"), CASES)
def test_no_joint_goes_more_than_5_mm_below_the_floor(name, bpm):
    _, motion = danced(name, bpm)
    assert motion.world_positions()[..., 1].min() > -0.005


@pytest.mark.parametrize(("name", "bpm"), CASES)
def test_a_foot_that_bears_the_weight_does_not_slide(name, bpm):
    # planted, flat and bearing the weight (as test_laban2skel measures it),
    # the ball of the foot stays put to 5 mm: from the landing on
    score, motion = danced(name, bpm)
    rig = Rig(motion.skeleton)
    plan = plan_footsteps(score, rig)
    p = motion.world_positions()
    beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
    samples = sample_plan(plan, beats)
    checked = 0
    for side in SIDES:
        toe = rig.legs[side].toe
        for seg in plan.feet[side]:
            if seg.kind != "planted" or seg.releve0 != seg.releve1:
                continue
            sel = (beats >= seg.t0 - 1e-9) & (beats <= seg.t1 - 1e-9)
            sel &= (samples.toe_up[side] <= 0.0) & (bearing(plan, side, beats) >= 1.0)
            if sel.sum() < 2:
                continue
            xz = p[sel][:, toe][:, [0, 2]]
            slide = np.linalg.norm(xz - xz[0], axis=-1).max()
            assert slide < 0.005, f"{side} from beat {seg.t0}: slides {slide * 1000:.1f} mm"
            checked += 1
    assert checked >= len(gaps(score))  # every landing's foot was measured


# Runs and leaps: off one foot, onto the other. A run has no double support
# (that is what makes it a run and not a walk): the foot that took off stays
# in the air through the other foot's support and swings through, passing the
# supporting foot, to land in front of it at its own next landing.
RUNS = {
    ("leaps forward", 60): score_of("leaps forward", 60),
    ("leaps forward", 120): score_of("leaps forward", 120),
    ("leaps", 120): score_of("leaps", 120),
    # a quicker run: half-beat supports, quarter-beat flights at 160 bpm
    ("run", 160): jumps([LEFT, RIGHT] * 4, [10] + [11] * 7, 160, support=0.5, gap=0.25),
}


@cache
def run_danced(key):
    score = RUNS[key]
    return score, score_to_motion(score, fps=FPS)


def leaped(score) -> list[tuple[float, float, str, str]]:
    """(start, end, landing foot, the other foot) of every support on one foot
    landed from a flight that took off from the other foot alone."""
    out = []
    ones = sorted(
        (m.start, m.end, m.part.rsplit("_", 1)[1]) for m in score if m.part.startswith("support_")
    )
    for (_, b0, s0), (a, b, s) in zip(ones, ones[1:], strict=False):
        if s != s0 and a > b0 + 1e-9:
            out.append((a, b, s, s0))
    return out


@pytest.mark.parametrize("key", RUNS)
def test_a_run_has_no_double_support(key):
    # through every support landed from a leap that takes off again, the foot
    # that took off is off the floor (its lowest joint 2 cm or more above where
    # it stands at rest); in the last, it comes down as the dancer stops
    score, motion = run_danced(key)
    assert len(leaped(score)) >= 3
    for a, b, _, other in leaped(score)[:-1]:
        frames = inside(score, motion, a, b)
        h = clearance(motion, other)[frames]
        assert h.min() > 0.02, (a, other, h.min())


@pytest.mark.parametrize("key", [k for k in RUNS if k[0] != "leaps"])
def test_a_running_foot_swings_through_past_the_supporting_foot(key):
    # travelling forward, the free foot is behind the supporting foot as that
    # foot lands and in front of it as it takes off, and it never goes back
    score, motion = run_danced(key)
    p = motion.world_positions()
    spb = score.seconds_per_beat
    ankle = {s: motion.joint_names.index(j) for s, (j, _) in FOOT_JOINTS.items()}
    for a, b, s, other in leaped(score)[1:-1]:  # the landings forward, and on
        fa, fb = round(a * spb * FPS), round(b * spb * FPS)
        support_z = p[fa, ankle[s], 2]
        assert p[fa, ankle[other], 2] < support_z - 0.1
        assert p[fb, ankle[other], 2] > support_z + 0.1
        assert np.all(np.diff(p[fa : fb + 1, ankle[other], 2]) > -1e-3)


@pytest.mark.parametrize("key", RUNS)
def test_a_run_ends_on_both_feet_side_by_side(key):
    # the last free foot closes beside the last support as the run stops
    score, motion = run_danced(key)
    p = motion.world_positions()[-1]
    left, right = (p[motion.joint_names.index(j)] for j, _ in FOOT_JOINTS.values())
    for side in SIDES:
        assert clearance(motion, side)[-1] <= 0.005
    assert abs(left[2] - right[2]) < 0.01  # side by side: neither ahead
    assert 0.1 < left[0] - right[0] < 0.4  # the left foot to the dancer's left


@pytest.mark.parametrize("name", IN_PLACE)
def test_jumps_in_place_stay_in_place(name):
    # in place, a flight goes nowhere forward or back (the pelvis sways over
    # the foot it lands on, sideways, only)
    score, motion = danced(name, 120)
    z = motion.root_positions[:, 2]
    assert np.abs(z).max() < 0.01


def test_support_edits_around_flights_in_a_live_session_equal_a_full_solve():
    # the live session plans again from the edited support and takes the rest
    # over from the last plan where it is the same moved: a flight's keys
    # depend on the supports on both sides (the takeoff support's time, the
    # landing's), so edits of either, of its length and of the step's
    # direction, must give what a full solve of the edited score gives
    feet = [BOTH, LEFT, RIGHT, LEFT, BOTH, BOTH, LEFT, LEFT, RIGHT, BOTH]
    score = jumps(feet, [10, 11, 11, 12, 11, 19, 11, 10, 18, 11], 120)
    session = LiveSession(score)
    left = score.for_part("support_left")
    right = score.for_part("support_right")
    edits = [
        lambda: score.change_code(left[2], 2),  # the flight's step, on the balls of the feet
        lambda: score.change_duration(right[1], 0.25),  # a takeoff support shortened
        lambda: score.move(score.for_part("support_right")[1], 1.25),  # a takeoff's start
        lambda: _start_earlier(score, score.for_part("support_right")[2], 0.25),  # end kept
        lambda: score.change_duration(score.for_part("support_left")[4], 0.75),  # no gap
        lambda: score.remove(score.for_part("support_left")[5]),  # a longer flight
        lambda: score.change_code(score.for_part("support_right")[-1], 13),
    ]
    for edit in edits:
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


def _start_earlier(score, m, by: float) -> None:
    """Move a symbol's start `by` beats earlier, keeping its end."""
    end, start = m.end, m.start - by
    score.move(m, start)
    moved = next(x for x in score.for_part(m.part) if abs(x.start - start) < 1e-9)
    score.change_duration(moved, end - start)


def test_run_edits_in_a_live_session_equal_a_full_solve():
    # a running foot's swing is planned where it lands, two supports after it
    # took off: edits between, at and after its landing, and ones that make it
    # come down another way (a step with no flight before it, a hop on the
    # other foot, a turn on either foot), give what a full solve gives
    score = jumps([LEFT, RIGHT] * 4, [10] + [11] * 7, 120)
    session = LiveSession(score)

    def nth(side: str, k: int):
        return score.for_part(f"support_{side}")[k]

    edits = [
        lambda: score.change_code(nth("right", 1), 12),  # a landing's direction
        lambda: score.change_code(nth("left", 2), turn_code(2)),  # a landing on a turn
        # no flight before that turn: the left foot, in the air since beat 2.5,
        # comes down to turn on
        lambda: score.change_duration(nth("right", 1), 1.0),
        # the right foot, in the air since 1.5, steps with no flight before it
        lambda: score.change_duration(nth("left", 1), 1.0),
        # a turn on the supporting foot while the other is in the air
        lambda: score.add(Movement("support_right", turn_code(-1), 7.5, 0.5)),
        # a step on the foot just landed on, with the other in the air since 5.5
        lambda: score.add(Movement("support_left", 11, 6.5, 0.5)),
        lambda: score.remove(nth("right", 0)),  # a hop on the left: the right comes down
        lambda: score.change_code(nth("left", 0), 19),
    ]
    for edit in edits:
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


def grand_jete(bpm: float) -> Score:
    """Leaps off the left foot onto the right and back, each landing leg lifted
    forward (leg forward middle) through the takeoff, the other leg behind
    (backward middle) through the flight: a gesture of the landing leg holds
    until its support."""
    moves = [
        Movement("support_left", 10, 0.0, 1.0),
        Movement("leg_right", 11, 0.5, 1.0),
        Movement("leg_left", 15, 1.0, 1.0),
        Movement("support_right", 11, 2.0, 1.0),
        Movement("leg_left", 11, 2.5, 1.0),
        Movement("leg_right", 15, 3.0, 1.0),
        Movement("support_left", 11, 4.0, 1.0),
    ]
    return Score("grand jeté", bpm, 4, moves)


@pytest.mark.parametrize("bpm", [60, 90, 120])
def test_a_leg_lifted_into_a_leap_lands_at_the_scored_landing(bpm):
    # the landing foot's leg gesture lets go in the air: the foot is down
    # within 2 frames of the landing beat (it came down half a beat late,
    # the pelvis at standing height over no foot), and both legs were lifted
    score = grand_jete(bpm)
    motion = score_to_motion(score, fps=FPS)
    spb = score.seconds_per_beat
    for t0, t1, feet in gaps(score):
        frames = inside(score, motion, t0, t1)
        for side in feet:
            h = clearance(motion, side)
            assert h[frames].max() > 0.3  # the gesture lifted it
            start = frames[len(frames) // 2]
            down = start + int(np.argmax(h[start:] <= 0.005))
            want = t1 * spb * FPS
            assert abs(down - want) <= 2.0, (t1, side, down, want)


def test_edits_that_make_or_close_a_flight_before_a_lifted_leg_equal_a_full_solve():
    # whether a leg gesture lets go in the air or on the floor depends on the
    # other foot's support before it: edits of that support change it
    score = grand_jete(90)
    session = LiveSession(score)
    edits = [
        lambda: score.change_duration(score.for_part("support_left")[0], 2.0),  # no flight
        lambda: score.change_duration(score.for_part("support_left")[0], 1.5),  # a short one
        lambda: score.move(score.for_part("support_right")[0], 2.25),  # a later landing
        lambda: score.remove(score.for_part("leg_right")[0]),
    ]
    for edit in edits:
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


# Leaps and flights into other supports: each foot's path stays one sequence in
# time, and the free foot comes down (found by review: a turn on both feet after
# a leap left the leaping foot in the air, its path running back in time, and
# the foot jumped 62 cm between two frames; a leap in place kept the free foot
# in the air through every later support).
INTO = {
    "a leap, then a turn on both feet": [
        ("support_left", 10, 0, 0.5),
        ("support_right", 11, 1, 0.5),
        ("support_left", 34, 1.5, 1),
        ("support_right", 34, 1.5, 1),
        ("support_left", 11, 2.5, 1),
    ],
    "a leap in place, then steps on the foot landed on": [
        ("support_right", 10, 0, 0.5),
        ("support_left", 10, 1, 0.5),
        ("support_left", 10, 1.5, 1),
        ("support_left", 10, 2.5, 1),
        ("support_left", 10, 3.5, 2.5),
    ],
    "a leap, then a whole turn on the foot landed on": [
        ("support_left", 11, 0, 0.5),
        ("support_right", 11, 1, 0.5),
        ("support_right", 38, 1.5, 1),
        ("support_left", 11, 2.5, 1),
    ],
    "a jump onto a whole turn": [
        ("support_left", 10, 0, 1),
        ("support_right", 10, 0, 1),
        ("support_left", 38, 1.5, 2),
    ],
    "a turn on both feet, one symbol longer": [
        ("support_left", 34, 0, 1),
        ("support_right", 34, 0, 2),
        ("support_left", 11, 1, 1),
    ],
}


@pytest.mark.parametrize("name", INTO)
def test_after_a_leap_each_foot_moves_on_in_time_and_comes_down(name):
    score = Score(name, 120, 4, [Movement(p, c, a, d) for p, c, a, d in INTO[name]])
    plan = plan_footsteps(score, Rig(default_skeleton()))
    for side, segments in plan.feet.items():
        for x, y in zip(segments, segments[1:], strict=False):
            assert y.t0 >= x.t1 - 1e-9, (side, x.t0, x.t1, y.t0)
    motion = score_to_motion(score, fps=120)
    p = motion.world_positions()
    # no foot jumps (a foot moves under 5 cm in 1/120 s: 6 m/s)
    for joints in FOOT_JOINTS.values():
        j = motion.joint_names.index(joints[0])
        assert np.linalg.norm(np.diff(p[:, j], axis=0), axis=1).max() < 0.05
    # both feet on the floor once the score is over
    for side in SIDES:
        assert clearance(motion, side)[-1] <= 0.005
    # the legs do not pass through each other (knees 10 cm apart and more)
    knees = [motion.joint_names.index(j) for j in ("LeftLeg", "RightLeg")]
    assert np.linalg.norm(p[:, knees[0]] - p[:, knees[1]], axis=1).min() > 0.1
    if name.startswith("a leap in place"):
        # the right foot, which took off at 0.5, is down by the end of the next support
        f = round(2.5 * score.seconds_per_beat * 120)
        assert clearance(motion, "right")[f:].max() <= 0.005


KICKS = {
    # a leg lifted as the other foot steps: a side kick with a side step, a
    # front kick with a step forward, a back kick with a step back
    "side": [("support_left", 10, 0.0, 1.0), ("leg_left", 17, 1.0, 1.0)]
    + [("support_right", 13, 1.0, 1.0), ("support_left", 10, 2.0, 1.0)],
    "front": [("support_left", 11, 0.0, 1.0), ("leg_left", 11, 1.0, 1.0)]
    + [("support_right", 11, 1.0, 1.0), ("support_left", 11, 2.0, 1.0)],
    "back": [("support_right", 15, 0.0, 1.0), ("leg_right", 15, 1.0, 1.0)]
    + [("support_left", 15, 1.0, 1.0), ("support_right", 15, 2.0, 1.0)],
    # from both feet: the stepping foot shifts the weight first and swings
    # after the kick has begun (both feet were 6 cm up)
    "from both feet": [("support_left", 10, 0.0, 1.0), ("support_right", 10, 0.0, 1.0)]
    + [("leg_left", 11, 1.0, 1.0), ("support_right", 11, 1.0, 1.0)]
    + [("support_left", 11, 2.0, 1.0)],
    # a kick written a quarter beat before the other foot's step
    "early": [("support_left", 11, 0.0, 1.0), ("leg_left", 11, 0.75, 1.25)]
    + [("support_right", 11, 1.0, 1.0), ("support_left", 11, 2.0, 1.0)],
}


@pytest.mark.parametrize("bpm", [90, 120, 160])
@pytest.mark.parametrize("name", sorted(KICKS))
def test_a_leg_kicking_out_as_the_other_foot_steps_leaves_no_flight(name, bpm):
    # the score has no gap in its support columns: one foot is on the floor at
    # every frame. The kicking leg waits for the stepping foot to come down (it
    # lifted at once, and both feet were 4.4 cm up: an unwritten hop)
    score = Score(tempo_bpm=bpm, movements=[Movement(*m) for m in KICKS[name]])
    assert not gaps(score)
    motion = score_to_motion(score, fps=FPS)
    lowest = np.minimum(clearance(motion, "left"), clearance(motion, "right"))
    f = int(np.argmax(lowest))
    assert lowest[f] < 0.01, f"both feet {lowest[f] * 100:.1f} cm up at frame {f}"
    # and the kick still reaches its height by the end of its beat
    gesture = next(m for m in score if m.part.startswith("leg_"))
    side = gesture.part.rsplit("_", 1)[1]
    end = round(gesture.end * score.seconds_per_beat * FPS)
    assert clearance(motion, side)[end] > 0.3


def test_the_weight_a_foot_bears_does_not_depend_on_the_beats_asked_with_it():
    # (found by fuzzing the live session) the left foot's step back over 1.5
    # beats ends after the right foot's step forward that starts within it: the
    # planner's weight entries (written support by support) are out of time
    # order, and the bearing read at a few frames differed from the bearing
    # read at all of them, the pelvis 4-5 cm off
    score = Score(tempo_bpm=120)
    for m in [("support_left", 10, 0.0, 1.0), ("support_right", 10, 0.0, 1.0)]:
        score.add(Movement(*m))
    score.add(Movement("support_left", 15, 1.0, 1.5))
    score.add(Movement("support_right", 11, 1.5, 0.5))
    score.add(Movement("support_right", 10, 3.0, 1.0))
    plan = plan_footsteps(score, Rig(default_skeleton()))
    beats = np.arange(0.0, 4.5, 1.0 / 30)
    for side in SIDES:
        whole = bearing(plan, side, beats)
        for lo in range(0, beats.size, 5):
            part = bearing(plan, side, beats[lo : lo + 5])
            np.testing.assert_array_equal(part, whole[lo : lo + 5], err_msg=f"{side} at {lo}")


@pytest.mark.parametrize("bpm", [90, 140])
@pytest.mark.parametrize("code", [11, 13, 15, 17, 20, 2])
def test_both_feet_stepping_off_both_feet_leave_one_on_the_floor(code, bpm):
    # a support in both columns that moves both feet, from both feet, with no
    # gap before it: the feet step one after the other (both swung at once,
    # 6-18 cm up together: an unwritten jump)
    rows = [("support_left", code, 0.0, 1.0), ("support_right", code, 0.0, 1.0)]
    rows += [("support_left", 10, 1.0, 1.0), ("support_right", 10, 1.0, 1.0)]
    score = Score(tempo_bpm=bpm, movements=[Movement(*m) for m in rows])
    assert not gaps(score)
    motion = score_to_motion(score, fps=FPS)
    lowest = np.minimum(clearance(motion, "left"), clearance(motion, "right"))
    assert lowest.max() < 0.01
    # and both got there: the feet are as far apart at the end as at the start
    p = motion.world_positions()
    feet = [motion.joint_names.index(j) for j in ("LeftFoot", "RightFoot")]
    width = np.linalg.norm(p[:, feet[0]] - p[:, feet[1]], axis=1)
    assert width[-1] == pytest.approx(width[0], abs=0.01)


@pytest.mark.parametrize("code", [11, 15, 17, 20])
def test_skel2laban_reads_both_feet_stepping_as_one_support_of_both(code):
    # read as they were written, where the feet stepped off together it read
    # a support in place first and the step half a beat late. (To the right,
    # 13, the right foot leads and the left foot's closing still reads as a
    # place step of its own: not asserted.)
    from daskel_app.engine.skel2laban import motion_to_score

    rows = [("support_left", code, 0.0, 1.0), ("support_right", code, 0.0, 1.0)]
    score = Score(tempo_bpm=90, movements=[Movement(*m) for m in rows])
    back = motion_to_score(score_to_motion(score, fps=60))
    first = sorted((m for m in back if m.part.startswith("support_")), key=lambda m: m.start)
    assert [(m.part, m.code, m.start) for m in first[:2]] == [
        ("support_left", code, 0.0),
        ("support_right", code, 0.0),
    ]


def test_a_landing_on_a_turn_far_from_where_the_body_took_off_flies_there():
    """Found by a generator of jumps and turns: a relevé on the left foot, a
    jump onto the right stepping back, and a jump onto a turn on the left foot,
    which was left where it stood, 0.56 m ahead. The body took off and landed
    in place, the weight came onto that foot out of the hip's reach, and the
    pelvis dropped 24 cm in the landing frame (some 90 g at 60 fps). The body
    now flies to the foot it lands on, as a leap does: the pelvis travels in
    the air and never speeds up or slows down by more than 4 g."""
    moves = [
        Movement("support_left", 1, 0.0, 0.5),
        Movement("support_right", 15, 1.0, 0.5),
        Movement("support_left", 33, 2.0, 1.0),
        Movement("support_right", 1, 3.5, 1.0),
    ]
    fps = 60
    motion = score_to_motion(Score(tempo_bpm=120, movements=moves), fps=fps)
    y = motion.root_positions[:, 1]
    assert np.abs(np.diff(y, 2)).max() * fps * fps < 4.0 * G
    # in the air (beats 1.5–2.0: frames 45–60) it travels toward the left foot
    z = motion.root_positions[:, 2]
    assert z[59] - z[46] > 0.2


def _both(code: int, start: float, duration: float) -> list[Movement]:
    return [Movement(f"support_{s}", code, start, duration) for s in SIDES]


# found by review: short supports between long flights, whose gives (each over
# three quarters of its flight's time) reached past their supports and added up
SHORT_SUPPORTS = {
    "jumps, 72 bpm": (
        72,
        _both(10, 0.0, 2.0)
        + _both(13, 2.75, 0.25)
        + _both(6, 3.25, 2.0)
        + _both(22, 6.0, 0.5)
        + _both(18, 7.25, 0.25)
        + _both(22, 8.5, 0.5)
        + _both(1, 10.0, 2.0),
    ),
    "leaps, 72 bpm": (
        72,
        [
            Movement("support_left", 10, 0.0, 0.5),
            Movement("support_right", 24, 2.0, 1.5),
            Movement("support_left", 19, 4.25, 0.5),
            Movement("support_right", 26, 5.75, 0.25),
            Movement("support_left", 20, 6.25, 1.5),
        ],
    ),
    "a quick first and last support, 60 bpm": (60, _both(10, 0.0, 0.25) + _both(10, 1.75, 0.25)),
}


@pytest.mark.parametrize("key", SHORT_SUPPORTS)
def test_a_give_stays_on_its_own_supports_and_within_a_plie(key):
    """The give into a takeoff and out of a landing shares the time on the
    floor between two flights; it never reaches into the air (there the
    pelvis's height is the parabola of the flight's rise) nor before the score's
    start or past the motion's end (the dancer starts standing and ends at
    rest), and it stays a plié: the pelvis above the knees, no knee bent past
    120° (the knee's limit is 150°). The gives added up to a 0.53 m dip, the
    knee at its limit and the pelvis 16 cm below it; a motion began crouched."""
    bpm, moves = SHORT_SUPPORTS[key]
    score = Score(tempo_bpm=bpm, movements=moves)
    motion = score_to_motion(score, fps=FPS)
    y = motion.root_positions[:, 1]
    rest = score_to_motion(Score(tempo_bpm=bpm, movements=_both(10, 0.0, 1.0)), fps=FPS)
    standing = rest.root_positions[0, 1]
    assert y[0] == pytest.approx(standing, abs=1e-3)
    assert abs(y[-1] - y[-2]) * FPS < 0.01  # m/s: at rest
    for t0, t1, _ in gaps(score):
        frames = inside(score, motion, t0, t1)
        seconds = frames / FPS
        fit = np.polyfit(seconds, y[frames], 2)
        # the arc of its rise, g t²/8 capped (a longer flight floats)
        t = (t1 - t0) * score.seconds_per_beat
        rise = min(G * t * t / 8.0, MAX_FLIGHT_RISE)
        assert -2.0 * fit[0] == pytest.approx(8.0 * rise / (t * t), rel=0.02), t0
        assert np.abs(np.polyval(fit, seconds) - y[frames]).max() < 1e-3, t0
    p = motion.world_positions()
    rig = Rig(motion.skeleton)
    for side, bend in knee_bends(motion).items():
        assert np.all(p[:, rig.legs[side].middle, 1] < y), side
        assert bend.max() < 120.0, (side, bend.max())
