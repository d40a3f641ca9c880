"""The live session re-solves only what an edit touches, and equals a full solve."""

from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from daskel_app.engine.laban2skel.footsteps import FootSegment, plan_footsteps
from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.session import LiveSession, _in_sorted, _swap_sorted
from daskel_app.errors import ScoreError
from daskel_app.notation.formats import load_score
from daskel_app.notation.parts import PART_NAMES
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import ALL_CODES, is_turn

SCORES = Path(__file__).parents[2] / "scores"


def assert_same_motion(a, b):
    assert a.rotations.shape == b.rotations.shape
    # quaternions q and −q are one rotation: compare the rotation's action
    dot = np.abs(np.sum(a.rotations * b.rotations, axis=-1))
    assert np.all(dot > 1 - 1e-9)
    # the session reuses centre-of-mass blocks solved before, moved along the
    # floor: they agree with a fresh solve to the solver's tolerance (~1e-9 m)
    np.testing.assert_allclose(a.root_positions, b.root_positions, atol=1e-6)
    np.testing.assert_allclose(a.world_positions(), b.world_positions(), atol=1e-6)


edits = st.lists(
    st.tuples(
        st.sampled_from(["add", "remove", "move", "code", "duration"]),
        st.sampled_from(PART_NAMES),
        st.sampled_from(ALL_CODES),
        st.integers(0, 15),
        st.sampled_from([0.5, 1.0, 2.0]),
        st.integers(0, 1000),
    ),
    min_size=1,
    max_size=6,
)


def apply(score, edit):
    kind, part, code, beat, duration, pick = edit
    column = score.for_part(part)
    try:
        if kind == "add" or not column:
            score.add(Movement(part, code, beat / 2, duration))
        else:
            m = column[pick % len(column)]
            if kind == "remove":
                score.remove(m)
            elif kind == "move":
                score.move(m, beat / 2)
            elif kind == "code":
                score.change_code(m, code)
            else:
                score.change_duration(m, duration)
    except ScoreError:
        pass  # a refused edit changes nothing, as in the editor


# derandomized: the same sequences every run (poses at exactly opposite limb codes
# are singular, and rare sequences through them can differ in the last bits)
@settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(edits)
def test_random_edits_give_what_a_full_solve_gives(sequence):
    score = load_score(SCORES / "cha-cha.daskel.json")
    score.add(Movement("upper_arm_left", 4, 0, 2))
    score.add(Movement("leg_right", 11, 3, 1))
    session = LiveSession(score)
    for edit in sequence:
        apply(score, edit)
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


def test_a_gesture_edit_solves_only_its_neighbourhood():
    # a new direction for one arm symbol changes that symbol and the next, which
    # starts from it: about two beats of the 44; their keyframes are their ends
    # and the waypoints of any far arc of theirs (three each, tracks.arc_midpoints)
    score = load_score(SCORES / "unit-upper_arm_left.daskel.json")
    session = LiveSession(score)
    total = session.motion.frame_count
    column = score.for_part("upper_arm_left")
    m, after = column[5], column[6]
    score.change_code(m, 2 if m.code != 2 else 3)
    session.update()
    report = session.last_report
    far = session._directions["upper_arm_left"].far_segments()
    arcs = int(np.sum((far[:, 0] >= m.start - 1e-9) & (far[:, 1] <= after.end + 1e-9)))
    assert not report.full
    assert 0 < report.frames_posed < total / 10
    assert report.keyframes_solved <= 4 + 3 * arcs
    assert_same_motion(session.motion, score_to_motion(score))


def test_a_changed_step_translates_what_follows():
    score = load_score(SCORES / "two-step-walk.daskel.json")
    for beat in range(2, 12):
        side = "support_left" if beat % 2 == 0 else "support_right"
        score.add(Movement(side, 11, beat, 1))
    session = LiveSession(score)
    first = score.for_part("support_left")[0]
    score.change_code(first, 18)  # a diagonal step instead: all later steps shift
    session.update()
    report = session.last_report
    assert report.translated_frames > session.motion.frame_count / 2
    assert_same_motion(session.motion, score_to_motion(score))


