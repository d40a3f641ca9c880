"""Skel2Laban's articulated-joint selection (DASKEL 4.4; docs/skel2laban.md, step 4):
a lower arm, lower leg or hand writes a symbol only where it moves on its own.

The motion vectors and the clustering are checked on segment lines whose
angles are worked out by hand; the notation on a hand-built Kinect figure
(one arm moved by rotations of its segments, every joint position known) and
on small scores danced by Laban2Skel."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app import api
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.engine.skel2laban.articulated import (
    RULE_ANGLE,
    independent_motion,
    limb_motion,
    rule_threshold,
)
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import Direction, Level, direction_code
from daskel_app.skeleton.kinect import JOINT_NAMES, PARENTS
from daskel_app.skeleton.motion import PositionMotion

FORWARD_MIDDLE = direction_code(Direction.FORWARD, Level.MIDDLE)  # 11
FORWARD_HIGH = direction_code(Direction.FORWARD, Level.HIGH)  # 2
PLACE_HIGH = direction_code(Direction.PLACE, Level.HIGH)  # 1
PLACE_LOW = direction_code(Direction.PLACE, Level.LOW)  # 19
LEFT_MIDDLE = direction_code(Direction.LEFT, Level.MIDDLE)  # 17
BACKWARD_MIDDLE = direction_code(Direction.BACKWARD, Level.MIDDLE)  # 15

DOWN = np.array([0.0, -1.0, 0.0])
X, Y, Z = np.eye(3)


def turned(axis: np.ndarray, degrees: float, v: np.ndarray = DOWN) -> np.ndarray:
    return Rotation.from_rotvec(math.radians(degrees) * axis).apply(v)


# --- the motion vectors -------------------------------------------------------


def test_a_straight_arm_swinging_moves_as_a_whole():
    # the wrist goes where the shoulder's swing takes it: the motion angle is 0
    upper = 0.3 * np.array([DOWN, turned(X, -60.0)])
    lower = 0.25 * np.array([DOWN, turned(X, -60.0)])
    m = limb_motion(upper, lower)
    assert math.degrees(m.angle[1]) == pytest.approx(0.0, abs=1e-6)
    assert not m.still[1]
    assert m.bend_change[1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(m.carried[1], lower[1], atol=1e-12)


def test_a_bent_arm_swung_at_the_shoulder_moves_as_a_whole():
    # elbow bent 90° forward, the arm raised 15° forward about the shoulder: the
    # elbow moves by 0.3·2 sin 7.5° and the wrist along the same rigid rotation
    upper = 0.3 * np.array([DOWN, turned(X, -15.0)])
    lower = 0.3 * np.array([Z, turned(X, -15.0, Z)])
    m = limb_motion(upper, lower)
    assert math.degrees(m.angle[1]) == pytest.approx(0.0, abs=1e-6)
    assert not m.still[1]
    assert m.bend_change[1] == pytest.approx(0.0, abs=1e-9)


def test_a_forearm_moving_alone_leaves_the_elbow_still():
    # upper arm down, the elbow bends 90°: the swing carries nothing
    upper = 0.3 * np.array([DOWN, DOWN])
    lower = 0.25 * np.array([DOWN, Z])
    m = limb_motion(upper, lower)
    assert m.still[1]
    assert math.degrees(m.bend_change[1]) == pytest.approx(90.0)


def test_a_bent_arm_turned_about_the_upper_arm_leaves_the_elbow_still():
    # the forearm goes from forward to left (a rotation about the upper arm's own
    # line): the bend stays 90°, and the elbow does not move
    upper = 0.3 * np.array([DOWN, DOWN])
    lower = 0.25 * np.array([Z, X])
    m = limb_motion(upper, lower)
    assert m.still[1]
    assert m.bend_change[1] == pytest.approx(0.0, abs=1e-9)


def test_motion_angle_of_an_arm_raised_while_the_elbow_bends():
    # segments of 1 m. The arm swings from down to forward (90° about x) while
    # the forearm goes from down to up. Wrist: (0, −2, 0) → (0, 0, 1) + (0, 1, 0):
    # it moves by (0, 3, 1). The swing alone takes it to (0, 0, 2): by (0, 2, 2).
    # The angle between (0, 3, 1) and (0, 2, 2): acos(8 / √80) = 26.57°
    upper = np.array([DOWN, Z])
    lower = np.array([DOWN, -DOWN])
    m = limb_motion(upper, lower)
    assert math.degrees(m.angle[1]) == pytest.approx(math.degrees(math.acos(8 / math.sqrt(80))))
    assert not m.still[1]
    assert math.degrees(m.bend_change[1]) == pytest.approx(90.0)


def test_an_end_that_does_not_move_has_no_motion_angle():
    upper = 0.3 * np.array([DOWN, DOWN])
    lower = 0.25 * np.array([Z, turned(Y, 5.0, Z)])  # 5°: under the 10° that counts
    m = limb_motion(upper, lower)
    assert np.isnan(m.angle[1]) and not m.moved[1]


# --- the clustering -----------------------------------------------------------


def test_two_separated_groups_of_angles_set_the_threshold_between_them():
    angles = np.radians([2.0, 4.0, 5.0, 6.0, 8.0, 70.0, 75.0, 80.0, 85.0, 88.0])
    threshold, clustered = rule_threshold(angles)
    assert clustered
    assert math.degrees(threshold) == pytest.approx((8.0 + 70.0) / 2)


def test_too_few_angles_fall_back_to_45_degrees():
    assert rule_threshold(np.radians([2.0, 5.0, 80.0, 85.0])) == (RULE_ANGLE, False)
    assert math.degrees(RULE_ANGLE) == pytest.approx(45.0)


def test_angles_spread_evenly_are_not_clusters():
    # k-means splits 0–90° at 45°, centroids 22.5° and 67.5° apart by 45°, each
    # spread by 13°: under twice the sum of the spreads, so no separation
    assert rule_threshold(np.radians(np.linspace(0.0, 90.0, 31))) == (RULE_ANGLE, False)


def test_a_boundary_outside_22_5_to_67_5_degrees_falls_back():
    # two tight groups, but split at 7°: too near the whole limb to be the rule's
    angles = np.radians([0.0, 1.0, 2.0, 3.0, 4.0, 10.0, 11.0, 12.0, 13.0, 14.0])
    assert rule_threshold(angles) == (RULE_ANGLE, False)


def test_a_distal_part_carried_into_a_new_cell_did_not_move_on_its_own():
    # arm: a bent arm raised 15° rigidly; the forearm crosses from forward middle
    # into forward high (zenith 75° → 60°) with no motion of its own
    upper = 0.3 * np.array([DOWN, turned(X, -15.0)])
    lower = 0.25 * np.array([turned(X, -105.0), turned(X, -120.0)])
    # the same forearm directions reached by the elbow alone, upper arm still
    still_upper = 0.3 * np.array([DOWN, DOWN])
    lines = {
        "upper_arm_left": upper,
        "lower_arm_left": lower,
        "upper_arm_right": still_upper,
        "lower_arm_right": lower,
    }
    for side in ("left", "right"):
        lines[f"hand_{side}"] = lines[f"lower_arm_{side}"] * 0.4
        lines[f"leg_{side}"] = 0.42 * np.array([DOWN, DOWN])
        lines[f"lower_leg_{side}"] = 0.42 * np.array([DOWN, DOWN])
    own, thresholds = independent_motion(lines)
    assert not own["lower_arm_left"][1]  # carried
    assert own["lower_arm_right"][1]  # its own motion
    assert thresholds["arm"] == (RULE_ANGLE, False)  # two samples: the 45° rule


# --- the notation of a hand-built Kinect figure -------------------------------

UPPER, LOWER, HAND, THIGH, SHIN = 0.30, 0.25, 0.10, 0.42, 0.42
STAND = {
    "SpineBase": (0.0, 0.95, 0.0),
    "SpineMid": (0.0, 1.2, 0.0),
    "SpineShoulder": (0.0, 1.45, 0.0),
    "Neck": (0.0, 1.5, 0.0),
    "Head": (0.0, 1.65, 0.0),
}


def figure(
    arm: tuple[np.ndarray, np.ndarray, np.ndarray | None] = (DOWN, DOWN, None),
    leg: tuple[np.ndarray, np.ndarray] = (DOWN, DOWN),
) -> np.ndarray:
    """Joint positions `(25, 3)` of a figure standing facing +z (+x its left), the
    right arm hanging; the left arm's upper arm, forearm and hand (None: in line
    with the forearm) and the left thigh and shin along the given directions."""
    j = {k: np.array(v) for k, v in STAND.items()}
    for side, s in (("Left", 1.0), ("Right", -1.0)):
        upper, lower, hand = arm if side == "Left" else (DOWN, DOWN, None)
        hand = lower if hand is None else hand
        j[f"Shoulder{side}"] = np.array([0.18 * s, 1.42, 0.0])
        j[f"Elbow{side}"] = j[f"Shoulder{side}"] + UPPER * upper
        j[f"Wrist{side}"] = j[f"Elbow{side}"] + LOWER * lower
        j[f"Hand{side}"] = j[f"Wrist{side}"] + 0.5 * HAND * hand
        j[f"HandTip{side}"] = j[f"Wrist{side}"] + HAND * hand
        j[f"Thumb{side}"] = j[f"Hand{side}"] + [0.02 * s, 0.0, 0.02]
        thigh, shin = leg if side == "Left" else (DOWN, DOWN)
        j[f"Hip{side}"] = np.array([0.09 * s, 0.92, 0.0])
        j[f"Knee{side}"] = j[f"Hip{side}"] + THIGH * thigh
        j[f"Ankle{side}"] = j[f"Knee{side}"] + SHIN * shin
        flat = Rotation.align_vectors([shin], [DOWN])[0]
        j[f"Foot{side}"] = j[f"Ankle{side}"] + flat.apply([0.0, -0.05, 0.13])
    return np.array([j[n] for n in JOINT_NAMES])


def moving(pose, beats: int = 4, fps: int = 30) -> PositionMotion:
    """A capture at `fps` whose pose is `pose(s)`: s = 0 during beat 0, going
    evenly 0 → 1 during beat 1 (at 60 bpm), 1 after."""
    s = np.clip(np.arange(beats * fps + 1) / fps - 1.0, 0.0, 1.0)
    return PositionMotion(list(JOINT_NAMES), PARENTS, np.stack([pose(x) for x in s]), float(fps))


def gestures(score: Score) -> list[tuple[str, int, float]]:
    return [(m.part, m.code, m.start) for m in score if not m.part.startswith("support_")]


def test_a_forearm_that_bends_alone_writes_a_lower_arm_symbol_only():
    # upper arm hanging, the elbow bends 90°: the forearm points forward
    motion = moving(lambda s: figure((DOWN, turned(X, -90.0 * s), None)))
    score = motion_to_score(motion, bpm=60)
    assert gestures(score) == [("lower_arm_left", FORWARD_MIDDLE, 1.0)]
    assert score.starting_position == {}


def test_a_straight_arm_swinging_writes_the_arm_only():
    motion = moving(lambda s: figure((turned(X, -90.0 * s), turned(X, -90.0 * s), None)))
    score = motion_to_score(motion, bpm=60)
    assert gestures(score) == [("upper_arm_left", FORWARD_MIDDLE, 1.0)]


def test_a_bent_arm_carried_across_a_cell_boundary_writes_nothing():
    # the elbow bent 105° (forearm 15° above horizontal: forward middle); the whole
    # arm raised 15° at the shoulder: the upper arm stays place low (15° < 22.5°)
    # and the forearm, carried to 30° above horizontal, is in forward high. The
    # limb moved as a whole by less than a cell: no symbol (the bend rule alone
    # wrote a lower arm forward high)
    def pose(s):
        return figure((turned(X, -15.0 * s), turned(X, -105.0 - 15.0 * s), None))

    score = motion_to_score(moving(pose), bpm=60)
    assert score.starting_position == {"lower_arm_left": FORWARD_MIDDLE}
    assert gestures(score) == []


def test_the_same_forearm_moved_by_the_elbow_alone_writes_it():
    # the forearm ends in the same direction as above, but the upper arm stays
    def pose(s):
        return figure((DOWN, turned(X, -105.0 - 15.0 * s), None))

    score = motion_to_score(moving(pose), bpm=60)
    assert score.starting_position == {"lower_arm_left": FORWARD_MIDDLE}
    assert gestures(score) == [("lower_arm_left", FORWARD_HIGH, 1.0)]


def test_a_bent_arm_turned_about_the_upper_arm_writes_the_lower_arm():
    # forearm forward, turned 90° to the left about the hanging upper arm's line
    def pose(s):
        return figure((DOWN, turned(Y, 90.0 * s, Z), None))

    score = motion_to_score(moving(pose), bpm=60)
    assert gestures(score) == [("lower_arm_left", LEFT_MIDDLE, 1.0)]


def test_a_hand_carried_by_the_forearm_within_its_cell_writes_nothing():
    # forearm forward middle (elbow 90°), the hand bent 60° up from it (zenith 30°:
    # forward high). The elbow lifts the forearm 20° (zenith 70°: still forward
    # middle) and the hand with it, to zenith 10°: place high. Carried: no symbol
    def pose(s):
        lower = turned(X, -90.0 - 20.0 * s)
        return figure((DOWN, lower, turned(X, -150.0 - 20.0 * s)))

    score = motion_to_score(moving(pose), bpm=60)
    assert score.starting_position == {"lower_arm_left": FORWARD_MIDDLE, "hand_left": FORWARD_HIGH}
    assert gestures(score) == []


def test_a_hand_bending_alone_writes_a_hand_symbol():
    # the same hand end, zenith 30° → 10°, reached by the wrist alone
    def pose(s):
        return figure((DOWN, turned(X, -90.0), turned(X, -150.0 - 20.0 * s)))

    score = motion_to_score(moving(pose), bpm=60)
    assert gestures(score) == [("hand_left", PLACE_HIGH, 1.0)]


def test_a_knee_that_bends_alone_writes_a_lower_leg_symbol_only():
    # the thigh hangs, the knee bends 90°: the shin points back, the foot off the floor
    motion = moving(lambda s: figure(leg=(DOWN, turned(X, 90.0 * s))))
    score = motion_to_score(motion, bpm=60)
    assert gestures(score) == [("lower_leg_left", BACKWARD_MIDDLE, 1.0)]


# --- small scores danced by Laban2Skel ----------------------------------------


def round_trip(movements: list[tuple[str, int, float]]) -> list[tuple[str, int, float]]:
    """The gestures notated back from a score of (part, code, start beat) a beat each,
    danced by Laban2Skel at 30 fps and notated at its 60 bpm."""
    score = Score("t", 60, 4, [Movement(p, c, b, 1.0) for p, c, b in movements])
    score.add(Movement("head", PLACE_HIGH, 5.0, 1.0))  # holds the score's end still
    back = motion_to_score(api.score_to_motion(score, fps=30), bpm=60)
    return sorted(g for g in gestures(back) if g[0] != "head")


def test_a_lower_arm_symbol_after_an_arm_symbol_comes_back_alone():
    # the arm forward, then the forearm up: the upper arm holds
    ms = [("upper_arm_left", FORWARD_MIDDLE, 1.0), ("lower_arm_left", PLACE_HIGH, 2.0)]
    assert round_trip(ms) == sorted(ms)


def test_an_arm_symbol_after_a_lower_arm_symbol_straightens_the_arm():
    # Laban2Skel: a new symbol of the upper arm brings the forearm back to
    # following it, so the lower arm writes nothing more
    ms = [("lower_arm_left", FORWARD_MIDDLE, 1.0), ("upper_arm_left", LEFT_MIDDLE, 2.0)]
    assert round_trip(ms) == sorted(ms)


def test_a_bent_arm_moved_to_a_new_direction_restates_its_lower_arm():
    # both symbols in each beat: forward with the forearm up, then side with the
    # forearm up. The forearm points up throughout, yet its symbol comes back with
    # the arm's (else Laban2Skel would straighten it); and the arm raised forward
    # under a forearm pointing up is not taken for one the forearm dragged (its
    # elbow bends 90°, far from its 150° limit)
    ms = [
        ("upper_arm_left", FORWARD_MIDDLE, 1.0),
        ("lower_arm_left", PLACE_HIGH, 1.0),
        ("upper_arm_left", LEFT_MIDDLE, 2.0),
        ("lower_arm_left", PLACE_HIGH, 2.0),
    ]
    assert round_trip(ms) == sorted(ms)


def test_a_lower_leg_symbol_comes_back_without_a_leg_symbol():
    ms = [("lower_leg_left", BACKWARD_MIDDLE, 1.0)]
    assert round_trip(ms) == ms


def test_a_leg_gesture_then_its_lower_leg_come_back():
    ms = [("leg_left", FORWARD_MIDDLE, 1.0), ("lower_leg_left", PLACE_LOW, 2.0)]
    assert round_trip(ms) == sorted(ms)
