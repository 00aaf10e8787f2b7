"""The map the consoles see, and the changed rectangles that keep them up to date.

A `Fusion` applies a pose's readings when the robot moves on (a pose is one look), so the
pose a robot is listening from is still pending in it. The view is the fused layers with
that pose applied as if the mission ended now: the same map a replay of the same log
computes. It is kept beside the fusion and patched where the fusion changed; `sent` holds
what the consoles were sent, so that a delta carries only cells that really changed. The
candidates are found from a copy of its layers (`layers_copy`), without the session's
lock, while the view goes on changing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
import numpy.typing as npt

from earshot.fusion.candidates import candidate_cells
from earshot.fusion.corroboration import Corroboration
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import EMPTY_RECT, GridGeometry, Layers, Rect
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters
from earshot.station.frames import Planes, grid_planes

_LAYER_ARRAYS = ("value", "touches", "sector_id", "triangulated", "hits")


class MapView:
    """The view of one fusion: its layers with the pending pose applied, and what was sent."""

    source_looks: Callable[[], list[Measurement]]
    """The looks of the map the view shows (the pending pose's too), for explaining away."""
    corroboration: Callable[[float, float], Corroboration]
    """Who of the view's poses (the pending one's too) heard a place, to corroborate with."""

    def __init__(self, fusion: Fusion, params: Parameters) -> None:
        """The view of `fusion` (fused with `params`); every cell counts as sent."""
        self.params = params
        self.layers = Layers(fusion.layers.geometry)
        copy_window(fusion.layers, self.layers, whole(fusion.layers.geometry))
        self.pending = self._apply_pending(fusion)
        self.candidate = candidate_cells(self.layers, params)
        everything = whole(self.layers.geometry)
        self.sent = {
            name: plane.copy()
            for name, plane in grid_planes(self.layers, self.candidate, everything).items()
        }
        self.version = 0
        """How many updates it has followed: candidates found from one version are of that map."""
        self._copy: Layers | None = None
        self._uncopied: list[Rect] = []
        """The rectangles of `layers` changed since `_copy` was last brought up to date."""

    @property
    def geometry(self) -> GridGeometry:
        """The grid the view lies on."""
        return self.layers.geometry

    def update(self, fusion: Fusion, closed: list[Rect]) -> list[tuple[Rect, Planes]]:
        """Follow the fusion after new measurements; returns each changed rectangle's planes.

        `closed` are the rectangles the fusion changed (poses it applied). The returned
        rectangles are the smallest boxes of cells that differ from what was sent, and
        `sent` now holds them.
        """
        for rect in [*closed, self.pending]:
            copy_window(fusion.layers, self.layers, rect)
        pending = self._apply_pending(fusion)
        self.version += 1
        self._uncopied += [*closed, self.pending, pending]
        changes = []
        for rect in disjoint([*closed, self.pending, pending]):
            window = (slice(rect.row0, rect.row1), slice(rect.col0, rect.col1))
            self.candidate[window] = candidate_cells(window_layers(self.layers, rect), self.params)
            planes = grid_planes(self.layers, self.candidate, rect)
            differs = np.zeros((rect.row1 - rect.row0, rect.col1 - rect.col0), dtype=bool)
            for name, plane in planes.items():
                differs |= plane != self.sent[name][window]
            box = _bounding_box(differs)
            if box.empty:
                continue
            inner = (slice(box.row0, box.row1), slice(box.col0, box.col1))
            changed = Rect(
                rect.row0 + box.row0,
                rect.row0 + box.row1,
                rect.col0 + box.col0,
                rect.col0 + box.col1,
            )
            sent_window = (slice(changed.row0, changed.row1), slice(changed.col0, changed.col1))
            patch = {name: plane[inner].copy() for name, plane in planes.items()}
            for name, cells in patch.items():
                self.sent[name][sent_window] = cells
            changes.append((changed, patch))
        self.pending = pending
        return changes

    def layers_copy(self) -> Layers:
        """The layers as they are now, in a copy that may be read while the view changes.

        The view keeps one copy and patches only the cells changed since the last call, so
        a call costs the change, not the grid. The copy is the caller's until the next call,
        which overwrites it.
        """
        if self._copy is None:
            self._copy = Layers(self.geometry)
            copy_window(self.layers, self._copy, whole(self.geometry))
        else:
            for rect in disjoint(self._uncopied):
                copy_window(self.layers, self._copy, rect)
        self._uncopied = []
        return self._copy

    def bands(self, rows_per_band: int) -> list[tuple[int, Planes]]:
        """What was sent, as row bands of at most `rows_per_band` rows: (row0, planes)."""
        height = self.geometry.height
        return [
            (row0, {name: plane[row0 : row0 + rows_per_band] for name, plane in self.sent.items()})
            for row0 in range(0, height, rows_per_band)
        ]

    def _apply_pending(self, fusion: Fusion) -> Rect:
        """Apply the fusion's pending pose to the view (`Fusion.flush_into`); its cells."""
        changed, looks = fusion.flush_into(self.layers)
        self.source_looks = looks.source_looks
        self.corroboration = looks.corroboration
        return changed


def whole(geometry: GridGeometry) -> Rect:
    """The rectangle of every cell of a grid."""
    return Rect(0, geometry.height, 0, geometry.width)


def copy_window(source: Layers, target: Layers, rect: Rect) -> None:
    """Copy one rectangle of every layer from `source` to `target` (same grid)."""
    if rect.empty:
        return
    window = (slice(rect.row0, rect.row1), slice(rect.col0, rect.col1))
    for name in _LAYER_ARRAYS:
        getattr(target, name)[window] = getattr(source, name)[window]


def window_layers(layers: Layers, rect: Rect) -> Layers:
    """A copy of one rectangle of the layers, on a grid of its own."""
    grid = layers.geometry
    geometry = GridGeometry(
        grid.origin_x_m + rect.col0 * grid.cell_m,
        grid.origin_y_m + rect.row0 * grid.cell_m,
        grid.cell_m,
        rect.col1 - rect.col0,
        rect.row1 - rect.row0,
    )
    part = Layers(geometry)
    window = (slice(rect.row0, rect.row1), slice(rect.col0, rect.col1))
    for name in _LAYER_ARRAYS:
        getattr(part, name)[...] = getattr(layers, name)[window]
    return part


def disjoint(rects: Iterable[Rect]) -> list[Rect]:
    """The non-empty rectangles, overlapping ones joined, until none overlap."""
    merged: list[Rect] = []
    for rect in rects:
        if rect.empty:
            continue
        while True:
            overlapping = [other for other in merged if _overlap(rect, other)]
            if not overlapping:
                break
            for other in overlapping:
                merged.remove(other)
                rect = rect.union(other)
        merged.append(rect)
    return merged


def _overlap(a: Rect, b: Rect) -> bool:
    return a.row0 < b.row1 and b.row0 < a.row1 and a.col0 < b.col1 and b.col0 < a.col1


def _bounding_box(mask: npt.NDArray[np.bool_]) -> Rect:
    """The smallest rectangle holding every true cell of `mask` (EMPTY_RECT if none)."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return EMPTY_RECT
    cols = np.flatnonzero(mask.any(axis=0))
    return Rect(int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1)
