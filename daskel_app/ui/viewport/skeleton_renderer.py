"""Draws the dancer with moderngl: shaded bones and joints on a floor grid.

`SkeletonRenderer` takes any `moderngl.Context` (the QOpenGLWidget's, or a
standalone EGL one in tests and benchmarks) and draws into any framebuffer:

- bones: tapered cylinders, one instance per parent → child bone, with a
  sphere at every joint, so that each bone reads as a capsule; the head a
  sphere with a small marker where the face looks;
- a key light that moves with the camera (from above, over the viewer's
  right shoulder), Blinn highlights, a sky/ground hemisphere ambient and a
  faint rim, so the silhouette stays readable from every side;
- a floor grid on y = 0: fine lines every 0.25 m near the dancer, a line
  every metre farther out, the x axis (the dancer's left-right line) in red
  and the z axis (front-back) in blue, fading with distance; soft blob
  shadows under the feet and the pelvis;
- footstep marks: foot-shaped soles on the floor, blue for the left foot,
  red-orange for the right (the figure's side colours), turned to the facing;
- an optional ghost: a second pose drawn semi-transparent over the first.

Anti-aliasing: the dancer is drawn supersampled (or multisampled) into a
buffer that covers only its box on the screen and laid over the floor; the
grid lines and footstep soles are smoothed in their own shaders.

World frame: metres, y up, the dancer faces +z at rest, +x is the dancer's left.
Buffers are filled on the next `render`, so `set_pose` and friends may be
called while the context is not current (a Qt widget's slots).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import moderngl
import numpy as np

from daskel_app.ui.viewport import shaders
from daskel_app.ui.viewport.camera import Camera
from daskel_app.ui.viewport.figure import (
    LEFT_COLOUR,
    MAX_SHADOWS,
    RIGHT_COLOUR,
    FigureStyle,
    figure_style,
)

BACKGROUND = (0.155, 0.165, 0.185)
GRID_LINE = (0.34, 0.35, 0.38)
GRID_MAJOR = (0.37, 0.38, 0.41)
AXIS_X = (0.62, 0.30, 0.30)
AXIS_Z = (0.30, 0.42, 0.66)
SKY = (0.36, 0.37, 0.40)
GROUND = (0.16, 0.15, 0.14)
GHOST_COLOUR = (0.80, 0.90, 1.00)
GHOST_ALPHA = 0.45
FOOTSTEP_ALPHA = 0.80
SAMPLES = 4
SHADOW_RADIUS = 0.09  # metres, a blob's radius under a joint on the floor

_CYLINDER_SEGMENTS = 16
_SPHERE_SUBDIVISIONS = 2
# joint spheres are small and mostly inside the bones: a coarse mesh; the
# head, chest and pelvis are large: a finer one
_JOINT_SUBDIVISIONS = 1
_BLOB_SUBDIVISIONS = 2
_BONE_FLOATS = 12  # a (3), b (3), radii (2), colour (4)
_SPHERE_FLOATS = 16  # centre (3), three semi-axes (9), colour (4)
_STEP_FLOATS = 8  # x, z, facing, side (4), colour (4)
_GRID_FLOATS = 9  # a (x, z), b (x, z), colour (4), width (1)
GRID_MINOR = 0.25  # metres between the fine lines
GRID_ALPHA = 0.55  # of the fine lines

Footstep = tuple[Sequence[float], float, str]


def cylinder_mesh(segments: int = _CYLINDER_SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """An open unit cylinder: vertices `(2 * segments, 3)` f4 (xy on the unit
    circle, z in {0, 1}) and triangle indices `(segments * 6,)` i4."""
    a = np.arange(segments) * (2 * math.pi / segments)
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)
    verts = np.vstack([np.c_[ring, np.zeros(segments)], np.c_[ring, np.ones(segments)]])
    i = np.arange(segments)
    j = (i + 1) % segments
    tris = np.stack([i, j, j + segments, i, j + segments, i + segments], axis=1)
    return verts.astype("f4"), tris.ravel().astype("i4")


def sphere_mesh(subdivisions: int = _SPHERE_SUBDIVISIONS) -> tuple[np.ndarray, np.ndarray]:
    """A unit icosphere (20 · 4^subdivisions triangles): vertices `(n, 3)` f4
    and triangle indices i4. Indexed, so that each vertex is shaded once."""
    t = (1 + math.sqrt(5)) / 2
    verts = [
        (-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
        (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
        (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1),
    ]  # fmt: skip
    faces = [
        (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
        (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
        (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
        (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
    ]  # fmt: skip
    tri = np.array(verts, dtype=np.float64)[np.array(faces)]
    tri /= np.linalg.norm(tri, axis=2, keepdims=True)
    for _ in range(subdivisions):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tri = np.concatenate(
            [np.stack(t, axis=1) for t in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))]
        )
        tri /= np.linalg.norm(tri, axis=2, keepdims=True)
    flat = tri.reshape(-1, 3)
    _, first, inverse = np.unique(np.round(flat, 6), axis=0, return_index=True, return_inverse=True)
    return flat[first].astype("f4"), inverse.ravel().astype("i4")


def _side_sign(side) -> float:
    if isinstance(side, str):
        s = side.lower()
        if s in ("left", "l"):
            return 1.0
        if s in ("right", "r"):
            return -1.0
        raise ValueError(f"a footstep's side is 'left' or 'right', not {side!r}")
    return 1.0 if float(side) > 0 else -1.0


def _set(prog: moderngl.Program, name: str, value) -> None:
    """Set a uniform, if the driver kept it (unused ones are optimised away)."""
    if name in prog:
        prog[name].value = value


def _masks(target: moderngl.Framebuffer, colour: bool, depth: bool) -> None:
    """Set the colour and depth write masks (moderngl applies them on `use`)."""
    target.color_mask = (colour,) * 4
    target.depth_mask = depth
    target.use()


# Colour "over", the target's alpha left as it is (1 after the clear): a Qt
# widget's framebuffer must stay opaque, or the window composes it wrongly.
_OVER_KEEP_ALPHA = (
    moderngl.SRC_ALPHA,
    moderngl.ONE_MINUS_SRC_ALPHA,
    moderngl.ZERO,
    moderngl.ONE,
)


class _Instances:
    """A dynamic per-instance buffer and the VAOs that read it."""

    def __init__(self, ctx: moderngl.Context, floats: int, capacity: int = 64):
        self.ctx, self.floats, self.capacity = ctx, floats, capacity
        self.buffer = ctx.buffer(reserve=capacity * floats * 4, dynamic=True)
        self.count = 0

    def write(self, data: np.ndarray) -> bool:
        """Upload `(instances, floats)`; True when the buffer had to grow (VAOs rebuilt)."""
        data = np.ascontiguousarray(data, dtype="f4").reshape(-1, self.floats)
        grew = len(data) > self.capacity
        if grew:
            while self.capacity < len(data):
                self.capacity *= 2
            self.buffer.release()
            self.buffer = self.ctx.buffer(reserve=self.capacity * self.floats * 4, dynamic=True)
        if len(data):
            self.buffer.write(data.tobytes())
        self.count = len(data)
        return grew


class SkeletonRenderer:
    """The viewport's scene on a moderngl context.

    antialias: how the dancer's edges are smoothed: "msaa" (default)
    multisamples the dancer's screen box (`samples`, clamped to what the
    context offers; "ssaa" where it offers none), "ssaa" draws that box at
    twice the size each way and averages 2x2, "none" draws straight into the
    target (which then needs a depth attachment). The floor grid and the
    footsteps are smoothed in their shaders either way.
    """

    def __init__(self, ctx: moderngl.Context, samples: int = SAMPLES, antialias: str = "msaa"):
        if antialias not in ("msaa", "ssaa", "none"):
            raise ValueError(f"antialias is 'msaa', 'ssaa' or 'none', not {antialias!r}")
        self.ctx = ctx
        self.samples = max(0, min(int(samples), int(ctx.max_samples)))
        if antialias == "msaa" and self.samples < 2:
            antialias = "ssaa"  # the driver has no multisampling
        self.antialias = antialias
        self.show_floor = True
        self.show_footsteps = True
        self.show_shadows = True
        self.background = BACKGROUND
        self._style: FigureStyle | None = None
        self._style_key: tuple | None = None
        self._ghost_style: FigureStyle | None = None
        self._ghost_style_key: tuple | None = None
        self._pose: np.ndarray | None = None
        self._ghost: np.ndarray | None = None
        self._steps = np.zeros((0, _STEP_FLOATS), dtype="f4")
        self._dirty = {"pose", "ghost", "steps"}
        self._msaa: moderngl.Framebuffer | None = None
        self._msaa_size: tuple[int, int] | None = None
        self._resolved: moderngl.Texture | None = None
        self._bounds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._resolved_fbo: moderngl.Framebuffer | None = None
        self._readback: moderngl.Framebuffer | None = None
        self._create_resources()

    # -- GPU resources ---------------------------------------------------

    def _create_resources(self) -> None:
        ctx = self.ctx
        self._bone_prog = ctx.program(
            vertex_shader=shaders.BONE_VS, fragment_shader=shaders.BODY_FS
        )
        self._sphere_prog = ctx.program(
            vertex_shader=shaders.SPHERE_VS, fragment_shader=shaders.BODY_FS
        )
        self._grid_prog = ctx.program(
            vertex_shader=shaders.GRID_VS, fragment_shader=shaders.GRID_FS
        )
        self._shadow_prog = ctx.program(
            vertex_shader=shaders.SHADOW_VS, fragment_shader=shaders.SHADOW_FS
        )
        self._step_prog = ctx.program(
            vertex_shader=shaders.FOOTSTEP_VS, fragment_shader=shaders.FOOTSTEP_FS
        )
        self._meshes = {}
        for kind, (verts, index) in (
            ("bones", cylinder_mesh()),
            ("joints", sphere_mesh(_JOINT_SUBDIVISIONS)),
            ("blobs", sphere_mesh(_BLOB_SUBDIVISIONS)),
        ):
            self._meshes[kind] = (ctx.buffer(verts.tobytes()), ctx.buffer(index.tobytes()))
        quad = np.array([(-1, -1), (1, -1), (1, 1), (-1, -1), (1, 1), (-1, 1)], dtype="f4")
        self._quad = ctx.buffer(quad.tobytes())
        corners = np.array([(0, -1), (1, -1), (1, 1), (0, -1), (1, 1), (0, 1)], dtype="f4")
        self._corners = ctx.buffer(corners.tobytes())
        self._grid_minor = _Instances(ctx, _GRID_FLOATS, 2048)
        self._grid_major = _Instances(ctx, _GRID_FLOATS, 2048)
        self._shadow_instances = _Instances(ctx, 4, MAX_SHADOWS)
        self._grid_key: tuple | None = None
        self._composite_prog = ctx.program(
            vertex_shader=shaders.COMPOSITE_VS, fragment_shader=shaders.COMPOSITE_FS
        )
        self._composite_prog["u_image"].value = 0
        self._composite_vao = ctx.vertex_array(self._composite_prog, [(self._quad, "2f", "in_pos")])
        # per figure ("dancer", "ghost"): bones, joint spheres, blobs (head, chest, pelvis)
        self._figures = {
            name: {
                "bones": _Instances(ctx, _BONE_FLOATS),
                "joints": _Instances(ctx, _SPHERE_FLOATS),
                "blobs": _Instances(ctx, _SPHERE_FLOATS),
            }
            for name in ("dancer", "ghost")
        }
        self._step_instances = _Instances(ctx, _STEP_FLOATS)
        self._vaos: dict[str, moderngl.VertexArray] = {}
        self._build_vaos()

    def _build_vaos(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        ctx = self.ctx
        bone_layout = "3f 3f 2f 4f/i"
        bone_attrs = ("in_a", "in_b", "in_radii", "in_colour")
        sphere_layout = "3f 3f 3f 3f 4f/i"
        sphere_attrs = ("in_centre", "in_axis_u", "in_axis_v", "in_axis_w", "in_colour")
        self._vaos = {}
        for name, parts in self._figures.items():
            for kind, inst in parts.items():
                prog, layout, attrs = (
                    (self._bone_prog, bone_layout, bone_attrs)
                    if kind == "bones"
                    else (self._sphere_prog, sphere_layout, sphere_attrs)
                )
                vbo, ibo = self._meshes[kind]
                self._vaos[f"{name}_{kind}"] = ctx.vertex_array(
                    prog,
                    [(vbo, "3f", "in_pos"), (inst.buffer, layout, *attrs)],
                    index_buffer=ibo,
                    index_element_size=4,
                )
        grid_attrs = ("in_segment", "in_colour", "in_width")
        for name, inst in (("grid_minor", self._grid_minor), ("grid_major", self._grid_major)):
            self._vaos[name] = ctx.vertex_array(
                self._grid_prog,
                [(self._corners, "2f", "in_corner"), (inst.buffer, "4f 4f 1f/i", *grid_attrs)],
            )
        self._vaos["shadows"] = ctx.vertex_array(
            self._shadow_prog,
            [(self._quad, "2f", "in_pos"), (self._shadow_instances.buffer, "4f/i", "in_blob")],
        )
        self._vaos.update(
            {
                "steps": ctx.vertex_array(
                    self._step_prog,
                    [
                        (self._quad, "2f", "in_pos"),
                        (self._step_instances.buffer, "4f 4f/i", "in_step", "in_colour"),
                    ],
                ),
            }
        )

    def release(self) -> None:
        """Free every GPU object (the context must be current)."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos = {}
        for inst in [
            *(i for f in self._figures.values() for i in f.values()),
            self._step_instances,
        ]:
            inst.buffer.release()
        for obj in (
            *(b for mesh in self._meshes.values() for b in mesh),
            self._quad,
            self._corners,
            self._grid_prog,
            self._shadow_prog,
            self._composite_vao,
            self._composite_prog,
            self._bone_prog,
            self._sphere_prog,
            self._step_prog,
        ):
            obj.release()
        self._release_targets()

    def _release_targets(self) -> None:
        self._release_msaa()
        if self._readback is not None:
            for att in (*self._readback.color_attachments, self._readback.depth_attachment):
                att.release()
            self._readback.release()
        self._readback = None

    # -- what to draw ----------------------------------------------------

    def set_pose(
        self, positions: np.ndarray, parents: Sequence[int], joint_names: list[str] | None = None
    ) -> None:
        """The dancer's pose: `positions` `(joints, 3)` world metres, `parents`
        `(joints,)` (-1 for a root), optional joint names (they give the
        sizes, the left/right colours and the head)."""
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        key = (tuple(int(p) for p in parents), tuple(joint_names) if joint_names else None)
        if key[0] and len(key[0]) != len(pos):
            raise ValueError("positions and parents must agree in length")
        if key != self._style_key:
            self._style = figure_style(np.asarray(key[0]), joint_names, pos)
            self._style_key = key
            self._dirty.add("ghost")
        self._pose = pos
        self._dirty.add("pose")

    def clear_pose(self) -> None:
        """No dancer (until the next `set_pose`)."""
        if self._pose is not None:
            self._pose = None
            self._dirty.add("pose")

    def set_ghost(
        self,
        positions: np.ndarray | None,
        parents: Sequence[int] | None = None,
        joint_names: list[str] | None = None,
    ) -> None:
        """A second pose `(joints, 3)` drawn semi-transparent (None: no ghost).
        Without `parents` it has the dancer's hierarchy (set_pose's)."""
        if positions is None:
            self._ghost = None
        else:
            pos = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
            if parents is not None:
                key = (tuple(int(p) for p in parents), tuple(joint_names) if joint_names else None)
                if key != self._ghost_style_key:
                    self._ghost_style = figure_style(np.asarray(key[0]), joint_names, pos)
                    self._ghost_style_key = key
            else:
                self._ghost_style = None
                self._ghost_style_key = None
                if self._style is not None and len(pos) != self._style.joint_count:
                    raise ValueError("the ghost pose needs as many joints as the dancer's")
            self._ghost = pos
        self._dirty.add("ghost")

    def set_footsteps(self, steps: Iterable) -> None:
        """Footstep marks: `(position (3,) ground point under the ankle, world
        metres; facing radians about +y, 0 toes toward +z; side 'left' or
        'right')` tuples, or objects with `.position`, `.facing`, `.side`
        (the Laban2Skel plan's steps)."""
        rows = []
        for step in steps:
            if hasattr(step, "position"):
                position, facing, side = step.position, step.facing, step.side
            else:
                position, facing, side = step
            sign = _side_sign(side)
            colour = LEFT_COLOUR if sign > 0 else RIGHT_COLOUR
            p = np.asarray(position, dtype=np.float64).reshape(3)
            rows.append((p[0], p[2], float(facing), sign, *colour, FOOTSTEP_ALPHA))
        self._steps = np.array(rows, dtype="f4").reshape(-1, _STEP_FLOATS)
        self._dirty.add("steps")

    # -- drawing ---------------------------------------------------------

    @staticmethod
    def _body_instances(style: FigureStyle, pos: np.ndarray, colour=None):
        bones = np.empty((len(style.bones), _BONE_FLOATS))
        bones[:, 0:3] = pos[style.bones[:, 0]]
        bones[:, 3:6] = pos[style.bones[:, 1]]
        bones[:, 6:8] = style.bone_radii
        bones[:, 8:11] = style.bone_colours if colour is None else colour
        bones[:, 11] = 1.0
        centres, axes, colours = style.ellipsoids(pos)
        spheres = np.empty((len(centres), _SPHERE_FLOATS))
        spheres[:, 0:3] = centres
        spheres[:, 3:12] = axes.reshape(-1, 9)
        spheres[:, 12:15] = colours if colour is None else colour
        spheres[:, 15] = 1.0
        return bones, spheres

    def _write_figure(self, name: str, style: FigureStyle | None, pos, colour=None) -> bool:
        parts = self._figures[name]
        if style is None or pos is None or len(pos) != style.joint_count:
            bones = spheres = np.zeros((0, 1))
            split = 0
        else:
            bones, spheres = self._body_instances(style, pos, colour)
            split = len(style.spheres)
        # what the figure covers: every surface lies within its spheres' bounds
        # (a bone within the spheres at its two ends)
        if len(spheres):
            reach = np.linalg.norm(spheres[:, 3:12].reshape(-1, 3, 3), axis=2).max(axis=1)
            self._bounds[name] = (spheres[:, 0:3].copy(), reach / 0.94 + 0.005)
        else:
            self._bounds.pop(name, None)
        grew = parts["bones"].write(bones)
        grew |= parts["joints"].write(spheres[:split])
        grew |= parts["blobs"].write(spheres[split:])
        return grew

    def _upload(self) -> None:
        grew = False
        if "pose" in self._dirty:
            grew |= self._write_figure("dancer", self._style, self._pose)
        if "ghost" in self._dirty:
            style = self._ghost_style or self._style
            grew |= self._write_figure("ghost", style, self._ghost, GHOST_COLOUR)
        if "steps" in self._dirty:
            grew |= self._step_instances.write(self._steps)
        if grew:
            self._build_vaos()
        self._dirty.clear()

    def _body_buffers(self, size: tuple[int, int]):
        """The multisample framebuffer for the body pass and the texture it
        resolves into, at least `size`; sizes go up in steps of 128 pixels, so
        that a dancer moving about the screen does not reallocate every frame."""
        step = 128
        need = (-(-size[0] // step) * step, -(-size[1] // step) * step)
        if (
            self._msaa is None
            or self._msaa_size is None
            or any(n > have for n, have in zip(need, self._msaa_size, strict=True))
        ):
            self._release_msaa()
            if self.antialias == "ssaa":
                # drawn at twice the size each way, averaged 2x2 by the composite's
                # bilinear fetch between four texels: no resolve pass
                big = (2 * need[0], 2 * need[1])
                self._resolved = self.ctx.texture(big, 4)
                self._resolved.filter = moderngl.LINEAR, moderngl.LINEAR
                self._msaa = self.ctx.framebuffer(
                    [self._resolved], self.ctx.depth_renderbuffer(big)
                )
                self._resolved_fbo = self._msaa
            else:
                color = self.ctx.renderbuffer(need, 4, samples=self.samples)
                depth = self.ctx.depth_renderbuffer(need, samples=self.samples)
                self._msaa = self.ctx.framebuffer([color], depth)
                self._resolved = self.ctx.texture(need, 4)
                self._resolved_fbo = self.ctx.framebuffer([self._resolved])
            self._msaa_size = need
        return self._msaa, self._resolved_fbo, self._resolved

    def _release_msaa(self) -> None:
        if self._msaa is not None:
            for att in (*self._msaa.color_attachments, self._msaa.depth_attachment):
                att.release()
            self._msaa.release()
            if self._resolved_fbo is not self._msaa:
                self._resolved_fbo.release()
                self._resolved.release()
        self._msaa = None
        self._msaa_size = None

    def _screen_box(self, vp_m: np.ndarray, proj: np.ndarray, width: int, height: int):
        """The pixels `(x0, y0, x1, y1)` (y up) the dancer and the ghost may
        cover, or None when neither is there."""
        if not self._bounds:
            return None
        pts = np.vstack([c for c, _ in self._bounds.values()])
        pad = np.concatenate([r for _, r in self._bounds.values()])
        clip = np.c_[pts, np.ones(len(pts))] @ vp_m.T
        w = clip[:, 3]
        if (w < 0.1).any():
            return 0, 0, width, height
        focal = proj[1, 1] * height / 2  # pixels per metre at w = 1, vertically
        focal_x = proj[0, 0] * width / 2
        x = (clip[:, 0] / w + 1) * width / 2
        y = (clip[:, 1] / w + 1) * height / 2
        # perspective makes a sphere off the axis look a little larger: 10 % more
        px, py = 1.1 * pad * focal_x / w + 2, 1.1 * pad * focal / w + 2
        x0, x1 = int(np.floor((x - px).min())), int(np.ceil((x + px).max()))
        y0, y1 = int(np.floor((y - py).min())), int(np.ceil((y + py).max()))
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
        if x1 <= x0 or y1 <= y0:
            return None
        return x0, y0, x1, y1

    def _set_common(self, prog: moderngl.Program, vp: bytes, camera: Camera) -> None:
        prog["u_view_proj"].write(vp)
        if "u_eye" in prog:
            prog["u_eye"].value = tuple(camera.eye())
            key = 0.45 * camera.right() + 0.85 * camera.up() - 0.55 * camera.forward()
            prog["u_key_dir"].value = tuple(key / np.linalg.norm(key))
            prog["u_sky"].value = SKY
            prog["u_ground"].value = GROUND

    def render(
        self, framebuffer: moderngl.Framebuffer, width: int, height: int, camera: Camera
    ) -> None:
        """Draw the scene as `camera` sees it into `framebuffer` (`width` x `height`
        pixels, its whole area).

        The floor and the footstep marks go straight into the target (their
        edges are anti-aliased in the shader); the dancer and the ghost are drawn
        into a multisample buffer that covers only their box on the screen,
        resolved, and laid over the floor. The dancer never goes below the
        floor, so nothing of the floor can hide it (seen from under the floor,
        the floor is not drawn). On a software rasteriser this keeps the cost
        of multisampling to the few pixels that have the dancer in them."""
        width, height = max(int(width), 1), max(int(height), 1)
        ctx = self.ctx
        self._upload()
        proj = camera.projection_matrix(width / height)
        vp_m = proj @ camera.view_matrix()
        vp = np.ascontiguousarray(vp_m.T, dtype="f4").tobytes()

        _masks(framebuffer, colour=True, depth=True)
        framebuffer.viewport = (0, 0, width, height)
        ctx.viewport = (0, 0, width, height)
        framebuffer.clear(*self.background, 1.0, depth=1.0)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        if self.show_floor and camera.eye()[1] > 0:
            self._draw_floor(vp, camera, width, height)
        if self.show_footsteps and self._step_instances.count:
            ctx.enable(moderngl.BLEND)
            ctx.blend_func = _OVER_KEEP_ALPHA
            self._step_prog["u_view_proj"].write(vp)
            self._vaos["steps"].render(instances=self._step_instances.count)
            ctx.disable(moderngl.BLEND)

        if self.antialias == "none":
            self._draw_figures(framebuffer, vp, camera)
            framebuffer.use()
            return
        box = self._screen_box(vp_m, proj, width, height)
        if box is None:
            framebuffer.use()
            return
        x0, y0, x1, y1 = box
        bw, bh = x1 - x0, y1 - y0
        msaa, resolved_fbo, resolved = self._body_buffers((bw, bh))
        # Crop the projection to the box: its pixels fill the buffer's corner.
        ndc = np.array(
            [2 * x0 / width - 1, 2 * x1 / width - 1, 2 * y0 / height - 1, 2 * y1 / height - 1]
        )
        cx, hx = (ndc[0] + ndc[1]) / 2, (ndc[1] - ndc[0]) / 2
        cy, hy = (ndc[2] + ndc[3]) / 2, (ndc[3] - ndc[2]) / 2
        crop = np.array(
            [[1 / hx, 0, 0, -cx / hx], [0, 1 / hy, 0, -cy / hy], [0, 0, 1, 0], [0, 0, 0, 1]]
        )
        crop_vp = np.ascontiguousarray((crop @ vp_m).T, dtype="f4").tobytes()
        k = 2 if self.antialias == "ssaa" else 1
        _masks(msaa, colour=True, depth=True)
        msaa.viewport = (0, 0, k * bw, k * bh)
        ctx.viewport = (0, 0, k * bw, k * bh)
        msaa.clear(0.0, 0.0, 0.0, 0.0, depth=1.0, viewport=(0, 0, k * bw, k * bh))
        self._draw_figures(msaa, crop_vp, camera)
        if resolved_fbo is not msaa:
            ctx.copy_framebuffer(resolved_fbo, msaa)

        # Lay the resolved (premultiplied) dancer over the floor.
        _masks(framebuffer, colour=True, depth=False)
        framebuffer.viewport = (x0, y0, bw, bh)
        ctx.viewport = (x0, y0, bw, bh)
        ctx.disable(moderngl.DEPTH_TEST)
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA, moderngl.ZERO, moderngl.ONE
        resolved.use(0)
        self._composite_prog["u_scale"].value = (k * bw / resolved.width, k * bh / resolved.height)
        self._composite_vao.render()
        ctx.disable(moderngl.BLEND)
        _masks(framebuffer, colour=True, depth=True)
        framebuffer.viewport = (0, 0, width, height)
        ctx.viewport = (0, 0, width, height)

    def _draw_figures(self, target: moderngl.Framebuffer, vp: bytes, camera: Camera) -> None:
        """The dancer, then the ghost, with depth, into `target` (bound)."""
        ctx = self.ctx
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        for prog in (self._bone_prog, self._sphere_prog):
            self._set_common(prog, vp, camera)
            prog["u_alpha"].value = 1.0
        self._draw_body("dancer")
        if any(inst.count for inst in self._figures["ghost"].values()):
            # Depth first, then colour where the ghost's front surface is: one
            # even veil, without the overlaps of its own bones showing darker.
            _masks(target, colour=False, depth=True)
            ctx.polygon_offset = 1.0, 2.0  # the depth pass a hair behind the colour pass
            self._draw_body("ghost")
            ctx.polygon_offset = 0.0, 0.0
            _masks(target, colour=True, depth=False)
            ctx.depth_func = "<="
            ctx.enable(moderngl.BLEND)
            # colour over, alpha accumulated: the result is premultiplied
            ctx.blend_func = (
                moderngl.SRC_ALPHA,
                moderngl.ONE_MINUS_SRC_ALPHA,
                moderngl.ONE,
                moderngl.ONE_MINUS_SRC_ALPHA,
            )
            for prog in (self._bone_prog, self._sphere_prog):
                prog["u_alpha"].value = GHOST_ALPHA
            self._draw_body("ghost")
            _masks(target, colour=True, depth=True)
            ctx.disable(moderngl.BLEND)
            ctx.depth_func = "<"
        ctx.disable(moderngl.DEPTH_TEST)

    def _draw_body(self, name: str) -> None:
        for kind, inst in self._figures[name].items():
            if inst.count:
                self._vaos[f"{name}_{kind}"].render(instances=inst.count)

    def _grid_segments(self, camera: Camera) -> None:
        """Line segments (1 m long) of the floor grid around the camera's target:
        fine lines every GRID_MINOR metres near it, a line every metre farther,
        the x axis (z = 0) and the z axis (x = 0) in their colours."""
        near, far = self._fade(camera)
        cx, cz = round(float(camera.target[0])), round(float(camera.target[2]))
        key = (cx, cz, round(near, 1))
        if key == self._grid_key:
            return
        self._grid_key = key

        def lines(radius: float, spacing: float, colour, alpha: float, width: float, keep):
            steps = np.arange(-radius, radius + 1e-9, spacing)
            offsets = steps[keep(steps)]
            seg = np.arange(-radius, radius, 1.0)
            rows = []
            for horizontal in (True, False):
                o, t = np.meshgrid(offsets, seg, indexing="ij")
                o, t = o.ravel(), t.ravel()
                if horizontal:  # along x, at z = cz + o
                    ab = np.stack([cx + t, cz + o, cx + t + 1.0, cz + o], axis=1)
                else:  # along z, at x = cx + o
                    ab = np.stack([cx + o, cz + t, cx + o, cz + t + 1.0], axis=1)
                block = np.empty((len(ab), _GRID_FLOATS))
                block[:, 0:4] = ab
                block[:, 4:7] = colour
                block[:, 7] = alpha
                block[:, 8] = width
                # the axes in their own colours
                on_axis = (cz + o == 0) if horizontal else (cx + o == 0)
                block[on_axis, 4:7] = AXIS_X if horizontal else AXIS_Z
                block[on_axis, 7] = 1.0
                block[on_axis, 8] = 1.6
                rows.append(block)
            return np.vstack(rows)

        minor_radius = float(np.ceil(near))
        minor = lines(
            minor_radius,
            GRID_MINOR,
            GRID_LINE,
            GRID_ALPHA,
            1.0,
            lambda s: np.abs(s - np.round(s)) > 1e-6,
        )
        major = lines(float(np.ceil(far)), 1.0, GRID_MAJOR, 1.0, 1.4, lambda s: s == s)
        grew = self._grid_minor.write(minor) | self._grid_major.write(major)
        if grew:
            self._build_vaos()

    @staticmethod
    def _fade(camera: Camera) -> tuple[float, float]:
        """Metres from the target where the grid starts to fade and where it is gone."""
        near = max(4.0, 1.1 * camera.distance)
        return near, 2.4 * near

    def _draw_floor(self, vp: bytes, camera: Camera, width: int, height: int) -> None:
        """The grid lines and the blob shadows, blended over the background."""
        ctx = self.ctx
        self._grid_segments(camera)
        near, far = self._fade(camera)
        prog = self._grid_prog
        prog["u_view_proj"].write(vp)
        _set(prog, "u_viewport", (width / 2, height / 2))
        _set(prog, "u_centre", (float(camera.target[0]), 0.0, float(camera.target[2])))
        ctx.enable(moderngl.BLEND)
        ctx.blend_func = _OVER_KEEP_ALPHA
        for name, inst, fade in (
            ("grid_minor", self._grid_minor, (0.55 * near, near)),
            ("grid_major", self._grid_major, (near, far)),
        ):
            _set(prog, "u_fade_near", fade[0])
            _set(prog, "u_fade_far", fade[1])
            self._vaos[name].render(instances=inst.count)
        if self.show_shadows and self._pose is not None and self._style is not None:
            joints = self._style.shadow_joints
            blobs = np.zeros((len(joints), 4), dtype="f4")
            blobs[:, :3] = self._pose[joints]
            blobs[:, 3] = SHADOW_RADIUS
            if self._shadow_instances.write(blobs):
                self._build_vaos()
            self._shadow_prog["u_view_proj"].write(vp)
            ctx.blend_func = moderngl.DST_COLOR, moderngl.ZERO, moderngl.ZERO, moderngl.ONE
            self._vaos["shadows"].render(instances=self._shadow_instances.count)
        ctx.disable(moderngl.BLEND)

    # -- reading back ----------------------------------------------------

    def render_to_array(self, width: int, height: int, camera: Camera) -> np.ndarray:
        """Render offscreen and read back: `(height, width, 3)` uint8, top row first."""
        size = (int(width), int(height))
        if self._readback is None or self._readback.size != size:
            if self._readback is not None:
                self._readback.color_attachments[0].release()
                self._readback.depth_attachment.release()
                self._readback.release()
            self._readback = self.ctx.framebuffer(
                [self.ctx.renderbuffer(size, 4)], self.ctx.depth_renderbuffer(size)
            )
        self.render(self._readback, *size, camera)
        data = self._readback.read(viewport=(0, 0, *size), components=3)
        return np.frombuffer(data, dtype=np.uint8).reshape(size[1], size[0], 3)[::-1].copy()
