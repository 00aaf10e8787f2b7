import math

import numpy as np
import pytest
import scipy.integrate

from earshot.audio.block import Block
from earshot.dsp.estimator import DelayEstimator
from earshot.dsp.gcc import correlation, steering
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.phase_kernel import (
    frame_votes,
    kernel_moments,
    tone_trough_ratio,
    voting_alpha,
)
from earshot.dsp.spectra import FrameLayout
from earshot.params import Parameters

RATE_HZ = 48000.0
PAIR = PairGeometry(0.2, 0.0, (0.0, 0.0), RATE_HZ, 343.0)
K = PAIR.max_integer_lag
LAGS = np.arange(-K, K + 1).astype(np.float64)
OMEGA = 2 * math.pi * FrameLayout.for_rate(RATE_HZ, Parameters()).band_frequencies_hz / RATE_HZ
STEERING = steering(OMEGA, LAGS)
ALPHA = Parameters().phase_kernel_alpha


def phases_of(lag: float, frames: int = 4) -> np.ndarray:
    """A plane wave's bin phases, e^{−jωτ}, in every frame of one window."""
    return np.tile(np.exp(-1j * OMEGA * lag), (1, frames, 1)).astype(np.complex64)


@pytest.mark.parametrize("alpha", [0.0, 0.36, 0.7, 5.0])
def test_the_kernels_moments_under_random_phase_are_its_integrals(alpha: float) -> None:
    def vote(u: float) -> float:
        return 1.0 - math.tanh(alpha * 2.0 * abs(math.sin(u / 2.0)))

    mean = scipy.integrate.quad(vote, 0.0, 2 * math.pi)[0] / (2 * math.pi)
    square = scipy.integrate.quad(lambda u: vote(u) ** 2, 0.0, 2 * math.pi)[0] / (2 * math.pi)
    got_mean, got_variance = kernel_moments(alpha)
    assert got_mean == pytest.approx(mean, abs=1e-6)
    assert got_variance == pytest.approx(square - mean**2, abs=1e-6)


@pytest.mark.parametrize("alpha", [0.36, 0.7, 5.0])
def test_a_tones_evidence_midway_between_its_aliases_is_the_trough_ratio(alpha: float) -> None:
    # One bin (a tone) votes alone: its evidence is periodic in the bin's period, highest
    # at its lag and its aliases, lowest midway, where its phase is opposite.
    tone = int(np.argmin(np.abs(OMEGA * RATE_HZ / (2 * math.pi) - 3200.0)))
    period = 2 * math.pi / OMEGA[tone]
    lags = np.array([4.0, 4.0 + period / 2, 4.0 + period, 4.0 - period / 2])
    weight = np.zeros((1, 4, OMEGA.size), dtype=np.float32)
    weight[..., tone] = 1.0
    phases = np.exp(-1j * OMEGA * 4.0)[np.newaxis, np.newaxis, :].repeat(4, axis=1)
    evidence = frame_votes(
        phases.astype(np.complex128), weight, steering(OMEGA, lags), alpha
    ).evidence(np.array([0.01]))[0]
    assert evidence[2] == pytest.approx(evidence[0], rel=1e-5)  # float32 evidence
    ratio = tone_trough_ratio(alpha)
    assert evidence[1] / evidence[0] == pytest.approx(ratio, rel=1e-5)
    assert evidence[3] / evidence[0] == pytest.approx(ratio, rel=1e-5)
    assert -1.0 < ratio < 0.0


def test_the_plain_correlations_trough_is_minus_its_peak_and_phat_snr_alone_votes() -> None:
    assert tone_trough_ratio(0.0) == -1.0
    assert tone_trough_ratio(0.7) == pytest.approx(-0.364, abs=1e-3)
    assert voting_alpha(Parameters(phase_kernel_alpha=1.2)) == 1.2
    assert voting_alpha(Parameters(weighting="phat", phase_kernel_alpha=1.2)) == 0.0


@pytest.mark.parametrize("lag", [-21.0, -6.0, 0.0, 3.0, 17.0, 27.0])
def test_a_plane_wave_peaks_at_its_lag(lag: float) -> None:
    weight = np.ones((1, 4, OMEGA.size), dtype=np.float32)
    evidence = frame_votes(phases_of(lag), weight, STEERING, ALPHA).evidence(np.array([0.01]))[0]
    assert LAGS[np.argmax(evidence)] == lag
    # Its height, in deviations under random phases, grows as the root of the votes.
    mean, variance = kernel_moments(ALPHA)
    votes = 4 * OMEGA.size
    expected = (1.0 - mean) * votes / math.sqrt(1.5 * variance * votes)
    assert evidence.max() / 0.01 == pytest.approx(expected, rel=1e-3)  # complex64 phases


def test_under_random_phases_the_evidence_has_the_deviation_it_is_given() -> None:
    rng = np.random.default_rng(3)
    windows = 600
    phase = np.exp(1j * rng.uniform(-math.pi, math.pi, (windows, 4, OMEGA.size)))
    weight = rng.uniform(0.0, 1.0, (windows, 4, OMEGA.size)).astype(np.float32)
    deviation = rng.uniform(0.01, 0.05, windows)
    evidence = frame_votes(phase.astype(np.complex64), weight, STEERING, ALPHA).evidence(deviation)
    standardised = evidence / deviation[:, np.newaxis]
    assert abs(float(standardised.mean())) < 0.05
    # Bins are independent here: the Hann window's 1.5 bins of correlation are not.
    assert float(standardised.std()) == pytest.approx(1 / math.sqrt(1.5), rel=0.05)


