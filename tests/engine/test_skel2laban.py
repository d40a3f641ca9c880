"""Skel2Laban acceptance: round trips through Laban2Skel, the suite's Kinect
captures, automatic beats. docs/skel2laban.md states the method and the figures."""

import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app import api
from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.skel2laban import motion_to_score
from daskel_app.engine.skel2laban.body import read_signals
from daskel_app.engine.skel2laban.keyframes import auto_keyframes, motion_energy
from daskel_app.engine.skel2laban.notate import part_frame
from daskel_app.engine.skel2laban.quantize import quantize_direction
from daskel_app.errors import DaskelError
from daskel_app.notation.formats import load_score
from daskel_app.notation.formats.suite_json import ARM_KEYS, DIRECTION_NAMES, LEVEL_NAMES
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import direction_code
from daskel_app.skeleton.kinect import read_kinect_csv

ROOT = Path(__file__).parents[2]
UNIT_PARTS = sorted(p.name[5 : -len(".daskel.json")] for p in (ROOT / "scores").glob("unit-*"))
SUITE = Path("/work/shared/data/labanotation-suite")
KINECT = sorted((SUITE / "kinect").glob("*.csv"))
NOISE_DEG = 3.0


@cache
def unit_motion(name: str):
    score = load_score(ROOT / "scores" / f"unit-{name}.daskel.json")
    return score, score_to_motion(score, fps=30)


def equivalent(name: str, code: int) -> int:
    """What the notation writes for a code: place middle is place low for a limb
    and place high for the body and head (DESIGN.md)."""
    if code == 10 and not name.startswith("support_"):
        return 1 if name in ("body", "head") else 19
    return code


def round_trip(name: str, motion=None) -> list[tuple[float, int, int | None]]:
    """(beat, expected code, notated code) for every symbol of a unit case."""
    score, exported = unit_motion(name)
    notated = motion_to_score(exported if motion is None else motion, bpm=60)
    cells = []
    for m in score.for_part(name):
        got = notated.at(name, m.start + 0.5)
        if got is None and name in ("body", "head") and m.start == 0 and m.code == 1:
            got_code = 1  # place high from upright: the same pose, written as a hold
        else:
            got_code = None if got is None else got.code
        cells.append((m.start, equivalent(name, m.code), got_code))
    return cells


@pytest.mark.parametrize("name", UNIT_PARTS)
def test_unit_case_codes_come_back(name):
    cells = round_trip(name)
    wrong = [c for c in cells if c[1] != c[2]]
    assert wrong == []


def test_round_trip_gives_back_every_code_of_every_unit_case():
    # 14 parts × 43 codes, exported by Laban2Skel and notated back at the same bpm
    cells = [c for name in UNIT_PARTS for c in round_trip(name)]
    assert len(cells) == 14 * 43
    assert sum(want == got for _, want, got in cells) == len(cells)


@pytest.mark.parametrize(
    ("name", "upper"),
    [
        ("lower_leg_left", "leg_left"),
        ("lower_leg_right", "leg_right"),
        ("lower_arm_left", "upper_arm_left"),
        ("lower_arm_right", "upper_arm_right"),
    ],
)
def test_a_lower_parts_unit_case_writes_no_turn_of_the_part_above(name, upper):
    # the score turns neither the thigh nor the upper arm: what Laban2Skel
    # turns them by for the hinge (up to half a turn and past it, for codes
    # the knee or elbow cannot reach from a hanging upper segment) is no turn
    # (the thighs wrote a whole turn there and back three times each)
    _, exported = unit_motion(name)
    notated = motion_to_score(exported, bpm=60)
    assert [m for m in notated.for_part(upper) if m.code > 27] == []


def noisy(motion, degrees: float, seed: int = 0):
    """The motion with every joint rotation turned by a random rotation whose angle
    has an RMS of `degrees` (Gaussian rotation vector, σ = degrees/√3 per axis)."""
    rng = np.random.default_rng(seed)
    f, j = motion.rotations.shape[:2]
    sigma = np.radians(degrees) / np.sqrt(3.0)
    noise = Rotation.from_rotvec(rng.normal(0.0, sigma, (f * j, 3)))
    rotated = Rotation.from_quat(motion.rotations.reshape(-1, 4)) * noise
    out = api.Motion(
        motion.skeleton, rotated.as_quat().reshape(f, j, 4), motion.root_positions, motion.fps
    )
    return out


NOISE_SEEDS = range(5)


def noise_rate() -> float:
    """The share of codes that come back from noisy exports, pooled over
    NOISE_SEEDS draws of the noise (one draw can be lucky or unlucky)."""
    total = right = 0
    for seed in NOISE_SEEDS:
        for name in UNIT_PARTS:
            _, exported = unit_motion(name)
            clean = round_trip(name)
            for (_, want, got_clean), (_, _, got) in zip(
                clean, round_trip(name, noisy(exported, NOISE_DEG, seed)), strict=True
            ):
                if want == got_clean:  # the cells the clean round trip recovers
                    total += 1
                    right += got == want
    return right / total


