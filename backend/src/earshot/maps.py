"""LADAR maps in the ROS map_server format: a map.yaml and its PGM image, read and written.

In memory a map is an `OccupancyMap`: the ROS OccupancyGrid meaning (100 occupied, 0 free,
-1 unknown) in map-frame order, row 0 at the bottom. On disk the image has row 0 at the
top (largest y), as map_server draws it; the reader and the writer flip between the two.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

OCCUPIED = 100
FREE = 0
UNKNOWN = -1

PIXEL_OCCUPIED = 0
PIXEL_FREE = 254
PIXEL_UNKNOWN = 205
"""The grey levels map_saver writes for occupied, free and unknown cells."""

OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196
"""map_server's default thresholds, which read the three grey levels back exactly."""

Occupancy = npt.NDArray[np.int8]

_PGM_SEPARATOR = rb"(?:\s|#[^\n]*\n)+"
_PGM_HEADER = re.compile(rb"\A(P[25])" + (_PGM_SEPARATOR + rb"(\d+)") * 3 + rb"\s")
"""Magic, width, height and maximum value, with comments allowed between them."""


class MapError(Exception):
    """A map that cannot be read: `file` and what is wrong; `str()` is "<file>: <problem>"."""

    def __init__(self, file: Path, problem: str) -> None:
        self.file = file
        self.problem = problem
        super().__init__(f"{file}: {problem}")


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """An occupancy grid in the map frame.

    `occupancy` is int8 (rows, columns) in map-frame order: cell [i, j] covers x from
    `origin_m[0] + j·resolution_m` and y from `origin_m[1] + i·resolution_m`, so row 0
    is the bottom of the map. Values follow ROS's OccupancyGrid: 100 occupied, 0 free,
    -1 unknown (a map read in `scale` mode may hold values in between). `origin_m` is
    the pose (x, y, yaw) of the lower-left corner of cell [0, 0].
    """

    occupancy: Occupancy
    resolution_m: float
    origin_m: tuple[float, float, float]

    def __post_init__(self) -> None:
        if self.occupancy.ndim != 2 or self.occupancy.dtype != np.int8:
            raise ValueError(
                f"occupancy must be a 2-D int8 array, got {self.occupancy.dtype} "
                f"{self.occupancy.shape}"
            )
        if not self.resolution_m > 0:
            raise ValueError(f"resolution must be positive, got {self.resolution_m}")

    @property
    def size_m(self) -> tuple[float, float]:
        """Width (along x) and height (along y) of the map in metres."""
        rows, columns = self.occupancy.shape
        return columns * self.resolution_m, rows * self.resolution_m


class _MapYaml(BaseModel):
    """The keys of a map_server YAML file (others are allowed and ignored)."""

    model_config = ConfigDict(extra="allow", frozen=True, allow_inf_nan=False)

    image: str = Field(min_length=1)
    resolution: float = Field(gt=0)
    origin: tuple[float, float, float]
    negate: Literal[0, 1] = 0
    occupied_thresh: float = Field(OCCUPIED_THRESH, ge=0, le=1)
    free_thresh: float = Field(FREE_THRESH, ge=0, le=1)
    mode: Literal["trinary", "scale", "raw"] = "trinary"


