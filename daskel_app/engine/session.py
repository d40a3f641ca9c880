"""The live session: keeps what Laban2Skel solved and, after an edit, re-solves
only what the edit touches (DESIGN.md, "Layers").

- Gesture keyframes are solved per beat. An edit changes the tracks of the
  parts it touches (and of the parts that follow them in a limb); only the
  keyframes inside the beats where those tracks differ are solved again (for
  old keyframes, only the joint groups the edit moves), refinement splits are
  made again only between the keys around them (the old splits solved in the
  same batch, ready), and only the frames between the keyframes around them
  are posed again. The keyframe arrays are written in place where the count
  of keyframes stays the same.
- The supporting legs' IK (solve.LegPoses: planted feet, foot roll, the
  lowered pelvis, FABRIK + PBD) depends on the footstep plan and the leg
  gestures' timing, not on the keyframes: it is kept for every frame, and a
  gesture edit that changes neither only blends the new keyframes into it
  (with the twists a lifting or lowering leg turns through taken again from
  the twist tracks: a leg's turn symbol changes those, solve.leg_twists).
- Supports accumulate position and facing: the footstep plan is planned
  again, resuming from the first changed support and stopping where the
  planner's state is the old one moved (footsteps._Replay), and where the new
  plan is the old one moved rigidly (a changed step shifts every later step, a
  changed turn turns them about the vertical), the later frames are moved the
  same way (the pelvis turned and translated, every local rotation kept), not
  re-solved. The centre-of-mass path optimises again only the blocks whose
  inputs, in each block's own facing frame, are not the last ones
  (com_path.py), and only over the keys around the edit (the path elsewhere is
  the last one, or the last one moved: footsteps._path_window); the pelvis
  path is sampled on the spline of the keys around the posed frames alone
  (footsteps._pelvis_at); the pelvis path's PCHIP is taken in the dancer's frame at
  each key (com_path.pelvis_spline), so it turns with the dancer too. A
  support edit that keeps the support's start changes no gesture track (a leg
  gesture ends where that leg's next support starts): no keyframe is solved,
  and the frames it poses again get only their pelvis and legs.

The result equals a full solve of the edited score (tests check this on random
edit sequences). Listening to the Score is all it takes: edit the Score, then
call `update()`.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from daskel_app.engine.laban2skel.footsteps import (
    SWING_KIND,
    FootstepPlan,
    flight_reach,
    foot_arrays,
    in_time_order,
    pelvis_keys,
    plan_footsteps,
)
from daskel_app.engine.laban2skel.geometry import yaw_matrix
from daskel_app.engine.laban2skel.rig import SIDES, Rig
from daskel_app.engine.laban2skel.solve import (
    LIFT_BEATS,
    PART_GROUPS,
    ROLL_GRID_SECONDS,
    TAIL_BEATS,
    Keyframes,
    _between,
    finish_legs,
    frame_beats,
    group_joints,
    interpolate_keyframes,
    leg_gesture_runs,
    leg_gesture_weight,
    leg_twists,
    legs_follow_plan_alone,
    refine_keyframes,
    roll_reach,
    solve_gesture_poses,
    support_legs,
)
from daskel_app.engine.laban2skel.tracks import (
    GESTURE_PARTS,
    DirectionTrack,
    TwistTrack,
    arc_midpoints,
    build_track,
    dependent_parts,
)
from daskel_app.notation.score import Score, ScoreChange
from daskel_app.notation.symbols import is_turn
from daskel_app.skeleton.motion import Motion, Skeleton

_SAME = 1e-12


@dataclass
class UpdateReport:
    """What an update did: frames posed again and keyframes solved again."""

    frames_posed: int
    keyframes_solved: int
    translated_frames: int
    full: bool


class LiveSession:
    """A score's animation, kept up to date edit by edit.

    Call `update()` after editing the Score (the session listens to it); it
    returns the Motion, whose arrays are updated in place where the frame count
    stays the same."""

    def __init__(
        self,
        score: Score,
        skeleton: Skeleton | None = None,
        fps: float = 30.0,
        smooth: bool = False,
        check: Callable[[], None] | None = None,
    ) -> None:
        """check: called between the stages of a full solve (here and in any
        update that solves it all again); a caller that wants to stop the work
        makes it raise (the editor's Cancel), and the session is then unusable."""
        self._check = check or _nothing
        if skeleton is None:
            from daskel_app.skeleton.dancer import default_skeleton

            skeleton = default_skeleton()
        self.score = score
        self.rig = Rig(skeleton)
        self.fps = fps
        self.smooth = smooth
        self._pending: list[ScoreChange] = []
        self.last_report = UpdateReport(0, 0, 0, True)
        self._com_cache: dict = {}  # centre-of-mass blocks solved before (com_path.py)
        self._plan_resume: dict = {}  # the planner's states between supports (footsteps.py)
        lower = {self.rig.hips}
        for leg in self.rig.legs.values():
            lower |= {leg.root, leg.middle, leg.end} | ({leg.toe} if leg.toe is not None else set())
        # the joints whose rotations come from the keyframes alone
        self._upper_joints = [j for j in range(skeleton.joint_count) if j not in lower]
        # the joints the legs are posed from (support_legs, finish_legs) and those
        # they write
        legs = self.rig.legs.values()
        self._leg_outputs = sorted(lower)
        between = {j for leg in legs for j in _between(self.rig, self.rig.hips, leg.root)}
        self._leg_inputs = sorted(
            {j for leg in legs for j in (leg.root, leg.middle, leg.end)} | between
        )
        self._solve_all()
        score.add_listener(self._on_change)

    def close(self) -> None:
        """Stop listening to the score."""
        self.score.remove_listener(self._on_change)

    def rebind(self, score: Score) -> None:
        """Follow `score` from now on: a score equal to the one this session
        solved (a session solved on a copy, in another thread, then handed over).
        ValueError if it is not equal, since the solved motion would not be its."""
        if score != self.score:
            raise ValueError("a session can only follow a score equal to the one it solved")
        self.close()
        self.score = score
        self._pending = []
        score.add_listener(self._on_change)

    def _on_change(self, change: ScoreChange) -> None:
        self._pending.append(change)

    @property
    def motion(self) -> Motion:
        return self._motion

    @property
    def plan(self) -> FootstepPlan:
        return self._plan

    @property
    def dirty(self) -> bool:
        return bool(self._pending)

    # --- full solve -------------------------------------------------------------------

    def _solve_all(self) -> None:
        score = self.score
        self._directions: dict[str, DirectionTrack] = {}
        self._twists: dict[str, TwistTrack] = {}
        self._part_keys: dict[str, np.ndarray] = {}
        self._all_keys = None
        check = self._check
        for name in GESTURE_PARTS:
            self._rebuild_track(name)
        # every part's keys, sorted, with repeats: an edit swaps one part's in and out
        self._all_keys = np.sort(np.concatenate(list(self._part_keys.values())))
        beats = self._key_beats()
        check()
        rotations = solve_gesture_poses(self.rig, self._directions, self._twists, beats)
        self._base_beats = beats
        check()
        self._keys = refine_keyframes(
            Keyframes(beats, rotations), self.rig, self._directions, self._twists
        )
        self._old_key_beats = self._keys.beats
        self._key_span = (math.inf, -math.inf)  # the beats an update's keyframes changed over
        check()
        self._plan = plan_footsteps(score, self.rig, self._com_cache, self._plan_resume)
        self._beats = frame_beats(score, self.fps)
        check()
        # as pose_frames, keeping what the supporting legs are (LegPoses) for later edits
        local = interpolate_keyframes(self._keys, self._beats, self.smooth)
        self._fixed_legs = legs_follow_plan_alone(self.rig)
        check()
        self._legs = support_legs(
            score,
            self.rig,
            self._plan,
            self._beats,
            None if self._fixed_legs else local,
            self._twists,
        )
        check()
        finish_legs(self.rig, self._legs, local)
        self._motion = Motion(self.rig.skeleton, local, self._legs.root.copy(), self.fps)
        self._length = score.length_beats
        self.last_report = UpdateReport(len(self._beats), len(beats), 0, True)

    def _rebuild_track(self, name: str) -> tuple[DirectionTrack | None, TwistTrack | None]:
        old = self._directions.get(name), self._twists.get(name)
        direction, twist = build_track(self.score, name, carry_head=True)
        self._directions[name] = direction
        self._twists[name] = twist
        keys = direction.key_beats() + arc_midpoints(direction) + twist.key_beats()
        new_keys = np.sort(np.array(keys, dtype=float))
        old_keys = self._part_keys.get(name)
        if self._all_keys is not None and old_keys is not None:
            self._all_keys = _swap_sorted(self._all_keys, old_keys, new_keys)
        self._part_keys[name] = new_keys
        return old

    def _key_beats(self) -> np.ndarray:
        """The keyframe beats the tracks ask for (before refinement): the same as
        solve.key_beats, from the parts' keys kept since their tracks were built."""
        ends = np.array([0.0, self.score.length_beats + TAIL_BEATS])
        out = np.insert(self._all_keys, np.searchsorted(self._all_keys, ends), ends)
        # repeats and keys within 1e-9 of the one before go (as unique, then that)
        keep = np.concatenate([[True], np.diff(out) > 1e-9])
        return out[keep]

    # --- incremental ------------------------------------------------------------------

    def update(self) -> Motion:
        """Bring the motion up to date with every edit since the last update."""
        if not self._pending:
            return self._motion
        changes, self._pending = self._pending, []
        score = self.score
        if self.smooth or abs(score.length_beats - self._length) > 1e-12:
            # the frame count or a global spline changes: solve it all
            self._solve_all()
            return self._motion
        parts = set().union(*(c.parts for c in changes))
        lo, hi = math.inf, -math.inf
        touched = sorted(_touched_tracks(changes))
        groups = set().union(*(PART_GROUPS[name] for name in touched))
        leg_hi = -math.inf  # the last beat a changed leg track reaches
        for name in touched:
            old_dir, old_twist = self._rebuild_track(name)
            new_dir, new_twist = self._directions[name], self._twists[name]
            a, b = _changed_window_rows(
                old_dir.segments, new_dir.segments, _track_rows(old_dir), _track_rows(new_dir)
            )
            c, d = _changed_window_rows(
                old_twist.segments,
                new_twist.segments,
                _track_rows(old_twist),
                _track_rows(new_twist),
            )
            lo, hi = min(lo, a, c), max(hi, b, d)
            if name.startswith("upper_arm_") and a <= b:
                # a lower arm blending between following and its own direction
                # takes its hinge's turn near the one where the blend is all its
                # own (solve._hinge_refs), which this arm's direction then sets
                lower = self._directions[name.replace("upper_arm_", "lower_arm_")]
                lo, hi = _blends_over(lower, a, b, lo, hi)
            if name.startswith(("leg_", "lower_leg_")):
                reach = _lift_reach(score, self._plan, name.rsplit("_", 1)[1])
                if a <= b and not _codes_only(changes):
                    # the leg's weight (solve.leg_gesture_runs) changes up to where
                    # the next gesture has lifted it, or the support it weighs to
                    # has brought it down (unless only codes changed: the weight
                    # is the symbols' timing alone)
                    leg_hi = max(leg_hi, b + reach)
                if c <= d:
                    # a lift or lowering that began while the twist changed turns
                    # through the twist it had then (solve.leg_twists), to its end
                    leg_hi = max(leg_hi, d + reach)
        if lo <= hi:
            self._key_span = (lo, hi)
            solved = self._update_keyframes(lo, hi, groups)
            lo, hi = self._key_span
        else:  # no track changed: neither did a keyframe
            solved = 0
            self._old_key_beats = self._keys.beats
        frame_lo, frame_hi = self._frames_between_keys(lo, hi)
        supports = any(p.startswith("support_") for p in parts)
        if leg_hi > -math.inf:
            frame_lo, frame_hi = self._legs_changed(lo, leg_hi, frame_lo, frame_hi, supports)
        translated = 0
        legs = supports or bool(groups & {"leg_left", "leg_right"})
        same_keys = np.array_equal(self._keys.beats, self._old_key_beats)
        if not legs and frame_lo <= frame_hi:
            sel = slice(frame_lo, frame_hi + 1)
            beats = self._beats[sel]
            if same_keys:
                # an upper-body edit that keeps the keyframe beats: only the moved
                # groups' joints are interpolated again
                joints = sorted(j for g in groups for j in group_joints(self.rig, g))
            elif not any(
                np.any(leg_gesture_weight(score, s, beats, self._plan) > 0) for s in SIDES
            ):
                # new keyframes change every interpolated joint near them, but legs
                # on the floor follow the footstep plan alone: all but the pelvis and
                # the legs are interpolated again
                joints = self._upper_joints
            else:
                joints = None
            if joints is not None:
                local = interpolate_keyframes(self._keys, beats, self.smooth, joints)
                self._motion.rotations[sel, joints] = local[:, joints]
                self.last_report = UpdateReport(frame_hi - frame_lo + 1, solved, 0, False)
                return self._motion
        if supports:
            old_plan = self._plan
            self._plan = plan_footsteps(score, self.rig, self._com_cache, self._plan_resume)
            a, b, move = _plan_difference(old_plan, self._plan)
            # a leg gesture's weight reaches to the next support of its leg: from
            # the gesture, to where that support (or the next one, where the
            # edit took it away) has brought the leg down
            a = min([a, *(_open_leg_gesture(score, c) for c in changes)])
            b = max([b, *(_leg_gesture_reach(score, c) for c in changes)])
            if b < math.inf and _gesture_starts_within(score, a, b):
                # a leg lifts once the other foot's swings then and soon after
                # have come down (solve._free_of_weight): where the plan changed,
                # so may that, up to the lift's reach past it
                reach = b + max(_lift_reach(score, self._plan, s) for s in SIDES)
                b = max(b, self._weights_changed_after(b, reach))
            if a <= b:
                # the feet roll as the plan around them asks (solve.roll_reach),
                # and a swing hangs from where the leg was at its lift-off
                r = (roll_reach(self.rig) + ROLL_GRID_SECONDS) / score.seconds_per_beat
                b = max(b, _swings_lifting_off(self._plan, a - r, b + r))
                fa, fb = self._frame_range(a - r, b + r)
                frame_lo, frame_hi = min(frame_lo, fa), max(frame_hi, fb)
            if move is not None:
                # what follows is the old motion moved: turned with the pelvis
                # and translated (the legs' and the gestures' local rotations stay)
                tail = np.arange(self._beats.size) > frame_hi
                self._legs.move(tail, *move)
                self._motion.root_positions[tail] = self._legs.root[tail]
                if move[0]:
                    self._motion.rotations[tail, self.rig.hips] = self._legs.hips[tail]
                translated = int(tail.sum())
            else:
                frame_hi = self._beats.size - 1
        n = 0
        # no keyframe changed: the frames keep their gesture joints, and only the
        # pelvis and the legs (which follow the plan) are posed again
        legs_only = lo > hi and not self.smooth
        if frame_lo <= frame_hi:
            sel = slice(frame_lo, frame_hi + 1)
            beats = self._beats[sel]
            local = interpolate_keyframes(
                self._keys, beats, self.smooth, self._leg_inputs if legs_only else None
            )
            legs = None
            if not supports and self._fixed_legs:
                # the plan is the same; so are the legs on the floor, unless a leg
                # gesture's timing changed how much a leg follows its gesture
                runs = {s: leg_gesture_runs(score, s, beats, self._plan) for s in SIDES}
                if all(np.array_equal(runs[s][0], self._legs.weights[s][sel]) for s in SIDES):
                    legs = self._legs.rows(sel)
                    # only the twists a lifting leg turns through may be new (a
                    # leg's turn symbol): those come from the twist tracks
                    for s in SIDES:
                        pair = (self._twists[f"leg_{s}"], self._twists[f"lower_leg_{s}"])
                        legs.twists[s] = leg_twists(pair, beats, *runs[s])
                        self._legs.twists[s][sel] = legs.twists[s]
            if legs is None:
                legs = support_legs(
                    score,
                    self.rig,
                    self._plan,
                    beats,
                    None if self._fixed_legs else local,
                    self._twists,
                )
                self._legs.put(sel, legs)
            finish_legs(self.rig, legs, local)
            if legs_only:
                self._motion.rotations[sel, self._leg_outputs] = local[:, self._leg_outputs]
            else:
                self._motion.rotations[sel] = local
            self._motion.root_positions[sel] = legs.root
            n = frame_hi - frame_lo + 1
        self.last_report = UpdateReport(n, solved, translated, False)
        return self._motion

    def _update_keyframes(self, lo: float, hi: float, groups: set[str]) -> int:
        """Solve again the keyframes in [lo, hi] (the moved groups of the old ones,
        every group of new ones) and refine between the keys around them; the
        keyframes elsewhere stay as they are, and only the rows that change are
        written (in place when their count stays the same)."""
        old = self._keys
        m = old.beats.size
        base = self._key_beats()
        # keyframes refinement added between base keys outside the window stay;
        # those between the base keys around it (old or new: a new base key
        # splits what refinement split before) are made again
        old_refined = old.beats[~_in_sorted(self._base_beats, old.beats)]
        refined = old_refined
        bases = np.union1d(self._base_beats, base)
        i = int(np.searchsorted(bases, lo - 1e-9, side="left")) - 1
        j = int(np.searchsorted(bases, hi + 1e-9, side="right"))
        below = bases[i] if i >= 0 else -math.inf
        above = bases[j] if j < bases.size else math.inf
        refined = refined[(refined < below + 1e-9) | (refined > above - 1e-9)]
        refined = refined[~_in_sorted(base, refined)]
        beats = np.insert(base, np.searchsorted(base, refined), refined)
        n = beats.size
        inside = (beats >= lo - 1e-9) & (beats <= hi + 1e-9)
        # keyframes outside the window are the old ones, found by their beat
        idx = np.searchsorted(old.beats, beats)
        idx = np.clip(idx, 0, m - 1)
        found = np.abs(old.beats[idx] - beats) < 1e-9
        # old keyframes inside the window: only the groups the edit moves change;
        # new keyframes: every group (one solve for both)
        partly = found & inside
        solve = ~found
        todo = partly | solve
        # the new rows [r0, r1) replace the old rows [r0, m - (n - r1)): before
        # them the rows are the old ones, after them the old ones shifted
        rows = np.arange(n)
        same_front = found & ~inside & (idx == rows)
        same_back = found & ~inside & (idx == rows + (m - n))
        r0 = int(np.argmin(same_front)) if not same_front.all() else n
        r1 = n - int(np.argmin(same_back[::-1])) if not same_back.all() else 0
        # the window's refined keyframes: between the keys around it
        around_lo = beats[beats < lo - 1e-9]
        around_hi = beats[beats > hi + 1e-9]
        a = around_lo[-1] if around_lo.size else -math.inf
        b = around_hi[0] if around_hi.size else math.inf
        if np.any(todo) or r0 < r1:
            r0 = min(r0, around_lo.size - 1 if around_lo.size else 0)
            r1 = max(r1, n - around_hi.size + 1 if around_hi.size else n)
        if r0 >= r1:
            self._base_beats = base
            self._old_key_beats = old.beats
            return 0
        sub = slice(r0, r1)
        rotations = old.rotations[idx[sub]]  # the found ones; the others are solved below
        todo_sub = todo[sub]
        # refinement will most likely split where it split before: the old keyframes
        # inside (a, b) that are gone are solved in the same call, ready for it
        gone = old.beats[(old.beats > a) & (old.beats < b)]
        gone = gone[~_in_sorted(beats, gone)]
        spare = np.zeros((0, *old.rotations.shape[1:]))
        if np.any(todo_sub) or gone.size:
            # only the moved groups when no keyframe is new (the common edit: a code)
            need = None if np.any(solve[sub]) else groups
            asked = np.concatenate([beats[sub][todo_sub], gone])
            fresh = solve_gesture_poses(self.rig, self._directions, self._twists, asked, need)
            at = np.flatnonzero(todo_sub)
            # rows solved for every group are whole; the others keep their old
            # rotations but for the moved groups' joints
            whole = np.concatenate([solve[sub][todo_sub], np.zeros(gone.size, bool)])
            if need is None:
                whole[:] = True
            rows = np.concatenate([rotations[at], old.rotations[np.searchsorted(old.beats, gone)]])
            joints = sorted(j for g in groups for j in group_joints(self.rig, g))
            rows[whole] = fresh[whole]
            if np.any(~whole):
                rows[np.ix_(np.flatnonzero(~whole), joints)] = fresh[~whole][:, joints]
            rotations[at] = rows[: at.size]
            spare = rows[at.size :]
        window = refine_keyframes(
            Keyframes(beats[sub], rotations),
            self.rig,
            self._directions,
            self._twists,
            a,
            b,
            solve=self._known_poses(old, groups, gone, spare),
        )
        end = m - (n - r1)
        new_beats = np.concatenate([old.beats[:r0], window.beats, old.beats[end:]])
        if window.beats.size == end - r0:
            old.rotations[r0:end] = window.rotations  # the same count: in place
            new_rotations = old.rotations
        else:
            new_rotations = np.concatenate(
                [old.rotations[:r0], window.rotations, old.rotations[end:]]
            )
        self._keys = Keyframes(new_beats, new_rotations)
        self._base_beats = base
        self._old_key_beats = old.beats
        # refinement splits made again outside [lo, hi] (between the base keys
        # around it), old or new, widen the beats whose frames change
        moved = np.concatenate([old_refined, window.beats])
        moved = moved[(moved > below) & (moved < above) & ~_in_sorted(base, moved)]
        self._key_span = (
            min(lo, moved.min(initial=math.inf)),
            max(hi, moved.max(initial=-math.inf)),
        )
        return int(solve.sum() + partly.sum())

    def _legs_changed(
        self, lo: float, reach: float, frame_lo: int, frame_hi: int, supports: bool
    ) -> tuple[int, int]:
        """The frames to pose again after a leg's track changed over beats from
        `lo`: `frame_lo`..`frame_hi` (the keyframes' frames), and those where the
        legs' gesture weights or lifting twists (solve.leg_gesture_runs,
        solve.leg_twists) are not those kept, up to `reach` at most, widened by
        the foot roll's reach either side (solve.roll_reach: a foot rolls as the
        weights around it ask). With supports edited too (the plan changes), all
        from the roll's reach before `lo` to that after `reach`."""
        score = self.score
        margin = (roll_reach(self.rig) + ROLL_GRID_SECONDS) / score.seconds_per_beat
        first, last = self._frame_range(lo - margin, reach)
        if supports:
            a, b = lo - margin, reach + margin
            wide = self._frame_range(a, max(b, _swings_lifting_off(self._plan, a, b)))
            return min(frame_lo, wide[0]), max(frame_hi, wide[1])
        sel = slice(first, last + 1)
        beats = self._beats[sel]
        changed = self._legs_differ(sel)
        if not np.any(changed):
            return frame_lo, frame_hi
        at = np.flatnonzero(changed)
        a, b = float(beats[at[0]]) - margin, float(beats[at[-1]]) + margin
        # a swing hangs its foot from where the leg was at its lift-off
        # (solve._reach_at_lift_off): one lifting off in there, to its end
        b = max(b, _swings_lifting_off(self._plan, a, b))
        wide = self._frame_range(a, b)
        return min(frame_lo, wide[0]), max(frame_hi, wide[1])

    def _weights_changed_after(self, b: float, reach: float) -> float:
        """The last beat in (b, reach] at which the legs' gesture weights or
        lifting twists with the plan as it is now are not those kept (−inf if
        none)."""
        sel = slice(self._frame_range(b, b)[1], self._frame_range(b, reach)[1] + 1)
        changed = self._legs_differ(sel)
        return (
            float(self._beats[sel][np.flatnonzero(changed)[-1]]) if np.any(changed) else -math.inf
        )

    def _legs_differ(self, sel: slice) -> np.ndarray:
        """Per frame of `sel` `(n,)`, whether either leg's gesture weight or
        lifting twists, from the score and the plan as they are now, are not
        those kept."""
        beats = self._beats[sel]
        changed = np.zeros(beats.size, dtype=bool)
        for s in SIDES:
            w, began = leg_gesture_runs(self.score, s, beats, self._plan)
            pair = (self._twists[f"leg_{s}"], self._twists[f"lower_leg_{s}"])
            changed |= (w != self._legs.weights[s][sel]) | np.any(
                leg_twists(pair, beats, w, began) != self._legs.twists[s][sel], axis=1
            )
        return changed

    def _known_poses(
        self, old: Keyframes, groups: set[str], ready: np.ndarray, ready_rows: np.ndarray
    ):
        """A solver of keyframes for refinement: at the beats `ready` `(r,)` (sorted)
        the poses `ready_rows` are solved already; elsewhere it takes what the
        edit did not move from the old keyframes at the same beats (a split made
        again where it was before) and solves only the moved groups there; it
        solves every group at beats it has never seen."""
        rig, directions, twists = self.rig, self._directions, self._twists
        joints = sorted(j for g in groups for j in group_joints(rig, g))

        def solve(beats: np.ndarray) -> np.ndarray:
            out = np.empty((beats.size, *old.rotations.shape[1:]))
            at, done = _find_sorted(ready, beats)
            out[done] = ready_rows[at[done]]
            idx, known = _find_sorted(old.beats, beats)
            known &= ~done
            fresh = ~(done | known)
            if np.any(fresh):
                # some beats are new: one solve of every group for all that are not ready
                rest = ~done
                out[rest] = solve_gesture_poses(rig, directions, twists, beats[rest])
            elif np.any(known):
                out[known] = old.rotations[idx[known]]
                if joints:
                    moved = solve_gesture_poses(rig, directions, twists, beats[known], groups)
                    out[np.ix_(np.flatnonzero(known), joints)] = moved[:, joints]
            return out

        return solve

    def _frames_between_keys(self, lo: float, hi: float) -> tuple[int, int]:
        """Frames whose slerp uses a keyframe inside [lo, hi] (old keys or new)."""
        if lo > hi:
            return self._beats.size, -1  # none (an empty range that min/max can widen)
        # from the earlier of the keys before lo (old or new: a frame slerps
        # between the keys around it in either), to the later of those after
        # hi; where a set has none before lo (after hi), its first (last) key is
        # held to the start (end)
        a, b = math.inf, -math.inf
        for keys in (self._keys.beats, self._old_key_beats):  # both sorted
            i = int(np.searchsorted(keys, lo - 1e-9, side="left"))
            j = int(np.searchsorted(keys, hi + 1e-9, side="right"))
            a = min(a, float(keys[i - 1]) if i > 0 else -math.inf)
            b = max(b, float(keys[j]) if j < keys.size else math.inf)
        return self._frame_range(a, b)

    def _frame_range(self, a: float, b: float) -> tuple[int, int]:
        first = int(np.searchsorted(self._beats, a - 1e-9, side="left"))
        last = int(np.searchsorted(self._beats, b + 1e-9, side="right")) - 1
        return max(first - 1, 0), min(last + 1, self._beats.size - 1)


def _find_sorted(table: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where each of `values` is in the sorted array `table` (an index, valid
    where found), and whether it is there."""
    if table.size == 0:
        return np.zeros(values.shape, dtype=int), np.zeros(values.shape, dtype=bool)
    idx = np.clip(np.searchsorted(table, values), 0, table.size - 1)
    return idx, table[idx] == values


def _in_sorted(table: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Whether each of `values` is in the sorted array `table` (as np.isin)."""
    return _find_sorted(table, values)[1]


def _swap_sorted(table: np.ndarray, old: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The sorted array `table` (with repeats) with the sorted values `old`
    (each in it, as often as `old` holds it) taken out and the sorted values
    `new` put in: what sorting the changed concatenation gives, without sorting
    it."""
    rank = np.arange(old.size) - np.searchsorted(old, old, side="left")  # among repeats
    at = np.searchsorted(table, old, side="left") + rank
    if at.size and (
        np.any(at >= table.size) or np.any(table[np.minimum(at, table.size - 1)] != old)
    ):
        raise ValueError("the values to take out are not all in the table")
    kept = np.delete(table, at)
    return np.insert(kept, np.searchsorted(kept, new), new)


def _changed_window(old: list, new: list) -> tuple[float, float]:
    """The beats [lo, hi] over which two segment lists give different states
    (lo > hi: none). A part holds its last state until its next segment, so the
    window runs to the start of the first segment both lists share again after
    the change, or to the end."""
    n = min(len(old), len(new))
    i = 0
    while i < n and _same_segment(old[i], new[i]):
        i += 1
    if i == len(old) == len(new):
        return math.inf, -math.inf
    j = 0
    while j < n - i and _same_segment(old[-1 - j], new[-1 - j]):
        j += 1
    return _window(old, new, i, j)


def _window(old: list, new: list, i: int, j: int) -> tuple[float, float]:
    """The beats of the segments that differ, the first `i` and last `j` being
    the same in both lists."""
    changed_old, changed_new = old[i : len(old) - j], new[i : len(new) - j]
    changed = changed_old + changed_new
    hi = new[len(new) - j][0] if j > 0 else math.inf
    if changed_old and changed_new and _same_end(changed_old[-1], changed_new[-1]):
        # both end in the same state at the same beat: the hold after is unchanged
        hi = changed_new[-1][1]
    return min(s[0] for s in changed), hi


def _track_rows(track: DirectionTrack | TwistTrack) -> np.ndarray:
    """`_segment_rows` of a track, from the arrays it keeps for evaluation."""
    if isinstance(track, TwistTrack):
        return track.array()
    t0, t1, va, vb = track.arrays()
    return np.column_stack([t0, t1, va, vb])


def _changed_window_rows(
    old: list, new: list, old_rows: np.ndarray, new_rows: np.ndarray
) -> tuple[float, float]:
    """`_changed_window`, comparing the segments as rows (`_track_rows`) all at
    once rather than one pair at a time."""
    n = min(len(old), len(new))
    if n:
        x, y = old_rows[:n], new_rows[:n]
        same = np.all((x == y) | (np.isnan(x) & np.isnan(y)), axis=1)
        i = int(np.argmin(same)) if not same.all() else n
    else:
        i = 0
    if i == len(old) == len(new):
        return math.inf, -math.inf
    if n - i > 0:
        x, y = old_rows[len(old) - (n - i) :], new_rows[len(new) - (n - i) :]
        same = np.all((x == y) | (np.isnan(x) & np.isnan(y)), axis=1)[::-1]
        j = int(np.argmin(same)) if not same.all() else n - i
    else:
        j = 0
    return _window(old, new, i, j)


def _same_end(a: tuple, b: tuple) -> bool:
    if a[1] != b[1]:
        return False
    x, y = a[3], b[3]
    if x is None or y is None:
        return x is y
    if isinstance(x, float):
        return x == y
    return bool(x[0] == y[0] and x[1] == y[1] and x[2] == y[2])


def _same_segment(a: tuple, b: tuple) -> bool:
    """Segments are rebuilt by the same arithmetic: equal means bitwise equal."""
    if a[0] != b[0] or a[1] != b[1]:
        return False
    for x, y in zip(a[2:], b[2:], strict=True):
        if x is None or y is None:
            if x is not y:
                return False
        elif isinstance(x, float):
            if x != y:
                return False
        elif x[0] != y[0] or x[1] != y[1] or x[2] != y[2]:
            return False
    return True


def _track_parts(changes: list[ScoreChange]) -> set[str]:
    """The parts whose changes can change gesture tracks: a support's changes
    can (a leg gesture ends where that leg's next support starts) unless the
    support keeps its start (a new code or duration)."""
    out = set()
    for c in changes:
        a, b = c.removed, c.added
        same_start = a is not None and b is not None and a.part == b.part and a.start == b.start
        for p in c.parts:
            if not (p.startswith("support_") and same_start):
                out.add(p)
    return out


def _blends_over(
    track: DirectionTrack, a: float, b: float, lo: float, hi: float
) -> tuple[float, float]:
    """[lo, hi] widened to the blends of `track` (segments from or to
    following its limb) that reach into [a, b]."""
    if not track.segments:
        return lo, hi
    t0, t1, va, vb = track.arrays()
    blend = np.isnan(va[:, 0]) != np.isnan(vb[:, 0])
    over = blend & (t0 <= b + 1e-9) & (t1 >= a - 1e-9)
    if np.any(over):
        lo, hi = min(lo, float(t0[over].min())), max(hi, float(t1[over].max()))
    return lo, hi


def _touched_tracks(changes: list[ScoreChange]) -> set[str]:
    """The gesture tracks the changes can change: those of the parts changed
    (`_track_parts`) and of the parts depending on them (`dependent_parts`).
    A change that keeps a movement's part, timing and kind (a direction or a
    turn) changes its own part's track alone: the parts below depend on its
    timing and kind only (its symbol brings them back to following,
    tracks.build_track)."""
    out: set[str] = set()
    for c in changes:
        for p in _track_parts([c]):
            out |= dependent_parts(p) & {p} if _same_timing_and_kind(c) else dependent_parts(p)
    return out


def _same_timing_and_kind(change: ScoreChange) -> bool:
    a, b = change.removed, change.added
    return (
        a is not None
        and b is not None
        and (a.part, a.start, a.duration) == (b.part, b.start, b.duration)
        and is_turn(a.code) == is_turn(b.code)
    )


def _open_leg_gesture(score: Score, change: ScoreChange) -> float:
    """For a support change, the start of the leg gesture of that side still
    lifting the leg when the changed support starts (else +inf)."""
    out = math.inf
    for m in (change.removed, change.added):
        if m is None or not m.part.startswith("support_"):
            continue
        side = m.part.rsplit("_", 1)[1]
        latest = -math.inf  # the last gesture before this support, whose weight lasted until it
        for name in (f"leg_{side}", f"lower_leg_{side}"):
            # a column's movements do not overlap and are sorted by start: only
            # the last two starting by the support's start can be lifting then
            column = score.for_part(name)
            i = bisect.bisect_right(column, m.start, key=_start)
            for g in column[max(i - 2, 0) : i]:
                if g.end >= m.start - 1e-9:
                    out = min(out, g.start)
            j = bisect.bisect_left(column, m.start, key=_start)
            if j:
                latest = max(latest, column[j - 1].start)
        if latest > -math.inf:
            out = min(out, latest)
    return out


def _leg_gesture_reach(score: Score, change: ScoreChange) -> float:
    """For a support change with a leg gesture open before it
    (`_open_leg_gesture`), the latest beat whose leg weight it can change:
    where the changed support, or the next support of that leg after it, has
    brought the leg down (solve.leg_gesture_runs); else −inf."""
    if _open_leg_gesture(score, change) == math.inf:
        return -math.inf
    out = -math.inf
    for m in (change.removed, change.added):
        if m is None or not m.part.startswith("support_"):
            continue
        column = score.for_part(m.part)
        i = bisect.bisect_right(column, m.start + 1e-9, key=_start)
        if i == len(column):
            return math.inf  # no support after it: the gesture holds to the end
        for x in (m, column[i]):
            out = max(out, x.start + 0.4 * x.duration)
    return out


def _start(m) -> float:
    return m.start


def _lift_reach(score: Score, plan: FootstepPlan, side: str) -> float:
    """The longest a leg on `side` takes, from its gesture's start, to lift
    into it (once the other foot's swings then and soon after have come down:
    solve._free_of_weight, at most two of them and LIFT_BEATS, then LIFT_BEATS
    to lift) or to come down from one (solve.leg_gesture_weight), beats."""
    supports = score.for_part(f"support_{side}")
    seg = foot_arrays(plan, "right" if side == "left" else "left")
    swings = (seg["t1"] - seg["t0"])[seg["kind"] == SWING_KIND]
    lift = 2 * LIFT_BEATS + 2 * float(swings.max(initial=0.0))
    return max([lift, *(0.4 * m.duration for m in supports)])


def _codes_only(changes: list[ScoreChange]) -> bool:
    """True if every change is a new code of a movement that keeps its part,
    start and duration."""
    return all(
        c.removed is not None
        and c.added is not None
        and (c.removed.part, c.removed.start, c.removed.duration)
        == (c.added.part, c.added.start, c.added.duration)
        for c in changes
    )


def _swings_lifting_off(plan: FootstepPlan, a: float, b: float) -> float:
    """The latest end of a swing (either foot) lifting off in [a, b]; −inf if none."""
    out = -math.inf
    for side in SIDES:
        seg = foot_arrays(plan, side)
        swing = (seg["kind"] == SWING_KIND) & (seg["t0"] >= a - 1e-9) & (seg["t0"] <= b + 1e-9)
        if np.any(swing):
            out = max(out, float(seg["t1"][swing].max()))
    return out


def _gesture_starts_within(score: Score, a: float, b: float) -> bool:
    """True if a leg or lower-leg gesture of either leg starts in [a, b]."""
    for side in SIDES:
        for name in (f"leg_{side}", f"lower_leg_{side}"):
            column = score.for_part(name)
            i = bisect.bisect_left(column, a - 1e-9, key=_start)
            if i < len(column) and column[i].start <= b + 1e-9:
                return True
    return False


def _nothing() -> None:
    pass


def _plan_difference(
    old: FootstepPlan, new: FootstepPlan
) -> tuple[float, float, tuple[float, np.ndarray] | None]:
    """Where two plans differ: the beats [a, b] to pose again, and how
    everything after b moved: `(turn, shift)`, turned by `turn` radians about the
    vertical through the origin, then translated by `shift` `(3,)` (None if what
    follows is not the old plan moved so: then it all must be posed again)."""
    # compare the pelvis keys from the front
    (ot, op), (nt, np_) = pelvis_keys(old), pelvis_keys(new)
    n = min(ot.size, nt.size)
    same = (np.abs(ot[:n] - nt[:n]) < _SAME) & np.all(np.abs(op[:n] - np_[:n]) < _SAME, axis=1)
    first = int(np.argmin(same)) if not same.all() else n
    foot_first = min(_first_foot_difference(old, new, s) for s in new.feet)
    flights_same = old.flights == new.flights
    facing_same = old.facing_t == new.facing_t and old.facing_v == new.facing_v
    # the weight the feet bear (footsteps.bearing): its entries, and the steps
    # that ramp it off a foot (from the stepping foot's landing to the step's end)
    weight_same = old.weight == new.weight and old.free == new.free
    if first == n == ot.size == nt.size and foot_first == math.inf and flights_same:
        if facing_same and weight_same:
            return math.inf, -math.inf, (0.0, np.zeros(3))
    a = min(nt[max(first - 2, 0)] if nt.size else 0.0, foot_first)
    # a flight's arc, and the legs' give into its takeoff and landing
    changed = _flight_changes(old.flights, new.flights)
    changed_flights = flight_reach(old.flights, [f for f in changed if f in old.flights])
    changed_flights += flight_reach(new.flights, [f for f in changed if f in new.flights])
    if changed_flights:
        a = min([a, *(f[0] for f in changed_flights)])
    if not facing_same:
        # the facing is piecewise linear: from the key before the first that differs
        a = min(a, _first_facing_difference(old, new))
    changed_weight = [] if weight_same else _weight_changes(old, new)
    if changed_weight:
        a = min(a, *(t0 for t0, _ in changed_weight))
    # from the back: the longest tail that is the old one moved, turned about the
    # vertical by the change of the final facing (a changed turn) and translated
    # (all keys compared at once: the same as walking back key by key until one
    # is not)
    turn = new.facing_v[-1] - old.facing_v[-1] if new.facing_v and old.facing_v else 0.0
    turn = 0.0 if abs(turn) < _SAME else float(turn)
    m = min(ot.size, nt.size)
    late = np.abs(ot[ot.size - m :] - nt[nt.size - m :])[::-1] > _SAME
    moved = (np_[nt.size - m :] - _turned(op[ot.size - m :], turn))[::-1]
    shift = None if m == 0 or late[0] else moved[0].copy()
    if shift is None:
        k = 0
    else:
        off = late | np.any(np.abs(moved - shift) > 1e-9, axis=1)
        k = int(np.argmax(off)) if off.any() else m
    if shift is None or k < 3:
        return a, math.inf, None
    # PCHIP slopes reach two keys: pose again up to two keys into the tail
    b = nt[nt.size - k + 2] if nt.size - k + 2 < nt.size else math.inf
    b = max(b, _last_foot_difference(old, new, turn, shift))
    if changed_flights:
        b = max(b, *(f[1] for f in changed_flights))
    if changed_weight:
        b = max(b, *(t1 for _, t1 in changed_weight))
    if b == math.inf or not _same_facing_after(old, new, b, turn):
        return a, math.inf, None
    return a, b, (turn, shift)


def _turned(points: np.ndarray, turn: float) -> np.ndarray:
    """Points `(n, 3)` turned by `turn` radians about the vertical through the origin."""
    return points @ yaw_matrix(turn)[0].T if turn else points


def _same_facing_after(old: FootstepPlan, new: FootstepPlan, beat: float, turn: float) -> bool:
    """True if the new plan faces the old one's way turned by `turn` at every
    beat from `beat` on."""
    ot, ov = np.array(old.facing_t), np.array(old.facing_v)
    nt, nv = np.array(new.facing_t), np.array(new.facing_v)
    # the facing is piecewise linear: compare at every key of either, and at `beat`
    probe = np.union1d(ot[ot >= beat], nt[nt >= beat])
    probe = np.append(probe, beat)
    off = np.interp(probe, nt, nv) - np.interp(probe, ot, ov) - turn
    return bool(np.all(np.abs(off) < _SAME))


def _first_facing_difference(old: FootstepPlan, new: FootstepPlan) -> float:
    """The beat from which two plans' facings (piecewise linear between their
    keys) may differ: the key before the first that differs (−inf if that is
    the first)."""
    n = min(len(old.facing_t), len(new.facing_t))
    k = next(
        (
            i
            for i in range(n)
            if old.facing_t[i] != new.facing_t[i] or old.facing_v[i] != new.facing_v[i]
        ),
        n,
    )
    if k == 0:
        return -math.inf
    return float(new.facing_t[k - 1])


def _weight_changes(old: FootstepPlan, new: FootstepPlan) -> list[tuple[float, float]]:
    """The beats `(from, to)` over which the weight entries or weight-taking
    steps of two plans make the feet bear differently (footsteps.bearing reads
    the entries in time order, each in force until the next, and ramps the
    weight off a foot over the step ending at an entry): from the longest step
    before the first entry that differs to the next entry after the last that
    does (in either plan); each step in one plan and not the other over its
    length."""
    longest = max((b - a for a, b in old.free + new.free), default=0.0)
    wa, wb = in_time_order(old.weight, 0), in_time_order(new.weight, 0)
    out = list(set(old.free) ^ set(new.free))
    if wa != wb:
        n = min(len(wa), len(wb))
        i = next((k for k in range(n) if wa[k] != wb[k]), n)
        j = next((k for k in range(n - i) if wa[-1 - k] != wb[-1 - k]), n - i)
        starts = [w[i][0] for w in (wa, wb) if i < len(w)]
        ends = [w[len(w) - j][0] if j else math.inf for w in (wa, wb)]
        out.append((min(starts) - longest, max(ends)))
    return out


def _flight_changes(old: list, new: list) -> list:
    return [f for f in old if f not in new] + [f for f in new if f not in old]


_ROWS: dict[int, tuple] = {}  # id of a plan's foot arrays → (those arrays, their rows)


def _foot_rows(plan: FootstepPlan, side: str) -> tuple[np.ndarray, np.ndarray]:
    """A foot's segments as rows: what must match exactly, and where they are
    (made once per plan: each plan is compared as the new one, then the old)."""
    seg = foot_arrays(plan, side)
    hit = _ROWS.get(id(seg))
    if hit is not None and hit[0] is seg:
        return hit[1]
    # and when the foot next lifts: a heel strike rolls down over the segments
    # after its landing, quicker where the next lift comes soon (sample_plan)
    lifts = np.where(np.isfinite(seg["lifts"]), seg["lifts"], 1e9)
    exact = np.column_stack(
        [seg["kind"], seg["t0"], seg["t1"], seg["yaw0"], seg["yaw1"]]
        + [seg["releve0"], seg["releve1"], seg["lift"], seg["bow"], lifts]
    )
    where = np.hstack([seg["p0"], seg["p1"]])
    if len(_ROWS) >= 8:
        _ROWS.clear()
    _ROWS[id(seg)] = (seg, (exact, where))  # holding the arrays keeps their id unique
    return exact, where


def _same_rows(old, new, shift: np.ndarray, turn: float = 0.0) -> np.ndarray:
    """Row by row, whether two equally long lists of segments agree (the new
    ones the old turned by `turn` about the vertical, then moved by `shift`)."""
    (oe, ow), (ne, nw) = old, new
    if turn:
        oe = oe.copy()
        oe[:, 3:5] += turn  # the feet's headings
        oe[:, 8:11] = _turned(oe[:, 8:11], turn)  # the swings' bows
        ow = np.hstack([_turned(ow[:, :3], turn), _turned(ow[:, 3:], turn)])
    same = np.all(np.abs(oe - ne) < _SAME, axis=1)
    return same & np.all(np.abs(nw - ow - np.tile(shift, 2)) < 1e-9, axis=1)


def _first_foot_difference(old: FootstepPlan, new: FootstepPlan, side: str) -> float:
    o, n = _foot_rows(old, side), _foot_rows(new, side)
    k = min(len(o[0]), len(n[0]))
    same = _same_rows((o[0][:k], o[1][:k]), (n[0][:k], n[1][:k]), np.zeros(3))
    if not same.all():
        i = int(np.argmin(same))
        return float(min(o[0][i, 1], n[0][i, 1]))
    if len(o[0]) != len(n[0]):
        rest = np.concatenate([o[0][k:, 1], n[0][k:, 1]])
        return float(rest.min())
    return math.inf


def _last_foot_difference(
    old: FootstepPlan, new: FootstepPlan, turn: float, shift: np.ndarray
) -> float:
    """The end of the last foot segment that is not the old one turned by `turn`
    and moved by `shift`."""
    out = -math.inf
    for side in new.feet:
        o, n = _foot_rows(old, side), _foot_rows(new, side)
        k = min(len(o[0]), len(n[0]))
        tail = _same_rows(
            (o[0][len(o[0]) - k :], o[1][len(o[1]) - k :]),
            (n[0][len(n[0]) - k :], n[1][len(n[1]) - k :]),
            shift,
            turn,
        )
        # how many segments from the end agree
        agree = int(np.argmin(tail[::-1])) if not tail.all() else k
        if agree == 0:
            return math.inf
        if agree < len(n[0]):
            out = max(out, float(n[0][len(n[0]) - 1 - agree, 2]))
    return out
