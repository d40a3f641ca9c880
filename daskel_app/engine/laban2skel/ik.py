"""Inverse kinematics for the leg (and arm) chains: FABRIK, then a position-based
dynamics correction where FABRIK fails or breaks a joint limit (DASKEL Algorithm 1).

Vectorised over frames: a chain is `(n, joints, 3)` world positions, metres.

FABRIK (Aristidou and Lasenby) alternates a backward pass from the target and
a forward pass from the fixed root, keeping every bone's length. A pole
direction picks the plane the middle joint bends in (knees forward, elbows
back), so a two-bone chain has one answer and the hinge bends one way only.

The correction minimises, by Newton iterations, the distance energy
E_d = Σ k_d (|x_i − x_j| − l_ij)² of DASKEL's equation 1 and the bending
energy E_b = k_b (θ − θ_limit)² for a hinge bent past its limit (equation 2),
plus a soft pull of the end joint toward the target.
"""

from __future__ import annotations

import numpy as np

from daskel_app.engine.laban2skel.geometry import cross, norm, normalize

FABRIK_ITERATIONS = 12
FABRIK_TOLERANCE = 1e-6
PBD_ITERATIONS = 20
STRAIGHT = 1e-9  # a hinge bent less than this (radians) is straight
K_DISTANCE = 1.0
K_BENDING = 0.5
K_TARGET = 0.2


def fabrik(
    chain: np.ndarray,
    target: np.ndarray,
    lengths: np.ndarray,
    pole: np.ndarray | None = None,
    iterations: int = FABRIK_ITERATIONS,
    tolerance: float = FABRIK_TOLERANCE,
) -> tuple[np.ndarray, np.ndarray]:
    """Solve `chain` `(n, k, 3)` so its end reaches `target` `(n, 3)`.

    lengths: `(k − 1,)` bone lengths, or `(n, k − 1)` (one chain a row). pole:
    `(n, 3)` direction toward which the middle joints bend. Returns the solved
    chain and a `(n,)` bool: reached within `tolerance` metres. Each row is
    solved on its own (a two-bone chain with a pole ends on the exact answer,
    however many passes the batch took).
    """
    x = np.array(chain, dtype=float)
    n, k, _ = x.shape
    lengths = np.broadcast_to(np.asarray(lengths, dtype=float), (n, k - 1))
    root = x[:, 0].copy()
    total = lengths.sum(axis=-1)
    if pole is not None:
        # start from a bend toward the pole, so the passes settle on that side
        x[:, 1:-1] += (0.05 * total)[:, None, None] * normalize(pole)[:, None, :]
    reach = norm(target - root)
    far = reach >= total
    # out of reach: straighten toward the target
    if np.any(far):
        d = normalize(target[far] - root[far])
        cum = np.concatenate([np.zeros((n, 1)), np.cumsum(lengths, axis=-1)], axis=-1)[far]
        x[far] = root[far][:, None, :] + d[:, None, :] * cum[:, :, None]
    near = ~far
    if pole is not None and k == 3:
        # a two-bone chain bending toward a pole has one answer within reach, and
        # the passes below end on it whatever they did: their last step puts the
        # end on the target and the middle joint where both bone lengths hold on
        # the pole's side, from the root and the target alone. So it is placed
        # at once (bit for bit what the passes give, without their cost)
        if np.any(near):
            y = x[near]
            y[:, -1] = target[near]
            x[near] = _into_pole_plane(y, pole[near], lengths[near])
        reached = norm(x[:, -1] - target) < max(tolerance, 1e-5)
        return x, reached
    if np.any(near):
        y = x[near]
        t = target[near]
        r = root[near]
        bones = lengths[near]
        for _ in range(iterations):
            y[:, -1] = t
            for i in range(k - 2, -1, -1):
                y[:, i] = y[:, i + 1] + normalize(y[:, i] - y[:, i + 1]) * bones[:, i, None]
            y[:, 0] = r
            for i in range(1, k):
                y[:, i] = y[:, i - 1] + normalize(y[:, i] - y[:, i - 1]) * bones[:, i - 1, None]
            if pole is not None and k == 3:
                y = _into_pole_plane(y, pole[near], bones)
            if np.all(norm(y[:, -1] - t) < tolerance):
                break
        if pole is not None and k == 3:
            # the last pass leaves the end within tolerance; put it on the target
            # and the knee where both bone lengths hold exactly
            y[:, -1] = t
            y = _into_pole_plane(y, pole[near], bones)
        x[near] = y
    reached = norm(x[:, -1] - target) < max(tolerance, 1e-5)
    return x, reached


