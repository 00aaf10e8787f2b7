"""Session bundles out: the same contract the reader checks, written from memory or as heard."""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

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

MicPair = tuple[tuple[float, float], tuple[float, float]]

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
    mics_m: MicPair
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
    _refuse_a_bundle_in(directory)
    entries = [
        robot_entry(robot.id, robot.mics_m, [block.start_s for block in robot.recordings])
        for robot in robots
    ]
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
        with (directory / entry.poses).open("w", newline="") as stream:
            writer = _pose_writer(stream)
            for row in robot.poses:
                _write_pose(writer, row)
        for block, recording in zip(robot.recordings, entry.recordings, strict=True):
            soundfile.write(
                directory / recording.file,
                np.clip(block.samples.T, -1.0, 1.0),
                round(block.sample_rate_hz),
                subtype=WAV_SUBTYPE,
            )
    _write_index(directory, index)
    return index


def robot_entry(robot: str, mics_m: MicPair, recording_starts_s: Sequence[float]) -> RobotEntry:
    """A robot's entry in session.json: recordings ``<robot>_<nnn>.wav``, poses beside them."""
    return RobotEntry(
        id=robot,
        mics=mics_m,
        poses=f"{robot}_poses.csv",
        recordings=[
            RecordingEntry(file=f"{robot}_{i:03d}.wav", start_s=start_s)
            for i, start_s in enumerate(recording_starts_s)
        ],
    )


class BundleRecorder:
    """One robot's live listening written as a session bundle while it is heard.

    The audio goes to one recording, ``<robot>_000.wav`` (24-bit PCM), block by block, and
    the poses to ``<robot>_poses.csv`` row by row, from the first block on; `close` writes
    session.json, so the bundle is complete once it is closed (`earshot replay` reads it
    back).
    """

    def __init__(
        self,
        directory: Path,
        name: str,
        robot: str,
        mics_m: MicPair,
        sample_rate_hz: float,
        speed_of_sound_m_s: float = 343.0,
    ) -> None:
        """A recorder into `directory`, made at the first block; FileExistsError if a bundle."""
        _refuse_a_bundle_in(directory)
        self.directory = directory
        self._name = name
        self._speed_of_sound_m_s = speed_of_sound_m_s
        self._entry = robot_entry(robot, mics_m, [0.0])
        self._rate_hz = sample_rate_hz
        self._start_s: float | None = None
        self._audio: soundfile.SoundFile | None = None
        self._pose_file: TextIO | None = None
        self._poses: Any = None

    def add_block(self, block: Block) -> None:
        """Append a block's samples to the recording (the first block's start is its start)."""
        if self._audio is None:
            _refuse_a_bundle_in(self.directory)
            self.directory.mkdir(parents=True, exist_ok=True)
            # To the microsecond, as the pose table is written: a pose stamped at the first
            # sample then starts the recording's pose span, not half a microsecond into it.
            self._start_s = round(block.start_s, 6)
            self._audio = soundfile.SoundFile(
                self.directory / self._entry.recordings[0].file,
                "w",
                samplerate=round(self._rate_hz),
                channels=2,
                subtype=WAV_SUBTYPE,
            )
            self._pose_file = (self.directory / self._entry.poses).open("w", newline="")
            self._poses = _pose_writer(self._pose_file)
        self._audio.write(np.clip(block.samples.T, -1.0, 1.0))

    def add_poses(self, rows: Sequence[TimedPose]) -> None:
        """Append rows to the pose table (after the first block)."""
        if self._pose_file is None:
            raise RuntimeError("a bundle's poses come after its first block")
        for row in rows:
            _write_pose(self._poses, row)
        self._pose_file.flush()

    def close(self) -> SessionIndex | None:
        """Close the files and write session.json; None (and no bundle) if nothing was heard."""
        if self._audio is None or self._pose_file is None or self._start_s is None:
            return None
        self._audio.close()
        self._pose_file.close()
        recording = self._entry.recordings[0].model_copy(update={"start_s": self._start_s})
        index = SessionIndex(
            format=SESSION_FORMAT,
            name=self._name,
            speed_of_sound_m_s=self._speed_of_sound_m_s,
            robots=[self._entry.model_copy(update={"recordings": [recording]})],
        )
        _write_index(self.directory, index)
        return index


def _refuse_a_bundle_in(directory: Path) -> None:
    if (directory / "session.json").exists():
        raise FileExistsError(f"{directory} already holds a session bundle")


def _write_index(directory: Path, index: SessionIndex) -> None:
    document = index.model_dump(mode="json", exclude_none=True)
    (directory / "session.json").write_text(json.dumps(document, indent=2) + "\n")


def _pose_writer(stream: TextIO) -> Any:
    """A CSV writer on `stream`, its header written."""
    writer = csv.writer(stream)
    writer.writerow(POSE_CSV_HEADER)
    return writer


def _write_pose(writer: Any, row: TimedPose) -> None:
    pose = row.pose
    writer.writerow([f"{row.t_s:.6f}", f"{pose.x_m:.6f}", f"{pose.y_m:.6f}", f"{pose.yaw_rad:.6f}"])
