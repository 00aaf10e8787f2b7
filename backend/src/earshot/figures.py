"""The paper's Figures 4, 5 and 6, computed by the project's own fusion.

Kenn & Pfeil simulate their sensor model without audio: a pair, a pose, a source, and
the zone the source falls in. Here a synthetic reading is a `Measurement` whose one peak
lies at the exact lag of the source, fused by `fuse` with the paper's model (±Δ,
clamped, touch count):

- Figure 4: one reading, sensor at the origin facing 45°, source at (2, 1): the zone
  (both mirrored sectors) gains Δ out to D, the rest of the focus area loses Δ;
- Figure 5: three readings of a source at (1, 1) from three poses around it: the source
  is positive, and so are the parts of each zone only that one reading covers;
- Figure 6: the same map with the touch-count filter (cells covered from fewer than
  three poses are left out): one positive region remains, at the source.

The sensor is the paper's Figure 3 pair (10 cm, 48 kHz, k ≈ 14) with sectors merged to
π/16. The paper's "16 distinguishable sectors" cannot be had exactly: `SectorMap` is
symmetric about the broadside, with one sector centred on it, so it always has an odd
count. Merging to π/16 numbers the world sector IDs 0 … 15 over the semicircle (the
paper's ASMAX + 1 = 16) and gives the pair 15 sectors, 9° to 15° wide (the two
outermost on each side, lags ±13 and ±14, stay single lags). The focus area ends on a
sector boundary (lag ±12.5, 63° from the broadside), so it is whole sectors: the middle
11.

Every grid is shifted by half a cell so that multiples of the cell size (the sensors,
the sources) are cell centres: fusion snaps a pair to its cell's centre, so the sensors
stay exactly where they are drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from earshot.angles import wrap_angle_rad
from earshot.dsp.geometry import PairGeometry
from earshot.fusion.fuse import fuse
from earshot.fusion.grid import GridGeometry, Layers
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters

FIGURE_PAIR = PairGeometry(
    spacing_m=0.10,
    axis_rad=math.pi / 2,
    center_m=(0.0, 0.0),
    sample_rate_hz=48000.0,
    speed_of_sound_m_s=343.0,
)
"""The paper's Figure 3 pair: 10 cm at 48 kHz (placed at each pose by `reading`)."""

SECTOR_WIDTH_RAD = math.pi / 16
"""Merged sector width: 16 world sector IDs over the semicircle."""

FOCUS_HALF_ANGLE_RAD = FIGURE_PAIR.angle_from_broadside_rad(12.5)
"""The focus area's edge, on the boundary between the sectors of lags 12 and 13."""

RELIABLE_RANGE_M = 3.0
"""The paper's D in the figures."""

CELL_M = 0.05
"""Grid cell size in the figures (the paper's best)."""

ENERGY_DBFS = -20.0
"""Band energy of every synthetic reading: well above the default threshold T."""

PEAK_SCORE = 1.0
"""Correlation score of the synthetic peak (the paper's model uses only its lag)."""

FIGURE_SIZE_IN = (6.0, 6.0)
"""Width and height of a rendered figure, in inches."""

FIGURE_DPI = 100
"""Resolution of a rendered figure: FIGURE_SIZE_IN × FIGURE_DPI pixels."""

POSITIVE_RGB = to_rgb("#d62728")
NEGATIVE_RGB = to_rgb("#2ca02c")
BALANCED_RGB = to_rgb("#d9d9d9")
BLANK_RGB = to_rgb("white")


@dataclass(frozen=True)
class SensorPose:
    """Where a sensor stands in the map frame and which way its broadside faces."""

    x_m: float
    y_m: float
    facing_rad: float


@dataclass(frozen=True)
class FigureMap:
    """One figure's map: the fused layers, what they were fused from, and what is shown.

    `shown` marks the cells the figure draws; the others (the touch-count filter's
    rejects) are drawn blank, like untouched cells.
    """

    title: str
    params: Parameters
    layers: Layers
    readings: tuple[Measurement, ...]
    source_m: tuple[float, float]
    shown: npt.NDArray[np.bool_]


