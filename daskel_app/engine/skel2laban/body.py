"""What Skel2Laban reads off a motion, frame by frame: part lines, facing, twists, feet.

Everything is vectorised over frames: `(frames, 3)` arrays in world metres
(y up) unless said otherwise. Works on a rotation `Motion` (BVH, Laban2Skel's
output: parts mapped by `map_parts`, twists from the joint rotations) and on a
`PositionMotion` (Kinect v2 CSV: parts mapped by the Kinect joint names; joint
positions carry no twist, so none is read).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial.transform import Rotation

from daskel_app.errors import FormatError
from daskel_app.notation.parts import PART_NAMES, part
from daskel_app.skeleton.motion import Motion, PositionMotion

SIDES = ("left", "right")
LIMBS = {
    # part: (the part above it in its limb, the flex direction of its hinge at rest)
    "lower_arm_left": "upper_arm_left",
    "lower_arm_right": "upper_arm_right",
    "lower_leg_left": "leg_left",
    "lower_leg_right": "leg_right",
}
GESTURE_LINES = tuple(name for name in PART_NAMES if not part(name).is_support)
HINGE_BEND = np.radians(20.0)  # a limb bent less has no hinge plane to read (noise)

# Kinect v2 joints behind each part's line (base, end); DESIGN.md's parts.
KINECT_LINES = {
    "leg_left": ("HipLeft", "KneeLeft"),
    "leg_right": ("HipRight", "KneeRight"),
    "lower_leg_left": ("KneeLeft", "AnkleLeft"),
    "lower_leg_right": ("KneeRight", "AnkleRight"),
    "body": ("SpineBase", "SpineShoulder"),
    "upper_arm_left": ("ShoulderLeft", "ElbowLeft"),
    "upper_arm_right": ("ShoulderRight", "ElbowRight"),
    "lower_arm_left": ("ElbowLeft", "WristLeft"),
    "lower_arm_right": ("ElbowRight", "WristRight"),
    "hand_left": ("WristLeft", "HandTipLeft"),
    "hand_right": ("WristRight", "HandTipRight"),
    "head": ("Neck", "Head"),
}
KINECT_FEET = {"left": ("AnkleLeft", "FootLeft"), "right": ("AnkleRight", "FootRight")}
KINECT_PELVIS = "SpineBase"


@dataclass
class Foot:
    """One foot over the frames: ankle and toe positions `(frames, 3)`, world metres,
    and the hip joint above it."""

    ankle: np.ndarray
    toe: np.ndarray
    hip: np.ndarray
    knee: np.ndarray


@dataclass
class BodySignals:
    """The per-frame signals Skel2Laban notates from.

    lines: part → `(frames, 3)` world vector from the part's base to its end
    (metres, not normalised). facing: `(frames,)` radians about +y, unwrapped
    (0 faces +z; a clockwise turn, toward the right, makes it smaller).
    twists: part → `(frames,)` radians about the part's own line, clockwise
    seen from its free end, unwrapped (absent for position-only captures).
    pelvis: `(frames, 3)`. feet: side → Foot. joints: `(frames, joints, 3)`
    every joint (for the energy of the motion). fps: frames per second.
    """

    fps: float
    lines: dict[str, np.ndarray]
    facing: np.ndarray
    pelvis: np.ndarray
    feet: dict[str, Foot]
    joints: np.ndarray
    twists: dict[str, np.ndarray] = field(default_factory=dict)
    hinge_twists: dict[str, np.ndarray] = field(default_factory=dict)
    rest_heights: dict[str, tuple[float, float]] | None = None
    torso: np.ndarray | None = None  # (frames, 3, 3) rows: left, up, forward (see torso_axes)

    @property
    def frame_count(self) -> int:
        return self.facing.shape[0]

    def smoothed(self, sigma: float) -> BodySignals:
        """These signals smoothed in time by a Gaussian of `sigma` frames (a copy):
        what the beats and the foot contacts are read from, since a capture's
        noise shakes the feet by centimetres a frame and their speed with them."""
        if sigma <= 0:
            return self

        def g(x: np.ndarray) -> np.ndarray:
            return gaussian_filter1d(x, sigma, axis=0, mode="nearest")

        feet = {
            s: Foot(*(g(x) for x in (f.ankle, f.toe, f.hip, f.knee))) for s, f in self.feet.items()
        }
        return replace(
            self,
            lines={n: g(v) for n, v in self.lines.items()},
            facing=g(self.facing),
            pelvis=g(self.pelvis),
            feet=feet,
            joints=g(self.joints),
            twists={n: g(v) for n, v in self.twists.items()},
            hinge_twists={n: g(v) for n, v in self.hinge_twists.items()},
            torso=None if self.torso is None else g(self.torso),
        )


def _facing_from_hips(left_hip: np.ndarray, right_hip: np.ndarray) -> np.ndarray:
    """Heading `(frames,)` radians about +y from the hip line (left − right is +x at 0)."""
    left = left_hip - right_hip
    # forward = left × up = (−left_z, 0, left_x); heading = atan2(forward_x, forward_z)
    heading = np.arctan2(-left[:, 2], left[:, 0])
    return np.unwrap(heading)


def read_signals(motion: Motion | PositionMotion) -> BodySignals:
    """The signals of a motion (FormatError when its skeleton is not a body)."""
    if isinstance(motion, PositionMotion):
        return _position_signals(motion)
    return _rotation_signals(motion)


def _position_signals(motion: PositionMotion) -> BodySignals:
    names = list(motion.joint_names)
    pos = motion.positions
    missing = [
        n
        for n in {j for pair in KINECT_LINES.values() for j in pair}
        | {j for pair in KINECT_FEET.values() for j in pair}
        if n not in names
    ]
    if missing:
        raise FormatError(
            "joint positions without the Kinect v2 joints " + ", ".join(sorted(missing))
        )

    def at(name: str) -> np.ndarray:
        return pos[:, names.index(name)]

    lines = {p: at(b) - at(a) for p, (a, b) in KINECT_LINES.items()}
    feet = {
        s: Foot(at(a), at(t), at(KINECT_LINES[f"leg_{s}"][0]), at(KINECT_LINES[f"leg_{s}"][1]))
        for s, (a, t) in KINECT_FEET.items()
    }
    facing = _facing_from_hips(feet["left"].hip, feet["right"].hip)
    torso = torso_axes(at("ShoulderLeft"), at("ShoulderRight"), at("SpineMid"))
    return BodySignals(motion.fps, lines, facing, at(KINECT_PELVIS), feet, pos, torso=torso)


def torso_axes(left: np.ndarray, right: np.ndarray, spine: np.ndarray) -> np.ndarray:
    """The Microsoft Labanotation Suite's torso frame `(frames, 3, 3)`, rows the
    unit axes left, up, forward: the plane of both shoulders and the mid spine
    (forward its normal, left along the shoulders, up across them in the plane)."""
    along = left - right
    forward = np.cross(spine - right, along)
    up = np.cross(forward, along)
    axes = np.stack([along, up, forward], axis=1)
    return axes / np.linalg.norm(axes, axis=2, keepdims=True)


def _twist_of(top: Rotation, below: Rotation, axis: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Twist `(frames,)` radians of a part about its own line, + clockwise seen from
    its free end: how far a marker across the part (at rest: forward, or up for a
    part that lies along forward) is turned about the line from where the shortest
    swing from the rest line would carry it. `axis`: the rest line `(3,)`;
    `line`: the line now `(frames, 3)`, both in the frame of the part's parent.
    NaN where the line is within 30° of the opposite of its rest line, where that
    swing is undefined."""
    marker = np.array([0.0, 0.0, 1.0])
    if abs(float(marker @ axis)) > 0.9:
        marker = np.array([0.0, 1.0, 0.0])
    marker = marker - (marker @ axis) * axis
    marker /= np.linalg.norm(marker)
    d = line / np.linalg.norm(line, axis=1, keepdims=True)
    cross = np.cross(np.broadcast_to(axis, d.shape), d)
    sin = np.linalg.norm(cross, axis=1)
    cos = d @ axis
    ax = np.divide(cross, sin[:, None], out=np.zeros_like(cross), where=sin[:, None] > 1e-9)
    expected = Rotation.from_rotvec(ax * np.arctan2(sin, cos)[:, None]).apply(marker)
    actual = below.apply(top.apply(marker), inverse=True)  # (below⁻¹ top) marker
    actual = actual - np.sum(actual * d, axis=1, keepdims=True) * d
    turn = np.arctan2(
        np.sum(d * np.cross(expected, actual), axis=1), np.sum(expected * actual, axis=1)
    )
    return np.where(cos < -np.cos(np.radians(30.0)), np.nan, -turn)


