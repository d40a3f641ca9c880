"""Supports from foot contact: which foot carries the weight, steps, levels, pivots.

World metres, y up; frames unless said. A foot touches the floor where its
ankle or its ball is within CONTACT_HEIGHT of where it stands, and does not
slide faster than CONTACT_SPEED. It carries weight where the pelvis stands over
it (or between both feet on the floor). The step direction is the travel of
the body's centre (the point over which the pelvis stands on both feet),
estimated from the feet that carry weight, in the body-facing frame; the level
is high where the heel is raised (relevé), low where the supporting leg is
shorter, hip to ankle, than the stance needs (plié: the other foot, where it
bears weight or stands on the tip of its ball, may hold the hip down on
straight legs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from daskel_app.engine.laban2skel.com_path import GRAVITY
from daskel_app.engine.laban2skel.footsteps import (
    CROSS_CLEARANCE,
    CROSS_GAP,
    MAX_FLIGHT_RISE,
    flight_gives,
    flight_heights,
)
from daskel_app.engine.skel2laban.body import SIDES, BodySignals
from daskel_app.engine.skel2laban.quantize import body_frame

CONTACT_HEIGHT = 0.03  # metres above standing height
CONTACT_SPEED = 0.6  # metres per second, horizontal
SPEED_SMOOTH_SECONDS = 0.05  # Gaussian σ on the foot paths before their speed
WEIGHT_MARGIN = 0.05  # metres: both feet carry weight where the pelvis is about as near each
RELEVE_RAISE = 0.03  # metres the ankle rises above standing: high
# A plié shortens the leg (hip to ankle) by at least this share of its straight
# length: a knee bent about 50° (Laban2Skel's PLIE_DEPTH makes about 12.5%). A
# supporting leg is low where it is shortened more than half-way from as
# straight as the stance lets it be to that, and by PLIE_MARGIN more than the
# stance needs at least; a standing leg is within 1%.
PLIE_SHORTENING = 0.10
HELD_SECONDS = 0.15  # of a support outside a jump's give, whose level then is all of it
PLIE_MARGIN = 0.02
PLACE_RADIUS = 0.07  # metres of travel under which a step is in place
TRAVEL = 0.04  # metres the pelvis moves for a weight transfer
# a foot whose ankle is within this of straight above its ball is risen onto it
# as far as a foot goes (half a 45° cell)
ON_TIP = np.radians(22.5)


@dataclass
class FeetState:
    """Per-frame foot facts: all `(frames,)` per side (dicts by side)."""

    contact: dict[str, np.ndarray]  # bool
    near: dict[str, np.ndarray]  # bool: within CONTACT_HEIGHT of the floor, sliding or not
    weight: dict[str, np.ndarray]  # bool: on the floor and carrying weight
    level: dict[str, np.ndarray]  # int level index 0 high, 1 middle, 2 low
    centre: np.ndarray  # (frames, 3) the body's centre on the floor, world
    ground: np.ndarray  # (frames, 3) the pelvis over the floor
    alone: dict[str, np.ndarray]  # (frames, 3) the centre were that foot the only support


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-12)


def leg_shortening(foot, rise: np.ndarray | float = 0.0) -> np.ndarray:
    """How much nearer the hip is to the ankle than the straight leg's length,
    as a share of that length `(frames,)`: 0 straight, about PLIE_SHORTENING in a
    plié; with the hip raised by `rise` metres `(frames,)` (no less than 0: a leg
    straightens no further). A knee angle says the same, but near straight a few
    millimetres of the hip's height swing it by tens of degrees."""
    length = np.linalg.norm(foot.knee - foot.hip, axis=1) + np.linalg.norm(
        foot.ankle - foot.knee, axis=1
    )
    d = foot.hip - foot.ankle
    reach = np.hypot(np.hypot(d[:, 0], d[:, 2]), d[:, 1] + rise)
    return np.maximum(1.0 - reach / np.maximum(length, 1e-9), 0.0)


