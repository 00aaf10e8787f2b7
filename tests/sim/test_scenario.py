import itertools
import json
import math
import typing
from pathlib import Path

import jsonschema
import pytest
import yaml

from earshot.sim.scenario import Scenario, ScenarioError, SourceKind, load_scenario
from earshot.sim.signals import SIGNAL_KINDS

TIERS = {
    "free-field",
    "low-snr",
    "reverberant",
    "multi-source",
    "spacing",
    "ego-noise",
    "similar-headings",
    "sample-rate",
}

MINIMAL = """\
name: minimal
room: {size_m: [6.0, 4.0]}
noise: {floor_dbfs: -70}
sources:
  - {id: v1, kind: voice, x_m: 4.0, y_m: 2.0, level_dbfs: -30}
robots:
  - id: r1
    mic_spacing_m: 0.2
    route:
      - stop: {x_m: 1.0, y_m: 1.0, yaw_rad: 0.3}
"""


def suite_files(repo_root: Path) -> list[Path]:
    return sorted((repo_root / "tests" / "scenarios").glob("*.yaml"))


@pytest.fixture(scope="module")
def suite(repo_root: Path) -> list[Scenario]:
    return [load_scenario(path) for path in suite_files(repo_root)]


def test_the_suite_has_every_tier(suite: list[Scenario]) -> None:
    assert len(suite) >= 20
    assert {scenario.tier for scenario in suite} == TIERS
    assert len({scenario.name for scenario in suite}) == len(suite)


def test_suite_file_names_are_scenario_names(repo_root: Path) -> None:
    for path in suite_files(repo_root):
        assert load_scenario(path).name == path.stem


def test_the_suite_covers_what_it_must(suite: list[Scenario]) -> None:
    assert any(s.noise.snr_db == -8.0 for s in suite)
    assert {0.1, 0.2} <= {robot.mic_spacing_m for s in suite for robot in s.robots}
    reverberation_s = [s.room.rt60_s for s in suite if s.room.rt60_s > 0]
    assert min(reverberation_s) <= 0.3
    assert max(reverberation_s) >= 0.8
    assert all(0.3 <= rt60_s <= 0.8 for rt60_s in reverberation_s)
    assert {len(s.sources) for s in suite} >= {2, 3, 4}
    assert {16000, 44100, 48000} <= {s.sample_rate_hz for s in suite}
    assert any(robot.ego_noise is not None for s in suite for robot in s.robots)
    assert any(leg.drive is not None for s in suite for robot in s.robots for leg in robot.route)


def test_the_suite_is_laid_out_like_an_arena(suite: list[Scenario]) -> None:
    for scenario in suite:
        size_x_m, size_y_m = scenario.room.size_m
        assert size_x_m <= 10.0
        assert size_y_m <= 8.0
        places = [(source.x_m, source.y_m) for source in scenario.sources]
        for x_m, y_m in places:
            assert 1.0 <= x_m <= size_x_m - 1.0, scenario.name
            assert 1.0 <= y_m <= size_y_m - 1.0, scenario.name
        for first, second in itertools.combinations(places, 2):
            assert math.dist(first, second) >= 1.5, scenario.name
        for robot in scenario.robots:
            stops = [leg.stop for leg in robot.route if leg.stop is not None]
            assert 4 <= len(stops) <= 8, scenario.name
            assert all(stop.listen_s <= 2.0 for stop in stops)
            for stop in stops:
                ranges_m = [math.dist((stop.x_m, stop.y_m), place) for place in places]
                assert all(range_m >= 1.0 for range_m in ranges_m), scenario.name
                assert not places or min(ranges_m) <= 5.0, scenario.name


def test_source_kinds_are_the_signal_generators() -> None:
    assert set(typing.get_args(SourceKind)) == set(SIGNAL_KINDS)


def test_the_committed_schema_accepts_the_suite(repo_root: Path) -> None:
    schema = json.loads((repo_root / "shared-schema" / "scenario.schema.json").read_text())
    validator = jsonschema.Draft202012Validator(schema)
    for path in suite_files(repo_root):
        assert validator.is_valid(yaml.safe_load(path.read_text())), path.name