def test_codes_come_back_under_rotation_noise_at_98_percent():
    assert noise_rate() >= 0.98


def suite_agreement(csv: Path, frame: str) -> tuple[int, int]:
    """Arm cells (upper and lower arm, both sides) at the suite's keyframes that agree."""
    motion = read_kinect_csv(csv)
    sig = read_signals(motion)
    if frame == "facing":
        sig.torso = None
    right = total = 0
    for method in ("naive", "parallel", "total"):
        ref = json.loads((SUITE / "reference" / f"{csv.stem}.{method}.json").read_text())
        keys = list(ref[csv.stem].values())
        ms = np.array([float(k["start time"][0]) for k in keys])
        frames = np.clip(np.round((ms - 1) / 33).astype(int), 0, motion.frame_count - 1)
        for key, name in ARM_KEYS.items():
            got = quantize_direction(part_frame(sig, sig.lines[name][frames], frames))
            for k, code in zip(keys, got, strict=True):
                d, lv = k[key]
                want = direction_code(DIRECTION_NAMES[d], LEVEL_NAMES[lv])
                want = equivalent(name, want)
                total += 1
                right += int(code) == want
    return right, total


@pytest.mark.skipif(not KINECT, reason="the suite's captures are not on this machine")
@pytest.mark.parametrize("csv", KINECT, ids=lambda p: p.stem)
def test_kinect_arm_codes_agree_with_the_suite_in_its_torso_frame(csv):
    right, total = suite_agreement(csv, "torso")
    assert right / total >= 0.90


@pytest.mark.skipif(not KINECT, reason="the suite's captures are not on this machine")
def test_kinect_arms_read_in_the_facing_frame_disagree_mostly_near_vertical():
    # DESIGN.md's frame (up and down global) reads relaxed hanging forearms as place
    # low where the suite's torso frame, tilted about 8° forward, reads forward low
    right, total = suite_agreement(KINECT[0], "facing")
    assert 0.3 < right / total < 0.9


def walk(bpm: float, steps: int = 8) -> Score:
    sides = ("support_left", "support_right")
    return Score("walk", bpm, 4, [Movement(sides[k % 2], 11, float(k), 1.0) for k in range(steps)])


@pytest.mark.parametrize("bpm", [60, 90, 120])
def test_automatic_beats_find_one_beat_per_step(bpm):
    motion = score_to_motion(walk(bpm), fps=30)
    sig = read_signals(motion)
    keys = auto_keyframes(motion_energy(sig.joints, sig.fps), sig.fps)[1:-1]
    steps = np.array([k * 60.0 / bpm * 30 for k in range(1, 9)])
    assert keys.size == steps.size
    assert np.max(np.abs(keys - steps)) <= 2


def test_walk_notated_without_tempo_steps_forward_on_alternate_feet():
    score = motion_to_score(score_to_motion(walk(90), fps=30))
    supports = [m for m in score if m.part.startswith("support_")]
    assert [m.code for m in supports][:8] == [11] * 8
    assert [m.part for m in supports][:4] == ["support_left", "support_right"] * 2
    assert score.tempo_bpm == pytest.approx(90, rel=0.1)


def test_still_motion_writes_no_gestures():
    still = score_to_motion(Score("still", 60, 4, []), fps=30)
    score = motion_to_score(still, bpm=60)
    assert [m for m in score if not m.part.startswith("support_")] == []


def test_api_facade_notates_a_kinect_capture():
    assert KINECT, "the shared Kinect captures are missing"
    score = api.motion_to_score(api.load_motion(KINECT[0]), bpm=60)
    assert isinstance(score, Score) and len(score) > 0


def test_bad_tempo_is_refused():
    _, motion = unit_motion("head")
    with pytest.raises(DaskelError):
        motion_to_score(motion, bpm=0)


def test_a_tempo_outside_what_a_score_may_hold_is_refused_clearly():
    _, motion = unit_motion("head")
    for bpm in (0.5, 5000.0, float("nan")):
        with pytest.raises(DaskelError, match="bpm"):
            motion_to_score(motion, bpm=bpm)


def test_the_cha_cha_notated_without_a_tempo_keeps_its_half_beat_steps():
    # one keyframe a beat merged the chasses' half-beat steps into one (60 bpm,
    # 4 of its 10 steps): a left-out peak where a foot has taken the weight since
    # the keyframe before is a step of its own
    score = load_score(ROOT / "scores" / "cha-cha.daskel.json")
    notated = motion_to_score(score_to_motion(score, fps=30))
    assert abs(notated.tempo_bpm - score.tempo_bpm) <= 0.05 * score.tempo_bpm
    supports = [m for m in notated if m.part.startswith("support_")]
    assert len(supports) >= 8
