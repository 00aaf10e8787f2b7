"""Onsets: a tone is placed where it began, not where the room's echoes turn it."""

import math

import numpy as np
import pytest

from earshot.audio.block import Block
from earshot.dsp.estimator import DelayEstimator
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.onsets import (
    ONSET_MEMORY_S,
    OnsetLayout,
    ToneOnset,
    onset_cross,
    onset_phased,
    rising_votes,
    tone_onset,
)
from earshot.dsp.peaks import PeakFinder
from earshot.dsp.spectra import FrameLayout, window_spectra
from earshot.params import Parameters

RATE_HZ = 48000.0
TONE_HZ = 3200.0
PERIOD_SAMPLES = RATE_HZ / TONE_HZ  # 15: a tone's aliases lie this many lags apart
GEOMETRY = PairGeometry(0.2, 0.0, (0.0, 0.0), RATE_HZ, 343.0)
PARAMS = Parameters()
LAYOUT = FrameLayout.for_rate(RATE_HZ, PARAMS)
ONSETS = OnsetLayout(LAYOUT, PARAMS)
FINDER = PeakFinder(
    2.0 * math.pi * ONSETS.band_frequencies_hz / RATE_HZ,
    RATE_HZ,
    GEOMETRY.max_lag_samples,
    8,
    1,
    5.0,
)


def delayed(signal: np.ndarray, lag_samples: int) -> np.ndarray:
    """The signal heard `lag_samples` later (zeros before)."""
    return np.concatenate([np.zeros(lag_samples), signal[: signal.size - lag_samples]])


def beep(start_s: float, stop_s: float, seconds: float) -> np.ndarray:
    """A 3.2 kHz tone from `start_s` to `stop_s`, with 2 ms raised-cosine edges."""
    t_s = np.arange(round(seconds * RATE_HZ)) / RATE_HZ
    edge = np.clip(np.minimum(t_s - start_s, stop_s - t_s) / 0.002, 0.0, 1.0)
    return (0.5 - 0.5 * np.cos(math.pi * edge)) * np.sin(2 * math.pi * TONE_HZ * t_s)


def heard(channels: tuple[np.ndarray, np.ndarray], seed: int = 0) -> np.ndarray:
    """The two channels with a sensor noise 34 dB below the tone, as float32 (2, frames)."""
    rng = np.random.default_rng(seed)
    pair = np.stack(channels) * 0.05 + 1e-3 * rng.standard_normal((2, channels[0].size))
    return pair.astype(np.float32)


def alias_offset(lag: float, true_lag: float) -> float:
    """How far a lag lies from the nearest alias of the true one (a period apart)."""
    offset = (lag - true_lag) % PERIOD_SAMPLES
    return min(offset, PERIOD_SAMPLES - offset)


def test_a_tone_that_begins_in_a_window_is_placed_on_its_delay() -> None:
    tone = beep(0.1, 0.25, 0.25)
    onset = onset_cross(heard((tone, delayed(tone, 7))), ONSETS)
    assert onset.shape == (1, ONSETS.band_bins.stop - ONSETS.band_bins.start)
    found = tone_onset(onset[0], ONSETS, FINDER)
    assert found is not None
    assert alias_offset(found.lag_samples, 7.0) < 0.3
    assert found.low_hz < TONE_HZ < found.high_hz
    # the tone's band, not the whole band
    assert found.low_hz > 1500.0
    assert found.high_hz < 5000.0


def test_only_the_windows_judged_are_cut_into_onset_frames() -> None:
    tone = beep(0.1, 0.25, 0.5)
    pair = heard((tone, delayed(tone, 7)))
    every = onset_cross(pair, ONSETS)
    first = onset_cross(pair, ONSETS, np.array([True, False]))
    assert np.abs(every[0]).sum() > 2.0
    assert np.array_equal(first[0], every[0])
    assert not first[1].any()


def test_a_steady_tone_and_silence_hold_no_onset() -> None:
    steady = beep(-1.0, 2.0, 0.25)
    assert (
        tone_onset(onset_cross(heard((steady, delayed(steady, 7))), ONSETS)[0], ONSETS, FINDER)
        is None
    )
    quiet = np.zeros(12000)
    assert tone_onset(onset_cross(heard((quiet, quiet)), ONSETS)[0], ONSETS, FINDER) is None


