import math
from collections import deque

import numpy as np
import pytest

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.candidates import find_regions
from earshot.fusion.egonoise import HISTORY_POSES, EgoNoiseTracker, explained_by_one_place
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters

GRID = GridGeometry.spanning(-1.0, -1.0, 7.0, 6.0, 0.05)
SOURCE = (3.0, 2.5)
FAN_LAG = -9.6
"""A fan 18 cm behind and 8 cm right of the pair: the same lag from every pose."""


def facing_off(x: float, y: float, off_rad: float) -> tuple[float, float, float]:
    return x, y, math.atan2(SOURCE[1] - y, SOURCE[0] - x) + off_rad


# A robot going round the source, its front (the broadside) up to 40° off the source.
STOPS = [
    facing_off(0.8, 0.6, 0.3),
    facing_off(3.2, 0.3, -0.5),
    facing_off(5.4, 0.9, 0.6),
    facing_off(5.6, 3.8, -0.2),
    facing_off(3.4, 4.9, 0.7),
    facing_off(0.9, 4.2, -0.6),
]


def pair_at(x: float, y: float, yaw: float) -> PairGeometry:
    return PairGeometry(0.2, yaw + math.pi / 2, (x, y), 48000.0, 343.0)


def lag_of(pair: PairGeometry, point: tuple[float, float]) -> float:
    cx, cy = pair.center_m
    return pair.lag_samples_of_direction(math.atan2(point[1] - cy, point[0] - cx))


def bump(lags: np.ndarray, lag: float, height: float, half_width: float) -> np.ndarray:
    """A peak `height` high whose lobe is `half_width` lags wide either side."""
    lobe = np.abs(lags - lag) < half_width
    return height * np.cos((lags - lag) * math.pi / (2 * half_width)) * lobe


def stop_readings(
    stop: int, rng: np.random.Generator, fan: bool = True, source: bool = True
) -> list[Measurement]:
    """Eight windows from one stop: a loud, wide fan lobe and a weaker world source."""
    pair = pair_at(*STOPS[stop])
    lags = np.arange(-pair.max_integer_lag, pair.max_integer_lag + 1, dtype=np.float64)
    readings = []
    for window in range(8):
        evidence = rng.normal(0.0, 1.0, lags.size)
        if fan:
            evidence += bump(lags, FAN_LAG, 30.0, 6.0) - bump(lags, FAN_LAG + 9.0, 6.0, 3.0)
        if source:
            evidence += bump(lags, lag_of(pair, SOURCE), 10.0, 2.5)
        readings.append(
            Measurement(
                robot="r1",
                t_s=20.0 * stop + 0.25 * window,
                pair=pair,
                energy_dbfs=-30.0,
                evidence=evidence.astype(np.float32),
                noise_deviation=1.0,
                peak_lags_samples=(),
                peak_scores=(),
            )
        )
    return readings


def mission(fan: bool = True, source: bool = True, seed: int = 3) -> list[Measurement]:
    rng = np.random.default_rng(seed)
    return [m for stop in range(len(STOPS)) for m in stop_readings(stop, rng, fan, source)]


def candidates(measurements: list[Measurement], params: Parameters) -> list[tuple[float, float]]:
    fusion = Fusion(GRID, params)
    fusion.add_all(measurements)
    regions = find_regions(fusion.layers, params, fusion.looks)
    return [(region.x_m, region.y_m) for region in regions]


def test_the_fans_lag_is_found_and_the_world_source_is_heard_past_it() -> None:
    params = Parameters()
    fusion = Fusion(GRID, params)
    fusion.add_all(mission())
    later = fusion.looks[params.ego_poses_min - 1 :]
    assert later, "every stop after the first few must still hear the source"
    for look in later:
        assert look.peak_lags_samples[0] == pytest.approx(lag_of(look.pair, SOURCE), abs=0.5)
        assert all(abs(lag - FAN_LAG) > 1.0 for lag in look.peak_lags_samples)


def test_a_robot_fixed_source_and_a_world_source_give_one_candidate_at_the_world_source() -> None:
    found = candidates(mission(), Parameters())
    assert len(found) == 1
    assert math.dist(found[0], SOURCE) < 0.15


def test_without_the_ego_noise_stage_the_fan_masks_the_source() -> None:
    # ego_poses_min above the number of stops switches the stage off.
    found = candidates(mission(), Parameters(ego_poses_min=100))
    assert all(math.dist(xy, SOURCE) > 0.5 for xy in found)


def test_the_fan_alone_makes_no_candidate() -> None:
    assert candidates(mission(source=False), Parameters()) == []


