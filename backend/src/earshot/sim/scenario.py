"""Scenario files: an arena, its sound sources and the robots that listen, as YAML or JSON.

A scenario is everything `earshot simulate` needs to make a session bundle and its
truth: the room (its size, interior walls, reverberation and whether to draw a LADAR
map), the sources (where, what kind of sound, how loud), the sensor noise, and each
robot's microphone pair, its own noise and its route of stops and listening drives.
`load_scenario` reads and checks a file; `Scenario` is its model and the source of
`shared-schema/scenario.schema.json`.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Annotated, Any, Literal, Self

import numpy as np
import numpy.typing as npt
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from earshot.sim.recorded import RecordingError, check_recording

SourceKind = Literal["voice", "knocking", "whistle", "beeper", "broadband"]
"""The source signals of `sim.signals.SIGNAL_KINDS`."""

Point = tuple[float, float]
Extent = Annotated[float, Field(gt=0, le=100)]

LISTENING_HEIGHT_M = 0.4
"""Height above the floor of a source and of a robot's pair unless a scenario says: a
lying victim's mouth, a small robot's microphones."""

SOURCE_WALL_CLEARANCE_M = 0.1
"""A source stands at least this far inside the room's outer walls."""

ROBOT_WALL_CLEARANCE_M = 0.25
"""A robot's reference point stays at least this far inside the outer walls."""

ROBOT_SOURCE_CLEARANCE_M = 0.3
"""A robot never comes closer than this to a source: it cannot drive over a victim."""

_MODEL = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _exactly_one_of(first: str, second: str) -> dict[str, Any]:
    """JSON Schema for an object that has exactly one of two keys, and it not null."""
    return {
        "oneOf": [
            {"required": [key], "properties": {key: {"not": {"type": "null"}}}}
            for key in (first, second)
        ]
    }


class ScenarioError(ValueError):
    """A scenario file that cannot be used: the file, the JSON path of the problem, what is wrong.

    `path` is like ``robots[0].route[2].stop.x_m``, or None for a problem with the whole
    file (it is not YAML, say). `str()` is the one line "<file>: <path>: <problem>".
    """

    def __init__(self, file: Path, path: str | None, problem: str) -> None:
        self.file = file
        self.path = path
        self.problem = " ".join(problem.splitlines())
        where = f"{path}: " if path else ""
        super().__init__(f"{file}: {where}{self.problem}")


class Wall(BaseModel):
    """An interior wall: a straight segment in the map frame."""

    model_config = _MODEL

    from_m: Point = Field(description="One end [x, y], metres.")
    to_m: Point = Field(description="The other end [x, y], metres.")


class Room(BaseModel):
    """The arena: a rectangle from (0, 0) to `size_m` in the map frame, with a flat ceiling.

    Interior walls go into the LADAR map only: sound passes them as it would low arena
    partitions. With `rt60_s` above 0 the outer walls, floor and ceiling reverberate
    (pyroomacoustics' image-source shoebox); at 0 the room is a free field.
    """

    model_config = _MODEL

    size_m: tuple[Extent, Extent] = Field(description="Size along x and y, metres.")
    height_m: float = Field(2.5, gt=0.5, le=20, description="Ceiling height, metres.")
    rt60_s: float = Field(
        0.0,
        ge=0.0,
        le=2.0,
        description="Reverberation time (60 dB decay), s; 0 for a free field without echoes.",
    )
    walls: list[Wall] = Field(default_factory=list, description="Interior walls (map only).")
    ladar_map: bool = Field(
        False, description="Write the room as a ROS map_server map (map.yaml) into the bundle."
    )


class Source(BaseModel):
    """A sound source at a fixed place, sounding through the whole mission."""

    model_config = _MODEL

    id: str = Field(min_length=1, description="Source id, unique within the scenario.")
    kind: SourceKind = Field(description="What it sounds like: a signal of sim.signals.")
    x_m: float = Field(description="Position x in the map frame, metres.")
    y_m: float = Field(description="Position y in the map frame, metres.")
    height_m: float = Field(
        LISTENING_HEIGHT_M,
        gt=0.0,
        le=20.0,
        description="Height above the floor the sound comes from (a lying victim's mouth), m.",
    )
    level_dbfs: float = Field(
        ge=-120.0,
        le=0.0,
        description="RMS level while sounding, 1 m from the source, dBFS (a full-scale sine is 0).",
    )
    recording: str | None = Field(
        None,
        min_length=1,
        description=(
            "A sound file (WAV, FLAC, ...; a path relative to the scenario file's) the source"
            " plays in a loop instead of the synthetic signal of its kind; the kind still"
            " says what it is (sim.recorded)."
        ),
    )


