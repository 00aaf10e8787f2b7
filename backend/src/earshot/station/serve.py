"""`earshot serve`: the station on uvicorn."""

from __future__ import annotations

import uvicorn

from earshot.station.app import create_app
from earshot.station.settings import StationSettings
from earshot.store import Store


def serve(settings: StationSettings) -> None:
    """Run the station until interrupted (Ctrl-C or SIGTERM stop it cleanly).

    Raises StoreError before listening when the store cannot be opened.
    """
    Store.open(settings.db).close()
    uvicorn.run(
        create_app(settings),
        host=settings.host,
        port=settings.port,
        log_level="info",
        ws_max_size=1024 * 1024,
        ws_per_message_deflate=False,
    )
