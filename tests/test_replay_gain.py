"""The map must not depend on the microphones' gain, nor on what lies outside the band.

T is absolute, the evidence is not; a DC offset and mains hum lie below the band, and
clipping keeps the signs, so the zero crossings, of what the band holds.
"""

import math
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
import soundfile

from earshot.audio.bundle import open_bundle
from earshot.export.victims import Victim
from earshot.params import Parameters
from earshot.replay import replay_bundle

Samples = npt.NDArray[np.float64]


@pytest.mark.parametrize("gain", [1.0, 0.0003])
def test_a_quiet_recording_is_localised_like_a_loud_one(
    example_bundle: Path, tmp_path: Path, gain: float
) -> None:
    bundle = tmp_path / "b"
    shutil.copytree(example_bundle, bundle)
    for wav in bundle.glob("*.wav"):
        samples, rate = soundfile.read(wav, dtype="float64")
        soundfile.write(wav, samples * gain, rate, subtype="FLOAT")
    export = replay_bundle(open_bundle(bundle), Parameters())
    assert [math.hypot(v.x_m - 5.2, v.y_m - 3.9) < 0.3 for v in export.victims] == [True]


def _hum_in_opposition(samples: Samples, rate: int) -> Samples:
    hum = 0.05 * np.sin(2 * np.pi * 50.0 * np.arange(len(samples)) / rate)
    return samples + hum[:, np.newaxis] * np.array([1.0, -1.0])


@pytest.mark.parametrize(
    "spoil",
    [
        lambda samples, rate: samples + 0.2,  # a DC offset on both channels
        _hum_in_opposition,  # 50 Hz mains hum, opposite in the two channels
        lambda samples, rate: samples * np.array([1.0, 0.5]),  # one microphone 6 dB down
        lambda samples, rate: np.clip(samples * 30.0, -1.0, 1.0),  # driven into clipping
    ],
    ids=["dc-offset", "hum", "one-microphone-6-db-down", "clipped"],
)
def test_what_lies_outside_the_band_does_not_move_the_victim(
    example_bundle: Path,
    example_victims: list[Victim],
    tmp_path: Path,
    spoil: Callable[[Samples, int], Samples],
) -> None:
    bundle = tmp_path / "b"
    shutil.copytree(example_bundle, bundle)
    for wav in bundle.glob("*.wav"):
        samples, rate = soundfile.read(wav, dtype="float64", always_2d=True)
        spoiled = spoil(samples, rate)
        assert not np.allclose(spoiled, samples)
        soundfile.write(wav, spoiled, rate, subtype="FLOAT")
    (clean,) = example_victims
    (victim,) = replay_bundle(open_bundle(bundle), Parameters()).victims
    assert math.hypot(victim.x_m - clean.x_m, victim.y_m - clean.y_m) < 0.05
