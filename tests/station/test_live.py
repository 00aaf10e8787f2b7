"""A robot feeds a running station; a console follows the map; the map is the replay's."""

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import jsonschema
import numpy as np
import pytest
from station_harness import (
    SOURCE_M,
    Console,
    RecordedRobot,
    Station,
    create_session,
    feed,
    observation_batch,
    running_station,
    upload_map,
    wait_fused,
)

from earshot.audio.bundle import open_bundle
from earshot.fusion.candidates import candidate_cells
from earshot.params import Parameters
from earshot.replay import replay
from earshot.station.frames import FLAG_CANDIDATE, FLAG_TRIANGULATED


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    with running_station(tmp_path_factory.mktemp("live")) as running:
        yield running


@pytest.fixture(scope="module")
def client(station: Station) -> Iterator[httpx.Client]:
    with station.client() as opened:
        yield opened


@pytest.fixture(scope="module")
def mission(
    station: Station, client: httpx.Client, example_robot: RecordedRobot, example_bundle: Path
) -> dict[str, Any]:
    """A session with the example's LADAR map, fed while a console watches."""
    session_id = create_session(client)
    assert upload_map(client, session_id, example_bundle).status_code == 200
    wait_fused(client, session_id)
    console = Console(station, session_id)
    hello = console.until("hello")
    first = console.until("snapshot")
    answers = feed(client, session_id, example_robot, batch=4)
    console.drain()
    console.close()
    return {
        "id": session_id,
        "hello": hello,
        "first_snapshot": first,
        "console": console,
        "answers": answers,
    }


def test_hello_then_snapshot_then_deltas(mission: dict[str, Any]) -> None:
    console: Console = mission["console"]
    kinds = [message["type"] for message in console.json]
    assert kinds[:2] == ["hello", "snapshot"]
    hello = mission["hello"]
    assert hello["session"]["id"] == mission["id"]
    assert hello["grid"] == {
        "origin_x_m": -1.0,
        "origin_y_m": -1.0,
        "cell_m": 0.05,
        "width": 200,
        "height": 160,
    }
    assert hello["map"]["image_url"].endswith("/map/image")
    assert hello["parameters"] == Parameters().model_dump(mode="json")
    assert hello["trails"] == {}
    assert console.snapshots == 1
    assert console.deltas >= 4
    assert console.gaps == 0
    assert {"robot", "rays", "victims"} <= set(kinds)


def test_a_console_opened_later_gets_the_robots_trail(
    station: Station, mission: dict[str, Any], example_robot: RecordedRobot
) -> None:
    console = Console(station, mission["id"])
    hello = console.until("hello")
    console.close()
    (points,) = hello["trails"].values()
    poses = example_robot.poses
    assert points[-1]["t_s"] == poses[-1]["t_s"]
    assert points[0]["t_s"] == poses[0]["t_s"]
    assert len(points) >= 4
    for point in points:
        assert {"t_s", "x_m", "y_m", "yaw_rad"} == set(point)


def test_the_consoles_map_is_the_replays_map(mission: dict[str, Any], example_bundle: Path) -> None:
    params = Parameters()
    expected = replay(open_bundle(example_bundle), params).fusion.layers
    planes = mission["console"].planes
    np.testing.assert_array_equal(planes["value"], expected.value)
    np.testing.assert_array_equal(planes["touches"], expected.touches)
    np.testing.assert_array_equal(planes["hits"], expected.hits)
    np.testing.assert_array_equal(planes["sector_id"], expected.sector_id)
    flags = expected.triangulated * FLAG_TRIANGULATED
    flags |= candidate_cells(expected, params) * FLAG_CANDIDATE
    np.testing.assert_array_equal(planes["flags"], flags)


def test_the_candidate_is_where_the_source_is(
    client: httpx.Client, mission: dict[str, Any], example_bundle: Path
) -> None:
    victims = client.get(f"/api/sessions/{mission['id']}/victims").json()["victims"]
    (victim,) = victims
    assert math.hypot(victim["x_m"] - SOURCE_M[0], victim["y_m"] - SOURCE_M[1]) <= 0.3
    assert victim["status"] == "candidate"
    assert victim["robots"] == ["r1"]
    (expected,) = replay(open_bundle(example_bundle), Parameters()).candidates
    assert victim["x_m"] == round(expected.region.x_m, 4)
    assert victim["y_m"] == round(expected.region.y_m, 4)
    assert mission["console"].json[-1]["type"] in {"victims", "robot", "rays"}


def test_every_batch_was_stored_once(client: httpx.Client, mission: dict[str, Any]) -> None:
    receipts = [answer.json() for answer in mission["answers"]]
    assert all(r["stored"] and not r["duplicate"] for r in receipts)
    assert sum(r["measurements"] for r in receipts) == 32
    session = client.get(f"/api/sessions/{mission['id']}").json()
    assert session["fusion"]["measurements"] == 32
    (robot,) = client.get(f"/api/sessions/{mission['id']}/robots").json()["robots"]
    assert robot["batches"] == len(receipts)
    assert robot["missing_batches"] == 0
    assert robot["last_pose"] == {"t_s": 23.0, "x_m": 3.5, "y_m": 3.0, "yaw_rad": 0.1}


