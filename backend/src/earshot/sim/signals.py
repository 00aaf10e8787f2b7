"""Source signals a rescue robot may hear: noise, a voice, knocking, a whistle, a beeper.

Every generator takes the sample rate, the duration and a seeded
`numpy.random.Generator` (so the same seed gives the same signal) and returns float64
samples at unit RMS *while active*. A signal is active where it is not exactly zero:
pauses between syllables, knocks and beeps are exact zeros, and the RMS is taken over
the other samples only, so a source's level does not depend on how much it pauses.
`SIGNAL_KINDS` picks a generator by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import scipy.signal

FloatArray = npt.NDArray[np.float64]
SignalGenerator = Callable[[float, float, np.random.Generator], FloatArray]

VOWEL_FORMANTS_HZ: dict[str, tuple[float, float, float]] = {
    "a": (730.0, 1090.0, 2440.0),
    "e": (530.0, 1840.0, 2480.0),
    "i": (270.0, 2290.0, 3010.0),
    "o": (570.0, 840.0, 2410.0),
    "u": (300.0, 870.0, 2240.0),
}
"""First three formants of five vowels (Peterson & Barney's adult male averages)."""

FORMANT_BANDWIDTHS_HZ = (80.0, 100.0, 140.0)


def broadband(sample_rate_hz: float, duration_s: float, rng: np.random.Generator) -> FloatArray:
    """Make white Gaussian noise over the whole band, never pausing."""
    return _unit_rms_while_active(rng.standard_normal(_frame_count(sample_rate_hz, duration_s)))


def voice(sample_rate_hz: float, duration_s: float, rng: np.random.Generator) -> FloatArray:
    """Make a synthetic voice calling out: vowel syllables about 4 a second, in phrases.

    A glottal pulse train whose f0 wanders between 90 and 250 Hz (with a little breath
    noise) is shaped by the three formant resonators of each syllable's vowel. Phrases
    of 3–8 syllables are separated by pauses of 0.3–0.8 s.
    """
    frames = _frame_count(sample_rate_hz, duration_s)
    excitation = _glottal_excitation(frames, sample_rate_hz, rng)
    output = np.zeros(frames)
    preroll = round(0.03 * sample_rate_hz)
    vowels = list(VOWEL_FORMANTS_HZ)
    for start, length in _syllables(frames, sample_rate_hz, rng):
        formants_hz = VOWEL_FORMANTS_HZ[vowels[int(rng.integers(len(vowels)))]]
        sos = _formant_sos(formants_hz, sample_rate_hz)
        first = max(0, start - preroll)
        shaped = scipy.signal.sosfilt(sos, excitation[first : start + length])[start - first :]
        output[start : start + length] = shaped * scipy.signal.windows.tukey(shaped.size, 0.5)
    return _unit_rms_while_active(output)


def knocking(sample_rate_hz: float, duration_s: float, rng: np.random.Generator) -> FloatArray:
    """Make someone knocking on a pipe or a door: 2–4 impulsive knocks a second.

    Each knock is a short noise burst (1–4 ms) exciting the same three damped
    resonances of the knocked object (300–2500 Hz, decay times 5–25 ms); a knock rings
    until its slowest resonance has decayed by 60 dB, and is silent after that.
    """
    frames = _frame_count(sample_rate_hz, duration_s)
    resonance_hz = rng.uniform(300.0, 2500.0, size=3)
    decay_s = rng.uniform(0.005, 0.025, size=3)
    ring_s = math.log(1000.0) * float(decay_s.max())
    t_s = np.arange(round(ring_s * sample_rate_hz)) / sample_rate_hz
    ringing = np.exp(-t_s / decay_s[:, np.newaxis]) * np.sin(
        2 * math.pi * resonance_hz[:, np.newaxis] * t_s
    )
    output = np.zeros(frames)
    strike_s = rng.uniform(0.0, 0.2)
    while strike_s < duration_s:
        burst = rng.standard_normal(max(2, round(rng.uniform(0.001, 0.004) * sample_rate_hz)))
        response = rng.uniform(0.5, 1.0, size=3) @ ringing
        knock = scipy.signal.fftconvolve(burst * np.hanning(burst.size), response)[: t_s.size]
        start = round(strike_s * sample_rate_hz)
        end = min(frames, start + knock.size)
        output[start:end] += knock[: end - start]
        strike_s += 1.0 / rng.uniform(2.0, 4.0)
    return _unit_rms_while_active(output)


def whistle(sample_rate_hz: float, duration_s: float, rng: np.random.Generator) -> FloatArray:
    """Make a whistled tone gliding between 1.5 and 3 kHz, with a 4.5–7 Hz vibrato."""
    frames = _frame_count(sample_rate_hz, duration_s)
    t_s = np.arange(frames) / sample_rate_hz
    knots_s = np.cumsum(rng.uniform(0.25, 0.8, size=int(duration_s / 0.25) + 2)) - 0.25
    glide_hz = np.interp(t_s, knots_s, rng.uniform(1600.0, 2900.0, size=knots_s.size))
    vibrato_hz = rng.uniform(20.0, 60.0) * np.sin(
        2 * math.pi * rng.uniform(4.5, 7.0) * t_s + rng.uniform(0.0, 2 * math.pi)
    )
    frequency_hz = np.clip(glide_hz + vibrato_hz, 1500.0, 3000.0)
    phase_rad = 2 * math.pi * np.cumsum(frequency_hz) / sample_rate_hz + rng.uniform(0, 2 * math.pi)
    return _unit_rms_while_active(np.sin(phase_rad))


def beeper(
    sample_rate_hz: float,
    duration_s: float,
    rng: np.random.Generator,
    tone_hz: float = 3200.0,
    on_s: float = 0.4,
    off_s: float = 0.6,
) -> FloatArray:
    """Make a rescue beacon: a pure tone, on for `on_s` then off for `off_s`, starting on.

    Each beep has 2 ms raised-cosine edges, so its spectrum stays narrow around the tone.
    """
    frames = _frame_count(sample_rate_hz, duration_s)
    t_s = np.arange(frames) / sample_rate_hz
    into_beep_s = np.mod(t_s, on_s + off_s)
    edge = np.clip(np.minimum(into_beep_s, on_s - into_beep_s) / 0.002, 0.0, 1.0)
    gate = 0.5 - 0.5 * np.cos(math.pi * edge)
    tone = np.sin(2 * math.pi * tone_hz * t_s + rng.uniform(0.0, 2 * math.pi))
    return _unit_rms_while_active(gate * tone)


SIGNAL_KINDS: dict[str, SignalGenerator] = {
    "broadband": broadband,
    "voice": voice,
    "knocking": knocking,
    "whistle": whistle,
    "beeper": beeper,
}
"""Every source signal by name: what a scenario's `kind` selects."""


def _frame_count(sample_rate_hz: float, duration_s: float) -> int:
    frames = round(sample_rate_hz * duration_s)
    if frames < 1:
        raise ValueError(f"{duration_s} s at {sample_rate_hz} Hz holds no sample")
    return frames


def _unit_rms_while_active(samples: FloatArray) -> FloatArray:
    active = samples[samples != 0.0]
    if active.size == 0:
        return samples
    scaled: FloatArray = samples / math.sqrt(float(np.mean(active**2)))
    return scaled


def _glottal_excitation(frames: int, sample_rate_hz: float, rng: np.random.Generator) -> FloatArray:
    """Make glottal pulses at a wandering f0, low-passed like glottal flow, with breath noise."""
    knots_s = np.arange(0.0, frames / sample_rate_hz + 0.2, 0.1)
    wander = scipy.signal.lfilter([1.0], [1.0, -0.9], rng.normal(0.0, 0.05, size=knots_s.size))
    f0_knots_hz = rng.uniform(100.0, 200.0) * np.exp(wander)
    t_s = np.arange(frames) / sample_rate_hz
    f0_hz = np.clip(np.interp(t_s, knots_s, f0_knots_hz), 90.0, 250.0)
    cycles = np.floor(np.cumsum(f0_hz) / sample_rate_hz)
    pulses = np.r_[0.0, np.diff(cycles)] + 0.01 * rng.standard_normal(frames)
    pole = math.exp(-2 * math.pi * 200.0 / sample_rate_hz)
    glottal_flow: FloatArray = scipy.signal.lfilter(
        [1.0, -1.0], np.polymul([1, -pole], [1, -pole]), pulses
    )
    return glottal_flow


def _syllables(
    frames: int, sample_rate_hz: float, rng: np.random.Generator
) -> list[tuple[int, int]]:
    """Schedule the syllables: (start, length) in samples of each that fits in the signal."""
    syllables: list[tuple[int, int]] = []
    t_s = rng.uniform(0.0, 0.2)
    duration_s = frames / sample_rate_hz
    while t_s < duration_s:
        for _ in range(int(rng.integers(3, 9))):
            length_s = rng.uniform(0.12, 0.22)
            start, length = round(t_s * sample_rate_hz), round(length_s * sample_rate_hz)
            if start + length > frames:
                return syllables
            syllables.append((start, length))
            t_s += length_s + rng.uniform(0.02, 0.08)
        t_s += rng.uniform(0.3, 0.8)
    return syllables


def _formant_sos(formants_hz: tuple[float, ...], sample_rate_hz: float) -> FloatArray:
    """Design a cascade of two-pole resonators, one per formant, each of unit gain at 0 Hz."""
    rows = []
    for formant_hz, bandwidth_hz in zip(formants_hz, FORMANT_BANDWIDTHS_HZ, strict=True):
        radius = math.exp(-math.pi * bandwidth_hz / sample_rate_hz)
        a1 = -2.0 * radius * math.cos(2 * math.pi * formant_hz / sample_rate_hz)
        a2 = radius * radius
        rows.append([1.0 + a1 + a2, 0.0, 0.0, 1.0, a1, a2])
    return np.array(rows)
