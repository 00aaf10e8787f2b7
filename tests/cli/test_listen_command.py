"""`earshot devices` and `earshot listen` through the real PortAudio stack.

There is no sound card here: the input is a virtual ALSA device, a `file` PCM over `null`
whose `infile` holds the raw samples a microphone pair would have recorded (a voice
rendered in a free field at a known bearing), converted by a `plug` PCM to whatever
PortAudio asks for. ALSA reads its configuration from `$HOME/.asoundrc`, so each test's
`earshot` runs with its own HOME. The null device keeps no time, so a capture of N seconds
returns as soon as the samples are read.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
import soundfile

from earshot.audio.bundle import open_bundle
from earshot.dsp.geometry import PairGeometry
from earshot.poses import Pose
from earshot.sim.freefield import PointSource, mic_positions_world, render_free_field
from earshot.sim.signals import voice

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "station"))
from station_harness import (
    OPERATOR,
    R1,
    Station,
    bearer,
    create_session,
    free_port,
    running_station,
)

RATE_HZ = 48000
PAIR_M = ((0.0, 0.1), (0.0, -0.1))
ROBOT = Pose(1.0, 2.0, 0.5)
SOURCE_M = (1.9, 4.3)
"""0.7 rad to the left of the robot's heading, 2.5 m away."""
SECONDS = 2.0
DEVICE = "earshot_test"
LISTEN = ("listen", "--device", DEVICE, "--latency-s", "4")
"""The virtual input keeps no time: its buffer must hold the whole recording, or ALSA
overwrites what PortAudio has not read yet (a real sound card says it overflowed)."""

Completed = subprocess.CompletedProcess[str]
Run = Callable[..., Completed]


def expected_lag_samples() -> float:
    """The lag the voice makes at the pair, from the geometry alone."""
    robot_pair = PairGeometry.from_mics(PAIR_M, RATE_HZ, 343.0)
    pair = replace(
        robot_pair, center_m=(ROBOT.x_m, ROBOT.y_m), axis_rad=ROBOT.yaw_rad + robot_pair.axis_rad
    )
    return pair.lag_samples_of_direction(
        math.atan2(SOURCE_M[1] - ROBOT.y_m, SOURCE_M[0] - ROBOT.x_m)
    )


def recorded_pair() -> np.ndarray[Any, Any]:
    """What the pair hears of the voice, 16-bit: (2, frames) int16."""
    rng = np.random.default_rng(5)
    signal = voice(RATE_HZ, SECONDS, rng)
    samples = render_free_field(
        [PointSource(SOURCE_M, signal, -20.0)],
        mic_positions_world(ROBOT, PAIR_M),
        RATE_HZ,
        SECONDS,
        343.0,
        snr_db=25.0,
        rng=rng,
    )
    return np.round(np.clip(samples, -1.0, 1.0) * 32767).astype(np.int16)


ASOUNDRC = """
pcm.{device} {{
    type plug
    slave {{ pcm "{device}_file"; format S16_LE; rate {rate}; channels {channels} }}
    hint {{ show on description "Earshot test input" }}
}}
pcm.{device}_file {{
    type file
    slave.pcm "null"
    file "/dev/null"
    infile "{infile}"
    format "raw"
}}
"""


@pytest.fixture
def home(tmp_path: Path) -> Path:
    """A HOME whose .asoundrc offers the virtual input, fed with the pair's 16-bit samples."""
    home = tmp_path / "home"
    home.mkdir()
    samples = recorded_pair()
    feed(home, samples)
    (home / ".asoundrc").write_text(
        ASOUNDRC.format(device=DEVICE, rate=RATE_HZ, channels=2, infile=home / "pair.raw")
    )
    np.save(home / "pair.npy", samples)
    return home


@pytest.fixture
def run(home: Path, run_earshot: Run) -> Run:
    """Run `earshot ARGS...` with the virtual input's HOME; `stdin` feeds its input."""

    def run_listening(*args: str | Path | float, stdin: str | None = None) -> Completed:
        return run_earshot(*args, env={"HOME": str(home)}, stdin=stdin)

    return run_listening


