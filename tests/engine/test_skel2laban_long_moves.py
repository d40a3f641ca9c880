"""Skel2Laban on movements longer than a keyframe's beat: a notator writes one
symbol per movement, from where the part starts moving to where it arrives
(DESIGN.md, performing time), so 1-, 2- and 3-beat movements of every kind
of gesture part (body, head, upper and lower arm, hand, leg and lower leg
gestures), danced by Laban2Skel, come back with their codes,
starts and durations, notated at the score's tempo (a keyframe a beat) and at
twice it (a keyframe every half beat). Laban2Skel moves a part at a constant
angular velocity from a symbol's start to its end, so a keyframe in the middle
of a movement finds the part moving on unchanged between two cells' centres
(`notate._passing`)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app import api
from daskel_app.engine.skel2laban.keyframes import beat_frames
from daskel_app.engine.skel2laban.notate import _join_twist_runs, _passing, _runs, _Writer
from daskel_app.notation.score import Movement, Score

# each movement 45°, one cell on from where the part is (none passes through a
# cell's centre at a keyframe: that is not told apart from two movements)
CASES = {
    "body": [2, 11, 2],  # bow forward high, on to forward middle, back up to high
    "head": [2, 11, 2],
    "upper_arm_left": [20, 11, 2],  # from hanging: forward low, middle, high
    "lower_arm_left": [20, 11, 2],  # the elbow bending, the upper arm hanging
    "hand_right": [20, 11, 20],  # the wrist bending, the arm hanging
    "leg_right": [20, 11, 20],  # a leg gesture forward low, middle, back to low
    "lower_leg_right": [24, 15, 24],  # the knee bending back, the thigh hanging
}
GESTURES = ("body", "head", "upper_arm", "lower_arm", "hand", "leg", "lower_leg")


@pytest.mark.parametrize("bpm", [60.0, 120.0])
@pytest.mark.parametrize("beats", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("name", list(CASES))
def test_long_movements_come_back_whole(name: str, beats: float, bpm: float) -> None:
    codes = CASES[name]
    score = Score("long", 60, 4, [Movement(name, c, beats * k, beats) for k, c in enumerate(codes)])
    notated = api.motion_to_score(api.score_to_motion(score, fps=30), bpm=bpm)
    scale = bpm / 60.0  # notated beats per score beat
    expected = [(name, c, beats * k * scale, beats * scale) for k, c in enumerate(codes)]
    got = sorted(
        (m.part, m.code, m.start, m.duration)
        for m in notated.movements
        if m.part.rsplit("_", 1)[0] in GESTURES or m.part in GESTURES
    )
    assert got == sorted(expected)


def _arc(degrees_per_frame: np.ndarray) -> np.ndarray:
    """Unit lines `(F, 3)` turned about the x axis by the given steps from down."""
    angles = np.radians(np.concatenate([[0.0], np.cumsum(degrees_per_frame)]))
    return Rotation.from_rotvec(angles[:, None] * [1.0, 0.0, 0.0]).apply([0.0, -1.0, 0.0])


def test_passing_reads_the_velocity_at_the_keyframes() -> None:
    # 1.5° a frame for 30 frames, then 3° a frame (a new movement's speed),
    # then 30 frames of stillness, then back at 1.5° a frame
    steps = np.concatenate([np.full(30, 1.5), np.full(30, 3.0), np.zeros(30), np.full(30, -1.5)])
    units = _arc(steps)
    frames = np.array([0, 15, 30, 45, 60, 75, 90, 105, 120])
    got = _passing(units, frames, 30.0)
    # moving on unchanged mid-movement at 15, 45 and 105; at 30 the speed
    # doubles, at 60 the part stops, at 75 it is still, at 90 it starts back
    assert got.tolist() == [False, True, False, True, False, False, False, True, False]


# turns about their own lines: 1/8 clockwise, 1/4 counter-clockwise, back 1/8
# clockwise (each 45° or 90° on from where the last left the part)
TURNS = [31, 42, 31]


def _turns_back(name: str, beats: float, bpm: float) -> list[tuple[int, float, float]]:
    score = Score(
        "turns", 60, 4, [Movement(name, c, beats * k, beats) for k, c in enumerate(TURNS)]
    )
    notated = api.motion_to_score(api.score_to_motion(score, fps=30), bpm=bpm)
    return [(m.code, m.start, m.duration) for m in notated.for_part(name)]


@pytest.mark.parametrize("bpm", [60.0, 120.0])
@pytest.mark.parametrize("beats", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("name", ["body", "head", "upper_arm_right"])
def test_long_turns_come_back_whole(name: str, beats: float, bpm: float) -> None:
    # a turn over two or more keyframe intervals passes a share of its angle at
    # each keyframe inside it: still one turn, from its start to its end (it
    # came back as a turn in one interval and nothing, or as two 1/8 turns for
    # a 1/4); the head's turn moves no joint, so the phase is the paths' alone
    scale = bpm / 60.0
    expected = [(c, beats * k * scale, beats * scale) for k, c in enumerate(TURNS)]
    assert _turns_back(name, beats, bpm) == expected


@pytest.mark.parametrize("beats", [1.0, 2.0, 3.0])
def test_long_thigh_turns_come_back_whole(beats: float) -> None:
    # (at 120 bpm the 3-beat one is read 1/8 beat early: docs/skel2laban.md)
    expected = [(c, beats * k, beats) for k, c in enumerate(TURNS)]
    assert _turns_back("leg_left", beats, 60.0) == expected


def test_a_twist_run_with_another_symbol_in_it_stays_interval_by_interval() -> None:
    # the head's 1/4 turn read as two 1/8 turns over beats 0-1 and 1-2, with a
    # direction symbol written in 1-2 (a capture can do both at once): one
    # turn over 0-2 would overlap it, so the turns stay as written
    w = _Writer(np.array([0.0, 1.0, 2.0]))
    w.moves["head"] = [[31, 0.0, 1.0], [11, 1.0, 1.5], [31, 1.5, 2.0]]
    w.twist_runs = [("head", 0, 2)]
    _join_twist_runs(w)
    assert w.moves["head"] == [[31, 0.0, 1.0], [11, 1.0, 1.5], [31, 1.5, 2.0]]
    # without it, they are one 1/4 turn over both beats
    w.moves["head"] = [[31, 0.0, 1.0], [31, 1.0, 2.0]]
    _join_twist_runs(w)
    assert w.moves["head"] == [[32, 0.0, 2.0]]


def test_twist_runs_join_intervals_of_about_one_speed() -> None:
    d = np.radians
    # 22.5° twice (a 45° turn over two beats), then still: one run
    assert _runs(d(np.array([22.5, 22.5, 0.0, 0.0]))) == [(0, 2)]
    # a turn one way, then back: two movements, no run
    assert _runs(d(np.array([45.0, -45.0]))) == []
    # a 45° turn, then noise of 8° the same way: not the same speed, no run
    assert _runs(d(np.array([45.0, 8.0]))) == []
    # slow and steady, 7.5° an interval for six (45° over 3 beats at 2 keys a beat)
    assert _runs(d(np.full(6, 7.5))) == [(0, 6)]


@pytest.mark.parametrize("side", ["left", "right"])
def test_an_arm_raised_from_second_to_fifth_writes_no_turn(side: str) -> None:
    # from second position (arm and forearm to the side) up to fifth (the arm
    # place high, the forearm curving in over the head) the upper arm turns
    # about its line as the elbow starts to bend, so that it bends toward the
    # head: the hinge's turn, no twist of the arm's own (no turn in the score).
    # It was read as a 1/4 turn one way and back while the elbow was bent
    # under 20° and its plane unreadable
    out, inward = (17, 4) if side == "left" else (13, 8)
    moves = [
        Movement(f"upper_arm_{side}", out, 0.0, 2.0),
        Movement(f"lower_arm_{side}", out, 0.0, 2.0),
        Movement(f"upper_arm_{side}", 1, 2.0, 4.0),
        Movement(f"lower_arm_{side}", inward, 2.0, 4.0),
    ]
    motion = api.score_to_motion(Score("second to fifth", 60, 4, moves), fps=30)
    for bpm in (60.0, 120.0):
        notated = api.motion_to_score(motion, bpm=bpm)
        turns = [m for m in notated.movements if m.code > 27 and "arm" in m.part]
        assert turns == [], bpm


def test_twist_runs_do_not_chain_a_turn_that_speeds_up() -> None:
    # each interval about as fast as the one before, but 70° is no speed of 6°
    runs = _runs(np.radians(np.array([6.0, 10, 16, 26, 42, 70])))
    assert (0, 6) not in runs
    assert all(b - a == 2 for a, b in runs)


@pytest.mark.parametrize("flex", [0.0, 12.0])
def test_a_relaxed_elbow_keeps_the_upper_arms_own_turns(flex: float) -> None:
    # an upper arm to the side turns 1/4 and back (beats 2-4, 5-7), then the
    # forearm bends forward (8-9); from beat 1.5 the elbow is held bent by
    # `flex` degrees (a relaxed arm in a capture, under the 20° from which its
    # hinge is read): its turns are its own, not a hinge coming across a bend
    moves = [
        Movement("upper_arm_right", 13, 0.0, 1.0),
        Movement("lower_arm_right", 13, 0.0, 1.0),
        Movement("upper_arm_right", 32, 2.0, 2.0),
        Movement("upper_arm_right", 42, 5.0, 2.0),
        Movement("lower_arm_right", 11, 8.0, 1.0),
    ]
    motion = api.score_to_motion(Score("relaxed", 60, 4, moves), fps=30)
    skeleton = motion.skeleton
    forearm, hand = skeleton.names.index("RightForeArm"), skeleton.names.index("RightHand")
    bone = skeleton.offsets[hand] / np.linalg.norm(skeleton.offsets[hand])
    axis = np.cross(bone, [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    seconds = np.arange(motion.frame_count) / 30.0
    angle = np.clip((seconds - 1.0) / 0.5, 0.0, 1.0) * np.radians(flex)
    bent = Rotation.from_quat(motion.rotations[:, forearm]) * Rotation.from_rotvec(
        axis[None] * angle[:, None]
    )
    motion.rotations[:, forearm] = bent.as_quat()
    notated = api.motion_to_score(motion, bpm=60.0)
    turns = [
        (m.code, m.start, m.duration) for m in notated.for_part("upper_arm_right") if m.code > 27
    ]
    assert turns == [(32, 2.0, 2.0), (42, 5.0, 2.0)]


@pytest.mark.parametrize(
    ("corner", "first"), [(10.0, 10.0), (10.45, 10.0), (10.55, 10.0), (14.0, 14.0)]
)
def test_with_no_energy_the_beats_fall_where_the_paths_turn(corner: float, first: float) -> None:
    # a path turning every 30 frames (60 bpm at 30 fps) from frame `corner`,
    # and no joint moving (the energy is 0 everywhere): the beats are the
    # paths' own, or, about halfway between two frames, the earlier one (the
    # tie went to the frame before the paths' rounded one: 9 for 10 and 10.45)
    frames = np.arange(240, dtype=float)
    phase = (frames - corner) / 30.0
    path = np.abs(((phase % 2.0) + 2.0) % 2.0 - 1.0)[:, None]  # a triangle wave
    keys = beat_frames(path, np.zeros(frames.size), 30.0, 60.0)
    assert keys[0] == 0.0
    assert keys[1] == pytest.approx(first)
    assert np.allclose(np.diff(keys[1:]), 30.0)
