"""Laban2Skel: the feet and knees turn at a dancer's speed, never by a jump between frames."""

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app.engine.laban2skel.footsteps import plan_footsteps
from daskel_app.engine.laban2skel.rig import SIDES, Rig
from daskel_app.engine.laban2skel.solve import frame_beats, score_to_motion, support_legs
from daskel_app.notation.formats import load_score
from daskel_app.notation.score import Movement, Score
from daskel_app.skeleton.dancer import default_skeleton

SCORES = Path(__file__).parents[2] / "scores"
# every bundled score whose feet step (the others hold the feet still, or lift a
# leg into a gesture, where the foot follows the leg)
STEPPING = [
    "cha-cha",
    "two-step-walk",
    "waltz-box",
    "turning-sequence",
    "unit-support_left",
    "unit-support_right",
]
# A walking foot turns at up to some 400-500 °/s, around toe-off (Winter's
# foot-segment kinematics); a pivot adds the body's turn. No foot of these
# scores is asked for more than 600 °/s: 20° a frame at 30 fps, 10° at 60.
MOST_DEGREES_PER_SECOND = 600.0


@cache
def danced(name: str, fps: float):
    score = load_score(SCORES / f"{name}.daskel.json")
    return score, score_to_motion(score, fps=fps)


def foot_turns(motion) -> dict[str, np.ndarray]:
    """Degrees each foot and toe joint turns (world rotation) from each frame to the next."""
    _, world = motion.world_transforms()
    out = {}
    for side in SIDES:
        leg = Rig(motion.skeleton).legs[side]
        for joint in (leg.end, leg.toe):
            r = Rotation.from_quat(world[:, joint])
            out[motion.joint_names[joint]] = np.degrees((r[:-1].inv() * r[1:]).magnitude())
    return out


@pytest.mark.parametrize("fps", [30.0, 60.0])
@pytest.mark.parametrize("name", STEPPING)
def test_no_foot_turns_faster_than_a_dancers(name, fps):
    _, motion = danced(name, fps)
    most = MOST_DEGREES_PER_SECOND / fps
    for joint, turns in foot_turns(motion).items():
        f = int(np.argmax(turns))
        assert turns[f] <= most, f"{name} {joint} turns {turns[f]:.1f}° at frame {f + 1}"


def test_a_heel_strike_out_of_reach_does_not_snap_onto_the_ball():
    # unit-support_left, beat 9: the free right foot closes beside the left one
    # in relevé, heel first, where its hip cannot reach its heel; it used to
    # land on its heel and then, once the toes were down, turn 42° onto its ball
    # in one frame. Now it rolls over several frames, never above 12° a frame
    score, motion = danced("unit-support_left", 30.0)
    turns = foot_turns(motion)["RightFoot"]
    near = slice(int(8.5 * 30), int(9.6 * 30))
    assert turns[near].max() <= 360.0 / 30 + 1e-6  # FOOT_PITCH_SPEED
    _, world = motion.world_transforms()
    # and it does roll: the foot is pitched well up around beat 9
    pitch = Rotation.from_quat(world[near, motion.joint_names.index("RightFoot")])
    assert np.degrees(pitch.magnitude()).max() > 20.0


def test_a_fast_step_leaves_the_floor_rolled_and_lowers_its_heel_in_the_air():
    # cha-cha beat 2: the trailing left foot is far behind the pelvis when it
    # lifts; the roll it needs grows at most 12° a frame, and it unrolls as fast
    score, motion = danced("cha-cha", 30.0)
    turns = foot_turns(motion)["LeftFoot"]
    assert turns[int(1.5 * 15) : int(2.5 * 15)].max() <= 12.0 + 1e-6
    _, world = motion.world_transforms()
    foot = Rotation.from_quat(world[:, motion.joint_names.index("LeftFoot")])
    assert np.degrees(foot.magnitude()[int(1.5 * 15) : int(2.2 * 15)]).max() > 30.0


def test_the_feet_do_not_depend_on_which_frames_are_posed():
    # the roll is rate-limited over time, not over the frames asked for: the
    # live session poses a slice of the frames and must get the full solve's
    score = load_score(SCORES / "cha-cha.daskel.json")
    rig = Rig(default_skeleton())
    plan = plan_footsteps(score, rig)
    beats = frame_beats(score, 30.0)
    whole = support_legs(score, rig, plan, beats)
    for lo, hi in [(20, 35), (28, 29), (90, 100)]:
        part = support_legs(score, rig, plan, beats[lo:hi])
        np.testing.assert_array_equal(part.root, whole.root[lo:hi])
        for s in SIDES:
            np.testing.assert_array_equal(part.ik_quat[s], whole.ik_quat[s][lo:hi])


