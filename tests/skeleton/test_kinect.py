"""Kinect v2 joint-position CSV: the suite's captures, the frame conversion, bad input."""

from pathlib import Path

import numpy as np
import pytest

from daskel_app.errors import FormatError
from daskel_app.skeleton.kinect import (
    JOINT_NAMES,
    PARENTS,
    parse_kinect_csv,
    read_kinect_csv,
)

KINECT = Path("/work/shared/data/labanotation-suite/kinect")
CAPTURES = sorted(KINECT.glob("*.csv"))
needs_data = pytest.mark.skipif(not KINECT.is_dir(), reason="the suite's captures are not here")
J = JOINT_NAMES.index


def row(stamp, joints=None, state=2, trailing_comma=True):
    """A CSV row: `joints` maps a joint index to (x, y, z[, state]); others sit at
    a fixed spot 2 m in front of the camera, feet 1 m below it."""
    fields = [str(stamp)]
    for j, name in enumerate(JOINT_NAMES):
        x, y, z, s = 0.0, -1.0 if "Foot" in name or "Ankle" in name else 0.0, 2.0, state
        if joints and j in joints:
            x, y, z, *rest = joints[j]
            s = rest[0] if rest else state
        fields += [repr(float(x)), repr(float(y)), repr(float(z)), str(s)]
    return ",".join(fields) + ("," if trailing_comma else "")


def csv(*rows):
    return "\n".join(rows) + "\n"


# --- the suite's captures -------------------------------------------------------------


@needs_data
def test_the_suite_has_three_captures():
    assert [p.name for p in CAPTURES] == [
        "Ges01_wavehand.csv",
        "Ges02_balancinghands.csv",
        "Ges03_drawlines.csv",
    ]


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_a_capture_has_one_frame_per_line_and_25_joints(path):
    lines = path.read_text().splitlines()
    motion = read_kinect_csv(path)
    assert motion.positions.shape == (len(lines), 25, 3)
    assert motion.joint_names == list(JOINT_NAMES)


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_a_capture_runs_at_about_30_fps(path):
    motion = read_kinect_csv(path)
    assert motion.fps == pytest.approx(30.0, abs=0.5)


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_times_are_seconds_from_the_first_frame(path):
    lines = path.read_text().splitlines()
    first, last = int(lines[0].split(",")[0]), int(lines[-1].split(",")[0])
    motion = read_kinect_csv(path)
    assert motion.times[0] == 0.0
    assert motion.times[-1] == pytest.approx((last - first) * 1e-7)
    assert np.all(np.diff(motion.times) > 0)


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_the_dancers_left_is_plus_x(path):
    p = read_kinect_csv(path).positions
    for left, right in [("ShoulderLeft", "ShoulderRight"), ("HipLeft", "HipRight")]:
        assert np.all(p[:, J(left), 0] > p[:, J(right), 0])


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_the_dancer_faces_plus_z_toes_before_ankles(path):
    p = read_kinect_csv(path).positions
    for side in ("Left", "Right"):
        assert np.mean(p[:, J("Foot" + side), 2] > p[:, J("Ankle" + side), 2]) > 0.9


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_the_feet_stand_on_the_floor_and_the_head_is_up(path):
    p = read_kinect_csv(path).positions
    feet = p[:, [J("AnkleLeft"), J("FootLeft"), J("AnkleRight"), J("FootRight")], 1]
    assert feet.min() == pytest.approx(0.0)
    assert feet.max() < 0.2
    assert 1.2 < p[0, J("Head"), 1] < 2.0


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_the_first_spine_base_is_above_the_origin(path):
    p = read_kinect_csv(path).positions
    assert p[0, J("SpineBase"), [0, 2]] == pytest.approx([0.0, 0.0])
    assert p[0, J("SpineBase"), 1] > 0.5


@needs_data
def test_the_wave_is_made_by_the_right_hand():
    # Ges01 "wave hand": the right wrist rises above the head; the left stays low.
    p = read_kinect_csv(KINECT / "Ges01_wavehand.csv").positions
    assert p[:, J("WristRight"), 1].max() > p[:, J("Head"), 1].min()
    assert p[:, J("WristLeft"), 1].max() < p[:, J("SpineMid"), 1].max()


# --- the hierarchy ----------------------------------------------------------------


def test_the_hierarchy_is_a_tree_rooted_at_spine_base():
    assert PARENTS[J("SpineBase")] == -1
    for j in range(len(JOINT_NAMES)):
        seen, k = set(), j
        while PARENTS[k] != -1:
            assert k not in seen
            seen.add(k)
            k = int(PARENTS[k])
        assert k == J("SpineBase")


