import math

import numpy as np
import pytest

from earshot.triangulation import crossing, triangulate_zones


def test_crossing_of_exact_rays_is_the_source() -> None:
    source = np.array([3.0, 2.0])
    origins = np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 5.0]])
    bearings = [math.atan2(*(source - o)[::-1]) for o in origins]
    point, rms = crossing(origins, bearings)
    assert point == pytest.approx(source)
    assert rms == pytest.approx(0.0, abs=1e-12)


def test_zone_choice_resolves_the_mirror_ambiguity() -> None:
    source = (4.0, 3.0)
    origins = [(0.0, 0.0), (8.0, 1.0), (2.0, 6.0)]
    axes = [0.3, 2.0, -1.0]  # each pair's axis; the mirror reflects about it
    zones = []
    for (x, y), axis in zip(origins, axes, strict=True):
        true = math.atan2(source[1] - y, source[0] - x)
        mirror = 2 * axis - true
        zones.append((mirror, true) if axis > 0 else (true, mirror))
    fix = triangulate_zones(origins, zones)
    assert fix is not None
    assert (fix.x_m, fix.y_m) == pytest.approx(source)


def test_one_pose_or_parallel_rays_give_no_fix() -> None:
    assert triangulate_zones([(0.0, 0.0)], [(0.0, math.pi)]) is None
    assert triangulate_zones([(0.0, 0.0), (0.0, 1.0)], [(0.0, 0.0), (0.0, 0.0)]) is None
