"""Observation batches that come before their poses are kept in the store: a kill loses none."""

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from station_harness import (
    RecordedRobot,
    Station,
    create_session,
    observation_batch,
    snapshot_planes,
    upload_map,
    wait_fused,
)

from earshot.poses import PoseTable
from earshot.station.errors import TooBusyError
from earshot.station.settings import StationSettings
from earshot.station.station import Station as StationService
from earshot.store import SessionSettings, Store

SPLIT_S = 9.0
"""The robot's poses up to here come first; its observations after it wait for the rest."""


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    directory = tmp_path_factory.mktemp("waiting")
    running = Station(directory / "var" / "earshot.db", directory / "station.log")
    running.start()
    yield running
    running.stop()


def early_poses(robot: RecordedRobot) -> list[dict[str, float]]:
    return [p for p in robot.poses if p["t_s"] <= SPLIT_S]


def late_poses(robot: RecordedRobot) -> list[dict[str, float]]:
    return [p for p in robot.poses if p["t_s"] > SPLIT_S]


def waiting_batch(robot: RecordedRobot) -> dict[str, Any]:
    """Batch 2: every observation after SPLIT_S, which the early poses do not reach."""
    return observation_batch(robot, 2, [o for o in robot.observations if o.t_s > SPLIT_S])


def start_mission(client: httpx.Client, session_id: int, robot: RecordedRobot, bundle: Path) -> str:
    """The example's map, the early poses (0) and observations (1) stored, batch 2 waiting."""
    assert upload_map(client, session_id, bundle).status_code == 200
    base = f"/api/sessions/{session_id}/robots/{robot.id}"
    assert client.put(base, json={"mics_m": robot.mics_m}).status_code == 200
    early = client.post(f"{base}/poses", json={"seq": 0, "poses": early_poses(robot)})
    assert early.status_code == 200
    first = [o for o in robot.observations if o.t_s <= SPLIT_S]
    stored = client.post(f"{base}/observations", json=observation_batch(robot, 1, first))
    assert stored.status_code == 200
    assert stored.json()["measurements"] == len(first)
    # The candidates of the first batch, listed now (not whenever the worker gets to them),
    # so that a run with a restart and one without give their regions the same ids.
    assert client.get(f"/api/sessions/{session_id}/victims").status_code == 200
    waiting = client.post(f"{base}/observations", json=waiting_batch(robot))
    assert waiting.status_code == 202, waiting.text
    assert waiting.json() == {
        "seq": 2,
        "stored": True,
        "duplicate": False,
        "waiting": True,
        "measurements": 0,
        "unposed": 0,
        "released": 0,
    }
    return base


def send_late_poses(client: httpx.Client, base: str, robot: RecordedRobot) -> None:
    released = client.post(f"{base}/poses", json={"seq": 3, "poses": late_poses(robot)})
    assert released.status_code == 200, released.text
    assert released.json()["released"] == 1


def outcome(client: httpx.Client, session_id: int) -> dict[str, Any]:
    """What the session shows once fused: its measurements, victims and robots' counts."""
    session = wait_fused(client, session_id)
    base = f"/api/sessions/{session_id}"
    robots = client.get(f"{base}/robots").json()["robots"]
    return {
        "measurements": session["fusion"]["measurements"],
        "victims": client.get(f"{base}/victims").json()["victims"],
        "robots": [{**robot, "last_seen_at": None} for robot in robots],
    }


@pytest.fixture(scope="module")
def reference(
    station: Station, example_robot: RecordedRobot, example_bundle: Path
) -> dict[str, Any]:
    """The same mission without a restart: what a killed station must come back to."""
    with station.client() as client:
        session_id = create_session(client)
        base = start_mission(client, session_id, example_robot, example_bundle)
        send_late_poses(client, base, example_robot)
        found = outcome(client, session_id)
    assert found["measurements"] == len(example_robot.observations)
    (victim,) = found["victims"]
    assert victim["status"] == "candidate"
    return {"outcome": found, "planes": snapshot_planes(station, session_id)}


def assert_same_map(station: Station, session_id: int, planes: dict[str, Any]) -> None:
    got = snapshot_planes(station, session_id)
    for name, plane in planes.items():
        np.testing.assert_array_equal(got[name], plane, err_msg=name)


def test_a_batch_waiting_for_its_poses_survives_a_killed_station(
    station: Station,
    reference: dict[str, Any],
    example_robot: RecordedRobot,
    example_bundle: Path,
) -> None:
    with station.client() as client:
        session_id = create_session(client)
        base = start_mission(client, session_id, example_robot, example_bundle)
        robots = f"/api/sessions/{session_id}/robots"
        before = client.get(robots).json()
        (robot,) = before["robots"]
        assert (robot["batches"], robot["missing_batches"], robot["waiting_batches"]) == (3, 0, 1)

    station.kill()
    station.start()

    with station.client() as client:
        assert client.get(robots).json() == before
        resent = client.post(f"{base}/observations", json=waiting_batch(example_robot))
        assert resent.status_code == 202
        assert resent.json()["duplicate"] is True
        assert resent.json()["waiting"] is True
        assert client.get(robots).json() == before
        send_late_poses(client, base, example_robot)
        after = outcome(client, session_id)
        assert after == reference["outcome"]
        again = client.post(f"{base}/observations", json=waiting_batch(example_robot))
        assert again.status_code == 200
        assert (again.json()["duplicate"], again.json()["waiting"]) == (True, False)
    assert_same_map(station, session_id, reference["planes"])

    station.kill()
    station.start()

    with station.client() as client:
        assert outcome(client, session_id) == after
    assert_same_map(station, session_id, reference["planes"])


