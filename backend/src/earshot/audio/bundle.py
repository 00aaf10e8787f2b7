"""Session bundles in: a directory checked whole before anything of it is processed."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

import yaml
from pydantic import ValidationError

from earshot.audio.block import Block
from earshot.audio.session_model import (
    SESSION_FORMAT,
    RecordingEntry,
    RobotEntry,
    SessionIndex,
    parse_session_index,
)
from earshot.audio.wav import WavError, wav_blocks, wav_info
from earshot.maps import MapError, OccupancyMap, read_ros_map
from earshot.poses import PoseTable, PoseTableError, read_pose_csv

SESSION_FILE = "session.json"

# A sample counts as inside the pose span when it is within this many frames of it,
# so that float rounding of times that are exact on paper does not drop a sample.
_FRAME_TOLERANCE = 1e-6

_JSON_KINDS: dict[type, str] = {
    list: "an array",
    str: "a string",
    int: "a number",
    float: "a number",
    bool: "true or false",
    type(None): "null",
}


class BundleError(Exception):
    """A bundle that cannot be read: `file` (relative to the bundle) and what is wrong.

    `str()` is the one line "<file>: <problem>".
    """

    def __init__(self, file: str, problem: str) -> None:
        self.file = file
        self.problem = " ".join(problem.splitlines())
        super().__init__(f"{self.file}: {self.problem}")


@dataclass(frozen=True)
class Recording:
    """One recording and the part of it that lies inside its robot's pose table span.

    `name` is the file as session.json names it, `file` the path to read. Frames
    `usable_first_frame` to `usable_last_frame` (exclusive) have a pose; the
    `skipped_s` seconds of audio outside them are not used.
    """

    name: str
    file: Path
    start_s: float
    sample_rate_hz: int
    frames: int
    channels: int
    usable_first_frame: int
    usable_last_frame: int

    @property
    def skipped_s(self) -> float:
        """Seconds of audio outside the pose table's span."""
        usable_frames = self.usable_last_frame - self.usable_first_frame
        return (self.frames - usable_frames) / self.sample_rate_hz

    def blocks(self, frames_per_block: int) -> Iterator[Block]:
        """Yield the usable part as Blocks of `frames_per_block` frames (the last may be short)."""
        return wav_blocks(
            self.file,
            self.start_s,
            frames_per_block,
            self.usable_first_frame,
            self.usable_last_frame,
        )


@dataclass(frozen=True)
class RobotRecordings:
    """One robot of a bundle: microphone positions (robot frame, m), poses and recordings."""

    id: str
    mics_m: tuple[tuple[float, float], tuple[float, float]]
    poses: PoseTable
    recordings: tuple[Recording, ...]


@dataclass(frozen=True)
class Bundle:
    """A session bundle whose every file has been checked."""

    directory: Path
    name: str
    speed_of_sound_m_s: float
    map_path: Path | None
    robots: tuple[RobotRecordings, ...]
    ladar_map: OccupancyMap | None = None

    @property
    def skipped_s(self) -> float:
        """Seconds of audio, over all recordings, that fall outside their pose tables."""
        return sum(recording.skipped_s for robot in self.robots for recording in robot.recordings)

    def skipped_audio_lines(self) -> list[str]:
        """One human line per recording with audio outside its robot's pose table."""
        return [
            f"{recording.name}: {recording.skipped_s:.2f} s outside {robot.id}'s pose table skipped"
            for robot in self.robots
            for recording in robot.recordings
            if recording.skipped_s > 0
        ]


def open_bundle(directory: Path) -> Bundle:
    """Read and check the whole bundle in `directory`; raise `BundleError` if any of it is bad.

    Checks session.json against its model, that every path it names stays inside the
    bundle and exists, every pose table, and every WAV header and channel count. Audio
    samples are not read here; `Recording.blocks` reads them.
    """
    if not directory.is_dir():
        problem = "is not a directory" if directory.exists() else "no such directory"
        raise BundleError(str(directory), problem)
    root = directory.resolve()
    index = _read_index(root)
    robots = tuple(
        _read_robot(root, robot, f"robots[{number}]") for number, robot in enumerate(index.robots)
    )
    map_path = None if index.map is None else _bundle_file(root, index.map, "map")
    ladar_map = None if map_path is None else _read_map(root, map_path)
    return Bundle(root, index.name, index.speed_of_sound_m_s, map_path, robots, ladar_map)


