"""The centre-of-mass path between footsteps (LabanDancer 3.3.2, after van de Panne).

The planner fixes where the pelvis is when each support symbol ends (over the
new support). Between those fixed keys the path is free; this module places
three knots inside each support symbol so as to minimise

    E = ∫ (E_physics + E_comfort) dt

with E_physics the part of the pelvis' acceleration that forces through the
legs cannot produce (single support: the linear inverted pendulum, whose
horizontal acceleration is g/h · (pelvis − foot); in double support any
horizontal acceleration can be produced), and E_comfort = k (ℓ − ℓ_nom)²,
how far each supporting leg must stretch or compress from its comfortable
length. A small smoothness term (acceleration) and a pull toward the planned
path keep the problem well posed. It is solved by scipy.optimize's
Levenberg-Marquardt (MINPACK, as least_squares(method="lm") calls it) with an
analytic Jacobian, in blocks of the steps starting in one CHUNK_BEATS stretch;
each symbol's knots depend only on its own two fixed ends, so an edit changes
the path only where it changes the plan: given a cache (the live session's),
a block whose inputs are the last call's same block moved along the floor
(or turned about the vertical) takes that answer, moved, and only the others
are solved (and the planner asks only for the blocks around an edit, with
the keys around them: footsteps._path_window).

Units: metres, seconds; times in beats are converted with the score's tempo.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import leastsq

from daskel_app.engine.laban2skel.geometry import apply, norm, transpose, yaw_matrix
from daskel_app.engine.laban2skel.rig import SIDES, Rig

GRAVITY = 9.81
KNOTS = (1 / 3, 2 / 3)  # where inside each support symbol the path is free
CHUNK_BEATS = 4.0  # the steps starting in one such stretch are solved together
CACHE_SIZE = 20000
W_PHYSICS = 0.05  # per m/s² of unachievable acceleration
W_COMFORT = 4.0  # per metre of leg stretch or compression
W_SMOOTH = 0.01  # per m/s² of acceleration
W_PLAN = 1.0  # per metre away from the planned path
COMFORT_LENGTH = 0.97  # the comfortable leg length, as a fraction of its full length


def optimise_com_path(
    pelvis_t: list[float],
    pelvis_p: list[np.ndarray],
    free: list[bool],
    feet: dict[str, tuple[np.ndarray, np.ndarray]],
    facing: np.ndarray,
    facing_keys: np.ndarray,
    rig: Rig,
    seconds_per_beat: float,
    cache: dict | None = None,
    flights: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Knots of the pelvis path: the fixed keys plus optimised knots inside each
    interval marked `free`.

    pelvis_t `(K,)` beats and pelvis_p `(K, 3)` metres: the planner's keys.
    free `(K − 1,)`: whether the interval after each key is a support symbol
    whose inside may move (not a flight, not a hold). feet: side → (ankle
    positions `(M, 3)`, planted `(M,)`) at the knots to be made, in the order of
    `knot_times`; facing `(M,)` radians at those knots and facing_keys `(K,)`
    at the keys (the planned path is `pelvis_spline` of the keys, with the
    `flights` `(F, 2)` beats). cache: answers of blocks solved before, kept
    between calls by the live session.
    Returns the merged knot times `(N,)` and positions `(N, 3)`.
    """
    t = np.asarray(pelvis_t, dtype=float)
    p = np.asarray(pelvis_p, dtype=float)
    inner_t, starts = _knots(t, free)
    if inner_t.size == 0:
        return t, p
    planned = pelvis_spline(t, p, facing_keys, flights)(inner_t)
    all_t = np.concatenate([t, inner_t])
    order = np.argsort(all_t, kind="stable")
    all_t = all_t[order]
    is_free = np.concatenate([np.zeros(t.size, bool), np.ones(inner_t.size, bool)])[order]
    free_idx = np.flatnonzero(is_free)  # positions in the merged list of the free knots
    base = np.concatenate([p, planned])[order]
    seconds = all_t * seconds_per_beat
    h_prev = seconds[free_idx] - seconds[free_idx - 1]
    h_next = seconds[free_idx + 1] - seconds[free_idx]
    comfort = COMFORT_LENGTH * rig.leg_length
    ankle = {s: feet[s][0] for s in SIDES}
    planted = {s: feet[s][1] for s in SIDES}
    single = {s: planted[s] & ~planted["right" if s == "left" else "left"] for s in SIDES}

    # the pendulum's stiffness g/h, from the planned heights (held fixed)
    omega2 = {s: GRAVITY / np.maximum(planned[:, 1] - ankle[s][:, 1], 0.3) for s in SIDES}
    n_all = inner_t.size
    var_of = -np.ones(all_t.size, dtype=int)
    var_of[free_idx] = np.arange(n_all)
    # acceleration = c_prev·q[k−1] + c_here·q[k] + c_next·q[k+1]
    c_prev = 2.0 / (h_prev * (h_prev + h_next))
    c_next = 2.0 / (h_next * (h_prev + h_next))
    c_here = -(c_prev + c_next)
    out = base.copy()
    # each step's knots depend only on its own fixed ends: solve the steps in
    # blocks (the steps starting in one CHUNK_BEATS stretch of the score), each
    # one small, dense, deterministic problem, in its own frame (below). A block
    # whose inputs (so relative) are those of the same block in the last call
    # (the live session's cache: a changed step shifts the later ones along the
    # floor, a changed turn turns them) reuses that answer moved the same way;
    # so does a block whose inputs, rounded, were solved before (an undo)
    owner = np.floor(starts / CHUNK_BEATS)
    buckets, first = np.unique(owner, return_index=True)  # owner is sorted
    counts = np.diff(np.append(first, n_all))
    block_of = np.repeat(np.arange(buckets.size), counts)
    k0 = first[block_of]  # each knot's block's first knot
    origin = base[free_idx[k0] - 1] * np.array([1.0, 0.0, 1.0])
    # each block in its own frame: from the floor point of the key before it,
    # facing the way the dancer faces at its first knot (the energy is the same
    # turned about the vertical, so a block turned with all its inputs, as after
    # an edited turn, has the answer of the last call, turned)
    to_block = yaw_matrix(-facing[k0])
    to_world = transpose(to_block)

    def local(v: np.ndarray) -> np.ndarray:
        return apply(to_block, v - origin)

    rest = {s: rig.rest[rig.legs[s].root] - rig.rest[rig.hips] for s in SIDES}
    turned = yaw_matrix(facing - facing[k0])
    hip = {s: apply(turned, rest[s]) for s in SIDES}
    planned_here = local(planned)
    before_here = local(base[free_idx - 1])
    after_here = local(base[free_idx + 1])
    ankle_here = {s: local(ankle[s]) for s in SIDES}
    prev_var, next_var = var_of[free_idx - 1], var_of[free_idx + 1]
    features = np.column_stack(
        [
            planned_here,
            before_here,
            after_here,
            c_prev,
            c_next,
            *(hip[s] for s in SIDES),
            *(ankle_here[s] for s in SIDES),
        ]
    )
    flags = np.column_stack(
        [prev_var >= 0, next_var >= 0, *(planted[s] for s in SIDES), *(single[s] for s in SIDES)]
    )
    answers = np.empty((n_all, 3))
    reused = _reuse_last(cache, buckets, first, counts, features, flags, comfort, answers)
    for b in np.flatnonzero(~reused):
        sel = np.arange(first[b], first[b] + counts[b])
        pv = prev_var[sel] - first[b]
        nv = next_var[sel] - first[b]
        pv[prev_var[sel] < 0] = -1
        nv[next_var[sel] < 0] = -1
        block = _Block(
            planned_here[sel],
            before_here[sel],
            after_here[sel],
            pv,
            nv,
            c_prev[sel],
            c_here[sel],
            c_next[sel],
            {s: hip[s][sel] for s in SIDES},
            {s: ankle_here[s][sel] for s in SIDES},
            {s: planted[s][sel] for s in SIDES},
            {s: single[s][sel] for s in SIDES},
            {s: omega2[s][sel] for s in SIDES},
            comfort,
        )
        key = block.key() if cache is not None else None
        if key is not None and key in cache:
            x = cache[key]
        else:
            # MINPACK's Levenberg-Marquardt, called as least_squares(method="lm")
            # calls it (the same answer, bit for bit) without its wrappers' cost
            x0 = block.planned.ravel()
            x = leastsq(
                block.residuals,
                x0,
                Dfun=block.jacobian,
                xtol=1e-12,
                ftol=1e-12,
                gtol=1e-12,
                maxfev=100 * x0.size,
            )[0]
            if key is not None:
                if len(cache) > CACHE_SIZE:
                    cache.clear()
                cache[key] = x
        answers[sel] = x.reshape(-1, 3)
    if cache is not None:
        cache[_LAST] = (buckets, first, counts, features, flags, comfort, answers)
    out[free_idx] = apply(to_world, answers) + origin
    return all_t, out


