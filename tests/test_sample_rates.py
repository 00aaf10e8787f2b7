"""A recording's rate changes nothing but the audio: lags are counted at 48 kHz at least."""

import math
from pathlib import Path

import numpy as np
import pytest

from earshot.audio.block import Block
from earshot.audio.bundle import open_bundle
from earshot.dsp.estimator import DelayEstimator, lag_rate_hz
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import evidence_peaks
from earshot.params import Parameters
from earshot.replay import replay_bundle
from earshot.sim.freefield import fractional_delay
from earshot.sim.mission import simulate_to_bundle
from earshot.sim.scenario import load_scenario

MICS_M = ((0.0, 0.10), (0.0, -0.10))


def test_lags_are_counted_at_48_khz_at_least() -> None:
    assert lag_rate_hz(16000) == 48000.0
    assert lag_rate_hz(44100) == 48000.0
    assert lag_rate_hz(48000) == 48000.0
    assert lag_rate_hz(96000) == 96000.0


@pytest.mark.parametrize("lag_16k", [2.3, -5.55, 8.7])
def test_audio_at_16_khz_gives_evidence_and_peaks_in_48_khz_lags(lag_16k: float) -> None:
    pair = PairGeometry.from_mics(MICS_M, 48000.0, 343.0)
    estimator = DelayEstimator(pair, Parameters(), audio_rate_hz=16000.0)
    source = np.random.default_rng(7).standard_normal(8000)
    channels = np.stack([source, fractional_delay(source, lag_16k)])
    block = Block((0.05 * channels).astype(np.float32), 16000.0, 0.0)
    observation = estimator.observe(block)[0]
    assert observation.duration_s == pytest.approx(0.25)
    assert observation.evidence.shape == (pair.lag_count,) == (57,)
    peak = observation.peaks[0]
    assert peak.lag_samples == pytest.approx(3 * lag_16k, abs=0.05)
    assert peak.lag_s == pytest.approx(lag_16k / 16000.0, abs=0.05 / 48000.0)
    # The evidence itself, placed between its samples, holds the lag to a tenth of a
    # 48 kHz sample (a 16 kHz sample's parabola was off by up to 0.15 of its own).
    deviation = observation.noise_deviation
    placed = evidence_peaks(observation.evidence, deviation, pair.max_lag_samples, 4.0, 1, 0.5)
    assert placed[0][0] == pytest.approx(3 * lag_16k, abs=0.1)


def test_audio_faster_than_its_lags_or_at_another_rate_is_refused() -> None:
    pair = PairGeometry.from_mics(MICS_M, 48000.0, 343.0)
    with pytest.raises(ValueError, match="96000 Hz for lags counted at 48000 Hz"):
        DelayEstimator(pair, Parameters(), audio_rate_hz=96000.0)
    estimator = DelayEstimator(pair, Parameters(), audio_rate_hz=16000.0)
    with pytest.raises(ValueError, match="block at 48000 Hz, estimator built for 16000 Hz"):
        estimator.observe(Block(np.zeros((2, 24000), dtype=np.float32), 48000.0, 0.0))


def test_a_source_recorded_at_16_khz_is_placed_as_at_48_khz(
    repo_root: Path, tmp_path: Path
) -> None:
    # The suite's knocking in a free-field corner, recorded at both rates.
    scenario = load_scenario(repo_root / "tests" / "scenarios" / "ff-knocking-corner.yaml")
    (source,) = scenario.sources
    errors_m = {}
    for rate_hz in (16000, 48000):
        bundle_dir = tmp_path / str(rate_hz)
        simulate_to_bundle(scenario.model_copy(update={"sample_rate_hz": rate_hz}), bundle_dir)
        export = replay_bundle(open_bundle(bundle_dir), Parameters())
        assert len(export.victims) == 1, rate_hz
        victim = export.victims[0]
        errors_m[rate_hz] = math.dist((victim.x_m, victim.y_m), (source.x_m, source.y_m))
    # Its lags counted in 16 kHz samples, the 16 kHz recording placed it 0.023 m off.
    assert errors_m[48000] < 0.015
    assert errors_m[16000] < 0.015
