"""Keyframes: the frames Skel2Laban notates at (DASKEL 4.4).

Two ways, as in DASKEL and the Microsoft Labanotation Suite:
- at a given tempo: one keyframe a beat, with the phase (where beat 0 falls)
  taken from the motion: the offset whose beats best explain the joint paths
  as straight moves from beat to beat (`beat_phase`);
- automatically: the peaks of an energy of the motion, the suite's "total"
  method: smoothed acceleration minus velocity, summed over the joints. A
  movement that arrives at its target (performing time) slows down and turns
  there, so its keyframe is where acceleration is high and speed low.

Times are in frames unless said; the energy is `(frames,)`, dimensionless.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

SMOOTH_SECONDS = 0.05  # Gaussian smoothing of the joint paths (σ)
MIN_BEAT_SECONDS = 0.3  # the shortest beat automatic keyframes allow
PEAK_PROMINENCE = 0.25  # of the energy's standard deviation
MAX_BEAT_SECONDS = 3.0  # the longest beat automatic keyframes look for
MIN_REPEAT = 0.3  # autocorrelation above which the energy has a beat
PHASE_WINDOW = 1  # frames either side of the paths' phase that the energy may move it
PHASE_HALF = 0.1  # frames from halfway between two within which the paths choose neither
ENERGY_EDGE = 2.0  # σ of the energy's smoothing (+ a frame) at the ends it does not weigh


def motion_energy(joints: np.ndarray, fps: float, speed_weight: float = 1.0) -> np.ndarray:
    """The energy `(frames,)` of joint paths `(frames, joints, 3)` metres: the summed
    acceleration norm minus `speed_weight` times the summed speed norm, each
    scaled by its mean (1: the suite's "total"; 0: the acceleration alone)."""
    n = joints.shape[0]
    if n < 3:
        return np.zeros(n)
    sigma = max(SMOOTH_SECONDS * fps, 0.5)
    smooth = gaussian_filter1d(joints, sigma, axis=0, mode="nearest")
    vel = np.gradient(smooth, axis=0) * fps
    acc = np.gradient(vel, axis=0) * fps
    speed = np.linalg.norm(vel, axis=2).sum(axis=1)
    accel = np.linalg.norm(acc, axis=2).sum(axis=1)
    speed = speed / max(float(speed.mean()), 1e-9)
    accel = accel / max(float(accel.mean()), 1e-9)
    return accel - speed_weight * speed


PathGroup = tuple[np.ndarray, np.ndarray | None]


def beat_frames(
    paths: np.ndarray | list[PathGroup],
    energy: np.ndarray,
    fps: float,
    bpm: float,
    lead: float = 0.5,
    unweighed: np.ndarray | None = None,
) -> np.ndarray:
    """Keyframes `(K,)` float frames at `bpm`: every beat from the motion's phase
    through the last frame; frame 0 is a keyframe too. A first beat less than
    `lead` frames after frame 0 falls on it instead (the motion starts on the
    beat: one written on a grid of steps of `2 * lead` frames would otherwise
    start a grid step after the start, or in the same place as frame 0).
    unweighed: `(frames,)` bool, frames whose energy does not place a beat
    (a jump's landing: its impact peaks where the feet are first down, a
    frame after its beat).

    The phase is found in two steps: the paths (see `phase_residuals`) give it to
    about a frame in a way that noise does not shake (`beat_phase`); the energy
    `(frames,)` then places it on the frame, within PHASE_WINDOW of that, where
    the motion turns most sharply."""
    n = energy.shape[0]
    period = 60.0 / bpm * fps
    if n < 2:
        return np.zeros(1)
    found = beat_phase(paths, period)
    coarse = round(found)
    frames = np.arange(n, dtype=float)
    # the energy's smoothing and differences reach past the motion's ends: a
    # beat within that of the first or last frame reads their padding, not
    # the motion (it pulled walks that start on frame 0 a frame late)
    edge = ENERGY_EDGE * max(SMOOTH_SECONDS * fps, 0.5) + 1.0
    best, best_score = coarse % period, -np.inf
    scores = []
    for shift in range(-PHASE_WINDOW, PHASE_WINDOW + 1):
        phase = (coarse + shift) % period
        beats = np.arange(phase, n - 1 + 1e-9, period)
        inner = beats[(beats >= edge) & (beats <= n - 1 - edge)]
        inner = inner if inner.size else beats
        if unweighed is not None:
            inner = inner[~unweighed[np.round(inner).astype(int)]]
        if not inner.size:
            # a candidate with no beat to weigh: the paths' phase stands
            best = coarse % period
            break
        score = float(np.interp(inner, frames, energy).mean())
        scores.append(score)
        if score > best_score + 1e-9:
            best, best_score = phase, score
    else:
        if max(scores) - min(scores) <= 1e-9:
            # the same energy at every candidate (no joint moves: a part turning
            # about its own line): the paths' frame stands, or where they put
            # the phase about halfway between two frames, the earlier of them
            halfway = abs(found % 1.0 - 0.5) <= PHASE_HALF
            best = (math.floor(found) if halfway else coarse) % period
    keys = np.arange(best, n - 1 + 1e-9, period)
    if best >= max(lead, 0.5):
        keys = np.concatenate([[0.0], keys])
    else:
        keys[0] = 0.0
    return keys


def split_beats(keys: np.ndarray, landings: dict[str, np.ndarray]) -> np.ndarray:
    """The keyframes `keys` `(K,)` (float frames, a beat apart) with a keyframe
    added half-way through every beat in whose first half one foot took the
    weight and in whose second half the other foot did: two steps in one beat
    (the cha-cha's "cha-cha"), each of its own. `landings`: per foot, the frames
    where it took the weight."""
    keys = np.asarray(keys, dtype=float)
    if keys.size < 2:
        return keys
    lo, hi = keys[:-1], keys[1:]
    mid = (lo + hi) / 2

    def landed(frames: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether `frames` has one in (a, b], per beat (by bisection: K beats)."""
        f = np.sort(np.asarray(frames, dtype=float))
        return np.searchsorted(f, b, side="right") > np.searchsorted(f, a, side="right")

    sides = list(landings)
    split = np.zeros(lo.size, dtype=bool)
    for first in sides:
        for second in sides:
            if first != second:
                split |= landed(landings[first], lo, mid) & landed(landings[second], mid, hi)
    return np.sort(np.concatenate([keys, mid[split]]))


def beat_phase(paths: np.ndarray | list[PathGroup], period: float) -> float:
    """The frame, in `[0, period)`, where beat 0 falls: the phase whose beats
    best explain the paths as straight moves from beat to beat
    (`phase_residuals`), refined between frames to the vertex of the parabola
    through the best and its neighbours."""
    phases, residuals = phase_residuals(paths, period)
    return _vertex(phases, residuals, period)


def _vertex(phases: np.ndarray, residuals: np.ndarray, period: float) -> float:
    best = int(np.argmin(residuals))
    if phases.size < 3:
        return float(phases[best])
    # the phases go round: the last frame of a beat is next to the first
    before, here, after = residuals[[best - 1, best, (best + 1) % phases.size]]
    curve = before - 2.0 * here + after
    shift = 0.5 * (before - after) / curve if curve > 0 else 0.0
    return float((phases[best] + np.clip(shift, -0.5, 0.5)) % period)


def phase_residuals(
    paths: np.ndarray | list[PathGroup], period: float
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate phases `(P,)` (one per frame of a beat) and the least squares
    residual `(P,)` of a piecewise-linear fit of the paths with breaks on the
    beats of each. Movements end on their beat (performing time), so the paths
    turn there. Noise on the paths adds about the same residual to every phase,
    so the choice stands up to it, where the peaks of an energy of
    accelerations do not (accelerations amplify noise).

    paths: `(frames, ...)` (any coordinates), or groups of paths
    `(frames, D)` each with the weight `(frames,)` of every frame in the fit
    (None: all 1), as for a leg that counts only while it gestures."""
    groups = [(paths, None)] if isinstance(paths, np.ndarray) else list(paths)
    n = groups[0][0].shape[0]
    phases = np.arange(max(int(np.ceil(period)), 1), dtype=float)
    phases = phases[phases < period - 1e-9]
    sums = []
    for values, weight in groups:
        w = np.ones(n) if weight is None else np.asarray(weight, dtype=float)
        if not w.any():
            continue
        flat = values.reshape(n, -1)
        flat = flat - np.average(flat, axis=0, weights=w)
        sums.append(_Sums(flat, w))
    residuals = np.zeros(phases.size)
    for c, phase in enumerate(phases):  # one candidate per frame of one beat: a short loop
        knots = np.arange(phase, n - 1, period)
        if knots.size == 0 or knots[0] > 0.5:
            knots = np.concatenate([[0.0], knots])
        if n - 1 - knots[-1] > 0.5:
            knots = np.concatenate([knots, [n - 1.0]])
        else:
            knots[-1] = n - 1.0
        residuals[c] = sum(s.total - s.explained(s.knots_of(knots)) for s in sums)
    return phases, residuals


class _Sums:
    """Prefix sums of paths `(frames, D)`, weighted per frame `(frames,)`, and of
    the frame times them, so that a piecewise-linear fit costs a sum per piece
    instead of one per frame."""

    def __init__(self, flat: np.ndarray, weight: np.ndarray) -> None:
        n = flat.shape[0]
        self.n = n
        self.t = np.arange(n, dtype=float)
        wf = weight[:, None] * flat
        self.total = float(np.sum(wf * flat))
        self.y = np.zeros((n + 1, flat.shape[1]))
        np.cumsum(wf, axis=0, out=self.y[1:])
        self.ty = np.zeros_like(self.y)
        np.cumsum(self.t[:, None] * wf, axis=0, out=self.ty[1:])
        self.w = np.concatenate([[0.0], np.cumsum(weight)])
        self.c = np.concatenate([[0.0], np.cumsum(weight * self.t)])
        self.cc = np.concatenate([[0.0], np.cumsum(weight * self.t * self.t)])
        # the gaps in the weighted frames: (last weighted frame before, first after)
        on = np.flatnonzero(weight > 0)
        jump = np.flatnonzero(np.diff(on) > 1)
        self.gaps = np.stack([on[jump], on[jump + 1]], axis=1).astype(float)

    def knots_of(self, knots: np.ndarray) -> np.ndarray:
        """The breaks of this group's fit for the beats `knots`: none inside a
        gap of its weighted frames, and one at each end of every gap. A break in
        a gap would let the fit bend where nothing is weighed, for free: the
        phases whose beats fall in the gaps would explain more for nothing. With
        breaks at the gap ends every run of weighted frames is fitted on its
        own, alike for every phase."""
        if not self.gaps.size:
            return knots
        lo, hi = self.gaps[:, 0], self.gaps[:, 1]
        inside = np.any((knots[:, None] > lo) & (knots[:, None] < hi), axis=1)
        return np.unique(np.concatenate([knots[~inside], lo, hi]))

    def explained(self, knots: np.ndarray) -> float:
        """How much of the weighted `sum(flat**2)` the weighted least-squares
        piecewise-linear fit with breaks at `knots` (increasing float frames from
        0 to the last) explains: `rhs · coef` of its normal equations, tridiagonal
        for the hat basis. A frame at `knots[k] <= t < knots[k + 1]` weighs `u` on
        knot k + 1 and `1 - u` on knot k, `u = (t - knots[k]) / (knots[k + 1] - knots[k])`."""
        m = knots.size
        bounds = np.searchsorted(self.t, knots[:-1], side="left")
        bounds = np.append(bounds, self.n)
        lo, hi = bounds[:-1], bounds[1:]
        start, length = knots[:-1], np.diff(knots)
        y = self.y[hi] - self.y[lo]  # per piece: weighted sum of the paths
        ty = self.ty[hi] - self.ty[lo]  # and of frame × path
        count = self.w[hi] - self.w[lo]
        t1 = self.c[hi] - self.c[lo]
        t2 = self.cc[hi] - self.cc[lo]
        wy = (ty - start[:, None] * y) / length[:, None]
        w1 = (t1 - start * count) / length
        w2 = (t2 - 2.0 * start * t1 + start * start * count) / (length * length)
        rhs = np.zeros((m, y.shape[1]))
        rhs[:-1] += y - wy
        rhs[1:] += wy
        bands = np.zeros((3, m))
        bands[1, :-1] += count - 2.0 * w1 + w2
        bands[1, 1:] += w2
        bands[1] += 1e-12
        bands[0, 1:] = w1 - w2
        bands[2, :-1] = w1 - w2
        coef = solve_banded((1, 1), bands, rhs)
        return float(np.sum(rhs * coef))


def beat_period(energy: np.ndarray, fps: float) -> float | None:
    """The motion's beat in frames: the lag, between MIN_BEAT_SECONDS and
    MAX_BEAT_SECONDS, where the energy best repeats itself (autocorrelation);
    None where nothing repeats."""
    n = energy.shape[0]
    lo = max(int(round(MIN_BEAT_SECONDS * fps)), 1)
    hi = min(int(round(MAX_BEAT_SECONDS * fps)), n // 2)
    if hi <= lo:
        return None
    x = energy - energy.mean()
    spectrum = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    if ac[0] <= 0:
        return None
    ac = ac / ac[0]
    lag = lo + int(np.argmax(ac[lo:hi]))
    return float(lag) if ac[lag] > MIN_REPEAT else None


def auto_keyframes(
    energy: np.ndarray, fps: float, landings: np.ndarray | None = None
) -> np.ndarray:
    """Keyframes `(K,)` int at the energy's peaks, with the first and last frames.

    Where the energy repeats with a beat (`beat_period`), only the strongest peak
    within 70% of a beat is kept, so a step whose lift and landing both peak
    still gives one keyframe; but a peak so left out comes back where a foot
    took the weight since the keyframe before it (`landings`, frames): that is
    a step of its own (the cha-cha's half-beat steps), not a lift."""
    n = energy.shape[0]
    if n < 3:
        return np.arange(n)
    spread = float(energy.std()) or 1.0
    peaks, _ = find_peaks(
        energy,
        distance=max(int(round(MIN_BEAT_SECONDS * fps)), 1),
        prominence=PEAK_PROMINENCE * spread,
    )
    period = beat_period(energy, fps)
    if period is not None and peaks.size:
        keep: list[int] = []
        for p in peaks[np.argsort(-energy[peaks], kind="stable")]:  # K peaks, not frames
            if all(abs(int(p) - q) >= 0.7 * period for q in keep):
                keep.append(int(p))
        if landings is not None and len(landings):
            landed = np.sort(np.asarray(landings, dtype=int))
            for p in sorted(set(peaks.tolist()) - set(keep)):
                before = max((q for q in keep if q < p), default=0)
                after = min((q for q in keep if q > p), default=n)
                between = np.any((landed > before) & (landed <= p))
                # a landing since the keyframe before, and another before the next
                if between and np.any((landed > p) & (landed <= after)):
                    keep.append(int(p))
        peaks = np.array(sorted(keep), dtype=int)
    # drop a peak too close to the first or last frame to be a beat of its own
    gap = MIN_BEAT_SECONDS * fps / 2
    inner = peaks[(peaks > gap) & (peaks < n - 1 - gap)]
    return np.concatenate([[0], inner, [n - 1]]).astype(int)
