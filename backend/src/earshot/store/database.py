"""The store's connection to its SQLite file: opening, durability, transactions, lookups.

Each write is one transaction, committed before the call returns, so a fact the caller
was told about is on disk; a refused write (StoreError) leaves nothing behind. The file
is in WAL mode with ``synchronous=FULL``: a commit survives ``kill -9`` of the station
(WAL alone gives that) and also a power cut or an OS crash (FULL syncs the WAL at every
commit, which NORMAL does not), because a batch the store accepted is a batch the robot
may drop from its resend buffer.

Calls are serialised by a lock, so one store may be shared between threads. A long read
beside live writes (re-fusing a whole session) is best done through a second store on
the same file: WAL lets it read a consistent snapshot while the first keeps writing.
"""

from __future__ import annotations

import datetime
import json
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import Self

from earshot.dsp.geometry import MicPositions
from earshot.store import validate
from earshot.store.records import StoreError
from earshot.store.schema import migrate

_BUSY_TIMEOUT_MS = 5000


class Database:
    """An open, migrated store file and the transactions and lookups every fact needs."""

    def __init__(self, connection: sqlite3.Connection, path: Path) -> None:
        self._db = connection
        self._lock = threading.RLock()
        self.path = path

    @classmethod
    def open(cls, path: Path) -> Self:
        """Open the store at `path`, creating its directory and the database, and migrate it.

        Raises StoreError for a file that is not an Earshot store, a schema newer than
        this code, or a filesystem without WAL support.
        """
        path.parent.mkdir(parents=True, exist_ok=True)
        connection = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        try:
            _configure(connection)
            migrate(connection)
        except sqlite3.DatabaseError as error:
            connection.close()
            raise StoreError(f"{path}: cannot be used as a store ({error})") from None
        except BaseException:
            connection.close()
            raise
        return cls(connection, path)

    def close(self) -> None:
        """Close the database; every write made through this store is already committed."""
        with self._lock:
            self._db.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()

    @contextmanager
    def _writing(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: committed at the end, rolled back on any error."""
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
                self._db.execute("COMMIT")
            except sqlite3.IntegrityError as error:
                self._rollback()
                raise StoreError(f"refused by the store's constraints: {error}") from None
            except BaseException:
                self._rollback()
                raise

    def _rollback(self) -> None:
        if self._db.in_transaction:
            self._db.execute("ROLLBACK")

    def _require_session(self, session_id: int) -> None:
        validate.integer("session id", session_id, 1)
        if not self._db.execute("SELECT 1 FROM sessions WHERE id = ?", (session_id,)).fetchone():
            raise StoreError(f"no session {session_id}")

    def _robot_mics(self, session_id: int, robot: str) -> MicPositions | None:
        row = self._db.execute(
            "SELECT mics_m_json FROM robots WHERE session_id = ? AND robot = ?",
            (session_id, robot),
        ).fetchone()
        return None if row is None else mics_of_json(row[0])

    def _require_robot(self, session_id: int, robot: str) -> MicPositions:
        """The microphones of `robot`, which must be registered in the session."""
        self._require_session(session_id)
        validate.text("robot", robot)
        mics = self._robot_mics(session_id, robot)
        if mics is None:
            raise StoreError(f"no robot {robot!r} in session {session_id}")
        return mics


def _configure(connection: sqlite3.Connection) -> None:
    """WAL, synchronous=FULL (see the module's docstring), foreign keys, a busy timeout."""
    connection.execute(f"PRAGMA busy_timeout = {_BUSY_TIMEOUT_MS}")
    (mode,) = connection.execute("PRAGMA journal_mode = WAL").fetchone()
    if mode != "wal":
        raise StoreError(f"the filesystem does not support WAL mode (journal mode is {mode})")
    connection.execute("PRAGMA synchronous = FULL")
    connection.execute("PRAGMA foreign_keys = ON")


def now_text() -> str:
    """The current UTC time as stored: ISO 8601 to the microsecond (sorts as it reads)."""
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="microseconds")


def time_of_text(text: str) -> datetime.datetime:
    """The UTC time of a stored `now_text`."""
    return datetime.datetime.fromisoformat(text)


def row_id(cursor: sqlite3.Cursor) -> int:
    """The id of the row an INSERT through `cursor` just added."""
    if cursor.lastrowid is None:
        raise StoreError("the database returned no id for a new row")
    return cursor.lastrowid


def mics_of_json(text: str) -> MicPositions:
    """Microphone positions stored as JSON ``[[x, y], [x, y]]``."""
    (x0, y0), (x1, y1) = json.loads(text)
    return (x0, y0), (x1, y1)
