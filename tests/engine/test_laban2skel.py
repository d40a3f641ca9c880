"""Laban2Skel acceptance: tests on the motion itself, against geometric facts."""

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app.engine.laban2skel.footsteps import STEP_FORWARD, STEP_SIDE
from daskel_app.engine.laban2skel.gestures import MAX_BEND
from daskel_app.engine.laban2skel.rig import SIDES, Rig
from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.notation.formats import load_score
from daskel_app.notation.parts import PART_NAMES, part
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import is_turn, turn_degrees
from daskel_app.skeleton.dancer import default_skeleton, map_parts

SCORES = Path(__file__).parents[2] / "scores"
GESTURE_PARTS = [n for n in PART_NAMES if not part(n).is_support]
PIECES = ["cha-cha", "two-step-walk", "waltz-box", "port-de-bras", "turning-sequence"]


@cache
def bundled(name: str):
    score = load_score(SCORES / f"{name}.daskel.json")
    return score, score_to_motion(score, fps=30)


def body_facing(rotations: np.ndarray, frame: int) -> Rotation:
    """The inverse of the pelvis' heading at a frame (world → body-facing frame)."""
    forward = Rotation.from_quat(rotations[frame, 0]).apply([0.0, 0.0, 1.0])
    heading = math.atan2(forward[0], forward[2])
    return Rotation.from_rotvec([0.0, -heading, 0.0])


def frame_at(score: Score, motion, beat: float) -> int:
    return int(round(beat * score.seconds_per_beat * motion.fps))


def leg_length() -> float:
    return Rig(default_skeleton()).leg_length


@pytest.mark.parametrize("name", GESTURE_PARTS)
def test_every_direction_code_is_reached_within_5_degrees(name):
    score, motion = bundled(f"unit-{name}")
    joints = map_parts(motion.skeleton)[name]
    positions, rotations = motion.world_transforms()
    for m in score.for_part(name):
        if is_turn(m.code):
            continue
        f = frame_at(score, motion, m.end)
        base, end = joints.endpoints(motion.skeleton, positions[f], rotations[f])
        seen = body_facing(rotations, f).apply((end - base) / np.linalg.norm(end - base))
        want = part(name).target_vector(m.code)
        error = math.degrees(math.acos(np.clip(seen @ want, -1.0, 1.0)))
        assert error < 5.0, f"{name} code {m.code}: {error:.1f}°"


@pytest.mark.parametrize("name", PIECES + ["unit-support_left", "unit-upper_arm_right"])
def test_bone_lengths_stay_constant(name):
    _, motion = bundled(name)
    p = motion.world_positions()
    parents = motion.parents
    for j in range(1, len(parents)):
        bone = np.linalg.norm(p[:, j] - p[:, parents[j]], axis=-1)
        rest = np.linalg.norm(motion.skeleton.offsets[j])
        assert np.max(np.abs(bone - rest)) < 1e-6


@pytest.mark.parametrize("name", PIECES + ["unit-support_left", "unit-leg_left"])
def test_no_joint_goes_more_than_5_mm_below_the_floor(name):
    _, motion = bundled(name)
    assert motion.world_positions()[..., 1].min() > -0.005


def test_a_forward_walk_moves_the_pelvis_forward_by_its_steps():
    score, motion = bundled("two-step-walk")
    p = motion.world_positions()
    travelled = p[-1, 0] - p[0, 0]
    step = STEP_FORWARD * leg_length()
    assert travelled[2] == pytest.approx(2 * step, abs=0.05)
    assert abs(travelled[0]) < 0.12  # the pelvis sways over the supporting foot, no more


def test_a_side_step_moves_the_pelvis_sideways():
    score = Score(movements=[Movement("support_right", 13, 0, 1)])
    motion = score_to_motion(score)
    p = motion.world_positions()
    travelled = p[-1, 0] - p[0, 0]
    assert travelled[0] < -0.8 * STEP_SIDE * leg_length()  # to the right is −x
    assert abs(travelled[2]) < 0.01


def test_the_cha_cha_comes_back_to_where_it_started():
    # two bars of cha-cha, forward half then back half, close a figure: the right
    # foot, which takes the last step (a side step from the centre), is back on
    # its starting spot, and the dancer faces front
    score, motion = bundled("cha-cha")
    p = motion.world_positions()
    right = motion.joint_names.index("RightFoot")
    assert np.linalg.norm((p[-1, right] - p[0, right])[[0, 2]]) < 0.02
    forward = Rotation.from_quat(motion.rotations[-1, 0]).apply([0.0, 0.0, 1.0])
    assert forward[2] > 0.999


def test_figure_7_left_forward_right_back_left_back():
    score, motion = bundled("cha-cha")
    p = motion.world_positions()
    left = motion.joint_names.index("LeftFoot")
    right = motion.joint_names.index("RightFoot")
    f1, f2, f3 = (frame_at(score, motion, b) for b in (1.0, 2.0, 2.5))
    # 1: the left foot steps forward to the left front
    d1 = p[f1, left] - p[0, left]
    assert d1[2] > 0.1 and d1[0] > 0.1
    # 2: the right foot steps back to the right back, behind the left
    assert p[f2, right][2] < p[f2, left][2] - 0.1
    # 3: the left foot moves to the left back of the right foot
    assert p[f3, left][2] < p[f2, left][2] - 0.1


@pytest.mark.parametrize("code, k", [(31, 1), (32, 2), (34, 4), (42, -2), (45, -5)])
def test_a_turn_changes_the_facing_by_its_amount(code, k):
    score = Score(movements=[Movement("support_left", code, 0, 2)])
    motion = score_to_motion(score)
    q = Rotation.from_quat(motion.rotations[:, 0])
    forward = q.apply([0.0, 0.0, 1.0])
    heading = np.unwrap(np.arctan2(forward[:, 0], forward[:, 2]))
    turned = math.degrees(heading[-1] - heading[0])
    assert turned == pytest.approx(-45.0 * k, abs=2.0)  # clockwise is toward the right: −yaw


