"""The binary grid frames of the console stream: a rectangle of cells and its layers.

Layout (version 1, little-endian, `shared-schema/frames.md`): a 28-byte header

====== ====== ======= ==============================================================
offset size   type    field
====== ====== ======= ==============================================================
0      4      bytes   magic ``ESGF`` (Earshot grid frame)
4      1      uint8   version, 1
5      1      uint8   kind: 1 snapshot band, 2 delta
6      2      uint16  layers: a bit mask of the planes that follow (`LAYERS`)
8      4      uint32  sequence number
12     4      uint32  row0 (rows grow with y, row 0 at the grid's origin)
16     4      uint32  col0 (columns grow with x)
20     4      uint32  rows
24     4      uint32  cols
====== ====== ======= ==============================================================

then one plane per set bit, in bit order, each ``rows × cols`` cells row by row
(row0 first). The planes come widest type first, so every plane starts at an offset
that is a multiple of its cell size (a typed-array view needs no copy).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from earshot.fusion.grid import Layers, Rect

MAGIC = b"ESGF"
VERSION = 1
HEADER = struct.Struct("<4sBBHIIIII")
"""magic, version, kind, layers, seq, row0, col0, rows, cols."""

FrameKind = Literal["snapshot", "delta"]
KIND_CODES: dict[FrameKind, int] = {"snapshot": 1, "delta": 2}

FLAG_TRIANGULATED = 1
"""Flags bit 0: the cell carries the true-triangulation flag."""
FLAG_CANDIDATE = 2
"""Flags bit 1: the cell passes every candidate filter (confidence, touches, hits, …)."""


@dataclass(frozen=True)
class LayerPlane:
    """One layer as sent: its bit in the mask, its name and its cell type."""

    bit: int
    name: str
    dtype: np.dtype[np.generic]


LAYERS = (
    LayerPlane(0, "value", np.dtype("<f4")),
    LayerPlane(1, "touches", np.dtype("<u2")),
    LayerPlane(2, "hits", np.dtype("<u2")),
    LayerPlane(3, "sector_id", np.dtype("<i2")),
    LayerPlane(4, "flags", np.dtype("u1")),
)
"""Every plane in frame order: value, touches, hits, sector_id (-1: none), flags."""

ALL_LAYERS = sum(1 << plane.bit for plane in LAYERS)

Planes = dict[str, npt.NDArray[np.generic]]


class FrameError(ValueError):
    """Bytes that are not a well-formed grid frame of this version."""


@dataclass(frozen=True, eq=False)
class Frame:
    """A decoded frame: where its cells lie and each layer's cells (rows × cols arrays)."""

    kind: FrameKind
    seq: int
    row0: int
    col0: int
    planes: Planes

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of the rectangle."""
        first = next(iter(self.planes.values()))
        rows, cols = first.shape
        return rows, cols


def grid_planes(layers: Layers, candidate: npt.NDArray[np.bool_], rect: Rect) -> Planes:
    """The sent planes of one rectangle of the layers; `candidate` is the candidate-cell mask."""
    window = (slice(rect.row0, rect.row1), slice(rect.col0, rect.col1))
    flags = layers.triangulated[window].astype(np.uint8) * FLAG_TRIANGULATED
    flags |= candidate[window].astype(np.uint8) * FLAG_CANDIDATE
    return {
        "value": layers.value[window],
        "touches": layers.touches[window],
        "hits": layers.hits[window],
        "sector_id": layers.sector_id[window],
        "flags": flags,
    }


def encode(kind: FrameKind, seq: int, row0: int, col0: int, planes: Planes) -> bytes:
    """One frame holding the given planes (any subset of `LAYERS`, all of one shape)."""
    shapes = {plane.shape for plane in planes.values()}
    if len(shapes) != 1 or len(next(iter(shapes))) != 2:
        raise FrameError("a frame's planes must be 2-D arrays of one shape")
    unknown = set(planes) - {plane.name for plane in LAYERS}
    if unknown:
        raise FrameError(f"no such layer: {', '.join(sorted(unknown))}")
    rows, cols = shapes.pop()
    mask = sum(1 << plane.bit for plane in LAYERS if plane.name in planes)
    parts = [HEADER.pack(MAGIC, VERSION, KIND_CODES[kind], mask, seq, row0, col0, rows, cols)]
    parts += [
        np.ascontiguousarray(planes[plane.name], dtype=plane.dtype).tobytes()
        for plane in LAYERS
        if plane.name in planes
    ]
    return b"".join(parts)


def decode(data: bytes) -> Frame:
    """The frame in `data`; FrameError for a wrong magic, version, kind, mask or length."""
    if len(data) < HEADER.size:
        raise FrameError(f"a frame has at least {HEADER.size} bytes, got {len(data)}")
    magic, version, kind_code, mask, seq, row0, col0, rows, cols = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise FrameError(f"magic is {magic!r}, not {MAGIC!r}")
    if version != VERSION:
        raise FrameError(f"version {version} is not {VERSION}")
    kinds = {code: name for name, code in KIND_CODES.items()}
    if kind_code not in kinds:
        raise FrameError(f"kind {kind_code} is none of {sorted(kinds)}")
    if mask & ~ALL_LAYERS:
        raise FrameError(f"layer mask {mask:#x} has bits beyond {ALL_LAYERS:#x}")
    cells = rows * cols
    present = [plane for plane in LAYERS if mask & (1 << plane.bit)]
    expected = HEADER.size + sum(cells * plane.dtype.itemsize for plane in present)
    if len(data) != expected:
        raise FrameError(
            f"{rows}×{cols} cells of mask {mask:#x} take {expected} bytes, not {len(data)}"
        )
    planes: Planes = {}
    offset = HEADER.size
    for plane in present:
        values = np.frombuffer(data, plane.dtype, cells, offset).reshape(rows, cols)
        planes[plane.name] = values
        offset += cells * plane.dtype.itemsize
    return Frame(kinds[kind_code], seq, row0, col0, planes)


def band_rows(cols: int, max_bytes: int) -> int:
    """How many whole rows of every layer fit a frame of at most `max_bytes` (at least one)."""
    cell_bytes = sum(plane.dtype.itemsize for plane in LAYERS)
    return max(1, (max_bytes - HEADER.size) // max(1, cols * cell_bytes))
