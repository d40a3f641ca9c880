"""Skel2Laban on ordinary sequences of steps: scores of supports on alternating
feet, exported by Laban2Skel at 30 fps and notated back at the same tempo.

The unit cases (test_skel2laban.py) step one foot at a time from a closed stance;
these step the feet in turn, so a step starts with the other foot far away on
the floor. `python -m tests.engine.test_skel2laban_sequences` prints the rate per
category (docs/skel2laban.md has the figures and what is still lost)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.engine.skel2laban.body import Foot
from daskel_app.engine.skel2laban.keyframes import phase_residuals
from daskel_app.engine.skel2laban.supports import (
    PLIE_SHORTENING,
    FeetState,
    _on_tip,
    leg_shortening,
    swing_frames,
)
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


def wrong_ones(sequences: list[list[int]]) -> dict[tuple[int, ...], list[int | None]]:
    out = {}
    for codes in sequences:
        got = read_back(codes)
        if got != codes:
            out[tuple(codes)] = got
    return out


@pytest.mark.parametrize("level", LEVELS)
def test_every_uncrossed_two_step_sequence_at_one_level_comes_back_exactly(level):
    # forward, back, side and diagonal steps, and place: 36 sequences. A step
    # away from a foot left far off on the floor bends the supporting knee past
    # 35° (what once read as low); the level is read against what the stance needs
    assert wrong_ones(uncrossed_pairs(LEVELS[level])) == {}


# none lost: a middle step crossing behind after a high step ([5, 14]) read
# low while the standing legs kept 1 % of their length (its pelvis dipped 4 cm
# below standing, the leg shortened by the 5 % of a low step); with 0.5 % (the
# foot roll's REACH) it comes back middle (docs/skel2laban.md, "Sequences of steps")
BETWEEN_MIDDLE_AND_HIGH_LOST = {("middle", "high"): {}, ("high", "middle"): {}}


@pytest.mark.parametrize(("first", "second"), list(BETWEEN_MIDDLE_AND_HIGH_LOST))
def test_every_two_step_sequence_between_middle_and_high_comes_back_exactly(first, second):
    # all 81 direction pairs, crossing ones included. The released foot rolls
    # onto its ball from the other foot's landing (0.6 of the step) to the
    # beat; with that leg in the phase fit, or with a beat free to fall in a
    # swing, the beats fell up to 10 frames early, inside the weight transfer,
    # and a middle step read there came back low (middle then high: 77.8 %)
    a, b = LEVELS[first], LEVELS[second]
    pairs = [[code(d, a), code(e, b)] for d in range(1, 10) for e in range(1, 10)]
    assert wrong_ones(pairs) == BETWEEN_MIDDLE_AND_HIGH_LOST[first, second]


MENDED = {
    # the beats 9-10 frames early, in the weight transfer: middle read low
    "middle forward, then high in place": [11, 1],
    "middle right-forward, then high to the right": [12, 4],
    # a foot crossed in front keeps its clearance while the other crosses in turn
    # (before: right-forward, the second foot's clearance counted as travel)
    "side step crossing in front, then back to the right": [17, 13],
    "the same twice": [17, 13, 17, 13],
    "the issue's example: side steps, then two crossing back": [13, 13, 13, 13, 17, 17],
    "high left crossing, then high right, landing level with the crossed foot": [8, 4],
    # a free foot rolled onto its ball to follow the hip does not hold it down:
    # the plié under it is low (before: middle)
    "low crossing behind, then middle": [25, 10],
    "low crossing behind twice": [25, 25],
    "low in place, then low crossing behind": [19, 23],
    # one that holds the hip down from the tip of its ball does (an earlier
    # Laban2Skel dipped the pelvis 8-13 cm just before the beat on these)
    "middle back crossing behind, twice": [16, 16],
    "middle back, then middle forward": [15, 11],
    # the beats early on low steps in place: read as middle before
    "low in place twice": [19, 19],
}


@pytest.mark.parametrize("name", MENDED)
def test_sequences_once_misread_come_back_exactly(name):
    assert read_back(MENDED[name]) == MENDED[name]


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


def test_a_beat_inside_a_gap_of_a_weighted_path_buys_no_fit():
    # two straight runs, frames 0-10 and 30-40, that do not meet inside the gap
    # (11-29, weighed 0): whichever frame the beat falls on, each run is fitted
    # on its own and exactly. A continuous fit with the beat as its only break
    # in the gap fits both only where the lines meet (frame 33.3): every other
    # beat in the gap would be charged for nothing it sees
    t = np.arange(41.0)
    path = np.where(t <= 10, t, 100.0 - 2.0 * t)[:, None]
    weight = ((t <= 10) | (t >= 30)).astype(float)
    phases, residuals = phase_residuals([(path, weight)], 40.0)
    assert phases.tolist() == list(range(40))
    centred = path[:, 0] - np.average(path[:, 0], weights=weight)
    assert np.all(residuals < 1e-9 * np.sum(weight * centred**2))


def foot_at(angle_from_vertical: float) -> Foot:
    """One frame of a foot on its ball at the origin, its ankle 0.138 m away at
    `angle_from_vertical` degrees from straight above the ball."""
    a = np.radians(angle_from_vertical)
    toe = np.zeros((1, 3))
    ankle = toe + [0.0, 0.138 * np.cos(a), -0.138 * np.sin(a)]
    return Foot(ankle, toe, ankle + [0.0, 0.8, 0.0], ankle + [0.0, 0.4, 0.0])


def test_a_foot_is_on_the_tip_of_its_ball_within_half_a_cell_of_upright():
    assert _on_tip(foot_at(0.0))[0] and _on_tip(foot_at(20.0))[0]
    assert not _on_tip(foot_at(25.0))[0]
    # a flat foot: ankle 7 cm up, ball 2.5 cm up, 13.8 cm apart (71° from upright)
    assert not _on_tip(foot_at(np.degrees(np.arccos(0.045 / 0.138))))[0]


def test_a_leg_is_out_of_the_phase_fit_while_its_foot_is_down_without_the_weight():
    # the left foot bears the weight (0-3), is left without it (4-5), swings
    # 0.3 m forward (6-8), lands (9) and takes the weight (10-11); the right foot
    # lifts (2-3) and comes down where it rose, the pelvis still: a gesture
    n = 12
    frames = np.arange(n)
    left_on = (frames < 6) | (frames > 8)
    right_on = (frames < 2) | (frames > 3)
    left_toe = np.zeros((n, 3))
    left_toe[frames > 8, 2] = 0.3
    contact = {"left": left_on, "right": right_on}
    weight = {"left": (frames < 4) | (frames > 9), "right": right_on}
    still = np.zeros((n, 3))
    feet = FeetState(
        contact, contact, weight, {s: np.ones(n, int) for s in contact}, still, still, {}
    )
    toes = {"left": left_toe, "right": still + [-0.2, 0.0, 0.0]}
    sig = SimpleNamespace(frame_count=n, feet={s: SimpleNamespace(toe=toes[s]) for s in toes})
    masks = swing_frames(sig, feet)
    assert np.flatnonzero(masks["left"]).tolist() == [4, 5, 6, 7, 8, 9]
    assert not masks["right"].any()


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
