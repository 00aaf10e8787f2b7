import math

import numpy as np
import pytest

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import Peak
from earshot.fusion.measurement import join_poses
from earshot.poses import PoseTable


def observation(t_s: float) -> Observation:
    return Observation(
        t_s=t_s,
        duration_s=0.25,
        energy_dbfs=-30.0,
        evidence=np.zeros(57, dtype=np.float32),
        noise_deviation=0.05,
        peaks=(Peak(3.0, 3.0 / 48000.0, 0.5),),
    )


def test_join_places_the_pair_at_the_interpolated_pose() -> None:
    poses = PoseTable(
        np.array([0.0, 2.0]),
        np.array([1.0, 3.0]),
        np.array([1.0, 1.0]),
        np.array([0.0, math.pi / 2]),
    )
    # A pair mounted 0.1 m ahead of the robot's reference point, axis along robot y.
    geometry = PairGeometry.from_mics(((0.1, 0.1), (0.1, -0.1)), 48000.0, 343.0)
    joined = join_poses(
        "r7", [observation(1.0), observation(2.5), observation(-0.1)], poses, geometry
    )
    assert joined.unposed == 2
    (measurement,) = joined.measurements
    yaw = math.pi / 4
    assert measurement.pair.center_m == pytest.approx(
        (2.0 + 0.1 * math.cos(yaw), 1.0 + 0.1 * math.sin(yaw))
    )
    assert measurement.pair.axis_rad == pytest.approx(yaw + math.pi / 2)
    assert measurement.pair.max_lag_samples == pytest.approx(geometry.max_lag_samples)
    assert measurement.robot == "r7"
    assert measurement.peak_lags_samples == (3.0,)
    assert measurement.detected
