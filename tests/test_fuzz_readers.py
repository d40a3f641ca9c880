"""Every reader, on random input and on random mutations of real files, gives a
parsed object or our own FormatError naming the file: never another
exception, and never a hang (hypothesis deadline).

Readers: daskel_json.loads, number_sheet.loads, suite_json.loads,
bvh.parse_bvh, kinect.parse_kinect_csv (and, on bytes, the file readers that
decode first). The coverage-guided version is tools/fuzz_readers.py.
"""

from __future__ import annotations

import json
import os
from datetime import timedelta
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from daskel_app.errors import FormatError
from daskel_app.notation.ew import lsystem as ew_lsystem
from daskel_app.notation.ew import text as ew_text
from daskel_app.notation.formats import daskel_json, number_sheet, suite_json
from daskel_app.skeleton import bvh, kinect

ROOT = Path(__file__).parents[1]
DATA = Path("/work/shared/data")
NAME = "fuzzed.input"


def _seeds(pattern_root: Path, pattern: str, first_lines: int | None = None) -> list[str]:
    texts = []
    for p in sorted(pattern_root.glob(pattern))[:12]:
        text = p.read_text(encoding="utf-8-sig", errors="replace")
        if first_lines is not None:
            text = "".join(text.splitlines(keepends=True)[:first_lines])
        texts.append(text)
    return texts


def _number_sheet_seeds() -> list[str]:
    from daskel_app.notation.formats import load_score

    return [number_sheet.dumps(load_score(p)) for p in sorted((ROOT / "scores").glob("*.json"))[:4]]


def _lsystem_seeds() -> list[str]:
    """L-system poses: the ends of the bundled scores (Labanotation ⇄ L-system)."""
    from daskel_app.engine.laban_lsystem import pose_to_lsystem, score_pose
    from daskel_app.notation.formats import load_score

    scores = [load_score(p) for p in sorted((ROOT / "scores").glob("*.daskel.json"))[:4]]
    return [
        ew_lsystem.format_lsystem(pose_to_lsystem(score_pose(s, s.length_beats))) for s in scores
    ]


READERS = {
    "daskel_json": (lambda t: daskel_json.loads(t, path=NAME), "score"),
    "ew": (lambda t: ew_text.parse_ew_score(t, path=NAME), "score"),
    "lsystem": (lambda t: ew_lsystem.parse_lsystem(t, path=NAME), "pose"),
    "number_sheet": (lambda t: number_sheet.loads(t, path=NAME), "score"),
    "suite_json": (lambda t: suite_json.loads(t, path=NAME), "score"),
    "bvh": (lambda t: bvh.parse_bvh(t, path=NAME), "motion"),
    "kinect": (lambda t: kinect.parse_kinect_csv(t, path=NAME), "motion"),
}

SEEDS = {
    "daskel_json": _seeds(ROOT / "scores", "*.daskel.json"),
    "ew": _seeds(ROOT / "scores", "*.ew"),
    "lsystem": _lsystem_seeds(),
    "number_sheet": _number_sheet_seeds(),
    "suite_json": _seeds(DATA / "labanotation-suite" / "library", "*.json"),
    "bvh": [
        t for t in _seeds(DATA / "bvh", "*.bvh") if len(t) < 40_000
    ],  # the 170 KB capture makes each example slow; its header is in the others
    "kinect": _seeds(DATA / "labanotation-suite" / "kinect", "*.csv", first_lines=20),
}

#: DASKEL_FUZZ_EXAMPLES=5000 runs a longer, random (not derandomized) search.
EXAMPLES = int(os.environ.get("DASKEL_FUZZ_EXAMPLES", "0")) or None
FUZZ = settings(
    max_examples=EXAMPLES or 150,
    deadline=timedelta(seconds=2),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=EXAMPLES is None,
)


def check_reader(name: str, text: str) -> None:
    read, _ = READERS[name]
    try:
        result = read(text)
    except FormatError as e:
        assert e.path == NAME, f"FormatError without the path: {e!r}"
        return
    assert result is not None


@st.composite
def mutated(draw, seeds: list[str]) -> str:
    """A real file with a few random edits: cut, insert, repeat, replace, truncate."""
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, 6))):
        n = len(text)
        i = draw(st.integers(0, n))
        j = draw(st.integers(i, min(n, i + 40)))
        op = draw(st.sampled_from(["cut", "insert", "repeat", "replace", "truncate", "digit"]))
        if op == "cut":
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + draw(st.text(max_size=12)) + text[i:]
        elif op == "repeat":
            text = text[:j] + text[i:j] * draw(st.integers(1, 20)) + text[j:]
        elif op == "replace":
            junk = draw(
                st.sampled_from(
                    [
                        "-",
                        "1e309",
                        "nan",
                        "-0",
                        "999999999999",
                        "{",
                        "]",
                        '"',
                        ",",
                        "\n",
                        "\x00",
                        "\r",
                        "\ufeff",
                        "inf",
                        "1.5",
                        "0",
                        "[[[[[[[[",
                        '"x":',
                        "null",
                        "true",
                    ]
                )
            )
            text = text[:i] + junk + text[j:]
        elif op == "truncate":
            text = text[:i]
        else:
            text = (
                text[:i]
                + "".join(draw(st.sampled_from("0123456789.-e")) for _ in range(j - i))
                + text[j:]
            )
    return text


@pytest.mark.parametrize("name", list(READERS))
@FUZZ
@given(data=st.data())
def test_a_reader_on_random_text_parses_or_says_format_error(name, data):
    text = data.draw(
        st.text(max_size=400)
        | st.binary(max_size=400).map(lambda b: b.decode("utf-8", errors="surrogateescape"))
    )
    check_reader(name, text)


@pytest.mark.parametrize("name", list(READERS))
@FUZZ
@given(data=st.data())
def test_a_reader_on_a_mutated_real_file_parses_or_says_format_error(name, data):
    assert SEEDS[name], f"no seed files for {name}"
    check_reader(name, data.draw(mutated(SEEDS[name])))


FILE_READERS = {
    "daskel.json": daskel_json.load,
    "ew": ew_text.read_ew_score,
    "lsys": ew_lsystem.read_lsystem,
    "csv": number_sheet.load,
    "json": suite_json.load,
    "bvh": bvh.read_bvh,
    "kinect.csv": kinect.read_kinect_csv,
}


@pytest.mark.parametrize("suffix", list(FILE_READERS))
@settings(FUZZ, max_examples=(EXAMPLES or 600) // 10, suppress_health_check=list(HealthCheck))
@given(raw=st.binary(max_size=300))
def test_a_file_reader_on_random_bytes_parses_or_says_format_error(suffix, raw, tmp_path):
    path = tmp_path / f"input.{suffix}"
    path.write_bytes(raw)
    try:
        FILE_READERS[suffix](path)
    except FormatError as e:
        assert e.path == str(path), f"FormatError without the path: {e!r}"


# --- regressions: inputs the fuzzers found --------------------------------------------


@pytest.mark.parametrize("value", [["Forward", {}], [[], "Normal"], [{"a": 1}, ["x"]]])
def test_a_suite_direction_or_level_that_is_not_text_is_a_format_error(value):
    # tools/fuzz_readers.py (atheris): `lv not in LEVEL_NAMES` raised TypeError
    # (unhashable dict) before the type was checked.
    text = (DATA / "labanotation-suite" / "library" / "away.json").read_text()
    data = json.loads(text)
    data["away"]["Position0"]["head"] = value
    with pytest.raises(FormatError, match="must be a name") as e:
        suite_json.loads(json.dumps(data), path=NAME)
    assert e.value.path == NAME
