"""Sensor models: how one reading changes the cells it covers, selected by name.

Every model fills the footprint's table (see `footprint`): a change per (lag bin, range
bin) entry, clamped to the model's bounds, and which entries count as increments for the
true-triangulation flag. The readings fall in three cases, as the paper has them:

- the band's energy is below the threshold T: nothing sounds, every covered cell loses;
- a source is detected inside the focus area: the cells of its zone (both mirrored
  sectors) gain, the other covered cells lose;
- the energy passes T but no peak stands out (or only outside the focus area): the
  reading says nothing reliable and changes nothing (the paper has no such case).

Models:
- ``paper``: Kenn & Pfeil's model unchanged: ±Δ, clamped to [PMIN, PMAX].
- ``log-odds``: the Bayesian inverse sensor model of occupancy mapping: log-odds of the
  hit and miss probabilities (OctoMap's 0.7 / 0.4), clamped (0.12 … 0.97), with hits
  weakened as ref/range, the paper's own remedy for sectors that widen with range, the
  readings of one pose counted as one look, and zones centred on each estimate.
- ``soft``: no hard sector decision: each covered cell moves by the evidence at its own
  lag (in noise deviations above `soft_zero`, times `soft_gain`, within the miss and hit
  log-odds), so weak sources and several sources at once add up across readings. The
  gain is small (0.03 per deviation): at 0.5 a single 4 σ reading reached the hit's
  log-odds, every bearing's cells were at the clamp after two poses, and the plateaus
  joined sources into one region (held out 140 of 348 sources found in 223 candidates;
  at 0.03, 209 in 262; in 150 random rooms 61 of 261 in 145, and 88 in 141).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from earshot.compiled import compiled
from earshot.dsp.geometry import PairGeometry, elevation_factor
from earshot.dsp.sectors import in_focus
from earshot.fusion.footprint import HIT, RANGE_BINS, LagTable, bins_within, range_bin_centres_m
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters, SensorModelName

FloatArray = npt.NDArray[np.float32]
FlagArray = npt.NDArray[np.uint8]
Runs = npt.NDArray[np.intp]
"""Runs of table entries, one a row: start and past-the-last entry."""


@dataclass(frozen=True)
class Change:
    """What one reading does to each table entry: `delta`, and the entry's `flags`.

    `flags` hold `COVERED` at the covered entries and `HIT` at those that count as hits
    (see `footprint.HIT`), `hits` whether any does. `delta` is 0 where `flags` hold
    nothing: a reading changes no cell it does not cover, and the kernel
    (`kernel.apply_pose`) skips such cells. Both arrays are the reading's own:
    a pose takes them as its total and flags, and composes further readings into them.
    `delta` holds no -0, so that it is exactly the total of a pose of that one reading,
    0 + delta.
    """

    delta: FloatArray
    flags: FlagArray
    hits: bool


@dataclass(frozen=True)
class SensorModel:
    """A named sensor model: its clamp bounds, its change table and its confidence scale.

    With `pose_mean`, the readings a robot takes from one pose count as one look (see
    `measurement.pose_reading`): they share the pose's echoes and noise, so they are
    not independent evidence, and their mean evidence holds a weak source that no
    single window does. Without it, every reading counts, as in the paper.
    """

    name: SensorModelName
    bounds: Callable[[Parameters], tuple[float, float]]
    change: Callable[[Measurement, LagTable, Parameters], Change | None]
    confidence: Callable[[FloatArray, Parameters], FloatArray]
    pose_mean: bool


def silent(measurement: Measurement, params: Parameters) -> bool:
    """Nothing sounded: the band's energy is below T and no source was detected anyway."""
    return measurement.energy_dbfs < params.energy_threshold_dbfs and not measurement.detected


def logit(probability: float) -> float:
    """log(p / (1 - p)): a probability as log-odds."""
    return math.log(probability / (1.0 - probability))


def detected_sectors(measurement: Measurement, table: LagTable, params: Parameters) -> set[int]:
    """The merged sectors of the reading's peaks that lie inside the focus area."""
    geometry = table.geometry
    return {
        table.sectors.sector_of_lag(lag).index
        for lag in measurement.peak_lags_samples
        if in_focus(geometry.angle_from_broadside_rad(lag), params.focus_half_angle_rad)
    }


def sector_zone(measurement: Measurement, table: LagTable, params: Parameters) -> Runs:
    """The paper's zone: the table entries in the fixed sectors of the in-focus peaks.

    Each sector's entries are one run (see `LagTable.entries_of_sector`).
    """
    runs = [
        table.entries_of_sector(sector)
        for sector in sorted(detected_sectors(measurement, table, params))
    ]
    return np.array([(run.start, run.stop) for run in runs], dtype=np.intp).reshape(-1, 2)


