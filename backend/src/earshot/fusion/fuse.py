"""Fusing measurements into the layers, in log order, one pose at a time.

Consecutive readings of one robot from one pose share a footprint, so they are composed
first and applied to the cells in one pass. The composition is exact: a clamped
addition x ↦ clip(x + d, lo, hi) followed by another is again a clamped addition, so the
readings of a pose fold into one (sum, low, high) per table entry and every cell ends
exactly where reading-by-reading updates would have left it. Models that count a pose
as one look (`SensorModel.pose_mean`) apply the change of the pose's one reading
(`measurement.pose_reading`) instead, looking past the lags the robot's own noise holds
(`egonoise.EgoNoiseTracker`).
A pose a few centimetres from its robot's last, facing as it did (a listening drive's
next window), hears the places around as the last did, the room's echoes from the same
bearings: for pose models its change weighs as much of a new look as it moved or
turned (`look_weight`), so that 20 windows of a drive are not 20 looks against a source
that three stops heard. The touch count grows by one per pose (readings from one place
are one look, not independent evidence), and the true-triangulation flag compares
world sector IDs across poses, as the paper's does (with a gap of
`triangulation_sector_gap` sectors: 1 is the paper's rule; 2, the default, keeps
neighbouring sectors of nearly the same bearing from counting as two looks).

Within `Fusion.pipelined` (as `add_all` does), a pose's change is applied to the cells by
a thread of its own while the next pose is composed: the compiled kernel runs without
the GIL, so the Python that composes a pose and the kernel that applies the last
overlap; the poses are applied in log order, and the layers end bit for bit as on one
thread.
"""

from __future__ import annotations

import functools
import math
import queue
import threading
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.corroboration import Corroboration, PoseEvidence
from earshot.fusion.egonoise import EgoFinding, EgoNoiseTracker, without_lags
from earshot.fusion.footprint import Footprint, LagTable, axis_step, footprint, lag_table
from earshot.fusion.grid import EMPTY_RECT, GridGeometry, Layers, Rect, bounding
from earshot.fusion.kernel import apply_pose, compose_reading
from earshot.fusion.measurement import Measurement, pose_reading
from earshot.fusion.sensor_models import SENSOR_MODELS, Change
from earshot.params import Parameters

GroupKey = tuple[str, int, int, int, float, float, float]

NEW_LOOK_M = 0.3
"""A pose this far from its robot's last is a new look (`look_weight`).

A place 3 m away (within the default reliable range, 5 m) changes bearing by 0.1 rad
as the pair moves 0.3 m, about the default world sector's 7.5°. In 100 rooms with
noisy robots listening on drives (a window every 0.25 s, 5-10 cm apart), 45 sources found
in 80 candidates against 43 in 87 with every pose a whole look (1 m: 44 in 79)."""

NEW_LOOK_TURN_RAD = math.radians(3.75)
"""A pose turned this far from its robot's last is a new look (`look_weight`).

Its mirrored bearings turn by twice as much, a default world sector (7.5°)."""

_NO_VALUES = np.zeros(0, dtype=np.float32)
_NO_FLAGS = np.zeros(0, dtype=np.uint8)


@dataclass
class _PoseGroup:
    """Readings from one pose, composed: cell ↦ clip(cell + total, low, high) per entry."""

    key: GroupKey
    robot: str
    pair: PairGeometry
    """The robot's and the pair of the pose's first reading."""
    footprint: Footprint
    table: LagTable
    readings: int = 0
    total: npt.NDArray[np.float32] = field(default_factory=lambda: _NO_VALUES)
    """The first reading's delta, which further readings compose into."""
    flags: npt.NDArray[np.uint8] = field(default_factory=lambda: _NO_FLAGS)
    """Per entry, `COVERED` and, once a reading hits it, `HIT` (see `footprint.HIT`):
    the first reading's flags, replaced (never written) at each further reading."""
    low: npt.NDArray[np.float32] = field(default_factory=lambda: _NO_VALUES)
    """Made at the second reading: one reading's bounds are the model's own."""
    high: npt.NDArray[np.float32] = field(default_factory=lambda: _NO_VALUES)
    pending: list[Measurement] = field(default_factory=list)
    weight: float = 1.0
    """How much of a new look the pose is (`look_weight`); pose models weigh its change by it."""

    def composed_so_far(self) -> _PoseGroup:
        """A copy of the pose in progress, to compose more into without changing this one."""
        return replace(
            self,
            total=self.total.copy(),
            low=self.low.copy(),
            high=self.high.copy(),
        )


