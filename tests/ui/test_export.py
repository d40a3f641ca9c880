"""Export BVH in stages (daskel_app/ui/export.py): the same file as the public
API writes, and a cancel that stops the work at the next stage, writing nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from daskel_app import api
from daskel_app.engine.laban2skel import footsteps, solve
from daskel_app.errors import DaskelError
from daskel_app.ui import export
from daskel_app.ui.jobs import JobControl, _Cancelled

ROOT = Path(__file__).parents[2]
CHA_CHA = ROOT / "scores" / "cha-cha.daskel.json"
MOCAPBANK = ROOT.parent / "shared" / "data" / "bvh" / "mocapbank_zxy.bvh"
KINECT = ROOT.parent / "shared" / "data" / "labanotation-suite" / "kinect" / "Ges01_wavehand.csv"


class Recorder(JobControl):
    """A JobControl that keeps the stages reported."""

    def __init__(self) -> None:
        super().__init__()
        self.stages: list[str] = []

    def progress(self, stage: str, fraction: float = -1.0) -> None:
        if not self.stages or self.stages[-1] != stage:
            self.stages.append(stage)
        super().progress(stage, fraction)


def test_the_export_writes_what_the_api_writes(tmp_path):
    score = api.load_score(CHA_CHA)
    expected = tmp_path / "api.bvh"
    api.save_motion(api.score_to_motion(score, fps=24), expected)
    out = tmp_path / "staged.bvh"
    control = Recorder()
    motion = export.export_score(score.copy(), out, 24.0, None, None, control)
    assert out.read_text() == expected.read_text()
    assert motion.fps == 24 and motion.joint_names[0] == "Hips"
    assert control.stages == ["keyframes", "footsteps", "posing", "formatting"]


@pytest.mark.skipif(not MOCAPBANK.exists(), reason="the shared BVH data is not here")
def test_the_export_on_another_skeleton_writes_what_the_api_writes(tmp_path):
    score = api.load_score(CHA_CHA)
    skeleton = api.load_motion(MOCAPBANK).skeleton
    expected = tmp_path / "api.bvh"
    api.save_motion(api.score_to_motion(score, fps=30, skeleton=skeleton), expected)
    out = tmp_path / "staged.bvh"
    control = Recorder()
    export.export_score(score.copy(), out, 30.0, None, MOCAPBANK, control)
    assert out.read_text() == expected.read_text()
    assert control.stages[0] == "reading"


def test_a_cancel_stops_the_export_at_the_next_stage_and_writes_nothing(tmp_path, monkeypatch):
    score = api.load_score(CHA_CHA)
    control = JobControl()
    calls: list[str] = []
    plan = footsteps.plan_footsteps

    def plan_then_cancel(*args, **kwargs):  # the Cancel comes while the plan is made
        calls.append("footsteps")
        result = plan(*args, **kwargs)
        control.cancel()
        return result

    def animate(*args, **kwargs):
        calls.append("posing")
        raise AssertionError("posed after the cancel")

    monkeypatch.setattr(footsteps, "plan_footsteps", plan_then_cancel)
    monkeypatch.setattr(solve, "animate", animate)
    out = tmp_path / "out.bvh"
    with pytest.raises(_Cancelled):
        export.export_score(score, out, 30.0, None, None, control)
    assert calls == ["footsteps"]
    assert list(tmp_path.iterdir()) == []  # neither the file nor a temporary one


def test_a_cancel_while_formatting_writes_nothing(tmp_path, monkeypatch):
    from daskel_app.skeleton import bvh

    control = JobControl()
    format_bvh = bvh.format_bvh

    def format_then_cancel(motion):
        text = format_bvh(motion)
        control.cancel()
        return text

    monkeypatch.setattr(bvh, "format_bvh", format_then_cancel)
    out = tmp_path / "out.bvh"
    with pytest.raises(_Cancelled):
        export.export_score(api.load_score(CHA_CHA), out, 30.0, None, None, control)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not KINECT.exists(), reason="the shared Kinect data is not here")
def test_a_skeleton_from_joint_positions_is_refused_naming_the_file(tmp_path):
    with pytest.raises(DaskelError, match="Ges01_wavehand.csv.*joint positions only"):
        export.export_score(
            api.load_score(CHA_CHA), tmp_path / "o.bvh", 30.0, None, KINECT, JobControl()
        )
    assert list(tmp_path.iterdir()) == []
