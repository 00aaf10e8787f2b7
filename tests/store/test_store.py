"""The store keeps every fact exactly, refuses bad writes whole, and counts robots' batches."""

import datetime
import math
import sqlite3
import threading
from collections.abc import Iterator, Sequence
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest

from earshot.dsp.estimator import Observation
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import Peak
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters
from earshot.poses import PoseTable
from earshot.store import (
    ArchivedRecording,
    PublishedCandidate,
    SessionSettings,
    Store,
    StoreError,
    WaitingBatch,
)

MICS_M = ((0.0, 0.1), (0.0, -0.1))
RATE_HZ = 48000.0
C_M_S = 343.0
LAGS = PairGeometry.from_mics(MICS_M, RATE_HZ, C_M_S).lag_count
SETTINGS = SessionSettings(
    team="Resko", country="Germany", mission="Yellow arena, run 3", ladar_map="map.yaml"
)


@pytest.fixture
def db_path(tmp_path: Path) -> Path:
    return tmp_path / "var" / "earshot.db"


@pytest.fixture
def store(db_path: Path) -> Iterator[Store]:
    with Store.open(db_path) as opened:
        yield opened


@pytest.fixture
def session(store: Store) -> int:
    record = store.create_session("arena-run-3", SETTINGS)
    store.register_robot(record.id, "r1", MICS_M)
    store.register_robot(record.id, "r2", ((0.05, 0.1), (0.05, -0.1)))
    return record.id


def reading(robot: str, t_s: float, seed: int, peaks: int = 2) -> Measurement:
    """A measurement with random evidence and peaks: every bit of it must come back."""
    rng = np.random.default_rng(seed)
    pair = PairGeometry(
        0.2, float(rng.uniform(-math.pi, math.pi)), tuple(rng.uniform(-5, 5, 2)), 48000.0, 343.0
    )
    return Measurement(
        robot=robot,
        t_s=t_s,
        pair=pair,
        energy_dbfs=float(rng.uniform(-60, 0)),
        evidence=rng.standard_normal(pair.lag_count).astype(np.float32),
        noise_deviation=float(rng.uniform(0.01, 0.1)),
        peak_lags_samples=tuple(rng.uniform(-28, 28, peaks).tolist()),
        peak_scores=tuple(rng.uniform(0, 1, peaks).tolist()),
    )


def observation(t_s: float, seed: int, peaks: int = 2) -> Observation:
    """An observation of r1's pair with random evidence and peaks, as a robot sends it."""
    rng = np.random.default_rng(seed)
    lags = rng.uniform(-28, 28, peaks).tolist()
    scores = rng.uniform(0, 1, peaks).tolist()
    return Observation(
        t_s=t_s,
        duration_s=0.085,
        energy_dbfs=float(rng.uniform(-60, 0)),
        evidence=rng.standard_normal(LAGS).astype(np.float32),
        noise_deviation=float(rng.uniform(0.01, 0.1)),
        peaks=tuple(
            Peak(lag, lag / RATE_HZ, score) for lag, score in zip(lags, scores, strict=True)
        ),
    )


def assert_same_waiting(got: Sequence[WaitingBatch], expected: Sequence[WaitingBatch]) -> None:
    """Equal field by field, every observation's evidence bit for bit."""
    assert [{**b.__dict__, "observations": None} for b in got] == [
        {**b.__dict__, "observations": None} for b in expected
    ]
    for a, b in zip(got, expected, strict=True):
        assert len(a.observations) == len(b.observations)
        for x, y in zip(a.observations, b.observations, strict=True):
            assert x.evidence.dtype == np.float32
            assert x.evidence.tobytes() == y.evidence.tobytes()
            assert {**x.__dict__, "evidence": None} == {**y.__dict__, "evidence": None}


