"""From the Score to per-part tracks: where each gesture part points at any beat.

A track is a list of segments `[t0, t1]` (beats) along which the part moves
from one state to the next; outside the segments it holds. Directions are unit
vectors in the body-facing frame (+z forward, +x left, +y up); twists are
radians about the part's own line, positive clockwise seen from its free end
looking back at its base (for the head and body: clockwise seen from above,
toward the dancer's right).

Rules taken from DASKEL 4.3 and LabanDancer 3.3:
- performing time: a movement arrives at its target at its end;
- a leg gesture finishes before the next support of that leg starts;
- a lower arm, lower leg or hand with no symbol of its own follows its limb
  (straight); after its own symbol it keeps its direction until a new symbol
  of a part above it in the limb starts, which brings it back to following;
- the head with no symbol of its own is carried by the torso (it keeps its
  rest rotation relative to the chest, as a part with no symbol holds its
  state relative to its parent); after its own symbol it keeps its direction
  until a new body symbol starts, which brings it back to being carried;
- between distant directions (more than 100° apart) the part travels along
  an arc through a waypoint, and an arm that swings so far bends its elbow on
  the way;
- an upper arm whose way would run the arm through the torso or the head (a
  right arm swung from hanging across to the left) goes round in front of
  them (or behind), through a waypoint leaned that way, and bends its elbow
  on the way too.
"""

from __future__ import annotations

import bisect
import functools
import math
import threading
from dataclasses import dataclass, field

import numpy as np

from daskel_app.engine.laban2skel.geometry import angle_between, norm, normalize, slerp_vectors
from daskel_app.notation.parts import PART_NAMES, part
from daskel_app.notation.score import Score
from daskel_app.notation.symbols import is_turn, turn_degrees

GESTURE_PARTS = tuple(n for n in PART_NAMES if not part(n).is_support)
ARC_THRESHOLD = math.radians(100.0)
MAX_TWIST_STEP = math.radians(60.0)  # most a twist turns between two keyframes
_COS_ARC = math.cos(ARC_THRESHOLD)
ARC_ELBOW_BEND = math.radians(60.0)
# The limb each lower part follows, and the parts above it whose symbols reset it.
FOLLOWS = {
    "lower_arm_left": ("upper_arm_left",),
    "lower_arm_right": ("upper_arm_right",),
    "hand_left": ("upper_arm_left", "lower_arm_left"),
    "hand_right": ("upper_arm_right", "lower_arm_right"),
    "lower_leg_left": ("leg_left",),
    "lower_leg_right": ("leg_right",),
}
# The parts carried by the part below them where they have no symbol (their
# direction then is that part's frame applied to their rest line), and the
# parts whose symbols bring them back to being carried (build_track's
# carry_head: Laban2Skel's tracks and laban_lsystem's poses; without it the
# head is upright where unwritten, the part's own symbols alone).
CARRIED = {"head": ("body",)}
_ABOVE = FOLLOWS | CARRIED
# The way round the body of an upper arm's arc (`_through_body`), in the body-
# facing frame, in units of the shoulder joint's distance from the spine's line
# (0.183 m on the default dancer): the torso and the head are a column round
# that line, BODY_RADIUS wide (more than rig.TORSO_SHARE, the capsule the twist
# limit keeps an arm out of: the elbow bends on a way round, and a straight
# arm's line is what is checked), from BODY_BELOW under the shoulder (the hips)
# to BODY_ABOVE over it (the top of the head); a straight arm is ARM_REACH long.
BODY_RADIUS = 0.75
BODY_BELOW = 2.2
BODY_ABOVE = 1.6
ARM_REACH = 3.0
# toward the body's midline from each shoulder
_INWARD = {"upper_arm_left": (-1.0, 0.0, 0.0), "upper_arm_right": (1.0, 0.0, 0.0)}
# how far forward (or back) the waypoint of a way round the body leans from the bisector
FRONT_LEAN = math.radians(50.0)
# a way round the body has no half longer than this (a near half turn's short
# way is anyone's guess), and is at most this much longer than the great circle
ROUND_MOST_HALF = math.radians(150.0)
ROUND_MOST_MORE = math.radians(120.0)
# The waypoint of an arc between opposite directions.
_VIA = {
    "upper_arm_left": (1.0, 0.0, 0.0),
    "upper_arm_right": (-1.0, 0.0, 0.0),
    "body": (0.0, 1.0, 0.0),
    "head": (0.0, 1.0, 0.0),
}


