"""A robot's route on its clock: when each leg is recorded, where the robot is meanwhile.

A stop is one pose held while the robot listens. A listening drive starts at its first
waypoint facing the second, runs straight from waypoint to waypoint at its speed and
turns on the spot at each corner. Between legs the robot moves without recording; the
pose table joins the end of one leg to the start of the next by a straight line.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

from earshot.angles import wrap_angle_rad
from earshot.audio.bundle_writer import TimedPose
from earshot.poses import Pose
from earshot.sim.scenario import Leg, Robot

POSE_TABLE_STEP_S = 0.1
"""A listening drive's pose table has a row at least this often."""

MIN_TRANSIT_S = 1.0
"""The shortest time between two legs: stopping, settling, starting the next recording."""


@dataclass(frozen=True)
class Motion:
    """A straight run or a turn on the spot, from `start` at `start_s` to `end` at `end_s`."""

    start_s: float
    end_s: float
    start: Pose
    end: Pose

    def pose_at(self, t_s: float) -> Pose:
        """The pose at `t_s` (clamped to the motion), moving and turning at constant rates."""
        span_s = self.end_s - self.start_s
        fraction = min(1.0, max(0.0, (t_s - self.start_s) / span_s)) if span_s > 0 else 1.0
        turn_rad = float(wrap_angle_rad(self.end.yaw_rad - self.start.yaw_rad))
        return Pose(
            self.start.x_m + fraction * (self.end.x_m - self.start.x_m),
            self.start.y_m + fraction * (self.end.y_m - self.start.y_m),
            float(wrap_angle_rad(self.start.yaw_rad + fraction * turn_rad)),
        )


@dataclass(frozen=True)
class TimedLeg:
    """A leg placed on the robot's clock: recorded from `start_s` for `duration_s`.

    `motions` follow each other without gaps; a stop has one that does not move.
    `driving` is True for a listening drive (its motors are running).
    """

    start_s: float
    duration_s: float
    motions: tuple[Motion, ...]
    driving: bool

    @property
    def end_s(self) -> float:
        """Robot-clock time the recording ends."""
        return self.start_s + self.duration_s

    def pose_at(self, t_s: float) -> Pose:
        """The robot's pose at robot-clock time `t_s` (clamped to the leg)."""
        for motion in self.motions:
            if t_s <= motion.end_s:
                return motion.pose_at(t_s)
        return self.motions[-1].end

    def pose_rows(self) -> list[TimedPose]:
        """The leg's rows of the pose table: its start and end, and every motion's corners.

        A drive also has a row at least every `POSE_TABLE_STEP_S`.
        """
        times_s = {self.start_s, self.end_s}
        times_s.update(motion.end_s for motion in self.motions)
        if self.driving:
            steps = math.ceil(self.duration_s / POSE_TABLE_STEP_S)
            times_s.update(self.start_s + i * self.duration_s / steps for i in range(steps))
        return [TimedPose(t_s, self.pose_at(t_s)) for t_s in sorted(times_s)]


def plan_route(robot: Robot) -> list[TimedLeg]:
    """Place every leg of a robot's route on its clock, from `robot.start_s` on."""
    legs: list[TimedLeg] = []
    clock_s = robot.start_s
    for leg in robot.route:
        motions = _motions(leg, robot.turn_rate_rad_s)
        if legs:
            clock_s += _transit_s(legs[-1].motions[-1].end, motions[0].start, robot)
        placed = tuple(
            Motion(clock_s + motion.start_s, clock_s + motion.end_s, motion.start, motion.end)
            for motion in motions
        )
        duration_s = motions[-1].end_s
        legs.append(TimedLeg(clock_s, duration_s, placed, leg.drive is not None))
        clock_s += duration_s
    return legs


def _motions(leg: Leg, turn_rate_rad_s: float) -> list[Motion]:
    """A leg's motions, timed from 0."""
    if leg.stop is not None:
        pose = Pose(leg.stop.x_m, leg.stop.y_m, leg.stop.yaw_rad)
        return [Motion(0.0, leg.stop.listen_s, pose, pose)]
    assert leg.drive is not None
    points = leg.drive.waypoints_m
    motions: list[Motion] = []
    clock_s = 0.0
    yaw_rad = _heading_rad(points[0], points[1])
    for start_m, end_m in itertools.pairwise(points):
        heading_rad = _heading_rad(start_m, end_m)
        turn_s = abs(float(wrap_angle_rad(heading_rad - yaw_rad))) / turn_rate_rad_s
        if turn_s > 0:
            corner_from, corner_to = Pose(*start_m, yaw_rad), Pose(*start_m, heading_rad)
            motions.append(Motion(clock_s, clock_s + turn_s, corner_from, corner_to))
            clock_s += turn_s
        run_s = math.dist(start_m, end_m) / leg.drive.speed_m_s
        motions.append(
            Motion(clock_s, clock_s + run_s, Pose(*start_m, heading_rad), Pose(*end_m, heading_rad))
        )
        clock_s += run_s
        yaw_rad = heading_rad
    return motions


def _transit_s(end: Pose, start: Pose, robot: Robot) -> float:
    """Time to get from one leg's last pose to the next leg's first: drive, then turn."""
    drive_s = math.hypot(start.x_m - end.x_m, start.y_m - end.y_m) / robot.drive_speed_m_s
    turn_s = abs(float(wrap_angle_rad(start.yaw_rad - end.yaw_rad))) / robot.turn_rate_rad_s
    return max(MIN_TRANSIT_S, drive_s + turn_s)


def _heading_rad(start_m: tuple[float, float], end_m: tuple[float, float]) -> float:
    """The heading, counter-clockwise from +x, of the line from `start_m` to `end_m`."""
    return math.atan2(end_m[1] - start_m[1], end_m[0] - start_m[0])
