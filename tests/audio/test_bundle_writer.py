from pathlib import Path

import numpy as np
import pytest

from earshot.audio.block import Block
from earshot.audio.bundle import open_bundle
from earshot.audio.bundle_writer import BundleRecorder, RobotTrack, TimedPose, write_bundle
from earshot.poses import Pose


def track(robot_id: str, start_s: float) -> RobotTrack:
    rng = np.random.default_rng(3)
    samples = (0.5 * rng.uniform(-1, 1, (2, 4800))).astype(np.float32)
    return RobotTrack(
        id=robot_id,
        mics_m=((0.0, 0.05), (0.0, -0.05)),
        poses=[
            TimedPose(start_s, Pose(1.0, 2.0, 0.5)),
            TimedPose(start_s + 1.0, Pose(2.0, 2.0, -3.0)),
        ],
        recordings=[Block(samples, 48000.0, start_s)],
    )


def test_written_bundle_reads_back_exactly(tmp_path: Path) -> None:
    robots = [track("r1", 0.0), track("r2", 100.0)]
    write_bundle(tmp_path / "b", "trial", robots, speed_of_sound_m_s=340.0)
    bundle = open_bundle(tmp_path / "b")
    assert bundle.name == "trial"
    assert bundle.speed_of_sound_m_s == 340.0
    assert [r.id for r in bundle.robots] == ["r1", "r2"]
    for written, read in zip(robots, bundle.robots, strict=True):
        assert read.mics_m == written.mics_m
        assert read.poses.span_s == (written.poses[0].t_s, written.poses[1].t_s)
        pose = read.poses.at(written.poses[0].t_s + 0.5)
        assert pose is not None
        assert pose.x_m == pytest.approx(1.5)
        (recording,) = read.recordings
        (block,) = recording.blocks(10_000)
        assert block.start_s == written.recordings[0].start_s
        # 24-bit PCM: within half a step of 2^-23.
        np.testing.assert_allclose(block.samples, written.recordings[0].samples, atol=2**-23)
    assert bundle.skipped_s == 0.0


def test_refuses_to_overwrite_a_bundle(tmp_path: Path) -> None:
    write_bundle(tmp_path, "first", [track("r1", 0.0)])
    before = (tmp_path / "session.json").read_text()
    with pytest.raises(FileExistsError):
        write_bundle(tmp_path, "second", [track("r1", 0.0)])
    assert (tmp_path / "session.json").read_text() == before


def test_a_recorder_writes_blocks_and_poses_as_they_come(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    start_s = 1_797_500_000.1234567  # an epoch time, as a live capture stamps it
    blocks = [
        Block(
            (0.5 * rng.uniform(-1, 1, (2, 1200))).astype(np.float32), 48000.0, start_s + i * 0.025
        )
        for i in range(4)
    ]
    recorder = BundleRecorder(tmp_path / "live", "live", "r7", ((0.0, 0.1), (0.0, -0.1)), 48000.0)
    assert not (tmp_path / "live").exists()  # nothing on disk before the first block
    for block in blocks:
        recorder.add_block(block)
        recorder.add_poses([TimedPose(block.start_s, Pose(1.0, 2.0, 0.5))])
    recorder.add_poses([TimedPose(blocks[-1].end_s, Pose(1.5, 2.0, 0.5))])
    index = recorder.close()
    assert index is not None
    bundle = open_bundle(tmp_path / "live")
    (robot,) = bundle.robots
    assert robot.id == "r7"
    (recording,) = robot.recordings
    # The start to the microsecond, as the pose table: the first pose starts its span.
    assert recording.start_s == round(start_s, 6) == robot.poses.t_s[0]
    audio = np.concatenate([b.samples for b in recording.blocks(4800)], axis=1)
    expected = np.concatenate([b.samples for b in blocks], axis=1)
    assert np.max(np.abs(audio - expected)) < 2**-22  # 24-bit PCM
    assert robot.poses.x_m.tolist() == [1.0] * 4 + [1.5]
    assert bundle.skipped_audio_lines() == []


def test_a_recorder_that_heard_nothing_leaves_nothing(tmp_path: Path) -> None:
    recorder = BundleRecorder(tmp_path / "none", "none", "r1", ((0.0, 0.1), (0.0, -0.1)), 48000.0)
    assert recorder.close() is None
    assert not (tmp_path / "none").exists()


def test_a_recorder_refuses_a_directory_holding_a_bundle(tmp_path: Path) -> None:
    write_bundle(tmp_path / "b", "trial", [track("r1", 0.0)])
    before = sorted(p.name for p in (tmp_path / "b").iterdir())
    with pytest.raises(FileExistsError, match="already holds a session bundle"):
        BundleRecorder(tmp_path / "b", "b", "r1", ((0.0, 0.1), (0.0, -0.1)), 48000.0)
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == before