_LAST = "last call"  # the cache's entry for the blocks of the last call
SAME_INPUTS = 1e-10  # metres (and their seconds' factors): a block's inputs unchanged


def _reuse_last(cache, buckets, first, counts, features, flags, comfort, answers) -> np.ndarray:
    """Which blocks `(B,)` have the inputs of the same block (same bucket, same
    knots) of the last call, relative to their origin; their answers are
    copied into `answers`."""
    last = None if cache is None else cache.get(_LAST)
    if last is None or last[5] != comfort:
        return np.zeros(buckets.size, bool)
    old_buckets, old_first, old_counts, old_features, old_flags, _, old_answers = last
    j = np.clip(np.searchsorted(old_buckets, buckets), 0, old_buckets.size - 1)
    matched = (old_buckets[j] == buckets) & (old_counts[j] == counts)
    if not np.any(matched):
        return matched
    block_of = np.repeat(np.arange(buckets.size), counts)
    knots = np.flatnonzero(matched[block_of])
    old = old_first[j][block_of[knots]] + (knots - first[block_of[knots]])
    same = np.all(np.abs(features[knots] - old_features[old]) <= SAME_INPUTS, axis=1)
    same &= np.all(flags[knots] == old_flags[old], axis=1)
    ok = np.ones(buckets.size, bool)
    np.logical_and.at(ok, block_of[knots], same)
    reused = matched & ok
    take = reused[block_of[knots]]
    answers[knots[take]] = old_answers[old[take]]
    return reused