def centred_zone(measurement: Measurement, table: LagTable, params: Parameters) -> Runs:
    """A zone centred on each in-focus peak's own lag, at least one sector wide.

    The paper's fixed sectors put a source that sits near a sector boundary outside the
    zone of a reading off by a fraction of a lag; centring the zone on the estimate
    keeps the source at its middle whenever the estimate is right. The zone holds the
    directions whose lag lies within `zone_half_width_samples` of the peak's: a lag's
    error (`lag_uncertainty_us`, from echoes) is the same in time at every angle, so
    towards the pair's axis, where one lag spans many degrees, the zone widens, and
    widens more on the axis's side, as the lag-to-angle map does. Each
    peak's zone is one run of table entries (see `LagTable.entries_within`), all of
    them found in one compiled call (`centred_runs`). With sources looked for off the
    pairs' height (`Parameters.source_height_offset_m`), a cell's lag shrinks with its
    range (`geometry.elevation_factor`), and the zone bends towards the broadside near
    the pair.
    """
    height_offset_m = params.source_height_offset_m
    return centred_runs(
        np.array(measurement.peak_lags_samples, dtype=np.float64),
        table.fine_lag_samples,
        table.geometry.max_lag_samples,
        params.focus_half_angle_rad,
        lag_uncertainty_samples(table.geometry, params),
        params.sector_width_rad,
        range_bin_elevation(params.reliable_range_m, height_offset_m)
        if height_offset_m != 0.0
        else _LEVEL,
    )


_LEVEL = np.zeros(0)
"""No range factors: sources are looked for at the pairs' height."""


@compiled
def centred_runs(
    lags_samples: npt.NDArray[np.float64],
    fine_lag_samples: npt.NDArray[np.float64],
    max_lag_samples: float,
    focus_half_angle_rad: float,
    lag_uncertainty_samples: float,
    sector_width_rad: float,
    range_factors: npt.NDArray[np.float64],
) -> Runs:
    """The runs of entries of the in-focus lags' centred zones (`centred_zone`).

    The formulas of `PairGeometry.angle_from_broadside_rad`, `in_focus`,
    `zone_half_width_samples` and `LagTable.entries_within`, compiled. With no
    `range_factors` (sources at the pairs' height), a zone is one run of whole fine lag
    bins. With them (`range_bin_elevation`, off the height), the entry of fine lag bin
    f at range bin b lies in a peak's zone when `fine_lag_samples[f] · range_factors[b]`
    (the lag a source there makes) is within the zone's half width of the peak's; the
    factors grow with the range, so a fine bin's entries in the zone are one run of
    range bins, those whose factor lies between the zone's edges over the bin's lag:
    two binary searches.
    """
    per_fine = RANGE_BINS + 1
    bent = range_factors.size > 0
    runs = np.empty((lags_samples.size * (fine_lag_samples.size if bent else 1), 2), np.intp)
    found = 0
    for lag in lags_samples:
        theta = math.asin(max(-1.0, min(1.0, lag / max_lag_samples)))
        if abs(theta) > focus_half_angle_rad:
            continue
        half_sector = max_lag_samples * math.cos(theta) * sector_width_rad / 2
        half_width = max(lag_uncertainty_samples, half_sector)
        if not bent:
            first, past_last = bins_within(fine_lag_samples, lag, half_width)
            runs[found, 0] = first * per_fine
            runs[found, 1] = past_last * per_fine
            found += 1
            continue
        for fine in range(fine_lag_samples.size):
            level = fine_lag_samples[fine]
            if level == 0.0:
                continue  # no fine bin is centred on 0: they lie a quarter lag apart
            edges = ((lag - half_width) / level, (lag + half_width) / level)
            first = np.searchsorted(range_factors, min(edges), side="left")
            past_last = np.searchsorted(range_factors, max(edges), side="right")
            if first < past_last:
                runs[found, 0] = fine * per_fine + first
                runs[found, 1] = fine * per_fine + past_last
                found += 1
    return runs[:found]


@functools.lru_cache(maxsize=32)
def range_bin_elevation(range_m: float, height_offset_m: float) -> npt.NDArray[np.float64]:
    """`elevation_factor` at the centre of each of the table's range bins over 0 … D."""
    factors = elevation_factor(range_bin_centres_m(range_m), height_offset_m)
    factors.setflags(write=False)
    return factors


def lag_uncertainty_samples(geometry: PairGeometry, params: Parameters) -> float:
    """`lag_uncertainty_us` in the pair's lag samples.

    Echoes pull a peak by a time (the band's main lobe is one), not by a count of
    samples: a pair sampled at 16 kHz is as sure of its lag as one at 48 kHz, in a third
    as many samples.
    """
    return params.lag_uncertainty_us * 1e-6 * geometry.sample_rate_hz


