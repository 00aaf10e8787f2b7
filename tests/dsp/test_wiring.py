"""The wiring evidence against exact synthetic pairs: delays, polarity, silence, hum."""

import math

import numpy as np
import pytest

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.spectra import FrameLayout
from earshot.dsp.wiring import COHERENT_BINS_MIN, WIRING_BAND_LOW_HZ, WiringEvidence
from earshot.params import Parameters
from earshot.sim.freefield import fractional_delay

RATE_HZ = 48000.0
SPEED_M_S = 343.0
SECONDS = 2.0


def _pair(spacing_m: float = 0.2) -> PairGeometry:
    return PairGeometry(spacing_m, 0.0, (0.0, 0.0), RATE_HZ, SPEED_M_S)


LAYOUT = FrameLayout.for_rate(RATE_HZ, Parameters(band_low_hz=WIRING_BAND_LOW_HZ))


def _evidence(samples: np.ndarray, pair: PairGeometry) -> WiringEvidence:
    evidence = WiringEvidence(LAYOUT, pair)
    half = samples.shape[1] // 2  # two blocks, as a recording is read
    evidence.add(samples[:, :half].astype(np.float32))
    evidence.add(samples[:, half:].astype(np.float32))
    return evidence


def _delayed_noise(lag_samples: float, rng: np.random.Generator) -> np.ndarray:
    frames = int(SECONDS * RATE_HZ)
    noise = rng.standard_normal(frames) * 0.1
    return np.stack([noise, fractional_delay(noise, lag_samples)])


@pytest.mark.parametrize("share_of_max_lag", [-1.0, -0.5, 0.0, 0.3, 1.0])
def test_a_pair_wired_right_leans_positive_from_every_direction(share_of_max_lag: float) -> None:
    pair = _pair()
    lag = share_of_max_lag * pair.max_lag_samples
    samples = _delayed_noise(lag, np.random.default_rng(1))
    right = _evidence(samples, pair).polarity_lean()
    inverted = _evidence(samples * np.array([[1.0], [-1.0]]), pair).polarity_lean()
    assert right is not None
    assert inverted is not None
    # One sound alone: every bin below c/4d is coherent, its phase −ω·lag, and the lean
    # is the bins' mean cosine, positive whatever the lag (the phase stays within ±π/2).
    below = LAYOUT.band_frequencies_hz < SPEED_M_S / (4 * pair.spacing_m)
    omega = 2 * math.pi * LAYOUT.band_frequencies_hz[below] / RATE_HZ
    assert right.coherent_bins == int(below.sum()) >= COHERENT_BINS_MIN
    assert right.lean == pytest.approx(float(np.cos(omega * lag).mean()), abs=0.01)
    assert right.lean > 0.5
    assert inverted.lean == pytest.approx(-right.lean, abs=1e-9)
    assert inverted.coherent_bins == right.coherent_bins


@pytest.mark.parametrize("hum_hz", [100.0, 350.0])
def test_unrelated_noise_and_a_hum_cannot_pass_for_the_wiring(hum_hz: float) -> None:
    rng = np.random.default_rng(2)
    frames = int(SECONDS * RATE_HZ)
    t = np.arange(frames) / RATE_HZ
    sound = _delayed_noise(5.0, rng)
    for amplitude in [0.01, 0.1, 1.0]:
        # A steady hum heard in opposite phase (a room can do that to a tone), from 16 dB
        # below a noise's level in the band to 30 dB above it: over unrelated noise it
        # tells nothing, beside a sound the pair hears it does not turn the lean over.
        hum = amplitude * np.sin(2 * math.pi * hum_hz * t)
        opposite = np.stack([hum, -hum])
        alone = rng.standard_normal((2, frames)) * 0.1 + opposite
        assert _evidence(alone, _pair()).polarity_lean() is None
        beside = _evidence(sound + opposite, _pair()).polarity_lean()
        assert beside is not None
        assert beside.lean > 0.5
    assert _evidence(rng.standard_normal((2, frames)), _pair()).polarity_lean() is None


def test_no_window_no_bin_below_a_quarter_wave_or_silence_tells_nothing() -> None:
    pair = _pair()
    short = np.zeros((2, 100))
    assert _evidence(short, pair).polarity_lean() is None
    assert _evidence(short, pair).level_difference_db() is None
    silence = np.zeros((2, int(SECONDS * RATE_HZ)))
    assert _evidence(silence, pair).polarity_lean() is None
    assert _evidence(silence, pair).level_difference_db() is None
    # 1.5 m apart, c/4d is 57 Hz: the band (from 50 Hz) has too few bins below it.
    samples = _delayed_noise(10.0, np.random.default_rng(3))
    assert _evidence(samples, _pair(1.5)).polarity_lean() is None


def test_the_level_difference_is_channel_1_less_channel_0_in_db() -> None:
    pair = _pair()
    samples = _delayed_noise(3.0, np.random.default_rng(4))
    quieter = samples * np.array([[1.0], [0.05]])
    assert _evidence(quieter, pair).level_difference_db() == pytest.approx(
        20 * math.log10(0.05), abs=0.05
    )
    louder = samples * np.array([[0.1], [1.0]])
    assert _evidence(louder, pair).level_difference_db() == pytest.approx(20.0, abs=0.05)
    dead = samples * np.array([[1.0], [0.0]])
    assert _evidence(dead, pair).level_difference_db() == -math.inf
    assert _evidence(samples * np.array([[0.0], [1.0]]), pair).level_difference_db() == math.inf
