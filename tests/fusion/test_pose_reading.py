import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.stats

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import evidence_peaks, raised_significance_min
from earshot.fusion.measurement import Measurement, pose_reading
from earshot.fusion.sensor_models import silent as silent_reading
from earshot.params import Parameters

PAIR = PairGeometry(0.2, math.pi / 2, (1.0, 2.0), 48000.0, 343.0)
LAGS = np.arange(-PAIR.max_integer_lag, PAIR.max_integer_lag + 1)


def bump(lag: float, height: float) -> np.ndarray:
    """A band-limited-looking peak: a raised cosine two lags wide either side."""
    return height * np.clip(np.cos((LAGS - lag) * math.pi / 4), 0, None) * (np.abs(LAGS - lag) < 2)


def window(evidence: np.ndarray, energy_dbfs: float = -30.0, t_s: float = 0.0) -> Measurement:
    return Measurement(
        robot="r1",
        t_s=t_s,
        pair=PAIR,
        energy_dbfs=energy_dbfs,
        evidence=evidence.astype(np.float32),
        noise_deviation=0.06,
        peak_lags_samples=(),
        peak_scores=(),
    )


def test_a_source_too_weak_for_any_window_stands_out_in_the_pose() -> None:
    rng = np.random.default_rng(4)
    params = Parameters()
    windows = [
        window(bump(7.3, 0.15) + rng.normal(0, 0.06, LAGS.size), t_s=i * 0.25) for i in range(16)
    ]
    singles = [
        evidence_peaks(w.evidence, w.noise_deviation, PAIR.max_lag_samples, 4.0, 3, 0.5)
        for w in windows
    ]
    assert sum(bool(p) and abs(p[0][0] - 7.3) < 1 for p in singles) < 8
    reading = pose_reading(windows, params)
    assert reading.noise_deviation == pytest.approx(0.06 / 4)
    assert reading.peak_lags_samples[0] == pytest.approx(7.3, abs=0.5)
    assert reading.t_s == windows[8].t_s


def test_silent_windows_are_left_out_and_a_pose_is_silent_only_without_a_source() -> None:
    params = Parameters()
    loud = window(bump(-5.0, 0.9), energy_dbfs=-30.0)
    quiet = window(bump(12.0, 0.9), energy_dbfs=-90.0)
    reading = pose_reading([quiet, loud, quiet], params)
    assert reading.peak_lags_samples == pytest.approx((-5.0,), abs=0.3)
    assert reading.energy_dbfs == pytest.approx(-30.0)
    noise = window(np.random.default_rng(1).normal(0, 0.06, LAGS.size), energy_dbfs=-90.0)
    silent = pose_reading([noise, noise], params)
    assert silent.peak_lags_samples == ()
    assert silent.energy_dbfs < params.energy_threshold_dbfs
    # Below T but coherent (a quiet microphone): the source is heard all the same.
    heard = pose_reading([quiet, quiet], params)
    assert heard.peak_lags_samples == pytest.approx((12.0,), abs=0.3)
    assert not silent_reading(heard, params)
    assert silent_reading(silent, params)


def test_evidence_peaks_finds_separate_sources_but_not_shoulders_or_echoes() -> None:
    evidence = bump(-10.0, 0.8) + bump(9.6, 0.6)
    peaks = evidence_peaks(evidence, 0.05, PAIR.max_lag_samples, 4.0, 3, 0.5)
    assert [round(lag) for lag, _ in peaks] == [-10, 10]
    assert peaks[1][0] == pytest.approx(9.6, abs=0.2)
    echo = bump(-10.0, 0.8) + bump(9.6, 0.3)  # below half the direct sound
    assert len(evidence_peaks(echo, 0.05, PAIR.max_lag_samples, 4.0, 3, 0.5)) == 1
    wide = 0.8 * np.clip(1 - np.abs(LAGS - 3) / 8, 0, None)  # one wide lobe, no second source
    assert len(evidence_peaks(wide, 0.05, PAIR.max_lag_samples, 4.0, 3, 0.0)) == 1
    assert evidence_peaks(0.1 * evidence, 0.05, PAIR.max_lag_samples, 4.0, 3, 0.5) == ()