def assert_same(got: Sequence[Measurement], expected: Sequence[Measurement]) -> None:
    """Equal field by field, the evidence bit for bit (Measurement's == cannot compare arrays)."""
    assert len(got) == len(expected)
    for a, b in zip(got, expected, strict=True):
        assert a.evidence.dtype == np.float32
        assert a.evidence.tobytes() == b.evidence.tobytes()
        assert {**a.__dict__, "evidence": None} == {**b.__dict__, "evidence": None}


def test_open_creates_the_directory_and_a_wal_database(db_path: Path) -> None:
    with Store.open(db_path) as store:
        assert store.sessions() == []
    assert db_path.is_file()
    with closing(sqlite3.connect(db_path)) as raw:
        assert raw.execute("PRAGMA journal_mode").fetchone() == ("wal",)
        assert raw.execute("PRAGMA integrity_check").fetchone() == ("ok",)


def test_sessions_come_back_after_reopening(db_path: Path) -> None:
    with Store.open(db_path) as store:
        first = store.create_session("arena-run-3", SETTINGS)
        second = store.create_session("training")
    assert first.created_at.tzinfo == datetime.UTC
    with Store.open(db_path) as store:
        assert store.sessions() == [first, second]
        assert store.session(first.id) == first
        assert store.session(second.id).settings == SessionSettings()


def test_unknown_sessions_and_robots_are_refused(store: Store, session: int) -> None:
    with pytest.raises(StoreError, match="no session 99"):
        store.measurements(99)
    with pytest.raises(StoreError, match="no session 99"):
        store.register_robot(99, "r1", MICS_M)
    with pytest.raises(StoreError, match="no robot 'r9' in session"):
        store.append_measurements(session, "r9", 0, [])
    with pytest.raises(StoreError, match="no robot 'r9'"):
        store.poses(session, "r9")
    with pytest.raises(StoreError, match="session name"):
        store.create_session("  ")


def test_a_robot_registers_once_with_one_set_of_microphones(store: Store, session: int) -> None:
    again = store.register_robot(session, "r1", MICS_M)
    assert again.mics_m == MICS_M
    assert [robot.robot for robot in store.robots(session)] == ["r1", "r2"]
    with pytest.raises(StoreError, match="registered with mics_m"):
        store.register_robot(session, "r1", ((0.0, 0.2), (0.0, -0.2)))
    with pytest.raises(StoreError, match="same place"):
        store.register_robot(session, "r3", ((0.0, 0.0), (0.0, 0.0)))


def test_measurements_round_trip_exactly_in_log_order(db_path: Path, session: int) -> None:
    batches = [
        ("r1", 0, [reading("r1", 0.1 * i, i) for i in range(5)]),
        ("r2", 0, [reading("r2", 0.1 * i, 100 + i, peaks=i % 3) for i in range(4)]),
        ("r1", 1, [reading("r1", 1.0, 7, peaks=0)]),
    ]
    with Store.open(db_path) as store:
        for robot, seq, batch in batches:
            assert store.append_measurements(session, robot, seq, batch)
    with Store.open(db_path) as store:
        got = store.measurements(session)
    assert_same(got, [m for _, _, batch in batches for m in batch])
    assert not got[0].evidence.flags.writeable


def test_a_resent_batch_is_accepted_once(store: Store, session: int) -> None:
    batch = [reading("r1", 0.0, 1), reading("r1", 0.25, 2)]
    assert store.append_measurements(session, "r1", 0, batch)
    assert not store.append_measurements(session, "r1", 0, batch)
    assert store.append_measurements(session, "r2", 0, [reading("r2", 0.0, 3)])
    assert len(store.measurements(session)) == 3
    assert store.robot(session, "r1").batches == 1


def test_gaps_are_counted_until_the_batch_arrives(store: Store, session: int) -> None:
    assert store.robot(session, "r1").last_seen_at is None
    for seq in (0, 1, 3, 6):
        store.append_measurements(session, "r1", seq, [])
    assert store.robot(session, "r1").missing_batches == 3
    store.append_poses(session, "r1", 2, PoseTable(*np.zeros((4, 1))))
    robot = store.robot(session, "r1")
    assert (robot.batches, robot.missing_batches) == (5, 2)
    assert robot.last_seen_at is not None
    assert store.robot(session, "r2").missing_batches == 0


