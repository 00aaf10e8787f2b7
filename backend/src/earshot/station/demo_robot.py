"""`earshot demo`: the station plus a built-in mission, fed live by a simulated robot.

The mission is a RoboCup-like arena with walls (its LADAR map is loaded into the
session), three victims making different sounds (a voice, knocking, a whistle), and one
robot that drives a route, stops and listens. At each stop it simulates what its
microphone pair hears, runs Earshot's own delay estimation on that audio, and sends its
poses and observations to the station over HTTP, exactly as a real robot's ingest does,
in real time or `speed` times faster. The victims call out in turns, so each one is
heard on its own in some of the windows.
"""

from __future__ import annotations

import contextlib
import ipaddress
import logging
import math
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
import numpy.typing as npt

from earshot.audio.block import Block
from earshot.dsp.estimator import DelayEstimator
from earshot.dsp.geometry import PairGeometry
from earshot.maps import OccupancyMap, write_ros_map
from earshot.params import Parameters
from earshot.poses import Pose
from earshot.robot_link import StationLink, answer
from earshot.sim.freefield import PointSource, mic_positions_world, render_free_field
from earshot.sim.ladar import arena_map
from earshot.sim.scenario import Room, Wall
from earshot.sim.signals import knocking, voice, whistle

log = logging.getLogger("earshot.demo")

SAMPLE_RATE_HZ = 48000.0
SPEED_OF_SOUND_M_S = 343.0
PAIR_M = ((0.0, 0.10), (0.0, -0.10))
ROBOT_ID = "r1"
LISTEN_S = 3.0
"""How long the robot listens at each stop."""
DRIVE_SPEED_M_S = 0.5
POSE_EVERY_S = 0.5
"""While driving, the robot sends a pose this often (robot clock)."""
SNR_DB = 20.0
DEMO_SEED = 8

ARENA = Room(
    size_m=(9.0, 7.0),
    walls=[
        Wall(from_m=(3.0, 0.0), to_m=(3.0, 2.6)),
        Wall(from_m=(6.0, 7.0), to_m=(6.0, 4.6)),
        Wall(from_m=(5.2, 3.4), to_m=(7.6, 3.4)),
    ],
    ladar_map=True,
)
"""The arena: 9 × 7 m, outer walls and three partitions (in the LADAR map only)."""

Signal = Callable[[float, float, np.random.Generator], npt.NDArray[np.float64]]


@dataclass(frozen=True)
class Victim:
    """A simulated victim: what it sounds like and where it is."""

    name: str
    sound: Signal
    x_m: float
    y_m: float
    level_dbfs: float


VICTIMS = (
    Victim("voice", voice, 1.6, 5.4, -6.0),
    Victim("knocking", knocking, 7.6, 1.4, -14.0),
    Victim("whistle", whistle, 4.4, 5.8, -6.0),
)

STOPS = (
    Pose(1.2, 1.0, 0.5),
    Pose(1.4, 3.4, 0.3),
    Pose(2.8, 4.4, -0.3),
    Pose(4.4, 2.4, 0.2),
    Pose(6.0, 0.8, 1.2),
    Pose(8.2, 2.8, 2.0),
    Pose(7.8, 5.8, 2.6),
    Pose(5.2, 4.4, 1.8),
    Pose(3.2, 6.2, -2.8),
)
"""Where the robot stops to listen (map frame)."""


def arena() -> OccupancyMap:
    """The arena's LADAR map."""
    return arena_map(ARENA)


def stop_audio(index: int, pose: Pose, start_s: float, rng: np.random.Generator) -> Block:
    """What the pair hears at stop `index`: each victim calls in its own turn of the window."""
    frames = round(LISTEN_S * SAMPLE_RATE_HZ)
    turn = frames // len(VICTIMS)
    sources = []
    for number, victim in enumerate(VICTIMS):
        signal = victim.sound(SAMPLE_RATE_HZ, LISTEN_S, rng)
        slot = (number + index) % len(VICTIMS)
        mask = np.zeros(signal.shape)
        mask[slot * turn : (slot + 1) * turn] = 1.0
        sources.append(PointSource((victim.x_m, victim.y_m), signal * mask, victim.level_dbfs))
    samples = render_free_field(
        sources,
        mic_positions_world(pose, PAIR_M),
        SAMPLE_RATE_HZ,
        LISTEN_S,
        SPEED_OF_SOUND_M_S,
        snr_db=SNR_DB,
        rng=rng,
    )
    return Block(samples[:, :frames], SAMPLE_RATE_HZ, start_s)


@dataclass(frozen=True)
class Leg:
    """Driving to a stop (poses on the way), then listening there."""

    drive_poses: list[tuple[float, Pose]]
    listen_start_s: float
    stop: Pose


def route() -> Iterator[Leg]:
    """The route: straight drives between the stops, turning on the spot, then listening."""
    t_s = 0.0
    here = STOPS[0]
    for stop in STOPS:
        distance_m = math.hypot(stop.x_m - here.x_m, stop.y_m - here.y_m)
        drive_s = distance_m / DRIVE_SPEED_M_S
        heading = (
            math.atan2(stop.y_m - here.y_m, stop.x_m - here.x_m) if distance_m else here.yaw_rad
        )
        steps = max(1, math.ceil(drive_s / POSE_EVERY_S))
        poses = []
        for step in range(1, steps + 1):
            share = step / steps
            poses.append(
                (
                    t_s + share * drive_s,
                    Pose(
                        here.x_m + share * (stop.x_m - here.x_m),
                        here.y_m + share * (stop.y_m - here.y_m),
                        heading if step < steps else stop.yaw_rad,
                    ),
                )
            )
        t_s += drive_s + 0.01
        yield Leg(poses if distance_m else [], t_s, stop)
        t_s += LISTEN_S
        here = stop


