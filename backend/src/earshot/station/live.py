"""One live session: it owns the session's map and pushes its changes to the consoles.

Measurements are facts, the map is a view: every accepted measurement is stored, then
fused, then the changed cells are pushed. Everything the map shows is a function of the
stored log, the session's last parameters and its LADAR map, so the same code builds it
on a restart, after a parameter change and after the grid grows (`refuse`). The ids of
its candidates are published to the store as they change, so that a restart gives each
region the id the consoles knew it by. An observation batch that came before its robot's
poses reached it is kept in the store until a pose batch does, and then replaced by its
measurements; a restart takes the waiting batches back and releases those the stored
poses reach.

Threads: requests (FastAPI's worker threads) ingest under the session's lock; one worker
thread per session re-fuses the whole log off the event loop, coalescing rapid changes
(the newest request wins, a running re-fuse is abandoned for a newer one), and refreshes
the candidates at most every `candidate_refresh_s`. Neither holds the lock while it
computes: a re-fuse builds the new map, its view and its candidates, then under the lock
catches up with the measurements that came meanwhile and installs them (a change of
candidate parameters alone keeps the map, gives it a view of the new candidate cells and
refreshes its candidates at once: an operator tuning a threshold waits for one refresh,
not for the whole log); a refresh copies
what finding the candidates reads under the lock, finds them without it, and places them
under it again, unless a re-fuse replaced the map meanwhile (they are dropped). Ingest
meanwhile is fine: the candidates are then one refresh behind the map, which
`candidate_refresh_s` allows anyway. Refreshes take turns (`_refreshing`, taken before
the lock, never under it), and so does whatever asks the hearing index. Consoles only
ever have messages offered to them (`Console.offer`): fusion never waits for a browser.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import MicPositions, PairGeometry
from earshot.export.victims import Victim
from earshot.fusion.candidates import Hearing, HearingIndex, Region, find_regions, same_map
from earshot.fusion.corroboration import Corroboration
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry, Layers
from earshot.fusion.measurement import Measurement, join_poses
from earshot.fusion.sensor_models import SENSOR_MODELS
from earshot.maps import OccupancyMap
from earshot.params import Parameters
from earshot.poses import PoseTable
from earshot.replay import mission_grid
from earshot.station import frames
from earshot.station.consoles import Console, Message
from earshot.station.errors import ConflictError, InvalidError, NotFoundError, TooBusyError
from earshot.station.ladar import occupancy_of
from earshot.station.settings import StationSettings
from earshot.station.trails import trail
from earshot.station.victim_book import Placed, VictimBook, fold, victim_of
from earshot.station.view import MapView
from earshot.station.wire import (
    BatchReceipt,
    DecisionMessage,
    FusionState,
    GridOut,
    HelloMessage,
    LadarMapOut,
    MapMessage,
    ParametersMessage,
    PoseOut,
    RaysMessage,
    RobotMessage,
    RobotOut,
    SessionOut,
    SnapshotMessage,
    VictimsMessage,
)
from earshot.store import DecisionKind, LadarMap, ParameterChange, SessionRecord, Store, StoreError

log = logging.getLogger(__name__)

GRID_CHUNK_M = 5.0
"""Without a LADAR map the grid covers every pose plus the reliable range, its edges on
multiples of this: it grows (a re-fuse) only when a robot reaches a new 5 m block."""

REFUSE_CHUNK = 2048
"""A re-fuse checks for a newer request this often (measurements)."""

MAX_LAG_SAMPLES = 1e6
"""A pair whose largest lag (spacing × rate / speed of sound) passes this is refused: its
evidence could not be sent, and an unbounded one overflows; so is one whose lag underflows
to 0 (microphones a few hundred orders of magnitude apart)."""


@dataclass(frozen=True)
class _Target:
    """What the map must be fused with: request `generation`, parameters, LADAR map."""

    generation: int
    params: Parameters
    ladar: OccupancyMap | None


@dataclass(frozen=True)
class _ObservationBatch:
    """An observation batch with its robot's pair; it waits while its poses do not reach it."""

    seq: int
    observations: Sequence[Observation]
    geometry: PairGeometry

    @property
    def latest_t_s(self) -> float:
        """The time of its last window (robot clock, s)."""
        return max(observation.t_s for observation in self.observations)


