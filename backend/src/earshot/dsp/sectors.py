"""The paper's angular sectors: one per integer lag, merged to a chosen width.

A sector is an interval of angle from the pair's broadside. The native sector of the
integer lag L spans the angles of lags L - ½ … L + ½ (clipped to ±90°), so sectors are
narrow in front of the pair and wide towards its axis. Merging joins neighbouring native
sectors whose centres fall in the same bin of the chosen width (bins centred on the
broadside), keeping every boundary at a half lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from earshot.angles import wrap_angle_rad
from earshot.dsp.geometry import FloatArray, PairGeometry

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class Sector:
    """One distinguishable direction interval of a pair, as angles from its broadside."""

    index: int
    first_lag: int
    last_lag: int
    low_rad: float
    high_rad: float

    @property
    def width_rad(self) -> float:
        """Angular width of the sector."""
        return self.high_rad - self.low_rad

    @property
    def center_rad(self) -> float:
        """Middle of the sector's angle interval."""
        return (self.low_rad + self.high_rad) / 2


@dataclass(frozen=True)
class SectorZone:
    """A sector and its mirror image behind the pair, as robot-frame angle intervals.

    Each interval is (start_rad, end_rad) counter-clockwise, wrapped to (-π, π].
    """

    sector: Sector
    front_rad: tuple[float, float]
    back_rad: tuple[float, float]


class SectorMap:
    """The sectors of one pair after merging, with lag and angle lookups."""

    def __init__(self, geometry: PairGeometry, width_rad: float = 0.0) -> None:
        """Divide the half circle in front of the pair into sectors about `width_rad` wide.

        `width_rad = 0` keeps the native sectors, one per integer lag a real delay rounds to.
        """
        self.geometry = geometry
        max_lag = geometry.max_rounded_lag
        lags = np.arange(-max_lag, max_lag + 1)
        centers = np.arcsin(geometry.sine_of_lag(lags.astype(np.float64)))
        if width_rad > 0.0:
            bins = np.round(centers / width_rad).astype(np.int64)
        else:
            bins = lags.astype(np.int64)
        self._sector_of_integer_lag: IntArray = np.cumsum(np.r_[0, np.diff(bins) != 0])
        sectors: list[Sector] = []
        for index in range(int(self._sector_of_integer_lag[-1]) + 1):
            members = lags[self._sector_of_integer_lag == index]
            first, last = int(members[0]), int(members[-1])
            sectors.append(
                Sector(
                    index=index,
                    first_lag=first,
                    last_lag=last,
                    low_rad=float(np.arcsin(geometry.sine_of_lag(np.array(first - 0.5))[()])),
                    high_rad=float(np.arcsin(geometry.sine_of_lag(np.array(last + 0.5))[()])),
                )
            )
        self.sectors: tuple[Sector, ...] = tuple(sectors)

    def __len__(self) -> int:
        return len(self.sectors)

    def sector_of_lags(self, lag_samples: FloatArray) -> IntArray:
        """Sector index of each (fractional) lag, by its nearest integer lag."""
        max_lag = self.geometry.max_rounded_lag
        nearest = np.clip(np.rint(lag_samples).astype(np.int64), -max_lag, max_lag)
        return self._sector_of_integer_lag[nearest + max_lag]

    def sector_of_lag(self, lag_samples: float) -> Sector:
        """The sector a lag falls in."""
        return self.sectors[int(self.sector_of_lags(np.array([lag_samples]))[0])]

    def sector_of_angle(self, angle_from_broadside_rad: float) -> Sector:
        """The sector holding this angle from the broadside (clipped to ±90°)."""
        return self.sector_of_lag(self.geometry.lag_samples_of_angle(angle_from_broadside_rad))

    def zone(self, sector: Sector) -> SectorZone:
        """The sector in the robot frame, with its mirror image about the pair's axis."""
        broadside = self.geometry.broadside_rad
        return SectorZone(
            sector=sector,
            front_rad=(
                float(wrap_angle_rad(broadside + sector.low_rad)),
                float(wrap_angle_rad(broadside + sector.high_rad)),
            ),
            back_rad=(
                float(wrap_angle_rad(broadside + math.pi - sector.high_rad)),
                float(wrap_angle_rad(broadside + math.pi - sector.low_rad)),
            ),
        )


def in_focus(angle_from_broadside_rad: float, focus_half_angle_rad: float) -> bool:
    """Whether a reading at this angle from the broadside is inside the focus area."""
    return abs(angle_from_broadside_rad) <= focus_half_angle_rad