@pytest.mark.parametrize("new_turn", [33, 41, 48])
def test_a_changed_turn_turns_what_follows(new_turn):
    # a walk with a quarter turn on one foot early on: a different turn there
    # turns every later step about the vertical, so what follows is the old
    # motion turned and moved, not solved again
    score = load_score(SCORES / "two-step-walk.daskel.json")
    score.add(Movement("support_left", 32, 2, 1))  # 1/4 turn clockwise on the left foot
    for beat in range(3, 14):
        side = "support_left" if beat % 2 == 0 else "support_right"
        score.add(Movement(side, 11, beat, 1))
    session = LiveSession(score)
    before = session.motion.root_positions.copy()
    turn = score.for_part("support_left")[1]
    assert turn.code == 32
    score.change_code(turn, new_turn)
    session.update()
    report = session.last_report
    total = session.motion.frame_count
    assert report.translated_frames > total / 2
    # posed again: the turn's step and the next, and the frames whose foot roll
    # looks at them (solve.roll_reach, 0.15 s either side)
    assert report.frames_posed < total / 3
    assert_same_motion(session.motion, score_to_motion(score))
    # the walk after the turn heads another way: the end moved
    assert np.linalg.norm(session.motion.root_positions[-1] - before[-1]) > 0.3


def test_no_edit_no_work():
    score = load_score(SCORES / "cha-cha.daskel.json")
    session = LiveSession(score)
    before = session.motion.rotations.copy()
    session.update()
    np.testing.assert_array_equal(session.motion.rotations, before)


@pytest.mark.parametrize("name", ["waltz-box", "turning-sequence"])
def test_editing_a_turn_or_a_level_equals_a_full_solve(name):
    score = load_score(SCORES / f"{name}.daskel.json")
    session = LiveSession(score)
    for m in list(score.for_part("support_right"))[:3]:
        new = {10: 19, 19: 1, 1: 10}.get(m.code, 10) if m.code < 30 else 33
        score.change_code(m, new)
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


def test_a_session_solved_on_a_copy_follows_the_score_it_is_rebound_to():
    score = load_score(SCORES / "cha-cha.daskel.json")
    session = LiveSession(score.copy())
    session.rebind(score)
    score.add(Movement("head", 2, 0, 1))
    session.update()
    assert_same_motion(session.motion, score_to_motion(score))


def test_a_session_refuses_to_follow_a_different_score():
    session = LiveSession(load_score(SCORES / "cha-cha.daskel.json"))
    with pytest.raises(ValueError):
        session.rebind(load_score(SCORES / "two-step-walk.daskel.json"))


def test_support_and_gesture_edits_on_a_long_walk_equal_a_full_solve():
    # a walk long enough that an edited step leaves many steps after it, which
    # the planner takes over from the last plan, moved along the floor
    score = Score(tempo_bpm=120)
    codes = [11, 12, 11, 18, 11, 32, 11, 13, 11, 20, 11, 11, 17, 11, 2, 11]
    for i, code in enumerate(codes * 2):
        score.add(Movement(("support_left", "support_right")[i % 2], code, i * 1.0, 1.0))
        score.add(Movement("upper_arm_left", (2, 6, 4, 26)[i % 4], i * 1.0, 1.0))
        score.add(Movement("leg_right", (11, 2, 20)[i % 3], i * 1.0 + 0.5, 0.5))
    session = LiveSession(score)
    left, arm = score.for_part("support_left"), score.for_part("upper_arm_left")
    edits = [
        lambda: score.change_code(left[1], 18),
        lambda: score.change_code(arm[7], 20),
        lambda: score.change_code(left[10], 41),
        lambda: score.change_code(score.for_part("leg_right")[5], 6),
        lambda: score.remove(left[12]),
    ]
    translated = 0
    for edit in edits:
        edit()
        session.update()
        translated += session.last_report.translated_frames
        assert_same_motion(session.motion, score_to_motion(score))
    assert translated > 0  # some steps were moved, not solved again


def test_changed_windows_compared_as_rows_are_those_compared_segment_by_segment():
    import random

    from daskel_app.engine.laban2skel.tracks import GESTURE_PARTS, build_track
    from daskel_app.engine.session import _changed_window, _changed_window_rows, _track_rows

    score = load_score(SCORES / "port-de-bras.daskel.json")
    rng = random.Random(2)
    checked = 0
    for _ in range(30):
        before = {p: build_track(score, p) for p in GESTURE_PARTS}
        name = rng.choice(GESTURE_PARTS)
        edit = (rng.choice(["add", "remove", "code", "duration"]), name, rng.choice(ALL_CODES))
        apply(score, (*edit, rng.randrange(16), rng.choice([0.5, 1.0]), rng.randrange(100)))
        for p in GESTURE_PARTS:
            for old, new in zip(before[p], build_track(score, p), strict=True):
                want = _changed_window(old.segments, new.segments)
                got = _changed_window_rows(
                    old.segments, new.segments, _track_rows(old), _track_rows(new)
                )
                assert got == want
                checked += want[0] <= want[1]
    assert checked > 10  # edits did change windows


