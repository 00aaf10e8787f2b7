"""The optimised fusion path against a straightforward reference, on random measurements.

The reference applies each pose's composed change to the whole square window around the
pair, cell by cell through whole-window table look-ups (the plain formulas of
`fusion.fuse` and `fusion.footprint` before they were optimised); the layers must come
out equal, bit for bit.
"""

import math
import threading

import numpy as np
import pytest

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import evidence_peaks
from earshot.fusion import footprint as fp
from earshot.fusion.fuse import Fusion, _PoseGroup
from earshot.fusion.grid import EMPTY_RECT, NO_SECTOR, GridGeometry, Rect
from earshot.fusion.measurement import Measurement, pose_reading
from earshot.fusion.sensor_models import SENSOR_MODELS
from earshot.params import Parameters

GRID = GridGeometry(0.0, 0.0, 0.05, 160, 140)


def _reference_entry(group: _PoseGroup, pair: PairGeometry, range_m: float) -> np.ndarray:
    """Table entry of every cell of the pair's square, straight from the formulas."""
    cell_m = GRID.cell_m
    reach = math.ceil(range_m / cell_m)
    steps = np.arange(-reach, reach + 1) * cell_m
    dx, dy = np.meshgrid(steps, steps)
    distance, direction = np.hypot(dx, dy), np.arctan2(dy, dx)
    direction_step = (np.rint(direction / fp.AXIS_STEP_RAD).astype(np.int32)) % fp.AXIS_STEPS
    range_bin = np.minimum((distance / range_m * fp.RANGE_BINS).astype(np.int32), fp.RANGE_BINS - 1)
    range_bin[(distance <= 0) | (distance > range_m)] = fp.RANGE_BINS
    k = group.table.geometry.max_lag_samples
    turn = np.arange(2 * fp.AXIS_STEPS) * fp.AXIS_STEP_RAD
    max_integer_lag = round(k)
    fine = np.floor((k * np.cos(turn) + max_integer_lag + 0.5) * fp.FINE_BINS_PER_LAG)
    fine_bin = np.clip(
        fine.astype(np.int32), 0, (2 * max_integer_lag + 1) * fp.FINE_BINS_PER_LAG - 1
    )
    turned = direction_step + (fp.AXIS_STEPS - fp.axis_step(pair.axis_rad))
    entry: np.ndarray = fine_bin[turned] * np.int32(fp.RANGE_BINS + 1) + range_bin
    return entry


class ReferenceFusion(Fusion):
    """Fusion whose poses are applied by the plain whole-window formulas."""

    def flush(self) -> Rect:
        if self._group is not None and self._group.pending:
            super_group = self._group
            pending, super_group.pending = super_group.pending, []
            reading = pose_reading(pending, self.params)
            ego_lags = self.ego_noise.update(reading).lags
            if ego_lags:
                reading = pose_reading(pending, self.params, ego_lags)
            self._compose(reading)
        group, self._group = self._group, None
        if group is None or group.readings == 0:
            return EMPTY_RECT
        pair = group.key_pair  # type: ignore[attr-defined]
        range_m = self.params.reliable_range_m
        entry = _reference_entry(group, pair, range_m)
        reach = entry.shape[0] // 2
        row, col = GRID.cell_of(*pair.center_m)
        steps = np.arange(-reach, reach + 1) * GRID.cell_m
        dx, dy = np.meshgrid(steps, steps)
        semicircle = np.mod(np.arctan2(dy, dx), math.pi)
        sectors = group.table.world_sectors
        world = np.minimum((semicircle / math.pi * sectors).astype(np.int16), sectors - 1)
        layers = self.layers
        changed = EMPTY_RECT
        for i in range(entry.shape[0]):
            r = row - reach + i
            if not 0 <= r < GRID.height:
                continue
            for j in range(entry.shape[1]):
                c = col - reach + j
                if not 0 <= c < GRID.width:
                    continue
                e = entry[i, j]
                value = np.float32(layers.value[r, c] + group.total[e])
                if group.readings == 1:
                    value = np.float32(min(max(value, self._low), self._high))
                else:
                    value = np.float32(max(value, group.low[e]))
                    value = np.float32(min(value, group.high[e]))
                layers.value[r, c] = value
                layers.touches[r, c] += np.uint16(group.table.covered[e])
                if group.flags[e] & fp.HIT:
                    stored = int(layers.sector_id[r, c])
                    if stored != NO_SECTOR:
                        gap = abs(stored - int(world[i, j]))
                        if min(gap, sectors - gap) >= self._gap:
                            layers.triangulated[r, c] = True
                    layers.sector_id[r, c] = world[i, j]
                    layers.hits[r, c] += 1
                changed = changed.union(Rect(r, r + 1, c, c + 1))
        self.counts.poses += 1
        return changed

    def _open_group(self, key, measurement, table):  # type: ignore[no-untyped-def]
        group = super()._open_group(key, measurement, table)
        group.key_pair = measurement.pair  # type: ignore[attr-defined]
        return group


