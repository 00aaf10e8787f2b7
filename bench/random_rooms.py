"""Rooms drawn at random: missions whose geometry no default was chosen on.

The suite's held-out draws keep each scenario's room, sources and route and draw only
the signals and the noise again; a change can still fit the suite's geometry (a pose
that happens to hear two sources on one bearing, a corridor's mirror image). Earshot is
also judged on rooms it has never seen, so `random_scenario(seed)` draws the geometry
too, within what a rescue arena holds:

- a room 6–12 m by 5–10 m, 2.4–3.2 m high; a quarter of them a free field (RT60 0), the
  others reverberant with an RT60 of 0.25–0.8 s;
- one source (half the rooms), two (three in ten) or three, each of a kind drawn from
  the five, at the suite's levels (−36 … −30 dBFS, broadband −42 … −38), 0.5 m or more
  inside the walls and 1.5 m or more apart;
- one robot (seven rooms in ten) or two, with a 20 cm pair (one in five: 10 cm), each
  stopping 5–8 times for 2 s at places 0.5 m inside the walls and 0.8 m or more from
  every source, facing anywhere;
- recorded at 48 kHz (seven in ten), 44.1 or 16 kHz, over a noise floor of
  −75 … −66 dBFS.

With ``lying``, the same rooms' victims lie 0.05–0.3 m above the floor and the robots'
pairs stand 0.35–0.6 m up (a stream of draws of their own), where otherwise all sit at
the scenario's one default height.

With ``moving``, the same rooms' robots are robots as they are (a stream of draws of
their own): each makes its own noise, from a fan 10–25 cm behind its pair (−75 … −65
dBFS 1 m away, a blade-pass of 200–400 Hz) and from motors while it drives (−54 … −46
dBFS), and it listens while it drives from a stop to the next one when they are
`DRIVE_LENGTH_M` apart (at 0.2–0.4 m/s, up to `DRIVES_MAX` drives a robot); other
stops it reaches without listening, as the standing rooms' robots reach all of theirs.

The tier says what the room is like: ``random: free field`` (one source, no echoes),
``random: reverberant`` (one source) or ``random: several sources``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from earshot.sim.scenario import Scenario, SourceKind, distance_to_segment_m, load_scenario

KINDS: tuple[SourceKind, ...] = ("voice", "knocking", "whistle", "beeper", "broadband")
WALL_MARGIN_M = 0.5
SOURCE_SPACING_MIN_M = 1.5
ROBOT_SOURCE_MIN_M = 0.8
LYING_SOURCE_HEIGHTS_M = (0.05, 0.3)
"""A lying victim's mouth above the floor, metres (drawn uniformly)."""
LYING_PAIR_HEIGHTS_M = (0.35, 0.6)
"""A rescue robot's microphone pair above the floor, metres (drawn uniformly)."""
DRIVE_LENGTH_M = (1.0, 3.0)
"""The shortest and longest listening drive, metres (one is rendered 10 pieces a second)."""
DRIVES_MAX = 1
"""The most listening drives a moving robot makes: a room's impulse responses are
rendered once for a stop, 10 times for every second of a drive."""


def random_scenario(seed: int, lying: bool = False, moving: bool = False) -> Scenario:
    """The scenario of the random room `seed` (the same seed, the same room).

    `lying`: the same room, its victims lying (`LYING_SOURCE_HEIGHTS_M` above the
    floor) below the robots' pairs (`LYING_PAIR_HEIGHTS_M`); else all at the scenario's
    one default height. `moving`: the same room, its robots making their own noise and
    listening on their drives between near stops (see the module's docstring).
    """
    rng = np.random.default_rng([seed, 0xEA25])
    width_m, depth_m = float(rng.uniform(6.0, 12.0)), float(rng.uniform(5.0, 10.0))
    rt60_s = 0.0 if rng.random() < 0.25 else float(rng.uniform(0.25, 0.8))
    count = int(rng.choice([1, 2, 3], p=[0.5, 0.3, 0.2]))
    sources: list[dict[str, Any]] = []
    while len(sources) < count:
        x_m, y_m = _inside(rng, width_m, depth_m)
        if _within((x_m, y_m), sources, SOURCE_SPACING_MIN_M):
            continue
        kind = KINDS[int(rng.integers(len(KINDS)))]
        level = rng.uniform(-42.0, -38.0) if kind == "broadband" else rng.uniform(-36.0, -30.0)
        sources.append(
            {
                "id": f"s{len(sources) + 1}",
                "kind": kind,
                "x_m": x_m,
                "y_m": y_m,
                "level_dbfs": round(float(level), 1),
            }
        )
    robots = []
    for number in range(1 if rng.random() < 0.7 else 2):
        stops: list[dict[str, Any]] = []
        stop_count = int(rng.integers(5, 9))
        while len(stops) < stop_count:
            x_m, y_m = _inside(rng, width_m, depth_m)
            if _within((x_m, y_m), sources, ROBOT_SOURCE_MIN_M):
                continue
            yaw_rad = round(float(rng.uniform(-math.pi, math.pi)), 3)
            stops.append({"stop": {"x_m": x_m, "y_m": y_m, "yaw_rad": yaw_rad, "listen_s": 2.0}})
        spacing_m = 0.1 if rng.random() < 0.2 else 0.2
        robots.append({"id": f"r{number + 1}", "mic_spacing_m": spacing_m, "route": stops})
    if count > 1:
        tier = "random: several sources"
    else:
        tier = "random: free field" if rt60_s == 0.0 else "random: reverberant"
    rate_hz = int(rng.choice([48000, 44100, 16000], p=[0.7, 0.15, 0.15]))
    if lying:
        heights = np.random.default_rng([seed, 0x4E16])  # a stream of its own: the same room
        for source in sources:
            source["height_m"] = round(float(heights.uniform(*LYING_SOURCE_HEIGHTS_M)), 2)
        for robot in robots:
            robot["mic_height_m"] = round(float(heights.uniform(*LYING_PAIR_HEIGHTS_M)), 2)
    if moving:
        motion = np.random.default_rng([seed, 0xD71E])  # a stream of its own: the same room
        for robot in robots:
            _set_moving(motion, robot, sources)
    return Scenario.model_validate(
        {
            "name": f"random-room-{seed}",
            "tier": tier,
            "description": f"A room drawn at random (seed {seed}).",
            "seed": seed,
            "sample_rate_hz": rate_hz,
            "room": {
                "size_m": [round(width_m, 2), round(depth_m, 2)],
                "height_m": round(float(rng.uniform(2.4, 3.2)), 2),
                "rt60_s": round(rt60_s, 2),
            },
            "noise": {"floor_dbfs": round(float(rng.uniform(-75.0, -66.0)), 1)},
            "sources": sources,
            "robots": robots,
        }
    )


