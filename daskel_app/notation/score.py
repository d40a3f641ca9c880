"""The Score: the single source of truth the editor edits and the engine solves.

Times are in beats. A movement occupies [start, start + duration); the part
arrives at its target at the end (performing time). No symbol means the part
holds its last state; in the support columns a gap means no support (flight).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace

from daskel_app.errors import ScoreError
from daskel_app.notation.parts import PART_NAMES, is_part, part
from daskel_app.notation.symbols import CODE_RANGES_TEXT, code_name, is_valid_code

DEFAULT_TEMPO_BPM = 120.0
# Movements that share less than this many beats touch rather than overlap
# (1/3 + 1/3 + 1/3 in floating point is not exactly 1).
TIME_EPSILON = 1e-9
GRID = 192
DEFAULT_BEATS_PER_MEASURE = 4
# The bounds of a usable score: 20,000 beats is over five hours at 60 bpm, and
# the tempo range is `daskel notate --bpm`'s. Beyond them a time is a typo or a
# corrupt file (and its animation would not fit in memory).
MAX_BEATS = 20_000.0
MIN_TEMPO_BPM, MAX_TEMPO_BPM = 1.0, 1000.0


@dataclass(frozen=True)
class Movement:
    """One symbol on the staff: `part` moves to `code` during [start, start+duration) beats."""

    part: str
    code: int
    start: float
    duration: float

    @property
    def end(self) -> float:
        return self.start + self.duration

    @property
    def name(self) -> str:
        return f"{part(self.part).label}: {code_name(self.code)}"

    def overlaps(self, other: Movement) -> bool:
        """True if both are in one part and share more than TIME_EPSILON beats."""
        return (
            self.part == other.part
            and self.start < other.end - TIME_EPSILON
            and other.start < self.end - TIME_EPSILON
        )


@dataclass(frozen=True)
class ScoreChange:
    """What an edit did: the movement removed and the movement added (either may be None)."""

    removed: Movement | None
    added: Movement | None

    @property
    def parts(self) -> set[str]:
        return {m.part for m in (self.removed, self.added) if m is not None}

    @property
    def earliest_beat(self) -> float:
        return min(m.start for m in (self.removed, self.added) if m is not None)


def check_movement(m: Movement) -> None:
    """Raise ScoreError unless the movement is valid on its own (part, code, times)."""
    if not is_part(m.part):
        raise ScoreError(f"unknown part {m.part!r} (parts: {', '.join(PART_NAMES)})", field="part")
    if not is_valid_code(m.code):
        raise ScoreError(f"code {m.code!r} is not a DASKEL code ({CODE_RANGES_TEXT})", field="code")
    if not part(m.part).allows(m.code):
        raise ScoreError(f"code {m.code} is not allowed for {m.part}", field="code")
    if not _is_number(m.start) or not math.isfinite(m.start) or not 0 <= m.start < MAX_BEATS:
        raise ScoreError(
            f"start {_short(m.start)} must be a number of beats from 0 to {MAX_BEATS:,.0f}",
            field="start",
        )
    if not _is_number(m.duration) or not math.isfinite(m.duration) or m.duration <= 0:
        raise ScoreError(
            f"duration {_short(m.duration)} must be a finite number of beats > 0",
            field="duration",
        )
    if m.duration <= TIME_EPSILON:
        raise ScoreError(
            f"duration {_short(m.duration)} is shorter than a movement may last "
            f"(more than {TIME_EPSILON:g} beats)",
            field="duration",
        )
    if m.start + m.duration > MAX_BEATS:
        raise ScoreError(
            f"duration {_short(m.duration)} from beat {_short(m.start)} ends past beat "
            f"{MAX_BEATS:,.0f}, the most a score may last",
            field="duration",
        )


def _short(x: object) -> str:
    """A number as a message shows it: short (1e+308, not 309 digits), and a
    positive number too small to see (1e-300) as itself, not as 0.0."""
    if _is_number(x) and math.isfinite(x):
        return f"{x:.6g}"
    return repr(x)


class Score:
    """A dance: title, tempo, metre, an optional starting position and the movements.

    starting_position: part name → direction code held before beat 0 (the
    starting position written below the double bar); parts not named stand
    in their neutral position.
    """

    def __init__(
        self,
        title: str = "Untitled",
        tempo_bpm: float = DEFAULT_TEMPO_BPM,
        beats_per_measure: int = DEFAULT_BEATS_PER_MEASURE,
        movements: Iterable[Movement] = (),
        starting_position: dict[str, int] | None = None,
    ) -> None:
        self.title = title
        self.tempo_bpm = tempo_bpm
        self.beats_per_measure = beats_per_measure
        self.starting_position = dict(starting_position or {})
        self._by_part = {name: [] for name in PART_NAMES}
        self._listeners = []
        self.check_header()
        for name, code in self.starting_position.items():
            check_movement(Movement(name, code, 0.0, 1.0))
        for m in movements:
            self.add(m)

    # --- header ---------------------------------------------------------------------

    def check_header(self) -> None:
        """Raise ScoreError unless title, tempo and metre are usable."""
        if not isinstance(self.title, str):
            raise ScoreError("title must be text", field="title")
        t = self.tempo_bpm
        if not _is_number(t) or not math.isfinite(t) or not MIN_TEMPO_BPM <= t <= MAX_TEMPO_BPM:
            raise ScoreError(
                f"tempo {_short(t)} must be {MIN_TEMPO_BPM:g}–{MAX_TEMPO_BPM:g} bpm",
                field="tempo_bpm",
            )
        b = self.beats_per_measure
        if isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= 64:
            raise ScoreError(
                f"beats per measure {b!r} must be a whole number 1–64", field="beats_per_measure"
            )

    @property
    def seconds_per_beat(self) -> float:
        return 60.0 / self.tempo_bpm

    # --- queries --------------------------------------------------------------------

    @property
    def movements(self) -> list[Movement]:
        """Every movement, sorted by start, then part order, then code."""
        return sorted((m for ms in self._by_part.values() for m in ms), key=_sort_key)

    def __iter__(self) -> Iterator[Movement]:
        return iter(self.movements)

    def __len__(self) -> int:
        return sum(len(ms) for ms in self._by_part.values())

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Score):
            return NotImplemented
        return (
            self.title == other.title
            and self.tempo_bpm == other.tempo_bpm
            and self.beats_per_measure == other.beats_per_measure
            and self.starting_position == other.starting_position
            and self._by_part == other._by_part
        )

    def for_part(self, name: str) -> list[Movement]:
        """The movements of one part, sorted by start (a copy)."""
        return list(self._column(name))

    def in_range(
        self, start: float, end: float, parts: Iterable[str] | None = None
    ) -> list[Movement]:
        """Movements that overlap [start, end) beats, in the given parts (all if None)."""
        names = PART_NAMES if parts is None else tuple(parts)
        found = []
        for name in names:
            column = self._column(name)
            i = max(bisect.bisect_left(column, start, key=lambda m: m.start) - 1, 0)
            for m in column[i:]:
                if m.start >= end:
                    break
                if m.end > start:
                    found.append(m)
        return sorted(found, key=_sort_key)

    def at(self, name: str, beat: float) -> Movement | None:
        """The movement of part `name` that is under way at `beat`, if any."""
        column = self._column(name)
        i = bisect.bisect_right(column, beat, key=lambda m: m.start) - 1
        if i >= 0 and column[i].start <= beat < column[i].end:
            return column[i]
        return None

    def last_before(self, name: str, beat: float) -> Movement | None:
        """The last movement of part `name` that has ended by `beat`."""
        column = self._column(name)
        i = bisect.bisect_right(column, beat, key=lambda m: m.start) - 1
        while i >= 0 and column[i].end > beat:
            i -= 1
        return column[i] if i >= 0 else None

    @property
    def length_beats(self) -> float:
        """The beat at which the last movement ends (0 for an empty score)."""
        return max((ms[-1].end for ms in self._by_part.values() if ms), default=0.0)

    def copy(self) -> Score:
        return Score(
            self.title,
            self.tempo_bpm,
            self.beats_per_measure,
            self.movements,
            self.starting_position,
        )

    # --- validation -----------------------------------------------------------------

    def conflicts(self, m: Movement, ignore: Movement | None = None) -> list[Movement]:
        """Movements already in the score that `m` would overlap (ignoring `ignore`)."""
        if not is_part(m.part):
            return []
        return [o for o in self.in_range(m.start, m.end, [m.part]) if o != ignore and o.overlaps(m)]

    def check(self, m: Movement, ignore: Movement | None = None) -> None:
        """Raise ScoreError unless `m` could be added (with `ignore` taken out first)."""
        check_movement(m)
        clash = self.conflicts(m, ignore)
        if clash:
            o = clash[0]
            raise ScoreError(
                f"{m.part} at beat {m.start:g}–{m.end:g} overlaps {code_name(o.code)} "
                f"at beat {o.start:g}–{o.end:g}",
                field="start",
            )

    # --- edits (each returns what it did; an invalid edit changes nothing) -------------

    def add(self, m: Movement) -> Movement:
        """Add a movement; ScoreError if it is invalid or overlaps another."""
        m = _normalised(m)
        self.check(m)
        bisect.insort(self._by_part[m.part], m, key=lambda x: x.start)
        self._notify(ScoreChange(None, m))
        return m

    def remove(self, m: Movement) -> Movement:
        """Remove a movement; ScoreError if the score does not hold it."""
        m = _normalised(m)
        column = self._by_part.get(m.part)
        at = -1 if column is None else _index(column, m)
        if at < 0:
            raise ScoreError(f"the score holds no {m}")
        del column[at]
        self._notify(ScoreChange(m, None))
        return m

    def replace(self, old: Movement, new: Movement) -> Movement:
        """Put `new` in place of `old` in one step; ScoreError (and no change) if invalid."""
        new, old = _normalised(new), _normalised(old)
        column = self._by_part.get(old.part, [])
        if _index(column, old) < 0:
            raise ScoreError(f"the score holds no {old}")
        self.check(new, ignore=old)
        del column[_index(column, old)]
        bisect.insort(self._by_part[new.part], new, key=lambda x: x.start)
        self._notify(ScoreChange(old, new))
        return new

    def move(self, m: Movement, start: float, part_name: str | None = None) -> Movement:
        """Move a movement to a new start (and optionally another part)."""
        return self.replace(m, replace(m, start=start, part=part_name or m.part))

    def change_code(self, m: Movement, code: int) -> Movement:
        return self.replace(m, replace(m, code=code))

    def change_duration(self, m: Movement, duration: float) -> Movement:
        return self.replace(m, replace(m, duration=duration))

    def set_header(
        self,
        *,
        title: str | None = None,
        tempo_bpm: float | None = None,
        beats_per_measure: int | None = None,
    ) -> None:
        """Change title, tempo or metre; ScoreError (and no change) if invalid."""
        old = (self.title, self.tempo_bpm, self.beats_per_measure)
        if title is not None:
            self.title = title
        if tempo_bpm is not None:
            self.tempo_bpm = tempo_bpm
        if beats_per_measure is not None:
            self.beats_per_measure = beats_per_measure
        try:
            self.check_header()
        except ScoreError:
            self.title, self.tempo_bpm, self.beats_per_measure = old
            raise

    def assign(self, other: Score) -> None:
        """Make this score equal to `other`: header, starting position and movements.

        Listeners hear a ScoreChange for each movement that differs, and only
        those: in each part, the movements between the longest run both scores
        share at the start and the longest they share at the end that only one
        of them holds, paired in order (a changed symbol is one change, removed
        and added; an inserted or deleted one names only itself). They are told after the whole
        score has been assigned. As with `set_header`, a changed header or
        starting position is not told. `other` is a valid Score, so nothing
        is checked again: O(movements), and the movements (immutable) are
        shared, not copied; `Score().assign(s)` is a fast `s.copy()`."""
        if other is self:
            return
        self.title, self.tempo_bpm = other.title, other.tempo_bpm
        self.beats_per_measure = other.beats_per_measure
        self.starting_position = dict(other.starting_position)
        changes: list[ScoreChange] = []
        for name in PART_NAMES:
            mine, theirs = self._by_part[name], other._by_part[name]
            if mine == theirs:
                continue
            self._by_part[name] = list(theirs)
            if not self._listeners:
                continue
            n = min(len(mine), len(theirs))
            i = 0
            while i < n and mine[i] == theirs[i]:
                i += 1
            j = 0
            while j < n - i and mine[-1 - j] == theirs[-1 - j]:
                j += 1
            gone, new = mine[i : len(mine) - j], theirs[i : len(theirs) - j]
            both = set(gone) & set(new)
            if both:  # held by both, between changed ones: not a change
                gone = [m for m in gone if m not in both]
                new = [m for m in new if m not in both]
            for k in range(max(len(gone), len(new))):
                changes.append(
                    ScoreChange(
                        gone[k] if k < len(gone) else None, new[k] if k < len(new) else None
                    )
                )
        for change in changes:
            self._notify(change)

    # --- listeners ------------------------------------------------------------------

    def add_listener(self, listener: Callable[[ScoreChange], None]) -> None:
        """Call `listener(change)` after every edit of the movements."""
        self._listeners.append(listener)

    def remove_listener(self, listener: Callable[[ScoreChange], None]) -> None:
        """Stop calling `listener` (nothing happens if it was not listening)."""
        if listener in self._listeners:
            self._listeners.remove(listener)

    def _notify(self, change: ScoreChange) -> None:
        for listener in list(self._listeners):
            listener(change)

    def _column(self, name: str) -> list[Movement]:
        try:
            return self._by_part[name]
        except KeyError:
            raise ScoreError(f"unknown part {name!r}", field="part") from None


_PART_ORDER = {name: i for i, name in enumerate(PART_NAMES)}


def _index(column: list[Movement], m: Movement) -> int:
    """Where `m` is in a part's column (sorted by start), or -1: a search by
    its start, not a comparison with every movement."""
    i = bisect.bisect_left(column, m.start, key=_start)
    while i < len(column) and column[i].start == m.start:
        if column[i] == m:
            return i
        i += 1
    return -1


def _start(m: Movement) -> float:
    return m.start


def _sort_key(m: Movement) -> tuple[float, int, int]:
    return (m.start, _PART_ORDER.get(m.part, len(_PART_ORDER)), m.code)


def _normalised(m: Movement) -> Movement:
    """Canonical float times: 1 and 1.0 are one movement, and a time within
    TIME_EPSILON of a 1/192-beat grid point (which holds 1/64 notes and their
    triplets) is that grid point, so 5 × (1/3) equals 5/3."""
    start, duration = canonical_beat(m.start), canonical_beat(m.duration)
    if duration == 0 and _is_number(m.duration) and m.duration != 0:
        duration = m.duration  # too short to be a movement: check_movement says so, as given
    if start != m.start or duration != m.duration or type(m.start) is not float:
        m = replace(m, start=start, duration=duration)
    return m


def canonical_beat(t: float) -> float:
    """`t` as a float, snapped to the 1/192-beat grid when within TIME_EPSILON of it."""
    if not _is_number(t) or not math.isfinite(t) or abs(t) > 1e12:
        return t  # (check_movement refuses it)
    n = round(t * GRID)
    if abs(t * GRID - n) <= TIME_EPSILON * GRID:
        return n / GRID
    return float(t)


def _is_number(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)
