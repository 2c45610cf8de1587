"""The station's sound cues, synthesised with numpy (no asset files): countdown beeps,
start and end tones, the course-change cue and an optional steering-gear hum whose
loudness follows the rudder's rate. Each cue can be switched off in the protocol's
``[station]`` table (experiments.station_settings). Without an audio device the
station runs silently and says so (``note``); tests use SDL's dummy audio driver.
"""

from __future__ import annotations

import numpy as np
import pygame

__all__ = ["Sounds", "tone"]

RATE = 44100


def tone(freqs, duration_s: float, volume: float = 0.5, rate: int = RATE) -> np.ndarray:
    """A sum of sines (Hz) with 5 ms raised-cosine edges, in [-volume, volume]."""
    t = np.arange(int(duration_s * rate)) / rate
    wave = sum(np.sin(2 * np.pi * f * t) for f in np.atleast_1d(freqs))
    wave = wave / max(np.max(np.abs(wave)), 1e-12)
    edge = min(int(0.005 * rate), t.size // 2)
    if edge:
        ramp = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, edge))
        wave[:edge] *= ramp
        wave[-edge:] *= ramp[::-1]
    return volume * wave


def _sequence(parts, rate: int = RATE) -> np.ndarray:
    return np.concatenate([tone(f, d, v, rate) if f else np.zeros(int(d * rate))
                           for f, d, v in parts])


CUES = {
    "countdown": [(880.0, 0.12, 0.5)],
    "start": [(1320.0, 0.40, 0.6)],
    "end": [(988.0, 0.18, 0.5), (0, 0.05, 0), (659.0, 0.30, 0.5)],
    "course_change": [(660.0, 0.10, 0.6), (0, 0.08, 0), (660.0, 0.10, 0.6), (0, 0.08, 0),
                      (880.0, 0.25, 0.6)],
}
_CUE_SETTING = {"countdown": "countdown", "start": "start_end", "end": "start_end",
                "course_change": "course_change"}


NO_DEVICE = "no audio device"
"""How the note of a station without an audio device begins (the status line shows it)."""


class Sounds:
    """The cues of one station session; every method is a no-op when silent."""

    @property
    def no_device(self) -> bool:
        """Silent because no audio device opened (not because the protocol said so)."""
        return not self.available and bool(self.note) and self.note.startswith(NO_DEVICE)

    def __init__(self, settings):
        self.settings = settings
        self.available, self.note = False, None
        self._sounds: dict[str, pygame.mixer.Sound] = {}
        self._hum = self._hum_channel = None
        if not settings.sound:
            self.note = "sound switched off in the protocol"
            return
        try:
            if not pygame.mixer.get_init():
                pygame.mixer.init(frequency=RATE, size=-16, channels=1, buffer=512)
            rate, _, channels = pygame.mixer.get_init()
        except pygame.error as exc:
            self.note = f"{NO_DEVICE} ({exc}): the station runs silently"
            return
        self.available = True
        for name, parts in CUES.items():
            self._sounds[name] = self._make(_sequence(parts, rate), channels)
        if settings.plays("gear_hum"):
            hum = tone([110.0, 220.0, 330.0], 1.0, 0.35, rate)
            self._hum = self._make(hum, channels)

    @staticmethod
    def _make(wave: np.ndarray, channels: int) -> "pygame.mixer.Sound":
        pcm = np.round(wave * 32767).astype(np.int16)
        if channels > 1:
            pcm = np.repeat(pcm[:, None], channels, axis=1)
        return pygame.sndarray.make_sound(np.ascontiguousarray(pcm))

    def play(self, cue: str) -> None:
        """Play ``countdown``, ``start``, ``end`` or ``course_change`` if switched on."""
        if self.available and self.settings.plays(_CUE_SETTING[cue]):
            self._sounds[cue].play()

    def hum(self, level: float) -> None:
        """The steering-gear hum at ``level`` in [0, 1] (0 stops it)."""
        if self._hum is None:
            return
        if level <= 0:
            if self._hum_channel is not None:
                self._hum_channel.stop()
                self._hum_channel = None
            return
        if self._hum_channel is None or not self._hum_channel.get_busy():
            self._hum_channel = self._hum.play(loops=-1)
        if self._hum_channel is not None:
            self._hum_channel.set_volume(min(1.0, level))

    def stop(self) -> None:
        if self.available:
            pygame.mixer.stop()