def test_each_frames_votes_sum_to_the_windows_evidence_and_stand_in_their_own_deviations() -> None:
    # Frame 0 votes for lag 5 on every bin, frame 1 for -12 on half of them, frame 2 not.
    phase = np.concatenate([phases_of(5.0, 1), phases_of(-12.0, 1), phases_of(0.0, 1)], axis=1)
    weight = np.ones(phase.shape, dtype=np.float32)
    weight[0, 1, ::2] = 0.0
    weight[0, 2] = 0.0
    votes = frame_votes(phase, weight, STEERING, ALPHA)
    significance = votes.significance(0)
    mean, variance = kernel_moments(ALPHA)
    for frame, lag, bins in ((0, 5.0, OMEGA.size), (1, -12.0, OMEGA[1::2].size)):
        assert LAGS[np.argmax(significance[frame])] == lag
        height = (1.0 - mean) * bins / math.sqrt(1.5 * variance * bins)
        assert significance[frame].max() == pytest.approx(height, rel=1e-3)  # complex64 phases
    assert not significance[2].any()
    spreads = [math.sqrt(1.5 * variance * bins) for bins in (OMEGA.size, OMEGA[1::2].size)]
    assert votes.spread[0] == pytest.approx([*spreads, 0.0])
    # The window's evidence: its frames' votes summed, in the deviation it is given.
    evidence = votes.evidence(np.array([0.01]))[0]
    summed = significance[0] * spreads[0] + significance[1] * spreads[1]
    expected = 0.01 * summed / math.hypot(*spreads)
    assert evidence == pytest.approx(expected, rel=1e-5, abs=1e-7)


def test_no_weight_is_no_evidence() -> None:
    weight = np.zeros((1, 4, OMEGA.size), dtype=np.float32)
    evidence = frame_votes(phases_of(5.0), weight, STEERING, ALPHA).evidence(np.array([0.01]))
    assert not evidence.any()


def test_two_sources_inside_one_main_lobe_are_two_peaks() -> None:
    # A voice at lag 5 holds every other bin, a second source at lag 9 the rest.
    phase = phases_of(5.0)
    phase[..., 1::2] = phases_of(9.0)[..., 1::2]
    weight = np.ones(phase.shape, dtype=np.float32)
    plain = correlation(phase.sum(axis=1), STEERING)[0]

    def maxima(values: np.ndarray) -> list[float]:
        inner = (values[1:-1] > values[:-2]) & (values[1:-1] > values[2:])
        strong = values[1:-1] > 0.5 * values.max()
        return [float(lag) for lag in LAGS[1:-1][inner & strong]]

    assert maxima(plain) == [7.0]  # the correlation's one peak lies between them
    sharp = frame_votes(phase, weight, STEERING, ALPHA).evidence(np.array([0.01]))[0]
    assert maxima(sharp) == [5.0, 9.0]


def voice_block(lag_samples: int, rng: np.random.Generator) -> Block:
    """Two seconds of noise bursts, heard `lag_samples` later at the second microphone."""
    frames = int(2 * RATE_HZ)
    source = rng.standard_normal(frames + 64) * (np.arange(frames + 64) % 12000 < 6000)
    left = source[32 : 32 + frames]
    right = source[32 - lag_samples : 32 - lag_samples + frames]
    samples = np.stack([left, right]) * 0.05 + 1e-4 * rng.standard_normal((2, frames))
    return Block(samples.astype(np.float32), RATE_HZ, 0.0)


def test_the_estimator_uses_the_kernel_with_phat_snr_only_and_keeps_the_correlation_at_zero() -> (
    None
):
    rng = np.random.default_rng(5)
    block = voice_block(11, rng)
    sharp = DelayEstimator(PAIR, Parameters()).observe(block)
    plain = DelayEstimator(PAIR, Parameters(phase_kernel_alpha=0.0)).observe(block)
    assert any(
        not np.array_equal(a.evidence, b.evidence) for a, b in zip(sharp, plain, strict=True)
    )
    for a, b in zip(sharp, plain, strict=True):
        assert a.noise_deviation == b.noise_deviation
        if b.peaks:
            assert a.peaks
            assert a.peaks[0].lag_samples == pytest.approx(11.0, abs=0.3)
            assert int(np.argmax(a.evidence)) - K == 11
    phat = Parameters(weighting="phat")
    with_kernel = DelayEstimator(PAIR, phat).observe(block)
    without = DelayEstimator(PAIR, phat.model_copy(update={"phase_kernel_alpha": 0.0})).observe(
        block
    )
    for a, b in zip(with_kernel, without, strict=True):
        assert np.array_equal(a.evidence, b.evidence)


@pytest.mark.parametrize("alpha", [-0.1, 20.5, math.nan])
def test_a_kernel_alpha_out_of_range_is_refused_by_name(alpha: float) -> None:
    with pytest.raises(ValueError, match="phase_kernel_alpha"):
        Parameters(phase_kernel_alpha=alpha)
