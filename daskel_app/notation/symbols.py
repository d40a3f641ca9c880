"""DASKEL's number notation: the 27 direction codes and the 16 turn codes.

Direction code = 9·level + direction, with direction index 1 place, 2 forward,
3 right-forward, 4 right, 5 right-backward, 6 backward, 7 left-backward,
8 left, 9 left-forward, and level index 0 high, 1 middle, 2 low.
Turn codes: 31–38 clockwise by k·45° (k = code − 30), 41–48 counter-clockwise
by k·45° (k = code − 40). Clockwise is seen from above: toward the dancer's right.

Vectors are in the body-facing frame: +z forward, +x the dancer's left, +y up
(metres-free unit vectors). Up and down are global; the horizontal part turns
with the dancer's facing.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np


class Direction(IntEnum):
    PLACE = 1
    FORWARD = 2
    RIGHT_FORWARD = 3
    RIGHT = 4
    RIGHT_BACKWARD = 5
    BACKWARD = 6
    LEFT_BACKWARD = 7
    LEFT = 8
    LEFT_FORWARD = 9

    @property
    def label(self) -> str:
        return self.name.lower().replace("_", "-")


class Level(IntEnum):
    HIGH = 0
    MIDDLE = 1
    LOW = 2

    @property
    def label(self) -> str:
        return self.name.lower()


DIRECTION_CODES = tuple(range(1, 28))
CLOCKWISE_TURN_CODES = tuple(range(31, 39))
COUNTER_CLOCKWISE_TURN_CODES = tuple(range(41, 49))
TURN_CODES = CLOCKWISE_TURN_CODES + COUNTER_CLOCKWISE_TURN_CODES
ALL_CODES = DIRECTION_CODES + TURN_CODES
PLACE_MIDDLE = 10

_SQRT_HALF = math.sqrt(0.5)

# Horizontal unit vector of each direction index in the body-facing frame
# (+z forward, +x left); place has none.
_HORIZONTAL = {
    Direction.PLACE: (0.0, 0.0, 0.0),
    Direction.FORWARD: (0.0, 0.0, 1.0),
    Direction.RIGHT_FORWARD: (-_SQRT_HALF, 0.0, _SQRT_HALF),
    Direction.RIGHT: (-1.0, 0.0, 0.0),
    Direction.RIGHT_BACKWARD: (-_SQRT_HALF, 0.0, -_SQRT_HALF),
    Direction.BACKWARD: (0.0, 0.0, -1.0),
    Direction.LEFT_BACKWARD: (_SQRT_HALF, 0.0, -_SQRT_HALF),
    Direction.LEFT: (1.0, 0.0, 0.0),
    Direction.LEFT_FORWARD: (_SQRT_HALF, 0.0, _SQRT_HALF),
}

_TURN_FRACTIONS = {1: "1/8", 2: "1/4", 3: "3/8", 4: "1/2", 5: "5/8", 6: "3/4", 7: "7/8", 8: "whole"}


_DIRECTION_SET = frozenset(DIRECTION_CODES)
_TURN_SET = frozenset(TURN_CODES)


def is_direction(code: int) -> bool:
    return code in _DIRECTION_SET


def is_turn(code: int) -> bool:
    return code in _TURN_SET


def is_valid_code(code: object) -> bool:
    return isinstance(code, int) and not isinstance(code, bool) and code in ALL_CODES


def direction_code(direction: Direction | int, level: Level | int) -> int:
    """The code of a direction and level: 9·level + direction."""
    d, lv = Direction(direction), Level(level)
    return 9 * int(lv) + int(d)


def split_direction(code: int) -> tuple[Direction, Level]:
    """The direction and level of a direction code (ValueError for a turn)."""
    if not is_direction(code):
        raise ValueError(f"{code} is not a direction code (1–27)")
    return Direction((code - 1) % 9 + 1), Level((code - 1) // 9)


def turn_steps(code: int) -> int:
    """Signed eighths of a turn: +k clockwise (toward the right), −k counter-clockwise."""
    if code in CLOCKWISE_TURN_CODES:
        return code - 30
    if code in COUNTER_CLOCKWISE_TURN_CODES:
        return -(code - 40)
    raise ValueError(f"{code} is not a turn code (31–38, 41–48)")


def turn_code(steps: int) -> int:
    """The turn code for signed eighths (+ clockwise), 1 ≤ |steps| ≤ 8."""
    if not 1 <= abs(steps) <= 8:
        raise ValueError("a turn is 1 to 8 eighths")
    return 30 + steps if steps > 0 else 40 - steps


def turn_degrees(code: int) -> float:
    """Signed turn in degrees about the vertical: positive is clockwise seen from above."""
    return 45.0 * turn_steps(code)


def direction_vector(code: int) -> np.ndarray | None:
    """Unit vector `(3,)` of a direction code in the body-facing frame.

    Middle is horizontal, high 45° up, low 45° down; place high is straight up,
    place low straight down. Place middle has no direction of its own: None
    (each part gives it its neutral position).
    """
    d, lv = split_direction(code)
    if d is Direction.PLACE:
        return {Level.HIGH: np.array([0.0, 1.0, 0.0]), Level.LOW: np.array([0.0, -1.0, 0.0])}.get(
            lv
        )
    h = np.array(_HORIZONTAL[d])
    if lv is Level.MIDDLE:
        return h
    up = _SQRT_HALF if lv is Level.HIGH else -_SQRT_HALF
    return np.array([h[0] * _SQRT_HALF, up, h[2] * _SQRT_HALF])


def code_name(code: int) -> str:
    """A human name: 'right-forward high', 'place middle', '1/4 turn clockwise'."""
    if is_direction(code):
        d, lv = split_direction(code)
        return f"{d.label} {lv.label}"
    if is_turn(code):
        steps = turn_steps(code)
        sense = "clockwise" if steps > 0 else "counter-clockwise"
        return f"{_TURN_FRACTIONS[abs(steps)]} turn {sense}"
    raise ValueError(f"{code} is not a DASKEL code")


CODE_RANGES_TEXT = "1–27 directions, 31–38 and 41–48 turns"
