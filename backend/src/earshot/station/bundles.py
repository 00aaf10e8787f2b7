"""Session bundles in and out of the station: import an uploaded bundle, export a session.

An import is checked whole before anything is written: the archive's member paths, the
bundle (`open_bundle`), its map, and the grid it would need. Only then is a session
created, its audio archived and indexed, and the bundle replayed into it through the same
path a robot's ingest takes (poses, then observation batches, stored as measurements).
"""

from __future__ import annotations

import csv
import functools
import io
import json
import shutil
import stat
import tarfile
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import IO, BinaryIO

import soundfile
import yaml

from earshot.audio.bundle import SESSION_FILE, Bundle, BundleError, open_bundle
from earshot.audio.session_model import SESSION_FORMAT, RecordingEntry, RobotEntry, SessionIndex
from earshot.bearings import WINDOWS_PER_READ, recording_estimator
from earshot.dsp.estimator import Observation
from earshot.maps import OccupancyMap
from earshot.params import Parameters
from earshot.poses import POSE_CSV_HEADER, PoseTable
from earshot.station.errors import InvalidError, StationError
from earshot.station.ladar import LadarUploadError, read_upload
from earshot.station.live import LiveSession, _Bounds, live_grid
from earshot.station.station import Station
from earshot.store import ArchivedRecording, SessionSettings
from earshot.wiring_check import wiring_lines

OBSERVATIONS_PER_BATCH = 256
"""Observations per ingest batch when a bundle is replayed into a session."""

DEFAULT_SPEED_OF_SOUND_M_S = 343.0


class BundleUploadError(StationError):
    """An upload that is not a usable archive, or one with a member outside the bundle."""

    status = 400


class UploadTooLargeError(StationError):
    """An upload, or its unpacked contents, over the limit."""

    status = 413


def archive_root(station: Station) -> Path:
    """The station's audio archive: beside its database."""
    return station.settings.db.parent / "archive"


# Import


@dataclass(frozen=True)
class _RobotReplay:
    id: str
    mics_m: tuple[tuple[float, float], tuple[float, float]]
    poses: PoseTable
    batches: list[tuple[float, list[Observation]]]
    """(sample rate, observations) per ingest batch, in order."""


@dataclass(frozen=True)
class Imported:
    """The session a bundle was replayed into, and its recordings' wiring warnings."""

    live: LiveSession
    warnings: list[str]


def import_bundle(station: Station, upload: BinaryIO, filename: str) -> Imported:
    """Unpack, check and replay an uploaded bundle (.zip or .tar.gz) into a new session.

    The upload may be up to the station's `max_upload_bytes`, and unpack to up to its
    `max_unpacked_bytes`; UploadTooLargeError otherwise, before anything is written.
    The warnings are `wiring_check.wiring_lines` of its recordings.
    """
    limits = station.settings
    upload.seek(0, io.SEEK_END)
    size = upload.tell()
    upload.seek(0)
    if size > limits.max_upload_bytes:
        raise UploadTooLargeError(
            f"the bundle upload is {size} bytes, over the limit of {limits.max_upload_bytes} bytes"
        )
    with tempfile.TemporaryDirectory(prefix="earshot-import-") as temporary:
        root = Path(temporary) / "bundle"
        root.mkdir()
        unpack(upload, filename, root, limits.max_unpacked_bytes)
        directory = _bundle_directory(root)
        try:
            bundle = open_bundle(directory)
        except BundleError as error:
            raise InvalidError(str(error)) from None
        params = Parameters()
        warnings = wiring_lines(bundle, params)
        ladar = _bundle_map(bundle)
        _check_grid(station, params, bundle, ladar)
        robots = [
            _robot_replay(bundle, robot_index, params) for robot_index in range(len(bundle.robots))
        ]
        live = station.create_session(bundle.name or "imported", SessionSettings())
        _archive(station, live, bundle)
        if ladar is not None:
            yaml_text, image_name, image, occupancy = ladar
            live.load_map(yaml_text, image_name, image, occupancy)
        for robot in robots:
            live.register_robot(robot.id, robot.mics_m)
        _index_archive(station, live, bundle)
        for robot in robots:
            live.add_poses(robot.id, 0, robot.poses)
            for seq, (rate_hz, observations) in enumerate(robot.batches, start=1):
                live.add_observations(
                    robot.id, seq, rate_hz, bundle.speed_of_sound_m_s, observations
                )
        return Imported(live, warnings)