@dataclass(frozen=True)
class Looks:
    """The looks of a map as it stood at one moment, and its robots' ego lags then.

    A fusion's list of looks only grows: the moment's looks are its first `count`, then
    `pending` (the look of a pose the fusion itself has not applied yet, if it is one).
    """

    fused: list[Measurement]
    count: int
    pending: tuple[Measurement, ...]
    ego_lags: dict[str, tuple[float, ...]]
    """Each robot's ego lags found by then (`EgoNoiseTracker.known`)."""
    tolerance_samples: float
    evidence: PoseEvidence
    """The fusion's pose readings: the moment's are its first `evidence_count`, then
    `pending_reading` (the reading of the pose not applied yet, look or not)."""
    evidence_count: int
    pending_reading: tuple[Measurement, ...]

    def source_looks(self) -> list[Measurement]:
        """The looks, less their bearings at their robots' ego lags (`Fusion.source_looks`)."""
        looks = [*self.fused[: self.count], *self.pending]
        return [
            without_lags(look, self.ego_lags.get(look.robot, ()), self.tolerance_samples)
            for look in looks
        ]

    def corroboration(self, x_m: float, y_m: float) -> Corroboration:
        """Of the moment's poses that cover the place, how many heard a source there."""
        return self.evidence.corroboration(
            x_m, y_m, self.evidence_count, self.pending_reading, self.ego_lags
        )


@dataclass
class FusionCounts:
    """How many measurements changed the map, said nothing reliable, or fell off the grid."""

    fused: int = 0
    ignored: int = 0
    off_grid: int = 0
    poses: int = 0
    robots: set[str] = field(default_factory=set)


