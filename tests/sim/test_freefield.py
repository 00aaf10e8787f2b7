import math
from collections.abc import Callable

import numpy as np
import pytest

from earshot.dsp.geometry import PairGeometry
from earshot.poses import Pose
from earshot.sim.freefield import (
    DEFAULT_HEADROOM_DB,
    PointSource,
    add_white_noise,
    fractional_delay,
    limit_peaks,
    mic_positions_world,
    render_free_field,
)
from earshot.sim.propagation import FreeField
from earshot.sim.signals import broadband

RATE_HZ = 48000.0
C_M_S = 343.0
PAIR_M = ((0.0, 0.10), (0.0, -0.10))


def pulse(t_samples: np.ndarray, centre: float, width: float = 8.0) -> np.ndarray:
    """A Gaussian-windowed cosine: compact in time and, to far below 1e-9, band-limited."""
    offset = t_samples - centre
    return np.exp(-0.5 * (offset / width) ** 2) * np.cos(2 * math.pi * 0.11 * offset)


def tone_bursts(t_samples: np.ndarray) -> np.ndarray:
    """A sum of sines under a wide Gaussian round sample 2000: band-limited, many cycles long."""
    envelope = np.exp(-0.5 * ((t_samples - 2000.0) / 300.0) ** 2)
    frequencies = np.array([0.013, 0.071, 0.19, 0.33, 0.41])
    return envelope * np.sin(2 * math.pi * np.outer(t_samples, frequencies) + 0.3).sum(axis=1)


def short_pulse(t_samples: np.ndarray) -> np.ndarray:
    return pulse(t_samples, 2000.0)


@pytest.mark.parametrize("shape", [short_pulse, tone_bursts])
@pytest.mark.parametrize("delay", [0.0, 0.37, 1.5, -2.25, 17.901, 123.456])
def test_fractional_delay_is_the_analytic_shift(
    shape: Callable[[np.ndarray], np.ndarray], delay: float
) -> None:
    t = np.arange(4096, dtype=np.float64)
    np.testing.assert_allclose(fractional_delay(shape(t), delay), shape(t - delay), atol=1e-6)


def test_fractional_delay_pads_so_a_long_delay_does_not_wrap() -> None:
    t = np.arange(1000, dtype=np.float64)
    delayed = fractional_delay(pulse(t, 900.0), 300.25, frames=1400)
    assert delayed.shape == (1400,)
    np.testing.assert_allclose(delayed, pulse(np.arange(1400.0), 1200.25), atol=1e-6)
    assert np.max(np.abs(fractional_delay(pulse(t, 900.0), 300.25))) < 1e-6


def test_mic_positions_world_rotates_then_translates() -> None:
    world = mic_positions_world(Pose(1.0, 2.0, math.pi / 2), PAIR_M)
    np.testing.assert_allclose(world, [[0.9, 2.0], [1.1, 2.0]], atol=1e-12)
    np.testing.assert_allclose(mic_positions_world(Pose(0.0, 0.0, 0.0), PAIR_M), PAIR_M)


def test_each_mic_hears_the_source_after_r_over_c_and_weakened_by_1_over_r() -> None:
    t = np.arange(9600, dtype=np.float64)
    source = PointSource((1.3, 0.7), pulse(t, 500.0), level_dbfs=-12.0)
    mics = np.array([[0.0, 0.1], [0.0, -0.1], [-2.0, 0.5]])
    rendered = render_free_field([source], mics, RATE_HZ, 0.2, C_M_S)
    assert rendered.dtype == np.float32
    assert rendered.shape == (3, 9600)
    for mic, heard in zip(mics, rendered, strict=True):
        distance_m = math.dist(mic, source.position_m)
        expected = source.rms_at_1m / distance_m * pulse(t, 500.0 + distance_m / C_M_S * RATE_HZ)
        np.testing.assert_allclose(heard, expected, rtol=0, atol=1e-7)
    energies = np.sum(rendered.astype(np.float64) ** 2, axis=1)
    distances_m = [math.dist(mic, source.position_m) for mic in mics]
    assert math.sqrt(energies[0] / energies[2]) == pytest.approx(distances_m[2] / distances_m[0])


