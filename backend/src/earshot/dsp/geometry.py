"""The geometry of one microphone pair: lag ↔ angle, and the mirror zone of a lag.

Conventions (robot frame, x forward, y left, angles counter-clockwise from +x):
the pair's *axis* points from microphone 1 to microphone 0; the *broadside* is the axis
turned by -90°, which for the usual layout (mic 0 on the left, mic 1 on the right) is the
robot's forward direction. The lag is the arrival time at microphone 1 minus the arrival
time at microphone 0, so a positive lag means the sound came from mic 0's side, and
``angle from broadside = asin(lag · c / spacing)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from earshot.angles import wrap_angle_rad

FloatArray = npt.NDArray[np.float64]
MicPositions = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class Zone:
    """The two mirrored directions one lag allows, in the robot frame.

    A two-microphone pair cannot tell a sound in front of it from its mirror image
    behind it (about the pair's axis): every lag is a zone of two directions.
    """

    front_rad: float
    back_rad: float


@dataclass(frozen=True)
class PairGeometry:
    """A stereo pair as the delay estimator sees it."""

    spacing_m: float
    axis_rad: float
    center_m: tuple[float, float]
    sample_rate_hz: float
    speed_of_sound_m_s: float

    @classmethod
    def from_mics(
        cls, mics_m: MicPositions, sample_rate_hz: float, speed_of_sound_m_s: float
    ) -> PairGeometry:
        """Build the geometry from the two microphone positions in the robot frame."""
        (x0, y0), (x1, y1) = mics_m
        spacing_m = math.hypot(x0 - x1, y0 - y1)
        if spacing_m <= 0.0:
            raise ValueError("the two microphones must not stand at the same place")
        if sample_rate_hz <= 0.0 or speed_of_sound_m_s <= 0.0:
            raise ValueError("sample rate and speed of sound must be positive")
        return cls(
            spacing_m=spacing_m,
            axis_rad=math.atan2(y0 - y1, x0 - x1),
            center_m=((x0 + x1) / 2, (y0 + y1) / 2),
            sample_rate_hz=sample_rate_hz,
            speed_of_sound_m_s=speed_of_sound_m_s,
        )

    @property
    def max_lag_samples(self) -> float:
        """The paper's k = m·fs/c: the largest physically possible lag, in samples."""
        return self.spacing_m * self.sample_rate_hz / self.speed_of_sound_m_s

    @property
    def max_integer_lag(self) -> int:
        """L of the integer lags -L … L the evidence is given at (`integer_lag_reach` of k)."""
        return integer_lag_reach(self.max_lag_samples)

    @property
    def max_rounded_lag(self) -> int:
        """The largest integer lag a real delay rounds to: the last native sector's."""
        return round(self.max_lag_samples)

    @property
    def lag_count(self) -> int:
        """How many integer lags the evidence holds: 2L + 1."""
        return 2 * self.max_integer_lag + 1

    @property
    def broadside_rad(self) -> float:
        """Direction of the pair's front broadside in the robot frame."""
        return _wrapped(self.axis_rad - math.pi / 2)

    def sine_of_lag(self, lag_samples: FloatArray) -> FloatArray:
        """sin(angle from broadside) of each lag, clipped to the possible range [-1, 1]."""
        return np.clip(np.asarray(lag_samples, dtype=np.float64) / self.max_lag_samples, -1, 1)

    def angle_from_broadside_rad(self, lag_samples: float) -> float:
        """asin(lag·c/spacing): the angle of arrival from the broadside, in [-π/2, π/2]."""
        return math.asin(max(-1.0, min(1.0, lag_samples / self.max_lag_samples)))

    def lag_samples_of_angle(self, angle_from_broadside_rad: float) -> float:
        """The lag, in samples, of a far-field source at this angle from the broadside."""
        return self.max_lag_samples * math.sin(angle_from_broadside_rad)

    def zone(self, lag_samples: float) -> Zone:
        """Both directions of arrival (robot frame) that this lag allows."""
        theta = self.angle_from_broadside_rad(lag_samples)
        return Zone(
            front_rad=_wrapped(self.broadside_rad + theta),
            back_rad=_wrapped(self.broadside_rad + math.pi - theta),
        )

    def lag_samples_of_direction(self, direction_rad: float) -> float:
        """The lag a far-field source in this robot-frame direction produces."""
        return self.max_lag_samples * math.cos(direction_rad - self.axis_rad)

    def lag_samples_of_place(self, x_m: float, y_m: float, height_offset_m: float = 0.0) -> float:
        """The lag a source at (x, y) makes, `height_offset_m` above the pair (below: < 0).

        The pair's axis is level: of the way to a source above or below it, only the
        level part (`elevation_factor` of it) lies along the axis.
        """
        dx, dy = x_m - self.center_m[0], y_m - self.center_m[1]
        lag = self.lag_samples_of_direction(math.atan2(dy, dx))
        if height_offset_m == 0.0:  # level: explaining away asks this for every look
            return lag
        return lag * float(elevation_factor(math.hypot(dx, dy), height_offset_m))


def elevation_factor(range_m: npt.ArrayLike, height_offset_m: float) -> FloatArray:
    """The share of a level pair's lag a source Δh off its height keeps: r / √(r² + Δh²).

    A victim lying 0.3 m below a robot's pair and 1 m from it is heard 17° below the
    level, at 96 % of the lag a source at the pair's height would make there; at 3 m,
    at 99.5 %. 1 where Δh is 0 (at any range) and 0 at the pair's own place otherwise.
    """
    ranges_m = np.asarray(range_m, dtype=np.float64)
    if height_offset_m == 0.0:
        return np.ones_like(ranges_m)
    factor: FloatArray = ranges_m / np.hypot(ranges_m, height_offset_m)
    return factor


def integer_lag_reach(max_lag_samples: float) -> int:
    """The smallest integer lag L at or beyond the largest real delay k.

    The evidence is given at the integer lags -L … L: a peak between the last two
    samples that k allows is placed by a sample beyond it. (The integer k rounds to fell
    short of k at 16 kHz, 9 of a 20 cm pair's 9.33, and a source 65° to 75° from the
    broadside sat on the evidence's last sample, unplaced.) A k a rounding error above
    an integer reaches that integer.
    """
    return math.ceil(max_lag_samples - 1e-9)


def _wrapped(angle_rad: float) -> float:
    return float(wrap_angle_rad(angle_rad))
