"""The robots' trails a console gets in its hello."""

from __future__ import annotations

import itertools
import math

import numpy as np

from earshot.poses import PoseTable
from earshot.station.trails import TRAIL_POINTS, TRAIL_STEP_M, trail


def poses_along_x(x_m: np.ndarray) -> PoseTable:
    n = len(x_m)
    return PoseTable(np.arange(n, dtype=float), x_m, np.zeros(n), np.zeros(n))


def test_a_robot_standing_still_is_one_point_and_its_latest_pose() -> None:
    table = poses_along_x(np.full(50, 2.0))
    points = trail(table)
    assert [(p.t_s, p.x_m) for p in points] == [(0.0, 2.0), (49.0, 2.0)]


def test_steps_shorter_than_a_cell_are_thinned_out() -> None:
    table = poses_along_x(np.arange(0.0, 1.0, 0.01))
    points = trail(table)
    steps = [b.x_m - a.x_m for a, b in itertools.pairwise(points)]
    assert all(step >= TRAIL_STEP_M - 1e-9 for step in steps[:-1])
    assert points[0].x_m == 0.0
    assert points[-1].t_s == 99.0
    assert 18 <= len(points) <= 22


def test_a_long_path_keeps_at_most_the_bound_and_ends_where_the_robot_is() -> None:
    table = poses_along_x(np.arange(0.0, 1000.0, 0.1))
    points = trail(table)
    assert len(points) <= TRAIL_POINTS
    assert len(points) >= TRAIL_POINTS // 2
    assert points[-1].x_m == table.x_m[-1]
    assert all(b.t_s > a.t_s for a, b in itertools.pairwise(points))
    assert math.isclose(points[0].x_m, 0.0)
