"""The operator console's built files (`make console`: frontend/dist), served beside the API.

Every GET or HEAD that no route answers and that is not under /api or /ws is the console's:
a file of the built console as it is, anything else `index.html` (a client-side route such
as /sessions/3), except a name with an extension, which is a file that is missing (404).
`index.html` is revalidated on every load, `assets/` (content-hashed names) kept for a year.
Paths with `.` or `..` segments are refused, and so is every file outside the directory
(links included). Without a built console the console's paths answer a short page saying
how to build one. The files hold no mission data: the token gate (access.py) lets them
through, and the console then sends its token on every API call.
"""

from __future__ import annotations

from pathlib import Path

from starlette.exceptions import HTTPException
from starlette.responses import PlainTextResponse, Response
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Receive, Scope, Send

API_ROOTS = frozenset({"api", "ws"})
"""First path segments that are never the console's: the REST API and the stream."""

INDEX = "index.html"
ASSETS = "assets/"
ASSET_CACHE = "public, max-age=31536000, immutable"


def first_segment(path: str) -> str:
    """The first segment of a URL path ("api" for /api/sessions, "" for /)."""
    return path.lstrip("/").split("/", 1)[0]


def is_console_path(method: str, path: str) -> bool:
    """Whether a request is one the console's files may answer: a GET or HEAD off the API."""
    return method in ("GET", "HEAD") and first_segment(path) not in API_ROOTS


class ConsoleFiles:
    """ASGI app behind every route: the console's files, else `not_found` (the JSON 404)."""

    def __init__(self, directory: Path | None, not_found: ASGIApp) -> None:
        """Serve the built console in `directory` (None: there is none)."""
        self.directory = directory
        self.not_found = not_found
        self._files = (
            None if directory is None else StaticFiles(directory=directory, check_dir=False)
        )

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Answer a console path with a file, index.html or the not-built page."""
        if scope["type"] != "http" or not is_console_path(scope["method"], scope["path"]):
            await self.not_found(scope, receive, send)
            return
        response = await self._response(scope)
        if response is None:
            await self.not_found(scope, receive, send)
            return
        await response(scope, receive, send)

    async def _response(self, scope: Scope) -> Response | None:
        """The file, index.html or the not-built page; None for a path refused or missing."""
        segments = [part for part in scope["path"].split("/") if part]
        if any(part in (".", "..") or "\\" in part or "\0" in part for part in segments):
            return None
        if self._files is None or self.directory is None or not (self.directory / INDEX).is_file():
            return PlainTextResponse(self._not_built(), status_code=404)
        relative = "/".join(segments)
        if relative and relative != INDEX:
            try:
                response = await self._files.get_response(relative, scope)
            except HTTPException:
                if "." in segments[-1]:
                    return None
            else:
                if relative.startswith(ASSETS):
                    response.headers["Cache-Control"] = ASSET_CACHE
                return response
        index = await self._files.get_response(INDEX, scope)
        index.headers["Cache-Control"] = "no-cache"
        return index

    def _not_built(self) -> str:
        where = (
            "no console directory is set (EARSHOT_CONSOLE_DIR)"
            if self.directory is None
            else f"{self.directory} holds no {INDEX}"
        )
        return (
            f"The Earshot console is not built: {where}.\n"
            "Build it with `make console` (npm ci && npm run build in frontend/), or point "
            "EARSHOT_CONSOLE_DIR or `earshot serve --console-dir` at a built console, "
            "then reload.\n"
            "The station is running: its API is under /api (GET /api/health).\n"
        )
