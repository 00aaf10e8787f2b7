"""WAV files in: their header, and their samples as `Block`s read a block at a time."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import soundfile

from earshot.audio.block import Block

WAV_CONTAINERS = frozenset({"WAV", "WAVEX", "RF64"})
WAV_SUBTYPES = frozenset({"PCM_16", "PCM_24", "PCM_32", "FLOAT"})


class WavError(ValueError):
    """A WAV file that cannot be read, or is not one of the supported kinds."""

    def __init__(self, path: Path, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(f"{path}: {problem}")


@dataclass(frozen=True)
class WavInfo:
    """What a WAV header says: rate, length, channels and sample encoding (e.g. PCM_24)."""

    sample_rate_hz: int
    frames: int
    channels: int
    subtype: str

    @property
    def duration_s(self) -> float:
        """Length of the recording in seconds."""
        return self.frames / self.sample_rate_hz


def wav_info(path: Path) -> WavInfo:
    """Read the header of the WAV file at `path`.

    Accepts 16/24/32-bit PCM and 32-bit float in a WAV, WAVE_FORMAT_EXTENSIBLE or RF64
    container; raises `WavError` for anything else or a file that cannot be read.
    """
    try:
        info = soundfile.info(str(path))
    except (RuntimeError, OSError) as error:
        raise WavError(path, f"is not a readable WAV file ({_libsndfile_reason(error)})") from error
    if info.format not in WAV_CONTAINERS:
        raise WavError(path, f"is a {info.format} file, not a WAV file")
    if info.subtype not in WAV_SUBTYPES:
        supported = ", ".join(sorted(WAV_SUBTYPES))
        raise WavError(path, f"holds {info.subtype} samples; supported are {supported}")
    return WavInfo(int(info.samplerate), int(info.frames), int(info.channels), str(info.subtype))


def wav_blocks(
    path: Path,
    start_s: float,
    frames_per_block: int,
    first_frame: int = 0,
    last_frame: int | None = None,
) -> Iterator[Block]:
    """Yield frames `first_frame` to `last_frame` (exclusive; default the end) as Blocks.

    `start_s` is the robot-clock time of the file's frame 0, so a block starting at frame
    n starts at `start_s + n / rate`. Each block holds `frames_per_block` frames, the last
    one possibly fewer. Samples are float32 at full scale ±1.0. Raises `WavError` if the
    file cannot be read, `ValueError` for a frame range outside the file.
    """
    info = wav_info(path)
    end_frame = info.frames if last_frame is None else last_frame
    if frames_per_block < 1:
        raise ValueError(f"frames_per_block must be >= 1, got {frames_per_block}")
    if not 0 <= first_frame <= end_frame <= info.frames:
        raise ValueError(
            f"frames {first_frame}..{end_frame} are not within the {info.frames} frames of {path}"
        )
    return _read_blocks(path, info, start_s, frames_per_block, first_frame, end_frame)


def _read_blocks(
    path: Path,
    info: WavInfo,
    start_s: float,
    frames_per_block: int,
    first_frame: int,
    end_frame: int,
) -> Iterator[Block]:
    """Read `[first_frame, end_frame)` of the file a block at a time."""
    try:
        with soundfile.SoundFile(str(path)) as wav:
            wav.seek(first_frame)
            frame = first_frame
            while frame < end_frame:
                wanted = min(frames_per_block, end_frame - frame)
                samples = wav.read(wanted, dtype="float32", always_2d=True)
                if samples.shape[0] < wanted:
                    raise WavError(path, f"ends after {frame + samples.shape[0]} frames")
                yield Block(
                    np.ascontiguousarray(samples.T),
                    float(info.sample_rate_hz),
                    start_s + frame / info.sample_rate_hz,
                )
                frame += wanted
    except (RuntimeError, OSError) as error:
        raise WavError(path, f"cannot be read ({_libsndfile_reason(error)})") from error


def _libsndfile_reason(error: Exception) -> str:
    """Return the most specific reason libsndfile (or the OS) gives for `error`."""
    reason = getattr(error, "error_string", "") or str(error)
    return " ".join(str(reason).split()).rstrip(".")
