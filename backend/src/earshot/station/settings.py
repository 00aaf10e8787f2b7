"""The station's settings: one model, filled from the command line (`earshot serve`)."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from earshot.station.access import AccessTokens

CONSOLE_DIR_ENV = "EARSHOT_CONSOLE_DIR"
REPO_CONSOLE_DIR = Path(__file__).resolve().parents[4] / "frontend" / "dist"
"""Where `make console` builds the console when Earshot runs from its source tree (the
Docker image keeps the same layout under /app, and sets EARSHOT_CONSOLE_DIR too)."""


def default_console_dir() -> Path | None:
    """Where the console's built files are by default.

    EARSHOT_CONSOLE_DIR if set; else the source tree's frontend/dist (built or not yet)
    when Earshot runs from one; else None.
    """
    configured = os.environ.get(CONSOLE_DIR_ENV, "").strip()
    if configured:
        return Path(configured)
    return REPO_CONSOLE_DIR if REPO_CONSOLE_DIR.parent.is_dir() else None


class StationSettings(BaseModel):
    """Where the station keeps its store, where it listens, and the limits it enforces."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    db: Path = Field(Path("var/earshot.db"), description="The SQLite store (created if missing).")
    host: str = Field("127.0.0.1", description="Address to listen on.")
    port: int = Field(8000, ge=0, le=65535, description="TCP port to listen on.")
    tokens: AccessTokens | None = Field(
        None, description="Who may use the station (access.py); None: open, loopback only."
    )
    console_dir: Path | None = Field(
        default_factory=default_console_dir,
        description="The console's built files (index.html, assets/), served at /; read on "
        "every request, so a console built later is served without a restart. None: none.",
    )
    max_request_bytes: int = Field(
        32 * 1024 * 1024,
        ge=1024,
        description="Largest request body (robot batches, maps), bytes; read whole before its "
        "route runs. A bundle upload has its own limit, `max_upload_bytes`.",
    )
    max_upload_bytes: int = Field(
        512 * 1024 * 1024,
        ge=1024,
        description="Largest session bundle upload (POST /api/sessions/import), bytes; it "
        "streams to a temporary file, and may unpack to `max_unpacked_bytes`.",
    )
    max_batch_items: int = Field(
        20_000, ge=1, description="Most poses or observations in one robot batch."
    )
    max_waiting_batches: int = Field(
        256, ge=1, description="Observation batches a robot may have waiting for their poses."
    )
    console_queue_bytes: int = Field(
        8 * 1024 * 1024,
        ge=1024,
        description="A console whose unsent messages pass this gets a fresh snapshot instead.",
    )
    console_queue_messages: int = Field(
        2000, ge=1, description="The same bound counted in messages."
    )
    frame_max_bytes: int = Field(
        1024 * 1024, ge=1024, description="Snapshot bands are cut to frames of at most this size."
    )
    refuse_settle_s: float = Field(
        0.05,
        ge=0.0,
        le=5.0,
        description="A re-fuse waits this long for further parameter changes (a dragged slider).",
    )
    max_grid_cells: int = Field(
        16_000_000,
        ge=1,
        description="Largest sound grid (4000 × 4000 cells: 200 m at 5 cm); a pose, map or "
        "cell size that needs more is refused.",
    )
    candidate_refresh_s: float = Field(
        0.1, ge=0.0, le=10.0, description="Candidates are refreshed at most this often."
    )

    @property
    def max_unpacked_bytes(self) -> int:
        """Largest bundle once unpacked, bytes: twice `max_upload_bytes`.

        A small archive that unpacks to more is refused.
        """
        return 2 * self.max_upload_bytes
