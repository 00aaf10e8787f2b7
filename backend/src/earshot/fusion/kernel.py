"""The compiled per-cell kernel: one pass applies a pose's composed change to its window.

Per cell of the window it finds the cell's table entry (the fine lag bin of the cell's
direction from the pair's axis, plus its range bin), moves the value by the entry's
change within the entry's bounds, adds the entry's touch increment and, at the cells the
entry counts as hits, updates the true-triangulation flag, the world sector ID and the
hit count. Each layer's cell is read and written once, where numpy needs a pass (and a
temporary window) per step.

Compiled by numba on first use, and cached (see `earshot.compiled`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from earshot.compiled import compiled
from earshot.fusion.footprint import COVERED, HIT, RANGE_BIN_BITS
from earshot.fusion.grid import NO_SECTOR

RANGE_BIN_MASK = (1 << RANGE_BIN_BITS) - 1
COVERED_SHIFT = COVERED.bit_length() - 1
"""`COVERED` is the flags' top bit: shifted down, it is a touch's increment."""


@compiled
def clip(value: np.float32, low: np.float32, high: np.float32) -> np.float32:
    """`np.clip` of one value, as numpy decides it (a NaN, or a value equal to a bound, stays)."""
    if value < low:
        value = low
    if value > high:
        value = high
    return value


@compiled
def compose_reading(
    total: npt.NDArray[np.float32],
    low: npt.NDArray[np.float32],
    high: npt.NDArray[np.float32],
    delta: npt.NDArray[np.float32],
    bounds: tuple[np.float32, np.float32],
    second: bool,
) -> None:
    """Fold a further reading's `delta` into a pose's composed change, per table entry.

    A pose's readings compose to cell ↦ clip(cell + total, low, high): the reading adds
    `delta` to `total` and moves `low` and `high` by it, within the model's `bounds`.
    At the `second` reading, `low` and `high` are first made from the first reading's
    `total` (its bounds are the model's own).
    """
    value_min, value_max = bounds
    for entry in range(total.size):
        before = total[entry]
        entry_low = clip(value_min + before, value_min, value_max) if second else low[entry]
        entry_high = clip(value_max + before, value_min, value_max) if second else high[entry]
        change = delta[entry]
        total[entry] = before + change
        low[entry] = clip(entry_low + change, value_min, value_max)
        high[entry] = clip(entry_high + change, value_min, value_max)


@compiled
def apply_pose(
    value: npt.NDArray[np.float32],
    touches: npt.NDArray[np.uint16],
    sector_id: npt.NDArray[np.int16],
    triangulated: npt.NDArray[np.bool_],
    hits: npt.NDArray[np.uint16],
    window: tuple[int, int, int, int],
    square_origin: tuple[int, int],
    in_range_columns: npt.NDArray[np.intp],
    turn_entry: npt.NDArray[np.uint32],
    direction_range: npt.NDArray[np.uint32],
    world_sector: npt.NDArray[np.int16],
    total: npt.NDArray[np.float32],
    bounds: tuple[np.float32, np.float32],
    low: npt.NDArray[np.float32],
    high: npt.NDArray[np.float32],
    flags: npt.NDArray[np.uint8],
    world_sectors: int,
    sector_gap: int,
) -> None:
    """Apply one pose's change to the layers' cells in `window` (row0, row1, col0, col1).

    The window's cell (row, col) is cell (row - row0 + square_origin[0], col - col0 +
    square_origin[1]) of the pair's square (`direction_range`: direction step above the
    range bin's bits, and `world_sector`), whose row r holds cells within the range in columns
    `in_range_columns[r, 0]` … `in_range_columns[r, 1]` - 1 only: no reading covers the
    others, and no sensor model changes a cell it does not cover. A cell's entry is
    `turn_entry[direction step] + range bin`, with `turn_entry` already turned by the
    pair's axis. Its value becomes clip(value + total[entry], low[entry], high[entry]),
    or, with empty `low` and `high` (a pose of one reading), clipped to `bounds`;
    `touches` grows by one where `flags[entry]` holds `COVERED`; where it holds `HIT`
    the flag is set when the stored sector lies at least `sector_gap` of the
    `world_sectors` sectors away, then the sector is stored and the hit counted. (One
    look-up of both flags per cell, where two tables took two.) A cell whose entry
    holds no flag is not covered, and its change is 0 (see `sensor_models.Change`):
    it is left unread and unwritten, which spares the endfire cones outside the focus
    area their layers' memory traffic (a tenth of the kernel's time at 75°).
    """
    row0, row1, col0, col1 = window
    square_row0, square_col0 = square_origin
    single = low.size == 0
    value_min, value_max = bounds
    for row in range(row0, row1):
        square_row = row - row0 + square_row0
        # The row's cells within the range, and within the window, as row slices: the
        # loop below then indexes from 0 and needs no bounds arithmetic.
        first = max(in_range_columns[square_row, 0], square_col0)
        last = min(in_range_columns[square_row, 1], square_col0 + col1 - col0)
        if last <= first:
            continue
        grid_col0 = col0 + first - square_col0
        grid_cols = slice(grid_col0, grid_col0 + last - first)
        values, row_touches = value[row, grid_cols], touches[row, grid_cols]
        cells = direction_range[square_row, first:last]
        for i in range(last - first):
            entry = turn_entry[cells[i] >> RANGE_BIN_BITS] + (cells[i] & RANGE_BIN_MASK)
            entry_flags = flags[entry]
            if entry_flags == 0:
                continue  # not covered: its change is 0 (see `Change`), its cell stays
            cell = values[i] + total[entry]
            if single:
                cell = clip(cell, value_min, value_max)
            else:  # np.maximum, then np.minimum: a NaN stays, a bound equal to it is taken
                entry_min, entry_max = low[entry], high[entry]
                cell = cell if cell > entry_min or cell != cell else entry_min
                cell = cell if cell < entry_max or cell != cell else entry_max
            values[i] = cell
            row_touches[i] += entry_flags >> COVERED_SHIFT
            if entry_flags & HIT:
                col = grid_col0 + i
                world = world_sector[square_row, first + i]
                stored = sector_id[row, col]
                if stored != NO_SECTOR:
                    gap = abs(stored - world)
                    if min(gap, world_sectors - gap) >= sector_gap:
                        triangulated[row, col] = True
                sector_id[row, col] = world
                hits[row, col] += 1