def _room(foot) -> np.ndarray:
    """How far `(frames,)` metres the hip could rise before this leg is straight,
    its foot staying where it touches the floor: as it is, or risen onto its
    ball (the ankle straight above the ball), whichever lets the hip higher.
    The room a stance leaves the other, supporting, leg: a foot left far away
    on the floor holds the pelvis down on straight legs."""
    length = np.linalg.norm(foot.knee - foot.hip, axis=1) + np.linalg.norm(
        foot.ankle - foot.knee, axis=1
    )
    on_ball = foot.toe + np.linalg.norm(foot.ankle - foot.toe, axis=1)[:, None] * [0.0, 1.0, 0.0]
    best = np.full(length.shape, -np.inf)
    for ankle in (foot.ankle, on_ball):
        d = foot.hip - ankle
        flat = np.hypot(d[:, 0], d[:, 2])
        height = np.sqrt(np.maximum(length * length - flat * flat, 0.0))
        best = np.maximum(best, np.where(flat < length, ankle[:, 1] + height, -np.inf))
    return best - foot.hip[:, 1]


def _on_tip(foot) -> np.ndarray:
    """`(frames,)` bool: the foot is risen onto its ball as far as it goes, its
    ankle within ON_TIP of straight above the ball."""
    d = foot.ankle - foot.toe
    return d[:, 1] > np.cos(ON_TIP) * np.linalg.norm(d, axis=1)


def _uncrossed(feet, estimates: dict, c: np.ndarray, sn: np.ndarray, contact: dict) -> dict:
    """The centre estimates with a crossing step's clearance taken out.

    Laban2Skel lands a foot that crosses the other's line (less than CROSS_GAP
    to its side of it, or past it) CROSS_CLEARANCE in front of where it would
    land uncrossed, or behind it, so the legs pass each other (footsteps.py).
    That offset is room for the legs, not travel of the body: up to
    CROSS_CLEARANCE of the crossed foot's forward or backward offset from the
    other foot's uncrossed place is not counted in the centre the steps are read
    from. A foot keeps the clearance it landed with while it stays on the floor
    (the other foot crossing in turn does not undo it). The weight is still read
    from where the feet are."""
    left_axis = np.stack([c, np.zeros_like(c), -sn], axis=1)  # the dancer's left, world
    forward = np.stack([sn, np.zeros_like(c), c], axis=1)
    n = c.shape[0]
    held = {s: np.zeros(n) for s in estimates}  # metres forward taken out, per frame
    starts = []
    for s in estimates:
        on = contact[s].astype(np.int8)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on, [0]])))
        starts += [(int(a), int(b), s) for a, b in zip(edges[::2], edges[1::2], strict=True)]
    for a, b, s in sorted(starts):  # contact runs in landing order, not frames
        o = "right" if s == "left" else "left"
        sign = 1.0 if s == "left" else -1.0
        other = feet[o].ankle[a] - held[o][a] * forward[a]  # where the other stands uncrossed
        rel = feet[s].ankle[a] - other
        if sign * float(rel @ left_axis[a]) < CROSS_GAP:
            ahead = float(rel @ forward[a])
            held[s][a:b] = np.sign(ahead) * min(abs(ahead), CROSS_CLEARANCE)
    return {s: estimates[s] - held[s][:, None] * forward for s in estimates}


