"""The map must not depend on the microphones' gain: T is absolute, the evidence is not."""

import math
import shutil
from pathlib import Path

import pytest
import soundfile

from earshot.audio.bundle import open_bundle
from earshot.params import Parameters
from earshot.replay import replay_bundle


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