def test_a_broadband_onset_is_no_tones() -> None:
    rng = np.random.default_rng(4)
    t_s = np.arange(12000) / RATE_HZ
    burst = rng.standard_normal(12000) * (t_s >= 0.1)
    onset = onset_cross(heard((burst, delayed(burst, 7))), ONSETS)
    assert np.abs(onset).sum() > 2.0  # it rose: it votes
    assert tone_onset(onset[0], ONSETS, FINDER) is None  # but it has one delay, no aliases


def test_an_onset_at_a_windows_start_is_judged_by_the_end_of_the_window_before() -> None:
    # A beep 5 ms into a window: its first frames' memory is the 20 ms before them.
    assert ONSET_MEMORY_S > 0.005
    tone = beep(0.255, 0.5, 0.5)
    pair = heard((tone, delayed(tone, 7)))
    found = tone_onset(onset_cross(pair, ONSETS)[1], ONSETS, FINDER)
    assert found is not None
    assert alias_offset(found.lag_samples, 7.0) < 0.3
    # The second window alone, with the samples before it or without them.
    second = pair[:, 12000:]
    before = pair[:, 12000 - ONSETS.memory_samples : 12000]
    with_memory = onset_cross(second, ONSETS, before=before)[0]
    assert np.array_equal(with_memory, onset_cross(pair, ONSETS)[1])
    # Unknown (a stream's start, a gap): its first frames only serve as memory.
    assert tone_onset(onset_cross(second, ONSETS)[0], ONSETS, FINDER) is None


def test_a_block_after_a_gap_has_no_memory_of_the_one_before() -> None:
    tone = beep(0.255, 0.5, 0.5)
    pair = heard((tone, delayed(tone, 7)))
    window_s = LAYOUT.window_frames / RATE_HZ
    joined = DelayEstimator(GEOMETRY, PARAMS)
    joined.hear(Block(pair[:, :12000].copy(), RATE_HZ, 0.0))
    after_gap = DelayEstimator(GEOMETRY, PARAMS)
    after_gap.hear(Block(pair[:, :12000].copy(), RATE_HZ, 0.0))
    second = Block(pair[:, 12000:].copy(), RATE_HZ, window_s)
    late = Block(pair[:, 12000:].copy(), RATE_HZ, window_s + 1.0)
    assert joined._memory_before(second) is not None
    assert after_gap._memory_before(late) is None


def echoed(direct_lag: int, echo_lag: int, echo_gain: float, echo_delay_s: float) -> np.ndarray:
    """A beep heard directly at `direct_lag` and, `echo_delay_s` later, louder, at `echo_lag`.

    Like a room at a few metres: the steady tone's phase is mostly the echo's.
    """
    tone = beep(0.1, 0.6, 1.0)
    late = delayed(tone, round(echo_delay_s * RATE_HZ))
    # Both channels 20 samples later, so that either lag may be negative.
    mic0 = delayed(tone + echo_gain * late, 20)
    mic1 = delayed(tone, 20 + direct_lag) + echo_gain * delayed(late, 20 + echo_lag)
    return heard((mic0, mic1))


@pytest.mark.parametrize("direct_lag", [7, -4])
def test_a_tone_in_an_echoing_room_is_placed_where_it_began(direct_lag: int) -> None:
    samples = echoed(direct_lag, -18 if direct_lag > 0 else 20, 3.0, 0.008)
    block = Block(samples, RATE_HZ, 0.0)
    by_steady = DelayEstimator(GEOMETRY, PARAMS.model_copy(update={"tone_onsets": False}))
    by_onset = DelayEstimator(GEOMETRY, PARAMS)
    steady_peaks = [o.peaks[0].lag_samples for o in by_steady.observe(block) if o.peaks]
    onset_peaks = [o.peaks[0].lag_samples for o in by_onset.observe(block) if o.peaks]
    assert steady_peaks
    assert onset_peaks
    # The echo turns the steady phase off the direct sound's aliases...
    assert all(alias_offset(lag, direct_lag) > 2.0 for lag in steady_peaks)
    # ...and the onset puts every window of the beep back on them, those after the
    # one it began in too.
    assert len(onset_peaks) == 3  # the beep sounds in windows 0 to 2
    assert all(alias_offset(lag, direct_lag) < 1.0 for lag in onset_peaks)