class Noise(BaseModel):
    """White sensor noise, independent per microphone: set by an SNR or by a floor level."""

    model_config = ConfigDict(**_MODEL, json_schema_extra=_exactly_one_of("snr_db", "floor_dbfs"))

    snr_db: float | None = Field(
        None,
        ge=-40.0,
        le=80.0,
        description=(
            "Power of the sources at microphone 0 (not the robot's own noise) over the noise "
            "power of one microphone, both full band, per recording "
            "(sim.freefield.add_white_noise), dB."
        ),
    )
    floor_dbfs: float | None = Field(
        None, ge=-160.0, le=0.0, description="RMS level of the noise, dBFS."
    )

    @model_validator(mode="after")
    def _one_way(self) -> Self:
        if (self.snr_db is None) == (self.floor_dbfs is None):
            raise PydanticCustomError("noise_one_way", "give exactly one of snr_db and floor_dbfs")
        return self


class EgoNoise(BaseModel):
    """The robot's own noise, from one place on its body: a fan always, motors while driving.

    Both mics hear it from the same place in the robot frame, so it is coherent between
    them and always comes from the same direction, whatever the robot's pose.
    """

    model_config = _MODEL

    x_m: float = Field(-0.2, ge=-2.0, le=2.0, description="Position x in the robot frame, m.")
    y_m: float = Field(0.0, ge=-2.0, le=2.0, description="Position y in the robot frame, m.")
    fan_level_dbfs: float = Field(
        ge=-120.0, le=0.0, description="RMS level of the fan's hum 1 m away, dBFS."
    )
    fan_blade_pass_hz: float = Field(
        240.0, ge=50.0, le=2000.0, description="The fan's blade-pass frequency, Hz."
    )
    motor_level_dbfs: float = Field(
        ge=-120.0, le=0.0, description="RMS level of the motors 1 m away while driving, dBFS."
    )


class Stop(BaseModel):
    """The robot stands still at a pose and listens."""

    model_config = _MODEL

    x_m: float = Field(description="Position x in the map frame, metres.")
    y_m: float = Field(description="Position y in the map frame, metres.")
    yaw_rad: float = Field(description="Heading, counter-clockwise from +x, radians.")
    listen_s: float = Field(2.0, gt=0.0, le=120.0, description="How long it listens, s.")


class Drive(BaseModel):
    """The robot drives through waypoints while it listens, turning on the spot at each."""

    model_config = _MODEL

    waypoints_m: list[Point] = Field(
        min_length=2, description="Points [x, y] in the map frame, metres, driven in order."
    )
    speed_m_s: float = Field(0.3, gt=0.0, le=2.0, description="Driving speed, m/s.")


class Leg(BaseModel):
    """One part of a route: a `stop` or a `drive`, recorded as one WAV."""

    model_config = ConfigDict(**_MODEL, json_schema_extra=_exactly_one_of("stop", "drive"))

    stop: Stop | None = None
    drive: Drive | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> Self:
        if (self.stop is None) == (self.drive is None):
            raise PydanticCustomError("leg_one_kind", "a leg is exactly one of stop and drive")
        return self

    def positions_m(self) -> list[tuple[float, float]]:
        """The points of the map frame this leg stands at or drives through."""
        if self.stop is not None:
            return [(self.stop.x_m, self.stop.y_m)]
        assert self.drive is not None
        return list(self.drive.waypoints_m)


