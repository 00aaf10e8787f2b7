import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.fuse import NEW_LOOK_M, NEW_LOOK_TURN_RAD, Fusion, look_weight
from earshot.fusion.grid import NO_SECTOR, GridGeometry
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters

PAPER = Parameters(sensor_model="paper", reliable_range_m=3.0, energy_threshold_dbfs=-60.0)
GRID = GridGeometry.spanning(-4.0, -4.0, 4.0, 4.0, 0.05)


def reading(
    x: float,
    y: float,
    facing_rad: float,
    source: tuple[float, float] | None,
    energy_dbfs: float = -20.0,
    robot: str = "r1",
    t_s: float = 0.0,
) -> Measurement:
    """A synthetic reading of a 20 cm pair facing `facing_rad`, hearing `source` exactly."""
    pair = PairGeometry(0.2, facing_rad + math.pi / 2, (x, y), 48000.0, 343.0)
    lags: tuple[float, ...] = ()
    integer_lags = np.arange(-pair.max_integer_lag, pair.max_integer_lag + 1)
    evidence = np.zeros(integer_lags.size, dtype=np.float32)
    if source is not None:
        lags = (pair.lag_samples_of_direction(math.atan2(source[1] - y, source[0] - x)),)
        # The evidence a clear source leaves: a peak 10 noise deviations high.
        evidence = (10.0 * np.maximum(0.0, 1.0 - np.abs(integer_lags - lags[0]))).astype(np.float32)
    return Measurement(
        robot=robot,
        t_s=t_s,
        pair=pair,
        energy_dbfs=energy_dbfs,
        evidence=evidence,
        noise_deviation=1.0,
        peak_lags_samples=lags,
        peak_scores=(0.9,) * len(lags),
    )


def value_at(fusion: Fusion, x: float, y: float) -> float:
    row, col = fusion.layers.geometry.cell_of(x, y)
    return float(fusion.layers.value[row, col])


def fused(readings: list[Measurement], params: Parameters = PAPER) -> Fusion:
    fusion = Fusion(GRID, params)
    fusion.add_all(readings)
    return fusion


def test_paper_model_single_detection() -> None:
    fusion = fused([reading(0.0, 0.0, 0.0, (2.0, 0.5))])
    delta = PAPER.delta
    assert value_at(fusion, 2.0, 0.5) == delta  # the source's sector
    assert value_at(fusion, -2.0, 0.5) == delta  # its mirror behind the pair
    assert value_at(fusion, 1.0, 0.25) == delta  # nearer along the same bearing
    assert value_at(fusion, 2.0, -1.0) == -delta  # in focus, another sector
    assert value_at(fusion, 3.5, 0.8) == 0.0  # beyond D
    assert value_at(fusion, 0.0, 2.0) == 0.0  # along the pair's axis: outside the focus
    assert fusion.counts.fused == 1
    assert fusion.counts.poses == 1


def test_silence_below_threshold_lowers_the_whole_focus_area() -> None:
    fusion = fused([reading(0.0, 0.0, 0.0, None, energy_dbfs=-90.0)])
    layers = fusion.layers
    assert set(np.unique(layers.value)) == {-PAPER.delta, 0.0}
    assert value_at(fusion, 2.0, 0.5) == -PAPER.delta
    assert not layers.triangulated.any()
    assert (layers.sector_id == NO_SECTOR).all()


def test_loud_reading_without_a_peak_changes_nothing() -> None:
    fusion = fused([reading(0.0, 0.0, 0.0, None, energy_dbfs=-20.0)])
    assert not fusion.layers.value.any()
    assert not fusion.layers.touches.any()
    assert fusion.counts.ignored == 1


def test_values_are_clamped_to_pmin_and_pmax() -> None:
    many = [reading(0.0, 0.0, 0.0, (2.0, 0.5), t_s=i) for i in range(20)]
    fusion = fused(many)
    assert value_at(fusion, 2.0, 0.5) == PAPER.value_max
    assert value_at(fusion, 2.0, -1.0) == PAPER.value_min
    assert value_at(fusion, 2.0, 0.5) == pytest.approx(8.0)


