"""The map picture the image exports share: LADAR occupancy, sound heatmap, numbered victims.

One raster, drawn once here and written by `map_image` (TIFF + world file) and printed by
`sheet_pdf`. North is up: image row 0 is the largest y. The pixels follow the LADAR map's
cells (or the sound grid's when there is no LADAR map), each cell split into a whole number
of pixels no larger than `PIXEL_TARGET_M` (hector_geotiff's 3 pixels per 5 cm cell; fewer
on maps past `MAX_PIXELS`), so walls stay crisp. The picture covers the LADAR map and the
sound grid together; victims outside both are left off the picture.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw, ImageFont

from earshot.export.victims import Victim
from earshot.fusion.grid import GridGeometry, Layers
from earshot.fusion.sensor_models import SENSOR_MODELS
from earshot.maps import OccupancyMap
from earshot.params import Parameters

PIXEL_TARGET_M = 0.02
"""Largest pixel: a 5 cm map cell becomes 3 × 3 pixels, as hector_geotiff draws it."""

MAX_PIXELS = 25_000_000
"""Largest picture (5000 × 5000): a map too large for `PIXEL_TARGET_M` gets coarser pixels."""

MARKER_RADIUS_M = 0.175
"""Smallest victim circle radius (hector_geotiff's object marker)."""

MARKER_RADIUS_FRACTION = 0.015
"""Victim circles grow to this fraction of the map's longer side, to stay legible on paper."""

MARKER_SUPERSAMPLING = 4
"""Victim markers are drawn this many times finer, then reduced: smooth edges."""

FREE_RGB = (255, 255, 255)
OCCUPIED_RGB = (0, 40, 120)
UNKNOWN_RGB = (190, 190, 190)
"""LADAR colours: free white, occupied dark blue (hector_geotiff's), unknown grey."""

HEARD_RGB = (235, 60, 20)
HEARD_ALPHA_MAX = 0.75
SILENT_RGB = (30, 170, 60)
SILENT_ALPHA_MAX = 0.35
"""Sound heatmap: positive evidence red-orange, negative green, opacity growing with
|evidence| up to these. Silence is the background of a mission (every look that heard
nothing), so it stays fainter than the sources."""

VICTIM_RGB = (210, 0, 0)
MARKER_LIGHT_RGB = (255, 255, 255)
"""Confirmed: a filled red circle with a white number. Candidate: a red ring, red number."""

Index = npt.NDArray[np.intp]
Mask = npt.NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class SoundHeat:
    """The sound map to overlay: signed evidence per grid cell.

    `evidence` is float (height, width) in the grid's order (rows grow with y), in -1 … 1:
    +1 is the sensor model's upper clamp (as sure as the map gets that a source is there),
    -1 its lower clamp, 0 no evidence either way (also every untouched cell).
    """

    geometry: GridGeometry
    evidence: npt.NDArray[np.float32]

    def __post_init__(self) -> None:
        shape = (self.geometry.height, self.geometry.width)
        if self.evidence.shape != shape:
            raise ValueError(f"evidence must have the grid's shape {shape}")

    @classmethod
    def from_layers(cls, layers: Layers, params: Parameters) -> SoundHeat:
        """The grid's values scaled by the sensor model's clamps to -1 … 1."""
        low, high = SENSOR_MODELS[params.sensor_model].bounds(params)
        value = layers.value.astype(np.float32)
        scale = np.where(value > 0, np.float32(high), np.float32(-low))
        evidence = np.divide(value, scale, out=np.zeros_like(value), where=scale > 0)
        return cls(layers.geometry, np.clip(evidence, -1.0, 1.0))


@dataclass(frozen=True)
class PictureFrame:
    """Where the picture's pixels lie: pixel (row 0, column 0) is the upper-left corner.

    `left_m` is the x of the left edge, `top_m` the y of the top edge; pixels are square,
    `pixel_m` on a side; columns grow with x and rows go down, towards smaller y.
    """

    left_m: float
    top_m: float
    pixel_m: float
    width_px: int
    height_px: int

    def pixel_of(self, x_m: float, y_m: float) -> tuple[float, float]:
        """(column, row) of a map point, continuous: pixel (c, r) spans c … c + 1, r … r + 1."""
        return (x_m - self.left_m) / self.pixel_m, (self.top_m - y_m) / self.pixel_m

    def centres_x_m(self) -> npt.NDArray[np.float64]:
        """The x of every column's pixel centres."""
        steps = np.arange(self.width_px, dtype=np.float64) + 0.5
        return self.left_m + steps * self.pixel_m

    def centres_y_m(self) -> npt.NDArray[np.float64]:
        """The y of every row's pixel centres, top row first."""
        steps = np.arange(self.height_px, dtype=np.float64) + 0.5
        return self.top_m - steps * self.pixel_m


@dataclass(frozen=True, eq=False)
class MapPicture:
    """What the map exports draw: the LADAR map, the sound heatmap, or both.

    The LADAR map's origin must not be rotated (yaw 0), as hector_geotiff and world files
    assume; `ValueError` otherwise, or when neither is given.
    """

    ladar: OccupancyMap | None = None
    heat: SoundHeat | None = None

    def __post_init__(self) -> None:
        if self.ladar is None and self.heat is None:
            raise ValueError("a map picture needs a LADAR map, a sound grid or both")
        if self.ladar is not None and self.ladar.origin_m[2] != 0.0:
            raise ValueError("a LADAR map with a rotated origin (yaw ≠ 0) cannot be drawn")

    def frame(self) -> PictureFrame:
        """The pixels covering the LADAR map and the sound grid, on the base map's lattice.

        Each base cell becomes the fewest whole pixels no larger than `PIXEL_TARGET_M`,
        fewer on maps so large that the picture would pass `MAX_PIXELS`.
        """
        anchor_x_m, anchor_y_m, cell_m = self._lattice()
        boxes = self._boxes_m()
        x0_m, y0_m = min(box[0] for box in boxes), min(box[1] for box in boxes)
        x1_m, y1_m = max(box[2] for box in boxes), max(box[3] for box in boxes)
        cells = (x1_m - x0_m) * (y1_m - y0_m) / cell_m**2
        fine = math.ceil(round(cell_m / PIXEL_TARGET_M, 6))
        pixel_m = cell_m / max(1, min(fine, math.floor(math.sqrt(MAX_PIXELS / cells))))
        col0 = _snap(x0_m, anchor_x_m, pixel_m, math.floor)
        col1 = _snap(x1_m, anchor_x_m, pixel_m, math.ceil)
        row0 = _snap(y0_m, anchor_y_m, pixel_m, math.floor)
        row1 = _snap(y1_m, anchor_y_m, pixel_m, math.ceil)
        return PictureFrame(
            left_m=anchor_x_m + col0 * pixel_m,
            top_m=anchor_y_m + row1 * pixel_m,
            pixel_m=pixel_m,
            width_px=col1 - col0,
            height_px=row1 - row0,
        )

    def _lattice(self) -> tuple[float, float, float]:
        """The base raster's origin x, y and cell size: the LADAR map's, else the grid's."""
        if self.ladar is not None:
            x0_m, y0_m, _ = self.ladar.origin_m
            return x0_m, y0_m, self.ladar.resolution_m
        assert self.heat is not None
        grid = self.heat.geometry
        return grid.origin_x_m, grid.origin_y_m, grid.cell_m

    def _boxes_m(self) -> list[tuple[float, float, float, float]]:
        """The (x0, y0, x1, y1) of the LADAR map and of the sound grid, those given."""
        boxes = []
        if self.ladar is not None:
            x0_m, y0_m, _ = self.ladar.origin_m
            width_m, height_m = self.ladar.size_m
            boxes.append((x0_m, y0_m, x0_m + width_m, y0_m + height_m))
        if self.heat is not None:
            grid = self.heat.geometry
            x0_m, y0_m = grid.origin_x_m, grid.origin_y_m
            boxes.append(
                (x0_m, y0_m, x0_m + grid.width * grid.cell_m, y0_m + grid.height * grid.cell_m)
            )
        return boxes


def render(picture: MapPicture, victims: Iterable[Victim]) -> Image.Image:
    """The picture as an RGB image, with every victim not rejected drawn by its id.

    LADAR cells are coloured from free (white) to occupied (dark blue) by their occupancy,
    unknown and unmapped ones grey; the heatmap is blended over them; each victim is a
    circle at its position numbered with its id, filled when confirmed, a ring when a
    candidate, in id order so that higher ids lie on top.
    """
    frame = picture.frame()
    rgb = _ladar_rgb(picture.ladar, frame)
    if picture.heat is not None:
        rgb = _blend_heat(rgb, picture.heat, frame)
    image = Image.fromarray(np.rint(rgb).astype(np.uint8), "RGB")
    radius_px = marker_radius_m(frame) / frame.pixel_m
    for victim in sorted(victims, key=lambda victim: victim.id):
        if victim.status != "rejected":
            column, row = frame.pixel_of(victim.x_m, victim.y_m)
            _draw_marker(image, column, row, radius_px, victim)
    return image


def marker_radius_m(frame: PictureFrame) -> float:
    """The victim circles' radius for a picture: hector's 0.175 m, more on large maps."""
    longer_side_m = max(frame.width_px, frame.height_px) * frame.pixel_m
    return max(MARKER_RADIUS_M, MARKER_RADIUS_FRACTION * longer_side_m)


def _snap(value_m: float, anchor_m: float, pixel_m: float, rounding: Callable[[float], int]) -> int:
    """The pixel lattice line next to `value_m` in the direction of `rounding`.

    Steps are rounded to 6 decimals first, so that an edge on the lattice stays on it.
    """
    return rounding(round((value_m - anchor_m) / pixel_m, 6))


def _lookup(
    frame: PictureFrame, origin_x_m: float, origin_y_m: float, cell_m: float, shape: tuple[int, int]
) -> tuple[Index, Index, Mask]:
    """For a map-frame raster (row 0 at the lowest y): the cell under every pixel.

    Returns the raster row of every image row, the raster column of every image column
    (both clipped into the raster) and the (height_px, width_px) mask of pixels that lie
    on the raster.
    """
    rows = np.floor((frame.centres_y_m() - origin_y_m) / cell_m).astype(np.intp)
    cols = np.floor((frame.centres_x_m() - origin_x_m) / cell_m).astype(np.intp)
    inside = np.outer((rows >= 0) & (rows < shape[0]), (cols >= 0) & (cols < shape[1]))
    return np.clip(rows, 0, shape[0] - 1), np.clip(cols, 0, shape[1] - 1), inside


def _ladar_rgb(ladar: OccupancyMap | None, frame: PictureFrame) -> npt.NDArray[np.float32]:
    """The LADAR layer as float RGB (height_px, width_px, 3), grey where nothing is mapped."""
    if ladar is None:
        return np.broadcast_to(
            np.array(UNKNOWN_RGB, np.float32), (frame.height_px, frame.width_px, 3)
        ).copy()
    x0, y0, _ = ladar.origin_m
    rows, cols, inside = _lookup(frame, x0, y0, ladar.resolution_m, ladar.occupancy.shape)
    cell_rgb = _occupancy_palette()[ladar.occupancy.view(np.uint8)]
    rgb = cell_rgb[np.ix_(rows, cols)]
    rgb[~inside] = UNKNOWN_RGB
    return rgb


def _occupancy_palette() -> npt.NDArray[np.float32]:
    """RGB of every occupancy byte: 0 … 100 from free to occupied, anything else unknown."""
    palette = np.empty((256, 3), dtype=np.float32)
    palette[...] = UNKNOWN_RGB
    darkness = np.linspace(0.0, 1.0, 101, dtype=np.float32)[:, np.newaxis]
    free, occupied = np.array(FREE_RGB, np.float32), np.array(OCCUPIED_RGB, np.float32)
    palette[:101] = (1.0 - darkness) * free + darkness * occupied
    return palette


def _blend_heat(
    rgb: npt.NDArray[np.float32], heat: SoundHeat, frame: PictureFrame
) -> npt.NDArray[np.float32]:
    """The image with the heatmap blended over it, opacity growing with |evidence|.

    Colour and opacity are worked out per grid cell, then spread to the pixels.
    """
    evidence = heat.evidence[..., np.newaxis]
    heard = evidence > 0
    colour = np.where(heard, np.array(HEARD_RGB, np.float32), np.array(SILENT_RGB, np.float32))
    opacity = np.where(heard, np.float32(HEARD_ALPHA_MAX), np.float32(SILENT_ALPHA_MAX))
    cell_alpha = opacity * np.abs(evidence)
    cell_tint = cell_alpha * colour
    grid = heat.geometry
    shape = (grid.height, grid.width)
    rows, cols, inside = _lookup(frame, grid.origin_x_m, grid.origin_y_m, grid.cell_m, shape)
    alpha, tint = cell_alpha[np.ix_(rows, cols)], cell_tint[np.ix_(rows, cols)]
    alpha[~inside], tint[~inside] = 0.0, 0.0
    blended: npt.NDArray[np.float32] = (1.0 - alpha) * rgb + tint
    return blended


def _draw_marker(
    image: Image.Image, column: float, row: float, radius_px: float, victim: Victim
) -> None:
    """Draw one numbered victim circle centred on (column, row), smoothed by supersampling.

    The patch under the marker is enlarged `MARKER_SUPERSAMPLING` times (nearest), drawn
    on, and averaged back down, so the map around the circle comes back unchanged.
    """
    fill, ring, ink = (
        (VICTIM_RGB, MARKER_LIGHT_RGB, MARKER_LIGHT_RGB)
        if victim.status == "confirmed"
        else (MARKER_LIGHT_RGB, VICTIM_RGB, VICTIM_RGB)
    )
    ring_px = 0.15 * radius_px if victim.status == "confirmed" else 0.3 * radius_px
    scale = MARKER_SUPERSAMPLING
    half = radius_px + 1.0
    left, top = math.floor(column - half), math.floor(row - half)
    size = math.ceil(2.0 * half) + 1
    box = (left, top, left + size, top + size)
    patch = image.crop(box).resize((size * scale, size * scale), Image.Resampling.NEAREST)
    draw = ImageDraw.Draw(patch)
    cx, cy = (column - left) * scale, (row - top) * scale
    outer, inner = radius_px * scale, (radius_px - max(1.0, ring_px)) * scale
    draw.ellipse((cx - outer, cy - outer, cx + outer, cy + outer), fill=ring)
    draw.ellipse((cx - inner, cy - inner, cx + inner, cy + inner), fill=fill)
    label = str(victim.id)
    font = ImageFont.load_default(size=_label_size_px(label, radius_px) * scale)
    draw.text((cx, cy), label, fill=ink, font=font, anchor="mm")
    image.paste(patch.resize((size, size), Image.Resampling.BOX), box)


def _label_size_px(label: str, radius_px: float) -> float:
    """A font size that fits the id inside the circle: smaller for longer numbers."""
    return radius_px * min(1.3, 2.4 / len(label))