def test_level_dbfs_is_the_aes17_rms_level_at_one_metre() -> None:
    source = PointSource((1.0, 0.0), broadband(RATE_HZ, 1.0, np.random.default_rng(0)), -20.0)
    rendered = render_free_field([source], [[0.0, 0.0], [-1.0, 0.0]], RATE_HZ, 1.0, C_M_S)
    level_dbfs = 10 * np.log10(np.mean(rendered.astype(np.float64) ** 2, axis=1) / 0.5)
    assert level_dbfs[0] == pytest.approx(-20.0, abs=0.05)
    assert level_dbfs[1] == pytest.approx(-20.0 - 20 * math.log10(2.0), abs=0.05)


@pytest.mark.parametrize("direction_deg", [0.0, 25.0, -47.0, 80.0])
def test_far_field_inter_mic_delay_is_m_cos_theta_over_c(direction_deg: float) -> None:
    # A 500 Hz tone from 1 km: the phase of the cross spectrum gives the delay exactly.
    direction_rad = math.radians(direction_deg)
    t = np.arange(48000) / RATE_HZ
    tone = np.sin(2 * math.pi * 500.0 * t) * np.hanning(t.size)
    position_m = (1000.0 * math.cos(direction_rad), 1000.0 * math.sin(direction_rad))
    source = PointSource(position_m, tone, 40.0)
    rendered = render_free_field([source], PAIR_M, RATE_HZ, 4.0, C_M_S).astype(np.float64)
    phasor = np.exp(-2j * math.pi * 500.0 * np.arange(rendered.shape[1]) / RATE_HZ)
    cross = (rendered[1] @ phasor) * np.conj(rendered[0] @ phasor)
    lag_s = -np.angle(cross) / (2 * math.pi * 500.0)
    # The angle from the pair's axis (mic 1 → mic 0, here +y) is 90° - direction.
    axis_angle_rad = math.pi / 2 - direction_rad
    assert lag_s == pytest.approx(0.2 * math.cos(axis_angle_rad) / C_M_S, abs=1e-8)
    geometry = PairGeometry.from_mics(PAIR_M, RATE_HZ, C_M_S)
    assert lag_s * RATE_HZ == pytest.approx(
        geometry.lag_samples_of_direction(direction_rad), abs=5e-4
    )


def test_near_source_delay_is_the_exact_path_difference() -> None:
    t = np.arange(4800, dtype=np.float64)
    source = PointSource((0.4, 0.3), pulse(t, 300.0, width=3.0), -6.0)
    rendered = render_free_field([source], PAIR_M, RATE_HZ, 0.1, C_M_S).astype(np.float64)
    upsampled = np.fft.irfft(np.fft.rfft(rendered, axis=1), 64 * 4800, axis=1)
    peaks = np.argmax(upsampled, axis=1) / 64.0
    path_difference_m = math.dist(PAIR_M[1], source.position_m) - math.dist(
        PAIR_M[0], source.position_m
    )
    assert peaks[1] - peaks[0] == pytest.approx(path_difference_m / C_M_S * RATE_HZ, abs=1 / 64)


def test_sources_add_up() -> None:
    rng = np.random.default_rng(3)
    a = PointSource((2.0, 1.0), broadband(RATE_HZ, 0.5, rng), -20.0)
    b = PointSource((-1.0, 3.0), broadband(RATE_HZ, 0.5, rng), -26.0)
    both = render_free_field([a, b], PAIR_M, RATE_HZ, 0.5, C_M_S)
    each = render_free_field([a], PAIR_M, RATE_HZ, 0.5, C_M_S) + render_free_field(
        [b], PAIR_M, RATE_HZ, 0.5, C_M_S
    )
    np.testing.assert_allclose(both, each, atol=1e-6)


@pytest.mark.parametrize("snr_db", [-20.0, -8.0, 0.0, 15.0])
def test_snr_is_source_power_at_mic_0_over_noise_power(snr_db: float) -> None:
    signal = broadband(RATE_HZ, 10.0, np.random.default_rng(4))
    sources = [PointSource((3.0, 1.0), signal, -40.0)]
    clean = render_free_field(sources, PAIR_M, RATE_HZ, 10.0, C_M_S).astype(np.float64)
    noisy = render_free_field(
        sources, PAIR_M, RATE_HZ, 10.0, C_M_S, snr_db=snr_db, rng=np.random.default_rng(5)
    ).astype(np.float64)
    noise = noisy - clean
    measured_db = 10 * np.log10(np.mean(clean[0] ** 2) / np.mean(noise**2, axis=1))
    np.testing.assert_allclose(measured_db, snr_db, atol=0.2)
    assert abs(np.corrcoef(noise)[0, 1]) < 0.01