@pytest.mark.parametrize(
    "child, parent",
    [
        ("SpineShoulder", "SpineMid"),
        ("Neck", "SpineShoulder"),
        ("ShoulderLeft", "SpineShoulder"),
        ("HandTipLeft", "HandLeft"),
        ("ThumbLeft", "WristLeft"),
        ("ThumbRight", "WristRight"),
        ("HipRight", "SpineBase"),
        ("FootRight", "AnkleRight"),
    ],
)
def test_each_joint_hangs_from_its_kinect_parent(child, parent):
    assert PARENTS[J(child)] == J(parent)


def test_a_parent_may_come_after_its_child():
    motion = parse_kinect_csv(csv(row(0)))
    assert motion.parents[J("Neck")] == J("SpineShoulder") > J("Neck")


# --- conversion on small captures -----------------------------------------------------


def test_the_camera_frame_turns_half_a_turn_about_y():
    # SpineBase at camera (0.1, 0, 2); the hand 0.3 m to the camera's left and
    # 0.5 m nearer the camera: the dancer's right hand forward.
    motion = parse_kinect_csv(csv(row(0, {0: (0.1, 0.0, 2.0), J("HandRight"): (0.4, 0.0, 1.5)})))
    hand = motion.positions[0, J("HandRight")] - motion.positions[0, J("SpineBase")]
    assert hand == pytest.approx([-0.3, 0.0, 0.5])


def test_the_floor_is_the_lowest_foot_or_ankle_over_the_capture():
    a = row(0, {J("FootLeft"): (0.0, -1.2, 2.0)})
    b = row(333_333, {J("AnkleRight"): (0.0, -1.3, 2.0), J("HandLeft"): (0.0, -1.5, 2.0)})
    p = parse_kinect_csv(csv(a, b)).positions
    assert p[1, J("AnkleRight"), 1] == pytest.approx(0.0)
    assert p[0, J("FootLeft"), 1] == pytest.approx(0.1)
    assert p[1, J("HandLeft"), 1] == pytest.approx(-0.2)  # a hand may go below it


def test_an_untracked_sample_is_interpolated_over_time():
    # WristLeft at t = 0, 0.1 s, 0.4 s: the middle sample is not tracked.
    # By hand: at 0.1 s, a quarter of the way from (1, 0, 2) to (3, 4, 2) in
    # camera space: (1.5, 1, 2); in our frame x = −1.5 + 0 (SpineBase x = 0).
    w = J("WristLeft")
    text = csv(
        row(0, {w: (1.0, 0.0, 2.0, 2)}),
        row(1_000_000, {w: (99.0, 99.0, 99.0, 0)}),
        row(4_000_000, {w: (3.0, 4.0, 2.0, 1)}),
    )
    p = parse_kinect_csv(text).positions
    assert p[1, w] - p[0, w] == pytest.approx([-0.5, 1.0, 0.0])
    assert p[1, w, 0] == pytest.approx(-1.5)


def test_untracked_samples_at_the_ends_hold_the_nearest_tracked_one():
    w = J("WristRight")
    text = csv(row(0, {w: (5.0, 5.0, 5.0, 0)}), row(10, {w: (0.5, 0.0, 2.0, 2)}))
    p = parse_kinect_csv(text).positions
    assert p[0, w] == pytest.approx(p[1, w])


def test_fps_is_from_the_median_frame_interval():
    # intervals 1/30 s, 1/30 s and one dropped frame (2/30 s): 30 fps
    stamps = [0, 333_333, 666_667, 1_333_333]
    motion = parse_kinect_csv(csv(*(row(t) for t in stamps)))
    assert motion.fps == pytest.approx(30.0, rel=1e-4)
    assert motion.times == pytest.approx([0.0, 0.0333333, 0.0666667, 0.1333333])


def test_one_frame_is_a_capture_at_30_fps():
    assert parse_kinect_csv(csv(row(5))).fps == 30.0


def test_a_row_without_the_trailing_comma_is_read():
    assert parse_kinect_csv(csv(row(0, trailing_comma=False))).frame_count == 1


def test_blank_lines_are_skipped_and_lines_still_counted():
    with pytest.raises(FormatError) as info:
        parse_kinect_csv(row(0) + "\n\n" + row(0) + "\n", "k.csv")
    assert info.value.line == 3


# --- bad input --------------------------------------------------------------------


def _bad(text, path="k.csv"):
    with pytest.raises(FormatError) as info:
        parse_kinect_csv(text, path)
    assert info.value.path == path
    return info.value


