"""Simulated missions: a scenario rendered into each robot's recordings and poses, and its truth.

Every leg of a robot's route becomes one recording. A stop is rendered in one piece from
its pose. A listening drive is rendered in overlapping pieces, `RENDER_HOP_S` apart,
each from the pose at its middle and cross-faded with raised-cosine weights that add up
to one, so the delays glide without clicks. Sources sound through the room (free field,
or the reverberant shoebox of `sim.rooms`); white sensor noise is added at the
scenario's SNR against the sources (or at its floor); the robot's own noise comes on
top from its fixed place on the body, straight to the microphones (at a few centimetres
its echoes do not matter). Each recording is then kept below full scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from earshot.audio.block import Block
from earshot.audio.bundle_writer import RobotTrack, write_bundle
from earshot.dsp.spectra import FULL_SCALE_SINE_POWER
from earshot.maps import OccupancyMap
from earshot.poses import Pose
from earshot.sim.egonoise import fan_hum, motor_noise
from earshot.sim.freefield import add_white_noise, limit_peaks, mic_positions_world
from earshot.sim.ladar import arena_map
from earshot.sim.propagation import EDGE_FRAMES, FreeField, Propagation, Response
from earshot.sim.recorded import RecordingError, recorded_signal
from earshot.sim.rooms import RoomError, reverberant_room
from earshot.sim.route import TimedLeg, plan_route
from earshot.sim.scenario import EgoNoise, Robot, Scenario, ScenarioError, Source, load_scenario
from earshot.sim.signals import SIGNAL_KINDS
from earshot.sim.truth import (
    TRUTH_FILE,
    TRUTH_FORMAT,
    Truth,
    TruthPose,
    TruthRobot,
    TruthSource,
    write_truth,
)

FloatArray = npt.NDArray[np.float64]

RENDER_HOP_S = 0.1
"""A moving robot's microphones are placed anew this often (3 cm at 0.3 m/s)."""


@dataclass(frozen=True)
class SimulatedMission:
    """A rendered scenario: what each robot recorded and where it was, and the truth."""

    tracks: tuple[RobotTrack, ...]
    truth: Truth
    ladar_map: OccupancyMap | None


@dataclass(frozen=True, eq=False)
class _Piece:
    """A part of a recording rendered from one pose: frames `first` to `last`, weighted."""

    first: int
    last: int
    pose: Pose
    weights: FloatArray


def render_scenario(scenario: Scenario) -> SimulatedMission:
    """Render every robot's route of a scenario into recordings, pose tables and the truth.

    The same scenario (and seed) always gives the same samples. Raises `RoomError` when
    the room cannot have the reverberation asked for.
    """
    rng = np.random.default_rng(scenario.seed)
    propagation = _propagation(scenario)
    tracks = []
    for robot in scenario.robots:
        legs = plan_route(robot)
        recordings = [_record(scenario, robot, leg, propagation, rng) for leg in legs]
        poses = [row for leg in legs for row in leg.pose_rows()]
        tracks.append(RobotTrack(robot.id, robot.mics_m, poses, recordings))
    ladar_map = arena_map(scenario.room) if scenario.room.ladar_map else None
    return SimulatedMission(tuple(tracks), _truth(scenario, tracks), ladar_map)


def simulate_to_bundle(scenario: Scenario, out_dir: Path) -> list[Path]:
    """Render a scenario and write it as a session bundle in `out_dir`, with `truth.json`.

    The truth is an extra file of the bundle directory that session.json does not name,
    so a replay never reads it. Returns every file written. Raises `FileExistsError` if
    `out_dir` already holds a bundle, `RoomError` as `render_scenario` does.
    """
    mission = render_scenario(scenario)
    index = write_bundle(
        out_dir, scenario.name, mission.tracks, scenario.speed_of_sound_m_s, mission.ladar_map
    )
    write_truth(mission.truth, out_dir / TRUTH_FILE)
    names = ["session.json"]
    if index.map is not None:
        names += [index.map, str(Path(index.map).with_suffix(".pgm"))]
    for robot in index.robots:
        names += [robot.poses, *(recording.file for recording in robot.recordings)]
    return [out_dir / name for name in [*names, TRUTH_FILE]]