@dataclass
class DirectionTrack:
    """Segments of one part's direction. `None` as a state means 'follows its limb'
    (for the head: 'is carried by the torso')."""

    part: str
    initial: np.ndarray | None
    segments: list[tuple[float, float, np.ndarray | None, np.ndarray | None]] = field(
        default_factory=list
    )  # (t0, t1, from, to)

    def key_beats(self) -> list[float]:
        return [t for s in self.segments for t in (s[0], s[1])]

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """t0 `(S,)`, t1 `(S,)`, from `(S, 3)` and to `(S, 3)` (NaN rows: follows)."""
        cached = getattr(self, "_arrays", None)
        if cached is None or cached[0] != len(self.segments):
            nan = np.full(3, np.nan)
            t0 = np.array([s[0] for s in self.segments])
            t1 = np.array([s[1] for s in self.segments])
            va = np.array([nan if s[2] is None else s[2] for s in self.segments]).reshape(-1, 3)
            vb = np.array([nan if s[3] is None else s[3] for s in self.segments]).reshape(-1, 3)
            cached = (len(self.segments), (t0, t1, va, vb))
            self._arrays = cached
        return cached[1]

    def far_segments(self) -> np.ndarray:
        """`(F, 2)` t0, t1 of the segments between directions more than
        ARC_THRESHOLD apart, or an upper arm's whose way runs through the body
        (`_through_body`): the far arcs."""
        cached = getattr(self, "_far", None)
        if cached is None or cached[0] != len(self.segments):
            t0, t1, va, vb = self.arrays()
            # as _far, row by row (a following state, NaN, is never far)
            cos = va[:, 0] * vb[:, 0] + va[:, 1] * vb[:, 1] + va[:, 2] * vb[:, 2]
            far = cos < _COS_ARC
            far |= self.round_body()[0]
            cached = (len(self.segments), np.column_stack([t0[far], t1[far]]).reshape(-1, 2))
            self._far = cached
        return cached[1]

    def round_body(self) -> tuple[np.ndarray, np.ndarray]:
        """`(S,)` bool, the segments of an upper arm whose way runs through the
        body (`_through_body`), and `(S, 3)` the waypoints they go round it by
        (NaN rows for the others, and for every segment of any other part)."""
        cached = getattr(self, "_round", None)
        if cached is None or cached[0] != len(self.segments):
            _, _, va, vb = self.arrays()
            waypoints = np.full(va.shape, np.nan)
            if self.part in _INWARD and va.size:
                # a score's segments share few pairs of states (codes): each pair
                # is worked out once, and kept (a track is built again on an edit)
                waypoints = _ways_round_body(self.part, np.hstack([va, vb]))
            going = ~np.isnan(waypoints[:, 0])
            cached = (len(self.segments), (going, waypoints))
            self._round = cached
        return cached[1]


@dataclass
class TwistTrack:
    part: str
    segments: list[tuple[float, float, float, float]] = field(default_factory=list)

    def array(self) -> np.ndarray:
        """`(S, 4)`: t0, t1, from, to."""
        cached = getattr(self, "_array", None)
        if cached is None or cached.shape[0] != len(self.segments):
            cached = np.array(self.segments, dtype=float).reshape(-1, 4)
            self._array = cached
        return cached

    def key_beats(self) -> list[float]:
        """Beats of the twist's keyframes: each end, and enough beats between that
        no two keys are MAX_TWIST_STEP or more apart (slerp takes the short way
        round, so a half turn or more needs keys inside it to turn as written)."""
        out = []
        for t0, t1, a0, a1 in self.segments:
            steps = max(1, math.ceil(abs(a1 - a0) / MAX_TWIST_STEP - 1e-9))
            out += [t0 + (t1 - t0) * i / steps for i in range(steps + 1)]
        return out


