"""Undo, victims added by hand and candidate ids, kept through re-fuses and a killed station."""

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from station_harness import (
    SOURCE_M,
    Console,
    RecordedRobot,
    Station,
    create_session,
    feed,
    upload_map,
    wait_fused,
)


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    directory = tmp_path_factory.mktemp("operator")
    running = Station(directory / "var" / "earshot.db", directory / "station.log")
    running.start()
    yield running
    running.stop()


@pytest.fixture
def session(station: Station, example_robot: RecordedRobot, example_bundle: Path) -> int:
    """A fresh session with the example's map and robot: one candidate, at the source."""
    with station.client() as client:
        session_id = create_session(client)
        assert upload_map(client, session_id, example_bundle).status_code == 200
        feed(client, session_id, example_robot)
        wait_fused(client, session_id)
        return session_id


def victims(client: httpx.Client, session: int) -> list[dict[str, Any]]:
    found: list[dict[str, Any]] = client.get(f"/api/sessions/{session}/victims").json()["victims"]
    return found


def act(client: httpx.Client, session: int, vid: int, action: str) -> httpx.Response:
    url = f"/api/sessions/{session}/victims/{vid}/{action}"
    return client.post(url, headers={"X-Operator": "bob"})


def test_undo_goes_back_a_decision_at_a_time_and_survives_a_killed_station(
    station: Station, session: int
) -> None:
    console = Console(station, session)
    console.until("snapshot")
    with station.client() as client:
        (candidate,) = victims(client, session)
        vid = candidate["id"]
        assert act(client, session, vid, "confirm").json()["status"] == "confirmed"
        assert act(client, session, vid, "reject").json()["status"] == "rejected"
        undone = act(client, session, vid, "undo")
        assert undone.status_code == 200
        assert undone.json()["status"] == "confirmed"
        assert victims(client, session) == [undone.json()]
    decision = console.until("decision")
    while decision["kind"] != "undo":
        decision = console.until("decision")
    assert (decision["victim_id"], decision["who"]) == (vid, "bob")
    assert console.until("victims")["victims"][0]["status"] == "confirmed"
    console.close()

    station.kill()
    station.start()

    with station.client() as client:
        assert victims(client, session) == [undone.json()]
        assert act(client, session, vid, "undo").json()["status"] == "candidate"
        nothing = act(client, session, vid, "undo")
        assert nothing.status_code == 409
        assert nothing.json() == {
            "detail": f"victim {vid} of session {session} has no confirm or reject to undo"
        }
        assert victims(client, session)[0]["status"] == "candidate"
        unknown = act(client, session, vid + 100, "undo")
        assert unknown.status_code == 404
        assert unknown.json() == {"detail": f"no victim {vid + 100} in session {session}"}
        assert act(client, 999, vid, "undo").json() == {"detail": "no session 999"}
        assert act(client, session, vid, "redo").status_code == 404


