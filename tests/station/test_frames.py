"""The grid frame codec against the committed test vectors the console decodes too."""

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from earshot.station import frames


@pytest.fixture(scope="module")
def vectors(repo_root: Path) -> list[dict[str, Any]]:
    document = json.loads((repo_root / "shared-schema" / "frame-vectors.json").read_text())
    assert document["format"] == "earshot-grid-frames/1"
    found: list[dict[str, Any]] = document["vectors"]
    return found


def test_every_vector_decodes_to_its_meaning(vectors: list[dict[str, Any]]) -> None:
    assert len(vectors) >= 3
    for vector in vectors:
        frame = frames.decode(bytes.fromhex(vector["hex"]))
        meaning = vector["decoded"]
        assert frame.kind == meaning["kind"]
        assert (frame.seq, frame.row0, frame.col0) == (
            meaning["seq"],
            meaning["row0"],
            meaning["col0"],
        )
        assert frame.shape == (meaning["rows"], meaning["cols"])
        assert list(frame.planes) == list(meaning["layers"])
        for name, cells in meaning["layers"].items():
            plane = next(p for p in frames.LAYERS if p.name == name)
            np.testing.assert_array_equal(frame.planes[name], np.array(cells, dtype=plane.dtype))


def test_every_meaning_encodes_to_its_bytes(vectors: list[dict[str, Any]]) -> None:
    for vector in vectors:
        meaning = vector["decoded"]
        planes = {name: np.array(cells) for name, cells in meaning["layers"].items()}
        data = frames.encode(
            meaning["kind"], meaning["seq"], meaning["row0"], meaning["col0"], planes
        )
        assert data.hex() == vector["hex"], vector["name"]


def test_the_header_is_28_bytes_and_planes_are_aligned() -> None:
    assert frames.HEADER.size == 28
    offset = frames.HEADER.size
    cells = 3 * 5  # an odd count: alignment must hold for any rectangle
    for plane in frames.LAYERS:
        assert offset % plane.dtype.itemsize == 0, plane.name
        offset += cells * plane.dtype.itemsize


@pytest.mark.parametrize(
    ("mutate", "problem"),
    [
        (lambda b: b"XSGF" + b[4:], "magic"),
        (lambda b: b[:4] + b"\x02" + b[5:], "version"),
        (lambda b: b[:5] + b"\x09" + b[6:], "kind"),
        (lambda b: b[:6] + b"\xff\x00" + b[8:], "mask"),
        (lambda b: b[:-1], "bytes"),
        (lambda b: b + b"\x00", "bytes"),
        (lambda b: b[:10], "at least"),
    ],
)
def test_malformed_frames_are_refused(
    vectors: list[dict[str, Any]], mutate: Any, problem: str
) -> None:
    good = bytes.fromhex(vectors[0]["hex"])
    with pytest.raises(frames.FrameError, match=problem):
        frames.decode(mutate(good))


def test_band_rows_keep_frames_under_the_bound() -> None:
    for cols in (1, 7, 200, 4000):
        rows = frames.band_rows(cols, 1 << 20)
        size = frames.HEADER.size + rows * cols * sum(p.dtype.itemsize for p in frames.LAYERS)
        assert rows >= 1
        assert size <= 1 << 20 or rows == 1