def detecting(evidence: np.ndarray, lag: float, t_s: float) -> Measurement:
    """A window whose own peak search found a source at `lag`, 8 noise deviations high."""
    return replace(window(evidence, t_s=t_s), peak_lags_samples=(lag,), peak_scores=(0.48,))


def taking_turns(rng: np.random.Generator) -> list[Measurement]:
    """Knocking holds six windows of a pose, a voice the other two."""
    knocks = [
        detecting(bump(-10.0, 0.9) + rng.normal(0, 0.06, LAGS.size), -10.0, 0.25 * i)
        for i in range(6)
    ]
    calls = [
        detecting(bump(12.0, 0.5) + rng.normal(0, 0.06, LAGS.size), 12.0, 1.5 + 0.25 * i)
        for i in range(2)
    ]
    return knocks + calls


def test_a_source_that_holds_a_few_windows_only_is_a_peak_of_the_pose() -> None:
    params = Parameters()
    windows = taking_turns(np.random.default_rng(7))
    mean_only = evidence_peaks(
        np.mean([w.evidence for w in windows], axis=0),
        0.06 / math.sqrt(len(windows)),
        PAIR.max_lag_samples,
        params.peak_significance_min,
        params.max_sources,
        params.secondary_peak_ratio_min,
    )
    assert [round(lag) for lag, _ in mean_only] == [-10]  # the mean hides the voice
    reading = pose_reading(windows, params)
    assert reading.peak_lags_samples == pytest.approx((-10.0, 12.0), abs=0.3)
    # Its score is its significance in its window, in the pose's noise deviations.
    assert reading.peak_scores[1] / reading.noise_deviation == pytest.approx(8.0)


def test_a_windows_further_peak_is_a_detection_of_the_pose_too() -> None:
    # A voice holds every window; knocks are the strongest of a few frames of two windows
    # (their further peak, see dsp.frame_dominance), lost in the windows' evidence.
    params = Parameters()
    rng = np.random.default_rng(9)
    voice = [
        detecting(bump(-10.0, 0.9) + rng.normal(0, 0.06, LAGS.size), -10.0, 0.25 * i)
        for i in range(8)
    ]
    assert pose_reading(voice, params).peak_lags_samples == pytest.approx((-10.0,), abs=0.3)
    knocked = [
        replace(w, peak_lags_samples=(-10.0, 14.0), peak_scores=(0.48, 0.36)) if i in (2, 5) else w
        for i, w in enumerate(voice)
    ]
    reading = pose_reading(knocked, params)
    assert reading.peak_lags_samples == pytest.approx((-10.0, 14.0), abs=0.3)
    assert reading.peak_scores[1] / reading.noise_deviation == pytest.approx(6.0)
    # Below the bar raised for the pose's eight windows (4.47 deviations) it is not.
    weak = [replace(w, peak_scores=(0.48, 0.25)) if len(w.peak_scores) == 2 else w for w in knocked]
    assert pose_reading(weak, params).peak_lags_samples == pytest.approx((-10.0,), abs=0.3)


def test_a_window_detection_inside_the_main_lobe_of_a_pose_peak_adds_nothing() -> None:
    params = Parameters()
    rng = np.random.default_rng(8)
    shoulder = detecting(bump(-10.0, 0.9) + rng.normal(0, 0.06, LAGS.size), -7.0, 2.0)
    windows = [*taking_turns(rng)[:6], shoulder]
    assert pose_reading(windows, params).peak_lags_samples == pytest.approx((-10.0,), abs=0.3)


def test_set_aside_lags_are_neither_mean_peaks_nor_window_detections() -> None:
    params = Parameters()
    reading = pose_reading(taking_turns(np.random.default_rng(7)), params, (-10.0,))
    assert reading.peak_lags_samples == pytest.approx((12.0,), abs=0.3)


@pytest.mark.parametrize("windows", [2, 3, 8, 16, 40])
def test_the_window_bar_lets_noise_pass_in_any_window_as_rarely_as_in_one(windows: int) -> None:
    bar = raised_significance_min(4.0, windows)
    assert scipy.stats.norm.sf(bar) * windows == pytest.approx(scipy.stats.norm.sf(4.0), rel=1e-9)
    assert bar > raised_significance_min(4.0, windows - 1)
    assert raised_significance_min(4.0, 1) == 4.0


