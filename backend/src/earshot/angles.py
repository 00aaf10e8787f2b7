"""Angles in radians, counter-clockwise, wrapped to one turn."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def wrap_angle_rad(angle_rad: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Return the angles wrapped into (-pi, pi], as a float64 array of the input's shape.

    Angles already in that range come back unchanged, bit for bit.
    """
    angle_rad = np.asarray(angle_rad, dtype=np.float64)
    wrapped = np.pi - np.mod(np.pi - angle_rad, 2.0 * np.pi)
    wrapped = np.where(wrapped <= -np.pi, wrapped + 2.0 * np.pi, wrapped)
    return np.where((angle_rad > -np.pi) & (angle_rad <= np.pi), angle_rad, wrapped)
