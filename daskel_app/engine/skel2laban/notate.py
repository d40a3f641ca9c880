"""Skel2Laban: a motion capture becomes a Score (DASKEL 4.4).

1. `read_signals` (body.py): every part's line, the facing, the twists and the
   feet, per frame.
2. Keyframes (keyframes.py): one a beat at a given tempo, or the peaks of the
   motion's energy.
3. At each keyframe every part's line is quantised into the 27 directions in
   the body-facing frame (quantize.py); twists and the facing's change are
   counted in 45° steps, frame by frame, so whole turns are seen.
4. Articulated-joint selection: distal parts (lower arm, hand, lower leg) write
   a symbol only where they move independently of the whole limb: where they
   bend away from the segment above (by half a 45° cell or more) or come back
   to it while that segment stays, and, where the segment above writes
   nothing, only where the joints' motion vectors say the distal part moved
   on its own (articulated.py: the 45° rule, its threshold clustered per
   capture); a distal part the whole limb carried across a cell boundary is
   not written. A new symbol above a bent distal part restates it (Laban2Skel
   resets it to follow). A segment carried along by its distal part (an elbow
   or wrist at its limit) is not written: the lower part's symbol brings it
   there.
5. Supports (supports.py): steps, levels, pivots and flights from foot contact.
6. A movement runs from one keyframe to the next; a part whose state does not
   change writes nothing (a hold), and a part that keeps moving within the same
   cell lengthens its last movement. A keyframe a gesture part passes through
   mid-movement (off its cell's centre, its velocity unchanged: `_passing`)
   holds its interval pending for the symbol the movement arrives at, so a
   movement longer than a beat is one symbol from its start. A support holds
   by lengthening its last symbol (a gap in the support columns is a jump).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from daskel_app.engine.skel2laban.articulated import (
    LIMB_PARTS,
    TWIST_LIMBS,
    independent_motion,
    twist_dragged,
)
from daskel_app.engine.skel2laban.body import HINGE_BEND, LIMBS, SIDES, BodySignals, read_signals
from daskel_app.engine.skel2laban.keyframes import (
    PHASE_WINDOW,
    SMOOTH_SECONDS,
    auto_keyframes,
    beat_frames,
    motion_energy,
    split_beats,
)
from daskel_app.engine.skel2laban.quantize import (
    body_frame,
    quantize_direction,
    turn_codes,
    turn_steps_of,
)
from daskel_app.engine.skel2laban.supports import (
    PLACE_RADIUS,
    TRAVEL,
    FeetState,
    flights,
    jump_give,
    read_feet,
    swing_frames,
)
from daskel_app.errors import DaskelError
from daskel_app.notation.parts import part
from daskel_app.notation.score import MAX_TEMPO_BPM, MIN_TEMPO_BPM, Movement, Score
from daskel_app.notation.symbols import (
    Direction,
    direction_code,
    is_turn,
    split_direction,
    turn_degrees,
)
from daskel_app.skeleton.motion import Motion, PositionMotion

FOLLOW = 0  # the state of a distal part that continues the segment above it
INDEPENDENT_BEND = math.radians(22.5)  # half a cell: a distal part bends on its own
ELBOW_LIMIT = math.radians(150.0)  # an elbow or knee bends no further
WRIST_LIMIT = math.radians(80.0)
DRAG_MARGIN = math.radians(20.0)  # a joint this near its limit may have been pulled there
MOVED = math.radians(10.0)  # travel within a cell that lengthens the last movement
CENTRE = math.radians(5.0)  # a part this near its cell's centre may have arrived there
PASS_SECONDS = 0.1  # the velocity at a keyframe is read over this time either side
PASS_SPEED = math.radians(5.0)  # radians a second: slower is a pause
PASS_CHANGE = 0.25  # a velocity that changes less than this share of itself continues
BEAT_GRID = 8  # beats are written to 1/8 beat
SETTLE_SECONDS = 0.1  # a landing settles, a takeoff leaves the floor, in this time

# the distal parts, what they follow, and the bend limit that drags that part along
DISTAL = {
    "lower_arm_left": ("upper_arm_left", ELBOW_LIMIT),
    "lower_arm_right": ("upper_arm_right", ELBOW_LIMIT),
    "hand_left": ("lower_arm_left", WRIST_LIMIT),
    "hand_right": ("lower_arm_right", WRIST_LIMIT),
    "lower_leg_left": ("leg_left", ELBOW_LIMIT),
    "lower_leg_right": ("leg_right", ELBOW_LIMIT),
}
PROXIMAL = ("body", "head", "upper_arm_left", "upper_arm_right", "leg_left", "leg_right")
TWIST_PARTS = PROXIMAL + tuple(DISTAL)
# a twist turning at about the same speed over neighbouring keyframe intervals
# (each at least TWIST_RUN, the slower at least TWIST_RUN_RATIO of the faster,
# the same way) is one turn over all of them: a turn written over two beats
# passes half its angle at the beat between
TWIST_RUN = math.radians(5.0)
TWIST_RUN_RATIO = 0.5
STRAIGHT_BEND = math.radians(3.0)  # a limb bent less is straight (its hinge's turn: none)
BENDING = math.radians(
    1.0
)  # the least change of bend from keyframe to keyframe of a bend beginning
ANTIPODE = math.radians(150.0)  # a twist about the rest line is unreliable beyond this


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-12)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray | float:
    """Angles, radians, between unit vectors `a` and `b` (`(..., 3)`; for two
    single vectors a float, in plain arithmetic: the keyframe loop asks for
    thousands of them)."""
    if a.ndim == 1 and b.ndim == 1:
        return math.acos(min(1.0, max(-1.0, float(a @ b))))
    return np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0))


class _Writer:
    """Collects movements per part; lengthens a part's last one on request."""

    def __init__(self, beats: np.ndarray):
        self.beats = beats
        self.moves: dict[str, list[list]] = {}
        self.twist_runs: list[tuple[str, int, int]] = []  # (part, first, last keyframe)

    def write(self, name: str, code: int, i: int, start: float | None = None) -> None:
        a = self.beats[i - 1] if start is None else start
        self.moves.setdefault(name, []).append([code, a, self.beats[i]])

    def extend(self, name: str, i: int, start: float | None = None) -> bool:
        """Lengthen `name`'s movement that ends at keyframe i − 1 (at beat `start`
        where given) to keyframe i, unless another of its movements lies in
        between."""
        ms = self.moves.get(name, [])
        a, b = self.beats[i - 1] if start is None else start, self.beats[i]
        if any(m[2] > a + 1e-9 and m[1] < b - 1e-9 for m in ms):
            return False
        for m in ms:
            if abs(m[2] - a) < 1e-9:
                m[2] = b
                return True
        return False

    def turn(self, name: str, steps: int, i: int, start: float) -> None:
        codes = turn_codes(steps)
        a, b = start, self.beats[i]
        width = (b - a) / len(codes)
        for k, c in enumerate(codes):
            self.moves.setdefault(name, []).append([c, a + k * width, a + (k + 1) * width])

    def movements(self) -> list[Movement]:
        out = []
        for name, ms in self.moves.items():
            for code, a, b in ms:
                if b - a > 1e-9:
                    out.append(Movement(name, int(code), float(a), float(b - a)))
        return out