def _into_pole_plane(y: np.ndarray, pole: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Put a two-bone chain's middle joint on the pole's side of the root–end line,
    at the bone lengths (the exact two-bone answer once the end is at reach).
    lengths: `(2,)` or `(n, 2)`."""
    lengths = np.broadcast_to(lengths, (y.shape[0], 2))
    out = y.copy()
    out[:, 1] = _middle_in_pole_plane(y, pole, lengths)
    return out


def _middle_in_pole_plane(y: np.ndarray, pole: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """`_into_pole_plane`'s middle joints `(n, 3)`; lengths `(n, 2)`."""
    a, c = y[:, 0], y[:, 2]
    axis = c - a
    dist = np.sqrt(np.add.reduce(axis * axis, axis=-1, keepdims=True))  # norm, kept
    u = np.divide(axis, dist, out=np.zeros_like(axis), where=dist > 1e-12)  # normalize
    dist = dist[:, 0]
    l1, l2 = lengths[:, 0], lengths[:, 1]
    d = np.clip(dist, 1e-9, l1 + l2)
    along = (l1 * l1 - l2 * l2 + d * d) / (2 * d)
    height = np.sqrt(np.clip(l1 * l1 - along * along, 0.0, None))
    side = pole - np.add.reduce(pole * u, axis=-1, keepdims=True) * u
    side = normalize(side)
    return a + u * along[:, None] + side * height[:, None]


def hinge_angle(chain: np.ndarray, pole: np.ndarray) -> np.ndarray:
    """Signed bend (radians) of a two-bone chain's middle joint: positive when the
    middle joint stands out from the root–end line toward the pole."""
    add = np.add.reduce  # np.sum's sums, without its per-call cost
    upper = chain[:, 1] - chain[:, 0]
    lower = chain[:, 2] - chain[:, 1]
    bend = np.arctan2(norm(cross(upper, lower)), add(upper * lower, axis=-1))  # angle_between
    line = normalize(chain[:, 2] - chain[:, 0])
    out = upper - add(upper * line, axis=-1, keepdims=True) * line
    side = add(out * pole, axis=-1)
    return np.where(side >= 0, bend, -bend)


def pbd_correct(
    chain: np.ndarray,
    target: np.ndarray,
    lengths: np.ndarray,
    pole: np.ndarray,
    max_bend: float,
    iterations: int = PBD_ITERATIONS,
) -> np.ndarray:
    """Position-based dynamics correction of a two-bone chain (DASKEL Algorithm 1).

    Minimises E_d (bone lengths) + E_b (a hinge bent backward or past
    `max_bend`) + a soft pull of the end toward `target`, over the middle and
    end joints, by Gauss–Newton steps. The root stays fixed. lengths: `(2,)` or
    `(n, 2)`.
    """
    x = np.array(chain, dtype=float)
    lengths = np.broadcast_to(np.asarray(lengths, dtype=float), (x.shape[0], 2))
    bones = [lengths[:, i, None] for i in range(2)]
    # the same sums as norm, normalize and hinge_angle, written out: the chains
    # are few (the frames of one edit), and numpy's per-call cost is most of it
    add, sqrt = np.add.reduce, np.sqrt
    for _ in range(iterations):
        # distance constraints: project each bone to its length (Newton step of E_d)
        for i, length in enumerate(bones):
            d = x[:, i + 1] - x[:, i]
            dist = sqrt(add(d * d, axis=-1, keepdims=True))
            unit = np.divide(d, dist, out=np.zeros_like(d), where=dist > 1e-12)
            corr = K_DISTANCE * (dist - length) * unit
            if i == 0:
                x[:, 1] -= corr
            else:
                x[:, i] += 0.5 * corr
                x[:, i + 1] -= 0.5 * corr
        # bending constraint: a hinge must bend toward the pole, no further than max_bend
        theta = hinge_angle(x, pole)
        bad = (theta < 0) | (theta > max_bend)
        if bad.any():
            middle = _middle_in_pole_plane(x[bad], pole[bad], lengths[bad])
            x[bad, 1] += K_BENDING * (middle - x[bad, 1])
        x[:, 2] += K_TARGET * (target - x[:, 2])
    # finish on exact bone lengths, root outwards
    for i, length in enumerate(bones):
        x[:, i + 1] = x[:, i] + normalize(x[:, i + 1] - x[:, i]) * length
    return x


def solve_two_bone(
    root: np.ndarray,
    target: np.ndarray,
    lengths: np.ndarray,
    pole: np.ndarray,
    max_bend: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Positions `(n, 3, 3)` of root, middle and end joints reaching `target`.

    FABRIK first; where it fails or the hinge breaks its limit, the PBD
    correction. lengths: `(2,)`, or `(n, 2)` for chains of different limbs
    solved together. Returns the chain and a `(n,)` bool of where FABRIK alone did.
    """
    n = root.shape[0]
    lengths = np.broadcast_to(np.asarray(lengths, dtype=float), (n, 2))
    start = np.empty((n, 3, 3))
    start[:, 0] = root
    d = normalize(target - root)
    start[:, 1] = root + d * lengths[:, 0, None]
    start[:, 2] = start[:, 1] + d * lengths[:, 1, None]
    chain, reached = fabrik(start, target, lengths, pole)
    theta = hinge_angle(chain, pole)
    within = (theta >= -1e-3) & (theta <= max_bend + 1e-6)
    ok = reached & within
    # Out of reach, FABRIK leaves the limb straight toward the target. There the
    # bone lengths hold, the hinge (at 0) keeps its limits, and the pull on the
    # end runs along the limb: every correction of PBD is along that line, and its
    # passes end where they began (to a few nm). Only a chain that is bent and
    # short of its target, or breaks a limit, goes through them.
    fix = ~within | (~reached & (np.abs(theta) > STRAIGHT))
    if np.any(fix):
        chain[fix] = pbd_correct(chain[fix], target[fix], lengths[fix], pole[fix], max_bend)
    return chain, ok