def test_a_window_detection_of_one_window_in_eight_must_clear_the_raised_bar() -> None:
    params = Parameters()
    bar = raised_significance_min(params.peak_significance_min, 8)  # 4.47 noise deviations
    windows = taking_turns(np.random.default_rng(7))  # eight loud windows
    deviation = windows[-1].noise_deviation

    def with_voice_at(significance: float) -> list[Measurement]:
        voice = replace(windows[-1], peak_scores=(significance * deviation,))
        return [*windows[:6], replace(windows[6], peak_lags_samples=(), peak_scores=()), voice]

    passing = pose_reading(with_voice_at(bar + 0.05), params)
    assert passing.peak_lags_samples == pytest.approx((-10.0, 12.0), abs=0.3)
    # Above the one-window bar of 4 deviations, below the bar for eight windows: noise's.
    failing = pose_reading(with_voice_at(bar - 0.05), params)
    assert params.peak_significance_min < bar - 0.05
    assert failing.peak_lags_samples == pytest.approx((-10.0,), abs=0.3)


def lobe(lag: float, height: float) -> np.ndarray:
    """A voice's main lobe: a raised cosine four lags wide either side."""
    return height * np.clip(np.cos((LAGS - lag) * math.pi / 8), 0, None) * (np.abs(LAGS - lag) < 4)


TONE = 0.25 * np.cos(2 * math.pi * (LAGS - 15.0) / 40.0)
"""What a tone's windows hold about the voice's lag: a slope that pulls its peak aside."""


def mean_peaks(windows: list[Measurement], params: Parameters) -> list[float]:
    """The peaks of the windows' plain mean evidence, as the pose's mean finds them."""
    peaks = evidence_peaks(
        np.mean([w.evidence for w in windows], axis=0).astype(np.float32),
        0.06 / math.sqrt(len(windows)),
        PAIR.max_lag_samples,
        params.peak_significance_min,
        params.max_sources,
        params.secondary_peak_ratio_min,
    )
    return [lag for lag, _ in peaks]


def voice_in(count: int) -> list[Measurement]:
    """Twelve windows: a voice at lag 10 is the strongest in `count`, a tone's slope in the rest."""
    heard = [detecting(lobe(10.0, 0.9), 10.0, 0.25 * i) for i in range(count)]
    return heard + [window(TONE, t_s=0.25 * i) for i in range(count, 12)]


def test_a_source_heard_in_some_windows_is_placed_by_those_windows() -> None:
    params = Parameters()
    windows = voice_in(4)
    (pulled,) = mean_peaks(windows, params)
    assert pulled - 10.0 > 0.2  # the tone's windows pull the mean's peak towards 15
    assert pose_reading(windows, params).peak_lags_samples == pytest.approx((10.0,), abs=1e-9)


def test_a_source_heard_in_every_window_or_in_one_stays_where_the_mean_has_it() -> None:
    params = Parameters()
    for windows in (voice_in(12), voice_in(1)):
        assert pose_reading(windows, params).peak_lags_samples == pytest.approx(
            tuple(mean_peaks(windows, params)), abs=1e-9
        )
    # A window with no detection of its own hears nothing of it.
    quiet = [replace(w, peak_lags_samples=(), peak_scores=()) for w in voice_in(4)]
    assert pose_reading(quiet, params).peak_lags_samples == pytest.approx(
        tuple(mean_peaks(quiet, params)), abs=1e-9
    )


def test_a_mean_that_holds_several_sources_keeps_its_peaks() -> None:
    params = Parameters()
    knocks = [detecting(lobe(-10.0, 0.9), -10.0, 0.25 * i) for i in range(4)]
    tones = [window(TONE, t_s=2.0 + 0.25 * i) for i in range(2)]
    windows = [*knocks, *voice_in(12)[:4], *tones]
    plain = mean_peaks(windows, params)
    assert len(plain) == 2
    voice = min(plain, key=lambda lag: abs(lag - 10.0))
    assert abs(voice - 10.0) > 0.05  # the voice's own windows would place it at 10
    assert pose_reading(windows, params).peak_lags_samples == pytest.approx(tuple(plain), abs=1e-9)
