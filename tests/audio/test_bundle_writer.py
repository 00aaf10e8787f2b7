from pathlib import Path

import numpy as np
import pytest

from earshot.audio.block import Block
from earshot.audio.bundle import open_bundle
from earshot.audio.bundle_writer import RobotTrack, TimedPose, write_bundle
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
