"""Classical triangulation of bearings: the least-squares crossing of rays.

This is the textbook baseline beside the grid: it needs one bearing per pose and
resolves each pair's mirror ambiguity by trying both halves of every zone.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Fix:
    """A triangulated position, the RMS distance of the rays from it, and the rays used."""

    x_m: float
    y_m: float
    rms_m: float
    bearings_rad: tuple[float, ...]


def crossing(origins_m: np.ndarray, bearings_rad: Sequence[float]) -> tuple[np.ndarray, float]:
    """The point nearest (least squares) to every line, and its RMS distance from them."""
    directions = np.column_stack([np.cos(bearings_rad), np.sin(bearings_rad)])
    normals = np.column_stack([-directions[:, 1], directions[:, 0]])
    offsets = np.sum(normals * origins_m, axis=1)
    point, *_ = np.linalg.lstsq(normals, offsets, rcond=None)
    rms = float(np.sqrt(np.mean((normals @ point - offsets) ** 2)))
    return point, rms


def triangulate_zones(
    origins_m: Sequence[tuple[float, float]], zones_rad: Sequence[tuple[float, float]]
) -> Fix | None:
    """Cross one world bearing per pose, choosing each zone's half to fit best.

    `zones_rad` holds each pose's two mirrored world bearings. A choice counts only if
    the crossing lies ahead of every ray and the rays are not all parallel; None when
    fewer than two poses or no choice qualifies.
    """
    if len(origins_m) < 2:
        return None
    origins = np.asarray(origins_m, dtype=np.float64)
    best: Fix | None = None
    for choice in itertools.product(*zones_rad):
        directions = np.column_stack([np.cos(choice), np.sin(choice)])
        if abs(np.linalg.det(directions.T @ directions)) < 1e-6:
            continue
        point, rms = crossing(origins, choice)
        ahead = np.sum((point - origins) * directions, axis=1)
        if np.all(ahead > 0) and (best is None or rms < best.rms_m):
            best = Fix(float(point[0]), float(point[1]), rms, tuple(choice))
    return best
