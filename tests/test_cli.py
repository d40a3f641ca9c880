import subprocess
import sys
from pathlib import Path

from daskel_app.cli import main
from daskel_app.notation.formats import load_score, save_score
from daskel_app.notation.score import Movement, Score


def score() -> Score:
    return Score("cli", 100, 3, [Movement("support_left", 11, 0, 1), Movement("head", 2, 0, 2)])


def test_convert_writes_the_format_the_extension_names(tmp_path):
    src = tmp_path / "a.daskel.json"
    save_score(score(), src)
    out = tmp_path / "a.csv"
    assert main(["convert", str(src), "-o", str(out)]) == 0
    assert out.read_text().startswith("DASKEL number notation sheet,1")
    assert load_score(out) == score()


def test_bad_input_is_one_line_naming_the_file_and_exit_2(tmp_path):
    bad = tmp_path / "bad.daskel.json"
    bad.write_text('{"format": "daskel-score", "version": 1, "movements": [\n  {"part": "x"')
    proc = subprocess.run(
        [sys.executable, "-m", "daskel_app", "convert", str(bad), "-o", str(tmp_path / "o.csv")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert str(bad) in lines[0] and ":2:" in lines[0]
    assert "Traceback" not in proc.stderr


def test_a_missing_file_is_bad_input(tmp_path, capsys):
    assert main(["convert", str(tmp_path / "none.daskel.json"), "-o", "x.csv"]) == 2
    assert "none.daskel.json" in capsys.readouterr().err


def test_an_unknown_extension_is_bad_input(tmp_path, capsys):
    src = tmp_path / "a.daskel.json"
    save_score(score(), src)
    assert main(["convert", str(src), "-o", str(tmp_path / "a.xyz")]) == 2
    assert "unknown score format '.xyz'" in capsys.readouterr().err


def test_convert_imports_no_qt_and_no_opengl(tmp_path):
    src = tmp_path / "a.daskel.json"
    save_score(score(), src)
    code = (
        "import sys; from daskel_app.cli import main; "
        f"main(['convert', {str(src)!r}, '-o', {str(tmp_path / 'b.csv')!r}]); "
        "gui = ('PySide6', 'pyqtgraph', 'moderngl'); "
        "bad = [m for m in sys.modules if m.split('.')[0] in gui]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_python_dash_m_runs_the_same_command():
    proc = subprocess.run(
        [sys.executable, "-m", "daskel_app", "--help"],
        capture_output=True,
        text=True,
        cwd=Path(__file__).parents[1],
    )
    assert proc.returncode == 0 and "convert" in proc.stdout


EW_SCORE = Path(__file__).parents[1] / "scores" / "ew-arms-and-bow.ew"


def test_convert_an_ew_score_to_its_l_system_pose(tmp_path):
    out = tmp_path / "bow.lsys"
    assert main(["convert", str(EW_SCORE), "-o", str(out)]) == 0
    text = out.read_text()
    # the paper's figure 5 (both arms at 45°) and figure 6 (the bow) productions
    assert "F_1 -> [\\90 F_1 \\90 ^45.0 F_1 F_1 F_1]" in text
    assert "F_2 -> [/90 F_2 /90 ^45.0 F_2 F_2 F_2]" in text
    assert "F_5 -> F_5 ^90.0 F_5" in text


def test_export_an_ew_score_as_bvh(tmp_path):
    from daskel_app.skeleton.bvh import read_bvh

    out = tmp_path / "bow.bvh"
    assert main(["export", str(EW_SCORE), "-o", str(out), "--fps", "30"]) == 0
    motion = read_bvh(out)
    assert motion.frame_count == 2 * 15 + 1  # the zero position, then two steps
    p = motion.world_positions()
    head = motion.joint_names.index(next(n for n in motion.joint_names if "head" in n.lower()))
    assert p[-1, head, 1] < p[0, head, 1] - 0.2  # the bow brings the head down


def test_ew_to_labanotation_is_refused_clearly(tmp_path, capsys):
    assert main(["convert", str(EW_SCORE), "-o", str(tmp_path / "x.daskel.json")]) == 2
    assert "cannot convert .ew" in capsys.readouterr().err


def test_the_editor_without_a_display_says_so_in_one_line():
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.pop("QT_QPA_PLATFORM", None)
    proc = subprocess.run(
        [sys.executable, "-m", "daskel_app", "edit", "scores/cha-cha.daskel.json"],
        capture_output=True,
        text=True,
        env=env,
        cwd=Path(__file__).parents[1],
        timeout=60,
    )
    assert proc.returncode == 2
    assert "needs a display" in proc.stderr and "xvfb-run" in proc.stderr
    assert "Traceback" not in proc.stderr


def _score_file(tmp_path, movements: str, tempo: str = "120") -> Path:
    path = tmp_path / "s.daskel.json"
    head = '{"format": "daskel-score", "version": 1, "title": "t", "beats_per_measure": 4, '
    path.write_text(head + f'"tempo_bpm": {tempo}, "movements": [{movements}]}}')
    return path


def test_times_and_tempi_beyond_any_dance_are_bad_input_not_a_crash(tmp_path, capsys):
    # (they overflowed the 1/192-beat grid, or asked for 100+ GiB of frames)
    cases = [
        ('{"part": "head", "code": 2, "start": 0, "duration": 1e308}', "120", "duration"),
        ('{"part": "head", "code": 2, "start": 1e308, "duration": 1}', "120", "start"),
        ('{"part": "head", "code": 2, "start": 0, "duration": 1e9}', "120", "duration"),
        ('{"part": "head", "code": 2, "start": 1e7, "duration": 1}', "120", "start"),
        ('{"part": "head", "code": 2, "start": 0, "duration": 1}', "1e-300", "tempo_bpm"),
        ('{"part": "head", "code": 2, "start": 0, "duration": 1}', "5000", "tempo_bpm"),
    ]
    for movement, tempo, field in cases:
        path = _score_file(tmp_path, movement, tempo)
        for command in (
            ["convert", str(path), "-o", str(tmp_path / "o.csv")],
            ["export", str(path), "-o", str(tmp_path / "o.bvh")],
        ):
            assert main(command) == 2, (movement, tempo)
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and str(path) in err[0] and field in err[0], err


def test_a_motion_too_long_to_hold_is_refused_before_it_is_solved(tmp_path, capsys):
    # 19,000 beats at 1 bpm: 316 hours, 34 million frames at 30 fps
    path = _score_file(tmp_path, '{"part": "head", "code": 2, "start": 0, "duration": 19000}', "1")
    assert main(["export", str(path), "-o", str(tmp_path / "o.bvh")]) == 2
    err = capsys.readouterr().err
    assert "frames" in err and "the most is 1,000,000" in err
    assert not (tmp_path / "o.bvh").exists()


def test_the_editor_refuses_a_beat_that_is_not_one(capsys):
    import pytest

    for beat in ("nan", "1e308", "-1", "x"):
        with pytest.raises(SystemExit) as stop:
            main(["edit", "scores/cha-cha.daskel.json", "--screenshot", "x.png", "--beat", beat])
        assert stop.value.code == 2
        assert "--beat" in capsys.readouterr().err


def test_converting_to_the_suite_says_what_its_format_cannot_hold(tmp_path, capsys):
    src = tmp_path / "a.daskel.json"
    save_score(score(), src)
    assert main(["convert", str(src), "-o", str(tmp_path / "a.json")]) == 0
    err = capsys.readouterr().err
    assert "no place for 1 of the 2 movements (support_left)" in err


def test_writing_into_a_missing_folder_names_the_file_asked_for(tmp_path, capsys):
    src = tmp_path / "a.daskel.json"
    save_score(score(), src)
    out = tmp_path / "missing" / "a.csv"
    assert main(["convert", str(src), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"daskel: {out}: No such file or directory"


def test_notate_refuses_a_number_of_processes_that_is_not_one(capsys):
    import pytest

    for jobs in ("0", "-1", "two"):
        with pytest.raises(SystemExit) as stop:
            main(["notate", "x.bvh", "-o", "y.daskel.json", "--jobs", jobs])
        assert stop.value.code == 2
        assert "--jobs" in capsys.readouterr().err