def test_a_json_scenario_is_the_same_as_its_yaml(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(MINIMAL)
    (tmp_path / "s.json").write_text(json.dumps(yaml.safe_load(MINIMAL)))
    from_yaml = load_scenario(tmp_path / "s.yaml")
    assert load_scenario(tmp_path / "s.json") == from_yaml
    assert from_yaml.sample_rate_hz == 48000
    assert from_yaml.speed_of_sound_m_s == 343.0
    assert from_yaml.robots[0].route[0].stop is not None
    assert from_yaml.robots[0].route[0].stop.listen_s == 2.0
    assert from_yaml.robots[0].mics_m == ((0.0, 0.1), (0.0, -0.1))


def edited(change: str, new: str) -> str:
    assert change in MINIMAL
    return MINIMAL.replace(change, new)


BAD = [
    pytest.param("name: [unclosed\n", None, "invalid YAML at line 2", id="bad-yaml"),
    pytest.param("- a\n- list\n", None, "must be a mapping", id="not-a-mapping"),
    pytest.param(
        edited("kind: voice", "kind: trumpet"), "sources[0].kind", "'voice'", id="unknown-kind"
    ),
    pytest.param(
        edited("x_m: 4.0", "x_m: 9.0"), "sources[0]", "not inside the 6 x 4 m room", id="outside"
    ),
    pytest.param(
        edited("level_dbfs: -30", "level_dbfs: 6"),
        "sources[0].level_dbfs",
        "less than or equal to 0",
        id="level-above-full-scale",
    ),
    pytest.param(
        edited("level_dbfs: -30", 'level_dbfs: "-30"'),
        "sources[0].level_dbfs",
        "valid number",
        id="level-as-text",
    ),
    pytest.param(
        edited("yaw_rad: 0.3}", "yaw_rad: 0.3, listen_s: -2}"),
        "robots[0].route[0].stop.listen_s",
        "greater than 0",
        id="negative-listen",
    ),
    pytest.param(
        edited("size_m: [6.0, 4.0]}", "size_m: [6.0, 4.0], rt60_s: -0.5}"),
        "room.rt60_s",
        "greater than or equal to 0",
        id="negative-rt60",
    ),
    pytest.param(
        edited("level_dbfs: -30", "levle_dbfs: -30"),
        "sources[0].level_dbfs",
        "Field required",
        id="misspelt-key-missing",
    ),
    pytest.param(
        edited("noise: {floor_dbfs: -70}", "noise: {floor_dbfs: -70, snr_db: 10}"),
        "noise",
        "exactly one of snr_db and floor_dbfs",
        id="two-noises",
    ),
    pytest.param(
        edited(
            "- stop: {x_m: 1.0, y_m: 1.0, yaw_rad: 0.3}",
            "- stop: {x_m: 1.0, y_m: 1.0, yaw_rad: 0.3}\n"
            "        drive: {waypoints_m: [[1, 1], [2, 1]]}",
        ),
        "robots[0].route[0]",
        "exactly one of stop and drive",
        id="stop-and-drive",
    ),
    pytest.param(
        edited(
            "  - {id: v1, kind: voice, x_m: 4.0, y_m: 2.0, level_dbfs: -30}",
            "  - {id: v1, kind: voice, x_m: 4.0, y_m: 2.0, level_dbfs: -30}\n"
            "  - {id: v1, kind: beeper, x_m: 5.0, y_m: 3.0, level_dbfs: -30}",
        ),
        "sources[1].id",
        "id 'v1' is used twice",
        id="repeated-id",
    ),
    pytest.param(
        edited("x_m: 1.0, y_m: 1.0", "x_m: 3.9, y_m: 2.1"),
        "robots[0].route[0].stop",
        "comes 0.14 m from source 'v1'",
        id="robot-on-the-victim",
    ),
    pytest.param(
        edited(
            "- stop: {x_m: 1.0, y_m: 1.0, yaw_rad: 0.3}",
            "- drive: {waypoints_m: [[1, 1], [1, 3], [7, 3]]}",
        ),
        "robots[0].route[0].drive.waypoints_m[2]",
        "not inside the 6 x 4 m room",
        id="waypoint-outside",
    ),
    pytest.param(
        edited("noise: {floor_dbfs: -70}", "noise: {snr_db: -8}")
        .replace("  - {id: v1, kind: voice, x_m: 4.0, y_m: 2.0, level_dbfs: -30}\n", "")
        .replace("sources:\n", "sources: []\n"),
        "noise.snr_db",
        "needs a source",
        id="snr-without-source",
    ),
    pytest.param(
        edited("level_dbfs: -30}", "level_dbfs: -30, height_m: 2.5}"),
        "sources[0].height_m",
        "source 'v1' at 2.5 m is not below the 2.5 m ceiling",
        id="source-at-the-ceiling",
    ),
    pytest.param(
        edited("level_dbfs: -30}", "level_dbfs: -30, height_m: 0}"),
        "sources[0].height_m",
        "greater than 0",
        id="source-in-the-floor",
    ),
    pytest.param(
        edited("mic_spacing_m: 0.2", "mic_spacing_m: 0.2\n    mic_height_m: 3.0"),
        "robots[0].mic_height_m",
        "robot 'r1''s pair at 3 m is not below the 2.5 m ceiling",
        id="pair-above-the-ceiling",
    ),
    pytest.param(
        edited("mic_spacing_m: 0.2", "mic_spacing_m: 0.2\n    wheels: 4"),
        "robots[0].wheels",
        "Extra inputs are not permitted",
        id="unknown-key",
    ),
]


@pytest.mark.parametrize(("text", "where", "fragment"), BAD)
def test_bad_scenarios_are_refused_naming_file_and_path(
    tmp_path: Path, text: str, where: str | None, fragment: str
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as raised:
        load_scenario(path)
    error = raised.value
    assert error.file == path
    assert error.path == where
    assert fragment in error.problem
    prefix = f"{path}: {where}: " if where else f"{path}: "
    assert str(error).startswith(prefix)
    assert "\n" not in str(error)


def test_bad_json_and_missing_files_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text('{"name": "x",\n "room": }')
    with pytest.raises(ScenarioError, match="invalid JSON at line 2, column 10"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_scenario(tmp_path / "absent.yaml")
