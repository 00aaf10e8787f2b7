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
from earshot.dsp.peaks import evidence_peaks, positive_lobe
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


def pose_reading(readings: list[Measurement], params: Parameters) -> Measurement:
    """What a robot heard from one pose, as one reading: its loud readings' mean evidence.

    The readings are one robot's from one place. Averaging the evidence of those whose
    energy reaches the threshold T lowers the noise floor by the square root of their
    number, so that a voice in a reverberant room, too weak for any single window,
    stands out; the peaks are sought again in that mean. With no loud reading, the pose
    is silent unless the mean of all its readings still holds a significant peak.
    """
    loud = [m for m in readings if m.energy_dbfs >= params.energy_threshold_dbfs]
    # With none loud, all are averaged: T is an absolute level and microphones' gains
    # differ, while the significance test of the peaks is not fooled by the gain.
    return _mean_reading(loud or readings, readings[len(readings) // 2], params)


def without_lags(
    reading: Measurement, set_aside_lags: tuple[float, ...], params: Parameters
) -> Measurement:
    """The reading with its peaks sought again, the lobes at `set_aside_lags` barred.

    For lags known to hold no source (the robot's own noise, see `fusion.egonoise`):
    what the reading holds besides them, judged against the noise floor rather than
    against the peak set aside.
    """
    if not set_aside_lags:
        return reading
    barred = np.zeros(reading.evidence.shape, dtype=bool)
    for lag in set_aside_lags:
        barred |= lobe(reading.evidence, lag)
    peaks = evidence_peaks(
        reading.evidence,
        reading.noise_deviation,
        reading.pair.max_lag_samples,
        params.peak_significance_min,
        params.max_sources,
        params.secondary_peak_ratio_min,
        barred,
    )
    return replace(
        reading,
        peak_lags_samples=tuple(lag for lag, _ in peaks),
        peak_scores=tuple(score for _, score in peaks),
    )


def lobe(evidence: npt.NDArray[np.floating], lag: float) -> npt.NDArray[np.bool_]:
    """The integer lags of the lobe a peak at `lag` stands on.

    Where the evidence stays positive around it, and at least the two lags either side.
    """
    max_integer_lag = (evidence.size - 1) // 2
    nearest = int(np.clip(round(lag) + max_integer_lag, 0, evidence.size - 1))
    lags = np.arange(-max_integer_lag, max_integer_lag + 1)
    mask: npt.NDArray[np.bool_] = positive_lobe(evidence, nearest) | (np.abs(lags - lag) < 2.0)
    return mask


def _mean_reading(
    readings: list[Measurement], middle: Measurement, params: Parameters
) -> Measurement:
    """The readings' mean evidence, its noise deviation, its peaks and mean energy."""
    loud = readings
    evidence = np.mean([m.evidence for m in loud], axis=0).astype(np.float32)
    deviation = math.sqrt(sum(m.noise_deviation**2 for m in loud)) / len(loud)
    peaks = evidence_peaks(
        evidence,
        deviation,
        middle.pair.max_lag_samples,
        params.peak_significance_min,
        params.max_sources,
        params.secondary_peak_ratio_min,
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
