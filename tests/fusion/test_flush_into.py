"""`Fusion.flush_into` against what it replaces: a deep copy of the fusion, flushed (and
`Fusion.add_all` against `Fusion.add` one by one).

A mission of three robots round one source, two of them with a fan (ego-noise) of their
own, one stopping once off the grid, their batches interleaved at random so that poses
are cut by other robots' readings and are pending at every length: after every reading,
the pending pose applied to a copy of the layers must leave them, bit for bit, as a
flushed deep copy leaves its own, with the same looks for explaining away; and the
fusion must end as one that was never asked.
"""

import copy
import math

import numpy as np
import pytest

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import EMPTY_RECT, GridGeometry, Layers
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters

GRID = GridGeometry.spanning(-1.0, -1.0, 7.0, 6.0, 0.05)
SOURCE = (3.0, 2.5)
FANS = {"r1": -9.6, "r2": 7.2, "r3": None}
"""Each robot's fan lag (the same from every pose); r3 has none."""
LAYER_ARRAYS = ("value", "touches", "sector_id", "triangulated", "hits")


def stops(robot: int) -> list[tuple[float, float, float]]:
    """Six stops round the source, each facing up to 40° off it, and one off the grid."""
    places = [(0.8, 0.6), (3.2, 0.3), (5.4, 0.9), (5.6, 3.8), (3.4, 4.9), (0.9, 4.2)]
    offs = [0.3, -0.5, 0.6, -0.2, 0.7, -0.6]
    turned = places[2 * robot :] + places[: 2 * robot]
    poses = [
        (x, y, math.atan2(SOURCE[1] - y, SOURCE[0] - x) + off)
        for (x, y), off in zip(turned, offs, strict=True)
    ]
    return [*poses[:3], (30.0, 30.0, 0.0), *poses[3:]]


def bump(lags: np.ndarray, lag: float, height: float, half_width: float) -> np.ndarray:
    """A peak `height` high whose lobe is `half_width` lags wide either side."""
    lobe = np.abs(lags - lag) < half_width
    return height * np.cos((lags - lag) * math.pi / (2 * half_width)) * lobe


def readings(robot: int, rng: np.random.Generator) -> list[Measurement]:
    """Eight windows from each stop: the robot's fan (loud, wide) and the world source."""
    name = f"r{robot + 1}"
    fan = FANS[name]
    out = []
    for stop, (x, y, yaw) in enumerate(stops(robot)):
        pair = PairGeometry(0.2, yaw + math.pi / 2, (x, y), 48000.0, 343.0)
        lags = np.arange(-pair.max_integer_lag, pair.max_integer_lag + 1, dtype=np.float64)
        cx, cy = pair.center_m
        source_lag = pair.lag_samples_of_direction(math.atan2(SOURCE[1] - cy, SOURCE[0] - cx))
        for window in range(8):
            evidence = rng.normal(0.0, 1.0, lags.size) + bump(lags, source_lag, 10.0, 2.5)
            peaks: tuple[float, ...] = (source_lag,)
            if fan is not None:
                evidence += bump(lags, fan, 30.0, 6.0) - bump(lags, fan + 9.0, 6.0, 3.0)
                peaks = (fan, source_lag)
            quiet = window == 5
            out.append(
                Measurement(
                    robot=name,
                    t_s=20.0 * stop + 0.25 * window,
                    pair=pair,
                    energy_dbfs=-70.0 if quiet else -30.0,
                    evidence=evidence.astype(np.float32),
                    noise_deviation=1.0,
                    peak_lags_samples=() if quiet else peaks,
                    peak_scores=() if quiet else (0.6,) * len(peaks),
                )
            )
    return out


def mission(seed: int = 5) -> list[Measurement]:
    """The three robots' readings in batches of 1 to 5, robots taking turns at random."""
    rng = np.random.default_rng(seed)
    queues = [readings(robot, rng) for robot in range(3)]
    log: list[Measurement] = []
    while any(queues):
        queue = queues[rng.choice([i for i, q in enumerate(queues) if q])]
        batch = int(rng.integers(1, 6))
        log.extend(queue[:batch])
        del queue[:batch]
    return log


