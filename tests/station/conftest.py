"""Fixtures of the station tests; the harness they share is `station_harness`."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from station_harness import RecordedRobot

from earshot.audio.bundle import open_bundle
from earshot.bearings import WINDOWS_PER_READ, recording_estimator
from earshot.dsp.estimator import Observation
from earshot.params import Parameters


@pytest.fixture(scope="session")
def example_robot(example_bundle: Path) -> RecordedRobot:
    """The example bundle's robot, its observations made by Earshot's own delay estimation."""
    bundle = open_bundle(example_bundle)
    params = Parameters()
    (robot,) = bundle.robots
    observations: list[Observation] = []
    rates = set()
    for recording in robot.recordings:
        estimator = recording_estimator(robot, recording, bundle.speed_of_sound_m_s, params)
        rates.add(recording.sample_rate_hz)
        for block in recording.blocks(estimator.layout.window_frames * WINDOWS_PER_READ):
            observations += estimator.observe(block)
    poses = [
        {"t_s": t, "x_m": x, "y_m": y, "yaw_rad": yaw}
        for t, x, y, yaw in zip(
            robot.poses.t_s, robot.poses.x_m, robot.poses.y_m, robot.poses.yaw_rad, strict=True
        )
    ]
    (rate,) = rates
    return RecordedRobot(
        robot.id, robot.mics_m, rate, bundle.speed_of_sound_m_s, poses, observations
    )