def _rotation_signals(motion: Motion) -> BodySignals:
    from daskel_app.skeleton.dancer import map_parts

    skeleton = motion.skeleton
    parts = map_parts(skeleton)
    positions, world = motion.world_transforms()
    rest = skeleton.rest_positions()
    lines = {}
    for name in GESTURE_LINES:
        pj = parts[name]
        base, end = pj.endpoints(skeleton, positions, world)
        lines[name] = end - base
    feet = {}
    for s in SIDES:
        sup = parts[f"support_{s}"]
        ankle = positions[:, sup.ankle]
        if sup.toe is not None:
            kids = skeleton.children(sup.toe)
            toe = positions[:, kids[0]] if kids else positions[:, sup.toe]
        else:
            toe = ankle
        feet[s] = Foot(ankle, toe, positions[:, sup.base], positions[:, parts[f"leg_{s}"].end])
    facing = _facing_from_hips(feet["left"].hip, feet["right"].hip)
    rest_facing = _facing_from_hips(
        rest[None, parts["support_left"].base], rest[None, parts["support_right"].base]
    )[0]
    facing = facing - rest_facing
    twists = {}
    hinge = {}
    n = motion.frame_count
    for name in GESTURE_LINES:
        pj = parts[name]
        first, last = pj.joints[0], pj.joints[-1]
        parent = int(skeleton.parents[first])
        rest_base, rest_end = pj.endpoints(skeleton, rest, None)
        axis = rest_end - rest_base
        axis = axis / np.linalg.norm(axis)
        top = Rotation.from_quat(world[:, last])
        below = Rotation.from_quat(world[:, parent]) if parent >= 0 else Rotation.identity(n)
        line = below.apply(lines[name], inverse=True)
        twists[name] = _twist_of(top, below, axis, line)
        if name in LIMBS.values():
            hinge[name] = _hinge_offset(name, axis, below, top, lines, n)
    for name in twists:
        twists[name] = _unwrap_held(twists[name])
    ankles = [rest[parts[f"support_{s}"].ankle, 1] for s in SIDES]
    floor = min(float(rest[:, 1].min()), *(float(a) for a in ankles))
    heights = {}
    for s in SIDES:
        sup = parts[f"support_{s}"]
        kids = skeleton.children(sup.toe) if sup.toe is not None else []
        ball = kids[0] if kids else (sup.toe if sup.toe is not None else sup.ankle)
        heights[s] = (float(rest[sup.ankle, 1] - floor), float(rest[ball, 1] - floor))
    return BodySignals(
        motion.fps, lines, facing, positions[:, 0], feet, positions, twists, hinge, heights
    )


