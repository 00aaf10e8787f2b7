"""Session bundles through a running station: import (zip, tar.gz), refusals, export, replay."""

import http.client
import io
import json
import math
import os
import shutil
import stat
import subprocess
import tarfile
import time
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
import scipy.signal
import soundfile
from station_harness import EARSHOT, SOURCE_M, Station, running_station

MIB = 1024 * 1024
BOUNDARY = "earshot-test-boundary"


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    with running_station(tmp_path_factory.mktemp("bundles")) as running:
        yield running


@pytest.fixture(scope="module")
def client(station: Station) -> Iterator[httpx.Client]:
    with station.client() as opened:
        yield opened


def zipped(directory: Path, prefix: str = "") -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(directory.iterdir()):
            archive.write(path, prefix + path.name)
    return buffer.getvalue()


def tarred(directory: Path, extra: tarfile.TarInfo | None = None) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz") as archive:
        archive.add(directory, arcname="example-bundle")
        if extra is not None:
            archive.addfile(extra)
    return buffer.getvalue()


def recorded_again(
    bundle: Path,
    into: Path,
    change: Callable[[str, np.ndarray, int], tuple[np.ndarray, int]],
) -> Path:
    """A copy of the bundle in `into` whose recordings are `change`d (name, samples, rate)."""
    for path in bundle.iterdir():
        if path.suffix == ".wav":
            samples, rate_hz = soundfile.read(path, dtype="float64")
            changed, changed_rate_hz = change(path.name, samples, rate_hz)
            soundfile.write(into / path.name, changed, changed_rate_hz, subtype="PCM_16")
        else:
            shutil.copyfile(path, into / path.name)
    return into


def upload(client: httpx.Client, content: bytes, name: str = "bundle.zip") -> httpx.Response:
    return client.post("/api/sessions/import", files={"file": (name, content)})


def victims_of(client: httpx.Client, session_id: int, timeout_s: float = 20.0) -> list[Any]:
    deadline = time.monotonic() + timeout_s
    while True:
        found: list[Any] = client.get(f"/api/sessions/{session_id}/victims").json()["victims"]
        if found or time.monotonic() > deadline:
            return found
        time.sleep(0.1)


def near_source(victims: list[Any]) -> bool:
    return any(math.hypot(v["x_m"] - SOURCE_M[0], v["y_m"] - SOURCE_M[1]) < 0.3 for v in victims)


@pytest.fixture(scope="module")
def imported(client: httpx.Client, example_bundle: Path) -> dict[str, Any]:
    answer = upload(client, zipped(example_bundle))
    assert answer.status_code == 201, answer.text
    session: dict[str, Any] = answer.json()
    return session


def test_import_zip_replays_into_a_new_session(
    client: httpx.Client, station: Station, imported: dict[str, Any]
) -> None:
    session_id = imported["id"]
    assert imported["name"] == "example"
    assert imported["fusion"]["measurements"] > 0
    assert client.get(f"/api/sessions/{session_id}/map").status_code == 200
    assert [r["robot"] for r in client.get(f"/api/sessions/{session_id}/robots").json()["robots"]]
    assert near_source(victims_of(client, session_id))
    archived = station.db.parent / "archive" / str(session_id)
    assert sorted(p.name for p in archived.iterdir()) == [f"r1_00{i}.wav" for i in range(4)]
    assert imported["warnings"] == []


def test_an_import_says_what_its_recordings_say_is_miswired(
    client: httpx.Client, example_bundle: Path, tmp_path: Path
) -> None:
    # Microphone 1 wired inverted in every recording, and silent in the last one.
    def miswired(name: str, samples: np.ndarray, rate_hz: int) -> tuple[np.ndarray, int]:
        samples[:, 1] *= 0.0 if name == "r1_003.wav" else -1.0
        return samples, rate_hz

    answer = upload(client, zipped(recorded_again(example_bundle, tmp_path, miswired)))
    assert answer.status_code == 201, answer.text
    warnings = answer.json()["warnings"]
    assert len(warnings) == 2
    assert warnings[0].startswith("r1_003.wav: channel 1 (microphone 1 of r1) is silent")
    assert warnings[1].startswith("r1: below c/4d its microphones hear sound in opposite phase")
    assert "over 3 recording(s)" in warnings[1]
    # Imported all the same: the session is listed with its measurements.
    listed = client.get("/api/sessions").json()["sessions"]
    assert any(s["id"] == answer.json()["id"] and s["fusion"]["measurements"] > 0 for s in listed)


