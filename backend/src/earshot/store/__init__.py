"""The station's store: the only module that touches the database.

Sessions, robots, poses, measurements with their evidence, parameter changes, operator
decisions, LADAR maps and the archived audio index, in one SQLite file with a versioned
schema. Everything here is a fact, written once and committed before the call returns;
the exceptions are the candidate ids the station published (its memory of them,
rewritten as they move) and the observation batches waiting for their robot's poses
(kept as they came, then replaced by their measurements in one transaction).
"""

from earshot.store.records import (
    ArchivedRecording,
    Decision,
    DecisionKind,
    LadarMap,
    ParameterChange,
    PublishedCandidate,
    RobotRecord,
    SessionRecord,
    SessionSettings,
    StoreError,
    WaitingBatch,
)
from earshot.store.schema import SCHEMA_VERSION
from earshot.store.store import Store

__all__ = [
    "SCHEMA_VERSION",
    "ArchivedRecording",
    "Decision",
    "DecisionKind",
    "LadarMap",
    "ParameterChange",
    "PublishedCandidate",
    "RobotRecord",
    "SessionRecord",
    "SessionSettings",
    "Store",
    "StoreError",
    "WaitingBatch",
]
