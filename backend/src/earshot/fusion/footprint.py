"""Which cells one reading reaches, and at which lag and range each of them lies.

A reading from a pair at a pose covers the cells within the reliable range D whose
direction from the pair lies inside the focus area (front and back, mirrored). The lag
a source in a cell would produce is k·cos(φ − axis), with φ the cell's direction: both
halves of a zone share it, so the mirror ambiguity needs no special case. Cells are
indexed into a small table of (fine lag bin × range bin) entries; a sensor model then
only has to fill that table, and one pass applies it to all the cells.

The pair's position is snapped to the centre of its cell (an error of at most half a
cell), and its axis and the cells' directions to `AXIS_STEP_RAD`, so that a footprint
is two table lookups per cell and a robot standing still reuses one for all its
readings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from earshot.compiled import compiled
from earshot.dsp.geometry import PairGeometry, integer_lag_reach
from earshot.dsp.sectors import SectorMap
from earshot.fusion.grid import GridGeometry, Rect

FINE_BINS_PER_LAG = 4
"""Table resolution along the lag: a quarter of a sample."""

RANGE_BINS = 32
"""Table resolution along the range, over 0 … D."""

RANGE_BIN_BITS = 8
"""A footprint's packed cell holds its direction step above its range bin's bits."""

HIT = 1
COVERED = 2
"""A table entry's flags (`LagTable.covered_flags`, a pose's `flags`): it counts as a
hit (an increment for the true-triangulation flag), it is covered. `HIT` is 1, so a
reading's hits (booleans) are or-ed in as they are."""

AXIS_STEPS = 7200
AXIS_STEP_RAD = math.tau / AXIS_STEPS
"""Pair axes (and cell directions) are snapped to 0.05°: below 0.03 sample of lag for 20 cm."""

IntArray = npt.NDArray[np.int32]
EntryArray = npt.NDArray[np.uint32]


@dataclass(frozen=True)
class LagTable:
    """The table axes for one pair (its k), and what each entry means.

    Entry `f · (RANGE_BINS + 1) + r` is fine lag bin f at range bin r; range bin
    `RANGE_BINS` holds the cells beyond the reliable range (and the pair's own cell),
    which no reading covers. Per entry: `lag_samples` (bin centre), `sector` (merged
    sector index), `covered` (inside the focus area and the range), `angle_rad` from
    the broadside, and `inverse_range_per_m` (of the range bin's centre; 0 beyond D).
    `fine_lag_samples` are the fine lag bins' centres, ascending: the entries of fine
    bins f0 … f1 − 1 are the contiguous run `f0 · (RANGE_BINS + 1)` … `f1 · (RANGE_BINS + 1)`.
    `covered_flags` holds `COVERED` at the covered entries: a pose's flags before any hit.
    """

    geometry: PairGeometry
    sectors: SectorMap
    lag_samples: npt.NDArray[np.float64]
    sector: npt.NDArray[np.int64]
    covered: npt.NDArray[np.bool_]
    world_sectors: int
    angle_rad: npt.NDArray[np.float64]
    inverse_range_per_m: npt.NDArray[np.float64]
    fine_lag_samples: npt.NDArray[np.float64]
    covered_flags: npt.NDArray[np.uint8]

    def entries_within(self, lag_samples: float, half_width_samples: float) -> slice:
        """The entries of the fine lag bins whose centre is within the half width of a lag.

        Exactly those with |centre − lag| ≤ half width: the centres ascend, so they are
        one run of bins, and so of entries.
        """
        first, past_last = bins_within(self.fine_lag_samples, lag_samples, half_width_samples)
        per_fine = RANGE_BINS + 1
        return slice(first * per_fine, past_last * per_fine)

    def entries_of_sector(self, sector: int) -> slice:
        """The entries of the fine lag bins in one merged sector (they ascend by lag)."""
        return self._entries_of_bins(np.flatnonzero(self.sector[:: RANGE_BINS + 1] == sector))

    @staticmethod
    def _entries_of_bins(bins: npt.NDArray[np.intp]) -> slice:
        """The run of entries of a run of fine lag bins (none for none)."""
        if bins.size == 0:
            return slice(0, 0)
        per_fine = RANGE_BINS + 1
        return slice(int(bins[0]) * per_fine, (int(bins[-1]) + 1) * per_fine)


@compiled
def bins_within(
    centres: npt.NDArray[np.float64], lag_samples: float, half_width_samples: float
) -> tuple[int, int]:
    """The first and past-the-last of the ascending `centres` within the half width of a lag.

    Exactly those with |centre − lag| ≤ half width, each one asked (none: 0, 0).
    """
    first, past_last = 0, 0
    for index in range(centres.size):
        if abs(centres[index] - lag_samples) <= half_width_samples:
            if past_last == 0:
                first = index
            past_last = index + 1
    return first, past_last