def effective_end(
    score: Score, name: str, start: float, end: float, supports: list[float] | None = None
) -> float:
    """A leg gesture ends before the next support of that leg starts (contextual timing).

    supports: the sorted start beats of that leg's supports, if already at hand."""
    if not name.startswith("leg_") and not name.startswith("lower_leg_"):
        return end
    if supports is None:
        side = name.rsplit("_", 1)[1]
        supports = [m.start for m in score.for_part(f"support_{side}")]
    i = bisect.bisect_right(supports, start)
    if i < len(supports) and supports[i] < end:
        return supports[i]
    return end


def build_tracks(
    score: Score, carry_head: bool = False
) -> tuple[dict[str, DirectionTrack], dict[str, TwistTrack]]:
    """Direction and twist tracks of every gesture part (carry_head: see build_track)."""
    directions: dict[str, DirectionTrack] = {}
    twists: dict[str, TwistTrack] = {}
    for name in GESTURE_PARTS:
        directions[name], twists[name] = build_track(score, name, carry_head)
    return directions, twists


@functools.cache
def _target(name: str, code: int) -> np.ndarray:
    """`part(name).target_vector(code)`, worked out once: the tracks' segments
    share it, so it must not be changed in place."""
    return np.array(part(name).target_vector(code), dtype=float)


def build_track(
    score: Score, name: str, carry_head: bool = False
) -> tuple[DirectionTrack, TwistTrack]:
    """The direction and twist tracks of one gesture part.

    carry_head: the head's state where it has no symbol of its own is 'carried
    by the torso' (None, as Laban2Skel dances it: see CARRIED); else upright."""
    p = part(name)
    above = FOLLOWS.get(name, ()) or (CARRIED.get(name, ()) if carry_head else ())
    code0 = score.starting_position.get(name)
    if code0 is not None and not is_turn(code0):
        initial = p.target_vector(code0)
    else:
        initial = None if above else np.array(p.neutral)
    track = DirectionTrack(name, initial)
    state = initial
    resets = _reset_beats(score, name, above)
    supports = _support_starts(score, name)
    twist = build_twist_track(score, name, supports)
    segments = track.segments
    leg = name.startswith(("leg_", "lower_leg_"))  # effective_end, inline
    last_start = -math.inf
    for m in score.for_part(name):
        if is_turn(m.code):
            continue
        start, end = m.start, m.end
        if leg:
            i = bisect.bisect_right(supports, start)
            if i < len(supports) and supports[i] < end:
                end = supports[i]
            # a support of this leg since its last gesture put it on the floor:
            # the next gesture lifts it from there (hanging, or following the
            # thigh), not from where the last one went
            if i > 0 and supports[i - 1] > last_start and supports[i - 1] < start:
                state = initial
            last_start = start
        if resets:
            # a reset to 'following' between the last symbol and this one
            state = _apply_resets(track, state, resets, until=start)
        target = _target(name, m.code)
        segments.append((start, end, state, target))
        state = target
    _apply_resets(track, state, resets, until=math.inf)
    return track, twist


def _support_starts(score: Score, name: str) -> list[float]:
    """The sorted start beats of the supports on the side of part `name` (none
    for a part of neither side)."""
    side = name.rsplit("_", 1)[-1]
    if side not in ("left", "right"):
        return []
    return [m.start for m in score.for_part(f"support_{side}")]


def build_twist_track(score: Score, name: str, supports: list[float] | None = None) -> TwistTrack:
    """The twist track of one gesture part: each turn symbol adds its angle to
    the twist so far (unwrapped: turns add up, a whole turn is 2π), reached
    at its effective end. supports: `_support_starts`, if at hand."""
    if supports is None:
        supports = _support_starts(score, name)
    twist = TwistTrack(name)
    angle = 0.0
    for m in score.for_part(name):
        if is_turn(m.code):
            end = effective_end(score, name, m.start, m.end, supports)
            delta = math.radians(turn_degrees(m.code))
            twist.segments.append((m.start, end, angle, angle + delta))
            angle += delta
    return twist


def dependent_parts(name: str) -> set[str]:
    """Gesture parts whose tracks depend on the symbols of part `name`."""
    out = {name} if name in GESTURE_PARTS else set()
    for lower, uppers in _ABOVE.items():
        if name in uppers:
            out.add(lower)
    if name.startswith("support_"):
        side = name.rsplit("_", 1)[1]
        out |= {f"leg_{side}", f"lower_leg_{side}"}
    return out


