"""Kinect v2 joint-position captures (CSV), as written by the Microsoft Labanotation Suite.

Each row is one frame: a timestamp in Kinect ticks (100 ns), then for each of
the 25 Kinect v2 joints, in `JOINT_NAMES` order, x, y, z in metres (camera
frame) and a tracking state (0 not tracked, 1 inferred, 2 tracked): 101
values. The suite ends every row with a comma; that empty last field is allowed.

The result is a `PositionMotion` in DASKEL's frame (DESIGN.md): metres, y up,
the dancer faces +z, +x is the dancer's left, the floor is y = 0 and the first
frame's SpineBase is above the origin. docs/kinect.md says how and why.
"""

from __future__ import annotations

from collections.abc import Callable
from os import PathLike

import numpy as np

from daskel_app.errors import FormatError
from daskel_app.reading import read_text_at_most
from daskel_app.skeleton.motion import PositionMotion

JOINT_NAMES: tuple[str, ...] = (
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
)
"""The Kinect v2 JointType order (the column order of the file)."""

PARENT_NAMES: dict[str, str | None] = {
    "SpineBase": None,
    "SpineMid": "SpineBase",
    "SpineShoulder": "SpineMid",
    "Neck": "SpineShoulder",
    "Head": "Neck",
    "ShoulderLeft": "SpineShoulder",
    "ElbowLeft": "ShoulderLeft",
    "WristLeft": "ElbowLeft",
    "HandLeft": "WristLeft",
    "HandTipLeft": "HandLeft",
    "ThumbLeft": "WristLeft",
    "ShoulderRight": "SpineShoulder",
    "ElbowRight": "ShoulderRight",
    "WristRight": "ElbowRight",
    "HandRight": "WristRight",
    "HandTipRight": "HandRight",
    "ThumbRight": "WristRight",
    "HipLeft": "SpineBase",
    "KneeLeft": "HipLeft",
    "AnkleLeft": "KneeLeft",
    "FootLeft": "AnkleLeft",
    "HipRight": "SpineBase",
    "KneeRight": "HipRight",
    "AnkleRight": "KneeRight",
    "FootRight": "AnkleRight",
}
"""The Kinect v2 SDK's bone list as a tree (the thumb hangs from the wrist, as in
the SDK's BodyBasics sample). SpineShoulder (index 20) is the parent of joints
that come before it: the parents are a tree, not in topological order."""

PARENTS: np.ndarray = np.array(
    [-1 if PARENT_NAMES[n] is None else JOINT_NAMES.index(PARENT_NAMES[n]) for n in JOINT_NAMES],
    dtype=np.int64,
)

FLOOR_JOINTS = ("AnkleLeft", "FootLeft", "AnkleRight", "FootRight")
"""The lowest point of these over the whole capture is put on the floor, y = 0."""

TICKS_PER_SECOND = 10_000_000
COLUMNS = 1 + 4 * len(JOINT_NAMES)
DEFAULT_FPS = 30.0
"""The Kinect v2 body stream's rate, used for a capture of a single frame."""

NOT_TRACKED, INFERRED, TRACKED = 0, 1, 2
MAX_BYTES = 512 * 1024 * 1024
PROGRESS_LINES = 2000  # lines between two progress reports

# A Kinect v2 sees some 8 m; a coordinate beyond this is a corrupt file, not a
# dancer (and it would overflow the notation's arithmetic).
MAX_METRES = 1000.0


def read_kinect_csv(
    path: str | PathLike[str], *, progress: Callable[[int, int], None] | None = None
) -> PositionMotion:
    """Read a Kinect v2 CSV capture (FormatError naming the file and line).

    progress: called as `progress(done, total)` (lines of the file) about every
    2,000 lines and once at the end; whatever it raises stops the reading."""
    text = read_text_at_most(path, MAX_BYTES)
    return parse_kinect_csv(text, path, progress=progress)