def zone_half_width_samples(
    geometry: PairGeometry, lag_samples: float, params: Parameters
) -> float:
    """Half the width, in lag samples, of a centred zone on a peak at this lag.

    `lag_uncertainty_samples`, or half a sector at the peak's angle if that spans more
    lags (it does towards the broadside: half of a 7.5° sector is 1.8 lags of a 20 cm
    pair at 48 kHz there).
    """
    theta = geometry.angle_from_broadside_rad(lag_samples)
    half_sector = geometry.max_lag_samples * math.cos(theta) * params.sector_width_rad / 2
    return max(lag_uncertainty_samples(geometry, params), half_sector)


def zone_residuals(
    measurement: Measurement, x_m: float, y_m: float, params: Parameters
) -> dict[int, float]:
    """How far off each peak whose centred zone holds the point its bearing is.

    Per peak index, the lag a source at the point would make, off the peak's lag, in
    units of the zone's half width: 0 on the bearing, 1 at the zone's edge. Peaks out
    of the focus area count too: the focus keeps the map's cells from a lag that spans
    many degrees there, but the lag itself is as sure in time as anywhere, and its zone,
    a lag uncertainty wide, spans those degrees. A source that lies near one pose's axis
    is still that pose's bearing when a bearing is asked which sources it explains, and
    where they cross (held out, explaining away with every peak found 287 of 348 sources
    in 313 candidates, with in-focus peaks only 271 in 299). So do points beyond the
    reliable range D: D keeps a far reading's cells off the map, where a source is
    faint and bearings cross at grazing angles, but a bearing points at its source at
    any range. A pose 8 m from a source it heard well explains that source; limited to
    D, its bearing and another far pose's were left to cross at a mirror image near them
    (in 100 rooms drawn at random, 80 of 162 sources found in 137 candidates with D, 84
    in 132 without).
    """
    pair = measurement.pair
    lag_point = pair.lag_samples_of_place(x_m, y_m, params.source_height_offset_m)
    holding = {}
    for index, lag in enumerate(measurement.peak_lags_samples):
        residual = abs(lag_point - lag) / zone_half_width_samples(pair, lag, params)
        if residual <= 1.0:
            holding[index] = residual
    return holding


ZoneRule = Callable[[Measurement, LagTable, Parameters], Runs]
"""The runs of table entries a detection's sources are in."""

ZoneDeltas = tuple[FloatArray, FloatArray]
"""A hard zone model's change per table entry at a hit, and at a miss (0 where not covered)."""


_NO_RUNS = np.zeros((0, 2), dtype=np.intp)
"""A quiet reading's zone."""


def _zone_change(
    measurement: Measurement,
    table: LagTable,
    params: Parameters,
    zone: ZoneRule,
    deltas: ZoneDeltas,
) -> Change | None:
    """The hard zone decision shared by the paper and log-odds models.

    Every covered entry loses (the `deltas`' misses); the covered entries of the zone
    gain (their hits) instead.
    """
    hit_delta, misses = deltas
    if silent(measurement, params):
        runs = _NO_RUNS
    elif not measurement.detected:
        return None
    else:
        runs = zone(measurement, table, params)
    delta, flags, hits = zone_entries(misses, table.covered_flags, hit_delta, runs)
    return Change(delta, flags, hits)


@compiled
def zone_entries(
    misses: FloatArray,
    covered_flags: FlagArray,
    hit_delta: FloatArray,
    runs: Runs,
) -> tuple[FloatArray, FlagArray, bool]:
    """A detection's change and flags per entry, and whether any entry is a hit.

    The covered entries of the zone's `runs` (rows of start, stop) gain `hit_delta`
    and are hits; every other entry changes by `misses` (the covered ones lose).
    """
    delta = misses.copy()
    flags = covered_flags.copy()
    hits = False
    for run in range(runs.shape[0]):
        for entry in range(runs[run, 0], runs[run, 1]):
            if covered_flags[entry]:
                delta[entry] = hit_delta[entry]
                flags[entry] = covered_flags[entry] | HIT
                hits = True
    return delta, flags, hits


_PER_TABLE: dict[tuple[int, tuple[object, ...]], tuple[LagTable, tuple[npt.NDArray[Any], ...]]] = {}
"""Arrays kept per table (by identity) and what they were made of, with the table."""


def _per_table(
    table: LagTable, key: tuple[object, ...], make: Callable[[], tuple[npt.NDArray[Any], ...]]
) -> tuple[npt.NDArray[Any], ...]:
    """`make()`'s arrays for this table and `key` (what they are made of): made once, read-only."""
    cached = _PER_TABLE.get((id(table), key))
    if cached is not None and cached[0] is table:
        return cached[1]
    made = make()
    for array in made:
        array.setflags(write=False)
    if len(_PER_TABLE) >= 128:
        _PER_TABLE.clear()
    _PER_TABLE[(id(table), key)] = (table, made)
    return made


