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

from earshot.compiled import compiled
from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import (
    AGREEMENT_SAMPLES,
    band_main_lobe_half_width,
    first_argmax,
    lags_within,
    open_evidence_peaks,
    parabolic_lag,
    positive_lobe_span,
    raised_significance_min,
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

    A source that sounds in some of the windows only (a voice's words, knocks) is placed
    by those: the mean of the others holds noise, or the room's echoes, about its lag,
    which pull the mean's peak aside (see `pose_peaks`).

    Sources take turns (a voice between knocks, a beep between words): one that holds
    a few windows only is lost in the mean beside a louder one that holds the others.
    So, when the mean holds a source, each loud window's own detections where the
    pose's peaks leave room are peaks of the pose too (see `pose_peaks`), up to
    `max_sources`, if significant among the pose's loud windows (see
    `peaks.raised_significance_min`). A window's detections are its strongest peak
    and, voted with the phase kernel, the sources that are the strongest of frames of
    their own (a knock beside speech, see `dsp.frame_dominance`; a window's other peaks
    are then mostly its source's echoes, which never are).

    The lobes at `set_aside_lags` (known to hold no source: the robot's own noise, see
    `fusion.egonoise`) are barred, so what the pose holds besides them is judged
    against the noise floor rather than against the peak set aside.
    """
    threshold = params.energy_threshold_dbfs
    loud = [m for m in readings if m.energy_dbfs >= threshold]
    # With none loud, all are averaged: T is an absolute level and microphones' gains
    # differ, while the significance test of the peaks is not fooled by the gain.
    averaged = loud or readings
    middle = readings[len(readings) // 2]
    deviation = math.sqrt(sum([m.noise_deviation**2 for m in averaged])) / len(averaged)
    mean_power = sum([10.0 ** (m.energy_dbfs / 10.0) for m in averaged]) / len(averaged)
    # Each loud window's detections, and their significance in their window.
    detections: list[float] = []
    significance_min = raised_significance_min(params.peak_significance_min, len(loud))
    for m in loud:
        for lag, score in zip(m.peak_lags_samples, m.peak_scores, strict=True):
            significance = score / max(m.noise_deviation, 1e-12)
            if significance >= significance_min:
                detections += lag, significance
    pair = middle.pair
    evidence, lags, scores = pose_peaks(
        np.asarray([m.evidence for m in averaged]),
        deviation,
        np.array(set_aside_lags, dtype=np.float64),
        np.array(detections, dtype=np.float64).reshape(-1, 2),
        np.array([m.peak_lags_samples[0] if m.peak_lags_samples else np.nan for m in averaged]),
        _band_lobe_half_width(pair.sample_rate_hz, params),
        pair.max_lag_samples,
        params.peak_significance_min,
        params.max_sources,
        params.secondary_peak_ratio_min,
    )
    return Measurement(
        robot=middle.robot,
        t_s=middle.t_s,
        pair=pair,
        energy_dbfs=10.0 * math.log10(mean_power),
        evidence=evidence,
        noise_deviation=deviation,
        peak_lags_samples=tuple(lags.tolist()),
        peak_scores=tuple(scores.tolist()),
    )


_BAND_LOBES: dict[tuple[int, float], tuple[Parameters, float]] = {}
"""The band's main lobe per parameters (by identity) and rate, and the parameters."""


def _band_lobe_half_width(sample_rate_hz: float, params: Parameters) -> float:
    """`band_main_lobe_half_width`, kept per parameters object: hashing them costs 1-3 µs."""
    cached = _BAND_LOBES.get((id(params), sample_rate_hz))
    if cached is not None and cached[0] is params:
        return cached[1]
    half_width = band_main_lobe_half_width(sample_rate_hz, params)
    if len(_BAND_LOBES) >= 32:
        _BAND_LOBES.clear()
    _BAND_LOBES[(id(params), sample_rate_hz)] = (params, half_width)
    return half_width


@compiled
def pose_peaks(
    evidence_rows: npt.NDArray[np.floating],
    noise_deviation: float,
    set_aside_lags: npt.NDArray[np.float64],
    window_detections: npt.NDArray[np.float64],
    window_strongest: npt.NDArray[np.float64],
    resolution_samples: float,
    max_lag_samples: float,
    significance_min: float,
    max_sources: int,
    secondary_ratio_min: float,
) -> tuple[RealArray, npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """A pose's mean evidence (`mean_evidence` of the rows), and its peaks' lags and scores.

    The peaks are the mean's (`evidence_peaks`, `noise_deviation` the mean's, the lobes
    of `set_aside_lags` barred, see `bar_lobe`), then, if it holds any, the windows'
    detections (rows of lag and significance) of the sources its peaks do not hold.
    A mean that holds one source places it by the windows that hear it
    (`_placed_by_its_windows`, `window_strongest` being each row's strongest lag, NaN
    for none); where it holds several, a window holds several, and the mean's peaks
    stay.

    A detection is another source when it lies outside the lobes of the set-aside lags
    and farther from every peak of the pose than `resolution_samples`, the band's main
    lobe (what the delay estimator itself cannot resolve is one source). Those more
    windows agree on (within `peaks.AGREEMENT_SAMPLES`) come first, then the more
    significant; each one taken is a peak whose main lobe the next must clear, scored
    its significance times `noise_deviation`, up to `max_sources` peaks in all. Only a
    pose whose mean holds a source gains peaks so: what this looks for is a source
    masked by a louder one; a pose whose mean holds none is judged by its mean.
    """
    evidence = mean_evidence(evidence_rows)
    max_integer_lag = (evidence.size - 1) // 2
    barred = np.zeros(evidence.size, dtype=np.bool_)
    for lag in set_aside_lags:
        bar_lobe(barred, evidence, lag)
    open_evidence = evidence.copy()
    open_evidence[barred] = -np.inf
    lags, scores = np.empty(max(max_sources, 0)), np.empty(max(max_sources, 0))
    found = open_evidence_peaks(
        evidence,
        open_evidence,
        noise_deviation,
        max_lag_samples,
        significance_min,
        max_sources,
        secondary_ratio_min,
        lags,
        scores,
    )
    if found == 0:
        return evidence, lags[:0], scores[:0]
    if found == 1:
        lags[0] = _placed_by_its_windows(
            evidence_rows, window_strongest, lags[0], resolution_samples, max_lag_samples
        )
    for peak in range(found):
        _bar_near(barred, lags[peak], resolution_samples)
    # The detections outside the barred lags, and how many of them agree with each.
    detected = 0
    detected_lags = np.empty(window_detections.shape[0])
    significances = np.empty(window_detections.shape[0])
    for window in range(window_detections.shape[0]):
        lag = window_detections[window, 0]
        if not barred[_index(lag, max_integer_lag)]:
            detected_lags[detected], significances[detected] = lag, window_detections[window, 1]
            detected += 1
    agreeing = np.zeros(detected, dtype=np.intp)
    for one in range(detected):
        for other in range(detected):
            if abs(detected_lags[other] - detected_lags[one]) <= AGREEMENT_SAMPLES:
                agreeing[one] += 1
    # Most agreeing first, then most significant; a stable insertion sort keeps ties in
    # window order.
    order = np.arange(detected)
    for place in range(1, detected):
        taken = order[place]
        while place > 0 and _goes_before(taken, order[place - 1], agreeing, significances):
            order[place] = order[place - 1]
            place -= 1
        order[place] = taken
    for detection in order:
        if found >= max_sources:
            break
        lag = detected_lags[detection]
        if barred[_index(lag, max_integer_lag)]:
            continue
        lags[found], scores[found] = lag, significances[detection] * noise_deviation
        found += 1
        _bar_near(barred, lag, resolution_samples)
    return evidence, lags[:found], scores[:found]


@compiled
def _placed_by_its_windows(
    evidence_rows: npt.NDArray[np.floating],
    window_strongest: npt.NDArray[np.float64],
    lag: float,
    within: float,
    max_lag_samples: float,
) -> float:
    """A mean's peak at `lag`, found again in the mean of the rows that hear it.

    A row hears it when its own strongest lag lies `within` it (the band's main lobe:
    one source to the estimator). The other rows heard something else, or nothing,
    about `lag`; their evidence there is noise or the room's echoes, which pull the
    mean's peak aside. With fewer than two such rows, or all of them, `lag` stays. The
    peak is the largest of the rows' mean within `within` of `lag`, placed as
    `evidence_peaks` places the mean's (`peaks.parabolic_lag`).
    """
    members = 0
    heard = np.zeros(evidence_rows.shape[1])
    for row in range(evidence_rows.shape[0]):
        if abs(window_strongest[row] - lag) <= within:  # False for a NaN
            members += 1
            heard += evidence_rows[row]
    if members < 2 or members == evidence_rows.shape[0]:
        return lag
    low, high = lags_within(lag, within, (heard.size - 1) // 2)
    if high <= low:
        return lag
    return parabolic_lag(heard, low + first_argmax(heard[low:high]), max_lag_samples)


@compiled
def _goes_before(
    one: int,
    other: int,
    agreeing: npt.NDArray[np.intp],
    significances: npt.NDArray[np.float64],
) -> bool:
    """Whether detection `one` sorts first: more windows agree, or as many and more significant."""
    if agreeing[one] != agreeing[other]:
        return bool(-agreeing[one] < -agreeing[other])
    return bool(-significances[one] < -significances[other])


@compiled
def _index(lag: float, max_integer_lag: int) -> int:
    """The index of the integer lag nearest to `lag` (half to even), within -K … K."""
    return min(max(round(lag) + max_integer_lag, 0), 2 * max_integer_lag)


@compiled
def _bar_near(barred: npt.NDArray[np.bool_], lag: float, within: float) -> None:
    """Bar the integer lags closer than `within` to `lag`."""
    low, high = lags_within(lag, within, (barred.size - 1) // 2)
    barred[low:high] = True


@compiled
def bar_lobe(barred: npt.NDArray[np.bool_], evidence: RealArray, lag: float) -> None:
    """Bar the integer lags of the lobe a peak at `lag` stands on.

    Where the evidence stays positive around it, and at least the two lags either side.
    """
    max_integer_lag = (evidence.size - 1) // 2
    low, high = positive_lobe_span(
        evidence, min(max(round(lag) + max_integer_lag, 0), evidence.size - 1)
    )
    barred[low:high] = True
    _bar_near(barred, lag, 2.0)


@compiled
def mean_evidence(evidence_rows: npt.NDArray[np.floating]) -> RealArray:
    """The mean of the rows of evidence, as float32: `np.mean` along the rows, bit for bit.

    numpy's sum: from +0 (so that a lag at -0 in every row sums to +0), the rows added
    one after the other in their own type; then divided in float64 (numpy's promotion
    of the count).
    """
    total = np.zeros(evidence_rows.shape[1], dtype=evidence_rows.dtype)
    for row in evidence_rows:
        total += row
    mean = np.empty(total.size, dtype=np.float32)
    for lag in range(total.size):
        mean[lag] = np.float64(total[lag]) / evidence_rows.shape[0]
    return mean