def _busy(beats: int, seed: int) -> Score:
    """A walk with every other column busy too (as the benchmark's, shorter)."""
    rng = np.random.default_rng(seed)
    score = Score(tempo_bpm=120)
    t, side = 0.0, 0
    while t < beats:
        d = float(rng.choice([0.5, 1.0, 1.0, 2.0]))
        code = int(rng.choice([11, 11, 12, 18, 13, 17, 15, 10, 20, 2, 31, 42]))
        score.add(Movement(("support_left", "support_right")[side], code, t, d))
        side ^= 1
        t += d
    for name in ("upper_arm_left", "upper_arm_right", "leg_left", "leg_right", "head"):
        t = 0.0
        while t < beats:
            d = float(rng.choice([1.0, 2.0]))
            score.add(Movement(name, int(rng.integers(1, 28)), t, d))
            t += d
    return score


def test_support_edits_that_keep_their_start_solve_no_keyframe_and_equal_a_full_solve():
    # a new code or duration of a support changes no gesture track (a leg gesture
    # ends where that leg's next support starts): only the pelvis and the legs
    # are posed again, over the steps around it; the centre-of-mass blocks
    # elsewhere are the last ones (moved)
    score = _busy(40, seed=3)
    session = LiveSession(score)
    total = session.motion.frame_count
    rng = np.random.default_rng(4)
    for i in range(8):
        column = score.for_part(("support_left", "support_right")[i % 2])
        m = column[int(rng.integers(2, len(column) - 2))]
        if i == 5:
            score.change_duration(m, m.duration / 2)
        else:
            codes = [c for c in (11, 12, 2, 18, 20, 10, 15, 31, 41) if c != m.code]
            score.change_code(m, int(rng.choice(codes)))
        session.update()
        report = session.last_report
        assert report.keyframes_solved == 0 and not report.full
        assert report.frames_posed < total / 2
        assert_same_motion(session.motion, score_to_motion(score))


def test_a_moved_support_that_cuts_a_leg_gesture_short_equals_a_full_solve():
    # moving a support changes where the leg gesture before it ends: its track
    # and keyframes change too
    score = Score(tempo_bpm=120)
    for i in range(12):
        score.add(Movement(("support_left", "support_right")[i % 2], 11, 2.0 * i, 1.0))
    score.add(Movement("leg_right", 6, 3.0, 2.0))  # beats 3-5; the next right support: 6
    session = LiveSession(score)
    score.move(score.for_part("support_right")[1], 4.5)  # now it ends the gesture at 4.5
    session.update()
    assert session.last_report.keyframes_solved > 0
    assert_same_motion(session.motion, score_to_motion(score))


def test_the_steps_taken_over_after_support_edits_are_those_of_a_fresh_plan():
    # after an edited support the planner takes the later foot segments over
    # from the last plan, moved along the floor (without copying them): every
    # field of every segment, read as any caller reads it, is a fresh plan's
    score = _busy(40, seed=5)
    session = LiveSession(score)
    rng = np.random.default_rng(6)
    names = [f.name for f in fields(FootSegment)]
    for i in range(6):
        column = score.for_part(("support_left", "support_right")[i % 2])
        m = column[int(rng.integers(2, len(column) - 2))]
        score.change_code(m, int(rng.choice([c for c in (11, 12, 18, 20, 2) if c != m.code])))
        session.update()
        fresh = plan_footsteps(score, session.rig)
        for side, segments in fresh.feet.items():
            got = session.plan.feet[side]
            assert len(got) == len(segments)
            for a, b in zip(got, segments, strict=True):
                assert a.kind == b.kind
                for name in names:
                    if name != "kind":
                        assert np.shape(getattr(a, name)) == np.shape(getattr(b, name))
                        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-9)