def layers_copy(layers: Layers) -> Layers:
    copied = Layers(layers.geometry)
    for name in LAYER_ARRAYS:
        getattr(copied, name)[...] = getattr(layers, name)
    return copied


def assert_same_layers(a: Layers, b: Layers) -> None:
    for name in LAYER_ARRAYS:
        left, right = getattr(a, name), getattr(b, name)
        assert left.dtype == right.dtype
        assert left.tobytes() == right.tobytes(), name


def assert_same_looks(a: list[Measurement], b: list[Measurement]) -> None:
    assert len(a) == len(b)
    for left, right in zip(a, b, strict=True):
        assert (left.robot, left.t_s, left.pair) == (right.robot, right.t_s, right.pair)
        assert left.peak_lags_samples == right.peak_lags_samples
        assert left.peak_scores == right.peak_scores
        assert left.evidence.tobytes() == right.evidence.tobytes()


@pytest.mark.parametrize("sensor_model", ["log-odds", "soft", "paper"])
def test_flush_into_is_a_flushed_deep_copy_bit_for_bit(sensor_model: str) -> None:
    params = Parameters(sensor_model=sensor_model)  # type: ignore[arg-type]
    fusion = Fusion(GRID, params)
    asked_not = Fusion(GRID, params)
    finds_ego_noise = 0
    for measurement in mission():
        fusion.add(measurement)
        asked_not.add(measurement)
        flushed = copy.deepcopy(fusion)
        expected_rect = flushed.flush()
        view = layers_copy(fusion.layers)
        rect, looks = fusion.flush_into(view)
        assert rect == expected_rect
        assert_same_layers(view, flushed.layers)
        assert_same_looks(looks.source_looks(), flushed.source_looks())
        finds_ego_noise += flushed.ego_noise.known() != fusion.ego_noise.known()
    if params.sensor_model != "paper":
        # The mission holds pending poses that find a fan before the fusion knows it.
        assert finds_ego_noise
        assert fusion.ego_noise.known_lags("r1") == pytest.approx((FANS["r1"],), abs=1.0)
        assert fusion.ego_noise.known_lags("r2") == pytest.approx((FANS["r2"],), abs=1.0)
    # Asking changed nothing: the fusion goes on as one that was never asked.
    assert fusion.flush() == asked_not.flush()
    assert_same_layers(fusion.layers, asked_not.layers)
    assert_same_looks(fusion.looks, asked_not.looks)
    assert fusion.counts == asked_not.counts
    assert fusion.counts.off_grid > 0
    assert fusion.ego_noise.known() == asked_not.ego_noise.known()


def test_flush_into_with_no_pose_in_progress_changes_nothing() -> None:
    fusion = Fusion(GRID, Parameters())
    fusion.add_all(mission()[:40])
    view = layers_copy(fusion.layers)
    rect, looks = fusion.flush_into(view)
    assert rect.empty
    assert_same_layers(view, fusion.layers)
    assert_same_looks(looks.source_looks(), fusion.source_looks())


@pytest.mark.parametrize("sensor_model", ["log-odds", "soft", "paper"])
def test_add_all_is_add_one_by_one(sensor_model: str) -> None:
    params = Parameters(sensor_model=sensor_model)  # type: ignore[arg-type]
    measurements = mission()
    at_once, one_by_one = Fusion(GRID, params), Fusion(GRID, params)
    changed = at_once.add_all(measurements)
    expected = EMPTY_RECT
    for measurement in measurements:
        expected = expected.union(one_by_one.add(measurement))
    expected = expected.union(one_by_one.flush())
    assert changed == expected
    assert not changed.empty
    assert_same_layers(at_once.layers, one_by_one.layers)
    assert_same_looks(at_once.looks, one_by_one.looks)
    assert at_once.counts == one_by_one.counts
    assert at_once.ego_noise.known() == one_by_one.ego_noise.known()