@pytest.mark.parametrize("lag_errors", [(0.0,) * 6, (0.63, -0.56, 0.21, -0.7, 0.56, -0.28)])
def test_a_world_source_seen_at_one_lag_from_every_pose_is_not_ego_noise(
    lag_errors: tuple[float, ...],
) -> None:
    # Poses on a circle round the source, each facing along the circle: the source is
    # at the same robot-frame lag from all of them, yet one place explains them all,
    # also when each lag is measured up to 0.7 samples off, as echoes pull them (with
    # the grouping tolerance of 1 sample alone, three of these poses took it for the
    # robot's noise).
    params = Parameters()
    tracker = EgoNoiseTracker(params)
    found = []
    for i in range(6):
        angle = i * math.tau / 6
        x, y = SOURCE[0] + 2.0 * math.cos(angle), SOURCE[1] + 2.0 * math.sin(angle)
        pair = pair_at(x, y, angle + math.pi / 2 + 0.3)
        lag = lag_of(pair, SOURCE) + lag_errors[i]
        reading = Measurement(
            "r1", float(i), pair, -30.0, np.zeros(57, np.float32), 1.0, (lag,), (0.5,)
        )
        found.append(tracker.update(reading).lags)
    assert found == [()] * 6


def test_world_sources_meeting_at_one_lag_early_on_are_no_ego_noise_for_long() -> None:
    # The first three poses each hear a different world source at the robot-frame lag
    # 8 (no one place explains them): taken for the robot's noise at the third. The
    # next poses hear the sources elsewhere; a fan would still be there, so the lag
    # goes as soon as too few of the recent poses hold it, and the bearings it took
    # from the looks are theirs again.
    params = Parameters()
    tracker = EgoNoiseTracker(params)
    poses = [(0.0, 0.0, 0.0), (4.0, 0.5, 1.2), (1.0, 5.0, -2.0), (3.0, 3.0, 0.4), (5.0, 5.0, 2.5)]
    known = []
    for i, (x, y, yaw) in enumerate(poses):
        lags = (8.0,) if i < 3 else (-20.0 + 5.0 * i,)
        reading = Measurement(
            "r1", float(i), pair_at(x, y, yaw), -30.0, np.zeros(57, np.float32), 1.0, lags, (0.5,)
        )
        would = tracker.would_find(reading)
        assert tracker.update(reading) == would
        known.append(tracker.known_lags("r1"))
    assert known == [(), (), (8.0,), (), ()]
    # A fan heard at four poses of five (one masked) is the robot's noise at the end.
    tracker = EgoNoiseTracker(params)
    for i, (x, y, yaw) in enumerate(poses):
        lags = (-9.6,) if i != 3 else (2.0,)
        reading = Measurement(
            "r1", float(i), pair_at(x, y, yaw), -30.0, np.zeros(57, np.float32), 1.0, lags, (0.5,)
        )
        tracker.update(reading)
    assert tracker.known_lags("r1") == (-9.6,)


def test_explained_by_one_place_holds_for_a_world_source_only() -> None:
    def pose(stop: int, lag: float) -> tuple[PairGeometry, float]:
        return pair_at(*STOPS[stop]), lag

    world = [pose(i, lag_of(pair_at(*STOPS[i]), SOURCE)) for i in range(4)]
    assert explained_by_one_place(world, 1.0, 5.0)
    robot_fixed = [pose(i, FAN_LAG) for i in range(4)]
    assert not explained_by_one_place(robot_fixed, 1.0, 5.0)
    # Beyond the reliable range, the world source explains nothing.
    assert not explained_by_one_place(world, 1.0, 1.0)


def test_poses_in_line_with_a_place_do_not_place_it() -> None:
    # A listening drive straight along x, the robot facing along it: its motors behind
    # the pair, on its front-back axis, are heard at the broadside from every pose (each
    # lag up to 0.3 samples off), as a place straight ahead on the line would be. The
    # poses see that place from one bearing, so it explains them no better than any other
    # along the line would: the lag is the robot's.
    rng = np.random.default_rng(5)
    errors = rng.uniform(-0.3, 0.3, 20)
    drive = [pair_at(0.5 + 0.1 * i, 2.0, 0.0) for i in range(20)]
    ahead = [(pair, lag_of(pair, (4.5, 2.0)) + e) for pair, e in zip(drive, errors, strict=True)]
    assert not explained_by_one_place(ahead, 1.0, 5.0)
    # A source beside the line is seen from bearings that sweep as the robot passes it.
    beside = [(pair, lag_of(pair, (1.5, 3.5)) + e) for pair, e in zip(drive, errors, strict=True)]
    assert explained_by_one_place(beside, 1.0, 5.0)


def test_a_drive_from_a_stop_does_not_place_its_noise_at_the_stop() -> None:
    # The robot stood at (0.5, 2) facing 20° off the drive, then drove along x (its pair
    # 3 cm off its centre line): its motors, behind the pair, are heard at the broadside
    # from the stop and from every pose of the drive. The stop's front-back line and the
    # drive's cross 9 cm behind the stop, where the robot stood: no place of the world.
    stop = pair_at(0.5, 2.0, math.radians(20.0))
    drive = [pair_at(0.6 + 0.1 * i, 2.03, 0.0) for i in range(12)]
    motors = [(pair, 0.0) for pair in [stop, *drive]]
    assert not explained_by_one_place(motors, 2.0, 5.0)
    # A source 0.6 m behind the stop, on its line and the drive's: a place, heard so.
    behind = (0.5 - 0.6 * math.cos(math.radians(20.0)), 2.0 - 0.6 * math.sin(math.radians(20.0)))
    heard = [(pair, lag_of(pair, behind)) for pair in [stop, *drive]]
    assert explained_by_one_place(heard, 2.0, 5.0)


