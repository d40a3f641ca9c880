"""The `daskel` command (DESIGN.md, "Contracts").

`convert`, `export` and `notate` never import Qt or OpenGL. Bad input prints
one line naming the file and the line or field, and exits 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from daskel_app import __version__
from daskel_app.errors import DaskelError
from daskel_app.notation.score import MAX_BEATS, MAX_TEMPO_BPM, MIN_TEMPO_BPM

EXIT_OK = 0
EXIT_BAD_INPUT = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="daskel",
        description="DASKEL: Labanotation scores and skeleton animation, both ways.",
    )
    parser.add_argument("--version", action="version", version=f"daskel {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    convert = sub.add_parser(
        "convert",
        help="convert a score between formats, chosen by extension",
        description="Formats: .daskel.json (DASKEL), .json (Microsoft Labanotation Suite), "
        ".csv (DASKEL number notation sheet), .ew (Eshkol-Wachman) and .lsys (an L-system "
        "pose: a score's last pose, or a starting position).",
    )
    convert.add_argument("input", metavar="IN")
    convert.add_argument("-o", "--output", metavar="OUT", required=True)
    convert.set_defaults(run=_convert)

    export = sub.add_parser(
        "export",
        help="Laban2Skel: animate a score and write it as BVH",
        description="Animate SCORE (any score format) on the default dancer, or on the "
        "skeleton of another BVH file, and write the motion as BVH.",
    )
    export.add_argument("score", metavar="SCORE")
    export.add_argument("-o", "--output", metavar="OUT.bvh", required=True)
    export.add_argument("--fps", type=_positive_fps, default=30.0, help="frames per second (30)")
    export.add_argument("--skeleton", metavar="BVH", help="dance on this BVH file's skeleton")
    export.add_argument(
        "--smooth", action="store_true", help="spline interpolation instead of slerp"
    )
    export.set_defaults(run=_export)

    render = sub.add_parser("render", help="draw a score's Labanotation staff to PNG, SVG or PDF")
    render.add_argument("score", metavar="SCORE")
    render.add_argument("-o", "--output", metavar="OUT.(png|svg|pdf)", required=True)
    render.add_argument("--width", type=int, help="picture width in pixels (PDF: points)")
    render.set_defaults(run=_render)

    notate = sub.add_parser(
        "notate",
        help="Skel2Laban: write the Labanotation of a motion capture",
        description="Notate MOTION (BVH, or Kinect v2 joint-position CSV) as a score; "
        "without --bpm the beats are found from the motion. MOTION may be a folder: "
        "every .bvh and .csv in it is notated into OUT (a folder), --jobs at a time.",
    )
    notate.add_argument("motion", metavar="MOTION")
    notate.add_argument("-o", "--output", metavar="OUT.daskel.json", required=True)
    notate.add_argument("--bpm", type=_positive_bpm, help="tempo: one keyframe a beat")
    notate.add_argument("--jobs", type=_jobs, default=1, help="processes for a folder (1)")
    notate.set_defaults(run=_notate)

    edit = sub.add_parser(
        "edit",
        help="the editor (the default command): a score, or a motion capture to notate",
        description="Open the DASKEL editor on FILE (any score format, or a BVH / Kinect "
        "CSV motion capture, which is notated and compared with its notation).",
    )
    edit.add_argument("file", metavar="FILE", nargs="?")
    edit.add_argument(
        "--screenshot", metavar="OUT.png", help="save a picture of the window and exit"
    )
    edit.add_argument("--beat", type=_beat, default=0.0, help="beat to show (with --screenshot)")
    edit.set_defaults(run=_edit)
    return parser


def _edit(args: argparse.Namespace) -> int:
    from daskel_app.ui.app import run_editor

    return run_editor(args.file, screenshot=args.screenshot, beat=args.beat)


def _render(args: argparse.Namespace) -> int:
    from daskel_app.ui.staff.render import render_command

    return render_command(args)


def _ranged(convert, lo: float, hi: float, what: str):
    """An argparse type: `convert` the text (int or float), from `lo` to `hi`."""
    kind = "a whole number" if convert is int else "a number"

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {kind}") from None
        if not lo <= value <= hi:  # (NaN is neither)
            raise argparse.ArgumentTypeError(f"{text} is not {what} from {lo:,g} to {hi:,g}")
        return value

    return parse


_jobs = _ranged(int, 1, 256, "a number of processes")
_beat = _ranged(float, 0.0, MAX_BEATS, "a beat")
_positive_bpm = _ranged(float, MIN_TEMPO_BPM, MAX_TEMPO_BPM, "a tempo in beats per minute")
_positive_fps = _ranged(float, 1.0, 1000.0, "a number of frames per second")


def _notate_one(source: str, output: str, bpm: float | None) -> str:
    """Notate one motion file into one score file; returns the summary line."""
    from daskel_app import api

    motion = api.load_motion(source)
    try:
        score = api.motion_to_score(motion, bpm=bpm)
    except api.DaskelError as e:
        raise e.located(path=source) from None
    api.save_score(score, output)
    return (
        f"{source} → {output}: {len(score)} movements, {score.length_beats:g} beats "
        f"at {score.tempo_bpm:.4g} bpm"
    )


def _notate_job(source: str, output: str, bpm: float | None) -> tuple[bool, str]:
    """A batch worker: never raises for a bad file, says what went wrong in one line."""
    try:
        return True, _notate_one(source, output, bpm)
    except DaskelError as e:
        return False, f"daskel: {e}"
    except OSError as e:
        return False, f"daskel: {e.filename or source}: {e.strerror or e}"
    except Exception as e:  # a worker must not stop the batch
        return False, f"daskel: {source}: {type(e).__name__}: {e}"


def _notate(args: argparse.Namespace) -> int:
    from pathlib import Path

    source = Path(args.motion)
    if not source.is_dir():
        print(_notate_one(args.motion, args.output, args.bpm))
        return EXIT_OK
    files = sorted(
        p for p in source.iterdir() if p.is_file() and p.suffix.lower() in (".bvh", ".csv")
    )
    out_dir = Path(args.output)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = max(1, int(args.jobs))
    failed = 0
    done = 0
    tasks = [(str(p), str(out_dir / (p.stem + ".daskel.json")), args.bpm) for p in files]
    if jobs == 1:
        results = (_notate_job(*t) for t in tasks)
        failed, done = _report_batch(results, len(tasks))
    else:
        import os
        from concurrent.futures import ProcessPoolExecutor

        # one process a core: keep each worker's numerical libraries to one thread
        for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(name, "1")
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            results = pool.map(_notate_job, *zip(*tasks, strict=True)) if tasks else iter(())
            failed, done = _report_batch(results, len(tasks))
    print(f"notated {done - failed} of {len(tasks)} files into {out_dir}", file=sys.stderr)
    return EXIT_BAD_INPUT if failed else EXIT_OK


def _report_batch(results, total: int) -> tuple[int, int]:
    """Print a progress line per file (to stderr) and each failure (one line)."""
    failed = done = 0
    for ok, line in results:
        done += 1
        if not ok:
            failed += 1
            print(line, file=sys.stderr)
        print(f"[{done}/{total}] {line if ok else 'failed'}", file=sys.stderr)
    return failed, done


def _export_ew(args: argparse.Namespace) -> int:
    """An EW score (or one L-system pose) danced on the L-system's own skeleton."""
    from daskel_app import api
    from daskel_app.engine.ew_convert import ew_score_to_motion, lsystems_to_motion
    from daskel_app.notation.ew.lsystem import read_lsystem
    from daskel_app.notation.ew.text import read_ew_score

    if args.skeleton:
        raise api.FormatError(
            "an EW score dances on its L-system skeleton; --skeleton is not supported for it",
            path=args.skeleton,
        )
    steps = max(1, round(args.fps * EW_SECONDS_PER_STEP))
    if _suffix(args.score) == ".ew":
        motion = ew_score_to_motion(read_ew_score(args.score), frames_per_step=steps, fps=args.fps)
    else:
        motion = lsystems_to_motion([read_lsystem(args.score)], fps=args.fps)
    api.save_motion(motion, args.output)
    print(f"{args.score} → {args.output}: {motion.frame_count} frames at {motion.fps:g} fps")
    return EXIT_OK