def read_feet(sig: BodySignals, rest_heights: dict[str, tuple[float, float]] | None) -> FeetState:
    """Contact, weight, level and the centre of every frame.

    rest_heights: side → (ankle, ball) heights above the floor when standing,
    metres; None takes them from the capture (its lowest 10% of frames)."""
    feet = sig.feet
    lows = [np.minimum(f.ankle[:, 1], f.toe[:, 1]) for f in feet.values()]
    floor = float(np.min(lows))
    heights = {}
    for s in SIDES:
        f = feet[s]
        if rest_heights is None:
            a0 = float(np.percentile(f.ankle[:, 1], 10)) - floor
            b0 = float(np.percentile(f.toe[:, 1], 10)) - floor
        else:
            a0, b0 = rest_heights[s]
        heights[s] = (a0, b0)
    # the floor: where the lower foot stands in most frames (one foot is nearly always down)
    lowest = np.min(
        [
            np.minimum(feet[s].ankle[:, 1] - heights[s][0], feet[s].toe[:, 1] - heights[s][1])
            for s in SIDES
        ],
        axis=0,
    )
    floor = float(np.percentile(lowest, 10))
    contact, level, near_floor = {}, {}, {}
    dt = 1.0 / sig.fps
    for s in SIDES:
        f = feet[s]
        a0, b0 = heights[s]
        raise_ankle = f.ankle[:, 1] - floor - a0
        raise_ball = f.toe[:, 1] - floor - b0
        near = np.minimum(raise_ankle, raise_ball) < CONTACT_HEIGHT
        speed = np.zeros(f.toe.shape[0])
        if speed.size > 1:
            # a pivot turns the foot about its ankle or its ball: the slower one stays
            # a speed is a difference of positions: it is smoothed again, as
            # differences amplify what noise the positions still have
            sigma = SPEED_SMOOTH_SECONDS * sig.fps
            paths = [
                gaussian_filter1d(x[:, [0, 2]], sigma, axis=0, mode="nearest")
                for x in (f.ankle, f.toe)
            ]
            speeds = [np.linalg.norm(np.gradient(p, axis=0), axis=1) / dt for p in paths]
            speed = np.minimum(*speeds)
        contact[s] = near & (speed < CONTACT_SPEED)
        near_floor[s] = near
        level[s] = np.where(raise_ankle > RELEVE_RAISE, 0, 1)
    give, giving = jump_give(near_floor, sig.fps)
    ground = sig.pelvis * np.array([1.0, 0.0, 1.0])
    # where each ball stands from the centre, body-facing, read off the first frame
    offsets = {
        s: body_frame(feet[s].toe[:1] * [1, 0, 1] - ground[:1], sig.facing[:1])[0] for s in SIDES
    }
    side_x = 0.5 * (abs(offsets["left"][0]) + abs(offsets["right"][0]))
    fwd = 0.5 * (offsets["left"][2] + offsets["right"][2])
    estimates, balls = {}, {}
    c, sn = np.cos(sig.facing), np.sin(sig.facing)
    for s, sign in (("left", 1.0), ("right", -1.0)):
        off = np.array([sign * side_x, 0.0, fwd])
        world_off = np.stack(
            [c * off[0] + sn * off[2], np.zeros_like(c), -sn * off[0] + c * off[2]], axis=1
        )
        estimates[s] = feet[s].toe * [1, 0, 1] - world_off
        # from that centre to the point under the foot (the ball less its forward offset)
        balls[s] = world_off - np.stack([sn * fwd, np.zeros_like(c), c * fwd], axis=1)
    # a foot carries weight where the pelvis stands nearest over it (both: about as near)
    dist = {s: np.linalg.norm(ground - estimates[s] - balls[s], axis=1) for s in SIDES}
    far = {s: np.where(contact[s], dist[s], np.inf) for s in SIDES}
    nearest = np.minimum(far["left"], far["right"])
    weight = {s: contact[s] & (far[s] <= nearest + WEIGHT_MARGIN) for s in SIDES}
    for s in SIDES:
        other = "right" if s == "left" else "left"
        # the other foot holds the hip down where it bears weight, or where it can
        # rise no further to follow the hip (a foot the weight has left is lifted)
        holds = weight[other] | (contact[other] & _on_tip(feet[other]))
        room = np.where(holds, _room(feet[other]), np.inf)
        bent = leg_shortening(feet[s], give)  # a jump's give is no plié
        needed = leg_shortening(feet[s], np.maximum(room, 0.0))
        limit = np.maximum(0.5 * (needed + PLIE_SHORTENING), needed + PLIE_MARGIN)
        level[s] = np.where((level[s] == 1) & (bent > limit), 2, level[s])
        level[s] = _held_levels(level[s], contact[s], giving, round(HELD_SECONDS * sig.fps))
    estimates = _uncrossed(feet, estimates, c, sn, contact)
    wl, wr = weight["left"][:, None], weight["right"][:, None]
    count = wl.astype(float) + wr
    centre = np.where(
        count > 0,
        (estimates["left"] * wl + estimates["right"] * wr) / np.maximum(count, 1.0),
        ground,
    )
    return FeetState(contact, near_floor, weight, level, centre, ground, estimates)


