"""Nothing the store accepted is lost when the station is killed (SIGKILL) mid-stream."""

import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from contextlib import closing
from pathlib import Path
from typing import Any

import numpy as np

from earshot.fusion.measurement import Measurement
from earshot.store import Store

WRITER = """
import sys
from pathlib import Path

import numpy as np

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.measurement import Measurement
from earshot.store import Store

BATCH = 40


def batch(seq):
    rng = np.random.default_rng(seq)
    pair = PairGeometry(0.2, 0.01 * seq, (0.1 * seq, 2.0), 48000.0, 343.0)
    return [
        Measurement(
            "r1", seq + i / BATCH, pair, -30.0,
            rng.standard_normal(pair.lag_count).astype(np.float32), 0.05, (3.5,), (0.8,),
        )
        for i in range(BATCH)
    ]


if __name__ == "__main__":
    store = Store.open(Path(sys.argv[1]))
    session, seq = int(sys.argv[2]), int(sys.argv[3])
    while True:
        if store.append_measurements(session, "r1", seq, batch(seq)):
            print(seq, flush=True)
        seq += 1
"""

KILL_AFTER_BATCHES = 25


def writer_batches() -> Callable[[int], list[Measurement]]:
    """The writer's `batch(seq)`, to know what each accepted batch held."""
    namespace: dict[str, Any] = {"__name__": "writer"}
    exec(WRITER, namespace)
    batch: Callable[[int], list[Measurement]] = namespace["batch"]
    return batch


def run_and_kill(db_path: Path, session: int, first_seq: int) -> list[int]:
    """Start a writer at batch `first_seq`, SIGKILL it mid-stream; return the seqs it reported."""
    writer = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(db_path), str(session), str(first_seq)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert writer.stdout is not None
    reported = [int(writer.stdout.readline()) for _ in range(KILL_AFTER_BATCHES)]
    time.sleep(random.uniform(0.0, 0.02))  # land anywhere in a batch, commits included
    os.kill(writer.pid, signal.SIGKILL)
    rest, _ = writer.communicate(timeout=10)
    assert writer.returncode == -signal.SIGKILL
    return reported + [int(line) for line in rest.split()]


def assert_log_holds(db_path: Path, session: int, reported: list[int]) -> None:
    """Every reported batch is there, whole and exact; nothing else but whole batches."""
    batch = writer_batches()
    with Store.open(db_path) as store:
        stored = store.measurements(session)
        robot = store.robot(session, "r1")
    seqs = sorted({int(m.t_s) for m in stored})
    assert set(reported) <= set(seqs)
    assert robot.batches == len(seqs)
    assert robot.missing_batches == 0
    expected = [m for seq in seqs for m in batch(seq)]
    assert len(stored) == len(expected)
    for got, want in zip(stored, expected, strict=True):
        assert got.evidence.tobytes() == want.evidence.tobytes()
        assert (got.t_s, got.pair) == (want.t_s, want.pair)
    with closing(sqlite3.connect(db_path)) as raw:
        assert raw.execute("PRAGMA integrity_check").fetchall() == [("ok",)]


def test_every_reported_batch_survives_sigkill_and_the_store_goes_on(tmp_path: Path) -> None:
    db_path = tmp_path / "var" / "earshot.db"
    with Store.open(db_path) as store:
        session = store.create_session("crash").id
        store.register_robot(session, "r1", ((0.0, 0.1), (0.0, -0.1)))

    reported = run_and_kill(db_path, session, 0)
    assert reported == list(range(len(reported)))
    assert_log_holds(db_path, session, reported)

    # A restarted robot resends from the first batch it never saw acknowledged: a batch
    # that was stored but not reported is taken once, then the stream goes on.
    reported += run_and_kill(db_path, session, reported[-1] + 1)
    assert_log_holds(db_path, session, reported)
    assert np.all(np.diff(reported) > 0)
