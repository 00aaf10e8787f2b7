"""A robot's pose over time: the pose table of a bundle, interpolated between its rows."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from earshot.angles import wrap_angle_rad

Times = npt.NDArray[np.float64]

POSE_CSV_HEADER = ("t_s", "x_m", "y_m", "yaw_rad")


@dataclass(frozen=True)
class Pose:
    """A robot pose in the map frame: position in metres, yaw counter-clockwise from +x."""

    x_m: float
    y_m: float
    yaw_rad: float


class PoseTable:
    """A robot's poses at known robot-clock times, interpolated linearly between rows.

    Times are non-decreasing. Two rows with the same time are a step (for example a
    localisation correction): exactly at that time the later row holds. Yaw is
    interpolated along the shorter arc and returned wrapped into (-pi, pi]. Two rows with
    the same pose mean the robot stood still between their times.
    """

    def __init__(self, t_s: Times, x_m: Times, y_m: Times, yaw_rad: Times) -> None:
        columns = [np.array(column, dtype=np.float64) for column in (t_s, x_m, y_m, yaw_rad)]
        if any(column.ndim != 1 or column.shape != columns[0].shape for column in columns):
            raise ValueError("pose table columns must be 1-D arrays of one length")
        if columns[0].size == 0:
            raise ValueError("a pose table needs at least one row")
        if not all(np.isfinite(column).all() for column in columns):
            raise ValueError("pose table values must be finite")
        if np.any(np.diff(columns[0]) < 0):
            raise ValueError("pose table times must be non-decreasing")
        for column in columns:
            column.flags.writeable = False
        self.t_s, self.x_m, self.y_m, self.yaw_rad = columns

    def __len__(self) -> int:
        return int(self.t_s.size)

    @property
    def span_s(self) -> tuple[float, float]:
        """The first and last time of the table: poses exist inside this closed interval."""
        return float(self.t_s[0]), float(self.t_s[-1])

    def at(self, t_s: float) -> Pose | None:
        """Return the pose at robot-clock time `t_s`, or None outside the table's span."""
        x_m, y_m, yaw_rad, inside = self.at_times(np.array([t_s], dtype=np.float64))
        if not inside[0]:
            return None
        return Pose(float(x_m[0]), float(y_m[0]), float(yaw_rad[0]))

    def at_times(self, t_s: Times) -> tuple[Times, Times, Times, npt.NDArray[np.bool_]]:
        """Return the poses at many times as arrays `(x_m, y_m, yaw_rad, inside)`.

        `inside` is True where the time lies within the span; elsewhere the pose arrays
        hold NaN.
        """
        t_s = np.asarray(t_s, dtype=np.float64)
        first_s, last_s = self.span_s
        inside = (t_s >= first_s) & (t_s <= last_s)
        if len(self) == 1:
            x_m = np.full(t_s.shape, self.x_m[0])
            y_m = np.full(t_s.shape, self.y_m[0])
            yaw_rad = np.full(t_s.shape, wrap_angle_rad(self.yaw_rad[0]))
        else:
            before = np.clip(np.searchsorted(self.t_s, t_s, side="right") - 1, 0, len(self) - 2)
            after = before + 1
            gap_s = self.t_s[after] - self.t_s[before]
            # Times outside the span are interpolated at its ends (and then set to NaN), so
            # that the fraction stays within [0, 1] even over a subnormal gap.
            held_s = np.clip(t_s, first_s, last_s)
            fraction = np.where(
                gap_s > 0, (held_s - self.t_s[before]) / np.where(gap_s > 0, gap_s, 1.0), 1.0
            )
            x_m = (1.0 - fraction) * self.x_m[before] + fraction * self.x_m[after]
            y_m = (1.0 - fraction) * self.y_m[before] + fraction * self.y_m[after]
            turn_rad = wrap_angle_rad(self.yaw_rad[after] - self.yaw_rad[before])
            # Step from the nearer row, so that both rows come back exactly.
            yaw_rad = wrap_angle_rad(
                np.where(
                    fraction < 0.5,
                    self.yaw_rad[before] + fraction * turn_rad,
                    self.yaw_rad[after] - (1.0 - fraction) * turn_rad,
                )
            )
        nowhere = ~inside
        return (
            np.where(nowhere, np.nan, x_m),
            np.where(nowhere, np.nan, y_m),
            np.where(nowhere, np.nan, yaw_rad),
            inside,
        )


class PoseTableError(ValueError):
    """A pose CSV that cannot be read.

    `line` is the 1-based line number, if there is one; `problem` says what is wrong,
    starting with "line N: " when there is a line.
    """

    def __init__(self, path: Path, line: int | None, problem: str) -> None:
        self.path = path
        self.line = line
        self.problem = problem if line is None else f"line {line}: {problem}"
        super().__init__(f"{path}: {self.problem}")


def read_pose_csv(path: Path) -> PoseTable:
    """Read a pose table CSV (header `t_s,x_m,y_m,yaw_rad`, rows sorted by `t_s`).

    Equal consecutive times are allowed (a step, see `PoseTable`); a time earlier than
    the row before it is not. Blank lines are ignored. Raises `PoseTableError` naming the
    line for a bad header, a wrong number of values, a value that is not a finite number,
    rows out of order, a table without rows, or a file that cannot be read as UTF-8 text.
    """
    try:
        with path.open(newline="", encoding="utf-8-sig") as stream:
            lines = list(enumerate(csv.reader(stream), start=1))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise PoseTableError(path, None, f"cannot be read as CSV text ({error})") from error
    header = ",".join(POSE_CSV_HEADER)
    if not lines or tuple(lines[0][1]) != POSE_CSV_HEADER:
        found = ",".join(lines[0][1]) if lines else ""
        raise PoseTableError(path, 1, f"header is {found!r}, it must be exactly {header!r}")
    rows: list[tuple[float, ...]] = []
    previous_line = 1
    for line, cells in lines[1:]:
        if not cells:
            continue
        row = pose_row(path, line, cells)
        if rows and row[0] < rows[-1][0]:
            raise PoseTableError(
                path,
                line,
                f"t_s {row[0]} is earlier than t_s {rows[-1][0]} on line {previous_line}; "
                "rows must be sorted by t_s",
            )
        rows.append(row)
        previous_line = line
    if not rows:
        raise PoseTableError(path, None, "has a header but no pose rows")
    table = np.array(rows, dtype=np.float64)
    return PoseTable(table[:, 0], table[:, 1], table[:, 2], table[:, 3])


def pose_row(path: Path, line: int, cells: list[str]) -> tuple[float, ...]:
    """Parse one CSV row into four finite floats, or raise `PoseTableError`."""
    if len(cells) != len(POSE_CSV_HEADER):
        raise PoseTableError(
            path, line, f"has {len(cells)} values, expected {len(POSE_CSV_HEADER)}"
        )
    values = []
    for name, cell in zip(POSE_CSV_HEADER, cells, strict=True):
        try:
            value = float(cell)
        except ValueError:
            raise PoseTableError(path, line, f"{name} {cell!r} is not a number") from None
        if not math.isfinite(value):
            raise PoseTableError(path, line, f"{name} {cell!r} is not a finite number")
        values.append(value)
    return tuple(values)
