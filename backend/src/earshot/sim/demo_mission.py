"""The built-in demo mission: one voice in a free field, one robot stopping to listen."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from earshot.audio.block import Block
from earshot.audio.bundle_writer import RobotTrack, TimedPose
from earshot.poses import Pose
from earshot.sim.freefield import PointSource, mic_positions_world, render_free_field
from earshot.sim.signals import voice

SAMPLE_RATE_HZ = 48000.0
SPEED_OF_SOUND_M_S = 343.0
PAIR_20CM_M = ((0.0, 0.10), (0.0, -0.10))
LISTEN_S = 2.0
DRIVE_S = 5.0

VICTIM_M = (4.6, 2.7)
"""Where the demo's victim calls from, in the map frame."""

STOPS = (
    Pose(1.0, 1.0, 0.35),
    Pose(1.2, 4.6, -0.2),
    Pose(4.0, 5.6, -1.2),
    Pose(7.5, 4.4, -2.9),
    Pose(6.8, 0.8, 2.1),
    Pose(3.6, 0.2, 1.9),
)
"""Where the robot stops to listen: poses in the map frame (m, m, rad)."""


@dataclass(frozen=True)
class DemoMission:
    """A simulated mission and its truth."""

    robot: RobotTrack
    victim_m: tuple[float, float]


def demo_mission(seed: int = 7, snr_db: float = 20.0) -> DemoMission:
    """Simulate the demo: a voice heard from every stop at `snr_db`, with white sensor noise."""
    rng = np.random.default_rng(seed)
    frames = round(LISTEN_S * SAMPLE_RATE_HZ)
    poses: list[TimedPose] = []
    recordings: list[Block] = []
    for i, stop in enumerate(STOPS):
        start_s = i * (LISTEN_S + DRIVE_S)
        source = PointSource(VICTIM_M, voice(SAMPLE_RATE_HZ, LISTEN_S, rng), level_dbfs=-6.0)
        samples = render_free_field(
            [source],
            mic_positions_world(stop, PAIR_20CM_M),
            SAMPLE_RATE_HZ,
            LISTEN_S,
            SPEED_OF_SOUND_M_S,
            snr_db=snr_db,
            rng=rng,
        )
        recordings.append(Block(samples[:, :frames], SAMPLE_RATE_HZ, start_s))
        poses += [TimedPose(start_s, stop), TimedPose(start_s + LISTEN_S, stop)]
    return DemoMission(RobotTrack("r1", PAIR_20CM_M, poses, recordings), VICTIM_M)