def feed(home: Path, samples: np.ndarray[Any, Any]) -> None:
    """Put (2, frames) int16 samples in the virtual input."""
    (home / "pair.raw").write_bytes(samples.T.astype("<i2").tobytes())


def records(result: subprocess.CompletedProcess[str]) -> list[dict[str, Any]]:
    assert result.returncode == 0, result.stderr
    return [json.loads(line) for line in result.stdout.splitlines()]


def test_devices_lists_the_virtual_input(run: Run) -> None:
    result = run("devices")
    assert result.returncode == 0, result.stderr
    assert any(
        line.split(": ", 1)[1].startswith(f"{DEVICE} (ALSA") for line in result.stdout.splitlines()
    ), result.stdout


def test_listen_hears_the_voice_at_its_lag(run: Run) -> None:
    before_s = time.time()
    heard = records(run(*LISTEN, "--seconds", SECONDS))
    assert len(heard) == SECONDS / 0.25
    # The robot clock: seconds since the epoch, the windows 0.25 s apart, contiguous.
    times = [record["t_s"] for record in heard]
    assert before_s - 1.0 < times[0] < time.time()
    assert np.allclose(np.diff(times), 0.25, atol=1e-9)
    expected = expected_lag_samples()
    assert 5.0 < abs(expected) < 20.0  # a bearing well off the broadside, inside the focus
    lags = [record["peaks"][0]["lag_s"] * RATE_HZ for record in heard if record["peaks"]]
    assert len(lags) >= 6
    assert np.median(np.abs(np.array(lags) - expected)) < 0.3


def test_a_pair_wired_right_is_not_said_to_be_miswired(run: Run) -> None:
    result = run(*LISTEN, "--seconds", SECONDS, "--quiet")
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines() == ["earshot: listened 2.00 s: 8 windows"]


@pytest.mark.parametrize(
    ("channel_1", "line"),
    [
        (
            lambda samples: -samples,
            "r1: below c/4d its microphones hear sound in opposite phase",
        ),
        (
            np.zeros_like,
            "the capture: channel 1 (microphone 1 of r1) is silent in the band",
        ),
    ],
)
def test_a_miswired_pair_is_said_so_at_the_end(
    run: Run, home: Path, channel_1: Callable[[Any], Any], line: str
) -> None:
    samples = recorded_pair()
    feed(home, np.stack([samples[0], channel_1(samples[1])]))
    result = run(*LISTEN, "--seconds", SECONDS, "--quiet")
    assert result.returncode == 0, result.stderr
    assert line in result.stderr


def test_the_pairs_channels_are_the_inputs_asked_for(run: Run) -> None:
    straight = records(run(*LISTEN, "--seconds", 1))
    swapped = records(run(*LISTEN, "--seconds", 1, "--inputs", "2,1"))
    for one, other in zip(straight, swapped, strict=True):
        assert one["peaks"]
        assert other["peaks"]
        assert other["peaks"][0]["lag_s"] == pytest.approx(-one["peaks"][0]["lag_s"], abs=2e-6)


def test_a_recorded_bundle_holds_the_audio_and_replays_to_the_same_bearings(
    run: Run, home: Path, tmp_path: Path
) -> None:
    bundle = tmp_path / "heard"
    live = records(run(*LISTEN, "--seconds", SECONDS, "--pose", "1,2,0.5", "--bundle", bundle))
    opened = open_bundle(bundle)
    (robot,) = opened.robots
    assert robot.mics_m == PAIR_M
    assert len(robot.recordings) == 1
    audio, rate = soundfile.read(bundle / robot.recordings[0].name, dtype="float64")
    assert rate == RATE_HZ
    sent = np.load(home / "pair.npy").T / 32768.0
    assert audio.shape == sent.shape
    assert np.max(np.abs(audio - sent)) < 1e-6  # 16-bit samples kept exactly in 24 bits
    poses = (bundle / "r1_poses.csv").read_text().splitlines()
    assert poses[0] == "t_s,x_m,y_m,yaw_rad"
    assert all(line.endswith(",1.000000,2.000000,0.500000") for line in poses[1:])
    replayed = records(run("bearings", bundle))
    assert [r["t_s"] for r in replayed] == pytest.approx([r["t_s"] for r in live], abs=1e-6)
    for one, other in zip(live, replayed, strict=True):
        assert [p["lag_s"] for p in one["peaks"]] == pytest.approx(
            [p["lag_s"] for p in other["peaks"]], abs=1e-7
        )


