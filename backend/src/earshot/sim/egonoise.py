"""The robot's own noise (ego-noise): its cooling fan's hum, and its motors while it drives.

Both generators take the sample rate, the duration and a seeded `numpy.random.Generator`
and return float64 samples at unit RMS, like `sim.signals`; the mission places them at
one point of the robot's body and scales them to the scenario's levels.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import scipy.signal

FloatArray = npt.NDArray[np.float64]

FAN_TOP_HZ = 4000.0
"""The fan's hum has harmonics of its blade-pass frequency up to here."""


def fan_hum(
    sample_rate_hz: float, duration_s: float, rng: np.random.Generator, blade_pass_hz: float
) -> FloatArray:
    """Make a cooling fan: blade-pass tone and harmonics over turbulent airflow noise.

    Harmonic k of `blade_pass_hz` (up to `FAN_TOP_HZ`) has amplitude 1/k; the fan's speed
    wanders by about 0.5 % over a second or so. The airflow is white noise low-passed
    at 800 Hz, carrying as much power as the tones.
    """
    frames = round(sample_rate_hz * duration_s)
    t_s = np.arange(frames) / sample_rate_hz
    speed = 1.0 + 0.005 * _slow_wander(t_s, rng, knot_s=0.5)
    cycles = np.cumsum(blade_pass_hz * speed) / sample_rate_hz
    harmonics = np.arange(1, max(1, int(FAN_TOP_HZ // blade_pass_hz)) + 1)
    phases_rad = rng.uniform(0.0, 2 * math.pi, size=harmonics.size)
    tones = np.zeros(frames)
    for harmonic, phase_rad in zip(harmonics, phases_rad, strict=True):
        tones += np.sin(2 * math.pi * harmonic * cycles + phase_rad) / harmonic
    airflow = scipy.signal.sosfilt(
        scipy.signal.butter(1, 800.0, fs=sample_rate_hz, output="sos"), rng.standard_normal(frames)
    )
    return _unit_rms(_unit_rms(tones) + _unit_rms(airflow))


def motor_noise(sample_rate_hz: float, duration_s: float, rng: np.random.Generator) -> FloatArray:
    """Make drive motors and gearboxes under way: broadband noise with a gear whine.

    Brush and track noise is white noise band-passed to 100 Hz – 6 kHz, its loudness
    fluctuating by about 30 % a few times a second (the tracks on the floor); the whine
    is a gear-mesh tone between 700 and 1400 Hz, wandering by 3 %, with its second
    harmonic. The whine carries a third of the power.
    """
    frames = round(sample_rate_hz * duration_s)
    t_s = np.arange(frames) / sample_rate_hz
    band = scipy.signal.butter(2, (100.0, 6000.0), "bandpass", fs=sample_rate_hz, output="sos")
    rumble = scipy.signal.sosfilt(band, rng.standard_normal(frames))
    rumble *= 1.0 + 0.3 * _slow_wander(t_s, rng, knot_s=0.15)
    mesh_hz = rng.uniform(700.0, 1400.0) * (1.0 + 0.03 * _slow_wander(t_s, rng, knot_s=0.8))
    cycles = np.cumsum(mesh_hz) / sample_rate_hz
    whine = np.sin(2 * math.pi * cycles) + 0.5 * np.sin(4 * math.pi * cycles + rng.uniform(0, 6))
    return _unit_rms(math.sqrt(2.0) * _unit_rms(rumble) + _unit_rms(whine))


def _slow_wander(t_s: FloatArray, rng: np.random.Generator, knot_s: float) -> FloatArray:
    """A smooth random curve between about -1 and 1, changing over `knot_s` seconds."""
    knots_s = np.arange(0.0, (t_s[-1] if t_s.size else 0.0) + 2 * knot_s, knot_s)
    wander: FloatArray = np.interp(t_s, knots_s, rng.uniform(-1.0, 1.0, size=knots_s.size))
    return wander


def _unit_rms(samples: FloatArray) -> FloatArray:
    rms = math.sqrt(float(np.mean(samples**2)))
    scaled: FloatArray = samples / rms if rms > 0 else samples
    return scaled
