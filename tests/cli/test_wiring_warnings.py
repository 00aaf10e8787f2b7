"""`earshot replay` and `earshot bearings` say when a robot's microphones look miswired."""

import json
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import soundfile

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]

INVERTED = "r1: below c/4d its microphones hear sound in opposite phase"


def _rewired(example_bundle: Path, tmp_path: Path, gains: tuple[float, float]) -> Path:
    """The example bundle with each recording's channels scaled by `gains`, as written."""
    bundle = tmp_path / "rewired"
    shutil.copytree(example_bundle, bundle)
    for wav in sorted(bundle.glob("*.wav")):
        subtype = soundfile.info(wav).subtype
        samples, rate = soundfile.read(wav, always_2d=True)
        soundfile.write(wav, samples * np.array(gains), rate, subtype=subtype)
    return bundle


def test_a_bundle_wired_right_gets_no_warning(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    result = run_earshot("replay", example_bundle, "--export", tmp_path / "v.json")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""


def test_an_inverted_microphone_is_said_and_the_replay_still_runs(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    bundle = _rewired(example_bundle, tmp_path, (1.0, -1.0))
    export = tmp_path / "v.json"
    result = run_earshot("replay", bundle, "--export", export)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"earshot: {INVERTED}")
    assert "over 4 recording(s)" in lines[0]
    assert "inverted polarity" in lines[0]
    assert json.loads(export.read_text())["format"] == "earshot-victims/1"
    # Wired back (both channels negated is a pair wired right), the warning goes.
    back = _rewired(bundle, tmp_path / "back", (-1.0, 1.0))
    assert run_earshot("replay", back, "--export", export).stderr == ""


def test_a_dead_microphone_is_said_per_recording(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    bundle = _rewired(example_bundle, tmp_path, (1.0, 0.0))
    result = run_earshot("bearings", bundle)
    assert result.returncode == 0, result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines == [
        f"earshot: r1_00{i}.wav: channel 1 (microphone 1 of r1) is silent in the band:"
        " is the microphone dead, unplugged or turned down?"
        for i in range(4)
    ]
    assert result.stdout.strip()  # the bearings are still printed, one line a window


def test_a_turned_down_microphone_is_said_with_how_far_down(
    run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path
) -> None:
    bundle = _rewired(example_bundle, tmp_path, (0.01, 1.0))
    result = run_earshot("replay", bundle, "--export", tmp_path / "v.json")
    assert result.returncode == 0, result.stderr
    assert "earshot: r1_000.wav: channel 0 (microphone 0 of r1) is 40 dB below channel 1" in (
        result.stderr
    )
    assert INVERTED not in result.stderr