def test_a_full_solve_checks_between_its_stages_and_stops_where_the_check_raises():
    # the editor's Cancel: the check raises, and the solve goes no further
    class Stop(Exception):
        pass

    score = load_score(SCORES / "cha-cha.daskel.json")
    calls = []
    LiveSession(score, check=lambda: calls.append(1))
    stages = len(calls)
    assert stages >= 5

    done = []

    def stop_at_third():
        done.append(1)
        if len(done) == 3:
            raise Stop

    with pytest.raises(Stop):
        LiveSession(score, check=stop_at_third)
    assert len(done) == 3 < stages


_BEATS = st.lists(st.sampled_from([0.0, 0.25, 0.5, 1.0, 1.0 + 1e-10, 2.0, 3.5]), max_size=12)


@given(rest=_BEATS, old=_BEATS, new=_BEATS)
def test_keys_swapped_in_and_out_are_what_sorting_gives(rest, old, new):
    # the session keeps every part's keyframe beats in one sorted array with
    # repeats; an edit takes one part's out and puts its new ones in
    table = np.sort(np.array(rest + old, dtype=float))
    got = _swap_sorted(table, np.sort(np.array(old, dtype=float)), np.sort(np.array(new)))
    np.testing.assert_array_equal(got, np.sort(np.array(rest + new, dtype=float)))


def test_keys_not_in_the_table_are_refused():
    with pytest.raises(ValueError):
        _swap_sorted(np.array([0.0, 1.0]), np.array([0.5]), np.array([2.0]))
    # more repeats than the table holds, the last of them past its end
    with pytest.raises(ValueError):
        _swap_sorted(np.array([0.0, 5.0]), np.array([1.0, 1.0, 1.0, 5.0]), np.array([2.0]))


@given(table=_BEATS, values=_BEATS)
def test_membership_in_a_sorted_table_is_isin(table, values):
    t, v = np.unique(np.array(table, dtype=float)), np.array(values, dtype=float)
    np.testing.assert_array_equal(_in_sorted(t, v), np.isin(v, t))


def test_edits_of_turns_on_both_feet_equal_a_full_solve():
    # a turn in both support columns turns about the point between the feet
    # and leaves the weight on both: edits that make it one foot's turn, change
    # its amount, land it from a flight or step after it re-plan from there
    score = Score(
        tempo_bpm=100,
        movements=[
            Movement("support_left", 10, 0, 1),
            Movement("support_right", 10, 0, 1),
            Movement("support_left", 34, 1, 1),
            Movement("support_right", 34, 1, 1),
            Movement("support_left", 11, 2, 1),
            Movement("support_right", 13, 3, 1),
        ],
    )
    session = LiveSession(score)

    def at(side: str, beat: float) -> Movement:
        return next(m for m in score.for_part(f"support_{side}") if m.start == beat)

    edits = [
        lambda: score.change_code(at("right", 1), 32),  # the two amounts differ
        lambda: score.change_code(at("left", 1), 32),
        lambda: score.remove(at("right", 1)),  # a turn on the left foot alone
        lambda: score.add(Movement("support_right", 42, 1, 1)),  # both again, the other way
        lambda: score.change_duration(at("left", 0), 0.5),  # the right foot still stands
        lambda: score.change_duration(at("right", 0), 0.5),  # a flight, landed on the turn
        lambda: score.change_code(at("left", 2), 15),
    ]
    for edit in edits:
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


# (found by fuzzing: the scores after a removal, and the support removed)
FOUND = [
    (
        [("leg_left", 11, 0.5, 1.0), ("leg_left", 20, 6.5, 1.0), ("leg_right", 11, 1.0, 0.5)]
        + [("leg_right", 14, 0.0, 0.5), ("support_left", 10, 0.0, 0.5)]
        + [("support_left", 11, 4.5, 0.5), ("support_left", 13, 5.0, 1.0)]
        + [("support_right", 38, 0.5, 1.0), ("support_right", 38, 2.5, 1.0)]
        + [("support_right", 42, 6.5, 1.0)],
        ("support_left", 11, 2.5, 1.0),
    ),
    (
        [("leg_right", 11, 2.5, 0.5), ("support_left", 11, 6.0, 0.5)]
        + [("support_left", 15, 0.0, 0.5), ("support_left", 38, 2.5, 0.5)]
        + [("support_left", 42, 0.5, 1.0), ("support_left", 42, 5.0, 0.5)]
        + [("support_right", 1, 0.5, 1.0), ("support_right", 13, 1.5, 0.5)],
        ("support_right", 13, 3.0, 1.0),
    ),
    (
        # a heel strike rolls down quicker where the foot lifts again soon: the
        # turn at 3.5 taken away, the foot lifts later, and the frames after the
        # landing before it were not posed again (0.26° off)
        [("leg_right", 2, 0.0, 0.5), ("leg_right", 2, 3.5, 0.5), ("support_left", 1, 0.0, 0.5)]
        + [("support_left", 1, 2.0, 0.5), ("support_right", 12, 2.0, 0.5)]
        + [("support_right", 19, 1.0, 1.0)],
        ("support_left", 38, 3.5, 0.5),
    ),
]


