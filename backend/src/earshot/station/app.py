"""The station's web application: REST under /api, the console stream under /ws, the console."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Mapping
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from earshot.station.access import TokenGate
from earshot.station.console import ConsoleFiles
from earshot.station.errors import StationError
from earshot.station.routes import bundles, exports, maps, robots, sessions, stream, victims
from earshot.station.settings import StationSettings
from earshot.station.station import Station


def create_app(settings: StationSettings) -> FastAPI:
    """The application; its lifespan opens the store and rebuilds every session."""

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        station = await asyncio.to_thread(Station, settings)
        app.state.station = station
        try:
            yield
        finally:
            await asyncio.to_thread(station.close)

    app = FastAPI(
        title="Earshot station",
        version="1",
        summary="Sessions, robot ingest, the live sound map, victims and exports.",
        lifespan=lifespan,
    )

    @app.exception_handler(StationError)
    async def refused(_request: Request, error: StationError) -> JSONResponse:
        return JSONResponse({"detail": str(error)}, status_code=error.status)

    @app.exception_handler(RequestValidationError)
    async def invalid(_request: Request, error: RequestValidationError) -> JSONResponse:
        # Where and what, without the input: it may hold what JSON cannot carry (NaN).
        detail = [
            {"loc": list(e["loc"]), "msg": e["msg"], "type": e["type"]} for e in error.errors()
        ]
        return JSONResponse({"detail": detail}, status_code=422)

    _document_tokens(app)
    for module in (bundles, sessions, robots, victims, maps, exports, stream):
        app.include_router(module.router)
    # What no route answers: the console's files, else the JSON 404 (and 405s stay 405s).
    app.router.default = ConsoleFiles(settings.console_dir, app.router.default)
    app.add_middleware(
        BodyLimit,
        max_bytes=settings.max_request_bytes,
        uploads={bundles.IMPORT_PATH: settings.max_upload_bytes},
    )
    # Outermost: a request without a token that opens it is refused before its body is read.
    app.add_middleware(TokenGate, tokens=settings.tokens)
    return app


def _document_tokens(app: FastAPI) -> None:
    """Name the bearer tokens in the OpenAPI document (optional: loopback needs none)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            document = generate()
            document.setdefault("components", {})["securitySchemes"] = {
                "bearer": {
                    "type": "http",
                    "scheme": "bearer",
                    "description": "The operator's token, or on its own ingest a robot's "
                    "(station/access.py); needed once the station has tokens.",
                }
            }
            document["security"] = [{}, {"bearer": []}]
            app.openapi_schema = document
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]


class BodyLimit:
    """Refuse request bodies over their limit with 413 and a JSON message, before any route.

    A declared Content-Length over the limit is refused at once. A request to one of the
    `uploads` paths (path → its limit, bytes) streams its body through to the route, which
    spools it to a temporary file, counting it: once the count passes the limit the route
    is told the client left, whatever it would answer is dropped, and the 413 goes out
    instead. Every other body is read whole first, up to `max_bytes`, and refused as soon
    as it passes it (a robot's batch reaches its route whole, or not at all).
    """

    def __init__(self, app: ASGIApp, max_bytes: int, uploads: Mapping[str, int]) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.uploads = dict(uploads)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Pass HTTP requests on (an upload streamed, any other with its whole body), or 413."""
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        upload_limit = self.uploads.get(scope["path"])
        limit = self.max_bytes if upload_limit is None else upload_limit
        declared = dict(scope["headers"]).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > limit):
            await _refuse(send, limit)
        elif upload_limit is None:
            await self._buffered(scope, receive, send)
        else:
            await self._streamed(scope, receive, send, upload_limit)

    async def _buffered(self, scope: Scope, receive: Receive, send: Send) -> None:
        chunks: list[bytes] = []
        size = 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await _refuse(send, self.max_bytes)
                return
            chunks.append(chunk)
            if not message.get("more_body", False):
                break
        body = b"".join(chunks)
        delivered = False

        async def replay() -> Message:
            nonlocal delivered
            if delivered:
                return await receive()
            delivered = True
            return {"type": "http.request", "body": body, "more_body": False}

        await self.app(scope, replay, send)

    async def _streamed(self, scope: Scope, receive: Receive, send: Send, limit: int) -> None:
        received = 0
        over = False
        started = False

        async def counted() -> Message:
            nonlocal received, over
            if over:
                return {"type": "http.disconnect"}
            message = await receive()
            received += len(message.get("body", b""))
            if received > limit:
                over = True
                return {"type": "http.disconnect"}
            return message

        async def unless_over(message: Message) -> None:
            nonlocal started
            if over:
                return
            started = True
            await send(message)

        await self.app(scope, counted, unless_over)
        if over and not started:
            await _refuse(send, limit)


async def _refuse(send: Send, limit: int) -> None:
    """Answer 413: the body is over `limit` bytes."""
    response = JSONResponse(
        {"detail": f"request body over the station's limit of {limit} bytes"}, status_code=413
    )
    await send(
        {
            "type": "http.response.start",
            "status": response.status_code,
            "headers": response.raw_headers,
        }
    )
    await send({"type": "http.response.body", "body": response.body})