@pytest.mark.parametrize("text", ["", "\n\n", "   \n"])
def test_an_empty_file_is_a_format_error(text):
    e = _bad(text)
    assert e.line == 1 and "no frames" in e.message


def test_a_row_of_the_wrong_length_names_its_line():
    e = _bad(csv(row(0), ",".join(row(10).split(",")[:97])))
    assert e.line == 2 and "97 values" in e.message and "101" in e.message


def test_a_row_of_kinect_v1_joints_is_refused():
    fields = row(0).split(",")[: 1 + 4 * 20]
    e = _bad(csv(",".join(fields)))
    assert e.line == 1 and "81 values" in e.message


def test_a_word_for_a_number_names_its_line_and_joint():
    e = _bad(csv(row(0), row(10).replace("2.0", "far", 1)))
    assert (e.line, e.field) == (2, "SpineBase.z")


def test_nan_names_its_line_and_joint():
    text = csv(row(0, {J("Head"): (float("nan"), 0.0, 2.0)}))
    e = _bad(text)
    assert (e.line, e.field) == (1, "Head.x")


def test_a_position_far_beyond_the_sensor_names_its_line_and_joint():
    # 1e300 m overflowed Skel2Laban's arithmetic and silently gave no movements
    text = csv(row(0), row(10, {J("Head"): (0.0, 1e300, 2.0)}))
    e = _bad(text)
    assert (e.line, e.field) == (2, "Head.y")
    assert "1000 m" in str(e)


def test_a_bad_tracking_state_names_its_line():
    e = _bad(csv(row(0, state=3)))
    assert (e.line, e.field) == (1, "SpineBase.state")


def test_a_timestamp_that_is_not_a_whole_number_names_its_line():
    e = _bad(csv(row(0), row("12.5")))
    assert (e.line, e.field) == (2, "timestamp")


@pytest.mark.parametrize("second", [0, -5])
def test_timestamps_that_do_not_increase_name_the_line(second):
    e = _bad(csv(row(0), row(second)))
    assert (e.line, e.field) == (2, "timestamp")
    assert "does not come after" in e.message


def test_a_joint_never_tracked_is_a_format_error():
    e = _bad(csv(row(0, {J("ThumbLeft"): (0, 0, 0, 0)}), row(1, {J("ThumbLeft"): (0, 0, 0, 0)})))
    assert e.field == "ThumbLeft" and "never tracked" in e.message


def test_a_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(FormatError, match="cannot read"):
        read_kinect_csv(tmp_path / "none.csv")


def test_read_names_the_file_in_its_errors(tmp_path):
    path = tmp_path / "k.csv"
    path.write_text("1,2,3\n")
    with pytest.raises(FormatError) as info:
        read_kinect_csv(path)
    assert (info.value.path, info.value.line) == (str(path), 1)


# --- against the suite's own notation of these captures ------------------------------


@needs_data
@pytest.mark.parametrize("path", CAPTURES, ids=lambda p: p.name)
def test_the_arms_point_where_the_suites_notation_of_the_capture_says(path):
    # The suite's "naive" notation has a keyframe every frame, at 1 ms + 33 ms per
    # frame elapsed (a dropped frame counts): the row nearest (t − 1) ms in time.
    # In our frame each arm segment lies near the direction the suite wrote
    # (mirrored left and right would put "Right High" 90° off).
    import json

    from daskel_app.notation.formats.suite_json import DIRECTION_NAMES, LEVEL_NAMES
    from daskel_app.notation.symbols import direction_vector

    segments = {
        "right elbow": ("ShoulderRight", "ElbowRight"),
        "left elbow": ("ShoulderLeft", "ElbowLeft"),
        "right wrist": ("ElbowRight", "WristRight"),
        "left wrist": ("ElbowLeft", "WristLeft"),
    }
    reference = path.parents[1] / "reference" / (path.stem + ".naive.json")
    (keyframes,) = json.loads(reference.read_text()).values()
    motion = read_kinect_csv(path)
    p = motion.positions
    angles = []
    for frame in keyframes.values():
        f = np.argmin(abs(motion.times * 1000 - (float(frame["start time"][0]) - 1)))
        for key, (a, b) in segments.items():
            d, lv = frame[key]
            v = direction_vector(9 * LEVEL_NAMES[lv] + DIRECTION_NAMES[d])
            v = np.array([0.0, -1.0, 0.0]) if v is None else v  # place middle: hanging
            seg = p[f, J(b)] - p[f, J(a)]
            angles.append(np.degrees(np.arccos(np.clip(seg @ v / np.linalg.norm(seg), -1, 1))))
    assert np.median(angles) < 30
    assert np.percentile(angles, 90) < 45
