"""Every number a user may tune, with its unit, default, range and meaning.

This one model is what the CLI's ``--set``, the REST API, the console's parameter panel
and the victim export's ``parameters`` all show. A stage that needs a parameter takes
the model (or the field) as an argument.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

WeightingName = Literal["phat", "phat-beta", "scot", "phat-snr", "none"]
SensorModelName = Literal["paper", "log-odds", "soft"]
CandidatePosition = Literal["centroid", "bearings"]


def _unit(unit: str) -> dict[str, Any]:
    return {"unit": unit}


class Parameters(BaseModel):
    """The tunable parameters of delay estimation, detection, fusion and candidates."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    frame_s: float = Field(
        0.04,
        title="FFT frame",
        ge=0.005,
        le=0.5,
        description="FFT frame length; frames overlap by half and are Hann-windowed.",
        json_schema_extra=_unit("s"),
    )
    window_s: float = Field(
        0.25,
        title="Analysis window",
        ge=0.01,
        le=10.0,
        description="Analysis window: the frames inside it are averaged into one observation.",
        json_schema_extra=_unit("s"),
    )
    weighting: WeightingName = Field(
        "phat-snr",
        title="Weighting",
        description="Cross-spectrum weighting: phat, phat-beta, scot, phat-snr or none.",
        json_schema_extra=_unit(""),
    )
    diffuse_field_weighting: bool = Field(
        True,
        title="Diffuse-field weighting",
        description=(
            "Weigh each bin by √(1 − Γ²), Γ = sinc(2πfd/c) the coherence a room's diffuse"
            " field has between the microphones: where it is coherent (low frequencies,"
            " close microphones) its echoes pull delays towards the broadside."
        ),
        json_schema_extra=_unit(""),
    )
    diffuse_field_subtraction: bool = Field(
        True,
        title="Diffuse-field subtraction",
        description=(
            "phat-snr: take a room's diffuse field out of each bin's phase before it"
            " votes: its share, from the bin's coherent-to-diffuse ratio (Schwarz &"
            " Kellermann 2015), is real and pulls delays towards the broadside."
        ),
        json_schema_extra=_unit(""),
    )
    tone_onsets: bool = Field(
        True,
        title="Tones placed by their onsets",
        description=(
            "Place a tone by its onset: where a tone begins (4 ms frames whose bins' power"
            " rose 6 dB within 20 ms, the direct sound before the room's echoes), its bins"
            " take the onset's delay while it lasts, not the phase the echoes turn."
        ),
        json_schema_extra=_unit(""),
    )
    phase_kernel_alpha: float = Field(
        0.7,
        title="Phase kernel α",
        ge=0.0,
        le=20.0,
        description=(
            "phat-snr: each frame's bin votes for a lag with the nonlinear GCC's kernel"
            " 1 - tanh(α·|e^{jφ} - e^{jωτ}|) (Loesch & Yang 2010) instead of the plain"
            " correlation's cosine: at 0.7 a vote halves 45° off the bin's phase, so that a"
            " tone's bins lean less on other sources' peaks. 0 keeps the cosine."
        ),
        json_schema_extra=_unit(""),
    )
    phat_beta: float = Field(
        0.7,
        title="PHAT-β exponent",
        ge=0.0,
        le=1.0,
        description="Exponent of the PHAT-beta weighting (1 is PHAT, 0 is none).",
        json_schema_extra=_unit(""),
    )
    reverberation_time_s: float = Field(
        0.5,
        title="Reverberation time RT60",
        ge=0.05,
        le=10.0,
        description=(
            "phat-snr: the time the room's echoes take to fall by 60 dB; a frame's power"
            " that is only their tail is not new sound."
        ),
        json_schema_extra=_unit("s"),
    )
    reverberation_level: float = Field(
        0.2,
        title="Reverberation level",
        ge=0.0,
        le=1.0,
        description="phat-snr: the share of a frame's new sound the room returns as its tail.",
        json_schema_extra=_unit(""),
    )
    band_low_hz: float = Field(
        300.0,
        title="Band low edge",
        ge=0.0,
        le=24000.0,
        description="Lower band edge: below it motor, fan and building rumble dominate.",
        json_schema_extra=_unit("Hz"),
    )
    band_high_hz: float = Field(
        5000.0,
        title="Band high edge",
        ge=100.0,
        le=96000.0,
        description="Upper band edge: voices, knocking, whistles and beepers live below it.",
        json_schema_extra=_unit("Hz"),
    )
    energy_threshold_dbfs: float = Field(
        -60.0,
        title="Energy threshold T",
        ge=-160.0,
        le=0.0,
        description="The paper's T: band energy a window needs before a source can be detected.",
        json_schema_extra=_unit("dBFS"),
    )
    peak_significance_min: float = Field(
        4.0,
        title="Peak significance",
        ge=0.0,
        le=100.0,
        description="Smallest peak, in noise deviations of the correlation, that is a source.",
        json_schema_extra=_unit("σ"),
    )
    secondary_peak_ratio_min: float = Field(
        0.5,
        title="Secondary peak ratio",
        ge=0.0,
        le=1.0,
        description="A further peak counts only at this share of the first (echoes are weaker).",
        json_schema_extra=_unit(""),
    )
    max_sources: int = Field(
        3,
        title="Sources per window",
        ge=1,
        le=8,
        description="Most peaks (sources) reported per analysis window.",
        json_schema_extra=_unit(""),
    )
    upsampling: int = Field(
        16,
        title="Upsampling",
        ge=1,
        le=128,
        description="Frequency-domain upsampling of the correlation before the sub-sample fit.",
        json_schema_extra=_unit("×"),
    )
    sector_width_rad: float = Field(
        math.radians(7.5),
        title="Sector width",
        ge=0.0,
        le=math.pi / 2,
        description="Neighbouring lag sectors are merged to about this width (0: one per lag).",
        json_schema_extra=_unit("rad"),
    )
    focus_half_angle_rad: float = Field(
        math.radians(75.0),
        title="Focus half-angle",
        gt=0.0,
        le=math.pi / 2,
        description="Readings farther from the broadside are too coarse (at 75° a lag spans 8°).",
        json_schema_extra=_unit("rad"),
    )
    lag_uncertainty_us: float = Field(
        20.8,
        title="Lag uncertainty",
        ge=0.0,
        le=200.0,
        description=(
            "Lag error of a reading in echoes, a time (20.8 µs: a sample at 48 kHz, the rate"
            " lags are counted at for audio up to 48 kHz): centred zones widen to its angle."
        ),
        json_schema_extra=_unit("µs"),
    )
    microphone_height_m: float = Field(
        0.4,
        title="Microphone height",
        ge=0.0,
        le=5.0,
        description="Height of the robots' microphone pairs above the floor.",
        json_schema_extra=_unit("m"),
    )
    source_height_m: float = Field(
        0.4,
        title="Source height",
        ge=0.0,
        le=5.0,
        description=(
            "Height above the floor the map looks for sources at (a lying victim's mouth)."
            " Off the pairs' height, a source r away is heard at r / √(r² + Δh²) of the lag"
            " a level one would make: nearer the broadside, the more so the nearer it is."
            " The log-odds and soft models and the candidates ask it; the paper's model"
            " stays level, as the paper has it."
        ),
        json_schema_extra=_unit("m"),
    )
    ego_poses_min: int = Field(
        3,
        title="Ego-noise poses",
        ge=2,
        le=1000,
        description="Ego-noise: poses a lag must recur in (robot frame, unexplained by any place).",
        json_schema_extra=_unit("poses"),
    )
    ego_share_min: float = Field(
        0.8,
        title="Ego-noise share",
        ge=0.0,
        le=1.0,
        description="Ego-noise: share of the robot's recent poses a recurring lag must be in.",
        json_schema_extra=_unit(""),
    )
    ego_lag_tolerance_samples: float = Field(
        1.0,
        title="Ego-noise lag tolerance",
        gt=0.0,
        le=5.0,
        description="Ego-noise: how far apart two poses' lags may be and still be the same.",
        json_schema_extra=_unit("samples"),
    )
    sensor_model: SensorModelName = Field(
        "log-odds",
        title="Sensor model",
        description="How a reading changes the map: paper, log-odds or soft.",
        json_schema_extra=_unit(""),
    )
    cell_m: float = Field(
        0.05,
        title="Cell size",
        ge=0.01,
        le=0.5,
        description="Grid cell size (the paper's best: 5 cm).",
        json_schema_extra=_unit("m"),
    )
    reliable_range_m: float = Field(
        5.0,
        title="Reliable range D",
        gt=0.0,
        le=30.0,
        description="The paper's D: readings change only cells this close to the robot.",
        json_schema_extra=_unit("m"),
    )
    delta: float = Field(
        1.0,
        title="Step Δ",
        gt=0.0,
        le=100.0,
        description="The paper's Δ: the change a reading makes to a cell (paper model).",
        json_schema_extra=_unit(""),
    )
    value_min: float = Field(
        -8.0,
        title="Value floor PMIN",
        ge=-1000.0,
        le=0.0,
        description="The paper's PMIN: cells never fall below it (paper model).",
        json_schema_extra=_unit(""),
    )
    value_max: float = Field(
        8.0,
        title="Value ceiling PMAX",
        gt=0.0,
        le=1000.0,
        description="The paper's PMAX: cells never rise above it (paper model).",
        json_schema_extra=_unit(""),
    )
    hit_probability: float = Field(
        0.7,
        title="Hit probability",
        gt=0.5,
        lt=1.0,
        description="P(source | the cell is in a detected zone), log-odds models (OctoMap: 0.7).",
        json_schema_extra=_unit(""),
    )
    miss_probability: float = Field(
        0.4,
        title="Miss probability",
        gt=0.0,
        lt=0.5,
        description="P(source | the cell is in the focus area but not in a zone) (OctoMap: 0.4).",
        json_schema_extra=_unit(""),
    )
    probability_min: float = Field(
        0.12,
        title="Probability clamp, low",
        gt=0.0,
        lt=0.5,
        description="Log-odds clamp, low end, as a probability (OctoMap: 0.12).",
        json_schema_extra=_unit(""),
    )
    probability_max: float = Field(
        0.97,
        title="Probability clamp, high",
        gt=0.5,
        lt=1.0,
        description="Log-odds clamp, high end, as a probability (OctoMap: 0.97).",
        json_schema_extra=_unit(""),
    )
    range_weight_ref_m: float = Field(
        2.0,
        title="Range weighting reference",
        gt=0.0,
        le=30.0,
        description="Hits weaken as ref/range beyond it: where a 7.5° sector outgrows a person.",
        json_schema_extra=_unit("m"),
    )
    soft_gain: float = Field(
        0.03,
        title="Soft gain",
        gt=0.0,
        le=10.0,
        description=(
            "Soft model: log-odds change per noise deviation of evidence above soft_zero"
            " (small, so that poses add up before a cell reaches the clamp)."
        ),
        json_schema_extra=_unit("1/σ"),
    )
    soft_zero: float = Field(
        2.0,
        title="Soft zero",
        ge=0.0,
        le=20.0,
        description="Soft model: evidence (in noise deviations) below which a cell loses belief.",
        json_schema_extra=_unit("σ"),
    )
    touch_min: int = Field(
        2,
        title="Touch threshold",
        ge=1,
        le=1000,
        description="Touch-count filter: poses a candidate cell must be covered from.",
        json_schema_extra=_unit("poses"),
    )
    require_triangulation: bool = Field(
        True,
        title="Require true triangulation",
        description="A candidate cell must be a true triangulation (hit from two world sectors).",
        json_schema_extra=_unit(""),
    )
    hits_min: int = Field(
        2,
        title="Hits threshold",
        ge=1,
        le=1000,
        description="Poses whose readings must have incremented a candidate cell.",
        json_schema_extra=_unit("poses"),
    )
    triangulation_sector_gap: int = Field(
        2,
        title="Triangulation sector gap",
        ge=1,
        le=12,
        description="World sector IDs this far apart make a true triangulation (the paper: 1).",
        json_schema_extra=_unit("sectors"),
    )
    candidate_confidence_min: float = Field(
        0.5,
        title="Candidate confidence",
        ge=0.0,
        le=1.0,
        description="A cell joins a candidate region when its confidence reaches this.",
        json_schema_extra=_unit(""),
    )
    candidate_area_min_m2: float = Field(
        0.02,
        title="Candidate area",
        ge=0.0,
        le=100.0,
        description="Smaller regions are slivers where beams graze (two 7.5° beams at 1 m: 0.02).",
        json_schema_extra=_unit("m²"),
    )
    corroboration_share_min: float = Field(
        0.8,
        title="Corroboration",
        ge=0.0,
        le=1.0,
        description=(
            "Of the poses that cover a candidate (within D, in focus, not silent), the share"
            " that must have heard a source at its lag; where bearings only cross, the"
            " others heard nothing there. 0 keeps every candidate."
        ),
        json_schema_extra=_unit(""),
    )
    corroboration_significance_min: float = Field(
        7.0,
        title="Corroboration significance",
        ge=0.0,
        le=100.0,
        description=(
            "Of the poses that cover a candidate, the mean evidence at its lag, in noise"
            " deviations, it must reach: a source is loud at every pose that covers it,"
            " where echoes' bearings cross the others hold little. 0 keeps all but places"
            " at a louder source's trough."
        ),
        json_schema_extra=_unit("σ"),
    )
    merge_radius_m: float = Field(
        0.5,
        title="Merge radius",
        ge=0.0,
        le=10.0,
        description="Candidates this close are one victim (confirming one merges the others).",
        json_schema_extra=_unit("m"),
    )

    candidate_position: CandidatePosition = Field(
        "bearings",
        title="Candidate position",
        description=(
            "Where a candidate sits: its region's weighted centroid, or where the bearings"
            " holding it cross best (least squares in lag samples)."
        ),
        json_schema_extra=_unit(""),
    )

    @property
    def source_height_offset_m(self) -> float:
        """How far above the microphone pairs the map looks for sources (below: negative)."""
        return self.source_height_m - self.microphone_height_m

    @model_validator(mode="after")
    def _band_is_ordered(self) -> Parameters:
        if self.band_low_hz >= self.band_high_hz:
            raise ValueError(
                f"band_low_hz ({self.band_low_hz}) must be below band_high_hz ({self.band_high_hz})"
            )
        if self.miss_probability <= self.probability_min:
            raise ValueError("miss_probability must lie above probability_min")
        if self.hit_probability >= self.probability_max:
            raise ValueError("hit_probability must lie below probability_max")
        if self.frame_s > self.window_s:
            raise ValueError(f"frame_s ({self.frame_s}) must not exceed window_s ({self.window_s})")
        return self


