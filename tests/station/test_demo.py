"""The live `earshot demo`: a station fed by its simulated robot, run at high speed."""

import math
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import httpx
from station_harness import EARSHOT, free_port

from earshot.station.demo_robot import VICTIMS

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
            while time.monotonic() < deadline and len(near) < 2:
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
        # The knocking and the voice are found; the whistle (narrow band) mostly is not.
        assert {"knocking", "voice"} <= set(near), (found, near)
    finally:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