@pytest.mark.parametrize(("after", "removed"), FOUND)
def test_support_removals_found_by_fuzzing_equal_a_full_solve(after, removed):
    # the first two: a leg gesture weighs until its leg's next support has brought the leg
    # down: taking that support away lengthens it to the support after (or to
    # the end, if there is none), putting it back shortens it again; frames up
    # to there were left as they were (or moved with the plan), the leg 84-100°
    # off
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in [*after, removed]])
    session = LiveSession(score)
    for edit in (lambda: score.remove(Movement(*removed)), lambda: score.add(Movement(*removed))):
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


def test_edits_that_leave_a_plan_moved_by_rounding_alone_equal_a_full_solve():
    # (found by fuzzing) after these edits the re-planned steps are a fresh
    # plan's to 2e-16 m; the foot roll that keeps the landing right foot in
    # reach at beat 8 came out 0.03 mm apart from a bisection that stopped
    # there, the leg 0.03° off
    rows = [("leg_right", 5, 0.0, 1.0), ("support_left", 15, 0.0, 1.0)]
    rows += [("leg_left", 14, 1.5, 1.0), ("support_right", 19, 1.5, 1.0)]
    rows += [("leg_right", 14, 3.5, 1.0), ("support_left", 11, 3.5, 1.0)]
    rows += [("leg_left", 13, 5.0, 0.5), ("support_right", 38, 5.0, 0.5)]
    rows += [("support_left", 13, 6.0, 1.0), ("leg_left", 11, 8.0, 1.0)]
    rows += [("support_right", 15, 8.0, 1.0)]
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in rows])
    session = LiveSession(score)

    def turn() -> Movement:
        return next(m for m in score.for_part("support_right") if m.start == 5.0)

    edits = [
        lambda: score.add(Movement("leg_left", 5, 6.0, 1.0)),
        lambda: score.change_duration(turn(), 1.0),
        lambda: score.remove(Movement("support_right", 19, 1.5, 1.0)),
        lambda: score.change_code(turn(), 15),
    ]
    for edit in edits:
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


REVIEWED = [
    # (found by review) a moved turn makes a flight, and what the feet bear
    # changes past the last pelvis key that did: the tail was moved, 17.6° off
    (
        90,
        [("support_left", 41, 0.25, 2.0), ("support_right", 16, 1.0, 0.25)]
        + [("support_right", 42, 1.75, 0.5), ("support_left", 32, 2.25, 2.0)],
        ("support_right", 1, 1.5),
    ),
    # a lower-leg gesture moved earlier changes the left leg's weight where the
    # right foot lifts off into a swing: that swing hangs from where the leg
    # was then, to its end (0.01° off over half a beat after the frames posed)
    (
        120,
        [("support_left", 16, 0.0, 0.25), ("support_left", 27, 0.25, 1.0)]
        + [("lower_leg_right", 3, 0.5, 0.5), ("leg_right", 1, 1.25, 0.25)]
        + [("support_right", 12, 1.25, 0.75), ("lower_leg_left", 17, 2.0, 0.25)]
        + [("support_left", 4, 2.0, 0.25), ("leg_right", 1, 2.25, 0.25)]
        + [("lower_leg_left", 10, 2.25, 1.0), ("support_right", 22, 2.25, 2.0)],
        ("lower_leg_left", 0, 1.75),
    ),
]


@pytest.mark.parametrize(("bpm", "rows", "moved"), REVIEWED)
def test_moves_found_by_review_equal_a_full_solve(bpm, rows, moved):
    score = Score(tempo_bpm=bpm, movements=[Movement(*m) for m in rows])
    session = LiveSession(score)
    part, index, to = moved
    score.move(score.for_part(part)[index], to)
    session.update()
    assert_same_motion(session.motion, score_to_motion(score))


