"""REST round trips against a running station, and every bad input answered with a 4xx."""

import json
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from station_harness import (
    RecordedRobot,
    Station,
    create_session,
    observation_batch,
    running_station,
    upload_map,
)

from earshot.params import Parameters


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    with running_station(tmp_path_factory.mktemp("rest")) as running:
        yield running


@pytest.fixture(scope="module")
def client(station: Station) -> Iterator[httpx.Client]:
    with station.client() as opened:
        yield opened


@pytest.fixture
def session(client: httpx.Client) -> int:
    return create_session(client)


def register(client: httpx.Client, session: int, robot: RecordedRobot, rid: str = "r1") -> str:
    base = f"/api/sessions/{session}/robots/{rid}"
    assert client.put(base, json={"mics_m": robot.mics_m}).status_code == 200
    return base


def test_health(client: httpx.Client) -> None:
    answer = client.get("/api/health")
    assert answer.status_code == 200
    assert answer.json()["status"] == "ok"


def test_sessions_round_trip(client: httpx.Client) -> None:
    created = client.post(
        "/api/sessions",
        json={"name": "yellow arena", "settings": {"team": "Resko", "mission": "run 1"}},
    )
    assert created.status_code == 201
    session = created.json()
    assert session["name"] == "yellow arena"
    assert session["settings"]["team"] == "Resko"
    assert session["fusion"]["measurements"] == 0
    assert client.get(f"/api/sessions/{session['id']}").json() == session
    listed = client.get("/api/sessions").json()["sessions"]
    assert session in listed


@pytest.mark.parametrize(
    "body",
    [
        {},
        {"name": ""},
        {"name": "   "},
        {"name": "x", "colour": "red"},
        {"name": "x", "settings": {"team": 3}},
        {"name": "x", "settings": {"unknown": "key"}},
        [],
    ],
)
def test_bad_sessions_are_refused(client: httpx.Client, body: object) -> None:
    answer = client.post("/api/sessions", json=body)
    assert answer.status_code == 422
    assert answer.json()["detail"]


def test_unknown_and_malformed_ids_are_4xx(client: httpx.Client) -> None:
    assert client.get("/api/sessions/999").status_code == 404
    assert client.get("/api/sessions/999").json() == {"detail": "no session 999"}
    assert client.get("/api/sessions/abc").status_code == 422
    assert client.get(f"/api/sessions/{2**70}").status_code in {404, 422}
    assert client.get("/api/sessions/999/victims").status_code == 404
    assert client.get("/api/sessions/999/export/pois.csv").status_code == 404
    assert client.post("/api/sessions/999/victims/1/confirm").status_code == 404


def test_bad_json_is_422(client: httpx.Client, session: int) -> None:
    for path in ("/api/sessions", f"/api/sessions/{session}/params"):
        answer = client.request(
            "POST" if path == "/api/sessions" else "PATCH",
            path,
            content=b"{not json",
            headers={"Content-Type": "application/json"},
        )
        assert answer.status_code == 422, path


def test_parameters_round_trip_with_who_and_when(client: httpx.Client, session: int) -> None:
    path = f"/api/sessions/{session}/params"
    start = client.get(path).json()
    assert start["parameters"] == Parameters().model_dump(mode="json")
    assert start["who"] is None
    changed = client.patch(
        path, json={"touch_min": 3, "cell_m": 0.1}, headers={"X-Operator": "eve"}
    )
    assert changed.status_code == 200, changed.text
    after = client.get(path).json()
    assert after["parameters"]["touch_min"] == 3
    assert after["parameters"]["cell_m"] == 0.1
    assert after["who"] == "eve"
    assert after["changed_at"]
    assert after["generation"] == start["generation"] + 1


@pytest.mark.parametrize(
    ("changes", "says"),
    [
        ({"no_such": 1}, "unknown parameter(s) 'no_such'; valid names: frame_s"),
        ({"reliable_range_m": -2}, "reliable_range_m: Input should be greater than 0"),
        ({"sensor_model": "magic"}, "sensor_model: Input should be 'paper', 'log-odds' or 'soft'"),
        ({"band_low_hz": 6000}, "band_low_hz (6000.0) must be below band_high_hz"),
        ({"touch_min": "many"}, "touch_min: Input should be a valid integer"),
    ],
)
def test_bad_parameters_are_422_and_change_nothing(
    client: httpx.Client, session: int, changes: dict[str, object], says: str
) -> None:
    path = f"/api/sessions/{session}/params"
    before = client.get(path).json()
    answer = client.patch(path, json=changes)
    assert answer.status_code == 422
    assert says in answer.json()["detail"]
    assert client.get(path).json() == before