def lag_table(
    pair: PairGeometry, sector_width_rad: float, focus_half_angle_rad: float, range_m: float
) -> LagTable:
    """The table of a pair, placed anywhere: only its spacing, rate and c matter."""
    return _lag_table(
        pair.spacing_m,
        pair.sample_rate_hz,
        pair.speed_of_sound_m_s,
        sector_width_rad,
        focus_half_angle_rad,
        range_m,
    )


@lru_cache(maxsize=64)
def range_bin_centres_m(range_m: float) -> npt.NDArray[np.float64]:
    """The centre of each of a table's `RANGE_BINS` range bins over 0 … `range_m` (read-only)."""
    centres_m = (np.arange(RANGE_BINS, dtype=np.float64) + 0.5) * (range_m / RANGE_BINS)
    centres_m.setflags(write=False)
    return centres_m


@lru_cache(maxsize=64)
def _lag_table(
    spacing_m: float,
    sample_rate_hz: float,
    speed_of_sound_m_s: float,
    sector_width_rad: float,
    focus_half_angle_rad: float,
    range_m: float,
) -> LagTable:
    canonical = PairGeometry(spacing_m, 0.0, (0.0, 0.0), sample_rate_hz, speed_of_sound_m_s)
    sectors = SectorMap(canonical, sector_width_rad)
    max_integer_lag = canonical.max_integer_lag
    fine = (2 * max_integer_lag + 1) * FINE_BINS_PER_LAG
    fine_lag = (np.arange(fine) + 0.5) / FINE_BINS_PER_LAG - max_integer_lag - 0.5
    focus_lag = canonical.max_lag_samples * math.sin(focus_half_angle_rad)
    range_centers = np.append(range_bin_centres_m(range_m), np.nan)
    per_fine = RANGE_BINS + 1
    in_range = np.tile(np.arange(per_fine) < RANGE_BINS, fine)
    covered = np.repeat(np.abs(fine_lag) <= focus_lag + 1e-9, per_fine) & in_range
    world_sectors = (
        max(1, round(math.pi / sector_width_rad)) if sector_width_rad > 0 else len(sectors)
    )
    lag_samples = np.repeat(fine_lag, per_fine)
    ranges = np.tile(range_centers, fine)
    covered_flags = np.where(covered, np.uint8(COVERED), np.uint8(0))
    covered_flags.setflags(write=False)
    return LagTable(
        canonical,
        sectors,
        lag_samples,
        np.repeat(sectors.sector_of_lags(fine_lag), per_fine),
        covered,
        world_sectors,
        np.arcsin(canonical.sine_of_lag(lag_samples)),
        np.nan_to_num(1.0 / ranges, nan=0.0),
        fine_lag,
        covered_flags,
    )


@dataclass(frozen=True)
class Square:
    """What every footprint of a pair's table on a grid shares, wherever the pose is.

    The square of cells around the pair's cell, out to the range: per cell,
    `direction_range` packs its direction from the pair (in axis steps in the map frame)
    above its range bin's `RANGE_BIN_BITS` (one look-up per cell), and `world_sector`
    holds its world angular sector ID (over the semicircle); per row,
    `in_range_columns` holds the first and past-the-last column of the cells within the
    range. `entry_of_turn` holds two turns of `_entry_of_turn`, so that a pose's
    `Footprint.turn_entry` is one turn of it, read in place.
    """

    direction_range: npt.NDArray[np.uint32]
    in_range_columns: npt.NDArray[np.intp]
    world_sector: npt.NDArray[np.int16]
    entry_of_turn: EntryArray


@dataclass(frozen=True)
class Footprint:
    """The cells of the grid one pose's reading reaches.

    `rect` is the window of the grid, and `square_origin` the (row, column) of the pair's
    `square` around its cell where the window starts. `turn_entry[d]` is the table entry
    at range bin 0 of the map direction d, already turned by the pair's axis, so a
    cell's entry is `turn_entry[direction] + range bin`: the kernel computes it as it
    goes (`kernel.apply_pose`), and a new heading costs no pass.
    """

    rect: Rect
    square_origin: tuple[int, int]
    turn_entry: EntryArray
    square: Square


