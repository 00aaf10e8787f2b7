"""The station's store: sessions, robots and their batches of poses and measurements.

An observation batch that arrived before its robot's poses reached it is kept as it came
(`hold_observations`) until it becomes measurements (`release_observations`): its number
is received when it arrives, so a resend is a duplicate and gaps are counted once.

`Store` is the one class the rest of Earshot uses; the operator's facts (parameters,
decisions, the LADAR map, the audio index) come from `MissionRecords`, the candidate ids
the station published from `PublishedCandidates`, the connection and its transactions
from `Database`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import MicPositions, PairGeometry
from earshot.fusion.measurement import Measurement
from earshot.poses import PoseTable
from earshot.store import validate
from earshot.store.codec import (
    MEASUREMENT_COLUMNS,
    OBSERVATION_COLUMNS,
    measurement_of_row,
    measurement_row,
    observation_of_row,
    observation_row,
)
from earshot.store.database import mics_of_json, now_text, row_id, time_of_text
from earshot.store.mission import MissionRecords
from earshot.store.published import PublishedCandidates
from earshot.store.records import (
    RobotRecord,
    SessionRecord,
    SessionSettings,
    StoreError,
    WaitingBatch,
)

BatchKind = Literal["poses", "measurements"]

_INSERT_MEASUREMENT = (
    "INSERT INTO measurements (session_id, robot, batch_seq, "
    + ", ".join(MEASUREMENT_COLUMNS)
    + ") VALUES (?, ?, ?"
    + ", ?" * len(MEASUREMENT_COLUMNS)
    + ")"
)
_SELECT_MEASUREMENTS = (
    "SELECT robot, "
    + ", ".join(MEASUREMENT_COLUMNS)
    + " FROM measurements WHERE session_id = ? ORDER BY id"
)
_INSERT_WAITING_OBSERVATION = (
    "INSERT INTO waiting_observations (waiting_id, "
    + ", ".join(OBSERVATION_COLUMNS)
    + ") VALUES (?"
    + ", ?" * len(OBSERVATION_COLUMNS)
    + ")"
)
_SELECT_WAITING_OBSERVATIONS = (
    "SELECT o.waiting_id, "
    + ", ".join(f"o.{column}" for column in OBSERVATION_COLUMNS)
    + " FROM waiting_observations AS o JOIN waiting_batches AS w ON w.id = o.waiting_id"
    + " WHERE w.session_id = ? ORDER BY o.id"
)
_SELECT_ROBOTS = """
    SELECT r.robot, r.mics_m_json, max(b.received_at), count(b.seq), coalesce(max(b.seq), -1)
    FROM robots AS r LEFT JOIN batches AS b USING (session_id, robot)
    WHERE r.session_id = :session_id AND (:robot IS NULL OR r.robot = :robot)
    GROUP BY r.rowid ORDER BY r.rowid