def test_poses_streamed_on_stdin_go_into_the_bundle(run: Run, tmp_path: Path) -> None:
    now = time.time()
    rows = f"t_s,x_m,y_m,yaw_rad\n{now - 60:.6f},1,2,0.5\n{now + 600:.6f},1.5,2,0.5\n"
    bundle = tmp_path / "streamed"
    result = run(
        *LISTEN, "--seconds", 1, "--poses", "-", "--bundle", bundle,
        "--quiet", stdin=rows,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert result.stdout == ""
    poses = open_bundle(bundle).robots[0].poses
    assert poses.x_m.tolist() == [1.0, 1.5]
    assert "listened 1.00 s: 4 windows" in result.stderr


def test_a_bad_pose_row_stops_the_listening_and_keeps_the_bundle(run: Run, tmp_path: Path) -> None:
    now = time.time()
    rows = tmp_path / "poses.csv"
    rows.write_text(f"{now - 60:.6f},1,2,0.5\n{now + 1:.6f},1,north,0.5\n")
    bundle = tmp_path / "stopped"
    result = run(
        *LISTEN, "--seconds", SECONDS, "--poses", rows, "--bundle", bundle,
        "--quiet",
    )  # fmt: skip
    assert result.returncode == 2
    assert f"{rows}: line 2: y_m 'north' is not a number" in result.stderr
    assert open_bundle(bundle).robots[0].poses.t_s.tolist() == pytest.approx([now - 60])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--device", "no such card"), "device 'no such card': no input is named so; the inputs"),
        (("--device", "99"), "device 99: no input has that index"),
        (("--inputs", "1,1"), "inputs: both microphones on channel 1"),
        (("--inputs", "0,1"), "--inputs '0,1': channel numbers count from 1"),
        (("--inputs", "1"), "--inputs '1': 2 numbers separated by commas"),
        (("--rate-hz", "1000"), f"{DEVICE}: cannot capture 2 channels at 1000 Hz (Invalid"),
        (("--rate-hz", "1"), "the band 300–5000 Hz holds no FFT bin at 1 Hz"),
        (("--mics", "0,0.1,0,0.1"), "the two microphones must not stand at the same place"),
        (("--pose", "1,2"), "--pose '1,2': 3 numbers separated by commas"),
        (("--pose", "1,2,nan"), "--pose '1,2,nan': the numbers must be finite"),
        (("--pose", "1,2,0", "--poses", "-"), "--pose and --poses"),
        (("--station", "http://127.0.0.1:9"), "--station and --session go together"),
        (("--station", "http://127.0.0.1:9", "--session", "1"), "need the robot's poses"),
        (("--bundle", "b"), "need the robot's poses"),
        (("--set", "no_such=1"), "no_such"),
    ],
)
def test_bad_settings_exit_2_before_listening(
    run: Run, args: tuple[str, ...], message: str
) -> None:
    result = run(*LISTEN, "--seconds", 1, *args)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert result.stdout == ""
    if args[0] == "--device":
        assert f"0: {DEVICE} (" in result.stderr  # the inputs there are, listed


def test_an_existing_bundle_is_left_as_it_was(
    run: Run, tmp_path: Path, example_bundle: Path
) -> None:
    bundle = tmp_path / "kept"
    shutil.copytree(example_bundle, bundle)
    before = {path.name: path.read_bytes() for path in bundle.iterdir()}
    result = run(*LISTEN, "--seconds", 1, "--pose", "0,0,0", "--bundle", bundle)
    assert result.returncode == 2
    assert "already holds a session bundle" in result.stderr
    assert {path.name: path.read_bytes() for path in bundle.iterdir()} == before