def test_a_victim_added_by_hand_is_kept_and_matched_like_a_judged_one(
    station: Station, session: int
) -> None:
    added_url = f"/api/sessions/{session}/victims"
    with station.client() as client:
        grid = client.get(f"/api/sessions/{session}").json()["grid"]
        (candidate,) = victims(client, session)
        console = Console(station, session)
        console.until("snapshot")
        x_m, y_m = grid["origin_x_m"] + 0.5, grid["origin_y_m"] + 0.5
        answer = client.post(
            added_url,
            json={"x_m": x_m, "y_m": y_m, "notes": "seen on camera 2"},
            headers={"X-Operator": "kim"},
        )
        assert answer.status_code == 201, answer.text
        lone = answer.json()
        assert lone["id"] > candidate["id"]
        assert (lone["x_m"], lone["y_m"]) == (x_m, y_m)
        assert (lone["status"], lone["notes"]) == ("confirmed", "seen on camera 2")
        assert (lone["located"], lone["confidence"]) == (False, 0.0)
        decision = console.until("decision")
        assert (decision["victim_id"], decision["kind"], decision["who"]) == (
            lone["id"],
            "manual_add",
            "kim",
        )
        assert decision["payload"] == {"x_m": x_m, "y_m": y_m, "notes": "seen on camera 2"}
        assert lone in console.until("victims")["victims"]
        console.close()
        assert victims(client, session) == [candidate, lone]

        # Added where the candidate is: the candidate's region becomes the added victim's.
        near = client.post(added_url, json={"x_m": SOURCE_M[0] + 0.2, "y_m": SOURCE_M[1]})
        assert near.status_code == 201
        seen = near.json()
        assert seen["id"] > lone["id"]
        assert seen["located"] is True
        assert (seen["x_m"], seen["y_m"]) == (candidate["x_m"], candidate["y_m"])
        assert seen["notes"] == ""
        assert [v["id"] for v in victims(client, session)] == [lone["id"], seen["id"]]
        assert act(client, session, seen["id"], "undo").status_code == 409

        coarser = client.patch(f"/api/sessions/{session}/params", json={"cell_m": 0.1})
        assert coarser.status_code == 200
        wait_fused(client, session)
        refused = victims(client, session)
        assert [(v["id"], v["status"], v["located"]) for v in refused] == [
            (lone["id"], "confirmed", False),
            (seen["id"], "confirmed", True),
        ]
        assert math.hypot(refused[1]["x_m"] - SOURCE_M[0], refused[1]["y_m"] - SOURCE_M[1]) < 0.3

    station.kill()
    station.start()

    with station.client() as client:
        assert victims(client, session) == refused


def test_bad_victims_to_add_are_refused(station: Station) -> None:
    with station.client() as client:
        session = create_session(client)
        grid = client.get(f"/api/sessions/{session}").json()["grid"]
        x1_m = grid["origin_x_m"] + grid["width"] * grid["cell_m"]
        url = f"/api/sessions/{session}/victims"
        off = client.post(url, json={"x_m": x1_m + 1.0, "y_m": 0.0})
        assert off.status_code == 422
        assert off.json()["detail"] == (
            f"({x1_m + 1.0:g}, 0) m is off session {session}'s grid, which spans "
            f"x {grid['origin_x_m']:g} … {x1_m:g} m and y {grid['origin_y_m']:g} … "
            f"{grid['origin_y_m'] + grid['height'] * grid['cell_m']:g} m"
        )
        for body in (
            {"x_m": 1.0},
            {"x_m": "one", "y_m": 1.0},
            {"x_m": 1.0, "y_m": 1.0, "status": "rejected"},
            {"x_m": 1.0, "y_m": 1.0, "notes": "x" * 10_001},
            {"x_m": 1.0, "y_m": 1.0, "notes": 3},
            [1.0, 1.0],
        ):
            assert client.post(url, json=body).status_code == 422, body
        infinite = client.post(
            url,
            content=b'{"x_m": Infinity, "y_m": 1}',
            headers={"Content-Type": "application/json"},
        )
        assert infinite.status_code == 422
        assert client.post("/api/sessions/999/victims", json={"x_m": 0, "y_m": 0}).json() == {
            "detail": "no session 999"
        }
        assert victims(client, session) == []


def test_candidate_ids_survive_a_killed_station(station: Station, session: int) -> None:
    params = f"/api/sessions/{session}/params"

    def hide_and_show(client: httpx.Client) -> list[dict[str, Any]]:
        """The candidate gone (no cell covered often enough) and back: it gets a new id."""
        for touch_min in (1000, 2):
            assert client.patch(params, json={"touch_min": touch_min}).status_code == 200
            wait_fused(client, session)
            if touch_min == 1000:
                assert victims(client, session) == []
        return victims(client, session)

    with station.client() as client:
        (first,) = victims(client, session)
        (again,) = hide_and_show(client)
        assert again["id"] == first["id"] + 1
    station.kill()
    station.start()
    with station.client() as client:
        assert victims(client, session) == [again]
        (third,) = hide_and_show(client)
        assert third["id"] == first["id"] + 2  # past every id published before the restart