def unpack(upload: BinaryIO, filename: str, root: Path, max_bytes: int) -> None:
    """Unpack a zip or gzipped tar into `root`, refusing any member that would leave it.

    UploadTooLargeError, before anything is unpacked, when its members add up to more than
    `max_bytes`.
    """
    head = upload.read(4)
    upload.seek(0)
    if head.startswith(b"PK"):
        _unzip(upload, root, max_bytes)
    elif head.startswith(b"\x1f\x8b"):
        _untar(upload, root, max_bytes)
    else:
        raise BundleUploadError(f"{filename or 'the upload'}: not a .zip or .tar.gz archive")


def _member_path(root: Path, name: str) -> Path | None:
    """Where member `name` goes under `root`; None for the archive's root itself."""
    if "\\" in name or "\0" in name:
        raise BundleUploadError(f"member {name!r}: not a plain relative path")
    posix = PurePosixPath(name)
    if posix.is_absolute() or (posix.parts and ":" in posix.parts[0]):
        raise BundleUploadError(f"member {name!r}: absolute paths are not allowed")
    if ".." in posix.parts:
        raise BundleUploadError(f"member {name!r}: '..' would leave the bundle")
    parts = [part for part in posix.parts if part != "."]
    if not parts:
        return None
    return root.joinpath(*parts)


@dataclass(frozen=True)
class _Member:
    """One entry of an uploaded archive, whatever the archive's kind."""

    name: str
    size: int
    is_dir: bool
    is_plain: bool
    """A regular file or a directory: no links, devices or other special entries."""
    open: Callable[[], IO[bytes] | None]


def _unzip(upload: BinaryIO, root: Path, max_bytes: int) -> None:
    try:
        archive = zipfile.ZipFile(upload)
    except zipfile.BadZipFile as error:
        raise BundleUploadError(f"the upload is not a readable zip archive ({error})") from None
    with archive:
        members = [
            _Member(
                name=info.filename,
                size=info.file_size,
                is_dir=info.is_dir(),
                is_plain=stat.S_IFMT(info.external_attr >> 16) in (0, stat.S_IFREG, stat.S_IFDIR),
                open=functools.partial(archive.open, info),
            )
            for info in archive.infolist()
        ]
        _extract(members, root, max_bytes, (zipfile.BadZipFile, OSError, NotImplementedError))


def _untar(upload: BinaryIO, root: Path, max_bytes: int) -> None:
    try:
        archive = tarfile.open(fileobj=upload, mode="r:gz")  # noqa: SIM115 (closed below)
    except (tarfile.TarError, OSError, EOFError) as error:
        raise BundleUploadError(f"the upload is not a readable .tar.gz archive ({error})") from None
    with archive:
        try:
            infos = archive.getmembers()
        except (tarfile.TarError, OSError, EOFError) as error:
            raise BundleUploadError(f"the .tar.gz archive is damaged ({error})") from None
        members = [
            _Member(
                name=info.name,
                size=info.size,
                is_dir=info.isdir(),
                is_plain=info.isfile() or info.isdir(),
                open=functools.partial(archive.extractfile, info),
            )
            for info in infos
        ]
        _extract(members, root, max_bytes, (tarfile.TarError, OSError, EOFError))


def _extract(
    members: list[_Member],
    root: Path,
    max_bytes: int,
    read_errors: tuple[type[BaseException], ...],
) -> None:
    """Check every member first (kind, path, total size up to `max_bytes`), then unpack them."""
    total = 0
    for member in members:
        if not member.is_plain:
            raise BundleUploadError(
                f"member {member.name!r}: only files and directories are allowed "
                "(no links or devices)"
            )
        _member_path(root, member.name)
        total += member.size
    if total > max_bytes:
        raise UploadTooLargeError(
            f"the bundle unpacks to {total} bytes, over the limit of {max_bytes}"
        )
    for member in members:
        target = _member_path(root, member.name)
        if target is None:
            continue
        if member.is_dir:
            target.mkdir(parents=True, exist_ok=True)
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            source = member.open()
            if source is None:
                raise BundleUploadError(f"member {member.name!r}: cannot be read")
            with source, target.open("wb") as sink:
                _copy_limited(source, sink, member.size, member.name)
        except read_errors as error:
            raise BundleUploadError(f"member {member.name!r}: {error}") from None