@dataclass
class _Bounds:
    """The box of every measured pair centre, map frame."""

    x0_m: float = math.inf
    y0_m: float = math.inf
    x1_m: float = -math.inf
    y1_m: float = -math.inf

    def extend(self, measurements: Sequence[Measurement]) -> None:
        for measurement in measurements:
            self.include(*measurement.pair.center_m)

    def include(self, x_m: float, y_m: float) -> None:
        self.x0_m, self.x1_m = min(self.x0_m, x_m), max(self.x1_m, x_m)
        self.y0_m, self.y1_m = min(self.y0_m, y_m), max(self.y1_m, y_m)

    @property
    def empty(self) -> bool:
        return self.x0_m > self.x1_m


def live_grid(params: Parameters, ladar: OccupancyMap | None, bounds: _Bounds) -> GridGeometry:
    """The grid of a session: the LADAR map's, else the poses plus D on 5 m block edges."""
    if ladar is not None:
        return mission_grid([], params, ladar)
    if bounds.empty:
        x0_m = y0_m = x1_m = y1_m = 0.0
    else:
        x0_m, y0_m, x1_m, y1_m = bounds.x0_m, bounds.y0_m, bounds.x1_m, bounds.y1_m
    margin_m = params.reliable_range_m

    def down(value_m: float) -> float:
        return math.floor(value_m / GRID_CHUNK_M) * GRID_CHUNK_M

    def up(value_m: float) -> float:
        return math.ceil(value_m / GRID_CHUNK_M) * GRID_CHUNK_M

    return GridGeometry.spanning(
        down(x0_m - margin_m),
        down(y0_m - margin_m),
        up(x1_m + margin_m),
        up(y1_m + margin_m),
        params.cell_m,
    )


@dataclass
class _Candidates:
    """The latest candidate regions, who heard each, and the victims made of them."""

    regions: list[Region] = field(default_factory=list)
    heard: dict[Region, Hearing] = field(default_factory=dict)
    victims: list[Victim] = field(default_factory=list)
    dirty: bool = True
    refreshed_at: float = 0.0


@dataclass(frozen=True)
class _Sighting:
    """What finding a map's candidates reads, taken at one moment; then read without the lock.

    `layers` is the view's copy (`MapView.layers_copy`), `looks` its looks of that moment
    and `corroboration` who of its poses then heard a place, which stay as they were;
    `fresh` are the log's measurements the hearing index has not taken yet.
    """

    view: MapView
    version: int
    layers: Layers
    looks: Callable[[], list[Measurement]]
    corroboration: Callable[[float, float], Corroboration]
    hearing: HearingIndex
    fresh: list[Measurement]


@dataclass(frozen=True)
class _Found:
    """A sighting's candidate regions, most confident first, and who heard each."""

    sighting: _Sighting
    regions: list[Region]
    heard: dict[Region, Hearing]


def _sighting(view: MapView, hearing: HearingIndex, log: list[Measurement]) -> _Sighting:
    """What finding the view's candidates reads, now (`log`: the whole log)."""
    return _Sighting(
        view,
        view.version,
        view.layers_copy(),
        view.source_looks,
        view.corroboration,
        hearing,
        log[hearing.seen :],
    )


def _find(sighting: _Sighting) -> _Found:
    """Find a sighting's candidate regions and who heard them; the lock need not be held."""
    regions = find_regions(
        sighting.layers, sighting.view.params, sighting.looks(), sighting.corroboration
    )
    sighting.hearing.add(sighting.fresh)
    heard = {region: sighting.hearing.hearing(region.x_m, region.y_m) for region in regions}
    return _Found(sighting, regions, heard)


