from pathlib import Path

import numpy as np
import pytest
import soundfile

from earshot.audio.wav import WavError, WavInfo, wav_blocks, wav_info

RATE_HZ = 8000


def signal(frames: int, channels: int = 2) -> np.ndarray:
    """Frames x channels of noise well inside full scale."""
    return np.random.default_rng(7).uniform(-0.9, 0.9, (frames, channels)).astype(np.float32)


def write_wav(path: Path, samples: np.ndarray, subtype: str = "PCM_16") -> Path:
    soundfile.write(str(path), samples, RATE_HZ, subtype=subtype, format="WAV")
    return path


@pytest.mark.parametrize(
    ("subtype", "quantum"),
    [("PCM_16", 2.0**-15), ("PCM_24", 2.0**-23), ("PCM_32", 2.0**-23), ("FLOAT", 0.0)],
)
def test_every_supported_encoding_reads_back(tmp_path: Path, subtype: str, quantum: float) -> None:
    written = signal(3000)
    path = write_wav(tmp_path / "r.wav", written, subtype)
    assert wav_info(path) == WavInfo(RATE_HZ, 3000, 2, subtype)
    blocks = list(wav_blocks(path, 0.0, 1024))
    read = np.concatenate([block.samples for block in blocks], axis=1)
    assert read.dtype == np.float32
    assert read.shape == (2, 3000)
    np.testing.assert_allclose(read, written.T, rtol=0, atol=quantum)


def test_blocks_are_timed_from_the_recording_start(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "r.wav", signal(2500))
    blocks = list(wav_blocks(path, 10.0, 1000))
    assert [block.frames for block in blocks] == [1000, 1000, 500]
    assert [block.start_s for block in blocks] == [10.0, 10.125, 10.25]
    assert all(block.sample_rate_hz == RATE_HZ and block.channels == 2 for block in blocks)


def test_a_frame_range_reads_only_that_part(tmp_path: Path) -> None:
    written = signal(2500)
    path = write_wav(tmp_path / "r.wav", written, "FLOAT")
    blocks = list(wav_blocks(path, 1.0, 300, first_frame=800, last_frame=1500))
    assert [block.frames for block in blocks] == [300, 300, 100]
    assert blocks[0].start_s == 1.0 + 800 / RATE_HZ
    assert blocks[2].start_s == 1.0 + 1400 / RATE_HZ
    read = np.concatenate([block.samples for block in blocks], axis=1)
    np.testing.assert_array_equal(read, written[800:1500].T)


def test_an_empty_range_yields_nothing(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "r.wav", signal(100))
    assert list(wav_blocks(path, 0.0, 64, first_frame=100)) == []


@pytest.mark.parametrize(
    ("first_frame", "last_frame", "frames_per_block"),
    [(-1, None, 64), (50, 40, 64), (0, 101, 64), (0, None, 0)],
)
def test_refuses_a_range_outside_the_file(
    tmp_path: Path, first_frame: int, last_frame: int | None, frames_per_block: int
) -> None:
    path = write_wav(tmp_path / "r.wav", signal(100))
    with pytest.raises(ValueError, match="frames"):
        wav_blocks(path, 0.0, frames_per_block, first_frame, last_frame)


def test_refuses_a_file_that_is_not_audio(tmp_path: Path) -> None:
    path = tmp_path / "notes.wav"
    path.write_bytes(b"RIFF\x10\x00\x00\x00WAVEjunkjunk")
    with pytest.raises(WavError) as caught:
        wav_info(path)
    assert caught.value.path == path
    assert str(caught.value).startswith(f"{path}: is not a readable WAV file (")


def test_refuses_a_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "gone.wav"
    with pytest.raises(WavError, match="is not a readable WAV file"):
        list(wav_blocks(path, 0.0, 64))


def test_refuses_an_unsupported_encoding(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "r.wav", signal(100), "PCM_U8")
    with pytest.raises(WavError) as caught:
        wav_info(path)
    supported = "FLOAT, PCM_16, PCM_24, PCM_32"
    assert caught.value.problem == f"holds PCM_U8 samples; supported are {supported}"


def test_refuses_another_container(tmp_path: Path) -> None:
    path = tmp_path / "r.wav"
    soundfile.write(str(path), signal(100), RATE_HZ, format="FLAC", subtype="PCM_16")
    with pytest.raises(WavError, match="is a FLAC file, not a WAV file"):
        wav_info(path)


def test_a_truncated_file_reads_what_it_holds(tmp_path: Path) -> None:
    path = write_wav(tmp_path / "r.wav", signal(1000))
    with path.open("r+b") as stream:
        stream.truncate(path.stat().st_size - 1000)
    frames = wav_info(path).frames
    assert frames == 750
    assert sum(block.frames for block in wav_blocks(path, 0.0, 256)) == frames
