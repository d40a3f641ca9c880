"""Laban2Skel: a Score becomes a Motion of the dancer (DASKEL 4.3, LabanDancer 3.3).

1. `solve_keyframes`: at every beat where something arrives or leaves (and
   along far arcs), the pose of the gesture joints (spine, neck, arms, hands,
   gesturing legs). These local rotations do not depend on where the dancer
   stands or faces, so supports never force a gesture re-solve.
2. `plan_footsteps` (footsteps.py): supports become steps, weight, facing and
   the pelvis' path.
3. `animate`: per frame, joint rotations slerp (or spline) between keyframes;
   the pelvis and feet follow the plan; the supporting legs are solved by IK
   (FABRIK, then the PBD correction) so planted feet stay where they are.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline

from daskel_app.engine.laban2skel.footsteps import (
    FOOT_PITCH_SPEED,
    HEEL_STRIKE,
    REACH,
    SWING_KIND,
    FootstepPlan,
    SupportSamples,
    bearing,
    foot_arrays,
    plan_footsteps,
    sample_plan,
)
from daskel_app.engine.laban2skel.geometry import (
    FORWARD,
    UP,
    apply,
    axis_angle_matrix,
    compose,
    cross,
    matrix_quat,
    norm,
    normalize,
    quat_matrix,
    rotvec_matrix,
    signed_angle,
    swing_matrix,
    transpose,
    yaw,
    yaw_matrix,
)
from daskel_app.engine.laban2skel.gestures import (
    MAX_BEND,
    blend_upper,
    solve_chain,
    solve_limb,
    stack_limbs,
)
from daskel_app.engine.laban2skel.ik import solve_two_bone
from daskel_app.engine.laban2skel.rig import SIDES, Rig
from daskel_app.engine.laban2skel.tracks import (
    DirectionTrack,
    TwistTrack,
    arc_bend,
    arc_midpoints,
    blend_ends,
    build_tracks,
    build_twist_track,
    evaluate_directions,
    evaluate_twist,
)
from daskel_app.errors import ScoreError
from daskel_app.notation.score import Score
from daskel_app.skeleton.motion import Motion, Skeleton

TAIL_BEATS = 1.0  # the dancer holds the last pose this long after the last symbol
MAX_KEY_ANGLE = math.radians(95.0)  # most any joint turns between two keyframes (not a round 90°:
# exact codes give exact right angles, and a threshold on one would split by rounding)
REFINE_DEPTH = 4
MIN_KEY_GAP = 0.125  # beats: refinement splits no closer (a pose that jumps stays a jump)
LIFT_BEATS = 0.5  # how long a leg takes to leave the floor for a gesture
MAX_FRAMES = 1_000_000  # frames of one motion: 9.3 hours at 30 fps, ~4 GB to solve
MAX_ROLL = 0.12  # metres a planted heel may rise to keep the foot in reach
HEEL_BACK = 0.04  # metres the heel's floor contact lies behind the ankle
MAX_FLEX = math.radians(30.0)  # how far a gesturing foot flexes up to clear the floor
# metres: below this a gesturing leg bends its knee, and where its heel or toes
# would go more than HEEL_SINK under the floor, so either may sink that much (a
# hanging leg, straight, whose toes flex up to clear it: near straight, a knee
# bent to lift the ankle a centimetre turns the thigh by 8°, and the symbol is
# not reached)
MIN_ANKLE = 0.045
HEEL_SINK = 0.01


@dataclass
class Keyframes:
    """Solved gesture poses: `beats` `(K,)` and local rotations `(K, joints, 4)`."""

    beats: np.ndarray
    rotations: np.ndarray


def key_beats(
    score: Score, directions: dict[str, DirectionTrack], twists: dict[str, TwistTrack]
) -> np.ndarray:
    """Sorted unique beats at which the gesture pose is solved."""
    beats = {0.0, score.length_beats + TAIL_BEATS}
    for track in directions.values():
        beats.update(track.key_beats())
        beats.update(arc_midpoints(track))
    for track in twists.values():
        beats.update(track.key_beats())
    out = np.array(sorted(beats))
    keep = np.concatenate([[True], np.diff(out) > 1e-9])
    return out[keep]


GROUPS = ("spine", "neck", "arm_left", "arm_right", "leg_left", "leg_right")
# the joint groups a part's symbols move (the spine carries the neck and arms)
PART_GROUPS = {
    "body": {"spine", "neck", "arm_left", "arm_right"},
    "head": {"neck"},
    **{f"{p}_{s}": {f"arm_{s}"} for p in ("upper_arm", "lower_arm", "hand") for s in SIDES},
    **{f"{p}_{s}": {f"leg_{s}"} for p in ("leg", "lower_leg") for s in SIDES},
}


def group_joints(rig: Rig, group: str) -> list[int]:
    """The joints whose keyframe rotations a group's solve writes."""
    if group == "spine":
        return list(rig.spine.joints)
    if group == "neck":
        return list(rig.neck.joints)
    kind, side = group.split("_")
    if kind == "arm":
        arm = rig.arms[side]
        return [arm.root, arm.middle, arm.end]
    leg = rig.legs[side]
    return [leg.root, leg.middle]


def _hinge_share(following: np.ndarray) -> np.ndarray:
    """solve_limb's hinge_share for a lower arm following its limb by `following`
    `(n,)`: the bend's progress while it leaves the limb's line or comes back
    to it, and all of the turn where it only follows (its bend plane then is
    the one the hand's wrist limit pulls it to, if any)."""
    return np.where(following >= 1.0 - 1e-12, 1.0, 1.0 - following)