def _reset_beats(score: Score, name: str, above: tuple[str, ...]) -> list[tuple[float, float]]:
    """Intervals of symbols of the parts `above` `name` (in its limb, or the
    part that carries it) that do not overlap a symbol of `name` itself: each
    brings `name` back to following."""
    own = score.for_part(name)
    starts = [o.start for o in own]
    found = []
    for upper in above:
        for m in score.for_part(upper):
            if is_turn(m.code):
                continue
            # own symbols are sorted and do not overlap: only the one starting
            # last before m ends can overlap it
            i = bisect.bisect_left(starts, m.end) - 1
            if i >= 0 and own[i].end > m.start:
                continue
            found.append((m.start, m.end))
    return sorted(found)


def _far(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    """True if unit vectors a and b are more than ARC_THRESHOLD apart."""
    if a is None or b is None:
        return False
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) < _COS_ARC


def _apply_resets(
    track: DirectionTrack,
    state: np.ndarray | None,
    resets: list[tuple[float, float]],
    until: float,
) -> np.ndarray | None:
    last = track.segments[-1][1] if track.segments else -math.inf
    for t0, t1 in resets:
        if state is None:
            break
        if t0 >= last and t1 <= until:
            track.segments.append((t0, t1, state, None))
            state = None
    return state


def evaluate_twist(track: TwistTrack, beats: np.ndarray) -> np.ndarray:
    """Twist in radians `(n,)` at each beat."""
    beats = np.asarray(beats, dtype=float)
    if not track.segments:
        return np.zeros_like(beats)
    seg = track.array()
    i = np.searchsorted(seg[:, 0], beats, side="right") - 1
    active = i >= 0
    j = np.clip(i, 0, None)
    frac = _fractions(beats, seg[j, 0], seg[j, 1])
    return np.where(active, seg[j, 2] + (seg[j, 3] - seg[j, 2]) * frac, 0.0)


