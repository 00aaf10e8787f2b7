"""The store's schema as an ordered list of migrations, and the code that applies them.

The schema version is SQLite's ``PRAGMA user_version``: the number of migrations applied.
Each migration runs in one transaction together with the version bump, so a database is
always at exactly one version, also after a crash mid-migration. A database written by a
newer Earshot (a higher version than this code knows) is refused, never downgraded.

Fact tables are append-only: triggers refuse UPDATE and DELETE on them. Two kinds of rows
are not facts themselves: `candidate_ids`, the station's memory of the candidate ids it
published (so that a restart gives each region its id back), rewritten as the map changes;
and `waiting_batches` with their `waiting_observations`, observation batches received
before their robot's poses reached them (their number is claimed in `batches`), deleted in
the transaction that stores them as measurements.
"""

from __future__ import annotations

import sqlite3

from earshot.store.records import StoreError

APPLICATION_ID = 0x45415253
"""``PRAGMA application_id`` of an Earshot store ("EARS"), so another SQLite file is refused."""

Migration = tuple[str, ...]

_FACT_TABLES = (
    "sessions",
    "robots",
    "batches",
    "poses",
    "measurements",
    "parameter_changes",
    "decisions",
    "ladar_maps",
    "recordings",
)


def _append_only(table: str) -> Migration:
    return tuple(
        f"CREATE TRIGGER {table}_no_{verb.lower()} BEFORE {verb} ON {table} "
        f"BEGIN SELECT RAISE(ABORT, '{table} are facts: append-only'); END"
        for verb in ("UPDATE", "DELETE")
    )


_VERSION_1: Migration = (
    """CREATE TABLE sessions (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL CHECK (name <> ''),
        created_at TEXT NOT NULL,
        settings_json TEXT NOT NULL
    ) STRICT""",
    """CREATE TABLE robots (
        session_id INTEGER NOT NULL REFERENCES sessions (id),
        robot TEXT NOT NULL CHECK (robot <> ''),
        mics_m_json TEXT NOT NULL,
        registered_at TEXT NOT NULL,
        PRIMARY KEY (session_id, robot)
    ) STRICT""",
    """CREATE TABLE batches (
        session_id INTEGER NOT NULL,
        robot TEXT NOT NULL,
        seq INTEGER NOT NULL CHECK (seq >= 0),
        kind TEXT NOT NULL CHECK (kind IN ('poses', 'measurements')),
        received_at TEXT NOT NULL,
        PRIMARY KEY (session_id, robot, seq),
        FOREIGN KEY (session_id, robot) REFERENCES robots (session_id, robot)
    ) STRICT""",
    """CREATE TABLE poses (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL,
        robot TEXT NOT NULL,
        batch_seq INTEGER NOT NULL,
        t_s REAL NOT NULL,
        x_m REAL NOT NULL,
        y_m REAL NOT NULL,
        yaw_rad REAL NOT NULL,
        FOREIGN KEY (session_id, robot, batch_seq) REFERENCES batches (session_id, robot, seq)
    ) STRICT""",
    "CREATE INDEX poses_by_robot ON poses (session_id, robot, t_s)",
    """CREATE TABLE measurements (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL,
        robot TEXT NOT NULL,
        batch_seq INTEGER NOT NULL,
        t_s REAL NOT NULL,
        center_x_m REAL NOT NULL,
        center_y_m REAL NOT NULL,
        axis_rad REAL NOT NULL,
        spacing_m REAL NOT NULL,
        sample_rate_hz REAL NOT NULL,
        speed_of_sound_m_s REAL NOT NULL,
        energy_dbfs REAL NOT NULL,
        evidence BLOB NOT NULL,
        noise_deviation REAL NOT NULL,
        peak_lags_samples BLOB NOT NULL,
        peak_scores BLOB NOT NULL,
        FOREIGN KEY (session_id, robot, batch_seq) REFERENCES batches (session_id, robot, seq)
    ) STRICT""",
    "CREATE INDEX measurements_by_session ON measurements (session_id)",
    """CREATE TABLE parameter_changes (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL REFERENCES sessions (id),
        changed_at TEXT NOT NULL,
        who TEXT NOT NULL CHECK (who <> ''),
        parameters_json TEXT NOT NULL
    ) STRICT""",
    "CREATE INDEX parameter_changes_by_session ON parameter_changes (session_id)",
    """CREATE TABLE decisions (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL REFERENCES sessions (id),
        victim_id INTEGER NOT NULL CHECK (victim_id >= 1),
        decided_at TEXT NOT NULL,
        who TEXT NOT NULL CHECK (who <> ''),
        kind TEXT NOT NULL,
        payload_json TEXT NOT NULL
    ) STRICT""",
    "CREATE INDEX decisions_by_session ON decisions (session_id)",
    """CREATE TABLE ladar_maps (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL REFERENCES sessions (id),
        loaded_at TEXT NOT NULL,
        yaml_text TEXT NOT NULL,
        image_name TEXT NOT NULL,
        image BLOB NOT NULL
    ) STRICT""",
    "CREATE INDEX ladar_maps_by_session ON ladar_maps (session_id)",
    """CREATE TABLE recordings (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL,
        robot TEXT NOT NULL,
        file TEXT NOT NULL,
        start_s REAL NOT NULL,
        sample_rate_hz REAL NOT NULL CHECK (sample_rate_hz > 0),
        frames INTEGER NOT NULL CHECK (frames >= 0),
        channels INTEGER NOT NULL CHECK (channels >= 1),
        UNIQUE (session_id, file),
        FOREIGN KEY (session_id, robot) REFERENCES robots (session_id, robot)
    ) STRICT""",
    *(statement for table in _FACT_TABLES for statement in _append_only(table)),
)