def _snap(beats: np.ndarray) -> np.ndarray:
    """Beats on the 1/BEAT_GRID grid, strictly increasing."""
    out = np.round(np.asarray(beats, dtype=float) * BEAT_GRID) / BEAT_GRID
    for k in range(1, out.size):  # K keyframes, not frames
        out[k] = max(out[k], out[k - 1] + 1.0 / BEAT_GRID)
    return out - out[0]


def keyframes_of(
    sig: BodySignals, smooth: BodySignals, bpm: float | None, feet: FeetState | None = None
) -> tuple[np.ndarray, np.ndarray, float]:
    """Keyframes `(K,)` int frames, their beats `(K,)` and the tempo in bpm.

    At a tempo the phase is read from the smoothed signals `smooth`; without
    one, the energy's peaks are found on the raw ones (it smooths them itself).
    feet: `read_feet` of `smooth` (read here when None)."""
    n = sig.frame_count
    if bpm is not None:
        period = 60.0 / bpm * sig.fps
        # where the motion turns: its acceleration alone (the speed term puts
        # a move's stop on the beat a frame late, where the speed has died)
        energy = motion_energy(sig.joints, sig.fps, speed_weight=0.0)
        if feet is None:
            feet = read_feet(smooth, smooth.rest_heights)
        # a first beat within half a grid step of the start falls on frame 0
        lead = period / (2 * BEAT_GRID)
        # a landing's impact is no turn of a move onto its beat
        impact = np.zeros(n, dtype=bool)
        for _, land in flights(feet):
            impact[max(land - 2 * PHASE_WINDOW, 0) : land + 2 * PHASE_WINDOW + 1] = True
        paths = _phase_paths(smooth, feet)
        keys = beat_frames(paths, energy, sig.fps, bpm, lead, impact)
        # two steps in a beat, each its own keyframe
        keys = split_beats(keys, _landings(feet, smooth))
        frames = np.clip(np.round(keys).astype(int), 0, n - 1)
        beats = _snap(keys / period)
        keep = np.concatenate([[True], np.diff(frames) > 0])
        return frames[keep], beats[keep], float(bpm)
    if feet is None:
        feet = read_feet(smooth, smooth.rest_heights)
    landings = np.concatenate(list(_landings(feet).values()))
    frames = auto_keyframes(motion_energy(sig.joints, sig.fps), sig.fps, landings)
    if frames.size > 2:
        period = float(np.median(np.diff(frames)))
    else:
        period = max(float(frames[-1] - frames[0]), 1.0)
    tempo = float(np.clip(60.0 * sig.fps / period, 10.0, 400.0))
    period = 60.0 * sig.fps / tempo
    return frames, _snap(frames / period), tempo


STEP_TRAVEL = 0.05  # metres along the floor: a foot that moved this far took a step


def _landings(feet: FeetState, sig: BodySignals | None = None) -> dict[str, np.ndarray]:
    """Per foot, the frames `(L,)` where it took the weight; with the signals
    `sig`, only steps: where since it last let the weight go it left the floor or
    its ankle moved STEP_TRAVEL along it, or it is a rock step (`_rocks`): not
    a flicker of the weight reading on a foot that stays where it is."""
    out = {}
    for s in SIDES:
        w = feet.weight[s].astype(np.int8)
        up = np.flatnonzero(np.diff(w) > 0) + 1
        if sig is not None and up.size:
            down = np.flatnonzero(np.diff(w) < 0) + 1
            last = np.searchsorted(down, up) - 1  # the release before each landing
            since = np.where(last >= 0, down[np.maximum(last, 0)], 0)
            off = np.concatenate([[0], np.cumsum(~feet.near[s])])  # frames off the floor
            ankle = sig.feet[s].ankle
            moved = np.hypot(*(ankle[up] - ankle[since])[:, [0, 2]].T)
            stepped = (off[up] > off[since]) | (moved >= STEP_TRAVEL)
            up = up[stepped | _rocks(feet, s, up, down, _settle(sig))]
        out[s] = up
    return out


def _rocks(feet: FeetState, s: str, up: np.ndarray, down: np.ndarray, hold: int) -> np.ndarray:
    """`(L,)` bool per landing frame `up` of foot `s` (`down`: the frames it lets
    the weight go): a rock step, the weight moved onto a foot that stays where
    it is (a quick step back onto the foot left behind). The body's centre, as
    it would be over that foot alone, is STEP_TRAVEL or more from where it was
    the frame before; within `hold` frames the other foot lets the weight go
    entirely, and stays free for `hold` frames before this one lets it go
    again; and meanwhile the pelvis travels TRAVEL or more over the floor,
    toward the landed foot. A weight reading that flickers between feet in the
    stance they stand in moves no centre (each foot's estimate of it is the
    same), and one that flickers on a standing foot while the pelvis stays (as
    rotation noise makes it) moves no body."""
    o = "right" if s == "left" else "left"
    n = feet.centre.shape[0]
    free = ~feet.weight[o]
    out = np.zeros(up.size, dtype=bool)
    for k, u in enumerate(up):  # landings, not frames
        later = down[down > u]
        end = int(later[0]) if later.size else n
        if u < 1 or end - u < hold:
            continue
        jump = np.linalg.norm((feet.alone[s][u] - feet.centre[u - 1])[[0, 2]])
        lets_go = np.flatnonzero(free[u : u + hold + 1])
        if jump < STEP_TRAVEL or not lets_go.size:
            continue
        r = u + int(lets_go[0])  # where the other foot lets go
        if r + hold > end or not free[r : r + hold].all():
            continue
        q = r + hold - 1
        g = feet.ground
        travel = np.linalg.norm((g[q] - g[u - 1])[[0, 2]])
        nearer = np.linalg.norm((feet.alone[s][q] - g[q])[[0, 2]]) < np.linalg.norm(
            (feet.alone[s][u] - g[u - 1])[[0, 2]]
        )
        out[k] = bool(travel >= TRAVEL and nearer)
    return out


