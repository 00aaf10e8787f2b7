"""A robot's path as a console draws it: its poses thinned to what a map can show."""

from __future__ import annotations

import math

from earshot.poses import PoseTable
from earshot.station.wire import PoseOut

TRAIL_STEP_M = 0.05
"""A pose closer than this to the last one kept adds nothing to a drawn trail (a cell)."""
TRAIL_POINTS = 2000
"""The most poses a trail carries; a longer path keeps every k-th of its thinned poses."""


def trail(poses: PoseTable) -> list[PoseOut]:
    """The robot's path, oldest first: steps of at least TRAIL_STEP_M, at most TRAIL_POINTS.

    The latest pose is always the trail's last, so the trail ends where the robot is.
    """
    kept: list[int] = []
    last_x = last_y = math.inf
    for i, (x_m, y_m) in enumerate(zip(poses.x_m.tolist(), poses.y_m.tolist(), strict=True)):
        if math.hypot(x_m - last_x, y_m - last_y) >= TRAIL_STEP_M:
            kept.append(i)
            last_x, last_y = x_m, y_m
    if len(kept) > TRAIL_POINTS:
        stride = math.ceil(len(kept) / (TRAIL_POINTS - 1))
        kept = kept[::stride]
    latest = len(poses.t_s) - 1
    if latest >= 0 and (not kept or kept[-1] != latest):
        kept = [*kept[: TRAIL_POINTS - 1], latest]
    return [
        PoseOut(
            t_s=float(poses.t_s[i]),
            x_m=float(poses.x_m[i]),
            y_m=float(poses.y_m[i]),
            yaw_rad=float(poses.yaw_rad[i]),
        )
        for i in kept
    ]