class Robot(BaseModel):
    """A robot with a two-microphone pair at (0, ±spacing/2) in its frame, and its route.

    Between legs it drives, not listening, at `drive_speed_m_s` and turns at
    `turn_rate_rad_s`.
    """

    model_config = _MODEL

    id: str = Field(min_length=1, description="Robot id, unique within the scenario.")
    mic_spacing_m: float = Field(
        gt=0.02, le=0.5, description="Distance between the two microphones, m."
    )
    mic_height_m: float = Field(
        LISTENING_HEIGHT_M, gt=0.0, le=5.0, description="Height of the pair above the floor, m."
    )
    start_s: float = Field(0.0, description="Robot-clock time the route starts, s.")
    drive_speed_m_s: float = Field(0.3, gt=0.0, le=2.0, description="Speed between legs, m/s.")
    turn_rate_rad_s: float = Field(
        0.8, gt=0.0, le=10.0, description="Turning rate on the spot, rad/s."
    )
    ego_noise: EgoNoise | None = Field(None, description="The robot's own noise; none if absent.")
    route: list[Leg] = Field(min_length=1, description="Stops and listening drives, in order.")

    @property
    def mics_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Microphone 0 (left) and 1 (right) in the robot frame, metres."""
        half_m = self.mic_spacing_m / 2
        return (0.0, half_m), (0.0, -half_m)


class Scenario(BaseModel):
    """A simulated mission: an arena, its sources, the noise and the robots that listen.

    Beyond what JSON Schema says, `load_scenario` checks that ids are unique, that
    sources, robots and walls are inside the room, and that no robot comes within
    0.3 m of a source.
    """

    model_config = _MODEL

    name: str = Field(min_length=1, description="Scenario name, also the session's name.")
    tier: str = Field(
        "custom", min_length=1, description="The group of the suite it belongs to, for benches."
    )
    description: str = Field("", description="What the scenario is like, in words.")
    seed: int = Field(0, ge=0, description="Seed of every random draw: same seed, same bundle.")
    sample_rate_hz: int = Field(48000, ge=8000, le=192000, description="Sample rate, Hz.")
    speed_of_sound_m_s: float = Field(343.0, ge=300.0, le=400.0, description="Speed of sound.")
    room: Room
    noise: Noise
    sources: list[Source] = Field(description="The sound sources (may be none).")
    robots: list[Robot] = Field(min_length=1, description="The robots, at least one.")

    @model_validator(mode="after")
    def _fits_the_room(self) -> Self:
        """Check what JSON Schema cannot: ids, and everything inside the room and apart."""
        problem = _first_geometry_problem(self)
        if problem is not None:
            path, message = problem
            raise PydanticCustomError(
                "scenario_geometry", "{message}", {"path": path, "message": message}
            )
        return self


def load_scenario(path: Path) -> Scenario:
    """Read and check a scenario file: JSON if it ends in .json, YAML otherwise.

    Raises `ScenarioError` naming the file and the JSON path of the first problem: a
    file that cannot be read or parsed, a value of the wrong type or out of range, an
    unknown key, a source or pose outside the room, repeated ids.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(path, None, f"cannot be read ({error})") from error
    document = _parse(path, text)
    if not isinstance(document, dict):
        raise ScenarioError(path, None, "must be a mapping of keys (name, room, sources, ...)")
    try:
        scenario = Scenario.model_validate_json(json.dumps(document, default=str), strict=True)
    except ValidationError as error:
        first = error.errors(include_url=False)[0]
        context = first.get("ctx") or {}
        where = _json_path(first["loc"]) or context.get("path")
        found = first.get("input")
        scalar = isinstance(found, str | int | float | bool) or found is None
        shown = scalar and first["type"] not in {"missing", "scenario_geometry"}
        detail = f" (found {json.dumps(found)})" if shown else ""
        raise ScenarioError(path, where, f"{first['msg']}{detail}") from error
    return _with_recordings_found(path, scenario)


def _with_recordings_found(path: Path, scenario: Scenario) -> Scenario:
    """The scenario with its sources' recordings as paths from here, each checked readable."""
    sources = []
    for number, source in enumerate(scenario.sources):
        if source.recording is not None:
            recording = path.parent / source.recording
            try:
                check_recording(recording, scenario.sample_rate_hz)
            except RecordingError as error:
                problem = str(error).removeprefix(f"{recording}: ")
                raise ScenarioError(path, f"sources[{number}].recording", problem) from error
            source = source.model_copy(update={"recording": str(recording)})
        sources.append(source)
    return scenario.model_copy(update={"sources": sources})


def distance_to_segment_m(
    x_m: npt.ArrayLike, y_m: npt.ArrayLike, start_m: Point, end_m: Point
) -> npt.NDArray[np.float64]:
    """Distance in metres from each point (x, y) to the segment from `start_m` to `end_m`."""
    along_x, along_y = end_m[0] - start_m[0], end_m[1] - start_m[1]
    length2 = along_x**2 + along_y**2
    offset_x = np.asarray(x_m, dtype=np.float64) - start_m[0]
    offset_y = np.asarray(y_m, dtype=np.float64) - start_m[1]
    along = (offset_x * along_x + offset_y * along_y) / length2 if length2 > 0 else 0.0
    fraction = np.clip(along, 0.0, 1.0)
    distance: npt.NDArray[np.float64] = np.hypot(
        offset_x - fraction * along_x, offset_y - fraction * along_y
    )
    return distance


def _parse(path: Path, text: str) -> Any:
    """Parse the text as JSON (for .json) or YAML; raise `ScenarioError` with the line."""
    if path.suffix.lower() == ".json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as error:
            raise ScenarioError(
                path,
                None,
                f"invalid JSON at line {error.lineno}, column {error.colno}: {error.msg}",
            ) from error
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        reason = getattr(error, "problem", None) or str(error)
        raise ScenarioError(path, None, f"invalid YAML{where}: {reason}") from error


def _json_path(loc: tuple[int | str, ...]) -> str:
    """Write a validation error's location as a JSON path: ``robots[0].route[1].stop``."""
    return "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in loc).lstrip(".")