class LiveSession:
    """A session's map, kept up to date as measurements, parameters and decisions arrive."""

    def __init__(self, store: Store, record: SessionRecord, settings: StationSettings) -> None:
        """Rebuild the session from the store (its whole log fused) and start its worker."""
        self._store = store
        self.record = record
        self.id = record.id
        self._settings = settings
        self._lock = threading.RLock()
        self._wake = threading.Condition(self._lock)
        self._closed = False
        self._log: list[Measurement] = store.measurements(self.id)
        self._bounds = _Bounds()
        self._bounds.extend(self._log)
        self._mics: dict[str, MicPositions] = {r.robot: r.mics_m for r in store.robots(self.id)}
        self._poses: dict[str, PoseTable] = {}
        for robot in self._mics:
            poses = store.poses(self.id, robot)
            if poses is not None:
                self._poses[robot] = poses
        self._waiting: dict[str, list[_ObservationBatch]] = {}
        for batch in store.waiting_batches(self.id):
            geometry = PairGeometry.from_mics(
                self._mics[batch.robot], batch.sample_rate_hz, batch.speed_of_sound_m_s
            )
            waiting = _ObservationBatch(batch.seq, batch.observations, geometry)
            self._waiting.setdefault(batch.robot, []).append(waiting)
        changes = store.parameter_changes(self.id)
        self._change: ParameterChange | None = changes[-1] if changes else None
        self._ladar: LadarMap | None = store.ladar_map(self.id)
        self._occupancy = None if self._ladar is None else occupancy_of(self._ladar)
        self._generation = 0
        params = self.parameters
        self._book = VictimBook(
            fold(store.decisions(self.id)),
            params.merge_radius_m,
            store.published_candidates(self.id),
        )
        self._consoles: set[Console] = set()
        self._seq = 0
        self._candidates = _Candidates()
        self._refreshing = threading.Lock()
        self._maps_fused = 0
        fusion = Fusion(live_grid(params, self._occupancy, self._bounds), params)
        with fusion.pipelined():
            for measurement in self._log:
                fusion.add(measurement)
        self._fused_generation = 0
        found = _find(_sighting(MapView(fusion, params), HearingIndex(params), self._log))
        with self._lock:
            self._install(fusion, _Target(0, params, self._occupancy), found)
            # the poses a station stopped before releasing may reach some
            for robot in list(self._waiting):
                self._release_waiting(robot)
        self._worker = threading.Thread(target=self._work, name=f"session-{self.id}", daemon=True)
        self._worker.start()

    # What the session is

    @property
    def parameters(self) -> Parameters:
        """The session's parameters: its last change, or the defaults."""
        return Parameters() if self._change is None else self._change.parameters

    @property
    def change(self) -> ParameterChange | None:
        """The last parameter change, if any."""
        return self._change

    @property
    def generation(self) -> int:
        """How many re-fuses were asked for (parameters, map, grid growth)."""
        return self._generation

    def info(self) -> SessionOut:
        """The session as GET /api/sessions/{id} shows it."""
        with self._lock:
            counts = self._fusion.counts
            return SessionOut(
                id=self.id,
                name=self.record.name,
                created_at=self.record.created_at,
                settings=self.record.settings,
                grid=_grid_out(self._view.geometry),
                fusion=FusionState(
                    measurements=len(self._log),
                    parameters_generation=self._generation,
                    fused_generation=self._fused_generation,
                    maps_fused=self._maps_fused,
                    poses_fused=counts.poses,
                    readings_fused=counts.fused,
                    readings_ignored=counts.ignored,
                    readings_off_grid=counts.off_grid,
                ),
            )

    def robots(self) -> list[RobotOut]:
        """Every robot with its batch counts and latest pose."""
        with self._lock:
            return [self._robot_out(robot) for robot in self._mics]

    def ladar_map(self) -> LadarMap | None:
        """The LADAR map as stored, if any."""
        return self._ladar

    def map_out(self) -> LadarMapOut | None:
        """The LADAR map's description, if the session has one."""
        with self._lock:
            if self._ladar is None or self._occupancy is None:
                return None
            rows, cols = self._occupancy.occupancy.shape
            return LadarMapOut(
                yaml_text=self._ladar.yaml_text,
                image_name=self._ladar.image_name,
                image_url=f"/api/sessions/{self.id}/map/image",
                loaded_at=self._ladar.loaded_at,
                resolution_m=self._occupancy.resolution_m,
                origin_m=self._occupancy.origin_m,
                width=cols,
                height=rows,
            )

    # Robots and their batches

    def register_robot(self, robot: str, mics_m: MicPositions) -> RobotOut:
        """Add a robot with its microphones (again with the same ones: nothing changes)."""
        with self._lock:
            try:
                self._store.register_robot(self.id, robot, mics_m)
            except StoreError as error:
                raise ConflictError(str(error)) from None
            self._mics[robot] = self._store.robot(self.id, robot).mics_m
            out = self._robot_out(robot)
            self._broadcast([RobotMessage(robot=out).model_dump_json()])
            return out

    def add_poses(self, robot: str, seq: int, poses: PoseTable) -> BatchReceipt:
        """Store a pose batch, then join and fuse the observations that waited for it."""
        with self._lock:
            self._require_robot(robot)
            reach = replace(self._bounds)
            for x_m, y_m in (
                (poses.x_m.min(), poses.y_m.min()),
                (poses.x_m.max(), poses.y_m.max()),
            ):
                reach.include(float(x_m), float(y_m))
            self._check_grid(self.parameters, self._occupancy, reach, "these poses")
            try:
                stored = self._store.append_poses(self.id, robot, seq, poses)
            except StoreError as error:
                raise ConflictError(str(error)) from None
            if not stored:
                return BatchReceipt(seq=seq, stored=True, duplicate=True)
            self._poses[robot] = _merged(self._poses.get(robot), poses)
            released = self._release_waiting(robot)
            self._broadcast([RobotMessage(robot=self._robot_out(robot)).model_dump_json()])
            return BatchReceipt(seq=seq, stored=True, duplicate=False, released=released)

    def add_observations(
        self,
        robot: str,
        seq: int,
        sample_rate_hz: float,
        speed_of_sound_m_s: float,
        observations: list[Observation],
    ) -> BatchReceipt:
        """Join an observation batch with the robot's poses, store it, fuse it.

        A batch whose last window is later than the robot's latest pose (or that comes
        behind such a batch) is stored as it came and waits (answered `waiting: true`)
        until a pose batch reaches it; batches become measurements in the order they
        arrived. TooBusyError when `max_waiting_batches` of the robot wait already.
        """
        with self._lock:
            self._require_robot(robot)
            geometry = PairGeometry.from_mics(self._mics[robot], sample_rate_hz, speed_of_sound_m_s)
            if not 0.0 < geometry.max_lag_samples <= MAX_LAG_SAMPLES:
                raise InvalidError(
                    f"robot {robot!r}'s pair at {sample_rate_hz:g} Hz and "
                    f"{speed_of_sound_m_s:g} m/s has a largest lag of "
                    f"{geometry.max_lag_samples:g} samples, not in (0, {MAX_LAG_SAMPLES:g}]"
                )
            for index, observation in enumerate(observations):
                if observation.evidence.shape != (geometry.lag_count,):
                    raise InvalidError(
                        f"observation {index}: evidence has {observation.evidence.size} values; "
                        f"robot {robot!r}'s pair at {sample_rate_hz:g} Hz has the "
                        f"{geometry.lag_count} lags -{geometry.max_integer_lag} … "
                        f"{geometry.max_integer_lag}"
                    )
                if not np.isfinite(observation.evidence).all():
                    raise InvalidError(f"observation {index}: evidence beyond float32's range")
            queue = self._waiting.setdefault(robot, [])
            if any(waiting.seq == seq for waiting in queue):
                return BatchReceipt(seq=seq, stored=True, duplicate=True, waiting=True)
            batch = _ObservationBatch(seq, observations, geometry)
            if not queue and self._posed(robot, batch.latest_t_s):
                return self._store_observations(robot, batch)
            if len(queue) >= self._settings.max_waiting_batches:
                raise TooBusyError(
                    f"robot {robot!r} has {len(queue)} observation batches waiting for "
                    "poses; send its poses first"
                )
            try:
                held = self._store.hold_observations(
                    self.id, robot, seq, sample_rate_hz, speed_of_sound_m_s, observations
                )
            except StoreError as error:
                raise ConflictError(str(error)) from None
            if not held:
                return BatchReceipt(seq=seq, stored=True, duplicate=True)
            queue.append(batch)
            self._broadcast([RobotMessage(robot=self._robot_out(robot)).model_dump_json()])
            return BatchReceipt(seq=seq, stored=True, duplicate=False, waiting=True)

    def _posed(self, robot: str, t_s: float) -> bool:
        poses = self._poses.get(robot)
        return poses is not None and t_s <= poses.span_s[1]

    def _release_waiting(self, robot: str) -> int:
        """Store and fuse the robot's waiting batches its poses now reach, in order.

        Each becomes its measurements and leaves the store's waiting batches in one
        transaction; one the store refuses as measurements is dropped (and logged).
        """
        queue = self._waiting.get(robot, [])
        released = 0
        while queue and self._posed(robot, queue[0].latest_t_s):
            waiting = queue.pop(0)
            joined = join_poses(robot, waiting.observations, self._poses[robot], waiting.geometry)
            try:
                self._store.release_observations(self.id, robot, waiting.seq, joined.measurements)
            except StoreError as error:
                log.warning(
                    "session %d robot %s batch %d dropped: %s", self.id, robot, waiting.seq, error
                )
                self._store.discard_observations(self.id, robot, waiting.seq)
            else:
                self._fuse_batch(robot, joined.measurements)
            released += 1
        return released

    def _store_observations(self, robot: str, batch: _ObservationBatch) -> BatchReceipt:
        """Join a batch its robot's poses reach, store its measurements, fuse them."""
        joined = join_poses(robot, batch.observations, self._poses[robot], batch.geometry)
        try:
            stored = self._store.append_measurements(self.id, robot, batch.seq, joined.measurements)
        except StoreError as error:
            raise ConflictError(str(error)) from None
        if not stored:
            return BatchReceipt(seq=batch.seq, stored=True, duplicate=True)
        self._fuse_batch(robot, joined.measurements)
        return BatchReceipt(
            seq=batch.seq,
            stored=True,
            duplicate=False,
            measurements=len(joined.measurements),
            unposed=joined.unposed,
        )

    def _fuse_batch(self, robot: str, measurements: list[Measurement]) -> None:
        """Fuse a robot's stored batch and push its status and its latest rays."""
        self._fuse_new(measurements)
        rays = _rays(robot, measurements)
        robot_message = RobotMessage(robot=self._robot_out(robot)).model_dump_json()
        self._broadcast([robot_message] + ([] if rays is None else [rays.model_dump_json()]))

    def _require_robot(self, robot: str) -> None:
        if robot not in self._mics:
            raise NotFoundError(
                f"no robot {robot!r} in session {self.id}: register it first "
                f"(PUT /api/sessions/{self.id}/robots/{robot})"
            )

    def _robot_out(self, robot: str) -> RobotOut:
        record = self._store.robot(self.id, robot)
        poses = self._poses.get(robot)
        last_pose = None
        if poses is not None:
            last_pose = PoseOut(
                t_s=float(poses.t_s[-1]),
                x_m=float(poses.x_m[-1]),
                y_m=float(poses.y_m[-1]),
                yaw_rad=float(poses.yaw_rad[-1]),
            )
        return RobotOut(
            robot=robot,
            mics_m=record.mics_m,
            last_seen_at=record.last_seen_at,
            batches=record.batches,
            missing_batches=record.missing_batches,
            waiting_batches=len(self._waiting.get(robot, [])),
            last_pose=last_pose,
        )

    # Fusion

    def _fuse_new(self, measurements: list[Measurement]) -> None:
        """Fuse stored measurements into the live map and push the changed cells."""
        self._log.extend(measurements)
        self._bounds.extend(measurements)
        closed = [rect for rect in map(self._fusion.add, measurements) if not rect.empty]
        changes = self._view.update(self._fusion, closed)
        messages: list[Message] = []
        for rect, planes in changes:
            self._seq += 1
            messages.append(frames.encode("delta", self._seq, rect.row0, rect.col0, planes))
        self._broadcast(messages)
        self._candidates.dirty = True
        wanted = live_grid(self.parameters, self._occupancy, self._bounds)
        if wanted != self._view.geometry and self._generation == self._fused_generation:
            self._generation += 1
        self._wake.notify_all()

    def _install(self, fusion: Fusion, target: _Target, found: _Found) -> None:
        """Make a freshly fused map the live one and send every console a snapshot.

        `found` are the candidates of its view (`found.sighting.view`), which follows
        `fusion`; the snapshot carries their victims.
        """
        self._fusion = fusion
        self._maps_fused += 1
        self._fused_params = target.params
        self._fused_generation = target.generation
        self._view = found.sighting.view
        self._hearing = found.sighting.hearing
        self._use(found)
        self._send_snapshots()

    def _send_snapshots(self) -> None:
        """Send every console a snapshot of the live map (after it was replaced or retuned)."""
        self._seq += 1
        snapshot = self._snapshot_messages()
        for console in self._consoles:
            console.reset(snapshot)

    def _target(self) -> _Target:
        return _Target(self._generation, self.parameters, self._occupancy)

    def _work(self) -> None:
        """The worker: re-fuse when asked, refresh candidates when due; until closed."""
        while True:
            with self._lock:
                while not self._closed and not self._due():
                    self._wake.wait(timeout=self._wait_s())
                if self._closed:
                    return
                refuse = self._generation != self._fused_generation
            try:
                if refuse:
                    time.sleep(self._settings.refuse_settle_s)
                    self._refuse()
                else:
                    self.refresh_candidates()
            except Exception:  # the worker must outlive one bad re-fuse; the error is logged
                log.exception("session %d: worker failed", self.id)
                time.sleep(0.5)

    def _due(self) -> bool:
        if self._generation != self._fused_generation:
            return True
        return self._candidates.dirty and self._wait_s() <= 0.0

    def _wait_s(self) -> float:
        if not self._candidates.dirty:
            return 1.0
        since = time.monotonic() - self._candidates.refreshed_at
        return max(0.0, self._settings.candidate_refresh_s - since)

    def _refuse(self) -> None:
        """Re-fuse the whole log for the latest request, then catch up and install.

        The map, its view and its candidates are made without the lock; under it the
        measurements that came meanwhile are fused into the map and its view (the
        candidates are then of the map before them, and refreshed as after any ingest).
        A request that changes candidate parameters only keeps the map (`_retune`).
        """
        while True:
            with self._lock:
                target = self._target()
                if target.generation == self._fused_generation:
                    return
                retuned = self._keeps_map(target)
                if retuned:
                    self._retune(target)
                else:
                    log_now = self._log[:]
                    bounds = replace(self._bounds)
            if retuned:
                # Its candidates, found as a refresh finds them; then every console's snapshot.
                self.refresh_candidates()
                with self._lock:
                    self._send_snapshots()
                continue
            fusion = Fusion(live_grid(target.params, target.ladar, bounds), target.params)
            with fusion.pipelined():
                for start in range(0, len(log_now), REFUSE_CHUNK):
                    if self._generation != target.generation:
                        break
                    for measurement in log_now[start : start + REFUSE_CHUNK]:
                        fusion.add(measurement)
            if self._generation != target.generation:
                continue
            view = MapView(fusion, target.params)
            found = _find(_sighting(view, HearingIndex(target.params), log_now))
            with self._lock:
                if self._generation != target.generation:
                    continue
                caught_up = self._log[len(log_now) :]
                if caught_up:  # no deltas: the consoles get the installed map's snapshot
                    closed = [rect for rect in map(fusion.add, caught_up) if not rect.empty]
                    view.update(fusion, closed)
                wanted = live_grid(target.params, target.ladar, self._bounds)
                if wanted != fusion.layers.geometry:
                    continue
                self._install(fusion, target, found)
                return

    def _keeps_map(self, target: _Target) -> bool:
        """Whether the live map is `target`'s: only candidate parameters changed, same grid."""
        return same_map(self._fused_params, target.params) and (
            live_grid(target.params, target.ladar, self._bounds) == self._fusion.layers.geometry
        )

    def _retune(self, target: _Target) -> None:
        """Give the live fusion a view of `target`'s candidate cells; its candidates are due.

        Only candidate parameters changed (`candidates.same_map`): every cell, look and
        pose reading stays, and what an operator tuning a threshold waits for is one
        refresh of the candidates, not a re-fuse. Ingest goes on into the new view.
        """
        self._fused_params = target.params
        self._fused_generation = target.generation
        self._view = MapView(self._fusion, target.params)
        self._candidates.dirty = True

    # Candidates and victims

    def refresh_candidates(self) -> None:
        """Find the candidate regions of the view again if it changed; push changed victims.

        They are found without the session's lock (see the module's docstring), so that
        ingest goes on meanwhile; a refresh running already is waited for.
        """
        with self._refreshing:
            self._refresh()

    def _refresh(self) -> None:
        """`refresh_candidates`, with `_refreshing` held and the lock not."""
        with self._lock:
            if not self._candidates.dirty:
                return
            sighting = _sighting(self._view, self._hearing, self._log)
        found = _find(sighting)
        with self._lock:
            self._use(found)

    def _use(self, found: _Found) -> None:
        """Make found candidates the session's, unless a re-fuse replaced their map meanwhile.

        A re-fuse installs candidates of its own map, so dropped ones leave nothing behind.
        """
        sighting = found.sighting
        if sighting.view is not self._view:
            return
        self._candidates.regions = found.regions
        self._candidates.heard = found.heard
        self._candidates.dirty = sighting.version != self._view.version
        self._candidates.refreshed_at = time.monotonic()
        self._place()

    def _place(self) -> None:
        """Give the regions victim ids, publish them, and push the victims when they changed."""
        placed = self._book.place(self._candidates.regions, self._fused_params.merge_radius_m)
        listed = self._book.unpublished()
        if listed is not None:
            try:
                self._store.publish_candidates(self.id, listed)
            except StoreError as error:  # the victims are still listed; the next place retries
                log.warning("session %d: candidate ids not stored: %s", self.id, error)
            else:
                self._book.published(listed)
        victims = [victim_of(p, self._heard(p)) for p in placed]
        if victims != self._candidates.victims:
            self._candidates.victims = victims
            self._broadcast([VictimsMessage(victims=victims).model_dump_json()])

    def _heard(self, placed: Placed) -> Hearing:
        """Who heard a placed victim: its region's hearing, else the index's at its anchor."""
        if placed.region is not None:
            return self._candidates.heard[placed.region]
        assert placed.judgement is not None
        return self._hearing.hearing(placed.judgement.x_m, placed.judgement.y_m)

    def victims(self) -> list[Victim]:
        """Every victim, by id, of the map as it is now (refreshed first if it changed)."""
        self.refresh_candidates()
        with self._lock:
            return list(self._candidates.victims)

    def decide(
        self, victim_id: int, kind: DecisionKind, payload: dict[str, object], who: str
    ) -> Victim:
        """Store the operator's decision about a listed victim; returns the victim after it.

        NotFoundError for a victim not listed; ConflictError for an undo of a victim with
        no confirm or reject to undo.
        """
        with self._refreshing:  # the victims of the map as it is now
            self._refresh()
            with self._lock:
                current = {victim.id: victim for victim in self._candidates.victims}
                if victim_id not in current:
                    raise NotFoundError(f"no victim {victim_id} in session {self.id}")
                if kind == "undo" and not self._book.undoable(victim_id):
                    raise ConflictError(
                        f"victim {victim_id} of session {self.id} has no confirm or reject to undo"
                    )
                victim = current[victim_id]
                return self._record(
                    victim_id, kind, {"x_m": victim.x_m, "y_m": victim.y_m, **payload}, who
                )

    def add_victim(self, x_m: float, y_m: float, notes: str, who: str) -> Victim:
        """Add a victim the operator saw at (x_m, y_m): confirmed, with a new id; returns it.

        InvalidError when the place is off the session's grid.
        """
        with self._refreshing, self._lock:  # `_record` asks the hearing index
            grid = self._view.geometry
            x1_m = grid.origin_x_m + grid.width * grid.cell_m
            y1_m = grid.origin_y_m + grid.height * grid.cell_m
            if not (grid.origin_x_m <= x_m <= x1_m and grid.origin_y_m <= y_m <= y1_m):
                raise InvalidError(
                    f"({x_m:g}, {y_m:g}) m is off session {self.id}'s grid, which spans "
                    f"x {grid.origin_x_m:g} … {x1_m:g} m and y {grid.origin_y_m:g} … {y1_m:g} m"
                )
            payload: dict[str, object] = {"x_m": x_m, "y_m": y_m, "notes": notes}
            return self._record(self._book.new_id(), "manual_add", payload, who)

    def _record(
        self, victim_id: int, kind: DecisionKind, payload: dict[str, object], who: str
    ) -> Victim:
        """Store a decision, fold it in, push it and the victims; returns the victim after it.

        With `_refreshing` and the lock held.
        """
        try:
            decision = self._store.record_decision(self.id, victim_id, who, kind, payload)
        except StoreError as error:
            raise InvalidError(str(error)) from None
        self._book.record(decision)
        self._broadcast(
            [
                DecisionMessage(
                    victim_id=victim_id,
                    kind=kind,
                    who=who,
                    decided_at=decision.decided_at,
                    payload=decision.payload,
                ).model_dump_json()
            ]
        )
        self._place()
        return next(v for v in self._candidates.victims if v.id == victim_id)

    # Parameters and the LADAR map

    def change_parameters(self, params: Parameters, who: str) -> ParameterChange:
        """Store the new parameters and re-fuse the session with them (in the background)."""
        with self._lock:
            self._check_grid(params, self._occupancy, self._bounds, "these parameters")
            try:
                change = self._store.change_parameters(self.id, params, who)
            except StoreError as error:
                raise InvalidError(str(error)) from None
            self._change = change
            self._generation += 1
            self._broadcast(
                [
                    ParametersMessage(
                        parameters=params.model_dump(mode="json"),
                        changed_at=change.changed_at,
                        who=who,
                        generation=self._generation,
                    ).model_dump_json()
                ]
            )
            self._wake.notify_all()
            return change

    def load_map(
        self, yaml_text: str, image_name: str, image: bytes, occupancy: OccupancyMap
    ) -> LadarMapOut:
        """Store a checked LADAR map; the session is re-fused on its extent."""
        with self._lock:
            self._check_grid(self.parameters, occupancy, self._bounds, "this map")
            try:
                self._ladar = self._store.load_map(self.id, yaml_text, image_name, image)
            except StoreError as error:
                raise InvalidError(str(error)) from None
            self._occupancy = occupancy
            self._generation += 1
            out = self.map_out()
            assert out is not None
            self._broadcast([MapMessage(map=out).model_dump_json()])
            self._wake.notify_all()
            return out

    def _check_grid(
        self, params: Parameters, ladar: OccupancyMap | None, bounds: _Bounds, what: str
    ) -> None:
        """InvalidError if the grid these would need passes `max_grid_cells`."""
        grid = live_grid(params, ladar, bounds)
        if grid.width * grid.height > self._settings.max_grid_cells:
            raise InvalidError(
                f"{what} would need a {grid.width} × {grid.height} sound grid "
                f"({grid.width * grid.height * grid.cell_m**2:.0f} m² at {grid.cell_m} m), "
                f"more than the station's {self._settings.max_grid_cells} cells"
            )

    # Consoles

    def subscribe(self, console: Console) -> None:
        """Send a new console its hello and a snapshot; from then on it gets every change."""
        with self._lock:
            hello = HelloMessage(
                session=self.info(),
                parameters=self.parameters.model_dump(mode="json"),
                grid=_grid_out(self._view.geometry),
                value_bounds=SENSOR_MODELS[self._fused_params.sensor_model].bounds(
                    self._fused_params
                ),
                map=self.map_out(),
                robots=self.robots(),
                trails={robot: trail(poses) for robot, poses in self._poses.items()},
            )
            console.reset([hello.model_dump_json(), *self._snapshot_messages()])
            self._consoles.add(console)

    def resync(self, console: Console) -> None:
        """Replace whatever a console has queued by a fresh snapshot."""
        with self._lock:
            if console in self._consoles:
                console.reset(self._snapshot_messages())

    def unsubscribe(self, console: Console) -> None:
        """Stop sending to a console."""
        with self._lock:
            self._consoles.discard(console)

    def _snapshot_messages(self) -> list[Message]:
        view = self._view
        rows = frames.band_rows(view.geometry.width, self._settings.frame_max_bytes)
        bands = [
            frames.encode("snapshot", self._seq, row0, 0, planes)
            for row0, planes in view.bands(rows)
        ]
        announce = SnapshotMessage(
            seq=self._seq,
            frames=len(bands),
            grid=_grid_out(view.geometry),
            parameters=self._fused_params.model_dump(mode="json"),
            value_bounds=SENSOR_MODELS[self._fused_params.sensor_model].bounds(self._fused_params),
            victims=self._candidates.victims,
        )
        return [announce.model_dump_json(), *bands]

    def _broadcast(self, messages: Sequence[Message]) -> None:
        if messages:
            for console in self._consoles:
                console.offer(messages)

    # Exports

    def export_state(self) -> tuple[list[Victim], Parameters, Layers, OccupancyMap | None]:
        """What the exports need, copied: victims, the map's parameters, its layers, LADAR."""
        victims = self.victims()
        with self._lock:
            view = self._view.layers
            layers = Layers(view.geometry)
            for name in ("value", "touches", "sector_id", "triangulated", "hits"):
                getattr(layers, name)[...] = getattr(view, name)
            return victims, self._fused_params, layers, self._occupancy

    def close(self) -> None:
        """Stop the worker."""
        with self._lock:
            self._closed = True
            self._wake.notify_all()
        self._worker.join(timeout=5.0)