def test_two_poses_triangulate_the_source_only() -> None:
    source = (1.0, 1.0)
    fusion = fused([reading(-1.0, 0.0, 0.4, source), reading(2.5, -0.5, 2.3, source)])
    layers = fusion.layers
    row, col = GRID.cell_of(*source)
    assert layers.triangulated[row, col]
    assert layers.touches[row, col] == 2
    # On the first pose's bearing, past the source: a single-reading area.
    beyond = (1.0 + 2.0 * 0.9, 1.0 + 1.0 * 0.9)
    r, c = GRID.cell_of(*beyond)
    assert not layers.triangulated[r, c]


def test_touches_count_poses_not_readings() -> None:
    same_pose = [reading(0.0, 0.0, 0.0, (2.0, 0.5), t_s=i * 0.25) for i in range(8)]
    fusion = fused(same_pose)
    assert fusion.counts.poses == 1
    assert fusion.layers.touches.max() == 1


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.sampled_from(["hit", "other", "silent", "none"]), st.integers(0, 1)),
        min_size=1,
        max_size=14,
    )
)
def test_composing_a_pose_is_exactly_reading_by_reading(script: list[tuple[str, int]]) -> None:
    poses = [(0.0, 0.0, 0.0), (2.5, -1.0, 2.2)]
    source, other = (1.5, 0.5), (1.5, -1.5)
    readings = []
    for i, (kind, pose_index) in enumerate(script):
        x, y, facing = poses[pose_index]
        target = {"hit": source, "other": other, "silent": None, "none": None}[kind]
        energy = -90.0 if kind == "silent" else -20.0
        readings.append(reading(x, y, facing, target, energy_dbfs=energy, t_s=float(i)))
    params = PAPER.model_copy(update={"value_max": 3.0, "value_min": -2.0})
    composed = fused(readings, params)
    one_by_one = Fusion(GRID, params)
    for measurement in readings:
        one_by_one.add(measurement)
        one_by_one.flush()
    np.testing.assert_array_equal(composed.layers.value, one_by_one.layers.value)
    np.testing.assert_array_equal(composed.layers.triangulated, one_by_one.layers.triangulated)
    np.testing.assert_array_equal(composed.layers.sector_id, one_by_one.layers.sector_id)


def test_log_odds_counts_one_pose_as_one_look() -> None:
    params = Parameters(sensor_model="log-odds", reliable_range_m=3.0)
    once = fused([reading(0.0, 0.0, 0.0, (2.0, 0.5))], params)
    eight = fused([reading(0.0, 0.0, 0.0, (2.0, 0.5), t_s=i) for i in range(8)], params)
    np.testing.assert_allclose(once.layers.value, eight.layers.value, atol=1e-6)
    hit = math.log(0.7 / 0.3) * min(1.0, 2.0 / math.hypot(1.0, 0.25))
    assert value_at(once, 1.0, 0.25) == pytest.approx(hit, rel=1e-5)
    far = math.hypot(2.0, 0.5)
    assert value_at(once, 2.0, 0.5) == pytest.approx(
        math.log(0.7 / 0.3) * 2.0 / far, rel=0.05
    )  # the range bin's centre, not the cell's exact range
    assert value_at(once, 2.0, -1.0) == pytest.approx(math.log(0.4 / 0.6), rel=1e-5)


def test_a_pose_weighs_as_much_of_a_new_look_as_it_moved_or_turned() -> None:
    def pair(x: float, axis_rad: float) -> PairGeometry:
        return PairGeometry(0.2, axis_rad, (x, 1.0), 48000.0, 343.0)

    assert look_weight(pair(0.0, 0.3), pair(0.0, 0.3)) == 0.0
    assert look_weight(pair(0.0, 0.3), pair(NEW_LOOK_M / 2, 0.3)) == pytest.approx(0.5)
    assert look_weight(pair(0.0, 0.3), pair(NEW_LOOK_M, 0.3)) == 1.0
    assert look_weight(pair(0.0, 0.3), pair(3.0, 0.3)) == 1.0
    half_turn = pair(0.0, 0.3 - NEW_LOOK_TURN_RAD / 2)
    assert look_weight(pair(0.0, 0.3), half_turn) == pytest.approx(0.5)
    # Across ±π the turn is the short way round; the larger of moving and turning counts.
    across = look_weight(pair(0.0, math.pi - 0.01), pair(0.0, -math.pi + 0.01))
    assert across == pytest.approx(0.02 / NEW_LOOK_TURN_RAD)
    both = look_weight(pair(0.0, 0.0), pair(NEW_LOOK_M / 4, NEW_LOOK_TURN_RAD / 2))
    assert both == pytest.approx(0.5)


