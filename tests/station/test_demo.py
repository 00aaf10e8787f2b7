"""The live `earshot demo`: a station fed by its simulated robot, run at high speed."""

import math
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import httpx
from station_harness import EARSHOT, free_port, running_station

from earshot.fusion.candidates import find_regions
from earshot.fusion.fuse import Fusion
from earshot.params import Parameters
from earshot.replay import mission_grid
from earshot.station.demo_robot import DEMO_SEED, VICTIMS, DemoRobot, arena
from earshot.store import Store

SPEED = 40.0


def candidates(client: httpx.Client) -> tuple[list[Any], bool]:
    """The demo session's victims, and whether its robot has finished the route."""
    sessions = client.get("/api/sessions").json()["sessions"]
    if not sessions:
        return [], False
    session_id = sessions[0]["id"]
    victims: list[Any] = client.get(f"/api/sessions/{session_id}/victims").json()["victims"]
    robots = client.get(f"/api/sessions/{session_id}/robots").json()["robots"]
    return victims, bool(robots) and bool(sessions[0]["fusion"]["measurements"])


def test_live_demo_finds_victims(tmp_path: Path) -> None:
    port = free_port()
    log = tmp_path / "demo.log"
    with log.open("wb") as sink:
        process = subprocess.Popen(
            [
                str(EARSHOT),
                "demo",
                "--db",
                str(tmp_path / "var" / "earshot.db"),
                "--port",
                str(port),
                "--speed",
                str(SPEED),
            ],
            stdout=sink,
            stderr=subprocess.STDOUT,
        )
    try:
        url = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 40.0
        found: list[Any] = []
        near: dict[str, float] = {}
        with httpx.Client(base_url=url, timeout=10.0) as client:
            # Polled until what the asserts below ask holds (or the deadline passes): which
            # victims are found first depends on the route, not on what is asked.
            while time.monotonic() < deadline and not ("knocking" in near and len(near) >= 2):
                assert process.poll() is None, log.read_text()
                try:
                    found, _heard = candidates(client)
                except httpx.TransportError:
                    time.sleep(0.2)
                    continue
                near = {}
                for victim in VICTIMS:
                    distances = [
                        math.hypot(v["x_m"] - victim.x_m, v["y_m"] - victim.y_m) for v in found
                    ]
                    if distances and min(distances) < 0.5:
                        near[victim.name] = min(distances)
                time.sleep(0.3)
            session = client.get("/api/sessions").json()["sessions"][0]
            assert client.get(f"/api/sessions/{session['id']}/map").status_code == 200
        assert f"open http://127.0.0.1:{port}/" in log.read_text()
        # Two of the three victims are found within 0.5 m (the knocking always; the voice's
        # crossing or the whistle's, which explaining away decides between).
        assert "knocking" in near, (found, near)
        assert len(near) >= 2, (found, near)
    finally:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()


def test_the_live_candidates_are_the_replays_of_the_stored_measurements(tmp_path: Path) -> None:
    """Fusion is a function of the measurements: the station's candidates, after the demo
    robot's whole route, are what fusing its stored measurements again finds, ghosts
    explained away and corroborated the same way."""
    with running_station(tmp_path) as station:
        robot = DemoRobot(station.url, speed=1000.0)
        robot.drive(DEMO_SEED)
        assert robot.session_id is not None
        with station.client() as client:
            deadline = time.monotonic() + 20.0
            while True:
                state = client.get(f"/api/sessions/{robot.session_id}").json()["fusion"]
                if state["fused_generation"] == state["parameters_generation"]:
                    victims = client.get(f"/api/sessions/{robot.session_id}/victims").json()
                    break
                assert time.monotonic() < deadline, state
                time.sleep(0.2)
        stored = Store.open(station.db)
        try:
            measurements = stored.measurements(robot.session_id)
        finally:
            stored.close()
    params = Parameters()
    fusion = Fusion(mission_grid(measurements, params, arena()), params)
    fusion.add_all(measurements)
    regions = find_regions(fusion.layers, params, fusion.source_looks(), fusion.corroboration)
    live = sorted((v["x_m"], v["y_m"]) for v in victims["victims"])
    again = sorted((round(r.x_m, 4), round(r.y_m, 4)) for r in regions)
    assert len(live) == len(again)
    assert len(again) >= 2
    for (x_live, y_live), (x_again, y_again) in zip(live, again, strict=True):
        assert math.hypot(x_live - x_again, y_live - y_again) < 1e-3