EW_SECONDS_PER_STEP = 0.5  # an EW time step, when the score gives no tempo


def _export(args: argparse.Namespace) -> int:
    from daskel_app import api

    if _suffix(args.score) in EW_SUFFIXES:
        return _export_ew(args)
    score = api.load_score(args.score)
    skeleton = None
    if args.skeleton:
        source = api.load_motion(args.skeleton)
        skeleton = getattr(source, "skeleton", None)
        if skeleton is None:
            raise api.FormatError(
                "has joint positions only; a skeleton needs a BVH", path=args.skeleton
            )
        from daskel_app.skeleton.dancer import map_parts

        try:
            map_parts(skeleton)
        except api.DaskelError as e:
            raise e.located(path=args.skeleton) from None
    motion = api.score_to_motion(score, fps=args.fps, skeleton=skeleton, smooth=args.smooth)
    api.save_motion(motion, args.output)
    print(
        f"{args.score} → {args.output}: {motion.frame_count} frames at {motion.fps:g} fps, "
        f"{len(motion.joint_names)} joints"
    )
    return EXIT_OK


EW_SUFFIXES = (".ew", ".lsys")  # Eshkol-Wachman scores and L-system poses (docs/ew.md)


def _suffix(path: str) -> str:
    from pathlib import Path

    return Path(path).suffix.lower()


