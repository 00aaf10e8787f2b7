"""A recorded sound as a simulated source's signal: real speech, a real knock, a real beacon.

The synthetic signals of `sim.signals` are what the benchmarks are drawn from; a
researcher who wants to know how Earshot hears *this* voice or *this* alarm gives a
scenario's source a sound file instead (`Source.recording`). The file is read once
(its first channel: a source is one point), resampled to the scenario's rate, and
played in a loop from a seeded offset, so that every leg of a mission hears another
part of it, as a `sim.signals` generator draws another stretch of its sound.

A recording's pauses are not exact zeros, as a generator's are; its level is set on
what is sounding: the frames within `ACTIVE_RANGE_DB` of its loudest frame.
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import numpy.typing as npt
import scipy.signal
import soundfile

FloatArray = npt.NDArray[np.float64]

ACTIVE_FRAME_S = 0.02
"""The frames a recording's level is judged in (a syllable's part, a knock's ring)."""

ACTIVE_RANGE_DB = 40.0
"""A frame is sounding when its mean square is within this of the loudest frame's.

A room tone or a recorder's hiss lies 40 dB or more under a voice calling out; counted,
it would lower the RMS of a recording with long pauses and set the voice louder than
the scenario's `level_dbfs` says."""

RESAMPLING_DENOMINATOR_MAX = 1000
"""Rates are resampled by a ratio of integers at most this large (48000/44100 is 160/147)."""


class RecordingError(ValueError):
    """A sound file that cannot be a source's signal; the message names the file and why."""


def recording_frames(path: Path, sample_rate_hz: float) -> FloatArray:
    """The file's first channel at `sample_rate_hz`, at unit RMS while sounding.

    Raises `RecordingError` for a file libsndfile cannot read, or one that holds no
    sound (no samples, or only zeros).
    """
    return _recording_frames(path.resolve(), float(sample_rate_hz)).copy()


def recorded_signal(
    path: Path, sample_rate_hz: float, duration_s: float, rng: np.random.Generator
) -> FloatArray:
    """`duration_s` of the recording at `sample_rate_hz`, looped from a random offset.

    The offset is drawn from `rng`, a frame of the recording each as likely, so that the
    same seed gives the same signal; the level is `recording_frames`'.
    """
    frames = _recording_frames(path.resolve(), float(sample_rate_hz))
    wanted = round(duration_s * sample_rate_hz)
    if wanted < 1:
        raise ValueError(f"{duration_s} s at {sample_rate_hz} Hz holds no sample")
    offset = int(rng.integers(frames.size))
    indices = (offset + np.arange(wanted)) % frames.size
    signal: FloatArray = frames[indices]
    return signal


def check_recording(path: Path, sample_rate_hz: float) -> None:
    """Raise `RecordingError` if the file cannot be a source's signal at `sample_rate_hz`.

    It is read, resampled and levelled here, once: a file that is no sound, or holds
    none, is refused where the scenario names it, and the mission's legs play the copy
    kept (`recorded_signal`).
    """
    _recording_frames(path.resolve(), float(sample_rate_hz))


@functools.lru_cache(maxsize=16)
def _recording_frames(path: Path, sample_rate_hz: float) -> FloatArray:
    """Read, take the first channel, resample and scale; kept for the mission's legs."""
    mono, file_rate_hz = _first_channel(path)
    if mono.size == 0:
        raise RecordingError(f"{path}: holds no samples")
    if file_rate_hz != sample_rate_hz:
        ratio = Fraction(sample_rate_hz / file_rate_hz).limit_denominator(
            RESAMPLING_DENOMINATOR_MAX
        )
        mono = scipy.signal.resample_poly(mono, ratio.numerator, ratio.denominator)
    level = _sounding_rms(mono, sample_rate_hz)
    if level == 0.0:
        raise RecordingError(f"{path}: holds only silence")
    scaled: FloatArray = mono / level
    scaled.setflags(write=False)
    return scaled


def _sounding_rms(samples: FloatArray, sample_rate_hz: float) -> float:
    """The RMS over the frames within `ACTIVE_RANGE_DB` of the loudest (0 for silence)."""
    frame = max(1, round(ACTIVE_FRAME_S * sample_rate_hz))
    whole = samples.size // frame
    if whole == 0:
        return math.sqrt(float(np.mean(samples**2)))
    mean_squares = np.mean(samples[: whole * frame].reshape(whole, frame) ** 2, axis=1)
    loudest = float(mean_squares.max())
    if loudest == 0.0:
        return 0.0
    sounding = mean_squares >= loudest * 10.0 ** (-ACTIVE_RANGE_DB / 10.0)
    return math.sqrt(float(mean_squares[sounding].mean()))


def _first_channel(path: Path) -> tuple[FloatArray, float]:
    """The file's first channel as float64, and its rate in Hz."""
    try:
        samples, rate_hz = soundfile.read(str(path), dtype="float64", always_2d=True)
    except (soundfile.LibsndfileError, RuntimeError, OSError) as error:
        raise RecordingError(f"{path}: cannot be read as a sound file ({error})") from error
    first: FloatArray = samples[:, 0]
    return first, float(rate_hz)