def test_plie_lowers_the_pelvis_and_releve_raises_the_heels():
    plie = Score(
        movements=[Movement("support_left", 19, 0, 1), Movement("support_right", 19, 0, 1)]
    )
    releve = Score(
        movements=[Movement("support_left", 1, 0, 1), Movement("support_right", 1, 0, 1)]
    )
    m0 = score_to_motion(Score(movements=[Movement("support_left", 10, 0, 1)]))
    ankle = m0.joint_names.index("LeftFoot")
    standing = m0.world_positions()[-1]
    low = score_to_motion(plie).world_positions()[-1]
    high = score_to_motion(releve).world_positions()[-1]
    assert low[0, 1] < standing[0, 1] - 0.05
    assert high[ankle, 1] > standing[ankle, 1] + 0.04


def test_knees_and_elbows_bend_one_way_within_their_limit():
    for name in PIECES + ["unit-lower_arm_left", "unit-lower_leg_right", "unit-hand_right"]:
        _, motion = bundled(name)
        rig = Rig(motion.skeleton)
        for limb in [*rig.arms.values(), *rig.legs.values()]:
            local = Rotation.from_quat(motion.rotations[:, limb.middle])
            # the hinge: bend about the rest hinge axis, with at most a twist along the bone
            bend_rotvec = local.as_rotvec()
            hinge_part = bend_rotvec @ limb.hinge_rest
            p = motion.world_positions()
            upper = p[:, limb.middle] - p[:, limb.root]
            lower = p[:, limb.end] - p[:, limb.middle]
            cos = np.sum(upper * lower, axis=-1) / (
                np.linalg.norm(upper, axis=-1) * np.linalg.norm(lower, axis=-1)
            )
            angle = np.arccos(np.clip(cos, -1.0, 1.0))
            assert np.all(angle <= MAX_BEND + 1e-6), name
            assert np.all(hinge_part >= -1e-3), f"{name}: a hinge bends backwards"


def test_a_planted_supporting_foot_does_not_slide():
    # flat on the floor and bearing the weight, the ball of the foot stays put
    # (during a heel strike the heel does, see below). A foot the weight is
    # leaving (from the other foot's landing to the step's end) is no longer
    # held: where the leg cannot reach it, it is lifted, not stood on
    from daskel_app.engine.laban2skel.footsteps import bearing, plan_footsteps, sample_plan

    for name in ["two-step-walk", "cha-cha", "waltz-box"]:
        score, motion = bundled(name)
        rig = Rig(motion.skeleton)
        plan = plan_footsteps(score, rig)
        p = motion.world_positions()
        beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
        samples = sample_plan(plan, beats)
        for side, segments in plan.feet.items():
            toe = rig.legs[side].toe
            for seg in segments:
                if seg.kind != "planted" or seg.releve0 != seg.releve1:
                    continue
                sel = (beats >= seg.t0 + 1e-9) & (beats <= seg.t1 - 1e-9)
                sel &= (samples.toe_up[side] <= 0.0) & (bearing(plan, side, beats) >= 1.0)
                if sel.sum() < 2:
                    continue
                xz = p[sel][:, toe][:, [0, 2]]
                slide = np.linalg.norm(xz - xz[0], axis=-1).max()
                assert slide < 0.005, f"{name} {side} slides {slide * 1000:.1f} mm"


def test_a_step_lands_heel_first_and_rolls_flat_about_the_heel():
    from daskel_app.engine.laban2skel.footsteps import HEEL_STRIKE, plan_footsteps, sample_plan

    score, motion = bundled("two-step-walk")
    rig = Rig(motion.skeleton)
    samples = sample_plan(
        plan_footsteps(score, rig),
        np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat,
    )
    positions, rotations = motion.world_transforms()
    leg = rig.legs["left"]
    rocking = samples.planted["left"] & (samples.toe_up["left"] > 0)
    frames = np.flatnonzero(rocking)
    assert frames.size >= 2
    # toes up at the strike: the toe tip is above the ball's flat height
    first = frames[0]
    assert positions[first, leg.toe, 1] > rig.rest[leg.toe][1] + 0.01
    assert samples.toe_up["left"][first] <= HEEL_STRIKE
    # the heel, under and behind the ankle, stays where it struck
    heading = Rotation.from_quat(rotations[frames, leg.end])
    heel = positions[frames, leg.end] + heading.apply([0.0, -rig.rest[leg.end][1], -0.04])
    assert np.linalg.norm(heel - heel[0], axis=-1).max() < 0.005
    assert np.all(np.abs(heel[:, 1]) < 0.005)


def test_the_pelvis_is_lower_on_two_spread_feet_than_on_one():
    # a walk of eight steps: the centre of mass dips while the weight passes
    # between two feet set a stride apart, and rises over a single supporting leg
    from daskel_app.engine.laban2skel import footsteps

    score = Score(tempo_bpm=100)
    for beat in range(8):
        score.add(Movement(("support_left", "support_right")[beat % 2], 11, beat, 1))
    motion = score_to_motion(score)
    y = motion.world_positions()[:, 0, 1]
    beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
    s = footsteps.sample_plan(footsteps.plan_footsteps(score, Rig(motion.skeleton)), beats)
    apart = np.linalg.norm(s.ground["left"] - s.ground["right"], axis=-1) > 0.25
    both = s.planted["left"] & s.planted["right"] & apart & (beats > 1) & (beats < 7)
    one = (s.planted["left"] ^ s.planted["right"]) & (beats > 1) & (beats < 7)
    assert both.sum() > 10 and one.sum() > 10
    assert y[one].mean() > y[both].mean() + 0.005


def test_a_leg_gesture_keeps_the_foot_above_the_floor_over_a_plie():
    # on a bent supporting leg, a free leg pointing straight down would reach
    # through the floor: it bends its knee instead
    score = Score(
        movements=[
            Movement("support_left", 19, 0, 4),
            Movement("leg_right", 19, 0, 1),
            Movement("leg_right", 20, 1, 1),
            Movement("leg_right", 19, 2, 2),
        ]
    )
    motion = score_to_motion(score)
    p = motion.world_positions()
    assert p[-1, 0, 1] < Rig(motion.skeleton).standing_height - 0.05  # the plié is there
    assert p[..., 1].min() > -0.005


