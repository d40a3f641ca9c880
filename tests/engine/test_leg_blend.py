"""Between frames nothing jumps: a twisted leg stepping down turns the way the
score twisted it, and a head with no symbol is carried by the torso."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from daskel_app.engine.laban2skel.footsteps import plan_footsteps
from daskel_app.engine.laban2skel.rig import Rig
from daskel_app.engine.laban2skel.solve import (
    LIFT_BEATS,
    frame_beats,
    leg_gesture_runs,
    leg_twists,
    score_to_motion,
)
from daskel_app.engine.laban2skel.tracks import build_twist_track
from daskel_app.engine.session import LiveSession
from daskel_app.notation.formats import load_score
from daskel_app.notation.score import Movement, Score
from daskel_app.skeleton.dancer import default_skeleton
from tests.engine.test_session import apply

SCORES = Path(__file__).parents[2] / "scores"
TWIST_CODES = list(range(31, 39)) + list(range(41, 49))
FPS = 120.0
SPINE = ("LowerBack", "Spine", "Spine1")
NECK = ("Neck", "Neck1", "Head")


def frame_turns(motion, names) -> np.ndarray:
    """Degrees `(frames − 1, len(names))` each joint's local rotation turns from
    one frame to the next."""
    idx = [motion.joint_names.index(n) for n in names]
    q = motion.rotations[:, idx]
    a = Rotation.from_quat(q[:-1].reshape(-1, 4))
    b = Rotation.from_quat(q[1:].reshape(-1, 4))
    return np.degrees((a.inv() * b).magnitude()).reshape(-1, len(idx))


def twisted_leg_then_step(part: str, code: int, side: str = "left", support: int = 10) -> Score:
    """Both feet down, then `part` (of the leg on `side`) moves to or turns by
    `code` over a beat while the other foot bears the weight, then the foot on
    `side` steps (`support`)."""
    other = "right" if side == "left" else "left"
    return Score(
        tempo_bpm=120,
        movements=[
            Movement(f"support_{other}", 10, 0, 1),
            Movement(f"support_{side}", 10, 0, 1),
            Movement(f"support_{other}", 10, 1, 2),
            Movement(f"{part}_{side}", code, 1, 1),
            Movement(f"support_{side}", support, 2, 1),
            Movement(f"support_{other}", 10, 3, 1),
        ],
    )


# The bound. Coming down, the leg untwists what is left of its twist once the
# whole turns are taken off: at most half a turn; it also swings from its
# gesture's (hanging) pose onto the standing leg's IK pose, under 45° here. It
# does so over the lowering, the first 40% of the support (0.4 beat at 120 bpm
# = 0.2 s = 24 frames at 120 fps), eased by a smoothstep, whose steepest slope
# is 1.5 times its mean. Lifting (LIFT_BEATS = 0.5 beat) and the twist itself
# (a whole turn in a beat: 6° a frame) are slower. Before, the leg flipped by
# up to 176° in one frame.
LOWERING_FRAMES = 0.4 * 1.0 * 0.5 * FPS
LEG_BOUND = 1.5 * (180.0 + 45.0) / LOWERING_FRAMES  # 14.1° a frame


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("part", ["leg", "lower_leg"])
def test_a_twisted_leg_steps_down_without_a_jump(part, side):
    assert LIFT_BEATS * 0.5 * FPS > LOWERING_FRAMES  # the lift is the slower ramp
    joints = ("LeftUpLeg", "LeftLeg") if side == "left" else ("RightUpLeg", "RightLeg")
    worst = {}
    for code in TWIST_CODES:
        motion = score_to_motion(twisted_leg_then_step(part, code, side), fps=FPS)
        turns = frame_turns(motion, joints)
        worst[code] = round(float(turns.max()), 1)
    assert max(worst.values()) <= LEG_BOUND, worst


def test_a_half_twisted_leg_comes_down_the_way_it_turned():
    # a clockwise half turn (34) is undone counter-clockwise, a counter-clockwise
    # one (44) clockwise: the thigh's turn about the vertical over the lowering
    # has the sign opposite to the twist's
    turned = {}
    for code in (34, 44):
        motion = score_to_motion(twisted_leg_then_step("leg", code), fps=FPS)
        beats = frame_beats(twisted_leg_then_step("leg", code), FPS)
        hip = Rotation.from_quat(motion.rotations[:, motion.joint_names.index("LeftUpLeg")])
        rows = np.flatnonzero((beats >= 2.0) & (beats <= 2.4))
        steps = hip[rows[:-1]].inv() * hip[rows[1:]]
        turned[code] = float(np.sum(steps.as_rotvec()[:, 1]))  # about +y (up), radians
    # the written twist is clockwise seen from the leg's free end (below):
    # counter-clockwise seen from above, +y; undoing it turns by −y, about half a turn
    assert turned[34] == pytest.approx(-math.pi, abs=0.35)
    assert turned[44] == pytest.approx(math.pi, abs=0.35)


def test_leg_twists_depend_on_the_beat_alone():
    # frames posed in pieces (the live session) turn through the same twists
    score = twisted_leg_then_step("lower_leg", 38)
    score.add(Movement("leg_left", 35, 3.0, 0.5))
    beats = frame_beats(score, 60.0)
    tracks = (build_twist_track(score, "leg_left"), build_twist_track(score, "lower_leg_left"))
    plan = plan_footsteps(score, Rig(default_skeleton()))

    def twists(b):
        return leg_twists(tracks, b, *leg_gesture_runs(score, "left", b, plan))

    whole = twists(beats)
    assert np.any(whole != 0.0)
    for lo in range(0, beats.size, 17):
        np.testing.assert_array_equal(twists(beats[lo : lo + 17]), whole[lo : lo + 17])


def test_the_unwritten_head_of_unit_body_turns_no_faster_than_the_torso():
    # unit-body writes no head: nothing but the torso moves it, so no neck joint
    # turns in a frame more than the torso's joints turn (it turned 52.8° in one
    # frame at beat 18.67 before, holding the head upright over a torso arcing down)
    motion = score_to_motion(load_score(SCORES / "unit-body.daskel.json"), fps=30)
    torso = frame_turns(motion, SPINE).max()
    assert 0.0 < torso < 10.0
    assert frame_turns(motion, NECK).max() <= torso


def test_a_head_without_symbols_keeps_its_rotation_relative_to_the_chest():
    score = Score(
        tempo_bpm=120,
        movements=[
            Movement("body", 20, 0, 1),  # forward low
            Movement("body", 15, 1, 1),  # backward middle
            Movement("body", 19, 2, 1),  # place low
            Movement("body", 8, 3, 1),  # left middle
            Movement("body", 34, 4, 1),  # a twist
        ],
    )
    motion = score_to_motion(score, fps=30)
    _, world = motion.world_transforms()
    chest = Rotation.from_quat(world[:, motion.joint_names.index("Spine1")])
    head = Rotation.from_quat(world[:, motion.joint_names.index("Head")])
    relative = np.degrees((chest.inv() * head).magnitude())
    # the rest pose's relation (identity: rest rotations are identity) all along,
    # while the chest itself bends down and back
    assert relative.max() < 1e-6
    assert np.degrees(chest.magnitude()).max() > 90.0


def test_a_written_head_still_points_where_written_while_the_body_bends():
    score = Score(
        tempo_bpm=120,
        movements=[Movement("body", 20, 0, 1), Movement("head", 11, 0, 1)],  # head forward
    )
    motion = score_to_motion(score, fps=30)
    f = int(round(1.0 * 0.5 * 30))  # beat 1: both arrive
    # the head's line: from the neck's base to the crown (DESIGN.md)
    rig = Rig(motion.skeleton)
    positions, rotations = motion.world_transforms()
    top = rig.neck.joints[-1]
    crown = positions[f, top] + Rotation.from_quat(rotations[f, top]).apply(
        rig.neck.tip - rig.rest[top]
    )
    line = crown - positions[f, rig.neck.base]
    line /= np.linalg.norm(line)
    np.testing.assert_allclose(line, [0.0, 0.0, 1.0], atol=0.02)  # horizontal, forward


def assert_same_motion(a, b):
    dot = np.abs(np.sum(a.rotations * b.rotations, axis=-1))
    assert np.all(dot > 1 - 1e-9)
    np.testing.assert_allclose(a.root_positions, b.root_positions, atol=1e-6)


LEG_PARTS = ["leg_left", "lower_leg_left", "leg_right", "lower_leg_right", "support_left"]
twist_edits = st.lists(
    st.tuples(
        st.sampled_from(["add", "remove", "move", "code", "duration"]),
        st.sampled_from(LEG_PARTS),
        st.sampled_from(TWIST_CODES + [10, 11, 20]),
        st.integers(0, 12),
        st.sampled_from([0.5, 1.0]),
        st.integers(0, 1000),
    ),
    min_size=1,
    max_size=5,
)


def apply_edit(score, edit):
    """test_session's random edit, a support's turn code made a step (forward)."""
    kind, part, code, beat, duration, pick = edit
    if part.startswith("support_") and code > 27:
        code = 11
    apply(score, (kind, part, code, beat, duration, pick))


def leg_twist_score() -> Score:
    score = Score(tempo_bpm=120)
    for i in range(8):
        score.add(Movement(("support_left", "support_right")[i % 2], 11, float(i), 1.0))
    score.add(Movement("leg_right", 34, 0.25, 0.75))
    score.add(Movement("lower_leg_left", 38, 1.0, 1.0))
    score.add(Movement("leg_left", 44, 3.0, 1.0))
    return score


@settings(
    max_examples=15,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(twist_edits)
def test_leg_twist_edits_in_a_live_session_give_what_a_full_solve_gives(sequence):
    score = leg_twist_score()
    session = LiveSession(score)
    for edit in sequence:
        apply_edit(score, edit)
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


def test_a_changed_leg_twist_code_is_solved_again_in_a_live_session():
    # 34 → 44 keeps the gesture's timing (the legs' IK is reused) but turns the
    # leg the other way: the lowering must turn the other way too
    score = twisted_leg_then_step("leg", 34)
    session = LiveSession(score, fps=FPS)
    before = session.motion.rotations.copy()
    score.change_code(score.for_part("leg_left")[0], 44)
    session.update()
    assert not session.last_report.full
    assert_same_motion(session.motion, score_to_motion(score, fps=FPS))
    assert not np.allclose(before, session.motion.rotations)


@pytest.mark.parametrize(
    ("first", "second", "duration"), [(1, 6, 0.5), (6, 2, 1.0), (1, 2, 0.5), (24, 20, 0.5)]
)
def test_a_leg_gesture_after_a_support_of_that_leg_lifts_it_from_the_floor(first, second, duration):
    """Between two gestures of the right leg, a support of it put it on the
    floor: the second gesture's track starts from hanging (the leg's neutral),
    not from where the first went. From place high to back high through a
    support, the thigh swung from a pose near place high and turned 110° in a
    frame at 60 fps; now it turns under 30°."""
    from daskel_app.engine.laban2skel.tracks import build_track
    from daskel_app.notation.parts import part

    rows = [
        ("support_left", 10, 0.0, 2.0),
        ("leg_right", first, 0.0, 1.0),
        ("support_right", 10, 2.0, 1.0),
        ("support_left", 10, 3.0, 2.0),
        ("leg_right", second, 3.5, duration),
    ]
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in rows])
    track, _ = build_track(score, "leg_right")
    start, _, state, _ = track.segments[-1]
    assert start == 3.5
    np.testing.assert_array_equal(state, part("leg_right").neutral)
    motion = score_to_motion(score, fps=60)
    q = Rotation.from_quat(motion.rotations[:, motion.skeleton.names.index("RightUpLeg")])
    assert np.degrees((q[:-1].inv() * q[1:]).magnitude()).max() < 30.0


def test_a_foot_lowered_from_a_gesture_onto_a_turn_does_not_flex_in_a_frame():
    """Found by the audit (98 bpm): the right leg's gesture from relevé ends as
    its support, a turn, starts. The foot's flex that keeps a gesturing foot
    off the floor was all there while the gesture's weight was above 0 and gone
    at 0: the foot turned 32° in a frame at 60 fps. It now comes in over the
    first FLOOR_EASE of the weight: under 15° a frame, and no joint under the
    floor."""
    rows = [
        ("support_left", 1, 0.0, 2.5),
        ("leg_right", 24, 2.0, 0.5),
        ("support_right", 48, 2.5, 2.0),
    ]
    motion = score_to_motion(Score(tempo_bpm=98, movements=[Movement(*m) for m in rows]), fps=60)
    q = Rotation.from_quat(motion.rotations[:, motion.skeleton.names.index("RightFoot")])
    assert np.degrees((q[:-1].inv() * q[1:]).magnitude()).max() < 15.0
    assert motion.world_positions()[..., 1].min() > -0.005
