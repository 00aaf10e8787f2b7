"""`earshot listen`: a robot's microphone pair, live, through the delay-estimation stage.

The capture (`audio.capture`) gives one analysis window at a time; the estimator turns
each into an observation once it has heard the windows after it that judge it (see
`DelayEstimator.hear`: 1.75 s with `phat-snr`), and the rest when the listening ends.
The observations go where the robot needs them: as bearing records
(`bearings.bearing_record`, one JSON line a window) to see what the pair hears while
setting it up; to the control station's ingest (`robot_link.StationLink`), with the
robot's poses, a batch a second; and into a session bundle (`BundleRecorder`) that
`earshot replay` reads back. The poses come from the robot's navigation as CSV rows
(`t_s,x_m,y_m,yaw_rad` on the robot clock: the capture's clock counts seconds since the
Unix epoch, see `audio.capture`), from a file or a pipe, or the robot stands at one pose.
"""

from __future__ import annotations

import csv
import math
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from earshot.audio.block import Block
from earshot.audio.bundle_writer import BundleRecorder, MicPair, TimedPose
from earshot.audio.capture import Capture, input_device
from earshot.bearings import bearing_record
from earshot.dsp.estimator import DelayEstimator, Observation, lag_rate_hz
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.sectors import SectorMap
from earshot.dsp.wiring import WiringEvidence
from earshot.params import Parameters
from earshot.poses import POSE_CSV_HEADER, Pose, PoseTableError, pose_row
from earshot.robot_link import LinkError, StationLink
from earshot.wiring_check import channel_line, polarity_line, wiring_evidence

BATCH_S = 1.0
"""Audio a batch to the station holds: a second, four windows of 0.25 s."""


class PoseFeed(Protocol):
    """Where a listening robot's poses come from."""

    def rows(self, block: Block) -> list[TimedPose]:
        """The rows that have arrived by the end of `block` (the audio just heard)."""
        ...


class StandingPose:
    """A robot that does not move: its one pose, stamped at the start and end of each block."""

    def __init__(self, pose: Pose) -> None:
        """The pose (map frame) the robot stands at."""
        self.pose = pose
        self._started = False

    def rows(self, block: Block) -> list[TimedPose]:
        """A row at the block's end (and, for the first block, one at its start)."""
        rows = [] if self._started else [TimedPose(block.start_s, self.pose)]
        self._started = True
        return [*rows, TimedPose(block.end_s, self.pose)]


class PoseStream:
    """Pose rows read from a text stream (a file or a pipe) as they come, on a thread.

    The rows are the bundle's pose CSV (a header `t_s,x_m,y_m,yaw_rad` first, or none),
    times non-decreasing; a bad row stops the stream: `rows` raises its PoseTableError.
    """

    def __init__(self, stream: Iterable[str], name: Path) -> None:
        """Start reading `stream` (named `name` in errors) on a daemon thread."""
        self.name = name
        self._rows: queue.Queue[TimedPose | PoseTableError] = queue.Queue()
        self._thread = threading.Thread(
            target=self._read, args=(stream,), name="pose-stream", daemon=True
        )
        self._thread.start()

    def rows(self, block: Block) -> list[TimedPose]:
        """The rows read by now; PoseTableError for a bad one, once the rows before it are in."""
        rows: list[TimedPose] = []
        while True:
            try:
                row = self._rows.get_nowait()
            except queue.Empty:
                return rows
            if isinstance(row, PoseTableError):
                if rows:
                    self._rows.put(row)  # said at the next call, after these are taken
                    return rows
                raise row
            rows.append(row)

    def _read(self, stream: Iterable[str]) -> None:
        last_s = -float("inf")
        for line, cells in enumerate(csv.reader(stream), start=1):
            if not cells or (line == 1 and tuple(cells) == POSE_CSV_HEADER):
                continue
            try:
                t_s, x_m, y_m, yaw_rad = pose_row(self.name, line, cells)
            except PoseTableError as error:
                self._rows.put(error)
                return
            if t_s < last_s:
                self._rows.put(
                    PoseTableError(
                        self.name, line, f"t_s {t_s} is earlier than the row before ({last_s})"
                    )
                )
                return
            last_s = t_s
            self._rows.put(TimedPose(t_s, Pose(x_m, y_m, yaw_rad)))


