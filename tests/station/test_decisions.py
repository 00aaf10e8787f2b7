"""Operator decisions survive re-fuses and a killed station; exports parse back."""

import csv
import io
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from PIL import Image
from pypdf import PdfReader
from station_harness import (
    SOURCE_M,
    Console,
    RecordedRobot,
    Station,
    create_session,
    feed,
    snapshot_planes,
    upload_map,
    wait_fused,
)


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    directory = tmp_path_factory.mktemp("decisions")
    running = Station(directory / "var" / "earshot.db", directory / "station.log")
    running.start()
    yield running
    running.stop()


@pytest.fixture(scope="module")
def session(station: Station, example_robot: RecordedRobot, example_bundle: Path) -> int:
    with station.client() as client:
        session_id = create_session(client)
        assert upload_map(client, session_id, example_bundle).status_code == 200
        feed(client, session_id, example_robot)
        wait_fused(client, session_id)
        return session_id


def victims(client: httpx.Client, session: int) -> list[dict[str, Any]]:
    found: list[dict[str, Any]] = client.get(f"/api/sessions/{session}/victims").json()["victims"]
    return found


def near_source(victim: dict[str, Any]) -> bool:
    return math.hypot(victim["x_m"] - SOURCE_M[0], victim["y_m"] - SOURCE_M[1]) <= 0.3


def test_a_confirmed_victim_survives_refuses_and_a_killed_station(
    station: Station, session: int
) -> None:
    with station.client() as client:
        (candidate,) = victims(client, session)
        assert candidate["status"] == "candidate"
        confirmed = client.post(
            f"/api/sessions/{session}/victims/{candidate['id']}/confirm",
            headers={"X-Operator": "bob"},
        )
        assert confirmed.status_code == 200, confirmed.text
        assert confirmed.json()["status"] == "confirmed"
        noted = client.patch(
            f"/api/sessions/{session}/victims/{candidate['id']}",
            json={"notes": "=HYPERLINK(1) under the table", "signs_of_life": {"heat": True}},
        )
        assert noted.status_code == 200
        assert noted.json()["notes"] == "=HYPERLINK(1) under the table"
        assert noted.json()["signs_of_life"]["heat"] is True
        assert noted.json()["signs_of_life"]["sound"] is True

        for changes in ({"cell_m": 0.1}, {"touch_min": 5}, {"touch_min": 2, "cell_m": 0.05}):
            assert client.patch(f"/api/sessions/{session}/params", json=changes).status_code == 200
            wait_fused(client, session)
            (victim,) = victims(client, session)
            assert victim["id"] == candidate["id"]
            assert victim["status"] == "confirmed"
            assert victim["notes"] == "=HYPERLINK(1) under the table"
            assert near_source(victim)
            assert victim["located"] is (changes.get("touch_min") != 5)
        before_victims = victims(client, session)
        before_session = client.get(f"/api/sessions/{session}").json()
        before_params = client.get(f"/api/sessions/{session}/params").json()
    before_planes = snapshot_planes(station, session)

    station.kill()
    station.start()

    with station.client() as client:
        assert victims(client, session) == before_victims
        after_session = client.get(f"/api/sessions/{session}").json()
        assert after_session["fusion"]["maps_fused"] == 1  # the restart fused the log once
        for state in (before_session["fusion"], after_session["fusion"]):
            del state["parameters_generation"], state["fused_generation"]  # counted per process
            del state["maps_fused"]
        assert after_session == before_session
        after_params = client.get(f"/api/sessions/{session}/params").json()
        assert {**after_params, "generation": 0} == {**before_params, "generation": 0}
    after_planes = snapshot_planes(station, session)
    for name, plane in before_planes.items():
        np.testing.assert_array_equal(after_planes[name], plane, err_msg=name)


def test_exports_parse_back(station: Station, session: int) -> None:
    with station.client() as client:
        (victim,) = victims(client, session)
        base = f"/api/sessions/{session}/export"
        document = client.get(f"{base}/victims.json").json()
        assert document["format"] == "earshot-victims/1"
        assert document["session"] == "arena-run-3"
        assert [v["id"] for v in document["victims"]] == [victim["id"]]
        assert document["victims"][0]["status"] == victim["status"]

        sheet = client.get(f"{base}/pois.csv")
        assert sheet.headers["content-type"].startswith("text/csv")
        rows = list(csv.reader(io.StringIO(sheet.text)))
        assert rows[:3] == [["pois"], ["1.2"], ["Resko"]]
        assert rows[3] == ["Germany"]
        assert rows[6] == ["r3"]
        assert rows[7] == []
        header = rows[8]
        assert header == ["id", "time", "text", "x", "y", "z", "robot", "mode", "type"]
        (row,) = rows[9:]
        cells = dict(zip(header, row, strict=True))
        assert cells["id"] == str(victim["id"])
        assert cells["text"] == "'=HYPERLINK(1) under the table"
        assert cells["type"] == ("victim" if victim["status"] == "confirmed" else "candidate")
        assert math.isclose(float(cells["x"]), victim["x_m"], abs_tol=1e-3)

        pdf = PdfReader(io.BytesIO(client.get(f"{base}/sheet.pdf").content))
        text = "".join(page.extract_text() for page in pdf.pages)
        assert "arena-run-3" in text
        assert "under the table" in text

        tiff = Image.open(io.BytesIO(client.get(f"{base}/map.tif").content))
        assert tiff.format == "TIFF"
        assert tiff.mode == "RGB"
        world = [float(line) for line in client.get(f"{base}/map.tfw").text.splitlines()]
        assert len(world) == 6
        assert world[0] == -world[3] > 0
        assert world[1] == world[2] == 0.0
        assert math.isclose(world[4] - world[0] / 2, -1.0, abs_tol=1e-9)  # the map's left edge
        top_m = world[5] + world[0] / 2
        assert math.isclose(top_m - tiff.height * world[0], -1.0, abs_tol=1e-6)


def test_a_rejected_victim_stays_rejected_and_leaves_the_sheet(
    station: Station, session: int
) -> None:
    with station.client() as client:
        (victim,) = victims(client, session)
        rejected = client.post(f"/api/sessions/{session}/victims/{victim['id']}/reject")
        assert rejected.json()["status"] == "rejected"
        assert (
            client.patch(f"/api/sessions/{session}/params", json={"cell_m": 0.1}).status_code == 200
        )
        wait_fused(client, session)
        (after,) = victims(client, session)
        assert after["id"] == victim["id"]
        assert after["status"] == "rejected"
        rows = list(
            csv.reader(io.StringIO(client.get(f"/api/sessions/{session}/export/pois.csv").text))
        )
        assert rows[9:] == []


def test_decisions_are_pushed_to_consoles(station: Station, session: int) -> None:
    console = Console(station, session)
    console.until("snapshot")
    with station.client() as client:
        (victim,) = victims(client, session)
        assert (
            client.post(
                f"/api/sessions/{session}/victims/{victim['id']}/confirm",
                headers={"X-Operator": "kim"},
            ).status_code
            == 200
        )
    decision = console.until("decision")
    assert decision["victim_id"] == victim["id"]
    assert decision["kind"] == "confirm"
    assert decision["who"] == "kim"
    assert console.until("victims")["victims"][0]["status"] == "confirmed"
    console.close()
