"""TransportBar: play/pause (Space), stop, loop, speed, metronome and the timeline slider.

Times are beats (float) from the start of the score. Playback runs on a
QTimer at about 60 Hz and reads a monotonic clock (`TransportBar.clock`,
seconds; a QElapsedTimer unless replaced, e.g. by a test's fake clock), so
the beat shown depends on the time elapsed, not on how many ticks arrived.
`tick()` is what the timer calls: it reads the clock and moves the time.

The metronome: a click sound (`ui/click.py`: QtMultimedia's QSoundEffect,
higher on the first beat of a measure; the platform's bell where there is no
audio output) together with a visual flash of the measure:beat display,
stronger on the first beat of a measure.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from PySide6.QtCore import QElapsedTimer, Qt, QTimer, Signal, Slot
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (
    QComboBox,
    QLabel,
    QSlider,
    QStyle,
    QToolBar,
    QWidget,
)

from daskel_app.ui.click import Click

#: Playback speeds offered, as factors of the score's tempo.
SPEEDS = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0)
#: Timer interval, milliseconds (about 60 Hz).
TICK_MS = 16
#: Slider steps per beat.
SLIDER_STEPS = 100
_FLASH_MS = 90


def measure_beat(beat: float, beats_per_measure: int) -> tuple[int, float]:
    """(measure, beat in the measure), both counted from 1, for a score time in beats."""
    beat = max(beat, 0.0)
    measure = int(math.floor(beat / beats_per_measure + 1e-9))
    return measure + 1, beat - measure * beats_per_measure + 1.0


class TransportBar(QToolBar):
    """The transport controls. `positionChanged(beat)` whenever the time moves
    (playback or the user's slider); `set_beat` moves it from outside without
    emitting. `loop_range` is a callable giving the (start, end) beats to loop
    (the selected movements' span or the whole score); it is read when looping
    starts and at every wrap."""

    positionChanged = Signal(float)
    playingChanged = Signal(bool)
    beatClicked = Signal(int)  # a metronome click: the beat number (0-based)

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__("Transport", parent)
        self.setObjectName("transportBar")
        self._beat = 0.0
        self._length = 0.0
        self._bpm = 120.0
        self._beats_per_measure = 4
        self._origin_beat = 0.0
        self._origin_time = 0.0
        self._elapsed = QElapsedTimer()
        self._elapsed.start()
        #: Seconds on a monotonic clock; replace it to drive playback by hand.
        self.clock: Callable[[], float] = lambda: self._elapsed.nsecsElapsed() * 1e-9
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.setInterval(TICK_MS)
        self._timer.timeout.connect(self.tick)
        self._last_click: int | None = None
        self.click = Click(self)  # its sounds load when the metronome is switched on
        # the flash of a click ends on a timer of the bar's own, which dies with it
        self._flash_timer = QTimer(self)
        self._flash_timer.setSingleShot(True)
        self._flash_timer.setInterval(_FLASH_MS)
        self._flash_timer.timeout.connect(self._end_flash)
        self.loop_range: Callable[[], tuple[float, float]] = lambda: (0.0, self._length)

        style = self.style()
        self.play_action = QAction(
            style.standardIcon(QStyle.StandardPixmap.SP_MediaPlay), "Play", self
        )
        self.play_action.setCheckable(True)
        self.play_action.setShortcut(QKeySequence(Qt.Key.Key_Space))
        self.play_action.setShortcutContext(Qt.ShortcutContext.WindowShortcut)
        self.play_action.setToolTip("Play / pause (Space)")
        self.play_action.toggled.connect(self._play_toggled)
        self.stop_action = QAction(
            style.standardIcon(QStyle.StandardPixmap.SP_MediaStop), "Stop", self
        )
        self.stop_action.setToolTip("Stop and go back to the start")
        self.stop_action.triggered.connect(self.stop)
        self.loop_action = QAction("Loop", self)
        self.loop_action.setCheckable(True)
        self.loop_action.setToolTip(
            "Loop the selected movements' time range (the whole score when none is selected)"
        )
        self.metronome_action = QAction("Click", self)
        self.metronome_action.setCheckable(True)
        self.metronome_action.setToolTip(
            "Metronome: a click on every beat (higher on the first of a measure)"
            " and a flash of the beat display"
        )
        self.metronome_action.toggled.connect(lambda on: on and self.click.prepare())
        for action in (self.play_action, self.stop_action, self.loop_action):
            self.addAction(action)

        self.speed_box = QComboBox(self)
        for s in SPEEDS:
            self.speed_box.addItem(f"{s:g}×", s)
        self.speed_box.setCurrentIndex(SPEEDS.index(1.0))
        self.speed_box.setToolTip("Playback speed")
        self.speed_box.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.speed_box.currentIndexChanged.connect(self._speed_changed)
        self.addWidget(self.speed_box)
        self.addAction(self.metronome_action)
        self.addSeparator()

        self.position_label = QLabel(self)
        self.position_label.setObjectName("transportPosition")
        self.position_label.setToolTip("Measure : beat")
        self.position_label.setMinimumWidth(86)
        self.position_label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self._label_style = "QLabel { font: bold 13pt monospace; padding: 0 6px; }"
        self.position_label.setStyleSheet(self._label_style)
        self.addWidget(self.position_label)

        self.slider = QSlider(Qt.Orientation.Horizontal, self)
        self.slider.setObjectName("timelineSlider")
        self.slider.setToolTip("Drag to scrub the dancer through the score")
        self.slider.setMinimumWidth(200)
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.slider.valueChanged.connect(self._slider_moved)
        self.addWidget(self.slider)
        for button in self.findChildren(QWidget):
            if button.metaObject().className() == "QToolButton":
                button.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self._show_position()

    # -- state from outside -------------------------------------------------

    @property
    def beat(self) -> float:
        return self._beat

    @property
    def playing(self) -> bool:
        return self._timer.isActive()

    @property
    def speed(self) -> float:
        return float(self.speed_box.currentData())

    def set_speed(self, speed: float) -> None:
        """Choose the offered speed nearest `speed` (a factor, 0.25–2)."""
        best = min(range(len(SPEEDS)), key=lambda i: abs(SPEEDS[i] - speed))
        self.speed_box.setCurrentIndex(best)

    def set_timing(self, tempo_bpm: float, beats_per_measure: int, length_beats: float) -> None:
        """The score's tempo, metre and length (beats)."""
        self._bpm = float(tempo_bpm)
        self._beats_per_measure = int(beats_per_measure)
        self._length = max(float(length_beats), 0.0)
        self.slider.blockSignals(True)
        self.slider.setRange(0, int(round(self._length * SLIDER_STEPS)))
        self.slider.blockSignals(False)
        self.set_beat(min(self._beat, self._length))

    @Slot(float)
    def set_beat(self, beat: float) -> None:
        """Move to `beat` without emitting positionChanged (the staff or the
        timeline moved it); while playing, playback continues from there."""
        self._beat = min(max(float(beat), 0.0), self._length)
        if self.playing:
            self._restart_clock()
        self.slider.blockSignals(True)
        self.slider.setValue(int(round(self._beat * SLIDER_STEPS)))
        self.slider.blockSignals(False)
        self._show_position()

    # -- playback ------------------------------------------------------------

    @Slot()
    def play(self) -> None:
        self.play_action.setChecked(True)

    @Slot()
    def pause(self) -> None:
        self.play_action.setChecked(False)

    @Slot()
    def stop(self) -> None:
        self.play_action.setChecked(False)
        start = self.loop_range()[0] if self.loop_action.isChecked() else 0.0
        self._move(start)

    def _play_toggled(self, on: bool) -> None:
        style = self.style()
        if on:
            if self._length <= 0:
                self.play_action.setChecked(False)
                return
            a, b = self._range()
            if self._beat >= b - 1e-9 or (self.loop_action.isChecked() and self._beat < a):
                self._move(a)
            self._restart_clock()
            self._timer.start()
            self.play_action.setIcon(style.standardIcon(QStyle.StandardPixmap.SP_MediaPause))
            self.play_action.setText("Pause")
        else:
            self._timer.stop()
            self.play_action.setIcon(style.standardIcon(QStyle.StandardPixmap.SP_MediaPlay))
            self.play_action.setText("Play")
        self.playingChanged.emit(on)

    def _range(self) -> tuple[float, float]:
        if self.loop_action.isChecked():
            a, b = self.loop_range()
            a, b = max(a, 0.0), min(b, self._length)
            if b > a:
                return a, b
        return 0.0, self._length

    def _restart_clock(self, seek: bool = True) -> None:
        """Playback goes on from the current beat, now; after a seek (not a change
        of speed) the metronome counts from there."""
        self._origin_beat = self._beat
        self._origin_time = self.clock()
        if seek:
            self._count_clicks_from(self._beat)

    def _count_clicks_from(self, beat: float) -> None:
        """The metronome clicks on the next whole beat reached from `beat` (at once
        when `beat` is whole)."""
        self._last_click = math.ceil(beat - 1e-9) - 1

    def _speed_changed(self, _index: int) -> None:
        if self.playing:
            self._restart_clock(seek=False)

    @Slot()
    def tick(self) -> None:
        """Move the time to where the clock says playback is (the timer calls this)."""
        if not self.playing:
            return
        now = self.clock()
        beat = self._origin_beat + (now - self._origin_time) * self.speed * self._bpm / 60.0
        a, b = self._range()
        if beat >= b:
            if self.loop_action.isChecked() and b > a:
                beat = a + (beat - b) % (b - a)
                self._origin_beat = beat
                self._origin_time = now
                self._count_clicks_from(a)
            else:
                self._move(b)
                self.pause()
                return
        self._metronome(beat)
        self._move(beat)

    def _metronome(self, beat: float) -> None:
        whole = int(math.floor(beat + 1e-9))
        if self._last_click is not None and whole <= self._last_click:
            return
        self._last_click = whole
        if not self.metronome_action.isChecked():
            return
        self.beatClicked.emit(whole)
        downbeat = whole % self._beats_per_measure == 0
        self.click.play(accent=downbeat)
        colour = "#e8a33a" if downbeat else "#7fb2e5"
        self.position_label.setStyleSheet(
            self._label_style + f"QLabel {{ background: {colour}; border-radius: 3px; }}"
        )
        self._flash_timer.start()

    def _end_flash(self) -> None:
        self.position_label.setStyleSheet(self._label_style)

    def _move(self, beat: float) -> None:
        if self.playing:
            self._set_quietly(beat)
        else:
            self.set_beat(beat)
        self.positionChanged.emit(self._beat)

    def _set_quietly(self, beat: float) -> None:
        """During playback: show `beat` without restarting the clock."""
        self._beat = min(max(beat, 0.0), self._length)
        self.slider.blockSignals(True)
        self.slider.setValue(int(round(self._beat * SLIDER_STEPS)))
        self.slider.blockSignals(False)
        self._show_position()

    def _slider_moved(self, value: int) -> None:
        self._beat = value / SLIDER_STEPS
        if self.playing:
            self._restart_clock()
        self._show_position()
        self.positionChanged.emit(self._beat)

    def _show_position(self) -> None:
        m, b = measure_beat(self._beat, self._beats_per_measure)
        self.position_label.setText(f"{m}:{b:04.2f}")
