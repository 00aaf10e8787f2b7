import numpy as np
import pytest

from earshot.sim.signals import SIGNAL_KINDS, beeper, knocking, voice, whistle

RATE_HZ = 48000.0


def band_share(samples: np.ndarray, low_hz: float, high_hz: float) -> float:
    power = np.abs(np.fft.rfft(samples)) ** 2
    frequency_hz = np.fft.rfftfreq(samples.size, 1.0 / RATE_HZ)
    return float(power[(frequency_hz >= low_hz) & (frequency_hz <= high_hz)].sum() / power.sum())


def sounding_runs(samples: np.ndarray) -> int:
    """How many stretches of active (non-zero) samples the signal has."""
    active = np.r_[False, samples != 0.0]
    return int(np.count_nonzero(active[1:] & ~active[:-1]))


@pytest.fixture(scope="module", params=sorted(SIGNAL_KINDS))
def kind(request: pytest.FixtureRequest) -> str:
    return str(request.param)


def test_same_seed_same_signal_other_seed_other_signal(kind: str) -> None:
    generate = SIGNAL_KINDS[kind]
    first = generate(RATE_HZ, 2.0, np.random.default_rng(7))
    again = generate(RATE_HZ, 2.0, np.random.default_rng(7))
    other = generate(RATE_HZ, 2.0, np.random.default_rng(8))
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)


def test_float64_of_the_asked_length_at_unit_rms_while_active(kind: str) -> None:
    samples = SIGNAL_KINDS[kind](RATE_HZ, 3.0, np.random.default_rng(1))
    assert samples.dtype == np.float64
    assert samples.shape == (144000,)
    active = samples[samples != 0.0]
    assert np.sqrt(np.mean(active**2)) == pytest.approx(1.0, rel=1e-12)


def test_no_sample_in_a_duration_is_an_error(kind: str) -> None:
    with pytest.raises(ValueError, match="no sample"):
        SIGNAL_KINDS[kind](RATE_HZ, 1e-6, np.random.default_rng(1))


def test_voice_lives_in_the_speech_band_in_syllables_with_pauses() -> None:
    samples = voice(RATE_HZ, 10.0, np.random.default_rng(2))
    assert band_share(samples, 100.0, 4000.0) > 0.99
    assert band_share(samples, 1000.0, 4000.0) > 0.005
    assert 0.35 < np.mean(samples != 0.0) < 0.8
    assert 2.5 <= sounding_runs(samples) / 10.0 <= 5.0


def test_voice_pitch_wanders_inside_90_to_250_hz() -> None:
    samples = voice(RATE_HZ, 10.0, np.random.default_rng(3))
    active = np.r_[False, samples != 0.0, False].astype(np.int8)
    starts, ends = np.nonzero(np.diff(active) == 1)[0], np.nonzero(np.diff(active) == -1)[0]
    shortest, longest = round(RATE_HZ / 260.0), round(RATE_HZ / 85.0)
    pitches_hz = []
    for start, end in zip(starts, ends, strict=True):
        syllable = samples[start:end]
        correlation = np.correlate(syllable, syllable[: syllable.size // 2], mode="valid")
        candidates = correlation[shortest:longest]
        period = shortest + int(np.argmax(candidates >= 0.9 * candidates.max()))
        pitches_hz.append(RATE_HZ / period)
    inside = np.mean((np.array(pitches_hz) > 88.0) & (np.array(pitches_hz) < 252.0))
    assert inside > 0.9  # the rest are the estimator's octave errors, not the voice's
    assert np.percentile(pitches_hz, 90) - np.percentile(pitches_hz, 10) > 10.0


def test_knocking_rings_at_its_resonances_two_to_four_times_a_second() -> None:
    samples = knocking(RATE_HZ, 10.0, np.random.default_rng(4))
    assert band_share(samples, 250.0, 2600.0) > 0.95
    assert 2.0 <= sounding_runs(samples) / 10.0 <= 4.0
    loudest = np.sort(np.abs(samples))[-100:]
    assert loudest.min() > 4.0  # impulsive: a crest factor far above a steady tone's √2


def test_whistle_glides_inside_1_5_to_3_khz() -> None:
    samples = whistle(RATE_HZ, 5.0, np.random.default_rng(5))
    assert band_share(samples, 1450.0, 3050.0) > 0.999
    segments = samples[: 5 * 48000].reshape(50, 4800)
    peaks_hz = [np.argmax(np.abs(np.fft.rfft(s))) * 10.0 for s in segments]
    assert max(peaks_hz) - min(peaks_hz) > 300.0
    assert np.all(samples != 0.0)


def test_beeper_is_narrow_around_its_tone_and_beeps_on_its_cadence() -> None:
    samples = beeper(RATE_HZ, 10.0, np.random.default_rng(6))
    assert band_share(samples, 3100.0, 3300.0) > 0.995
    assert sounding_runs(samples) == 10
    assert np.mean(samples != 0.0) == pytest.approx(0.4, abs=0.001)
    assert np.all(samples[round(0.41 * RATE_HZ) : round(0.99 * RATE_HZ)] == 0.0)
    other = beeper(RATE_HZ, 2.0, np.random.default_rng(6), tone_hz=1000.0, on_s=0.1, off_s=0.1)
    assert band_share(other, 900.0, 1100.0) > 0.99
    assert sounding_runs(other) == 10
