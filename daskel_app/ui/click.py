"""The metronome's click: a short sound played through QtMultimedia.

`Click.play(accent)` plays resources/click-accent.wav (the downbeat) or
resources/click.wav through a QSoundEffect on the default audio output. Where
there is none (no sound card, no PulseAudio, a headless test machine), or
QtMultimedia cannot be loaded at all (it needs libpulse), it rings the
platform's bell instead (`QApplication.beep()`), which many desktops keep
silent: the transport's flash of the measure:beat display is then what shows
the beat. QtMultimedia is loaded and the sounds are set up on the first click
(or `prepare()`, which the transport calls when the metronome is switched
on), so an editor whose metronome stays off never pays for them.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, QUrl
from PySide6.QtWidgets import QApplication

RESOURCES = Path(__file__).resolve().parents[2] / "resources"
SOUNDS = {True: RESOURCES / "click-accent.wav", False: RESOURCES / "click.wav"}
VOLUME = 0.7


def _multimedia():
    """QtMultimedia's (QMediaDevices, QSoundEffect), or None where it cannot load
    (it comes with PySide6-Addons and needs libpulse at run time)."""
    try:
        from PySide6.QtMultimedia import QMediaDevices, QSoundEffect
    except ImportError:
        return None
    return QMediaDevices, QSoundEffect


class Click(QObject):
    """Plays the metronome's click, a sound where there is an audio output."""

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.effects: dict[bool, object] = {}
        self._devices = None
        self._prepared = False

    def prepare(self) -> None:
        """Load QtMultimedia and the two sounds (once)."""
        if self._prepared:
            return
        self._prepared = True
        multimedia = _multimedia()
        if multimedia is None:
            return
        self._devices, sound_effect = multimedia
        for accent, path in SOUNDS.items():
            effect = sound_effect(self)
            effect.setSource(QUrl.fromLocalFile(str(path)))
            effect.setVolume(VOLUME)
            self.effects[accent] = effect

    def audible(self) -> bool:
        """Whether a click can be heard as a sound (an audio output exists)."""
        self.prepare()
        return bool(self.effects) and bool(self._devices.audioOutputs())

    def play(self, accent: bool) -> str:
        """Click once: "sound" when the sound was started, "bell" otherwise."""
        self.prepare()
        effect = self.effects.get(accent)
        if self.audible() and effect.status() != type(effect).Status.Error:
            effect.play()
            return "sound"
        QApplication.beep()
        return "bell"
