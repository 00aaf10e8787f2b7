"""`earshot demo`: simulate a mission, then show its bearings and where the victim is heard from."""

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
from earshot.sim.demo_mission import SPEED_OF_SOUND_M_S, demo_mission
from earshot.triangulation import Fix, triangulate_zones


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


def run_demo(directory: Path, params: Parameters, console: Console, seed: int = 7) -> Fix | None:
    """Simulate the demo mission into `directory`, replay it and print what it heard.

    Returns the triangulated fix of the victim (None if too few stops heard it).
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
    fix = triangulate_zones([(h.x_m, h.y_m) for h in heard], [h.world_rad for h in heard])
    console.print(f"Simulated bundle: {directory}")
    console.print(_bearing_table(heard))
    victim_x, victim_y = mission.victim_m
    if fix is None:
        console.print("[red]Too few stops heard the victim to triangulate.[/red]")
    else:
        error_m = math.hypot(fix.x_m - victim_x, fix.y_m - victim_y)
        console.print(
            f"Heard from x = {fix.x_m:.2f} m, y = {fix.y_m:.2f} m "
            f"(rays within {fix.rms_m:.2f} m RMS); the simulated victim is at "
            f"x = {victim_x:.2f} m, y = {victim_y:.2f} m, {error_m:.2f} m away."
        )
    return fix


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