def parse_kinect_csv(
    text: str,
    path: str | PathLike[str] | None = None,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> PositionMotion:
    """A capture from the CSV text; `path` only names it in errors.

    Returns joint positions `(frames, 25, 3)` in metres, DASKEL's frame; `times`
    `(frames,)` in seconds from the first frame; fps from the median interval.
    progress: as for `read_kinect_csv`.
    """
    stamps: list[int] = []
    rows: list[list[float]] = []
    states: list[list[int]] = []
    lines = text.splitlines()
    for number, line in enumerate(lines, start=1):
        if progress is not None and number % PROGRESS_LINES == 0:
            progress(number, len(lines))
        if not line.strip():
            continue
        stamp, xyz, state = _parse_row(line, number, path)
        if stamps and stamp <= stamps[-1]:
            raise FormatError(
                f"timestamp {stamp} does not come after the previous frame's {stamps[-1]}",
                path=path,
                line=number,
                field="timestamp",
            )
        stamps.append(stamp)
        rows.append(xyz)
        states.append(state)
    if not stamps:
        raise FormatError("no frames: the file is empty", path=path, line=1)

    ticks = np.array(stamps, dtype=np.int64)
    times = (ticks - ticks[0]) / TICKS_PER_SECOND
    positions = np.array(rows, dtype=np.float64).reshape(len(rows), len(JOINT_NAMES), 3)
    tracking = np.array(states, dtype=np.int64)
    _fill_untracked(positions, tracking, times, path)

    positions = positions * np.array([-1.0, 1.0, -1.0])  # camera → dancer: 180° about y
    floor = positions[:, [JOINT_NAMES.index(n) for n in FLOOR_JOINTS], 1].min()
    root = positions[0, JOINT_NAMES.index("SpineBase")]
    positions -= np.array([root[0], floor, root[2]])

    fps = DEFAULT_FPS if len(times) < 2 else 1.0 / float(np.median(np.diff(times)))
    if progress is not None:
        progress(len(lines), len(lines))
    return PositionMotion(list(JOINT_NAMES), PARENTS.copy(), positions, fps, times)


def _parse_row(
    line: str, number: int, path: str | PathLike[str] | None
) -> tuple[int, list[float], list[int]]:
    fields = line.split(",")
    if len(fields) == COLUMNS + 1 and not fields[-1].strip():
        fields.pop()  # the suite ends each row with a comma
    if len(fields) != COLUMNS:
        raise FormatError(
            f"{len(fields)} values; a Kinect v2 row has {COLUMNS} "
            f"(timestamp, then x, y, z, state for {len(JOINT_NAMES)} joints)",
            path=path,
            line=number,
        )
    try:
        stamp = int(fields[0])
    except ValueError:
        raise FormatError(
            f"{fields[0].strip()!r} is not a whole number of 100-ns ticks",
            path=path,
            line=number,
            field="timestamp",
        ) from None
    xyz: list[float] = []
    state: list[int] = []
    for j, name in enumerate(JOINT_NAMES):
        base = 1 + 4 * j
        for axis, text in zip("xyz", fields[base : base + 3], strict=True):
            xyz.append(_coordinate(text, number, f"{name}.{axis}", path))
        text = fields[base + 3].strip()
        if text not in ("0", "1", "2"):
            raise FormatError(
                f"tracking state {text!r} must be 0 (not tracked), 1 (inferred) or 2 (tracked)",
                path=path,
                line=number,
                field=f"{name}.state",
            )
        state.append(int(text))
    return stamp, xyz, state


def _coordinate(text: str, number: int, field: str, path: str | PathLike[str] | None) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FormatError(
            f"{text.strip()!r} is not a number of metres", path=path, line=number, field=field
        ) from None
    if not abs(value) <= MAX_METRES:  # (NaN and infinities fail it too)
        raise FormatError(
            f"{text.strip()[:40]!r} is not a position within {MAX_METRES:g} m of the sensor",
            path=path,
            line=number,
            field=field,
        )
    return value


def _fill_untracked(
    positions: np.ndarray, tracking: np.ndarray, times: np.ndarray, path: str | PathLike[str] | None
) -> None:
    """Replace, in place, every sample whose state is 0 by linear interpolation
    over time between the joint's nearest tracked or inferred samples (held
    constant before the first and after the last). `positions` `(frames, joints, 3)`."""
    for j, name in enumerate(JOINT_NAMES):
        seen = tracking[:, j] != NOT_TRACKED
        if seen.all():
            continue
        if not seen.any():
            raise FormatError(
                f"joint {name} is never tracked (state 0 in every frame)", path=path, field=name
            )
        missing = ~seen
        for c in range(3):
            positions[missing, j, c] = np.interp(times[missing], times[seen], positions[seen, j, c])
