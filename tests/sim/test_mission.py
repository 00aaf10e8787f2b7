import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import soundfile
import yaml

from earshot.audio.bundle import open_bundle
from earshot.maps import read_ros_map
from earshot.sim.ladar import arena_map
from earshot.sim.mission import render_scenario, simulate_command, simulate_to_bundle
from earshot.sim.rooms import reverberant_room
from earshot.sim.scenario import Scenario, ScenarioError, load_scenario
from earshot.sim.truth import TRUTH_FILE, read_truth

RATE_HZ = 48000
C_M_S = 343.0


def scenario(**changes: Any) -> Scenario:
    """A quiet free-field room with one broadband source and one robot at two stops."""
    document: dict[str, Any] = {
        "name": "test",
        "seed": 5,
        "room": {"size_m": [6.0, 5.0]},
        "noise": {"floor_dbfs": -140.0},
        "sources": [{"id": "n1", "kind": "broadband", "x_m": 4.0, "y_m": 3.0, "level_dbfs": -30}],
        "robots": [
            {
                "id": "r1",
                "mic_spacing_m": 0.2,
                "route": [
                    {"stop": {"x_m": 2.0, "y_m": 3.0, "yaw_rad": 0.0, "listen_s": 0.5}},
                    {"stop": {"x_m": 1.5, "y_m": 1.0, "yaw_rad": 2.0, "listen_s": 0.5}},
                ],
            }
        ],
    }
    document.update(changes)
    return Scenario.model_validate(document)


def lag_samples(first: np.ndarray, second: np.ndarray, upsampling: int = 64) -> float:
    """How much later `second` hears than `first`, in samples: PHAT, upsampled peak."""
    size = 2 * first.size
    cross = np.fft.rfft(second, size) * np.conj(np.fft.rfft(first, size))
    cross /= np.maximum(np.abs(cross), 1e-20)
    fine = np.fft.irfft(cross, size * upsampling)
    search = 40 * upsampling
    window = np.concatenate([fine[-search:], fine[: search + 1]])
    return (int(np.argmax(window)) - search) / upsampling


def expected_lag(source_m: tuple[float, float], mics_m: np.ndarray) -> float:
    r0, r1 = (math.dist(source_m, tuple(mic)) for mic in mics_m)
    return (r1 - r0) / C_M_S * RATE_HZ


def mics_at(x_m: float, y_m: float, yaw_rad: float, spacing_m: float) -> np.ndarray:
    left = np.array([-math.sin(yaw_rad), math.cos(yaw_rad)]) * spacing_m / 2
    centre = np.array([x_m, y_m])
    return np.array([centre + left, centre - left])


def dbfs(samples: np.ndarray) -> float:
    return 10 * math.log10(float(np.mean(np.asarray(samples, dtype=np.float64) ** 2)) / 0.5)


def test_a_simulated_suite_bundle_opens_and_its_truth_matches(
    repo_root: Path, tmp_path: Path
) -> None:
    path = repo_root / "tests" / "scenarios" / "ff-voice-centre.yaml"
    out = tmp_path / "bundle"
    lines = simulate_command(path, out)
    assert len(lines) == 3
    assert "ff-voice-centre" in lines[0]
    assert "free field" in lines[0]
    source = load_scenario(path)
    bundle = open_bundle(out)
    assert bundle.name == "ff-voice-centre"
    assert bundle.map_path is None
    assert bundle.skipped_s == 0
    (robot,) = bundle.robots
    assert robot.mics_m == ((0.0, 0.1), (0.0, -0.1))
    assert len(robot.recordings) == len(source.robots[0].route)
    for recording in robot.recordings:
        assert recording.sample_rate_hz == RATE_HZ
        assert recording.frames == 2 * RATE_HZ
        assert recording.channels == 2
    assert TRUTH_FILE not in (out / "session.json").read_text()
    truth = read_truth(out / TRUTH_FILE)
    assert truth.format == "earshot-truth/1"
    assert truth.scenario == "ff-voice-centre"
    assert truth.tier == "free-field"
    assert [(s.id, s.kind, s.x_m, s.y_m, s.level_dbfs) for s in truth.sources] == [
        (s.id, s.kind, s.x_m, s.y_m, s.level_dbfs) for s in source.sources
    ]
    (poses,) = truth.robots
    assert poses.id == "r1"
    table = robot.poses
    assert len(table) == len(poses.poses)
    for column in ("t_s", "x_m", "y_m", "yaw_rad"):
        values = [getattr(pose, column) for pose in poses.poses]
        np.testing.assert_allclose(getattr(table, column), values, atol=1e-6)
    for stop, recording in zip(source.robots[0].route, robot.recordings, strict=True):
        assert stop.stop is not None
        pose = table.at(recording.start_s + 1.0)
        assert pose is not None
        assert (pose.x_m, pose.y_m) == pytest.approx((stop.stop.x_m, stop.stop.y_m))