def figure_parameters(touch_min: int = 1) -> Parameters:
    """The paper's sensor model with the figures' sectors, focus area, D and cell size."""
    return Parameters(
        sensor_model="paper",
        sector_width_rad=SECTOR_WIDTH_RAD,
        focus_half_angle_rad=FOCUS_HALF_ANGLE_RAD,
        reliable_range_m=RELIABLE_RANGE_M,
        cell_m=CELL_M,
        touch_min=touch_min,
    )


def reading(sensor: SensorPose, source_m: tuple[float, float], t_s: float = 0.0) -> Measurement:
    """A synthetic reading of a source from a sensor pose, without audio.

    The pair is placed at the pose (its axis is the facing direction + 90°), the energy
    is above the threshold, the evidence is flat (zeros, noise deviation 1) and the one
    peak lies at the exact lag of the source's direction.
    """
    pair = replace(
        FIGURE_PAIR,
        center_m=(sensor.x_m, sensor.y_m),
        axis_rad=float(wrap_angle_rad(sensor.facing_rad + math.pi / 2)),
    )
    direction_rad = math.atan2(source_m[1] - sensor.y_m, source_m[0] - sensor.x_m)
    return Measurement(
        robot="sim",
        t_s=t_s,
        pair=pair,
        energy_dbfs=ENERGY_DBFS,
        evidence=np.zeros(pair.lag_count, dtype=np.float32),
        noise_deviation=1.0,
        peak_lags_samples=(pair.lag_samples_of_direction(direction_rad),),
        peak_scores=(PEAK_SCORE,),
    )


def figure_grid(points_m: Sequence[tuple[float, float]], margin_m: float) -> GridGeometry:
    """A grid covering the points plus the margin, whose cell centres are multiples of CELL_M."""
    grid = GridGeometry.covering(points_m, margin_m, CELL_M)
    return replace(
        grid,
        origin_x_m=grid.origin_x_m - CELL_M / 2,
        origin_y_m=grid.origin_y_m - CELL_M / 2,
        width=grid.width + 1,
        height=grid.height + 1,
    )


FIGURE4_SENSOR = SensorPose(0.0, 0.0, math.radians(45.0))
FIGURE4_SOURCE_M = (2.0, 1.0)

FIGURE5_SOURCE_M = (1.0, 1.0)
FIGURE5_SENSORS = (
    SensorPose(0.0, 0.0, math.radians(60.0)),
    SensorPose(2.5, 0.5, math.radians(150.0)),
    SensorPose(0.5, 2.5, math.radians(-60.0)),
)
"""Three poses around the source, each within D of it and facing it within the focus."""


def figure4() -> FigureMap:
    """Figure 4: one reading, sensor at the origin facing 45°, source at (2, 1)."""
    params = figure_parameters()
    readings = (reading(FIGURE4_SENSOR, FIGURE4_SOURCE_M),)
    grid = figure_grid([(FIGURE4_SENSOR.x_m, FIGURE4_SENSOR.y_m)], RELIABLE_RANGE_M)
    layers = fuse(readings, grid, params).layers
    return FigureMap(
        "Fig. 4: one reading, sensor at (0, 0) facing 45°, source at (2, 1)",
        params,
        layers,
        readings,
        FIGURE4_SOURCE_M,
        np.ones(layers.value.shape, dtype=bool),
    )


def figure5() -> FigureMap:
    """Figure 5: three readings of a source at (1, 1) from three poses, no filter."""
    params = figure_parameters()
    readings = tuple(
        reading(sensor, FIGURE5_SOURCE_M, t_s=float(i)) for i, sensor in enumerate(FIGURE5_SENSORS)
    )
    grid = figure_grid([(s.x_m, s.y_m) for s in FIGURE5_SENSORS], RELIABLE_RANGE_M)
    layers = fuse(readings, grid, params).layers
    return FigureMap(
        "Fig. 5: three readings of a source at (1, 1), no filter",
        params,
        layers,
        readings,
        FIGURE5_SOURCE_M,
        np.ones(layers.value.shape, dtype=bool),
    )


