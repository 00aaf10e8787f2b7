"""A victim lying lower than the robots' pairs: the map looks for sources at their height.

A level pair hears a source Δh below it, r away, at r / √(r² + Δh²) of the lag a level
source there makes: near the robot, a lying victim's bearing is off by more than its
zone, and the cell the victim lies in loses where it should gain.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from earshot.audio.bundle import open_bundle
from earshot.dsp.geometry import PairGeometry, elevation_factor
from earshot.fusion.footprint import RANGE_BINS, lag_table
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry
from earshot.fusion.measurement import Measurement
from earshot.fusion.sensor_models import (
    centred_zone,
    range_bin_elevation,
    zone_half_width_samples,
    zone_residuals,
)
from earshot.params import Parameters
from earshot.replay import replay
from earshot.sim.mission import simulate_to_bundle
from earshot.sim.scenario import Scenario

RATE_HZ = 48000.0
C_M_S = 343.0
PAIR = PairGeometry(0.2, 0.0, (0.0, 0.0), RATE_HZ, C_M_S)
MICROPHONE_HEIGHT_M = 0.55
SOURCE_HEIGHT_M = 0.1
LYING = Parameters(
    sensor_model="log-odds",
    microphone_height_m=MICROPHONE_HEIGHT_M,
    source_height_m=SOURCE_HEIGHT_M,
)
LEVEL = Parameters(sensor_model="log-odds")
VICTIM_M = (0.8 * math.cos(0.75), 0.8 * math.sin(0.75))
"""0.8 m from the pair, 43° off its axis: where the height tells most."""


def exact_lag_samples(source_m: tuple[float, float], height_offset_m: float) -> float:
    """Arrival at microphone 1 less arrival at microphone 0, in space (see `PairGeometry`)."""
    mic_0 = np.array([0.1, 0.0, 0.0])  # the axis points from microphone 1 to microphone 0
    mic_1 = np.array([-0.1, 0.0, 0.0])
    source = np.array([*source_m, height_offset_m])
    path_difference_m = np.linalg.norm(source - mic_1) - np.linalg.norm(source - mic_0)
    return float(path_difference_m / C_M_S * RATE_HZ)


def heard(lag_samples: float) -> Measurement:
    """One pose reading that heard a source at this lag, 30 noise deviations high."""
    integer_lags = np.arange(-PAIR.max_integer_lag, PAIR.max_integer_lag + 1)
    evidence = 30.0 * np.maximum(0.0, 1.0 - np.abs(integer_lags - lag_samples))
    return Measurement(
        "r1", 0.0, PAIR, -20.0, evidence.astype(np.float32), 1.0, (lag_samples,), (30.0,)
    )


def test_the_elevation_factor_is_the_level_share_of_the_way() -> None:
    assert float(elevation_factor(1.0, -0.3)) == pytest.approx(1.0 / math.sqrt(1.09), abs=1e-15)
    assert float(elevation_factor(4.0, 0.3)) == pytest.approx(4.0 / math.sqrt(16.09), abs=1e-15)
    assert float(elevation_factor(0.0, 0.3)) == 0.0
    ranges = np.array([0.0, 0.5, 7.0])
    np.testing.assert_array_equal(elevation_factor(ranges, 0.0), np.ones(3))


def test_a_place_below_the_pair_makes_the_lag_the_microphones_hear() -> None:
    offset_m = SOURCE_HEIGHT_M - MICROPHONE_HEIGHT_M
    exact = exact_lag_samples(VICTIM_M, offset_m)
    placed = PAIR.lag_samples_of_place(*VICTIM_M, offset_m)
    level = PAIR.lag_samples_of_place(*VICTIM_M)
    assert placed == pytest.approx(exact, abs=0.1)  # the far field, 0.8 m from a 20 cm pair
    assert level - exact > 2.0  # the level model is off by two lags and more
    assert level == pytest.approx(PAIR.lag_samples_of_direction(math.atan2(*VICTIM_M[::-1])))


@pytest.mark.parametrize("model", ["log-odds", "soft"])
def test_the_lying_victims_cell_gains_where_the_level_model_has_it_lose(model: str) -> None:
    grid = GridGeometry.spanning(-2.0, -2.0, 2.0, 2.0, 0.05)
    row, col = grid.cell_of(*VICTIM_M)
    reading = heard(exact_lag_samples(VICTIM_M, SOURCE_HEIGHT_M - MICROPHONE_HEIGHT_M))
    maps = {}
    for name, params in (("lying", LYING), ("level", LEVEL)):
        fusion = Fusion(grid, params.model_copy(update={"sensor_model": model}))
        fusion.add(reading)
        fusion.flush()
        maps[name] = fusion.layers
    assert maps["lying"].hits[row, col] == 1
    assert maps["lying"].value[row, col] > 0
    assert maps["level"].hits[row, col] == 0
    assert maps["level"].value[row, col] < 0
    # Far off, where the factor is 1 to a hair, both models mark the same cells.
    far = (3.0 * math.cos(0.75), 3.0 * math.sin(0.75))
    far_reading = heard(exact_lag_samples(far, SOURCE_HEIGHT_M - MICROPHONE_HEIGHT_M))
    assert zone_residuals(far_reading, *far, LYING).keys() == {0}
    assert zone_residuals(far_reading, *far, LEVEL).keys() == {0}


def test_bearings_and_corroboration_hold_the_lying_victim_with_its_height() -> None:
    reading = heard(exact_lag_samples(VICTIM_M, SOURCE_HEIGHT_M - MICROPHONE_HEIGHT_M))
    assert zone_residuals(reading, *VICTIM_M, LYING)[0] < 0.1
    assert zone_residuals(reading, *VICTIM_M, LEVEL) == {}
    grid = GridGeometry.spanning(-2.0, -2.0, 2.0, 2.0, 0.05)
    for params, heard_by in ((LYING, 1), (LEVEL, 0)):
        fusion = Fusion(grid, params)
        fusion.add(reading)
        fusion.flush()
        corroboration = fusion.corroboration(*VICTIM_M)
        assert (corroboration.heard, corroboration.covering) == (heard_by, 1)


def test_the_zone_off_the_height_bends_towards_the_broadside_near_the_pair() -> None:
    grid = GridGeometry.spanning(-5.5, -5.5, 5.5, 5.5, 0.05)
    reading = heard(20.0)
    fusion = Fusion(grid, LYING)
    fusion.add(reading)
    fusion.flush()
    hit = fusion.layers.hits > 0
    # Along one bearing's ray the hits run from where a source makes lag 20 at each range.
    for range_m in (0.6, 0.8, 2.5, 4.0):
        factor = float(elevation_factor(range_m, SOURCE_HEIGHT_M - MICROPHONE_HEIGHT_M))
        level_lag = min(20.0 / factor, PAIR.max_lag_samples)
        direction = math.acos(level_lag / PAIR.max_lag_samples)
        row, col = grid.cell_of(range_m * math.cos(direction), range_m * math.sin(direction))
        assert hit[row, col], range_m
        # The level model's bearing at that range lies outside the bent zone near the pair.
        level_direction = math.acos(20.0 / PAIR.max_lag_samples)
        row, col = grid.cell_of(
            range_m * math.cos(level_direction), range_m * math.sin(level_direction)
        )
        assert hit[row, col] == (range_m > 2.0), range_m


def test_a_simulated_lying_victim_is_placed_with_the_pairs_height_known(tmp_path: Path) -> None:
    # A voice from the floor (0.1 m) heard by a robot whose pair is 0.55 m up, from four
    # stops 0.9 to 1.1 m away: the level model places it 0.16 m off; knowing the
    # heights, 2 mm.
    scenario = Scenario.model_validate(
        {
            "name": "lying-victim",
            "seed": 7,
            "room": {"size_m": [6.0, 5.0]},
            "noise": {"floor_dbfs": -75.0},
            "sources": [
                {
                    "id": "v1",
                    "kind": "voice",
                    "x_m": 3.0,
                    "y_m": 2.5,
                    "height_m": SOURCE_HEIGHT_M,
                    "level_dbfs": -36.0,
                }
            ],
            "robots": [
                {
                    "id": "r1",
                    "mic_spacing_m": 0.2,
                    "mic_height_m": MICROPHONE_HEIGHT_M,
                    "route": [
                        {"stop": {"x_m": 2.1, "y_m": 1.9, "yaw_rad": 1.2}},
                        {"stop": {"x_m": 3.9, "y_m": 1.8, "yaw_rad": 2.5}},
                        {"stop": {"x_m": 3.8, "y_m": 3.3, "yaw_rad": -0.6}},
                        {"stop": {"x_m": 2.2, "y_m": 3.2, "yaw_rad": 0.4}},
                    ],
                }
            ],
        }
    )
    simulate_to_bundle(scenario, tmp_path / "bundle")
    bundle = open_bundle(tmp_path / "bundle")
    errors_m = {}
    for name, params in (("lying", LYING), ("level", LEVEL)):
        (candidate,) = replay(bundle, params).candidates
        errors_m[name] = math.dist((candidate.region.x_m, candidate.region.y_m), (3.0, 2.5))
    assert errors_m["lying"] < 0.03
    assert errors_m["level"] > 0.1


@pytest.mark.parametrize("height_offset_m", [-0.45, -0.1, 0.0, 0.3])
def test_the_bent_zones_runs_are_the_entries_within_the_zone_entry_by_entry(
    height_offset_m: float,
) -> None:
    params = LEVEL.model_copy(update={"source_height_m": 0.4 + height_offset_m})
    table = lag_table(
        PAIR, params.sector_width_rad, params.focus_half_angle_rad, params.reliable_range_m
    )
    factors = range_bin_elevation(params.reliable_range_m, height_offset_m)
    per_fine = RANGE_BINS + 1
    rng = np.random.default_rng(4)
    for lag in rng.uniform(-PAIR.max_lag_samples, PAIR.max_lag_samples, 40):
        reading = heard(float(lag))
        runs = centred_zone(reading, table, params)
        in_runs = np.zeros(table.covered.size, dtype=bool)
        for start, stop in runs:
            in_runs[start:stop] = True
        half_width = zone_half_width_samples(PAIR, float(lag), params)
        expected = np.zeros(table.covered.size, dtype=bool)
        if abs(PAIR.angle_from_broadside_rad(float(lag))) <= params.focus_half_angle_rad:
            for entry in range(table.covered.size):
                fine, range_bin = divmod(entry, per_fine)
                if range_bin < RANGE_BINS:
                    made = table.fine_lag_samples[fine] * factors[range_bin]
                    expected[entry] = abs(made - lag) <= half_width
        np.testing.assert_array_equal(in_runs & table.covered, expected & table.covered)