def _read_map(root: Path, map_path: Path) -> OccupancyMap:
    """Read the bundle's LADAR map; its image too must stay inside the bundle."""
    try:
        header = yaml.safe_load(map_path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise BundleError(str(map_path.relative_to(root)), f"is not YAML: {error}") from error
    image = header.get("image") if isinstance(header, dict) else None
    if isinstance(image, str) and not (map_path.parent / image).resolve().is_relative_to(root):
        raise BundleError(
            str(map_path.relative_to(root)),
            f"image {image!r} leads outside the bundle directory",
        )
    try:
        ladar_map = read_ros_map(map_path)
    except MapError as error:
        raise BundleError(str(map_path.relative_to(root)), error.problem) from error
    return ladar_map


def _read_index(root: Path) -> SessionIndex:
    """Parse session.json and validate it against `SessionIndex`."""
    path = root / SESSION_FILE
    if not path.is_file():
        raise BundleError(SESSION_FILE, "missing; every bundle needs one at its top level")
    try:
        text = path.read_text(encoding="utf-8")
        document = json.loads(text)
    except UnicodeDecodeError as error:
        raise BundleError(SESSION_FILE, f"is not UTF-8 text ({error.reason})") from error
    except json.JSONDecodeError as error:
        raise BundleError(
            SESSION_FILE, f"invalid JSON at line {error.lineno}, column {error.colno}: {error.msg}"
        ) from error
    if not isinstance(document, dict):
        found_kind = _JSON_KINDS.get(type(document), "something else")
        raise BundleError(SESSION_FILE, f"must be a JSON object, found {found_kind}")
    found = document.get("format")
    if found != SESSION_FORMAT:
        what = "no format" if found is None else f"format {json.dumps(found)}"
        raise BundleError(
            SESSION_FILE, f"has {what}; this reader supports only format {SESSION_FORMAT!r}"
        )
    try:
        return parse_session_index(text)
    except ValidationError as error:
        raise BundleError(SESSION_FILE, _describe_validation_error(error)) from error


def _describe_validation_error(error: ValidationError) -> str:
    """Describe the first problem of a validation error in one line, with its JSON path."""
    problems = error.errors(include_url=False)
    first = problems[0]
    path = "".join(
        f"[{part}]" if isinstance(part, int) else f".{part}" for part in first["loc"]
    ).lstrip(".")
    found = first.get("input")
    scalar = isinstance(found, str | int | float | bool) or found is None
    detail = f" (found {json.dumps(found)})" if scalar and first["type"] != "missing" else ""
    others = len(problems) - 1
    more = f" (and {others} more problem{'s' if others > 1 else ''})" if others else ""
    return f"{path or 'top level'}: {first['msg']}{detail}{more}"


def _read_robot(root: Path, robot: RobotEntry, where: str) -> RobotRecordings:
    """Check one robot's pose table and recordings."""
    poses_path = _bundle_file(root, robot.poses, f"{where}.poses")
    try:
        poses = read_pose_csv(poses_path)
    except PoseTableError as error:
        raise BundleError(robot.poses, error.problem) from error
    recordings = tuple(
        _read_recording(root, robot, entry, poses, f"{where}.recordings[{number}]")
        for number, entry in enumerate(robot.recordings)
    )
    return RobotRecordings(robot.id, robot.mics, poses, recordings)


def _read_recording(
    root: Path, robot: RobotEntry, entry: RecordingEntry, poses: PoseTable, where: str
) -> Recording:
    """Check one recording's header and find the part of it inside the pose span."""
    path = _bundle_file(root, entry.file, f"{where}.file")
    try:
        info = wav_info(path)
    except WavError as error:
        raise BundleError(entry.file, error.problem) from error
    if info.channels != len(robot.mics):
        raise BundleError(
            entry.file,
            f"has {info.channels} channel(s) but robot {robot.id} has {len(robot.mics)} "
            "microphones; channel i must be microphone i",
        )
    first_s, last_s = poses.span_s
    rate_hz = info.sample_rate_hz
    first_frame = math.ceil((first_s - entry.start_s) * rate_hz - _FRAME_TOLERANCE)
    last_frame = math.floor((last_s - entry.start_s) * rate_hz + _FRAME_TOLERANCE) + 1
    usable_first = min(max(first_frame, 0), info.frames)
    usable_last = min(max(last_frame, usable_first), info.frames)
    return Recording(
        entry.file,
        path,
        entry.start_s,
        rate_hz,
        info.frames,
        info.channels,
        usable_first,
        usable_last,
    )


def _bundle_file(root: Path, relative: str, key: str) -> Path:
    """Resolve a path named by session.json `key`; it must stay in the bundle and exist."""
    if PurePosixPath(relative).is_absolute() or PureWindowsPath(relative).is_absolute():
        raise BundleError(
            SESSION_FILE, f"{key} {relative!r} is absolute; paths must be relative to the bundle"
        )
    path = (root / relative).resolve()
    if not path.is_relative_to(root):
        raise BundleError(SESSION_FILE, f"{key} {relative!r} leads outside the bundle directory")
    if path.is_dir():
        raise BundleError(relative, f"named by session.json {key} is a directory, not a file")
    if not path.is_file():
        raise BundleError(relative, f"named by session.json {key} but missing from the bundle")
    return path