def test_a_bundle_recorded_at_16_khz_replays_to_its_source(
    client: httpx.Client, example_bundle: Path, tmp_path: Path
) -> None:
    # Its observations count lags at 48 kHz (`lag_rate_hz`): the station takes them so.
    def slower(_name: str, samples: np.ndarray, rate_hz: int) -> tuple[np.ndarray, int]:
        assert rate_hz == 48000
        return scipy.signal.resample_poly(samples, 1, 3, axis=0), 16000

    answer = upload(client, zipped(recorded_again(example_bundle, tmp_path, slower)))
    assert answer.status_code == 201, answer.text
    assert near_source(victims_of(client, answer.json()["id"]))


def test_import_tar_gz_with_a_wrapping_folder(client: httpx.Client, example_bundle: Path) -> None:
    answer = upload(client, tarred(example_bundle), "bundle.tar.gz")
    assert answer.status_code == 201, answer.text
    assert near_source(victims_of(client, answer.json()["id"]))


def refused_without_a_session(client: httpx.Client, content: bytes, name: str) -> httpx.Response:
    before = len(client.get("/api/sessions").json()["sessions"])
    answer = upload(client, content, name)
    assert len(client.get("/api/sessions").json()["sessions"]) == before
    return answer


def test_member_paths_outside_the_bundle_are_refused(
    client: httpx.Client, example_bundle: Path
) -> None:
    for bad in ("../evil.wav", "/etc/evil.wav", "a/../../evil.wav"):
        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w") as archive:
            archive.writestr("session.json", (example_bundle / "session.json").read_text())
            archive.writestr(bad, b"x")
        answer = refused_without_a_session(client, buffer.getvalue(), "bad.zip")
        assert answer.status_code == 400, answer.text
        assert bad in answer.json()["detail"]


def test_links_in_zips_are_refused(client: httpx.Client, example_bundle: Path) -> None:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for path in sorted(example_bundle.iterdir()):
            archive.write(path, path.name)
        link = zipfile.ZipInfo("r1_004.wav")
        link.create_system = 3
        link.external_attr = (stat.S_IFLNK | 0o777) << 16
        archive.writestr(link, "/etc/passwd")
    answer = refused_without_a_session(client, buffer.getvalue(), "bad.zip")
    assert answer.status_code == 400, answer.text
    assert "r1_004.wav" in answer.json()["detail"]


def test_links_and_devices_in_tars_are_refused(client: httpx.Client, example_bundle: Path) -> None:
    for kind in (tarfile.SYMTYPE, tarfile.LNKTYPE, tarfile.CHRTYPE):
        member = tarfile.TarInfo("example-bundle/r1_004.wav")
        member.type = kind
        member.linkname = "/etc/passwd"
        answer = refused_without_a_session(client, tarred(example_bundle, member), "bad.tar.gz")
        assert answer.status_code == 400, answer.text
        assert "r1_004.wav" in answer.json()["detail"]


def test_not_an_archive_and_bad_bundles_are_refused(
    client: httpx.Client, example_bundle: Path, tmp_path: Path
) -> None:
    answer = refused_without_a_session(client, b"hello, not a bundle", "bundle.zip")
    assert answer.status_code == 400
    bad = tmp_path / "bad"
    bad.mkdir()
    for path in example_bundle.iterdir():
        (bad / path.name).write_bytes(path.read_bytes())
    index = json.loads((bad / "session.json").read_text())
    index["format"] = "earshot-session/9"
    (bad / "session.json").write_text(json.dumps(index))
    answer = refused_without_a_session(client, zipped(bad), "bundle.zip")
    assert answer.status_code == 422
    assert answer.json()["detail"].startswith("session.json: ")
    (bad / "r1_002.wav").unlink()
    index["format"] = "earshot-session/1"
    (bad / "session.json").write_text(json.dumps(index))
    answer = refused_without_a_session(client, zipped(bad), "bundle.zip")
    assert answer.status_code == 422
    assert "r1_002.wav" in answer.json()["detail"]


