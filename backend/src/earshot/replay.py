"""The whole pipeline over a recorded mission: bundle → measurements → map → victims."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

from earshot.audio.block import Block
from earshot.audio.bundle import Bundle
from earshot.bearings import WINDOWS_PER_READ, recording_estimator
from earshot.export.victims import SignsOfLife, Victim, VictimExport, utc_now_iso
from earshot.fusion.candidates import CandidateTracker, TrackedRegion, find_regions, hearing
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry
from earshot.fusion.measurement import Measurement, join_poses
from earshot.maps import OccupancyMap
from earshot.params import Parameters

Progress = Callable[[float], None]
"""Called with the seconds of audio just processed."""


@dataclass(frozen=True)
class Replay:
    """Everything a replay computed: the facts, the map and the candidates."""

    measurements: list[Measurement]
    unposed: int
    fusion: Fusion
    candidates: list[TrackedRegion]


def bundle_measurements(
    bundle: Bundle, params: Parameters, progress: Progress | None = None
) -> tuple[list[Measurement], int]:
    """Every measurement of a bundle, robot by robot in time order, and the unposed count."""
    measurements: list[Measurement] = []
    unposed = 0
    for robot in bundle.robots:
        for recording in robot.recordings:
            estimator = recording_estimator(robot, recording, bundle.speed_of_sound_m_s, params)
            blocks = recording.blocks(estimator.layout.window_frames * WINDOWS_PER_READ)
            observations = list(estimator.observe_stream(_reported(blocks, progress)))
            joined = join_poses(robot.id, observations, robot.poses, estimator.geometry)
            measurements += joined.measurements
            unposed += joined.unposed
    return measurements, unposed


def _reported(blocks: Iterable[Block], progress: Progress | None) -> Iterator[Block]:
    """The blocks, each said to `progress` (its seconds) once it is taken."""
    for block in blocks:
        yield block
        if progress is not None:
            progress(block.duration_s)


def mission_grid(
    measurements: list[Measurement], params: Parameters, ladar_map: OccupancyMap | None = None
) -> GridGeometry:
    """The LADAR map's extent when there is one, else every pose plus the reliable range."""
    if ladar_map is not None:
        x0, y0, _yaw = ladar_map.origin_m
        width_m, height_m = ladar_map.size_m
        return GridGeometry.spanning(x0, y0, x0 + width_m, y0 + height_m, params.cell_m)
    if not measurements:
        return GridGeometry(0.0, 0.0, params.cell_m, 1, 1)
    centers = [m.pair.center_m for m in measurements]
    return GridGeometry.covering(centers, params.reliable_range_m, params.cell_m)


def replay(bundle: Bundle, params: Parameters, progress: Progress | None = None) -> Replay:
    """Run the whole pipeline over a bundle with these parameters."""
    measurements, unposed = bundle_measurements(bundle, params, progress)
    fusion = Fusion(mission_grid(measurements, params, bundle.ladar_map), params)
    fusion.add_all(measurements)
    tracker = CandidateTracker(params.merge_radius_m)
    regions = find_regions(fusion.layers, params, fusion.source_looks(), fusion.corroboration)
    candidates = tracker.update(regions)
    return Replay(measurements, unposed, fusion, candidates)


def victim_export(name: str, result: Replay, params: Parameters) -> VictimExport:
    """The earshot-victims/1 document of a replay: every candidate, every parameter."""
    victims = []
    for tracked in result.candidates:
        region = tracked.region
        heard = hearing(result.measurements, region.x_m, region.y_m, params)
        victims.append(
            Victim(
                id=tracked.id,
                status="candidate",
                x_m=round(region.x_m, 4),
                y_m=round(region.y_m, 4),
                confidence=round(region.confidence, 4),
                covariance_m2=region.covariance_m2,
                area_m2=round(region.area_m2, 4),
                observations=heard.observations,
                robots=list(heard.robots),
                first_heard_s=heard.first_heard_s,
                last_heard_s=heard.last_heard_s,
                signs_of_life=SignsOfLife(sound=True),
            )
        )
    return VictimExport(
        session=name,
        generated_at=utc_now_iso(),
        parameters=params.model_dump(mode="json"),
        victims=victims,
    )


def replay_bundle(
    bundle: Bundle, params: Parameters, progress: Progress | None = None
) -> VictimExport:
    """Replay a bundle and return its victim export."""
    return victim_export(bundle.name, replay(bundle, params, progress), params)