def _measurements(seed: int, count: int) -> list[Measurement]:
    """Robots stopping (1–8 readings a pose), near the edges too, some poses hearing a source."""
    rng = np.random.default_rng(seed)
    out: list[Measurement] = []
    t = 0.0
    while len(out) < count:
        x, y = rng.uniform(-0.5, 8.5), rng.uniform(-0.5, 7.5)
        axis = float(rng.uniform(-math.pi, math.pi))
        pair = PairGeometry(0.2, axis, (float(x), float(y)), 48000.0, 343.0)
        source_lag = pair.lag_samples_of_direction(float(rng.uniform(-math.pi, math.pi)))
        robot = str(rng.choice(["r1", "r2"]))
        for _ in range(int(rng.integers(1, 9))):
            evidence = rng.normal(0.0, 0.05, 57).astype(np.float32)
            kind = rng.random()
            energy, peaks = -30.0, ()
            if kind < 0.55:
                lags = np.arange(-28, 29)
                evidence += (0.6 * np.exp(-(((lags - source_lag) / 1.5) ** 2))).astype(np.float32)
                peaks = evidence_peaks(evidence, 0.05, pair.max_lag_samples, 4.0, 3, 0.5)
            elif kind < 0.85:
                energy = -75.0
            t += 0.25
            out.append(
                Measurement(
                    robot=robot,
                    t_s=t,
                    pair=pair,
                    energy_dbfs=energy,
                    evidence=evidence,
                    noise_deviation=0.05,
                    peak_lags_samples=tuple(lag for lag, _ in peaks),
                    peak_scores=tuple(score for _, score in peaks),
                )
            )
    return out


@pytest.mark.parametrize("model", ["paper", "log-odds", "soft"])
@pytest.mark.parametrize("seed", [1, 2])
def test_optimised_fusion_equals_the_reference(model: str, seed: int) -> None:
    params = Parameters(
        sensor_model=model,  # type: ignore[arg-type]
        reliable_range_m=1.5,
        value_max=3.0,
        value_min=-2.0,
        triangulation_sector_gap=1 + seed % 2,
    )
    measurements = _measurements(seed, 160)
    fast, reference = Fusion(GRID, params), ReferenceFusion(GRID, params)
    fast.add_all(measurements)
    reference.add_all(measurements)
    assert reference.counts.poses > 20
    for name in ("value", "touches", "sector_id", "triangulated", "hits"):
        np.testing.assert_array_equal(
            getattr(fast.layers, name), getattr(reference.layers, name), err_msg=name
        )
    assert fast.counts == reference.counts
    assert int(fast.layers.hits.max()) >= 2
    assert fast.layers.triangulated.any()


@pytest.mark.parametrize("model", ["paper", "log-odds", "soft"])
def test_models_change_only_the_entries_they_cover(model: str) -> None:
    """What lets the kernel skip the cells beyond the range and outside the focus area."""
    params = Parameters(sensor_model=model, reliable_range_m=1.5)  # type: ignore[arg-type]
    sensor_model = SENSOR_MODELS[params.sensor_model]
    changes = 0
    for measurement in _measurements(3, 120):
        table = fp.lag_table(
            measurement.pair,
            params.sector_width_rad,
            params.focus_half_angle_rad,
            params.reliable_range_m,
        )
        change = sensor_model.change(measurement, table, params)
        if change is None:
            continue
        changes += 1
        assert not change.delta[~table.covered].any()
        assert not change.flags[~table.covered].any()
    assert changes > 50


@pytest.mark.parametrize("model", ["paper", "log-odds", "soft"])
def test_poses_applied_by_a_thread_of_their_own_leave_the_map_as_applied_in_turn(
    model: str,
) -> None:
    params = Parameters(sensor_model=model, reliable_range_m=1.5)  # type: ignore[arg-type]
    measurements = _measurements(3, 400)
    pipelined, in_turn = Fusion(GRID, params), Fusion(GRID, params)
    with pipelined.pipelined():
        for measurement in measurements[:200]:
            pipelined.add(measurement)
        assert "pose-applier" in {thread.name for thread in threading.enumerate()}
    pipelined.add_all(measurements[200:])  # pipelined too
    for measurement in measurements:
        in_turn.add(measurement)
    in_turn.flush()
    assert "pose-applier" not in {thread.name for thread in threading.enumerate()}
    assert in_turn.counts.poses > 50
    for name in ("value", "touches", "sector_id", "triangulated", "hits"):
        np.testing.assert_array_equal(
            getattr(pipelined.layers, name), getattr(in_turn.layers, name), err_msg=name
        )
    assert pipelined.counts == in_turn.counts
    assert [look.peak_lags_samples for look in pipelined.looks] == [
        look.peak_lags_samples for look in in_turn.looks
    ]


def test_a_pose_that_fails_to_apply_in_the_thread_fails_the_fusion() -> None:
    params = Parameters(sensor_model="log-odds", reliable_range_m=1.5)
    fusion = Fusion(GRID, params)
    fusion.layers.touches.flags.writeable = False
    with pytest.raises(Exception, match=r"(?i)read-?only"):
        fusion.add_all(_measurements(1, 40))
    assert "pose-applier" not in {thread.name for thread in threading.enumerate()}
    assert not fusion.layers.value.any()


def test_a_failure_while_composing_leaves_the_poses_before_it_applied() -> None:
    params = Parameters(sensor_model="log-odds", reliable_range_m=1.5)
    measurements = _measurements(2, 120)
    pipelined, in_turn = Fusion(GRID, params), Fusion(GRID, params)

    def add_then_fail() -> None:
        with pipelined.pipelined():
            for measurement in measurements:
                pipelined.add(measurement)
            raise ZeroDivisionError  # what a bad reading could raise midway

    with pytest.raises(ZeroDivisionError):
        add_then_fail()
    for measurement in measurements:
        in_turn.add(measurement)
    assert "pose-applier" not in {thread.name for thread in threading.enumerate()}
    assert pipelined.counts.poses == in_turn.counts.poses > 10
    np.testing.assert_array_equal(pipelined.layers.value, in_turn.layers.value)
