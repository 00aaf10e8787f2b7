"""Who may use the station: the operator's token, one token per robot, checked on every request.

On loopback without tokens the station is open. Once tokens are configured (and they must be
to listen on any other address), every request to the API (``/api``, but ``GET /api/health``),
the stream (``/ws``) and the API's documentation (``/docs``, ``/redoc``, ``/openapi.json``)
carries one:

- REST: ``Authorization: Bearer <token>``;
- the console stream ``/ws/sessions/{sid}``: the same header, or (browsers cannot set headers
  on a WebSocket) the query parameter ``?token=<token>``; the station's logs redact it.

The operator's token opens every route except robot ingest. A robot's token opens only that
robot's own ingest: ``PUT /api/sessions/{sid}/robots/{rid}`` and ``POST .../{rid}/poses`` and
``.../{rid}/observations`` with its own ``rid``. The operator's token does not ingest: what a
robot wrote is always written by that robot. No token, or one the station does not know, is
answered 401; a known token on a route it does not open, 403. Tokens are compared in constant
time and never logged.

Every other GET or HEAD is the console's built files (console.py), which hold no mission
data: they are open, so that a browser can load the console, which then asks for the
operator's token and sends it on every API call and as the stream's ``?token=``.
"""

from __future__ import annotations

import copy
import hmac
import json
import logging
import os
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from urllib.parse import parse_qsl

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SecretStr,
    ValidationError,
    field_validator,
    model_validator,
)
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

from earshot.station.console import first_segment, is_console_path

MIN_TOKEN_CHARS = 16
OPERATOR_ENV = "EARSHOT_OPERATOR_TOKEN"
ROBOTS_ENV = "EARSHOT_ROBOT_TOKENS"
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "::1", "localhost"})
OPEN_PATHS = frozenset({"/api/health"})
API_DOCS = frozenset({"docs", "redoc", "openapi.json"})
"""First path segments of the API's documentation, which a token guards like the API."""
CLOSE_UNAUTHORISED = 4401
_ROBOT_ID = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
_INGEST = re.compile(r"^/api/sessions/[^/]+/robots/(?P<rid>[^/]+)(?:/poses|/observations)?/?$")
_INGEST_METHODS = frozenset({"PUT", "POST"})


class AccessError(ValueError):
    """The tokens cannot be read, or are not good enough to guard the station."""