def _unwrap_held(angles: np.ndarray) -> np.ndarray:
    """Unwrapped angles `(frames,)`, NaN gaps held at the last known value."""
    known = ~np.isnan(angles)
    if not known.any():
        return np.zeros_like(angles)
    idx = np.where(known, np.arange(angles.size), 0)
    np.maximum.accumulate(idx, out=idx)
    first = int(np.argmax(known))
    idx[:first] = first
    return np.unwrap(angles[idx])


def _hinge_offset(
    name: str, axis: np.ndarray, below: Rotation, top: Rotation, lines: dict, n: int
) -> np.ndarray:
    """The turn `(frames,)` radians about an upper segment's line that its bent
    lower segment's plane asks for: where the elbow or knee bends, the upper arm or
    thigh turns so its hinge lies across the bend. Skel2Laban takes it out of the
    upper segment's twist, since the lower segment's direction already says it.
    Zero where the limb is nearly straight (under 20°)."""
    lower_name = next(k for k, v in LIMBS.items() if v == name)
    upper = lines[name] / np.linalg.norm(lines[name], axis=1, keepdims=True)
    lower = lines[lower_name] / np.linalg.norm(lines[lower_name], axis=1, keepdims=True)
    flex = np.array([0.0, 0.0, 1.0 if "arm" in name else -1.0])
    hinge_rest = np.cross(axis, flex)
    if np.linalg.norm(hinge_rest) < 1e-6:
        hinge_rest = np.array([1.0, 0.0, 0.0])
    hinge_rest /= np.linalg.norm(hinge_rest)
    rest_upper = below.apply(np.tile(axis, (n, 1)))
    rest_hinge = below.apply(np.tile(hinge_rest, (n, 1)))
    cross = np.cross(rest_upper, upper)
    sin = np.linalg.norm(cross, axis=1)
    cos = np.sum(rest_upper * upper, axis=1)
    ax = np.divide(cross, sin[:, None], out=np.zeros_like(cross), where=sin[:, None] > 1e-9)
    natural = Rotation.from_rotvec(ax * np.arctan2(sin, cos)[:, None]).apply(rest_hinge)
    plane = np.cross(upper, lower)
    size = np.linalg.norm(plane, axis=1)
    bend = np.arctan2(size, np.sum(upper * lower, axis=1))
    plane = np.divide(plane, size[:, None], out=np.zeros_like(plane), where=size[:, None] > 1e-9)
    phi = np.arctan2(
        np.sum(upper * np.cross(natural, plane), axis=1), np.sum(natural * plane, axis=1)
    )
    return np.where(bend > HINGE_BEND, phi, 0.0)
