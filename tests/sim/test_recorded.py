"""A scenario's source that plays a sound file: read, resampled, levelled, looped, rendered."""

import math
from pathlib import Path

import numpy as np
import pytest
import soundfile

from earshot.audio.bundle import open_bundle
from earshot.params import Parameters
from earshot.replay import replay_bundle
from earshot.scoring import score_export
from earshot.sim.mission import render_scenario, simulate_command
from earshot.sim.recorded import RecordingError, recorded_signal, recording_frames
from earshot.sim.scenario import ScenarioError, load_scenario
from earshot.sim.truth import TRUTH_FILE, read_truth


def burst_gate(rate_hz: int, frames: int) -> np.ndarray:
    """True in the first 0.2 s of every 0.5 s."""
    return np.arange(frames) % (rate_hz // 2) < rate_hz // 5


def bursts(rate_hz: int, seconds: float, seed: int = 3) -> np.ndarray:
    """Noise bursts of 0.2 s every 0.5 s, with a hiss 60 dB down between them."""
    rng = np.random.default_rng(seed)
    frames = round(rate_hz * seconds)
    gate = burst_gate(rate_hz, frames)
    return 0.3 * gate * rng.standard_normal(frames) + 3e-4 * rng.standard_normal(frames)


def test_a_recording_is_levelled_on_what_sounds_and_looped(tmp_path: Path) -> None:
    wav = tmp_path / "bursts.wav"
    soundfile.write(wav, bursts(48000, 2.0), 48000, subtype="FLOAT")
    frames = recording_frames(wav, 48000)
    assert frames.size == 96000
    on = burst_gate(48000, frames.size)
    # The bursts (whole 20 ms frames) sound at unit RMS: the hiss between them, 60 dB
    # down, is not counted in the level (counted, it would be 1 / √0.4 of it).
    assert math.sqrt(float(np.mean(frames[on] ** 2))) == pytest.approx(1.0, rel=1e-6)
    signal = recorded_signal(wav, 48000, 5.0, np.random.default_rng(1))
    assert signal.shape == (240000,)
    offset = int(np.flatnonzero(np.isclose(frames, signal[0]))[0])
    np.testing.assert_array_equal(signal, frames[(offset + np.arange(240000)) % 96000])
    again = recorded_signal(wav, 48000, 5.0, np.random.default_rng(1))
    other = recorded_signal(wav, 48000, 5.0, np.random.default_rng(2))
    np.testing.assert_array_equal(signal, again)
    assert not np.array_equal(signal, other)


def test_a_recording_at_another_rate_keeps_its_pitch(tmp_path: Path) -> None:
    wav = tmp_path / "tone.wav"
    t_s = np.arange(44100) / 44100
    stereo = np.column_stack([0.5 * np.sin(2 * math.pi * 1000.0 * t_s), np.zeros(t_s.size)])
    soundfile.write(wav, stereo, 44100, subtype="PCM_24")
    frames = recording_frames(wav, 48000)
    assert frames.size == pytest.approx(48000, abs=1)
    spectrum = np.abs(np.fft.rfft(frames * np.hanning(frames.size)))
    peak_hz = float(np.fft.rfftfreq(frames.size, 1 / 48000)[np.argmax(spectrum)])
    assert peak_hz == pytest.approx(1000.0, abs=2.0)
    # The first channel is the source; a sine's RMS is its amplitude over √2.
    assert math.sqrt(float(np.mean(frames**2))) == pytest.approx(1.0, rel=0.01)


def test_a_file_that_is_no_sound_is_refused(tmp_path: Path) -> None:
    text = tmp_path / "notes.wav"
    text.write_text("not a sound\n")
    with pytest.raises(RecordingError, match="cannot be read as a sound file"):
        recording_frames(text, 48000)
    silent = tmp_path / "silent.wav"
    soundfile.write(silent, np.zeros(4800), 48000)
    with pytest.raises(RecordingError, match="holds only silence"):
        recording_frames(silent, 48000)
    empty = tmp_path / "empty.wav"
    soundfile.write(empty, np.zeros(0), 48000)
    with pytest.raises(RecordingError, match="holds no samples"):
        recording_frames(empty, 48000)


SCENARIO = """\
name: recorded
room: {{size_m: [6.0, 5.0]}}
noise: {{floor_dbfs: -80}}
sources:
  - {{id: v1, kind: voice, x_m: 4.2, y_m: 3.1, level_dbfs: -30, recording: {recording}}}
robots:
  - id: r1
    mic_spacing_m: 0.2
    route:
      - stop: {{x_m: 1.0, y_m: 1.0, yaw_rad: 0.3, listen_s: 2.0}}
      - stop: {{x_m: 3.0, y_m: 0.8, yaw_rad: 1.2, listen_s: 2.0}}
      - stop: {{x_m: 5.2, y_m: 1.2, yaw_rad: 2.4, listen_s: 2.0}}
      - stop: {{x_m: 1.2, y_m: 4.0, yaw_rad: -0.6, listen_s: 2.0}}
"""


def test_a_scenario_source_plays_its_recording_and_is_found(tmp_path: Path) -> None:
    sounds = tmp_path / "sounds"
    sounds.mkdir()
    soundfile.write(sounds / "bursts.flac", bursts(16000, 1.5), 16000)
    path = tmp_path / "recorded.yaml"
    path.write_text(SCENARIO.format(recording="sounds/bursts.flac"))
    scenario = load_scenario(path)
    assert scenario.sources[0].recording == str(sounds / "bursts.flac")
    mission = render_scenario(scenario)
    first = mission.tracks[0].recordings[0].samples[0]
    # The bursts' gaps are heard: a quarter of the 20 ms frames lies 30 dB under the loudest.
    frames = first[: first.size // 960 * 960].reshape(-1, 960).astype(np.float64)
    level = np.mean(frames**2, axis=1)
    assert np.mean(level < level.max() * 1e-3) > 0.25
    out = tmp_path / "bundle"
    simulate_command(path, out)
    export = replay_bundle(open_bundle(out), Parameters())
    score = score_export(export, read_truth(out / TRUTH_FILE))
    assert score.found == 1
    assert score.candidates == 1
    assert score.errors_m()[0] < 0.15


@pytest.mark.parametrize(
    ("recording", "problem"),
    [
        ("missing.wav", "cannot be read as a sound file"),
        ("notes.txt", "cannot be read as a sound file"),
        ("empty.wav", "holds no samples"),
        ("silent.wav", "holds only silence"),
        ("''", "String should have at least 1 character"),
    ],
)
def test_a_bad_recording_is_a_scenario_error_at_its_source(
    tmp_path: Path, recording: str, problem: str
) -> None:
    (tmp_path / "notes.txt").write_text("not a sound\n")
    soundfile.write(tmp_path / "empty.wav", np.zeros(0), 48000)
    soundfile.write(tmp_path / "silent.wav", np.zeros(4800), 48000)
    path = tmp_path / "recorded.yaml"
    path.write_text(SCENARIO.format(recording=recording))
    with pytest.raises(ScenarioError) as raised:
        load_scenario(path)
    assert raised.value.path == "sources[0].recording"
    assert problem in raised.value.problem
    assert str(raised.value).startswith(f"{path}: sources[0].recording: ")
