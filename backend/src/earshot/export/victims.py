"""The victim export, format earshot-victims/1: the models are its JSON Schema's source."""

from __future__ import annotations

import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

VICTIMS_FORMAT: Literal["earshot-victims/1"] = "earshot-victims/1"

VictimStatus = Literal["candidate", "confirmed", "rejected"]


class SignsOfLife(BaseModel):
    """What shows the victim is alive: true, false, or null for not assessed."""

    model_config = ConfigDict(extra="allow", json_schema_serialization_defaults_required=True)

    sound: bool | None = None
    visual: bool | None = None
    heat: bool | None = None
    co2: bool | None = None
    motion: bool | None = None


class Victim(BaseModel):
    """One victim or candidate, in the map frame."""

    model_config = ConfigDict(extra="allow", json_schema_serialization_defaults_required=True)

    id: int = Field(
        ge=1, description="Stable for the life of the session; the same on every export."
    )
    status: VictimStatus = Field(description="candidate (found by the map), confirmed or rejected.")
    x_m: float = Field(description="Estimated position, map frame, m.")
    y_m: float = Field(description="Estimated position, map frame, m.")
    confidence: float = Field(ge=0.0, le=1.0, description="Confidence that a source is there.")
    covariance_m2: tuple[tuple[float, float], tuple[float, float]] = Field(
        description="2×2 covariance of the position, m²."
    )
    area_m2: float = Field(ge=0.0, description="Area of the candidate region, m².")
    observations: int = Field(ge=0, description="Readings whose detected zone holds the position.")
    robots: list[str] = Field(description="Robots that heard it.")
    first_heard_s: float | None = Field(description="Robot-clock time first heard, s.")
    last_heard_s: float | None = Field(description="Robot-clock time last heard, s.")
    signs_of_life: SignsOfLife = Field(default_factory=SignsOfLife)
    notes: str = ""


class VictimExport(BaseModel):
    """A session's victims with every parameter the map was made with."""

    model_config = ConfigDict(extra="allow", json_schema_serialization_defaults_required=True)

    format: Literal["earshot-victims/1"] = VICTIMS_FORMAT
    session: str = Field(description="Session name.")
    generated_at: str = Field(description="UTC time of the export, ISO 8601 with Z.")
    frame: Literal["map"] = "map"
    parameters: dict[str, Any] = Field(description="Every parameter value the map was made with.")
    victims: list[Victim]


def utc_now_iso() -> str:
    """The current UTC time as ISO 8601 to the second, with a Z."""
    now = datetime.datetime.now(datetime.UTC).replace(microsecond=0)
    return now.isoformat().replace("+00:00", "Z")
