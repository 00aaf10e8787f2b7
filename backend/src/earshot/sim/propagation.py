"""How sound gets from a source to a microphone: the direct path, or a room's impulse response.

A `Propagation` gives, for one source and many microphone positions, one `Response` per
microphone: a causal filter from the source's signal (unit level at 1 m) to what that
microphone receives. The free field has only the direct path (`FreeField`); a
reverberant room (`sim.rooms`) has an impulse response with every echo.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt
import scipy.signal

from earshot.sim.freefield import fractional_delay

FloatArray = npt.NDArray[np.float64]
Point3 = tuple[float, float, float]
"""A place in the room: x and y in the map frame, and the height above the floor, metres."""

EDGE_FRAMES = 512
"""Extra signal kept around a slice, so that cutting it leaves no trace in what is heard."""


class Response(Protocol):
    """A causal filter from a source's signal to one microphone."""

    @property
    def history_frames(self) -> int:
        """How many samples of the past the output at any time depends on."""
        ...

    def apply(self, signal: FloatArray) -> FloatArray:
        """Filter `signal` (time 0 = emission); return as many samples, zero before it starts."""
        ...


class Propagation(Protocol):
    """The acoustics of a place: one response per microphone for a source."""

    def responses(self, source_m: Point3, mic_positions_m: FloatArray) -> Sequence[Response]:
        """The responses from a source at `source_m` to each of (n, 3) microphone positions.

        Positions are (x, y, height above the floor), metres.
        """
        ...


@dataclass(frozen=True)
class DirectPath:
    """The free field to one microphone: a delay of r/c in samples and a gain of 1/r."""

    delay_samples: float
    gain: float

    @property
    def history_frames(self) -> int:
        """The delay, rounded up, and a margin for the fractional delay's sinc tails."""
        return math.ceil(self.delay_samples) + EDGE_FRAMES

    def apply(self, signal: FloatArray) -> FloatArray:
        """Delay the signal by a fractional number of samples and weaken it by 1/r."""
        heard: FloatArray = self.gain * fractional_delay(signal, self.delay_samples)
        return heard


@dataclass(frozen=True, eq=False)
class ImpulseResponse:
    """A measured or simulated impulse response to one microphone, sample 0 at emission."""

    samples: FloatArray

    @property
    def history_frames(self) -> int:
        """The length of the impulse response."""
        return int(self.samples.size)

    def apply(self, signal: FloatArray) -> FloatArray:
        """Convolve the signal with the impulse response, keeping the signal's length."""
        heard: FloatArray = scipy.signal.fftconvolve(signal, self.samples)[: signal.size]
        return heard


@dataclass(frozen=True)
class FreeField:
    """No walls and no echoes: every microphone hears the direct path only."""

    sample_rate_hz: float
    speed_of_sound_m_s: float

    def responses(self, source_m: Point3, mic_positions_m: FloatArray) -> list[DirectPath]:
        """The direct path from the source to each microphone: delay r/c, gain 1/r.

        r is the distance in space: a victim lying lower than the microphones is heard
        from below, at a delay between them a little nearer the broadside's.
        """
        offsets_m = np.asarray(mic_positions_m, dtype=np.float64).reshape(-1, 3) - source_m
        # hypot of hypot: at one height, the plane's distance to the last bit.
        distances_m = np.hypot(np.hypot(offsets_m[:, 0], offsets_m[:, 1]), offsets_m[:, 2])
        if np.any(distances_m <= 0.0):
            raise ValueError(f"a source at {source_m} stands on a microphone")
        return [
            DirectPath(float(r_m) / self.speed_of_sound_m_s * self.sample_rate_hz, 1.0 / float(r_m))
            for r_m in distances_m
        ]
