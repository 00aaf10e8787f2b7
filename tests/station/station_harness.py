"""A real station on a real socket, a robot that feeds it, a console that follows it."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from websockets.sync.client import connect

from earshot.dsp.estimator import Observation
from earshot.station import frames
from earshot.station.wire import ObservationIn

EARSHOT = Path(sys.executable).with_name("earshot")
SOURCE_M = (5.2, 3.9)
"""Where the example bundle's source is."""
OPERATOR = "operator-token-0123456789"
R1 = "robot-one-token-0123456789"
R2 = "robot-two-token-0123456789"


class Station:
    """`earshot serve` in a subprocess on 127.0.0.1 and a free port, on one database."""

    def __init__(
        self,
        db: Path,
        log: Path,
        args: tuple[str, ...] = (),
        env: dict[str, str] | None = None,
    ) -> None:
        self.db = db
        self.log = log
        self.args = args
        self.env = env
        self.port = 0
        self.process: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def ws_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    def start(self, port: int | None = None) -> None:
        """Start on `port` (a free one by default), and wait until it answers."""
        self.port = free_port() if port is None else port
        with self.log.open("ab") as log:
            self.process = subprocess.Popen(
                [str(EARSHOT), "serve", "--db", str(self.db), "--port", str(self.port), *self.args],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=None if self.env is None else {**os.environ, **self.env},
            )
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"the station exited: {self.log.read_text()[-2000:]}")
            with contextlib.suppress(httpx.TransportError):
                if httpx.get(f"{self.url}/api/health", timeout=1.0).status_code == 200:
                    return
            time.sleep(0.1)
        raise RuntimeError(f"the station did not answer: {self.log.read_text()[-2000:]}")

    def kill(self) -> None:
        """SIGKILL: no clean shutdown, as a crash or a power cut would leave it."""
        assert self.process is not None
        os.kill(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10)
        self.process = None

    def stop(self) -> None:
        if self.process is not None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
            self.process = None

    def client(self) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=30.0)


def bearer(token: str) -> dict[str, str]:
    return {"Authorization": f"Bearer {token}"}


def tokens_file(directory: Path) -> Path:
    """A tokens file of the operator and robots r1 and r2 in `directory`."""
    path = directory / "tokens.toml"
    path.write_text(f'operator = "{OPERATOR}"\n\n[robots]\nr1 = "{R1}"\nr2 = "{R2}"\n')
    return path


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
        return port


@contextlib.contextmanager
def running_station(directory: Path, tokens: bool = False) -> Iterator[Station]:
    """A station on a database in `directory`; with `tokens`, those of `tokens_file`."""
    args = ("--tokens", str(tokens_file(directory))) if tokens else ()
    station = Station(directory / "var" / "earshot.db", directory / "station.log", args)
    station.start()
    try:
        yield station
    finally:
        station.stop()


@dataclass(frozen=True)
class RecordedRobot:
    """What a robot of the example bundle sends: its pair, its poses and its observations."""

    id: str
    mics_m: tuple[tuple[float, float], tuple[float, float]]
    sample_rate_hz: float
    speed_of_sound_m_s: float
    poses: list[dict[str, float]]
    observations: list[Observation]


def create_session(client: httpx.Client, name: str = "arena-run-3") -> int:
    response = client.post(
        "/api/sessions",
        json={"name": name, "settings": {"team": "Resko", "country": "Germany", "mission": "r3"}},
    )
    assert response.status_code == 201, response.text
    session_id: int = response.json()["id"]
    return session_id


def upload_map(client: httpx.Client, session_id: int, bundle: Path) -> httpx.Response:
    return client.put(
        f"/api/sessions/{session_id}/map",
        files={
            "yaml": ("map.yaml", (bundle / "map.yaml").read_bytes()),
            "image": ("map.pgm", (bundle / "map.pgm").read_bytes()),
        },
    )


def feed(
    client: httpx.Client,
    session_id: int,
    robot: RecordedRobot,
    batch: int = 8,
    pause_s: float = 0.0,
) -> list[httpx.Response]:
    """Register the robot, send all its poses (batch 0), then its observations in batches."""
    base = f"/api/sessions/{session_id}/robots/{robot.id}"
    registered = client.put(base, json={"mics_m": robot.mics_m})
    assert registered.status_code == 200, registered.text
    answers = [client.post(f"{base}/poses", json={"seq": 0, "poses": robot.poses})]
    for seq, start in enumerate(range(0, len(robot.observations), batch), start=1):
        answers.append(
            client.post(
                f"{base}/observations",
                json=observation_batch(robot, seq, robot.observations[start : start + batch]),
            )
        )
        time.sleep(pause_s)
    for answer in answers:
        assert answer.status_code == 200, answer.text
    return answers


