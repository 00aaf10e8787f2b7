"""Measurements: an observation joined with the pose its robot had at the window's middle.

Measurements are the facts the map is computed from: each holds what the sensor model
needs (where the pair was, which way its axis pointed, the evidence at every lag and
the detected peaks) and nothing else, so that fusion is a function of the list of
measurements and the parameters.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import (
    band_main_lobe_half_width,
    evidence_peaks,
    lags_within,
    positive_lobe,
)
from earshot.dsp.spectra import RealArray
from earshot.params import Parameters
from earshot.poses import PoseTable


@dataclass(frozen=True)
class Measurement:
    """One reading of one robot's microphone pair, in the map frame.

    `pair` is the microphone pair placed in the map frame (its centre and axis are
    world coordinates). `evidence` is the normalised correlation at the integer lags
    -K … K and `noise_deviation` its deviation under pure noise; `peak_lags_samples`
    and `peak_scores` are the detected sources, strongest first.
    """

    robot: str
    t_s: float
    pair: PairGeometry
    energy_dbfs: float
    evidence: RealArray
    noise_deviation: float
    peak_lags_samples: tuple[float, ...]
    peak_scores: tuple[float, ...]

    @property
    def detected(self) -> bool:
        """Whether the reading holds a source (a peak passed both thresholds)."""
        return bool(self.peak_lags_samples)


@dataclass(frozen=True)
class JoinedMeasurements:
    """The measurements of a run of observations, and how many had no pose."""

    measurements: list[Measurement]
    unposed: int


def join_poses(
    robot: str,
    observations: Iterable[Observation],
    poses: PoseTable,
    geometry: PairGeometry,
) -> JoinedMeasurements:
    """Place each observation at its robot's pose at the window's middle.

    No pose, no measurement: observations outside the pose table are counted.
    """
    measurements: list[Measurement] = []
    unposed = 0
    cx, cy = geometry.center_m
    for observation in observations:
        pose = poses.at(observation.t_s)
        if pose is None:
            unposed += 1
            continue
        cos_yaw, sin_yaw = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
        world_pair = replace(
            geometry,
            center_m=(
                pose.x_m + cos_yaw * cx - sin_yaw * cy,
                pose.y_m + sin_yaw * cx + cos_yaw * cy,
            ),
            axis_rad=pose.yaw_rad + geometry.axis_rad,
        )
        measurements.append(
            Measurement(
                robot=robot,
                t_s=observation.t_s,
                pair=world_pair,
                energy_dbfs=observation.energy_dbfs,
                evidence=np.asarray(observation.evidence, dtype=np.float32),
                noise_deviation=observation.noise_deviation,
                peak_lags_samples=tuple(p.lag_samples for p in observation.peaks),
                peak_scores=tuple(p.score for p in observation.peaks),
            )
        )
    return JoinedMeasurements(measurements, unposed)


def pose_reading(
    readings: list[Measurement], params: Parameters, set_aside_lags: tuple[float, ...] = ()
) -> Measurement:
    """What a robot heard from one pose, as one reading: its loud readings' mean evidence.

    The readings are one robot's from one place. Averaging the evidence of those whose
    energy reaches the threshold T lowers the noise floor by the square root of their
    number, so that a voice in a reverberant room, too weak for any single window,
    stands out; the peaks are sought again in that mean. With no loud reading, the pose
    is silent unless the mean of all its readings still holds a significant peak.

    Sources take turns (a voice between knocks, a beep between words): one that holds
    a few windows only is lost in the mean beside a louder one that holds the others.
    So, when the mean holds a source, each loud window's own strongest detection where
    the pose's peaks leave room is a peak of the pose too (see
    `_with_window_detections`), up to `max_sources`.

    The lobes at `set_aside_lags` (known to hold no source: the robot's own noise, see
    `fusion.egonoise`) are barred, so what the pose holds besides them is judged
    against the noise floor rather than against the peak set aside.
    """
    loud = [m for m in readings if m.energy_dbfs >= params.energy_threshold_dbfs]
    # With none loud, all are averaged: T is an absolute level and microphones' gains
    # differ, while the significance test of the peaks is not fooled by the gain.
    mean = _mean_reading(loud or readings, readings[len(readings) // 2], params, set_aside_lags)
    return _with_window_detections(mean, loud, params, set_aside_lags)


def _with_window_detections(
    mean: Measurement,
    windows: list[Measurement],
    params: Parameters,
    set_aside_lags: tuple[float, ...],
) -> Measurement:
    """The pose reading plus the windows' detections of sources its peaks do not hold.

    A window's strongest detection is another source when it lies outside the lobes of
    the set-aside lags and farther from every peak of the pose than the band's main
    lobe reaches (what the delay estimator itself cannot resolve is one source). Those
    more windows agree on come first, then the more significant; each one taken is a
    peak whose main lobe the next must clear. Its score is its significance in its
    window, in the pose's noise deviations.

    Only a pose whose mean holds a source gains peaks so: what this looks for is a
    source masked by a louder one; a pose whose mean holds none is judged by its mean.
    """
    if not mean.peak_lags_samples:
        return mean
    resolution = band_main_lobe_half_width(mean.pair.sample_rate_hz, params)
    barred = _lobes(mean.evidence, set_aside_lags) | _near(
        mean.evidence, mean.peak_lags_samples, resolution
    )
    max_integer_lag = (mean.evidence.size - 1) // 2
    detections = []
    barred_at = barred.tolist()
    for window in windows:
        if window.peak_lags_samples:
            lag, score = window.peak_lags_samples[0], window.peak_scores[0]
            if not barred_at[_index(lag, max_integer_lag)]:
                detections.append((lag, score / max(window.noise_deviation, 1e-12)))
    agreeing = [
        sum(abs(other - lag) <= WINDOW_AGREEMENT_SAMPLES for other, _ in detections)
        for lag, _ in detections
    ]
    lags, scores = list(mean.peak_lags_samples), list(mean.peak_scores)
    for (lag, significance), _count in sorted(
        zip(detections, agreeing, strict=True), key=lambda item: (-item[1], -item[0][1])
    ):
        if len(lags) >= params.max_sources:
            break
        if barred[_index(lag, max_integer_lag)]:
            continue
        lags.append(lag)
        scores.append(significance * mean.noise_deviation)
        barred |= _near(mean.evidence, (lag,), resolution)
    if len(lags) == len(mean.peak_lags_samples):
        return mean
    return replace(mean, peak_lags_samples=tuple(lags), peak_scores=tuple(scores))


WINDOW_AGREEMENT_SAMPLES = 1.5
"""Windows whose detections lie this close agree on one source."""


def _index(lag: float, max_integer_lag: int) -> int:
    return min(max(round(lag) + max_integer_lag, 0), 2 * max_integer_lag)


def _near(evidence: RealArray, lags: tuple[float, ...], within: float) -> npt.NDArray[np.bool_]:
    """The integer lags closer than `within` to any of `lags`."""
    max_integer_lag = (evidence.size - 1) // 2
    near = np.zeros(evidence.shape, dtype=bool)
    for lag in lags:
        low, high = lags_within(lag, within, max_integer_lag)
        near[low:high] = True
    return near


def _lobes(evidence: RealArray, lags: tuple[float, ...]) -> npt.NDArray[np.bool_]:
    barred = np.zeros(evidence.shape, dtype=bool)
    for lag in lags:
        barred |= lobe(evidence, lag)
    return barred


def lobe(evidence: npt.NDArray[np.floating], lag: float) -> npt.NDArray[np.bool_]:
    """The integer lags of the lobe a peak at `lag` stands on.

    Where the evidence stays positive around it, and at least the two lags either side.
    """
    max_integer_lag = (evidence.size - 1) // 2
    nearest = int(np.clip(round(lag) + max_integer_lag, 0, evidence.size - 1))
    mask = positive_lobe(evidence, nearest)
    low, high = lags_within(lag, 2.0, max_integer_lag)
    mask[low:high] = True
    return mask


def _mean_reading(
    readings: list[Measurement],
    middle: Measurement,
    params: Parameters,
    set_aside_lags: tuple[float, ...],
) -> Measurement:
    """The readings' mean evidence, its noise deviation, its peaks and mean energy."""
    loud = readings
    evidence = mean_evidence(loud)
    deviation = math.sqrt(sum(m.noise_deviation**2 for m in loud)) / len(loud)
    peaks = evidence_peaks(
        evidence,
        deviation,
        middle.pair.max_lag_samples,
        params.peak_significance_min,
        params.max_sources,
        params.secondary_peak_ratio_min,
        _lobes(evidence, set_aside_lags),
    )
    mean_power = sum(10.0 ** (m.energy_dbfs / 10.0) for m in loud) / len(loud)
    return replace(
        middle,
        energy_dbfs=10.0 * math.log10(mean_power),
        evidence=evidence,
        noise_deviation=deviation,
        peak_lags_samples=tuple(lag for lag, _ in peaks),
        peak_scores=tuple(score for _, score in peaks),
    )


def mean_evidence(readings: list[Measurement]) -> RealArray:
    """The readings' mean evidence, as float32.

    `np.mean` along the readings without its argument handling: the same sum of the
    stacked evidence, and the same division.
    """
    total = np.add.reduce(np.asarray([m.evidence for m in readings]), axis=0)
    np.true_divide(total, np.intp(len(readings)), out=total, casting="unsafe")
    mean: RealArray = total.astype(np.float32, copy=False)
    return mean