def _copy_limited(source: IO[bytes], sink: IO[bytes], declared: int, name: str) -> None:
    """Copy at most the member's declared size (a lying header cannot unpack more)."""
    copied = 0
    while chunk := source.read(1024 * 1024):
        copied += len(chunk)
        if copied > declared:
            raise BundleUploadError(f"member {name!r}: more data than its header declares")
        sink.write(chunk)


def _bundle_directory(root: Path) -> Path:
    """The unpacked bundle: `root`, or the one folder it holds when the archive wraps one."""
    if (root / SESSION_FILE).exists():
        return root
    children = list(root.iterdir())
    if len(children) == 1 and children[0].is_dir() and (children[0] / SESSION_FILE).exists():
        return children[0]
    return root


def _bundle_map(bundle: Bundle) -> tuple[str, str, bytes, OccupancyMap] | None:
    """The bundle's LADAR map as the station stores it: YAML, image name, image, grid."""
    if bundle.map_path is None:
        return None
    where = bundle.map_path.relative_to(bundle.directory.resolve()).as_posix()
    try:
        yaml_text = bundle.map_path.read_text(encoding="utf-8")
        document = yaml.safe_load(yaml_text)
        image = (bundle.map_path.parent / str(document["image"])).read_bytes()
        name, occupancy = read_upload(yaml_text, image)
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError) as error:
        raise InvalidError(f"{where}: {error}") from None
    except LadarUploadError as error:
        raise InvalidError(f"{where}: {error}") from None
    return yaml_text, name, image, occupancy


def _check_grid(
    station: Station,
    params: Parameters,
    bundle: Bundle,
    ladar: tuple[str, str, bytes, OccupancyMap] | None,
) -> None:
    bounds = _Bounds()
    for robot in bundle.robots:
        bounds.include(float(robot.poses.x_m.min()), float(robot.poses.y_m.min()))
        bounds.include(float(robot.poses.x_m.max()), float(robot.poses.y_m.max()))
    grid = live_grid(params, None if ladar is None else ladar[3], bounds)
    most = station.settings.max_grid_cells
    if grid.width * grid.height > most:
        raise InvalidError(
            f"the bundle would need a {grid.width} × {grid.height} sound grid, more than the "
            f"station's {most} cells"
        )


def _robot_replay(bundle: Bundle, index: int, params: Parameters) -> _RobotReplay:
    """A bundle robot's observations, made by the station's own delay estimation."""
    robot = bundle.robots[index]
    batches: list[tuple[float, list[Observation]]] = []
    for recording in robot.recordings:
        estimator = recording_estimator(robot, recording, bundle.speed_of_sound_m_s, params)
        blocks = recording.blocks(estimator.layout.window_frames * WINDOWS_PER_READ)
        try:
            observations = list(estimator.observe_stream(blocks))
        except (OSError, RuntimeError, soundfile.LibsndfileError) as error:
            raise InvalidError(f"{recording.name}: {error}") from None
        rate = estimator.geometry.sample_rate_hz  # the rate its lags are counted at
        for start in range(0, len(observations), OBSERVATIONS_PER_BATCH):
            batches.append((rate, observations[start : start + OBSERVATIONS_PER_BATCH]))
    return _RobotReplay(robot.id, robot.mics_m, robot.poses, batches)


def _archive(station: Station, live: LiveSession, bundle: Bundle) -> None:
    """Copy the bundle's recordings into the archive, under the session's folder."""
    folder = archive_root(station) / str(live.id)
    if folder.exists():
        shutil.rmtree(folder)
    for robot in bundle.robots:
        for recording in robot.recordings:
            target = folder / PurePosixPath(recording.name)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(recording.file, target)


def _index_archive(station: Station, live: LiveSession, bundle: Bundle) -> None:
    for robot in bundle.robots:
        for recording in robot.recordings:
            station.store.archive_recording(
                live.id,
                ArchivedRecording(
                    robot=robot.id,
                    file=f"{live.id}/{PurePosixPath(recording.name).as_posix()}",
                    start_s=recording.start_s,
                    sample_rate_hz=float(recording.sample_rate_hz),
                    frames=recording.frames,
                    channels=recording.channels,
                ),
            )


