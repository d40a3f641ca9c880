"""Export BVH in a worker, in stages that a Cancel stops (docs/editor.md, "Files").

`export_score(score, out, fps, skeleton, skeleton_path, control)` is what the
window's Export BVH runs in a cancellable job (`jobs.start_job(...,
cancellable=True)`). It does what `api.score_to_motion` then `api.save_motion`
do, in the same steps as `laban2skel.solve.score_to_motion` (the rig, the
keyframes, the footstep plan, the frames) and `skeleton.bvh.write_bvh` (the
text, then the atomic write), and calls `control.progress(stage)` between
them: a Cancel stops the work at the next stage (each ~0.2–0.3 s for a
5-minute score), and nothing is written unless the cancel comes during the
last few milliseconds, the write itself. Inside a stage the engine has no
progress hook (docs/editor.md, "Not done").
"""

from __future__ import annotations

from pathlib import Path

from daskel_app.errors import DaskelError, FormatError
from daskel_app.notation.score import Score
from daskel_app.skeleton.motion import Motion, Skeleton
from daskel_app.ui.jobs import JobControl

# the stages of an export, in order: (what the dialog says, share of the work)
EXPORT_STAGES = {
    "reading": ("Reading the skeleton from {name}…", 0.05),
    "keyframes": ("Solving the keyframes (Laban2Skel)…", 0.20),
    "footsteps": ("Planning the footsteps…", 0.20),
    "posing": ("Posing the frames…", 0.25),
    "formatting": ("Writing {name}…", 0.30),
}


def export_skeleton(path: str | Path, control: JobControl) -> Skeleton:
    """The skeleton of the BVH file `path` (read with progress reports, "reading")."""
    from daskel_app.ui.live import read_capture

    motion = read_capture(Path(path), control)
    skeleton = getattr(motion, "skeleton", None)
    if skeleton is None:
        raise DaskelError("has joint positions only; a skeleton needs a BVH", path=path)
    return skeleton


def export_score(
    score: Score,
    out: str | Path,
    fps: float,
    skeleton: Skeleton | None,
    skeleton_path: str | Path | None,
    control: JobControl,
) -> Motion:
    """In a worker: `score` danced by `skeleton` (or the skeleton of the BVH file
    `skeleton_path`, or the default dancer) at `fps`, written to `out` as BVH.
    Reports each stage (EXPORT_STAGES) through `control` and stops there once
    cancelled. `score` must be this job's own (a copy)."""
    from daskel_app.atomic import write_text_atomic
    from daskel_app.engine.laban2skel.footsteps import plan_footsteps
    from daskel_app.engine.laban2skel.rig import Rig
    from daskel_app.engine.laban2skel.solve import animate, solve_keyframes
    from daskel_app.skeleton.bvh import format_bvh

    if Path(out).suffix.lower() != ".bvh":
        raise FormatError("motions are saved as .bvh", path=out)
    if skeleton_path:
        skeleton = export_skeleton(skeleton_path, control)
    if skeleton is None:
        from daskel_app.skeleton.dancer import default_skeleton

        skeleton = default_skeleton()
    rig = Rig(skeleton)
    control.progress("keyframes", 0.0)
    keys = solve_keyframes(score, rig)
    control.progress("footsteps", 0.0)
    plan = plan_footsteps(score, rig)
    control.progress("posing", 0.0)
    motion = animate(score, rig, keys, plan, fps)
    control.progress("formatting", 0.0)
    text = format_bvh(motion)
    control.progress("formatting", 0.9)  # the last check: nothing is written after a cancel
    write_text_atomic(out, text)
    return motion