@pytest.mark.parametrize("name", GESTURE_PARTS)
def test_a_twist_turns_its_part_the_whole_way_written(name):
    # half a turn or more must not be taken the short way round: add up the
    # part's turning about its own line frame by frame
    joints = map_parts(default_skeleton())[name]
    for code in (31, 34, 35, 38, 44, 48):
        score = Score(movements=[Movement(name, code, 0, 2)])
        motion = score_to_motion(score, fps=60)
        positions, rotations = motion.world_transforms()
        joint = joints.joints[-1] if name in ("head", "body") else joints.base
        r = Rotation.from_quat(rotations[:, joint])
        step = r[1:] * r[:-1].inv()
        base, end = joints.endpoints(motion.skeleton, positions, rotations)
        line = (end - base) / np.linalg.norm(end - base, axis=-1, keepdims=True)
        turned = -math.degrees(np.sum(np.sum(step.as_rotvec() * line[1:], axis=-1)))
        assert turned == pytest.approx(turn_degrees(code), abs=2.0), (name, code)


def test_running_leaps_further_than_walking_and_hops_less():
    # the same forward steps, with half a beat of flight before each landing
    def travel(flight: bool, same_foot: bool) -> float:
        score = Score(tempo_bpm=120)
        t = 0.0
        for i in range(6):
            side = "support_left" if same_foot or i % 2 == 0 else "support_right"
            score.add(Movement(side, 11, t, 0.5))
            t += 1.0 if flight else 0.5
        p = score_to_motion(score).world_positions()
        assert p[..., 1].min() > -0.005  # and nothing goes through the floor
        return float(p[-1, 0, 2] - p[0, 0, 2])

    walk, run, hop = travel(False, False), travel(True, False), travel(True, True)
    assert run > walk * 1.2
    assert walk < hop * 1.05 < run  # a hop gains a little, a leap a lot


def test_in_the_air_neither_foot_touches_the_floor():
    score = Score(
        tempo_bpm=120,
        movements=[Movement("support_left", 11, 0, 0.5), Movement("support_right", 11, 1.5, 0.5)],
    )
    motion = score_to_motion(score)
    p = motion.world_positions()
    mid = frame_at(score, motion, 1.0)  # halfway through the second's gap
    for name in ("LeftToeBase", "RightToeBase"):
        assert p[mid, motion.joint_names.index(name), 1] > 0.05


# --- the batched helpers give what one call at a time (or scipy/numpy) gives ---------


def test_cross_and_normalize_give_what_numpy_gives():
    from daskel_app.engine.laban2skel.geometry import cross, normalize

    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    np.testing.assert_array_equal(cross(a, b), np.cross(a, b))
    n = np.linalg.norm(a, axis=-1, keepdims=True)
    np.testing.assert_array_equal(normalize(a), a / n)
    assert np.all(normalize(np.zeros((2, 3))) == 0.0)  # zero vectors stay zero


def test_slerp_of_all_joints_at_once_is_scipys_slerp_of_each():
    from scipy.spatial.transform import Slerp

    from daskel_app.engine.laban2skel.solve import slerp_joints

    keys = np.array([0.0, 0.5, 1.5, 2.0])
    quats = Rotation.random(4 * 5, random_state=3).as_quat().reshape(4, 5, 4)
    beats = np.array([0.0, 0.2, 0.5, 0.9, 1.5, 1.99, 2.0])
    got = slerp_joints(keys, quats, beats)
    for j in range(5):
        want = Slerp(keys, Rotation.from_quat(quats[:, j]))(beats).as_quat()
        np.testing.assert_allclose(got[:, j], want, atol=1e-15)


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (0.6, -0.8, 0.0), (-1.0, 2.0, 2.0)])
def test_a_half_turn_between_keys_goes_one_way_however_the_keys_were_rounded(axis):
    """Keys a half turn apart have two shortest ways round. Which one scipy's
    rotation vector takes hangs on the sign of a zero. Keys 1e-15 apart (a live
    session's and a full solve's) must still slerp the same way: one way, and
    at a quarter of the way a quarter turn from both keys."""
    from daskel_app.engine.laban2skel.solve import slerp_joints

    start = Rotation.from_rotvec([0.3, -0.2, 0.5])
    axis = np.array(axis) / np.linalg.norm(axis)
    end = start * Rotation.from_rotvec(math.pi * axis)
    keys = np.array([0.0, 1.0])
    got = []
    for noise in (-1e-15, 0.0, 1e-15):
        quats = np.stack([start.as_quat(), end.as_quat()])
        quats[1, 3] += noise  # the relative rotation's w: a zero of either sign
        got.append(slerp_joints(keys, quats[:, None], np.array([0.25, 0.5, 1.0]))[:, 0])
    for other in got[1:]:
        dot = np.abs(np.sum(got[0] * other, axis=-1))
        assert np.all(dot > 1 - 1e-12)
    quarter = Rotation.from_quat(got[0][0])
    assert (start.inv() * quarter).magnitude() == pytest.approx(math.pi / 4, abs=1e-9)
    assert (end.inv() * Rotation.from_quat(got[0][2])).magnitude() < 1e-9


def test_directions_of_several_parts_at_once_are_those_of_each():
    from daskel_app.engine.laban2skel.tracks import (
        build_tracks,
        evaluate_direction,
        evaluate_directions,
    )

    score, _ = bundled("port-de-bras")
    directions, _ = build_tracks(score)
    beats = np.linspace(0.0, score.length_beats, 97)
    upper, _ = evaluate_direction(directions["upper_arm_left"], beats)
    names = ["body", "head", "upper_arm_left", "upper_arm_right", "lower_arm_left"]
    follows = [None, None, None, None, upper]
    requests = [(directions[n], f) for n, f in zip(names, follows, strict=True)]
    together = evaluate_directions(requests, beats)
    for name, follow, (d, w) in zip(names, follows, together, strict=True):
        alone_d, alone_w = evaluate_direction(directions[name], beats, follow)
        np.testing.assert_array_equal(d, alone_d)
        np.testing.assert_array_equal(w, alone_w)