class BackgroundLink:
    """A station link on a thread of its own: the capture never waits for the network.

    Batches are handed over as they are made and sent in order; while the station does
    not answer they stay queued in the link and are tried again every `RETRY_S`. A batch
    the station refuses stops the thread: the next `submit` or `close` raises its
    LinkError.
    """

    RETRY_S = 1.0

    def __init__(self, link: StationLink, lag_rate_hz: float, speed_of_sound_m_s: float) -> None:
        """Start the sending thread for `link` (registered) and the pair's lag rate and c."""
        self.link = link
        self._lag_rate_hz = lag_rate_hz
        self._speed_of_sound_m_s = speed_of_sound_m_s
        self._batches: queue.Queue[tuple[list[TimedPose], list[Observation]] | None] = queue.Queue()
        self._failure: LinkError | None = None
        self._thread = threading.Thread(target=self._run, name="station-link", daemon=True)
        self._thread.start()

    @property
    def sent(self) -> int:
        """Batches the station has taken."""
        return self.link.sent

    @property
    def pending(self) -> int:
        """Batches queued and not yet taken (those handed over and not sent yet aside)."""
        return self.link.pending

    def submit(self, poses: list[TimedPose], observations: list[Observation]) -> None:
        """Hand poses and observations over for sending; LinkError if the station refused."""
        self._raise_failure()
        self._batches.put((poses, observations))

    def close(self, wait_s: float) -> None:
        """Send what is queued, waiting up to `wait_s` for the station to take it."""
        self._batches.put(None)
        self._thread.join()
        deadline = time.monotonic() + wait_s
        while self._failure is None and not self.link.flush() and time.monotonic() < deadline:
            time.sleep(min(self.RETRY_S, max(0.0, deadline - time.monotonic())))
        self._raise_failure()

    def _raise_failure(self) -> None:
        if self._failure is not None:
            raise self._failure

    def _run(self) -> None:
        while True:
            try:
                batch = self._batches.get(timeout=self.RETRY_S)
            except queue.Empty:
                batch = ([], [])  # nothing new: try the queued batches again
            if batch is None:
                return
            poses, observations = batch
            try:
                if poses:
                    self.link.send_poses([(row.t_s, row.pose) for row in poses])
                if observations:
                    self.link.send_observations(
                        observations, self._lag_rate_hz, self._speed_of_sound_m_s
                    )
                if not poses and not observations and self.link.pending:
                    self.link.flush()
            except LinkError as error:
                self._failure = error
                return


@dataclass
class Listened:
    """What a listening run did: audio heard, windows, lost blocks, batches sent and queued."""

    seconds: float = 0.0
    windows: int = 0
    overflows: int = 0
    batches_sent: int = 0
    batches_pending: int = 0
    bundle: Path | None = None
    wiring: list[str] = field(default_factory=list)
    """What the audio says is wrong with the pair (`wiring_check`): a dead channel, a
    microphone wired with inverted polarity."""


class Listener:
    """The observations of a capture's blocks, passed on to the run's outputs."""

    def __init__(
        self,
        robot: str,
        estimator: DelayEstimator,
        params: Parameters,
        poses: PoseFeed | None = None,
        link: BackgroundLink | None = None,
        recorder: BundleRecorder | None = None,
        bearings: Callable[[dict[str, Any]], None] | None = None,
        wiring: WiringEvidence | None = None,
    ) -> None:
        """The parts of a run: see the module; `wiring` gathers the audio's wiring evidence."""
        self.robot = robot
        self.estimator = estimator
        self.params = params
        self.poses = poses
        self.link = link
        self.recorder = recorder
        self.bearings = bearings
        self.wiring = wiring
        self.listened = Listened(bundle=None if recorder is None else recorder.directory)
        self._sectors = SectorMap(estimator.geometry, params.sector_width_rad)
        self._unsent: list[Observation] = []
        self._unsent_poses: list[TimedPose] = []
        self._batch_start_s: float | None = None

    def hear(self, block: Block) -> None:
        """Take one block: record it, estimate the windows that can be, pass them on."""
        if self.recorder is not None:
            self.recorder.add_block(block)
        if self.wiring is not None:
            self.wiring.add(block.samples)
        self.listened.seconds += block.duration_s
        self._pass_on(self.estimator.hear(block))
        if self.poses is not None:
            rows = self.poses.rows(block)
            if self.recorder is not None:
                self.recorder.add_poses(rows)
            self._unsent_poses += rows
        if self._batch_start_s is None:
            self._batch_start_s = block.start_s
        if block.end_s - self._batch_start_s >= BATCH_S - 1e-9:
            self.send()

    def _pass_on(self, observations: list[Observation]) -> None:
        self.listened.windows += len(observations)
        if self.bearings is not None:
            for observation in observations:
                self.bearings(bearing_record(self.robot, observation, self._sectors, self.params))
        self._unsent += observations

    def send(self) -> None:
        """Hand the poses and observations not sent yet to the station link (if any)."""
        self._batch_start_s = None
        if self.link is not None and (self._unsent_poses or self._unsent):
            self.link.submit(self._unsent_poses, self._unsent)
        self._unsent, self._unsent_poses = [], []

    def _wiring_lines(self) -> list[str]:
        if self.wiring is None:
            return []
        polarity = self.wiring.polarity_lean()
        lines = [
            channel_line("the capture", self.robot, self.wiring),
            polarity_line(self.robot, [] if polarity is None else [polarity.lean]),
        ]
        return [line for line in lines if line is not None]

    def finish(self, overflows: int, wait_s: float) -> Listened:
        """Send what is left (waiting up to `wait_s`), close the bundle; what the run did."""
        self.listened.overflows = overflows
        try:
            self._pass_on(self.estimator.flush())  # the windows waiting for the ones after
            self.listened.wiring = self._wiring_lines()
            if self.recorder is not None:
                self.recorder.close()
        finally:
            if self.link is not None:
                self.send()
                self.link.close(wait_s)
                self.listened.batches_sent = self.link.sent
                self.listened.batches_pending = self.link.pending
        return self.listened


