"""The console stream: WS /ws/sessions/{sid}."""

from __future__ import annotations

import asyncio
import contextlib
import json

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from earshot.station.consoles import Console
from earshot.station.errors import NotFoundError
from earshot.station.live import LiveSession
from earshot.station.station import Station
from earshot.station.wire import ErrorMessage

router = APIRouter()

CLOSE_NO_SESSION = 4404


@router.websocket("/ws/sessions/{sid}")
async def stream(websocket: WebSocket, sid: int) -> None:
    """Hello, a snapshot, then every change: binary grid frames and JSON messages.

    The console may send ``{"type": "resync"}`` for a fresh snapshot (after a missed
    sequence number); a console that falls behind gets one without asking.
    """
    station: Station = websocket.app.state.station
    await websocket.accept()
    try:
        live = station.session(sid)
    except NotFoundError as error:
        await websocket.send_text(ErrorMessage(detail=str(error)).model_dump_json())
        await websocket.close(code=CLOSE_NO_SESSION, reason="no such session")
        return
    settings = station.settings
    console = Console(
        asyncio.get_running_loop(), settings.console_queue_bytes, settings.console_queue_messages
    )
    await asyncio.to_thread(live.subscribe, console)
    sender = asyncio.create_task(_send(websocket, live, console))
    try:
        await _receive(websocket, live, console)
    finally:
        live.unsubscribe(console)
        sender.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await sender


async def _send(websocket: WebSocket, live: LiveSession, console: Console) -> None:
    while True:
        messages = await console.take()
        if messages is None:
            await asyncio.to_thread(live.resync, console)
            continue
        for message in messages:
            if isinstance(message, bytes):
                await websocket.send_bytes(message)
            else:
                await websocket.send_text(message)


async def _receive(websocket: WebSocket, live: LiveSession, console: Console) -> None:
    try:
        while True:
            text = await websocket.receive_text()
            try:
                request = json.loads(text)
            except json.JSONDecodeError:
                request = None
            if isinstance(request, dict) and request.get("type") == "resync":
                await asyncio.to_thread(live.resync, console)
            else:
                console.offer(
                    [
                        ErrorMessage(
                            detail='the station understands {"type": "resync"}'
                        ).model_dump_json()
                    ]
                )
    except (WebSocketDisconnect, RuntimeError):
        return