def test_poses_stored_by_a_station_killed_before_releasing_release_on_start(
    station: Station,
    reference: dict[str, Any],
    example_robot: RecordedRobot,
    example_bundle: Path,
) -> None:
    with station.client() as client:
        session_id = create_session(client)
        start_mission(client, session_id, example_robot, example_bundle)

    station.kill()
    # What a station killed between storing a pose batch and releasing leaves behind.
    late = np.array(
        [[p["t_s"], p["x_m"], p["y_m"], p["yaw_rad"]] for p in late_poses(example_robot)]
    )
    with Store.open(station.db) as store:
        assert store.append_poses(session_id, example_robot.id, 3, PoseTable(*late.T))
        assert len(store.waiting_batches(session_id)) == 1
    station.start()

    with station.client() as client:
        assert outcome(client, session_id) == reference["outcome"]
    assert_same_map(station, session_id, reference["planes"])
    with Store.open(station.db) as store:
        assert store.waiting_batches(session_id) == []


def test_bad_batches_behind_a_waiting_one_are_refused_and_leave_nothing(
    station: Station, example_robot: RecordedRobot, example_bundle: Path
) -> None:
    with station.client() as client:
        session_id = create_session(client)
        base = start_mission(client, session_id, example_robot, example_bundle)
        robots = f"/api/sessions/{session_id}/robots"
        before = client.get(robots).json()
        short = waiting_batch(example_robot)
        short["seq"] = 4
        short["observations"][1]["evidence"] = short["observations"][1]["evidence"][:-1]
        refused = client.post(f"{base}/observations", json=short)
        assert refused.status_code == 422
        assert "observation 1: evidence has 56 values" in refused.json()["detail"]
        reused = waiting_batch(example_robot)
        reused["seq"] = 0
        conflict = client.post(f"{base}/observations", json=reused)
        assert conflict.status_code == 409
        assert "share one sequence" in conflict.json()["detail"]
        unknown = client.post(
            f"/api/sessions/{session_id}/robots/r9/observations", json=waiting_batch(example_robot)
        )
        assert unknown.status_code == 404
        assert client.get(robots).json() == before

    station.kill()
    station.start()

    with station.client() as client:
        assert client.get(robots).json() == before
        send_late_poses(client, base, example_robot)
        (robot,) = client.get(robots).json()["robots"]
        assert (robot["batches"], robot["missing_batches"], robot["waiting_batches"]) == (4, 0, 0)


def test_the_waiting_limit_counts_the_batches_a_restart_took_back(
    tmp_path: Path, example_robot: RecordedRobot
) -> None:
    settings = StationSettings(db=tmp_path / "earshot.db", max_waiting_batches=2)
    later = [o for o in example_robot.observations if o.t_s > SPLIT_S]
    rate_hz, c_m_s = example_robot.sample_rate_hz, example_robot.speed_of_sound_m_s

    def poses(rows: list[dict[str, float]]) -> PoseTable:
        return PoseTable(*np.array([[p["t_s"], p["x_m"], p["y_m"], p["yaw_rad"]] for p in rows]).T)

    service = StationService(settings)
    live = service.create_session("limits", SessionSettings())
    live.register_robot("r1", example_robot.mics_m)
    live.add_poses("r1", 0, poses(early_poses(example_robot)))
    for seq, part in ((1, later[:4]), (2, later[4:])):
        receipt = live.add_observations("r1", seq, rate_hz, c_m_s, part)
        assert (receipt.stored, receipt.waiting, receipt.duplicate) == (True, True, False)
    with pytest.raises(TooBusyError, match="2 observation batches waiting"):
        live.add_observations("r1", 3, rate_hz, c_m_s, later)
    assert live.add_observations("r1", 2, rate_hz, c_m_s, later[4:]).duplicate
    service.close()

    service = StationService(settings)
    live = service.session(live.id)
    (robot,) = live.robots()
    assert (robot.batches, robot.missing_batches, robot.waiting_batches) == (3, 0, 2)
    with pytest.raises(TooBusyError, match="2 observation batches waiting"):
        live.add_observations("r1", 3, rate_hz, c_m_s, later)
    assert live.add_poses("r1", 3, poses(late_poses(example_robot))).released == 2
    (robot,) = live.robots()
    assert (robot.batches, robot.missing_batches, robot.waiting_batches) == (4, 0, 0)
    assert live.info().fusion.measurements == len(later)
    service.close()
