import json
import math
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import soundfile

from earshot.audio.bundle import open_bundle
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.sectors import SectorMap
from earshot.params import Parameters

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]

SOURCE_M = (5.2, 3.9)


def lines(stdout: str) -> list[dict]:
    return [json.loads(line) for line in stdout.splitlines()]


def test_help_lists_every_command(run_earshot: RunEarshot) -> None:
    result = run_earshot("--help")
    assert result.returncode == 0
    for command in ("bearings", "demo", "params", "schema"):
        assert command in result.stdout


def test_each_recording_of_the_example_points_at_the_source(
    run_earshot: RunEarshot, example_bundle: Path
) -> None:
    result = run_earshot("bearings", example_bundle, "--per-recording")
    assert result.returncode == 0, result.stderr
    records = lines(result.stdout)
    bundle = open_bundle(example_bundle)
    robot = bundle.robots[0]
    assert [r["file"] for r in records] == [rec.name for rec in robot.recordings]
    geometry = PairGeometry.from_mics(robot.mics_m, 48000.0, bundle.speed_of_sound_m_s)
    sectors = SectorMap(geometry, Parameters().sector_width_rad)
    for record in records:
        pose = robot.poses.at(record["t_s"])
        assert pose is not None
        true_direction = math.atan2(SOURCE_M[1] - pose.y_m, SOURCE_M[0] - pose.x_m) - pose.yaw_rad
        true_sector = sectors.sector_of_lag(geometry.lag_samples_of_direction(true_direction))
        best = record["peaks"][0]
        assert abs(best["sector"] - true_sector.index) <= 1, record
        heard = sectors.sector_of_lag(best["lag_s"] * 48000.0)
        assert heard.index == best["sector"]
        # The zone's two halves are mirror images about the pair's axis (robot y).
        assert math.sin(best["angle_rad"]) == pytest.approx(
            math.sin(best["mirror_angle_rad"]), abs=1e-4
        )
        assert math.cos(best["angle_rad"]) == pytest.approx(
            -math.cos(best["mirror_angle_rad"]), abs=1e-4
        )


def test_per_window_lines_have_the_documented_shape(
    run_earshot: RunEarshot, example_bundle: Path
) -> None:
    result = run_earshot("bearings", example_bundle)
    assert result.returncode == 0, result.stderr
    records = lines(result.stdout)
    assert len(records) == 4 * 8  # four 2 s recordings of 0.25 s windows
    assert records[0]["t_s"] == pytest.approx(0.125)
    assert records[8]["t_s"] == pytest.approx(7.125)
    for record in records:
        assert set(record) == {"robot", "t_s", "energy_dbfs", "peaks"}
        assert record["robot"] == "r1"
        scores = [p["score"] for p in record["peaks"]]
        assert scores == sorted(scores, reverse=True)
        for peak in record["peaks"]:
            assert abs(peak["lag_s"]) <= 0.2 / 343.0
            assert {"lag_s", "angle_rad", "score"} <= set(peak)
    assert sum(bool(r["peaks"]) for r in records) >= 16


def write_silent_copy(example_bundle: Path, directory: Path, seconds_outside: float) -> Path:
    shutil.copytree(example_bundle, directory)
    silence = np.zeros((96000, 2), dtype=np.float32)
    soundfile.write(directory / "r1_000.wav", silence, 48000, subtype="PCM_16")
    index = json.loads((directory / "session.json").read_text())
    index["robots"][0]["recordings"][3]["start_s"] = 21.0 + seconds_outside
    (directory / "session.json").write_text(json.dumps(index))
    return directory


def test_silent_windows_have_no_peaks_and_skipped_audio_is_reported(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    bundle = write_silent_copy(example_bundle, tmp_path / "b", seconds_outside=0.5)
    result = run_earshot("bearings", bundle)
    assert result.returncode == 0, result.stderr
    records = lines(result.stdout)
    assert all(r["peaks"] == [] for r in records[:8])
    assert all(r["energy_dbfs"] < -100 for r in records[:8])
    assert "r1_003.wav: 0.50 s outside r1's pose table skipped" in result.stderr
    # The pose table ends at 23 s: 1.5 s of r1_003 remain, 6 whole windows from 21.5 s on.
    assert [r["t_s"] for r in records[24:]] == pytest.approx([21.625 + 0.25 * i for i in range(6)])
    assert len(records) == 8 + 8 + 8 + 6


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda d: (d / "session.json").unlink(), "session.json"),
        (lambda d: (d / "session.json").write_text("{ not json"), "session.json"),
        (
            lambda d: (d / "session.json").write_text(
                (d / "session.json").read_text().replace("earshot-session/1", "earshot-session/9")
            ),
            "earshot-session/9",
        ),
        (lambda d: (d / "r1_poses.csv").write_text("t,x,y,yaw\n0,0,0,0\n"), "r1_poses.csv"),
        (
            lambda d: soundfile.write(d / "r1_002.wav", np.zeros((100, 3)), 48000),
            "r1_002.wav",
        ),
        (lambda d: (d / "r1_003.wav").write_bytes(b"RIFF nonsense"), "r1_003.wav"),
    ],
)
def test_bad_bundles_exit_2_with_one_line_and_print_nothing(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path, damage, message: str
) -> None:
    bundle = tmp_path / "bad"
    shutil.copytree(example_bundle, bundle)
    damage(bundle)
    result = run_earshot("bearings", bundle)
    assert result.returncode == 2
    assert result.stdout == ""
    assert len(result.stderr.strip().splitlines()) == 1
    assert message in result.stderr


def test_missing_bundle_directory(run_earshot: RunEarshot, tmp_path: Path) -> None:
    result = run_earshot("bearings", tmp_path / "nowhere")
    assert result.returncode == 2
    assert "nowhere" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_set_overrides_and_their_errors(run_earshot: RunEarshot, example_bundle: Path) -> None:
    quiet = run_earshot("bearings", example_bundle, "--set", "energy_threshold_dbfs=-5")
    assert quiet.returncode == 0
    assert all(r["peaks"] == [] for r in lines(quiet.stdout))
    unknown = run_earshot("bearings", example_bundle, "--set", "threshold=3")
    assert unknown.returncode == 2
    assert "unknown parameter 'threshold'" in unknown.stderr
    assert "energy_threshold_dbfs" in unknown.stderr
    out_of_range = run_earshot("bearings", example_bundle, "--set", "window_s=99")
    assert out_of_range.returncode == 2
    assert "window_s" in out_of_range.stderr
    assert "le 10.0" in out_of_range.stderr
    assert out_of_range.stdout == ""


def test_params_lists_every_parameter_with_unit_and_range(run_earshot: RunEarshot) -> None:
    result = run_earshot("params")
    assert result.returncode == 0
    listed = [line.split(" = ")[0] for line in result.stdout.splitlines()]
    assert listed == list(Parameters.model_fields)
    assert "energy_threshold_dbfs = -60.0 dBFS [ge -160.0, le 0.0]" in result.stdout


def test_schema_check_passes_on_the_repository(run_earshot: RunEarshot) -> None:
    result = run_earshot("schema")
    assert result.returncode == 0, result.stderr


def test_schema_check_fails_on_a_stale_directory(run_earshot: RunEarshot, tmp_path: Path) -> None:
    result = run_earshot("schema", "--directory", tmp_path)
    assert result.returncode == 2
    assert "session.schema.json" in result.stderr
