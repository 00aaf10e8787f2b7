"""How a measurement, or an observation waiting for its pose, becomes a database row and back.

The evidence is stored as float32 little-endian bytes (4 bytes a lag), the peaks as
float64 little-endian bytes, so a measurement read back equals the one written, bit for
bit, on any machine; so does an observation waiting for its pose.
"""

from __future__ import annotations

import functools
import struct
from typing import Any

import numpy as np

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import Peak
from earshot.dsp.spectra import RealArray
from earshot.fusion.measurement import Measurement

MEASUREMENT_COLUMNS = (
    "t_s",
    "center_x_m",
    "center_y_m",
    "axis_rad",
    "spacing_m",
    "sample_rate_hz",
    "speed_of_sound_m_s",
    "energy_dbfs",
    "evidence",
    "noise_deviation",
    "peak_lags_samples",
    "peak_scores",
)
"""The columns `measurement_row` fills, in its order (robot and batch are the caller's)."""

OBSERVATION_COLUMNS = (
    "t_s",
    "duration_s",
    "energy_dbfs",
    "evidence",
    "noise_deviation",
    "peak_lags_samples",
    "peak_lags_s",
    "peak_scores",
)
"""The columns `observation_row` fills, in its order (its batch is the caller's)."""

_EVIDENCE_DTYPE = np.dtype("<f4")


def measurement_row(measurement: Measurement) -> tuple[float | bytes, ...]:
    """The values of MEASUREMENT_COLUMNS for one measurement."""
    pair = measurement.pair
    return (
        measurement.t_s,
        pair.center_m[0],
        pair.center_m[1],
        pair.axis_rad,
        pair.spacing_m,
        pair.sample_rate_hz,
        pair.speed_of_sound_m_s,
        measurement.energy_dbfs,
        evidence_bytes(measurement.evidence),
        measurement.noise_deviation,
        floats_bytes(measurement.peak_lags_samples),
        floats_bytes(measurement.peak_scores),
    )


def measurement_of_row(row: tuple[Any, ...]) -> Measurement:
    """The measurement whose robot and MEASUREMENT_COLUMNS values, in order, are `row`."""
    (
        robot,
        t_s,
        x_m,
        y_m,
        axis_rad,
        spacing_m,
        rate_hz,
        c_m_s,
        energy_dbfs,
        evidence,
        noise,
        lags,
        scores,
    ) = row
    return Measurement(
        robot,
        t_s,
        PairGeometry(spacing_m, axis_rad, (x_m, y_m), rate_hz, c_m_s),
        energy_dbfs,
        evidence_of_bytes(evidence),
        noise,
        floats_of_bytes(lags),
        floats_of_bytes(scores),
    )


def observation_row(observation: Observation) -> tuple[float | bytes, ...]:
    """The values of OBSERVATION_COLUMNS for one observation."""
    peaks = observation.peaks
    return (
        observation.t_s,
        observation.duration_s,
        observation.energy_dbfs,
        evidence_bytes(observation.evidence),
        observation.noise_deviation,
        floats_bytes(tuple(peak.lag_samples for peak in peaks)),
        floats_bytes(tuple(peak.lag_s for peak in peaks)),
        floats_bytes(tuple(peak.score for peak in peaks)),
    )


def observation_of_row(row: tuple[Any, ...]) -> Observation:
    """The observation whose OBSERVATION_COLUMNS values, in order, are `row`."""
    t_s, duration_s, energy_dbfs, evidence, noise, lags, lags_s, scores = row
    peaks = zip(
        floats_of_bytes(lags), floats_of_bytes(lags_s), floats_of_bytes(scores), strict=True
    )
    return Observation(
        t_s,
        duration_s,
        energy_dbfs,
        evidence_of_bytes(evidence),
        noise,
        tuple(Peak(lag_samples, lag_s, score) for lag_samples, lag_s, score in peaks),
    )


def evidence_bytes(evidence: RealArray) -> bytes:
    """The evidence as float32 little-endian bytes."""
    return np.ascontiguousarray(evidence, dtype=_EVIDENCE_DTYPE).tobytes()


def evidence_of_bytes(blob: bytes) -> RealArray:
    """The float32 evidence (read-only: it is a stored fact) of `evidence_bytes`' output."""
    return np.frombuffer(blob, dtype=_EVIDENCE_DTYPE).astype(np.float32, copy=False)


def floats_bytes(values: tuple[float, ...]) -> bytes:
    """Floats as float64 little-endian bytes."""
    return _floats_struct(len(values)).pack(*values)


def floats_of_bytes(blob: bytes) -> tuple[float, ...]:
    """The floats of `floats_bytes`' output."""
    return _floats_struct(len(blob) // 8).unpack(blob)


@functools.cache
def _floats_struct(count: int) -> struct.Struct:
    return struct.Struct(f"<{count}d")
