"""`SkeletonViewport`: the editor's 3-D view of the dancer (a QOpenGLWidget on moderngl).

Mouse: left-drag orbits, middle-drag or Shift+left-drag pans, the wheel
zooms. Keys 1-5 (and the overlay's buttons): front, back, left, right, top
views (LabanDancer's cardinal views; "left" looks at the dancer's left side).
F toggles following the dancer, S the footstep marks.

The application must set `QSurfaceFormat.setDefaultFormat` (3.3 core, depth
24; `default_surface_format()` gives it) and `AA_ShareOpenGLContexts`
before the QApplication exists. When the widget is re-parented (a docked
viewport floated), Qt gives it a new context and calls `initializeGL` again:
the renderer is made anew there, and the old one is dropped when its context
is about to go.
"""

from __future__ import annotations

import math
import time

import moderngl
import numpy as np
from PySide6.QtCore import QPoint, Qt, Signal, Slot
from PySide6.QtGui import QAction, QKeyEvent, QMouseEvent, QSurfaceFormat, QWheelEvent
from PySide6.QtOpenGLWidgets import QOpenGLWidget
from PySide6.QtWidgets import QHBoxLayout, QLabel, QToolButton, QWidget

from daskel_app.ui.viewport.camera import CARDINAL_VIEWS, Camera
from daskel_app.ui.viewport.figure import MotionFigure, motion_figure
from daskel_app.ui.viewport.skeleton_renderer import SkeletonRenderer

#: Radians of orbit per pixel dragged.
ORBIT_PER_PIXEL = math.radians(0.4)
#: Distance factor per wheel notch (120 units of angleDelta).
ZOOM_PER_NOTCH = 0.88
_VIEW_KEYS = {"front": "1", "back": "2", "left": "3", "right": "4", "top": "5"}
# The keys work while the viewport has the keyboard focus (they are not
# window-wide shortcuts: the staff editor has keys of its own).
_KEY_VIEWS = {
    Qt.Key.Key_1: "front",
    Qt.Key.Key_2: "back",
    Qt.Key.Key_3: "left",
    Qt.Key.Key_4: "right",
    Qt.Key.Key_5: "top",
}


def default_surface_format() -> QSurfaceFormat:
    """OpenGL 3.3 core, 24-bit depth: set it as the default before the QApplication."""
    fmt = QSurfaceFormat()
    fmt.setVersion(3, 3)
    fmt.setProfile(QSurfaceFormat.OpenGLContextProfile.CoreProfile)
    fmt.setDepthBufferSize(24)
    return fmt


