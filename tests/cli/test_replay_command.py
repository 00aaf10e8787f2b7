import json
import math
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import jsonschema
import pytest

from earshot.params import Parameters

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]


@pytest.mark.parametrize("model", ["paper", "log-odds", "soft"])
def test_example_bundle_replays_to_its_source(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path, repo_root: Path, model: str
) -> None:
    export = tmp_path / "victims.json"
    result = run_earshot(
        "replay", example_bundle, "--export", export, "--set", f"sensor_model={model}"
    )
    assert result.returncode == 0, result.stderr
    document = json.loads(export.read_text())
    schema = json.loads((repo_root / "shared-schema" / "victims.schema.json").read_text())
    jsonschema.validate(document, schema)
    assert document["format"] == "earshot-victims/1"
    assert document["session"] == "example"
    assert set(document["parameters"]) == set(Parameters.model_fields)
    assert document["parameters"]["sensor_model"] == model
    victims = document["victims"]
    distances = [math.hypot(v["x_m"] - 5.2, v["y_m"] - 3.9) for v in victims]
    assert min(distances) <= 0.3
    best = victims[distances.index(min(distances))]
    assert best["status"] == "candidate"
    assert best["robots"] == ["r1"]
    assert best["observations"] >= 4
    assert 0.0 <= best["first_heard_s"] <= best["last_heard_s"] <= 23.0
    assert 0.0 < best["confidence"] <= 1.0
    if model == Parameters().sensor_model:  # the others are reported whatever they score
        assert len(victims) == 1


def test_replay_refuses_bad_parameters_and_writes_nothing(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    export = tmp_path / "victims.json"
    export.write_text("earlier export")
    for bad in ("no_such=1", "reliable_range_m=-2", "sensor_model=magic"):
        result = run_earshot("replay", example_bundle, "--export", export, "--set", bad)
        assert result.returncode == 2
        assert len(result.stderr.strip().splitlines()) == 1
        assert export.read_text() == "earlier export"
    listing = run_earshot("replay", example_bundle, "--export", export, "--set", "no_such=1")
    assert "touch_min" in listing.stderr


def test_replay_of_a_bad_bundle_exits_2_and_keeps_the_old_export(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    bundle = tmp_path / "bad"
    shutil.copytree(example_bundle, bundle)
    (bundle / "r1_poses.csv").write_text("t_s,x_m,y_m,yaw_rad\n0,1,1,0\n1,1,x,0\n")
    export = tmp_path / "victims.json"
    export.write_text("earlier export")
    result = run_earshot("replay", bundle, "--export", export)
    assert result.returncode == 2
    assert "r1_poses.csv" in result.stderr
    assert "line 3" in result.stderr
    assert export.read_text() == "earlier export"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad", "victims.json"]


def test_replay_refuses_an_export_path_in_a_missing_directory(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    result = run_earshot("replay", example_bundle, "--export", tmp_path / "nowhere" / "v.json")
    assert result.returncode == 2
    assert "cannot write the export" in result.stderr