class ParameterError(ValueError):
    """A ``NAME=VALUE`` override that names no parameter or gives it a bad value."""


def parameter_names() -> list[str]:
    """Every parameter's name, in the model's order."""
    return list(Parameters.model_fields)


def describe_parameter(name: str) -> str:
    """One line for a parameter: name, default, unit, range and meaning."""
    field = Parameters.model_fields[name]
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    bounds = [
        f"{kind} {getattr(rule, kind)}"
        for rule in field.metadata
        for kind in ("ge", "gt", "le", "lt")
        if getattr(rule, kind, None) is not None
    ]
    unit = f" {extra['unit']}" if extra.get("unit") else ""
    limits = f" [{', '.join(bounds)}]" if bounds else ""
    return f"{name} = {field.default!r}{unit}{limits}: {field.description}"


def with_overrides(params: Parameters, assignments: list[str]) -> Parameters:
    """Apply ``NAME=VALUE`` assignments; raise ParameterError saying what is valid."""
    values: dict[str, Any] = params.model_dump()
    for assignment in assignments:
        name, sep, value = assignment.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--set takes NAME=VALUE, got {assignment!r}")
        if name not in values:
            raise ParameterError(
                f"unknown parameter {name!r}; valid names: {', '.join(parameter_names())}"
            )
        values[name] = value.strip()
    try:
        return Parameters.model_validate(values)
    except ValidationError as error:
        problems = []
        for detail in error.errors():
            name = str(detail["loc"][0]) if detail["loc"] else ""
            valid = f" (valid: {describe_parameter(name)})" if name in values else ""
            problems.append(f"{name or 'parameters'}: {detail['msg']}{valid}")
        raise ParameterError("; ".join(problems)) from None