class SkeletonViewport(QOpenGLWidget):
    """The dancer in 3-D. `set_motion(motion)` then `set_frame(i)`.

    frameRendered(seconds): emitted after every paint with the seconds it took
    (uploading the pose, drawing, and waiting for the GPU to finish).
    """

    frameRendered = Signal(float)

    def __init__(self, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("SkeletonViewport")
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.setMinimumSize(160, 120)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)
        self.camera = Camera()
        self.ctx: moderngl.Context | None = None
        self.renderer: SkeletonRenderer | None = None
        self._figure: MotionFigure | None = None
        self._ghost: MotionFigure | None = None
        self._footsteps: list = []
        self._frame = 0
        self._drag_pos: QPoint | None = None
        self._drag_mode: str | None = None
        self.initialize_count = 0  # how many times a context was set up (re-parenting)

        self.view_actions: dict[str, QAction] = {}
        for name in CARDINAL_VIEWS:
            action = QAction(name.capitalize(), self)
            action.setToolTip(f"{name.capitalize()} view ({_VIEW_KEYS[name]})")
            action.triggered.connect(lambda _checked=False, n=name: self.set_view(n))
            self.addAction(action)
            self.view_actions[name] = action
        self.follow_action = QAction("Follow", self, checkable=True, checked=True)
        self.follow_action.setToolTip("Keep the dancer in view (F)")
        self.follow_action.toggled.connect(self._on_follow)
        self.footsteps_action = QAction("Steps", self, checkable=True, checked=True)
        self.footsteps_action.setToolTip("Show the footsteps on the floor (S)")
        self.footsteps_action.toggled.connect(self.update)
        for action in (self.follow_action, self.footsteps_action):
            self.addAction(action)
        self._toolbar = self._build_overlay()
        self.waiting_label = QLabel(self)  # "Solving the dance…" while there is no dancer yet
        self.waiting_label.setObjectName("viewportWaiting")
        self.waiting_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.waiting_label.setStyleSheet(
            "#viewportWaiting { background: rgba(20, 22, 26, 170); color: #eef;"
            " border-radius: 4px; padding: 6px 12px; }"
        )
        self.waiting_label.hide()

    def _build_overlay(self) -> QWidget:
        bar = QWidget(self)
        bar.setObjectName("viewportOverlay")
        layout = QHBoxLayout(bar)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.setSpacing(2)
        for action in [*self.view_actions.values(), self.follow_action, self.footsteps_action]:
            button = QToolButton(bar)
            button.setDefaultAction(action)
            button.setAutoRaise(True)
            button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
            layout.addWidget(button)
        bar.setStyleSheet(
            "#viewportOverlay { background: rgba(20, 22, 26, 150); border-radius: 4px; }"
            "QToolButton { color: #dde; padding: 1px 5px; }"
            "QToolButton:checked { background: rgba(110, 140, 200, 120); }"
        )
        bar.adjustSize()
        bar.move(6, 6)
        return bar

    # -- what it shows ---------------------------------------------------

    def set_motion(self, motion) -> None:
        """Show `motion` (a Motion, a PositionMotion, or None: no dancer); keeps
        the frame number where it still exists. A motion ends `set_waiting`."""
        self._figure = None if motion is None else motion_figure(motion)
        if self._figure is not None:
            self.set_waiting(None)
            self._frame = min(self._frame, self._figure.frame_count - 1)
            if self.follow_action.isChecked():
                self.camera.follow(self._figure.positions[self._frame, 0])
        self.update()

    def set_waiting(self, text: str | None) -> None:
        """While the dancer is being solved: no dancer (the empty floor, the
        camera following the point the dance starts above) and `text` over the
        view. None: waiting no more (the next `set_motion` does it too).

        No stand-in figure is drawn: a figure costs the frame its multisampled
        pass (~15–35 ms on software OpenGL, against ~2 ms for the floor alone),
        and this frame is drawn while a document opens."""
        if text is None:
            self.waiting_label.hide()
        else:
            self._figure = None
            if self.follow_action.isChecked():
                self.camera.follow(Camera().target)
            self.waiting_label.setText(text)
            self.waiting_label.adjustSize()
            self._place_waiting_label()
            self.waiting_label.show()
        self.update()

    @property
    def waiting(self) -> str | None:
        """The text shown while waiting for the dancer (set_waiting), or None."""
        return self.waiting_label.text() if not self.waiting_label.isHidden() else None

    def _place_waiting_label(self) -> None:
        """Centred, below the view buttons (over the sky, clear of a standing dancer)."""
        label = self.waiting_label
        top = self._toolbar.geometry().bottom() + 12
        label.move(max((self.width() - label.width()) // 2, 0), top)

    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        self._place_waiting_label()

    def set_ghost_motion(self, motion) -> None:
        """A second motion drawn semi-transparent at the same frame (None: none)."""
        self._ghost = None if motion is None else motion_figure(motion)
        self.update()

    def set_footsteps(self, steps) -> None:
        """Footstep marks: `(position, facing, side)` tuples or a plan's Step objects."""
        self._footsteps = list(steps)
        if self.renderer is not None:
            self.renderer.set_footsteps(self._footsteps)
        self.update()

    @property
    def frame(self) -> int:
        return self._frame

    @property
    def frame_count(self) -> int:
        return 0 if self._figure is None else self._figure.frame_count

    @Slot(int)
    def set_frame(self, frame: int) -> None:
        """Show frame `frame` (clamped to the motion's frames)."""
        if self._figure is None:
            self._frame = max(int(frame), 0)
            return
        self._frame = int(np.clip(frame, 0, self._figure.frame_count - 1))
        if self.follow_action.isChecked():
            self.camera.follow(self._figure.positions[self._frame, 0])
        self.update()

    @Slot(str)
    def set_view(self, name: str) -> None:
        """A cardinal view: "front", "back", "left", "right" or "top"."""
        self.camera.set_view(name)
        self.update()

    def _on_follow(self, on: bool) -> None:
        if on and self._figure is not None:
            self.camera.follow(self._figure.positions[self._frame, 0])
        self.update()

    # -- OpenGL ----------------------------------------------------------

    def initializeGL(self) -> None:
        # A new context (first show, or re-parented): the old renderer's
        # objects belonged to the old context, which is gone; start afresh.
        self.renderer = None
        self.ctx = moderngl.create_context()
        self.renderer = SkeletonRenderer(self.ctx)
        self.renderer.set_footsteps(self._footsteps)
        self.initialize_count += 1
        context = self.context()
        if context is not None:
            context.aboutToBeDestroyed.connect(self._release_gl)

    @Slot()
    def _release_gl(self) -> None:
        if self.renderer is None:
            return
        self.makeCurrent()
        try:
            self.renderer.release()
        finally:
            self.renderer = None
            self.ctx = None
            self.doneCurrent()

    def paintGL(self) -> None:
        if self.ctx is None or self.renderer is None:
            return
        start = time.perf_counter()
        fbo = self.ctx.detect_framebuffer(self.defaultFramebufferObject())
        fbo.use()
        renderer = self.renderer
        renderer.show_footsteps = self.footsteps_action.isChecked()
        if self._figure is not None:
            f = self._figure
            renderer.set_pose(f.positions[self._frame], f.parents, f.joint_names)
        else:
            renderer.clear_pose()  # no dancer: not the last one shown
        if self._ghost is not None:
            g = self._ghost
            frame = min(self._frame, g.frame_count - 1)
            renderer.set_ghost(g.positions[frame], g.parents, g.joint_names)
        else:
            renderer.set_ghost(None)
        ratio = self.devicePixelRatioF()
        width, height = (
            fbo.size
            if fbo.size[0] > 0
            else (
                round(self.width() * ratio),
                round(self.height() * ratio),
            )
        )
        renderer.render(fbo, width, height, self.camera)
        self.ctx.finish()
        self.frameRendered.emit(time.perf_counter() - start)

    # -- keys and mouse ----------------------------------------------------

    def keyPressEvent(self, event: QKeyEvent) -> None:
        key = event.key()
        if key in _KEY_VIEWS and not event.modifiers() & ~Qt.KeyboardModifier.KeypadModifier:
            self.view_actions[_KEY_VIEWS[key]].trigger()
        elif key == Qt.Key.Key_F and not event.modifiers():
            self.follow_action.toggle()
        elif key == Qt.Key.Key_S and not event.modifiers():
            self.footsteps_action.toggle()
        else:
            return super().keyPressEvent(event)
        event.accept()

    def mousePressEvent(self, event: QMouseEvent) -> None:
        button, mods = event.button(), event.modifiers()
        if button == Qt.MouseButton.MiddleButton or (
            button == Qt.MouseButton.LeftButton and mods & Qt.KeyboardModifier.ShiftModifier
        ):
            self._drag_mode = "pan"
        elif button == Qt.MouseButton.LeftButton:
            self._drag_mode = "orbit"
        else:
            return super().mousePressEvent(event)
        self._drag_pos = event.position().toPoint()
        event.accept()

    def mouseMoveEvent(self, event: QMouseEvent) -> None:
        if self._drag_pos is None:
            return super().mouseMoveEvent(event)
        pos = event.position().toPoint()
        dx, dy = pos.x() - self._drag_pos.x(), pos.y() - self._drag_pos.y()
        self._drag_pos = pos
        if self._drag_mode == "orbit":
            # drag right: the scene turns right (the camera goes left round it)
            self.camera.orbit(-dx * ORBIT_PER_PIXEL, dy * ORBIT_PER_PIXEL)
        else:
            metres = self.camera.metres_per_pixel(max(self.height(), 1))
            self.camera.pan(-dx * metres, dy * metres)
            if self.follow_action.isChecked():
                self.follow_action.setChecked(False)  # the user took the camera
        self.update()
        event.accept()

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        if self._drag_pos is None:
            return super().mouseReleaseEvent(event)
        self._drag_pos = None
        self._drag_mode = None
        event.accept()

    def wheelEvent(self, event: QWheelEvent) -> None:
        notches = event.angleDelta().y() / 120.0
        if notches:
            self.camera.zoom(ZOOM_PER_NOTCH**notches)
            self.update()
        event.accept()
