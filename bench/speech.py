"""Real synthesised speech for the benchmarks: espeak-ng saying what a trapped victim says.

`bench_delay` measures delay estimation on it beside the synthetic signals, and
`bench_accuracy --real-speech` lets every voice of the scenarios say it instead of
`sim.signals.voice`: the synthetic voice is what the defaults were chosen on, and real
speech (consonants, other pitch contours) is how they are checked against a voice they
were not chosen on.
"""

from __future__ import annotations

import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import numpy.typing as npt
import soundfile

FloatArray = npt.NDArray[np.float64]

SPEECH_LINES = (
    "Help! Is anybody there? I am trapped under the concrete and I cannot move my legs.",
    "Can you hear me? Over here, behind the wall, please hurry, the water is rising.",
    "My name is Anna, there are two of us down here, my friend is not answering anymore.",
    "I can hear your machine. Keep coming this way. I am knocking on the pipe, listen.",
)
ESPEAK_VOICES = ("en", "en+f3", "en-us+m3", "en+f5")

PAUSE_S = (0.3, 1.2)
"""A caller's pause between two lines, drawn uniformly from this range, s."""


def espeak_takes() -> Iterator[tuple[FloatArray, float]]:
    """espeak-ng's takes (samples, rate in Hz): every line in turn, in another voice and pace."""
    with tempfile.TemporaryDirectory() as folder:
        wav = Path(folder) / "speech.wav"
        take = 0
        while True:
            voice_name = ESPEAK_VOICES[take % len(ESPEAK_VOICES)]
            line = SPEECH_LINES[take % len(SPEECH_LINES)]
            speed = str(150 + 15 * (take % 4))
            subprocess.run(
                ["espeak-ng", "-v", voice_name, "-s", speed, "-w", str(wav), line],
                check=True,
                capture_output=True,
            )
            samples, rate_hz = soundfile.read(wav, dtype="float64")
            yield samples, float(rate_hz)
            take += 1


def write_calls(path: Path, duration_s: float, seed: int = 0) -> None:
    """Write at least `duration_s` of a victim calling out (takes with pauses) as a WAV."""
    rng = np.random.default_rng(seed)
    pieces: list[FloatArray] = []
    total_s, rate_hz = 0.0, 0.0
    for samples, rate_hz in espeak_takes():
        pause = np.zeros(round(rng.uniform(*PAUSE_S) * rate_hz))
        pieces += [samples, pause]
        total_s += (samples.size + pause.size) / rate_hz
        if total_s >= duration_s:
            break
    soundfile.write(path, np.concatenate(pieces), int(rate_hz), subtype="PCM_16")
