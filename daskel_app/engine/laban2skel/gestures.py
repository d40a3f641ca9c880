"""Poses from part directions: joint rotations that point each segment where its symbol says.

Vectorised over keyframes: every input is a stack of `n` states, every
rotation a stack of `n` rotation matrices `(n, 3, 3)` (made by scipy, chained as
matrix products: see geometry.py). World frame: metres, y up. Part directions come
in the body-facing frame and are turned by the facing (up and down stay global).

Joint limits: elbows and knees bend one way only, by 0 to MAX_BEND; the
wrist bends at most MAX_WRIST from the forearm's line. A target beyond a limit
pulls the segment above it along (a hand pointing back up bends the elbow, a
forearm pointing up raises the upper arm), so the part named by the symbol
always reaches its direction. A limb whose Limb has a `twist_limit` (see
rig.py; off by default) also keeps its upper segment within that twist of its
rest twist, and moves the upper segment, as little as it can, where the hinge
cannot otherwise bend the lower one onto its direction (`reach_within_twist`).

An upper segment near straight up (a leg at place high, where the shortest
swing from rest is undefined) takes its twist from a swing through its open
side (`upper_swing`), and a hinge turned half round turns outward
(`_half_turn_out`); `blend_upper` blends a leg's thigh between two poses
(lifting, lowering) along a path that keeps the knee's facing continuous.

Chains (spine, neck) share their swing unevenly, the lowest joint most, and
twist each joint about its own line (`solve_chain`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from daskel_app.engine.laban2skel.geometry import (
    UP,
    angle_between,
    apply,
    axis_angle_matrix,
    cross,
    dot,
    norm,
    normalize,
    rotvec_matrix,
    signed_angle,
    slerp_vectors,
    swing_matrix,
    swing_rotvec,
    transpose,
)
from daskel_app.engine.laban2skel.rig import Chain, Limb

MAX_BEND = math.radians(150.0)
MAX_WRIST = math.radians(80.0)


@dataclass
class Torso:
    """The body a limb moved by its twist limit keeps its middle and end joints
    out of: a capsule round the segment `low`–`high` `(n, 3)` (world metres,
    from the limb's root joint) of `radius` metres; the limb's segment lengths."""

    low: np.ndarray
    high: np.ndarray
    radius: float
    upper_length: float
    lower_length: float

    def clear(self, upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
        """`(m, k)` bool: with the segments along `upper` `(m, k, 3)` and `lower`
        `(m, 1, 3)` (unit) both joints lie outside the capsule (rows as `low`'s)."""
        middle = self.upper_length * upper
        end = middle + self.lower_length * lower
        a, ab = self.low[:, None], (self.high - self.low)[:, None]
        span = np.maximum(dot(ab, ab), 1e-12)
        out = np.ones(upper.shape[:-1], dtype=bool)
        for point in (middle, end):
            t = np.clip(dot(point - a, ab) / span, 0.0, 1.0)
            out &= norm(point - a - t[..., None] * ab) >= self.radius
        return out


@dataclass
class LimbPose:
    """Local rotation matrices `(n, 3, 3)` of a limb's three joints, and the world
    rotation of its end."""

    root: np.ndarray
    middle: np.ndarray
    end: np.ndarray
    end_world: np.ndarray
    upper: np.ndarray  # the world direction the upper segment reached (n, 3)
    lower: np.ndarray


def stack_limbs(limbs: list[Limb], counts: list[int]) -> Limb:
    """One Limb whose rest directions are rows `(sum(counts), 3)`: `counts[i]`
    rows of `limbs[i]`, in order, so that `solve_limb` solves several limbs in one
    call (each row is solved on its own: the result is that of separate calls)."""

    def rows(name: str) -> np.ndarray:
        pairs = zip(limbs, counts, strict=True)
        return np.concatenate([np.tile(getattr(limb, name), (c, 1)) for limb, c in pairs])

    first = limbs[0]
    return Limb(
        first.root,
        first.middle,
        first.end,
        first.tip,
        rows("upper_rest"),
        rows("lower_rest"),
        rows("end_rest"),
        first.upper_length,
        first.lower_length,
        rows("hinge_rest"),
        first.toe,
        first.twist_limit,
        None if first.open_side is None else rows("open_side"),
        None if first.torso_low is None else rows("torso_low"),
        None if first.torso_high is None else rows("torso_high"),
        first.torso_radius,
    )


def pull_within(parent: np.ndarray, child: np.ndarray, limit: float) -> np.ndarray:
    """`parent` moved toward `child` along their great circle until they are at most
    `limit` radians apart (unchanged where they already are)."""
    angle = angle_between(parent, child)
    over = angle > limit
    if not np.any(over):
        return parent
    out = parent.copy()
    frac = limit / angle[over]
    out[over] = slerp_vectors(child[over], parent[over], frac)
    return out


DRAG_BEND = math.radians(45.0)  # the least bend a limb moved by its twist limit keeps (a cell)
REACH_BENDS = 8  # bends tried between the least and MAX_BEND for a limb moved by its twist limit
REACH_TURNS = 24  # places tried round the lower segment at each
REACH_ZOOMS = 4  # finer grids round the best place found, each a third of the last spacing
REACH_WINDOW = 3  # samples either side of the best place in a finer grid
# radians of the upper segment's move that it is worth to move one unit along the
# limb's open side instead (Limb.open_side: an arm out to its side, not across
# the body; a thigh forward, where the hip bends far, not back): under 1, so a
# limb the hinge still reaches never moves for it
REACH_SIDE = 0.5


def hinge_twist(
    rest_upper: np.ndarray, rest_hinge: np.ndarray, upper: np.ndarray, lower: np.ndarray
) -> np.ndarray:
    """How far `(n,)` radians the upper segment must turn about its own line from
    its rest twist for the middle joint's hinge to bend it onto `lower`.

    rest_upper, rest_hinge: world `(n, 3)` rest direction of the upper segment
    and rest hinge axis (the rest pose, turned with the limb's parent). upper,
    lower: unit world directions `(n, 3)`. The rest twist is the rest pose
    swung (shortest turn) from `rest_upper` onto `upper`; the result is the
    signed angle about `upper` from that pose's hinge to the axis the bend
    needs, in (−π, π]; 0 where the limb is straight."""
    natural = apply(swing_matrix(rest_upper, upper), rest_hinge)
    plane = cross(upper, lower)
    bent = norm(plane) > 1e-6
    return np.where(bent, signed_angle(natural, normalize(plane), upper), 0.0)


def transported_twist(
    rest_upper: np.ndarray, rest_hinge: np.ndarray, upper: np.ndarray, lower: np.ndarray
) -> np.ndarray:
    """hinge_twist for unit stacks that broadcast against each other (`(..., 3)`),
    with no rotation matrix per sample: the shortest turn from `rest_upper`
    onto `upper` carries a vector square to `rest_upper` as parallel transport
    along their great circle does, keeping its parts along the circle and
    along the circle's axis. NaN where `upper` is (nearly) opposite
    `rest_upper` (no one shortest turn); 0 where the limb is straight."""
    c = dot(rest_upper, upper)[..., None]
    ahead_rest = upper - c * rest_upper  # along the circle at rest_upper, length sin
    ahead = c * upper - rest_upper  # along the circle at upper, the same length
    sin = norm(ahead_rest, keepdims=True)
    near = sin < 1e-6
    safe = np.where(near, 1.0, sin)
    axis = cross(rest_upper, ahead_rest) / safe
    natural = dot(rest_hinge, ahead_rest)[..., None] * ahead / (safe * safe)
    natural = natural + dot(rest_hinge, axis)[..., None] * axis
    natural = np.where(near & (c > 0), rest_hinge, natural)
    plane = cross(upper, lower)
    twist = np.arctan2(dot(upper, cross(natural, plane)), dot(natural, plane))
    twist = np.where(norm(plane) > 1e-6, twist, 0.0)
    return np.where((near & (c <= 0))[..., 0], np.nan, twist)


def reach_within_twist(
    rest_upper: np.ndarray,
    rest_hinge: np.ndarray,
    upper: np.ndarray,
    lower: np.ndarray,
    limit: float,
    open_side: np.ndarray | None = None,
    torso: Torso | None = None,
    least_bend: float = DRAG_BEND,
) -> np.ndarray:
    """`upper` `(n, 3)` moved where the hinge bends the limb onto `lower` `(n, 3)`
    with the upper segment twisted at most `limit` radians from its rest twist
    (see hinge_twist); unchanged where it already is.

    A knee or elbow bends one way only, and a thigh or upper arm turns about its
    line only so far: a lower segment pointing where the hinge cannot bend it
    (a shin forward of a hanging thigh, a forearm behind a sideways arm) needs
    the upper segment elsewhere, and the whole limb follows. It moves as little
    as it can: to the place nearest `upper` (less REACH_SIDE radians per unit
    of its reach along `open_side` `(n, 3)`, unit world directions, where
    given) from which the hinge, twisted within the limit, bends the limb onto
    `lower` by at most MAX_BEND and at least `least_bend` (or by as much as
    `upper` is from `lower`, where that is less), so that the limb stays
    visibly bent and the pose reads as the lower part's (a straight limb along
    `lower` is the upper part's symbol); with a `torso` (rows as `upper`'s),
    also with its middle and end joints outside it. The place is found on a
    grid of REACH_BENDS bends × REACH_TURNS places round `lower`, then on
    REACH_ZOOMS finer grids round the best one (to some 0.2°); straight along
    `lower` where no place of the grid will do. Each row is solved on its own.

    Not continuous everywhere: where the hinge would need about half a turn,
    places twisted the two ways are about as near, so neighbouring directions
    of `lower` can give places far apart (a
    forearm swept behind a hanging arm switches from a front to a back place;
    a shin lifted in front of a hanging thigh from a front to a back one).
    `open_side` settles the exact ties only."""
    phi = hinge_twist(rest_upper, rest_hinge, upper, lower)
    over = np.abs(phi) > limit
    if not np.any(over):
        return upper
    rows = np.flatnonzero(over)
    m = rows.size
    start, reach = upper[rows], lower[rows]
    beta = angle_between(start, reach)
    least = np.minimum(least_bend, beta)
    rest_u, rest_h, at = rest_upper[rows, None], rest_hinge[rows, None], reach[:, None]
    # places round `lower`: bent b from it, γ round it (γ = 0 toward `upper`)
    side = normalize(start - dot(start, reach)[:, None] * reach)
    other = cross(reach, side)
    cos_beta, sin_beta = np.cos(beta)[:, None], np.sin(beta)[:, None]
    toward = None if open_side is None else REACH_SIDE * open_side[rows, None]
    body = None
    if torso is not None:
        body = Torso(
            torso.low[rows], torso.high[rows], torso.radius, torso.upper_length, torso.lower_length
        )

    def place(b: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Unit directions `(m, k, 3)` at bends b and turns g `(m, k)`."""
        ring = np.cos(g)[..., None] * side[:, None] + np.sin(g)[..., None] * other[:, None]
        return np.cos(b)[..., None] * at + np.sin(b)[..., None] * ring

    def cost(b: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Radians from `upper` (less the open side's worth), `(m, k)`; inf where
        the hinge cannot bend the limb onto `lower` from there within the limit."""
        u = place(b, g)
        twist = transported_twist(rest_u, rest_h, u, at)
        near = np.cos(b) * cos_beta + np.sin(b) * sin_beta * np.cos(g)
        out = np.arccos(np.clip(near, -1.0, 1.0))
        if toward is not None:
            out = out - dot(u, toward)
        ok = np.abs(twist) <= limit
        if body is not None:
            ok &= body.clear(u, at)
        return np.where(ok, out, np.inf)

    every = np.arange(m)
    step_b = ((MAX_BEND - least) / (REACH_BENDS - 1))[:, None]
    step_g = 2.0 * np.pi / REACH_TURNS
    b = np.repeat(least[:, None] + step_b * np.arange(REACH_BENDS), REACH_TURNS, axis=1)
    g = np.tile(np.linspace(-np.pi, np.pi, REACH_TURNS, endpoint=False), (m, REACH_BENDS))
    f = cost(b, g)
    pick = np.argmin(f, axis=1)
    found = np.isfinite(f[every, pick])
    best_b, best_g = b[every, pick], g[every, pick]
    offsets = np.arange(-REACH_WINDOW, REACH_WINDOW + 1) / REACH_WINDOW
    ob, og = (x.ravel()[None] for x in np.meshgrid(offsets, offsets, indexing="ij"))
    for _ in range(REACH_ZOOMS):
        b = np.clip(best_b[:, None] + ob * step_b, least[:, None], MAX_BEND)
        g = best_g[:, None] + og * step_g
        pick = np.argmin(cost(b, g), axis=1)
        best_b, best_g = b[every, pick], g[every, pick]
        step_b, step_g = step_b / REACH_WINDOW, step_g / REACH_WINDOW
    u = normalize(place(best_b[:, None], best_g[:, None])[:, 0])
    out = upper.copy()
    out[rows] = np.where(found[:, None], u, reach)
    return out


# within these radians of its parent's up an upper segment swings through its
# open side (`upper_swing`): all of it within the first, none beyond the second
OVERHEAD = (math.radians(10.0), math.radians(30.0))
# the open side's turn about up that `upper_swing` swings through, for a limb whose
# open side leans to +x (a left leg; mirrored for -x): its two seams then lie
# between the eight compass directions (see upper_swing)
OVERHEAD_YAW = math.radians(15.0)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles `(n,)` radians wrapped into [−π, π)."""
    return np.mod(angle + np.pi, 2.0 * np.pi) - np.pi


def upper_swing(
    rest_upper: np.ndarray, upper: np.ndarray, front: np.ndarray | None, up: np.ndarray
) -> np.ndarray:
    """The rotations `(n, 3, 3)` that carry the rest pose's upper segment from
    `rest_upper` onto `upper` (unit directions `(n, 3)`, as `up` `(n, 3)`, the
    parent's up), its twist left at rest: the shortest swing, except near up.

    Near the opposite of `rest_upper` (a leg's is up, 4° to the side) the
    shortest swing is undefined, and round it its twist turns twice round
    the line: a leg passing place high from forward to the side turned its
    thigh some 90° in a few frames. Within OVERHEAD[0] of `up` the segment
    swings from rest onto `front`'s part square to `rest_upper` first (turned
    by OVERHEAD_YAW), then the shortest way onto `upper`: smooth there (a leg
    raised forward to place high and lowered to the side turns continuously,
    and place high's pose does not depend on rounding). Between OVERHEAD[0]
    and OVERHEAD[1] its twist eases back to the shortest swing's (a smoothstep
    of the angle from up, the twist between them followed outward from the
    inner circle), so every direction further than OVERHEAD[1] from up keeps
    the shortest swing (the twist Skel2Laban reads is undefined within 30° of
    the opposite: body._twist_of). Two twice-round turns cannot be eased into
    each other everywhere: along two lines out from up (its seams) the twist
    jumps; OVERHEAD_YAW puts them at least 19° from the eight compass
    directions, along which the leg comes and goes. Rows whose `front` is
    (nearly) along `rest_upper` (an arm's open side), or None, keep the
    shortest swing."""
    s = swing_matrix(rest_upper, upper)
    if front is None:
        return s
    square = front - dot(front, rest_upper)[:, None] * rest_upper
    near = (dot(up, upper) > math.cos(OVERHEAD[1])) & (norm(square) > 0.5)
    if not np.any(near):
        return s
    rest, u, c = rest_upper[near], upper[near], up[near]
    lean = -np.sign(dot(cross(c, rest), square[near]))  # +1 for a left leg, -1 for a right
    m = apply(axis_angle_matrix(c, lean * OVERHEAD_YAW), normalize(square[near]))
    m = normalize(m - dot(m, rest)[:, None] * rest)

    def twist_to_via(v: np.ndarray) -> np.ndarray:
        """The twist `(k,)` about `v` from the shortest swing onto `v` to the one through m."""
        via = swing_matrix(m, v) @ swing_matrix(rest, m)
        return signed_angle(apply(swing_matrix(rest, v), m), apply(via, m), v)

    out_from_up = u - dot(u, c)[:, None] * c
    out_from_up = np.where(norm(out_from_up, keepdims=True) > 1e-9, out_from_up, m)
    inner = math.cos(OVERHEAD[0]) * c + math.sin(OVERHEAD[0]) * normalize(out_from_up)
    h_in = twist_to_via(inner)
    h = h_in + _wrap(twist_to_via(u) - h_in)
    away = angle_between(c, u)
    f = np.clip((OVERHEAD[1] - away) / (OVERHEAD[1] - OVERHEAD[0]), 0.0, 1.0)
    out = s.copy()
    out[near] = axis_angle_matrix(u, f * f * (3.0 - 2.0 * f) * h) @ s[near]
    return out


# A hinge that must turn (nearly) half round from rest turns this much short of
# it, outward (`_half_turn_out`)
HALF_TURN_SHORT = math.radians(1.0)
# radians: a hinge turn this close to half a turn is half a turn, either way
# alike but for rounding (`_half_turn_way`)
HALF_TURN_TIE = 1e-6


def outward_turn(rest_upper: np.ndarray, front: np.ndarray, up: np.ndarray) -> np.ndarray:
    """`(n,)` +1 or −1: the sign of a turn about the upper segment's line (from
    its root) that turns the hinge's facing out, toward the side the rest line
    leans to from `up` (a leg's, out from the body: a left thigh turned this
    way turns its knee left); 0 for a limb whose rest line does not lean or
    whose `front` is along it (an arm). All `(n, 3)`."""
    lean = rest_upper - dot(rest_upper, up)[:, None] * up
    return np.sign(dot(cross(rest_upper, front), lean))


def _half_turn_out(phi: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Hinge twists `phi` `(n,)` (−π, π] within HALF_TURN_SHORT of a half turn
    either way made `outward`'s half turn less HALF_TURN_SHORT (rows where
    `outward` is 0 unchanged).

    A lower segment straight ahead of a hanging upper one (a shin forward, or
    up, in front of a hanging thigh) needs the hinge turned exactly half round,
    which rounding made either way from keyframe to keyframe, so the slerp
    from the pose before took either way too, and the blend onto the floor
    (`blend_upper`) could not tell. Now it is always outward, and the lower
    segment's direction is at most HALF_TURN_SHORT off (well within the
    5° every symbol is reached to); the twist jumps by at most twice that
    where a twist turning in reaches the half turn."""
    out = phi * outward
    near = (np.abs(out) > np.pi - HALF_TURN_SHORT) & (outward != 0)
    return np.where(near, outward * (np.pi - HALF_TURN_SHORT), phi)


def _hinge_turn(
    upper: np.ndarray,
    lower: np.ndarray,
    rest_upper: np.ndarray,
    rest_hinge: np.ndarray,
    front: np.ndarray | None,
    up: np.ndarray,
    limit: float | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The turn `(n,)` about `upper` from its natural hinge to the bend plane
    of `upper` and `lower` `(n, 3)`, as solve_limb takes it, and the upper
    segment's swing `(n, 3, 3)` from its rest line (`upper_swing`)."""
    s = upper_swing(rest_upper, upper, front, up)
    natural_hinge = apply(s, rest_hinge)
    plane = cross(upper, lower)
    bent = norm(plane) > 1e-6
    phi = np.where(bent, signed_angle(natural_hinge, normalize(plane), upper), 0.0)
    if limit is not None:
        phi = np.clip(phi, -limit, limit)
    if front is not None:
        phi = _half_turn_out(phi, outward_turn(rest_upper, front, up))
    return phi, s


# a following lower segment turns its hinge toward the plane its end's limit
# will pull it in over the last this much of the end's bend before the limit
TURN_AHEAD = math.radians(40.0)
# ... less of it as the end comes within the second of these radians of
# opposite the upper segment, none within the first
TURN_AHEAD_OPPOSITE = (math.radians(10.0), math.radians(30.0))


def _turn_ahead(
    upper: np.ndarray,
    end: np.ndarray,
    rest_upper: np.ndarray,
    rest_hinge: np.ndarray,
    front: np.ndarray | None,
    up: np.ndarray,
    limit: float | None,
    toward: np.ndarray,
    end_limit: float,
) -> np.ndarray:
    """The turn `(n,)` about `upper` of the hinge of a limb whose lower segment
    follows the upper one (straight, or bent about its natural hinge by an
    arc; `(n, 3)` unit directions) while its end turns to `end`: onto the
    plane of `upper` and `end`, in which the end's limit pulls the lower
    segment once the end's bend from the upper segment's line (the straight
    limb's) passes `end_limit` radians, taken as that bend comes within
    TURN_AHEAD of the limit (smoothstep), and all of it from the limit on.

    A straight limb's hinge has no plane: the pull's first degree of bend
    asked for the whole turn at once (a hand bent back under a raised arm
    turned the upper arm 108° in a frame), and a pull against an arc's bend
    took the elbow through straight, its plane reversing (108° too). Turned
    ahead, the straight limb spins about its own line and a bent one's lower
    segment swings round it, and the pull bends the elbow further in the plane
    it is in. An end bent less than the limit from the upper segment's line
    needs none: the pull, if the arc's bend makes one, stops short of that
    line; nor does one (nearly) opposite it (TURN_AHEAD_OPPOSITE)."""
    target, _ = _hinge_turn(upper, end, rest_upper, rest_hinge, front, up, limit)
    target = _half_turn_way(target, upper, end, toward)
    bent = angle_between(upper, end)
    f = np.clip((bent - (end_limit - TURN_AHEAD)) / TURN_AHEAD, 0.0, 1.0)
    # an end (near) opposite the upper segment has no one plane with it, and
    # the pull from the bent lower segment bends that further in its own plane
    lo, hi = TURN_AHEAD_OPPOSITE
    g = np.clip((np.pi - bent - lo) / (hi - lo), 0.0, 1.0)
    return target * (f * f * (3.0 - 2.0 * f)) * (g * g * (3.0 - 2.0 * g))


def _near_ref(
    phi: np.ndarray,
    ref: tuple[np.ndarray, np.ndarray],
    rest_upper: np.ndarray,
    rest_hinge: np.ndarray,
    front: np.ndarray | None,
    up: np.ndarray,
    limit: float | None,
    toward: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """`phi` `(n,)` plus whole turns, to within half a turn of the hinge turn
    of the reference pose `ref` (upper and lower directions `(n, 3)`, NaN rows:
    none, left as they are), taken in this row's parent frame; and `(n,)` bool,
    the rows whose reference pose is straight (it has no bend plane: a lower
    arm written the way its upper arm goes)."""
    ref_upper, ref_lower = ref
    straight = np.zeros(phi.shape, dtype=bool)
    rows = np.flatnonzero(~np.isnan(ref_upper[:, 0]) & ~np.isnan(ref_lower[:, 0]))
    if rows.size == 0:
        return phi, straight
    u, w = normalize(ref_upper[rows]), normalize(ref_lower[rows])
    side = None if front is None else front[rows]
    target, _ = _hinge_turn(u, w, rest_upper[rows], rest_hinge[rows], side, up[rows], limit)
    target = _half_turn_way(target, u, w, toward[rows])
    out = phi.copy()
    out[rows] = target + np.remainder(phi[rows] - target + np.pi, 2 * np.pi) - np.pi
    straight[rows] = norm(cross(u, w)) <= 1e-6
    return out, straight


def _half_turn_way(
    phi: np.ndarray, upper: np.ndarray, lower: np.ndarray, toward: np.ndarray
) -> np.ndarray:
    """`phi` `(n,)`, with each (near) half turn about `upper` taken the way
    that swings `lower` halfway through the side nearer `toward` `(n, 3)`.

    Half a turn either way is the same pose, and which way `signed_angle`
    gives is rounding's choice; a share of it (`solve_limb`'s hinge_share)
    is not. An arm out to the side whose forearm turns back goes by up, a
    hanging one's by its own side, not through the body."""
    half = np.abs(phi) > np.pi - HALF_TURN_TIE
    if not np.any(half):
        return phi
    rows = np.flatnonzero(half)
    # halfway the positive way: lower turned by −π/2 about upper (the taken
    # share minus phi); the negative way: by +π/2
    quarter = axis_angle_matrix(upper[rows], np.full(rows.size, -np.pi / 2))
    plus = dot(apply(quarter, lower[rows]), toward[rows])
    minus = dot(apply(transpose(quarter), lower[rows]), toward[rows])
    out = phi.copy()
    out[rows] = np.where(plus >= minus, 1.0, -1.0) * np.abs(phi[rows])
    return out


def _twist_matrix(axis: np.ndarray, angle: np.ndarray | None) -> np.ndarray | None:
    """Rotation matrices about `axis` by `angle` radians, or None where no row
    turns (a product with an exact identity would change nothing)."""
    if angle is None or not np.any(angle):
        return None
    return axis_angle_matrix(axis, angle)


def _shares(k: int) -> np.ndarray:
    """The part `(k,)` of a chain's swing each of its k joints takes, base first:
    k, k − 1, …, 1 over their sum (the lowest joint, which stands for the fold at
    the hips as well, bends most). Even shares curl the chain: its line is the
    mean of its segments, so its top overshoots the line (by 45° for a torso
    45° below the horizontal, whose chest then pointed straight down and whose
    upright head needed half a turn of neck, which flipped); with these the
    top overshoots by 30°."""
    weights = np.arange(k, 0, -1, dtype=float)
    return weights / weights.sum()


def solve_chain(
    chain: Chain,
    parent_world: np.ndarray,
    target: np.ndarray,
    twist: np.ndarray,
    rest: np.ndarray,
) -> tuple[list[np.ndarray], np.ndarray]:
    """Spread a swing and a twist over a chain of joints (spine, neck).

    parent_world: `(n, 3, 3)` world rotations of the chain's parent.
    target: world directions `(n, 3)` of the chain's line (base → tip).
    twist: radians `(n,)` about that line, clockwise seen from its tip.
    rest: `(joints, 3)` rest positions of the skeleton. Returns the local
    rotation matrices of each joint and the world rotation of the last one.
    """
    n = target.shape[0]
    k = len(chain.joints)
    target = normalize(target)
    twist = np.broadcast_to(np.asarray(twist, dtype=float), (n,))
    line_rest = apply(parent_world, chain.rest)
    swing_rv = swing_rotvec(line_rest, target)
    # joint i turns about its own line by i/k of the twist (about the rest line,
    # before the swing: a twist moves no segment off the chain's line, where a
    # twist about the target line swung the lower joints' segments round it and
    # dropped a bent-down torso's shoulder), then swings the chain by the first
    # i of _shares. The twist is shared as an angle, so a whole turn stays whole.
    fractions = np.arange(1, k + 1) / k
    shares = np.cumsum(_shares(k))
    swings = rotvec_matrix(swing_rv[None] * shares[:, None, None])
    if np.any(twist):
        twist_rv = normalize(line_rest)[None] * (-twist[None, :, None] * fractions[:, None, None])
        swings = swings @ rotvec_matrix(twist_rv)
    worlds = [parent_world]
    for i in range(k):
        worlds.append(swings[i] @ parent_world)
    locals_ = [transpose(worlds[i]) @ worlds[i + 1] for i in range(k)]
    # the spine's offsets need not be collinear: turn the first joint until the
    # line's end is exactly on target
    # (each row stops on its own, so a pose never depends on the others solved with it)
    for _ in range(12):
        actual = normalize(_chain_line(chain, parent_world, locals_, rest))
        off = angle_between(actual, target) >= 1e-10
        if not np.any(off):
            break
        fixed = transpose(parent_world) @ swing_matrix(actual, target) @ parent_world @ locals_[0]
        first = locals_[0].copy()
        first[off] = fixed[off]
        locals_[0] = first
    world = parent_world
    for r in locals_:
        world = world @ r
    return locals_, world


def _chain_line(
    chain: Chain, parent_world: np.ndarray, locals_: list[np.ndarray], rest: np.ndarray
) -> np.ndarray:
    """World vector `(n, 3)` from the chain's base to its tip."""
    joints = chain.joints
    line = apply(parent_world, rest[joints[0]] - rest[chain.base])
    world = parent_world
    for i, j in enumerate(joints):
        world = world @ locals_[i]
        nxt = rest[joints[i + 1]] if i + 1 < len(joints) else chain.tip
        line = line + apply(world, nxt - rest[j])
    return line


def _bent_on(
    rest_upper: np.ndarray,
    rest_hinge: np.ndarray,
    upper: np.ndarray,
    front: np.ndarray | None,
    up: np.ndarray,
    bend: np.ndarray | None,
) -> np.ndarray:
    """The direction `(n, 3)` of a lower segment following the upper one
    (unit `(n, 3)`, world; the rest lines and `front`, `up` as in solve_limb)
    bent `bend` `(n,)` radians (or None: none) about its natural hinge."""
    if bend is None or not np.any(bend):
        return upper
    hinge = apply(upper_swing(rest_upper, upper, front, up), rest_hinge)
    return apply(axis_angle_matrix(hinge, np.clip(bend, 0.0, MAX_BEND)), upper)


def solve_limb(
    limb: Limb,
    parent_world: np.ndarray,
    upper: np.ndarray,
    lower: np.ndarray | None,
    end: np.ndarray | None,
    *,
    bend: np.ndarray | None = None,
    upper_twist: np.ndarray | None = None,
    lower_twist: np.ndarray | None = None,
    end_twist: np.ndarray | None = None,
    end_limit: float | None = MAX_WRIST,
    end_world: np.ndarray | None = None,
    hinge_share: np.ndarray | None = None,
    hinge_ref: tuple[np.ndarray, np.ndarray] | None = None,
) -> LimbPose:
    """Rotations of a limb whose segments point along world directions.

    parent_world: `(n, 3, 3)` world rotations of the limb's parent.
    upper: `(n, 3)` root → middle direction. lower: `(n, 3)` middle → end, or
    None (or NaN rows) to follow the upper segment bent by `bend` radians about
    its natural hinge. end: `(n, 3)` end → tip (the hand), or None (or NaN
    rows) to continue the lower segment as at rest. Twists: radians `(n,)`
    about each segment's own line. end_limit: the most the end may bend from
    the lower segment's line (None: no limit, and no pull). end_world: `(n, 3,
    3)` the end joint's world rotation, when it is known whole (a foot flat on
    the floor); it overrides `end`. The limb's rest directions may be rows
    `(n, 3)` (`stack_limbs`). The upper segment's twist is limited by
    `limb.twist_limit` (reach_within_twist), except with `end_world`: a limb
    whose end is pinned is placed by the IK, which keeps its knee toward its
    pole, and moving its upper segment would move the pinned end.

    hinge_share: `(n,)` 0–1, how much of the turn about the upper segment's
    line that its bend plane asks for the limb takes (None: all of it); the
    lower segment turns round that line with the rest, onto the plane taken.
    A lower segment leaving its limb's line (an elbow bending from straight)
    has a bend plane from its first frame, however little it bends, and one
    needing the upper arm turned half round turned it so in that frame: a
    share growing with the bend's progress (`1 −` the track's following
    weight) turns it as the elbow bends, and fully at the symbol's end.
    hinge_ref: `(n, 3)` upper and lower directions (NaN rows: none) of the
    pose where the share is all (the blend's end): the turn is taken within
    half a turn of that pose's, so that a turn passing half a turn while the
    share grows (the upper segment moving too) does not jump a share of a
    whole turn.
    """
    n = upper.shape[0]
    upper = normalize(upper)
    rest_upper = apply(parent_world, limb.upper_rest)
    rest_hinge = apply(parent_world, limb.hinge_rest)
    front = None if limb.open_side is None else apply(parent_world, limb.open_side)
    up = apply(parent_world, UP)
    toward = up + rest_upper  # which way a half turn about `upper` goes (_half_turn_way)
    limit = limb.twist_limit if end_world is None else None
    free_end = None if end is None else np.isnan(end).any(axis=-1)
    pulls = end is not None and end_limit is not None and not np.all(free_end)
    ahead = None  # rows whose following lower segment turns ahead, and their turn

    def turn_ahead(rows: np.ndarray) -> np.ndarray:  # `_turn_ahead` of these rows
        side = None if front is None else front[rows]
        args = (rest_hinge[rows], side, up[rows], limit, toward[rows], end_limit)
        return _turn_ahead(upper[rows], normalize(end[rows]), rest_upper[rows], *args)

    following = None  # the rows whose lower segment follows the upper one
    if lower is None or np.isnan(lower).any():
        following = np.ones(n, dtype=bool) if lower is None else np.isnan(lower).any(axis=-1)
        follow = _bent_on(rest_upper, rest_hinge, upper, front, up, bend)
        if pulls and np.any(following & ~free_end):
            # the lower segment swung round the upper one toward its end's plane
            rows = np.flatnonzero(following & ~free_end)
            u, f = upper[rows], np.broadcast_to(follow, upper.shape)[rows]
            ahead = rows, turn_ahead(rows)
            follow = np.array(follow, dtype=float)  # a copy (it may be `upper`)
            follow[rows] = apply(axis_angle_matrix(u, ahead[1]), f)
        if lower is None:
            lower = follow
        else:
            lower = np.where(following[:, None], follow, lower)
    lower = normalize(lower)
    leaving = None  # rows whose lower segment blends away from following, and that turn
    if pulls and hinge_share is not None:
        # a lower segment leaving its limb (or coming back) starts its blend from
        # the turn it had following (and ends it there): none of its own plane's
        # turn but the one the end's plane asked for (_turn_ahead), the rest as
        # it blends (else that turn dropped to none at the blend's first frame)
        blending = ~free_end & (np.clip(hinge_share, 0.0, 1.0) < 1.0)
        if following is not None:
            blending &= ~following
        if np.any(blending):
            rows = np.flatnonzero(blending)
            leaving = rows, turn_ahead(rows)
    way = lower  # a half turn goes the way that swings this through `toward`
    if pulls:
        e = normalize(np.where(free_end[:, None], lower, end))
        if ahead is not None:
            way = lower.copy()
            way[ahead[0]] = e[ahead[0]]
        lower = pull_within(lower, e, end_limit)
    upper = pull_within(upper, lower, MAX_BEND)
    if limit is not None:
        side = None if limb.open_side is None else apply(parent_world, limb.open_side)
        torso = None
        if limb.torso_low is not None and limb.torso_high is not None:
            torso = Torso(
                apply(parent_world, limb.torso_low),
                apply(parent_world, limb.torso_high),
                limb.torso_radius,
                limb.upper_length,
                limb.lower_length,
            )
        upper = reach_within_twist(rest_upper, rest_hinge, upper, lower, limit, side, torso)
    phi, s = _hinge_turn(upper, lower, rest_upper, rest_hinge, front, up, limit)
    if ahead is not None:
        # a straight limb has no bend plane: its hinge is where it turned ahead
        rows, turn = ahead
        straight = norm(cross(upper[rows], lower[rows])) <= 1e-6
        phi[rows[straight]] = turn[straight]
    if hinge_share is not None:
        phi = _half_turn_way(phi, upper, way, toward)
        share = np.clip(hinge_share, 0.0, 1.0)
        if hinge_ref is not None:
            phi, straight = _near_ref(
                phi, hinge_ref, rest_upper, rest_hinge, front, up, limit, toward
            )
            # a blend that ends straight takes none of the turn: its bend on the
            # way (the lower arm running ahead of its limb) goes the hinge's way
            share = np.where(straight, 0.0, share)
        # the plane turned by only a share of phi, and the lower segment with it
        taken = phi * share
        if leaving is not None:
            rows, turn = leaving
            taken[rows] += (1.0 - share[rows]) * turn
        lower = apply(axis_angle_matrix(upper, taken - phi), lower)
        phi = taken
    twist_u = phi if upper_twist is None else phi - upper_twist
    root_world = s @ parent_world
    turn = _twist_matrix(upper, twist_u)
    if turn is not None:
        root_world = turn @ root_world
    root_local = transpose(parent_world) @ root_world
    # the middle joint: swing in the root's frame from the rest lower line to the target
    lower_local = apply(transpose(root_world), lower)
    lower_rest = np.broadcast_to(limb.lower_rest, (n, 3))
    mid_local = swing_matrix(lower_rest, lower_local, hint=limb.hinge_rest)
    turn = _twist_matrix(lower_rest, None if lower_twist is None else -lower_twist)
    if turn is not None:
        mid_local = mid_local @ turn
    mid_world = root_world @ mid_local
    if end_world is not None:
        end_local = transpose(mid_world) @ end_world
    elif end is None or np.all(free_end):
        end_local = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    else:
        rest_end = np.broadcast_to(limb.end_rest, (n, 3))
        end_dir = apply(transpose(mid_world), np.where(free_end[:, None], 0.0, end))
        end_dir = np.where(free_end[:, None], rest_end, end_dir)
        end_local = swing_matrix(rest_end, normalize(end_dir))
    end_rest = np.broadcast_to(limb.end_rest, (n, 3))
    turn = _twist_matrix(end_rest, None if end_twist is None else -end_twist)
    if turn is not None:
        end_local = end_local @ turn
    return LimbPose(root_local, mid_local, end_local, mid_world @ end_local, upper, lower)


# A far swing between two poses of an upper segment (from more than the first of
# these radians apart, fully by the second) bends its way, by up to FAR_LEAN,
# toward under the line it swings to (down, square to that line) and toward
# the limb's open side (FAR_FRONT of it, square to that line too)
# (`blend_upper`): a leg high behind lowered onto a leg stepping forward comes
# down under the body, and one at place high (where under is nowhere) comes
# down in front, not whichever way noise says. Near-opposite lines leave the
# bisector of their short way at the mercy of a few degrees' wobble.
FAR_SWING = (math.radians(150.0), math.radians(170.0))
FAR_LEAN = 0.3
FAR_FRONT = 0.5
# `blend_upper`'s twist is taken in the turn round its segment centred this far
# outward (`outward_turn`): a half turn (a knee turned back) is undone the way
# `solve_limb` made it, outward (`_half_turn_out`), with room either side
HALF_TURN_OUT = math.pi / 8.0


def _twist_from(section: np.ndarray, pose: np.ndarray, line: np.ndarray) -> np.ndarray:
    """The twist `(n,)` radians in (−π, π] about `line` `(n, 3)` from rotations
    `section` to `pose` `(n, 3, 3)`, which carry the same vector onto `line`."""
    rel = Rotation.from_matrix(pose @ transpose(section), assume_valid=True).as_rotvec()
    return dot(rel, line)


def blend_upper(
    a: np.ndarray,
    b: np.ndarray,
    w: np.ndarray,
    rest_upper: np.ndarray,
    front: np.ndarray,
    up: np.ndarray,
) -> np.ndarray:
    """Rotations `(n, 3, 3)` a fraction `w` `(n,)` of the way from an upper
    segment's (a thigh's) local rotations `a` to `b` `(n, 3, 3)`, along a path
    that keeps the hinge's facing continuous from frame to frame: the segment
    swings from `a`'s line to `b`'s, carrying `a`'s pose with it, and turns
    about its own line by `w` of the twist that pose still differs from `b` by.

    The shortest turn from `a` to `b` (a slerp) is undefined where they are
    half a turn apart, by swing (a leg at place high coming down onto a
    standing leg) or by twist (a shin forward of a hanging thigh turns the
    knee back), and neighbouring frames then took opposite ways. Here the
    swing goes through a waypoint, the bisector of the two lines, leaned
    (FAR_SWING, FAR_LEAN) where they are far apart toward under `b`'s line
    and toward `front` (`(n, 3)` unit, the segment's parent's frame: a leg's
    open side), so that near-opposite lines agree on a way round. The
    twist is the turn about `b`'s line from `a` so swung to `b`, taken within
    half a turn of HALF_TURN_OUT outward (`outward_turn` of `front` and `up`
    `(n, 3)`, the parent's up), not within half a turn of none: so a knee the
    gesture turned back (half a turn, always outward: `_half_turn_out`) turns
    back and forth the outward way, however `a` wobbles, and only a twist
    inward of more than 157.5° is taken the other way. `rest_upper` `(n, 3)`:
    the segment's rest line (a and b carry it onto their lines). w = 0 gives
    `a`, w = 1 `b`."""
    ua, ub = apply(a, rest_upper), apply(b, rest_upper)
    theta = angle_between(ua, ub)
    f = np.clip((theta - FAR_SWING[0]) / (FAR_SWING[1] - FAR_SWING[0]), 0.0, 1.0)
    lean = FAR_LEAN * f * f * (3.0 - 2.0 * f)
    toward = FAR_FRONT * front - up
    toward = toward - dot(toward, ub)[:, None] * ub
    way = normalize(ua + ub + lean[:, None] * toward)
    s1, s2 = swing_rotvec(ua, way), swing_rotvec(way, ub)
    l1, l2 = norm(s1), norm(s2)
    carried = rotvec_matrix(s2) @ rotvec_matrix(s1) @ a  # a swung onto b's line
    centre = HALF_TURN_OUT * outward_turn(rest_upper, front, up)
    twist = centre + _wrap(_twist_from(carried, b, ub) - centre)
    s = w * (l1 + l2)
    first = s <= l1
    t1 = np.where(first, np.divide(s, l1, out=np.zeros_like(s), where=l1 > 1e-12), 1.0)
    t2 = np.where(first, 0.0, np.divide(s - l1, l2, out=np.zeros_like(s), where=l2 > 1e-12))
    path = rotvec_matrix(s2 * t2[:, None]) @ rotvec_matrix(s1 * t1[:, None])
    return axis_angle_matrix(apply(path, ua), w * twist) @ path @ a
