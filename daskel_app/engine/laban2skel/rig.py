"""The dancer as Laban2Skel sees it: which joints each part moves, and their rest geometry.

All vectors are in the skeleton's rest frame (metres, y up, facing +z, +x the
dancer's left); rest rotations are identity, so a joint's local frame at rest
is the world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from daskel_app.engine.laban2skel.geometry import normalize
from daskel_app.skeleton.dancer import PartJoints, map_parts
from daskel_app.skeleton.motion import Skeleton

SIDES = ("left", "right")
STANCE_SPREAD = 0.035  # metres an ankle may sit outside its hip joint when standing
# The fraction of its length a standing leg reaches to: knees 11.5° from
# straight, never locked (the foot roll's REACH; at 0.997 a turn's edit re-poses
# more frames and Skel2Laban reads some head turns and steps an eighth late).
STANDING_REACH = 0.995
# How far the upper segment of a limb may turn about its own line from its rest
# twist (the rest pose swung onto the segment's direction), radians. Normal
# active ranges: the shoulder turns out 90° (AAOS) and in 70-90° (more with
# the arm at the side, where the hand reaches the belly); the hip turns out
# some 40-45° and in 30-40° with the thigh straight (Kouyoumdjian et al., Orthop
# Traumatol Surg Res 98 (2012) 17-23; AAOS: 45° and 45°), a dancer's turn-out
# more. Symmetric bounds: 90° for the arm, 50° for the thigh.
ARM_TWIST_LIMIT = math.radians(90.0)
THIGH_TWIST_LIMIT = math.radians(50.0)
# Whether a Rig's limbs carry those limits (Rig(limit_twists=...) overrides).
# With them a lower arm or lower leg whose symbol the hinge cannot reach moves
# its upper segment as little as it can (gestures.reach_within_twist), which
# Skel2Laban reads as a drag (skel2laban/articulated.twist_dragged; the unit
# round trip is 602/602 with them on or off). Off for now: the nearest place
# cannot follow the lower segment continuously everywhere (a shin lifted from
# hanging to place high through forward flips its thigh from front to back in
# a frame; a forearm swept behind a hanging arm switches from a front to a back
# place, and the slerp between them passes the elbow through the torso for a
# frame or two). README's Gestures bullet.
LIMIT_TWISTS = False
# the torso an arm moved by its twist limit keeps its elbow and wrist out of: a
# capsule round the spine's line (hips to neck), its radius this share of the
# shoulder joint's distance from that line (0.12 m on the default dancer)
TORSO_SHARE = 0.65


@dataclass(frozen=True)
class Limb:
    """A three-segment limb: root joint, middle (hinge) joint, end joint and its tip.

    Arm: LeftArm (shoulder) → LeftForeArm (elbow) → LeftHand (wrist) → hand tip.
    Leg: LeftUpLeg (hip) → LeftLeg (knee) → LeftFoot (ankle) → toe.
    """

    root: int
    middle: int
    end: int
    tip: np.ndarray  # rest position of the tip (hand end, or toe), world metres
    upper_rest: np.ndarray  # unit: root → middle at rest
    lower_rest: np.ndarray  # unit: middle → end at rest
    end_rest: np.ndarray  # unit: end → tip at rest
    upper_length: float
    lower_length: float
    hinge_rest: np.ndarray  # unit hinge axis of the middle joint at rest
    toe: int | None = None  # legs: the toe joint
    twist_limit: float | None = None  # radians the upper segment may twist from rest (None: any)
    # unit: the side a limb moved by its twist limit leans to (arm: out to its
    # side; leg: forward and a little out), rest frame; see reach_within_twist
    open_side: np.ndarray | None = None
    # arms: the ends of the torso's line from the root, rest frame, and the
    # radius round it that an arm moved by its twist limit keeps out of, metres
    torso_low: np.ndarray | None = None
    torso_high: np.ndarray | None = None
    torso_radius: float = 0.0


@dataclass(frozen=True)
class Chain:
    """Joints that share one part's rotation (spine, neck), base to top, and the line's tip."""

    joints: tuple[int, ...]
    base: int
    tip: np.ndarray  # rest position of the line's free end
    rest: np.ndarray  # unit: base → tip at rest


class Rig:
    """Joint indices and rest geometry of a skeleton mapped onto the parts."""

    def __init__(self, skeleton: Skeleton, limit_twists: bool | None = None):
        """limit_twists: give the limbs their twist limits (ARM_TWIST_LIMIT,
        THIGH_TWIST_LIMIT); None: as LIMIT_TWISTS says."""
        if limit_twists is None:
            limit_twists = LIMIT_TWISTS
        self.skeleton = skeleton
        self.parts = map_parts(skeleton)
        self.rest = skeleton.rest_positions()
        p = self.parts
        self.hips = int(np.flatnonzero(skeleton.parents < 0)[0])
        body = p["body"]
        self.spine = self._chain(body.joints, body.base, self._tip(body))
        head = p["head"]
        self.neck = self._chain(head.joints, head.base, self._tip(head))
        self.arms = {
            s: self._limb(
                (p[f"upper_arm_{s}"].base, p[f"lower_arm_{s}"].base, p[f"hand_{s}"].base),
                self._tip(p[f"hand_{s}"]),
                +1.0,
                twist_limit=ARM_TWIST_LIMIT if limit_twists else None,
                open_side=np.array([1.0 if s == "left" else -1.0, 0.0, 0.0]),
            )
            for s in SIDES
        }
        low, high = self.rest[self.hips], self.spine.tip
        for s, arm in self.arms.items():
            root = self.rest[arm.root]
            t = float(np.clip((root - low) @ (high - low) / ((high - low) @ (high - low)), 0, 1))
            away = float(np.linalg.norm(root - low - t * (high - low)))
            self.arms[s] = replace(
                arm,
                torso_low=low - root,
                torso_high=high - root,
                torso_radius=TORSO_SHARE * away,
            )
        self.legs = {}
        for s in SIDES:
            support = p[f"support_{s}"]
            leg = (p[f"leg_{s}"].base, p[f"lower_leg_{s}"].base, p[f"lower_leg_{s}"].end)
            if support.toe is not None:
                toe = support.toe
                children = skeleton.children(toe)
                tip = (
                    self.rest[children[0]]
                    if children
                    else self.rest[toe] + skeleton.end_sites.get(toe, np.zeros(3))
                )
            else:
                toe = None
                tip = self.rest[leg[2]] + skeleton.end_sites.get(leg[2], np.zeros(3))
            thigh_limit = THIGH_TWIST_LIMIT if limit_twists else None
            out = np.array([0.5 if s == "left" else -0.5, 0.0, 1.0])  # forward, a little out
            self.legs[s] = self._limb(leg, tip, -1.0, toe, thigh_limit, normalize(out))
        self.clavicles = {
            s: int(skeleton.parents[self.arms[s].root])
            if skeleton.parents[self.arms[s].root] not in (-1, self.spine.joints[-1])
            else None
            for s in SIDES
        }

    def _tip(self, part: PartJoints) -> np.ndarray:
        return part.endpoints(self.skeleton, self.rest)[1]

    def _chain(self, joints: tuple[int, ...], base: int, tip: np.ndarray) -> Chain:
        rest = normalize(tip - self.rest[base])
        return Chain(tuple(int(j) for j in joints), int(base), np.asarray(tip, float), rest)

    def _limb(
        self,
        joints: tuple[int, int, int],
        tip: np.ndarray,
        flex: float,
        toe: int | None = None,
        twist_limit: float | None = None,
        open_side: np.ndarray | None = None,
    ) -> Limb:
        root, middle, end = (int(j) for j in joints)
        p = self.rest
        upper = p[middle] - p[root]
        lower = p[end] - p[middle]
        # Elbows flex the forearm forward (+z); knees flex the shin backward (−z).
        flex_dir = np.array([0.0, 0.0, flex])
        hinge = np.cross(normalize(upper), flex_dir)
        if np.linalg.norm(hinge) < 1e-6:
            hinge = np.array([1.0, 0.0, 0.0])
        return Limb(
            root,
            middle,
            end,
            np.asarray(tip, float),
            normalize(upper),
            normalize(lower),
            normalize(np.asarray(tip, float) - p[end]),
            float(np.linalg.norm(upper)),
            float(np.linalg.norm(lower)),
            normalize(hinge),
            toe,
            twist_limit,
            open_side,
        )

    @cached_property
    def leg_length(self) -> float:
        """Hip to ankle, straight, metres (the mean of both legs)."""
        return float(np.mean([leg.upper_length + leg.lower_length for leg in self.legs.values()]))

    @cached_property
    def floor(self) -> float:
        """The rest pose's lowest point (y) of the joints and toe tips, metres."""
        tips = [leg.tip[1] for leg in self.legs.values()]
        return float(min(self.rest[:, 1].min(), *tips))

    @cached_property
    def ankle_height(self) -> float:
        """Height of the ankle above the floor at rest, metres."""
        return float(np.mean([self.rest[leg.end][1] for leg in self.legs.values()]) - self.floor)

    @cached_property
    def stance_lateral(self) -> dict[str, float]:
        """Sideways offset (x, metres) of each ankle from the pelvis when standing:
        under the hip joint, apart by at most STANCE_SPREAD more (a skeleton whose
        rest pose spreads its legs wide still stands with its feet under it)."""
        out = {}
        for s, leg in self.legs.items():
            hip = self.rest[leg.root][0] - self.rest[self.hips][0]
            ankle = self.rest[leg.end][0] - self.rest[self.hips][0]
            out[s] = hip + float(np.clip(ankle - hip, -STANCE_SPREAD, STANCE_SPREAD))
        return out

    @cached_property
    def standing_height(self) -> float:
        """Height of the pelvis above the floor standing on straight legs, metres
        (straight to STANDING_REACH of the leg's length, so knees are never locked)."""
        heights = []
        for s, leg in self.legs.items():
            drop = self.rest[self.hips][1] - self.rest[leg.root][1]
            hip = self.rest[leg.root][0] - self.rest[self.hips][0]
            dx = self.stance_lateral[s] - hip
            reach = STANDING_REACH * (leg.upper_length + leg.lower_length)
            heights.append(drop + math.sqrt(reach * reach - dx * dx) + self.ankle_height)
        return float(min(heights))

    @cached_property
    def hip_height(self) -> float:
        """Height of the root (pelvis) joint above the floor at rest, metres."""
        return float(self.rest[self.hips][1] - self.floor)
