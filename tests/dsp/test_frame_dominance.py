import math

import numpy as np
import pytest

from earshot.dsp.frame_dominance import FRAMES_AGREEING_MIN, frame_dominant_peaks
from earshot.dsp.gcc import steering
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import PeakFinder, raised_significance_min
from earshot.dsp.phase_kernel import frame_votes, kernel_moments
from earshot.dsp.spectra import FrameLayout
from earshot.params import Parameters

RATE_HZ = 48000.0
PAIR = PairGeometry(0.2, 0.0, (0.0, 0.0), RATE_HZ, 343.0)
K = PAIR.max_integer_lag
LAGS = np.arange(-K, K + 1).astype(np.float64)
PARAMS = Parameters()
OMEGA = 2 * math.pi * FrameLayout.for_rate(RATE_HZ, PARAMS).band_frequencies_hz / RATE_HZ
STEERING = steering(OMEGA, LAGS)
ALPHA = PARAMS.phase_kernel_alpha
FRAMES = FrameLayout.for_rate(RATE_HZ, PARAMS).frames_per_window
LOBE = PeakFinder(OMEGA, RATE_HZ, PAIR.max_lag_samples, 8, 3, 4.0).main_lobe_half_width
DEVIATION = 0.01


def window(lag_per_frame: list[float]) -> np.ndarray:
    """One window's frames, each frame's every bin voting for its own lag."""
    return np.stack([np.exp(-1j * OMEGA * lag) for lag in lag_per_frame])[np.newaxis]


def dominant(phase: np.ndarray, weight: np.ndarray, strongest: float, most: int = 2) -> tuple:
    significance = frame_votes(phase, weight, STEERING, ALPHA).significance(0)
    return frame_dominant_peaks(
        significance, strongest, LOBE, PAIR.max_lag_samples, 4.0, most, DEVIATION, RATE_HZ
    )


def test_a_source_that_is_the_strongest_of_frames_of_its_own_is_a_further_peak() -> None:
    # A voice at lag 5 sounds through the window; a knock at -12 holds frames 3 and 4.
    lags = [5.0] * FRAMES
    lags[3] = lags[4] = -12.3
    weight = np.ones((1, FRAMES, OMEGA.size), dtype=np.float32)
    (knock,) = dominant(window(lags), weight, 5.0)
    assert knock.lag_samples == pytest.approx(-12.3, abs=0.1)
    assert knock.lag_s == pytest.approx(knock.lag_samples / RATE_HZ)
    # Scored its two frames' summed vote at its integer lag, in their noise deviations,
    # times the window's deviation.
    lags[3] = lags[4] = -12.0
    (knock,) = dominant(window(lags), weight, 5.0)
    mean, variance = kernel_moments(ALPHA)
    one_frame = (1.0 - mean) * OMEGA.size / math.sqrt(1.5 * variance * OMEGA.size)
    assert knock.score / DEVIATION == pytest.approx(one_frame * math.sqrt(2), rel=1e-3)


def test_one_frame_is_not_enough_and_a_sound_inside_the_strongest_lobe_is_not_another() -> None:
    weight = np.ones((1, FRAMES, OMEGA.size), dtype=np.float32)
    lags = [5.0] * FRAMES
    lags[6] = -12.0
    assert FRAMES_AGREEING_MIN == 2
    assert dominant(window(lags), weight, 5.0) == ()
    inside = [5.0] * FRAMES
    inside[3] = inside[4] = 5.0 + LOBE - 0.6
    assert dominant(window(inside), weight, 5.0) == ()
    outside = [5.0] * FRAMES
    outside[3] = outside[4] = 5.0 + LOBE + 0.6
    assert len(dominant(window(outside), weight, 5.0)) == 1


def test_an_echo_out_voted_by_its_source_in_every_frame_is_no_further_peak() -> None:
    # A reflection in every frame, on a third of the bins: it never is a frame's strongest.
    phase = window([5.0] * FRAMES)
    phase[..., ::3] = window([-12.0] * FRAMES)[..., ::3]
    weight = np.ones(phase.shape, dtype=np.float32)
    assert dominant(phase, weight, 5.0) == ()
    # The same bins sounding alone in two frames of their own are a source.
    phase[0, 3:5] = window([-12.0, -12.0])[0]
    assert [round(p.lag_samples) for p in dominant(phase, weight, 5.0)] == [-12]


def test_a_tones_alias_voted_as_high_in_every_frame_is_not_a_source() -> None:
    # One bin (a tone): its votes are periodic in its period, as high at every alias.
    tone = int(np.argmin(np.abs(OMEGA * RATE_HZ / (2 * math.pi) - 2000.0)))
    period = 2 * math.pi / OMEGA[tone]
    weight = np.zeros((1, FRAMES, OMEGA.size), dtype=np.float32)
    weight[..., tone] = 1.0
    lag = round(period / 2) * 1.0  # the alias at lag - period lies inside the range too
    phase = window([lag] * FRAMES)
    votes = frame_votes(phase, weight, STEERING, ALPHA).significance(0)
    alias = int(np.argmax(votes[0])) - K
    assert abs(alias - (lag - period)) < 0.6  # the first of equals: the frames' strongest
    assert dominant(phase, weight, lag) == ()


@pytest.mark.parametrize(("bins", "found"), [(4, False), (6, True)])
def test_each_frames_vote_must_pass_the_bar_raised_for_the_windows_frames(
    bins: int, found: bool
) -> None:
    # Frames that hold only `bins` bins, all voting for -12: 2.08·√bins deviations high.
    bar = raised_significance_min(4.0, FRAMES)
    mean, variance = kernel_moments(ALPHA)
    height = (1.0 - mean) * bins / math.sqrt(1.5 * variance * bins)
    assert (height >= bar) == found
    lags = [5.0] * FRAMES
    lags[3] = lags[4] = -12.0
    weight = np.ones((1, FRAMES, OMEGA.size), dtype=np.float32)
    weight[0, 3:5] = 0.0
    weight[0, 3:5, 40 : 40 + bins] = 1.0
    assert len(dominant(window(lags), weight, 5.0)) == int(found)


def test_several_further_sources_come_most_agreed_first_and_at_most_as_many_as_asked() -> None:
    lags = [5.0] * FRAMES
    lags[1] = lags[2] = -20.0
    lags[6] = lags[7] = lags[8] = 18.0
    weight = np.ones((1, FRAMES, OMEGA.size), dtype=np.float32)
    peaks = dominant(window(lags), weight, 5.0)
    assert [round(p.lag_samples) for p in peaks] == [18, -20]
    assert peaks[0].score > peaks[1].score  # three frames' votes against two
    assert [round(p.lag_samples) for p in dominant(window(lags), weight, 5.0, most=1)] == [18]
    assert dominant(window(lags), weight, 5.0, most=0) == ()


def test_frames_of_no_weight_hold_nothing() -> None:
    weight = np.zeros((1, FRAMES, OMEGA.size), dtype=np.float32)
    votes = frame_votes(window([-12.0] * FRAMES), weight, STEERING, ALPHA)
    assert not votes.significance(0).any()
    assert dominant(window([-12.0] * FRAMES), weight, 5.0) == ()