class _Block:
    """Residuals and Jacobian of one block of free knots (see module docstring)."""

    def __init__(
        self, planned, before, after, prev_var, next_var, c_prev, c_here, c_next,
        hip, ankle, planted, single, omega2, comfort,
    ):  # fmt: skip
        self.planned, self.before, self.after = planned, before, after
        self.prev_var, self.next_var = prev_var, next_var
        self.c_prev, self.c_here, self.c_next = c_prev, c_here, c_next
        self.hip, self.ankle, self.planted, self.single = hip, ankle, planted, single
        self.omega2, self.comfort = omega2, comfort
        self.n = planned.shape[0]
        self._constant: np.ndarray | None = None

    def key(self) -> bytes:
        """The block's inputs, rounded to 1e-9, as bytes (for the cache)."""
        arrays = [self.planned, self.before, self.after, self.c_prev, self.c_next]
        arrays += [self.hip[s] for s in SIDES] + [self.ankle[s] for s in SIDES]
        numbers = np.round(np.concatenate([a.ravel() for a in arrays]), 9) + 0.0
        flags = np.concatenate(
            [self.prev_var, self.next_var]
            + [self.planted[s].astype(int) for s in SIDES]
            + [self.single[s].astype(int) for s in SIDES]
        )
        return numbers.tobytes() + flags.tobytes() + np.float64(self.comfort).tobytes()

    def _neighbours(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        before = np.where(
            (self.prev_var >= 0)[:, None], q[np.maximum(self.prev_var, 0)], self.before
        )
        after = np.where((self.next_var >= 0)[:, None], q[np.maximum(self.next_var, 0)], self.after)
        return before, after

    def residuals(self, x: np.ndarray) -> np.ndarray:
        here = x.reshape(-1, 3)
        before, after = self._neighbours(here)
        accel = self.c_prev[:, None] * before + self.c_here[:, None] * here
        accel += self.c_next[:, None] * after
        parts = [W_SMOOTH * accel.ravel(), W_PLAN * (here - self.planned).ravel()]
        lipm = np.zeros((self.n, 2))
        floor = here[:, ::2]  # x and z
        for s in SIDES:
            pendulum = self.omega2[s][:, None] * (floor - self.ankle[s][:, ::2])
            lipm += np.where(self.single[s][:, None], accel[:, ::2] - pendulum, 0.0)
            stretch = norm(here + self.hip[s] - self.ankle[s]) - self.comfort
            parts.append(W_COMFORT * np.where(self.planted[s], stretch, 0.0))
        parts.append(W_PHYSICS * lipm.ravel())
        return np.concatenate(parts)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        n = self.n
        here = x.reshape(-1, 3)
        if self._constant is None:
            self._constant = self._constant_jacobian()
        jac = self._constant.copy()  # all but the comfort rows, which depend on x
        k = np.arange(n)
        for i, s in enumerate(SIDES):
            d = here + self.hip[s] - self.ankle[s]
            unit = d / np.maximum(norm(d, keepdims=True), 1e-12)
            rows = (6 * n + i * n + k)[:, None]
            jac[rows, 3 * k[:, None] + np.arange(3)] = W_COMFORT * np.where(
                self.planted[s][:, None], unit, 0.0
            )
        return jac

    def _constant_jacobian(self) -> np.ndarray:
        """The rows of the Jacobian that do not depend on the knots: smoothness,
        plan and physics (the pendulum's stiffness is held fixed)."""
        n = self.n
        jac = np.zeros((10 * n, 3 * n))
        k = np.arange(n)
        has_prev, has_next = self.prev_var >= 0, self.next_var >= 0
        for c in range(3):
            r = 3 * k + c
            jac[r, 3 * k + c] += W_SMOOTH * self.c_here
            jac[r[has_prev], 3 * self.prev_var[has_prev] + c] += W_SMOOTH * self.c_prev[has_prev]
            jac[r[has_next], 3 * self.next_var[has_next] + c] += W_SMOOTH * self.c_next[has_next]
            jac[3 * n + 3 * k + c, 3 * k + c] = W_PLAN
        stiff = sum(np.where(self.single[s], self.omega2[s], 0.0) for s in SIDES)
        w = W_PHYSICS * (self.single["left"] | self.single["right"])
        for j, c in enumerate((0, 2)):
            r = 8 * n + 2 * k + j
            jac[r, 3 * k + c] += w * self.c_here - W_PHYSICS * stiff
            jac[r[has_prev], 3 * self.prev_var[has_prev] + c] += (w * self.c_prev)[has_prev]
            jac[r[has_next], 3 * self.next_var[has_next] + c] += (w * self.c_next)[has_next]
        return jac


def pelvis_spline(
    t: np.ndarray, p: np.ndarray, facing: np.ndarray, flights: np.ndarray | None = None
) -> CubicHermiteSpline:
    """The pelvis path through keys at beats `t` `(K,)`, positions `p` `(K, 3)`,
    where the dancer faces `facing` `(K,)` radians about +y: SciPy's PCHIP rule
    (Fritsch–Carlson: monotone, no overshoot) applied at each key in the
    dancer's own frame there (forward, up, sideways) instead of the world's,
    then evaluated as scipy's cubic Hermite spline.

    flights: `(F, 2)` beats (takeoff, landing) of the flights. Between two keys
    that are a flight's takeoff and landing the path is the straight line
    between them (a cubic Hermite whose derivatives at both ends are its chord
    is that line): in the air nothing pushes the body, its horizontal velocity
    stays the takeoff's (the rise of the ballistic arc is added to it by
    footsteps.sample_plan). Along the floor the keys take that velocity on
    either side too, so the path is smooth through the takeoff and the
    landing; up and down they keep their PCHIP slope outside the flight (the
    arc's rise and fall begin and end at the keys).

    With the facing 0 at every key this is scipy's PchipInterpolator. Unlike it,
    turning the keys and the facing about the vertical turns the path with them:
    the path does not depend on which way the room's axes point (which is what
    lets the live session turn what follows an edited turn instead of solving it
    again)."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    if t.size < 2:
        raise ValueError("a pelvis path needs two keys")
    h = np.diff(t)
    m = np.diff(p, axis=0) / h[:, None]  # each interval's slope, world frame
    if t.size == 2:
        return CubicHermiteSpline(t, p, np.stack([m[0], m[0]]), axis=0)
    to_key = yaw_matrix(-np.asarray(facing, dtype=float))  # world → the key's frame
    # at each key k, its two neighbouring slopes in its own frame
    before = np.empty_like(p)
    after = np.empty_like(p)
    before[1:] = apply(to_key[1:], m)
    after[:-1] = apply(to_key[:-1], m)
    d = np.zeros_like(p)  # derivatives in the key's frame
    a, b = before[1:-1], after[1:-1]
    h0, h1 = h[:-1, None], h[1:, None]
    w1, w2 = 2 * h1 + h0, h1 + 2 * h0
    same_way = (np.sign(a) == np.sign(b)) & (a != 0) & (b != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = (w1 + w2) / (w1 / np.where(same_way, a, 1.0) + w2 / np.where(same_way, b, 1.0))
    d[1:-1] = np.where(same_way, mean, 0.0)
    # the ends: a one-sided three-point estimate, kept to the shape (as scipy's)
    d[0] = _end_slope(h[0], h[1], after[0], apply(to_key[:1], m[1:2])[0])
    d[-1] = _end_slope(h[-1], h[-2], before[-1], apply(to_key[-1:], m[-2:-1])[0])
    d = apply(transpose(to_key), d)
    k = _flight_intervals(t, flights)
    if k.size == 0:
        return CubicHermiteSpline(t, p, d, axis=0)
    # in the air: the chord; along the floor that is also the velocity at the
    # keys on either side (the body keeps its speed through takeoff and landing)
    d[k[:, None], [0, 2]] = m[k][:, [0, 2]]
    d[k[:, None] + 1, [0, 2]] = m[k][:, [0, 2]]
    spline = CubicHermiteSpline(t, p, d, axis=0)
    # up and down, the keys on either side keep their PCHIP slope (a landing's
    # is not its flight's: the ballistic arc's fall ends there) and the flight
    # itself is the chord, to which sample_plan adds the arc
    spline.c[:2, k, 1] = 0.0  # (scipy's PPoly: the cubic's, then the square's coefficient)
    spline.c[2, k, 1] = m[k, 1]
    return spline


def _flight_intervals(t: np.ndarray, flights: np.ndarray | None) -> np.ndarray:
    """The key intervals `(n,)` (interval k from key k to k + 1) that are a
    flight's: keys within 1e-9 beats of its takeoff and landing."""
    if flights is None or len(flights) == 0 or t.size < 2:
        return np.zeros(0, dtype=int)
    f = np.asarray(flights, dtype=float).reshape(-1, 2)
    k = np.clip(np.searchsorted(t, f[:, 0] - 1e-9), 0, t.size - 2)
    hit = (np.abs(t[k] - f[:, 0]) < 1e-9) & (np.abs(t[k + 1] - f[:, 1]) < 1e-9)
    return k[hit]


def _end_slope(h0: float, h1: float, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    """An end key's derivative from its interval's slope `m0` and the next one's
    `m1` (both in the key's frame): PCHIP's one-sided estimate."""
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    steep = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3 * np.abs(m0))
    return np.where(steep, 3 * m0, d)


def _knots(t: np.ndarray, free: list[bool]) -> tuple[np.ndarray, np.ndarray]:
    """The free knots' beats inside every free interval `(n,)`, and the start
    beat of the step each belongs to `(n,)`, in time order."""
    t = np.asarray(t, dtype=float)
    ok = np.zeros(max(t.size - 1, 0), bool)
    ok[: len(free)] = np.asarray(free, dtype=bool)[: ok.size]
    i = np.flatnonzero(ok & (t[1:] > t[:-1] + 1e-9))
    if i.size == 0:
        return np.zeros(0), np.zeros(0)
    a, span = t[i], t[i + 1] - t[i]
    knots = np.column_stack([a + f * span for f in KNOTS]).ravel()
    return knots, np.repeat(a, len(KNOTS))


def knot_times(t: np.ndarray, free: list[bool]) -> np.ndarray:
    """The free knots' beats inside every free interval."""
    return _knots(t, free)[0]
