import math

import numpy as np
import pytest
import scipy.signal

from earshot.audio.block import Block
from earshot.dsp.diffuse_field import (
    coherent_to_diffuse_ratio,
    diffuse_cross,
    diffuse_field_coherence,
)
from earshot.dsp.estimator import DelayEstimator
from earshot.dsp.gcc import diffuse_field_weights
from earshot.dsp.geometry import PairGeometry
from earshot.params import Parameters
from earshot.sim.freefield import fractional_delay

RATE_HZ = 48000.0
SPEED_M_S = 343.0


def test_the_weights_are_the_incoherent_share_of_a_diffuse_fields_power() -> None:
    spacing_m = 0.2
    first_zero_hz = SPEED_M_S / (2.0 * spacing_m)  # kd = π: the field is incoherent there
    frequencies = np.array([0.0, first_zero_hz / 2, first_zero_hz, 1.5 * first_zero_hz])
    weights = diffuse_field_weights(diffuse_field_coherence(frequencies, spacing_m, SPEED_M_S))
    kd = 2 * math.pi * frequencies[1:] * spacing_m / SPEED_M_S
    coherence = np.concatenate([[1.0], np.sin(kd) / kd])
    assert weights == pytest.approx(np.sqrt(1 - coherence**2), abs=1e-6)
    assert weights[0] == 0.0  # at 0 Hz the two microphones hear the field alike
    assert weights[1] == pytest.approx(math.sqrt(1 - 4 / math.pi**2), abs=1e-6)
    assert weights[2] == pytest.approx(1.0, abs=1e-6)
    # A closer pair hears the field coherently up to higher frequencies.
    closer = diffuse_field_weights(diffuse_field_coherence(frequencies, spacing_m / 2, SPEED_M_S))
    assert np.all(closer[1:] < weights[1:])


def band_noise(samples: int, rng: np.random.Generator) -> np.ndarray:
    sos = scipy.signal.butter(4, [300.0, 2000.0], btype="bandpass", fs=RATE_HZ, output="sos")
    return scipy.signal.sosfilt(sos, rng.standard_normal(samples))


def source_in_a_diffuse_field(spacing_m: float, direct_to_diffuse_db: float) -> tuple[Block, float]:
    """A source at 3/4 of the pair's largest lag, in a field of 300 plane waves from
    directions spread evenly over the sphere (a room's late sound), both 300–2000 Hz."""
    pair = PairGeometry.from_mics(((0.0, spacing_m / 2), (0.0, -spacing_m / 2)), RATE_HZ, SPEED_M_S)
    rng = np.random.default_rng(7)
    samples = int(RATE_HZ)
    mic0, mic1 = np.zeros(samples), np.zeros(samples)
    for cosine in rng.uniform(-1.0, 1.0, 300):  # even over the sphere: cos θ uniform
        wave = band_noise(samples, rng)
        mic0 += wave
        mic1 += fractional_delay(wave, cosine * pair.max_lag_samples)
    lag = 0.75 * pair.max_lag_samples
    direct = band_noise(samples, rng) * math.sqrt(300) * 10 ** (direct_to_diffuse_db / 20)
    channels = np.stack([mic0 + direct, mic1 + fractional_delay(direct, lag)])
    channels += 1e-3 * np.std(channels) * rng.standard_normal(channels.shape)
    return Block((0.05 * channels / np.std(channels)).astype(np.float32), RATE_HZ, 0.0), lag


