"""`daskel convert` between Labanotation scores and L-system poses (`.lsys`)."""

import subprocess
import sys
from pathlib import Path

from daskel_app.cli import main
from daskel_app.notation.ew.lsystem import LSystem, format_lsystem
from daskel_app.notation.formats import load_score, save_score
from daskel_app.notation.score import Movement, Score

SCORES = Path(__file__).parents[1] / "scores"
# the paper's figure 5: both arms 45° forward from hanging
FIGURE_5 = """\
X_1 -> F_1
F_1 -> [\\90 F_1 \\90 ^45.0 F_1 F_1 F_1]
X_2 -> F_2
F_2 -> [/90 F_2 /90 ^45.0 F_2 F_2 F_2]
"""


def arms_forward() -> Score:
    return Score(
        "arms forward",
        movements=[
            Movement("upper_arm_left", 20, 0.0, 1.0),
            Movement("upper_arm_right", 20, 0.0, 1.0),
            Movement("upper_arm_left", 11, 1.0, 1.0),  # the pose it ends in
            Movement("upper_arm_right", 11, 1.0, 1.0),
        ],
    )


def test_a_score_converts_to_the_l_system_of_the_pose_it_ends_in(tmp_path, capsys):
    src = tmp_path / "arms.daskel.json"
    save_score(arms_forward(), src)
    out = tmp_path / "arms.lsys"
    assert main(["convert", str(src), "-o", str(out)]) == 0
    text = out.read_text()
    # forward middle: a quarter turn from hanging, about each upper arm's x axis
    assert "F_1 -> [\\90 F_1 \\90 ^90.0 F_1 F_1 F_1]\n" in text
    assert "F_2 -> [/90 F_2 /90 ^90.0 F_2 F_2 F_2]\n" in text
    assert "F_5 -> F_5 F_5\n" in text
    assert "beat 2" in capsys.readouterr().out


def test_the_port_de_bras_ends_in_the_zero_position(tmp_path):
    # scores/README.md: it ends as it started, bras bas and head upright
    out = tmp_path / "pdb.lsys"
    assert main(["convert", str(SCORES / "port-de-bras.daskel.json"), "-o", str(out)]) == 0
    assert out.read_text() == format_lsystem(LSystem())


def test_an_l_system_converts_to_a_score_with_its_pose_as_the_starting_position(tmp_path):
    src = tmp_path / "figure5.lsys"
    src.write_text(FIGURE_5)
    for name in ("figure5.daskel.json", "figure5.csv"):
        out = tmp_path / name
        assert main(["convert", str(src), "-o", str(out)]) == 0
        score = load_score(out)
        assert score.starting_position == {"upper_arm_left": 20, "upper_arm_right": 20}
        assert len(score) == 0


def test_score_to_l_system_and_back_gives_the_same_l_system(tmp_path):
    src = tmp_path / "arms.daskel.json"
    save_score(arms_forward(), src)
    first, back, second = tmp_path / "1.lsys", tmp_path / "b.daskel.json", tmp_path / "2.lsys"
    assert main(["convert", str(src), "-o", str(first)]) == 0
    assert main(["convert", str(first), "-o", str(back)]) == 0
    assert main(["convert", str(back), "-o", str(second)]) == 0
    assert second.read_text() == first.read_text()


def test_labanotation_to_an_ew_score_is_refused_in_one_line(tmp_path, capsys):
    src = tmp_path / "arms.daskel.json"
    save_score(arms_forward(), src)
    assert main(["convert", str(src), "-o", str(tmp_path / "x.ew")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot convert .json to .ew" in err[0]


def test_a_bad_l_system_names_its_file_and_line(tmp_path):
    bad = tmp_path / "bad.lsys"
    bad.write_text(FIGURE_5 + "F_5 -> F_5 ^x F_5\n")
    proc = subprocess.run(
        [sys.executable, "-m", "daskel_app", "convert", str(bad), "-o", str(tmp_path / "o.csv")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{bad}:5:" in lines[0]
    assert "Traceback" not in proc.stderr


def test_converting_to_an_l_system_imports_no_qt_and_no_opengl(tmp_path):
    src = tmp_path / "a.daskel.json"
    save_score(arms_forward(), src)
    code = (
        "import sys; from daskel_app.cli import main; "
        f"main(['convert', {str(src)!r}, '-o', {str(tmp_path / 'b.lsys')!r}]); "
        "gui = ('PySide6', 'pyqtgraph', 'moderngl'); "
        "bad = [m for m in sys.modules if m.split('.')[0] in gui]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