@pytest.mark.parametrize("model", ["log-odds", "soft"])
def test_a_drives_windows_a_few_centimetres_apart_are_not_each_a_whole_look(model: str) -> None:
    # Ten silent poses 3 cm apart facing one way: the first is a whole look, the others
    # together 0.9 of one (their path over NEW_LOOK_M, whichever of them share a grid
    # pose), so a place they all cover loses 1.9 misses, not 10.
    params = Parameters(sensor_model=model, reliable_range_m=3.0)
    drive = [reading(0.03 * i, 0.0, 0.0, None, energy_dbfs=-90.0, t_s=i) for i in range(10)]
    miss = math.log(0.4 / 0.6)
    assert value_at(fused(drive, params), 1.5, 0.5) == pytest.approx(1.9 * miss, rel=1e-5)
    # Spread 0.3 m apart, or turning 5° from pose to pose where it stands, each is a look.
    spread = [reading(0.3 * i, 0.0, 0.0, None, energy_dbfs=-90.0, t_s=i) for i in range(10)]
    turning = [
        reading(0.0, 0.0, math.radians(5.0 * i), None, energy_dbfs=-90.0, t_s=i) for i in range(10)
    ]
    floor = math.log(0.12 / 0.88)
    assert value_at(fused(spread, params), 3.0, 0.5) == pytest.approx(floor, rel=1e-5)
    assert value_at(fused(turning, params), 1.0, 0.5) == pytest.approx(floor, rel=1e-5)
    # Another robot's pose there is a look of its own; a pose whose readings another
    # robot's split keeps its weight in each part (each part a pose, as before).
    other = [reading(0.0, 0.0, 0.0, None, -90.0, robot=f"r{i}", t_s=i) for i in range(2)]
    assert value_at(fused(other, params), 1.5, 0.5) == pytest.approx(2 * miss, rel=1e-5)
    split = [reading(0.0, 0.0, 0.0, None, -90.0, robot=f"r{i % 2}", t_s=i) for i in range(4)]
    assert value_at(fused(split, params), 1.5, 0.5) == pytest.approx(4 * miss, rel=1e-5)
    # A drive's poses weigh its length over NEW_LOOK_M after the first, however split.
    another = reading(0.0, 0.0, 0.0, None, -90.0, robot="r2")
    split_drive = [*drive[:2], another, drive[1], *drive[2:]]
    assert value_at(fused(split_drive, params), 1.5, 0.5) == pytest.approx(2.9 * miss, rel=1e-5)
    # The paper's model is the paper's: every pose a whole look.
    paper = fused(drive)
    assert value_at(paper, 1.5, 0.5) == pytest.approx(max(-10 * PAPER.delta, PAPER.value_min))


def test_soft_model_follows_the_evidence_at_each_lag() -> None:
    params = Parameters(sensor_model="soft", reliable_range_m=3.0)
    base = reading(0.0, 0.0, 0.0, None)
    lag_a = base.pair.lag_samples_of_direction(math.atan2(0.5, 2.0))
    lag_b = base.pair.lag_samples_of_direction(math.atan2(-1.0, 2.0))
    evidence = np.zeros_like(base.evidence)
    k = base.pair.max_integer_lag
    lag_trough = base.pair.lag_samples_of_direction(math.atan2(1.5, 2.0))
    evidence[round(lag_a) + k] = 8.0  # 8 noise deviations: a clear source
    evidence[round(lag_b) + k] = 5.0  # a weaker second source, at once
    # A louder source's trough: far below the zero, held at the miss's log-odds.
    evidence[round(lag_trough) + k - 1 : round(lag_trough) + k + 2] = -40.0
    two = Measurement(**{**base.__dict__, "evidence": evidence})
    fusion = fused([two], params)
    assert value_at(fusion, 2.0, 0.5) > 0
    assert value_at(fusion, 2.0, -1.0) > 0
    assert value_at(fusion, 2.0, 1.5) == pytest.approx(math.log(0.4 / 0.6), rel=1e-5)
    # Where the evidence is 0, a cell loses the gain times the zero, no more.
    assert value_at(fusion, 2.0, -2.0) == pytest.approx(
        -params.soft_gain * params.soft_zero, rel=1e-5
    )


def test_measurements_off_the_grid_are_counted() -> None:
    fusion = fused([reading(50.0, 50.0, 0.0, (52.0, 50.5))])
    assert fusion.counts.off_grid == 1
    assert not fusion.layers.value.any()