def test_a_batch_number_reused_for_another_kind_is_refused(store: Store, session: int) -> None:
    store.append_measurements(session, "r1", 0, [])
    with pytest.raises(StoreError, match="share one sequence"):
        store.append_poses(session, "r1", 0, PoseTable(*np.zeros((4, 1))))


def test_waiting_batches_come_back_as_they_came_in_arrival_order(
    db_path: Path, session: int
) -> None:
    r2_mics = ((0.05, 0.1), (0.05, -0.1))
    assert PairGeometry.from_mics(r2_mics, RATE_HZ, C_M_S).lag_count == LAGS
    batches = [
        WaitingBatch("r1", 2, RATE_HZ, C_M_S, (observation(3.0, 1), observation(3.1, 2, 0))),
        WaitingBatch("r2", 0, RATE_HZ, C_M_S, (observation(0.5, 3, 1),)),
        WaitingBatch("r1", 1, RATE_HZ, C_M_S, (observation(2.0, 4),)),
    ]
    with Store.open(db_path) as store:
        assert store.waiting_batches(session) == []
        for batch in batches:
            assert store.hold_observations(
                session, batch.robot, batch.seq, RATE_HZ, C_M_S, batch.observations
            )
    with Store.open(db_path) as store:
        assert_same_waiting(store.waiting_batches(session), batches)
        robot = store.robot(session, "r1")
        assert (robot.batches, robot.missing_batches) == (2, 1)
        assert robot.last_seen_at is not None


def test_a_waiting_batch_becomes_its_measurements_once(store: Store, session: int) -> None:
    held = (observation(1.0, 1), observation(1.1, 2))
    assert store.hold_observations(session, "r1", 0, RATE_HZ, C_M_S, held)
    assert not store.hold_observations(session, "r1", 0, RATE_HZ, C_M_S, held)
    assert not store.append_measurements(session, "r1", 0, [reading("r1", 1.0, 1)])
    with pytest.raises(StoreError, match="share one sequence"):
        store.append_poses(session, "r1", 0, PoseTable(*np.zeros((4, 1))))
    assert len(store.waiting_batches(session)) == 1
    measurements = [reading("r1", 1.0, 1), reading("r1", 1.1, 2)]
    store.release_observations(session, "r1", 0, measurements)
    assert store.waiting_batches(session) == []
    assert_same(store.measurements(session), measurements)
    assert store.robot(session, "r1").batches == 1
    with pytest.raises(StoreError, match="no batch 0 waiting"):
        store.release_observations(session, "r1", 0, measurements)
    assert not store.hold_observations(session, "r1", 0, RATE_HZ, C_M_S, held)
    assert len(store.measurements(session)) == 2


def test_a_refused_release_changes_nothing_and_a_discarded_batch_keeps_its_number(
    store: Store, session: int
) -> None:
    held = (observation(1.0, 1),)
    assert store.hold_observations(session, "r1", 3, RATE_HZ, C_M_S, held)
    with pytest.raises(StoreError, match="robot 'r2'"):
        store.release_observations(session, "r1", 3, [reading("r2", 1.0, 1)])
    with pytest.raises(StoreError, match="robot 'r2' has no batch 3 waiting"):
        store.release_observations(session, "r2", 3, [reading("r2", 1.0, 1)])
    assert len(store.waiting_batches(session)) == 1
    assert store.measurements(session) == []
    store.discard_observations(session, "r1", 3)
    assert store.waiting_batches(session) == []
    assert store.measurements(session) == []
    assert store.robot(session, "r1").batches == 1
    assert not store.hold_observations(session, "r1", 3, RATE_HZ, C_M_S, held)
    with pytest.raises(StoreError, match="no batch 3 waiting"):
        store.discard_observations(session, "r1", 3)