def test_a_resent_batch_is_accepted_once(
    client: httpx.Client, mission: dict[str, Any], example_robot: RecordedRobot
) -> None:
    session_id = mission["id"]
    before = client.get(f"/api/sessions/{session_id}/victims").json()
    resent = client.post(
        f"/api/sessions/{session_id}/robots/r1/observations",
        json=observation_batch(example_robot, 1, example_robot.observations[:4]),
    )
    assert resent.status_code == 200
    assert resent.json() == {
        "seq": 1,
        "stored": True,
        "duplicate": True,
        "waiting": False,
        "measurements": 0,
        "unposed": 0,
        "released": 0,
    }
    again = client.post(
        f"/api/sessions/{session_id}/robots/r1/poses",
        json={"seq": 0, "poses": example_robot.poses},
    )
    assert again.json()["duplicate"] is True
    assert client.get(f"/api/sessions/{session_id}").json()["fusion"]["measurements"] == 32
    assert client.get(f"/api/sessions/{session_id}/victims").json() == before


def test_a_parameter_change_refuses_and_pushes_a_snapshot(
    station: Station, client: httpx.Client, mission: dict[str, Any]
) -> None:
    session_id = mission["id"]
    console = Console(station, session_id)
    console.until("snapshot")
    changed = client.patch(
        f"/api/sessions/{session_id}/params",
        json={"touch_min": 5},
        headers={"X-Operator": "alice"},
    )
    assert changed.status_code == 200, changed.text
    assert changed.json()["who"] == "alice"
    assert console.until("parameters")["parameters"]["touch_min"] == 5
    snapshot = console.until("snapshot")
    assert snapshot["parameters"]["touch_min"] == 5
    assert snapshot["victims"] == []  # four poses cannot pass a five-pose touch filter
    assert not (console.planes["flags"] & FLAG_CANDIDATE).any()
    wait_fused(client, session_id)
    assert client.get(f"/api/sessions/{session_id}/victims").json() == {"victims": []}
    restored = client.patch(f"/api/sessions/{session_id}/params", json={"touch_min": 2})
    assert restored.status_code == 200
    snapshot = console.until("snapshot")
    (victim,) = snapshot["victims"]
    assert math.hypot(victim["x_m"] - SOURCE_M[0], victim["y_m"] - SOURCE_M[1]) <= 0.3
    console.close()


def test_rapid_changes_coalesce_into_the_last(
    station: Station, client: httpx.Client, mission: dict[str, Any]
) -> None:
    session_id = mission["id"]
    console = Console(station, session_id)
    console.until("snapshot")
    ranges = [3.0 + 0.1 * step for step in range(10)]
    for reliable_range_m in ranges:
        answer = client.patch(
            f"/api/sessions/{session_id}/params", json={"reliable_range_m": reliable_range_m}
        )
        assert answer.status_code == 200
    wait_fused(client, session_id)
    console.drain(0.5)
    snapshots = [m for m in console.json if m["type"] == "snapshot"][1:]
    assert 1 <= len(snapshots) < len(ranges)
    assert snapshots[-1]["parameters"]["reliable_range_m"] == ranges[-1]
    changes = client.get(f"/api/sessions/{session_id}/params").json()
    assert changes["parameters"]["reliable_range_m"] == ranges[-1]
    assert client.patch(f"/api/sessions/{session_id}/params", json={"reliable_range_m": 5.0})
    wait_fused(client, session_id)
    console.close()


def test_a_console_that_asks_gets_a_fresh_snapshot(
    station: Station, mission: dict[str, Any]
) -> None:
    console = Console(station, mission["id"])
    first = console.until("snapshot")
    console.socket.send('{"type": "resync"}')
    again = console.until("snapshot")
    assert again["seq"] == first["seq"]
    console.socket.send('{"type": "what"}')
    assert "resync" in console.until("error")["detail"]
    console.close()


def test_every_message_matches_the_committed_schema(
    mission: dict[str, Any], repo_root: Path
) -> None:
    schema = json.loads((repo_root / "shared-schema" / "station-messages.schema.json").read_text())
    validator = jsonschema.Draft202012Validator(schema)
    messages = mission["console"].json
    assert {m["type"] for m in messages} >= {"hello", "snapshot", "robot", "rays", "victims"}
    for message in messages:
        validator.validate(message)


def test_an_unknown_session_is_refused_on_the_socket(station: Station) -> None:
    console = Console(station, 999)
    assert console.until("error")["detail"] == "no session 999"
    console.close()