def footprint(
    cell: tuple[int, int], steps: int, table: LagTable, grid: GridGeometry, range_m: float
) -> Footprint:
    """The footprint of a pair placed in the map frame, clipped to the grid.

    The pair's centre lies in `cell` (row and column, `GridGeometry.cell_of`), its axis
    `steps` of `AXIS_STEP_RAD` from the map's x (`axis_step`).
    """
    row, col = cell
    square = _square(grid.cell_m, range_m, table.world_sectors, table.geometry.max_lag_samples)
    reach = square.direction_range.shape[0] // 2
    row0, col0 = max(0, row - reach), max(0, col - reach)
    return Footprint(
        Rect(row0, min(grid.height, row + reach + 1), col0, min(grid.width, col + reach + 1)),
        (row0 - (row - reach), col0 - (col - reach)),
        square.entry_of_turn[AXIS_STEPS - steps : 2 * AXIS_STEPS - steps],
        square,
    )


@lru_cache(maxsize=16)
def _square(cell_m: float, range_m: float, world_sectors: int, max_lag_samples: float) -> Square:
    """The square of a table's footprints on a grid: made once, kept (a pose's are its views)."""
    direction_range, in_range_columns = _offsets(cell_m, range_m)
    return Square(
        direction_range,
        in_range_columns,
        _world_sectors(cell_m, range_m, world_sectors),
        _entry_of_turn(max_lag_samples),
    )


def axis_step(axis_rad: float) -> int:
    """A pair axis snapped to `AXIS_STEP_RAD`, as a step count in [0, AXIS_STEPS)."""
    return round(axis_rad / AXIS_STEP_RAD) % AXIS_STEPS


@lru_cache(maxsize=16)
def _entry_of_turn(max_lag_samples: float) -> EntryArray:
    """`_fine_bin_of_turn` times the range bins per fine bin: an entry at range bin 0."""
    entry = _fine_bin_of_turn(max_lag_samples).astype(np.uint32) * np.uint32(RANGE_BINS + 1)
    entry.setflags(write=False)
    return entry


@lru_cache(maxsize=16)
def _fine_bin_of_turn(max_lag_samples: float) -> IntArray:
    """Fine lag bin of the direction `d` steps from the axis, for d in [0, 2·AXIS_STEPS)."""
    lag = max_lag_samples * np.cos(np.arange(2 * AXIS_STEPS) * AXIS_STEP_RAD)
    max_integer_lag = integer_lag_reach(max_lag_samples)
    fine = np.floor((lag + max_integer_lag + 0.5) * FINE_BINS_PER_LAG).astype(np.int32)
    bins: IntArray = np.clip(fine, 0, (2 * max_integer_lag + 1) * FINE_BINS_PER_LAG - 1)
    return bins


@lru_cache(maxsize=8)
def _offsets(cell_m: float, range_m: float) -> tuple[npt.NDArray[np.uint32], npt.NDArray[np.intp]]:
    """Direction (in axis steps) and range bin, packed, of every cell of the square around a cell.

    Rows are y (growing upwards) and columns x, as in the grid; cells beyond the range,
    and the centre cell itself, get range bin `RANGE_BINS`. Also, per row, the first and
    past-the-last column of the cells within the range (the centre cell among them).
    """
    distance, direction = _distances_and_directions(cell_m, range_m)
    direction_step = np.rint(direction / AXIS_STEP_RAD).astype(np.int64) % AXIS_STEPS
    range_bin = np.minimum(distance / range_m * RANGE_BINS, RANGE_BINS - 1).astype(np.int64)
    range_bin[(distance <= 0) | (distance > range_m)] = RANGE_BINS
    direction_range = ((direction_step << RANGE_BIN_BITS) | range_bin).astype(np.uint32)
    in_range = distance <= range_m
    in_range_columns = np.zeros((distance.shape[0], 2), dtype=np.intp)
    for row, columns in enumerate(in_range):
        inside = np.flatnonzero(columns)
        if inside.size:
            in_range_columns[row] = inside[0], inside[-1] + 1
    direction_range.setflags(write=False)
    in_range_columns.setflags(write=False)
    return direction_range, in_range_columns


@lru_cache(maxsize=8)
def _world_sectors(cell_m: float, range_m: float, world_sectors: int) -> npt.NDArray[np.int16]:
    """World angular sector ID of every cell's direction, over the semicircle."""
    _, direction = _distances_and_directions(cell_m, range_m)
    semicircle = np.mod(direction, math.pi)
    ids = np.minimum((semicircle / math.pi * world_sectors).astype(np.int16), world_sectors - 1)
    ids.setflags(write=False)
    return ids


@lru_cache(maxsize=8)
def _distances_and_directions(
    cell_m: float, range_m: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    reach = math.ceil(range_m / cell_m)
    steps = np.arange(-reach, reach + 1) * cell_m
    dx, dy = np.meshgrid(steps, steps)
    return np.hypot(dx, dy), np.arctan2(dy, dx)
