"""Skel2Laban on ordinary sequences of steps: scores of supports on alternating
feet, exported by Laban2Skel at 30 fps and notated back at the same tempo.

The unit cases (test_skel2laban.py) step one foot at a time from a closed stance;
these step the feet in turn, so a step starts with the other foot far away on
the floor. `python -m tests.engine.test_skel2laban_sequences` prints the rate per
category (docs/skel2laban.md has the figures and what is still lost)."""

from __future__ import annotations

import numpy as np
import pytest

from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.engine.skel2laban.body import Foot
from daskel_app.engine.skel2laban.supports import PLIE_SHORTENING, leg_shortening
from daskel_app.notation.score import Movement, Score

SIDES = ("support_right", "support_left")
# directions by index (DESIGN.md): a step of the right foot with a part to the
# left, or of the left foot with a part to the right, crosses the other foot
CROSSING = {"support_right": {7, 8, 9}, "support_left": {3, 4, 5}}
LEVELS = {"high": 0, "middle": 1, "low": 2}


def steps(codes: list[int]) -> Score:
    """Supports on alternating feet, the right first, one a beat at 60 bpm."""
    return Score(
        "steps", 60, 4, [Movement(SIDES[k % 2], c, float(k), 1.0) for k, c in enumerate(codes)]
    )


def read_back(codes: list[int]) -> list[int | None]:
    """The codes notated in the middle of each step's beat."""
    score = steps(codes)
    notated = motion_to_score(score_to_motion(score, fps=30), bpm=60)
    out = []
    for m in score.movements:
        got = notated.at(m.part, m.start + 0.5)
        out.append(None if got is None else got.code)
    return out


def code(direction: int, level: int) -> int:
    return 9 * level + direction


def uncrossed_pairs(level: int) -> list[list[int]]:
    """Every two-step sequence (right foot, then left) at one level in which
    neither step crosses the other foot: 6 × 6 directions, place included."""
    right = [d for d in range(1, 10) if d not in CROSSING["support_right"]]
    left = [d for d in range(1, 10) if d not in CROSSING["support_left"]]
    return [[code(a, level), code(b, level)] for a in right for b in left]


def test_every_uncrossed_two_step_sequence_at_middle_level_comes_back_exactly():
    # forward, back, side and diagonal steps, and place: 36 sequences. A step
    # away from a foot left far off on the floor bends the supporting knee past
    # 35° (what once read as low); the level is read against what the stance needs
    wrong = {}
    for codes in uncrossed_pairs(LEVELS["middle"]):
        got = read_back(codes)
        if got != codes:
            wrong[tuple(codes)] = got
    assert wrong == {}


FIGURES = {
    # a waltz box: forward, side, close, back, side, close
    "box step": [11, 17, 10, 15, 13, 10],
    # to the right: side, cross behind, side, cross in front, side, cross behind
    "grapevine": [13, 14, 13, 12, 13, 14],
    "walk forward then back": [11, 11, 11, 11, 15, 15, 15, 15],
    "walk forward then back on the balls of the feet": [2, 2, 2, 2, 6, 6],
    "walk forward then back in plié": [20, 20, 20, 20, 24, 24, 24, 24],
    "side steps there and back": [13, 17, 13, 17],
}


@pytest.mark.parametrize("name", FIGURES)
def test_figures_come_back_exactly(name):
    assert read_back(FIGURES[name]) == FIGURES[name]


def leg(bend_degrees: float, hip_height: float = 0.9) -> Foot:
    """One frame of a leg of two 0.45 m segments, the knee bent by `bend_degrees`
    in the sagittal plane, the ankle straight below the hip."""
    half = np.radians(bend_degrees) / 2.0
    reach = 0.9 * np.cos(half)
    hip = np.array([[0.0, hip_height, 0.0]])
    ankle = hip - [0.0, reach, 0.0]
    knee = hip + [0.0, -reach / 2.0, 0.45 * np.sin(half)]
    return Foot(ankle, ankle + [0.0, -0.05, 0.13], hip, knee)


def test_a_straight_leg_is_not_shortened():
    assert leg_shortening(leg(0.0)) == pytest.approx([0.0], abs=1e-12)


def test_shortening_of_a_bent_leg_is_one_less_the_cosine_of_half_the_bend():
    # hip to ankle = 2 · 0.45 · cos(bend / 2): a 60° bend shortens the leg by 13.4%
    assert leg_shortening(leg(60.0)) == pytest.approx([1.0 - np.cos(np.radians(30.0))])


def test_raising_the_hip_straightens_the_leg_and_no_further():
    bent = leg(60.0)
    drop = 0.9 - 0.9 * np.cos(np.radians(30.0))  # metres the hip is below a straight leg
    assert leg_shortening(bent, drop / 2.0) == pytest.approx([drop / 2.0 / 0.9])
    assert leg_shortening(bent, 2.0 * drop) == pytest.approx([0.0])


def test_a_knee_bent_30_degrees_is_no_plie_and_one_bent_60_degrees_is():
    # 1 - cos 15° = 3.4%, under half the plié's shortening; 1 - cos 30° = 13.4%
    assert leg_shortening(leg(30.0))[0] < 0.5 * PLIE_SHORTENING
    assert leg_shortening(leg(60.0))[0] > PLIE_SHORTENING


def rates() -> dict[str, tuple[int, int]]:
    """Steps that come back, per category (for the docs; slow: ~1,000 exports)."""
    out: dict[str, tuple[int, int]] = {}

    def count(name: str, sequences: list[list[int]]) -> None:
        right = total = 0
        for codes in sequences:
            got = read_back(codes)
            right += sum(a == b for a, b in zip(codes, got, strict=True))
            total += len(codes)
        out[name] = (right, total)

    for a, la in LEVELS.items():
        for b, lb in LEVELS.items():
            pairs = [[code(d, la), code(e, lb)] for d in range(1, 10) for e in range(1, 10)]
            count(f"two steps, {a} then {b}", pairs)
    for name, level in LEVELS.items():
        count(f"two uncrossed steps, {name}", uncrossed_pairs(level))
        twice = [[code(d, level), code(e, level)] * 2 for d in range(1, 10) for e in range(1, 10)]
        count(f"two steps twice, {name}", twice)
    for name, codes in FIGURES.items():
        count(name, [codes])
    return out


if __name__ == "__main__":
    for name, (right, total) in rates().items():
        print(f"{name}: {right}/{total} = {100.0 * right / total:.1f} %")
