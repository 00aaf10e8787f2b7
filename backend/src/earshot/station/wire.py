"""The station's REST bodies and WebSocket JSON messages: the models are their schemas' source."""

from __future__ import annotations

import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, RootModel

from earshot.dsp.estimator import Observation
from earshot.export.victims import Victim
from earshot.store import DecisionKind, SessionSettings

INT64_MAX = 2**63 - 1

Finite = Annotated[float, Field(allow_inf_nan=False)]
OnRobot = Annotated[float, Field(allow_inf_nan=False, ge=-10.0, le=10.0)]
"""A microphone coordinate in the robot frame, m: within 10 m of the robot's origin."""
OnMap = Annotated[float, Field(allow_inf_nan=False, ge=-1e7, le=1e7)]
"""A map coordinate, m: bounded so that a pose plus its pair never overflows."""
BatchSeq = Annotated[
    int, Field(ge=0, le=INT64_MAX, description="Per-robot batch number, 0, 1, 2, …")
]


class _Body(BaseModel):
    # What the station sends always carries its defaulted fields (a message's `type`), so
    # the output schemas (OpenAPI responses, station-messages) mark them required.
    model_config = ConfigDict(
        extra="forbid",
        frozen=True,
        allow_inf_nan=False,
        json_schema_serialization_defaults_required=True,
    )


class SessionCreate(_Body):
    """A new session: its name and its mission settings (team, country, mission)."""

    name: str = Field(min_length=1, max_length=200, pattern=r"\S", description="Session name.")
    settings: SessionSettings = Field(default_factory=SessionSettings)


class GridOut(_Body):
    """Where the sound grid lies: cell (row 0, col 0) has its lower-left corner at the origin."""

    origin_x_m: float
    origin_y_m: float
    cell_m: float
    width: int = Field(description="Columns (along x).")
    height: int = Field(description="Rows (along y).")


class FusionState(_Body):
    """How far the map is: what it was fused with and how much of the log it holds."""

    measurements: int = Field(description="Measurements in the session's log.")
    parameters_generation: int = Field(description="Parameter, map or grid changes requested.")
    fused_generation: int = Field(description="The generation the map shows.")
    maps_fused: int = Field(
        description=(
            "Maps fused from the whole log since the station started: the first, then one per"
            " re-fuse (a change of candidate parameters alone finds candidates on the same map)."
        )
    )
    poses_fused: int
    readings_fused: int
    readings_ignored: int
    readings_off_grid: int


class SessionOut(_Body):
    """A session as the station shows it."""

    id: int
    name: str
    created_at: datetime.datetime
    settings: SessionSettings
    grid: GridOut
    fusion: FusionState


class ImportedSession(SessionOut):
    """A session a bundle was imported into, and what its recordings say is miswired."""

    warnings: list[str] = Field(
        description=(
            "One line per robot whose microphones look inverted and per recording with a"
            " silent or much quieter channel (see `earshot.wiring_check`); empty when the"
            " recordings look wired right. The session is imported either way."
        )
    )


class SessionList(_Body):
    """Every session, oldest first."""

    sessions: list[SessionOut]


class RobotRegistration(_Body):
    """A robot joins a session with its microphone pair's positions (robot frame, m)."""

    mics_m: tuple[tuple[OnRobot, OnRobot], tuple[OnRobot, OnRobot]] = Field(
        description="Microphone 0 and microphone 1, (x, y) in the robot frame, m."
    )


class PoseIn(_Body):
    """A robot pose at a robot-clock time, map frame."""

    t_s: Finite
    x_m: OnMap
    y_m: OnMap
    yaw_rad: Finite


class PoseOut(_Body):
    """The latest pose the station has of a robot."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float


class RobotOut(_Body):
    """A robot of a session and what its batches tell."""

    robot: str
    mics_m: tuple[tuple[float, float], tuple[float, float]]
    last_seen_at: datetime.datetime | None
    batches: int = Field(
        description="Batches received (a resend counts once), the waiting ones included."
    )
    missing_batches: int = Field(description="Numbers below the highest received never seen.")
    waiting_batches: int = Field(
        description="Observation batches kept in the store waiting for their poses."
    )
    last_pose: PoseOut | None


class RobotList(_Body):
    """The robots of a session, in registration order."""

    robots: list[RobotOut]


class PoseBatch(_Body):
    """A batch of a robot's poses, times non-decreasing."""

    seq: BatchSeq
    poses: list[PoseIn] = Field(min_length=1)


