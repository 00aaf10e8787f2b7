"""The operator's side of a session's facts: parameter changes, decisions, the LADAR map, audio."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from earshot.params import Parameters
from earshot.store import validate
from earshot.store.database import Database, now_text, row_id, time_of_text
from earshot.store.records import (
    ArchivedRecording,
    Decision,
    DecisionKind,
    LadarMap,
    ParameterChange,
    StoreError,
)


class MissionRecords(Database):
    """Parameter changes, operator decisions, LADAR maps and the archived audio index."""

    def change_parameters(
        self, session_id: int, parameters: Parameters, who: str
    ) -> ParameterChange:
        """Record that `who` set the session's parameters to `parameters` (all of them)."""
        if not isinstance(parameters, Parameters):
            raise StoreError("parameters must be Parameters")
        validate.text("who", who)
        changed_at = now_text()
        with self._writing() as db:
            self._require_session(session_id)
            cursor = db.execute(
                "INSERT INTO parameter_changes (session_id, changed_at, who, parameters_json) "
                "VALUES (?, ?, ?, ?)",
                (session_id, changed_at, who, parameters.model_dump_json()),
            )
        return ParameterChange(row_id(cursor), time_of_text(changed_at), who, parameters)

    def parameter_changes(self, session_id: int) -> list[ParameterChange]:
        """Every parameter change of a session, in the order they were made."""
        with self._lock:
            self._require_session(session_id)
            rows = self._db.execute(
                "SELECT id, changed_at, who, parameters_json FROM parameter_changes "
                "WHERE session_id = ? ORDER BY id",
                (session_id,),
            ).fetchall()
        return [
            ParameterChange(
                change_id, time_of_text(at), who, Parameters.model_validate_json(parameters)
            )
            for change_id, at, who, parameters in rows
        ]

    def parameters(self, session_id: int) -> Parameters:
        """The session's current parameters: the last change, or the defaults if none."""
        changes = self.parameter_changes(session_id)
        return changes[-1].parameters if changes else Parameters()

    def record_decision(
        self,
        session_id: int,
        victim_id: int,
        who: str,
        kind: DecisionKind,
        payload: Mapping[str, Any],
    ) -> Decision:
        """Record `who`'s decision of `kind` about victim `victim_id`; `payload`: a JSON object."""
        validate.integer("victim_id", victim_id, 1)
        validate.text("who", who)
        kind = validate.decision_kind(kind)
        payload_json = validate.json_object("payload", payload)
        decided_at = now_text()
        with self._writing() as db:
            self._require_session(session_id)
            cursor = db.execute(
                "INSERT INTO decisions (session_id, victim_id, decided_at, who, kind, "
                "payload_json) VALUES (?, ?, ?, ?, ?, ?)",
                (session_id, victim_id, decided_at, who, kind, payload_json),
            )
        return Decision(
            row_id(cursor), victim_id, time_of_text(decided_at), who, kind, json.loads(payload_json)
        )

    def decisions(self, session_id: int) -> list[Decision]:
        """Every decision of a session, in the order they were made."""
        with self._lock:
            self._require_session(session_id)
            rows = self._db.execute(
                "SELECT id, victim_id, decided_at, who, kind, payload_json FROM decisions "
                "WHERE session_id = ? ORDER BY id",
                (session_id,),
            ).fetchall()
        return [
            Decision(decision_id, victim, time_of_text(at), who, kind, json.loads(payload))
            for decision_id, victim, at, who, kind, payload in rows
        ]

    def load_map(self, session_id: int, yaml_text: str, image_name: str, image: bytes) -> LadarMap:
        """Store the session's LADAR map: the map_server YAML and its image file's name and bytes.

        A later map replaces it for `ladar_map`; the earlier ones stay in the store.
        """
        validate.text("map YAML", yaml_text)
        validate.file_name("map image name", image_name)
        if not isinstance(image, bytes) or not image:
            raise StoreError("the map image must be non-empty bytes")
        loaded_at = now_text()
        with self._writing() as db:
            self._require_session(session_id)
            db.execute(
                "INSERT INTO ladar_maps (session_id, loaded_at, yaml_text, image_name, image) "
                "VALUES (?, ?, ?, ?, ?)",
                (session_id, loaded_at, yaml_text, image_name, image),
            )
        return LadarMap(yaml_text, image_name, image, time_of_text(loaded_at))

    def ladar_map(self, session_id: int) -> LadarMap | None:
        """The session's LADAR map, the last one loaded; None if it has none."""
        with self._lock:
            self._require_session(session_id)
            row = self._db.execute(
                "SELECT yaml_text, image_name, image, loaded_at FROM ladar_maps "
                "WHERE session_id = ? ORDER BY id DESC LIMIT 1",
                (session_id,),
            ).fetchone()
        return None if row is None else LadarMap(row[0], row[1], row[2], time_of_text(row[3]))

    def archive_recording(self, session_id: int, recording: ArchivedRecording) -> None:
        """Add an archived audio file of a registered robot to the session's index.

        Its channels must be the robot's microphones; a file is indexed once per session.
        """
        if not isinstance(recording, ArchivedRecording):
            raise StoreError("recording must be an ArchivedRecording")
        validate.archive_path(recording.file)
        validate.finite("start_s", recording.start_s)
        validate.positive("sample_rate_hz", recording.sample_rate_hz)
        validate.integer("frames", recording.frames, 0)
        validate.integer("channels", recording.channels, 1)
        with self._writing() as db:
            mics = self._require_robot(session_id, recording.robot)
            if recording.channels != len(mics):
                raise StoreError(
                    f"recording {recording.file!r} has {recording.channels} channels, "
                    f"robot {recording.robot!r} has {len(mics)} microphones"
                )
            if db.execute(
                "SELECT 1 FROM recordings WHERE session_id = ? AND file = ?",
                (session_id, recording.file),
            ).fetchone():
                raise StoreError(f"recording {recording.file!r} is already in the archive index")
            db.execute(
                "INSERT INTO recordings (session_id, robot, file, start_s, sample_rate_hz, "
                "frames, channels) VALUES (?, ?, ?, ?, ?, ?, ?)",
                (
                    session_id,
                    recording.robot,
                    recording.file,
                    recording.start_s,
                    recording.sample_rate_hz,
                    recording.frames,
                    recording.channels,
                ),
            )

    def recordings(self, session_id: int) -> list[ArchivedRecording]:
        """The session's archived audio index, in the order the files were archived."""
        with self._lock:
            self._require_session(session_id)
            rows = self._db.execute(
                "SELECT robot, file, start_s, sample_rate_hz, frames, channels FROM recordings "
                "WHERE session_id = ? ORDER BY id",
                (session_id,),
            ).fetchall()
        return [ArchivedRecording(*row) for row in rows]