def _zone_deltas(
    table: LagTable, key: tuple[object, ...], hit_delta: Callable[[], FloatArray], miss: float
) -> ZoneDeltas:
    """A zone model's deltas on this table: `hit_delta()`, and `miss` at the covered entries.

    Made once per table and `key` (what they are made of), and kept read-only.
    """
    hits, misses = _per_table(
        table,
        key,
        lambda: (hit_delta(), np.where(table.covered, np.float32(miss), np.float32(0.0))),
    )
    return hits, misses


def _paper_change(measurement: Measurement, table: LagTable, params: Parameters) -> Change | None:
    delta = params.delta
    deltas = _zone_deltas(
        table,
        ("paper", delta),
        lambda: np.full(table.covered.shape, delta, dtype=np.float32),
        -delta,
    )
    return _zone_change(measurement, table, params, sector_zone, deltas)


def _range_weight(table: LagTable, params: Parameters) -> FloatArray:
    weight: FloatArray = np.minimum(
        1.0, params.range_weight_ref_m * table.inverse_range_per_m
    ).astype(np.float32)
    return weight


def _log_odds_change(
    measurement: Measurement, table: LagTable, params: Parameters
) -> Change | None:
    # The hit's log-odds weakened with range, the miss's as they are.
    hit, miss = params.hit_probability, params.miss_probability
    deltas = _zone_deltas(
        table,
        ("log-odds", params.range_weight_ref_m, hit, miss),
        lambda: (logit(hit) * _range_weight(table, params)).astype(np.float32),
        logit(miss),
    )
    return _zone_change(measurement, table, params, centred_zone, deltas)


def _soft_change(measurement: Measurement, table: LagTable, params: Parameters) -> Change | None:
    covered = table.covered
    miss = logit(params.miss_probability)
    if silent(measurement, params):
        delta = np.where(covered, miss, 0.0).astype(np.float32)
        return Change(delta, table.covered_flags.copy(), False)
    max_lag = table.geometry.max_integer_lag
    evidence = np.interp(
        made_lags(table, params),
        np.arange(-max_lag, max_lag + 1),
        measurement.evidence,
    )
    significance = evidence / max(measurement.noise_deviation, 1e-12)
    belief = np.clip(
        params.soft_gain * (significance - params.soft_zero), miss, logit(params.hit_probability)
    )
    belief = np.where(belief > 0, belief * _range_weight(table, params), belief)
    delta = np.where(covered, belief, 0.0).astype(np.float32)
    delta += np.float32(0.0)  # a belief of -0 (or rounding to it) becomes 0: see `Change`
    hit = covered & (delta > 0)
    return Change(delta, table.covered_flags | hit, bool(hit.any()))


def made_lags(table: LagTable, params: Parameters) -> npt.NDArray[np.float64]:
    """The lag a source in each entry's cells makes: its level lag, less off the height.

    Each range bin's `range_bin_elevation` (0 beyond D, which no reading covers), made
    once per table and offset (see `_per_table`), and kept read-only.
    """
    height_offset_m = params.source_height_offset_m
    if height_offset_m == 0.0:
        return table.lag_samples

    def made() -> tuple[npt.NDArray[np.float64]]:
        per_fine = np.append(range_bin_elevation(params.reliable_range_m, height_offset_m), 0.0)
        return (table.lag_samples * np.tile(per_fine, table.fine_lag_samples.size),)

    key = ("made lags", params.reliable_range_m, height_offset_m)
    (lags,) = _per_table(table, key, made)
    return lags


def _paper_bounds(params: Parameters) -> tuple[float, float]:
    return params.value_min, params.value_max


def _log_odds_bounds(params: Parameters) -> tuple[float, float]:
    return logit(params.probability_min), logit(params.probability_max)


def _paper_confidence(values: FloatArray, params: Parameters) -> FloatArray:
    confidence: FloatArray = np.clip(values / params.value_max, 0.0, 1.0).astype(np.float32)
    return confidence


def _log_odds_confidence(values: FloatArray, params: Parameters) -> FloatArray:
    probability = 1.0 / (1.0 + np.exp(-values.astype(np.float64)))
    scale = params.probability_max - 0.5
    confidence: FloatArray = np.clip((probability - 0.5) / scale, 0.0, 1.0).astype(np.float32)
    return confidence


SENSOR_MODELS: dict[SensorModelName, SensorModel] = {
    "paper": SensorModel("paper", _paper_bounds, _paper_change, _paper_confidence, False),
    "log-odds": SensorModel(
        "log-odds", _log_odds_bounds, _log_odds_change, _log_odds_confidence, True
    ),
    "soft": SensorModel("soft", _log_odds_bounds, _soft_change, _log_odds_confidence, True),
}