def spoiled(**changes: object) -> Observation:
    return Observation(**{**observation(1.0, 1).__dict__, **changes})  # type: ignore[arg-type]


PAIR = (RATE_HZ, C_M_S)


@pytest.mark.parametrize(
    ("robot", "pair", "batch", "problem"),
    [
        ("r1", PAIR, (spoiled(evidence=np.zeros(LAGS)),), "float32"),
        ("r1", PAIR, (spoiled(evidence=np.zeros(LAGS - 2, np.float32)),), "lags"),
        ("r1", PAIR, (spoiled(evidence=np.full(LAGS, np.inf, np.float32)),), "finite"),
        ("r1", PAIR, (observation(1.0, 1), spoiled(t_s=math.nan)), "observation 1: t_s"),
        ("r1", PAIR, (spoiled(peaks=(Peak(1.0, 1.0, math.inf),)),), "peak score"),
        ("r1", PAIR, (reading("r1", 1.0, 1),), "not an Observation"),
        ("r1", PAIR, (), "at least one observation"),
        ("r1", (0.0, C_M_S), (observation(1.0, 1),), "sample_rate_hz must be above zero"),
        ("r1", (1e308, 1e-300), (observation(1.0, 1),), "largest lag"),
        ("r9", PAIR, (observation(1.0, 1),), "no robot 'r9'"),
    ],
)
def test_a_bad_waiting_batch_is_refused_whole(
    store: Store,
    session: int,
    robot: str,
    pair: tuple[float, float],
    batch: object,
    problem: str,
) -> None:
    with pytest.raises(StoreError, match=problem):
        store.hold_observations(session, robot, 0, *pair, batch)  # type: ignore[arg-type]
    assert store.waiting_batches(session) == []
    assert store.robot(session, "r1").batches == 0
    assert store.hold_observations(session, "r1", 0, RATE_HZ, C_M_S, (observation(1.0, 1),))


@pytest.mark.parametrize(
    ("spoil", "problem"),
    [
        (lambda m: {"evidence": m.evidence.astype(np.float64)}, "float32"),
        (lambda m: {"evidence": m.evidence[:-1]}, "lags"),
        (lambda m: {"evidence": np.full_like(m.evidence, np.nan)}, "finite"),
        (lambda m: {"t_s": math.nan}, "t_s must be a finite number"),
        (lambda m: {"peak_scores": ()}, "differ in length"),
        (lambda m: {"robot": "r2"}, "robot 'r2'"),
    ],
)
def test_a_bad_measurement_refuses_its_whole_batch(
    store: Store, session: int, spoil: object, problem: str
) -> None:
    good = reading("r1", 0.0, 1)
    bad = Measurement(**{**good.__dict__, **spoil(good)})  # type: ignore[operator]
    with pytest.raises(StoreError, match=problem):
        store.append_measurements(session, "r1", 0, [good, bad])
    assert store.measurements(session) == []
    assert store.robot(session, "r1").batches == 0
    assert store.append_measurements(session, "r1", 0, [good])  # the number is still free


def test_poses_come_back_by_time_whatever_order_the_batches_came(
    store: Store, session: int
) -> None:
    assert store.poses(session, "r1") is None
    later = PoseTable(*np.array([[2.0, 3.0], [1.0, 1.5], [0.0, 0.0], [0.5, 0.25]]))
    earlier = PoseTable(*np.array([[0.0, 2.0], [0.0, 1.0], [0.0, 0.0], [0.0, 0.5]]))
    assert store.append_poses(session, "r1", 1, later)
    assert store.append_poses(session, "r1", 0, earlier)
    assert not store.append_poses(session, "r1", 1, later)
    poses = store.poses(session, "r1")
    assert poses is not None
    np.testing.assert_array_equal(poses.t_s, [0.0, 2.0, 2.0, 3.0])
    np.testing.assert_array_equal(poses.x_m, [0.0, 1.0, 1.0, 1.5])
    np.testing.assert_array_equal(poses.yaw_rad, [0.0, 0.5, 0.5, 0.25])
    assert store.poses(session, "r2") is None


