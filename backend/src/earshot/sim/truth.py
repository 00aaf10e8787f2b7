"""The truth of a simulated mission (`truth.json`, format earshot-truth/1).

Where the sources really were and where each robot really went: written beside the
evidence of a simulated bundle, never read by a replay, and read by tests and benches to
score what the replay found.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from earshot.sim.scenario import LISTENING_HEIGHT_M, SourceKind

TRUTH_FORMAT = "earshot-truth/1"
TRUTH_FILE = "truth.json"
"""The truth's file name inside a simulated bundle's directory (session.json ignores it)."""

_MODEL = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class TruthSource(BaseModel):
    """A sound source as it was simulated."""

    model_config = _MODEL

    id: str = Field(description="Source id from the scenario.")
    kind: SourceKind = Field(description="What it sounded like.")
    x_m: float = Field(description="Position x in the map frame, metres.")
    y_m: float = Field(description="Position y in the map frame, metres.")
    height_m: float = Field(
        LISTENING_HEIGHT_M, description="Height above the floor it sounded from, metres."
    )
    level_dbfs: float = Field(description="RMS level while sounding, 1 m away, dBFS.")


class TruthPose(BaseModel):
    """Where a robot was at a time of its clock."""

    model_config = _MODEL

    t_s: float = Field(description="Robot-clock time, s.")
    x_m: float = Field(description="Position x in the map frame, metres.")
    y_m: float = Field(description="Position y in the map frame, metres.")
    yaw_rad: float = Field(description="Heading, counter-clockwise from +x, radians.")


class TruthRobot(BaseModel):
    """A robot's true poses: the rows of its pose table."""

    model_config = _MODEL

    id: str = Field(description="Robot id from the scenario.")
    poses: list[TruthPose] = Field(description="Poses sorted by time.")


class Truth(BaseModel):
    """What a simulated mission really held."""

    model_config = _MODEL

    format: Literal["earshot-truth/1"] = Field(description="Truth format and version.")
    scenario: str = Field(description="Name of the scenario simulated.")
    tier: str = Field(description="The scenario's tier in its suite.")
    sources: list[TruthSource] = Field(description="Every sound source.")
    robots: list[TruthRobot] = Field(description="Every robot's poses.")


def write_truth(truth: Truth, path: Path) -> None:
    """Write the truth as indented JSON with a final newline."""
    path.write_text(truth.model_dump_json(indent=2) + "\n", encoding="utf-8")


def read_truth(path: Path) -> Truth:
    """Read a truth file; raises `pydantic.ValidationError` if it is not earshot-truth/1."""
    return Truth.model_validate_json(path.read_text(encoding="utf-8"), strict=True)
