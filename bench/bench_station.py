"""The station under load, over real sockets: delta latency and re-fuse time.

1. Latency: robots post batches of `--batch` observations (robots that stop and listen
   `--readings-per-pose` windows from each pose; 1: every reading a new pose, the worst
   case) at a total of `--rate` measurements per second while `--consoles` WebSocket
   consoles follow the session; for each batch, the time from the moment its POST was
   sent to the moment its first delta frame reached each console. A batch's
   frames are the ones a console receives before that batch's `rays` message (the
   station pushes a batch's deltas, then its robot and rays messages, in order).
2. Re-fuse: a session of `--refuse-count` measurements (a robot that stops and listens,
   16 readings a pose, written into the store before the station starts); the time from
   a parameter change (PATCH) to the last band of the new snapshot at a console.

Run: ``cd backend && uv run python ../bench/bench_station.py`` (about a minute).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
from websockets.sync.client import connect

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "station"))

from station_harness import Station

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.measurement import Measurement
from earshot.maps import FREE, OccupancyMap, write_ros_map
from earshot.poses import PoseTable
from earshot.store import Store

MICS_M = ((0.0, 0.1), (0.0, -0.1))
RATE_HZ = 48000.0
C_M_S = 343.0
LAGS = 57
ARENA_M = 20.0


def arena(directory: Path) -> tuple[bytes, bytes]:
    """A free 20 m × 20 m LADAR map at 5 cm (400 × 400 cells): its YAML and PGM bytes."""
    cells = round(ARENA_M / 0.05)
    occupancy = OccupancyMap(np.full((cells, cells), FREE, dtype=np.int8), 0.05, (0.0, 0.0, 0.0))
    yaml_path, pgm_path = write_ros_map(occupancy, directory / "arena.yaml")
    return yaml_path.read_bytes(), pgm_path.read_bytes()


def observation(t_s: float, rng: np.random.Generator) -> dict[str, Any]:
    """A loud window with one clear peak at a random lag."""
    lag = float(rng.uniform(-20, 20))
    lags = np.arange(-(LAGS // 2), LAGS // 2 + 1)
    evidence = rng.normal(0.0, 0.05, LAGS) + 0.8 * np.exp(-0.5 * (lags - lag) ** 2)
    return {
        "t_s": t_s,
        "energy_dbfs": -30.0,
        "evidence": [round(float(v), 5) for v in evidence],
        "noise_deviation": 0.05,
        "peaks": [{"lag_samples": lag, "score": 0.8}],
    }


class Follower(threading.Thread):
    """A console: records when each delta frame and each rays message arrived."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        self.url = url
        self.events: list[tuple[float, str, Any]] = []
        self.ready = threading.Event()
        self.stop = threading.Event()
        self.snapshots_after_lag = 0

    def run(self) -> None:
        with connect(self.url, max_size=None) as socket:
            while not self.stop.is_set():
                try:
                    message = socket.recv(timeout=0.2)
                except TimeoutError:
                    continue
                now = time.perf_counter()
                if isinstance(message, bytes):
                    if message[5] == 2:
                        self.events.append((now, "delta", None))
                    continue
                document = json.loads(message)
                if document["type"] == "snapshot":
                    if self.ready.is_set():
                        self.snapshots_after_lag += 1
                    self.ready.set()
                elif document["type"] == "rays":
                    self.events.append((now, "rays", (document["robot"], document["t_s"])))

    def first_deltas(self) -> dict[tuple[str, float], float]:
        """Each batch's (robot, t_s) → when its first delta frame arrived."""
        first: dict[tuple[str, float], float] = {}
        pending: float | None = None
        for at, kind, key in self.events:
            if kind == "delta":
                pending = at if pending is None else pending
            else:
                if pending is not None:
                    first[key] = pending
                pending = None
        return first