def test_parameters_need_an_object_and_an_operator(client: httpx.Client, session: int) -> None:
    path = f"/api/sessions/{session}/params"
    assert client.patch(path, json=[1, 2]).status_code == 422
    assert (
        client.patch(path, json={"touch_min": 3}, headers={"X-Operator": "x" * 101}).status_code
        == 422
    )


def test_robots_register_once_with_one_pair(
    client: httpx.Client, session: int, example_robot: RecordedRobot
) -> None:
    base = register(client, session, example_robot)
    assert client.put(base, json={"mics_m": example_robot.mics_m}).status_code == 200
    other = client.put(base, json={"mics_m": [[0, 0.2], [0, -0.2]]})
    assert other.status_code == 409
    assert "registered with mics_m" in other.json()["detail"]
    same_place = client.put(f"/api/sessions/{session}/robots/r2", json={"mics_m": [[0, 0], [0, 0]]})
    assert same_place.status_code == 409
    assert (
        client.put(
            f"/api/sessions/{session}/robots/bad%20id", json={"mics_m": example_robot.mics_m}
        ).status_code
        == 422
    )
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert robot["robot"] == "r1"
    assert robot["batches"] == 0
    assert robot["last_pose"] is None


def test_ingest_for_an_unregistered_robot_is_404(
    client: httpx.Client, session: int, example_robot: RecordedRobot
) -> None:
    answer = client.post(
        f"/api/sessions/{session}/robots/r9/poses",
        json={"seq": 0, "poses": example_robot.poses},
    )
    assert answer.status_code == 404
    assert "register it first" in answer.json()["detail"]


def test_bad_batches_are_refused_whole(
    client: httpx.Client, session: int, example_robot: RecordedRobot
) -> None:
    base = register(client, session, example_robot)
    unordered = [example_robot.poses[1], example_robot.poses[0]]
    assert client.post(f"{base}/poses", json={"seq": 0, "poses": unordered}).status_code == 422
    assert (
        client.post(f"{base}/poses", json={"seq": -1, "poses": example_robot.poses}).status_code
        == 422
    )
    assert client.post(f"{base}/poses", json={"seq": 0, "poses": []}).status_code == 422
    nan = json.dumps({"seq": 0, "poses": example_robot.poses}).replace("1.5", "NaN", 1)
    assert "NaN" in nan
    answer = client.post(f"{base}/poses", content=nan, headers={"Content-Type": "application/json"})
    assert answer.status_code == 422
    assert client.post(f"{base}/poses", json={"seq": 0, "poses": example_robot.poses}).json()[
        "stored"
    ]
    batch = observation_batch(example_robot, 1, example_robot.observations[:3])
    batch["observations"][2]["evidence"] = batch["observations"][2]["evidence"][:-1]
    short = client.post(f"{base}/observations", json=batch)
    assert short.status_code == 422
    assert "observation 2: evidence has 56 values" in short.json()["detail"]
    batch["observations"][2]["evidence"].append(1e39)
    assert client.post(f"{base}/observations", json=batch).status_code == 422
    # Found by test_fuzz: a pair's largest lag or a map position that overflows.
    wide = f"/api/sessions/{session}/robots/wide"
    assert client.put(wide, json={"mics_m": [[-1e307, 0.0], [1e307, 0.0]]}).status_code == 422
    far = {"seq": 5, "poses": [{"t_s": 0.0, "x_m": 1e300, "y_m": 0.0, "yaw_rad": 0.0}]}
    assert client.post(f"{base}/poses", json=far).status_code == 422
    endless = observation_batch(example_robot, 1, example_robot.observations[:1])
    endless["speed_of_sound_m_s"] = 1e-300
    overflow = client.post(f"{base}/observations", json=endless)
    assert overflow.status_code == 422, overflow.text
    assert "largest lag of" in overflow.json()["detail"]
    close = f"/api/sessions/{session}/robots/close"
    assert client.put(close, json={"mics_m": [[0.0, 0.0], [0.0, 5e-324]]}).status_code == 200
    endless["speed_of_sound_m_s"] = 343.0
    endless["sample_rate_hz"] = 1e-10
    underflow = client.post(f"{close}/observations", json=endless)
    assert underflow.status_code == 422, underflow.text
    assert "largest lag of 0 samples" in underflow.json()["detail"]
    assert client.get(f"/api/sessions/{session}").json()["fusion"]["measurements"] == 0
    good = client.post(
        f"{base}/observations",
        json=observation_batch(example_robot, 1, example_robot.observations[:3]),
    )
    assert good.status_code == 200
    assert good.json()["duplicate"] is False
    assert good.json()["measurements"] == 3
    reused = client.post(
        f"{base}/observations",
        json=observation_batch(example_robot, 0, example_robot.observations[:3]),
    )
    assert reused.status_code == 409
    assert "share one sequence" in reused.json()["detail"]