def test_bearings_heard_before_the_fan_was_known_explain_nothing_once_it_is() -> None:
    params = Parameters()
    fusion = Fusion(GRID, params)
    fusion.add_all(mission())
    early = fusion.looks[0]
    assert early.peak_lags_samples[0] == pytest.approx(FAN_LAG, abs=1.0)
    assert fusion.ego_noise.known_lags("r1") == pytest.approx((FAN_LAG,), abs=1.0)
    cleaned = fusion.source_looks()
    assert len(cleaned) == len(fusion.looks)
    assert all(abs(lag - FAN_LAG) > 1.0 for look in cleaned for lag in look.peak_lags_samples)
    # What no ego lag touches is left as it was.
    assert cleaned[-1] is fusion.looks[-1]


def plain_ego_lags(
    history: deque[Measurement], reading: Measurement, params: Parameters
) -> tuple[float, ...]:
    """The ego test pose by pose, as it was before the history's sorted lags ruled lags out."""
    tolerance = params.ego_lag_tolerance_samples
    if len(history) < params.ego_poses_min:
        return ()
    found = []
    for lag in reading.peak_lags_samples:
        needed = max(params.ego_poses_min, math.ceil(params.ego_share_min * len(history)))
        members = []
        for pose in history:
            gaps = [abs(other - lag) for other in pose.peak_lags_samples]
            within = [i for i, gap in enumerate(gaps) if gap <= tolerance]
            if within:
                nearest = min(within, key=lambda i: gaps[i])  # the first of equals
                members.append((pose.pair, pose.peak_lags_samples[nearest]))
        if len(members) >= needed and not explained_by_one_place(
            members, tolerance, params.reliable_range_m
        ):
            found.append(lag)
    return tuple(found)


def plain_known(
    known: tuple[float, ...],
    found: tuple[float, ...],
    history: deque[Measurement],
    params: Parameters,
) -> tuple[float, ...]:
    """A robot's ego lags after a pose: found ones replace those near them; the rest stay
    while as many of the recent poses hold them as finding them took."""
    tolerance = params.ego_lag_tolerance_samples
    needed = max(params.ego_poses_min, math.ceil(params.ego_share_min * len(history)))
    kept = tuple(
        lag
        for lag in known
        if all(abs(lag - other) > tolerance for other in found)
        and sum(any(abs(o - lag) <= tolerance for o in pose.peak_lags_samples) for pose in history)
        >= needed
    )
    return (*kept, *found)


@pytest.mark.parametrize("tolerance", [1.0, 0.25])
def test_the_ego_test_is_the_plain_pose_by_pose_one(tolerance: float) -> None:
    # Two robots wandering, their lags drawn near a few recurring ones (a fan's, and
    # lags a tolerance apart, at the edge of it), some poses heard past HISTORY_POSES.
    # A share low enough that chance recurrences pass it, and fade out of it.
    params = Parameters(ego_lag_tolerance_samples=tolerance, ego_share_min=0.4)
    rng = np.random.default_rng(9)
    tracker = EgoNoiseTracker(params)
    histories: dict[str, deque[Measurement]] = {}
    recurring = np.array([-9.6, -9.6 + tolerance, 3.0, 3.0 - tolerance, 20.0])
    known: dict[str, tuple[float, ...]] = {}
    found = dropped = 0
    for pose in range(4 * HISTORY_POSES):
        robot = f"r{pose % 2}"
        x, y = rng.uniform(0.0, 6.0, 2)
        pair = pair_at(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        count = int(rng.integers(0, 4))
        lags = rng.choice(recurring, count) + rng.choice([0.0, 0.0, 1e-9, -1e-9], count)
        peaks = tuple(float(lag) for lag in lags)
        if pose % 17 == 5:
            peaks = (*peaks, math.nan)
        reading = Measurement(
            robot,
            float(pose),
            pair,
            -30.0,
            np.zeros(57, np.float32),
            1.0,
            peaks,
            (0.5,) * len(peaks),
        )
        history = histories.setdefault(robot, deque(maxlen=HISTORY_POSES))
        history.append(reading)
        expected = plain_ego_lags(history, reading, params)
        expected_known = plain_known(known.get(robot, ()), expected, history, params)
        would = tracker.would_find(reading)
        before = tracker.known()
        finding = tracker.update(reading)
        assert would == finding
        assert finding.lags == expected
        assert finding.known.get(robot, ()) == expected_known
        assert tracker.known() is finding.known
        # The mapping asked before is left as it was.
        assert before.get(robot, ()) == known.get(robot, ())
        known[robot] = expected_known
        found += len(expected)
        dropped += len([lag for lag in before.get(robot, ()) if lag not in expected_known])
    assert found > 10
    assert dropped > 0
