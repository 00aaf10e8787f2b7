"""Ego-noise: lags that stay put in the robot frame wherever the robot goes.

A fan or a motor fixed to the robot's body is heard at one lag (in the robot frame) from
every pose, however the robot is placed: the delay between the microphones depends only
on where the noise sits on the body. A source in the world is heard at a lag that
changes with the pose. So a lag that recurs in the pose readings of one robot, from
poses that no single place in the world could be heard at that lag from, is the
robot's own noise; the readings of that robot then look past it (see
`measurement.pose_reading`).

The test is causal (it uses the robot's poses so far, up to `HISTORY_POSES` of them),
so that a live map fused reading by reading and a replay of the same log agree.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters

HISTORY_POSES = 24
"""The last poses of each robot the test looks at: ego-noise is there at every pose."""

PLACE_TOLERANCE_FACTOR = 2.0
"""A place explains a pose's lag within this many times `ego_lag_tolerance_samples`.

A robot-fixed noise's lag is steady to a fraction of a sample, which is what groups
poses' lags as one; a world source's lags are each measured with the estimator's own
error, and in rooms the floor's and ceiling's images pull them by 0.5 to 1.5 samples
(see `docs/accuracy.md`, "Where the error comes from in rooms"). Within the grouping
tolerance alone, a voice kept at one relative bearing was taken for the robot's noise
(an ego-noise tier's voice lost in 8 of 12 held-out draws, 4 with this factor)."""

NEAREST_PLACE_M = 0.5
"""A place explains a pose's lag only this far from the pair or farther.

Nearer, the place is the robot's own body (a rescue robot is 0.3 to 0.7 m across, its
pair on it), where no source of the world sounds. Two poses' bearings cross at either
one's own centre when the robot left from there: a drive's first stop and the drive's
poses, its motors behind the pair all along, met beside the stop, and the motors' lag
was left among the drive's bearings until the next stop (in 100 rooms with noisy
robots listening on drives, 43 sources found in 87 candidates, against 42 in 84;
0.3 m and 1 m found the same)."""

FloatArray = npt.NDArray[np.float64]


class PoseHistory:
    """A robot's last pose readings (up to `HISTORY_POSES`), oldest first, and their lags sorted.

    A reading's peaks are taken before any is set aside (see `EgoNoiseTracker.update`).
    """

    def __init__(self) -> None:
        """No pose yet."""
        self.poses: deque[Measurement] = deque(maxlen=HISTORY_POSES)
        self._sorted_lags: list[float] = []
        """Every lag of the poses but NaNs (which lie near none), ascending."""

    def append(self, reading: Measurement) -> None:
        """Record a pose reading, leaving the oldest out past `HISTORY_POSES`."""
        if len(self.poses) == HISTORY_POSES:
            for lag in self.poses[0].peak_lags_samples:
                if lag == lag:  # not NaN
                    self._sorted_lags.remove(lag)
        self.poses.append(reading)
        for lag in reading.peak_lags_samples:
            if lag == lag:
                bisect.insort(self._sorted_lags, lag)

    def lags_near(self, lag: float, within: float) -> int:
        """How many of the poses' lags lie within `within` of `lag` (all, for a NaN lag)."""
        lags = self._sorted_lags
        return bisect.bisect_right(lags, lag + within) - bisect.bisect_left(lags, lag - within)

    def copy(self) -> PoseHistory:
        """A history of the same poses, to record more in without changing this one."""
        copied = PoseHistory()
        copied.poses.extend(self.poses)
        copied._sorted_lags = self._sorted_lags.copy()
        return copied


@dataclass(frozen=True)
class EgoFinding:
    """What a pose reading tells of its robot's ego-noise.

    `lags` are the reading's own peaks that are ego-noise; `known` is every robot's
    ego lags once the reading is taken into account (see `EgoNoiseTracker.known`).
    """

    lags: tuple[float, ...]
    known: dict[str, tuple[float, ...]]


class EgoNoiseTracker:
    """Finds each robot's ego-noise lags from its pose readings, one pose at a time."""

    def __init__(self, params: Parameters) -> None:
        """No pose seen yet; the thresholds come from the `ego_*` parameters."""
        self.params = params
        self._history: dict[str, PoseHistory] = {}
        self._known: dict[str, tuple[float, ...]] = {}
        """Each robot's ego lags so far: replaced at each pose that changes them, never changed."""

    def update(self, reading: Measurement) -> EgoFinding:
        """Record a pose reading (its peaks before any are set aside); return what it finds.

        The reading's ego lags are those of its peaks that at least `ego_poses_min` of
        the robot's poses so far (and at least `ego_share_min` of them) also hold,
        within `ego_lag_tolerance_samples`, and that no one place within the reliable
        range explains from all those poses (within `PLACE_TOLERANCE_FACTOR` times that
        tolerance: a world source's lags carry the estimator's error). A lag found
        replaces the robot's known ones within the tolerance of it; a known lag that
        the robot's recent poses no longer hold as often is dropped: several world
        sources, or a tone's aliases, can meet at one lag in a mission's first few
        poses, but a noise fixed to the robot is heard again at nearly every pose.
        """
        history = self._history.get(reading.robot)
        if history is None:
            history = self._history[reading.robot] = PoseHistory()
        history.append(reading)
        finding = self._finding(reading, history)
        self._known = finding.known
        return finding

    def would_find(self, reading: Measurement) -> EgoFinding:
        """What `update` would return for a pose reading, recording nothing.

        Costs a copy of the robot's history (at most `HISTORY_POSES` poses) beside the test.
        """
        recorded = self._history.get(reading.robot)
        history = PoseHistory() if recorded is None else recorded.copy()
        history.append(reading)
        return self._finding(reading, history)

    def known(self) -> dict[str, tuple[float, ...]]:
        """Every robot's ego lags so far (the latest estimate of each), by robot.

        The tracker replaces this mapping when a pose changes them, and never changes
        it: it stays what it was when asked.
        """
        return self._known

    def known_lags(self, robot: str) -> tuple[float, ...]:
        """The robot's ego lags so far (the latest estimate of each)."""
        return self._known.get(robot, ())

    def _finding(self, reading: Measurement, history: PoseHistory) -> EgoFinding:
        """The reading's ego lags and the robots' known ones after it, given its history."""
        found = self._ego_lags(reading, history)
        tolerance = self.params.ego_lag_tolerance_samples
        before = self.known_lags(reading.robot)
        kept = tuple(
            lag
            for lag in before
            if all(abs(lag - other) > tolerance for other in found) and self._recurs(lag, history)
        )
        if not found and kept == before:
            return EgoFinding(found, self._known)
        return EgoFinding(found, {**self._known, reading.robot: (*kept, *found)})

    def _needed(self, history: PoseHistory) -> int:
        """How many of the history's poses must hold a lag for it to be the robot's noise."""
        share = math.ceil(self.params.ego_share_min * len(history.poses))
        return max(self.params.ego_poses_min, share)

    def _recurs(self, lag: float, history: PoseHistory) -> bool:
        """Whether enough of the history's poses hold a peak within the tolerance of `lag`."""
        return self._members(lag, history) is not None

    def _ego_lags(self, reading: Measurement, history: PoseHistory) -> tuple[float, ...]:
        """The reading's peaks that are ego-noise, given the robot's history up to it."""
        if len(history.poses) < self.params.ego_poses_min:
            return ()
        return tuple(lag for lag in reading.peak_lags_samples if self._is_ego(lag, history))

    def _is_ego(self, lag: float, history: PoseHistory) -> bool:
        members = self._members(lag, history)
        return members is not None and not explained_by_one_place(
            members,
            PLACE_TOLERANCE_FACTOR * self.params.ego_lag_tolerance_samples,
            self.params.reliable_range_m,
        )

    def _members(self, lag: float, history: PoseHistory) -> list[tuple[PairGeometry, float]] | None:
        """The poses holding `lag` (each its pair and its nearest lag), if enough do.

        None when fewer than `_needed` of the history's poses hold a peak within
        `ego_lag_tolerance_samples` of it.
        """
        tolerance = self.params.ego_lag_tolerance_samples
        poses = history.poses
        needed = self._needed(history)
        # The lags within twice the tolerance (room for rounding) outnumber the poses
        # holding one within it: too few, and no pose need be looked at.
        if history.lags_near(lag, 2 * tolerance) < needed:
            return None
        members: list[tuple[PairGeometry, float]] = []
        for seen, pose in enumerate(poses):
            if len(members) + len(poses) - seen < needed:
                return None  # too few poses left to hold it
            # The pose's lag nearest to this one within the tolerance (the first of equals).
            nearest: float | None = None
            nearest_gap = tolerance
            for other in pose.peak_lags_samples:
                gap = abs(other - lag)
                if gap <= tolerance and (nearest is None or gap < nearest_gap):
                    nearest, nearest_gap = other, gap
            if nearest is not None:
                members.append((pose.pair, nearest))
        return members if len(members) >= needed else None


def without_lags(
    look: Measurement, lags: tuple[float, ...], tolerance_samples: float
) -> Measurement:
    """The look without its peaks within `tolerance_samples` of `lags` (its robot's ego lags).

    A pose heard before its robot's ego-noise was known keeps that noise among its
    peaks; once known, such a bearing explains no source.
    """
    keep = [
        index
        for index, lag in enumerate(look.peak_lags_samples)
        if all(abs(lag - other) > tolerance_samples for other in lags)
    ]
    if len(keep) == len(look.peak_lags_samples):
        return look
    return replace(
        look,
        peak_lags_samples=tuple(look.peak_lags_samples[i] for i in keep),
        peak_scores=tuple(look.peak_scores[i] for i in keep),
    )


def explained_by_one_place(
    members: list[tuple[PairGeometry, float]], tolerance_samples: float, range_m: float
) -> bool:
    """Whether one point within `range_m` of every pose gives each pose its lag.

    The point lies `NEAREST_PLACE_M` from every pose or farther.

    The poses are their pairs, placed in the map frame. The candidates are the
    crossings of the poses' bearings, two by two (each lag is a pair of mirrored rays);
    a point explains a pose when the lag a source there would make is within
    `tolerance_samples` of the pose's own. Poses that one direction explains (one of
    their bearings, the same for all) locate no point, and are not explained: a robot
    driving straight hears its own noise behind the pair at one lag, as it would a place
    far ahead on its line. In 100 rooms drawn at random with robots noisy and listening
    on drives, the motors' lag was otherwise left among the drives' bearings (34 of 162
    sources found in 74 candidates, against 33 in 82).
    """
    centers = np.array([pair.center_m for pair, _ in members], dtype=np.float64)
    axes = np.array([pair.axis_rad for pair, _ in members], dtype=np.float64)
    k = np.array([pair.max_lag_samples for pair, _ in members], dtype=np.float64)
    lags = np.array([lag for _, lag in members], dtype=np.float64)
    opening = np.arccos(np.clip(lags / k, -1.0, 1.0))
    directions = np.concatenate([axes + opening, axes - opening])
    origins = np.concatenate([centers, centers])
    points = _crossings(origins, directions)
    if points.size == 0:
        return False
    dx = points[:, np.newaxis, 0] - centers[np.newaxis, :, 0]
    dy = points[:, np.newaxis, 1] - centers[np.newaxis, :, 1]
    predicted = k * np.cos(np.arctan2(dy, dx) - axes)
    ranges_m = np.hypot(dx, dy)
    fits = (
        (np.abs(predicted - lags) <= tolerance_samples)
        & (ranges_m <= range_m)
        & (ranges_m >= NEAREST_PLACE_M)
    )
    if not fits.all(axis=1).any():
        return False
    # Poses that one direction of the map frame explains as well (a place too far to
    # change bearing between them: a robot driving straight, its own noise on its
    # front-back line) see any place along that direction alike: none is located.
    far = k * np.cos(directions[:, np.newaxis] - axes[np.newaxis, :])
    return not bool((np.abs(far - lags) <= tolerance_samples).all(axis=1).any())


def _crossings(origins: FloatArray, directions: FloatArray) -> FloatArray:
    """Every point where two of the rays (origin, direction) cross ahead of both origins."""
    ux, uy = np.cos(directions), np.sin(directions)
    i, j = np.triu_indices(directions.size, k=1)
    denominator = ux[i] * uy[j] - uy[i] * ux[j]
    dx = origins[j, 0] - origins[i, 0]
    dy = origins[j, 1] - origins[i, 1]
    usable = np.abs(denominator) > 1e-9
    safe = np.where(usable, denominator, 1.0)
    along_i = (dx * uy[j] - dy * ux[j]) / safe
    along_j = (dx * uy[i] - dy * ux[i]) / safe
    ahead = usable & (along_i > 0) & (along_j > 0)
    points: FloatArray = np.stack(
        [origins[i, 0] + along_i * ux[i], origins[i, 1] + along_i * uy[i]], axis=1
    )[ahead]
    return points