class PeakIn(_Body):
    """A detected source: its lag (samples, mic 1 after mic 0) and its correlation score."""

    lag_samples: Finite
    score: Finite


class ObservationIn(_Body):
    """What one analysis window said (`earshot.dsp.estimator.Observation`)."""

    t_s: Finite = Field(description="Robot-clock time of the window's middle, s.")
    duration_s: Finite = Field(0.0, ge=0.0, description="Length of the audio it came from, s.")
    energy_dbfs: Finite = Field(description="Band energy, dBFS.")
    evidence: list[Finite] = Field(
        min_length=1, max_length=8193, description="Normalised correlation at lags -K … K."
    )
    noise_deviation: Finite = Field(ge=0.0, description="Its deviation under pure noise.")
    peaks: list[PeakIn] = Field(default_factory=list, max_length=16)

    @classmethod
    def of(cls, observation: Observation) -> ObservationIn:
        """The wire form of an estimator's observation, as a robot sends it."""
        return cls(
            t_s=observation.t_s,
            duration_s=observation.duration_s,
            energy_dbfs=observation.energy_dbfs,
            evidence=[float(value) for value in observation.evidence],
            noise_deviation=observation.noise_deviation,
            peaks=[PeakIn(lag_samples=p.lag_samples, score=p.score) for p in observation.peaks],
        )


class ObservationBatch(_Body):
    """A batch of a robot's observations, with the rate their lags count at and c."""

    seq: BatchSeq
    sample_rate_hz: Finite = Field(
        gt=0.0,
        le=1_000_000.0,
        description=(
            "The rate the observations' lags are counted at: Earshot's estimator counts"
            " them at 48 kHz at least, whatever the audio's rate (`lag_rate_hz`)."
        ),
    )
    speed_of_sound_m_s: Finite = Field(343.0, gt=0.0, le=2000.0)
    observations: list[ObservationIn] = Field(min_length=1)


class BatchReceipt(_Body):
    """What became of a batch: stored (as measurements, or waiting for poses), or a resend.

    An observation batch its robot's poses do not reach yet is answered 202 with `waiting`:
    it is kept in the store as it came and becomes measurements when a pose batch reaches
    its last window (that pose batch's receipt counts it in `released`).
    """

    seq: int
    stored: bool = Field(
        description="The batch is in the store, safe from a station restart (a robot may "
        "drop it from its resend buffer): as measurements or, with `waiting`, as "
        "observations kept for their poses. True on every answer of this station; earlier "
        "stations kept waiting batches in memory only and answered false (keep and resend)."
    )
    duplicate: bool = Field(
        description="This batch number was received before: nothing new was stored."
    )
    waiting: bool = Field(
        False,
        description="An observation batch kept in the store until its robot's poses reach "
        "its last window; its measurements are made, stored and fused then.",
    )
    measurements: int = Field(0, description="Measurements stored from this batch.")
    unposed: int = Field(0, description="Observations dropped: before the robot's first pose.")
    released: int = Field(0, description="Waiting observation batches this pose batch released.")


class ParametersOut(_Body):
    """The session's parameters (the last change) and who changed them when."""

    parameters: dict[str, Any]
    changed_at: datetime.datetime | None
    who: str | None
    generation: int


class SignsOfLifePatch(_Body):
    """Signs of life to set: true, false, or null for not assessed; absent ones are kept."""

    sound: bool | None = None
    visual: bool | None = None
    heat: bool | None = None
    co2: bool | None = None
    motion: bool | None = None


class VictimPatch(_Body):
    """Notes and signs of life of a victim; absent fields are left as they are."""

    notes: str | None = Field(None, max_length=10_000)
    signs_of_life: SignsOfLifePatch | None = None