def test_the_current_parameters_are_the_last_change(db_path: Path, session: int) -> None:
    tuned = Parameters(delta=2.5, sensor_model="paper", sector_width_rad=math.radians(5.0))
    with Store.open(db_path) as store:
        assert store.parameters(session) == Parameters()
        store.change_parameters(session, Parameters(delta=3.0), "operator")
        store.change_parameters(session, tuned, "kim")
    with Store.open(db_path) as store:
        assert store.parameters(session) == tuned
        changes = store.parameter_changes(session)
    assert [(change.who, change.parameters.delta) for change in changes] == [
        ("operator", 3.0),
        ("kim", 2.5),
    ]
    assert changes[0].changed_at <= changes[1].changed_at


def test_decisions_are_kept_in_order_with_their_payload(db_path: Path, session: int) -> None:
    with Store.open(db_path) as store:
        confirm = store.record_decision(session, 3, "kim", "confirm", {"x_m": 1.25, "y_m": 2.0})
        store.record_decision(session, 3, "kim", "note", {"text": "=1+1, behind the door"})
        store.record_decision(session, 4, "ali", "signs_of_life", {"heat": True, "co2": None})
        store.record_decision(session, 3, "ali", "undo", {"decision": confirm.id})
    with Store.open(db_path) as store:
        decisions = store.decisions(session)
    assert decisions[0] == confirm
    assert [(d.victim_id, d.who, d.kind) for d in decisions] == [
        (3, "kim", "confirm"),
        (3, "kim", "note"),
        (4, "ali", "signs_of_life"),
        (3, "ali", "undo"),
    ]
    assert decisions[2].payload == {"heat": True, "co2": None}


@pytest.mark.parametrize(
    ("victim_id", "kind", "payload", "problem"),
    [
        (1, "approve", {}, "decision kind 'approve'"),
        (0, "confirm", {}, "victim_id"),
        (1, "note", {"x_m": math.nan}, "not JSON"),
        (1, "note", ["text"], "JSON object"),
    ],
)
def test_bad_decisions_are_refused(
    store: Store, session: int, victim_id: int, kind: str, payload: object, problem: str
) -> None:
    with pytest.raises(StoreError, match=problem):
        store.record_decision(session, victim_id, "kim", kind, payload)  # type: ignore[arg-type]
    assert store.decisions(session) == []


def test_published_candidates_are_the_last_listed_and_every_id_ever(
    db_path: Path, session: int
) -> None:
    with Store.open(db_path) as store:
        assert store.published_candidates(session) == []
        store.publish_candidates(session, {1: (5.25, 3.9), 2: (1.0, 1.0)})
        store.publish_candidates(session, {2: (1.1, 1.0), 4: (7.0, -2.0)})
        other = store.create_session("other").id
        store.publish_candidates(other, {1: (0.0, 0.0)})
    with Store.open(db_path) as store:
        assert store.published_candidates(session) == [
            PublishedCandidate(1, 5.25, 3.9, listed=False),
            PublishedCandidate(2, 1.1, 1.0, listed=True),
            PublishedCandidate(4, 7.0, -2.0, listed=True),
        ]
        store.publish_candidates(session, {})
        assert [p.listed for p in store.published_candidates(session)] == [False] * 3
        assert store.published_candidates(other) == [PublishedCandidate(1, 0.0, 0.0, True)]


@pytest.mark.parametrize(
    ("listed", "problem"),
    [({0: (1.0, 1.0)}, "victim_id"), ({1: (math.inf, 1.0)}, "x_m"), ({1: (1.0, math.nan)}, "y_m")],
)
def test_bad_published_candidates_are_refused_whole(
    store: Store, session: int, listed: dict[int, tuple[float, float]], problem: str
) -> None:
    store.publish_candidates(session, {3: (1.0, 1.0)})
    with pytest.raises(StoreError, match=problem):
        store.publish_candidates(session, {5: (2.0, 2.0), **listed})
    assert store.published_candidates(session) == [PublishedCandidate(3, 1.0, 1.0, True)]
    with pytest.raises(StoreError, match="no session 99"):
        store.publish_candidates(99, {})


