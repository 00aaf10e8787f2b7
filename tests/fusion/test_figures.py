import math
import struct
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
import scipy.ndimage

from earshot.dsp.sectors import SectorMap
from earshot.figures import (
    FIGURE_DPI,
    FIGURE_SIZE_IN,
    FigureMap,
    SensorPose,
    figure4,
    figure5,
    figure6,
    figures_command,
    reading,
    write_figures,
)
from earshot.fusion.footprint import AXIS_STEP_RAD

EIGHT_NEIGHBOURS = np.ones((3, 3), dtype=bool)
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def cell_value(figure_map: FigureMap, x_m: float, y_m: float) -> tuple[float, int]:
    layers = figure_map.layers
    row, col = layers.geometry.cell_of(x_m, y_m)
    return float(layers.value[row, col]), int(layers.touches[row, col])


def expected_figure4_zone(
    figure_map: FigureMap,
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """(zone, focus area within D, cells on a boundary) from the geometry alone.

    Offsets are whole cells from the sensor's cell, so distances are exact. Boundary cells,
    where rounding may go either way, lie on the circle of radius D itself or within one
    axis step (the footprint snaps directions to it) of a sector boundary.
    """
    params = figure_map.params
    (measurement,) = figure_map.readings
    pair = measurement.pair
    grid = figure_map.layers.geometry
    row0, col0 = grid.cell_of(*pair.center_m)
    rows, cols = np.mgrid[0 : grid.height, 0 : grid.width]
    dy, dx = (rows - row0).astype(np.float64), (cols - col0).astype(np.float64)
    distance_m = np.hypot(dx, dy) * grid.cell_m
    lag = pair.max_lag_samples * np.cos(np.arctan2(dy, dx) - pair.axis_rad)
    focus_lag = pair.max_lag_samples * math.sin(params.focus_half_angle_rad)
    focus = (distance_m > 0) & (distance_m <= params.reliable_range_m) & (np.abs(lag) <= focus_lag)
    sectors = SectorMap(pair, params.sector_width_rad)
    source_sector = sectors.sector_of_lag(measurement.peak_lags_samples[0]).index
    zone = focus & (sectors.sector_of_lags(lag) == source_sector)
    lag_tolerance = pair.max_lag_samples * AXIS_STEP_RAD
    edges = np.array([sector.first_lag - 0.5 for sector in sectors.sectors[1:]])
    near_edge = np.abs(lag[..., np.newaxis] - edges).min(axis=-1) < lag_tolerance
    boundary = near_edge | (np.abs(distance_m - params.reliable_range_m) < 1e-9)
    return zone, focus, boundary


def test_a_reading_peaks_at_the_lag_of_its_source() -> None:
    ahead = reading(SensorPose(1.0, 2.0, math.radians(30.0)), (1.0 + math.sqrt(3), 3.0))
    assert ahead.peak_lags_samples[0] == pytest.approx(0.0, abs=1e-9)
    assert ahead.pair.broadside_rad == pytest.approx(math.radians(30.0))
    aside = reading(SensorPose(0.0, 0.0, 0.0), (0.0, 5.0))
    assert aside.peak_lags_samples[0] == pytest.approx(aside.pair.max_lag_samples)
    assert ahead.detected
    assert ahead.evidence.shape == (ahead.pair.lag_count,)


def test_figure4_zone_gains_delta_the_rest_of_the_focus_area_loses_it() -> None:
    figure_map = figure4()
    delta = figure_map.params.delta
    value = figure_map.layers.value
    zone, focus, boundary = expected_figure4_zone(figure_map)
    decided = ~boundary
    assert boundary.mean() < 0.02
    assert np.all(value[zone & decided] == delta)
    assert np.all(value[focus & ~zone & decided] == -delta)
    assert np.all(value[~focus & decided] == 0.0)
    assert np.all(figure_map.layers.touches[decided] == focus[decided])
    assert cell_value(figure_map, 2.0, 1.0) == (delta, 1)
    assert cell_value(figure_map, -1.0, -2.0) == (delta, 1)


def test_figure4_zone_is_two_mirrored_halves() -> None:
    figure_map = figure4()
    labels, count = scipy.ndimage.label(figure_map.layers.value > 0, structure=EIGHT_NEIGHBOURS)
    assert count == 2
    grid = figure_map.layers.geometry
    source_label = labels[grid.cell_of(2.0, 1.0)]
    mirror_label = labels[grid.cell_of(-1.0, -2.0)]
    assert {int(source_label), int(mirror_label)} == {1, 2}


def test_figure5_source_is_seen_three_times_and_single_readings_stay_positive() -> None:
    figure_map = figure5()
    layers = figure_map.layers
    value, touches = cell_value(figure_map, *figure_map.source_m)
    assert value > 0
    assert touches == 3
    grid = layers.geometry
    x, y = np.meshgrid(grid.centers_x_m(), grid.centers_y_m())
    far = np.hypot(x - figure_map.source_m[0], y - figure_map.source_m[1]) > 0.5
    single = (layers.value > 0) & (layers.touches == 1) & far
    assert np.any(single)
    assert layers.triangulated[grid.cell_of(*figure_map.source_m)]
    assert not np.any(layers.triangulated[single])
    assert figure_map.shown.all()


def test_figure6_touch_filter_leaves_one_region_at_the_source() -> None:
    figure_map = figure6()
    layers = figure_map.layers
    assert figure_map.params.touch_min == 3
    np.testing.assert_array_equal(figure_map.shown, layers.touches >= 3)
    positive = (layers.value > 0) & figure_map.shown
    labels, count = scipy.ndimage.label(positive, structure=EIGHT_NEIGHBOURS)
    assert count == 1
    grid = layers.geometry
    assert labels[grid.cell_of(*figure_map.source_m)] == 1
    rows, cols = np.nonzero(labels == 1)
    centroid_x = float(grid.centers_x_m()[cols].mean())
    centroid_y = float(grid.centers_y_m()[rows].mean())
    diagonal_m = grid.cell_m * math.sqrt(2)
    assert math.hypot(centroid_x - 1.0, centroid_y - 1.0) <= 3 * diagonal_m


def test_write_figures_writes_three_pngs(tmp_path: Path) -> None:
    paths = write_figures(tmp_path / "figures")
    assert [path.name for path in paths] == ["figure4.png", "figure5.png", "figure6.png"]
    width_px, height_px = (round(inches * FIGURE_DPI) for inches in FIGURE_SIZE_IN)
    for path in paths:
        data = path.read_bytes()
        assert data[:8] == PNG_SIGNATURE
        assert data[12:16] == b"IHDR"
        assert struct.unpack(">II", data[16:24]) == (width_px, height_px)


def test_figures_command_refuses_a_file(tmp_path: Path) -> None:
    not_a_directory = tmp_path / "figures"
    not_a_directory.write_text("")
    with pytest.raises(NotADirectoryError, match="figures"):
        figures_command(not_a_directory)
