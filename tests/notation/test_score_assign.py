"""Score.assign: a score made equal to another, telling only what differs."""

from hypothesis import given, settings
from hypothesis import strategies as st

from daskel_app.notation.score import Movement, Score
from tests.notation.strategies import scores


def walk() -> Score:
    return Score(
        "walk",
        120,
        4,
        [
            Movement("support_left", 11, 0.0, 1.0),
            Movement("support_right", 11, 1.0, 1.0),
            Movement("support_left", 2, 2.0, 1.0),
            Movement("upper_arm_right", 20, 0.0, 2.0),
            Movement("upper_arm_right", 2, 2.0, 2.0),
            Movement("head", 1, 0.0, 1.0),
        ],
    )


def heard(score: Score) -> list:
    changes: list = []
    score.add_listener(changes.append)
    return changes


def test_assign_makes_the_scores_equal_header_and_all():
    target = Score("other", 90, 3, [Movement("body", 2, 1.0, 2.0)], {"head": 2})
    mirror = walk()
    mirror.assign(target)
    assert mirror == target
    assert (mirror.title, mirror.tempo_bpm, mirror.beats_per_measure) == ("other", 90, 3)
    assert mirror.starting_position == {"head": 2}
    assert mirror.movements == [Movement("body", 2, 1.0, 2.0)]


def test_the_scores_stay_independent_after_an_assign():
    target = walk()
    mirror = Score()
    mirror.assign(target)
    mirror.remove(Movement("head", 1, 0.0, 1.0))
    mirror.starting_position["body"] = 2
    assert len(target) == 6 and target.starting_position == {}
    assert len(mirror) == 5


def test_a_changed_symbol_is_one_change_naming_only_its_part():
    mirror, target = walk(), walk()
    changes = heard(mirror)
    old = Movement("upper_arm_right", 2, 2.0, 2.0)
    target.change_code(old, 8)
    mirror.assign(target)
    assert changes == [type(changes[0])(old, Movement("upper_arm_right", 8, 2.0, 2.0))]
    assert changes[0].parts == {"upper_arm_right"}


def test_an_insert_and_a_delete_name_only_themselves():
    mirror, target = walk(), walk()
    changes = heard(mirror)
    target.remove(Movement("support_right", 11, 1.0, 1.0))
    target.add(Movement("support_left", 15, 1.0, 1.0))  # between the two left steps
    mirror.assign(target)
    pairs = {(c.removed, c.added) for c in changes}
    assert pairs == {
        (Movement("support_right", 11, 1.0, 1.0), None),
        (None, Movement("support_left", 15, 1.0, 1.0)),
    }


def test_an_equal_score_tells_nothing():
    mirror = walk()
    changes = heard(mirror)
    mirror.assign(walk())
    mirror.assign(mirror)
    assert changes == []


def test_listeners_hear_after_the_whole_score_is_assigned():
    mirror, target = walk(), Score()
    seen = []
    mirror.add_listener(lambda change: seen.append(len(mirror)))
    mirror.assign(target)
    assert seen == [0] * 6  # every movement removed, each told with the score already empty


@settings(max_examples=60, deadline=None, derandomize=True)
@given(scores(), scores(), st.booleans())
def test_the_changes_turn_the_old_score_into_the_new(old, new, share):
    if share:  # the new score keeps most of the old one: prefix and suffix runs
        keep = old.copy()
        for m in new.movements[:3]:
            for clash in keep.conflicts(m):
                keep.remove(clash)
            keep.add(m)
        new = keep
    mirror = old.copy()
    changes = heard(mirror)
    mirror.assign(new)
    assert mirror == new
    # replaying the told changes on the old score gives the new one
    replay = old.copy()
    for c in changes:
        if c.removed is not None:
            replay.remove(c.removed)
    for c in changes:
        if c.added is not None:
            replay.add(c.added)
    assert replay.movements == new.movements
    # and nothing is told twice or for a movement both scores hold
    both = set(old.movements) & set(new.movements)
    told = [m for c in changes for m in (c.removed, c.added) if m is not None]
    assert len(told) == len(set(told)) and not (set(told) & both)
