"""What the store takes and gives back besides measurements and poses: one type per fact."""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import MicPositions
from earshot.params import Parameters

DecisionKind = Literal["confirm", "reject", "note", "signs_of_life", "manual_add", "undo"]


class StoreError(Exception):
    """A write the store refuses (unknown session or robot, bad value) or a database it cannot use.

    Nothing of a refused write is in the database.
    """


class SessionSettings(BaseModel):
    """What a session says about its mission: the victim sheet's header, the LADAR map's source."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    team: str = Field("", description="Team name, as the RoboCup pois sheet writes it.")
    country: str = Field("", description="The team's country, as the pois sheet writes it.")
    mission: str = Field("", description="Mission (run) name, as the pois sheet writes it.")
    ladar_map: str | None = Field(
        None, description="Where the LADAR map came from (a map.yaml name or path), if any."
    )


@dataclass(frozen=True)
class SessionRecord:
    """A session as stored: `id` is what every other fact refers to."""

    id: int
    name: str
    created_at: datetime.datetime
    settings: SessionSettings


@dataclass(frozen=True)
class RobotRecord:
    """A robot of a session and what its batches tell: when it was last heard, what is missing.

    Batches are numbered 0, 1, 2, … per robot (poses and observations share the counter).
    `last_seen_at` is when its latest new batch arrived (a resend is not new);
    `missing_batches` counts the numbers below the highest one received that never arrived.
    """

    robot: str
    mics_m: MicPositions
    last_seen_at: datetime.datetime | None
    batches: int
    missing_batches: int


@dataclass(frozen=True)
class WaitingBatch:
    """A robot's observation batch kept until its poses reach its last window.

    Its number `seq` is received (it counts in the robot's batches); its observations
    become measurements, and leave the waiting batches, when a pose batch reaches them.
    """

    robot: str
    seq: int
    sample_rate_hz: float
    speed_of_sound_m_s: float
    observations: tuple[Observation, ...]


@dataclass(frozen=True)
class ParameterChange:
    """The operator (`who`) set every parameter to `parameters` at `changed_at`."""

    id: int
    changed_at: datetime.datetime
    who: str
    parameters: Parameters


@dataclass(frozen=True)
class Decision:
    """An operator's decision about one victim; `payload` is what the kind needs (JSON object)."""

    id: int
    victim_id: int
    decided_at: datetime.datetime
    who: str
    kind: DecisionKind
    payload: dict[str, Any]


@dataclass(frozen=True)
class PublishedCandidate:
    """A candidate's id as the station published it, and where its region stood then.

    `listed`: the station lists it now (unjudged, its region on the map); an id no longer
    listed is kept so that no later candidate is given it again.
    """

    victim_id: int
    x_m: float
    y_m: float
    listed: bool


@dataclass(frozen=True)
class LadarMap:
    """A LADAR map in the ROS map_server format: the YAML text and its image file, as loaded."""

    yaml_text: str
    image_name: str
    image: bytes
    loaded_at: datetime.datetime


@dataclass(frozen=True)
class ArchivedRecording:
    """One archived audio file: `file` is relative to the archive directory (POSIX separators).

    `start_s` is the robot-clock time of its first sample.
    """

    robot: str
    file: str
    start_s: float
    sample_rate_hz: float
    frames: int
    channels: int