def _phase_paths(sig: BodySignals, feet: FeetState) -> list:
    """What the beats' phase is read from: groups of paths `(frames, P)` with the
    weight `(frames,)` of each frame (None: all). Every part's direction (unit
    vectors: a part turns through as much of these whatever its length), its
    twist (radians: a turn about its own line changes no direction), the feet
    and the pelvis, in metres (they travel about a metre a second); a leg's
    directions and its foot not while that foot swings into a step or stands
    without the weight (`swing_frames`): the swing runs from the foot's lift to
    its landing, and a released foot rolls off the floor from the other foot's
    landing, not from a beat, while the weight, which the supporting legs
    follow, arrives on its beat. In a flight (`flights`) and the legs' give
    around it (`jump_give`) neither the legs nor the pelvis's height (then a
    group of its own) count."""
    legs = {s: ("leg_" + s, "lower_leg_" + s) for s in SIDES}
    leg_parts = {p for pair in legs.values() for p in pair}
    # in a flight the pelvis and the feet fly an arc that turns at its apex,
    # between the beats (a takeoff and a landing are on them): not a move
    # from beat to beat, so the pelvis's height and the legs are left out there
    grounded = np.ones(sig.frame_count, dtype=bool)
    for t, land in flights(feet):
        grounded[t:land] = False
    # and so does the legs' give into a takeoff and out of a landing (the
    # flight's speed taken up and given back, from and to its ends)
    grounded &= jump_give(feet.near, sig.fps)[0] <= 0.0
    flying = not grounded.all()
    units = [_unit(v) for p, v in sig.lines.items() if p not in leg_parts]
    columns = [np.concatenate([*units, sig.pelvis[:, [0, 2] if flying else [0, 1, 2]]], axis=1)]
    columns += [np.nan_to_num(t)[:, None] for t in sig.twists.values()]
    groups = [(np.concatenate(columns, axis=1), None)]
    if flying:
        groups.append((sig.pelvis[:, 1:2], grounded))
    swinging = swing_frames(sig, feet)
    for s in SIDES:
        f = sig.feet[s]
        leg = [_unit(sig.lines[p]) for p in legs[s] if p in sig.lines]
        groups.append((np.concatenate([*leg, f.ankle, f.toe], axis=1), ~swinging[s] & grounded))
    return groups


def motion_to_score(
    motion: Motion | PositionMotion,
    bpm: float | None = None,
    title: str = "Notated motion",
    *,
    frame: str = "facing",
    progress: Callable[[float], None] | None = None,
) -> Score:
    """Skel2Laban: the Score of a motion, at `bpm` (beats from its phase), or with
    beats found from the motion's energy when `bpm` is None.

    frame: "facing" (DESIGN.md: forward/back/left/right in the body-facing frame,
    up/down global) or "torso" (the Microsoft suite's frame of the shoulders and
    the mid spine, for comparing with its output; Kinect captures only).
    progress: called as `progress(fraction)`, 0–1 of the work done, between the
    steps and about every 64 keyframes within them, last with 1.0; whatever it
    raises stops the notation (a cancelled job's check)."""
    report = progress if progress is not None else _no_progress
    if frame not in ("facing", "torso"):
        raise DaskelError(f"unknown frame {frame!r} (facing, torso)")
    if bpm is not None and not (math.isfinite(bpm) and MIN_TEMPO_BPM <= bpm <= MAX_TEMPO_BPM):
        raise DaskelError(f"tempo {bpm!r} must be {MIN_TEMPO_BPM:g}–{MAX_TEMPO_BPM:g} bpm")
    if motion.frame_count < 2:
        raise DaskelError("a motion of fewer than two frames has nothing to notate")
    report(0.0)
    sig = read_signals(motion)
    report(0.5)
    if frame == "torso" and sig.torso is None:
        raise DaskelError("the torso frame needs a Kinect v2 capture (SpineMid, shoulders)")
    if frame == "facing":
        sig.torso = None
    smooth = sig.smoothed(SMOOTH_SECONDS * sig.fps)
    feet = read_feet(smooth, smooth.rest_heights)
    frames, beats, tempo = keyframes_of(sig, smooth, bpm, feet)
    if frames.size < 2:
        raise DaskelError("the motion is too short for one beat")
    if not MIN_TEMPO_BPM <= tempo <= MAX_TEMPO_BPM:
        raise DaskelError(
            f"the beats found are {60.0 / tempo:.3g} s apart, {tempo:.3g} bpm: outside "
            f"{MIN_TEMPO_BPM:g}–{MAX_TEMPO_BPM:g} bpm; give the tempo (--bpm)"
        )
    report(0.6)
    writer = _Writer(beats)
    start = _notate_gestures(sig, frames, writer, lambda f: report(0.6 + 0.3 * f))
    support_start = _notate_supports(smooth, frames, writer, feet, 60.0 * sig.fps / tempo)
    report(0.95)
    start.update(support_start)
    score = Score(title, tempo, 4, starting_position=start)
    for m in writer.movements():
        score.add(m)
    report(1.0)
    return score


def _no_progress(fraction: float) -> None:
    pass