def test_noise_is_deterministic_under_a_seed_and_needs_a_generator() -> None:
    sources = [PointSource((3.0, 1.0), broadband(RATE_HZ, 0.5, np.random.default_rng(6)), -20.0)]
    first, again = (
        render_free_field(sources, PAIR_M, RATE_HZ, 0.5, C_M_S, 0.0, np.random.default_rng(9))
        for _ in range(2)
    )
    np.testing.assert_array_equal(first, again)
    with pytest.raises(ValueError, match="random generator"):
        render_free_field(sources, PAIR_M, RATE_HZ, 0.5, C_M_S, snr_db=0.0)


def test_loud_render_is_limited_to_the_headroom_without_changing_the_snr() -> None:
    signal = broadband(RATE_HZ, 10.0, np.random.default_rng(7))
    sources = [PointSource((1.0, 0.0), signal, 20.0)]
    noisy = render_free_field(
        sources, PAIR_M, RATE_HZ, 10.0, C_M_S, snr_db=-5.0, rng=np.random.default_rng(8)
    ).astype(np.float64)
    assert np.max(np.abs(noisy)) == pytest.approx(10 ** (-DEFAULT_HEADROOM_DB / 20), rel=1e-6)
    clean = render_free_field(sources, PAIR_M, RATE_HZ, 10.0, C_M_S, headroom_db=-200.0)
    clean64 = clean[0].astype(np.float64)
    gain = float(noisy[0] @ clean64 / (clean64 @ clean64))
    noise = noisy[0] - gain * clean64
    measured_db = 10 * np.log10(np.mean((gain * clean64) ** 2) / np.mean(noise**2))
    assert measured_db == pytest.approx(-5.0, abs=0.2)


def test_limit_peaks_leaves_quiet_samples_alone() -> None:
    quiet = np.array([[0.5, -0.8], [0.1, 0.0]])
    assert limit_peaks(quiet) is quiet
    np.testing.assert_allclose(np.max(np.abs(limit_peaks(4 * quiet, 6.0))), 10 ** (-6 / 20))


def test_noise_needs_a_signal_at_mic_0() -> None:
    with pytest.raises(ValueError, match="hears nothing"):
        add_white_noise(np.zeros((2, 100)), 0.0, np.random.default_rng(0))


def test_source_on_a_microphone_is_an_error() -> None:
    with pytest.raises(ValueError, match="stands on a microphone"):
        render_free_field([PointSource(PAIR_M[0], np.ones(10))], PAIR_M, RATE_HZ, 0.01, C_M_S)


def test_a_source_below_the_pair_is_heard_at_its_distance_in_space() -> None:
    # A victim on the floor (0.1 m), a pair 0.5 m up, 1.2 m away in the plane.
    mics_m = np.array([[0.0, 0.1, 0.5], [0.0, -0.1, 0.5]])
    source_m = (1.2 * math.cos(0.6), 1.2 * math.sin(0.6), 0.1)
    paths = FreeField(RATE_HZ, C_M_S).responses(source_m, mics_m)
    for mic, path in zip(mics_m, paths, strict=True):
        range_m = math.dist(source_m, tuple(mic))
        assert path.delay_samples == pytest.approx(range_m / C_M_S * RATE_HZ, rel=1e-12)
        assert path.gain == pytest.approx(1.0 / range_m, rel=1e-12)
    # Heard from below, the lag between the two is nearer the broadside's than level.
    lag = paths[1].delay_samples - paths[0].delay_samples
    level = FreeField(RATE_HZ, C_M_S).responses((*source_m[:2], 0.5), mics_m)
    level_lag = level[1].delay_samples - level[0].delay_samples
    assert 0 < lag < level_lag
    assert lag / level_lag == pytest.approx(1.2 / math.hypot(1.2, 0.4), rel=0.01)
