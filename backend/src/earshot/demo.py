"""`earshot demo`: simulate a mission, show its bearings, and where the map puts the victim."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.table import Table

from earshot.angles import wrap_angle_rad
from earshot.audio.bundle import open_bundle
from earshot.audio.bundle_writer import write_bundle
from earshot.bearings import bearing_records
from earshot.params import Parameters
from earshot.replay import Replay, replay
from earshot.sim.demo_mission import SPEED_OF_SOUND_M_S, demo_mission


@dataclass(frozen=True)
class HeardFrom:
    """One stop's strongest bearing, in the map frame (both halves of its zone)."""

    recording: str
    x_m: float
    y_m: float
    yaw_rad: float
    robot_angle_rad: float
    world_rad: tuple[float, float]
    score: float


def run_demo(directory: Path, params: Parameters, console: Console, seed: int = 7) -> Replay:
    """Simulate the demo mission into `directory`, replay it and print what it heard.

    Prints each stop's bearing, then the victim candidates of the fused map; returns
    the replay.
    """
    mission = demo_mission(seed)
    write_bundle(directory, "demo", [mission.robot], SPEED_OF_SOUND_M_S)
    bundle = open_bundle(directory)
    robot = bundle.robots[0]
    heard: list[HeardFrom] = []
    for record in bearing_records(bundle, params, per_recording=True):
        pose = robot.poses.at(record["t_s"])
        if pose is None or not record["peaks"]:
            continue
        best = record["peaks"][0]
        heard.append(
            HeardFrom(
                recording=record["file"],
                x_m=pose.x_m,
                y_m=pose.y_m,
                yaw_rad=pose.yaw_rad,
                robot_angle_rad=best["angle_rad"],
                world_rad=(
                    float(wrap_angle_rad(pose.yaw_rad + best["angle_rad"])),
                    float(wrap_angle_rad(pose.yaw_rad + best["mirror_angle_rad"])),
                ),
                score=best["score"],
            )
        )
    console.print(f"Simulated bundle: {directory}")
    console.print(_bearing_table(heard))
    result = replay(bundle, params)
    victim_x, victim_y = mission.victim_m
    console.print(
        f"The simulated victim is at x = {victim_x:.2f} m, y = {victim_y:.2f} m. "
        f"The {params.sensor_model} map of {result.fusion.counts.poses} poses holds "
        f"{len(result.candidates)} candidate(s):"
    )
    for tracked in result.candidates:
        region = tracked.region
        error_m = math.hypot(region.x_m - victim_x, region.y_m - victim_y)
        console.print(
            f"  candidate {tracked.id} at x = {region.x_m:.2f} m, y = {region.y_m:.2f} m, "
            f"confidence {region.confidence:.2f}, {error_m:.2f} m from the victim"
        )
    return result


def _bearing_table(heard: list[HeardFrom]) -> Table:
    table = Table(title="Bearings per stop (degrees; the pair cannot tell front from back)")
    for column in (
        "recording",
        "robot x, y (m)",
        "yaw",
        "robot frame",
        "map frame",
        "mirror",
        "score",
    ):
        table.add_column(column, justify="right")
    for h in heard:
        table.add_row(
            h.recording,
            f"{h.x_m:.2f}, {h.y_m:.2f}",
            f"{math.degrees(h.yaw_rad):.1f}",
            f"{math.degrees(h.robot_angle_rad):.1f}",
            f"{math.degrees(h.world_rad[0]):.1f}",
            f"{math.degrees(h.world_rad[1]):.1f}",
            f"{h.score:.2f}",
        )
    return table