def test_the_feet_do_not_depend_on_the_frame_rate():
    # every other frame at 60 fps is a frame at 30 fps: the same foot pose
    score = load_score(SCORES / "cha-cha.daskel.json")
    rig = Rig(default_skeleton())
    plan = plan_footsteps(score, rig)
    slow = support_legs(score, rig, plan, frame_beats(score, 30.0))
    fast = support_legs(score, rig, plan, frame_beats(score, 60.0)[::2])
    for s in SIDES:
        a = Rotation.from_quat(slow.ik_quat[s][:, 2])
        b = Rotation.from_quat(fast.ik_quat[s][:, 2])
        assert math.degrees((a.inv() * b).magnitude().max()) < 1e-6


# About the fastest a knee turns: a football kick's extension, some 2,000 °/s
# (a sprinter's swing: 1,000-1,500 °/s)
MOST_KNEE_DEGREES_PER_SECOND = 2000.0


def knee_bends(motion) -> dict[str, np.ndarray]:
    """Degrees each knee is bent from straight, per frame."""
    positions = motion.world_positions()
    out = {}
    for side in SIDES:
        leg = Rig(motion.skeleton).legs[side]
        hip, knee, ankle = (positions[:, j] for j in (leg.root, leg.middle, leg.end))
        u, v = hip - knee, ankle - knee
        cos = (u * v).sum(-1) / np.linalg.norm(u, axis=-1) / np.linalg.norm(v, axis=-1)
        out[side] = 180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out


@pytest.mark.parametrize("name", STEPPING)
def test_no_knee_turns_faster_than_a_kick(name):
    # at 240 fps, between the frames the editor and a 30 or 60 fps export show:
    # a trailing foot lifting off out of reach left with its leg straight and
    # bent it at once when its swing came within reach (the cha-cha's right
    # knee, beat 2.5: 26° in a 120th of a second, 3,200 °/s), and a leg kept in
    # reach by the foot roll straightened and bent again at 60 Hz (11.5°)
    fps = 240.0
    _, motion = danced(name, fps)
    most = MOST_KNEE_DEGREES_PER_SECOND / fps
    for side, bend in knee_bends(motion).items():
        steps = np.abs(np.diff(bend))
        f = int(np.argmax(steps))
        assert steps[f] <= most, f"{name} {side} knee turns {steps[f]:.1f}° at frame {f + 1}"


def test_a_leg_the_roll_keeps_in_reach_stays_at_its_reach_between_frames_of_30_fps():
    # the two-step walk's trailing right leg, beats 0.85-1: the pelvis moves
    # away and the foot rolls onto its ball to keep the leg at REACH of its
    # length, the knee bent 2 acos(REACH) = 11.46°; the roll was found on a
    # 60 Hz grid and dipped between its points, so at 240 fps the knee went
    # 4.6, 7.4, 9.6, 11.5, 0, 4.8, ...
    from daskel_app.engine.laban2skel.footsteps import REACH

    score, motion = danced("two-step-walk", 240.0)
    beats = frame_beats(score, 240.0)
    held = (beats >= 0.85) & (beats <= 1.0)
    bend = knee_bends(motion)["right"][held]
    assert np.abs(bend - 2.0 * math.degrees(math.acos(REACH))).max() < 0.5
    # and the foot stays where it is planted: the leg overstretched between
    # the grid points moved the ball 0.5-4 mm a frame at 60 Hz
    toe = motion.world_positions()[held, Rig(motion.skeleton).legs["right"].toe]
    assert np.linalg.norm(np.diff(toe, axis=0), axis=-1).max() < 0.3e-3


def test_a_swinging_foot_leaves_and_meets_the_floor_with_no_speed():
    # the swing's lift rose as sin(π f): the ankle left the floor at π·lift over
    # the swing's time at once (1.5 m/s in the cha-cha's quick steps) and hit
    # it as fast; a foot eases off and onto the floor, so over the first and
    # last 2 % of each swing the lift is under 1 % of its height (sin²)
    from daskel_app.engine.laban2skel.footsteps import SWING_KIND, foot_arrays, sample_plan

    score = load_score(SCORES / "cha-cha.daskel.json")
    plan = plan_footsteps(score, Rig(default_skeleton()))
    checked = 0
    for side in SIDES:
        seg = foot_arrays(plan, side)
        for t0, t1, kind, lift in zip(seg["t0"], seg["t1"], seg["kind"], seg["lift"], strict=True):
            if kind != SWING_KIND or lift <= 0.0:
                continue
            f = np.array([0.02, 0.5, 0.98])
            got = sample_plan(plan, t0 + f * (t1 - t0), pelvis=False).lift[side]
            assert got[1] == pytest.approx(lift)
            assert got[0] < 0.01 * lift and got[2] < 0.01 * lift
            checked += 1
    assert checked >= 8  # the cha-cha's ten steps, less those in place