def test_a_half_turn_changed_to_the_other_way_poses_the_turn_again():
    # (found by review's fuzzing) a half turn counter-clockwise made clockwise
    # ends facing the same way (the tail is the old one turned by a whole turn),
    # but the facing differs over the turn itself: its frames were kept, 180°
    # off
    rows = [("support_left", 32, 0.0, 2.0), ("support_right", 44, 0.25, 1.0)]
    rows += [("support_left", 44, 2.0, 1.0), ("support_right", 25, 2.5, 1.0)]
    rows += [("support_left", 34, 3.0, 1.5), ("support_left", 32, 4.5, 1.0)]
    score = Score(tempo_bpm=90, movements=[Movement(*m) for m in rows])
    session = LiveSession(score)
    score.change_code(score.for_part("support_left")[1], 34)
    session.update()
    assert_same_motion(session.motion, score_to_motion(score))


ADDED = [
    # (found by fuzzing) scores, and a movement added to each then taken away
    pytest.param(
        # the left leg's gesture at 5 lifted it from the floor over half a beat;
        # one added at 3.5 lifts it already, so the leg weighs all of it from 4
        # on: the frames of the later gesture's lift (5-5.5), past the keyframes
        # around the changed track, change too (24° off)
        [("support_left", 10, 0.0, 1.0), ("leg_left", 14, 1.5, 1.0)]
        + [("support_right", 12, 1.5, 1.0), ("leg_right", 2, 3.0, 1.0)]
        + [("support_left", 13, 3.0, 1.0), ("leg_left", 11, 5.0, 1.0)]
        + [("support_right", 15, 5.0, 1.0), ("support_left", 13, 6.5, 0.5)]
        + [("leg_left", 20, 7.0, 0.5), ("support_right", 12, 7.0, 0.5)],
        ("leg_left", 14, 3.5, 0.5),
        id="a leg lifted through another's lift",
    ),
    pytest.param(
        # the plan changes from beat 3.5 on; a foot's roll looks at the plan
        # around it (solve.roll_reach: 0.15 s) and the right foot, in the air
        # before 3.5, rolled toward the new plan: 0.01° off at 3.33-3.4
        [("support_left", 19, 0.0, 1.0), ("support_right", 38, 0.0, 1.0)]
        + [("leg_right", 20, 2.0, 1.0), ("support_left", 1, 2.0, 1.0)]
        + [("support_left", 1, 3.5, 1.0), ("support_right", 42, 3.5, 1.0)]
        + [("support_right", 38, 4.5, 1.0), ("support_left", 19, 6.0, 0.5)],
        ("support_left", 13, 5.0, 0.5),
        id="a foot rolling toward a changed plan",
    ),
    pytest.param(
        # refinement split the lower leg's move from beat 1 into thirds; a leg
        # gesture added at 1.25 is a new key inside that stretch, and a full
        # solve splits 1-1.25 into thirds instead: the old splits at 1.11 and
        # 1.22 were kept (outside the changed window), and the frames between
        # them were not posed again (the left thigh 1.9° off)
        [("support_left", 4, 0.0, 0.5), ("lower_leg_left", 2, 1.0, 1.0)]
        + [("support_right", 27, 1.0, 1.0), ("support_left", 27, 3.0, 1.0)]
        + [("support_right", 18, 3.0, 1.0), ("lower_leg_right", 20, 4.0, 0.5)]
        + [("support_left", 5, 4.0, 0.5)],
        ("leg_right", 20, 1.25, 1.0),
        id="a new key between refinement splits",
    ),
]


@pytest.mark.parametrize(("rows", "added"), ADDED)
def test_movements_added_and_taken_away_found_by_fuzzing_equal_a_full_solve(rows, added):
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in rows])
    session = LiveSession(score)
    for edit in (lambda: score.add(Movement(*added)), lambda: score.remove(Movement(*added))):
        edit()
        session.update()
        assert_same_motion(session.motion, score_to_motion(score))


ARMS = [
    ("support_left", 19, 0.0, 1.0),
    ("lower_arm_right", 2, 0.0, 1.5),
    ("upper_arm_right", 36, 0.5, 1.0),
    ("hand_left", 38, 0.5, 1.5),
    ("support_right", 1, 1.0, 2.0),
    ("lower_arm_left", 19, 1.0, 1.5),
    ("hand_right", 35, 1.0, 0.5),
    ("upper_arm_right", 24, 2.0, 0.5),
    ("hand_left", 36, 2.0, 0.5),
    ("lower_arm_left", 7, 2.5, 1.0),
    ("lower_arm_right", 10, 2.5, 0.5),
    ("lower_arm_right", 9, 3.0, 1.5),
    ("upper_arm_right", 19, 3.5, 1.5),
    ("hand_left", 15, 3.5, 0.5),
    ("lower_arm_left", 1, 4.5, 1.5),
    ("lower_arm_right", 46, 4.5, 0.5),
    ("lower_arm_right", 14, 5.5, 0.5),
    ("lower_arm_right", 34, 6.0, 1.5),
    ("hand_left", 45, 6.0, 1.0),
]


