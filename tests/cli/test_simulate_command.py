"""`earshot simulate`: a scenario whose source plays a recording, and bad recordings."""

import json
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np
import soundfile

from earshot.sim.truth import TRUTH_FILE, read_truth

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]


def scenario_json(recording: str) -> str:
    """A room with one knocking source playing `recording` and one robot's stop, as JSON."""
    source = {"id": "k1", "kind": "knocking", "x_m": 4.0, "y_m": 3.0, "level_dbfs": -30}
    stop = {"x_m": 1.0, "y_m": 1.0, "yaw_rad": 0.3, "listen_s": 1.0}
    return json.dumps(
        {
            "name": "recorded-knock",
            "room": {"size_m": [6.0, 5.0], "rt60_s": 0.3},
            "noise": {"floor_dbfs": -80},
            "sources": [{**source, "recording": recording}],
            "robots": [{"id": "r1", "mic_spacing_m": 0.2, "route": [{"stop": stop}]}],
        }
    )


def test_a_source_plays_its_recording_into_the_bundle(
    run_earshot: RunEarshot, tmp_path: Path
) -> None:
    knocks = np.zeros(44100)
    knocks[::11025] = 0.8  # four clicks a second
    soundfile.write(tmp_path / "knocks.wav", knocks, 44100, subtype="PCM_16")
    scenario = tmp_path / "scenario.json"
    scenario.write_text(scenario_json("knocks.wav"))
    result = run_earshot("simulate", scenario, "--out", tmp_path / "bundle")
    assert result.returncode == 0, result.stderr
    assert "1 source(s), 1 robot(s), 6 x 5 m room, RT60 0.3 s" in result.stdout
    heard, rate_hz = soundfile.read(tmp_path / "bundle" / "r1_000.wav")
    assert rate_hz == 48000
    # The clicks, resampled to 48 kHz, stand out a quarter second (12 000 samples) apart.
    loud = np.flatnonzero(np.abs(heard[:, 0]) > 0.5 * np.abs(heard[:, 0]).max())
    onsets = loud[np.r_[True, np.diff(loud) > 1000]]
    assert len(onsets) == 4
    np.testing.assert_allclose(np.diff(onsets), 12000, atol=3)
    truth = read_truth(tmp_path / "bundle" / TRUTH_FILE)
    assert [(s.id, s.kind, s.x_m, s.y_m) for s in truth.sources] == [("k1", "knocking", 4.0, 3.0)]


def test_a_bad_recording_exits_2_naming_the_source_and_writes_nothing(
    run_earshot: RunEarshot, tmp_path: Path
) -> None:
    (tmp_path / "notes.txt").write_text("a list, not a sound\n")
    for recording, problem in [
        ("missing.wav", "cannot be read as a sound file"),
        ("notes.txt", "cannot be read as a sound file"),
    ]:
        scenario = tmp_path / "scenario.json"
        scenario.write_text(scenario_json(recording))
        result = run_earshot("simulate", scenario, "--out", tmp_path / "bundle")
        assert result.returncode == 2
        assert result.stderr.startswith(f"earshot: {scenario}: sources[0].recording: {problem}")
        assert len(result.stderr.splitlines()) == 1
        assert not (tmp_path / "bundle").exists()