def _grid_out(geometry: GridGeometry) -> GridOut:
    return GridOut(
        origin_x_m=geometry.origin_x_m,
        origin_y_m=geometry.origin_y_m,
        cell_m=geometry.cell_m,
        width=geometry.width,
        height=geometry.height,
    )


def _merged(known: PoseTable | None, new: PoseTable) -> PoseTable:
    """The poses of both tables by time; equal times keep arrival order (as the store does)."""
    if known is None:
        return new
    columns = [
        np.concatenate([getattr(known, name), getattr(new, name)])
        for name in ("t_s", "x_m", "y_m", "yaw_rad")
    ]
    order = np.argsort(columns[0], kind="stable")
    return PoseTable(*(column[order] for column in columns))


def _rays(robot: str, measurements: list[Measurement]) -> RaysMessage | None:
    """The bearings of the batch's last reading that heard something, map frame."""
    heard = [m for m in measurements if m.detected]
    if not heard:
        return None
    last = heard[-1]
    zones = [last.pair.zone(lag) for lag in last.peak_lags_samples]
    x_m, y_m = last.pair.center_m
    return RaysMessage(
        robot=robot,
        t_s=last.t_s,
        x_m=x_m,
        y_m=y_m,
        directions_rad=[(zone.front_rad, zone.back_rad) for zone in zones],
    )
