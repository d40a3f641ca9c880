"""Write the metronome's clicks, resources/click-accent.wav and resources/click.wav.

A click is a 40 ms sine burst with a 1 ms attack and an exponential decay
(time constant 6 ms), 16-bit mono at 44.1 kHz: 1,760 Hz on the downbeat,
1,320 Hz on the other beats (a fifth apart). Run from the repository root:
    .venv/bin/python tools/make_clicks.py
"""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np

RATE = 44_100
SECONDS = 0.040
ATTACK = 0.001
DECAY = 0.006
PEAK = 0.8  # of full scale
RESOURCES = Path(__file__).resolve().parents[1] / "resources"


def click(frequency: float) -> np.ndarray:
    """The click's samples, int16."""
    t = np.arange(int(RATE * SECONDS)) / RATE
    envelope = np.minimum(t / ATTACK, 1.0) * np.exp(-np.maximum(t - ATTACK, 0.0) / DECAY)
    return np.round(PEAK * 32767 * envelope * np.sin(2 * np.pi * frequency * t)).astype("<i2")


def write(path: Path, samples: np.ndarray) -> None:
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(RATE)
        out.writeframes(samples.tobytes())


def main() -> None:
    write(RESOURCES / "click-accent.wav", click(1760.0))
    write(RESOURCES / "click.wav", click(1320.0))


if __name__ == "__main__":
    main()