def write_random_rooms(
    first_seed: int, count: int, directory: Path, lying: bool = False, moving: bool = False
) -> list[Path]:
    """Write the scenario files of rooms `first_seed` … `first_seed + count - 1`.

    With `lying`, their victims lie below the robots' pairs; with `moving`, their robots
    make their own noise and listen while driving (see `random_scenario`).

    Each is written as YAML, as a scenario file of the suite is, and read back through
    `load_scenario` (so it is one `earshot simulate` takes); a file that already holds
    the same scenario is left as it is.
    """
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in range(first_seed, first_seed + count):
        scenario = random_scenario(seed, lying, moving)
        fields = scenario.model_dump(mode="json", exclude_defaults=True)
        text = yaml.safe_dump(fields, sort_keys=False)
        path = directory / f"{scenario.name}.yaml"
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
        if load_scenario(path) != scenario:
            raise ValueError(f"{path}: the scenario does not read back as it was drawn")
        paths.append(path)
    return paths


def _set_moving(
    rng: np.random.Generator, robot: dict[str, Any], sources: list[dict[str, Any]]
) -> None:
    """Give a robot its own noise, and listening drives between its near stops.

    A drive keeps `ROBOT_SOURCE_MIN_M` from every source, as the stops do.
    """
    robot["ego_noise"] = {
        "x_m": round(float(-rng.uniform(0.1, 0.25)), 2),
        "y_m": round(float(rng.uniform(-0.1, 0.1)), 2),
        "fan_level_dbfs": round(float(rng.uniform(-75.0, -65.0)), 1),
        "fan_blade_pass_hz": round(float(rng.uniform(200.0, 400.0))),
        "motor_level_dbfs": round(float(rng.uniform(-54.0, -46.0)), 1),
    }
    xs_m = [source["x_m"] for source in sources]
    ys_m = [source["y_m"] for source in sources]
    route: list[dict[str, Any]] = []
    drives = 0
    for leg in robot["route"]:
        stop = (leg["stop"]["x_m"], leg["stop"]["y_m"])
        # Drawn at every leg, driven or not: the next robot's draws stay where they were.
        speed_m_s = round(float(rng.uniform(0.2, 0.4)), 2)
        if route and drives < DRIVES_MAX:
            last = (route[-1]["stop"]["x_m"], route[-1]["stop"]["y_m"])
            near = DRIVE_LENGTH_M[0] <= math.dist(last, stop) <= DRIVE_LENGTH_M[1]
            clear = distance_to_segment_m(xs_m, ys_m, last, stop) >= ROBOT_SOURCE_MIN_M
            if near and clear.all():
                route.append({"drive": {"waypoints_m": [last, stop], "speed_m_s": speed_m_s}})
                drives += 1
        route.append(leg)
    robot["route"] = route


def _within(point: tuple[float, float], sources: list[dict[str, Any]], distance_m: float) -> bool:
    """Whether a source lies closer to the point than `distance_m`."""
    return any(math.dist(point, (s["x_m"], s["y_m"])) < distance_m for s in sources)


def _inside(rng: np.random.Generator, width_m: float, depth_m: float) -> tuple[float, float]:
    """A point at least `WALL_MARGIN_M` inside the room's walls, to the centimetre."""
    x_m = rng.uniform(WALL_MARGIN_M, width_m - WALL_MARGIN_M)
    y_m = rng.uniform(WALL_MARGIN_M, depth_m - WALL_MARGIN_M)
    return round(float(x_m), 2), round(float(y_m), 2)
