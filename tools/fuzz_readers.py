"""Coverage-guided fuzzing of DASKEL's readers (atheris), with a hypothesis fallback.

    .venv/bin/python tools/fuzz_readers.py --seconds 60            # every reader
    .venv/bin/python tools/fuzz_readers.py --seconds 60 bvh kinect  # some
    .venv/bin/python tools/fuzz_readers.py --engine hypothesis ...  # without atheris

Each reader runs in its own child process for `--seconds` (atheris runs one
fuzz target per process), seeded with the real files the tests use. An
outcome other than a parsed object or a FormatError naming the file is a
crash: the input is written to `--crashes` (default out/fuzz-crashes/) and
counted. Prints, per reader: inputs tried, crashes found.

atheris: `pip install -e .[fuzz]` (Linux, CPython 3.11 wheels exist).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = Path("/work/shared/data")
NAME = "fuzzed.input"
READERS = ["daskel_json", "number_sheet", "suite_json", "ew", "lsystem", "bvh", "kinect"]
MAX_LEN = 8192


def reader(name: str):
    """The reader `name` as a function of text."""
    from daskel_app.notation.ew import lsystem, text
    from daskel_app.notation.formats import daskel_json, number_sheet, suite_json
    from daskel_app.skeleton import bvh, kinect

    return {
        "daskel_json": lambda t: daskel_json.loads(t, path=NAME),
        "ew": lambda t: text.parse_ew_score(t, path=NAME),
        "lsystem": lambda t: lsystem.parse_lsystem(t, path=NAME),
        "number_sheet": lambda t: number_sheet.loads(t, path=NAME),
        "suite_json": lambda t: suite_json.loads(t, path=NAME),
        "bvh": lambda t: bvh.parse_bvh(t, path=NAME),
        "kinect": lambda t: kinect.parse_kinect_csv(t, path=NAME),
    }[name]


def seeds(name: str) -> list[bytes]:
    """Real files for `name` (the corpus atheris starts from)."""

    def files(folder: Path, pattern: str) -> list[Path]:
        return sorted(folder.glob(pattern))[:12]

    if name == "daskel_json":
        return [p.read_bytes() for p in files(ROOT / "scores", "*.daskel.json")]
    if name == "number_sheet":
        from daskel_app.notation.formats import load_score, number_sheet

        return [
            number_sheet.dumps(load_score(p)).encode()
            for p in files(ROOT / "scores", "*.daskel.json")[:4]
        ]
    if name == "ew":
        return [p.read_bytes() for p in files(ROOT / "scores", "*.ew")]
    if name == "lsystem":
        from daskel_app.engine.laban_lsystem import pose_to_lsystem, score_pose
        from daskel_app.notation.ew.lsystem import format_lsystem
        from daskel_app.notation.formats import load_score

        scores = [load_score(p) for p in files(ROOT / "scores", "*.daskel.json")[:4]]
        return [
            format_lsystem(pose_to_lsystem(score_pose(s, s.length_beats))).encode() for s in scores
        ]
    if name == "suite_json":
        return [p.read_bytes() for p in files(DATA / "labanotation-suite" / "library", "*.json")]
    if name == "bvh":
        return [p.read_bytes() for p in files(DATA / "bvh", "*.bvh") if p.stat().st_size < 40_000]
    lines = [
        p.read_bytes().splitlines(keepends=True)[:20]
        for p in files(DATA / "labanotation-suite" / "kinect", "*.csv")
    ]
    return [b"".join(x) for x in lines]


class Target:
    """One reader as a fuzz target: counts inputs, records crashes."""

    def __init__(self, name: str, crashes: Path) -> None:
        from daskel_app.errors import FormatError

        self.name, self.read, self.crashes = name, reader(name), crashes
        self.format_error = FormatError
        self.tried = 0
        self.found: dict[str, str] = {}  # kind of crash → file

    def __call__(self, data: bytes) -> None:
        self.tried += 1
        text = data.decode("utf-8", errors="surrogateescape")
        try:
            self.read(text)
        except self.format_error as e:
            if e.path == NAME:
                return
            self.record(data, f"FormatError without the path: {e}")
        except Exception as e:  # noqa: BLE001 - any other exception is the finding
            import traceback

            where = traceback.extract_tb(e.__traceback__)[-1]
            self.record(data, f"{type(e).__name__} at {Path(where.filename).name}:{where.lineno}")

    def record(self, data: bytes, kind: str) -> None:
        if kind in self.found:
            return
        self.crashes.mkdir(parents=True, exist_ok=True)
        out = self.crashes / f"{self.name}-{hashlib.sha1(data).hexdigest()[:12]}.input"
        out.write_bytes(data)
        self.found[kind] = str(out)


def run_atheris(name: str, seconds: float, crashes: Path) -> dict:
    import atheris

    # What the readers use from outside DASKEL is imported first, uninstrumented
    # (instrumenting numpy and scipy would take minutes): coverage is DASKEL's.
    import numpy  # noqa: F401
    import scipy.spatial.transform  # noqa: F401

    import daskel_app.errors  # noqa: F401
    import daskel_app.notation.parts  # noqa: F401
    import daskel_app.notation.symbols  # noqa: F401

    with atheris.instrument_imports(include=["daskel_app"]):
        import daskel_app.notation.formats.daskel_json  # noqa: F401
        import daskel_app.notation.formats.number_sheet  # noqa: F401
        import daskel_app.notation.formats.suite_json  # noqa: F401
        import daskel_app.notation.score  # noqa: F401
        import daskel_app.skeleton.bvh  # noqa: F401
        import daskel_app.skeleton.kinect  # noqa: F401
        import daskel_app.skeleton.motion  # noqa: F401
    target = Target(name, crashes)
    corpus = crashes.parent / f"fuzz-corpus-{name}"
    corpus.mkdir(parents=True, exist_ok=True)
    for i, s in enumerate(seeds(name)):
        (corpus / f"seed-{i}").write_bytes(s)
    deadline = time.monotonic() + seconds

    def one(data: bytes) -> None:
        if time.monotonic() > deadline:
            report(target, "atheris")
            os._exit(0)
        target(data)

    atheris.Setup(
        [sys.argv[0], f"-max_len={MAX_LEN}", "-timeout=5", "-rss_limit_mb=2048", str(corpus)],
        one,
    )
    atheris.Fuzz()  # never returns: `one` exits at the deadline
    return {}


def run_hypothesis(name: str, seconds: float, crashes: Path) -> None:
    import random

    target = Target(name, crashes)
    rng = random.Random()
    corpus = seeds(name)
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        target(mutate(rng, rng.choice(corpus) if corpus and rng.random() < 0.9 else b""))
    report(target, "random mutation")


def mutate(rng, data: bytes) -> bytes:
    """A few random cuts, insertions, repeats and byte changes of `data`."""
    b = bytearray(data)
    for _ in range(rng.randint(1, 6)):
        i = rng.randint(0, len(b))
        j = min(len(b), i + rng.randint(0, 40))
        op = rng.randrange(5)
        if op == 0:
            del b[i:j]
        elif op == 1:
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 12)))
        elif op == 2:
            b[j:j] = b[i:j] * rng.randint(1, 20)
        elif op == 3:
            b[i:j] = rng.choice(
                [
                    b"-",
                    b"1e309",
                    b"nan",
                    b"{",
                    b"]",
                    b'"',
                    b",",
                    b"\n",
                    b"\x00",
                    b"\r",
                    b"inf",
                    b"0",
                    b"[[[[",
                    b"null",
                    b"999999999999",
                ]
            )
        else:
            del b[i:]
    return bytes(b[:MAX_LEN])


def report(target: Target, engine: str) -> None:
    print(
        json.dumps(
            {
                "reader": target.name,
                "engine": engine,
                "inputs": target.tried,
                "crashes": len(target.found),
                "found": target.found,
            }
        ),
        flush=True,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("readers", nargs="*", help=f"some of {', '.join(READERS)} (all)")
    parser.add_argument("--seconds", type=float, default=60.0, help="per reader")
    parser.add_argument("--engine", choices=["auto", "atheris", "hypothesis"], default="auto")
    parser.add_argument("--crashes", type=Path, default=ROOT / "out" / "fuzz-crashes")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    unknown = set(args.readers) - set(READERS)
    if unknown:
        parser.error(f"unknown reader(s) {', '.join(sorted(unknown))}; known: {', '.join(READERS)}")
    engine = args.engine
    if engine == "auto":
        try:
            import atheris  # noqa: F401

            engine = "atheris"
        except ImportError:
            engine = "hypothesis"
    if args.child:
        (run_atheris if engine == "atheris" else run_hypothesis)(
            args.child, args.seconds, args.crashes
        )
        return 0
    total = 0
    for name in args.readers or READERS:
        cmd = [
            sys.executable,
            __file__,
            "--child",
            name,
            "--seconds",
            str(args.seconds),
            "--engine",
            engine,
            "--crashes",
            str(args.crashes),
        ]
        run = subprocess.run(
            cmd,
            capture_output=True,
            text=True,
            cwd=ROOT,
            env=dict(os.environ, PYTHONPATH=str(ROOT)),
            timeout=args.seconds + 120,
        )
        lines = [ln for ln in run.stdout.splitlines() if ln.startswith("{")]
        if not lines:
            print(
                f"{name}: the fuzzer stopped without a report (exit {run.returncode}):\n"
                + run.stderr[-2000:]
            )
            total += 1
            continue
        result = json.loads(lines[-1])
        total += result["crashes"]
        print(
            f"{name:13} {result['engine']}: {result['inputs']:>9,} inputs, "
            f"{result['crashes']} crashes"
            + "".join(f"\n    {k}: {v}" for k, v in result["found"].items())
        )
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main())
