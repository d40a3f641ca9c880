"""Vector geometry shared by the solvers: swings, twists and yaw, over arrays.

Every function takes stacks of vectors `(n, 3)` and returns scipy Rotations,
rotation matrices `(n, 3, 3)` or arrays of the same length; nothing here loops
over frames.

The solvers chain many rotations over short stacks (a few keyframes, the
frames of one edit). A scipy Rotation call costs some 10 µs whatever the stack
size, so they build each rotation once with scipy (`rotvec_matrix`,
`swing_matrix`, `axis_angle_matrix`, `yaw_matrix`: scipy's own matrices), chain
and apply them as matrix products (`apply`, `@`, `.swapaxes(-1, -2)` for the
inverse), and turn the result back into quaternions with scipy
(`matrix_quat`). Plain vector helpers (`cross`, `normalize`, `dot`) do the
same sums as numpy's, without its per-call overhead.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

UP = np.array([0.0, 1.0, 0.0])
FORWARD = np.array([0.0, 0.0, 1.0])
LEFT = np.array([1.0, 0.0, 0.0])


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products along the last axis (broadcasting)."""
    return np.add.reduce(a * b, axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of 3-vectors along the last axis (broadcasting); the same
    sums as `np.cross`, for the short stacks the solvers use."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def norm(v: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """Euclidean lengths along the last axis (as `np.linalg.norm(v, axis=-1)`)."""
    return np.sqrt(np.add.reduce(v * v, axis=-1, keepdims=keepdims))


def normalize(v: np.ndarray) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero."""
    v = np.asarray(v, dtype=float)
    n = norm(v, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 1e-12)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in radians between vectors along the last axis (robust near 0 and π)."""
    return np.arctan2(norm(cross(a, b)), dot(a, b))


def swing_rotvec(a: np.ndarray, b: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
    """Rotation vectors `(n, 3)` of the shortest turn taking unit vectors `a` onto `b`.

    Where `a` and `b` are (nearly) opposite, the turn is half a turn about
    `cross(a, hint)` (by default `hint` is forward, or up where `a` is along
    forward). Kept as vectors so that a fraction of a half turn keeps its way
    round (a Rotation would forget which of the two it was).
    """
    a = np.atleast_2d(a)
    b = np.atleast_2d(b)
    a, b = np.broadcast_arrays(a, b)
    axis = cross(a, b)
    sin = norm(axis)
    cos = dot(a, b)
    angle = np.arctan2(sin, cos)
    axis = normalize(axis)
    degenerate = sin < 1e-6  # (nearly) opposite or equal: the axis would be noise
    if np.any(degenerate):
        h = np.broadcast_to(FORWARD if hint is None else hint, a.shape).copy()
        along = np.abs(dot(a, normalize(h))) > 0.99
        h[along] = UP
        fallback = normalize(cross(a, h))
        axis = np.where(degenerate[:, None], fallback, axis)
        angle = np.where(degenerate, np.where(cos < 0, np.pi, 0.0), angle)
    return axis * angle[:, None]


def rotvec_matrix(rotvec: np.ndarray) -> np.ndarray:
    """Rotation matrices `(..., 3, 3)` of rotation vectors `(..., 3)` (scipy's)."""
    rotvec = np.asarray(rotvec, dtype=float)
    flat = rotvec.reshape(-1, 3)
    if flat.shape[0] == 0:
        return np.zeros((*rotvec.shape[:-1], 3, 3))
    return Rotation.from_rotvec(flat).as_matrix().reshape(*rotvec.shape[:-1], 3, 3)


def matrix_quat(m: np.ndarray) -> np.ndarray:
    """Quaternions `(..., 4)` (x, y, z, w) of rotation matrices `(..., 3, 3)` (scipy's)."""
    flat = m.reshape(-1, 3, 3)
    if flat.shape[0] == 0:
        return np.zeros((*m.shape[:-2], 4))
    q = Rotation.from_matrix(flat, assume_valid=True).as_quat()
    return q.reshape(*m.shape[:-2], 4)


def quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices `(..., 3, 3)` of quaternions `(..., 4)` (scipy's)."""
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 4)
    if flat.shape[0] == 0:
        return np.zeros((*q.shape[:-1], 3, 3))
    return Rotation.from_quat(flat).as_matrix().reshape(*q.shape[:-1], 3, 3)


def apply(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors `v` `(n, 3)` or `(3,)` by matrices `m` `(n, 3, 3)`: `(n, 3)`."""
    return (m @ np.asarray(v, dtype=float)[..., None])[..., 0]


def transpose(m: np.ndarray) -> np.ndarray:
    """The inverse rotations of matrices `(..., 3, 3)`."""
    return m.swapaxes(-1, -2)


def swing_matrix(a: np.ndarray, b: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
    """The shortest rotations taking unit vectors `a` onto `b`, `(n, 3)` each, as
    matrices `(n, 3, 3)` (see swing_rotvec for opposite vectors)."""
    return rotvec_matrix(swing_rotvec(a, b, hint))


def _axis_angle_rotvec(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    axis = np.atleast_2d(axis)
    angle = np.broadcast_to(np.asarray(angle, dtype=float), (axis.shape[0],))
    return normalize(axis) * angle[:, None]


def axis_angle_matrix(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices `(n, 3, 3)` about `axis` `(n, 3)` by `angle` `(n,)` radians."""
    return rotvec_matrix(_axis_angle_rotvec(axis, angle))


def yaw(angle: np.ndarray) -> Rotation:
    """Rotations about +y by `angle` radians `(n,)` (positive turns forward toward the left)."""
    angle = np.atleast_1d(np.asarray(angle, dtype=float))
    return Rotation.from_rotvec(np.outer(angle, UP))


def yaw_matrix(angle: np.ndarray) -> np.ndarray:
    """`yaw` as rotation matrices `(n, 3, 3)`."""
    angle = np.atleast_1d(np.asarray(angle, dtype=float))
    return rotvec_matrix(np.outer(angle, UP))


def signed_angle(a: np.ndarray, b: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Signed angle in radians from `a` to `b` about `axis` (all `(n, 3)`)."""
    return np.arctan2(dot(axis, cross(a, b)), dot(a, b))


def slerp_vectors(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Great-circle interpolation between unit vectors `a` and `b` at fractions `t`."""
    t = np.asarray(t, dtype=float).reshape(-1, 1)
    return apply(rotvec_matrix(swing_rotvec(a, b) * t), np.atleast_2d(a))


def compose(*rotations: Rotation) -> Rotation:
    """The product `r1 * r2 * …` of rotation stacks of equal length (or length 1).

    Same result as scipy's `*`, through rotation matrices: scipy 1.17 composes
    large stacks several times slower than it multiplies their matrices."""
    if len(rotations) == 1:
        return rotations[0]
    m = rotations[0].as_matrix()
    for r in rotations[1:]:
        m = np.einsum("...ij,...jk->...ik", m, r.as_matrix())
    return Rotation.from_matrix(m, assume_valid=True)