def _convert_ew(args: argparse.Namespace) -> int:
    """EW score → EW score or L-system (the pose it ends in); L-system → L-system;
    Labanotation score → L-system (the pose it ends in) and back (a starting position)."""
    from daskel_app.errors import FormatError
    from daskel_app.notation.ew.lsystem import LSystem, read_lsystem, write_lsystem
    from daskel_app.notation.ew.text import read_ew_score, write_ew_score

    src, dst = _suffix(args.input), _suffix(args.output)
    if src == ".ew" and dst == ".ew":
        write_ew_score(read_ew_score(args.input), args.output)
    elif src == ".ew" and dst == ".lsys":
        write_lsystem(LSystem.from_pose(read_ew_score(args.input).poses()[-1]), args.output)
    elif src == ".lsys" and dst == ".lsys":
        write_lsystem(read_lsystem(args.input), args.output)
    elif src not in EW_SUFFIXES and dst == ".lsys":  # a Labanotation score: the pose it ends in
        from daskel_app.engine.laban_lsystem import score_to_lsystem
        from daskel_app.notation.formats import load_score

        score = load_score(args.input)
        write_lsystem(score_to_lsystem(score, score.length_beats), args.output)
        print(f"{args.input} → {args.output}: the pose at beat {score.length_beats:g} (the end)")
        return EXIT_OK
    elif src == ".lsys" and dst not in EW_SUFFIXES:  # the pose as a score's starting position
        from pathlib import Path

        from daskel_app.engine.laban_lsystem import lsystem_to_score
        from daskel_app.notation.formats import save_score

        score = lsystem_to_score(read_lsystem(args.input), title=Path(args.input).stem)
        save_score(score, args.output)
        parts = len(score.starting_position)
        print(f"{args.input} → {args.output}: a starting position of {parts} parts")
        return EXIT_OK
    else:
        raise FormatError(
            f"cannot convert {src or '(no extension)'} to {dst or '(no extension)'}: "
            "EW scores convert to .ew and .lsys, Labanotation scores to and from .lsys",
            path=args.output,
        )
    print(f"{args.input} → {args.output}")
    return EXIT_OK


def _convert(args: argparse.Namespace) -> int:
    from daskel_app.notation.formats import load_score, save_score, score_format

    if _suffix(args.input) in EW_SUFFIXES or _suffix(args.output) in EW_SUFFIXES:
        return _convert_ew(args)
    score = load_score(args.input)
    save_score(score, args.output)
    print(f"{args.input} → {args.output}: {len(score)} movements, {score.length_beats:g} beats")
    if score_format(args.output, for_reading=False) == "suite":
        from daskel_app.notation.formats.suite_json import exported

        left = [m for m in score.movements if not exported(m)]
        if left:
            parts = ", ".join(sorted({m.part for m in left}))
            print(
                f"daskel: warning: {args.output}: the suite's format has no place for "
                f"{len(left)} of the {len(score)} movements ({parts}): they are not in it "
                "(docs/suite-mapping.md)",
                file=sys.stderr,
            )
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"convert", "export", "render", "notate", "edit"}
    if argv and not argv[0].startswith("-") and argv[0] not in commands:
        argv.insert(0, "edit")  # `daskel FILE` is `daskel edit FILE`
    args = parser.parse_args(argv)
    if getattr(args, "run", None) is None:
        if getattr(args, "command", None) is None:  # `daskel` alone: the editor
            return _edit(argparse.Namespace(file=None, screenshot=None, beat=0.0))
        parser.print_help()
        return EXIT_OK
    try:
        return args.run(args)
    except DaskelError as e:
        print(f"daskel: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        name = e.filename or ""
        print(f"daskel: {name}: {e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
