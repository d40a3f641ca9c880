"""Supports → footsteps → the pelvis path (LabanDancer 3.3.2–3.3.6).

Each support symbol is a step of that foot in its direction relative to the
facing, measured from the body's centre (where the pelvis stands over both
feet); place closes the foot under its hip. The step length depends on the
direction and the level (forward and back longer than sideways, steps on the
balls of the feet shorter). Low bends the knees (plié), high raises the heels
(relevé). The weight moves during the symbol so that the pelvis ends over the
new support (over both feet when both columns hold a symbol). A turn symbol
pivots the whole body on that foot. A gap in both support columns between
two supports is a flight: the pelvis follows a ballistic arc, at the speed it
leaves the takeoff support with from where it leaves it to where it must be
as the landing foot touches the floor, rising under gravity as the time in
the air gives.

Positions are world metres (y up); times are beats; the facing is radians
about +y (0 faces +z; clockwise turns, toward the right, make it smaller).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from operator import attrgetter, itemgetter

import numpy as np

from daskel_app.engine.laban2skel.com_path import (
    CHUNK_BEATS,
    knot_times,
    optimise_com_path,
    pelvis_spline,
)
from daskel_app.engine.laban2skel.geometry import yaw_matrix
from daskel_app.engine.laban2skel.rig import SIDES, STANDING_REACH, Rig
from daskel_app.notation.score import Movement, Score
from daskel_app.notation.symbols import (
    Direction,
    Level,
    direction_vector,
    is_turn,
    split_direction,
    turn_degrees,
)

GRAVITY = 9.81
# Step lengths as fractions of the leg length (LabanDancer: forward > sideways).
STEP_FORWARD = 0.45
STEP_DIAGONAL = 0.40
STEP_SIDE = 0.30
STEP_HIGH_FACTOR = 0.6  # on the balls of the feet
PLIE_DEPTH = 0.12  # fraction of the leg length the pelvis lowers in plié
RELEVE_HEIGHT = 0.07  # metres the heels rise in relevé
SWING_LIFT = 0.06  # metres the ankle lifts mid-swing
# metres a running foot's ankle lifts mid-way from its takeoff to its landing
# (above the body's rise in the flights): it leaves the floor as the body does,
# and passes the supporting foot with its knee well bent
RUN_LIFT = 0.15
# A step that would put a foot across the other's line (a crossing step: the left
# foot to the right of the right one, or less than CROSS_GAP to its left) lands
# CROSS_CLEARANCE in front of the other foot (behind, for a step with a backward
# part), so the legs pass each other rather than through each other. Skel2Laban
# takes that clearance out again when it reads the step (supports.read_feet).
CROSS_GAP = 0.12  # metres, sideways between the ankles
SWING_CLEARANCE = 0.18  # metres a swinging ankle keeps from the other, bowing out
CROSS_CLEARANCE = 0.2  # metres, forward or back
PELVIS_SWAY = 0.8  # how far toward the supporting foot the pelvis moves sideways
# The highest the pelvis rises in a flight, metres: g t²/8 for a flight of t
# seconds up to about 0.7 s (an elite dancer's or jumper's flight; a grand jeté
# stays some 0.6-0.7 s in the air). A longer gap in the score keeps this apex
# (a floatier arc) instead of throwing the dancer over a metre up.
MAX_FLIGHT_RISE = 0.6
# A step away from the only support is a small hop in the symbol's own time
# (off the floor from its start to the stepping foot's landing): it rises as
# that time gives, but the score writes no flight there, so it stays a hop
# close to the floor, at most this high, metres (a quarter second gives 7.7 cm).
STEP_HOP_RISE = 0.05
# A travelling flight: the body speeds up evenly to its speed in the air over
# the last TAKEOFF_SHARE of the takeoff support (the push-off: it leaves the
# floor ahead of the takeoff feet) and slows down evenly over LANDING_SHARE of
# the landing support (it lands behind the landing feet and is over them at
# the symbol's end, where the planner puts it). A push over the whole takeoff
# support would start it moving as that support begins (a support between two
# sideways leaps then reads as on both feet, Skel2Laban, test_skel2laban_jumps).
TAKEOFF_SHARE = 0.5
LANDING_SHARE = 1.0
FLIGHT_LEAP_GAIN = 0.8  # a leap or running step is up to this much longer than a step
FLIGHT_HOP_GAIN = 0.25  # a hop, much less
FLIGHT_FULL_SECONDS = 0.4  # flight time that gives the full gain
REACH = STANDING_REACH  # fraction of its length a supporting leg may stretch to (as standing)
CONTACT = 0.6  # the fraction of a step from the weight at which the stepping foot comes down
HEEL_STRIKE = math.radians(15.0)  # toes raised when the heel strikes the floor
SWING_TOE_UP = 0.35  # the last fraction of a swing, in which the toes rise
HEEL_TO_FLAT_SECONDS = 0.1  # from the heel strike to the foot flat (walking's loading response)
# The fastest a foot pitches (rolls onto its ball or back, lands and lowers its
# toes), radians per second. A walking foot turns at up to some 400-500 °/s in
# the sagittal plane, around toe-off and early swing (Winter, Biomechanics and
# Motor Control of Human Movement, foot-segment kinematics of natural cadence);
# a roll or a heel strike that would need more is made shallower or earlier.
FOOT_PITCH_SPEED = math.radians(360.0)


@dataclass
class FootSegment:
    """A stretch of one foot's path: `kind` is 'planted', 'swing', 'pivot' or 'air'.

    p0, p1: ground points under the ankle (y = 0 plane, world metres);
    yaw0, yaw1: the foot's heading (radians about +y); releve0/1: heel raise
    (metres) at each end; lift: the ankle's extra height mid-way (metres; for
    'air', a running foot's swing: RUN_LIFT, or 0 for a foot drawn up in a jump);
    bow: for a swing or a foot in the air, the ankle's sideways detour mid-way
    `(3,)` metres (a swing that would brush the other leg bows out around it).
    """

    t0: float
    t1: float
    kind: str
    p0: np.ndarray
    p1: np.ndarray
    yaw0: float
    yaw1: float
    releve0: float = 0.0
    releve1: float = 0.0
    lift: float = 0.0
    bow: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class Step:
    """A support symbol as the planner read it (for tests and the footstep display)."""

    side: str
    movement: Movement
    position: np.ndarray  # where the foot ends, ground point, world metres
    facing: float


@dataclass
class FootstepPlan:
    pelvis_t: list[float] = field(default_factory=list)
    pelvis_p: list[np.ndarray] = field(default_factory=list)  # once planned, an array (K, 3)
    facing_t: list[float] = field(default_factory=list)
    facing_v: list[float] = field(default_factory=list)
    feet: dict[str, list[FootSegment]] = field(default_factory=lambda: {s: [] for s in SIDES})
    flights: list[tuple[float, float, float]] = field(default_factory=list)  # (t0, t1, rise m)
    steps: list[Step] = field(default_factory=list)
    weight: list[tuple[float, frozenset[str]]] = field(default_factory=list)
    # (start, end) beats of the steps whose inner centre-of-mass path is optimised
    free: list[tuple[float, float]] = field(default_factory=list)
    seconds_per_beat: float = 0.5  # the score's tempo (the feet roll at a speed in seconds)
    length: float = math.inf  # beats: where the motion ends (solve.TAIL_BEATS after the score)


def step_vector(code: int, leg_length: float) -> np.ndarray:
    """Body-facing displacement `(3,)` metres of a step with a direction code."""
    d, lv = split_direction(code)
    if d is Direction.PLACE:
        return np.zeros(3)
    if d in (Direction.FORWARD, Direction.BACKWARD):
        k = STEP_FORWARD
    elif d in (Direction.LEFT, Direction.RIGHT):
        k = STEP_SIDE
    else:
        k = STEP_DIAGONAL
    if lv is Level.HIGH:
        k *= STEP_HIGH_FACTOR
    v = direction_vector(9 + int(d))  # the middle-level (horizontal) direction
    return v * k * leg_length


def level_of(code: int) -> Level:
    return split_direction(code)[1]


def _yaw_apply(yaw: float, v: np.ndarray) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]])


class _Planner:
    def __init__(self, score: Score, rig: Rig):
        self.cache: dict | None = None
        self.score = score
        self.rig = rig
        self.L = rig.leg_length
        rest = rig.rest
        pelvis0 = rest[rig.hips].copy()
        self.lateral = {}
        self.feet = {}
        for s in SIDES:
            self.lateral[s] = np.array([rig.stance_lateral[s], 0.0, 0.0])
            ankle = rest[rig.legs[s].end]
            self.feet[s] = np.array([pelvis0[0] + rig.stance_lateral[s], 0.0, ankle[2]])
        self.foot_yaw = {s: 0.0 for s in SIDES}
        self.releve = {s: 0.0 for s in SIDES}
        self.centre = np.array([pelvis0[0], 0.0, pelvis0[2]])
        self.facing = 0.0
        self.weight = frozenset(SIDES)
        self.plan = FootstepPlan(seconds_per_beat=score.seconds_per_beat)
        self.busy = {s: 0.0 for s in SIDES}  # the last time each foot's path is known
        self.flight_from = 0.0
        self.flight_seconds = 0.0
        self.took_off_from: frozenset[str] = frozenset()
        # feet in the air since a leap or running step took off from them: side →
        # the beat they left the floor (their swing is planned where they land)
        self.aloft: dict[str, float] = {}
        self.support_seconds = 0.0  # how long the last support lasted
        level = Level.MIDDLE
        for s in SIDES:
            code = score.starting_position.get(f"support_{s}")
            if code is not None and not is_turn(code):
                lv = level_of(code)
                level = lv if lv is not Level.MIDDLE else level
                if lv is Level.HIGH:
                    self.releve[s] = RELEVE_HEIGHT
        self.pelvis = np.array([self.centre[0], self._pelvis_height(level), self.centre[2]])
        self._pelvis_key(0.0)
        self._facing_key(0.0)

    # --- keys -------------------------------------------------------------------------

    def _pelvis_height(self, level: Level) -> float:
        h = self.rig.standing_height
        if level is Level.LOW:
            return h - PLIE_DEPTH * self.L
        if level is Level.HIGH:
            return h + RELEVE_HEIGHT
        return h

    def _pelvis_key(self, t: float) -> None:
        p = self.plan
        if p.pelvis_t and abs(p.pelvis_t[-1] - t) < 1e-9:
            p.pelvis_p[-1] = self.pelvis.copy()
        elif not p.pelvis_t or t > p.pelvis_t[-1]:
            p.pelvis_t.append(t)
            p.pelvis_p.append(self.pelvis.copy())

    def _facing_key(self, t: float) -> None:
        p = self.plan
        if p.facing_t and abs(p.facing_t[-1] - t) < 1e-9:
            p.facing_v[-1] = self.facing
        elif not p.facing_t or t > p.facing_t[-1]:
            p.facing_t.append(t)
            p.facing_v.append(self.facing)

    def _foot(self, s: str, seg: FootSegment) -> None:
        # a foot's segments follow one another: one that would start while the
        # last is under way (supports written over each other) starts at its end,
        # and takes as long as it would have (sampling looks a beat's segment up
        # by its start; cut short, a swing ended where it began and the foot
        # jumped to its target)
        if seg.t0 < self.busy[s] - 1e-9:
            length = max(seg.t1 - seg.t0, 0.0)
            seg.t0 = self.busy[s]
            seg.t1 = seg.t0 + length
        # fill the time since the foot's last segment with a planted hold
        if seg.t0 > self.busy[s] + 1e-9:
            self.plan.feet[s].append(
                FootSegment(
                    self.busy[s],
                    seg.t0,
                    "planted",
                    seg.p0,
                    seg.p0,
                    seg.yaw0,
                    seg.yaw0,
                    seg.releve0,
                    seg.releve0,
                )
            )
        self.plan.feet[s].append(seg)
        self.busy[s] = max(self.busy[s], seg.t1)

    # --- the score ----------------------------------------------------------------------

    def _groups(self) -> list[list[Movement]]:
        moves = sorted(
            self.score.for_part("support_left") + self.score.for_part("support_right"),
            key=attrgetter("start", "part"),
        )
        groups = []
        i = 0
        while i < len(moves):
            m = moves[i]
            group = [m]
            # symbols of both feet that start together are one support on both feet
            if (
                i + 1 < len(moves)
                and moves[i + 1].part != m.part
                and abs(moves[i + 1].start - m.start) < 1e-9
            ):
                group.append(moves[i + 1])
            groups.append(group)
            i += len(group)
        return groups

    def run(self, resume: dict | None = None) -> FootstepPlan:
        """The plan. resume: what the last run with this dict left in it (the
        planner's state before each support); this run starts from the first
        support that changed, stops where its state is the last run's moved along
        the floor (the rest is that run's plan, moved), and leaves its own in it."""
        groups = self._groups()
        self.last_end: float | None = None
        replay = _Replay(self, groups, resume) if resume is not None else None
        j = replay.start if replay is not None else 0
        while j < len(groups):
            if replay is not None and replay.joins(j):
                break
            group = groups[j]
            m = group[0]
            if self.last_end is not None and m.start > self.last_end + 1e-9:
                self._flight(self.last_end, m.start)
            self._support(group)
            self.last_end = (
                max(mv.end for mv in group)
                if self.last_end is None
                else max(self.last_end, *(mv.end for mv in group))
            )
            j += 1
        if replay is not None:
            replay.finish(j)
        last_end = self.last_end
        for s in sorted(self.aloft):  # a run's last free foot closes as the dancer stops
            self._come_down(s, last_end)
        end = max(self.score.length_beats, last_end or 0.0) + 1.0
        self.plan.length = end  # the motion's end: it holds a beat after the score's
        for s in SIDES:
            p = self.feet[s]
            self._foot(
                s,
                FootSegment(
                    self.busy[s],
                    end,
                    "planted",
                    p,
                    p,
                    self.foot_yaw[s],
                    self.foot_yaw[s],
                    self.releve[s],
                    self.releve[s],
                ),
            )
        self._pelvis_key(end)
        self._facing_key(end)
        if replay is not None:
            replay.splice_feet()
        self._optimise_path()
        return self.plan

    def _optimise_path(self) -> None:
        """Place the pelvis between the fixed keys by LabanDancer's physics and
        comfort energy (com_path.py).

        With a cache (the live session's), the path the last plan got is kept
        in it: where this plan is the last one but for a stretch of it, and
        after that stretch the last one moved along the floor (and turned), only
        the centre-of-mass blocks around the stretch are optimised again (on the
        keys around them, see `_path_window`); the rest is the last path, moved."""
        p = self.plan
        t = np.array(p.pelvis_t, dtype=float)
        # the key intervals that are steps' (keys within 1e-9 of a step's ends, as
        # _pelvis_key merges them), all at once: the rounded ends as complex numbers
        tk = np.round(t, 9)
        steps = np.round(np.array(p.free, dtype=float).reshape(-1, 2), 9)
        free = np.isin(tk[:-1] + 1j * tk[1:], steps[:, 0] + 1j * steps[:, 1])
        pos = np.array(p.pelvis_p, dtype=float).reshape(-1, 3)
        inputs = _PathInputs(p, t, pos, free, (id(self.rig), self.score.seconds_per_beat))
        last = self.cache.get(_PATH) if self.cache is not None else None
        window = _path_window(last, inputs) if last is not None else None
        if window is None:
            knots_t, knots_p = self._optimised(inputs, 0, t.size)
        else:
            k_a, k_b, old_a, old_b, turn, shift = window
            mid_t, mid_p = self._optimised(inputs, k_a, k_b)
            stop = t[k_b] if k_b < t.size else math.inf
            keep = (mid_t >= t[k_a]) & (mid_t < stop)
            old_t, old_p = last.knots_t, last.knots_p
            knots_t = np.concatenate([old_t[:old_a], mid_t[keep], old_t[old_b:]])
            moved = _turn_points(old_p[old_b:], turn) + shift
            knots_p = np.concatenate([old_p[:old_a], mid_p[keep], moved])
            if not np.all(np.diff(knots_t) > 0.0):  # not the pieces of one path: all again
                knots_t, knots_p = self._optimised(inputs, 0, t.size)
        if self.cache is not None:
            inputs.knots_t, inputs.knots_p = knots_t, knots_p
            self.cache[_PATH] = inputs
        p.pelvis_t = knots_t.tolist()
        p.pelvis_p = knots_p  # (K, 3): a sequence of the keys, as the planner's list was
        _keep(p, "pelvis", (p.pelvis_t, p.pelvis_p, p.flights), (knots_t, knots_p))

    def _optimised(self, inputs: _PathInputs, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        """`optimise_com_path` of the key intervals [a, b), on the keys from
        three before them to three after (all of them: 0, K); returns those
        keys and the knots, merged."""
        p, t = self.plan, inputs.t
        lo, hi = max(a - 3, 0), min(b + 4, t.size)
        free = inputs.free.copy()
        free[:a] = False
        free[b:] = False
        keys = slice(lo, hi)
        inner = knot_times(t[keys], free[lo : hi - 1])
        if inner.size == 0:
            return t[keys], inputs.pos[keys]
        samples = sample_plan(p, inner, pelvis=False)
        feet = {}
        for s in SIDES:
            ankle = samples.ground[s].copy()
            ankle[:, 1] = self.rig.ankle_height + samples.releve[s] + samples.lift[s]
            feet[s] = (ankle, samples.planted[s])
        return optimise_com_path(
            t[keys],
            inputs.pos[keys],
            free[lo : hi - 1],
            feet,
            samples.facing,
            inputs.facing[keys],
            self.rig,
            self.score.seconds_per_beat,
            self.cache,
            inputs.flights,
        )

    def _flight(self, t0: float, t1: float) -> None:
        seconds = (t1 - t0) * self.score.seconds_per_beat
        # a body thrown up that lands t seconds later at the same height rose g t²/8
        rise = min(GRAVITY * seconds * seconds / 8.0, MAX_FLIGHT_RISE)
        self.plan.flights.append((t0, t1, rise))
        self.flight_from = t0
        self.flight_seconds = seconds
        self.took_off_from = self.weight
        self.took_off = {s: (self.feet[s].copy(), self.releve[s]) for s in self.weight}
        self.took_off_facing = self.facing
        self.weight = frozenset()
        self.plan.weight.append((t0, self.weight))

    def _support(self, group: list[Movement]) -> None:
        a = min(m.start for m in group)
        b = max(m.end for m in group)
        sides = [m.part.rsplit("_", 1)[1] for m in group]
        self._pelvis_key(a)
        self._facing_key(a)
        turns = [m for m in group if is_turn(m.code)]
        if turns:
            if not self.weight:
                self._land_to_turn(a, turns)
            if len(turns) == 2:
                self._pivot_both(turns)
            else:
                self._pivot(turns[0])
            return
        airborne = not self.weight
        new_centre = self.centre.copy()
        targets = {}
        levels = []
        # landing from a flight: the longer in the air, the longer the step (to a
        # point), and a hop (landing on the foot it left) much less than a leap
        # or a running step (LabanDancer 3.3.2)
        reach = 1.0
        if airborne:
            hop = frozenset(sides) <= self.took_off_from
            gain = FLIGHT_HOP_GAIN if hop else FLIGHT_LEAP_GAIN
            reach += gain * min(self.flight_seconds / FLIGHT_FULL_SECONDS, 1.0)
        crossing = np.zeros(3)  # how far a crossing step's foot lands off its line
        for m, s in zip(group, sides, strict=True):
            lv = level_of(m.code)
            levels.append(lv)
            step = _yaw_apply(self.facing, reach * step_vector(m.code, self.L))
            if len(group) == 1:
                new_centre = self.centre + step
                on_line = new_centre + _yaw_apply(self.facing, self.lateral[s])
                targets[s] = self._clear_of_other_foot(s, on_line, step)
                crossing = targets[s] - on_line
            else:
                targets[s] = self.centre + step + _yaw_apply(self.facing, self.lateral[s])
        if len(group) == 2:
            new_centre = 0.5 * (targets["left"] + targets["right"])
            new_centre = new_centre - 0.5 * _yaw_apply(
                self.facing, self.lateral["left"] + self.lateral["right"]
            )
        level = (
            Level.LOW
            if Level.LOW in levels
            else (Level.HIGH if Level.HIGH in levels else Level.MIDDLE)
        )
        d = b - a
        # both feet stepping off both, together: one after the other (at once,
        # both left the floor, an unwritten jump), the one on the side stepped
        # to first (else the left)
        staggered = {}
        if len(group) == 2 and not airborne and self.weight == frozenset(SIDES):
            moving = [
                np.linalg.norm(targets[x] - self.feet[x]) > 1e-4 and x not in self.aloft
                for x in sides
            ]
            if all(moving):
                side_ways = float(np.mean([step_vector(m.code, 1.0)[0] for m in group]))
                first = "right" if side_ways < -1e-9 else "left"
                second = "right" if first == "left" else "left"
                staggered = {
                    first: (a + 0.1 * d, a + 0.45 * d),
                    second: (a + 0.45 * d, a + 0.8 * d),
                }
        for m, s in zip(group, sides, strict=True):
            target = targets[s]
            releve = RELEVE_HEIGHT if level_of(m.code) is Level.HIGH else 0.0
            moved = np.linalg.norm(target - self.feet[s]) > 1e-4 or s in self.aloft
            sole = self.weight == frozenset([s])
            if airborne:
                # landing from a flight: the foot arrives at the symbol's start
                # (from where it left the floor: a running foot, two flights back)
                lift_at, kind, lift = self._lift_off(s, self.flight_from, "air", 0.0)
                self._foot(
                    s,
                    FootSegment(
                        lift_at,
                        a,
                        kind,
                        self.feet[s],
                        target,
                        self.foot_yaw[s],
                        self.facing,
                        self.releve[s],
                        releve,
                        lift,
                        # a running foot goes round the leg it passes (both
                        # landing: the other foot moves too)
                        self._swing_bow(s, target, step) if len(group) == 1 else np.zeros(3),
                    ),
                )
                self._foot(
                    s,
                    FootSegment(
                        a,
                        m.end,
                        "planted",
                        target,
                        target,
                        self.facing,
                        self.facing,
                        releve,
                        releve,
                    ),
                )
            elif moved:
                lift = SWING_LIFT + self._crossing_lift(s, target)
                if sole:
                    # a step away from the only support is a small hop
                    t_contact = a + 0.5 * d
                    hop = (t_contact - a) * self.score.seconds_per_beat
                    rise = min(GRAVITY * hop * hop / 8.0, STEP_HOP_RISE)
                    self.plan.flights.append((a, t_contact, rise))
                    lift_at, kind = a, "swing"
                elif s in staggered:
                    (lift_at, t_contact), kind = staggered[s], "swing"
                elif s in self.weight:
                    lift_at, kind = a + 0.2 * d, "swing"  # first the weight shifts
                    t_contact = a + CONTACT * d
                else:
                    # (a foot still in the air since a running step swings on from there)
                    lift_at, kind, lift = self._lift_off(s, a, "swing", lift)
                    t_contact = a + 0.5 * d
                bow = self._swing_bow(s, target, step)
                self._foot(
                    s,
                    FootSegment(
                        lift_at,
                        t_contact,
                        kind,
                        self.feet[s],
                        target,
                        self.foot_yaw[s],
                        self.facing,
                        self.releve[s],
                        releve,
                        lift,
                        bow,
                    ),
                )
                self._foot(
                    s,
                    FootSegment(
                        t_contact,
                        m.end,
                        "planted",
                        target,
                        target,
                        self.facing,
                        self.facing,
                        releve,
                        releve,
                    ),
                )
            else:
                self._foot(
                    s,
                    FootSegment(
                        a,
                        m.end,
                        "planted",
                        target,
                        target,
                        self.foot_yaw[s],
                        self.foot_yaw[s],
                        self.releve[s],
                        releve,
                    ),
                )
            self.feet[s] = target
            self.foot_yaw[s] = self.facing if moved or airborne else self.foot_yaw[s]
            self.releve[s] = releve
            self.plan.steps.append(Step(s, m, target.copy(), self.facing))
        if airborne:
            # the other foot: after a leap or a running step (off one foot onto
            # the other) it stays in the air and swings through, to wherever it
            # lands next; else it travels with the body and comes down beside the
            # landing foot, without weight (a hop, or a jump onto one foot)
            for s in SIDES:
                if s not in sides and self.took_off_from == frozenset([s]):
                    self.aloft[s] = self.flight_from
                elif s not in sides:
                    self._come_down(s, a, self.flight_from)
        if len(group) == 1 and not airborne:
            self._free_foot_follows(sides[0], targets[sides[0]], a, b)
        self.centre = new_centre
        if len(group) == 2:
            ground = 0.5 * (targets["left"] + targets["right"])
            self.weight = frozenset(SIDES)
        else:
            s = sides[0]
            ground = new_centre + PELVIS_SWAY * _yaw_apply(self.facing, self.lateral[s])
            # over a crossed foot: the weight goes where the foot went
            ground = ground + crossing
            self.weight = frozenset([s])
        # the free foot rises off its heel only with the step; its relevé stays otherwise
        final = np.array([ground[0], self._pelvis_height(level), ground[2]])
        if airborne:
            # the landing feet take the weight as they touch the floor
            self.plan.weight.append((a, self.weight))
            self._land(a, b, final, {s: targets[s] for s in sides})
        self.plan.weight.append((b, self.weight))
        if not airborne:
            self.plan.free.append((a, b))
        self.pelvis = final
        self.support_seconds = (b - a) * self.score.seconds_per_beat
        self._pelvis_key(b)
        self._facing_key(b)

    def _land(self, a: float, b: float, final: np.ndarray, feet: dict[str, np.ndarray]) -> None:
        """The pelvis keys of a flight from `flight_from` to `a`, landing on
        `feet` (side → ground point) for a support that ends at `b` with the
        pelvis at `final`: the body speeds up evenly to its speed in the air
        over the last TAKEOFF_SHARE of the takeoff support and slows down evenly
        over LANDING_SHARE of the landing support, so the pelvis takes off ahead
        of the takeoff feet and lands behind the landing feet; in between it
        travels in a straight line at that speed (com_path.pelvis_spline, a
        flight's keys) and rises by its ballistic arc (sample_plan). Both keys
        stand no higher than lets the feet on the floor there reach them."""
        plan = self.plan
        spb = self.score.seconds_per_beat
        t0 = self.flight_from
        takeoff = plan.pelvis_t[-2] if len(plan.pelvis_t) >= 2 else -math.inf
        up = abs(takeoff - t0) < 1e-9  # the key the body leaves the floor at
        before = TAKEOFF_SHARE * self.support_seconds if up else 0.0
        after = LANDING_SHARE * (b - a) * spb
        start = plan.pelvis_p[-2] if up else self.pelvis
        travel = (final - start) * np.array([1.0, 0.0, 1.0])
        speed = travel / (self.flight_seconds + 0.5 * (before + after))
        if up:
            leave = start + 0.5 * before * speed
            leave[1] = min(leave[1], self._reach_height(leave, self.took_off, self.took_off_facing))
            plan.pelvis_p[-2] = leave
        land = final - 0.5 * after * speed
        on = {s: (feet[s], self.releve[s]) for s in feet}
        land[1] = min(land[1], self._reach_height(land, on, self.facing))
        self.pelvis = land
        self._pelvis_key(a)

    def _reach_height(self, pelvis: np.ndarray, feet: dict, facing: float) -> float:
        """The highest the pelvis over `pelvis` (x, z) may stand for each foot
        on `feet` (side → (ground point under its ankle, heel raise metres)) to
        be within the standing reach of its hip, facing `facing`, metres."""
        out = math.inf
        rest = self.rig.rest
        for s, (ground, releve) in feet.items():
            leg = self.rig.legs[s]
            hip = pelvis + _yaw_apply(facing, rest[leg.root] - rest[self.rig.hips])
            drop = rest[self.rig.hips][1] - rest[leg.root][1]
            reach = STANDING_REACH * (leg.upper_length + leg.lower_length)
            across = math.hypot(hip[0] - ground[0], hip[2] - ground[2])
            up = math.sqrt(max(reach * reach - across * across, 0.0))
            out = min(out, drop + up + self.rig.ankle_height + releve)
        return out

    def _free_foot_follows(self, s: str, target: np.ndarray, a: float, b: float) -> None:
        """Steps on one foot while the other foot is already free (it carried no
        weight before this step either): the free foot is not left behind, it
        travels with the body and closes beside the supporting foot, as a foot
        held off the floor would (LabanDancer 3.3.6)."""
        o = "right" if s == "left" else "left"
        if o in self.weight or not self.weight:
            return
        closed = target + _yaw_apply(self.facing, self.lateral[o] - self.lateral[s])
        if np.linalg.norm(closed - self.feet[o]) < 1e-4 and o not in self.aloft:
            return
        if o not in self.aloft and self.busy[o] >= b:
            return
        start, kind, lift = self._lift_off(o, max(a, self.busy[o]), "swing", SWING_LIFT)
        self._free_to(o, start, start + 0.6 * (b - start), kind, closed, lift)

    def _free_to(self, s: str, t0: float, t1: float, kind: str, to: np.ndarray, lift: float):
        """Free foot `s` moves from beat t0 to t1 (`kind`, lifted by `lift`) to `to`,
        flat, turned to the facing."""
        self._foot(
            s,
            FootSegment(
                t0,
                t1,
                kind,
                self.feet[s],
                to,
                self.foot_yaw[s],
                self.facing,
                self.releve[s],
                0.0,
                lift,
            ),
        )
        self.feet[s] = to
        self.foot_yaw[s] = self.facing
        self.releve[s] = 0.0

    def _lift_off(self, s: str, start: float, kind: str, lift: float) -> tuple[float, str, float]:
        """(start, kind, lift) of the next move of foot `s`: as given, or for a
        foot in the air since a running step (`aloft`), from when it left the
        floor, a running foot's swing ('air' with RUN_LIFT; it is no longer aloft)."""
        if s in self.aloft:
            return self.aloft.pop(s), "air", RUN_LIFT
        return start, kind, lift

    def _come_down(self, s: str, t: float, start: float | None = None) -> None:
        """Foot `s` comes down beside the other foot at beat `t`, without weight,
        through the air from when it left the floor: in a running step
        (`aloft`), else at `start` (the flight's takeoff)."""
        o = "right" if s == "left" else "left"
        beside = self.feet[o] + _yaw_apply(self.facing, self.lateral[s] - self.lateral[o])
        lift_at, kind, lift = self._lift_off(s, t if start is None else start, "air", 0.0)
        self._free_to(s, lift_at, t, kind, beside, lift)

    def _clear_of_other_foot(self, s: str, target: np.ndarray, step: np.ndarray) -> np.ndarray:
        """`target` for foot `s`, moved CROSS_CLEARANCE in front of the other foot
        (behind, when `step` has a backward part) when it crosses the other foot's
        line and stays there (it carries weight, or took off for this flight off
        one foot and swings through from there, a running foot: a free foot
        travels with the body and closes beside this one instead). The centre of
        the body is not moved: the next steps go on from it."""
        o = "right" if s == "left" else "left"
        if not self._stands_in_the_way(o):
            return target
        other = self.feet[o]
        left = _yaw_apply(self.facing, np.array([1.0, 0.0, 0.0]))
        forward = _yaw_apply(self.facing, np.array([0.0, 0.0, 1.0]))
        gap = (1.0 if s == "left" else -1.0) * float((target - other) @ left)
        if gap >= CROSS_GAP:
            return target
        behind = float(step @ forward) < -1e-9
        return target + (-CROSS_CLEARANCE if behind else CROSS_CLEARANCE) * forward

    def _swing_bow(self, s: str, target: np.ndarray, step: np.ndarray) -> np.ndarray:
        """The detour `(3,)` of a swing from where foot `s` stands to `target` that
        keeps its ankle SWING_CLEARANCE from the other ankle: for a step that
        crosses the other foot's line, across the path, away from the other foot
        (in front of it when the path runs through it, behind for a step with a
        backward part); for one that does not, out to the swinging leg's own
        side; zero when the path stays clear, or when the other foot is free (it
        travels with the body too), unless it just took off for this flight off
        that foot alone (`_stands_in_the_way`)."""
        o = "right" if s == "left" else "left"
        if not self._stands_in_the_way(o):
            return np.zeros(3)
        other = self.feet[o]
        a = self.feet[s]
        ab = target - a
        length2 = float(ab @ ab)
        t = 0.0 if length2 < 1e-12 else float(np.clip((other - a) @ ab / length2, 0.0, 1.0))
        away = a + t * ab - other
        away[1] = 0.0
        if length2 > 1e-12:
            away -= (away @ ab) / length2 * ab  # across the path only
        gap = float(np.linalg.norm(away))
        if gap >= SWING_CLEARANCE or length2 < 1e-12:
            return np.zeros(3)
        # a path past the other foot that does not cross its line (both ends
        # crossed, or neither, by CROSS_GAP) goes round it on the swinging leg's
        # own side: the leg hangs from its own hip, and round the far side it
        # sweeps through the other leg (feet left on one line by diagonal steps
        # crossing each other: the legs' centre lines came within 2 mm)
        own = (1.0 if s == "left" else -1.0) * _yaw_apply(self.facing, np.array([1.0, 0.0, 0.0]))
        l0, l1 = float((a - other) @ own), float((target - other) @ own)
        if (l0 < CROSS_GAP) == (l1 < CROSS_GAP):
            lc = float((a + t * ab - other) @ own)
            return max(SWING_CLEARANCE - lc, 0.0) * own
        if gap < 1e-6:
            forward = _yaw_apply(self.facing, np.array([0.0, 0.0, 1.0]))
            away = -forward if float(step @ forward) < -1e-9 else forward
            gap = 0.0
        else:
            away = away / gap
        return (SWING_CLEARANCE - gap) * away

    def _stands_in_the_way(self, o: str) -> bool:
        """Whether foot `o`, where it is, is a leg for the other foot to go
        round: it carries weight, or it is where the body left the floor from
        for this flight, off that foot alone (a running step: it swings through
        from there as the other foot lands)."""
        return o in self.weight or (not self.weight and self.took_off_from == frozenset([o]))

    def _crossing_lift(self, s: str, target: np.ndarray) -> float:
        """Extra lift when the swing passes close by the other foot (a crossing step)."""
        other = self.feet["right" if s == "left" else "left"]
        a, b = self.feet[s], target
        ab = b - a
        denom = float(ab @ ab)
        t = 0.0 if denom < 1e-12 else float(np.clip((other - a) @ ab / denom, 0, 1))
        gap = np.linalg.norm(a + t * ab - other)
        return max(0.0, 0.12 - gap)

    def _ball_offset(self, s: str) -> np.ndarray:
        """Where the ball of the foot is from the floor point under its ankle, in
        the foot's own frame (facing +z) `(3,)` metres."""
        leg = self.rig.legs[s]
        rest = self.rig.rest
        ball = rest[leg.toe] if leg.toe is not None else leg.tip
        return (ball - rest[leg.end]) * np.array([1.0, 0.0, 1.0])

    def _land_to_turn(self, a: float, turns: list[Movement]) -> None:
        """Landing from a flight on a turn: the feet come down where they are at
        its start (they were on the floor through the flight: the turn took no
        notice of it), the turning ones taking the weight; a foot not turning
        then travels round with the body (`_pivot`)."""
        sides = [m.part.rsplit("_", 1)[1] for m in turns]
        for s in SIDES:
            lift_at, kind, lift = self._lift_off(s, self.flight_from, "air", 0.0)
            p = self.feet[s]
            self._foot(
                s,
                FootSegment(
                    lift_at,
                    a,
                    kind,
                    p,
                    p,
                    self.foot_yaw[s],
                    self.foot_yaw[s],
                    self.releve[s],
                    self.releve[s],
                    lift,
                ),
            )
        self.plan.weight.append((a, frozenset(sides)))
        # the body flies to over the feet it lands on, where the turn stands it
        # at its end (`_pivot`), landing behind them as any landing does
        # (`_land`): a foot left far from where the body took off took the
        # weight out of the hip's reach, and the pelvis dropped 24 cm in a frame
        final = np.mean(
            [
                self.feet[s] + (PELVIS_SWAY - 1.0) * _yaw_apply(self.facing, self.lateral[s])
                for s in sides
            ],
            axis=0,
        )
        final[1] = self.pelvis[1]
        b = max(m.end for m in turns)
        self._land(a, b, final, {s: self.feet[s] for s in sides})

    def _pivot_both(self, turns: list[Movement]) -> None:
        """A turn on both feet (a turn symbol in both support columns; the first's
        amount, over the shorter of the two): the body turns about the point
        between the balls of the feet, and each foot swivels on the floor round
        it, so the feet keep their places beside each other (pivoting on one
        foot swung the other round through the standing leg, and left the
        weight on that one foot)."""
        a = min(m.start for m in turns)
        b = min(m.end for m in turns)  # the turn is over when the first symbol is
        delta = -math.radians(turn_degrees(turns[0].code))
        for s in SIDES:
            if s in self.aloft:  # still in the air since a running step: down first
                self._come_down(s, a)
        balls = {
            s: self.feet[s] + _yaw_apply(self.foot_yaw[s], self._ball_offset(s)) for s in SIDES
        }
        centre = 0.5 * (balls["left"] + balls["right"])
        for m in turns:
            self._turn_foot_about(m.part.rsplit("_", 1)[1], a, b, centre, delta)
        self.facing += delta
        self.centre = centre + _yaw_apply(delta, self.centre - centre)
        for m in turns:
            s = m.part.rsplit("_", 1)[1]
            self.plan.steps.append(Step(s, m, self.feet[s].copy(), self.facing))
        self.weight = frozenset(SIDES)
        ground = 0.5 * (self.feet["left"] + self.feet["right"])
        self.pelvis = np.array([ground[0], self.pelvis[1], ground[2]])
        self.plan.weight.append((b, self.weight))
        self.support_seconds = (b - a) * self.score.seconds_per_beat
        self._pelvis_key(b)
        self._facing_key(b)

    def _turn_foot_about(
        self, s: str, a: float, b: float, point: np.ndarray, delta: float
    ) -> np.ndarray:
        """Foot `s`, on the floor, turns by `delta` radians from beat a to b about
        `point` on the floor (its ball, or the point between both balls): the
        floor point under its ankle goes round it (a 'pivot' segment, whose bow
        holds that point's arm from `point`). Returns where that point ends."""
        start = self.feet[s]
        arm = start - point
        end = point + _yaw_apply(delta, arm)
        self._foot(
            s,
            FootSegment(
                a,
                b,
                "pivot",
                start,
                end,
                self.foot_yaw[s],
                self.foot_yaw[s] + delta,
                self.releve[s],
                self.releve[s],
                0.0,
                arm,
            ),
        )
        self.feet[s] = end
        self.foot_yaw[s] += delta
        return end

    def _pivot(self, m: Movement) -> None:
        s = m.part.rsplit("_", 1)[1]
        o = "right" if s == "left" else "left"
        a, b = m.start, m.end
        for x in (s, o):  # a foot still in the air since a running step comes down first
            if x in self.aloft:
                self._come_down(x, a)
        delta = -math.radians(turn_degrees(m.code))
        # the foot turns on its ball (the ball does not slide)
        ball = self.feet[s] + _yaw_apply(self.foot_yaw[s], self._ball_offset(s))
        pivot = self._turn_foot_about(s, a, b, ball, delta)
        self.facing += delta
        # the free foot travels round with the body, off the floor, about the same
        # ball, and closes beside the pivot foot (along a straight line it stayed
        # where it was as the body turned round it: in a whole turn the legs
        # wound through each other)
        # (a free foot whose own step is still under way goes round once it is
        # down: `_foot` starts it then)
        closed = pivot + _yaw_apply(self.facing, self.lateral[o] - self.lateral[s])
        self._foot(
            o,
            FootSegment(
                a,
                b,
                "pivot",
                self.feet[o],
                closed,
                self.foot_yaw[o],
                self.foot_yaw[o] + delta,
                self.releve[o],
                self.releve[o],
                SWING_LIFT,
                self.feet[o] - ball,
            ),
        )
        self.feet[o] = closed
        self.foot_yaw[o] += delta
        self.centre = pivot - _yaw_apply(self.facing, self.lateral[s])
        self.weight = frozenset([s])
        ground = self.centre + PELVIS_SWAY * _yaw_apply(self.facing, self.lateral[s])
        self.pelvis = np.array([ground[0], self.pelvis[1], ground[2]])
        self.plan.steps.append(Step(s, m, pivot.copy(), self.facing))
        self.plan.weight.append((b, self.weight))
        self.support_seconds = (b - a) * self.score.seconds_per_beat
        self._pelvis_key(b)
        self._facing_key(b)


def plan_footsteps(
    score: Score, rig: Rig, cache: dict | None = None, resume: dict | None = None
) -> FootstepPlan:
    """Footsteps, weight, facing and the pelvis' key positions for a score's supports.

    cache: the centre-of-mass blocks solved before (com_path.py), and resume: the
    planner's states of the last plan made with it, for a caller that plans again
    and again (the live session): an edit then plans only the supports from the
    changed one until the plan is the old one moved along the floor."""
    planner = _Planner(score, rig)
    planner.cache = cache
    return planner.run(resume)


# The planner's state between two supports: what `_Replay` saves and restores.
_STATE = ("centre", "feet", "foot_yaw", "releve", "facing", "weight", "busy")
_STATE += ("flight_from", "flight_seconds", "took_off_from", "pelvis", "last_end")
_STATE += ("support_seconds", "aloft")
_POSITIONS = ("centre", "pelvis")  # arrays moved by a translation (and the feet)
# the plan's lists, each only ever appended to (the last pelvis and facing keys
# may be overwritten: saved apart)
_LISTS = ("pelvis_t", "pelvis_p", "facing_t", "facing_v", "flights", "steps", "weight", "free")


def _moved_segments(segments: list[FootSegment], turn: float, d: np.ndarray) -> list[FootSegment]:
    """Copies of foot segments turned by `turn` radians about the vertical
    through the origin, then moved by `d` `(3,)` metres along the floor."""
    if not segments:
        return []
    rows = _moved_rows(
        {
            "p0": np.array([g.p0 for g in segments]),
            "p1": np.array([g.p1 for g in segments]),
            "yaw0": np.array([g.yaw0 for g in segments]),
            "yaw1": np.array([g.yaw1 for g in segments]),
            "bow": np.array([g.bow for g in segments]),
        },
        turn,
        d,
    )
    new = FootSegment.__new__
    out = [new(FootSegment) for _ in segments]  # copies, without copy.copy's overhead
    # headings as Python floats (as the planner makes them), points as arrays
    columns = [rows[k].tolist() if rows[k].ndim == 1 else list(rows[k]) for k in _MOVED_FIELDS]
    for moved, g, *values in zip(out, segments, *columns, strict=True):
        fields = g._src.__dict__ if type(g) is _MovedSegment else g.__dict__
        moved.__dict__ = dict(fields, **dict(zip(_MOVED_FIELDS, values, strict=True)))
    return out


# what moving a foot segment changes (the rest of it stays)
_MOVED_FIELDS = ("p0", "p1", "yaw0", "yaw1", "bow")


def _moved_rows(rows: dict[str, np.ndarray], turn: float, d: np.ndarray) -> dict[str, np.ndarray]:
    """Rows of `_segment_arrays` (at least `_MOVED_FIELDS`) turned by `turn`
    about the vertical through the origin, then moved by `d`."""
    out = dict(rows)
    out["p0"] = _turn_points(rows["p0"], turn) + d
    out["p1"] = _turn_points(rows["p1"], turn) + d
    if turn:
        out["yaw0"] = rows["yaw0"] + turn
        out["yaw1"] = rows["yaw1"] + turn
        out["bow"] = _turn_points(rows["bow"], turn)
    return out


def _moved_steps(steps: list[Step], positions: list[np.ndarray], turn: float) -> list[Step]:
    """Copies of steps at new `positions`, their facing turned by `turn` radians
    (without copy.copy's overhead, and an object each, not an object and a dict)."""
    new = Step.__new__
    out = []
    add = out.append
    for st, p in zip(steps, positions, strict=True):
        m = new(Step)
        m.side, m.movement, m.position, m.facing = st.side, st.movement, p, st.facing + turn
        add(m)
    return out


def _sizes(plan: FootstepPlan) -> list[int]:
    return [len(getattr(plan, n)) for n in _LISTS] + [len(plan.feet[s]) for s in SIDES]


class _MovedSegment(FootSegment):
    """A foot segment of the last plan moved along the floor (and turned), made
    without copying it: its ground points, headings and bow are rows of the new
    plan's foot arrays (`_Replay.splice_feet` fills `box` with them), the rest is
    the original's."""

    def __init__(self, src: FootSegment, box: dict, row: int):  # noqa: D107
        self._src, self._box, self._row = src, box, row

    @staticmethod
    def many(segments: list[FootSegment], box: dict) -> list[_MovedSegment]:
        """Segments[i] moved, its ground points row i of `box`'s arrays."""
        new = _MovedSegment.__new__  # without __init__'s call per segment
        out = []
        add = out.append
        for i, g in enumerate(segments):
            # attributes set one by one, not a __dict__ of their own: one object
            # per segment for the garbage collector, not two
            m = new(_MovedSegment)
            m._src = g._src if type(g) is _MovedSegment else g
            m._box = box
            m._row = i
            add(m)
        return out


def _from_src(name: str) -> property:
    return property(lambda self: getattr(self._src, name))


def _from_box(name: str) -> property:
    return property(lambda self: self._box[name][self._row])


for _name in ("t0", "t1", "kind", "releve0", "releve1", "lift"):
    setattr(_MovedSegment, _name, _from_src(_name))
for _name in _MOVED_FIELDS:
    setattr(_MovedSegment, _name, _from_box(_name))


def _old_foot_arrays(old: dict) -> dict[str, dict[str, np.ndarray]] | None:
    """The feet's `_segment_arrays` kept in a resume dict, if they are those of
    its segments (else None)."""
    arrays = old.get("arrays")
    if arrays is None:
        return None
    lists = old["lists"]
    if any(len(lists[f"feet_{s}"]) != arrays[s]["t0"].size for s in SIDES):
        return None  # not the arrays of those segments: made afresh
    return arrays


class _States:
    """The planner's saved states (one before each support group and one after
    the last), each `(state, sizes, last, shift, turn, grow)`: what to set the
    planner to, the plan's list lengths and its last pelvis and facing keys
    then, how it has moved since (turned by `turn` radians about the vertical
    through the origin, then translated by `shift`) and the offsets to add to
    its list lengths. Moves and offsets are kept as arrays, so that a join moves
    the whole tail at once instead of making one new object per state."""

    def __init__(self, width: int):
        self.base: list[tuple] = []
        self._width = width
        self._chunks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._zeros = 0  # states saved since the last chunk: not moved, no offsets
        self.shift = np.zeros((0, 3))
        self.turn = np.zeros(0)
        self.grow = np.zeros((0, width), int)

    def __len__(self) -> int:
        return len(self.base)

    def __getitem__(self, k: int) -> tuple:
        state, sizes, last = self.base[k]
        return state, sizes, last, self.shift[k], float(self.turn[k]), self.grow[k]

    def save(self, state: tuple, sizes: list[int], last: tuple) -> None:
        self.base.append((state, sizes, last))
        self._zeros += 1

    def extend(
        self, base: list[tuple], shift: np.ndarray, turn: np.ndarray, grow: np.ndarray
    ) -> None:
        self._flush()
        self.base += base
        self._chunks.append((shift, turn, grow))

    def freeze(self) -> None:
        """Make the arrays of every state saved (indexing needs it)."""
        self._flush()
        if self._chunks:
            self.shift = np.concatenate([self.shift, *(c[0] for c in self._chunks)])
            self.turn = np.concatenate([self.turn, *(c[1] for c in self._chunks)])
            self.grow = np.concatenate([self.grow, *(c[2] for c in self._chunks)])
            self._chunks = []

    def _flush(self) -> None:
        if self._zeros:
            n, self._zeros = self._zeros, 0
            self._chunks.append((np.zeros((n, 3)), np.zeros(n), np.zeros((n, self._width), int)))


def _turn_points(p: np.ndarray, turn: float) -> np.ndarray:
    """Points or vectors `(n, 3)` turned by `turn` radians about the vertical."""
    return p @ yaw_matrix(turn)[0].T if turn else p


class _Replay:
    """Resuming a plan from the last one's saved states (see `_Planner.run`).

    resume holds: `keys` (each support group, its movements), `states` (the state
    before each group and after the last, each with the translation to add to
    its positions and the offsets to add to its list lengths), `lists` (the
    plan's lists before the centre-of-mass path replaced the pelvis keys) and
    `context` (what else the plan depends on)."""

    def __init__(self, planner: _Planner, groups: list[list[Movement]], resume: dict):
        self.planner = planner
        self.resume = resume
        score = planner.score
        # each support group as its movements (frozen: equal movements are the same
        # symbol, and those the edit left alone are the same objects, compared at once)
        self.keys = groups
        supports = tuple(score.starting_position.get(f"support_{s}") for s in SIDES)
        self.context = (supports, score.seconds_per_beat, id(planner.rig))
        self.states = _States(len(_LISTS) + len(SIDES))
        self.done = False
        self.old = resume if resume.get("context") == self.context else None
        self.start = 0
        self.suffix = 0
        if self.old is not None:
            old_keys = self.old["keys"]
            n = min(len(old_keys), len(self.keys))
            i = 0
            while i < n and old_keys[i] == self.keys[i]:
                i += 1
            k = 0
            while k < n - i and old_keys[-1 - k] == self.keys[-1 - k]:
                k += 1
            self.start, self.suffix = i, k
            old_states = self.old["states"]
            self._restore(old_states[i], self.old["lists"])
            self.states.extend(
                old_states.base[:i],
                old_states.shift[:i],
                old_states.turn[:i],
                old_states.grow[:i],
            )
        # the feet's segments: the old ones up to `prefix`, then planned again, then
        # (once joined) the old ones from `at` to `end` moved by `shift` (`splice_feet`)
        self.prefix = {s: len(planner.plan.feet[s]) if self.old is not None else 0 for s in SIDES}
        self.moved: dict[str, tuple[int, int, int, np.ndarray]] = {}
        self.boxes: dict[str, dict] = {}  # the ground points of `_MovedSegment`s, per foot

    # --- saving and restoring -----------------------------------------------------------

    def _save(self) -> None:
        pl = self.planner
        state = tuple(
            dict(v) if isinstance(v, dict) else v for v in (getattr(pl, a) for a in _STATE)
        )
        sizes = _sizes(pl.plan)
        plan = pl.plan
        last = (plan.pelvis_p[-1], plan.facing_v[-1])
        self.states.save(state, sizes, last)

    def _restore(self, saved, lists: dict) -> None:
        """Set the planner to a saved state, on the saved plan's lists up to then."""
        state, sizes, last, shift, turn, grow = saved
        self._restore_state_only(saved)
        plan = self.planner.plan
        n = [a + b for a, b in zip(sizes, grow, strict=True)]
        for name, size in zip(_LISTS, n, strict=False):
            setattr(plan, name, list(lists[name][:size]))
        for s, size in zip(SIDES, n[len(_LISTS) :], strict=True):
            plan.feet[s] = list(lists[f"feet_{s}"][:size])
        plan.pelvis_p[-1] = _yaw_apply(turn, last[0]) + shift
        plan.facing_v[-1] = last[1] + turn

    def _moved(self, saved) -> tuple[float, np.ndarray] | None:
        """`(turn, shift)`: the turn about the vertical through the origin and
        then the translation that take the saved state (where it is now) to the
        planner's, if that is all that differs (else None)."""
        state, sizes, last, shift, turn, grow = saved
        pl = self.planner
        theta = pl.facing - (state[_STATE.index("facing")] + turn)
        theta = 0.0 if abs(theta) < 1e-12 else theta
        whole = turn + theta

        def where(v: np.ndarray) -> np.ndarray:  # a saved position, moved as the planner
            return _yaw_apply(whole, v) + _yaw_apply(theta, shift)

        d = pl.centre - where(state[0])
        if abs(d[1]) > 1e-12:
            return None
        for name, value in zip(_STATE, state, strict=True):
            now = getattr(pl, name)
            if name in _POSITIONS:
                if np.any(np.abs(now - where(value) - d) > 1e-9):
                    return None
            elif name == "feet":
                for s in SIDES:
                    if np.any(np.abs(now[s] - where(value[s]) - d) > 1e-9):
                        return None
            elif name == "foot_yaw":
                if any(abs(now[s] - (value[s] + whole)) > 1e-12 for s in SIDES):
                    return None
            elif name == "facing":
                continue  # theta is its difference
            elif now != value:
                return None
        plan = pl.plan
        if np.any(np.abs(plan.pelvis_p[-1] - where(last[0]) - d) > 1e-9):
            return None
        if (
            abs(plan.facing_v[-1] - (last[1] + whole)) > 1e-12
            or plan.pelvis_t[-1] != self.old["lists"]["pelvis_t"][sizes[0] + grow[0] - 1]
            or plan.facing_t[-1] != self.old["lists"]["facing_t"][sizes[2] + grow[2] - 1]
        ):
            return None
        return theta, d

    # --- the run ------------------------------------------------------------------------

    def joins(self, j: int) -> bool:
        """Before group j: save the state; True if from here on the plan is the
        old one moved (then the planner holds the old final state, moved, and the
        plan's lists the old ones' rest)."""
        old = self.old
        if old is not None and j > self.start and j >= len(self.keys) - self.suffix:
            k = j + len(old["keys"]) - len(self.keys)
            move = self._moved(old["states"][k])
            if move is not None:
                self._join(k, *move)
                return True
        self._save()
        return False

    def _join(self, k: int, theta: float, d: np.ndarray) -> None:
        """From the old plan's group k on, the plan is the old one turned by
        `theta` about the vertical through the origin, then moved by `d`."""
        old = self.old
        lists = old["lists"]
        saved = old["states"][k]
        _, sizes, _, _, _, grow = saved
        at = [a + b for a, b in zip(sizes, grow, strict=True)]
        plan = self.planner.plan
        now = _sizes(plan)
        ends = old["ends"]
        arrays = _old_foot_arrays(old)
        # the last pelvis and facing keys may be overwritten by what follows: take them too
        for i, name in enumerate(_LISTS):
            back = 1 if name in ("pelvis_t", "pelvis_p", "facing_t", "facing_v") else 0
            rest = lists[name][at[i] - back : ends[i]]
            if name == "pelvis_p" and rest:
                rest = list(_turn_points(np.array(rest), theta) + d)
            elif name == "facing_v" and rest and theta:
                rest = [v + theta for v in rest]
            elif name == "steps" and rest:
                at_ = list(_turn_points(np.array([st.position for st in rest]), theta) + d)
                rest = _moved_steps(rest, at_, theta)
            setattr(plan, name, getattr(plan, name)[: now[i] - back] + list(rest))
        for i, side in enumerate(SIDES):
            a, b = at[len(_LISTS) + i], ends[len(_LISTS) + i]
            self.moved[side] = (len(plan.feet[side]), a, b, theta, d)
            old_segments = lists[f"feet_{side}"][a:b]
            if arrays is None:
                moved = _moved_segments(old_segments, theta, d)
            else:  # splice_feet moves their arrays' rows: the segments are views of those
                moved = _MovedSegment.many(old_segments, self.boxes.setdefault(side, {}))
            plan.feet[side] = plan.feet[side] + moved
        grow_by = np.array(now) - np.array(at)
        states = old["states"]
        self.states.extend(
            states.base[k:],
            _turn_points(states.shift[k:], theta) + d,
            states.turn[k:] + theta,
            states.grow[k:] + grow_by,
        )
        # the state after the last support: the old one, moved
        state, sizes, last, shift, turn, _ = states[-1]
        moved = (state, sizes, last, _yaw_apply(theta, shift) + d, turn + theta, None)
        self._restore_state_only(moved)
        self.done = True

    def _restore_state_only(self, saved) -> None:
        state, _, _, shift, turn, _ = saved
        pl = self.planner
        for name, value in zip(_STATE, state, strict=True):
            setattr(pl, name, dict(value) if isinstance(value, dict) else value)
        pl.centre = _yaw_apply(turn, pl.centre) + shift
        pl.pelvis = _yaw_apply(turn, pl.pelvis) + shift
        pl.feet = {s: _yaw_apply(turn, p) + shift for s, p in pl.feet.items()}
        if turn:
            pl.facing = pl.facing + turn
            pl.foot_yaw = {s: a + turn for s, a in pl.foot_yaw.items()}

    def finish(self, j: int) -> None:
        """After the supports: save the final state (unless joined) and the plan's
        lists for the next run."""
        if not self.done:
            self._save()
        self.states.freeze()
        plan = self.planner.plan
        # the lists go on growing (the last keys, the path): `ends` is where they stop
        lists = {name: getattr(plan, name) for name in _LISTS}
        lists |= {f"feet_{s}": plan.feet[s] for s in SIDES}
        # (self.old is the resume dict, filled again below: what splice_feet needs
        # of the last plan is taken first)
        self._old_arrays = _old_foot_arrays(self.old) if self.old is not None else None
        self.resume.clear()
        self.resume.update(
            keys=self.keys,
            states=self.states,
            lists=lists,
            ends=_sizes(plan),
            context=self.context,
        )

    def splice_feet(self) -> None:
        """Once the plan's feet are complete: their arrays (`foot_arrays`), made
        from the last plan's where the segments are the last plan's (moved), kept
        on the plan and for the next run."""
        plan = self.planner.plan
        old = self._old_arrays
        out = {}
        for s in SIDES:
            segments = plan.feet[s]
            p = self.prefix[s]
            if old is None:
                value = _segment_arrays(segments)
            else:
                replanned = segments[p : self.moved[s][0]] if s in self.moved else segments[p:]
                pieces = [_rows(old[s], 0, p), _segment_arrays(replanned)]
                if s in self.moved:
                    joined, a, b, theta, d = self.moved[s]
                    moved = _moved_rows(_rows(old[s], a, b), theta, d)
                    if s in self.boxes:
                        self.boxes[s].update({k: moved[k] for k in _MOVED_FIELDS})
                    pieces += [moved, _segment_arrays(segments[joined + b - a :])]
                value = _joined_rows(pieces)
            _keep(plan, f"feet_{s}", (segments,), value)
            out[s] = value
        self.resume["arrays"] = out


_PATH = "last path"  # the centre-of-mass cache's entry for the last plan's path (_PathInputs)
# the columns of `_PathInputs.feet` that a move along the floor changes: headings,
# points (p0, p1) and the bow
_FOOT_T0, _FOOT_T1, _FOOT_YAWS, _FOOT_POINTS, _FOOT_BOW = 1, 2, slice(9, 11), slice(11, 17), 17


class _PathInputs:
    """What a plan's centre-of-mass path is made from: the fixed keys' beats `t`
    `(K,)`, positions `pos` `(K, 3)`, which intervals are free `(K − 1,)`, the
    facing at the keys, the flights `(F, 2)`, the facing keys and the feet's
    segment arrays (and, once made, the path: `knots_t`, `knots_p`)."""

    def __init__(
        self, plan: FootstepPlan, t: np.ndarray, pos: np.ndarray, free: np.ndarray, context: tuple
    ):  # noqa: D107
        self.t, self.pos, self.free, self.context = t, pos, free, context
        self.facing = facing_at(plan, t)
        self.flights = flight_beats(plan)
        self.rises = list(plan.flights)  # with their rises (the feet in the air rise too)
        self.facing_t = np.array(plan.facing_t, dtype=float)
        self.facing_v = np.array(plan.facing_v, dtype=float)
        # the feet's segments as rows: what a move keeps, the headings, the points
        self.feet = {}
        for s in SIDES:
            seg = foot_arrays(plan, s)
            exact = [seg[k] for k in ("kind", "t0", "t1", "releve0", "releve1", "lift")]
            exact += [seg[k] for k in ("land", "rise", "lifts", "yaw0", "yaw1")]
            self.feet[s] = np.column_stack([*exact, seg["p0"], seg["p1"], seg["bow"]])
        self.knots_t = self.knots_p = np.zeros(0)


def _same(a: np.ndarray, b: np.ndarray, tol: float) -> np.ndarray:
    """Row by row `(n,)`, whether two equally long arrays agree within `tol`
    (NaN with NaN, inf with inf)."""
    a, b = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
    with np.errstate(invalid="ignore"):
        near = (np.abs(a - b) <= tol) | (a == b) | (np.isnan(a) & np.isnan(b))
    return np.all(near, axis=1)


def _agree(same: np.ndarray) -> int:
    """How many rows from the start agree."""
    return int(np.argmin(same)) if not same.all() else same.size


def _path_window(last: _PathInputs, new: _PathInputs):
    """Where the centre-of-mass path of `new` must be made again, given the last
    plan's (`last`, with its path): `(a, b, old_a, old_b, turn, shift)`, the key
    intervals [a, b) of `new` (whole blocks of com_path.CHUNK_BEATS, b = K if to
    the end) whose knots may differ, the rows [old_a, old_b) of the last path
    they replace, and the move (turned by `turn` about the vertical through the
    origin, then translated by `shift`) that takes the last path's rows from
    old_b on to this one's; None to make it all again.

    A knot's inputs (com_path.py) are the keys up to two either side of its
    interval (PCHIP's slopes), the feet and the facing at its beat, and its
    block's; the front that is the last plan's and the tail that is the last
    one moved are found by comparing keys, facing keys, flights and the feet's
    segments, and the blocks between them (one interval more either side) are
    the window."""
    t, o = new.t, last.t
    if last.knots_t.size == 0 or t.size < 8 or o.size < 8 or last.context != new.context:
        return None
    if any(new.feet[s].shape[0] == 0 or last.feet[s].shape[0] == 0 for s in SIDES):
        return None
    n = min(t.size, o.size)
    # the front: everything the same up to a beat
    keys = _same(
        np.column_stack([t[:n], new.pos[:n], new.facing[:n]]),
        np.column_stack([o[:n], last.pos[:n], last.facing[:n]]),
        0.0,
    )
    keys &= np.append(new.free[: n - 1] == last.free[: n - 1], True)
    first = _agree(keys)
    if first < n:
        front = t[first]
    elif t.size != o.size:
        front = t[n - 1]  # one plan goes on: from its last common key
        first = n - 1
    else:
        front = math.inf
    ends = []
    for s in SIDES:
        a, b = new.feet[s], last.feet[s]
        m = min(a.shape[0], b.shape[0])
        r = _agree(_same(a[:m], b[:m], 0.0))
        if r < m or a.shape[0] != b.shape[0]:
            # a changed segment changes the beats of the one before it (which ends there)
            k = max(min(r, m) - 1, 0)
            ends.append(float(min(a[k, _FOOT_T0], b[k, _FOOT_T0])))
    m = min(new.facing_t.size, last.facing_t.size)
    fa, fb = (
        np.column_stack([new.facing_t, new.facing_v]),
        np.column_stack([last.facing_t, last.facing_v]),
    )
    r = _agree(_same(fa[:m], fb[:m], 0.0))
    if r < m or new.facing_t.size != last.facing_t.size:
        ends.append(float(new.facing_t[max(min(r, m) - 1, 0)]))
    changed = [f for f in new.rises if f not in last.rises]
    changed += [f for f in last.rises if f not in new.rises]
    front = min([front, *ends, *(f[0] for f in changed)])
    if front == math.inf:
        return 0, 0, 0, 0, 0.0, np.zeros(3)  # nothing changed: the last path
    # the tail: the last plan's, turned by `turn` and moved by `shift`
    turn = float(new.facing_v[-1] - last.facing_v[-1])
    turn = 0.0 if abs(turn) < 1e-12 else turn
    shift = new.pos[-1] - _turn_points(last.pos[-1:], turn)[0]
    tail_keys = _same(t[t.size - n :][::-1], o[o.size - n :][::-1], 0.0)
    tail_keys &= np.abs(new.facing[t.size - n :] - last.facing[o.size - n :] - turn)[::-1] < 1e-12
    moved = _turn_points(last.pos[o.size - n :], turn) + shift
    tail_keys &= _same(new.pos[t.size - n :][::-1], moved[::-1], 1e-9)
    # (key K − 1 − r and the interval after it: the keys reversed, the intervals one behind)
    free_tail = new.free[t.size - n :] == last.free[o.size - n :]
    tail_keys &= np.concatenate([[True], free_tail[::-1]])
    tail = t.size - _agree(tail_keys)  # the first key of the tail
    back = t[tail - 1] if tail > 0 else -math.inf
    lates = []
    for s in SIDES:
        a, b = new.feet[s], last.feet[s]
        m = min(a.shape[0], b.shape[0])
        x, y = a[a.shape[0] - m :], b[b.shape[0] - m :].copy()
        y[:, _FOOT_YAWS] += turn
        y[:, _FOOT_POINTS] = np.hstack(
            [_turn_points(y[:, 11:14], turn) + shift, _turn_points(y[:, 14:17], turn) + shift]
        )
        y[:, _FOOT_BOW:] = _turn_points(y[:, _FOOT_BOW:], turn)
        r = _agree(_same(x[::-1], y[::-1], 1e-9))  # segments from the end: the old ones moved
        if r < a.shape[0]:
            lates.append(float(a[a.shape[0] - 1 - r, _FOOT_T1]))
    m = min(new.facing_t.size, last.facing_t.size)
    same_t = new.facing_t[new.facing_t.size - m :] == last.facing_t[last.facing_t.size - m :]
    near = np.abs(
        new.facing_v[new.facing_v.size - m :] - last.facing_v[last.facing_v.size - m :] - turn
    )
    r = _agree((same_t & (near < 1e-12))[::-1])
    if r < new.facing_t.size:
        lates.append(float(new.facing_t[min(new.facing_t.size - r, new.facing_t.size - 1)]))
    back = max([back, *lates, *(f[1] for f in changed)])
    # the intervals whose knots may change, one more either side, as whole blocks
    i = max(min(first - 2, int(np.searchsorted(t, front, side="right")) - 1) - 1, 0)
    j = min(max(tail, int(np.searchsorted(t, back, side="left"))) + 1, t.size - 1)
    if j < i:
        return None  # the front and the tail overlap (a segment more or less): all again
    bucket = np.floor(t / CHUNK_BEATS)
    a = int(np.searchsorted(bucket, bucket[i], side="left"))
    b = int(np.searchsorted(bucket, bucket[j], side="right"))
    if b < t.size and b < tail + 2:
        return None
    if 2 * (b - a) > t.size:
        return None  # most of it: all again
    old_a = int(np.searchsorted(last.knots_t, t[a], side="left"))
    if b >= t.size:
        return a, t.size, old_a, last.knots_t.size, turn, shift
    old_b = int(np.searchsorted(last.knots_t, t[b], side="left"))
    k_old = b + o.size - t.size
    if k_old < 0 or o[k_old] != t[b] or old_b >= last.knots_t.size:
        return None
    return a, b, old_a, old_b, turn, shift


@dataclass
class SupportSamples:
    """The plan sampled at frames: all `(frames, ...)` arrays, world metres and radians."""

    pelvis: np.ndarray | None  # (F, 3)
    facing: np.ndarray  # (F,)
    ground: dict[str, np.ndarray]  # (F, 3) ground point under each ankle
    yaw: dict[str, np.ndarray]  # (F,)
    releve: dict[str, np.ndarray]  # (F,) heel raise, metres
    lift: dict[str, np.ndarray]  # (F,) ankle lift above its planted height
    planted: dict[str, np.ndarray]  # (F,) bool: on the floor
    toe_up: dict[str, np.ndarray]  # (F,) radians the toes are raised about the heel


_PLANTED, _SWING, _PIVOT, _AIR = 0, 1, 2, 3
_KINDS = {"planted": _PLANTED, "swing": _SWING, "pivot": _PIVOT, "air": _AIR}
SWING_KIND = _SWING  # `foot_arrays(...)["kind"]` of a swing


def _segment_arrays(segments: list[FootSegment]) -> dict[str, np.ndarray]:
    """A foot's segments as arrays, one row a segment."""
    kinds = np.array([_KINDS[g.kind] for g in segments], dtype=int)
    t0 = np.array([g.t0 for g in segments])
    t1 = np.array([g.t1 for g in segments])
    releve1 = np.array([g.releve1 for g in segments])
    return {
        "t0": t0,
        "t1": t1,
        "kind": kinds,
        "p0": np.array([g.p0 for g in segments]).reshape(-1, 3),
        "p1": np.array([g.p1 for g in segments]).reshape(-1, 3),
        "yaw0": np.array([g.yaw0 for g in segments]),
        "yaw1": np.array([g.yaw1 for g in segments]),
        "releve0": np.array([g.releve0 for g in segments]),
        "lift": np.array([g.lift for g in segments]),
        "bow": np.array([g.bow for g in segments]).reshape(-1, 3),
        "releve1": releve1,
    } | _landings(kinds, t0, t1, releve1)


def _landings(
    kinds: np.ndarray, t0: np.ndarray, t1: np.ndarray, releve1: np.ndarray
) -> dict[str, np.ndarray]:
    """Per segment, the heel strike that reaches into it: `land` the beat its
    swing comes down (that swing's own end, or the end of the swing before a run
    of planted segments; NaN if none, or if it lands in relevé), `rise` the
    swing's start and `lifts` the start of the next segment that is not planted
    (inf if none): the strike must be over by then."""
    n = kinds.size
    if n == 0:
        empty = np.zeros(0)
        return {"land": empty, "rise": empty, "lifts": empty}
    at = np.arange(n)
    # the last segment up to this one that is not planted: a swing landing flat?
    k = np.maximum(np.maximum.accumulate(np.where(kinds != _PLANTED, at, -1)), 0)
    struck = (kinds[k] == _SWING) & (releve1[k] == 0.0)
    # the first segment after this one that is not planted
    after = np.append(np.minimum.accumulate(np.where(kinds != _PLANTED, at, n)[::-1])[::-1], n)
    after = after[1:]
    return {
        "land": np.where(struck, t1[k], np.nan),
        "rise": np.where(struck, t0[k], np.nan),
        "lifts": np.where(after < n, t0[np.minimum(after, n - 1)], np.inf),
    }


def _rows(arrays: dict[str, np.ndarray], a: int, b: int) -> dict[str, np.ndarray]:
    """Rows [a, b) of `_segment_arrays`."""
    return {k: v[a:b] for k, v in arrays.items()}


def _joined_rows(pieces: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """`_segment_arrays` of the segments of several pieces one after the other."""
    derived = ("land", "rise", "lifts")
    out = {k: np.concatenate([p[k] for p in pieces]) for k in pieces[0] if k not in derived}
    return out | _landings(out["kind"], out["t0"], out["t1"], out["releve1"])


def _keep(plan: FootstepPlan, name: str, sources: tuple[list, ...], value) -> None:
    """Keep `value` on the plan as `_cached` would have made it."""
    cache = plan.__dict__.setdefault("_cache", {})
    cache[name] = (sources, tuple((id(x), len(x)) for x in sources), value)


def _cached(plan: FootstepPlan, name: str, sources: tuple[list, ...], make):
    """`make()`, kept on the plan while its lists `sources` are the same lists of
    the same lengths (a plan is not changed once planned; the live session
    samples one plan many times)."""
    cache = plan.__dict__.setdefault("_cache", {})
    key = tuple((id(x), len(x)) for x in sources)
    hit = cache.get(name)
    if hit is not None and hit[1] == key:
        return hit[2]
    value = make()
    cache[name] = (sources, key, value)  # holding the lists keeps their ids unique
    return value


def foot_arrays(plan: FootstepPlan, side: str) -> dict[str, np.ndarray]:
    """`_segment_arrays` of one foot of the plan (made once per plan)."""
    segments = plan.feet[side]
    return _cached(plan, f"feet_{side}", (segments,), lambda: _segment_arrays(segments))


def pelvis_keys(plan: FootstepPlan) -> tuple[np.ndarray, np.ndarray]:
    """The pelvis keys: beats `(K,)` and positions `(K, 3)` (made once per plan)."""
    return _cached(
        plan,
        "pelvis",
        (plan.pelvis_t, plan.pelvis_p, plan.flights),
        lambda: (np.array(plan.pelvis_t), np.array(plan.pelvis_p)),
    )


def _pelvis_at(plan: FootstepPlan, beats: np.ndarray) -> np.ndarray:
    """The pelvis path `(n, 3)` at `beats` (com_path.pelvis_spline of the keys,
    held at the first and last key outside them).

    Each piece of the spline depends only on the keys up to two either side of
    it (PCHIP's slopes, a flight's chord): beats within a few keys of one
    another (the frames around an edit) are evaluated on the spline of those
    keys alone, the same path, instead of one over the whole score (made once
    per plan, for the rest)."""
    pt, pp = pelvis_keys(plan)
    if pt.size < 2:
        return np.tile(pp[0], (beats.size, 1))
    x = np.clip(beats, pt[0], pt[-1])
    if x.size:
        # the pieces of the beats (as PPoly finds them), and two keys either side
        k = np.clip(np.searchsorted(pt, [x.min(), x.max()], side="right") - 1, 0, pt.size - 2)
        lo, hi = max(int(k[0]) - 2, 0), min(int(k[1]) + 4, pt.size)
        if 4 * (hi - lo) < pt.size:
            keys = slice(lo, hi)
            t = pt[keys]
            return pelvis_spline(t, pp[keys], facing_at(plan, t), flight_beats(plan))(x)

    def make():
        return pelvis_spline(pt, pp, facing_at(plan, pt), flight_beats(plan))

    return _cached(plan, "pelvis spline", (plan.pelvis_t, plan.pelvis_p, plan.flights), make)(x)


def flight_beats(plan: FootstepPlan) -> np.ndarray:
    """The (takeoff, landing) beats `(F, 2)` of the plan's flights (the small
    hops of a step away from the only support among them: they are no key
    interval of the pelvis path)."""
    return np.array([f[:2] for f in plan.flights], dtype=float).reshape(-1, 2)


def facing_at(plan: FootstepPlan, beats: np.ndarray) -> np.ndarray:
    """The facing `(n,)` radians about +y at `beats` (linear between its keys)."""
    ft, fv = plan.facing_t, plan.facing_v
    if len(ft) < 2:
        return np.full(np.shape(beats), float(fv[0]))
    return np.interp(beats, np.array(ft), np.array(fv))


def bearing(plan: FootstepPlan, side: str, beats: np.ndarray) -> np.ndarray:
    """How much of the weight the foot on `side` bears at `beats` `(n,)`: 0 or
    1, but while a step takes the weight off it, from 1 where the stepping foot
    comes down (CONTACT of the step) to 0 at the step's end, where the weight
    has gone over (a foot so released no longer holds the pelvis down: where
    it is out of reach it is lifted, not stood on)."""
    beats = np.asarray(beats, dtype=float)
    out = np.ones(beats.shape)
    # the planner writes the entries support by support: supports of the two
    # feet that overlap and end out of their starts' order leave them out of
    # time order (and the steps too). Read in time order, the weight at a beat
    # does not depend on which other beats are asked for with it
    weight = in_time_order(plan.weight, 0)
    free = in_time_order(plan.free, 1)
    if not weight or beats.size == 0:  # only the starting position's: both feet
        return out
    # the entries in force at these beats, and those after them whose steps
    # began before the last of them (a step that takes the weight off ramps it
    # from its landing, before its entry: the longest step back, and one more)
    longest = max((b - a for a, b in free), default=0.0)
    lo = bisect.bisect_right(weight, float(beats.min()), key=_entry_time) - 1
    hi = bisect.bisect_right(weight, float(beats.max()) + longest, key=_entry_time) + 1
    for k in range(max(lo, 0), min(hi, len(weight))):
        t, bears = weight[k]
        end = weight[k + 1][0] if k + 1 < len(weight) else math.inf
        if side not in bears:
            out[(beats >= t) & (beats < end)] = 0.0
        before = weight[k - 1][1] if k > 0 else frozenset(SIDES)
        if side in before and side not in bears:
            # released by the step ending at t: 1 → 0 from its stepping foot's landing
            i = bisect.bisect_left(free, t - 1e-9, key=_step_end)
            if i < len(free) and abs(free[i][1] - t) < 1e-9:
                a, b = free[i]
                start = a + CONTACT * (b - a)
                ramp = (beats >= start) & (beats < t)
                out[ramp] = np.minimum(out[ramp], (t - beats[ramp]) / max(t - start, 1e-9))
    return out


def in_time_order(entries: list[tuple], index: int) -> list[tuple]:
    """`entries` if they are in order of their item `index`, else a copy sorted
    (stably) by it."""
    key = itemgetter(index)
    times = list(map(key, entries))
    if times == sorted(times):
        return entries
    return sorted(entries, key=key)


def _entry_time(entry: tuple[float, frozenset[str]]) -> float:
    return entry[0]


def _step_end(step: tuple[float, float]) -> float:
    return step[1]


# A jump's legs give: the pelvis dips into the landing, from the speed it falls
# at when the feet touch down to rest (a plié that takes the fall), and into the
# takeoff, to the speed it rises at when they leave the floor (the push-off's
# preparation). Without it the pelvis fell at its full speed onto straight legs
# and stopped dead in a frame (2.4 m/s to none, after a half-second flight),
# and rose from a standstill at that speed. A cubic that starts (or ends) at
# the flight's vertical speed v and is still at its other end dips v·W·4/27
# over a give of W, at most JUMP_GIVE of the flight's own time, and:
# - no longer than the time on the floor between this flight and the one
#   before (or after) it, the score's start or its end: the give out of one
#   landing and into the next takeoff then share that time (over all of it,
#   their sum is the parabola of a bounce: v1 down to v2 up under a constant
#   push), and none reaches into the air;
# - no deeper than JUMP_GIVE_DEPTH metres (the knees bent some 70°), made
#   quicker instead: a long flight's (the rise capped at MAX_FLIGHT_RISE) sank
#   0.27 m, and two that reached past their supports added up to 0.53 m, the
#   knee at its limit and the pelvis below it.
# Sautés half a second up and half down stop the fall at some 2.5 g.
JUMP_GIVE = 0.75
JUMP_GIVE_DEPTH = 0.15


def flight_gives(
    flights: list[tuple], end: float
) -> list[tuple[float, float, float, float, float, float]]:
    """Per flight (in time order): `(t0, t1, rise, v, before, after)`, its
    vertical speed at the takeoff and landing (metres per unit of time) and
    how long its give into the takeoff and out of the landing lasts (see
    JUMP_GIVE; `end`: when the motion ends)."""
    order = sorted(f for f in flights if f[1] > f[0])
    out = []
    for k, (t0, t1, h) in enumerate(order):
        span = t1 - t0
        v = 4.0 * h / span  # the ballistic arc's slope at its ends
        deepest = JUMP_GIVE_DEPTH * 27.0 / (4.0 * v) if v > 0.0 else 0.0
        room_before = t0 - order[k - 1][1] if k > 0 else t0
        room_after = order[k + 1][0] - t1 if k + 1 < len(order) else end - t1
        before = max(min(JUMP_GIVE * span, room_before, deepest), 0.0)
        after = max(min(JUMP_GIVE * span, room_after, deepest), 0.0)
        out.append((t0, t1, h, v, before, after))
    return out


def flight_heights(flights: list[tuple], beats: np.ndarray, end: float = math.inf) -> np.ndarray:
    """How far `(n,)` metres the pelvis is above the path of its keys at
    `beats` from the flights `(takeoff, landing, rise)` (beats, metres): the
    ballistic arc in the air, and the legs' give (JUMP_GIVE) around it, the
    motion ending at `end`."""
    beats = np.asarray(beats, dtype=float)
    out = np.zeros(beats.size)
    for t0, t1, h, v, before, after in flight_gives(flights, end):
        near = np.flatnonzero((beats > t0 - before) & (beats < t1 + after))
        if near.size == 0:
            continue
        x = beats[near]
        f = (x - t0) / (t1 - t0)
        part = 4.0 * h * f * (1.0 - f)
        if before > 0.0:
            u = (x - (t0 - before)) / before  # 0 → 1 before the takeoff
            part = np.where(x < t0, v * before * u * u * (u - 1.0), part)
        if after > 0.0:
            w = (x - t1) / after  # 0 → 1 after the landing
            part = np.where(x > t1, -v * after * w * (1.0 - w) ** 2, part)
        out[near] += part
    return out


def flight_reach(flights: list[tuple], which: list[tuple]) -> list[tuple[float, float]]:
    """The beats `(lo, hi)` over which each flight of `which` (among
    `flights`) may shape `flight_heights`: its own arc and give, and the give
    of the flights either side of it (whose room it shares)."""
    order = sorted(f for f in flights if f[1] > f[0])

    def reach(g: tuple) -> tuple[float, float]:
        span = g[1] - g[0]
        return g[0] - JUMP_GIVE * span, g[1] + JUMP_GIVE * span

    out = []
    for f in which:
        lo, hi = reach(f) if f[1] > f[0] else (f[0], f[1])
        before = [g for g in order if g[1] <= f[0] + 1e-12 and g != f]
        after = [g for g in order if g[0] >= f[1] - 1e-12 and g != f]
        if before:
            prev = max(before, key=lambda g: g[1])
            lo, hi = min(lo, prev[1]), max(hi, reach(prev)[1])
        if after:
            nxt = min(after, key=lambda g: g[0])
            lo, hi = min(lo, reach(nxt)[0]), max(hi, nxt[0])
        out.append((lo, hi))
    return out


def sample_plan(plan: FootstepPlan, beats: np.ndarray, pelvis: bool = True) -> SupportSamples:
    """The plan at the given beats (any subset of frames); without the pelvis
    (None) unless `pelvis`."""
    beats = np.asarray(beats, dtype=float)
    at = None
    if pelvis:
        at = _pelvis_at(plan, beats)
    facing = facing_at(plan, beats)
    rise = np.zeros(beats.size)  # the body's ballistic arc in the air (the feet's too)
    for t0, t1, h in plan.flights:
        inside = (beats > t0) & (beats < t1)
        f = (beats[inside] - t0) / (t1 - t0)
        rise[inside] += 4.0 * h * f * (1.0 - f)
    if at is not None:
        at[:, 1] += flight_heights(plan.flights, beats, plan.length)
    ground, yaw, releve, lift, planted, toe_up = {}, {}, {}, {}, {}, {}
    for s, segments in plan.feet.items():
        seg = foot_arrays(plan, s)
        idx = np.clip(np.searchsorted(seg["t0"], beats, side="right") - 1, 0, len(segments) - 1)
        t0, t1, kind = seg["t0"][idx], seg["t1"][idx], seg["kind"][idx]
        span = t1 - t0
        f = np.where(span > 0, np.clip((beats - t0) / np.where(span > 0, span, 1.0), 0, 1), 1.0)
        e = f * f * (3.0 - 2.0 * f)  # smoothstep: the foot eases off and on
        ground[s] = seg["p0"][idx] + e[:, None] * (seg["p1"][idx] - seg["p0"][idx])
        pivot = kind == _PIVOT
        turn = np.where(pivot, f, e)
        yaw[s] = seg["yaw0"][idx] + (seg["yaw1"][idx] - seg["yaw0"][idx]) * turn
        if np.any(pivot):
            # a pivot: the floor point under the ankle goes round the ball (`bow`
            # is its arm from the ball) as the foot turns, and where the turn does
            # not take it to p1 (a free foot travelling round with the body and
            # closing beside the pivot foot) the arm eases onto p1's, turning with
            # the foot, so the foot closes in as it goes round
            arm = seg["bow"][idx][pivot]
            p0, p1 = seg["p0"][idx][pivot], seg["p1"][idx][pivot]
            y0, y1 = seg["yaw0"][idx][pivot], seg["yaw1"][idx][pivot]
            ball = p0 - arm
            last = (yaw_matrix(y0 - y1) @ (p1 - ball)[..., None])[..., 0]  # p1's arm, unturned
            reach = arm + e[pivot, None] * (last - arm)
            turned = yaw_matrix(yaw[s][pivot] - y0) @ reach[..., None]
            ground[s][pivot] = ball + turned[..., 0]
        r0, r1 = seg["releve0"][idx], seg["releve1"][idx]
        releve[s] = r0 + (r1 - r0) * e
        swing, air = kind == _SWING, kind == _AIR
        # a free foot travelling round a pivot is lifted as a swing is
        lifted = swing | (pivot & (seg["lift"][idx] > 0.0))
        # the lift and the bow: sin², which leaves and meets the floor with no
        # speed (sin lifted the ankle at π·lift/time at once, 1.5 m/s in a
        # quick step, and bent a trailing knee in a frame)
        arc = np.sin(np.pi * f) ** 2
        ground[s] += np.where(swing | air, arc, 0.0)[:, None] * seg["bow"][idx]
        lift[s] = np.where(lifted, seg["lift"][idx] * arc, 0.0)
        # in the air: with the body's rise, a foot drawn up in a jump 0.1 m (sin²:
        # from and to the body's own speed), a running foot its lift (sin: it
        # leaves the floor, and lands, moving as the body does)
        drawn = np.where(seg["lift"][idx] > 0.0, seg["lift"][idx] * np.sin(np.pi * f), 0.1 * arc)
        lift[s] = np.where(air, rise + drawn, lift[s])
        planted[s] = np.where(lifted, (f <= 0.0) | (f >= 1.0), np.where(air, f >= 1.0, True))
        toe_up[s] = _heel_strike(seg, idx, beats, plan.seconds_per_beat)
    return SupportSamples(at, facing, ground, yaw, releve, lift, planted, toe_up)


def _heel_strike(seg: dict[str, np.ndarray], idx: np.ndarray, beats: np.ndarray, spb: float):
    """The toes' raise `(n,)` radians about the heel at `beats` (segment rows
    `idx` of `seg`): heel first, the toes rise over the last SWING_TOE_UP of a
    swing to a flat landing (LabanDancer 3.3.3), then the foot rolls down flat
    about the heel in HEEL_TO_FLAT_SECONDS, across whatever segments follow,
    and is flat before it lifts again. Both ease in and out (smoothstep, whose
    steepest slope is 1.5 times the mean), and the raise is less than
    HEEL_STRIKE where the time is too short to pitch the foot so far at
    FOOT_PITCH_SPEED."""
    land, rise, lifts = seg["land"][idx], seg["rise"][idx], seg["lifts"][idx]
    out = np.zeros(beats.shape)
    on = np.isfinite(land)
    if not np.any(on):
        return out
    land, rise, lifts, b = land[on], rise[on], lifts[on], beats[on]
    up_s = np.maximum(SWING_TOE_UP * (land - rise) * spb, 1e-9)  # seconds the toes rise in
    down_s = np.maximum(np.minimum(HEEL_TO_FLAT_SECONDS, 0.5 * (lifts - land) * spb), 1e-9)
    most = FOOT_PITCH_SPEED * np.minimum(up_s, down_s) / 1.5
    angle = np.minimum(HEEL_STRIKE, most)
    g = np.where(
        b < land,
        np.clip(1.0 - (land - b) * spb / up_s, 0.0, 1.0),
        np.clip(1.0 - (b - land) * spb / down_s, 0.0, 1.0),
    )
    out[on] = angle * g * g * (3.0 - 2.0 * g)
    return out