def read_ros_map(yaml_path: Path) -> OccupancyMap:
    """Read a ROS map_server map: its YAML file and the PGM image it names.

    Pixels become occupancy as map_server makes it: p = (max - value) / max (or value /
    max with `negate: 1`); p above `occupied_thresh` is occupied, below `free_thresh`
    free, anything else unknown (`trinary`), or scaled to 0…99 in between (`scale`);
    `raw` keeps values 0…100 as they are and makes the rest unknown. Raises `MapError`
    naming the file for a YAML file or image that cannot be read.
    """
    try:
        document = yaml.safe_load(yaml_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise MapError(yaml_path, f"cannot be read ({error})") from error
    except yaml.YAMLError as error:
        raise MapError(yaml_path, f"is not valid YAML ({error})") from error
    if not isinstance(document, dict):
        raise MapError(yaml_path, "must be a YAML mapping with image, resolution and origin")
    try:
        header = _MapYaml.model_validate(document)
    except ValidationError as error:
        first = error.errors(include_url=False)[0]
        where = ".".join(str(part) for part in first["loc"]) or "top level"
        raise MapError(yaml_path, f"{where}: {first['msg']}") from error
    image_path = yaml_path.parent / header.image
    pixels, max_value = _read_pgm(image_path)
    occupancy = _occupancy_from_pixels(pixels, max_value, header)
    return OccupancyMap(np.ascontiguousarray(occupancy[::-1]), header.resolution, header.origin)


def write_ros_map(occupancy_map: OccupancyMap, yaml_path: Path) -> list[Path]:
    """Write a trinary map as `yaml_path` and a binary PGM beside it (same stem, .pgm).

    Occupied cells become 0, free 254, unknown 205; image row 0 is the top of the map.
    The map must hold only 100, 0 and -1 (`ValueError` otherwise). Returns both paths.
    """
    values = occupancy_map.occupancy
    if not np.isin(values, (OCCUPIED, FREE, UNKNOWN)).all():
        raise ValueError("a trinary map holds only 100 (occupied), 0 (free) and -1 (unknown)")
    pixels = np.full(values.shape, PIXEL_UNKNOWN, dtype=np.uint8)
    pixels[values == OCCUPIED] = PIXEL_OCCUPIED
    pixels[values == FREE] = PIXEL_FREE
    image_path = yaml_path.with_suffix(".pgm")
    rows, columns = values.shape
    image_path.write_bytes(f"P5\n{columns} {rows}\n255\n".encode() + pixels[::-1].tobytes())
    x_m, y_m, yaw_rad = occupancy_map.origin_m
    document = {
        "image": image_path.name,
        "resolution": occupancy_map.resolution_m,
        "origin": [x_m, y_m, yaw_rad],
        "negate": 0,
        "occupied_thresh": OCCUPIED_THRESH,
        "free_thresh": FREE_THRESH,
        "mode": "trinary",
    }
    yaml_path.write_text(yaml.safe_dump(document, sort_keys=False, default_flow_style=None))
    return [yaml_path, image_path]


def _read_pgm(path: Path) -> tuple[npt.NDArray[np.uint16], int]:
    """Read a binary (P5) or plain (P2) PGM: its pixels, top row first, and its maximum value."""
    try:
        data = path.read_bytes()
    except OSError as error:
        raise MapError(path, f"cannot be read ({error.strerror or error})") from error
    header = _PGM_HEADER.match(data)
    if header is None:
        raise MapError(path, "is not a PGM image (P5 or P2); only PGM map images are read")
    columns, rows, max_value = (int(header.group(group)) for group in (2, 3, 4))
    if columns < 1 or rows < 1 or not 0 < max_value < 65536:
        raise MapError(
            path, f"has an impossible PGM size {columns} x {rows} or maximum {max_value}"
        )
    position = header.end()
    count = columns * rows
    if header.group(1) == b"P5":
        dtype = np.dtype(np.uint8) if max_value < 256 else np.dtype(">u2")
        if len(data) - position < count * dtype.itemsize:
            raise MapError(path, f"holds fewer than the {count} pixels its header announces")
        pixels = np.frombuffer(data, dtype, count, position).astype(np.uint16)
    else:
        words = data[position:].split()
        if len(words) < count or not all(word.isdigit() for word in words[:count]):
            raise MapError(path, f"holds fewer than the {count} pixels its header announces")
        pixels = np.array([int(word) for word in words[:count]], dtype=np.uint16)
    return pixels.reshape(rows, columns), max_value


def _occupancy_from_pixels(
    pixels: npt.NDArray[np.uint16], max_value: int, header: _MapYaml
) -> Occupancy:
    """Turn grey levels into occupancy as map_server does for the header's mode."""
    if header.mode == "raw":
        raw = pixels.astype(np.int16)
        return np.where(raw <= OCCUPIED, raw, UNKNOWN).astype(np.int8)
    darkness = pixels / max_value if header.negate else (max_value - pixels) / max_value
    occupancy = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
    occupancy[darkness > header.occupied_thresh] = OCCUPIED
    occupancy[darkness < header.free_thresh] = FREE
    if header.mode == "scale":
        between = (darkness >= header.free_thresh) & (darkness <= header.occupied_thresh)
        span = max(header.occupied_thresh - header.free_thresh, math.ulp(1.0))
        scaled = 99.0 * (darkness - header.free_thresh) / span
        occupancy[between] = np.rint(scaled[between]).astype(np.int8)
    return occupancy
