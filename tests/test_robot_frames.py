"""Victims are found in the world: how a team draws its robot's frame must not move them.

Another team's bundle may put the pair across the robot or along it, off its reference
point, and list the microphones either way round. The same microphones at the same
places in the world, heard the same, must give the same victims.
"""

import csv
import json
import math
import shutil
from pathlib import Path

import pytest
import soundfile

from earshot.audio.bundle import open_bundle
from earshot.export.victims import Victim
from earshot.params import Parameters
from earshot.replay import replay_bundle


def _redrawn(
    bundle: Path, out: Path, turn_rad: float, origin_m: tuple[float, float], swap: bool
) -> Path:
    """The bundle in a robot frame turned by `turn_rad`, its origin at `origin_m` of the old.

    Each pose moves to the new origin and turns with the frame, each microphone is
    written in the new frame, so that every microphone stays where it was in the world;
    with `swap`, the microphones are listed the other way round, and so are every
    recording's channels.
    """
    shutil.copytree(bundle, out)
    session = json.loads((out / "session.json").read_text())
    ox, oy = origin_m
    cos, sin = math.cos(turn_rad), math.sin(turn_rad)
    for robot in session["robots"]:
        mics = [
            [cos * (x - ox) + sin * (y - oy), -sin * (x - ox) + cos * (y - oy)]
            for x, y in robot["mics"]
        ]
        robot["mics"] = mics[::-1] if swap else mics
        for recording in robot["recordings"]:
            wav = out / recording["file"]
            samples, rate = soundfile.read(wav, dtype="float32", always_2d=True)
            subtype = soundfile.info(str(wav)).subtype
            soundfile.write(wav, samples[:, ::-1] if swap else samples, rate, subtype=subtype)
        table = out / robot["poses"]
        rows = list(csv.DictReader(table.open()))
        with table.open("w") as poses:
            poses.write("t_s,x_m,y_m,yaw_rad\n")
            for row in rows:
                x, y, yaw = float(row["x_m"]), float(row["y_m"]), float(row["yaw_rad"])
                moved_x = x + math.cos(yaw) * ox - math.sin(yaw) * oy
                moved_y = y + math.sin(yaw) * ox + math.cos(yaw) * oy
                poses.write(f"{row['t_s']},{moved_x:.9f},{moved_y:.9f},{yaw + turn_rad:.9f}\n")
    (out / "session.json").write_text(json.dumps(session))
    return out


@pytest.mark.parametrize(
    ("turn_rad", "origin_m", "swap"),
    [
        (math.pi / 2, (0.0, 0.0), False),  # the pair along the robot instead of across it
        (0.7, (0.15, -0.05), False),  # turned and off the robot's reference point
        (0.0, (0.0, 0.0), True),  # the microphones listed the other way round
        (-2.0, (-0.1, 0.2), True),
    ],
)
def test_the_same_microphones_in_another_robot_frame_find_the_same_victims(
    example_bundle: Path,
    example_victims: list[Victim],
    tmp_path: Path,
    turn_rad: float,
    origin_m: tuple[float, float],
    swap: bool,
) -> None:
    redrawn = _redrawn(example_bundle, tmp_path / "redrawn", turn_rad, origin_m, swap)
    assert json.loads((redrawn / "session.json").read_text()) != json.loads(
        (example_bundle / "session.json").read_text()
    )
    victims = replay_bundle(open_bundle(redrawn), Parameters()).victims
    assert len(example_victims) == len(victims) == 1
    for before, after in zip(example_victims, victims, strict=True):
        assert math.hypot(after.x_m - before.x_m, after.y_m - before.y_m) < 0.005
        assert after.confidence == pytest.approx(before.confidence, abs=0.01)
    assert math.hypot(victims[0].x_m - 5.2, victims[0].y_m - 3.9) < 0.3
