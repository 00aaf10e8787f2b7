"""Session bundles out: the same contract the reader checks, written from memory."""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import soundfile

from earshot.audio.block import Block
from earshot.audio.session_model import (
    SESSION_FORMAT,
    RecordingEntry,
    RobotEntry,
    SessionIndex,
)
from earshot.maps import OccupancyMap, write_ros_map
from earshot.poses import POSE_CSV_HEADER, Pose

MAP_FILE = "map.yaml"
"""The LADAR map's YAML file in a written bundle; its image is map.pgm beside it."""

WAV_SUBTYPE = "PCM_24"
"""24-bit PCM: 144 dB of range, so simulated SNRs are not limited by quantisation."""


@dataclass(frozen=True)
class TimedPose:
    """One row of a pose table: a pose at a robot-clock time."""

    t_s: float
    pose: Pose


@dataclass(frozen=True)
class RobotTrack:
    """What one robot contributes to a bundle: its pair, its poses and its recordings."""

    id: str
    mics_m: tuple[tuple[float, float], tuple[float, float]]
    poses: Sequence[TimedPose]
    recordings: Sequence[Block]


def write_bundle(
    directory: Path,
    name: str,
    robots: Sequence[RobotTrack],
    speed_of_sound_m_s: float = 343.0,
    ladar_map: OccupancyMap | None = None,
) -> SessionIndex:
    """Write a bundle into `directory` (created; it must not already hold a session.json).

    Recordings are named ``<robot>_<nnn>.wav`` and pose tables ``<robot>_poses.csv``; a
    LADAR map, if given, is written as ``map.yaml`` and ``map.pgm`` and named by the
    index's ``map``. Returns the index written as session.json.
    """
    if (directory / "session.json").exists():
        raise FileExistsError(f"{directory} already holds a session bundle")
    entries = []
    for robot in robots:
        recordings = [
            RecordingEntry(file=f"{robot.id}_{i:03d}.wav", start_s=block.start_s)
            for i, block in enumerate(robot.recordings)
        ]
        entries.append(
            RobotEntry(
                id=robot.id,
                mics=robot.mics_m,
                poses=f"{robot.id}_poses.csv",
                recordings=recordings,
            )
        )
    index = SessionIndex(
        format=SESSION_FORMAT,
        name=name,
        speed_of_sound_m_s=speed_of_sound_m_s,
        map=None if ladar_map is None else MAP_FILE,
        robots=entries,
    )
    directory.mkdir(parents=True, exist_ok=True)
    if ladar_map is not None:
        write_ros_map(ladar_map, directory / MAP_FILE)
    for robot, entry in zip(robots, entries, strict=True):
        _write_pose_csv(directory / entry.poses, robot.poses)
        for block, recording in zip(robot.recordings, entry.recordings, strict=True):
            soundfile.write(
                directory / recording.file,
                np.clip(block.samples.T, -1.0, 1.0),
                round(block.sample_rate_hz),
                subtype=WAV_SUBTYPE,
            )
    document = index.model_dump(mode="json", exclude_none=True)
    (directory / "session.json").write_text(json.dumps(document, indent=2) + "\n")
    return index


def _write_pose_csv(path: Path, rows: Sequence[TimedPose]) -> None:
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(POSE_CSV_HEADER)
        for row in rows:
            pose = row.pose
            writer.writerow(
                [f"{row.t_s:.6f}", f"{pose.x_m:.6f}", f"{pose.y_m:.6f}", f"{pose.yaw_rad:.6f}"]
            )