class AccessTokens(BaseModel):
    """The operator's token and each robot's: the file behind ``earshot serve --tokens``."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    operator: SecretStr = Field(description="Opens every route but robot ingest.")
    robots: dict[str, SecretStr] = Field(
        default_factory=dict, description="Robot id → its token; opens only that robot's ingest."
    )

    @field_validator("operator")
    @classmethod
    def _long_enough(cls, token: SecretStr) -> SecretStr:
        _check_token(token, "the operator token")
        return token

    @field_validator("robots")
    @classmethod
    def _robots(cls, robots: dict[str, SecretStr]) -> dict[str, SecretStr]:
        for rid, token in robots.items():
            if not _ROBOT_ID.fullmatch(rid):
                raise ValueError(f"robot id {rid!r} is not 1 to 64 of A-Z a-z 0-9 _ . -")
            _check_token(token, f"robot {rid}'s token")
        return robots

    @model_validator(mode="after")
    def _distinct(self) -> AccessTokens:
        """Refuse two holders of the same token: a token names exactly one of them."""
        tokens = [self.operator.get_secret_value()] + [
            t.get_secret_value() for t in self.robots.values()
        ]
        if len(set(tokens)) != len(tokens):
            raise ValueError("every token must be different (operator and each robot)")
        return self

    def holder(self, token: str) -> tuple[str, str | None] | None:
        """``("operator", None)``, ``("robot", rid)``, or None for a token nobody holds.

        Every known token is compared, in constant time, whichever matches.
        """
        presented = token.encode("utf-8")
        found: tuple[str, str | None] | None = None
        if hmac.compare_digest(presented, self.operator.get_secret_value().encode("utf-8")):
            found = ("operator", None)
        for rid, secret in self.robots.items():
            if hmac.compare_digest(presented, secret.get_secret_value().encode("utf-8")):
                found = ("robot", rid)
        return found


def _check_token(token: SecretStr, what: str) -> None:
    value = token.get_secret_value()
    if len(value) < MIN_TOKEN_CHARS or value != value.strip() or not value.isprintable():
        raise ValueError(f"{what} must be at least {MIN_TOKEN_CHARS} printable characters")


def load_tokens(path: Path | None, environ: Mapping[str, str] | None = None) -> AccessTokens | None:
    """The tokens of the file at `path` (TOML or JSON), else of the environment, else None.

    The file holds ``operator = "…"`` and a ``[robots]`` table of robot id = token (TOML), or
    ``{"operator": "…", "robots": {"r1": "…"}}`` (JSON). The environment: EARSHOT_OPERATOR_TOKEN
    and EARSHOT_ROBOT_TOKENS="r1:token1,r2:token2". With a file the environment is ignored.
    """
    if path is not None:
        try:
            text = path.read_text(encoding="utf-8")
            document: Any = (
                json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
            )
        except (OSError, UnicodeDecodeError, ValueError) as error:
            raise AccessError(f"{path}: cannot read the tokens ({error})") from None
        return _validated(document, str(path))
    environ = os.environ if environ is None else environ
    operator = environ.get(OPERATOR_ENV)
    robots_text = environ.get(ROBOTS_ENV, "")
    if operator is None and not robots_text.strip():
        return None
    robots: dict[str, str] = {}
    for entry in filter(None, (part.strip() for part in robots_text.split(","))):
        rid, colon, token = entry.partition(":")
        if not colon:
            raise AccessError(f"{ROBOTS_ENV}: entries are robot:token, separated by commas")
        robots[rid.strip()] = token.strip()
    return _validated({"operator": operator, "robots": robots}, "the environment")


def _validated(document: Any, where: str) -> AccessTokens:
    try:
        return AccessTokens.model_validate(document)
    except ValidationError as error:
        first = error.errors(include_url=False)[0]
        place = ".".join(str(part) for part in first["loc"])
        # The message only, never the input: it would be a token.
        raise AccessError(f"{where}: {place + ': ' if place else ''}{first['msg']}") from None


def is_loopback(host: str) -> bool:
    """Whether listening on `host` reaches this machine only."""
    return host in LOOPBACK_HOSTS or host.startswith("127.")


class TokenGate:
    """ASGI middleware: every HTTP request and WebSocket handshake shows a token that opens it."""

    def __init__(self, app: ASGIApp, tokens: AccessTokens | None) -> None:
        self.app = app
        self.tokens = tokens

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Pass the request on, or refuse it (401/403, a WebSocket closed before accepting)."""
        if self.tokens is None or scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        refusal = self._refusal(scope, self.tokens)
        if refusal is None:
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": CLOSE_UNAUTHORISED, "reason": ""})
        else:
            status, detail = refusal
            headers = {"WWW-Authenticate": "Bearer"} if status == 401 else None
            await JSONResponse({"detail": detail}, status_code=status, headers=headers)(
                scope, receive, send
            )

    @staticmethod
    def _refusal(scope: Scope, tokens: AccessTokens) -> tuple[int, str] | None:
        path: str = scope["path"]
        if scope["type"] == "http" and (path in OPEN_PATHS or _console_file(scope)):
            return None
        token = _presented(scope)
        if token is None:
            return 401, "this station needs a token: Authorization: Bearer <token>"
        holder = tokens.holder(token)
        if holder is None:
            return 401, "the station does not know this token"
        role, rid = holder
        ingest = _INGEST.fullmatch(path) if scope["type"] == "http" else None
        if ingest is not None and scope["method"] in _INGEST_METHODS:
            if role == "robot" and rid == ingest["rid"]:
                return None
            if role == "robot":
                return 403, f"robot {rid}'s token writes only as robot {rid}"
            return 403, "robot ingest takes the robot's own token, not the operator's"
        if role == "operator":
            return None
        return 403, "a robot's token opens only that robot's ingest"


def _console_file(scope: Scope) -> bool:
    """Whether an HTTP request is for the console's files: a GET off the API, stream and docs."""
    path: str = scope["path"]
    return is_console_path(scope["method"], path) and first_segment(path) not in API_DOCS


def _presented(scope: Scope) -> str | None:
    """The token of the Authorization header, or (WebSocket only) of the `token` parameter."""
    for name, value in scope["headers"]:
        if name == b"authorization":
            scheme, _, credentials = value.decode("latin-1").partition(" ")
            return credentials.strip() if scheme.lower() == "bearer" else None
    if scope["type"] == "websocket":
        query_string: bytes = scope.get("query_string", b"")
        query = query_string.decode("latin-1")
        for key, value in parse_qsl(query, keep_blank_values=True):
            if key == "token":
                return value
    return None


_QUERY_TOKEN = re.compile(r"([?&]token=)[^&\s\"]*")


class RedactTokens(logging.Filter):
    """A logging filter that blanks ``token=`` query parameters in what uvicorn logs."""

    def filter(self, record: logging.LogRecord) -> bool:
        """Rewrite the record's message and arguments; never drop it."""
        if isinstance(record.msg, str):
            record.msg = _redact(record.msg)
        if isinstance(record.args, tuple):
            record.args = tuple(_redact(a) if isinstance(a, str) else a for a in record.args)
        return True


def _redact(text: str) -> str:
    return _QUERY_TOKEN.sub(r"\1[redacted]", text)


def uvicorn_log_config() -> dict[str, Any]:
    """The logging configuration of uvicorn with RedactTokens on both of its handlers."""
    from uvicorn.config import LOGGING_CONFIG

    config = copy.deepcopy(LOGGING_CONFIG)
    config["filters"] = {"redact_tokens": {"()": f"{__name__}.RedactTokens"}}
    for handler in config["handlers"].values():
        handler["filters"] = ["redact_tokens"]
    return config