def part_frame(sig: BodySignals, vectors: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """World vectors `(K, 3)` at keyframes `frames` in the frame the directions are
    read in: body-facing (the default), or the suite's torso frame where asked."""
    if sig.torso is not None:
        return np.einsum("kij,kj->ki", sig.torso[frames], vectors)
    return body_frame(vectors, sig.facing[frames])


def _interval_travel(units: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """The largest angle `(K,)` radians a unit line `(F, 3)` goes from where it was
    at keyframe i − 1 during each interval (entry 0 unused)."""
    n = units.shape[0]
    seg = np.clip(np.searchsorted(frames, np.arange(n), side="left"), 1, frames.size - 1)
    ref = units[frames[seg - 1]]
    ang = _angle(units, ref)
    out = np.zeros(frames.size)
    inside = (np.arange(n) > frames[0]) & (np.arange(n) <= frames[-1])
    np.maximum.at(out, seg[inside], ang[inside])
    return out


def _passing(units: np.ndarray, frames: np.ndarray, fps: float) -> np.ndarray:
    """`(K,)` bool: at each keyframe the unit line `(F, 3)` moves on without a pause
    and without a change of velocity (over PASS_SECONDS either side, within
    PASS_CHANGE of its speed): it passes through, in the middle of one movement
    (Laban2Skel moves a part at a constant angular velocity from a symbol's
    start to its end, and a new symbol changes it)."""
    h = max(int(round(PASS_SECONDS * fps)), 1)
    n = units.shape[0]
    before = units[frames] - units[np.clip(frames - h, 0, n - 1)]
    after = units[np.clip(frames + h, 0, n - 1)] - units[frames]
    vb = np.linalg.norm(before, axis=1)
    va = np.linalg.norm(after, axis=1)
    change = np.linalg.norm(after - before, axis=1)
    slow = PASS_SPEED * h / fps
    out = (np.minimum(vb, va) > slow) & (change < PASS_CHANGE * np.maximum(vb, va))
    out[0] = out[-1] = False
    return out


def _off_centre(p: str, local: np.ndarray, codes: np.ndarray) -> np.ndarray:
    """`(K,)` bool: the part's line `local` `(K, 3)` is more than CENTRE from the
    centre of the cell it is in (a symbol's end arrives at a cell's centre)."""
    spec = part(p)
    centres = np.array([spec.target_vector(int(c)) for c in codes])
    return np.asarray(_angle(local, _unit(centres))) > CENTRE


def _notate_gestures(
    sig: BodySignals,
    frames: np.ndarray,
    w: _Writer,
    progress: Callable[[float], None] = _no_progress,
) -> dict[str, int]:
    units = {p: _unit(v) for p, v in sig.lines.items()}
    local = {p: part_frame(sig, units[p][frames], frames) for p in units}
    codes = {p: quantize_direction(local[p]) for p in units}
    travel = {p: _interval_travel(units[p], frames) for p in units}
    free = _free_legs(sig, frames)
    limbs = {p for pair in LIMB_PARTS.items() for p in (pair[0], pair[1][0])}
    own, _ = independent_motion(
        {p: part_frame(sig, sig.lines[p][frames], frames) for p in limbs}, free
    )
    k = frames.size
    starting: dict[str, int] = {}
    state: dict[str, int] = {}
    for p in PROXIMAL:
        c0 = int(codes[p][0])
        state[p] = c0
        neutral = 1 if part(p).neutral[1] > 0 else 19
        if c0 != neutral and not p.startswith("leg_"):
            starting[p] = c0
    for p, (above, _) in DISTAL.items():
        bend0 = _angle(local[p][0], local[above][0])
        if bend0 >= INDEPENDENT_BEND and not p.startswith("lower_leg_"):
            state[p] = int(codes[p][0])
            starting[p] = state[p]
        else:
            state[p] = FOLLOW
    twisted = _notate_twists(sig, frames, w)
    # keyframes a gesture part passes through in the middle of a movement: the
    # intervals up to them are held pending and belong to the symbol the
    # movement arrives at
    passing = {}
    for p in PROXIMAL + tuple(DISTAL):
        mid = _passing(units[p], frames, sig.fps) & _off_centre(p, local[p], codes[p])
        for j in twisted.get(p, {}):
            mid[j - 1 : j + 1] = False
        passing[p] = mid
    pending: dict[str, float] = {}  # part → the beat its pending motion began
    for i in range(1, k):
        if i % 64 == 0:
            progress(i / k)
        wrote: dict[str, bool] = {}
        pulled: dict[str, bool] = {}
        for p in PROXIMAL:
            c = int(codes[p][i])
            # no symbol here: a leg lifting into a gesture (its foot leaves the
            # floor mid-movement), or a head the torso carries (in that cell from
            # now on, or still moving on within half a cell of the torso's line)
            lifting = p.startswith("leg_") and not free[p.rsplit("_", 1)[1]][i]
            if lifting or (p == "head" and _carried_head(i, local)):
                if passing[p][i]:
                    pending.setdefault(p, w.beats[i - 1])
                else:
                    pending.pop(p, None)
                    state[p] = c
                wrote[p] = False
                continue
            dragged = _dragged(p, i, local, part(p).target_vector(state[p]))
            pulled[p] = dragged
            moving = not dragged and (c != state[p] or travel[p][i] > MOVED)
            if not dragged and passing[p][i]:
                pending.setdefault(p, w.beats[i - 1])
                wrote[p] = False
                continue
            start = pending.pop(p, None)
            if c != state[p] and not dragged:
                _direction(w, p, c, i, twisted, start)
                state[p] = c
                wrote[p] = True
            else:
                if moving:
                    w.extend(p, i, start)
                elif start is not None:
                    w.extend(p, i - 1, start)
                wrote[p] = False
        for p in ("lower_arm_left", "lower_arm_right", "lower_leg_left", "lower_leg_right"):
            _distal(
                p, i, codes, local, state, wrote, w, twisted, free, own, pulled, passing, pending
            )
        for p in ("hand_left", "hand_right"):
            _distal(
                p, i, codes, local, state, wrote, w, twisted, free, own, pulled, passing, pending
            )
    for p, start in pending.items():  # moving on at the last keyframe
        w.extend(p, k - 1, start)
    _join_twist_runs(w)
    return starting


def _carried_head(i: int, local: dict) -> bool:
    """Whether the head at keyframe i only goes where the torso carries it
    (Laban2Skel's unwritten head follows the chest: README, Gestures): over the
    interval it continues the body's line, within INDEPENDENT_BEND, at both
    ends, or it turned with the body's line (the shortest turn that takes the
    line at i − 1 to the line at i takes the head within INDEPENDENT_BEND of
    where it is at i)."""
    head, body = local["head"], local["body"]
    if all(_angle(head[j], body[j]) < INDEPENDENT_BEND for j in (i - 1, i)):
        return True
    a, b = body[i - 1] / np.linalg.norm(body[i - 1]), body[i] / np.linalg.norm(body[i])
    axis = np.cross(a, b)
    sin = float(np.linalg.norm(axis))
    if sin < 1e-9:  # the body did not turn (or turned half a turn): the head moved itself
        return False
    turn = Rotation.from_rotvec(axis / sin * math.atan2(sin, float(a @ b)))
    return _angle(turn.apply(head[i - 1]), head[i]) < INDEPENDENT_BEND


def _effective(p: str, i: int, codes: dict, state: dict) -> int:
    """The code part `p` shows at keyframe i under its state (following or its own)."""
    if p in DISTAL and state[p] == FOLLOW:
        return _effective(DISTAL[p][0], i, codes, state)
    return int(codes[p][i]) if p not in DISTAL else state[p]


def _dragged(p: str, i: int, local: dict, prev: np.ndarray | None) -> bool:
    """True where `p` moved only because a distal part pulled it (articulated-joint
    selection, distal first): a part below it that bends on its own points further
    from `p`'s last written direction `prev` than the joints between them can bend,
    and those joints are at their limit (within DRAG_MARGIN): a pull leaves `p`
    as near its old direction as the joints allow, so a part that went further
    on its own (an arm raised forward under a forearm pointing up) was not
    dragged. An upper arm or thigh is dragged, too, where its lower part bends on
    its own and points where the hinge cannot bend it from `prev` within the
    upper segment's twist limit, and the upper segment is where that limb
    geometry moves it (articulated.twist_dragged)."""
    if prev is None:
        return False
    if p in TWIST_LIMBS:
        lower = local[TWIST_LIMBS[p][0]][i]
        bent = _angle(lower, local[p][i]) >= INDEPENDENT_BEND
        if bent and twist_dragged(p, prev, local[p][i], lower):
            return True
    reach = 0.0
    below = p
    while True:
        nxt = next((d for d, (above, _) in DISTAL.items() if above == below), None)
        if nxt is None:
            return False
        reach += DISTAL[nxt][1]
        independent = _angle(local[nxt][i], local[below][i]) >= INDEPENDENT_BEND
        beyond = _angle(local[nxt][i], prev) > reach + math.radians(2.0)
        if independent and beyond and _angle(local[nxt][i], local[p][i]) >= reach - DRAG_MARGIN:
            return True
        below = nxt


def _distal(
    p: str,
    i: int,
    codes: dict,
    local: dict,
    state: dict,
    wrote: dict,
    w: _Writer,
    twisted: dict,
    free: dict,
    own: dict,
    pulled: dict,
    passing: dict,
    pending: dict,
) -> None:
    """Articulated-joint selection for distal part `p` at keyframe i (step 4).
    passing/pending: as in `_notate_gestures`; a distal part that moves on at a
    keyframe while the segments above it write nothing holds its interval
    pending, for the symbol it arrives at (or the one it moves on within)."""
    above, _limit = DISTAL[p]
    if p.startswith("lower_leg_") and not free[p.rsplit("_", 1)[1]][i]:
        wrote[p] = False
        if passing[p][i]:  # lifting into a gesture: the foot leaves the floor mid-movement
            pending.setdefault(p, w.beats[i - 1])
            return
        state[p] = FOLLOW
        pending.pop(p, None)
        return
    c = int(codes[p][i])
    bend = _angle(local[p][i], local[above][i])
    prev = part(p).target_vector(_effective(p, i - 1, codes, state))
    if _dragged(p, i, local, prev) and not wrote.get(above, False):
        pulled[p] = True
        wrote[p] = False
        pending.pop(p, None)
        return
    reset = wrote.get(above, False) or (above in DISTAL and wrote.get(DISTAL[above][0], False))
    if p.startswith("hand_"):
        reset = reset or wrote.get(DISTAL[above][0], False)
    wrote[p] = False
    if not reset and passing[p][i] and above not in pending:
        pending.setdefault(p, w.beats[i - 1])
        return
    start = pending.pop(p, None)
    stayed = int(codes[above][i]) == int(codes[above][i - 1]) and not pulled.get(above, False)
    if not reset and stayed and not own[p][i] and start is None:
        # carried by the whole limb: no symbol; it is in that cell from now on
        if state[p] != FOLLOW:
            state[p] = c
        return
    if bend < INDEPENDENT_BEND:
        if reset or state[p] == FOLLOW:
            state[p] = FOLLOW
            return
        if state[p] == c:
            if start is not None:
                w.extend(p, i, start)
            return
        _direction(w, p, c, i, twisted, start)
        state[p] = c
        wrote[p] = True
        return
    if not reset and state[p] == c:
        if start is not None:
            w.extend(p, i, start)
        return
    _direction(w, p, c, i, twisted, start)
    state[p] = c
    wrote[p] = True


def _direction(
    w: _Writer, p: str, code: int, i: int, twisted: dict, start: float | None = None
) -> None:
    """A direction symbol for interval i (from beat `start` where given: a movement
    begun in earlier intervals); where the part also twists in it, the
    direction takes the first half and the twist (already written) the second."""
    if i in twisted.get(p, set()):
        a, b = w.beats[i - 1], w.beats[i]
        mid = 0.5 * (a + b)
        w.moves[p] = [m for m in w.moves.get(p, []) if not (m[1] >= a - 1e-9 and m[2] <= b + 1e-9)]
        w.moves[p].append([code, a, mid])
        w.turn(p, twisted[p][i], i, mid)
        return
    w.write(p, code, i, start)


def _twist_signal(sig: BodySignals, p: str) -> np.ndarray | None:
    """Unwrapped twist `(frames,)` radians of a part, + clockwise seen from its end;
    held where its line is near the opposite of its rest line (undefined there)."""
    if p not in sig.twists:
        return None
    tw = sig.twists[p].copy()
    return tw


def _notate_twists(sig: BodySignals, frames: np.ndarray, w: _Writer) -> dict[str, dict[int, int]]:
    """Twist symbols of every part that has them; returns part → {interval: steps}."""
    out: dict[str, dict[int, int]] = {}
    for p in TWIST_PARTS:
        tw = _twist_signal(sig, p)
        if tw is None:
            continue
        total = tw[frames] - tw[frames[0]]
        if p in sig.hinge_twists:
            bend = _limb_bend(sig, p, frames)
            total = _with_hinge(total, sig.hinge_twists[p][frames], bend > HINGE_BEND)
            total = _through_straight(total, bend, frames)
        steps = turn_steps_of(total)
        written = 0
        for i in range(1, frames.size):
            d = int(steps[i]) - written
            if d:
                w.turn(p, d, i, w.beats[i - 1])
                out.setdefault(p, {})[i] = d
                written += d
        w.twist_runs += [(p, a, b) for a, b in _runs(np.diff(total)) if steps[b] != steps[a]]
    return out


def _with_hinge(twist: np.ndarray, hinge: np.ndarray, bent: np.ndarray) -> np.ndarray:
    """An upper segment's twist `(K,)` since the first keyframe (unwrapped) less
    the turn its hinge asks for, `hinge` `(K,)` radians in (−π, π] (0 where the
    limb is not bent, `bent` `(K,)`), at the keyframes. The hinge's turn is
    unwrapped along each run of bent keyframes; where a bend begins or ends it
    is taken the way round (whole turns added) that leaves the twist nearest
    the keyframe before. Laban2Skel turns a thigh round with the hinge as a
    lower leg's codes go round a hanging thigh (past a whole turn), and
    straightens it at 0 or a whole turn: whole turns were written there and
    back, on thighs and upper arms the score never turned."""
    out = hinge.astype(float).copy()
    for i in range(1, out.size):
        if bent[i] and bent[i - 1]:
            out[i] = out[i - 1] + np.angle(np.exp(1j * (hinge[i] - hinge[i - 1])))
        elif not (bent[i] or bent[i - 1]):
            out[i] = out[i - 1]  # straight: the whole turns taken off so far stay off
        else:
            want = twist[i - 1] + out[i - 1] - twist[i]
            out[i] = hinge[i] + 2.0 * np.pi * np.round((want - hinge[i]) / (2.0 * np.pi))
    return twist + (out - out[0])


def _limb_bend(sig: BodySignals, upper: str, frames: np.ndarray) -> np.ndarray:
    """The bend `(K,)` radians at the middle joint of the limb whose upper segment
    is `upper`, at the keyframes."""
    lower = next(k for k, v in LIMBS.items() if v == upper)
    return _angle(_unit(sig.lines[upper][frames]), _unit(sig.lines[lower][frames]))


def _through_straight(total: np.ndarray, bend: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """An upper segment's twist `(K,)` (less its hinge's) at the keyframes, read
    straight across the keyframes where its limb's bend is beginning or ending:
    each run of keyframes bent too little for the hinge's plane to be read
    (between STRAIGHT_BEND and HINGE_BEND) between a straight keyframe and a
    bent one (over HINGE_BEND, where the hinge is read), the bend growing at
    every keyframe from the straight one to the bent one (or shrinking, the
    other way), is read from the keyframe before it to the one after. The turn that brings a hinge
    across a bend beginning is no twist of the segment's own: Laban2Skel turns
    an upper arm as its elbow starts to bend from straight, and from second
    position up to fifth that quarter turn, made while the elbow was bent
    under 20°, was read as a 1/4 turn there and back. Elsewhere the twist is
    as read: a limb held a little bent (a relaxed elbow) keeps its own turns."""
    straight, bent = bend <= STRAIGHT_BEND, bend > HINGE_BEND
    out = total
    k = 0
    while k < total.size:
        if straight[k] or bent[k]:
            k += 1
            continue
        end = k
        while end < total.size and not (straight[end] or bent[end]):
            end += 1
        a, b = k - 1, end  # the keyframes either side of the run
        if a >= 0 and b < total.size and (straight[a] and bent[b] or bent[a] and straight[b]):
            step = np.diff(bend[a : b + 1])
            if np.all(step > BENDING) if straight[a] else np.all(step < -BENDING):
                if out is total:
                    out = total.copy()
                out[k:end] = np.interp(frames[k:end], [frames[a], frames[b]], [total[a], total[b]])
        k = end
    return out


def _runs(delta: np.ndarray) -> list[tuple[int, int]]:
    """The runs of two or more keyframe intervals `(first keyframe, last)` over
    which a twist turned on at about one speed (delta `(K - 1,)`: its change
    over each interval; see TWIST_RUN): the same way, each at least TWIST_RUN,
    the slowest at least TWIST_RUN_RATIO of the fastest (a turn speeding up
    interval by interval is no one movement)."""
    size = np.abs(delta)
    way = np.where(size >= TWIST_RUN, np.sign(delta), 0.0)
    out = []
    i = 0
    while i < delta.size:
        j = i + 1
        if way[i]:
            lo = hi = size[i]
            while j < delta.size and way[j] == way[i]:
                lo, hi = min(lo, size[j]), max(hi, size[j])
                if lo < TWIST_RUN_RATIO * hi:
                    break
                j += 1
        if j - i >= 2:
            out.append((i, j))
        i = j
    return out


def _join_twist_runs(w: _Writer) -> None:
    """Each run of twisting (`_Writer.twist_runs`) written as one turn over it, in
    place of the turns written interval by interval, where the part has no other
    symbol in it."""
    for p, a, b in w.twist_runs:
        t0, t1 = w.beats[a], w.beats[b]
        inside, others = [], []
        for m in w.moves.get(p, []):
            if m[2] > t0 + 1e-9 and m[1] < t1 - 1e-9:
                (
                    inside if is_turn(m[0]) and m[1] >= t0 - 1e-9 and m[2] <= t1 + 1e-9 else others
                ).append(m)
        steps = sum(turn_steps_of(math.radians(turn_degrees(m[0]))) for m in inside)
        if others or not inside or not steps:
            continue
        w.moves[p] = [m for m in w.moves[p] if not any(m is x for x in inside)]
        w.turn(p, int(steps), b, t0)


def _free_legs(sig: BodySignals, frames: np.ndarray) -> dict[str, np.ndarray]:
    """Per side, `(K,)` bool: the leg gestures in the interval ending at each keyframe
    (the foot is off the floor at the keyframe, or left it during the interval
    and came down without the weight going over it)."""
    feet = read_feet(sig, sig.rest_heights)
    seg, inside = _segments(frames, sig.frame_count)
    moved = _weight_moved(feet, frames)
    out = {}
    for s in SIDES:
        off = ~feet.contact[s]
        lifted = _any_in(off, seg, inside, frames.size)
        out[s] = off[frames] | (lifted & ~moved)
    return out


def _weight_moved(feet, frames: np.ndarray) -> np.ndarray:
    """`(K,)` bool: the pelvis travelled over the floor during the interval."""
    g = feet.ground[frames]
    moved = np.zeros(frames.size, dtype=bool)
    moved[1:] = np.linalg.norm(np.diff(g, axis=0), axis=1) > TRAVEL
    return moved


def _notate_supports(
    sig: BodySignals,
    frames: np.ndarray,
    w: _Writer,
    feet: FeetState | None = None,
    period: float | None = None,
) -> dict[str, int]:
    """Support symbols, and the supports' starting position. period: frames a
    beat, which the keyframes' beats were snapped from (None: the beat of a
    frame is interpolated between the keyframes' snapped beats)."""
    if feet is None:
        feet = read_feet(sig, sig.rest_heights)
    k = frames.size
    n = sig.frame_count
    seg, inside = _segments(frames, n)
    lifted = {s: _any_in(~feet.contact[s], seg, inside, k) for s in SIDES}
    # a lift into a step: it comes down elsewhere or while the weight travels
    swinging = swing_frames(sig, feet)
    swung = {s: _any_in(swinging[s] & ~feet.contact[s], seg, inside, k) for s in SIDES}
    # the flights inside the keyframes, and the intervals they touch, landing
    # included: those are written from the flights' takeoffs and landings
    jumps = [f for f in flights(feet) if f[0] > frames[0] and f[1] <= frames[-1]]
    reads = _landing_reads(sig, frames, jumps, feet)
    aloft = np.zeros(n, dtype=bool)
    for (t, _), (r, _, _) in zip(jumps, reads, strict=True):  # flights, not frames
        aloft[t : r + 1] = True
    touched = _any_in(aloft, seg, inside, k)
    facing = sig.facing
    travel = _weight_moved(feet, frames)
    starting = {}
    for s in SIDES:
        lv = int(feet.level[s][frames[0]])
        if feet.weight[s][frames[0]] and lv != 1:
            starting[f"support_{s}"] = direction_code(Direction.PLACE, lv)
    written_turn = 0
    turn_total = turn_steps_of(-(facing[frames] - facing[frames[0]]))
    centre = feet.centre[frames[0]].copy()
    j = 0  # the next flight to write
    landed: dict[int, list[str]] = {}  # interval after a landing → the feet landed on
    for i in range(1, k):
        a, b = frames[i - 1], frames[i]
        if touched[i]:
            while j < len(jumps) and jumps[j][0] <= b:
                centre, on_feet = _flight(sig, frames, w, feet, jumps, reads, j, centre, period)
                after = int(np.searchsorted(frames, reads[j][0], side="left"))
                landed[after + 1] = on_feet
                j += 1
            continue
        on = [s for s in SIDES if feet.weight[s][b]]
        turn = int(turn_total[i]) - written_turn
        start = w.beats[i - 1]
        if turn and on:
            s = on[0] if len(on) == 1 else _heavier(feet, b)
            w.turn(f"support_{s}", turn, i, start)
            written_turn += turn
            for o in on:
                if o != s:
                    w.extend(f"support_{o}", i)
            centre = feet.centre[b].copy()
            continue
        stepped = False
        for s in on:
            name = f"support_{s}"
            level = int(feet.level[s][b])
            same_level = level == int(feet.level[s][a])
            # the weight coming over a foot landed on is that landing's support
            # arriving (Laban2Skel lands a foot before the pelvis is over it)
            arriving = s in landed.get(i, ())
            gained = travel[i] and (not feet.weight[s][a] or len(on) == 1) and not arriving
            if not (lifted[s][i] or not same_level or gained):
                w.extend(name, i)
                continue
            if lifted[s][i] and not (travel[i] or swung[s][i]) and same_level:
                # the foot came down where it rose without the weight going over it:
                # a gesture
                w.extend(name, i)
                continue
            step = body_frame((feet.alone[s][b] - centre)[None], facing[a : a + 1])[0]
            w.write(name, _step_code(step, level), i, start)
            stepped = True
        if stepped:
            centre = feet.centre[b].copy()
    _legs_off_supports(w, [(w.beats[i - 1], w.beats[i]) for i in np.flatnonzero(touched)])
    return starting


def _legs_off_supports(w: _Writer, spans: list[tuple[float, float]]) -> None:
    """Leg gestures around flights are written only where that leg does not
    support: a leg gesture read across a flight's interval (the legs bend in
    the air) is cut where the same side's support column holds a symbol, and
    split where it spans several (sautés: one leg gesture in every gap). `spans`:
    the (start, end) beats of the intervals the flights touch."""
    for s in SIDES:
        supports = sorted((m[1], m[2]) for m in w.moves.get(f"support_{s}", []))
        for name in (f"leg_{s}", f"lower_leg_{s}"):
            out = []
            for code, a, b in w.moves.get(name, []):  # movements, not frames
                if not any(b > x + 1e-9 and a < y - 1e-9 for x, y in spans):
                    out.append([code, a, b])
                    continue
                for x, y in supports:
                    if y <= a + 1e-9 or x >= b - 1e-9:
                        continue
                    if x > a + 1e-9:
                        out.append([code, a, x])
                    a = max(a, y)
                if b > a + 1e-9:
                    out.append([code, a, b])
            if name in w.moves:
                w.moves[name] = out


def _flight(
    sig: BodySignals,
    frames: np.ndarray,
    w: _Writer,
    feet: FeetState,
    jumps: list[tuple[int, int]],
    reads: list[tuple[int, int, int]],
    j: int,
    centre: np.ndarray,
    period: float | None = None,
) -> tuple[np.ndarray, list[str]]:
    """Write flight j of `jumps` ((takeoff, landing) frames, inside the keyframes):
    the supports it leaves end at its takeoff, and the feet it lands on start
    a support at its landing (Laban2Skel lands a foot at its symbol's start,
    and the flight begins where the support before it ends), so the flight is
    a gap in both support columns. The takeoff and the landing lie between
    the frame before them and theirs (half a frame back) and are written on
    the 1/BEAT_GRID grid. A foot taking off with no support written (standing
    since the start) gets place at its level from the start: without it the
    gap would begin there. The landing support's direction is the travel of
    the body's centre since the last support, in the facing at the takeoff,
    read at the frames of `reads` (`_landing_reads`); it runs to the keyframe
    it is read at, or to the next takeoff where that comes first. period:
    frames a beat (None: interpolate between the keyframes' beats). Returns
    the centre after the landing and the feet landed on."""
    t, land = jumps[j]
    n = sig.frame_count
    settle = _settle(sig)

    def beat_of(frame: float) -> float:
        # from the frame itself where the keyframes' beats were snapped from it
        # (the snapped keyframe beats are up to half a grid step off)
        if period is None:
            beat = float(np.interp(frame, frames, w.beats))
        else:
            beat = (frame - frames[0]) / period + w.beats[0]
        return round(beat * BEAT_GRID) / BEAT_GRID

    run_start = jumps[j - 1][1] if j > 0 else int(frames[0])
    # the weight before the first foot leaves the floor for the flight (a foot
    # left on the floor bears it alone once the other has gone)
    window = np.arange(max(t - settle - 1, run_start), t)
    gone = [q for q in window if _leaves(feet, q)]
    p = gone[0] if gone else t - 1
    for s in SIDES:
        if not feet.weight[s][p]:
            continue
        # this foot's own takeoff: after the last frame it was near the floor
        takeoff = beat_of(p + 0.5 + int(np.count_nonzero(feet.near[s][p + 1 : t])))
        ms = w.moves.setdefault(f"support_{s}", [])
        before = [m for m in ms if m[1] < takeoff - 1e-9]
        if before:
            last = max(before, key=lambda m: m[2])
            last[2] = max(last[2], takeoff)
            if not is_turn(last[0]):
                # it arrives at its end: at the level it takes off from (read at
                # a keyframe, a plié still going down read middle)
                last[0] = direction_code(split_direction(last[0])[0], int(feet.level[s][p]))
        else:
            # at the level it takes off from (a support arrives at its end)
            code = direction_code(Direction.PLACE, int(feet.level[s][p]))
            ms.append([code, beat_of(max(run_start - 0.5, frames[0])), takeoff])
    t_next = jumps[j + 1][0] if j + 1 < len(jumps) else n
    r, arrived, level_at = reads[j]
    on = [s for s in SIDES if feet.weight[s][arrived] and feet.contact[s][r]]
    on = on or [s for s in SIDES if feet.weight[s][r]]
    after = min(int(np.searchsorted(frames, r, side="left")), frames.size - 1)
    if not on:
        # a landing that slides off again before r (a short stay on the floor,
        # read as sliding from paths smoothed into the flights): its nearest
        # frame where a foot bears the weight
        borne = feet.weight["left"][land:t_next] | feet.weight["right"][land:t_next]
        q = land + np.flatnonzero(borne)
        if q.size:
            r = level_at = int(q[np.argmin(np.abs(q - r))])
            on = [s for s in SIDES if feet.weight[s][r]]
    end = w.beats[after]
    if t_next <= frames[after]:
        end = beat_of(t_next - 0.5)
    landing = beat_of(land - 0.5)
    for s in on:
        step = body_frame((feet.alone[s][r] - centre)[None], sig.facing[t - 1 : t])[0]
        code = _step_code(step, int(feet.level[s][level_at]))
        w.moves.setdefault(f"support_{s}", []).append([code, landing, max(end, landing)])
    return (feet.centre[r].copy() if on else centre), on


def _leaves(feet: FeetState, q: int) -> bool:
    """A foot on the floor at frame q is off it at q + 1."""
    return any(feet.contact[s][q] and not feet.contact[s][q + 1] for s in SIDES)


def _landing_reads(
    sig: BodySignals, frames: np.ndarray, jumps: list[tuple[int, int]], feet: FeetState
) -> list[tuple[int, int, int]]:
    """Per flight, the frames its landing support is read at, `(r, feet,
    level)`: r, where the keyframes take over again, is the first keyframe
    once the landing has settled, or just before the next takeoff where that
    comes first (the direction is read there); its feet where the weight has
    arrived (a support arrives at its end, DESIGN.md; Laban2Skel lands a foot
    before the pelvis is over it): before a foot next leaves the floor, at the
    keyframe after r or a beat after the landing, whichever comes first; its
    level there too where the next flight takes off before the keyframe after
    r (the whole support lies between flights, sautés), else at r (the
    keyframes read what follows). Within the keyframes."""
    n = sig.frame_count
    settle = _settle(sig)
    period = int(round(float(np.mean(np.diff(frames))))) if frames.size > 1 else n
    # frames where a foot on the floor is off it the next frame
    lifts = np.zeros(n, dtype=bool)
    for s in SIDES:
        lifts[:-1] |= feet.contact[s][:-1] & ~feet.contact[s][1:]
    out = []
    for j, (_, land) in enumerate(jumps):  # flights, not frames
        t_next = jumps[j + 1][0] if j + 1 < len(jumps) else n
        last = min(t_next - 1, int(frames[-1]))
        k = int(np.searchsorted(frames, land + settle, side="left"))
        first = int(frames[min(k, frames.size - 1)])
        r = min(first, max(t_next - settle, land + settle), last)
        later = int(frames[min(k + 1, frames.size - 1)])
        leaves = np.flatnonzero(lifts[r : last + 1])
        lift = r + int(leaves[0]) if leaves.size else last
        arrived = max(min(lift, later, land + period, last), r)
        out.append((r, arrived, arrived if t_next <= later else r))
    return out


def _settle(sig: BodySignals) -> int:
    """Frames (0.1 s) a landing takes to settle and a takeoff to leave the floor."""
    return max(int(round(SETTLE_SECONDS * sig.fps)), 1)


def _segments(frames: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """For every frame, the interval it belongs to `(F,)` (interval i ends at
    keyframe i) and whether it lies inside the keyframes `(F,)` bool."""
    idx = np.arange(n)
    seg = np.clip(np.searchsorted(frames, idx, side="left"), 1, frames.size - 1)
    return seg, (idx > frames[0]) & (idx <= frames[-1])


def _any_in(flags: np.ndarray, seg: np.ndarray, inside: np.ndarray, k: int) -> np.ndarray:
    """`(K,)` bool: some frame of the interval has the flag."""
    out = np.zeros(k, dtype=bool)
    np.logical_or.at(out, seg[inside], flags[inside])
    return out


def _heavier(feet, frame: int) -> str:
    """The foot the pelvis stands nearer over."""
    g = feet.ground[frame]
    d = {s: float(np.linalg.norm(feet.alone[s][frame] - g)) for s in SIDES}
    return "left" if d["left"] <= d["right"] else "right"


def _step_code(step: np.ndarray, level: int) -> int:
    """The support code of a body-facing centre travel `(3,)` metres and a level."""
    flat = np.array([step[0], 0.0, step[2]])
    if np.hypot(flat[0], flat[2]) < PLACE_RADIUS:
        return direction_code(Direction.PLACE, level)
    code = int(quantize_direction(flat[None])[0])  # a middle-level direction
    d = (code - 1) % 9 + 1
    return direction_code(d, level)


__all__ = ["keyframes_of", "motion_to_score", "part_frame"]
