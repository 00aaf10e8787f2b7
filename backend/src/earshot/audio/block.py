"""The one unit of audio that flows from every producer into delay estimation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Samples = npt.NDArray[np.float32]


@dataclass(frozen=True)
class Block:
    """A run of contiguous multichannel samples.

    `samples` is float32, shaped (channels, frames), full scale ±1.0; channel i is
    microphone i. `start_s` is the robot-clock time of the first sample.
    """

    samples: Samples
    sample_rate_hz: float
    start_s: float

    def __post_init__(self) -> None:
        if self.samples.ndim != 2:
            raise ValueError(
                f"Block samples must be 2-D (channels, frames), got {self.samples.shape}"
            )
        if self.samples.dtype != np.float32:
            raise ValueError(f"Block samples must be float32, got {self.samples.dtype}")
        if not self.sample_rate_hz > 0:
            raise ValueError(f"sample rate must be positive, got {self.sample_rate_hz}")

    @property
    def channels(self) -> int:
        """Number of channels (microphones)."""
        return int(self.samples.shape[0])

    @property
    def frames(self) -> int:
        """Number of samples per channel."""
        return int(self.samples.shape[1])

    @property
    def duration_s(self) -> float:
        """Length of the block in seconds."""
        return self.frames / self.sample_rate_hz

    @property
    def end_s(self) -> float:
        """Robot-clock time just after the last sample."""
        return self.start_s + self.duration_s