def test_simulate_refuses_to_write_over_anything(repo_root: Path, tmp_path: Path) -> None:
    path = repo_root / "tests" / "scenarios" / "snr-knocking-minus8.yaml"
    out = tmp_path / "bundle"
    simulate_command(path, out)
    before = {entry.name: entry.stat().st_mtime_ns for entry in out.iterdir()}
    with pytest.raises(FileExistsError, match="not an empty directory"):
        simulate_command(path, out)
    assert {entry.name: entry.stat().st_mtime_ns for entry in out.iterdir()} == before
    stray = tmp_path / "notes"
    stray.mkdir()
    (stray / "todo.txt").write_text("x")
    with pytest.raises(FileExistsError):
        simulate_command(path, stray)
    assert [entry.name for entry in stray.iterdir()] == ["todo.txt"]
    empty = tmp_path / "empty"
    empty.mkdir()
    simulate_command(path, empty)
    assert (empty / "session.json").is_file()


def test_a_bad_scenario_writes_nothing(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\n")
    with pytest.raises(ScenarioError, match="room: Field required"):
        simulate_command(path, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_rendering_is_deterministic() -> None:
    first, second = render_scenario(scenario()), render_scenario(scenario())
    for one, other in zip(first.tracks[0].recordings, second.tracks[0].recordings, strict=True):
        assert np.array_equal(one.samples, other.samples)
    reseeded = render_scenario(scenario(seed=6))
    assert not np.array_equal(
        reseeded.tracks[0].recordings[0].samples, first.tracks[0].recordings[0].samples
    )


def test_a_stop_hears_the_geometric_delay_and_the_1_over_r_level() -> None:
    mission = render_scenario(scenario())
    stops = [((2.0, 3.0, 0.0)), ((1.5, 1.0, 2.0))]
    for (x_m, y_m, yaw_rad), block in zip(stops, mission.tracks[0].recordings, strict=True):
        mics = mics_at(x_m, y_m, yaw_rad, 0.2)
        measured = lag_samples(block.samples[0], block.samples[1])
        assert measured == pytest.approx(expected_lag((4.0, 3.0), mics), abs=0.05)
        range_m = math.dist((x_m, y_m), (4.0, 3.0))
        assert dbfs(block.samples[0]) == pytest.approx(-30 - 20 * math.log10(range_m), abs=0.3)
    assert mission.tracks[0].recordings[1].start_s > mission.tracks[0].recordings[0].end_s


def test_the_noise_floor_has_its_level() -> None:
    empty = render_scenario(scenario(sources=[], noise={"floor_dbfs": -60.0}))
    samples = empty.tracks[0].recordings[0].samples
    assert dbfs(samples[0]) == pytest.approx(-60.0, abs=0.1)
    assert abs(np.corrcoef(samples)[0, 1]) < 0.01


def test_ego_noise_comes_from_the_body_and_is_louder_while_driving() -> None:
    robot = {
        "id": "r1",
        "mic_spacing_m": 0.2,
        "ego_noise": {
            "x_m": -0.18,
            "y_m": -0.08,
            "fan_level_dbfs": -60.0,
            "motor_level_dbfs": -45.0,
        },
        "route": [
            {"stop": {"x_m": 2.0, "y_m": 2.0, "yaw_rad": 0.7, "listen_s": 0.5}},
            {"drive": {"waypoints_m": [[2.0, 3.0], [2.0, 3.6]], "speed_m_s": 0.5}},
        ],
    }
    mission = render_scenario(scenario(sources=[], robots=[robot]))
    stopped, driving = mission.tracks[0].recordings
    body_lag = expected_lag((-0.18, -0.08), np.array([[0.0, 0.1], [0.0, -0.1]]))
    assert body_lag < -10  # behind and to the right: the right-hand mic 1 hears it first
    for block in (stopped, driving):
        assert lag_samples(block.samples[0], block.samples[1]) == pytest.approx(body_lag, abs=0.1)
    fan_range_m = math.dist((-0.18, -0.08), (0.0, 0.1))
    assert dbfs(stopped.samples[0]) == pytest.approx(-60 - 20 * math.log10(fan_range_m), abs=0.5)
    assert dbfs(driving.samples[0]) > dbfs(stopped.samples[0]) + 10


def test_a_listening_drive_follows_its_path() -> None:
    robot = {
        "id": "r1",
        "mic_spacing_m": 0.2,
        "turn_rate_rad_s": 1.0,
        "route": [
            {"drive": {"waypoints_m": [[1.0, 1.0], [1.0, 2.0], [2.0, 2.0]], "speed_m_s": 0.5}}
        ],
    }
    mission = render_scenario(scenario(robots=[robot]))
    (track,) = mission.tracks
    (block,) = track.recordings
    turn_s = math.pi / 2
    assert block.duration_s == pytest.approx(2 * 2.0 + turn_s, abs=1 / RATE_HZ)
    times_s = [row.t_s for row in track.poses]
    assert times_s[0] == block.start_s
    assert times_s[-1] == pytest.approx(block.end_s)
    assert max(np.diff(times_s)) <= 0.1 + 1e-9
    first, last = track.poses[0].pose, track.poses[-1].pose
    assert (first.x_m, first.y_m, first.yaw_rad) == pytest.approx((1.0, 1.0, math.pi / 2))
    assert (last.x_m, last.y_m, last.yaw_rad) == pytest.approx((2.0, 2.0, 0.0))
    corner = [row.pose for row in track.poses if 2.0 < row.t_s - block.start_s < 2.0 + turn_s]
    assert all((pose.x_m, pose.y_m) == pytest.approx((1.0, 2.0)) for pose in corner)
    # The delay glides with the robot: over the first and the last quarter second it is
    # the geometry's at the robot's mean pose then.
    span = round(0.25 * RATE_HZ)
    for part, pose in (
        (block.samples[:, :span], (1.0, 1.0625, math.pi / 2)),
        (block.samples[:, -span:], (1.9375, 2.0, 0.0)),
    ):
        lag = expected_lag((4.0, 3.0), mics_at(*pose, 0.2))
        assert lag_samples(part[0], part[1]) == pytest.approx(lag, abs=0.3)


def schroeder_t30_s(impulse_response: np.ndarray, rate_hz: float) -> float:
    """RT60 from the -5 to -35 dB slope of the Schroeder curve (least squares)."""
    energy = np.cumsum(impulse_response[::-1] ** 2)[::-1]
    curve_db = 10 * np.log10(energy / energy[0])
    inside = (curve_db <= -5) & (curve_db >= -35)
    t_s = np.flatnonzero(inside) / rate_hz
    slope, _ = np.polyfit(t_s, curve_db[inside], 1)
    return float(-60 / slope)


def test_a_reverberant_room_has_its_rt60(tmp_path: Path) -> None:
    room = reverberant_room((5.0, 4.0), 2.5, 0.5, RATE_HZ, C_M_S)
    # A victim on the floor, heard by a pair higher up: the direct path runs in space.
    (response,) = room.responses((1.2, 2.8, 0.1), np.array([[3.9, 1.1, 0.9]]))
    assert schroeder_t30_s(response.samples, RATE_HZ) == pytest.approx(0.5, rel=0.3)
    # The direct sound arrives first, at r/c after emission, with the free field's 1/r.
    range_m = math.dist((1.2, 2.8, 0.1), (3.9, 1.1, 0.9))
    arrival = round(range_m / C_M_S * RATE_HZ)
    before = response.samples[: arrival - 40]  # pyroomacoustics' sinc spans ±40 samples
    assert np.all(np.abs(before) < 0.02 / range_m)
    direct = response.samples[arrival - 4 : arrival + 5]
    assert math.sqrt(float(np.sum(direct**2))) == pytest.approx(1 / range_m, rel=0.05)
    reverberant = scenario(room={"size_m": [5.0, 4.0], "rt60_s": 0.5})
    simulate_to_bundle(reverberant, tmp_path / "bundle")
    bundle = open_bundle(tmp_path / "bundle")
    assert [recording.name for recording in bundle.robots[0].recordings] == [
        "r1_000.wav",
        "r1_001.wav",
    ]
    samples, _ = soundfile.read(bundle.robots[0].recordings[1].file)
    # The room adds its reverberant field to the direct sound: louder than the free field.
    free = render_scenario(scenario(room={"size_m": [5.0, 4.0]})).tracks[0].recordings[1]
    assert dbfs(samples[:, 0]) > dbfs(free.samples[0]) + 3


def test_a_room_too_big_for_its_rt60_is_a_scenario_error(tmp_path: Path) -> None:
    path = tmp_path / "dead.yaml"
    document = scenario(room={"size_m": [10.0, 8.0], "height_m": 3.0, "rt60_s": 0.1})
    path.write_text(yaml.safe_dump(document.model_dump(mode="json")))
    with pytest.raises(ScenarioError, match="cannot reverberate") as raised:
        simulate_command(path, tmp_path / "out")
    assert raised.value.path == "room.rt60_s"
    assert not (tmp_path / "out").exists()


def test_a_ladar_map_goes_into_the_bundle(tmp_path: Path) -> None:
    walled = scenario(
        room={
            "size_m": [6.0, 5.0],
            "ladar_map": True,
            "walls": [{"from_m": [3, 0], "to_m": [3, 2]}],
        }
    )
    written = simulate_to_bundle(walled, tmp_path / "bundle")
    assert {path.name for path in written} >= {"map.yaml", "map.pgm", "truth.json"}
    assert all(path.is_file() for path in written)
    bundle = open_bundle(tmp_path / "bundle")
    assert bundle.map_path is not None
    expected = arena_map(walled.room)
    assert np.array_equal(read_ros_map(bundle.map_path).occupancy, expected.occupancy)