def simulate_command(scenario_path: Path, out: Path) -> list[str]:
    """Simulate a scenario file into a new bundle directory `out`; return the lines to print.

    Refuses, writing nothing, an `out` that exists and is not an empty directory
    (`FileExistsError`). Raises `ScenarioError`, naming the file and the JSON path, for
    a scenario that cannot be read or rendered.
    """
    scenario = load_scenario(scenario_path)
    if out.exists() and not (out.is_dir() and not any(out.iterdir())):
        raise FileExistsError(f"{out}: already exists and is not an empty directory")
    try:
        written = simulate_to_bundle(scenario, out)
    except RoomError as error:
        raise ScenarioError(scenario_path, "room.rt60_s", str(error)) from error
    except RecordingError as error:  # a recording changed since it was checked
        raise ScenarioError(scenario_path, "sources", str(error)) from error
    wavs = [path for path in written if path.suffix == ".wav"]
    acoustics = f"RT60 {scenario.room.rt60_s:g} s" if scenario.room.rt60_s > 0 else "free field"
    size_x_m, size_y_m = scenario.room.size_m
    return [
        f"simulated {scenario.name} (tier {scenario.tier}): {len(scenario.sources)} source(s), "
        f"{len(scenario.robots)} robot(s), {size_x_m:g} x {size_y_m:g} m room, {acoustics}",
        f"bundle {out}: session.json, {len(wavs)} recording(s), "
        f"{len(scenario.robots)} pose table(s){', map.yaml' if scenario.room.ladar_map else ''}",
        f"truth {out / TRUTH_FILE}",
    ]


def _truth(scenario: Scenario, tracks: list[RobotTrack]) -> Truth:
    """The truth of a rendered scenario: its sources as given, its robots' pose rows."""
    return Truth(
        format=TRUTH_FORMAT,
        scenario=scenario.name,
        tier=scenario.tier,
        sources=[
            TruthSource.model_validate(source.model_dump(exclude={"recording"}))
            for source in scenario.sources
        ],
        robots=[
            TruthRobot(
                id=track.id,
                poses=[
                    TruthPose(
                        t_s=row.t_s, x_m=row.pose.x_m, y_m=row.pose.y_m, yaw_rad=row.pose.yaw_rad
                    )
                    for row in track.poses
                ],
            )
            for track in tracks
        ],
    )


def _propagation(scenario: Scenario) -> Propagation:
    """The scenario's acoustics: a calibrated shoebox when it reverberates, else free field."""
    room = scenario.room
    if room.rt60_s > 0:
        return reverberant_room(
            room.size_m,
            room.height_m,
            room.rt60_s,
            scenario.sample_rate_hz,
            scenario.speed_of_sound_m_s,
        )
    return FreeField(scenario.sample_rate_hz, scenario.speed_of_sound_m_s)


def _record(
    scenario: Scenario,
    robot: Robot,
    leg: TimedLeg,
    propagation: Propagation,
    rng: np.random.Generator,
) -> Block:
    """Render what the robot's two microphones record during one leg."""
    rate_hz = scenario.sample_rate_hz
    frames = round(leg.duration_s * rate_hz)
    pieces = _pieces(leg, frames, rate_hz)
    mics_plane_m = np.concatenate(
        [mic_positions_world(piece.pose, robot.mics_m) for piece in pieces]
    )
    mics_world_m = np.column_stack([mics_plane_m, np.full(len(mics_plane_m), robot.mic_height_m)])
    heard = np.zeros((2, frames))
    for source in scenario.sources:
        responses = propagation.responses((source.x_m, source.y_m, source.height_m), mics_world_m)
        history = max(response.history_frames for response in responses)
        duration_s = (history + frames + EDGE_FRAMES) / rate_hz
        signal = _rms(source.level_dbfs) * _emission(source, rate_hz, duration_s, rng)
        for number, piece in enumerate(pieces):
            for mic in range(2):
                response = responses[2 * number + mic]
                heard[mic, piece.first : piece.last] += piece.weights * _hear(
                    response, signal, history, piece.first, piece.last
                )
    if scenario.noise.snr_db is not None:
        heard = add_white_noise(heard, scenario.noise.snr_db, rng)
    elif scenario.noise.floor_dbfs is not None:
        heard += _rms(scenario.noise.floor_dbfs) * rng.standard_normal(heard.shape)
    if robot.ego_noise is not None:
        heard += _ego_noise(robot, robot.ego_noise, leg.driving, scenario, frames, rng)
    return Block(limit_peaks(heard).astype(np.float32), float(rate_hz), leg.start_s)