class Fusion:
    """A map being built from measurements, in the order of the measurement log."""

    def __init__(self, grid: GridGeometry, params: Parameters) -> None:
        """An empty map on `grid`, fused with the sensor model the parameters name."""
        self.params = params
        self.model = SENSOR_MODELS[params.sensor_model]
        self.layers = Layers(grid)
        self.counts = FusionCounts()
        self._low, self._high = self.model.bounds(params)
        self._bounds = np.float32(self._low), np.float32(self._high)
        self._gap = params.triangulation_sector_gap
        self._group: _PoseGroup | None = None
        self.ego_noise = EgoNoiseTracker(params)
        self.looks: list[Measurement] = []
        """The readings that put a source on the map (pose readings for pose models)."""
        self.pose_evidence = PoseEvidence(params)
        """Every pose reading (for pose models), to corroborate candidates with."""
        self._applier: _PoseApplier | None = None
        self._last_poses: dict[str, tuple[PairGeometry, float]] = {}
        """Each robot's last pose's pair and weight (`look_weight`), to weigh its next
        (pose models only: the paper's weighs every pose whole)."""

    def add(self, measurement: Measurement) -> Rect:
        """Take one measurement; returns the cells changed by the pose it closed, if any."""
        group = self._group
        changed = EMPTY_RECT
        # The pose's first pair again (a robot standing still) is the pose's key again.
        if group is None or not (
            measurement.pair == group.pair and measurement.robot == group.robot
        ):
            key = _group_key(measurement, self.layers.geometry)
            if group is None or group.key != key:
                changed = self.flush()
                # The key holds what the table depends on: the pose's readings share it.
                table = lag_table(
                    measurement.pair,
                    self.params.sector_width_rad,
                    self.params.focus_half_angle_rad,
                    self.params.reliable_range_m,
                )
                group = self._group = self._open_group(key, measurement, table)
        if self.model.pose_mean:
            group.pending.append(measurement)
            return changed
        self._compose(measurement)
        return changed

    def _compose(self, measurement: Measurement) -> None:
        """Fold one reading's change into the pose in progress."""
        assert self._group is not None
        change = self._fold(self._group, measurement)
        if change is None:
            self.counts.ignored += 1
            return
        if _is_look(measurement, change):
            self.looks.append(measurement)
        self.counts.fused += 1
        self.counts.robots.add(measurement.robot)

    def _fold(self, group: _PoseGroup, measurement: Measurement) -> Change | None:
        """Fold one reading's change into `group`; returns it (None: it says nothing)."""
        change = self.model.change(measurement, group.table, self.params)
        if change is None:
            return None
        if group.weight < 1.0:
            weighed = change.delta * np.float32(group.weight) + np.float32(0.0)  # no -0
            change = replace(change, delta=weighed)
        if group.readings == 0:
            # The pose's total, 0 + delta, is the first reading's delta (a change holds no -0).
            group.total, group.flags = change.delta, change.flags
        else:
            if group.readings == 1:
                # A second reading: the bounds, till now the model's own, become per entry.
                group.low, group.high = np.empty_like(group.total), np.empty_like(group.total)
            compose_reading(
                group.total, group.low, group.high, change.delta, self._bounds, group.readings == 1
            )
            group.flags = group.flags | change.flags
        group.readings += 1
        return change

    def source_looks(self) -> list[Measurement]:
        """The looks, less their bearings at their robots' ego-noise lags found so far.

        What explaining away (`candidates.explain_away`) weighs regions by: a robot's
        first poses are heard before its ego-noise is known, and their bearings along
        it explain no source.
        """
        return self._looks_now((), self.ego_noise.known()).source_looks()

    def corroboration(self, x_m: float, y_m: float) -> Corroboration:
        """Of the poses fused so far that cover the place, how many heard a source there."""
        return self.pose_evidence.corroboration(
            x_m, y_m, len(self.pose_evidence), ego_lags=self.ego_noise.known()
        )

    def add_all(self, measurements: Iterable[Measurement]) -> Rect:
        """Take measurements in order and apply the last pose; returns every changed cell."""
        changed = []
        with self.pipelined():
            for measurement in measurements:
                rect = self.add(measurement)
                if rect is not EMPTY_RECT:  # most readings close no pose
                    changed.append(rect)
            changed.append(self.flush())
        return bounding(changed)

    @contextmanager
    def pipelined(self) -> Iterator[None]:
        """Within the block, poses are applied to the layers by a thread of their own.

        Composing a pose (its reading, ego noise, zone and footprint) is Python; applying
        it is the compiled kernel, which runs without the GIL: the two overlap, the next
        pose composed while the last is applied, in order. The layers are complete when
        the block ends; until then nothing may read them.
        """
        if self._applier is not None:
            yield
            return
        self._applier = _PoseApplier()
        try:
            yield
        finally:
            applier, self._applier = self._applier, None
            applier.close()

    def flush(self) -> Rect:
        """Apply the readings of the pose in progress; returns the cells it changed."""
        if self._group is not None and self._group.pending:
            reading, _ = self._pose_reading(self._group.pending, self.ego_noise.update)
            self.pose_evidence.add(reading)
            self._compose(reading)
        group, self._group = self._group, None
        if group is None or group.readings == 0 or group.footprint.rect.empty:
            if group is not None and group.readings and group.footprint.rect.empty:
                self.counts.off_grid += group.readings
            return EMPTY_RECT
        self.counts.poses += 1
        return self._apply(group, self.layers)

    def flush_into(self, layers: Layers) -> tuple[Rect, Looks]:
        """Apply the pose in progress to `layers` as `flush` would; the fusion stays as it is.

        `layers` hold this fusion's layers (at the pose's cells at least), and end as this
        fusion's would after a flush. Returns the cells changed and the looks of the
        flushed map, the pose's own among them if it is one.
        """
        group = self._group
        look: tuple[Measurement, ...] = ()
        pending_reading: tuple[Measurement, ...] = ()
        ego_lags = self.ego_noise.known()
        if group is not None and group.pending:
            reading, finding = self._pose_reading(group.pending, self.ego_noise.would_find)
            pending_reading = (reading,)
            ego_lags = finding.known
            group = group.composed_so_far()
            change = self._fold(group, reading)
            if change is not None and _is_look(reading, change):
                look = (reading,)
        looks = self._looks_now(look, ego_lags, pending_reading)
        if group is None or group.readings == 0 or group.footprint.rect.empty:
            return EMPTY_RECT, looks
        return self._apply(group, layers), looks

    def _pose_reading(
        self,
        readings: list[Measurement],
        find_ego: Callable[[Measurement], EgoFinding],
    ) -> tuple[Measurement, EgoFinding]:
        """The pose's one reading, looking past the ego lags `find_ego` finds in it."""
        reading = pose_reading(readings, self.params)
        finding = find_ego(reading)
        if finding.lags:
            reading = pose_reading(readings, self.params, finding.lags)
        return reading, finding

    def _apply(self, group: _PoseGroup, layers: Layers) -> Rect:
        """Apply a composed pose to the cells of its footprint in `layers`."""
        cells = group.footprint
        square = cells.square
        rect = cells.rect
        application = functools.partial(
            apply_pose,
            layers.value,
            layers.touches,
            layers.sector_id,
            layers.triangulated,
            layers.hits,
            (rect.row0, rect.row1, rect.col0, rect.col1),
            cells.square_origin,
            square.in_range_columns,
            cells.turn_entry,
            square.direction_range,
            square.world_sector,
            group.total,
            self._bounds,
            group.low,
            group.high,
            group.flags,
            group.table.world_sectors,
            self._gap,
        )
        if self._applier is not None and layers is self.layers:
            self._applier.submit(application)
        else:
            application()
        return rect

    def _looks_now(
        self,
        pending: tuple[Measurement, ...],
        ego_lags: dict[str, tuple[float, ...]],
        pending_reading: tuple[Measurement, ...] = (),
    ) -> Looks:
        return Looks(
            self.looks,
            len(self.looks),
            pending,
            ego_lags,
            self.params.ego_lag_tolerance_samples,
            self.pose_evidence,
            len(self.pose_evidence),
            pending_reading,
        )

    def _open_group(self, key: GroupKey, measurement: Measurement, table: LagTable) -> _PoseGroup:
        _, row, col, steps, *_ = key
        weight = 1.0
        if self.model.pose_mean:
            last = self._last_poses.get(measurement.robot)
            if last is not None and last[0] == measurement.pair:
                weight = last[1]  # the robot's last pose again, split by another robot's
            elif last is not None:
                weight = look_weight(last[0], measurement.pair)
            self._last_poses[measurement.robot] = (measurement.pair, weight)
        return _PoseGroup(
            key=key,
            robot=measurement.robot,
            pair=measurement.pair,
            footprint=footprint(
                (row, col), steps, table, self.layers.geometry, self.params.reliable_range_m
            ),
            table=table,
            weight=weight,
        )


