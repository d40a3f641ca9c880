"""SkeletonRenderer on a standalone EGL context: what the pixels show."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from daskel_app.ui.viewport.camera import Camera
from daskel_app.ui.viewport.skeleton_renderer import BACKGROUND, SkeletonRenderer
from tests.ui.viewport.conftest import ink

W, H = 320, 240
BG = np.round(np.array(BACKGROUND) * 255).astype(int)


def front_camera() -> Camera:
    camera = Camera()
    camera.set_view("front")
    return camera


def draw(renderer, figure, positions=None, camera=None, floor=False) -> np.ndarray:
    renderer.show_floor = floor
    pose = figure.positions[0] if positions is None else positions
    renderer.set_pose(pose, figure.parents, figure.joint_names)
    return renderer.render_to_array(W, H, camera or front_camera())


def raise_arm(figure, side: str) -> np.ndarray:
    """The rest pose with one arm turned from sideways to straight up at the shoulder."""
    names = figure.joint_names
    pos = figure.positions[0].copy()
    shoulder = names.index(f"{side}Arm")
    sign = 1.0 if side == "Left" else -1.0
    turn = Rotation.from_euler("z", sign * 90, degrees=True)  # +x → +y for the left arm
    below = {shoulder}
    for j, p in enumerate(figure.parents):
        if p in below:
            below.add(j)
    moved = sorted(below - {shoulder})
    pos[moved] = pos[shoulder] + turn.apply(pos[moved] - pos[shoulder])
    return pos


def test_rest_pose_from_the_front_is_centred(renderer, rest_figure):
    mask = ink(draw(renderer, rest_figure), BG)
    ys, xs = np.nonzero(mask)
    assert len(xs) > 500
    assert abs(xs.mean() - W / 2) < 0.03 * W
    # the T-pose is as wide one side of the centre as the other
    assert abs((xs.max() - W / 2) - (W / 2 - xs.min())) < 6


def test_head_is_above_the_feet(renderer, rest_figure):
    image = draw(renderer, rest_figure)
    mask = ink(image, BG)
    rows = np.flatnonzero(mask.any(axis=1))
    top, bottom = rows.min(), rows.max()
    assert bottom - top > 0.5 * H
    # the topmost ink is the head (neutral grey), the lowest the feet (side colours)
    top_px = image[top : top + 4][mask[top : top + 4]].astype(int)
    assert np.ptp(top_px, axis=1).mean() < 40
    bottom_px = image[bottom - 4 : bottom + 1][mask[bottom - 4 : bottom + 1]].astype(int)
    assert np.ptp(bottom_px, axis=1).mean() > 40


@pytest.mark.parametrize(("side", "image_half"), [("Left", "right"), ("Right", "left")])
def test_a_raised_arm_shows_on_the_mirrored_side_from_the_front(
    renderer, rest_figure, side, image_half
):
    """From the front the camera faces the dancer: her left (+x) is the viewer's right."""
    mask = ink(draw(renderer, rest_figure, raise_arm(rest_figure, side)), BG)
    top = {}
    for half, cols in (("left", slice(0, W // 2 - 8)), ("right", slice(W // 2 + 8, W))):
        rows = np.flatnonzero(mask[:, cols].any(axis=1))
        top[half] = rows.min()
    other = "left" if image_half == "right" else "right"
    assert top[image_half] < top[other] - 15  # rows count down: smaller is higher


def test_floor_grid_shows_below_the_feet(renderer, rest_figure):
    image = draw(renderer, rest_figure, floor=True).astype(int)
    mask = ink(draw(renderer, rest_figure).astype(np.uint8), BG)
    feet_row = np.flatnonzero(mask.any(axis=1)).max()
    below = image[feet_row + 3 :]
    above = image[:20]
    # the sky is the plain background; below the feet the floor has lines in it
    assert np.abs(above - BG).max() <= 2
    brightness = below.sum(axis=2)
    assert brightness.max() - np.median(brightness) > 60  # grid lines, brighter than the floor
    lines = brightness > np.median(brightness) + 30
    assert lines.mean() > 0.02


def test_changing_the_pose_changes_the_pixels(renderer, rest_figure):
    rest = draw(renderer, rest_figure)
    raised = draw(renderer, rest_figure, raise_arm(rest_figure, "Left"))
    changed = np.abs(rest.astype(int) - raised.astype(int)).sum(axis=2) > 30
    assert changed.sum() > 200


def test_a_cleared_pose_draws_no_dancer(renderer, rest_figure):
    """After clear_pose the picture is the empty background again (the last pose
    is not kept), and a later set_pose draws the dancer again."""
    assert ink(draw(renderer, rest_figure), BG).sum() > 500
    renderer.clear_pose()
    assert ink(renderer.render_to_array(W, H, front_camera()), BG).sum() == 0
    assert ink(draw(renderer, rest_figure), BG).sum() > 500


def test_the_ghost_is_fainter_than_the_dancer(renderer, rest_figure):
    pose = rest_figure.positions[0]
    solid = draw(renderer, rest_figure, pose).astype(int)
    renderer.set_pose(pose + [40.0, 0, 0], rest_figure.parents, rest_figure.joint_names)
    renderer.set_ghost(pose)
    ghost = renderer.render_to_array(W, H, front_camera()).astype(int)
    renderer.set_ghost(None)
    body = ink(solid.astype(np.uint8), BG)
    solid_contrast = np.abs(solid[body] - BG).sum(axis=1).mean()
    ghost_contrast = np.abs(ghost[body] - BG).sum(axis=1).mean()
    assert ghost_contrast > 25  # it is there
    assert ghost_contrast < 0.75 * solid_contrast  # but see-through


def test_the_ghost_needs_the_dancers_joints(renderer, rest_figure):
    renderer.set_pose(rest_figure.positions[0], rest_figure.parents, rest_figure.joint_names)
    with pytest.raises(ValueError, match="joints"):
        renderer.set_ghost(np.zeros((3, 3)))


def test_footstep_marks_appear_on_the_floor_in_side_colours(renderer, rest_figure):
    camera = Camera(target=np.array([0.0, 0.0, 0.0]), distance=3.0)
    camera.set_view("top")
    renderer.set_pose(rest_figure.positions[0] + [30.0, 0, 0], rest_figure.parents)
    renderer.show_floor = False
    renderer.set_footsteps([])
    plain = renderer.render_to_array(W, H, camera).astype(int)
    renderer.set_footsteps([((0.4, 0.0, 0.0), 0.0, "left"), ((-0.4, 0.0, 0.0), np.pi / 2, "right")])
    marked = renderer.render_to_array(W, H, camera).astype(int)
    changed = np.abs(marked - plain).sum(axis=2) > 40
    assert changed.sum() > 100
    # from above, +x (the dancer's left, as in the front view) is on the image's right
    right_half, left_half = (
        marked[:, W // 2 :][changed[:, W // 2 :]],
        marked[:, : W // 2][changed[:, : W // 2]],
    )
    assert right_half[:, 2].mean() > right_half[:, 0].mean()  # left foot: blue
    assert left_half[:, 0].mean() > left_half[:, 2].mean()  # right foot: red-orange


def test_footsteps_take_the_plans_step_objects(renderer):
    class Step:
        side, facing, position = "right", 0.3, np.array([0.1, 0.0, 0.2])

    renderer.set_footsteps([Step()])
    assert renderer._steps.shape == (1, 8)
    with pytest.raises(ValueError, match="side"):
        renderer.set_footsteps([((0, 0, 0), 0.0, "middle")])


@pytest.mark.parametrize("antialias", ["ssaa", "msaa"])
def test_edges_are_anti_aliased(gl_context, rest_figure, antialias):
    """Background pixels just outside the hard-edged silhouette take some of
    the dancer's colour (partly covered)."""

    def image(mode: str) -> np.ndarray:
        r = SkeletonRenderer(gl_context, antialias=mode)
        try:
            return draw(r, rest_figure).astype(int)
        finally:
            r.release()

    if antialias == "msaa" and gl_context.max_samples < 2:
        pytest.skip("this driver offers no multisampling")
    hard, smooth = image("none"), image(antialias)
    body = np.abs(hard - BG).sum(axis=2) > 8
    near = np.zeros_like(body)
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        near |= np.roll(body, (dy, dx), axis=(0, 1))
    ring = near & ~body  # background next to the dancer in the aliased picture
    assert ring.sum() > 100
    partly = np.abs(smooth - BG).sum(axis=2)[ring] > 8
    assert partly.mean() > 0.25


def test_unknown_antialias_is_refused(gl_context):
    with pytest.raises(ValueError, match="antialias"):
        SkeletonRenderer(gl_context, antialias="fxaa")


def test_renders_into_a_framebuffer_of_any_size(gl_context, renderer, rest_figure):
    size = (203, 97)
    target = gl_context.framebuffer([gl_context.renderbuffer(size, 4)])
    renderer.set_pose(rest_figure.positions[0], rest_figure.parents, rest_figure.joint_names)
    renderer.render(target, *size, front_camera())
    image = np.frombuffer(target.read(components=3), np.uint8).reshape(size[1], size[0], 3)
    assert ink(image, BG).sum() > 100


@pytest.mark.parametrize("view", ["front", "left", "top"])
def test_the_smoothed_dancer_covers_what_the_plain_one_does(gl_context, rest_figure, view):
    """The dancer's screen box (where it is drawn smoothed) holds all of it, from any view."""
    camera = Camera(distance=3.0)
    camera.set_view(view)
    masks = []
    for mode in ("none", "ssaa"):
        r = SkeletonRenderer(gl_context, antialias=mode)
        try:
            masks.append(ink(draw(r, rest_figure, camera=camera), BG, threshold=60))
        finally:
            r.release()
    plain, smooth = masks
    overlap = (plain & smooth).sum() / max((plain | smooth).sum(), 1)
    assert plain.sum() > 200
    assert overlap > 0.85
