"""The one unit of audio that flows from every producer into delay estimation."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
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


def rechunk(blocks: Iterable[Block], frames_per_chunk: int) -> Iterator[Block]:
    """Regroup a stream of blocks into blocks of exactly `frames_per_chunk` frames.

    Blocks must follow each other without gaps (each starts where the previous one
    ended, within half a sample); a gap starts a new run and the partial chunk before
    it is dropped, as is the partial chunk at the end of the stream.
    """
    if frames_per_chunk < 1:
        raise ValueError(f"frames_per_chunk must be >= 1, got {frames_per_chunk}")
    pending: list[Samples] = []
    pending_frames = 0
    pending_start_s = 0.0
    rate_hz = 0.0
    for block in blocks:
        contiguous = (
            pending_frames > 0
            and block.sample_rate_hz == rate_hz
            and abs(block.start_s - (pending_start_s + pending_frames / rate_hz)) < 0.5 / rate_hz
        )
        if not contiguous:
            pending, pending_frames = [], 0
            pending_start_s, rate_hz = block.start_s, block.sample_rate_hz
        pending.append(block.samples)
        pending_frames += block.frames
        if pending_frames < frames_per_chunk:
            continue
        joined = np.concatenate(pending, axis=1)
        whole = (pending_frames // frames_per_chunk) * frames_per_chunk
        for first in range(0, whole, frames_per_chunk):
            yield Block(
                np.ascontiguousarray(joined[:, first : first + frames_per_chunk]),
                rate_hz,
                pending_start_s + first / rate_hz,
            )
        rest = joined[:, whole:]
        pending = [rest] if rest.shape[1] else []
        pending_start_s += whole / rate_hz
        pending_frames -= whole