_VERSION_2: Migration = (
    """CREATE TABLE candidate_ids (
        session_id INTEGER NOT NULL REFERENCES sessions (id),
        victim_id INTEGER NOT NULL CHECK (victim_id >= 1),
        x_m REAL NOT NULL,
        y_m REAL NOT NULL,
        listed INTEGER NOT NULL CHECK (listed IN (0, 1)),
        published_at TEXT NOT NULL,
        PRIMARY KEY (session_id, victim_id)
    ) STRICT""",
)

_VERSION_3: Migration = (
    """CREATE TABLE waiting_batches (
        id INTEGER PRIMARY KEY,
        session_id INTEGER NOT NULL,
        robot TEXT NOT NULL,
        batch_seq INTEGER NOT NULL,
        sample_rate_hz REAL NOT NULL CHECK (sample_rate_hz > 0),
        speed_of_sound_m_s REAL NOT NULL CHECK (speed_of_sound_m_s > 0),
        UNIQUE (session_id, robot, batch_seq),
        FOREIGN KEY (session_id, robot, batch_seq) REFERENCES batches (session_id, robot, seq)
    ) STRICT""",
    """CREATE TABLE waiting_observations (
        id INTEGER PRIMARY KEY,
        waiting_id INTEGER NOT NULL REFERENCES waiting_batches (id),
        t_s REAL NOT NULL,
        duration_s REAL NOT NULL,
        energy_dbfs REAL NOT NULL,
        evidence BLOB NOT NULL,
        noise_deviation REAL NOT NULL,
        peak_lags_samples BLOB NOT NULL,
        peak_lags_s BLOB NOT NULL,
        peak_scores BLOB NOT NULL
    ) STRICT""",
    "CREATE INDEX waiting_observations_by_batch ON waiting_observations (waiting_id)",
)

MIGRATIONS: tuple[Migration, ...] = (_VERSION_1, _VERSION_2, _VERSION_3)
"""Every migration in order: migration i takes a database from version i to version i + 1.

Append new migrations; never edit one that has shipped.
"""

SCHEMA_VERSION = len(MIGRATIONS)
"""The version this code writes and reads."""


def migrate(connection: sqlite3.Connection, migrations: tuple[Migration, ...] = MIGRATIONS) -> int:
    """Bring the database up to ``len(migrations)``, one transaction per migration.

    `connection` must be in autocommit mode (``isolation_level=None``). Returns the version
    the database had before. Raises StoreError for a file that is not an Earshot store or
    whose version is newer than `migrations` knows.
    """
    found = _version(connection)
    _check_ours(connection, found, len(migrations))
    for version in range(found, len(migrations)):
        connection.execute("BEGIN IMMEDIATE")
        try:
            if _version(connection) == version:  # another process may have migrated meanwhile
                for statement in migrations[version]:
                    connection.execute(statement)
                connection.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                connection.execute(f"PRAGMA user_version = {version + 1}")
            connection.execute("COMMIT")
        except BaseException:
            connection.execute("ROLLBACK")
            raise
    return found


def _version(connection: sqlite3.Connection) -> int:
    return int(connection.execute("PRAGMA user_version").fetchone()[0])


def _check_ours(connection: sqlite3.Connection, version: int, known: int) -> None:
    application_id = int(connection.execute("PRAGMA application_id").fetchone()[0])
    tables = connection.execute("SELECT count(*) FROM sqlite_schema").fetchone()[0]
    if application_id != APPLICATION_ID and (application_id != 0 or tables):
        raise StoreError("the file is an SQLite database but not an Earshot store")
    if version > known:
        raise StoreError(
            f"the store has schema version {version}, newer than this Earshot knows "
            f"(up to {known}); open it with a newer Earshot"
        )