def test_an_arm_swinging_from_forward_to_back_passes_its_side():
    from daskel_app.engine.laban2skel.tracks import arc

    forward, back = np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -1.0]])
    # opposite directions: the left arm's path goes through its side, +x
    np.testing.assert_allclose(arc("upper_arm_left", forward, back, np.array([0.5])), [[1, 0, 0]])
    np.testing.assert_allclose(arc("upper_arm_right", forward, back, np.array([0.5])), [[-1, 0, 0]])
    quarter = arc("upper_arm_left", forward, back, np.array([0.25]))
    np.testing.assert_allclose(quarter, [[math.sqrt(0.5), 0.0, math.sqrt(0.5)]], atol=1e-15)


def _from_torso_line(points: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Distances `(n,)` of points `(n, 3)` from the segments low–high `(n, 3)`."""
    line = high - low
    t = np.clip(np.sum((points - low) * line, axis=-1) / np.sum(line * line, axis=-1), 0, 1)
    return np.linalg.norm(points - low - t[:, None] * line, axis=-1)


@pytest.mark.parametrize("side", SIDES)
def test_an_arm_moving_between_poses_clear_of_the_torso_goes_round_it(side):
    """For every upper arm code, from hanging, from the arm's own side, from
    forward and from back: where both poses keep the elbow and the wrist out of
    the torso (the rig's capsule round the hips–neck line, which the twist
    limit keeps arms out of too), the whole way between them does. Swung on
    the great circle, a right arm from hanging to left high went through the
    chest (2 cm from the spine's line), and one from forward to left-back low
    through the belly."""
    rig = Rig(default_skeleton())
    radius = rig.arms[side].torso_radius
    names = rig.skeleton.names
    prefix = "Left" if side == "left" else "Right"
    hips, neck = names.index("Hips"), names.index("Neck")
    elbow, wrist = names.index(prefix + "ForeArm"), names.index(prefix + "Hand")
    own_side = 17 if side == "left" else 13
    fps, bpm = 60, 120
    checked, through = 0, []
    for start in (None, own_side, 11, 15):
        for code in range(1, 28):
            moves = [Movement("support_left", 1, 0.0, 1.0), Movement("support_right", 1, 0.0, 1.0)]
            if start is not None:
                moves.append(Movement(f"upper_arm_{side}", start, 0.0, 1.0))
            moves.append(Movement(f"upper_arm_{side}", code, 1.0, 1.0))
            motion = score_to_motion(Score(tempo_bpm=bpm, movements=moves), fps=fps)
            p = motion.world_positions()
            away = np.minimum(
                _from_torso_line(p[:, elbow], p[:, hips], p[:, neck]),
                _from_torso_line(p[:, wrist], p[:, hips], p[:, neck]),
            )
            beats = np.arange(motion.frame_count) / fps * bpm / 60
            first, last = np.searchsorted(beats, [1.0 - 1e-9, 2.0 - 1e-9])
            if min(away[first], away[last]) < radius:
                continue  # a pose in the body (left for the right arm): the notation's
            checked += 1
            if away[first : last + 1].min() < radius:
                through.append((start, code, round(float(away[first : last + 1].min()), 3)))
    assert checked > 80
    assert through == []


@pytest.mark.parametrize("name", ["upper_arm_left", "upper_arm_right"])
def test_a_tracks_ways_round_the_body_are_those_arc_works_out_afresh(name):
    """A track keeps the ways round the body of the pairs of codes it has met
    (tracks._ways_round_body, for every track built after it): the directions
    it gives are those `arc` works out from the two codes alone."""
    from daskel_app.engine.laban2skel.tracks import arc, build_track, evaluate_direction

    rng = np.random.default_rng(11)
    codes = rng.integers(1, 28, size=40)
    moves = [Movement(name, int(c), float(i), 1.0) for i, c in enumerate(codes)]
    score = Score(tempo_bpm=120, movements=[Movement("support_left", 1, 0.0, 1.0), *moves])
    for _ in range(2):  # the second time from what the first kept
        track, _ = build_track(score, name)
        beats = np.arange(1, 40) + 0.3
        got, _ = evaluate_direction(track, beats)
        p = part(name)
        a = np.array([p.target_vector(int(c)) for c in codes[:-1]])
        b = np.array([p.target_vector(int(c)) for c in codes[1:]])
        np.testing.assert_allclose(got, arc(name, a, b, np.full(39, 0.3)), atol=1e-12)


@pytest.mark.parametrize("name", ["upper_arm_left", "upper_arm_right"])
def test_an_arms_way_round_the_body_is_never_a_long_way_round(name):
    """Between any two codes an upper arm's path is at most ROUND_MOST_MORE
    (120°) longer than the great circle, and one whose great circle stays out
    of the body is that great circle. A right arm's way from left-forward
    middle to left-forward high (45° apart) went out by its right side, 255°;
    left-forward middle to left middle 315°."""
    from daskel_app.engine.laban2skel.tracks import ROUND_MOST_MORE, _inward, arc, in_body

    p = part(name)
    f = np.linspace(0.0, 1.0, 241)
    longest = 0.0
    for c1 in range(1, 28):
        for c2 in range(1, 28):
            a, b = p.target_vector(c1), p.target_vector(c2)
            if c1 == c2 or a @ b < -0.9:  # opposite: by the arm's own side, as always
                continue
            path = arc(name, a, b, f)
            travel = np.arccos(np.clip(np.sum(path[1:] * path[:-1], axis=-1), -1, 1)).sum()
            direct = math.acos(float(np.clip(a @ b, -1, 1)))
            longest = max(longest, travel - direct)
            great = arc("body", a, b, f) if direct <= math.radians(100) else None
            if great is not None and not in_body(great, np.tile(_inward(name), (f.size, 1))).any():
                np.testing.assert_allclose(path, great, atol=1e-9)
    assert longest <= ROUND_MOST_MORE + 1e-9


def test_two_limbs_solved_in_one_batch_are_those_solved_apart():
    from daskel_app.engine.laban2skel.gestures import solve_limb, stack_limbs

    rig = Rig(default_skeleton())
    rng = np.random.default_rng(5)
    n = 7
    parent = Rotation.random(n, random_state=6).as_matrix()
    upper, lower, hand = (rng.normal(size=(n, 3)) for _ in range(3))
    lower[2] = np.nan  # a forearm following its upper arm
    twist = rng.normal(size=n)
    apart = [solve_limb(rig.arms[s], parent, upper, lower, hand, upper_twist=twist) for s in SIDES]
    both = solve_limb(
        stack_limbs([rig.arms[s] for s in SIDES], [n, n]),
        np.concatenate([parent, parent]),
        np.concatenate([upper, upper]),
        np.concatenate([lower, lower]),
        np.concatenate([hand, hand]),
        upper_twist=np.concatenate([twist, twist]),
    )
    for i, pose in enumerate(apart):
        rows = slice(i * n, (i + 1) * n)
        for name in ("root", "middle", "end", "end_world"):
            np.testing.assert_allclose(getattr(both, name)[rows], getattr(pose, name), atol=1e-14)


def test_leg_chains_of_different_lengths_solved_together_are_those_solved_apart():
    from daskel_app.engine.laban2skel.ik import solve_two_bone

    rng = np.random.default_rng(8)
    n = 12
    root = rng.normal(size=(n, 3)) * 0.1
    target = root + rng.normal(size=(n, 3)) * 0.5  # some out of reach
    pole = rng.normal(size=(n, 3))
    short, long = np.array([0.3, 0.35]), np.array([0.42, 0.4])
    together, ok = solve_two_bone(
        np.concatenate([root, root]),
        np.concatenate([target, target]),
        np.concatenate([np.tile(short, (n, 1)), np.tile(long, (n, 1))]),
        np.concatenate([pole, pole]),
        MAX_BEND,
    )
    for i, lengths in enumerate((short, long)):
        chain, reached = solve_two_bone(root, target, lengths, pole, MAX_BEND)
        np.testing.assert_allclose(together[i * n : (i + 1) * n], chain, atol=1e-15)
        np.testing.assert_array_equal(ok[i * n : (i + 1) * n], reached)
        bones = np.linalg.norm(np.diff(chain, axis=1), axis=-1)
        np.testing.assert_allclose(bones, np.tile(lengths, (n, 1)), atol=1e-12)


def test_a_leg_gestures_weight_does_not_depend_on_the_frames_asked_with_it():
    from daskel_app.engine.laban2skel.footsteps import plan_footsteps
    from daskel_app.engine.laban2skel.solve import frame_beats, leg_gesture_weight

    score, _ = bundled("unit-leg_left")
    plan = plan_footsteps(score, Rig(default_skeleton()))
    beats = frame_beats(score, 30.0)
    whole = leg_gesture_weight(score, "left", beats, plan)
    assert whole.max() > 0.9  # the leg does gesture
    for lo in range(0, beats.size - 10, 37):
        np.testing.assert_array_equal(
            leg_gesture_weight(score, "left", beats[lo : lo + 10], plan), whole[lo : lo + 10]
        )


def test_a_plan_resumed_after_an_edit_is_the_plan_made_afresh():
    from daskel_app.engine.laban2skel.footsteps import _segment_arrays, foot_arrays, plan_footsteps

    rig = Rig(default_skeleton())
    score = Score(tempo_bpm=120)
    codes = [11, 11, 12, 18, 13, 17, 32, 11, 10, 20, 11, 2, 11, 11, 15, 11, 11, 41]
    for i, code in enumerate(codes * 2):
        score.add(Movement(("support_left", "support_right")[i % 2], code, i * 1.0, 1.0))
    resume, cache = {}, {}
    plan_footsteps(score, rig, cache, resume)
    column = score.for_part("support_left")
    edits = [
        lambda: score.change_code(column[2], 18),  # a step that moves every later one
        lambda: score.change_code(column[9], 31),  # a turn: everything after turns
        lambda: score.remove(column[14]),  # a gap: a flight
        lambda: score.change_duration(column[4], 0.5),
    ]
    for edit in edits:
        edit()
        resumed = plan_footsteps(score, rig, cache, resume)
        assert len(resume["states"]) == len(resume["keys"]) + 1  # kept for the next edit
        fresh = plan_footsteps(score, rig, {})
        assert resumed.pelvis_t == fresh.pelvis_t
        np.testing.assert_allclose(resumed.pelvis_p, fresh.pelvis_p, atol=1e-6)
        assert resumed.facing_t == fresh.facing_t
        np.testing.assert_allclose(resumed.facing_v, fresh.facing_v, atol=1e-12)
        assert resumed.flights == fresh.flights and resumed.weight == fresh.weight
        for s in SIDES:
            a, b = resumed.feet[s], fresh.feet[s]
            assert [(g.kind, g.t0, g.t1) for g in a] == [(g.kind, g.t0, g.t1) for g in b]
            np.testing.assert_allclose([g.p0 for g in a], [g.p0 for g in b], atol=1e-9)
            np.testing.assert_allclose([g.p1 for g in a], [g.p1 for g in b], atol=1e-9)
        np.testing.assert_allclose(
            [st.position for st in resumed.steps], [st.position for st in fresh.steps], atol=1e-9
        )
        # the feet's arrays, spliced from the last plan's, are those of its segments
        for s in SIDES:
            spliced, made = foot_arrays(resumed, s), _segment_arrays(resumed.feet[s])
            assert spliced.keys() == made.keys()
            for name in made:
                np.testing.assert_array_equal(spliced[name], made[name])


def test_a_two_bone_chain_reaches_its_target_bending_toward_the_pole():
    # hip at the origin, target 0.6 m straight down, bones 0.45 and 0.42 m: the
    # knee lies where the law of cosines puts it, on the pole's (forward) side
    from daskel_app.engine.laban2skel.ik import fabrik, solve_two_bone

    root = np.zeros((2, 3))
    target = np.array([[0.0, -0.6, 0.0], [0.0, -0.6, 0.0]])
    pole = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    l1, l2, d = 0.45, 0.42, 0.6
    along = (l1 * l1 - l2 * l2 + d * d) / (2 * d)
    height = math.sqrt(l1 * l1 - along * along)
    start = np.stack([root, root + [0.0, -0.45, 0.0], root + [0.0, -0.87, 0.0]], axis=1)
    chain, reached = fabrik(start, target, [l1, l2], pole)
    assert reached.all()
    np.testing.assert_allclose(chain[0, 1], [0.0, -along, height], atol=1e-12)
    np.testing.assert_allclose(chain[1, 1], [0.0, -along, -height], atol=1e-12)
    np.testing.assert_allclose(chain[:, 2], target, atol=1e-12)
    # out of reach: the leg straightens toward the target at its bone lengths
    far = np.array([[0.0, -1.2, 0.0], [0.0, -1.2, 0.0]])
    chain, ok = solve_two_bone(root, far, np.array([l1, l2]), pole, math.radians(150))
    assert not ok.any()
    np.testing.assert_allclose(np.linalg.norm(chain[:, 1] - chain[:, 0], axis=-1), l1, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(chain[:, 2] - chain[:, 1], axis=-1), l2, atol=1e-9)
    np.testing.assert_allclose(chain[:, 1], [[0.0, -l1, 0.0]] * 2, atol=1e-12)
    np.testing.assert_allclose(chain[:, 2], [[0.0, -l1 - l2, 0.0]] * 2, atol=1e-12)


def test_the_pbd_correction_leaves_a_straight_limb_toward_an_unreachable_target():
    # the reason solve_two_bone skips it there: bone lengths exact, the hinge at 0
    # (within its limits) and the pull on the end along the limb
    from daskel_app.engine.laban2skel.ik import pbd_correct

    rng = np.random.default_rng(3)
    n = 50
    root = rng.normal(size=(n, 3))
    lengths = rng.uniform(0.25, 0.5, size=(n, 2))
    way = rng.normal(size=(n, 3))
    way /= np.linalg.norm(way, axis=-1, keepdims=True)
    target = root + way * (lengths.sum(-1) + rng.uniform(1e-4, 0.5, n))[:, None]
    chain = np.stack(
        [root, root + way * lengths[:, :1], root + way * lengths.sum(-1, keepdims=True)], axis=1
    )
    pole = rng.normal(size=(n, 3))
    out = pbd_correct(chain, target, lengths, pole, math.radians(150))
    np.testing.assert_allclose(out, chain, atol=1e-8)


def test_the_pbd_correction_unbends_a_knee_bent_backward():
    # a knee bent away from the pole, with the target within reach: PBD brings the
    # knee to the pole's side, keeping both bone lengths
    from daskel_app.engine.laban2skel.ik import hinge_angle, pbd_correct

    l1, l2 = 0.45, 0.42
    target = np.array([[0.0, -0.6, 0.0]])
    along = (l1 * l1 - l2 * l2 + 0.36) / 1.2
    height = math.sqrt(l1 * l1 - along * along)
    backward = np.array([[[0.0, 0.0, 0.0], [0.0, -along, -height], [0.0, -0.6, 0.0]]])
    pole = np.array([[0.0, 0.0, 1.0]])
    assert hinge_angle(backward, pole)[0] < 0
    out = pbd_correct(backward, target, np.array([l1, l2]), pole, math.radians(150))
    assert hinge_angle(out, pole)[0] > 0
    np.testing.assert_allclose(np.linalg.norm(out[0, 1] - out[0, 0]), l1, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(out[0, 2] - out[0, 1]), l2, atol=1e-9)


def test_the_pelvis_path_is_scipys_pchip_facing_the_room_and_turns_with_the_dancer():
    # facing 0 everywhere: scipy's PchipInterpolator itself (the oracle); keys and
    # facing turned about the vertical: the same path, turned (PCHIP of the
    # room's coordinates would not be)
    from scipy.interpolate import PchipInterpolator

    from daskel_app.engine.laban2skel.com_path import pelvis_spline
    from daskel_app.engine.laban2skel.geometry import yaw_matrix

    rng = np.random.default_rng(5)
    for k in (2, 3, 4, 9, 40):
        t = np.cumsum(rng.uniform(0.2, 1.5, k))
        p = rng.normal(size=(k, 3))
        if k > 3:
            p[2] = p[1]  # a hold: the path stays put between equal keys
        beats = np.linspace(t[0], t[-1], 400)
        np.testing.assert_allclose(
            pelvis_spline(t, p, np.zeros(k))(beats),
            PchipInterpolator(t, p, axis=0)(beats),
            atol=1e-12,
        )
        facing = rng.uniform(-4, 4, k)
        turn = yaw_matrix(1.1)[0]
        turned = pelvis_spline(t, p @ turn.T, facing + 1.1)(beats)
        np.testing.assert_allclose(turned, pelvis_spline(t, p, facing)(beats) @ turn.T, atol=1e-12)
        if k > 3:
            hold = (beats >= t[1]) & (beats <= t[2])
            np.testing.assert_allclose(
                turned[hold], np.tile(p[1] @ turn.T, (hold.sum(), 1)), atol=1e-12
            )


def test_a_free_foot_left_on_the_floor_does_not_hold_the_pelvis_down():
    # after a step the weight is on the new foot: the foot it left is free, and
    # where it lies out of reach it is lifted, not stood on. A middle step ends
    # on a (nearly) straight supporting leg, whatever step came before it (a
    # step back after a crossing step sank the pelvis to 0.70 m, a squat), and
    # the low version of the same step shows its plié below it
    from daskel_app.engine.laban2skel.rig import Rig

    def second_step(first: int, code: int):
        score = Score(title="two steps")
        score.add(Movement("support_right", first, 0, 1))
        score.add(Movement("support_left", code, 1, 1))
        motion = score_to_motion(score)
        names = motion.skeleton.names
        end = int(round(2 * score.seconds_per_beat * motion.fps))  # the step's end
        p = motion.world_positions()[end]
        leg = np.linalg.norm(p[names.index("LeftUpLeg")] - p[names.index("LeftFoot")])
        return leg / Rig(motion.skeleton).leg_length, p[names.index("Hips"), 1]

    for first in (10, 8, 11, 13, 15, 17):
        for middle in range(11, 19):
            straight, hips = second_step(first, middle)
            assert straight > 0.95, (first, middle, straight)
            _, low_hips = second_step(first, middle + 9)
            assert hips - low_hips > 0.05, (first, middle, hips, low_hips)


def test_a_foot_flexes_just_enough_to_clear_the_floor():
    # the closed form against a dense search: the least flexion (up to MAX_FLEX)
    # that brings toe and tip up to the floor
    from scipy.spatial.transform import Rotation

    from daskel_app.engine.laban2skel.geometry import rotvec_matrix
    from daskel_app.engine.laban2skel.solve import MAX_FLEX, _flex_to_floor, _lowest_point

    n = 300
    rng = np.random.default_rng(11)
    ankle = np.zeros((n, 3))
    ankle[:, 1] = rng.uniform(0.02, 0.12, n)
    axis = Rotation.random(n, random_state=3).apply([1.0, 0.0, 0.0])
    axis[:, 1] *= 0.2
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    foot = Rotation.random(n, random_state=4).as_matrix()
    points = [np.array([0.0, -0.07, 0.18]), np.array([0.0, -0.05, 0.13])]
    flex = _flex_to_floor(ankle, axis, foot, points)
    grid = np.linspace(0.0, MAX_FLEX, 3001)
    for i in range(n):
        turned = rotvec_matrix(-axis[i] * grid[:, None]) @ foot[i]
        up = _lowest_point(np.tile(ankle[i], (grid.size, 1)), turned, points) >= 0.0
        expected = grid[np.argmax(up)] if up.any() else MAX_FLEX
        assert abs(flex[i] - expected) <= grid[1], (i, flex[i], expected)


def test_a_foot_out_of_reach_rolls_no_further_than_its_closest_approach():
    # the closed form against a dense search over the heel's rise: the ankle,
    # turning about the ball, comes closest to the hip there (a foot that cannot
    # be reached stopped on end, on its ball, and snapped back flat)
    from daskel_app.engine.laban2skel.solve import _ankle_on_ball, _closest_roll
    from daskel_app.skeleton.dancer import default_skeleton

    rig = Rig(default_skeleton())
    rng = np.random.default_rng(2)
    n = 200
    ground = np.column_stack([rng.uniform(-1, 1, n), np.zeros(n), rng.uniform(-1, 1, n)])
    heading = rng.uniform(-np.pi, np.pi, n)
    hip = ground + np.column_stack(
        [rng.uniform(-1.2, 1.2, n), rng.uniform(0.6, 1.0, n), rng.uniform(-1.2, 1.2, n)]
    )
    for side in ("left", "right"):
        best = _closest_roll(rig, side, ground, heading, hip)
        ankle = _ankle_on_ball(rig, side, ground, heading)
        heels = np.linspace(0.0, best.max() + 0.2, 4001)
        distances = np.array([np.linalg.norm(ankle(np.full(n, h)) - hip, axis=1) for h in heels])
        reached = np.linalg.norm(ankle(best) - hip, axis=1)
        # no heel rise (up to the ankle over the ball) brings it closer
        assert np.all(reached <= distances.min(axis=0) + 1e-6)


def test_a_pivot_turns_on_the_ball_of_the_foot_which_stays_put():
    # (it turned about the floor point under the ankle: the ball swept 18-26 cm)
    from daskel_app.engine.laban2skel.footsteps import plan_footsteps

    pivots = 0
    for name in ["turning-sequence", "unit-support_left", "unit-support_right"]:
        score, motion = bundled(name)
        rig = Rig(motion.skeleton)
        plan = plan_footsteps(score, rig)
        p = motion.world_positions()
        beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
        for side, segments in plan.feet.items():
            ball = rig.legs[side].toe
            for seg in segments:
                if seg.kind != "pivot" or seg.lift > 0.0:
                    continue  # (a lifted one: the free foot travelling round the pivot)
                sel = (beats >= seg.t0) & (beats <= seg.t1)
                xz = p[sel][:, ball][:, [0, 2]]
                assert np.linalg.norm(xz - xz[0], axis=-1).max() < 0.005, (name, seg.t0)
                pivots += 1
    assert pivots >= 10


def _segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """The least distance `(frames,)` between segments p0–p1 and q0–q1 `(frames, 3)`
    (sampled finely along both: within a millimetre for a leg's segments)."""
    t = np.linspace(0.0, 1.0, 41)[None, :, None]
    a = p0[:, None] + t * (p1 - p0)[:, None]
    b = q0[:, None] + t * (q1 - q0)[:, None]
    return np.linalg.norm(a[:, :, None] - b[:, None], axis=-1).min(axis=(1, 2))


@pytest.mark.parametrize("code", [32, 34, 38, 44])
def test_a_turn_on_both_feet_keeps_both_on_the_floor_side_by_side(code):
    # a turn symbol in both support columns: the body turns about the point
    # between the balls of the feet, which swivel round it on the floor; both
    # carry the weight after it, so the next step is a step. (It was a pivot on
    # the left foot: the right foot swung round through the left leg, the
    # shins 2 mm apart, and the next step lifted both feet off the floor)
    score = Score(
        tempo_bpm=100,
        movements=[
            Movement("support_left", 10, 0, 1),
            Movement("support_right", 10, 0, 1),
            Movement("support_left", code, 1, 1),
            Movement("support_right", code, 1, 1),
            Movement("support_left", 11, 2, 1),
        ],
    )
    motion = score_to_motion(score, fps=60)
    p = motion.world_positions()
    n = motion.joint_names
    beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
    turning = (beats >= 1.0) & (beats <= 2.0)
    feet = {s: [n.index(f"{s.title()}Foot"), n.index(f"{s.title()}ToeBase")] for s in SIDES}
    low = {s: p[:, feet[s], 1].min(axis=1) - p[0, feet[s], 1].min() for s in SIDES}
    for s in SIDES:  # on the floor through the turn
        assert np.abs(low[s][turning]).max() < 0.01, s
    assert low["right"].max() < 0.01  # and the right foot through the step after it
    ankles = np.linalg.norm(p[:, feet["left"][0]] - p[:, feet["right"][0]], axis=1)
    assert np.ptp(ankles[turning]) < 0.01  # side by side as they stood
    shins = _segment_distance(
        *(p[:, n.index(j)] for j in ("LeftLeg", "LeftFoot", "RightLeg", "RightFoot"))
    )
    assert shins.min() > 0.12
    forward = Rotation.from_quat(motion.rotations[:, 0]).apply([0.0, 0.0, 1.0])
    heading = np.unwrap(np.arctan2(forward[:, 0], forward[:, 2]))
    f = int(np.searchsorted(beats, 2.0))
    assert math.degrees(heading[f] - heading[0]) == pytest.approx(-turn_degrees(code), abs=2.0)


@pytest.mark.parametrize("code", [34, 36, 38, 44, 48])
def test_the_free_foot_travels_round_a_pivot_with_the_body(code):
    # a step forward, then a turn on that foot: the free foot, left behind by
    # the step, goes round with the body off the floor, closing in beside the
    # pivot foot (on a straight line it stayed where it was while the body
    # turned round it: in a whole turn the thighs came within 1 mm)
    score = Score(
        tempo_bpm=100,
        movements=[
            Movement("support_left", 11, 0, 1),
            Movement("support_left", code, 1, 1),
            Movement("support_right", 11, 2, 1),
        ],
    )
    motion = score_to_motion(score, fps=60)
    p = motion.world_positions()
    n = motion.joint_names
    beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
    turning = (beats > 1.0) & (beats < 2.0)
    legs = [p[:, n.index(j)] for j in ("LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg")]
    shins = [p[:, n.index(j)] for j in ("LeftLeg", "LeftFoot", "RightLeg", "RightFoot")]
    assert _segment_distance(*legs)[turning].min() > 0.1
    assert _segment_distance(*shins)[turning].min() > 0.1
    right = [n.index("RightFoot"), n.index("RightToeBase")]
    low = p[:, right, 1].min(axis=1) - p[0, right, 1].min()
    assert low[(beats > 1.1) & (beats < 1.9)].min() > 0.005  # off the floor, round the turn
    f = int(np.searchsorted(beats, 2.0))
    ankles = p[f, n.index("LeftFoot")] - p[f, n.index("RightFoot")]
    assert abs(low[f]) < 0.005 and 0.15 < np.linalg.norm(ankles[[0, 2]]) < 0.3  # beside


@pytest.mark.parametrize(
    "moves",
    [
        [("support_left", 19, 0), ("leg_right", 20, 1)],  # a plié, a leg low forward
        [("support_left", 11, 0), ("leg_right", 24, 0)],  # a step, the leg low back
    ],
)
def test_a_gesturing_foot_keeps_its_heel_above_the_floor(moves):
    # LabanDancer 3.3.5: a gesture's foot never goes through the floor. The heel
    # (the sole under the ankle, HEEL_BACK behind it) went 3.5 cm under it: the
    # ankle was kept 4.5 cm up while the toes flexed up, which lowers the heel.
    # It may sink HEEL_SINK (1 cm), no more
    from daskel_app.engine.laban2skel.solve import HEEL_BACK, HEEL_SINK

    score = Score(tempo_bpm=100, movements=[Movement(p, c, float(a), 1.0) for p, c, a in moves])
    motion = score_to_motion(score, fps=120)
    rig = Rig(motion.skeleton)
    positions, rotations = motion.world_transforms()
    for s in SIDES:
        leg = rig.legs[s]
        heel = np.array([0.0, rig.floor - rig.rest[leg.end][1], -HEEL_BACK])
        sole = positions[:, leg.end] + Rotation.from_quat(rotations[:, leg.end]).apply(heel)
        assert sole[:, 1].min() > -HEEL_SINK - 1e-3, s


def test_a_jump_that_lands_on_a_turn_leaves_the_floor():
    # a gap in both support columns before a turn is a flight like any other:
    # the feet were on the floor through it while the pelvis rose 11 cm
    score = Score(
        tempo_bpm=100,
        movements=[Movement("support_left", 10, 0, 1), Movement("support_left", 32, 1.5, 1)],
    )
    motion = score_to_motion(score, fps=60)
    p = motion.world_positions()
    n = motion.joint_names
    beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
    for s in SIDES:
        joints = [n.index(f"{s.title()}Foot"), n.index(f"{s.title()}ToeBase")]
        low = p[:, joints, 1].min(axis=1) - p[0, joints, 1].min()
        assert low[np.argmin(np.abs(beats - 1.25))] > 0.03, s  # mid-flight
    joints = [n.index("LeftFoot"), n.index("LeftToeBase")]
    low = p[:, joints, 1].min(axis=1) - p[0, joints, 1].min()
    assert abs(low[np.argmin(np.abs(beats - 1.5))]) < 0.005  # down at the landing


def test_a_trailing_foot_leaves_the_floor_rolled_and_comes_flat_gradually():
    # a foot rolled onto its ball at lift-off snapped flat in one frame (up to 71
    # degrees); over a swing's first part it now unrolls. Danced at 120 fps, so
    # that a quick step's few frames do not read as a jump: a snap is still one
    # frame there, and 30 degrees in 1/120 s would be 3,600 degrees a second
    from scipy.spatial.transform import Rotation

    from daskel_app.engine.laban2skel.footsteps import SWING_KIND, foot_arrays, plan_footsteps

    checked = 0
    for name in ["two-step-walk", "cha-cha", "waltz-box", "turning-sequence", "unit-support_left"]:
        score, _ = bundled(name)
        motion = score_to_motion(score, fps=120.0)
        rig = Rig(motion.skeleton)
        plan = plan_footsteps(score, rig)
        _, rotations = motion.world_transforms()
        beats = np.arange(motion.frame_count) / motion.fps / score.seconds_per_beat
        for side in ("left", "right"):
            forward = Rotation.from_quat(rotations[:, rig.legs[side].end]).apply([0.0, 0.0, 1.0])
            pitch = np.degrees(np.arcsin(np.clip(-forward[:, 1], -1.0, 1.0)))
            seg = foot_arrays(plan, side)
            for t0 in seg["t0"][seg["kind"] == SWING_KIND]:
                first = int(
                    np.searchsorted(beats, t0)
                )  # the last frame on the floor or the first off
                frames = slice(max(first - 1, 0), first + 12)
                assert np.abs(np.diff(pitch[frames])).max() <= 30.0, (name, side, t0)
                checked += 1
    assert checked >= 40