def stored_zip(directory: Path, extra: dict[str, bytes] | None = None) -> bytes:
    """The bundle in `directory` zipped without compression, with `extra` files beside it."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        for path in sorted(directory.iterdir()):
            archive.write(path, path.name)
        for name, content in (extra or {}).items():
            archive.writestr(name, content)
    return buffer.getvalue()


def multipart_chunks(content: bytes, name: str) -> Iterator[bytes]:
    """`content` as the multipart field `file`, in 64 KiB pieces: httpx sends it chunked."""
    yield (
        f"--{BOUNDARY}\r\n"
        f'Content-Disposition: form-data; name="file"; filename="{name}"\r\n'
        "Content-Type: application/octet-stream\r\n\r\n"
    ).encode()
    for start in range(0, len(content), 64 * 1024):
        yield content[start : start + 64 * 1024]
    yield f"\r\n--{BOUNDARY}--\r\n".encode()


def upload_chunked(client: httpx.Client, content: bytes, name: str) -> httpx.Response:
    answer = client.post(
        "/api/sessions/import",
        content=multipart_chunks(content, name),
        headers={"Content-Type": f"multipart/form-data; boundary={BOUNDARY}"},
    )
    assert "content-length" not in answer.request.headers
    return answer


def session_ids(client: httpx.Client) -> set[int]:
    return {session["id"] for session in client.get("/api/sessions").json()["sessions"]}


def test_a_bundle_upload_over_32_mib_is_imported(
    client: httpx.Client, station: Station, example_bundle: Path
) -> None:
    # Beside the bundle, what the bundle reader ignores: 34 MiB that no zip can shrink.
    content = stored_zip(example_bundle, {"video/front.mkv": os.urandom(34 * MIB)})
    assert len(content) > 34 * MIB
    answer = upload(client, content)
    assert answer.status_code == 201, answer.text
    session_id = answer.json()["id"]
    assert answer.json()["fusion"]["measurements"] > 0
    assert near_source(victims_of(client, session_id))
    archived = station.db.parent / "archive" / str(session_id)
    assert sorted(p.name for p in archived.iterdir()) == [f"r1_00{i}.wav" for i in range(4)]


def test_a_chunked_upload_is_imported(client: httpx.Client, example_bundle: Path) -> None:
    answer = upload_chunked(client, zipped(example_bundle), "bundle.zip")
    assert answer.status_code == 201, answer.text
    assert near_source(victims_of(client, answer.json()["id"]))


@pytest.fixture(scope="module")
def spool(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The temporary directory (TMPDIR) of the station that takes uploads up to 1 MiB."""
    return tmp_path_factory.mktemp("spool")


@pytest.fixture(scope="module")
def small_station(tmp_path_factory: pytest.TempPathFactory, spool: Path) -> Iterator[Station]:
    """A station started with `--max-upload-mib 1`."""
    directory = tmp_path_factory.mktemp("small-uploads")
    running = Station(
        directory / "var" / "earshot.db",
        directory / "station.log",
        args=("--max-upload-mib", "1"),
        env={"TMPDIR": str(spool)},
    )
    running.start()
    try:
        yield running
    finally:
        running.stop()


def test_a_chunked_upload_over_the_limit_is_refused_as_it_streams(
    small_station: Station, spool: Path, example_bundle: Path
) -> None:
    content = stored_zip(example_bundle, {"video/front.mkv": os.urandom(2 * MIB)})
    with small_station.client() as client:
        sessions = session_ids(client)
        spooled = set(spool.iterdir())
        answer = upload_chunked(client, content, "bundle.zip")
        assert answer.status_code == 413
        assert answer.json() == {"detail": f"request body over the station's limit of {MIB} bytes"}
        assert session_ids(client) == sessions
        assert set(spool.iterdir()) == spooled
        assert not (small_station.db.parent / "archive").exists()
        assert client.get("/api/health").status_code == 200