class VictimCreate(_Body):
    """A victim the operator saw (on camera, on site) at a place on the map: added confirmed."""

    x_m: OnMap = Field(description="Where, map frame, m: inside the session's grid.")
    y_m: OnMap = Field(description="Where, map frame, m: inside the session's grid.")
    notes: str = Field("", max_length=10_000, description="What the operator saw.")


class VictimList(_Body):
    """The session's victims, shaped as in the victim export."""

    victims: list[Victim]


class LadarMapOut(_Body):
    """The session's LADAR map: its YAML, where its image is, and its extent."""

    yaml_text: str
    image_name: str
    image_url: str
    loaded_at: datetime.datetime
    resolution_m: float
    origin_m: tuple[float, float, float]
    width: int
    height: int


class Health(_Body):
    """The station answers."""

    status: Literal["ok"] = "ok"
    sessions: int
    store_schema_version: int


# WebSocket JSON messages


class HelloMessage(_Body):
    """The first message: the session, its parameters, the grid and the LADAR map."""

    type: Literal["hello"] = "hello"
    protocol: int = 1
    session: SessionOut
    parameters: dict[str, Any]
    grid: GridOut
    value_bounds: tuple[float, float] = Field(description="The sensor model's clamp of value.")
    map: LadarMapOut | None
    robots: list[RobotOut]
    trails: dict[str, list[PoseOut]] = Field(
        default_factory=dict,
        description="Each robot's path so far, oldest first, thinned to steps of at least "
        "5 cm and at most 2000 poses (station/trails.py); its last pose is the latest.",
    )


class SnapshotMessage(_Body):
    """A full snapshot follows: `frames` binary snapshot bands, all with sequence `seq`."""

    type: Literal["snapshot"] = "snapshot"
    seq: int
    frames: int
    grid: GridOut
    parameters: dict[str, Any] = Field(description="The parameters this map was fused with.")
    value_bounds: tuple[float, float]
    victims: list[Victim]


class RobotMessage(_Body):
    """A robot's latest pose and batch counts."""

    type: Literal["robot"] = "robot"
    robot: RobotOut


class RaysMessage(_Body):
    """A robot's latest bearings, map frame: each peak is a zone of two directions."""

    type: Literal["rays"] = "rays"
    robot: str
    t_s: float
    x_m: float
    y_m: float
    directions_rad: list[tuple[float, float]]


class VictimsMessage(_Body):
    """The victims changed: all of them, as GET /victims has them."""

    type: Literal["victims"] = "victims"
    victims: list[Victim]


class ParametersMessage(_Body):
    """The operator changed the parameters; a snapshot fused with them follows."""

    type: Literal["parameters"] = "parameters"
    parameters: dict[str, Any]
    changed_at: datetime.datetime
    who: str
    generation: int


class DecisionMessage(_Body):
    """An operator's decision about a victim."""

    type: Literal["decision"] = "decision"
    victim_id: int
    kind: DecisionKind = Field(
        description="confirm, reject, undo (back to the status before the latest confirm or "
        "reject), note, signs_of_life, or manual_add (a victim the operator added by hand)."
    )
    who: str
    decided_at: datetime.datetime
    payload: dict[str, Any]


class MapMessage(_Body):
    """A LADAR map was loaded; a snapshot on its grid follows."""

    type: Literal["map"] = "map"
    map: LadarMapOut


class ErrorMessage(_Body):
    """Something the console asked for cannot be done; the connection may close after it."""

    type: Literal["error"] = "error"
    detail: str


class ResyncRequest(_Body):
    """Console → station: send me a fresh snapshot (I missed a sequence number)."""

    type: Literal["resync"] = "resync"


StationMessageUnion = Annotated[
    HelloMessage
    | SnapshotMessage
    | RobotMessage
    | RaysMessage
    | VictimsMessage
    | ParametersMessage
    | DecisionMessage
    | MapMessage
    | ErrorMessage,
    Field(discriminator="type"),
]


class StationMessage(RootModel[StationMessageUnion]):
    """Any JSON message the station sends on `WS /ws/sessions/{sid}` (by its `type`)."""