def test_a_grid_too_large_is_refused(
    client: httpx.Client, session: int, example_robot: RecordedRobot
) -> None:
    base = register(client, session, example_robot)
    far = [
        {"t_s": 0.0, "x_m": 0.0, "y_m": 0.0, "yaw_rad": 0.0},
        {"t_s": 1.0, "x_m": 1e6, "y_m": 0.0, "yaw_rad": 0.0},
    ]
    answer = client.post(f"{base}/poses", json={"seq": 0, "poses": far})
    assert answer.status_code == 422
    assert "sound grid" in answer.json()["detail"]
    assert (
        client.post(f"{base}/poses", json={"seq": 0, "poses": example_robot.poses}).status_code
        == 200
    )
    params = f"/api/sessions/{session}/params"
    huge = client.patch(params, json={"cell_m": 0.01, "reliable_range_m": 30})
    assert huge.status_code == 422
    assert "6000 × 6000 sound grid" in huge.json()["detail"]
    assert client.patch(params, json={"cell_m": 0.01}).status_code == 200
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert robot["batches"] == 1


def test_gaps_are_counted(client: httpx.Client, session: int, example_robot: RecordedRobot) -> None:
    base = register(client, session, example_robot)
    assert (
        client.post(f"{base}/poses", json={"seq": 0, "poses": example_robot.poses}).status_code
        == 200
    )
    for seq in (1, 4):
        batch = observation_batch(example_robot, seq, example_robot.observations[seq : seq + 1])
        assert client.post(f"{base}/observations", json=batch).status_code == 200
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert robot["batches"] == 3
    assert robot["missing_batches"] == 2
    batch = observation_batch(example_robot, 2, example_robot.observations[2:3])
    assert client.post(f"{base}/observations", json=batch).status_code == 200
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert robot["missing_batches"] == 1


def test_observations_wait_for_their_poses(
    client: httpx.Client, session: int, example_robot: RecordedRobot
) -> None:
    base = register(client, session, example_robot)
    early = [p for p in example_robot.poses if p["t_s"] <= 9.0]
    late = [p for p in example_robot.poses if p["t_s"] > 9.0]
    assert client.post(f"{base}/poses", json={"seq": 0, "poses": early}).status_code == 200
    first = [o for o in example_robot.observations if o.t_s <= 9.0]
    rest = [o for o in example_robot.observations if o.t_s > 9.0]
    stored = client.post(f"{base}/observations", json=observation_batch(example_robot, 1, first))
    assert stored.status_code == 200
    waiting = client.post(f"{base}/observations", json=observation_batch(example_robot, 2, rest))
    assert waiting.status_code == 202
    assert waiting.json() == {
        "seq": 2,
        "stored": True,
        "duplicate": False,
        "waiting": True,
        "measurements": 0,
        "unposed": 0,
        "released": 0,
    }
    resent = client.post(f"{base}/observations", json=observation_batch(example_robot, 2, rest))
    assert resent.status_code == 202
    assert resent.json()["duplicate"] is True
    assert resent.json()["waiting"] is True
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert (robot["batches"], robot["missing_batches"], robot["waiting_batches"]) == (3, 0, 1)
    assert client.get(f"/api/sessions/{session}").json()["fusion"]["measurements"] == len(first)
    short = client.post(f"{base}/poses", json={"seq": 3, "poses": late[:1]})
    assert short.json()["released"] == 0
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert (robot["batches"], robot["missing_batches"], robot["waiting_batches"]) == (4, 0, 1)
    released = client.post(f"{base}/poses", json={"seq": 4, "poses": late[1:]})
    assert released.json()["released"] == 1
    (robot,) = client.get(f"/api/sessions/{session}/robots").json()["robots"]
    assert (robot["batches"], robot["missing_batches"], robot["waiting_batches"]) == (5, 0, 0)
    assert client.get(f"/api/sessions/{session}").json()["fusion"]["measurements"] == 32
    again = client.post(f"{base}/observations", json=observation_batch(example_robot, 2, rest))
    assert again.status_code == 200
    assert again.json()["duplicate"] is True


