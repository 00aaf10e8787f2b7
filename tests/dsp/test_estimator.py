import math

import numpy as np
import pytest
import scipy.signal

from earshot.audio.block import Block
from earshot.dsp.estimator import DelayEstimator
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import evidence_peaks
from earshot.params import Parameters
from earshot.sim.freefield import fractional_delay

RATE_HZ = 48000.0
PAIR = PairGeometry.from_mics(((0.0, 0.10), (0.0, -0.10)), RATE_HZ, 343.0)
WEIGHTINGS = ["phat", "phat-beta", "scot", "none"]


def noise(seconds: float, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal(int(seconds * RATE_HZ))


def pair_block(
    sources: list[tuple[np.ndarray, float]], snr_db: float = 60.0, seed: int = 0
) -> Block:
    """Mic 0 hears each source undelayed, mic 1 `lag` samples later, plus white noise."""
    mic0 = sum(signal for signal, _ in sources)
    mic1 = sum(fractional_delay(signal, lag) for signal, lag in sources)
    rng = np.random.default_rng(seed + 1000)
    noise_rms = math.sqrt(np.mean(mic0**2)) * 10 ** (-snr_db / 20)
    channels = np.stack([mic0, mic1]) + noise_rms * rng.standard_normal((2, mic0.size))
    return Block((0.05 * channels).astype(np.float32), RATE_HZ, 10.0)


@pytest.mark.parametrize("band_high_hz", [5000.0, 20000.0])
@pytest.mark.parametrize("weighting", WEIGHTINGS)
@pytest.mark.parametrize("lag", [0.0, 0.25, -3.5, 7.37, -13.81, 19.5, 26.9])
def test_exact_fractional_delay_recovered_within_0_05_sample(
    weighting: str, lag: float, band_high_hz: float
) -> None:
    params = Parameters(weighting=weighting, band_high_hz=band_high_hz)  # type: ignore[arg-type]
    estimator = DelayEstimator(PAIR, params)
    observations = estimator.observe(pair_block([(noise(1.0, 1), lag)], snr_db=40.0))
    assert len(observations) == 4
    for observation in observations:
        assert observation.peaks, observation
        assert observation.peaks[0].lag_samples == pytest.approx(lag, abs=0.05)
        assert observation.peaks[0].lag_s == pytest.approx(lag / RATE_HZ, abs=0.05 / RATE_HZ)
        assert observation.peaks[0].score > 0.9


def test_upsampling_removes_the_bias_of_a_plain_parabolic_fit() -> None:
    # A wide-band PHAT peak is a narrow sinc: a parabola through integer lags is biased.
    lags = np.linspace(0.05, 0.95, 10) + 4.0
    errors = {}
    for upsampling in (1, 16):
        wide = Parameters(upsampling=upsampling, band_high_hz=20000.0)
        estimator = DelayEstimator(PAIR, wide)
        errors[upsampling] = max(
            abs(
                estimator.observe(pair_block([(noise(0.25, 2), lag)]))[0].peaks[0].lag_samples - lag
            )
            for lag in lags
        )
    assert errors[1] > 0.03
    assert errors[16] < 0.005


@pytest.mark.parametrize("lag", [8.7, -8.7, 9.2])
def test_evidence_reaches_past_the_largest_delay_so_a_peak_near_the_axis_is_placed(
    lag: float,
) -> None:
    # At 16 kHz a 20 cm pair's largest delay is 9.33 lags: evidence that ended at the
    # lag it rounds to (9) left a source at 8.7 on its last sample, unplaced (9.0); a
    # parabola through integer lags of the narrow lobe at this rate is off by up to 0.15.
    pair = PairGeometry.from_mics(((0.0, 0.10), (0.0, -0.10)), 16000.0, 343.0)
    assert pair.max_integer_lag == 10
    assert pair.lag_count == 21
    source = np.random.default_rng(4).standard_normal(8000)
    channels = np.stack([source, fractional_delay(source, lag)])
    block = Block((0.05 * channels).astype(np.float32), 16000.0, 0.0)
    observation = DelayEstimator(pair, Parameters()).observe(block)[0]
    assert observation.evidence.shape == (21,)
    deviation = observation.noise_deviation
    peaks = evidence_peaks(observation.evidence, deviation, pair.max_lag_samples, 4.0, 1, 0.5)
    assert peaks[0][0] == pytest.approx(min(lag, pair.max_lag_samples), abs=0.18)


def test_search_is_capped_at_the_physical_range() -> None:
    # A delay far beyond m·fs/c (e.g. an echo path) is not reported as a direction.
    estimator = DelayEstimator(PAIR, Parameters())
    observation = estimator.observe(pair_block([(noise(0.25, 3), 45.0)]))[0]
    assert all(abs(p.lag_samples) <= PAIR.max_lag_samples for p in observation.peaks)
    assert observation.evidence.shape == (57,)


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_two_uncorrelated_sources_are_two_peaks(weighting: str) -> None:
    estimator = DelayEstimator(PAIR, Parameters(weighting=weighting))  # type: ignore[arg-type]
    truth = [-11.3, 8.6]
    sources = [(noise(0.5, 10 + i), lag) for i, lag in enumerate(truth)]
    for observation in estimator.observe(pair_block(sources)):
        found = sorted(p.lag_samples for p in observation.peaks[:2])
        assert found == pytest.approx(sorted(truth), abs=0.3)


# PHAT keeps only each bin's phase, which is not linear in a mixture: with three
# simultaneous sources its peaks lean up to about a sample towards each other. SCOT and
# no weighting are linear and hit the delays.
THREE_SOURCE_TOLERANCE = {"phat": 1.2, "phat-beta": 0.9, "scot": 0.45, "none": 0.5}


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_three_uncorrelated_sources_are_three_peaks(weighting: str) -> None:
    estimator = DelayEstimator(PAIR, Parameters(weighting=weighting))  # type: ignore[arg-type]
    truth = [-20.2, -4.4, 12.7]
    sources = [(noise(2.0, 20 + i), lag) for i, lag in enumerate(truth)]
    for observation in estimator.observe(pair_block(sources)):
        assert len(observation.peaks) == 3
        found = sorted(p.lag_samples for p in observation.peaks)
        assert found == pytest.approx(sorted(truth), abs=THREE_SOURCE_TOLERANCE[weighting])
        assert all(0.25 < p.score < 0.9 for p in observation.peaks)


def test_peaks_are_sorted_by_score() -> None:
    estimator = DelayEstimator(PAIR, Parameters())
    sources = [(noise(0.25, 30), -6.0), (0.5 * noise(0.25, 31), 15.0)]
    peaks = estimator.observe(pair_block(sources))[0].peaks
    assert [p.score for p in peaks] == sorted((p.score for p in peaks), reverse=True)
    assert peaks[0].lag_samples == pytest.approx(-6.0, abs=0.3)


def test_band_energy_of_a_full_scale_sine_is_0_dbfs() -> None:
    t = np.arange(int(RATE_HZ * 0.5)) / RATE_HZ
    for frequency_hz, expected_dbfs in ((1000.0, 0.0), (100.0, -math.inf)):
        sine = np.sin(2 * np.pi * frequency_hz * t)
        block = Block(np.stack([sine, sine]).astype(np.float32), RATE_HZ, 0.0)
        energy = DelayEstimator(PAIR, Parameters()).observe(block)[0].energy_dbfs
        if math.isinf(expected_dbfs):
            assert energy < -40.0  # outside the 300–5000 Hz band
        else:
            assert energy == pytest.approx(expected_dbfs, abs=0.1)
    half = Block((0.5 * np.stack([sine, sine])).astype(np.float32), RATE_HZ, 0.0)
    assert DelayEstimator(PAIR, Parameters(band_low_hz=50.0)).observe(half)[
        0
    ].energy_dbfs == pytest.approx(-6.02, abs=0.1)


def test_energy_threshold_empties_the_peaks() -> None:
    block = pair_block([(noise(0.5, 40), 5.0)])
    loud = DelayEstimator(PAIR, Parameters()).observe(block)
    energy = loud[0].energy_dbfs
    quiet = DelayEstimator(PAIR, Parameters(energy_threshold_dbfs=min(0.0, energy + 1.0)))
    assert all(o.peaks for o in loud)
    assert all(not o.peaks for o in quiet.observe(block))


def test_uncorrelated_noise_yields_no_peaks_at_the_default_score() -> None:
    rng = np.random.default_rng(50)
    block = Block(
        (0.05 * rng.standard_normal((2, int(RATE_HZ * 5)))).astype(np.float32), RATE_HZ, 0
    )
    observations = DelayEstimator(PAIR, Parameters()).observe(block)
    assert len(observations) == 20
    assert sum(bool(o.peaks) for o in observations) <= 2


def test_window_times_are_their_middles_on_the_robot_clock() -> None:
    observations = DelayEstimator(PAIR, Parameters()).observe(pair_block([(noise(1.1, 4), 1.0)]))
    assert [o.t_s for o in observations] == pytest.approx([10.125, 10.375, 10.625, 10.875])
    assert all(o.duration_s == pytest.approx(0.25) for o in observations)


def test_recording_summary_finds_a_source_too_weak_for_single_windows() -> None:
    block = pair_block([(noise(4.0, 5), -9.2)], snr_db=-14.0)
    estimator = DelayEstimator(PAIR, Parameters())
    windows = estimator.observe(block)
    right = sum(bool(o.peaks) and abs(o.peaks[0].lag_samples + 9.2) < 0.5 for o in windows)
    assert right < len(windows) // 2
    summary = estimator.observe_recording([block])
    assert summary is not None
    assert summary.peaks[0].lag_samples == pytest.approx(-9.2, abs=0.3)
    assert summary.t_s == pytest.approx(12.0)
    assert summary.duration_s == pytest.approx(4.0)


def test_recording_summary_of_nothing_is_none() -> None:
    short = Block(np.zeros((2, 100), dtype=np.float32), RATE_HZ, 0.0)
    assert DelayEstimator(PAIR, Parameters()).observe_recording([short]) is None


def test_wrong_channel_count_or_rate_is_refused() -> None:
    estimator = DelayEstimator(PAIR, Parameters())
    with pytest.raises(ValueError, match="2 channels"):
        estimator.observe(Block(np.zeros((3, 24000), dtype=np.float32), RATE_HZ, 0.0))
    with pytest.raises(ValueError, match="44100 Hz"):
        estimator.observe(Block(np.zeros((2, 24000), dtype=np.float32), 44100.0, 0.0))


def test_band_without_bins_is_refused() -> None:
    low_rate = PairGeometry.from_mics(((0.0, 0.1), (0.0, -0.1)), 8000.0, 343.0)
    with pytest.raises(ValueError, match="holds no FFT bin"):
        DelayEstimator(low_rate, Parameters(band_low_hz=4500.0, band_high_hz=6000.0))


def band_noise(seconds: float, seed: int, low_hz: float, high_hz: float) -> np.ndarray:
    """White noise band-passed to `low_hz`–`high_hz`, at unit RMS."""
    sos = scipy.signal.butter(4, (low_hz, high_hz), "bandpass", fs=RATE_HZ, output="sos")
    signal = scipy.signal.sosfilt(sos, noise(seconds, seed))
    return signal / math.sqrt(np.mean(signal**2))


def steady_hum_and_calls() -> tuple[Block, list[bool]]:
    """A steady broadband source at lag −10 and, in half the windows, louder low calls at +12.

    The calls (300–1500 Hz) are 10 dB above the hum in their band but hold a quarter of
    the band's bins: PHAT gives the hum's bins the majority of the votes.
    """
    window = round(Parameters().window_s * RATE_HZ)
    calling = [True, True, False, False, True, True, False, False]
    gate = np.repeat(np.array(calling, dtype=float), window)
    hum = noise(len(calling) * window / RATE_HZ, 40)
    calls = 3.0 * gate * band_noise(gate.size / RATE_HZ, 41, 300.0, 1500.0)
    return pair_block([(hum, -10.0), (calls, 12.0)]), calling


def test_phat_snr_hears_calls_over_a_steady_source_that_phat_hears_instead() -> None:
    block, calling = steady_hum_and_calls()
    plain = DelayEstimator(PAIR, Parameters(weighting="phat")).observe(block)
    weighted = DelayEstimator(PAIR, Parameters(weighting="phat-snr")).observe(block)
    for window, call in enumerate(calling):
        assert plain[window].peaks[0].lag_samples == pytest.approx(-10.0, abs=0.3)
        # Calling, the calls stand above the hum's floor; between calls nothing does, and
        # the window is weighed as PHAT weighs it: the hum is heard.
        heard = 12.0 if call else -10.0
        assert weighted[window].peaks[0].lag_samples == pytest.approx(heard, abs=0.3)


def test_phat_snr_remembers_the_floor_across_blocks() -> None:
    """Fed window by window, the estimator still judges each window against the last ones."""
    block, calling = steady_hum_and_calls()
    window = round(Parameters().window_s * RATE_HZ)
    estimator = DelayEstimator(PAIR, Parameters(weighting="phat-snr"))
    for index, call in enumerate(calling):
        samples = block.samples[:, index * window : (index + 1) * window]
        (observation,) = estimator.observe(Block(samples, RATE_HZ, index * window / RATE_HZ))
        if call and not all(calling[:index]):  # a quiet window before set the floor
            assert observation.peaks[0].lag_samples == pytest.approx(12.0, abs=0.3)
        if call and index == 0:  # a first window is its own floor: as PHAT, the hum wins
            assert observation.peaks[0].lag_samples == pytest.approx(-10.0, abs=0.3)


@pytest.mark.parametrize("windows_per_block", [1, 3, 5])
def test_a_stream_cut_into_any_blocks_is_heard_alike(windows_per_block: int) -> None:
    """A live capture hands the estimator a window at a time, a replay 32: both hear the
    same, each window judged against the windows around it once they are heard."""
    block, _ = steady_hum_and_calls()
    window = round(Parameters().window_s * RATE_HZ)
    params = Parameters(weighting="phat-snr")
    whole = DelayEstimator(PAIR, params).observe(block)
    estimator = DelayEstimator(PAIR, params)
    step = windows_per_block * window
    cut = [
        observation
        for start in range(0, block.frames, step)
        for observation in estimator.hear(
            Block(block.samples[:, start : start + step], RATE_HZ, block.start_s + start / RATE_HZ)
        )
    ]
    # Each window waits for the seven after it; the end of the stream judges the rest.
    assert len(cut) == 1
    cut += estimator.flush()
    assert estimator.flush() == []
    assert len(cut) == len(whole) == 8
    for one, other in zip(cut, whole, strict=True):
        assert one.t_s == pytest.approx(other.t_s, abs=1e-9)
        assert np.allclose(one.evidence, other.evidence, atol=1e-5)
        assert [p.lag_samples for p in one.peaks] == pytest.approx(
            [p.lag_samples for p in other.peaks], abs=1e-4
        )


def knocks_in_a_room() -> Block:
    """Knocks at lag +6, each followed by a diffuse tail: incoherent noise at the two mics
    starting 10 dB below the knock and falling by 60 dB over 0.5 s (RT60)."""
    rng = np.random.default_rng(50)
    window = round(Parameters().window_s * RATE_HZ)
    knock_len = round(0.008 * RATE_HZ)
    decay = np.exp(-math.log(1000.0) * np.arange(window - knock_len) / (0.5 * RATE_HZ))
    mic0, mic1 = [], []
    for _ in range(8):
        knock = np.zeros(window)
        knock[:knock_len] = band_noise(0.008, int(rng.integers(1 << 30)), 300.0, 4000.0)
        tails = 0.3 * rng.standard_normal((2, decay.size)) * decay
        mic0.append(knock + np.concatenate([np.zeros(knock_len), tails[0]]))
        delayed = fractional_delay(knock, 6.0)
        mic1.append(delayed + np.concatenate([np.zeros(knock_len), tails[1]]))
    channels = np.stack([np.concatenate(mic0), np.concatenate(mic1)])
    channels += 1e-4 * rng.standard_normal(channels.shape)
    return Block((0.05 * channels).astype(np.float32), RATE_HZ, 0.0)


def test_phat_snr_lets_a_knock_stand_out_of_its_reverberant_tail() -> None:
    """The tail's frames hold no direct sound: weighed by their share of it, they no
    longer add random phases to the knock's, so its peak stands higher in every window
    than without the tail's model, and it is found in every one."""
    block = knocks_in_a_room()

    def significance(params: Parameters) -> list[float]:
        found = []
        for observation in DelayEstimator(PAIR, params).observe(block)[1:]:
            (peak,) = observation.peaks
            assert peak.lag_samples == pytest.approx(6.0, abs=1.5)
            found.append(peak.score / observation.noise_deviation)
        return found

    no_tail = significance(Parameters(weighting="phat-snr", reverberation_level=0.0))
    with_tail = significance(Parameters(weighting="phat-snr"))
    assert all(t > n for t, n in zip(with_tail, no_tail, strict=True))


SYLLABLE_HZ = 4.0


def voice_and_knocks(knock_gain: float, echo_gain: float) -> Block:
    """A voice at lag -6 through every window (noise, its level swinging by syllables);
    30 ms knocks at +15 between syllables, one a window (`knock_gain` times the voice's
    mean amplitude); and the voice's reflection, 2 ms late, arriving at lag +15
    (`echo_gain` times it)."""
    window = round(Parameters().window_s * RATE_HZ)
    syllables = 1.0 + 0.8 * np.sin(
        2 * math.pi * SYLLABLE_HZ * np.arange(round(2.0 * RATE_HZ)) / RATE_HZ
    )
    steady = band_noise(2.0, 60, 300.0, 4000.0) * syllables
    knocks = np.zeros_like(steady)
    burst = round(0.03 * RATE_HZ)
    # 4 syllables a second, one a window: each knock sounds between two of them.
    trough = round(0.75 / SYLLABLE_HZ * RATE_HZ) - burst // 2
    for start in range(trough, steady.size - burst, window):
        knocks[start : start + burst] = knock_gain * band_noise(0.03, start, 300.0, 4000.0)
    echo = echo_gain * np.concatenate([np.zeros(96), steady[:-96]])
    mic0 = steady + knocks + echo
    mic1 = fractional_delay(steady, -6.0) + fractional_delay(knocks + echo, 15.0)
    channels = np.stack([mic0, mic1]) + 1e-4 * np.random.default_rng(61).standard_normal(
        (2, mic0.size)
    )
    return Block((0.05 * channels).astype(np.float32), RATE_HZ, 0.0)


def test_a_knock_that_is_the_strongest_of_its_frames_is_a_windows_further_peak() -> None:
    """The voice holds each window; a knock between syllables holds the two frames it
    sounds in and is every window's second peak. The voice's echo at the knock's lag, in
    all the voice's frames, is out-voted in each: no window holds it, while the plain
    correlation keeps it as a second peak."""
    knocked = DelayEstimator(PAIR, Parameters()).observe(voice_and_knocks(1.5, 0.0))[1:]
    for observation in knocked:
        assert [round(p.lag_samples) for p in observation.peaks] == [-6, 15]
        assert observation.peaks[1].score / observation.noise_deviation > 4.5
    echoed = voice_and_knocks(0.0, 0.9)
    for observation in DelayEstimator(PAIR, Parameters()).observe(echoed)[1:]:
        assert [round(p.lag_samples) for p in observation.peaks] == [-6]
    for observation in DelayEstimator(PAIR, Parameters(weighting="phat")).observe(echoed)[1:]:
        assert [round(p.lag_samples) for p in observation.peaks] == [-6, 15]
