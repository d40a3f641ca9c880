"""Automatic keyframes against the Microsoft Labanotation Suite's two methods.

The Skel2Laban issue names the suite's keyframe methods as the peers to beat:
energy peaks from smoothed acceleration minus velocity ("total"), and valleys
of per-limb angular speed ("parallel"). Both are written here from that
description, as peers only (they are not the product's):

- total: the peaks of `keyframes.motion_energy` (the same energy and the same
  peak picking as DASKEL, without DASKEL's one-keyframe-a-beat rule);
- parallel: for each limb segment (upper arms, forearms, thighs, shins), the
  valleys of its angular speed (smoothed as DASKEL smooths the joints, with
  the same minimum spacing and a prominence of a quarter of its spread); the
  keyframes of all limbs together, those within the minimum spacing merged;
- DASKEL: `notate.keyframes_of` without a tempo (the energy's peaks, one a
  beat, and those where a foot has taken the weight since the keyframe before).

The motions are Laban2Skel's, so where each step ends is known: walks of 8
alternating forward steps at 60, 90 and 120 bpm, the two-step walk, the waltz
box and the cha-cha (whose steps are not all a beat long). A step end is found
when a keyframe lies within 2 frames of it (each keyframe counts once);
keyframes that match no step end are extra. The first and last frames are left
out. Run from the repository root:
    .venv/bin/python -m benchmarks.bench_keyframes
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from daskel_app.engine.laban2skel.solve import score_to_motion
from daskel_app.engine.skel2laban.body import read_signals
from daskel_app.engine.skel2laban.keyframes import (
    MIN_BEAT_SECONDS,
    PEAK_PROMINENCE,
    SMOOTH_SECONDS,
    motion_energy,
)
from daskel_app.engine.skel2laban.notate import keyframes_of
from daskel_app.notation.formats import load_score
from daskel_app.notation.score import Movement, Score

ROOT = Path(__file__).resolve().parents[1]
FPS = 30.0
TOLERANCE = 2  # frames
LIMBS = [
    ("LeftArm", "LeftForeArm"),
    ("LeftForeArm", "LeftHand"),
    ("RightArm", "RightForeArm"),
    ("RightForeArm", "RightHand"),
    ("LeftUpLeg", "LeftLeg"),
    ("LeftLeg", "LeftFoot"),
    ("RightUpLeg", "RightLeg"),
    ("RightLeg", "RightFoot"),
]


def walk(bpm: float, steps: int = 8) -> Score:
    sides = ("support_left", "support_right")
    return Score("walk", bpm, 4, [Movement(sides[k % 2], 11, float(k), 1.0) for k in range(steps)])


def step_ends(score: Score) -> np.ndarray:
    """Frames where the score's support symbols end."""
    ends = sorted({m.end for m in score if m.part.startswith("support_")})
    return np.array(ends) * score.seconds_per_beat * FPS


def daskel_keyframes(motion) -> np.ndarray:
    """DASKEL's automatic keyframes, as `motion_to_score` finds them."""
    sig = read_signals(motion)
    smooth = sig.smoothed(SMOOTH_SECONDS * sig.fps)
    frames, _, _ = keyframes_of(sig, smooth, None)
    return frames


def total_peaks(energy: np.ndarray, fps: float) -> np.ndarray:
    spread = float(energy.std()) or 1.0
    peaks, _ = find_peaks(
        energy,
        distance=max(int(round(MIN_BEAT_SECONDS * fps)), 1),
        prominence=PEAK_PROMINENCE * spread,
    )
    return peaks


def parallel_valleys(positions: np.ndarray, names: list[str], fps: float) -> np.ndarray:
    spacing = max(int(round(MIN_BEAT_SECONDS * fps)), 1)
    found: list[int] = []
    for a, b in LIMBS:
        line = positions[:, names.index(b)] - positions[:, names.index(a)]
        line = gaussian_filter1d(line, max(SMOOTH_SECONDS * fps, 0.5), axis=0, mode="nearest")
        unit = line / np.linalg.norm(line, axis=1, keepdims=True)
        cos = np.clip(np.sum(unit[1:] * unit[:-1], axis=1), -1.0, 1.0)
        speed = np.arccos(cos) * fps  # radians a second, between frames
        spread = float(speed.std()) or 1.0
        valleys, _ = find_peaks(-speed, distance=spacing, prominence=PEAK_PROMINENCE * spread)
        found.extend(valleys.tolist())
    merged: list[int] = []
    for k in sorted(found):
        if not merged or k - merged[-1] >= spacing:
            merged.append(k)
    return np.array(merged, dtype=int)


def score_of(keys: np.ndarray, ends: np.ndarray, n: int) -> tuple[int, int]:
    """(step ends found, extra keyframes)."""
    keys = keys[(keys > 0) & (keys < n - 1)]
    used = np.zeros(keys.size, bool)
    found = 0
    for e in ends:
        if keys.size == 0:
            break
        d = np.abs(keys - e)
        d[used] = np.inf
        i = int(np.argmin(d))
        if d[i] <= TOLERANCE:
            used[i] = True
            found += 1
    return found, int((~used).sum())


def main() -> None:
    cases = [(f"walk, 8 steps at {bpm} bpm", walk(bpm)) for bpm in (60, 90, 120)]
    for name in ("two-step-walk", "waltz-box", "cha-cha"):
        cases.append((name, load_score(ROOT / "scores" / f"{name}.daskel.json")))
    print(f"step ends found within ±{TOLERANCE} frames / extra keyframes (30 fps)")
    print(f"{'motion':28s}{'steps':>6s}{'DASKEL':>14s}{'suite total':>14s}{'suite parallel':>16s}")
    totals = np.zeros((3, 2), int)
    steps_all = 0
    for label, score in cases:
        motion = score_to_motion(score, fps=FPS)
        sig = read_signals(motion)
        energy = motion_energy(sig.joints, sig.fps)
        ends = step_ends(score)
        ends = ends[ends < motion.frame_count - 1]
        n = motion.frame_count
        results = [
            score_of(daskel_keyframes(motion), ends, n),
            score_of(total_peaks(energy, sig.fps), ends, n),
            score_of(parallel_valleys(motion.world_positions(), motion.joint_names, FPS), ends, n),
        ]
        totals += np.array(results)
        steps_all += ends.size
        print(f"{label:28s}{ends.size:6d}{_cells(results)}")
    print(f"{'all':28s}{steps_all:6d}{_cells(totals)}")
    print("precision (keyframes on a step end) / recall (step ends found):")
    names = ("DASKEL", "suite total", "suite parallel")
    for name, (found, extra) in zip(names, totals, strict=True):
        precision = found / max(found + extra, 1)
        recall = found / max(steps_all, 1)
        f1 = 2 * precision * recall / max(precision + recall, 1e-12)
        print(f"  {name:16s} {precision:6.1%} / {recall:6.1%}  (F1 {f1:.2f})")


def _cells(results) -> str:
    widths = (14, 14, 16)
    return "".join(f"{f'{f} / {x}':>{w}s}" for (f, x), w in zip(results, widths, strict=True))


if __name__ == "__main__":
    main()
