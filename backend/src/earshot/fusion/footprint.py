"""Which cells one reading reaches, and at which lag and range each of them lies.

A reading from a pair at a pose covers the cells within the reliable range D whose
direction from the pair lies inside the focus area (front and back, mirrored). The lag
a source in a cell would produce is k·cos(φ − axis), with φ the cell's direction: both
halves of a zone share it, so the mirror ambiguity needs no special case. Cells are
indexed into a small table of (fine lag bin × range bin) entries; a sensor model then
only has to fill that table, and one pass applies it to all the cells.

The pair's position is snapped to the centre of its cell (an error of at most half a
cell) and its axis to `AXIS_STEP_RAD`, so that a robot standing still reuses one
footprint for all its readings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.sectors import SectorMap
from earshot.fusion.grid import GridGeometry, Rect

FINE_BINS_PER_LAG = 4
"""Table resolution along the lag: a quarter of a sample."""

RANGE_BINS = 32
"""Table resolution along the range, over 0 … D."""

AXIS_STEP_RAD = math.radians(0.05)
"""Pair axes are snapped to this step: below 0.03 sample of lag for a 20 cm pair."""

IntArray = npt.NDArray[np.int32]


@dataclass(frozen=True)
class LagTable:
    """The table axes for one pair (its k), and what each entry means.

    Entry `f · RANGE_BINS + r` is fine lag bin f at range bin r; the last entry,
    `null_entry`, stands for cells the reading does not cover. Per entry:
    `lag_samples` (bin centre), `sector` (merged sector index), `covered` (inside the
    focus area), `range_m` (bin centre).
    """

    geometry: PairGeometry
    sectors: SectorMap
    lag_samples: npt.NDArray[np.float64]
    sector: npt.NDArray[np.int64]
    covered: npt.NDArray[np.bool_]
    range_m: npt.NDArray[np.float64]
    world_sectors: int

    @property
    def null_entry(self) -> int:
        """Index of the entry of uncovered cells."""
        return int(self.lag_samples.size - 1)


@lru_cache(maxsize=64)
def lag_table(
    pair: PairGeometry, sector_width_rad: float, focus_half_angle_rad: float, range_m: float
) -> LagTable:
    """The table of a pair (only its k matters; pass it placed anywhere)."""
    canonical = PairGeometry(
        pair.spacing_m, 0.0, (0.0, 0.0), pair.sample_rate_hz, pair.speed_of_sound_m_s
    )
    sectors = SectorMap(canonical, sector_width_rad)
    max_integer_lag = canonical.max_integer_lag
    fine = (2 * max_integer_lag + 1) * FINE_BINS_PER_LAG
    fine_lag = (np.arange(fine) + 0.5) / FINE_BINS_PER_LAG - max_integer_lag - 0.5
    focus_lag = canonical.max_lag_samples * math.sin(focus_half_angle_rad)
    range_centers = (np.arange(RANGE_BINS) + 0.5) * (range_m / RANGE_BINS)
    lag_samples = np.append(np.repeat(fine_lag, RANGE_BINS), np.nan)
    sector = np.append(np.repeat(sectors.sector_of_lags(fine_lag), RANGE_BINS), -1)
    covered = np.append(np.repeat(np.abs(fine_lag) <= focus_lag + 1e-9, RANGE_BINS), False)
    ranges = np.append(np.tile(range_centers, fine), np.nan)
    world_sectors = (
        max(1, round(math.pi / sector_width_rad)) if sector_width_rad > 0 else len(sectors)
    )
    return LagTable(canonical, sectors, lag_samples, sector, covered, ranges, world_sectors)


@dataclass(frozen=True)
class Footprint:
    """The cells of the grid one pose's reading reaches.

    `rect` is the window of the grid; `entry` (per window cell) its table entry and
    `world_sector` its world angular sector ID (direction from the pair, over the
    semicircle).
    """

    rect: Rect
    entry: IntArray
    world_sector: npt.NDArray[np.int16]


def footprint(pair: PairGeometry, table: LagTable, grid: GridGeometry, range_m: float) -> Footprint:
    """The footprint of a pair placed in the map frame, clipped to the grid."""
    row, col = grid.cell_of(*pair.center_m)
    axis_step = round(pair.axis_rad / AXIS_STEP_RAD) % round(math.tau / AXIS_STEP_RAD)
    entry, world_sector = _relative_footprint(
        axis_step,
        table.geometry.max_lag_samples,
        table.world_sectors,
        grid.cell_m,
        range_m,
        table.null_entry,
    )
    reach = entry.shape[0] // 2
    rect = Rect(
        max(0, row - reach),
        min(grid.height, row + reach + 1),
        max(0, col - reach),
        min(grid.width, col + reach + 1),
    )
    if rect.empty:
        return Footprint(rect, entry[:0, :0], world_sector[:0, :0])
    rows = slice(rect.row0 - (row - reach), rect.row1 - (row - reach))
    cols = slice(rect.col0 - (col - reach), rect.col1 - (col - reach))
    return Footprint(rect, entry[rows, cols], world_sector[rows, cols])


@lru_cache(maxsize=512)
def _relative_footprint(
    axis_step: int,
    max_lag_samples: float,
    world_sectors: int,
    cell_m: float,
    range_m: float,
    null_entry: int,
) -> tuple[IntArray, npt.NDArray[np.int16]]:
    """Entries and world sector IDs of the square around a pair at a cell's centre."""
    distance, direction = _offsets(cell_m, range_m)
    lag = max_lag_samples * np.cos(direction - axis_step * AXIS_STEP_RAD)
    max_integer_lag = round(max_lag_samples)
    fine = np.floor((lag + max_integer_lag + 0.5) * FINE_BINS_PER_LAG).astype(np.int32)
    fine = np.clip(fine, 0, (2 * max_integer_lag + 1) * FINE_BINS_PER_LAG - 1)
    ranges = np.minimum((distance / range_m * RANGE_BINS).astype(np.int32), RANGE_BINS - 1)
    reached = (distance > 0) & (distance <= range_m)
    entry = np.where(reached, fine * RANGE_BINS + ranges, null_entry).astype(np.int32)
    semicircle = np.mod(direction, math.pi)
    world_sector = np.minimum(
        (semicircle / math.pi * world_sectors).astype(np.int16), world_sectors - 1
    )
    entry.setflags(write=False)
    world_sector.setflags(write=False)
    return entry, world_sector


@lru_cache(maxsize=8)
def _offsets(
    cell_m: float, range_m: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Distances and directions of the cells in the square around a cell, out to the range.

    Rows are y (growing upwards) and columns x, as in the grid.
    """
    reach = math.ceil(range_m / cell_m)
    steps = np.arange(-reach, reach + 1) * cell_m
    dx, dy = np.meshgrid(steps, steps)
    return np.hypot(dx, dy), np.arctan2(dy, dx)