def _emission(
    source: Source, rate_hz: float, duration_s: float, rng: np.random.Generator
) -> FloatArray:
    """What a source sounds over `duration_s`, at unit RMS while sounding.

    Its recording's loop (`sim.recorded`), or a fresh draw of its kind's signal.
    """
    if source.recording is not None:
        return recorded_signal(Path(source.recording), rate_hz, duration_s, rng)
    return SIGNAL_KINDS[source.kind](rate_hz, duration_s, rng)


def _pieces(leg: TimedLeg, frames: int, rate_hz: int) -> list[_Piece]:
    """Cut a leg into the pieces rendered from one pose each.

    A stop is one piece of weight one. A drive has a piece centred every `RENDER_HOP_S`,
    two hops wide, weighted by a raised cosine: at every frame the weights sum to one.
    """
    if not leg.driving:
        return [_Piece(0, frames, leg.pose_at(leg.start_s), np.ones(frames))]
    hop = round(RENDER_HOP_S * rate_hz)
    pieces = []
    for centre in range(0, frames + hop, hop):
        first, last = max(0, centre - hop), min(frames, centre + hop)
        if first >= last:
            continue
        offsets = np.arange(first, last) - centre
        weights = 0.5 + 0.5 * np.cos(math.pi * offsets / hop)
        pieces.append(_Piece(first, last, leg.pose_at(leg.start_s + centre / rate_hz), weights))
    return pieces


def _hear(
    response: Response, signal: FloatArray, history: int, first: int, last: int
) -> FloatArray:
    """What a microphone hears of a signal over frames `first` to `last` of a recording.

    `signal` is the source's emission, already at its level, starting `history` frames
    before the recording so that the response's whole past is there at its first frame.
    """
    start = history + first - response.history_frames
    stop = min(signal.size, history + last + EDGE_FRAMES)
    heard = response.apply(signal[start:stop])
    offset = response.history_frames
    part: FloatArray = heard[offset : offset + last - first]
    return part


def _ego_noise(
    robot: Robot,
    ego: EgoNoise,
    driving: bool,
    scenario: Scenario,
    frames: int,
    rng: np.random.Generator,
) -> FloatArray:
    """The robot's own noise at its two microphones during a leg: (2, frames).

    Its place on the body does not move relative to the microphones, so one direct path
    per microphone holds for the whole leg.
    """
    rate_hz = scenario.sample_rate_hz
    free_field = FreeField(rate_hz, scenario.speed_of_sound_m_s)
    # On the body, at the pair's height: only the offset in the plane tells them apart.
    mics_m = np.column_stack([np.array(robot.mics_m), np.zeros(2)])
    responses = free_field.responses((ego.x_m, ego.y_m, 0.0), mics_m)
    history = max(response.history_frames for response in responses)
    duration_s = (history + frames + EDGE_FRAMES) / rate_hz
    noise = _rms(ego.fan_level_dbfs) * fan_hum(rate_hz, duration_s, rng, ego.fan_blade_pass_hz)
    if driving:
        noise += _rms(ego.motor_level_dbfs) * motor_noise(rate_hz, duration_s, rng)
    return np.stack([_hear(response, noise, history, 0, frames) for response in responses])


def _rms(level_dbfs: float) -> float:
    """The RMS amplitude, in full-scale units, of a level in dBFS (AES17, as `PointSource`)."""
    return math.sqrt(FULL_SCALE_SINE_POWER) * math.pow(10.0, level_dbfs / 20.0)