def test_arm_keys_a_half_turn_apart_slerp_as_in_a_full_solve():
    """Found by fuzzing the arms: after this removal the right upper arm's
    keys at beats 5.625 and 5.75 are a half turn apart. The session's keys and
    a full solve's were 1e-15 apart and slerped opposite ways, 144° apart at
    the frames between."""
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in ARMS])
    session = LiveSession(score)
    score.remove(Movement("upper_arm_right", 24, 2.0, 0.5))
    session.update()
    assert_same_motion(session.motion, score_to_motion(score))


@pytest.mark.parametrize(
    ("part", "code"),
    [("upper_arm_right", 8), ("upper_arm_right", 41), ("lower_arm_right", 42), ("body", 22)],
)
def test_a_new_code_of_the_same_kind_rebuilds_only_its_own_track(part, code):
    """A direction changed to a direction (a turn to a turn), at the same
    beats, leaves the tracks of the parts below as they were: they follow again
    where its symbol is, whatever its code. The session rebuilds only its own
    part's track, and still equals a full solve."""
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in ARMS])
    score.add(Movement("body", 2, 6.0, 1.0))
    session = LiveSession(score)
    old = [m for m in score.for_part(part) if is_turn(m.code) == is_turn(code)][0]
    before = {n: session._directions[n] for n in session._directions}
    score.change_code(old, code)
    session.update()
    assert_same_motion(session.motion, score_to_motion(score))
    rebuilt = {n for n in before if session._directions[n] is not before[n]}
    assert rebuilt == {part}


def test_an_upper_arm_window_widens_to_the_lower_arm_blends_reaching_into_it():
    """A lower arm blending between following and its own direction takes its
    hinge's turn near the one at the blend's all-own end (solve._hinge_refs),
    which the upper arm's direction there sets: an upper arm change over
    [a, b] re-solves the whole of every such blend reaching into [a, b]."""
    from daskel_app.engine.laban2skel.tracks import build_track
    from daskel_app.engine.session import _blends_over

    rows = [
        ("support_left", 1, 0.0, 8.0),
        ("lower_arm_right", 13, 1.0, 2.0),  # from following: a blend over [1, 3]
        ("upper_arm_right", 2, 4.0, 1.0),  # brings it back to following: [4, 5]
        ("lower_arm_right", 12, 6.0, 1.0),  # a blend over [6, 7]
    ]
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in rows])
    track, _ = build_track(score, "lower_arm_right")
    assert _blends_over(track, 2.5, 2.6, 2.5, 2.6) == (1.0, 3.0)
    assert _blends_over(track, 3.5, 3.9, 3.5, 3.9) == (3.5, 3.9)  # a hold: no blend
    assert _blends_over(track, 2.9, 6.2, 2.9, 6.2) == (1.0, 7.0)


def test_an_arm_held_opposite_its_rest_line_after_an_edited_way_there_equals_a_full_solve():
    """Found by review: the right arm's way to left middle (exactly opposite
    its rest line) changed with the code before it, and the direction it then
    held was that way's end, 1e-16 off the code's. An arm swung exactly
    opposite its rest line goes by rounding's choice, so a keyframe in the
    hold, outside the edit, was 60° off. Held directions are now the codes'."""
    rows = [
        ("support_left", 10, 0.0, 7.0),
        ("support_right", 10, 0.0, 7.0),
        ("upper_arm_right", 13, 0.5, 0.5),
        ("hand_right", 23, 0.75, 1.0),
        ("upper_arm_right", 17, 1.5, 0.25),
        ("lower_arm_right", 3, 3.0, 0.5),
    ]
    score = Score(tempo_bpm=120, movements=[Movement(*m) for m in rows])
    session = LiveSession(score)
    score.change_code(score.for_part("upper_arm_right")[0], 19)
    session.update()
    assert_same_motion(session.motion, score_to_motion(score))
