"""The station serves the built console at / beside its API, with or without tokens."""

from __future__ import annotations

import http.client
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from station_harness import OPERATOR, Station, bearer, tokens_file

INDEX = '<!doctype html><title>Earshot</title><script type="module" src="/assets/app-1a2b.js">'
SCRIPT = "console.log('earshot console');\n"
STYLE = "body { margin: 0; }\n"
SECRET = "beside the console, never served"


@pytest.fixture(scope="module")
def console_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A built console as Vite leaves it, with a secret file beside it and a link out."""
    root = tmp_path_factory.mktemp("console")
    (root / "secret.txt").write_text(SECRET)
    dist = root / "dist"
    (dist / "assets").mkdir(parents=True)
    (dist / "index.html").write_text(INDEX)
    (dist / "assets" / "app-1a2b.js").write_text(SCRIPT)
    (dist / "assets" / "app-1a2b.css").write_text(STYLE)
    (dist / "assets" / "leak.txt").symlink_to(root / "secret.txt")
    return dist


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory, console_dir: Path) -> Iterator[Station]:
    directory = tmp_path_factory.mktemp("console-station")
    running = Station(
        directory / "earshot.db",
        directory / "station.log",
        args=("--console-dir", str(console_dir)),
    )
    running.start()
    yield running
    running.stop()


@pytest.fixture(scope="module")
def client(station: Station) -> Iterator[httpx.Client]:
    with station.client() as opened:
        yield opened


def raw_get(station: Station, target: str) -> tuple[int, str]:
    """GET a request target exactly as written (no client-side normalisation of dot segments)."""
    connection = http.client.HTTPConnection("127.0.0.1", station.port, timeout=10)
    try:
        connection.request("GET", target)
        response = connection.getresponse()
        return response.status, response.read().decode("utf-8", "replace")
    finally:
        connection.close()


def test_the_console_is_served_at_the_root(client: httpx.Client) -> None:
    for path in ("/", "/index.html"):
        page = client.get(path)
        assert page.status_code == 200
        assert page.headers["content-type"].startswith("text/html")
        assert page.headers["cache-control"] == "no-cache"
        assert page.text == INDEX
    head = client.head("/")
    assert head.status_code == 200
    assert head.content == b""


def test_assets_have_their_types_and_are_kept(client: httpx.Client) -> None:
    script = client.get("/assets/app-1a2b.js")
    assert script.status_code == 200
    assert "javascript" in script.headers["content-type"]
    assert script.text == SCRIPT
    assert "immutable" in script.headers["cache-control"]
    style = client.get("/assets/app-1a2b.css")
    assert style.headers["content-type"].startswith("text/css")
    assert style.text == STYLE


def test_client_side_routes_answer_the_index(client: httpx.Client) -> None:
    for path in ("/sessions/3", "/sessions/3/victims/", "/assets", "/map"):
        page = client.get(path, follow_redirects=True)
        assert page.status_code == 200, path
        assert page.text == INDEX, path


def test_a_missing_file_is_404_not_the_index(client: httpx.Client) -> None:
    for path in ("/assets/app-0000.js", "/favicon.ico"):
        missing = client.get(path)
        assert missing.status_code == 404, path
        assert missing.json() == {"detail": "Not Found"}


def test_the_api_keeps_its_answers(client: httpx.Client) -> None:
    assert client.get("/api/health").json()["status"] == "ok"
    for path in ("/api/nothing", "/api/sessions/1/nothing", "/ws/nothing"):
        unknown = client.get(path)
        assert unknown.status_code == 404, path
        assert unknown.json() == {"detail": "Not Found"}
    assert client.delete("/api/sessions").status_code == 405
    assert client.post("/sessions/3").status_code == 404
    assert client.get("/openapi.json").json()["info"]["title"] == "Earshot station"


@pytest.mark.parametrize(
    "target",
    [
        "/..%2f..%2fetc/passwd",
        "/..%2fsecret.txt",
        "/%2e%2e/secret.txt",
        "/assets/..%2f..%2fsecret.txt",
        "/assets/%2e%2e%2f%2e%2e%2fsecret.txt",
        "/assets/..%5c..%5csecret.txt",
        "/assets/leak.txt",
        "/%00/secret.txt",
        "/../secret.txt",
    ],
)
def test_nothing_outside_the_console_is_served(station: Station, target: str) -> None:
    status, body = raw_get(station, target)
    assert status in {400, 404}, (target, status, body)
    assert SECRET not in body
    assert "root:" not in body


def test_a_console_not_built_says_how_to_build_it(client: httpx.Client, console_dir: Path) -> None:
    index = console_dir / "index.html"
    index.rename(console_dir / "index.moved")
    try:
        page = client.get("/")
        assert page.status_code == 404
        assert page.headers["content-type"].startswith("text/plain")
        assert "not built" in page.text
        assert "make console" in page.text
        assert client.get("/sessions/3").text == page.text
        assert client.get("/api/health").status_code == 200
    finally:
        (console_dir / "index.moved").rename(index)
    assert client.get("/").text == INDEX  # built later: served without a restart


def test_with_tokens_the_console_is_open_and_the_api_is_not(
    tmp_path: Path, console_dir: Path
) -> None:
    station = Station(
        tmp_path / "earshot.db",
        tmp_path / "station.log",
        args=("--tokens", str(tokens_file(tmp_path)), "--console-dir", str(console_dir)),
    )
    station.start()
    try:
        with station.client() as client:
            assert client.get("/").text == INDEX
            assert client.get("/sessions/3").text == INDEX
            assert client.get("/assets/app-1a2b.js").text == SCRIPT
            for path in ("/api/sessions", "/api/nothing", "/openapi.json", "/docs"):
                assert client.get(path).status_code == 401, path
            assert client.get("/api/sessions", headers=bearer(OPERATOR)).status_code == 200
            assert client.post("/", json={}).status_code == 401
        status, body = raw_get(station, "/..%2fapi/sessions")
        assert status in {400, 404}
        assert "sessions" not in body
    finally:
        station.stop()