def latency(
    rate: float, consoles: int, seconds: float, robots: int, per_pose: int, batch: int
) -> None:
    with tempfile.TemporaryDirectory(prefix="earshot-bench-") as folder:
        directory = Path(folder)
        station = Station(directory / "earshot.db", directory / "station.log")
        station.start()
        try:
            _latency_run(station, directory, rate, consoles, seconds, robots, per_pose, batch)
        finally:
            station.stop()


def _latency_run(
    station: Station,
    directory: Path,
    rate: float,
    consoles: int,
    seconds: float,
    robots: int,
    per_pose: int,
    batch: int,
) -> None:
    yaml_bytes, pgm_bytes = arena(directory)
    count = round(seconds * rate / robots)
    with httpx.Client(base_url=station.url, timeout=30) as client:
        session = client.post("/api/sessions", json={"name": "bench"}).json()["id"]
        client.put(
            f"/api/sessions/{session}/map",
            files={"yaml": ("arena.yaml", yaml_bytes), "image": ("arena.pgm", pgm_bytes)},
        )
        for r in range(robots):
            base = f"/api/sessions/{session}/robots/r{r}"
            client.put(base, json={"mics_m": MICS_M})
            t = np.arange(count, dtype=float)
            stop = np.floor(t / per_pose) * per_pose
            angle = 2 * math.pi * (stop / count + r / robots)
            radius = 4.0 + 0.5 * r
            poses = [
                {
                    "t_s": float(k),
                    "x_m": 10 + radius * math.cos(a),
                    "y_m": 10 + radius * math.sin(a),
                    "yaw_rad": float(a),
                }
                for k, a in zip(t, angle, strict=True)
            ]
            client.post(f"{base}/poses", json={"seq": 0, "poses": poses})
        while True:
            state = client.get(f"/api/sessions/{session}").json()["fusion"]
            if state["fused_generation"] == state["parameters_generation"]:
                break
            time.sleep(0.05)
    followers = [Follower(f"{station.ws_url}/ws/sessions/{session}") for _ in range(consoles)]
    for follower in followers:
        follower.start()
        follower.ready.wait(10)
    sent: dict[tuple[str, float], float] = {}
    lock = threading.Lock()

    def robot(r: int) -> None:
        rng = np.random.default_rng(r)
        period = batch * robots / rate
        with httpx.Client(base_url=station.url, timeout=30) as client:
            start = time.perf_counter()
            for seq, first in enumerate(range(0, count, batch), start=1):
                due = start + (seq - 1) * period
                time.sleep(max(0.0, due - time.perf_counter()))
                times = range(first, min(first + batch, count))
                body = {
                    "seq": seq,
                    "sample_rate_hz": RATE_HZ,
                    "observations": [observation(float(k), rng) for k in times],
                }
                with lock:
                    sent[(f"r{r}", float(times[-1]))] = time.perf_counter()
                client.post(f"/api/sessions/{session}/robots/r{r}/observations", json=body)

    began = time.perf_counter()
    threads = [threading.Thread(target=robot, args=(r,)) for r in range(robots)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    took = time.perf_counter() - began
    time.sleep(1.0)
    for follower in followers:
        follower.stop.set()
        follower.join()
    latencies_ms = [
        1000 * (arrived - sent[key])
        for follower in followers
        for key, arrived in follower.first_deltas().items()
        if key in sent
    ]
    total = count * robots
    print(
        f"latency, {per_pose} reading(s) a pose, {batch} a batch: {total} measurements in "
        f"{took:.1f} s "
        f"({total / took:.0f}/s, asked {rate:.0f}/s), {robots} robots, {consoles} consoles, "
        "400 × 400 cells"
    )
    print(
        f"  batches matched to deltas: {len(latencies_ms)} of {len(sent) * consoles}; "
        f"snapshots for lag: {sum(f.snapshots_after_lag for f in followers)}"
    )
    if latencies_ms:
        quantiles = statistics.quantiles(latencies_ms, n=100)
        print(
            f"  arrival → delta at a console: p50 {statistics.median(latencies_ms):.1f} ms, "
            f"p99 {quantiles[98]:.1f} ms, max {max(latencies_ms):.1f} ms"
        )


def refuse(count: int) -> None:
    with tempfile.TemporaryDirectory(prefix="earshot-bench-") as folder:
        directory = Path(folder)
        yaml_bytes, pgm_bytes = arena(directory)
        db = directory / "earshot.db"
        began = time.perf_counter()
        with Store.open(db) as store:
            session = store.create_session("bench-100k").id
            store.register_robot(session, "r1", MICS_M)
            store.load_map(session, yaml_bytes.decode(), "arena.pgm", pgm_bytes)
            rng = np.random.default_rng(3)
            per_pose = 16
            poses = math.ceil(count / per_pose)
            xs, ys = rng.uniform(1.0, 19.0, poses), rng.uniform(1.0, 19.0, poses)
            axes = rng.uniform(-math.pi, math.pi, poses)
            t = np.arange(poses, dtype=float) * 4.0
            store.append_poses(session, "r1", 0, PoseTable(t, xs, ys, axes))
            batch: list[Measurement] = []
            seq = 1
            for i in range(count):
                p = i // per_pose
                pair = PairGeometry(
                    0.2, float(axes[p]), (float(xs[p]), float(ys[p])), RATE_HZ, C_M_S
                )
                detected = rng.random() < 0.6
                batch.append(
                    Measurement(
                        "r1",
                        float(t[p] + 0.25 * (i % per_pose)),
                        pair,
                        -30.0,
                        rng.normal(0.0, 0.05, LAGS).astype(np.float32),
                        0.05,
                        (float(rng.uniform(-20, 20)),) if detected else (),
                        (0.5,) if detected else (),
                    )
                )
                if len(batch) == 5000:
                    store.append_measurements(session, "r1", seq, batch)
                    batch, seq = [], seq + 1
            if batch:
                store.append_measurements(session, "r1", seq, batch)
        written_s = time.perf_counter() - began
        print(f"re-fuse: {count} measurements written to the store in {written_s:.1f} s")
        station = Station(db, directory / "station.log")
        began = time.perf_counter()
        station.start()
        print(
            f"  station start (store read + whole-log fusion): {time.perf_counter() - began:.1f} s"
        )
        try:
            with contextlib.ExitStack() as stack:
                socket = stack.enter_context(
                    connect(f"{station.ws_url}/ws/sessions/{session}", max_size=None)
                )
                client = stack.enter_context(httpx.Client(base_url=station.url, timeout=60))
                _until_snapshot(socket)
                for change in ({"touch_min": 3}, {"reliable_range_m": 4.0}):
                    began = time.perf_counter()
                    client.patch(f"/api/sessions/{session}/params", json=change)
                    _until_snapshot(socket)
                    print(
                        f"  PATCH {change} → new snapshot at the console: "
                        f"{time.perf_counter() - began:.2f} s"
                    )
        finally:
            station.stop()


def _until_snapshot(socket: Any) -> None:
    while True:
        message = socket.recv(timeout=120)
        if isinstance(message, str) and json.loads(message)["type"] == "snapshot":
            bands = json.loads(message)["frames"]
            for _ in range(bands):
                while not isinstance(socket.recv(timeout=60), bytes):
                    pass
            return


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=200.0, help="measurements per second")
    parser.add_argument("--consoles", type=int, default=5)
    parser.add_argument("--robots", type=int, default=4)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--refuse-count", type=int, default=100_000)
    parser.add_argument(
        "--readings-per-pose",
        type=int,
        nargs="+",
        default=[16, 1],
        help="readings a robot takes from each pose (1: every reading a new pose)",
    )
    parser.add_argument(
        "--batch", type=int, nargs="+", default=[1, 5], help="observations a robot sends a POST"
    )
    args = parser.parse_args()
    for per_pose in args.readings_per_pose:
        for batch in args.batch:
            latency(args.rate, args.consoles, args.seconds, args.robots, per_pose, batch)
    refuse(args.refuse_count)


if __name__ == "__main__":
    main()