class DemoRobot:
    """The simulated robot: it drives, listens and feeds a station over HTTP."""

    def __init__(
        self,
        base_url: str,
        speed: float,
        params: Parameters | None = None,
        session_name: str = "demo arena",
    ) -> None:
        self.base_url = base_url.rstrip("/")
        self.speed = speed
        self.params = params or Parameters()
        self.session_name = session_name
        self.session_id: int | None = None
        self._stop = threading.Event()
        self._seq = 0

    def stop(self) -> None:
        """Stop after the current step."""
        self._stop.set()

    def _sleep(self, robot_s: float) -> bool:
        """Wait `robot_s` of mission time (÷ speed); False when asked to stop."""
        return not self._stop.wait(max(0.0, robot_s) / self.speed)

    def run(self, seed: int = DEMO_SEED) -> None:
        """Create the session and its map, then drive the route; log, do not raise."""
        try:
            self.drive(seed)
        except Exception:  # a demo robot that fails must not take the station down
            log.exception("the demo robot stopped")

    def drive(self, seed: int = DEMO_SEED) -> None:
        """Create the session and its map, then drive the route; raises what went wrong."""
        rng = np.random.default_rng(seed)
        with httpx.Client(base_url=self.base_url, timeout=30.0) as client:
            self._wait_for_station(client)
            session = answer(
                client.post(
                    "/api/sessions",
                    json={
                        "name": self.session_name,
                        "settings": {"team": "Earshot", "country": "", "mission": "demo"},
                    },
                )
            )
            self.session_id = int(session["id"])
            base = f"/api/sessions/{self.session_id}"
            self._load_map(client, base)
            link = StationLink(self.base_url, self.session_id, ROBOT_ID, timeout_s=30.0)
            try:
                self._drive_route(link, rng)
            finally:
                link.close()

    def _drive_route(self, link: StationLink, rng: np.random.Generator) -> None:
        """Register the robot, then drive the route and send what it hears at each stop."""
        link.register(PAIR_M)
        geometry = PairGeometry.from_mics(PAIR_M, SAMPLE_RATE_HZ, SPEED_OF_SOUND_M_S)
        estimator = DelayEstimator(geometry, self.params)
        clock_s = 0.0
        for index, leg in enumerate(route()):
            for t_s, pose in leg.drive_poses:
                if not self._sleep(t_s - clock_s):
                    return
                clock_s = t_s
                self._delivered(link.send_poses([(t_s, pose)]))
            if not self._sleep(leg.listen_start_s - clock_s):
                return
            start_s = leg.listen_start_s
            self._delivered(link.send_poses([(start_s, leg.stop)]))
            if not self._sleep(LISTEN_S):
                return
            clock_s = start_s + LISTEN_S
            self._delivered(link.send_poses([(clock_s, leg.stop)]))
            audio = stop_audio(index, leg.stop, start_s, rng)
            observations = estimator.observe(audio)
            if observations:
                self._delivered(
                    link.send_observations(observations, SAMPLE_RATE_HZ, SPEED_OF_SOUND_M_S)
                )
        log.info("the demo robot finished its route")

    def _wait_for_station(self, client: httpx.Client) -> None:
        deadline = time.monotonic() + 30.0
        while not self._stop.is_set():
            with contextlib.suppress(httpx.TransportError):
                if client.get("/api/health").status_code == 200:
                    return
            if time.monotonic() > deadline:
                raise RuntimeError("the station did not answer")
            time.sleep(0.1)

    def _load_map(self, client: httpx.Client, base: str) -> None:
        with tempfile.TemporaryDirectory(prefix="earshot-demo-map-") as directory:
            yaml_path = Path(directory) / "map.yaml"
            write_ros_map(arena(), yaml_path)
            answer(
                client.put(
                    f"{base}/map",
                    files={
                        "yaml": ("map.yaml", yaml_path.read_bytes()),
                        "image": ("map.pgm", yaml_path.with_suffix(".pgm").read_bytes()),
                    },
                )
            )

    @staticmethod
    def _delivered(taken: bool) -> None:
        """The demo's station runs beside its robot: a batch it did not take is a fault."""
        if not taken:
            raise RuntimeError("the station did not take the robot's batch")


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def run_live_demo(db: Path, host: str, port: int, speed: float, seed: int = DEMO_SEED) -> None:
    """Run the station on `host`:`port` with the demo robot feeding it, until interrupted.

    ValueError for a host beyond loopback; StoreError when the store cannot be opened.
    """
    import uvicorn

    from earshot.station.app import create_app
    from earshot.station.settings import StationSettings
    from earshot.store import Store

    if not _loopback(host):
        raise ValueError(
            f"--host {host}: the demo listens on loopback only (its robot has no token); "
            "run `earshot serve` with tokens to listen beyond it"
        )
    settings = StationSettings(db=db, host=host, port=port)
    Store.open(settings.db).close()
    shown = f"[{host}]" if ":" in host else host
    address = f"http://{shown}:{port}/"
    robot = DemoRobot(f"http://{shown}:{port}", speed)
    thread = threading.Thread(target=robot.run, args=(seed,), name="demo-robot", daemon=True)
    config = uvicorn.Config(
        create_app(settings),
        host=host,
        port=port,
        log_level="warning",
        ws_max_size=1024 * 1024,
        ws_per_message_deflate=False,
    )
    server = uvicorn.Server(config)
    print(
        f"Earshot demo: open {address} (the API is under {address}api/); "
        f"the robot runs at ×{speed:g}. Ctrl-C stops.",
        flush=True,
    )
    thread.start()
    try:
        server.run()
    finally:
        robot.stop()
        thread.join(timeout=5.0)