def test_the_ladar_map_round_trips(
    client: httpx.Client, session: int, example_bundle: Path
) -> None:
    assert client.get(f"/api/sessions/{session}/map").status_code == 404
    loaded = upload_map(client, session, example_bundle)
    assert loaded.status_code == 200, loaded.text
    described = client.get(f"/api/sessions/{session}/map").json()
    assert described["yaml_text"] == (example_bundle / "map.yaml").read_text()
    assert described["resolution_m"] == 0.05
    assert described["origin_m"] == [-1.0, -1.0, 0.0]
    image = client.get(described["image_url"])
    assert image.content == (example_bundle / "map.pgm").read_bytes()
    assert client.get(f"/api/sessions/{session}").json()["grid"]["width"] == described["width"]


@pytest.mark.parametrize(
    ("yaml_text", "image", "says"),
    [
        (b"image: map.pgm\nresolution: 0.05\n", None, "origin"),
        (b"image: map.pgm\nresolution: -1\norigin: [0, 0, 0]\n", None, "resolution"),
        (b"{{{", None, "not valid YAML"),
        (b"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0.5]\n", None, "yaw must be 0"),
        (b"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n", b"P5\n10 10\n255\n", "fewer"),
        (b"image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n", b"GIF89a", "not a PGM"),
        (b"\xff\xfe", None, "UTF-8"),
    ],
)
def test_bad_maps_are_refused(
    client: httpx.Client,
    session: int,
    example_bundle: Path,
    yaml_text: bytes,
    image: bytes | None,
    says: str,
) -> None:
    pixels = (example_bundle / "map.pgm").read_bytes() if image is None else image
    answer = client.put(
        f"/api/sessions/{session}/map",
        files={"yaml": ("map.yaml", yaml_text), "image": ("map.pgm", pixels)},
    )
    assert answer.status_code == 422
    assert says in answer.json()["detail"]
    assert client.get(f"/api/sessions/{session}/map").status_code == 404


def test_a_map_upload_needs_both_files(
    client: httpx.Client, session: int, example_bundle: Path
) -> None:
    answer = client.put(
        f"/api/sessions/{session}/map",
        files={"yaml": ("map.yaml", (example_bundle / "map.yaml").read_bytes())},
    )
    assert answer.status_code == 422


def test_oversize_bodies_are_413(client: httpx.Client, session: int) -> None:
    huge = b"0" * (32 * 1024 * 1024 + 1)
    answer = client.put(
        f"/api/sessions/{session}/map",
        files={"yaml": ("map.yaml", b"x"), "image": ("map.pgm", huge)},
    )
    assert answer.status_code == 413
    assert "limit" in answer.json()["detail"]

    def chunks() -> Iterator[bytes]:
        for _ in range(33):
            yield b" " * (1024 * 1024)

    streamed = client.post(
        "/api/sessions", content=chunks(), headers={"Content-Type": "application/json"}
    )
    assert streamed.status_code == 413
    assert client.get(f"/api/sessions/{session}/map").status_code == 404


def test_deciding_about_an_unknown_victim_is_404(client: httpx.Client, session: int) -> None:
    assert client.post(f"/api/sessions/{session}/victims/1/confirm").status_code == 404
    assert (
        client.patch(f"/api/sessions/{session}/victims/1", json={"notes": "x"}).status_code == 404
    )
    assert client.patch(f"/api/sessions/{session}/victims/1", json={}).status_code == 422
    assert client.get(f"/api/sessions/{session}/victims").json() == {"victims": []}


def test_an_empty_session_exports(client: httpx.Client, session: int) -> None:
    document = client.get(f"/api/sessions/{session}/export/victims.json").json()
    assert document["format"] == "earshot-victims/1"
    assert document["victims"] == []
    assert client.get(f"/api/sessions/{session}/export/pois.csv").text.startswith('"pois"')
    assert client.get(f"/api/sessions/{session}/export/sheet.pdf").content.startswith(b"%PDF")
    assert client.get(f"/api/sessions/{session}/export/map.tif").status_code == 200
    assert len(client.get(f"/api/sessions/{session}/export/map.tfw").text.splitlines()) == 6