def test_a_captured_dancer_with_legs_of_different_lengths_never_locks_a_knee():
    # a captured skeleton's legs differ by some millimetres: each leg stretches
    # to REACH of its own length (with the mean of the two, a leg 2 % shorter
    # than the other reached its full length and locked straight)
    from daskel_app.engine.laban2skel.footsteps import REACH
    from daskel_app.skeleton.motion import Skeleton

    rest = default_skeleton()
    offsets = rest.offsets.copy()
    for name in ("LeftLeg", "LeftFoot"):  # the left thigh and shin, 2 % longer
        offsets[rest.names.index(name)] *= 1.02
    dancer = Skeleton(rest.names, rest.parents, offsets, rest.channels, rest.end_sites, rest.unit)
    straightest = 2.0 * math.degrees(math.acos(REACH))
    for name in ("cha-cha", "two-step-walk"):
        score = load_score(SCORES / f"{name}.daskel.json")
        motion = score_to_motion(score, fps=120.0, skeleton=dancer)
        for side, bend in knee_bends(motion).items():
            assert bend.min() > straightest - 0.5, f"{name} {side} knee at {bend.min():.1f}°"


@pytest.mark.parametrize(
    "moves",
    [
        # on the ball of the foot after a step, the leg lifts forward high
        [("support_left", 11, 0, 1), ("leg_right", 2, 1, 1), ("leg_right", 19, 2, 1)],
        # the leg lifts forward into a leap
        [("support_left", 11, 0, 1), ("leg_right", 11, 1, 0.5), ("support_right", 11, 1.5, 1)],
    ],
)
def test_the_toes_straighten_as_a_leg_lifts_off_its_ball(moves):
    # a foot on its ball has its toes bent flat on the floor; lifting into a
    # gesture they straighten with the gesture's weight (they turned 40-52° in
    # a frame, 4,700-6,200 °/s at 120 fps), within a dancer's speed
    score = Score(
        tempo_bpm=100, movements=[Movement(p, c, float(a), float(d)) for p, c, a, d in moves]
    )
    motion = score_to_motion(score, fps=120.0)
    toe = Rotation.from_quat(motion.rotations[:, motion.joint_names.index("RightToeBase")])
    turns = np.degrees((toe[:-1].inv() * toe[1:]).magnitude())
    assert turns.max() * motion.fps <= MOST_DEGREES_PER_SECOND
    assert np.degrees(toe.magnitude()).max() > 20.0  # the toes were bent


def _rolls_out_of_reach(seed: int, n: int = 400):
    """Feet planted out of their hip's reach (n of them, random), each with the
    ball roll that would bring it in (solve._BallRoll), and the reach."""
    from daskel_app.engine.laban2skel.solve import MAX_ROLL, _BallRoll, _reach

    rig = Rig(default_skeleton())
    rng = np.random.default_rng(seed)
    side = "left"
    limit = _reach(rig, side)
    hip_height = rig.rest[rig.legs[side].root][1]
    angle = rng.uniform(-math.pi, math.pi, n)
    # a foot 0.15-0.45 m off under a hip 0-6 cm low: some out of reach by a little
    away = rng.uniform(0.15, 0.45, n)
    ground = np.column_stack([away * np.sin(angle), np.zeros(n), away * np.cos(angle)])
    hip = np.column_stack([np.zeros(n), hip_height - rng.uniform(0.0, 0.06, n), np.zeros(n)])
    heading = rng.uniform(-math.pi, math.pi, n)
    roll = _BallRoll(rig, side, ground, heading, hip)
    lo = np.zeros(n)
    far = roll.squared_distance(lo) > limit * limit
    roll = _BallRoll(rig, side, ground[far], heading[far], hip[far])
    lo = lo[far]
    hi = np.maximum(np.minimum(roll.closest(), MAX_ROLL), lo)
    return rig, side, limit, roll, lo, hi, (ground[far], heading[far], hip[far])