"""


class Store(MissionRecords, PublishedCandidates):
    """The facts of every session, in one SQLite file: open it with `Store.open(path)`.

    Sessions, robots, batches, poses, measurements, parameter changes, operator decisions,
    LADAR maps and the archived audio index; beside them the candidate ids the station
    published and the observation batches waiting for poses. Every write is one transaction.
    """

    # Sessions and robots

    def create_session(self, name: str, settings: SessionSettings | None = None) -> SessionRecord:
        """Create a session named `name` (free text) with its mission settings."""
        validate.text("session name", name)
        settings = SessionSettings() if settings is None else settings
        if not isinstance(settings, SessionSettings):
            raise StoreError("settings must be SessionSettings")
        created_at = now_text()
        with self._writing() as db:
            cursor = db.execute(
                "INSERT INTO sessions (name, created_at, settings_json) VALUES (?, ?, ?)",
                (name, created_at, settings.model_dump_json()),
            )
        return SessionRecord(row_id(cursor), name, time_of_text(created_at), settings)

    def session(self, session_id: int) -> SessionRecord:
        """The session `session_id`; StoreError if there is none."""
        with self._lock:
            self._require_session(session_id)
            row = self._db.execute(
                "SELECT id, name, created_at, settings_json FROM sessions WHERE id = ?",
                (session_id,),
            ).fetchone()
        return _session_of_row(row)

    def sessions(self) -> list[SessionRecord]:
        """Every session, oldest first."""
        with self._lock:
            rows = self._db.execute(
                "SELECT id, name, created_at, settings_json FROM sessions ORDER BY id"
            ).fetchall()
        return [_session_of_row(row) for row in rows]

    def register_robot(self, session_id: int, robot: str, mics_m: MicPositions) -> RobotRecord:
        """Add `robot` with its microphone positions (robot frame, m) to a session.

        Registering it again with the same microphones changes nothing; with other
        microphones it is refused (the stored measurements were made with the first).
        """
        validate.text("robot", robot)
        mics_m = validate.mics(mics_m)
        with self._writing() as db:
            self._require_session(session_id)
            known = self._robot_mics(session_id, robot)
            if known is None:
                db.execute(
                    "INSERT INTO robots (session_id, robot, mics_m_json, registered_at) "
                    "VALUES (?, ?, ?, ?)",
                    (session_id, robot, json.dumps(mics_m), now_text()),
                )
            elif known != mics_m:
                raise StoreError(f"robot {robot!r} is registered with mics_m {known}, not {mics_m}")
        return self.robot(session_id, robot)

    def robot(self, session_id: int, robot: str) -> RobotRecord:
        """One robot of a session, with its batch counts; StoreError if it is not registered."""
        with self._lock:
            self._require_robot(session_id, robot)
            return self._robot_records(session_id, robot)[0]

    def robots(self, session_id: int) -> list[RobotRecord]:
        """Every robot of a session in the order they were registered."""
        with self._lock:
            self._require_session(session_id)
            return self._robot_records(session_id, None)

    # Poses and measurements, in batches

    def append_poses(self, session_id: int, robot: str, batch_seq: int, poses: PoseTable) -> bool:
        """Store a batch of `robot`'s poses (robot clock, map frame) in one transaction.

        Returns False, storing nothing, when batch `batch_seq` was stored before (a resend).
        """
        validate.integer("batch_seq", batch_seq, 0)
        if not isinstance(poses, PoseTable):
            raise StoreError("poses must be a PoseTable")
        rows = [
            (session_id, robot, batch_seq, *pose)
            for pose in zip(
                poses.t_s.tolist(),
                poses.x_m.tolist(),
                poses.y_m.tolist(),
                poses.yaw_rad.tolist(),
                strict=True,
            )
        ]
        with self._writing() as db:
            if not self._claim_batch(session_id, robot, batch_seq, "poses"):
                return False
            db.executemany(
                "INSERT INTO poses (session_id, robot, batch_seq, t_s, x_m, y_m, yaw_rad) "
                "VALUES (?, ?, ?, ?, ?, ?, ?)",
                rows,
            )
        return True

    def poses(self, session_id: int, robot: str) -> PoseTable | None:
        """Every stored pose of `robot` by time (equal times in arrival order); None if none."""
        with self._lock:
            self._require_robot(session_id, robot)
            rows = self._db.execute(
                "SELECT t_s, x_m, y_m, yaw_rad FROM poses WHERE session_id = ? AND robot = ? "
                "ORDER BY t_s, id",
                (session_id, robot),
            ).fetchall()
        if not rows:
            return None
        table = np.array(rows, dtype=np.float64)
        return PoseTable(table[:, 0], table[:, 1], table[:, 2], table[:, 3])

    def append_measurements(
        self, session_id: int, robot: str, batch_seq: int, measurements: Sequence[Measurement]
    ) -> bool:
        """Store a batch of `robot`'s measurements and the batch's number in one transaction.

        Returns False, storing nothing, when batch `batch_seq` was stored before (a resend).
        A batch may be empty (every observation of it lacked a pose): its number still counts.
        """
        validate.integer("batch_seq", batch_seq, 0)
        validate.measurements(robot, measurements)
        rows = [(session_id, robot, batch_seq, *measurement_row(m)) for m in measurements]
        with self._writing() as db:
            if not self._claim_batch(session_id, robot, batch_seq, "measurements"):
                return False
            db.executemany(_INSERT_MEASUREMENT, rows)
        return True

    def measurements(self, session_id: int) -> list[Measurement]:
        """Every measurement of a session, of every robot, in the order they were stored."""
        with self._lock:
            self._require_session(session_id)
            return [
                measurement_of_row(row)
                for row in self._db.execute(_SELECT_MEASUREMENTS, (session_id,))
            ]

    def hold_observations(
        self,
        session_id: int,
        robot: str,
        batch_seq: int,
        sample_rate_hz: float,
        speed_of_sound_m_s: float,
        observations: Sequence[Observation],
    ) -> bool:
        """Keep a batch of `robot`'s observations that waits for poses, in one transaction.

        The batch's number is received from now on (it counts in the robot's batches);
        `release_observations` turns it into measurements. Returns False, storing nothing,
        when batch `batch_seq` was received before (a resend).
        """
        validate.integer("batch_seq", batch_seq, 0)
        rate_hz = validate.positive("sample_rate_hz", sample_rate_hz)
        c_m_s = validate.positive("speed_of_sound_m_s", speed_of_sound_m_s)
        with self._writing() as db:
            mics = self._require_robot(session_id, robot)
            validate.observations(observations, PairGeometry.from_mics(mics, rate_hz, c_m_s))
            if not self._claim_batch(session_id, robot, batch_seq, "measurements"):
                return False
            cursor = db.execute(
                "INSERT INTO waiting_batches (session_id, robot, batch_seq, sample_rate_hz, "
                "speed_of_sound_m_s) VALUES (?, ?, ?, ?, ?)",
                (session_id, robot, batch_seq, rate_hz, c_m_s),
            )
            waiting_id = row_id(cursor)
            db.executemany(
                _INSERT_WAITING_OBSERVATION,
                [(waiting_id, *observation_row(observation)) for observation in observations],
            )
        return True

    def release_observations(
        self, session_id: int, robot: str, batch_seq: int, measurements: Sequence[Measurement]
    ) -> None:
        """Store the measurements a waiting batch became and forget the batch, in one transaction.

        StoreError, changing nothing, when `batch_seq` is none of `robot`'s waiting batches
        or a measurement is bad.
        """
        validate.integer("batch_seq", batch_seq, 0)
        validate.measurements(robot, measurements)
        rows = [(session_id, robot, batch_seq, *measurement_row(m)) for m in measurements]
        with self._writing() as db:
            waiting_id = self._waiting_id(session_id, robot, batch_seq)
            db.executemany(_INSERT_MEASUREMENT, rows)
            self._forget_waiting(waiting_id)

    def discard_observations(self, session_id: int, robot: str, batch_seq: int) -> None:
        """Forget a waiting batch that cannot become measurements; its number stays received."""
        validate.integer("batch_seq", batch_seq, 0)
        with self._writing():
            self._forget_waiting(self._waiting_id(session_id, robot, batch_seq))

    def waiting_batches(self, session_id: int) -> list[WaitingBatch]:
        """Every observation batch of a session waiting for poses, in the order they came."""
        with self._lock:
            self._require_session(session_id)
            batches = self._db.execute(
                "SELECT id, robot, batch_seq, sample_rate_hz, speed_of_sound_m_s "
                "FROM waiting_batches WHERE session_id = ? ORDER BY id",
                (session_id,),
            ).fetchall()
            rows = self._db.execute(_SELECT_WAITING_OBSERVATIONS, (session_id,)).fetchall()
        observations: dict[int, list[Observation]] = {}
        for waiting_id, *columns in rows:
            observations.setdefault(waiting_id, []).append(observation_of_row(tuple(columns)))
        return [
            WaitingBatch(robot, seq, rate_hz, c_m_s, tuple(observations[waiting_id]))
            for waiting_id, robot, seq, rate_hz, c_m_s in batches
        ]

    def _waiting_id(self, session_id: int, robot: str, batch_seq: int) -> int:
        """The row of `robot`'s waiting batch `batch_seq`; StoreError if it waits no more."""
        self._require_robot(session_id, robot)
        row = self._db.execute(
            "SELECT id FROM waiting_batches WHERE session_id = ? AND robot = ? AND batch_seq = ?",
            (session_id, robot, batch_seq),
        ).fetchone()
        if row is None:
            raise StoreError(f"robot {robot!r} has no batch {batch_seq} waiting for poses")
        waiting_id: int = row[0]
        return waiting_id

    def _forget_waiting(self, waiting_id: int) -> None:
        self._db.execute("DELETE FROM waiting_observations WHERE waiting_id = ?", (waiting_id,))
        self._db.execute("DELETE FROM waiting_batches WHERE id = ?", (waiting_id,))

    def _robot_records(self, session_id: int, robot: str | None) -> list[RobotRecord]:
        """The robots of a session with their batch counts: all of them, or just `robot`."""
        rows = self._db.execute(
            _SELECT_ROBOTS, {"session_id": session_id, "robot": robot}
        ).fetchall()
        return [
            RobotRecord(
                robot=robot,
                mics_m=mics_of_json(mics_json),
                last_seen_at=None if last_seen is None else time_of_text(last_seen),
                batches=batches,
                missing_batches=highest_seq + 1 - batches,
            )
            for robot, mics_json, last_seen, batches, highest_seq in rows
        ]

    def _claim_batch(self, session_id: int, robot: str, batch_seq: int, kind: BatchKind) -> bool:
        """Record batch `batch_seq` as received; False if it was already (a resend)."""
        self._require_robot(session_id, robot)
        cursor = self._db.execute(
            "INSERT INTO batches (session_id, robot, seq, kind, received_at) "
            "VALUES (?, ?, ?, ?, ?) ON CONFLICT (session_id, robot, seq) DO NOTHING",
            (session_id, robot, batch_seq, kind, now_text()),
        )
        if cursor.rowcount == 1:
            return True
        (stored_kind,) = self._db.execute(
            "SELECT kind FROM batches WHERE session_id = ? AND robot = ? AND seq = ?",
            (session_id, robot, batch_seq),
        ).fetchone()
        if stored_kind != kind:
            raise StoreError(
                f"robot {robot!r} batch {batch_seq} was a batch of {stored_kind}, not of {kind}: "
                "poses and observations share one sequence"
            )
        return False


def _session_of_row(row: tuple[Any, ...]) -> SessionRecord:
    session_id, name, created_at, settings_json = row
    return SessionRecord(
        session_id,
        name,
        time_of_text(created_at),
        SessionSettings.model_validate_json(settings_json),
    )