def _hinge_refs(
    directions: dict[str, DirectionTrack], arms: list[str], beats: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """solve_limb's hinge_ref for the arms `arms` at `beats` (rows arm by arm):
    where a lower arm blends between following and a direction of its own, the
    upper and lower arm's directions where that blend is all its own."""
    uppers, lowers = [], []
    for s in arms:
        at, lower = blend_ends(directions[f"lower_arm_{s}"], beats)
        upper = np.full(lower.shape, np.nan)
        rows = np.flatnonzero(~np.isnan(at))
        if rows.size:
            request = [(directions[f"upper_arm_{s}"], None)]
            upper[rows] = evaluate_directions(request, at[rows])[0][0]
        uppers.append(upper)
        lowers.append(lower)
    return np.concatenate(uppers), np.concatenate(lowers)


def solve_gesture_poses(
    rig: Rig,
    directions: dict[str, DirectionTrack],
    twists: dict[str, TwistTrack],
    beats: np.ndarray,
    groups: set[str] | None = None,
) -> np.ndarray:
    """Local rotations `(K, joints, 4)` of the gesture joints at `beats`, body-facing frame.

    Joints the gestures do not move (the root, clavicles, fingers) stay at
    their rest rotation; the root's facing is applied per frame later.
    groups: solve only these joint groups (GROUPS); the others stay at rest.
    Both arms (and both legs) are solved in one batch of 2K rows.
    """
    groups = set(GROUPS) if groups is None else groups
    beats = np.asarray(beats, dtype=float)
    k = beats.size
    n_joints = rig.skeleton.joint_count
    quats = np.zeros((k, n_joints, 4))
    quats[..., 3] = 1.0
    if k == 0:
        return quats
    joints: list[int] = []
    mats: list[np.ndarray] = []  # local rotation matrices (k, 3, 3) of `joints`

    def tw(name: str) -> np.ndarray:
        return evaluate_twist(twists[name], beats)

    following: dict[str, np.ndarray] = {}  # how much each part follows its limb

    def directions_of(requests: dict[str, np.ndarray | None]) -> dict[str, np.ndarray]:
        """The directions of several parts at once; a part following its limb
        (weight 1) is NaN, for solve_limb to bend it about its natural hinge
        (the head, which solve_chain turns, is its carried direction instead)."""
        names = list(requests)
        found = evaluate_directions([(directions[p], requests[p]) for p in names], beats)
        out = {}
        for name, (d, weight) in zip(names, found, strict=True):
            if requests[name] is not None and name != "head":
                d = np.where(weight[:, None] >= 1.0 - 1e-12, np.nan, d)
            out[name] = d
            following[name] = weight
        return out

    arms = [s for s in SIDES if f"arm_{s}" in groups]
    legs = [s for s in SIDES if f"leg_{s}" in groups]
    upper_body = bool(groups & {"spine", "neck", "arm_left", "arm_right"})
    # the parts' directions in three rounds: the lower parts follow the upper
    # ones, and the head is carried by the chest (the spine is solved between)
    first: dict[str, np.ndarray | None] = {}
    if upper_body:
        first["body"] = None
    first |= {f"upper_arm_{s}": None for s in arms} | {f"leg_{s}": None for s in legs}
    d = directions_of(first)
    identity = np.broadcast_to(np.eye(3), (k, 3, 3))
    spine_world = identity
    if upper_body:
        spine_locals, spine_world = solve_chain(
            rig.spine, identity, d["body"], tw("body"), rig.rest
        )
        if "spine" in groups:
            joints += rig.spine.joints
            mats += spine_locals
    second = {f"lower_arm_{s}": d[f"upper_arm_{s}"] for s in arms}
    second |= {f"lower_leg_{s}": d[f"leg_{s}"] for s in legs}
    if "neck" in groups:
        # a head without a symbol is carried by the chest: its rest line there
        second["head"] = apply(spine_world, rig.neck.rest)
    d |= directions_of(second)
    third = {}
    for s in arms:
        upper, lower = d[f"upper_arm_{s}"], d[f"lower_arm_{s}"]
        third[f"hand_{s}"] = np.where(np.isnan(lower), upper, lower)
    d |= directions_of(third)

    if "neck" in groups:
        neck_locals, _ = solve_chain(rig.neck, spine_world, d["head"], tw("head"), rig.rest)
        joints += rig.neck.joints
        mats += neck_locals
    if arms:
        limbs = [rig.arms[s] for s in arms]
        pose = solve_limb(
            stack_limbs(limbs, [k] * len(arms)),
            np.concatenate([spine_world] * len(arms)),
            np.concatenate([d[f"upper_arm_{s}"] for s in arms]),
            np.concatenate([d[f"lower_arm_{s}"] for s in arms]),
            np.concatenate([d[f"hand_{s}"] for s in arms]),
            bend=np.concatenate([arc_bend(directions[f"upper_arm_{s}"], beats) for s in arms]),
            upper_twist=np.concatenate([tw(f"upper_arm_{s}") for s in arms]),
            lower_twist=np.concatenate([tw(f"lower_arm_{s}") for s in arms]),
            end_twist=np.concatenate([tw(f"hand_{s}") for s in arms]),
            hinge_share=np.concatenate([_hinge_share(following[f"lower_arm_{s}"]) for s in arms]),
            hinge_ref=_hinge_refs(directions, arms, beats),
        )
        for i, arm in enumerate(limbs):
            rows = slice(i * k, (i + 1) * k)
            joints += [arm.root, arm.middle, arm.end]
            mats += [pose.root[rows], pose.middle[rows], pose.end[rows]]
    if legs:
        limbs = [rig.legs[s] for s in legs]
        pose = solve_limb(
            stack_limbs(limbs, [k] * len(legs)),
            np.broadcast_to(np.eye(3), (k * len(legs), 3, 3)),
            np.concatenate([d[f"leg_{s}"] for s in legs]),
            np.concatenate([d[f"lower_leg_{s}"] for s in legs]),
            None,
            upper_twist=np.concatenate([tw(f"leg_{s}") for s in legs]),
            lower_twist=np.concatenate([tw(f"lower_leg_{s}") for s in legs]),
            end_limit=None,
        )
        for i, leg in enumerate(limbs):
            rows = slice(i * k, (i + 1) * k)
            joints += [leg.root, leg.middle]
            mats += [pose.root[rows], pose.middle[rows]]
    if joints:
        quats[:, joints] = matrix_quat(np.stack(mats, axis=1))
    return quats


def solve_keyframes(score: Score, rig: Rig) -> Keyframes:
    """Every gesture keyframe of the score."""
    directions, twists = build_tracks(score, carry_head=True)
    beats = key_beats(score, directions, twists)
    keys = Keyframes(beats, solve_gesture_poses(rig, directions, twists, beats))
    return refine_keyframes(keys, rig, directions, twists)


def refine_keyframes(
    keys: Keyframes,
    rig: Rig,
    directions: dict[str, DirectionTrack],
    twists: dict[str, TwistTrack],
    lo: float = -math.inf,
    hi: float = math.inf,
    solve: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Keyframes:
    """Add keyframes between any two in [lo, hi] whose poses are more than
    MAX_KEY_ANGLE apart at some joint, until none are (slerp between poses
    almost half a turn apart has no clear way round). Deterministic and local:
    the same keys give the same result, however they were reached, and only the
    keyframes in [lo, hi] are looked at.

    solve: gives the poses `(k, joints, 4)` at new keyframe beats `(k,)`; by
    default solve_gesture_poses (the live session passes one that reuses what an
    edit did not change)."""
    if solve is None:

        def solve(beats: np.ndarray) -> np.ndarray:
            return solve_gesture_poses(rig, directions, twists, beats)

    first = int(np.searchsorted(keys.beats, lo - 1e-9, side="left"))
    last = int(np.searchsorted(keys.beats, hi + 1e-9, side="right"))
    if last - first < 2:
        return keys
    beats, rotations = keys.beats[first:last], keys.rotations[first:last]
    moving = ~np.all(np.abs(rotations[:, :, :3]) < 1e-15, axis=(0, 2))
    added = False
    for _ in range(REFINE_DEPTH):
        if not np.any(moving):
            break
        window = rotations[:, moving]
        a = Rotation.from_quat(window[:-1].reshape(-1, 4))
        b = Rotation.from_quat(window[1:].reshape(-1, 4))
        angle = compose(a.inv(), b).magnitude().reshape(beats.size - 1, -1).max(axis=1)
        gaps = np.diff(beats)
        split = np.flatnonzero((angle > MAX_KEY_ANGLE) & (gaps > MIN_KEY_GAP))
        if split.size == 0:
            break
        # enough keys at once that each piece likely turns less than the limit
        pieces = np.ceil(angle[split] / (0.8 * MAX_KEY_ANGLE)).astype(int)
        mids = np.concatenate(
            [
                beats[i] + (beats[i + 1] - beats[i]) * np.arange(1, k) / k
                for i, k in zip(split, np.maximum(pieces, 2), strict=True)
            ]
        )
        fresh = solve(mids)
        order = np.argsort(np.concatenate([beats, mids]), kind="stable")
        beats = np.concatenate([beats, mids])[order]
        rotations = np.concatenate([rotations, fresh])[order]
        moving |= ~np.all(np.abs(fresh[:, :, :3]) < 1e-15, axis=(0, 2))
        added = True
    if not added:
        return keys
    if first == 0 and last == keys.beats.size:
        return Keyframes(beats, rotations)
    return Keyframes(
        np.concatenate([keys.beats[:first], beats, keys.beats[last:]]),
        np.concatenate([keys.rotations[:first], rotations, keys.rotations[last:]]),
    )


def _start_of(m) -> float:
    return m.start


def _down_by(m) -> float:
    """When a support has brought a lifted leg back to the floor."""
    return m.start + 0.4 * m.duration


def leg_gesture_weight(
    score: Score, side: str, beats: np.ndarray, plan: FootstepPlan
) -> np.ndarray:
    """How much the leg on `side` follows its gesture symbols `(n,)`, 0–1.

    A leg gesture lifts the leg from its start, or once the other foot's steps
    in the plan under way then or soon after have come down
    (`_free_of_weight`), easing in over LIFT_BEATS, or the rest of the
    movement if shorter (a gesture over by then is held, and the leg lifts
    into it over LIFT_BEATS), until the next support of that leg starts, which
    brings it back to the floor over the first 40% of that support; a support
    landed from a flight
    (a gap in both support columns before it) brings it down in the air
    instead, over as long before its start (at most the flight), so that the
    foot is on the floor at the landing beat (a grand jeté's front leg)."""
    return leg_gesture_runs(score, side, beats, plan, starts=False)[0]


def leg_gesture_runs(
    score: Score, side: str, beats: np.ndarray, plan: FootstepPlan, starts: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """`leg_gesture_weight` `(n,)`, and the beat `(n,)` at which the lift or the
    lowering that each beat is in began: when the gesture that lifts the leg
    lifts it (its start, or later: `_free_of_weight`), or when the support that
    brings it down does (meaningless where the weight is 1 or 0, and NaN where
    no gesture weighs).
    Both depend on the beat alone. starts: False to leave the second out (None)."""
    beats = np.asarray(beats, dtype=float)
    w = np.zeros_like(beats)
    began = np.full(beats.shape, np.nan) if starts else None
    if beats.size == 0:
        return w, began
    supports = score.for_part(f"support_{side}")
    first, last = float(beats.min()), float(beats.max())
    ordered = bool(np.all(beats[1:] >= beats[:-1]))
    # the gestures whose next support is over before these beats come first (the
    # supports do not overlap): skip them all at once; and those starting after
    # the last beat weigh nothing there (each column is sorted by start)
    over = bisect.bisect_left(supports, first, key=_down_by)
    after = supports[over - 1].start if over else -math.inf
    gestures = []
    for name in (f"leg_{side}", f"lower_leg_{side}"):
        column = score.for_part(name)
        a = bisect.bisect_right(column, after, key=_start_of)
        b = bisect.bisect_right(column, last, key=_start_of)
        gestures += column[a:b]
    gestures.sort(key=_start_of)  # stable: a leg's symbol before a lower leg's
    columns = None  # both feet's supports, once a gesture has a next support
    other = foot_arrays(plan, "right" if side == "left" else "left")
    for m in gestures:
        i = bisect.bisect_left(supports, m.start, key=_start_of)
        nxt = supports[i] if i < len(supports) else None
        if nxt is not None and nxt.start <= m.start:
            continue  # the leg steps at once: no gesture
        if nxt is not None and nxt.start + 0.4 * nxt.duration < first:
            continue  # over before these beats
        end = np.inf if nxt is None else nxt.start
        lift = _free_of_weight(other, m.start)
        if lift >= end:
            continue  # the leg steps before the other foot has come down: no gesture
        # the lift eases in over LIFT_BEATS, or what is left of the gesture (or
        # of the time to the next support) if shorter
        ramp = min(end - lift, LIFT_BEATS)
        if m.end > lift:
            ramp = min(ramp, m.end - lift)
        # the lowering: from `lower` over `span` beats
        if nxt is not None:
            span = 0.4 * nxt.duration
            if columns is None:
                columns = [supports] + [score.for_part(f"support_{x}") for x in SIDES if x != side]
            gap = nxt.start - _ended_before(columns, nxt.start)
            lower = nxt.start
            if gap > 1e-9:  # landed from a flight: down by the landing
                span = min(span, gap)
                lower = nxt.start - span
        # the gesture weighs from its lift until its next support has brought the
        # leg down: only the beats in between (all of them, if not in order)
        if ordered:
            lo = int(np.searchsorted(beats, lift, side="left"))
            down = np.inf if nxt is None else nxt.start + 0.4 * nxt.duration
            hi = int(np.searchsorted(beats, down, side="right"))
        else:
            lo, hi = 0, beats.size
        b = beats[lo:hi]
        on = np.clip((b - lift) / max(ramp, 1e-9), 0, 1)
        if nxt is None:
            off = np.zeros_like(b)
        else:
            off = np.clip((b - lower) / span, 0, 1)
        mine = np.where(b >= lift, on * (1 - off), 0.0)
        if began is not None:
            # the gesture that weighs most says when the run began (the first on a tie)
            run = lift if nxt is None else np.where(b >= lower, lower, lift)
            began[lo:hi] = np.where(mine > w[lo:hi], run, began[lo:hi])
        np.maximum(w[lo:hi], mine, out=w[lo:hi])
    return w * w * (3 - 2 * w), began


def _free_of_weight(other: dict[str, np.ndarray], t: float) -> float:
    """The beat from which a leg whose gesture starts at beat `t` can leave the
    floor: once the other foot (`other`: its foot_arrays), if it is swinging
    then in a step, has come down and taken the weight; and if a swing of it
    starts while the leg would still be lifting (LIFT_BEATS), once that one
    has come down too (a step whose weight shifts first, 0.2 of it, swings
    after the gesture began); `t` if neither. Lifted at once, a leg kicking
    out as the other foot steps left both feet off the floor, an unwritten
    hop. At most LIFT_BEATS and two of the other foot's swings after `t`."""
    t0, t1, kind = other["t0"], other["t1"], other["kind"]
    lift = t
    i = int(np.searchsorted(t0, lift + 1e-9, side="right")) - 1
    if i >= 0 and kind[i] == SWING_KIND and t1[i] > lift + 1e-9:
        lift = float(t1[i])
    # the first swing to start after that, if before the lift is over
    j = int(np.searchsorted(t0, lift + 1e-9, side="left"))
    while j < t0.size and t0[j] < lift + LIFT_BEATS - 1e-9:
        if kind[j] == SWING_KIND:
            return float(t1[j])
        j += 1
    return lift


def _ended_before(columns: list[list], t: float) -> float:
    """When the supports (of either foot, `columns` of each, sorted by start)
    that start before beat `t` end, the latest (t itself if none starts before
    it: no flight to speak of). A column's supports do not overlap: the last to
    start before t ends last."""
    out = -math.inf
    for column in columns:
        i = bisect.bisect_left(column, t - 1e-9, key=_start_of)
        if i:
            out = max(out, column[i - 1].end)
    return t if out == -math.inf else out


def _whole_turns(angle: np.ndarray) -> np.ndarray:
    """The whole turns `(n,)` nearest each angle `(n,)` radians, a half turn
    rounded toward zero (a leg twisted half a turn untwists the way it came)."""
    turns = np.abs(angle) / (2 * math.pi)
    return np.sign(angle) * np.ceil(turns - 0.5 - 1e-9)


def leg_twists(
    tracks: tuple[TwistTrack, TwistTrack],
    beats: np.ndarray,
    weights: np.ndarray,
    began: np.ndarray,
) -> np.ndarray:
    """The twists `(n, 2)` radians, hip then knee, that a leg lifting into or
    lowering out of a gesture turns through (`finish_legs`), at `beats` `(n,)`
    with `leg_gesture_runs`' weights and beginnings there; 0 where the weight
    is 0 or 1.

    tracks: the twist tracks of the leg and of its lower leg. The twist is the
    one the score wrote (unwrapped: the tracks add up every turn) less the
    whole turns nearest the twist when the lift or lowering began: a leg
    twisted half a turn comes back down the way it turned, one twisted a whole
    turn is back where it was and comes straight down. Within one lift or
    lowering that is one whole number, so the twist moves on as the track does;
    between them the weight is 0 or 1, where the twist makes no difference."""
    beats = np.asarray(beats, dtype=float)
    out = np.zeros((beats.size, 2))
    blend = (weights > 0.0) & (weights < 1.0)
    if not np.any(blend):
        return out
    at, start = beats[blend], began[blend]
    for i, track in enumerate(tracks):
        if track.segments:
            twist = evaluate_twist(track, at)
            out[blend, i] = twist - 2 * math.pi * _whole_turns(evaluate_twist(track, start))
    return out


def interpolate_keyframes(
    keys: Keyframes, beats: np.ndarray, smooth: bool = False, joints: list[int] | None = None
) -> np.ndarray:
    """Local rotations `(F, joints, 4)` at frame beats: slerp per joint between
    keyframes, or a C² rotation spline (`smooth`); only `joints` if given (the
    others are left at rest)."""
    beats = np.clip(np.asarray(beats, dtype=float), keys.beats[0], keys.beats[-1])
    n_keys, n_joints = keys.rotations.shape[:2]
    out = np.zeros((beats.size, n_joints, 4))
    out[..., 3] = 1.0
    if n_keys == 1 or beats.size == 0:
        out[:] = keys.rotations[0]
        return out
    key_beats, rotations = keys.beats, keys.rotations
    if not smooth:
        # slerp needs only the keyframes around the beats asked for
        lo = max(int(np.searchsorted(key_beats, beats.min(), side="right")) - 1, 0)
        hi = min(int(np.searchsorted(key_beats, beats.max(), side="left")) + 1, n_keys)
        hi = max(hi, lo + 2)
        key_beats, rotations = key_beats[lo:hi], rotations[lo:hi]
    moving = ~np.all(np.abs(rotations[:, :, :3]) < 1e-15, axis=(0, 2))
    if joints is not None:
        keep = np.zeros_like(moving)
        keep[joints] = True
        moving &= keep
    which = np.flatnonzero(moving)
    if which.size == 0:
        return out
    if smooth:
        for j in which:
            out[:, j] = RotationSpline(key_beats, Rotation.from_quat(rotations[:, j]))(
                beats
            ).as_quat()
    else:
        out[:, which] = slerp_joints(key_beats, rotations[:, which], beats)
    return out


SLERP_BLOCK_FRAMES = 256


def slerp_joints(key_beats: np.ndarray, quats: np.ndarray, beats: np.ndarray) -> np.ndarray:
    """scipy's Slerp of every joint at once: quaternions `(n, J, 4)` at `beats`
    `(n,)` (within the keys) between keyframes `(K, J, 4)` at `key_beats` `(K,)`.

    The same steps as `Slerp(key_beats, Rotation.from_quat(quats[:, j]))(beats)`
    for each joint j, on one stack of all joints (a Slerp per joint costs scipy's
    call overhead J times over). The frames go through scipy in blocks of
    SLERP_BLOCK_FRAMES: one call over a long score's every frame and joint would
    hold the GIL for tens of milliseconds, and the editor's GUI thread waits on it
    while a worker solves."""
    n_keys, n_joints = quats.shape[:2]
    rots = Rotation.from_quat(quats[:-1].reshape(-1, 4))
    rotvecs = _way_round((rots.inv() * Rotation.from_quat(quats[1:].reshape(-1, 4))).as_rotvec())
    ind = np.searchsorted(key_beats, beats) - 1
    ind[beats == key_beats[0]] = 0
    if np.any((ind < 0) | (ind > n_keys - 2)):
        raise ValueError("beats outside the keyframes")
    alpha = (beats - key_beats[ind]) / np.diff(key_beats)[ind]
    out = np.empty((beats.size, n_joints, 4))
    for a in range(0, beats.size, SLERP_BLOCK_FRAMES):  # blocks of frames, not frames
        b = min(a + SLERP_BLOCK_FRAMES, beats.size)
        rows = (ind[a:b, None] * n_joints + np.arange(n_joints)).ravel()
        step = Rotation.from_rotvec(rotvecs[rows] * np.repeat(alpha[a:b], n_joints)[:, None])
        out[a:b] = (rots[rows] * step).as_quat().reshape(b - a, n_joints, 4)
    return out


HALF_TURN_TIE = 1e-7  # radians: turns this close to a half turn go either way alike


def _way_round(rotvecs: np.ndarray) -> np.ndarray:
    """The rotation vectors `(n, 3)` with each (near) half turn going one fixed
    way round: its axis's first component over 1e-6 in size is positive.

    A half turn has two shortest ways round, and which of them scipy's
    `as_rotvec` gives depends on the sign of a number that is zero but for
    rounding: keys solved 1e-15 apart (the live session's, a full solve's) then
    slerped opposite ways and met again only at the next key. Within
    HALF_TURN_TIE of a half turn the way is the one the axis itself picks."""
    angle = norm(rotvecs)
    tie = np.flatnonzero(np.abs(angle - math.pi) < HALF_TURN_TIE)
    if tie.size == 0:
        return rotvecs
    axes = rotvecs[tie] / angle[tie, None]
    first = np.argmax(np.abs(axes) > 1e-6, axis=1)
    flip = axes[np.arange(tie.size), first] < 0
    # a turn by θ about a is one by 2π − θ about −a: the same end, the other way
    turn = np.where(flip, angle[tie] - 2 * math.pi, angle[tie])
    out = rotvecs.copy()
    out[tie] = axes * turn[:, None]
    return out


def frame_beats(score: Score, fps: float) -> np.ndarray:
    """The beat of every frame `(frames,)`, from beat 0 to TAIL_BEATS after the end.
    A motion of more than MAX_FRAMES frames is refused (ScoreError): it would not
    fit in memory (some 130 bytes a joint and frame while it is solved)."""
    if not (math.isfinite(fps) and fps > 0):
        raise ScoreError(f"{fps!r} frames per second must be a positive number", field="fps")
    spb = score.seconds_per_beat
    seconds = (score.length_beats + TAIL_BEATS) * spb
    n_frames = int(round(seconds * fps)) + 1
    if n_frames > MAX_FRAMES:
        raise ScoreError(
            f"{seconds / 3600:.3g} hours at {fps:g} fps would be {n_frames:,} frames; "
            f"the most is {MAX_FRAMES:,} (fewer frames per second, or a shorter score)",
            field="length",
        )
    return np.arange(n_frames) / fps / spb


@dataclass
class LegPoses:
    """What the supporting legs are at some frames `(n,)`, from the footstep plan
    and the leg gestures' timing alone (not from the keyframes): the live session
    keeps it, so that a gesture edit that moves no support and no leg gesture's
    timing only blends the new keyframes into it (`finish_legs`).

    root: `(n, 3)` the pelvis, lowered where a planted foot would be out of
    reach; hips: `(n, 4)` its rotation (the facing) and hips_world `(n, 3, 3)`;
    weights: side → `(n,)` how much the leg follows its gesture (0–1); ik: side →
    `(n, 3, 3, 3)` the hip, knee and ankle local rotation matrices of the IK
    solution (meaningful where the weight is under 1) and ik_quat `(n, 3, 4)`
    the same as quaternions; toes: side → `(n, 4)` the toe's local rotation
    (None without a toe joint); facing: `(n,)` the facing, radians about +y
    (hips is its rotation); twists: side → `(n, 2)` the hip's and the knee's
    twist a lifting or lowering leg turns through (`leg_twists`; these come from
    the leg's twist symbols, so an edit of one changes them and not the rest)."""

    root: np.ndarray
    hips: np.ndarray
    hips_world: np.ndarray
    weights: dict[str, np.ndarray]
    ik: dict[str, np.ndarray]
    ik_quat: dict[str, np.ndarray]
    toes: dict[str, np.ndarray | None]
    facing: np.ndarray
    twists: dict[str, np.ndarray]

    def rows(self, sel) -> LegPoses:
        """The same at a subset of the frames (a slice or a mask)."""
        return LegPoses(
            self.root[sel],
            self.hips[sel],
            self.hips_world[sel],
            {s: w[sel] for s, w in self.weights.items()},
            {s: m[sel] for s, m in self.ik.items()},
            {s: q[sel] for s, q in self.ik_quat.items()},
            {s: None if t is None else t[sel] for s, t in self.toes.items()},
            self.facing[sel],
            {s: t[sel] for s, t in self.twists.items()},
        )

    def move(self, sel, turn: float, shift: np.ndarray) -> None:
        """Turn the frames `sel` by `turn` radians about the vertical through the
        origin, then translate them by `shift` `(3,)` (what a changed turn or step
        does to everything after it). The legs' local rotations stay."""
        if turn:
            self.root[sel] = self.root[sel] @ yaw_matrix(turn)[0].T
            self.facing[sel] += turn
            hips = yaw(self.facing[sel])
            self.hips[sel] = hips.as_quat()
            self.hips_world[sel] = hips.as_matrix()
        self.root[sel] += shift

    def put(self, sel, other: LegPoses) -> None:
        """Write `other` into the frames `sel`."""
        self.root[sel] = other.root
        self.hips[sel] = other.hips
        self.hips_world[sel] = other.hips_world
        self.facing[sel] = other.facing
        for s in self.weights:
            self.weights[s][sel] = other.weights[s]
            self.ik[s][sel] = other.ik[s]
            self.ik_quat[s][sel] = other.ik_quat[s]
            self.twists[s][sel] = other.twists[s]
            if self.toes[s] is not None:
                self.toes[s][sel] = other.toes[s]


def pose_frames(
    score: Score,
    rig: Rig,
    keys: Keyframes,
    plan: FootstepPlan,
    beats: np.ndarray,
    smooth: bool = False,
    legs: LegPoses | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations `(n, joints, 4)` and root positions `(n, 3)` at `beats`.

    Each frame depends only on its neighbouring keyframes and on the plan, so
    any subset of frames can be posed on its own (the live session does).
    legs: `support_legs` at these beats, if known already."""
    local = interpolate_keyframes(keys, beats, smooth)
    if legs is None:
        fixed = legs_follow_plan_alone(rig)
        legs = support_legs(score, rig, plan, beats, None if fixed else local)
    finish_legs(rig, legs, local)
    return local, legs.root.copy()


def animate(
    score: Score,
    rig: Rig,
    keys: Keyframes,
    plan: FootstepPlan,
    fps: float = 30.0,
    smooth: bool = False,
) -> Motion:
    """The Motion of the score at `fps` frames per second."""
    local, root = pose_frames(score, rig, keys, plan, frame_beats(score, fps), smooth)
    return Motion(rig.skeleton, local, root, fps)


def legs_follow_plan_alone(rig: Rig) -> bool:
    """True if no joint between the pelvis and a hip joint is moved by the
    keyframes (they stay at rest): then `support_legs` needs no keyframes."""
    moved = {j for g in GROUPS for j in group_joints(rig, g)}
    return not any(j in moved for s in SIDES for j in _between(rig, rig.hips, rig.legs[s].root))


def support_legs(
    score: Score,
    rig: Rig,
    plan: FootstepPlan,
    beats: np.ndarray,
    local: np.ndarray | None = None,
    twists: dict[str, TwistTrack] | None = None,
) -> LegPoses:
    """The legs at `beats` as the plan and the leg gestures' timing make them
    (see LegPoses): planted feet, foot roll, the pelvis lowered to keep them in
    reach, and both legs solved by IK (FABRIK, then the PBD correction) in one batch.

    local: the keyframes' rotations `(n, joints, 4)` at these beats, needed only
    where a joint between the pelvis and a hip joint moves (see
    legs_follow_plan_alone). twists: the twist tracks of the legs and lower
    legs, if at hand (else built from the score)."""
    # the plan and the leg gestures' timing at the beats and at the foot roll's
    # grid times around them (_foot_rolls), each in one call
    beats = np.asarray(beats, dtype=float)
    n = beats.size
    # the beats at which the swings under way at `beats` began, solved with them
    # (their ankles are where those swings start from: _reach_at_lift_off)
    swings = {s: _swings_under_way(plan, s, beats) for s in SIDES}
    lift_offs = np.unique(np.concatenate([w[2] for w in swings.values()]))
    beats = np.concatenate([beats, lift_offs])
    grid = _roll_grid(rig, beats * score.seconds_per_beat)
    both = np.concatenate([beats, grid / score.seconds_per_beat])
    samples, at_grid = _split_samples(sample_plan(plan, both), beats.size)
    root = samples.pelvis.copy()
    hips_world = yaw(samples.facing).as_matrix()
    rest = rig.rest
    hip_offsets = {s: rest[rig.legs[s].root] - rest[rig.hips] for s in SIDES}
    limits = {s: _reach(rig, s) for s in SIDES}
    ankles, feet, toes = {}, {}, {}
    order = np.argsort(both, kind="stable")  # in order, each gesture's beats are a slice
    runs, grid_weights = {}, {}
    for s in SIDES:
        w, began = (np.empty(both.size) for _ in range(2))
        w[order], began[order] = leg_gesture_runs(score, s, both[order], plan)
        runs[s] = (w[: beats.size], began[: beats.size])
        grid_weights[s] = w[beats.size :]
    weights = {s: runs[s][0] for s in SIDES}
    # a foot is down (and must stay in reach) while its leg is not lifted into a gesture
    down = {s: samples.planted[s] & (weights[s] <= 0.0) for s in SIDES}
    rolls = _foot_rolls(score, rig, beats, samples, grid, at_grid, grid_weights)
    for s in SIDES:
        heel, up = rolls[s]
        ankle, foot, toe = _foot_pose(rig, s, samples.ground[s], samples.yaw[s], heel, up)
        ankle[:, 1] += samples.lift[s]
        ankles[s], feet[s], toes[s] = ankle, foot, toe
    # keep the feet that bear weight in reach: lower the pelvis where a leg would
    # still overstretch, as much as the foot bears (a foot the weight has left is
    # lifted off the floor instead: the leg reaches toward it, stretched to its limit)
    for s in SIDES:
        hip = root + apply(hips_world, hip_offsets[s])
        d = ankles[s] - hip
        horizontal = np.hypot(d[:, 0], d[:, 2])
        limit = limits[s]
        need = np.sqrt(np.clip(limit * limit - horizontal**2, 0.0, None))
        too_far = norm(d) > limit
        drop = np.where(too_far & down[s], (hip[:, 1] - ankles[s][:, 1]) - need, 0.0)
        root[:, 1] -= np.maximum(drop, 0.0) * bearing(plan, s, beats)
    # a swing starts where its foot hung at the lift-off (_reach_at_lift_off),
    # and a foot out of its hip's reach (dragged, or swinging there) hangs at
    # the end of a leg stretched to its limit (REACH of its length), not
    # straight: a knee that straightens fully bends again with an infinite
    # speed (the knee angle goes with the square root of the stretch left): it
    # jumped 0 -> 11 deg in a frame
    for s in SIDES:
        hip = root + apply(hips_world, hip_offsets[s])
        rows, f, lift_off = swings[s]
        start = n + np.searchsorted(lift_offs, lift_off)
        ankles[s][:n][rows] += _reach_at_lift_off(hip[start], ankles[s][start], limits[s], f)
        d = ankles[s] - hip
        far = norm(d) > limits[s]
        ankles[s][far] = hip[far] + normalize(d[far]) * limits[s]
    # the lift-offs' rows go: the rest is at `beats` alone
    beats, root, hips_world = beats[:n], root[:n], hips_world[:n]
    hips = yaw(samples.facing[:n])
    weights = {s: w[:n] for s, w in weights.items()}
    runs = {s: (w[:n], b[:n]) for s, (w, b) in runs.items()}
    for s in SIDES:
        ankles[s], feet[s] = ankles[s][:n], feet[s][:n]
        toes[s] = None if toes[s] is None else toes[s][:n]
    twisted = {}
    for s in SIDES:
        w = weights[s]
        if not np.any((w > 0.0) & (w < 1.0)):
            twisted[s] = np.zeros((beats.size, 2))
            continue
        names = (f"leg_{s}", f"lower_leg_{s}")
        pair = tuple(build_twist_track(score, p) if twists is None else twists[p] for p in names)
        twisted[s] = leg_twists(pair, beats, *runs[s])
    legs = [rig.legs[s] for s in SIDES]
    need = {s: weights[s] < 1.0 for s in SIDES}  # the leg is (partly) on the floor
    counts = [int(need[s].sum()) for s in SIDES]
    ik = {s: np.broadcast_to(np.eye(3), (n, 3, 3, 3)).copy() for s in SIDES}
    ik_quat = {s: np.tile([0.0, 0.0, 0.0, 1.0], (n, 3, 1)) for s in SIDES}
    if sum(counts):
        parents, hips_at, poles = [], [], []
        for s in SIDES:
            parent = hips_world[need[s]]
            hips_at.append(root[need[s]] + apply(parent, hip_offsets[s]))
            poles.append(apply(parent, FORWARD))
            for j in _between(rig, rig.hips, rig.legs[s].root):
                if local is not None:  # else at rest: identity (legs_follow_plan_alone)
                    parent = parent @ quat_matrix(local[need[s], j])
            parents.append(parent)
        lengths = np.concatenate(
            [
                np.tile([leg.upper_length, leg.lower_length], (c, 1))
                for leg, c in zip(legs, counts, strict=True)
            ]
        )
        chain, _ = solve_two_bone(
            np.concatenate(hips_at),
            np.concatenate([ankles[s][need[s]] for s in SIDES]),
            lengths,
            np.concatenate(poles),
            MAX_BEND,
        )
        pose = solve_limb(
            stack_limbs(legs, counts),
            np.concatenate(parents),
            chain[:, 1] - chain[:, 0],
            chain[:, 2] - chain[:, 1],
            None,
            end_limit=None,
            end_world=np.concatenate([feet[s][need[s]] for s in SIDES]),
        )
        solved = np.stack([pose.root, pose.middle, pose.end], axis=1)  # (m, 3, 3, 3)
        quats = matrix_quat(solved)
        start = 0
        for s, c in zip(SIDES, counts, strict=True):
            ik[s][need[s]] = solved[start : start + c]
            ik_quat[s][need[s]] = quats[start : start + c]
            start += c
    toe_quats = {s: None if toes[s] is None else toes[s].as_quat() for s in SIDES}
    facing = np.array(samples.facing[:n], dtype=float)
    return LegPoses(
        root, hips.as_quat(), hips_world, weights, ik, ik_quat, toe_quats, facing, twisted
    )


def _reach(rig: Rig, side: str) -> float:
    """The most, metres, the leg on `side` stretches from its hip to its ankle:
    REACH of its own length (the two legs of a captured skeleton differ)."""
    leg = rig.legs[side]
    return REACH * (leg.upper_length + leg.lower_length)


def _swings_under_way(
    plan: FootstepPlan, side: str, beats: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where `beats` `(n,)` fall inside a swing of the foot on `side`: those
    beats' indices `(m,)`, how far through their swings they are `(m,)` (0–1),
    and the beats at which those swings lift off `(m,)`."""
    seg = foot_arrays(plan, side)
    idx = np.clip(np.searchsorted(seg["t0"], beats, side="right") - 1, 0, seg["t0"].size - 1)
    t0, t1 = seg["t0"][idx], seg["t1"][idx]
    rows = np.flatnonzero((seg["kind"][idx] == SWING_KIND) & (beats > t0) & (beats < t1))
    f = (beats[rows] - t0[rows]) / (t1[rows] - t0[rows])
    return rows, f, t0[rows]


def _reach_at_lift_off(
    hip: np.ndarray, ankle: np.ndarray, limit: float, f: np.ndarray
) -> np.ndarray:
    """What moves a swinging ankle's target `(m, 3)` at `f` `(m,)` of its swing
    off the plan's path: a foot that lifts off out of its hip's reach hangs,
    at the lift-off, at the end of its leg stretched to `limit` metres (short
    of its planted place), and its swing starts from there, easing onto the plan's path
    (smoothstep) as the plan's path eases away from the planted place. Without
    it the path began at the planted place, out of reach: the leg stayed
    straight until the path came within reach and then bent at once (the
    cha-cha's quick steps: knees 0 → 45° in a frame at 30 fps). hip, ankle:
    `(m, 3)` the hip joint and the ankle's target at each swing's lift-off."""
    d = ankle - hip
    far = np.maximum(norm(d) - limit, 0.0)
    offset = -normalize(d) * far[:, None]
    e = f * f * (3.0 - 2.0 * f)
    return (1.0 - e)[:, None] * offset


def finish_legs(rig: Rig, legs: LegPoses, local: np.ndarray) -> None:
    """Write the pelvis' rotation and both legs into `local` `(n, joints, 4)`,
    which holds the keyframes' rotations at these frames: a leg on the floor takes
    its IK pose, a lifting leg blends from it toward its gesture, a gesturing leg
    keeps its foot above the floor.

    The blend takes the twist the score wrote (`LegPoses.twists`) off the
    gesture's pose, turns the knee and ankle the shortest way from the IK
    pose to that, and the hip along `blend_upper`'s path (the thigh swings
    between the two lines, through a waypoint leaned under the gesture's line
    and forward where they are far apart, and turns about its own line by the
    twist left between the poses, a half turn the outward way),
    then turns hip and knee through the written twist about the segment's
    own line: a leg twisted half a turn, whose two poses are half a turn
    apart, comes down the way the score turned it, a leg at place high comes
    down in front, and a knee the gesture turned back (a shin forward of the
    thigh) turns the way the gesture turned it in every frame, not whichever
    is shortest in that frame."""
    local[:, rig.hips] = legs.hips
    joints = {s: [rig.legs[s].root, rig.legs[s].middle, rig.legs[s].end] for s in SIDES}
    out = {}
    for s in SIDES:
        out[s] = local[:, joints[s]]  # a copy: the gesture's pose
        out[s][:, 2] = [0.0, 0.0, 0.0, 1.0]  # a gesturing foot continues its shin
    # lifting into (or out of) a leg gesture: from the IK pose toward the gesture
    blend = {s: (legs.weights[s] > 0.0) & (legs.weights[s] < 1.0) for s in SIDES}
    if any(np.any(b) for b in blend.values()):
        a = np.concatenate([legs.ik[s][blend[s]] for s in SIDES])
        b = quat_matrix(np.concatenate([out[s][blend[s]] for s in SIDES]))
        w = np.concatenate([legs.weights[s][blend[s]] for s in SIDES])
        # the hip and knee twist (solve_limb: about the segment's rest line, last)
        axes = np.concatenate(
            [
                np.tile([rig.legs[s].upper_rest, rig.legs[s].lower_rest], (int(blend[s].sum()), 1))
                for s in SIDES
            ]
        )
        twist = np.concatenate([legs.twists[s][blend[s]] for s in SIDES]).reshape(-1)
        untwisted = b.copy()
        untwisted[:, :2] = b[:, :2] @ axis_angle_matrix(axes, twist).reshape(-1, 2, 3, 3)
        rel = Rotation.from_matrix((transpose(a) @ untwisted).reshape(-1, 3, 3), assume_valid=True)
        rel = rel.as_rotvec().reshape(-1, 3, 3) * w[:, None, None]
        mixed = a @ rotvec_matrix(rel)
        fronts = [np.tile(rig.legs[s].open_side, (int(blend[s].sum()), 1)) for s in SIDES]
        ups = np.broadcast_to(UP, (w.size, 3))  # the pelvis turns about the vertical only
        mixed[:, 0] = blend_upper(
            a[:, 0], untwisted[:, 0], w, axes[0::2], np.concatenate(fronts), ups
        )
        turn = axis_angle_matrix(axes, -np.repeat(w, 2) * twist).reshape(-1, 2, 3, 3)
        mixed[:, :2] = mixed[:, :2] @ turn
        mixed = matrix_quat(mixed)
        start = 0
        for s in SIDES:
            c = int(blend[s].sum())
            out[s][blend[s]] = mixed[start : start + c]
            start += c
    for s in SIDES:
        leg = rig.legs[s]
        w = legs.weights[s]
        on_floor = w <= 0.0
        out[s][on_floor] = legs.ik_quat[s][on_floor]
        lifted = w > 0.0
        if np.any(lifted):
            kept = _keep_above_floor(
                rig, s, legs.root[lifted], legs.hips_world[lifted], out[s][lifted]
            )
            # the foot's correction comes in with the gesture's weight over the
            # first FLOOR_EASE of it: the leg on the floor has none (its foot is
            # where the plan puts it), and all at once it flexed 32° in a frame
            ease = np.clip(w[lifted] / FLOOR_EASE, 0.0, 1.0)
            foot = _slerp_rows(out[s][lifted][:, 2], kept[:, 2], ease)
            kept[:, 2] = foot
            out[s][lifted] = kept
        local[:, joints[s]] = out[s]
        if legs.toes[s] is not None and leg.toe is not None:
            # a foot on its ball has its toes bent flat on the floor: lifting into
            # a gesture they straighten as the leg follows it (at once, they
            # turned 39° in a frame), slerped to rest by the gesture's weight
            toes = legs.toes[s].copy()
            if np.any(lifted):
                bent = Rotation.from_quat(toes[lifted]).as_rotvec()
                toes[lifted] = Rotation.from_rotvec((1.0 - w[lifted])[:, None] * bent).as_quat()
            local[:, leg.toe] = toes


FLOOR_EASE = 0.25  # of a leg gesture's weight, over which its foot's floor correction comes in


def _slerp_rows(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Quaternions `(n, 4)` a fraction `t` `(n,)` of the way from `a` to `b` `(n, 4)`."""
    ra = Rotation.from_quat(a)
    step = (ra.inv() * Rotation.from_quat(b)).as_rotvec() * t[:, None]
    return (ra * Rotation.from_rotvec(step)).as_quat()


def _keep_above_floor(
    rig: Rig, side: str, root: np.ndarray, hips_world: np.ndarray, quats: np.ndarray
) -> np.ndarray:
    """A gesturing leg whose foot would go through the floor (toes flexed up
    as far as MAX_FLEX, heel more than HEEL_SINK under it, ankle under MIN_ANKLE) is bent
    at the knee, in the plane it already moves in, until the ankle is back up
    (LabanDancer 3.3.5: the foot never goes through the floor).

    hips_world: `(n, 3, 3)`; quats: `(n, 3, 4)` local rotations of hip, knee and
    ankle; returns them, corrected."""
    leg = rig.legs[side]
    rest = rig.rest
    hip = root + apply(hips_world, rest[leg.root] - rest[rig.hips])
    local = quat_matrix(quats)
    root_world = hips_world @ local[:, 0]
    knee = hip + apply(root_world, rest[leg.middle] - rest[leg.root])
    mid_world = root_world @ local[:, 1]
    ankle = knee + apply(mid_world, rest[leg.end] - rest[leg.middle])
    out = quats.copy()
    # first the foot flexes up, so that its toes clear the floor
    foot_world = mid_world @ local[:, 2]
    points = [leg.tip - rest[leg.end]] + ([rest[leg.toe] - rest[leg.end]] if leg.toe else [])
    lowest = _lowest_point(ankle, foot_world, points)
    under = lowest < -1e-9
    if np.any(under):
        axis = apply(mid_world[under], [1.0, 0.0, 0.0])
        foot_under = foot_world[under]
        flex = _flex_to_floor(ankle[under], axis, foot_under, points)
        flexed = rotvec_matrix(-axis * flex[:, None]) @ foot_under
        out[under, 2] = matrix_quat(transpose(mid_world[under]) @ flexed)
        foot_world = foot_world.copy()
        foot_world[under] = flexed
    # then, if the ankle is too low for the foot, as it now is, to clear the
    # floor (its heel too: flexed up, it goes down), the knee bends
    heel = np.array([0.0, rig.floor - rest[leg.end][1], -HEEL_BACK])  # ankle → heel at rest
    depth = -np.min([apply(foot_world, v)[:, 1] for v in [*points, heel]], axis=0)
    floor_height = np.maximum(MIN_ANKLE, depth - HEEL_SINK)
    low = ankle[:, 1] < floor_height - 1e-9
    if not np.any(low):
        return out
    target = ankle[low].copy()
    target[:, 1] = floor_height[low]
    # the knee keeps to its side of the hip–ankle line (or goes the way the
    # thigh faces: forward, or where its twist has turned it)
    line = normalize(ankle[low] - hip[low])
    bend = knee[low] - hip[low]
    bend = bend - np.sum(bend * line, axis=-1, keepdims=True) * line
    forward = apply(root_world[low], FORWARD)
    pole = np.where(norm(bend, keepdims=True) > 1e-3, bend, forward)
    lengths = np.array([leg.upper_length, leg.lower_length])
    chain, _ = solve_two_bone(hip[low], target, lengths, pole, MAX_BEND)
    # and the knee keeps its twist about the shin (a lower leg's turn symbol)
    knee_local = local[low, 1]
    shin_rest = np.broadcast_to(leg.lower_rest, (knee_local.shape[0], 3))
    own = transpose(swing_matrix(shin_rest, apply(knee_local, leg.lower_rest))) @ knee_local
    across = np.broadcast_to(normalize(cross(leg.lower_rest, FORWARD)), shin_rest.shape)
    knee_twist = signed_angle(across, apply(own, across), shin_rest)
    pose = solve_limb(
        leg,
        hips_world[low],
        chain[:, 1] - chain[:, 0],
        chain[:, 2] - chain[:, 1],
        None,
        lower_twist=-knee_twist,
        end_limit=None,
        end_world=foot_world[low],
    )
    out[low] = matrix_quat(np.stack([pose.root, pose.middle, pose.end], axis=1))
    return out


def _flex_to_floor(
    ankle: np.ndarray, axis: np.ndarray, foot_world: np.ndarray, points: list[np.ndarray]
) -> np.ndarray:
    """The least flexion `(n,)` radians (a turn by −angle about `axis` `(n, 3)`,
    at most MAX_FLEX) that brings every foot point (rest offsets from the
    ankle, turned by `foot_world` `(n, 3, 3)`) up to the floor.

    Turned about a fixed axis, a point's height is A + B cos θ + C sin θ: the
    three numbers come from its height at 0, π/2 and π (scipy's rotations),
    and it comes up to the floor where that sinusoid rises through 0."""
    heights = [
        ankle[:, 1, None]
        + np.stack([apply(rotvec_matrix(-axis * a) @ foot_world, v)[:, 1] for v in points], axis=1)
        for a in (0.0, 0.5 * np.pi, np.pi)
    ]  # each (n, points)
    h0, h90, h180 = heights
    a = 0.5 * (h0 + h180)
    b = 0.5 * (h0 - h180)
    c = h90 - a
    r = np.hypot(b, c)
    reach = np.divide(-a, r, out=np.full_like(a, np.inf), where=r > 1e-12)
    rise = np.mod(np.arctan2(c, b) - np.arccos(np.clip(reach, -1.0, 1.0)), 2 * np.pi)
    # a point already up needs nothing; one that never gets there, all there is
    angle = np.where(h0 >= 0.0, 0.0, np.where(np.abs(reach) <= 1.0, rise, MAX_FLEX))
    return np.minimum(angle.max(axis=1), MAX_FLEX)


def _lowest_point(
    ankle: np.ndarray, foot_world: np.ndarray, points: list[np.ndarray]
) -> np.ndarray:
    """Height `(n,)` of the lowest of the foot's points (rest offsets from the ankle);
    foot_world: `(n, 3, 3)`."""
    return np.min([ankle[:, 1] + apply(foot_world, v)[:, 1] for v in points], axis=0)


def _rolled_heels(
    rig: Rig,
    s: str,
    samples,
    root: np.ndarray,
    hips_world: np.ndarray,
    down: np.ndarray,
) -> np.ndarray:
    """Each frame's heel raise `(n,)` metres the foot on side `s` needs: the
    plan's, and where the foot is down and out of the hip's reach the foot roll
    (LabanDancer 3.3.3): it rises onto its ball, as little as brings it within
    reach and no further than where the ankle comes closest to the hip."""
    heel = samples.releve[s].copy()
    hip = root + apply(hips_world, rig.rest[rig.legs[s].root] - rig.rest[rig.hips])
    limit = _reach(rig, s)
    ankle, _, _ = _foot_pose(rig, s, samples.ground[s], samples.yaw[s], heel, toes=False)
    far = down & (norm(ankle - hip) > limit)
    if np.any(far):
        lo = heel[far].copy()
        g, y = samples.ground[s][far], samples.yaw[s][far]
        roll = _BallRoll(rig, s, g, y, hip[far])
        hi = np.maximum(np.minimum(roll.closest(), MAX_ROLL), lo)
        heel[far] = roll.within(limit, lo, hi)
    return heel


ROLL_GRID_SECONDS = 1.0 / 60.0  # the times (multiples of this) at which the roll is found


def _pitch_shapes(rig: Rig) -> dict[str, tuple[float, float, float]]:
    """Per foot, what turns a heel raise into the foot's pitch: the ball → ankle
    vector's rise at rest, its length and its angle above the floor."""
    shapes = {}
    for s in SIDES:
        leg = rig.legs[s]
        v = rig.rest[leg.end] - (rig.rest[leg.toe] if leg.toe is not None else leg.tip)
        shapes[s] = (v[1], float(np.linalg.norm(v)), math.atan2(v[1], math.hypot(v[0], v[2])))
    return shapes


def _pitch(shape: tuple[float, float, float], heel: np.ndarray) -> np.ndarray:
    """A heel raise `(n,)` metres as the foot's pitch `(n,)` radians."""
    up, length, angle0 = shape
    return np.arcsin(np.clip((up + heel) / length, -1.0, 1.0)) - angle0


def _roll_grid(rig: Rig, t: np.ndarray) -> np.ndarray:
    """The times `(m,)` seconds on the foot roll's grid (ROLL_GRID_SECONDS)
    whose cones can reach any of the times `t` `(n,)` seconds (`_foot_rolls`)."""
    if t.size == 0:
        return np.zeros(0)
    return _grid_around(t, roll_reach(rig), ROLL_GRID_SECONDS)


def roll_reach(rig: Rig) -> float:
    """How far, seconds, the foot roll at a time looks at the plan around it
    (`_foot_rolls`' cones): a cone from further off is under any pitch there.
    An edit of the plan changes the feet up to this much (and a grid step)
    before and after it."""
    shapes = _pitch_shapes(rig)
    most = max(float(_pitch(shapes[s], np.array([MAX_ROLL]))[0]) for s in SIDES)
    return (most + HEEL_STRIKE) / FOOT_PITCH_SPEED


def _split_samples(samples: SupportSamples, n: int) -> tuple[SupportSamples, SupportSamples]:
    """Plan samples at two sets of beats, the first `n` and the rest, taken apart."""
    parts = []
    for cut in (slice(None, n), slice(n, None)):
        fields = [None if samples.pelvis is None else samples.pelvis[cut], samples.facing[cut]]
        fields += [
            {s: v[cut] for s, v in getattr(samples, name).items()}
            for name in ("ground", "yaw", "releve", "lift", "planted", "toe_up")
        ]
        parts.append(SupportSamples(*fields))
    return parts[0], parts[1]


def _foot_rolls(
    score: Score,
    rig: Rig,
    beats: np.ndarray,
    samples,
    grid: np.ndarray,
    at,
    grid_weights: dict[str, np.ndarray],
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each foot's heel raise `(n,)` metres and toe raise `(n,)` radians at
    `beats` (`samples`: the plan there), for `_foot_pose`: the plan's relevé,
    heel strike (footsteps.sample_plan's toe_up) and the foot roll that
    `_rolled_heels` needs, together pitching the foot no faster than
    FOOT_PITCH_SPEED. A foot rolls onto its ball before the pelvis has taken it
    out of reach, keeps the roll it lifts off with and lowers it in the air (a
    trailing foot), comes down on its ball where it lands out of reach, and
    strikes with its heel only as far as the time left after unrolling allows,
    rather than turn in a frame what a dancer turns in a tenth of a second.

    The foot's pitch beyond the relevé (up: the roll needed; down: the toes
    raised) is found at times on a fixed grid of ROLL_GRID_SECONDS around
    `beats`: at those times the highest of the cones of slope FOOT_PITCH_SPEED
    on them (a morphological dilation), and between them the straight line
    between theirs: never less than the roll needed at a grid time, and as a
    function of time no faster than FOOT_PITCH_SPEED. It depends on the beat
    alone, not on which other frames are asked for, nor on the frame rate.

    grid: those times `(m,)` seconds (`_roll_grid` of the beats' seconds), `at`
    the plan sampled there and `grid_weights` the legs' gesture weights there
    (`leg_gesture_weight`)."""
    spb = score.seconds_per_beat
    shapes = _pitch_shapes(rig)

    def pitch(s: str, heel: np.ndarray) -> np.ndarray:  # a heel raise as the foot's pitch
        return _pitch(shapes[s], heel)

    most = {s: float(pitch(s, np.array([MAX_ROLL]))[0]) for s in SIDES}  # radians
    t = np.asarray(beats, dtype=float) * spb
    out = {s: (samples.releve[s].copy(), np.zeros(t.size)) for s in SIDES}
    if t.size == 0:
        return out
    hips_world = yaw(at.facing).as_matrix()
    rate = FOOT_PITCH_SPEED
    for s in SIDES:
        down = at.planted[s] & (grid_weights[s] <= 0.0)
        need = _rolled_heels(rig, s, at, at.pelvis, hips_world, down)
        extra = np.clip(pitch(s, need) - pitch(s, at.releve[s]), 0.0, most[s])
        extra -= np.minimum(at.toe_up[s], HEEL_STRIKE)
        if not np.any(extra != 0.0):
            continue
        # the dilation at the grid points: the cones of the points up to each
        # one, and of those from it on; between grid points, the straight line
        # between theirs (no steeper than the cones). The cones themselves
        # dipped there (a V of FOOT_PITCH_SPEED · ROLL_GRID_SECONDS / 2, 3°,
        # under a roll that rises slowly): at frame rates off the grid (120
        # fps) a trailing leg overstretched between grid points and its knee
        # jumped 0 ↔ 11.5° at 60 Hz
        ahead = np.maximum.accumulate(extra + rate * grid) - rate * grid
        behind = (np.maximum.accumulate((extra - rate * grid)[::-1]) + rate * grid[::-1])[::-1]
        turned = np.interp(t, grid, np.maximum(ahead, behind))
        up, length, angle0 = shapes[s]
        turned = np.minimum(pitch(s, out[s][0]) + turned, 0.5 * math.pi - angle0)
        heel = length * np.sin(np.maximum(turned, 0.0) + angle0) - up
        out[s] = (np.maximum(heel, 0.0), np.maximum(-turned, 0.0))
    return out


def _grid_around(t: np.ndarray, reach: float, step: float) -> np.ndarray:
    """The multiples of `step` `(m,)`, ascending, within `reach` of any of `t` (seconds)."""
    lo = np.floor((t - reach) / step).astype(np.int64)
    hi = np.ceil((t + reach) / step).astype(np.int64)
    order = np.argsort(lo, kind="stable")
    lo, hi = lo[order], np.maximum.accumulate(hi[order])
    # runs of overlapping ranges, each one range
    starts = np.concatenate([[True], lo[1:] > hi[:-1] + 1])
    first, last = lo[starts], np.append(hi[np.flatnonzero(starts)[1:] - 1], hi[-1])
    index = np.concatenate([np.arange(a, b + 1) for a, b in zip(first, last, strict=True)])
    return index * step


def _on_ball(rig: Rig, side: str, ground: np.ndarray, heading: np.ndarray):
    """A foot pivoting on its ball: the ball → ankle vector at rest `(3,)`, its
    length, its angle above the floor, the feet's headings as matrices `(n, 3,
    3)` and the balls on the floor `(n, 3)` for floor points under the ankles
    `ground` `(n, 3)`."""
    leg = rig.legs[side]
    rest = rig.rest
    pivot = rest[leg.toe] if leg.toe is not None else leg.tip
    v = rest[leg.end] - pivot
    length = float(np.linalg.norm(v))
    angle0 = math.atan2(v[1], math.hypot(v[0], v[2]))
    turn = yaw_matrix(heading)
    ball = ground + apply(turn, [-v[0], 0.0, -v[2]])
    ball[:, 1] = pivot[1] - rig.floor
    return v, length, angle0, turn, ball


class _BallRoll:
    """A foot pivoting on its ball (as `_ankle_on_ball`), seen from `hip` `(n, 3)`.

    The ankle turns on a circle about the ball: its squared distance to the hip
    is a constant plus A cos p + B sin p of the pitch p, read off scipy's
    rotations at p = 0, π/2 and π, so the distance at any heel raise costs a
    few array operations."""

    def __init__(
        self, rig: Rig, side: str, ground: np.ndarray, heading: np.ndarray, hip: np.ndarray
    ) -> None:  # noqa: D107
        v, length, angle0, turn, ball = _on_ball(rig, side, ground, heading)
        away = ball - hip
        # (ball − hip)·(ankle − ball) at pitches 0, π/2 and π
        pitched = apply(_pitch_probes(), v)
        at0, at90, at180 = (np.sum(away * apply(turn, q), axis=-1) for q in pitched)
        self.c = 0.5 * (at0 + at180)
        self.a, self.b = 0.5 * (at0 - at180), at90 - self.c
        self.v, self.length, self.angle0 = v, length, angle0
        # |ankle − hip|² = |ball − hip|² + |ankle − ball|² + 2 (ball − hip)·(ankle − ball)
        self.base = np.sum(away * away, axis=-1) + float(v @ v) + 2.0 * self.c

    def squared_distance(self, heel: np.ndarray) -> np.ndarray:
        """The squared ankle–hip distance `(n,)` with the heel raised `heel` `(n,)` metres."""
        p = np.arcsin(np.clip((self.v[1] + heel) / self.length, -1.0, 1.0)) - self.angle0
        return self.base + 2.0 * (self.a * np.cos(p) + self.b * np.sin(p))

    def within(self, limit: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The least heel raise `(n,)` metres in [lo, hi] that brings the ankle
        within `limit` metres of the hip (hi where none does; the ankle is
        further than that at lo). On the circle the squared distance is
        base + 2R cos(p − φ), R = hypot(A, B), φ = atan2(B, A): it comes down
        through limit² where p − φ = arccos((limit² − base) / 2R). Found in
        closed form, it is continuous in the inputs: a bisection stopped at
        0.03 mm gave two answers that far apart for inputs 1e-16 m apart."""
        a, b, angle0 = self.a, self.b, self.angle0
        p_lo, p_hi = (
            np.arcsin(np.clip((self.v[1] + h) / self.length, -1.0, 1.0)) - angle0 for h in (lo, hi)
        )
        r = np.hypot(a, b)
        k = np.divide(limit * limit - self.base, 2.0 * r, out=np.full_like(r, 2.0), where=r > 0)
        down = np.arctan2(b, a) + np.arccos(np.clip(k, -1.0, 1.0))
        # the crossing downward at p_lo or after it (one a rounding error before
        # p_lo is at p_lo, not a turn later)
        p = p_lo + np.maximum(np.mod(down - p_lo + 1e-12, 2 * math.pi) - 1e-12, 0.0)
        reached = (np.abs(k) <= 1.0) & (p <= p_hi)
        heel = self.length * np.sin(p + angle0) - self.v[1]
        out = np.where(reached, np.clip(heel, lo, hi), hi)
        # an ankle within reach at lo already (the caller's test of that can
        # round the other way) stays at lo
        return np.where(self.squared_distance(lo) <= limit * limit, lo, out)

    def closest(self) -> np.ndarray:
        """The heel raise `(n,)` metres at which the ankle comes closest to the
        hip: the sinusoid is least at p = atan2(B, A) + π, taken between the flat
        foot and the ankle straight over the ball."""
        a, b, angle0 = self.a, self.b, self.angle0
        top = 0.5 * math.pi - angle0  # the ankle straight over the ball
        lowest = np.mod(np.arctan2(b, a) + math.pi, 2 * math.pi)
        lowest = np.where(lowest > math.pi, lowest - 2 * math.pi, lowest)
        # the least of the sinusoid between flat and `top`: inside, or at an end
        candidates = np.stack([np.clip(lowest, 0.0, top), np.zeros_like(a), np.full_like(a, top)])
        values = a * np.cos(candidates) + b * np.sin(candidates)
        best = candidates[np.argmin(values, axis=0), np.arange(a.size)]
        return self.length * np.sin(best + angle0) - self.v[1]


_PROBES: list[np.ndarray] = []


def _pitch_probes() -> np.ndarray:
    """The pitches 0, π/2 and π about +x as matrices `(3, 3, 3)` (scipy's, made once)."""
    if not _PROBES:
        _PROBES.append(rotvec_matrix(np.outer([0.0, 0.5 * math.pi, math.pi], [1.0, 0.0, 0.0])))
    return _PROBES[0]


def _closest_roll(
    rig: Rig, side: str, ground: np.ndarray, heading: np.ndarray, hip: np.ndarray
) -> np.ndarray:
    """The heel raise `(n,)` metres at which a foot pivoting on its ball (as
    `_ankle_on_ball`) brings the ankle closest to `hip` `(n, 3)` (`_BallRoll.closest`)."""
    return _BallRoll(rig, side, ground, heading, hip).closest()


def _ankle_on_ball(rig: Rig, side: str, ground: np.ndarray, heading: np.ndarray):
    """A function giving the ankle positions `(n, 3)` of a foot that pivots on its
    ball with the heel raised by `heel` metres `(n,)` (as `_foot_pose` does),
    with what does not depend on the heel worked out once."""
    v, length, angle0, turn, ball = _on_ball(rig, side, ground, heading)

    def ankle(heel: np.ndarray) -> np.ndarray:
        pitch = np.arcsin(np.clip((v[1] + heel) / length, -1.0, 1.0)) - angle0
        pitched = apply(rotvec_matrix(np.outer(pitch, [1.0, 0.0, 0.0])), v)
        return ball + apply(turn, pitched)

    return ankle


def _foot_pose(
    rig: Rig,
    side: str,
    ground: np.ndarray,
    heading: np.ndarray,
    heel: np.ndarray,
    toe_up: np.ndarray | None = None,
    toes: bool = True,
) -> tuple[np.ndarray, np.ndarray, Rotation | None]:
    """Ankle positions `(n, 3)`, foot world rotations `(n, 3, 3)` and toe local
    rotations of a foot on the floor whose heel is raised by `heel` metres `(n,)`,
    or whose toes are raised by `toe_up` radians about the heel (a heel strike).

    A raised heel pitches the foot about the ball (the toe joint, or the toe tip
    where the skeleton has none), which stays where it is, and the toes bend
    back to stay flat; raised toes pitch it about the heel, under the ankle.
    ground: `(n, 3)` the point under the ankle at rest; heading: `(n,)` radians.
    toes: False to leave the toes' rotations out (None).
    """
    leg = rig.legs[side]
    rest = rig.rest
    n = ground.shape[0]
    pivot = rest[leg.toe] if leg.toe is not None else leg.tip
    v = rest[leg.end] - pivot  # ball → ankle at rest
    flat = math.hypot(v[0], v[2])
    length = float(np.linalg.norm(v))
    angle0 = math.atan2(v[1], flat)
    pitch = np.arcsin(np.clip((v[1] + heel) / length, -1.0, 1.0)) - angle0
    if toe_up is not None:
        # the heel strike takes off the roll (continuous through the flat foot):
        # a foot still pitched up pivots on its ball, one pitched down on its heel
        pitch = pitch - toe_up
    # the heading and the pitch in one scipy call
    turns = rotvec_matrix(
        np.concatenate([np.outer(heading, [0.0, 1.0, 0.0]), np.outer(pitch, [1.0, 0.0, 0.0])])
    )
    turn, pitched = turns[:n], turns[n:]
    foot = turn @ pitched
    ball = ground + apply(turn, [-v[0], 0.0, -v[2]])
    ball[:, 1] = pivot[1] - rig.floor
    ankle = ball + apply(foot, v)
    if toe_up is not None and np.any(pitch < 0.0):
        on_heel = pitch < 0.0
        # the heel: on the floor under the ankle, HEEL_BACK behind it
        h = np.array([0.0, rig.floor - rest[leg.end][1], -HEEL_BACK])  # ankle → heel at rest
        heel_point = ground + apply(turn, [0.0, 0.0, -HEEL_BACK])
        heel_point[:, 1] = 0.0
        ankle_on_heel = heel_point - apply(foot, h)
        ankle = np.where(on_heel[:, None], ankle_on_heel, ankle)
        pitch = np.where(on_heel, 0.0, pitch)
    toe = None
    if toes and leg.toe is not None:
        toe = Rotation.from_rotvec(np.outer(-pitch, [1.0, 0.0, 0.0]))
    return ankle, foot, toe


def _between(rig: Rig, ancestor: int, joint: int) -> list[int]:
    """Joints strictly between `ancestor` and `joint`, from the top down."""
    path = []
    j = int(rig.skeleton.parents[joint])
    while j not in (ancestor, -1):
        path.append(j)
        j = int(rig.skeleton.parents[j])
    return path[::-1]


def score_to_motion(
    score: Score, fps: float = 30.0, skeleton: Skeleton | None = None, smooth: bool = False
) -> Motion:
    """Laban2Skel: the animation of `score` at `fps` for `skeleton` (the default dancer if None)."""
    if skeleton is None:
        from daskel_app.skeleton.dancer import default_skeleton

        skeleton = default_skeleton()
    rig = Rig(skeleton)
    keys = solve_keyframes(score, rig)
    plan = plan_footsteps(score, rig)
    return animate(score, rig, keys, plan, fps, smooth)
