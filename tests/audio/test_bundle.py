import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import soundfile

from earshot.audio.bundle import BundleError, open_bundle

RATE_HZ = 1000
STILL_POSES = "t_s,x_m,y_m,yaw_rad\n0.0,1.0,2.0,0.5\n2.0,1.0,2.0,0.5\n"


def write_wav(path: Path, seconds: float, channels: int = 2, rate_hz: int = RATE_HZ) -> None:
    frames = round(seconds * rate_hz)
    samples = np.full((frames, channels), 0.25, dtype=np.float32)
    soundfile.write(str(path), samples, rate_hz, subtype="PCM_16")


def make_bundle(directory: Path, poses: str = STILL_POSES) -> dict[str, Any]:
    """Write a valid one-robot bundle (one 2 s recording, poses over 0..2 s); return its index."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "r1_poses.csv").write_text(poses)
    write_wav(directory / "r1_000.wav", 2.0)
    session = {
        "format": "earshot-session/1",
        "name": "test",
        "robots": [
            {
                "id": "r1",
                "mics": [[0.0, 0.1], [0.0, -0.1]],
                "poses": "r1_poses.csv",
                "recordings": [{"file": "r1_000.wav", "start_s": 0.0}],
            }
        ],
    }
    write_session(directory, session)
    return session


def write_session(directory: Path, session: dict[str, Any]) -> None:
    (directory / "session.json").write_text(json.dumps(session, indent=2))


def refusal(directory: Path) -> BundleError:
    with pytest.raises(BundleError) as caught:
        open_bundle(directory)
    assert "\n" not in str(caught.value)
    assert str(caught.value) == f"{caught.value.file}: {caught.value.problem}"
    return caught.value


def test_the_example_bundle_opens(example_bundle: Path) -> None:
    bundle = open_bundle(example_bundle)
    assert bundle.name == "example"
    assert bundle.speed_of_sound_m_s == 343.0
    assert bundle.map_path == example_bundle.resolve() / "map.yaml"
    (robot,) = bundle.robots
    assert robot.id == "r1"
    assert robot.mics_m == ((0.0, 0.1), (0.0, -0.1))
    assert robot.poses.span_s == (0.0, 23.0)
    assert [recording.name for recording in robot.recordings] == [
        "r1_000.wav",
        "r1_001.wav",
        "r1_002.wav",
        "r1_003.wav",
    ]
    assert [recording.start_s for recording in robot.recordings] == [0.0, 7.0, 14.0, 21.0]
    for recording in robot.recordings:
        assert (recording.sample_rate_hz, recording.frames, recording.channels) == (48000, 96000, 2)
        assert recording.frames / recording.sample_rate_hz == 2.0
        assert (recording.usable_first_frame, recording.usable_last_frame) == (0, 96000)
        assert recording.skipped_s == 0.0
    assert bundle.skipped_s == 0.0
    assert bundle.skipped_audio_lines() == []


def test_the_example_recordings_stream_in_blocks(example_bundle: Path) -> None:
    recording = open_bundle(example_bundle).robots[0].recordings[3]
    blocks = list(recording.blocks(4096))
    assert blocks[0].start_s == 21.0
    assert blocks[1].start_s == 21.0 + 4096 / 48000
    assert sum(block.frames for block in blocks) == 96000
    assert blocks[-1].end_s == pytest.approx(23.0)


def test_the_fixture_copy_matches_the_spec(repo_root: Path, example_bundle: Path) -> None:
    session = json.loads((example_bundle / "session.json").read_text())
    listed = {session["map"]} | {
        name
        for robot in session["robots"]
        for name in [robot["poses"], *(entry["file"] for entry in robot["recordings"])]
    }
    present = {path.name for path in example_bundle.iterdir()}
    assert listed | {"session.json", "map.pgm"} <= present
    spec_copy = repo_root.parent / "shared" / "spec" / "example-bundle"
    if spec_copy.is_dir():
        assert sorted(path.name for path in spec_copy.iterdir()) == sorted(present)
        for name in present:
            assert (example_bundle / name).read_bytes() == (spec_copy / name).read_bytes(), name


def test_a_minimal_bundle_takes_the_defaults(tmp_path: Path) -> None:
    make_bundle(tmp_path)
    bundle = open_bundle(tmp_path)
    assert bundle.directory == tmp_path.resolve()
    assert bundle.speed_of_sound_m_s == 343.0
    assert bundle.map_path is None


def test_extra_keys_and_files_are_allowed(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    session["operator"] = "team blue"
    session["robots"][0]["model"] = "pioneer"
    session["robots"][0]["recordings"][0]["gain_db"] = 12
    write_session(tmp_path, session)
    (tmp_path / "notes.txt").write_text("extra file")
    assert open_bundle(tmp_path).robots[0].recordings[0].frames == 2000


def test_each_recording_keeps_its_sample_rate(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    write_wav(tmp_path / "r1_001.wav", 0.5, rate_hz=16000)
    session["robots"][0]["recordings"].append({"file": "r1_001.wav", "start_s": 1.0})
    write_session(tmp_path, session)
    recordings = open_bundle(tmp_path).robots[0].recordings
    assert [recording.sample_rate_hz for recording in recordings] == [1000, 16000]
    assert [recording.frames for recording in recordings] == [2000, 8000]


def test_audio_outside_the_pose_span_is_skipped_exactly(tmp_path: Path) -> None:
    poses = "t_s,x_m,y_m,yaw_rad\n0.5,1.0,2.0,0.5\n1.5,1.0,2.0,0.5\n"
    session = make_bundle(tmp_path, poses)
    write_wav(tmp_path / "r1_001.wav", 2.0)
    write_wav(tmp_path / "r1_002.wav", 1.0)
    session["robots"][0]["recordings"] += [
        {"file": "r1_001.wav", "start_s": 10.0},
        {"file": "r1_002.wav", "start_s": 0.75},
    ]
    write_session(tmp_path, session)
    bundle = open_bundle(tmp_path)
    inside, after, tail = bundle.robots[0].recordings
    # samples at 0.500 s ... 1.500 s inclusive have a pose: frames 500..1500
    assert (inside.usable_first_frame, inside.usable_last_frame) == (500, 1501)
    assert inside.skipped_s == 999 / RATE_HZ
    assert (after.usable_first_frame, after.usable_last_frame) == (0, 0)
    assert after.skipped_s == 2.0
    # starts at 0.75 s: samples up to 1.500 s are frames 0..750
    assert (tail.usable_first_frame, tail.usable_last_frame) == (0, 751)
    assert tail.skipped_s == 249 / RATE_HZ
    assert bundle.skipped_s == pytest.approx((999 + 2000 + 249) / RATE_HZ)
    assert bundle.skipped_audio_lines() == [
        "r1_000.wav: 1.00 s outside r1's pose table skipped",
        "r1_001.wav: 2.00 s outside r1's pose table skipped",
        "r1_002.wav: 0.25 s outside r1's pose table skipped",
    ]
    blocks = list(inside.blocks(400))
    assert [block.frames for block in blocks] == [400, 400, 201]
    assert [block.start_s for block in blocks] == [0.5, 0.9, 1.3]
    assert list(after.blocks(400)) == []


def test_a_recording_starting_before_the_poses_skips_its_head(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    session["robots"][0]["recordings"][0]["start_s"] = -0.25
    write_session(tmp_path, session)
    recording = open_bundle(tmp_path).robots[0].recordings[0]
    assert (recording.usable_first_frame, recording.usable_last_frame) == (250, 2000)
    assert recording.skipped_s == 0.25
    assert next(iter(recording.blocks(100))).start_s == 0.0


def test_refuses_a_missing_directory(tmp_path: Path) -> None:
    error = refusal(tmp_path / "nowhere")
    assert error.file == str(tmp_path / "nowhere")
    assert error.problem == "no such directory"


def test_refuses_a_file_as_the_bundle(tmp_path: Path) -> None:
    (tmp_path / "bundle.zip").write_bytes(b"PK")
    assert refusal(tmp_path / "bundle.zip").problem == "is not a directory"


def test_refuses_a_bundle_without_session_json(tmp_path: Path) -> None:
    make_bundle(tmp_path)
    (tmp_path / "session.json").unlink()
    assert str(refusal(tmp_path)).startswith("session.json: missing")


def test_refuses_invalid_json_with_line_and_column(tmp_path: Path) -> None:
    make_bundle(tmp_path)
    (tmp_path / "session.json").write_text('{\n  "format": "earshot-session/1",\n  "name" "x"\n}')
    assert str(refusal(tmp_path)) == (
        "session.json: invalid JSON at line 3, column 10: Expecting ':' delimiter"
    )


def test_refuses_json_that_is_not_an_object(tmp_path: Path) -> None:
    make_bundle(tmp_path)
    (tmp_path / "session.json").write_text("[1, 2]")
    assert str(refusal(tmp_path)) == "session.json: must be a JSON object, found an array"


@pytest.mark.parametrize(
    ("found", "said"),
    [("earshot-session/2", 'format "earshot-session/2"'), (None, "no format"), (1, "format 1")],
)
def test_refuses_an_unknown_format(tmp_path: Path, found: object, said: str) -> None:
    session = make_bundle(tmp_path)
    if found is None:
        del session["format"]
    else:
        session["format"] = found
    write_session(tmp_path, session)
    assert str(refusal(tmp_path)) == (
        f"session.json: has {said}; this reader supports only format 'earshot-session/1'"
    )


def set_key(session: dict[str, Any], dotted: str, value: object) -> None:
    keys: list[Any] = [int(key) if key.isdigit() else key for key in dotted.split(".")]
    target: Any = session
    for key in keys[:-1]:
        target = target[key]
    if value is DELETE:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value


DELETE = object()


@pytest.mark.parametrize(
    ("dotted", "value", "message"),
    [
        ("robots", [], "robots: List should have at least 1 item after validation, not 0"),
        (
            "robots.0.mics",
            [[0, 0.1], [0, -0.1], [0.1, 0]],
            "robots[0].mics: Tuple should have at most 2 items after validation, not 3",
        ),
        (
            "robots.0.mics",
            [[0, 0.1], [0, 0.1]],
            "robots[0].mics: both microphones are at [0.0, 0.1]",
        ),
        ("robots.0.mics.1", [0, 0.1, 0], "robots[0].mics[1]: Tuple should have at most 2 items"),
        ("robots.0.poses", DELETE, "robots[0].poses: Field required"),
        ("robots.0.id", "", 'robots[0].id: String should have at least 1 character (found "")'),
        (
            "robots.0.recordings.0.start_s",
            "0.0",
            'robots[0].recordings[0].start_s: Input should be a valid number (found "0.0")',
        ),
        (
            "speed_of_sound_m_s",
            -343,
            "speed_of_sound_m_s: Input should be greater than 0 (found -343)",
        ),
        ("name", DELETE, "name: Field required"),
    ],
)
def test_refuses_schema_violations_naming_the_json_path(
    tmp_path: Path, dotted: str, value: object, message: str
) -> None:
    session = make_bundle(tmp_path)
    set_key(session, dotted, value)
    write_session(tmp_path, session)
    error = refusal(tmp_path)
    assert error.file == "session.json"
    assert error.problem.startswith(message)


def test_refuses_repeated_robot_ids(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    session["robots"].append(dict(session["robots"][0]))
    write_session(tmp_path, session)
    assert str(refusal(tmp_path)) == "session.json: robots: robot id 'r1' is used twice"


def test_reports_how_many_more_problems_there_are(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    del session["name"]
    session["speed_of_sound_m_s"] = 0
    write_session(tmp_path, session)
    assert refusal(tmp_path).problem.endswith("(and 1 more problem)")


@pytest.mark.parametrize(
    ("dotted", "path", "problem"),
    [
        ("robots.0.recordings.0.file", "/etc/passwd", "is absolute"),
        ("robots.0.recordings.0.file", "../outside.wav", "leads outside the bundle directory"),
        ("robots.0.poses", "sub/../../poses.csv", "leads outside the bundle directory"),
        ("map", "C:\\maps\\map.yaml", "is absolute"),
    ],
)
def test_refuses_paths_that_leave_the_bundle(
    tmp_path: Path, dotted: str, path: str, problem: str
) -> None:
    bundle = tmp_path / "bundle"
    session = make_bundle(bundle)
    write_wav(tmp_path / "outside.wav", 1.0)
    (tmp_path / "poses.csv").write_text(STILL_POSES)
    set_key(session, dotted, path)
    write_session(bundle, session)
    key = dotted.replace(".0", "[0]")
    assert str(refusal(bundle)) == f"session.json: {key} {path!r} {problem}" + (
        "; paths must be relative to the bundle" if problem == "is absolute" else ""
    )


def test_refuses_a_symlink_resolving_outside(tmp_path: Path) -> None:
    bundle = tmp_path / "bundle"
    make_bundle(bundle)
    write_wav(tmp_path / "elsewhere.wav", 2.0)
    (bundle / "r1_000.wav").unlink()
    os.symlink(tmp_path / "elsewhere.wav", bundle / "r1_000.wav")
    assert str(refusal(bundle)) == (
        "session.json: robots[0].recordings[0].file 'r1_000.wav' leads outside the bundle directory"
    )


def test_accepts_a_symlink_inside_and_a_subdirectory(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    (tmp_path / "audio").mkdir()
    (tmp_path / "r1_000.wav").rename(tmp_path / "audio" / "take.wav")
    os.symlink(tmp_path / "audio" / "take.wav", tmp_path / "r1_000.wav")
    session["robots"][0]["recordings"].append({"file": "audio/take.wav", "start_s": 0.0})
    write_session(tmp_path, session)
    names = [recording.name for recording in open_bundle(tmp_path).robots[0].recordings]
    assert names == ["r1_000.wav", "audio/take.wav"]


@pytest.mark.parametrize(
    ("dotted", "name"),
    [
        ("robots.0.recordings.0.file", "r1_009.wav"),
        ("robots.0.poses", "r2_poses.csv"),
        ("map", "map.yaml"),
    ],
)
def test_refuses_missing_files(tmp_path: Path, dotted: str, name: str) -> None:
    session = make_bundle(tmp_path)
    set_key(session, dotted, name)
    write_session(tmp_path, session)
    key = dotted.replace(".0", "[0]")
    assert str(refusal(tmp_path)) == (
        f"{name}: named by session.json {key} but missing from the bundle"
    )


def test_refuses_a_directory_named_as_a_file(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    (tmp_path / "audio").mkdir()
    session["robots"][0]["recordings"][0]["file"] = "audio"
    write_session(tmp_path, session)
    assert refusal(tmp_path).problem.endswith("is a directory, not a file")


@pytest.mark.parametrize(
    ("poses", "problem"),
    [
        ("t,x,y,yaw\n", "line 1: header is 't,x,y,yaw', it must be exactly 't_s,x_m,y_m,yaw_rad'"),
        (STILL_POSES + "3.0,1.0,2.0\n", "line 4: has 3 values, expected 4"),
        (STILL_POSES + "3.0,1.0,2.0,north\n", "line 4: yaw_rad 'north' is not a number"),
        (STILL_POSES + "3.0,1.0,inf,0\n", "line 4: y_m 'inf' is not a finite number"),
        (STILL_POSES + "1.0,1.0,2.0,0\n", "line 4: t_s 1.0 is earlier than t_s 2.0 on line 3"),
        ("t_s,x_m,y_m,yaw_rad\n", "has a header but no pose rows"),
    ],
)
def test_refuses_a_bad_pose_table_naming_the_line(tmp_path: Path, poses: str, problem: str) -> None:
    make_bundle(tmp_path, poses)
    error = refusal(tmp_path)
    assert error.file == "r1_poses.csv"
    assert error.problem.startswith(problem)


def test_refuses_a_wav_with_the_wrong_channel_count(tmp_path: Path) -> None:
    make_bundle(tmp_path)
    write_wav(tmp_path / "r1_000.wav", 2.0, channels=1)
    assert str(refusal(tmp_path)) == (
        "r1_000.wav: has 1 channel(s) but robot r1 has 2 microphones; "
        "channel i must be microphone i"
    )


def test_refuses_an_unreadable_wav(tmp_path: Path) -> None:
    make_bundle(tmp_path)
    (tmp_path / "r1_000.wav").write_bytes(b"not audio at all")
    error = refusal(tmp_path)
    assert error.file == "r1_000.wav"
    assert error.problem.startswith("is not a readable WAV file (")


def test_a_later_robot_is_checked_too(tmp_path: Path) -> None:
    session = make_bundle(tmp_path)
    second = json.loads(json.dumps(session["robots"][0]))
    second["id"] = "r2"
    second["recordings"][0]["file"] = "r2_000.wav"
    session["robots"].append(second)
    write_session(tmp_path, session)
    assert refusal(tmp_path).file == "r2_000.wav"


def test_example_bundle_has_its_ladar_map(example_bundle: Path) -> None:
    bundle = open_bundle(example_bundle)
    assert bundle.ladar_map is not None
    assert bundle.ladar_map.resolution_m == pytest.approx(0.05)
    assert bundle.ladar_map.origin_m[:2] == pytest.approx((-1.0, -1.0))


def test_map_image_outside_the_bundle_is_refused(example_bundle: Path, tmp_path: Path) -> None:
    bundle = tmp_path / "b"
    shutil.copytree(example_bundle, bundle)
    text = (bundle / "map.yaml").read_text().replace("image: map.pgm", "image: ../../etc/map.pgm")
    (bundle / "map.yaml").write_text(text)
    with pytest.raises(BundleError, match=r"map.yaml: image '../../etc/map.pgm' leads outside"):
        open_bundle(bundle)


def test_unreadable_map_is_refused_naming_it(example_bundle: Path, tmp_path: Path) -> None:
    bundle = tmp_path / "b"
    shutil.copytree(example_bundle, bundle)
    (bundle / "map.pgm").write_bytes(b"not a pgm")
    with pytest.raises(BundleError, match=r"map.pgm|map.yaml"):
        open_bundle(bundle)