# Export


def export_bundle(station: Station, live: LiveSession) -> bytes:
    """The session as a session bundle, zipped: session.json, pose tables, audio, map."""
    store = station.store
    archive = archive_root(station)
    recordings = store.recordings(live.id)
    speeds = {m.pair.speed_of_sound_m_s for m in store.measurements(live.id)[:1]}
    speed = speeds.pop() if speeds else DEFAULT_SPEED_OF_SOUND_M_S
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as bundle_zip:
        entries = []
        for robot in store.robots(live.id):
            poses = store.poses(live.id, robot.robot)
            if poses is None:
                continue
            pose_file = f"{robot.robot}_poses.csv"
            bundle_zip.writestr(pose_file, _pose_csv(poses))
            mine = []
            for recording in recordings:
                if recording.robot != robot.robot:
                    continue
                name = _bundle_name(recording.file, live.id)
                bundle_zip.write(archive / recording.file, name)
                mine.append(RecordingEntry(file=name, start_s=recording.start_s))
            entries.append(
                RobotEntry(id=robot.robot, mics=robot.mics_m, poses=pose_file, recordings=mine)
            )
        if not entries:
            raise InvalidError(f"session {live.id} has no robot with poses to export")
        stored_map = live.ladar_map()
        map_file = None
        if stored_map is not None:
            map_file = "map.yaml"
            document = yaml.safe_load(stored_map.yaml_text)
            document["image"] = stored_map.image_name
            bundle_zip.writestr(map_file, yaml.safe_dump(document))
            bundle_zip.writestr(stored_map.image_name, stored_map.image)
        index = SessionIndex(
            format=SESSION_FORMAT,
            name=live.record.name,
            speed_of_sound_m_s=speed,
            map=map_file,
            robots=entries,
        )
        document_json = index.model_dump(mode="json", exclude_none=True)
        bundle_zip.writestr(SESSION_FILE, json.dumps(document_json, indent=2) + "\n")
    return buffer.getvalue()


def _bundle_name(archived: str, session_id: int) -> str:
    parts = PurePosixPath(archived).parts
    if len(parts) > 1 and parts[0] == str(session_id):
        return PurePosixPath(*parts[1:]).as_posix()
    return PurePosixPath(archived).as_posix()


def _pose_csv(poses: PoseTable) -> str:
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(POSE_CSV_HEADER)
    for t_s, x_m, y_m, yaw_rad in zip(poses.t_s, poses.x_m, poses.y_m, poses.yaw_rad, strict=True):
        writer.writerow([f"{t_s:.6f}", f"{x_m:.6f}", f"{y_m:.6f}", f"{yaw_rad:.6f}"])
    return text.getvalue()


# Every export by its file name (the station's routes and `earshot export`)

EXPORT_FORMATS = ("victims.json", "pois.csv", "sheet.pdf", "map.tif", "map.tfw", "bundle.zip")


def export_file(station: Station, live: LiveSession, name: str) -> bytes:
    """The export `name` (one of EXPORT_FORMATS) of a session, as bytes."""
    from earshot.station import exports

    if name == "victims.json":
        document, _picture = exports.victim_export(live)
        return (document.model_dump_json(indent=2) + "\n").encode()
    if name == "pois.csv":
        return exports.pois(live).encode()
    if name == "sheet.pdf":
        return exports.sheet(live)
    if name == "map.tif":
        return exports.tiff(live)
    if name == "map.tfw":
        return exports.tfw(live).encode()
    if name == "bundle.zip":
        return export_bundle(station, live)
    raise InvalidError(f"unknown export {name!r}; valid: {', '.join(EXPORT_FORMATS)}")


def export_command(db: Path, session_id: int, name: str, out: Path) -> Path:
    """Write export `name` of session `session_id` in the store `db` to `out`.

    StationError (unknown session or format) or StoreError before anything is written.
    """
    from earshot.station.settings import StationSettings

    if name not in EXPORT_FORMATS:
        raise InvalidError(f"unknown format {name!r}; valid: {', '.join(EXPORT_FORMATS)}")
    if not db.is_file():
        raise InvalidError(f"{db}: no such station database")
    station = Station(StationSettings(db=db))
    try:
        content = export_file(station, station.session(session_id), name)
    finally:
        station.close()
    out.write_bytes(content)
    return out
