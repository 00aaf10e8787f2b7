"""Access: tokens for the operator and each robot, checked by a real station on loopback."""

from __future__ import annotations

import json
import logging
import os
import subprocess
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from station_harness import (
    EARSHOT,
    OPERATOR,
    R1,
    R2,
    Station,
    bearer,
    create_session,
    free_port,
    tokens_file,
)
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from earshot.station.access import AccessError, RedactTokens, is_loopback, load_tokens

WRONG = "nobody-holds-this-token-0123"
MICS = [[0.0, 0.1], [0.0, -0.1]]
POSES = {"seq": 0, "poses": [{"t_s": 0.0, "x_m": 1.0, "y_m": 1.0, "yaw_rad": 0.0}]}


def clean_env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if not k.startswith("EARSHOT_")}


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    directory = tmp_path_factory.mktemp("access")
    running = Station(
        directory / "earshot.db",
        directory / "station.log",
        args=("--tokens", str(tokens_file(directory))),
    )
    running.start()
    try:
        yield running
    finally:
        running.stop()


@pytest.fixture(scope="module")
def client(station: Station) -> Iterator[httpx.Client]:
    with station.client() as opened:
        yield opened


@pytest.fixture(scope="module")
def session(client: httpx.Client) -> int:
    with httpx.Client(base_url=client.base_url, headers=bearer(OPERATOR)) as operator:
        return create_session(operator)


def test_health_is_open(client: httpx.Client) -> None:
    assert client.get("/api/health").status_code == 200


def test_operator_routes_need_the_operator_token(client: httpx.Client, session: int) -> None:
    for path in ("/api/sessions", f"/api/sessions/{session}/params", "/openapi.json"):
        missing = client.get(path)
        assert missing.status_code == 401
        assert missing.headers["www-authenticate"] == "Bearer"
        assert client.get(path, headers=bearer(WRONG)).status_code == 401
        assert client.get(path, headers={"Authorization": f"Basic {OPERATOR}"}).status_code == 401
        assert client.get(path, headers=bearer(R1)).status_code == 403
        assert client.get(path, headers=bearer(OPERATOR)).status_code == 200
    refused = client.post("/api/sessions", json={"name": "x"}, headers=bearer(R1))
    assert refused.status_code == 403


def test_a_robot_writes_only_as_itself(client: httpx.Client, session: int) -> None:
    r1 = f"/api/sessions/{session}/robots/r1"
    r2 = f"/api/sessions/{session}/robots/r2"
    assert client.put(r1, json={"mics_m": MICS}).status_code == 401
    assert client.put(r1, json={"mics_m": MICS}, headers=bearer(WRONG)).status_code == 401
    assert client.put(r1, json={"mics_m": MICS}, headers=bearer(R2)).status_code == 403
    assert client.put(r1, json={"mics_m": MICS}, headers=bearer(OPERATOR)).status_code == 403
    assert client.put(r1, json={"mics_m": MICS}, headers=bearer(R1)).status_code == 200
    assert client.post(f"{r2}/poses", json=POSES, headers=bearer(R1)).status_code == 403
    assert client.post(f"{r1}/poses", json=POSES, headers=bearer(OPERATOR)).status_code == 403
    assert client.post(f"{r1}/poses", json=POSES, headers=bearer(R1)).status_code == 200
    assert client.post(f"{r1}/observations", json={}, headers=bearer(R2)).status_code == 403
    # Reading the robots is the operator's.
    listed = f"/api/sessions/{session}/robots"
    assert client.get(listed, headers=bearer(R1)).status_code == 403
    robots = client.get(listed, headers=bearer(OPERATOR)).json()["robots"]
    assert [robot["robot"] for robot in robots] == ["r1"]


def refused_handshake(url: str, **kwargs: object) -> int:
    with pytest.raises(InvalidStatus) as refused, connect(url, **kwargs):  # type: ignore[arg-type]
        pass
    return refused.value.response.status_code


def test_the_stream_needs_the_operator_token(station: Station, session: int) -> None:
    url = f"{station.ws_url}/ws/sessions/{session}"
    assert refused_handshake(url) == 403
    assert refused_handshake(f"{url}?token={WRONG}") == 403
    assert refused_handshake(f"{url}?token={R1}") == 403
    for opened in (
        connect(f"{url}?token={OPERATOR}"),
        connect(url, additional_headers=bearer(OPERATOR)),
    ):
        with opened as socket:
            assert json.loads(socket.recv(timeout=10))["type"] == "hello"