def look_weight(last: PairGeometry, pair: PairGeometry) -> float:
    """How much of a new look a pose of `pair` is after its robot's last pose, of `last`.

    As far as the pair moved over `NEW_LOOK_M`, or turned over `NEW_LOOK_TURN_RAD`,
    whichever is more, up to 1: a pose where the last stood, facing as it did, hears
    what it heard. A straight drive's poses so weigh its length over `NEW_LOOK_M`,
    however many windows it holds. (A pose whose readings another robot's split, the
    same pair again, keeps its weight in each part: see `Fusion._open_group`.)
    """
    moved_m = math.dist(last.center_m, pair.center_m)
    turned_rad = abs(math.remainder(pair.axis_rad - last.axis_rad, math.tau))
    return min(1.0, max(moved_m / NEW_LOOK_M, turned_rad / NEW_LOOK_TURN_RAD))


APPLIER_QUEUE_POSES = 4
"""Poses composed ahead of the one being applied, at most: each holds its change per table
entry, so a composer faster than the kernel waits rather than piling them up."""


class _PoseApplier:
    """A thread applying poses' kernel calls in the order they are submitted."""

    def __init__(self) -> None:
        self._calls: queue.Queue[Callable[[], None] | None] = queue.Queue(APPLIER_QUEUE_POSES)
        self._failure: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="pose-applier", daemon=True)
        self._thread.start()

    def submit(self, application: Callable[[], None]) -> None:
        """Call `application` (a pose's kernel call) after every one submitted before it."""
        self._calls.put(application)

    def close(self) -> None:
        """Wait for every submitted call; raise what one of them raised."""
        self._calls.put(None)
        self._thread.join()
        if self._failure is not None:
            raise self._failure

    def _run(self) -> None:
        while (application := self._calls.get()) is not None:
            if self._failure is None:
                try:
                    application()
                except BaseException as failure:  # re-raised by close()
                    self._failure = failure


def _is_look(measurement: Measurement, change: Change) -> bool:
    """Whether a reading puts a source on the map: it holds one, and hits some cell."""
    return measurement.detected and change.hits


def _group_key(measurement: Measurement, grid: GridGeometry) -> GroupKey:
    pair = measurement.pair
    row, col = grid.cell_of(*pair.center_m)
    return (
        measurement.robot,
        row,
        col,
        axis_step(pair.axis_rad),
        pair.spacing_m,
        pair.sample_rate_hz,
        pair.speed_of_sound_m_s,
    )


def fuse(measurements: Iterable[Measurement], grid: GridGeometry, params: Parameters) -> Fusion:
    """The map of a whole list of measurements: a function of them and the parameters."""
    fusion = Fusion(grid, params)
    fusion.add_all(measurements)
    return fusion


def warm_up() -> None:
    """Load (or compile) the compiled kernels now, for every sensor model's use of them.

    numba compiles a kernel at its first call, or loads it from its cache: a pause of
    0.3 to 1 s that a station takes before it serves rather than at a robot's first
    batch. A tiny mission on a small grid, heard and quiet, takes every path.
    """
    grid = GridGeometry(-1.0, -1.0, 0.05, 40, 40)
    pair = PairGeometry(0.2, 0.0, (0.0, 0.0), 48000.0, 343.0)
    lags = np.arange(-pair.max_integer_lag, pair.max_integer_lag + 1)
    lobe = np.maximum(0.0, 10.0 - 4.0 * np.abs(lags)).astype(np.float32)
    heard = Measurement("warm-up", 0.0, pair, -20.0, lobe, 1.0, (0.0,), (10.0,))
    quiet = Measurement("warm-up", 0.1, pair, -160.0, np.zeros_like(lobe), 1.0, (), ())
    for name in SENSOR_MODELS:
        params = Parameters(sensor_model=name, reliable_range_m=0.5)
        fuse([heard, quiet, heard], grid, params)