@pytest.mark.parametrize("spacing_m", [0.1, 0.2])
@pytest.mark.parametrize("direct_to_diffuse_db", [-3.0, 0.0])
def test_a_diffuse_field_pulls_the_delay_less_towards_the_broadside_weighed_so(
    spacing_m: float, direct_to_diffuse_db: float
) -> None:
    block, lag = source_in_a_diffuse_field(spacing_m, direct_to_diffuse_db)
    pair = PairGeometry.from_mics(((0.0, spacing_m / 2), (0.0, -spacing_m / 2)), RATE_HZ, SPEED_M_S)

    def mean_lag(weighted: bool) -> float:
        params = Parameters(weighting="phat", band_high_hz=2000.0, diffuse_field_weighting=weighted)
        observations = DelayEstimator(pair, params).observe(block)
        assert all(o.peaks for o in observations)
        return float(np.mean([o.peaks[0].lag_samples for o in observations]))

    plain, weighed = mean_lag(False), mean_lag(True)
    assert plain < lag - 0.3  # pulled towards the broadside (lag 0) by the field
    assert plain < weighed < lag + 0.1


@pytest.mark.parametrize("ratio", [0.0, 0.25, 1.0, 4.0])
@pytest.mark.parametrize("phase_rad", [0.0, 1.0, -2.5])
@pytest.mark.parametrize("field_coherence", [0.95, 0.4, -0.2])
def test_the_coherent_to_diffuse_ratio_is_recovered_from_a_bins_coherence(
    ratio: float, phase_rad: float, field_coherence: float
) -> None:
    # A direct sound of power CDR and a field of power 1: Γx = (CDR·e^jφ + Γ)/(CDR + 1).
    measured = (ratio * np.exp(1j * phase_rad) + field_coherence) / (ratio + 1.0)
    coherence = np.array([measured], dtype=np.complex64)
    gamma = np.array([field_coherence])
    assert coherent_to_diffuse_ratio(coherence, gamma)[0] == pytest.approx(ratio, abs=2e-3)
    # The field's part of a cross of power Φ is Φ·Γ/(CDR + 1); what is left has φ.
    power = np.array([[2.0]], dtype=np.float32)
    cross = (power * measured).astype(np.complex64)
    field = diffuse_cross(cross, power, gamma)
    assert field[0, 0] == pytest.approx(2.0 * field_coherence / (ratio + 1.0), abs=2e-3)
    if ratio > 0:
        assert np.angle(cross[0, 0] - field[0, 0]) == pytest.approx(phase_rad, abs=2e-3)


def test_a_bin_of_the_field_alone_is_all_field_and_a_plane_wave_none() -> None:
    gamma = diffuse_field_coherence(np.array([300.0, 900.0]), 0.2, SPEED_M_S)
    assert coherent_to_diffuse_ratio(gamma.astype(np.complex64), gamma) == pytest.approx(
        [0.0, 0.0], abs=1e-4
    )
    plane_wave = np.exp(-1j * np.array([0.3, 2.0])).astype(np.complex64)
    assert np.all(coherent_to_diffuse_ratio(plane_wave, gamma) > 100.0)


@pytest.mark.parametrize("spacing_m", [0.1, 0.2])
def test_taking_the_field_out_of_the_phases_moves_the_delay_back_towards_the_source(
    spacing_m: float,
) -> None:
    # The room is quiet for a second, then the source and its field sound together.
    block, lag = source_in_a_diffuse_field(spacing_m, 0.0)
    quiet = 1e-3 * block.samples[:, : int(RATE_HZ)]
    samples = np.concatenate([quiet, block.samples], axis=1).astype(np.float32)
    pair = PairGeometry.from_mics(((0.0, spacing_m / 2), (0.0, -spacing_m / 2)), RATE_HZ, SPEED_M_S)

    def mean_lag(subtracted: bool) -> float:
        params = Parameters(band_high_hz=2000.0, diffuse_field_subtraction=subtracted)
        observations = DelayEstimator(pair, params).observe(Block(samples, RATE_HZ, 0.0))
        heard = [o.peaks[0].lag_samples for o in observations[4:] if o.peaks]
        assert len(heard) >= 3
        return float(np.mean(heard))

    left_in, taken_out = mean_lag(False), mean_lag(True)
    assert left_in < lag - 0.3  # pulled towards the broadside (lag 0) by the field
    assert abs(taken_out - lag) < abs(left_in - lag) - 0.2