def _first_geometry_problem(scenario: Scenario) -> tuple[str, str] | None:
    """Return (JSON path, problem) of the first misplaced thing in a scenario, or None."""
    room = scenario.room
    problems: list[tuple[str, str]] = []
    for number, wall in enumerate(room.walls):
        for end in ("from_m", "to_m"):
            x_m, y_m = getattr(wall, end)
            if not _inside(room, x_m, y_m, 0.0):
                problems.append(
                    (f"room.walls[{number}].{end}", f"({x_m:g}, {y_m:g}) is outside {_named(room)}")
                )
        if wall.from_m == wall.to_m:
            problems.append((f"room.walls[{number}]", "both ends are at the same point"))
    problems += _repeated_ids("sources", [source.id for source in scenario.sources])
    problems += _repeated_ids("robots", [robot.id for robot in scenario.robots])
    for number, source in enumerate(scenario.sources):
        if not _inside(room, source.x_m, source.y_m, SOURCE_WALL_CLEARANCE_M):
            problems.append(
                (
                    f"sources[{number}]",
                    f"source {source.id!r} at ({source.x_m:g}, {source.y_m:g}) is not inside "
                    f"{_named(room)} (at least {SOURCE_WALL_CLEARANCE_M:g} m from its walls)",
                )
            )
    for number, source in enumerate(scenario.sources):
        problems += _under_the_ceiling(
            f"sources[{number}].height_m", f"source {source.id!r}", source.height_m, room
        )
    for number, robot in enumerate(scenario.robots):
        problems += _under_the_ceiling(
            f"robots[{number}].mic_height_m", f"robot {robot.id!r}'s pair", robot.mic_height_m, room
        )
    if scenario.noise.snr_db is not None and not scenario.sources:
        problems.append(("noise.snr_db", "an SNR needs a source to measure it against"))
    for number, robot in enumerate(scenario.robots):
        problems += _route_problems(scenario, robot, f"robots[{number}]")
    return problems[0] if problems else None


def _under_the_ceiling(path: str, what: str, height_m: float, room: Room) -> list[tuple[str, str]]:
    """The problem of something at `height_m` at or above the room's ceiling, if it is."""
    if height_m < room.height_m:
        return []
    return [(path, f"{what} at {height_m:g} m is not below the {room.height_m:g} m ceiling")]


def _inside(room: Room, x_m: float, y_m: float, clearance_m: float) -> bool:
    """Whether (x, y) lies inside the room, at least `clearance_m` from its outer walls."""
    size_x_m, size_y_m = room.size_m
    return (
        clearance_m <= x_m <= size_x_m - clearance_m
        and clearance_m <= y_m <= size_y_m - clearance_m
    )


def _named(room: Room) -> str:
    size_x_m, size_y_m = room.size_m
    return f"the {size_x_m:g} x {size_y_m:g} m room"


def _repeated_ids(key: str, ids: list[str]) -> list[tuple[str, str]]:
    """One problem for each id used before in the same list."""
    return [
        (f"{key}[{number}].id", f"id {identifier!r} is used twice")
        for number, identifier in enumerate(ids)
        if identifier in ids[:number]
    ]


def _route_problems(scenario: Scenario, robot: Robot, where: str) -> list[tuple[str, str]]:
    """Problems of one robot's route: points outside the room, too near a source, repeated."""
    problems: list[tuple[str, str]] = []
    sources_x_m = np.array([source.x_m for source in scenario.sources])
    sources_y_m = np.array([source.y_m for source in scenario.sources])
    for number, leg in enumerate(robot.route):
        key = f"{where}.route[{number}].{'stop' if leg.stop is not None else 'drive'}"
        points = leg.positions_m()
        for index, (x_m, y_m) in enumerate(points):
            point_key = key if leg.stop is not None else f"{key}.waypoints_m[{index}]"
            if index > 0 and points[index - 1] == (x_m, y_m):
                problems.append((point_key, "repeats the waypoint before it"))
            if not _inside(scenario.room, x_m, y_m, ROBOT_WALL_CLEARANCE_M):
                problems.append(
                    (
                        point_key,
                        f"robot {robot.id!r} at ({x_m:g}, {y_m:g}) is not inside "
                        f"{_named(scenario.room)} (at least {ROBOT_WALL_CLEARANCE_M:g} m from "
                        "its walls)",
                    )
                )
        if sources_x_m.size == 0:
            continue
        segments = list(itertools.pairwise(points)) or [(points[0], points[0])]
        nearest_m = np.min(
            [distance_to_segment_m(sources_x_m, sources_y_m, *segment) for segment in segments],
            axis=0,
        )
        closest = int(np.argmin(nearest_m))
        if nearest_m[closest] < ROBOT_SOURCE_CLEARANCE_M:
            problems.append(
                (
                    key,
                    f"robot {robot.id!r} comes {float(nearest_m[closest]):.2f} m from source "
                    f"{scenario.sources[closest].id!r}; it must keep "
                    f"{ROBOT_SOURCE_CLEARANCE_M:g} m away",
                )
            )
    return problems