@dataclass(frozen=True)
class ListenOptions:
    """How to listen: the input, the pair, the robot, and where the observations go."""

    robot: str
    mics_m: MicPair
    device: str | None = None
    rate_hz: float | None = None
    inputs: tuple[int, int] = (0, 1)
    latency_s: float | None = None
    speed_of_sound_m_s: float = 343.0
    seconds: float | None = None
    pose: Pose | None = None
    poses: Path | None = None
    """A pose CSV stream (a pipe or a file read to its end); ``-`` is standard input."""
    station: str | None = None
    session_id: int | None = None
    token: str | None = None
    station_wait_s: float = 30.0
    """How long to wait for the station: to register at the start, to take the rest at the end."""
    bundle: Path | None = None


def run_listen(
    options: ListenOptions,
    params: Parameters,
    bearings: Callable[[dict[str, Any]], None] | None,
) -> Listened:
    """Listen until `options.seconds` of audio (or Ctrl-C); what the run did.

    CaptureError, LinkError, PoseTableError, FileExistsError or ValueError (a bad pair)
    before any audio is taken when the settings cannot work; after, what stopped it,
    the bundle closed and the batches sent first.
    """
    device = input_device(options.device)
    rate_hz = options.rate_hz if options.rate_hz is not None else device.default_rate_hz
    geometry = PairGeometry.from_mics(
        options.mics_m, lag_rate_hz(rate_hz), options.speed_of_sound_m_s
    )
    estimator = DelayEstimator(geometry, params, rate_hz)
    capture = Capture(
        device, rate_hz, estimator.layout.window_frames, options.inputs, options.latency_s
    )
    recorder = None
    if options.bundle is not None:
        recorder = BundleRecorder(
            options.bundle,
            options.bundle.name,
            options.robot,
            options.mics_m,
            rate_hz,
            options.speed_of_sound_m_s,
        )
    feed: PoseFeed | None = None
    if options.pose is not None:
        feed = StandingPose(options.pose)
    elif options.poses is not None:
        if str(options.poses) == "-":
            feed = PoseStream(sys.stdin, Path("<stdin>"))
        else:
            feed = PoseStream(options.poses.open(encoding="utf-8"), options.poses)
    link = None
    if options.station is not None:
        assert options.session_id is not None
        link = StationLink(options.station, options.session_id, options.robot, options.token)
    try:
        sender = None
        if link is not None:
            link.register(options.mics_m, options.station_wait_s)
            sender = BackgroundLink(link, geometry.sample_rate_hz, geometry.speed_of_sound_m_s)
        wiring = wiring_evidence(rate_hz, options.mics_m, options.speed_of_sound_m_s, params)
        listener = Listener(
            options.robot, estimator, params, feed, sender, recorder, bearings, wiring
        )
        try:
            with capture:
                for block in capture.blocks(options.seconds):
                    listener.hear(block)
        except KeyboardInterrupt:
            pass
        finally:
            listened = listener.finish(capture.overflows, options.station_wait_s)
        return listened
    finally:
        if link is not None:
            link.close()


def listened_lines(listened: Listened) -> list[str]:
    """What a run did, for the operator: audio, windows, lost blocks, batches, bundle."""
    lines = [f"listened {listened.seconds:.2f} s: {listened.windows} windows", *listened.wiring]
    if listened.overflows:
        lines.append(
            f"{listened.overflows} blocks came late: PortAudio lost audio before them "
            "(the listener fell behind the sound card)"
        )
    if listened.batches_sent or listened.batches_pending:
        lines.append(f"{listened.batches_sent} batches taken by the station")
    if listened.batches_pending:
        lines.append(
            f"{listened.batches_pending} batches the station did not take (it did not answer): "
            "they are lost unless recorded in a bundle"
        )
    if listened.bundle is not None:
        lines.append(f"bundle {listened.bundle}")
    return lines


def numbers(option: str, text: str, count: int) -> tuple[float, ...]:
    """`count` comma-separated finite numbers, or ValueError naming the option."""
    cells = [cell.strip() for cell in text.split(",")]
    if len(cells) != count:
        raise ValueError(f"{option} {text!r}: {count} numbers separated by commas")
    try:
        values = tuple(float(cell) for cell in cells)
    except ValueError:
        raise ValueError(f"{option} {text!r}: {count} numbers separated by commas") from None
    if not all(math.isfinite(value) for value in values):
        raise ValueError(f"{option} {text!r}: the numbers must be finite")
    return values
