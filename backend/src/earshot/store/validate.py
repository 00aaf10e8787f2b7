"""Checks every write passes before it reaches the database; each raises a clear StoreError."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import PurePosixPath
from typing import Any, get_args

import numpy as np

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import MicPositions, PairGeometry
from earshot.fusion.measurement import Measurement
from earshot.store.records import DecisionKind, StoreError

_INT64_MAX = 2**63 - 1


def text(name: str, value: object) -> str:
    """`value` if it is a string with more than white space in it."""
    if not isinstance(value, str) or not value.strip():
        raise StoreError(f"{name} must be a non-empty string, got {value!r}")
    return value


def finite(name: str, value: object) -> float:
    """`value` as a float if it is a finite number (SQLite cannot keep NaN)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise StoreError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def positive(name: str, value: object) -> float:
    """`value` as a float if it is a finite number above zero."""
    number = finite(name, value)
    if number <= 0.0:
        raise StoreError(f"{name} must be above zero, got {value!r}")
    return number


def integer(name: str, value: object, least: int) -> int:
    """`value` if it is an integer from `least` up to the largest SQLite integer."""
    if isinstance(value, bool) or not isinstance(value, int) or not least <= value <= _INT64_MAX:
        raise StoreError(f"{name} must be an integer of at least {least}, got {value!r}")
    return value


def mics(mics_m: MicPositions) -> MicPositions:
    """Two distinct, finite microphone positions (x, y) in the robot frame, metres."""
    try:
        (x0, y0), (x1, y1) = mics_m
    except (TypeError, ValueError):
        raise StoreError(f"mics_m must be two (x, y) positions, got {mics_m!r}") from None
    first = (finite("mics_m", x0), finite("mics_m", y0))
    second = (finite("mics_m", x1), finite("mics_m", y1))
    if first == second:
        raise StoreError("mics_m: the two microphones must not stand at the same place")
    return first, second


def measurements(robot: str, batch: Sequence[Measurement]) -> None:
    """Every item of a batch is a complete Measurement of `robot` (see `measurement`)."""
    for index, item in enumerate(batch):
        if not isinstance(item, Measurement):
            raise StoreError(f"measurement {index} is a {type(item).__name__}, not a Measurement")
        if item.robot != robot:
            raise StoreError(f"measurement {index} is robot {item.robot!r}'s, not {robot!r}'s")
        measurement(f"measurement {index}", item)


def measurement(name: str, item: Measurement) -> None:
    """Finite numbers, a real pair, float32 evidence over the pair's lags, one score a peak."""
    pair = item.pair
    for field, value in (
        ("t_s", item.t_s),
        ("energy_dbfs", item.energy_dbfs),
        ("noise_deviation", item.noise_deviation),
        ("pair centre x_m", pair.center_m[0]),
        ("pair centre y_m", pair.center_m[1]),
        ("pair axis_rad", pair.axis_rad),
        *(("peak_lags_samples", lag) for lag in item.peak_lags_samples),
        *(("peak_scores", score) for score in item.peak_scores),
    ):
        finite(f"{name}: {field}", value)
    for field, value in (
        ("pair spacing_m", pair.spacing_m),
        ("pair sample_rate_hz", pair.sample_rate_hz),
        ("pair speed_of_sound_m_s", pair.speed_of_sound_m_s),
    ):
        positive(f"{name}: {field}", value)
    if len(item.peak_lags_samples) != len(item.peak_scores):
        raise StoreError(f"{name}: peak_lags_samples and peak_scores differ in length")
    _evidence(name, item.evidence, item.pair.lag_count)


def observations(batch: Sequence[Observation], pair: PairGeometry) -> None:
    """A batch of at least one Observation, each complete for `pair` (see `observation`)."""
    if not batch:
        raise StoreError("an observation batch must hold at least one observation")
    if not math.isfinite(pair.max_lag_samples):
        raise StoreError(f"the pair's largest lag ({pair.max_lag_samples} samples) is not finite")
    for index, item in enumerate(batch):
        if not isinstance(item, Observation):
            raise StoreError(f"observation {index} is a {type(item).__name__}, not an Observation")
        observation(f"observation {index}", item, pair)


def observation(name: str, item: Observation, pair: PairGeometry) -> None:
    """Finite numbers and float32 evidence over the pair's lags."""
    for field, value in (
        ("t_s", item.t_s),
        ("duration_s", item.duration_s),
        ("energy_dbfs", item.energy_dbfs),
        ("noise_deviation", item.noise_deviation),
        *(("peak lag_samples", peak.lag_samples) for peak in item.peaks),
        *(("peak lag_s", peak.lag_s) for peak in item.peaks),
        *(("peak score", peak.score) for peak in item.peaks),
    ):
        finite(f"{name}: {field}", value)
    _evidence(name, item.evidence, pair.lag_count)


def _evidence(name: str, evidence: object, lags: int) -> None:
    if not isinstance(evidence, np.ndarray) or evidence.dtype != np.float32:
        raise StoreError(f"{name}: evidence must be a float32 array")
    if evidence.shape != (lags,):
        raise StoreError(
            f"{name}: evidence has shape {evidence.shape}, the pair's lags -K … K are {lags}"
        )
    if not np.isfinite(evidence).all():
        raise StoreError(f"{name}: evidence must be finite")


def decision_kind(kind: object) -> DecisionKind:
    """`kind` if it is one of DecisionKind's values."""
    kinds: tuple[DecisionKind, ...] = get_args(DecisionKind)
    for known in kinds:
        if kind == known:
            return known
    raise StoreError(f"decision kind {kind!r} is none of {', '.join(kinds)}")


def json_object(name: str, value: Mapping[str, Any]) -> str:
    """`value` as JSON text, if it is a JSON object (string keys, finite numbers)."""
    if not isinstance(value, Mapping):
        raise StoreError(f"{name} must be a JSON object, got {type(value).__name__}")
    try:
        return json.dumps(value, allow_nan=False, ensure_ascii=False)
    except (TypeError, ValueError) as error:
        raise StoreError(f"{name} is not JSON: {error}") from None


def file_name(name: str, value: object) -> str:
    """`value` if it is a plain file name: no directory, nothing special."""
    path = text(name, value)
    if path in {".", ".."} or "/" in path or "\\" in path or "\0" in path:
        raise StoreError(f"{name} must be a plain file name, got {path!r}")
    return path


def archive_path(value: object) -> str:
    """`value` if it is a relative POSIX path that stays inside the archive directory."""
    path = text("recording file", value)
    parts = PurePosixPath(path).parts
    if (
        not parts
        or PurePosixPath(path).is_absolute()
        or "\\" in path
        or "\0" in path
        or ".." in parts
        or ":" in parts[0]
    ):
        raise StoreError(f"recording file must be a relative path inside the archive, got {path!r}")
    return path
