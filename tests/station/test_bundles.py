"""Session bundles through a running station: import (zip, tar.gz), refusals, export, replay."""

import io
import json
import math
import stat
import subprocess
import tarfile
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from station_harness import EARSHOT, SOURCE_M, Station, running_station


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


def test_an_upload_over_the_limit_is_refused(client: httpx.Client) -> None:
    answer = refused_without_a_session(client, b"\0" * (33 * 1024 * 1024), "big.zip")
    assert answer.status_code == 413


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