def test_a_foot_out_of_reach_rolls_onto_its_ball_as_little_as_brings_it_in():
    _, _, limit, roll, lo, hi, _ = _rolls_out_of_reach(1)
    heel = roll.within(limit, lo, hi)
    # a dense scan of the raise: the first at which the ankle is in reach
    steps = np.linspace(0.0, 1.0, 20001)
    scan = lo[:, None] + (hi - lo)[:, None] * steps
    inside = roll.squared_distance(scan.T).T <= limit * limit  # (m, n) against (n,)
    reached = inside.any(axis=1)
    assert reached.sum() > 50 and (~reached).sum() > 5  # both cases are tried
    first = scan[np.arange(scan.shape[0]), np.argmax(inside, axis=1)]
    step = (hi - lo) / 20000
    np.testing.assert_array_less(np.abs(heel - first)[reached], step[reached] + 1e-12)
    # where none is in reach, the most it may roll
    np.testing.assert_array_equal(heel[~reached], hi[~reached])


def test_the_roll_that_brings_a_foot_in_reach_is_continuous_in_where_the_foot_is():
    # (found by fuzzing the live session) a bisection stopped at 0.03 mm gave
    # two answers that far apart for a pelvis 2e-16 m apart: a re-solve and a
    # full solve then differed by 0.03° at a heel strike
    from daskel_app.engine.laban2skel.solve import _BallRoll

    rig, side, limit, roll, lo, hi, (ground, heading, hip) = _rolls_out_of_reach(2)
    nudged = _BallRoll(rig, side, ground, heading, hip + 1e-15)
    change = np.abs(nudged.within(limit, lo, hi) - roll.within(limit, lo, hi))
    assert change.max() < 1e-9


OVERLAPPING = [
    # supports of the two feet written over each other (found by fuzzing): a
    # pivot on the right whose free left foot travels round while its own next
    # support starts, and a step on the right under way as the left pivots
    [("support_left", 22, 0.0, 1.5), ("support_right", 23, 1.75, 0.25)]
    + [("support_left", 17, 3.0, 1.5), ("support_right", 31, 5.0, 1.0)]
    + [("support_left", 19, 5.25, 1.0)],
    [("support_right", 26, 0.25, 1.5), ("support_left", 42, 0.5, 0.25)],
    # a turn on the right foot over two beats with the left stepping inside it:
    # the left's swing, started after the turn's free-foot segment, ended where
    # it began (cut to nothing) and the foot jumped 37 cm in a frame
    [("support_right", 11, 0.0, 1.0), ("support_right", 32, 1.0, 2.0)]
    + [("support_left", 11, 2.5, 1.0)],
    [("support_right", 32, 0.0, 2.0), ("support_left", 11, 1.0, 1.5)],
]


@pytest.mark.parametrize("rows", OVERLAPPING)
def test_a_foots_path_is_one_segment_after_another_and_never_jumps(rows):
    from daskel_app.engine.laban2skel.footsteps import foot_arrays, sample_plan

    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in rows])
    plan = plan_footsteps(score, Rig(default_skeleton()))
    beats = np.arange(0.0, score.length_beats, 1.0 / 240)
    whole = sample_plan(plan, beats)
    for side in SIDES:
        seg = foot_arrays(plan, side)
        # in time order, each starting where the last ended: a beat's segment is
        # looked up by its start (they overlapped, and the ground point read at
        # a few beats was not the one read at all of them: 27 cm apart)
        np.testing.assert_allclose(seg["t0"][1:], seg["t1"][:-1], atol=1e-9)
        # and none is cut to nothing (a jump to its end)
        moving = np.linalg.norm(seg["p1"] - seg["p0"], axis=1) > 1e-6
        assert np.all((seg["t1"] - seg["t0"])[moving] > 0.1)
        # no jump: at most 1 cm per 1/240 beat (a foot 2.4 m/s fast at 120 bpm;
        # the left foot of the first teleported 38 cm)
        steps = np.linalg.norm(np.diff(whole.ground[side], axis=0), axis=1)
        assert steps.max() < 0.02, f"{side} jumps {steps.max():.3f} m"
        for lo in range(0, beats.size, 97):
            part = sample_plan(plan, beats[lo : lo + 97]).ground[side]
            np.testing.assert_array_equal(part, whole.ground[side][lo : lo + 97])


def test_a_foot_at_the_edge_of_its_reach_does_not_roll():
    # with the reach exactly at the ankle's distance (or a rounding error either
    # side of it) the foot needs no roll: the closed form wrapped a whole turn
    # there and gave the most it may roll, a 9 cm jump of the heel
    _, _, _, roll, lo, hi, _ = _rolls_out_of_reach(3)
    at = np.sqrt(roll.squared_distance(lo))
    for f in (1 - 1e-15, 1.0, 1 + 1e-15):
        np.testing.assert_allclose(roll.within(at * f, lo, hi), lo, atol=1e-9)