def blend_ends(track: DirectionTrack, beats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each beat `(n,)` within a blend between following the limb and a
    direction of the part's own (a segment from or to 'follows'): the beat
    `(n,)` where the blend is all the part's own, and that direction `(n, 3)`
    (the segment's end, for one leaving the limb; its start, for one coming
    back). NaN for any other beat."""
    beats = np.asarray(beats, dtype=float)
    at = np.full(beats.shape, np.nan)
    own = np.full((beats.size, 3), np.nan)
    if not track.segments:
        return at, own
    t0, t1, va, vb = track.arrays()
    i = np.searchsorted(t0, beats, side="right") - 1
    inside = (i >= 0) & (beats <= t1[np.clip(i, 0, None)])
    j = np.clip(i, 0, None)
    leaving = inside & np.isnan(va[j, 0]) & ~np.isnan(vb[j, 0])
    coming = inside & ~np.isnan(va[j, 0]) & np.isnan(vb[j, 0])
    at[leaving], own[leaving] = t1[j[leaving]], vb[j[leaving]]
    at[coming], own[coming] = t0[j[coming]], va[j[coming]]
    return at, own


def evaluate_direction(
    track: DirectionTrack, beats: np.ndarray, follow: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Directions `(n, 3)` at each beat, and how much each follows its limb `(n,)`.

    Where the state is 'follows its limb' the direction is `follow` (the limb's
    own direction at that beat, `(n, 3)`) and the weight is 1; during a change
    between the two the direction blends along the arc.
    """
    return evaluate_directions([(track, follow)], beats)[0]


def evaluate_directions(
    requests: list[tuple[DirectionTrack, np.ndarray | None]], beats: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """`evaluate_direction` of several (track, follow) pairs at the same beats,
    with the arcs of all of them worked out together (row by row the same)."""
    beats = np.asarray(beats, dtype=float)
    n = beats.shape[0]
    out: list = [None] * len(requests)
    pending = []
    for k, (track, follow) in enumerate(requests):
        fol = np.zeros((n, 3)) if follow is None else follow
        init = track.initial
        if not track.segments:
            if init is None:
                out[k] = normalize(fol.copy()), np.ones(n)
            else:
                out[k] = np.tile(init, (n, 1)), np.zeros(n)
            continue
        t0, t1, va_all, vb_all = track.arrays()
        i = np.searchsorted(t0, beats, side="right") - 1
        active = i >= 0
        j = np.clip(i, 0, None)
        frac = _fractions(beats, t0[j], t1[j])
        va, vb = va_all[j], vb_all[j]
        a_follows = np.isnan(va[:, 0])
        b_follows = np.isnan(vb[:, 0])
        va = np.where(a_follows[:, None], fol, va)
        vb = np.where(b_follows[:, None], fol, vb)
        weight = a_follows + (b_follows.astype(float) - a_follows) * frac
        round_mid = track.round_body()[1][j]
        pending.append((k, track, va, vb, frac, weight, active, init, fol, round_mid))
    if not pending:
        return out
    via = np.concatenate([np.tile(_via(p[1].part), (n, 1)) for p in pending])
    paths = _arc_rows(
        np.concatenate([p[2] for p in pending]),
        np.concatenate([p[3] for p in pending]),
        np.concatenate([p[4] for p in pending]),
        via,
        np.concatenate([p[9] for p in pending]),
    )
    for row, (k, _track, _va, _vb, _frac, weight, active, init, fol, _m) in enumerate(pending):
        path = paths[row * n : (row + 1) * n]
        if init is None:
            path = np.where(active[:, None], path, fol)
            weight = np.where(active, weight, 1.0)
        else:
            path = np.where(active[:, None], path, init)
            weight = np.where(active, weight, 0.0)
        out[k] = normalize(path), weight
    return out


def _via(name: str) -> np.ndarray:
    return np.array(_VIA.get(name, (0.0, -1.0, 0.0)))


def _inward(name: str) -> np.ndarray:
    """Toward the body's midline from an upper arm's shoulder; zero for any
    other part (whose arcs do not go round the body)."""
    return np.array(_INWARD.get(name, (0.0, 0.0, 0.0)))


_ALONG_ARM = np.linspace(0.0, ARM_REACH, 13)  # points along a straight arm, checked
_ALONG_WAY = np.arange(1, 8) / 8.0  # points along a great circle, checked


def in_body(d: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """`(n,)` bool: a straight arm along directions `d` `(n, 3)` from a
    shoulder whose way to the body's midline is `inward` `(n, 3)` (zero: no
    arm) reaches into the column of the torso and the head (BODY_RADIUS,
    BODY_BELOW, BODY_ABOVE: the shoulder at the origin, the spine's line one
    unit inward)."""
    t = _ALONG_ARM[:, None]
    across = 1.0 - t * (d * inward).sum(axis=-1)  # to the spine's line, inward
    ahead = t * d[:, 2]  # forward
    height = t * d[:, 1]
    over = np.maximum(np.maximum(height - BODY_ABOVE, -BODY_BELOW - height), 0.0)
    inside = np.any(across * across + ahead * ahead + over * over < BODY_RADIUS**2, axis=0)
    return inside & np.any(inward != 0.0, axis=-1)


# per upper arm, each pair of states (from and to) its segments had, and the
# waypoint round the body of each (NaN: none), worked out once per process
# (the editor solves in a worker thread and on the GUI thread: one at a time here)
_WAYS_ROUND: dict[str, tuple[dict[bytes, int], np.ndarray]] = {}
_WAYS_ROUND_LOCK = threading.Lock()


def _ways_round_body(name: str, pairs: np.ndarray) -> np.ndarray:
    """The waypoints `(n, 3)` round the body of an upper arm's segments from
    `pairs[:, :3]` to `pairs[:, 3:]` (NaN rows: its way does not run through the
    body, or a state follows)."""
    with _WAYS_ROUND_LOCK:
        return _ways_round_body_locked(name, pairs)


def _ways_round_body_locked(name: str, pairs: np.ndarray) -> np.ndarray:
    index, table = _WAYS_ROUND.get(name, ({}, np.zeros((0, 3))))
    pairs = np.ascontiguousarray(pairs, dtype=float)
    keys = pairs.view(np.dtype((np.void, pairs.itemsize * 6))).ravel().tolist()
    missing = list({key: i for i, key in enumerate(keys) if key not in index}.values())
    if missing:
        a, b = pairs[missing, :3], pairs[missing, 3:]
        inward = np.broadcast_to(_inward(name), a.shape)
        new = np.full(a.shape, np.nan)
        going = _through_body(a, b, inward)
        if np.any(going):
            new[going] = _round_body(
                a[going], b[going], np.broadcast_to(_via(name), a.shape)[going], inward[going]
            )
        for i in missing:
            index[keys[i]] = len(index)
        table = np.concatenate([table, new])
        _WAYS_ROUND[name] = (index, table)
    return table[[index[key] for key in keys]]


def _inside_share(a: np.ndarray, b: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """`(n,)` the share of the points between the ends of the great circle from
    directions `a` to `b` `(n, 3)` (7, evenly) where an upper arm (`inward`, see
    in_body) is in the body. Zero for a following state (NaN), and for opposite
    directions, whose arc goes by the arm's own side."""
    out = np.zeros(a.shape[0])
    rows = np.flatnonzero(
        np.any(inward != 0.0, axis=-1)
        & ~np.isnan(a).any(axis=-1)
        & ~np.isnan(b).any(axis=-1)
        & (norm(a + b) >= 0.2)
    )
    if rows.size == 0:
        return out
    k = _ALONG_WAY.size
    a_r, b_r = np.repeat(a[rows], k, axis=0), np.repeat(b[rows], k, axis=0)
    points = slerp_vectors(a_r, b_r, np.tile(_ALONG_WAY, rows.size))
    inside = in_body(points, np.repeat(inward[rows], k, axis=0)).reshape(rows.size, k)
    out[rows] = inside.mean(axis=1)
    return out


def _through_body(a: np.ndarray, b: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """`(n,)` bool: the great circle from directions `a` to `b` `(n, 3)` runs
    an upper arm through the body somewhere between its ends (`_inside_share`)."""
    return _inside_share(a, b, inward) > 0.0


def _round_body(a: np.ndarray, b: np.ndarray, via: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """Waypoints `(n, 3)` of upper arms' ways round the body from directions `a`
    to `b` `(n, 3)` (see `_through_body`), NaN rows where none is better than
    the great circle. The candidates: the bisector leaned FRONT_LEAN from the
    plane across the body the way it leans (forward if neither: its height and
    side kept), leaned the other way, and the arm's own side `via` (a sweep
    from in front to behind the body, low across it, goes round by its own
    side). Each is taken only if neither half of its way is near opposite
    ends (over ROUND_MOST_HALF: its short way would be anyone's guess) and the
    whole is at most ROUND_MOST_MORE longer than the great circle; of those,
    the first whose way stays out of the body, else the one least in it, and
    only if less of its way is in the body than of the great circle's (an end
    in the body, left middle for the right arm, is reached from in front, not
    round the back).
    """
    mid = normalize(a + b)
    flat = mid * np.array([1.0, 1.0, 0.0])
    flat = np.where(norm(flat, keepdims=True) < 1e-6, [0.0, -1.0, 0.0], flat)
    flat = normalize(flat) * math.cos(FRONT_LEAN)
    way = np.where(mid[:, 2] < -1e-9, -1.0, 1.0)
    lean = np.outer(way * math.sin(FRONT_LEAN), [0.0, 0.0, 1.0])
    candidates = [normalize(flat + lean), normalize(flat - lean), normalize(via)]
    direct = angle_between(a, b)
    best = _inside_share(a, b, inward)  # the great circle's
    out = np.full(a.shape, np.nan)
    for w in candidates:
        first, second = angle_between(a, w), angle_between(w, b)
        longer = first + second - direct
        usable = (
            (first < ROUND_MOST_HALF) & (second < ROUND_MOST_HALF) & (longer <= ROUND_MOST_MORE)
        )
        share = 0.5 * (_inside_share(a, w, inward) + _inside_share(w, b, inward))
        # the first clear one, else the one least in the body
        better = usable & (share < best - 1e-9) & (best > 0.0)
        out[better] = w[better]
        best = np.where(better, share, best)
    return out


def arc(name: str, a: np.ndarray, b: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """Points along the path from directions `a` to `b` at fractions `frac` `(n,)`.

    A great circle, except between directions more than ARC_THRESHOLD apart,
    where the path goes through a waypoint (their bisector, or the part's
    side when they are opposite), and an upper arm's whose great circle runs
    through the body, which goes round it through their bisector leaned
    forward (backward, if that is behind the body)."""
    frac = np.atleast_1d(np.asarray(frac, dtype=float))
    a, b = (np.broadcast_to(np.asarray(v, dtype=float), (frac.size, 3)) for v in (a, b))
    via = np.broadcast_to(_via(name), a.shape)
    inward = np.broadcast_to(_inward(name), a.shape)
    round_mid = np.full(a.shape, np.nan)
    going = _through_body(a, b, inward)
    if np.any(going):
        round_mid[going] = _round_body(a[going], b[going], via[going], inward[going])
    return _arc_rows(a, b, frac, via, round_mid)


def _arc_rows(
    a: np.ndarray, b: np.ndarray, frac: np.ndarray, via: np.ndarray, round_mid: np.ndarray
) -> np.ndarray:
    """`arc` with the part's side `via` and the waypoints of ways round the
    body `round_mid` (NaN rows: none) given per row `(n, 3)`: one great-circle
    interpolation for all rows (a far arc's row goes from its start to the
    waypoint, or from the waypoint to its end)."""
    angle = angle_between(a, b)
    far = angle > ARC_THRESHOLD
    round_body = ~np.isnan(round_mid[:, 0])
    far |= round_body
    if not np.any(far):
        return _exact_ends(slerp_vectors(a, b, frac), a, b, frac)
    mid = normalize(a[far] + b[far])
    going_round = round_body[far]
    if np.any(going_round):
        mid[going_round] = round_mid[far][going_round]
    opposite = norm(a[far] + b[far]) < 0.2
    if np.any(opposite):
        # a waypoint perpendicular to a, as near as possible to the part's side
        aa = a[far][opposite]
        v = via[far][opposite]
        side = v - np.sum(aa * v, axis=-1, keepdims=True) * aa
        side = np.where(norm(side, keepdims=True) < 1e-6, [0, 1, 0], side)
        mid[opposite] = normalize(side)
    f = frac[far]
    first = (f < 0.5)[:, None]
    p, q, t = a.copy(), b.copy(), np.array(frac, dtype=float)
    p[far] = np.where(first, a[far], mid)
    q[far] = np.where(first, mid, b[far])
    t[far] = np.where(first[:, 0], 2 * f, 2 * f - 1)
    return _exact_ends(slerp_vectors(p, q, t), a, b, frac)


def _exact_ends(path: np.ndarray, a: np.ndarray, b: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """`path` with its rows at fraction 0 exactly `a` and at 1 exactly `b`: a
    held direction is then its symbol's own, not the end of whichever path
    reached it (to rounding), which an edit of that path would change by 1e-16;
    an arm held exactly opposite its rest line swings there by rounding's
    choice, so that changed a pose 60° where the session kept it."""
    frac = np.asarray(frac)
    path = np.where((frac <= 0.0)[:, None], a, path)
    return np.where((frac >= 1.0)[:, None], b, path)


def arc_bend(track: DirectionTrack, beats: np.ndarray) -> np.ndarray:
    """The elbow bend (radians) an arm makes on the way along a far arc `(n,)`."""
    beats = np.asarray(beats, dtype=float)
    seg = track.far_segments()
    if seg.shape[0] == 0:
        return np.zeros_like(beats)
    i = np.clip(np.searchsorted(seg[:, 0], beats, side="right") - 1, 0, None)
    inside = (beats > seg[i, 0]) & (beats < seg[i, 1])
    frac = _fractions(beats, seg[i, 0], seg[i, 1])
    return np.where(inside, ARC_ELBOW_BEND * np.sin(np.pi * frac), 0.0)


def arc_midpoints(track: DirectionTrack) -> list[float]:
    """Beats where far arcs pass their waypoint (extra keyframes)."""
    out = []
    for t0, t1 in track.far_segments().tolist():
        out += [t0 + 0.25 * (t1 - t0), 0.5 * (t0 + t1), t0 + 0.75 * (t1 - t0)]
    return out


def _fractions(beats: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """How far through [t0, t1] each beat is, 0–1 (elementwise)."""
    span = t1 - t0
    safe = np.where(span > 0, span, 1.0)
    return np.where(span > 0, np.clip((beats - t0) / safe, 0.0, 1.0), (beats >= t0) * 1.0)
