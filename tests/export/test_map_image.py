import io
import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import pytest
from PIL import Image

from earshot.export.map_image import map_tiff, world_file
from earshot.export.picture import (
    FREE_RGB,
    OCCUPIED_RGB,
    UNKNOWN_RGB,
    MapPicture,
    SoundHeat,
    marker_radius_m,
)
from earshot.export.victims import Victim, VictimExport
from earshot.fusion.grid import GridGeometry, Layers
from earshot.maps import FREE, OCCUPIED, OccupancyMap
from earshot.params import Parameters

MakeVictim = Callable[..., Victim]
MakeExport = Callable[[list[Victim]], VictimExport]
Pixels = npt.NDArray[np.uint8]


def open_tiff(data: bytes) -> Pixels:
    image = Image.open(io.BytesIO(data))
    assert image.format == "TIFF"
    assert image.mode == "RGB"
    return np.asarray(image)


class WorldFile:
    """The six numbers of a .tfw file, and where they put a map point."""

    def __init__(self, text: str) -> None:
        lines = text.splitlines()
        assert len(lines) == 6
        self.a, self.d, self.b, self.e, self.c, self.f = (float(line) for line in lines)

    def pixel_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, column) of the pixel holding the point, from the world file alone."""
        assert self.b == self.d == 0.0
        return round((y_m - self.f) / self.e), round((x_m - self.c) / self.a)


def disc_pixels(pixels: Pixels, row: int, col: int, r0: float, r1: float) -> Pixels:
    """The pixels whose centres lie between radii r0 and r1 (pixels) of a pixel centre."""
    rows, cols = np.indices(pixels.shape[:2])
    distance = np.hypot(rows - row, cols - col)
    return pixels[(distance >= r0) & (distance <= r1)]


def red_share(pixels: Pixels) -> float:
    red = (pixels[:, 0] > 180) & (pixels[:, 1] < 60) & (pixels[:, 2] < 60)
    return float(red.mean())


def test_tiff_size_mode_and_world_file(picture: MapPicture, make_export: MakeExport) -> None:
    pixels = open_tiff(map_tiff(make_export([]), picture))
    assert pixels.shape == (160 * 3, 200 * 3, 3)
    world = WorldFile(world_file(picture))
    assert world.a == pytest.approx(0.05 / 3)
    assert world.e == pytest.approx(-0.05 / 3)
    assert world.c == pytest.approx(-1.0 + 0.05 / 6)
    assert world.f == pytest.approx(7.5 - 0.05 / 6)


def test_world_file_puts_a_known_cell_on_its_pixels(make_export: MakeExport) -> None:
    occupancy = np.full((40, 50), FREE, dtype=np.int8)
    occupancy[10, 30] = OCCUPIED
    ladar = OccupancyMap(occupancy, 0.05, (2.0, -1.0, 0.0))
    picture = MapPicture(ladar)
    pixels = open_tiff(map_tiff(make_export([]), picture))
    world = WorldFile(world_file(picture))
    cell_x0_m, cell_y0_m = 2.0 + 30 * 0.05, -1.0 + 10 * 0.05
    row, col = world.pixel_of(cell_x0_m + 0.025, cell_y0_m + 0.025)
    assert tuple(pixels[row, col]) == OCCUPIED_RGB
    dark = np.argwhere(np.all(pixels == OCCUPIED_RGB, axis=2))
    assert dark.min(axis=0).tolist() == [row - 1, col - 1]
    assert dark.max(axis=0).tolist() == [row + 1, col + 1]
    assert world.pixel_of(cell_x0_m + 0.001, cell_y0_m + 0.049) == (row - 1, col - 1)


def test_north_is_up(make_export: MakeExport) -> None:
    occupancy = np.full((20, 30), FREE, dtype=np.int8)
    occupancy[10:] = OCCUPIED
    picture = MapPicture(OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0)))
    pixels = open_tiff(map_tiff(make_export([]), picture))
    height = pixels.shape[0]
    assert np.all(pixels[: height // 2] == OCCUPIED_RGB)
    assert np.all(pixels[height // 2 :] == FREE_RGB)


def test_a_confirmed_victim_is_a_red_circle_on_its_position(
    picture: MapPicture, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    victim = make_victim(7, "confirmed", 6.5, 5.5)
    pixels = open_tiff(map_tiff(make_export([victim]), picture))
    row, col = WorldFile(world_file(picture)).pixel_of(victim.x_m, victim.y_m)
    radius_px = marker_radius_m(picture.frame()) / picture.frame().pixel_m
    assert red_share(disc_pixels(pixels, row, col, 0.55 * radius_px, 0.8 * radius_px)) > 0.95
    centre = disc_pixels(pixels, row, col, 0.0, 0.4 * radius_px)
    assert (centre.min(axis=1) > 200).any(), "the white id is written in the circle"
    outside = disc_pixels(pixels, row, col, radius_px + 2, radius_px + 4)
    assert red_share(outside) == 0.0


def test_candidates_are_red_rings_and_rejected_victims_are_not_drawn(
    arena: OccupancyMap, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    picture = MapPicture(arena)
    candidate = make_victim(2, "candidate", 2.0, 6.0)
    rejected = make_victim(3, "rejected", 7.0, 1.5)
    pixels = open_tiff(map_tiff(make_export([candidate, rejected]), picture))
    world = WorldFile(world_file(picture))
    radius_px = marker_radius_m(picture.frame()) / picture.frame().pixel_m
    row, col = world.pixel_of(candidate.x_m, candidate.y_m)
    assert red_share(disc_pixels(pixels, row, col, 0.78 * radius_px, 0.92 * radius_px)) > 0.95
    row, col = world.pixel_of(rejected.x_m, rejected.y_m)
    assert np.all(disc_pixels(pixels, row, col, 0.0, radius_px + 2) == FREE_RGB)


def test_the_heatmap_tints_heard_red_and_silent_green(
    picture: MapPicture, make_export: MakeExport
) -> None:
    pixels = open_tiff(map_tiff(make_export([]), picture)).astype(int)
    world = WorldFile(world_file(picture))
    red, green, blue = pixels[world.pixel_of(5.2, 3.9)]
    assert red > 200
    assert max(green, blue) < 140
    red, green, blue = pixels[world.pixel_of(2.0, 2.0)]
    assert green > max(red + 30, blue + 20)
    assert tuple(pixels[world.pixel_of(7.0, 1.0)]) == FREE_RGB


def test_a_picture_without_a_ladar_map_covers_the_grid(make_export: MakeExport) -> None:
    grid = GridGeometry(-0.5, -0.5, 0.1, 20, 10)
    evidence = np.zeros((10, 20), dtype=np.float32)
    evidence[0, 0] = 1.0
    picture = MapPicture(heat=SoundHeat(grid, evidence))
    pixels = open_tiff(map_tiff(make_export([]), picture))
    assert pixels.shape == (10 * 5, 20 * 5, 3)
    world = WorldFile(world_file(picture))
    assert world.pixel_of(-0.45, -0.45) == (47, 2)
    assert tuple(pixels[0, 0]) == UNKNOWN_RGB
    assert pixels[47, 2, 0] > pixels[47, 2, 1] + 100


def test_the_picture_covers_a_grid_reaching_past_the_ladar_map(arena: OccupancyMap) -> None:
    grid = GridGeometry(-2.0, 0.0, 0.1, 10, 10)
    picture = MapPicture(arena, SoundHeat(grid, np.zeros((10, 10), dtype=np.float32)))
    frame = picture.frame()
    assert frame.left_m == pytest.approx(-2.0)
    assert frame.top_m == pytest.approx(7.5)
    assert frame.width_px == round(11.0 / frame.pixel_m)
    assert math.isclose(frame.pixel_m, 0.05 / 3)


def test_heat_from_layers_scales_by_the_models_clamps() -> None:
    params = Parameters(sensor_model="paper", value_min=-4.0, value_max=8.0)
    layers = Layers(GridGeometry(0.0, 0.0, 0.1, 4, 1))
    layers.value[0] = (8.0, 4.0, -2.0, -4.0)
    heat = SoundHeat.from_layers(layers, params)
    assert heat.evidence.tolist() == [[1.0, 0.5, -0.5, -1.0]]


def test_bad_pictures_are_refused(arena: OccupancyMap) -> None:
    with pytest.raises(ValueError, match="needs a LADAR map"):
        MapPicture()
    rotated = OccupancyMap(arena.occupancy, arena.resolution_m, (0.0, 0.0, 0.5))
    with pytest.raises(ValueError, match="rotated"):
        MapPicture(rotated)


def test_victims_at_or_past_the_edge_are_clipped(
    picture: MapPicture, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    victims = [make_victim(1, x_m=-1.0, y_m=7.5), make_victim(2, x_m=-50.0, y_m=60.0)]
    pixels = open_tiff(map_tiff(make_export(victims), picture))
    assert pixels.shape == (480, 600, 3)
    assert red_share(disc_pixels(pixels, 0, 0, 6.0, 7.5)) > 0.9