def test_tokens_never_reach_the_log(station: Station, client: httpx.Client, session: int) -> None:
    with connect(f"{station.ws_url}/ws/sessions/{session}?token={OPERATOR}") as socket:
        socket.recv(timeout=10)
    client.get("/api/sessions", headers=bearer(OPERATOR))
    log = station.log.read_text()
    assert "token=[redacted]" in log
    for token in (OPERATOR, R1, R2, WRONG):
        assert token not in log


def test_tokens_from_the_environment(tmp_path: Path) -> None:
    env = {"EARSHOT_OPERATOR_TOKEN": OPERATOR, "EARSHOT_ROBOT_TOKENS": f"r1:{R1}"}
    running = Station(tmp_path / "earshot.db", tmp_path / "station.log", env=env)
    running.start()
    try:
        with running.client() as client:
            assert client.get("/api/sessions").status_code == 401
            assert client.get("/api/sessions", headers=bearer(OPERATOR)).status_code == 200
    finally:
        running.stop()


def serve_exit(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    command = [str(EARSHOT), "serve", "--db", str(tmp_path / "x.db"), "--port", str(free_port())]
    return subprocess.run(
        [*command, *args], capture_output=True, text=True, timeout=60, env=clean_env()
    )


def test_beyond_loopback_without_tokens_exits_2(tmp_path: Path) -> None:
    done = serve_exit(tmp_path, "--host", "0.0.0.0")
    assert done.returncode == 2
    assert "needs tokens" in done.stderr
    done = serve_exit(tmp_path, "--require-tokens")
    assert done.returncode == 2
    assert "no tokens" in done.stderr


def test_a_weak_tokens_file_exits_2_without_printing_it(tmp_path: Path) -> None:
    path = tmp_path / "tokens.json"
    path.write_text(json.dumps({"operator": "short-secret", "robots": {}}))
    done = serve_exit(tmp_path, "--tokens", str(path))
    assert done.returncode == 2
    assert "at least 16" in done.stderr
    assert "short-secret" not in done.stderr + done.stdout


def test_loading_tokens(tmp_path: Path) -> None:
    toml = load_tokens(tokens_file(tmp_path))
    assert toml is not None
    assert toml.holder(OPERATOR) == ("operator", None)
    assert toml.holder(R2) == ("robot", "r2")
    assert toml.holder(WRONG) is None
    assert OPERATOR not in repr(toml)
    path = tmp_path / "tokens.json"
    path.write_text(json.dumps({"operator": OPERATOR, "robots": {"r1": R1}}))
    loaded = load_tokens(path)
    assert loaded is not None
    assert loaded.holder(R1) == ("robot", "r1")
    assert load_tokens(None, {}) is None
    env = load_tokens(
        None, {"EARSHOT_OPERATOR_TOKEN": OPERATOR, "EARSHOT_ROBOT_TOKENS": f"r9:{R1}"}
    )
    assert env is not None
    assert env.holder(R1) == ("robot", "r9")


@pytest.mark.parametrize(
    ("environ", "message"),
    [
        ({"EARSHOT_ROBOT_TOKENS": f"r1:{R1}"}, "operator"),
        ({"EARSHOT_OPERATOR_TOKEN": OPERATOR, "EARSHOT_ROBOT_TOKENS": R1}, "robot:token"),
        ({"EARSHOT_OPERATOR_TOKEN": OPERATOR, "EARSHOT_ROBOT_TOKENS": f"r1:{OPERATOR}"}, "diff"),
        ({"EARSHOT_OPERATOR_TOKEN": OPERATOR, "EARSHOT_ROBOT_TOKENS": f"r/1:{R1}"}, "robot id"),
    ],
)
def test_bad_tokens_are_refused(environ: dict[str, str], message: str) -> None:
    with pytest.raises(AccessError, match=message) as refused:
        load_tokens(None, environ)
    assert R1 not in str(refused.value)
    assert OPERATOR not in str(refused.value)


def test_redaction_and_loopback() -> None:
    record = logging.LogRecord(
        "uvicorn.error",
        logging.INFO,
        "",
        0,
        '%s - "WebSocket %s"',
        ("c", "/ws/1?a=1&token=x"),
        None,
    )
    RedactTokens().filter(record)
    assert record.getMessage() == 'c - "WebSocket /ws/1?a=1&token=[redacted]"'
    assert is_loopback("127.0.0.1")
    assert is_loopback("localhost")
    assert not is_loopback("0.0.0.0")