def figure6() -> FigureMap:
    """Figure 6: Figure 5's map with the touch-count filter (touch_min = 3)."""
    unfiltered = figure5()
    params = figure_parameters(touch_min=3)
    return replace(
        unfiltered,
        title="Fig. 6: the same, cells covered from fewer than 3 poses left out",
        params=params,
        shown=unfiltered.layers.touches >= params.touch_min,
    )


def write_figures(out_dir: Path) -> list[Path]:
    """Render Figures 4, 5 and 6 as PNGs into `out_dir` (made if missing); returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, figure_map in (
        ("figure4.png", figure4()),
        ("figure5.png", figure5()),
        ("figure6.png", figure6()),
    ):
        path = out_dir / name
        render(figure_map, path)
        paths.append(path)
    return paths


def figures_command(out_dir: Path) -> list[Path]:
    """What `earshot figures OUTDIR` does: write the figures; returns their paths.

    Raises NotADirectoryError, naming the path, when `out_dir` is an existing file.
    """
    if out_dir.exists() and not out_dir.is_dir():
        raise NotADirectoryError(f"{out_dir}: exists and is not a directory")
    return write_figures(out_dir)


def cell_colours(figure_map: FigureMap) -> npt.NDArray[np.float64]:
    """RGB per cell (rows grow with y): red positive, green negative, grey touched at 0.

    Untouched cells and cells the figure does not show are white.
    """
    layers = figure_map.layers
    colours = np.empty((*layers.value.shape, 3), dtype=np.float64)
    colours[...] = BALANCED_RGB
    colours[layers.value > 0] = POSITIVE_RGB
    colours[layers.value < 0] = NEGATIVE_RGB
    colours[(layers.touches == 0) | ~figure_map.shown] = BLANK_RGB
    return colours


def render(figure_map: FigureMap, path: Path) -> None:
    """Draw one figure map to a PNG: the cells, the sensors, the source, axes in metres."""
    grid = figure_map.layers.geometry
    figure = Figure(figsize=FIGURE_SIZE_IN, dpi=FIGURE_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    extent = (
        grid.origin_x_m,
        grid.origin_x_m + grid.width * grid.cell_m,
        grid.origin_y_m,
        grid.origin_y_m + grid.height * grid.cell_m,
    )
    axes.imshow(cell_colours(figure_map), origin="lower", extent=extent, interpolation="nearest")
    arrow_m = 0.4
    for measurement in figure_map.readings:
        x, y = measurement.pair.center_m
        facing = measurement.pair.broadside_rad
        axes.plot([x], [y], marker="o", color="black", markersize=6)
        axes.annotate(
            "",
            xy=(x + arrow_m * math.cos(facing), y + arrow_m * math.sin(facing)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": "black", "linewidth": 1.5},
        )
    source = axes.plot(
        *figure_map.source_m,
        marker="*",
        markersize=16,
        markerfacecolor="none",
        markeredgecolor="blue",
        markeredgewidth=1.5,
        linestyle="none",
        label="source",
    )
    sensor = Line2D(
        [], [], marker="o", color="black", linestyle="none", label="sensor (arrow: facing)"
    )
    figure.legend(
        handles=[
            Patch(color=POSITIVE_RGB, label="positive"),
            Patch(color=NEGATIVE_RGB, label="negative"),
            Patch(color=BALANCED_RGB, label="touched, 0"),
            Patch(facecolor=BLANK_RGB, edgecolor="black", label="untouched / filtered"),
            sensor,
            *source,
        ],
        loc="outside lower center",
        ncols=3,
        fontsize="small",
    )
    axes.set_title(figure_map.title, fontsize="medium")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.set_aspect("equal")
    figure.savefig(path)
