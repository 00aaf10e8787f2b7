"""`earshot serve`: the station on uvicorn."""

from __future__ import annotations

import uvicorn

from earshot.station.access import AccessError, is_loopback, uvicorn_log_config
from earshot.station.app import create_app
from earshot.station.settings import StationSettings
from earshot.store import Store


def serve(settings: StationSettings) -> None:
    """Run the station until interrupted (Ctrl-C or SIGTERM stop it cleanly).

    Raises AccessError when it would listen beyond loopback without tokens, and StoreError
    when the store cannot be opened, both before listening.
    """
    if settings.tokens is None and not is_loopback(settings.host):
        raise AccessError(
            f"listening on {settings.host} needs tokens: pass --tokens FILE or set "
            "EARSHOT_OPERATOR_TOKEN and EARSHOT_ROBOT_TOKENS (see `earshot serve --help`)"
        )
    Store.open(settings.db).close()
    uvicorn.run(
        create_app(settings),
        host=settings.host,
        port=settings.port,
        log_level="info",
        log_config=uvicorn_log_config(),
        ws_max_size=1024 * 1024,
        ws_per_message_deflate=False,
    )
