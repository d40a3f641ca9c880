"""The metronome's click: its sounds, the bell where nothing can play them, the
accent on the downbeat."""

from __future__ import annotations

import wave

import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from daskel_app.ui import click as click_module
from daskel_app.ui.click import SOUNDS, Click
from daskel_app.ui.transport import TransportBar


@pytest.mark.parametrize(("accent", "hertz"), [(True, 1760.0), (False, 1320.0)])
def test_each_click_is_a_short_burst_at_its_pitch(accent, hertz):
    with wave.open(str(SOUNDS[accent])) as w:
        assert (w.getnchannels(), w.getsampwidth(), w.getframerate()) == (1, 2, 44100)
        samples = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2") / 32768.0
    assert samples.size == pytest.approx(0.040 * 44100, abs=1)  # 40 ms
    assert 0.5 < np.abs(samples).max() <= 0.81  # loud, not clipped
    spectrum = np.abs(np.fft.rfft(samples, 1 << 16))
    peak = np.fft.rfftfreq(1 << 16, 1 / 44100)[np.argmax(spectrum)]
    assert peak == pytest.approx(hertz, abs=5.0)
    # it dies away: the last 10 ms hold under 5% of the peak
    assert np.abs(samples[-441:]).max() < 0.05 * np.abs(samples).max()


def test_the_sounds_are_the_click_files(qapp):
    player = Click()
    player.prepare()
    if not player.effects:
        pytest.fail("QtMultimedia did not load: install PySide6-Addons and libpulse0")
    for accent, effect in player.effects.items():
        assert effect.source().toLocalFile() == str(SOUNDS[accent])


def test_without_an_audio_output_the_click_is_the_bell(qapp, monkeypatch):
    bells: list[int] = []
    monkeypatch.setattr(QApplication, "beep", staticmethod(lambda: bells.append(1)))
    player = Click()
    monkeypatch.setattr(player, "audible", lambda: False)
    assert player.play(accent=True) == "bell" and bells == [1]


def test_with_an_audio_output_the_sound_plays(qapp, monkeypatch):
    bells: list[int] = []
    monkeypatch.setattr(QApplication, "beep", staticmethod(lambda: bells.append(1)))
    player = Click()
    player.prepare()
    played: list[bool] = []
    for accent, effect in player.effects.items():
        monkeypatch.setattr(effect, "play", lambda a=accent: played.append(a))
    monkeypatch.setattr(player, "audible", lambda: True)
    assert player.play(accent=True) == "sound"
    assert player.play(accent=False) == "sound"
    assert played == [True, False] and bells == []


def test_no_multimedia_means_the_bell(qapp, monkeypatch):
    # a machine whose QtMultimedia cannot load (no libpulse) still clicks
    monkeypatch.setattr(click_module, "_multimedia", lambda: None)
    bells: list[int] = []
    monkeypatch.setattr(QApplication, "beep", staticmethod(lambda: bells.append(1)))
    player = Click()
    assert not player.audible() and player.effects == {}
    assert player.play(accent=False) == "bell" and bells == [1]


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_nothing_is_loaded_until_the_metronome_is_used(qapp):
    bar = TransportBar()
    assert bar.click.effects == {} and not bar.click._prepared
    bar.metronome_action.setChecked(True)  # switching it on gets the sounds ready
    assert bar.click._prepared


def test_the_downbeat_gets_the_accent(qapp, monkeypatch):
    bar = TransportBar()
    bar.set_timing(120.0, 3, 12.0)  # 3 beats a measure: accents on beats 0, 3, 6
    accents: list[bool] = []
    monkeypatch.setattr(bar.click, "play", lambda accent: accents.append(accent))
    clock = FakeClock()
    bar.clock = clock
    bar.metronome_action.setChecked(True)
    bar.play()
    for _ in range(14):  # 3.5 s at 120 bpm: to beat 7, in half beats
        clock.now += 0.25
        bar.tick()
    assert bar.beat == pytest.approx(7.0)
    assert accents == [True, False, False, True, False, False, True, False]
