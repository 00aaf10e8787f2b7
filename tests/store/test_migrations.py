"""The schema is versioned: migrated from nothing, step by step, never downgraded."""

import sqlite3
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest

from earshot.dsp.estimator import Observation
from earshot.store import SCHEMA_VERSION, Store, StoreError
from earshot.store.schema import APPLICATION_ID, MIGRATIONS, migrate


def pragma(path: Path, name: str) -> int:
    with closing(sqlite3.connect(path)) as raw:
        return int(raw.execute(f"PRAGMA {name}").fetchone()[0])


def raw_connection(path: Path) -> sqlite3.Connection:
    return sqlite3.connect(path, isolation_level=None)


def test_an_empty_file_is_migrated_to_the_current_version(tmp_path: Path) -> None:
    path = tmp_path / "earshot.db"
    path.touch()
    with Store.open(path) as store:
        session = store.create_session("s")
    assert pragma(path, "user_version") == SCHEMA_VERSION == len(MIGRATIONS)
    assert pragma(path, "application_id") == APPLICATION_ID
    with Store.open(path) as store:
        assert store.sessions() == [session]


def test_migrate_reports_the_version_it_found(tmp_path: Path) -> None:
    with closing(raw_connection(tmp_path / "earshot.db")) as connection:
        assert migrate(connection) == 0
        assert migrate(connection) == SCHEMA_VERSION


def test_a_later_migration_runs_on_the_data_of_the_earlier_ones(tmp_path: Path) -> None:
    path = tmp_path / "earshot.db"
    with Store.open(path) as store:
        store.create_session("before")
    extra = ("ALTER TABLE sessions ADD COLUMN site TEXT NOT NULL DEFAULT 'arena'",)
    with closing(raw_connection(path)) as connection:
        assert migrate(connection, (*MIGRATIONS, extra)) == SCHEMA_VERSION
        assert connection.execute("SELECT name, site FROM sessions").fetchall() == [
            ("before", "arena")
        ]
    assert pragma(path, "user_version") == SCHEMA_VERSION + 1


def test_a_version_1_store_gains_the_published_candidates_and_keeps_its_facts(
    tmp_path: Path,
) -> None:
    path = tmp_path / "earshot.db"
    at = "2026-12-14T10:00:00.000000+00:00"
    with closing(raw_connection(path)) as connection:
        migrate(connection, MIGRATIONS[:1])
        connection.execute(
            "INSERT INTO sessions (name, created_at, settings_json) VALUES ('before', ?, '{}')",
            (at,),
        )
        connection.execute(
            "INSERT INTO decisions (session_id, victim_id, decided_at, who, kind, payload_json) "
            "VALUES (1, 3, ?, 'kim', 'confirm', '{\"x_m\": 1.0, \"y_m\": 2.0}')",
            (at,),
        )
    with Store.open(path) as store:
        assert [(d.victim_id, d.kind) for d in store.decisions(1)] == [(3, "confirm")]
        assert store.published_candidates(1) == []
        store.publish_candidates(1, {4: (1.0, 1.0)})
    assert pragma(path, "user_version") == SCHEMA_VERSION


def test_a_version_2_store_gains_the_waiting_batches_and_keeps_its_facts(tmp_path: Path) -> None:
    path = tmp_path / "earshot.db"
    at = "2026-12-14T10:00:00.000000+00:00"
    with closing(raw_connection(path)) as connection:
        migrate(connection, MIGRATIONS[:2])
        connection.execute(
            "INSERT INTO sessions (name, created_at, settings_json) VALUES ('before', ?, '{}')",
            (at,),
        )
        connection.execute(
            "INSERT INTO robots (session_id, robot, mics_m_json, registered_at) "
            "VALUES (1, 'r1', '[[0.0, 0.1], [0.0, -0.1]]', ?)",
            (at,),
        )
        connection.execute(
            "INSERT INTO batches (session_id, robot, seq, kind, received_at) "
            "VALUES (1, 'r1', 0, 'measurements', ?)",
            (at,),
        )
    observation = Observation(0.5, 0.085, -20.0, np.zeros(57, np.float32), 0.05, ())
    with Store.open(path) as store:
        assert store.robot(1, "r1").batches == 1
        assert store.waiting_batches(1) == []
        assert store.hold_observations(1, "r1", 1, 48000.0, 343.0, [observation])
        assert not store.hold_observations(1, "r1", 0, 48000.0, 343.0, [observation])
        assert [batch.seq for batch in store.waiting_batches(1)] == [1]
    assert pragma(path, "user_version") == SCHEMA_VERSION


def test_a_failing_migration_leaves_the_previous_version_whole(tmp_path: Path) -> None:
    path = tmp_path / "earshot.db"
    Store.open(path).close()
    broken = ("CREATE TABLE half_done (x INTEGER)", "ALTER TABLE no_such_table ADD COLUMN y")
    with closing(raw_connection(path)) as connection, pytest.raises(sqlite3.OperationalError):
        migrate(connection, (*MIGRATIONS, broken))
    assert pragma(path, "user_version") == SCHEMA_VERSION
    with closing(sqlite3.connect(path)) as raw:
        tables = {name for (name,) in raw.execute("SELECT name FROM sqlite_schema")}
    assert "half_done" not in tables
    assert "sessions" in tables


def test_a_database_newer_than_the_code_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "earshot.db"
    with Store.open(path) as store:
        store.create_session("from the future")
    with closing(raw_connection(path)) as connection:
        connection.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(StoreError, match=f"schema version {SCHEMA_VERSION + 1}, newer"):
        Store.open(path)
    assert pragma(path, "user_version") == SCHEMA_VERSION + 1


def test_another_programs_database_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "other.db"
    with closing(raw_connection(path)) as connection:
        connection.execute("CREATE TABLE notes (text TEXT)")
    with pytest.raises(StoreError, match="not an Earshot store"):
        Store.open(path)


def test_a_file_that_is_not_a_database_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "earshot.db"
    path.write_bytes(b"this is a victim sheet, not a database" * 100)
    with pytest.raises(StoreError, match="cannot be used as a store"):
        Store.open(path)