def test_a_declared_length_over_the_limit_is_refused_before_the_body(
    small_station: Station,
) -> None:
    connection = http.client.HTTPConnection("127.0.0.1", small_station.port, timeout=10.0)
    try:
        connection.putrequest("POST", "/api/sessions/import")
        connection.putheader("Content-Type", f"multipart/form-data; boundary={BOUNDARY}")
        connection.putheader("Content-Length", str(MIB + 1))
        connection.endheaders()
        # Not a byte of the body is sent: the answer comes from the headers alone.
        answer = connection.getresponse()
        assert answer.status == 413
        assert json.loads(answer.read()) == {
            "detail": f"request body over the station's limit of {MIB} bytes"
        }
    finally:
        connection.close()


def test_a_bundle_that_unpacks_to_over_twice_the_limit_is_refused(
    small_station: Station, example_bundle: Path
) -> None:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("session.json", (example_bundle / "session.json").read_text())
        archive.writestr("padding.bin", bytes(2 * MIB + 1))
    with small_station.client() as client:
        answer = refused_without_a_session(client, buffer.getvalue(), "small.zip")
    assert answer.status_code == 413
    assert f"over the limit of {2 * MIB}" in answer.json()["detail"]


@pytest.mark.parametrize(
    ("value", "says"),
    [
        ("0", "greater than or equal to 1"),
        ("-5", "greater than or equal to 1"),
        ("lots", "valid integer"),
    ],
)
def test_a_bad_upload_limit_exits_2(tmp_path: Path, value: str, says: str) -> None:
    done = subprocess.run(
        [str(EARSHOT), "serve", "--db", str(tmp_path / "x.db"), "--max-upload-mib", value],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        env={**os.environ, "COLUMNS": "200"},
    )
    assert done.returncode == 2
    assert "--max-upload-mib" in done.stderr
    assert says in done.stderr
    assert not (tmp_path / "x.db").exists()


def test_exported_bundle_replays_to_the_same_victims(
    client: httpx.Client, imported: dict[str, Any], tmp_path: Path
) -> None:
    session_id = imported["id"]
    victims = victims_of(client, session_id)
    answer = client.get(f"/api/sessions/{session_id}/export/bundle.zip")
    assert answer.status_code == 200
    assert answer.headers["content-type"] == "application/zip"
    directory = tmp_path / "exported"
    with zipfile.ZipFile(io.BytesIO(answer.content)) as archive:
        assert {"session.json", "r1_poses.csv", "map.yaml", "r1_000.wav"} <= set(archive.namelist())
        archive.extractall(directory)
    export = tmp_path / "victims.json"
    replayed = subprocess.run(
        [str(EARSHOT), "replay", str(directory), "--export", str(export)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert replayed.returncode == 0, replayed.stderr
    again = json.loads(export.read_text())["victims"]
    assert near_source(again)
    for victim in victims:
        closest = min(math.hypot(v["x_m"] - victim["x_m"], v["y_m"] - victim["y_m"]) for v in again)
        assert closest < 0.15, (victim, again)


def test_export_command(station: Station, imported: dict[str, Any], tmp_path: Path) -> None:
    def export(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(EARSHOT), "export", *args, "--db", str(station.db)],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
            cwd=tmp_path,
        )

    session_id = str(imported["id"])
    for name in ("victims.json", "bundle.zip"):
        done = export(session_id, "--format", name, "--out", str(tmp_path / name))
        assert done.returncode == 0, done.stderr
        assert (tmp_path / name).stat().st_size > 0
    assert near_source(json.loads((tmp_path / "victims.json").read_text())["victims"])
    assert zipfile.ZipFile(tmp_path / "bundle.zip").testzip() is None
    for args, says in (
        (("999", "--format", "victims.json"), "no session 999"),
        ((session_id, "--format", "victims.xml"), "unknown format"),
    ):
        done = export(*args, "--out", str(tmp_path / "x"))
        assert done.returncode == 2
        assert says in done.stderr
        assert len(done.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "x").exists()
