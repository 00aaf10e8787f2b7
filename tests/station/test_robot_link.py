"""A robot's link to a real station: numbering on from what the station has, resending
what a station that went away did not take, and refusals said as such."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from station_harness import (
    OPERATOR,
    R1,
    RecordedRobot,
    Station,
    bearer,
    create_session,
    running_station,
)

from earshot.poses import Pose
from earshot.robot_link import LinkError, StationLink


@pytest.fixture
def station(tmp_path: Path) -> Iterator[Station]:
    with running_station(tmp_path, tokens=True) as station:
        yield station


def robots(station: Station, session_id: int) -> dict[str, dict[str, object]]:
    with httpx.Client(base_url=station.url, headers=bearer(OPERATOR), timeout=30.0) as client:
        listed = client.get(f"/api/sessions/{session_id}/robots").json()["robots"]
    return {robot["robot"]: robot for robot in listed}


def new_session(station: Station) -> int:
    with httpx.Client(base_url=station.url, headers=bearer(OPERATOR), timeout=30.0) as client:
        return create_session(client)


def test_a_link_sends_poses_and_observations_and_a_new_one_numbers_on(
    station: Station, example_robot: RecordedRobot
) -> None:
    session_id = new_session(station)
    for run in (1, 2):
        link = StationLink(station.url, session_id, "r1", R1)
        link.register(example_robot.mics_m)
        poses = [(p["t_s"], Pose(p["x_m"], p["y_m"], p["yaw_rad"])) for p in example_robot.poses]
        assert link.send_poses(poses)
        assert link.send_observations(
            example_robot.observations[:8],
            example_robot.sample_rate_hz,
            example_robot.speed_of_sound_m_s,
        )
        assert (link.sent, link.pending) == (2, 0)
        link.close()
        robot = robots(station, session_id)["r1"]
        # The second link's batches are 2 and 3: stored, not taken for resends of 0 and 1.
        assert (robot["batches"], robot["missing_batches"]) == (2 * run, 0)


def test_batches_a_station_did_not_take_are_sent_again_when_it_is_back(
    station: Station, example_robot: RecordedRobot
) -> None:
    session_id = new_session(station)
    link = StationLink(station.url, session_id, "r1", R1, timeout_s=2.0)
    link.register(example_robot.mics_m)
    poses = [(p["t_s"], Pose(p["x_m"], p["y_m"], p["yaw_rad"])) for p in example_robot.poses]
    assert link.send_poses(poses)
    port = station.port
    station.kill()
    observations = example_robot.observations
    assert not link.send_observations(
        observations[:8], example_robot.sample_rate_hz, example_robot.speed_of_sound_m_s
    )
    assert not link.send_observations(
        observations[8:16], example_robot.sample_rate_hz, example_robot.speed_of_sound_m_s
    )
    assert (link.sent, link.pending) == (1, 2)
    assert not link.flush()
    station.start(port)
    assert link.flush()
    assert (link.sent, link.pending) == (3, 0)
    link.close()
    robot = robots(station, session_id)["r1"]
    assert (robot["batches"], robot["missing_batches"], robot["waiting_batches"]) == (3, 0, 0)


def test_a_refused_batch_is_a_link_error_with_the_stations_reason(
    station: Station, example_robot: RecordedRobot
) -> None:
    session_id = new_session(station)
    link = StationLink(station.url, session_id, "r1", R1)
    link.register(example_robot.mics_m)
    with pytest.raises(
        LinkError, match=r"the station answered 422: poses: pose table times must be non-decreasing"
    ):
        link.send_poses([(10.0, Pose(0.0, 0.0, 0.0)), (5.0, Pose(1.0, 0.0, 0.0))])
    link.close()


def test_another_robots_token_is_refused(station: Station, example_robot: RecordedRobot) -> None:
    session_id = new_session(station)
    link = StationLink(station.url, session_id, "r2", R1)
    with pytest.raises(
        LinkError, match=r"PUT /api/sessions/\d+/robots/r2: the station answered 403"
    ):
        link.register(example_robot.mics_m)
    link.close()


def test_a_station_that_never_answers_is_said_so() -> None:
    link = StationLink("http://127.0.0.1:9", 1, "r1")
    with pytest.raises(LinkError, match=r"the station at http://127.0.0.1:9 did not answer in 1 s"):
        link.register(((0.0, 0.1), (0.0, -0.1)), wait_s=1.0)
    link.close()