@pytest.fixture
def station(tmp_path: Path) -> Iterator[Station]:
    with running_station(tmp_path, tokens=True) as station:
        yield station


def test_listen_feeds_the_station_and_a_restart_numbers_on(run: Run, station: Station) -> None:
    with httpx.Client(base_url=station.url, headers=bearer(OPERATOR), timeout=30.0) as client:
        session_id = create_session(client)
        args = (*LISTEN, "--seconds", SECONDS, "--pose", "1,2,0.5", "--quiet")
        linked = ("--station", station.url, "--session", session_id, "--token", R1)
        for run_number in (1, 2):
            result = run(*args, *linked)
            assert result.returncode == 0, result.stderr
            # A batch of poses and one of observations a second of audio.
            assert "4 batches taken by the station" in result.stderr
            (robot,) = client.get(f"/api/sessions/{session_id}/robots").json()["robots"]
            assert robot["robot"] == "r1"
            assert robot["mics_m"] == [list(mic) for mic in PAIR_M]
            assert robot["batches"] == 4 * run_number
            assert robot["missing_batches"] == 0
            assert robot["waiting_batches"] == 0
            assert robot["last_pose"]["x_m"] == 1.0
        session = client.get(f"/api/sessions/{session_id}").json()
        assert session["fusion"]["measurements"] == 2 * SECONDS / 0.25


def test_a_robot_without_its_token_is_refused(run: Run, station: Station) -> None:
    with httpx.Client(base_url=station.url, headers=bearer(OPERATOR), timeout=30.0) as client:
        session_id = create_session(client)
    result = run(
        *LISTEN, "--seconds", 1, "--pose", "1,2,0.5",
        "--station", station.url, "--session", session_id,
    )  # fmt: skip
    assert result.returncode == 2
    assert "the station answered 401" in result.stderr


def test_a_station_that_does_not_answer_is_said_so(run: Run) -> None:
    url = f"http://127.0.0.1:{free_port()}"
    result = run(
        *LISTEN, "--seconds", 1, "--pose", "1,2,0.5",
        "--station", url, "--session", 1, "--station-wait-s", 1,
    )  # fmt: skip
    assert result.returncode == 2
    assert f"the station at {url} did not answer in 1 s" in result.stderr


def interruptible() -> None:
    """In the robot's process before it starts: Ctrl-C back to its default.

    A shell without job control starts a background command with SIGINT ignored, and
    the command's children inherit that (Python then installs no handler of its own):
    run so, the robot would never hear the test's Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_while_waiting_for_the_station_exits_130(home: Path, tmp_path: Path) -> None:
    # The robot is trying the station once its first connection arrives, however long its
    # start took (on a busy machine, past any fixed wait: an interrupt in the middle of
    # the imports kills Python outright); the station then goes, and every later try is
    # refused. Its stderr goes to a file, and the robot itself is waited for, not the end
    # of its pipes, which a process it started could hold open.
    stderr_path = tmp_path / "stderr.txt"
    with socket.create_server(("127.0.0.1", 0)) as station, stderr_path.open("w") as stderr:
        station.settimeout(120.0)
        url = f"http://127.0.0.1:{station.getsockname()[1]}"
        listening = subprocess.Popen(
            [
                str(Path(sys.executable).with_name("earshot")),
                *LISTEN, "--seconds", "1", "--pose", "1,2,0.5", "--quiet",
                "--station", url, "--session", "1", "--station-wait-s", "60",
            ],
            cwd=tmp_path,
            env={**os.environ, "HOME": str(home)},
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            preexec_fn=interruptible,
        )  # fmt: skip
        connection, _ = station.accept()
        connection.close()
    time.sleep(1.0)  # refused, and waiting to try again
    assert listening.poll() is None
    listening.send_signal(signal.SIGINT)
    assert listening.wait(timeout=30) == 130
    message = stderr_path.read_text()
    assert "interrupted before the station took everything" in message
    assert "Traceback" not in message
