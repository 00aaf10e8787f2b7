"""Free-field rendering: point sources heard by microphones, with no walls and no echoes.

Each source's sound reaches each microphone after its exact propagation time r/c
(a fractional delay, applied in the frequency domain) and weakened by 1/r spherical
spreading. Independent white sensor noise can be added at a set SNR, and the result is
scaled down, if needed, so that its peaks keep a headroom below full scale.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.fft

from earshot.dsp.spectra import FULL_SCALE_SINE_POWER
from earshot.poses import Pose

FloatArray = npt.NDArray[np.float64]
Float32Array = npt.NDArray[np.float32]

DEFAULT_HEADROOM_DB = 1.0
"""Rendered peaks stay at least this far below full scale (±1.0)."""


@dataclass(frozen=True, eq=False)
class PointSource:
    """A sound source at a fixed place, emitting `signal` from time 0.

    `signal` is sampled at the render's sample rate (see `sim.signals`, unit RMS while
    active). `level_dbfs` is the RMS level of that unit-RMS signal at the reference
    distance of 1 m, in dBFS by AES17 (a full-scale sine is 0 dBFS), the same scale as
    the delay estimator's `energy_dbfs`.
    """

    position_m: tuple[float, float]
    signal: FloatArray
    level_dbfs: float = 0.0

    @property
    def rms_at_1m(self) -> float:
        """RMS amplitude, in full-scale units, of the active signal 1 m from the source."""
        return math.sqrt(FULL_SCALE_SINE_POWER) * math.pow(10.0, self.level_dbfs / 20.0)


def mic_positions_world(pose: Pose, mics_robot_m: npt.ArrayLike) -> FloatArray:
    """Place microphones given in the robot frame (x forward, y left) in the world.

    Takes the robot's pose and the (mics, 2) robot-frame positions; returns their
    (mics, 2) world positions in metres.
    """
    mics = np.asarray(mics_robot_m, dtype=np.float64).reshape(-1, 2)
    cos_yaw, sin_yaw = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    rotation = np.array([[cos_yaw, -sin_yaw], [sin_yaw, cos_yaw]])
    world: FloatArray = mics @ rotation.T + np.array([pose.x_m, pose.y_m])
    return world


def fractional_delay(
    signal: npt.ArrayLike, delay_samples: float, frames: int | None = None
) -> FloatArray:
    """Delay a signal by any real number of samples, exactly for a band-limited signal.

    The delay is a linear phase applied to the spectrum of the signal zero-padded to
    well over its length plus the delay, so the shifted signal never wraps around. A
    negative delay advances the signal; whatever moves before sample 0 is dropped.
    Returns `frames` samples (by default as many as the signal has), zero beyond the
    delayed signal's end.
    """
    samples = np.asarray(signal, dtype=np.float64)
    frames = samples.size if frames is None else frames
    size = scipy.fft.next_fast_len(samples.size + frames + math.ceil(abs(delay_samples)), real=True)
    spectrum = scipy.fft.rfft(samples, size)
    cycles_per_sample = np.arange(spectrum.size) / size
    spectrum *= np.exp(-2j * math.pi * cycles_per_sample * delay_samples)
    delayed: FloatArray = scipy.fft.irfft(spectrum, size)[:frames]
    return delayed


def add_white_noise(samples: FloatArray, snr_db: float, rng: np.random.Generator) -> FloatArray:
    """Add independent white Gaussian noise to every channel of (mics, frames) samples.

    The SNR is the mean power of channel 0 (microphone 0: all sources together, over the
    whole duration) to the noise power of one channel, both over the full band 0 … fs/2.
    A source that pauses is thus louder than the SNR says while it sounds, and a source
    that only fills part of the band has a better SNR inside its band.
    """
    signal_power = float(np.mean(samples[0] ** 2))
    if signal_power == 0.0:
        raise ValueError("microphone 0 hears nothing: there is no signal to set an SNR against")
    noise_rms = math.sqrt(signal_power / 10.0 ** (snr_db / 10.0))
    noisy: FloatArray = samples + noise_rms * rng.standard_normal(samples.shape)
    return noisy


def limit_peaks(samples: FloatArray, headroom_db: float = DEFAULT_HEADROOM_DB) -> FloatArray:
    """Scale all channels down by one gain if needed, so that peaks stay `headroom_db` below ±1.

    One gain for everything keeps the level ratios between microphones and the SNR
    unchanged; samples already inside the headroom are returned as they are.
    """
    ceiling = 10.0 ** (-headroom_db / 20.0)
    peak = float(np.max(np.abs(samples), initial=0.0))
    if peak <= ceiling:
        return samples
    scaled: FloatArray = samples * (ceiling / peak)
    return scaled


def render_free_field(
    sources: Sequence[PointSource],
    mic_positions_m: npt.ArrayLike,
    sample_rate_hz: float,
    duration_s: float,
    speed_of_sound_m_s: float,
    snr_db: float | None = None,
    rng: np.random.Generator | None = None,
    headroom_db: float = DEFAULT_HEADROOM_DB,
) -> Float32Array:
    """Render what each microphone hears of the sources in a free field: float32 (mics, frames).

    Microphone i receives source s as `rms_at_1m · signal(t - r/c) / r`, with r the
    distance between them in metres; the sources add up. With `snr_db`, white noise is
    added as `add_white_noise` defines the SNR (then `rng` is required). Finally
    `limit_peaks` keeps the peaks `headroom_db` below full scale.
    """
    mics = np.asarray(mic_positions_m, dtype=np.float64).reshape(-1, 2)
    frames = round(duration_s * sample_rate_hz)
    received = np.zeros((mics.shape[0], frames))
    for source in sources:
        distances_m = np.hypot(*(mics - np.asarray(source.position_m, dtype=np.float64)).T)
        if np.any(distances_m <= 0.0):
            raise ValueError(f"a source at {source.position_m} stands on a microphone")
        for mic, distance_m in enumerate(distances_m):
            delay_samples = float(distance_m) / speed_of_sound_m_s * sample_rate_hz
            received[mic] += (source.rms_at_1m / distance_m) * fractional_delay(
                source.signal, delay_samples, frames
            )
    if snr_db is not None:
        if rng is None:
            raise ValueError("adding noise at an SNR needs a random generator")
        received = add_white_noise(received, snr_db, rng)
    return limit_peaks(received, headroom_db).astype(np.float32)