def swing_frames(sig: BodySignals, feet: FeetState) -> dict[str, np.ndarray]:
    """Per side, `(frames,)` bool: the frames where that leg does not follow the
    weight. Its foot swings into a step: off the floor in a lift that comes
    down more than PLACE_RADIUS from where it left the floor, or while the
    pelvis travels more than TRAVEL over the floor (the weight goes somewhere: a
    step in place, a weight transfer). Or it is on the floor without the
    weight: once the weight has left it, it rolls off the floor in the swing's
    time or is left behind (Laban2Skel: from the other foot's landing, 0.6 of
    that step), and it lands before the weight arrives. Not a leg gesture (a
    lift that comes down where it rose, the body staying) and not a lift that
    never comes down."""
    out = {}
    n = sig.frame_count
    for s in SIDES:
        off = ~feet.contact[s]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], off.astype(np.int8), [0]])))
        mask = feet.contact[s] & ~feet.weight[s]
        ball = sig.feet[s].toe * [1.0, 0.0, 1.0]
        for a, b in zip(edges[::2], edges[1::2], strict=True):  # lifts, not frames
            if b >= n:
                continue
            lift = max(a - 1, 0)
            moved = np.linalg.norm(ball[b] - ball[lift]) > PLACE_RADIUS
            travelled = np.linalg.norm(feet.ground[b] - feet.ground[lift]) > TRAVEL
            mask[a:b] = moved or travelled
        out[s] = mask
    return out


def jump_give(near: dict[str, np.ndarray], fps: float) -> tuple[np.ndarray, np.ndarray]:
    """How far `(frames,)` metres a jump's legs give (footsteps.flight_heights,
    Laban2Skel's give: the dip into the takeoff and the landing) at each frame,
    from the flights the feet near the floor show, and `(frames,)` bool the
    frames of those gives (a landing's from its first frame on the floor, a
    takeoff's up to its last): the plié a jump takes off from and lands in is
    the jump's own (a notator writes sautés at middle level, its demi-plié
    understood), not a low support."""
    air = ~(near["left"] | near["right"])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], air.astype(np.int8), [0]])))
    runs = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):  # runs, not frames
        seconds = (b - a) / fps
        runs.append((float(a), float(b), min(GRAVITY * seconds * seconds / 8.0, MAX_FLIGHT_RISE)))
    end = float(air.size - 1)
    frames = np.arange(air.size, dtype=float)
    inside = np.zeros(air.size, dtype=bool)
    for t0, t1, _, _, before, after in flight_gives(runs, end):
        inside |= ((frames >= t0 - before) & (frames < t0)) | (
            (frames >= t1) & (frames <= t1 + after)
        )
    return np.maximum(-flight_heights(runs, frames, end), 0.0), inside


def _held_levels(
    level: np.ndarray, contact: np.ndarray, give: np.ndarray, least: int
) -> np.ndarray:
    """`level` `(frames,)` with the frames of a jump's give (`give`, bool) read
    middle that share a contact run with at least `least` frames outside any
    give read low where the nearest of those is: a low support's level is its
    held part's, not its landing's (the legs straighten to meet the floor,
    then sink into the give, which is discounted: a low landing read a short
    middle support, then the low one)."""
    out = level.copy()
    on = contact.astype(np.int8)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], on, [0]])))
    for a, b in zip(edges[::2], edges[1::2], strict=True):  # contact runs, not frames
        idx = np.arange(a, b)
        gave = give[a:b]
        if not gave.any() or np.count_nonzero(~gave) < least:
            continue
        held = idx[~gave]
        moved = idx[gave]
        k = np.clip(np.searchsorted(held, moved), 1, held.size) - 1
        right = np.minimum(k + 1, held.size - 1)
        nearest = np.where(
            np.abs(held[right] - moved) < np.abs(held[k] - moved), held[right], held[k]
        )
        low = (level[moved] == 1) & (level[nearest] == 2)
        out[moved[low]] = 2
    return out


def flights(feet: FeetState) -> list[tuple[int, int]]:
    """The flights: `(takeoff, landing)` frames of every run of frames in which
    neither foot is near the floor (DESIGN.md: a gap in both support columns is
    the body in the air), the takeoff its first frame in the air and the landing
    the first frame a foot is near the floor again. Only runs that begin and end
    inside the motion: one that is still in the air at either end is not a flight
    whose supports the motion shows. Near, not in contact: a foot landing while
    it still slides has ended the flight."""
    air = ~(feet.near["left"] | feet.near["right"])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], air.astype(np.int8), [0]])))
    n = air.size
    return [
        (int(a), int(b))
        for a, b in zip(edges[::2], edges[1::2], strict=True)  # runs, not frames
        if a > 0 and b < n
    ]