def test_the_ladar_map_is_the_last_one_loaded(db_path: Path, session: int) -> None:
    image = bytes(range(256)) * 10
    with Store.open(db_path) as store:
        assert store.ladar_map(session) is None
        store.load_map(session, "image: old.pgm\n", "old.pgm", b"P5 1 1 255 \x00")
        loaded = store.load_map(session, "image: map.pgm\nresolution: 0.05\n", "map.pgm", image)
        with pytest.raises(StoreError, match="plain file name"):
            store.load_map(session, "image: ../x.pgm\n", "../x.pgm", image)
    with Store.open(db_path) as store:
        assert store.ladar_map(session) == loaded
    assert loaded.image == image


def test_the_audio_index_keeps_each_file_once(db_path: Path, session: int) -> None:
    first = ArchivedRecording("r1", "r1/000.wav", 0.0, 48000.0, 480000, 2)
    second = ArchivedRecording("r2", "r2/000.wav", 12.5, 44100.0, 44100, 2)
    with Store.open(db_path) as store:
        store.archive_recording(session, first)
        store.archive_recording(session, second)
        with pytest.raises(StoreError, match="already in the archive"):
            store.archive_recording(session, first)
    with Store.open(db_path) as store:
        assert store.recordings(session) == [first, second]


@pytest.mark.parametrize(
    ("recording", "problem"),
    [
        (ArchivedRecording("r1", "../r1.wav", 0.0, 48000.0, 10, 2), "inside the archive"),
        (ArchivedRecording("r1", "/tmp/r1.wav", 0.0, 48000.0, 10, 2), "inside the archive"),
        (ArchivedRecording("r1", "c:\\r1.wav", 0.0, 48000.0, 10, 2), "inside the archive"),
        (ArchivedRecording("r1", "r1.wav", 0.0, 48000.0, 10, 4), "2 microphones"),
        (ArchivedRecording("r1", "r1.wav", 0.0, 0.0, 10, 2), "above zero"),
        (ArchivedRecording("r9", "r9.wav", 0.0, 48000.0, 10, 2), "no robot"),
    ],
)
def test_bad_recordings_are_refused(
    store: Store, session: int, recording: ArchivedRecording, problem: str
) -> None:
    with pytest.raises(StoreError, match=problem):
        store.archive_recording(session, recording)
    assert store.recordings(session) == []


def test_facts_cannot_be_changed_behind_the_stores_back(db_path: Path, session: int) -> None:
    with Store.open(db_path) as store:
        store.append_measurements(session, "r1", 0, [reading("r1", 0.0, 1)])
    with closing(sqlite3.connect(db_path)) as raw:
        for statement in ("UPDATE measurements SET t_s = 1.0", "DELETE FROM measurements"):
            with pytest.raises(sqlite3.IntegrityError, match="append-only"):
                raw.execute(statement)


def test_a_second_store_reads_what_the_first_wrote(db_path: Path, session: int) -> None:
    with Store.open(db_path) as writer, Store.open(db_path) as reader:
        writer.append_measurements(session, "r1", 0, [reading("r1", 0.0, 1)])
        assert len(reader.measurements(session)) == 1


def test_threads_may_share_one_store(store: Store, session: int) -> None:
    def ingest(robot: str) -> None:
        for seq in range(40):
            store.append_measurements(session, robot, seq, [reading(robot, float(seq), seq)])

    threads = [threading.Thread(target=ingest, args=(robot,)) for robot in ("r1", "r2")]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(store.measurements(session)) == 80
    assert [robot.batches for robot in store.robots(session)] == [40, 40]