def observation_batch(
    robot: RecordedRobot, seq: int, observations: list[Observation]
) -> dict[str, Any]:
    return {
        "seq": seq,
        "sample_rate_hz": robot.sample_rate_hz,
        "speed_of_sound_m_s": robot.speed_of_sound_m_s,
        "observations": [ObservationIn.of(o).model_dump() for o in observations],
    }


def wait_fused(client: httpx.Client, session_id: int, timeout_s: float = 20.0) -> dict[str, Any]:
    """Wait until the session's map shows every requested change; returns the session."""
    deadline = time.monotonic() + timeout_s
    while True:
        session: dict[str, Any] = client.get(f"/api/sessions/{session_id}").json()
        state = session["fusion"]
        if state["fused_generation"] == state["parameters_generation"]:
            return session
        if time.monotonic() > deadline:
            raise AssertionError(f"the map was not re-fused in {timeout_s} s: {state}")
        time.sleep(0.05)


def snapshot_planes(station: Station, session_id: int) -> dict[str, np.ndarray[Any, Any]]:
    """The layers of the session's map as a console that just connected receives them."""
    console = Console(station, session_id)
    console.until("snapshot")
    console.close()
    return console.planes


class Console:
    """A console's side of the stream: it applies snapshots and deltas to its own grid copy."""

    def __init__(self, station: Station, session_id: int) -> None:
        self._opened = contextlib.ExitStack()
        self.socket = self._opened.enter_context(
            connect(f"{station.ws_url}/ws/sessions/{session_id}", max_size=None)
        )
        self.hello: dict[str, Any] = {}
        self.grid: dict[str, Any] = {}
        self.planes: dict[str, np.ndarray[Any, Any]] = {}
        self.seq = -1
        self.snapshots = 0
        self.deltas = 0
        self.gaps = 0
        self.json: list[dict[str, Any]] = []
        self._bands_left = 0

    def close(self) -> None:
        self._opened.close()

    def receive(self, timeout_s: float = 10.0) -> dict[str, Any] | frames.Frame:
        """The next message, applied to the console's grid; JSON as a dict, frames decoded."""
        message = self.socket.recv(timeout=timeout_s)
        if isinstance(message, str):
            document: dict[str, Any] = json.loads(message)
            self.json.append(document)
            if document["type"] == "hello":
                self.hello = document
            elif document["type"] == "snapshot":
                self.grid = document["grid"]
                shape = (self.grid["height"], self.grid["width"])
                self.planes = {p.name: np.zeros(shape, dtype=p.dtype) for p in frames.LAYERS}
                self._bands_left = document["frames"]
                self.seq = document["seq"]
                self.snapshots += 1
            return document
        frame = frames.decode(message)
        if frame.kind == "snapshot":
            assert self._bands_left > 0, "a snapshot band nobody announced"
            assert frame.seq == self.seq
            self._bands_left -= 1
        else:
            assert self._bands_left == 0, "a delta inside a snapshot"
            if frame.seq != self.seq + 1:
                self.gaps += 1
            self.seq = frame.seq
            self.deltas += 1
        rows, cols = frame.shape
        window = (slice(frame.row0, frame.row0 + rows), slice(frame.col0, frame.col0 + cols))
        for name, cells in frame.planes.items():
            self.planes[name][window] = cells
        return frame

    def until(self, wanted: str, timeout_s: float = 20.0) -> dict[str, Any]:
        """Receive until a JSON message of type `wanted` (and, for a snapshot, all its bands)."""
        deadline = time.monotonic() + timeout_s
        while True:
            message = self.receive(max(0.05, deadline - time.monotonic()))
            if isinstance(message, dict) and message["type"] == wanted:
                if wanted == "snapshot":
                    while self._bands_left:
                        self.receive(5.0)
                return message

    def drain(self, quiet_s: float = 1.0) -> None:
        """Receive until nothing has come for `quiet_s`."""
        with contextlib.suppress(TimeoutError):
            while True:
                self.receive(quiet_s)
