"""The bearings job: a bundle's recordings → one JSON-ready record per window or recording."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from earshot.audio.bundle import Bundle, Recording, RobotRecordings
from earshot.dsp.estimator import DelayEstimator, Observation, lag_rate_hz
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.sectors import SectorMap, in_focus
from earshot.params import Parameters

WINDOWS_PER_READ = 32
"""Analysis windows read from a WAV at a time: big enough to amortise, small in memory."""


def recording_estimator(
    robot: RobotRecordings, recording: Recording, speed_of_sound_m_s: float, params: Parameters
) -> DelayEstimator:
    """The delay estimator for one robot's pair, for one recording's audio.

    Its lags are counted at `lag_rate_hz` of the recording's rate.
    """
    rate = recording.sample_rate_hz
    geometry = PairGeometry.from_mics(robot.mics_m, lag_rate_hz(rate), speed_of_sound_m_s)
    return DelayEstimator(geometry, params, rate)


def bearing_records(
    bundle: Bundle, params: Parameters, per_recording: bool = False
) -> Iterator[dict[str, Any]]:
    """Yield the bearings of every recording of every robot, in bundle order.

    One record per analysis window, or with `per_recording` one per recording from the
    evidence of all its windows that pass the energy threshold (with its `file`).
    """
    for robot in bundle.robots:
        for recording in robot.recordings:
            estimator = recording_estimator(robot, recording, bundle.speed_of_sound_m_s, params)
            sectors = SectorMap(estimator.geometry, params.sector_width_rad)
            blocks = recording.blocks(estimator.layout.window_frames * WINDOWS_PER_READ)
            if per_recording:
                summary = estimator.observe_recording(blocks)
                if summary is not None:
                    yield {"file": recording.name} | bearing_record(
                        robot.id, summary, sectors, params
                    )
                continue
            for observation in estimator.observe_stream(blocks):
                yield bearing_record(robot.id, observation, sectors, params)


def bearing_record(
    robot_id: str, observation: Observation, sectors: SectorMap, params: Parameters
) -> dict[str, Any]:
    """The JSON line of one observation.

    Each peak's `angle_rad` is the front half of its zone in the robot frame
    (counter-clockwise from +x); `mirror_angle_rad` is the other half, `sector` its
    index in the merged sectors, `in_focus` whether it lies inside the focus area.
    """
    geometry = sectors.geometry
    peaks = []
    for peak in observation.peaks:
        zone = geometry.zone(peak.lag_samples)
        theta = geometry.angle_from_broadside_rad(peak.lag_samples)
        peaks.append(
            {
                "lag_s": round(peak.lag_s, 9),
                "angle_rad": round(zone.front_rad, 5),
                "score": round(peak.score, 4),
                "mirror_angle_rad": round(zone.back_rad, 5),
                "sector": sectors.sector_of_lag(peak.lag_samples).index,
                "in_focus": in_focus(theta, params.focus_half_angle_rad),
            }
        )
    return {
        "robot": robot_id,
        "t_s": round(observation.t_s, 6),
        "energy_dbfs": round(observation.energy_dbfs, 2),
        "peaks": peaks,
    }
