"""The models of a bundle's session.json: the source of truth for its JSON Schema."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator
from pydantic_core import PydanticCustomError

SESSION_FORMAT = "earshot-session/1"

_ENTRY_CONFIG = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)

MicPosition = tuple[float, float]


class RecordingEntry(BaseModel):
    """One WAV recording of a robot; channel i is microphone i."""

    model_config = _ENTRY_CONFIG

    file: str = Field(min_length=1, description="WAV file, relative to the bundle directory.")
    start_s: float = Field(description="Robot-clock time of the recording's first sample, s.")


class RobotEntry(BaseModel):
    """One robot: its microphone pair, its pose table and its recordings."""

    model_config = _ENTRY_CONFIG

    id: str = Field(min_length=1, description="Robot id, unique within the session.")
    mics: tuple[MicPosition, MicPosition] = Field(
        description=(
            "Microphone positions [x, y] in the robot frame (x forward, y left), metres; "
            "two distinct positions in format 1. Microphone i is channel i of every recording."
        ),
        json_schema_extra={"uniqueItems": True},
    )
    poses: str = Field(
        min_length=1,
        description="Pose table CSV (t_s,x_m,y_m,yaw_rad), relative to the bundle directory.",
    )
    recordings: list[RecordingEntry] = Field(description="The robot's recordings.")

    @field_validator("mics")
    @classmethod
    def _mics_apart(cls, mics: tuple[MicPosition, MicPosition]) -> tuple[MicPosition, MicPosition]:
        if mics[0] == mics[1]:
            raise PydanticCustomError(
                "mics_coincide", "both microphones are at {position}", {"position": list(mics[0])}
            )
        return mics


class SessionIndex(BaseModel):
    """The index of a session bundle (session.json), format earshot-session/1.

    Robot ids must be unique within the session: JSON Schema cannot say so, the reader
    checks it.
    """

    model_config = _ENTRY_CONFIG

    format: Literal["earshot-session/1"] = Field(description="Bundle format and version.")
    name: str = Field(description="Session name.")
    speed_of_sound_m_s: float = Field(
        default=343.0, gt=0, description="Speed of sound during the session, m/s."
    )
    map: str | None = Field(
        default=None,
        description="Optional LADAR map (ROS map_server YAML), relative to the bundle directory.",
    )
    robots: list[RobotEntry] = Field(min_length=1, description="The robots, at least one.")

    @field_validator("robots")
    @classmethod
    def _robot_ids_unique(cls, robots: list[RobotEntry]) -> list[RobotEntry]:
        seen: set[str] = set()
        for robot in robots:
            if robot.id in seen:
                raise PydanticCustomError(
                    "robot_id_repeated", "robot id '{id}' is used twice", {"id": robot.id}
                )
            seen.add(robot.id)
        return robots


def parse_session_index(text: str) -> SessionIndex:
    """Validate session.json text as a `SessionIndex`, as strictly as its JSON Schema.

    Strict mode refuses what the schema refuses (a number written as a string, true for
    a number). Raises `pydantic.ValidationError`.
    """
    return SessionIndex.model_validate_json(text, strict=True)