def test_a_recording_heard_as_one_observation_places_a_tone_where_it_began() -> None:
    samples = echoed(7, -18, 3.0, 0.008)
    blocks = [Block(samples, RATE_HZ, 0.0)]
    by_steady = DelayEstimator(GEOMETRY, PARAMS.model_copy(update={"tone_onsets": False}))
    steady = by_steady.observe_recording(blocks)
    placed = DelayEstimator(GEOMETRY, PARAMS).observe_recording(blocks)
    assert steady is not None
    assert placed is not None
    assert alias_offset(steady.peaks[0].lag_samples, 7.0) > 2.0
    assert alias_offset(placed.peaks[0].lag_samples, 7.0) < 1.0


def test_a_tone_is_placed_alike_however_its_stream_is_cut() -> None:
    # The onset held passes from block to block: the beep's later windows, heard a
    # window at a time, are phased by the onset heard in an earlier block.
    samples = echoed(7, -18, 3.0, 0.008)
    window = LAYOUT.window_frames
    whole = DelayEstimator(GEOMETRY, PARAMS).observe(Block(samples, RATE_HZ, 0.0))
    cut = DelayEstimator(GEOMETRY, PARAMS)
    pieces = [
        observation
        for start in range(0, samples.shape[1], window)
        for observation in cut.hear(
            Block(samples[:, start : start + window].copy(), RATE_HZ, start / RATE_HZ)
        )
    ] + cut.flush()
    assert [o.peaks for o in pieces] == [o.peaks for o in whole]
    assert all(np.array_equal(a.evidence, b.evidence) for a, b in zip(pieces, whole, strict=True))


def test_onset_phasing_turns_only_the_tones_bins() -> None:
    rng = np.random.default_rng(5)
    samples = rng.standard_normal((2, 24000)).astype(np.float32)
    spectra = window_spectra(samples, LAYOUT)
    tone = ToneOnset(lag_samples=5.0, low_hz=3000.0, high_hz=3400.0)
    omega = 2.0 * math.pi * LAYOUT.band_frequencies_hz / RATE_HZ
    phased = onset_phased(spectra, [tone, None], LAYOUT.band_frequencies_hz, omega)
    bins = tone.bins(LAYOUT.band_frequencies_hz)
    assert bins.sum() > 5
    assert np.array_equal(phased.cross[1], spectra.cross[1])  # no tone held in window 1
    assert np.array_equal(phased.cross[0, ~bins], spectra.cross[0, ~bins])
    assert np.allclose(np.abs(phased.cross[0, bins]), np.abs(spectra.cross[0, bins]), rtol=1e-5)
    expected = np.exp(-1j * omega[bins] * 5.0)
    assert np.allclose(phased.cross[0, bins] / np.abs(phased.cross[0, bins]), expected, atol=1e-5)
    assert onset_phased(spectra, [None, None], LAYOUT.band_frequencies_hz, omega) is spectra


def test_each_frame_is_judged_against_the_most_its_bin_held_in_the_memory_before_it() -> None:
    rng = np.random.default_rng(3)
    windows, bins, frames, memory = 3, 4, 90, 20
    cross = rng.standard_normal((windows, bins, frames)) + 1j * rng.standard_normal(
        (windows, bins, frames)
    )
    cross *= np.exp(2.0 * rng.standard_normal((windows, bins, frames)))  # rises and falls
    cross[:, :, 40:45] = 0.0  # silent frames vote for nothing
    cross[0, 0, 60:] = cross[0, 0, 59]  # a steady bin: equal powers
    cross = cross.astype(np.complex64)
    first_voting = np.array([memory, 2 * memory, 35], dtype=np.int64)
    expected = np.zeros((windows, bins), dtype=np.complex128)
    for window in range(windows):
        for k in range(bins):
            power = np.abs(cross[window, k])
            for frame in range(first_voting[window], frames):
                if power[frame] > 0.0:
                    vote = 1.0 - 4.0 * power[frame - memory : frame].max() / power[frame]
                    if vote > 0.0:
                        expected[window, k] += vote / power[frame] * cross[window, k, frame]
    summed = rising_votes(cross, memory, 4.0, first_voting)
    assert np.count_nonzero(expected) >= windows * bins // 2  # rises did vote
    np.testing.assert_allclose(summed, expected, rtol=1e-5, atol=1e-6)
