"""The station: the store and one live session per session in it."""

from __future__ import annotations

import threading

from earshot.fusion.fuse import warm_up
from earshot.station.errors import InvalidError, NotFoundError
from earshot.station.live import LiveSession
from earshot.station.settings import StationSettings
from earshot.store import SessionSettings, Store, StoreError


class Station:
    """Every session of one store, rebuilt from it when the station starts."""

    def __init__(self, settings: StationSettings) -> None:
        """Open (create, migrate) the store and rebuild every session from it.

        The fusion's kernels are loaded first (`fusion.fuse.warm_up`), so that no robot's
        first batch waits for them.
        """
        warm_up()
        self.settings = settings
        self.store = Store.open(settings.db)
        self._lock = threading.Lock()
        self._sessions: dict[int, LiveSession] = {}
        for record in self.store.sessions():
            self._sessions[record.id] = LiveSession(self.store, record, settings)

    def sessions(self) -> list[LiveSession]:
        """Every session, oldest first."""
        with self._lock:
            return [self._sessions[key] for key in sorted(self._sessions)]

    def session(self, session_id: int) -> LiveSession:
        """The live session `session_id`; NotFoundError if there is none."""
        with self._lock:
            live = self._sessions.get(session_id)
        if live is None:
            raise NotFoundError(f"no session {session_id}")
        return live

    def create_session(self, name: str, settings: SessionSettings) -> LiveSession:
        """A new, empty session."""
        try:
            record = self.store.create_session(name, settings)
        except StoreError as error:
            raise InvalidError(str(error)) from None
        live = LiveSession(self.store, record, self.settings)
        with self._lock:
            self._sessions[record.id] = live
        return live

    def close(self) -> None:
        """Stop every session's worker and close the store (everything is committed)."""
        for live in self.sessions():
            live.close()
        self.store.close()
