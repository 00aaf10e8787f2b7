from pathlib import Path

import numpy as np
import pytest

from earshot.audio.block import Block
from earshot.audio.bundle import open_bundle
from earshot.audio.bundle_writer import RobotTrack, TimedPose, write_bundle
from earshot.maps import (
    FREE,
    OCCUPIED,
    UNKNOWN,
    MapError,
    OccupancyMap,
    read_ros_map,
    write_ros_map,
)
from earshot.poses import Pose
from earshot.sim.ladar import MAP_MARGIN_M, MAP_RESOLUTION_M, arena_map
from earshot.sim.scenario import Room, Wall


def small_map() -> OccupancyMap:
    """A 4 x 3 cell map whose rows and columns all differ, so any flip shows."""
    occupancy = np.array(
        [
            [OCCUPIED, FREE, FREE, UNKNOWN],
            [FREE, OCCUPIED, FREE, FREE],
            [UNKNOWN, UNKNOWN, FREE, OCCUPIED],
        ],
        dtype=np.int8,
    )
    return OccupancyMap(occupancy, 0.05, (-1.0, -0.5, 0.0))


def pgm_pixels(path: Path) -> np.ndarray:
    """The pixels of a binary PGM as written (row 0 first), read without earshot."""
    data = path.read_bytes()
    magic, size, maximum, pixels = data.split(b"\n", 3)
    assert magic == b"P5"
    assert maximum == b"255"
    columns, rows = (int(value) for value in size.split())
    return np.frombuffer(pixels, np.uint8).reshape(rows, columns)


def test_write_then_read_gives_the_same_map(tmp_path: Path) -> None:
    original = small_map()
    written = write_ros_map(original, tmp_path / "map.yaml")
    assert [path.name for path in written] == ["map.yaml", "map.pgm"]
    read = read_ros_map(tmp_path / "map.yaml")
    assert np.array_equal(read.occupancy, original.occupancy)
    assert read.occupancy.dtype == np.int8
    assert read.resolution_m == original.resolution_m
    assert read.origin_m == original.origin_m
    assert read.size_m == pytest.approx((0.2, 0.15))


def test_image_row_zero_is_the_top_of_the_map(tmp_path: Path) -> None:
    write_ros_map(small_map(), tmp_path / "map.yaml")
    pixels = pgm_pixels(tmp_path / "map.pgm")
    # Map row 0 (smallest y) is the image's last row; the grey levels are map_saver's.
    assert pixels[-1].tolist() == [0, 254, 254, 205]
    assert pixels[0].tolist() == [205, 205, 254, 0]


def test_the_yaml_is_map_server_trinary(tmp_path: Path) -> None:
    write_ros_map(small_map(), tmp_path / "map.yaml")
    text = (tmp_path / "map.yaml").read_text()
    for line in (
        "image: map.pgm",
        "resolution: 0.05",
        "origin: [-1.0, -0.5, 0.0]",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.196",
        "mode: trinary",
    ):
        assert line in text.splitlines()


def test_a_map_with_values_between_is_not_written(tmp_path: Path) -> None:
    occupancy = np.array([[50]], dtype=np.int8)
    with pytest.raises(ValueError, match="trinary"):
        write_ros_map(OccupancyMap(occupancy, 0.05, (0.0, 0.0, 0.0)), tmp_path / "map.yaml")
    assert not (tmp_path / "map.pgm").exists()


def write_map(directory: Path, pgm: bytes, **keys: str) -> Path:
    lines = {"image": "map.pgm", "resolution": "0.1", "origin": "[2.0, 3.0, 0.0]", **keys}
    (directory / "map.pgm").write_bytes(pgm)
    path = directory / "map.yaml"
    path.write_text("".join(f"{key}: {value}\n" for key, value in lines.items() if value))
    return path


def test_plain_pgm_with_comments_and_negate(tmp_path: Path) -> None:
    pgm = b"P2\n# made by hand\n3 2\n# max\n255\n0 254 205\n255 100 0\n"
    plain = read_ros_map(write_map(tmp_path, pgm))
    assert plain.occupancy.tolist() == [[FREE, UNKNOWN, OCCUPIED], [OCCUPIED, FREE, UNKNOWN]]
    assert plain.origin_m == (2.0, 3.0, 0.0)
    negated = read_ros_map(write_map(tmp_path, pgm, negate="1"))
    assert negated.occupancy.tolist() == [[OCCUPIED, UNKNOWN, FREE], [FREE, OCCUPIED, OCCUPIED]]


def test_scale_and_raw_modes(tmp_path: Path) -> None:
    pgm = b"P5\n4 1\n255\n" + bytes([0, 128, 254, 205])
    scale = read_ros_map(write_map(tmp_path, pgm, mode="scale"))
    # p = (255 - 128) / 255 = 0.498: 99 * (0.498 - 0.196) / (0.65 - 0.196) = 66
    assert scale.occupancy.tolist() == [[OCCUPIED, 66, FREE, 0]]
    raw = read_ros_map(write_map(tmp_path, pgm, mode="raw"))
    assert raw.occupancy.tolist() == [[0, UNKNOWN, UNKNOWN, UNKNOWN]]


@pytest.mark.parametrize(
    ("pgm", "keys", "file", "fragment"),
    [
        (b"P5\n1 1\n255\n\x00", {"resolution": ""}, "map.yaml", "resolution: Field required"),
        (b"P5\n1 1\n255\n\x00", {"resolution": "-1"}, "map.yaml", "resolution"),
        (b"P5\n1 1\n255\n\x00", {"mode": "fancy"}, "map.yaml", "mode"),
        (b"P5\n1 1\n255\n\x00", {"image": "elsewhere.pgm"}, "elsewhere.pgm", "cannot be read"),
        (b"\x89PNG\r\n\x1a\n", {}, "map.pgm", "not a PGM image"),
        (b"P5\n4 4\n255\n\x00\x00", {}, "map.pgm", "fewer than the 16 pixels"),
        (b"P2\n2 1\n255\n0\n", {}, "map.pgm", "fewer than the 2 pixels"),
    ],
)
def test_bad_maps_are_refused_naming_the_file(
    tmp_path: Path, pgm: bytes, keys: dict[str, str], file: str, fragment: str
) -> None:
    path = write_map(tmp_path, pgm, **keys)
    with pytest.raises(MapError, match=fragment) as raised:
        read_ros_map(path)
    assert raised.value.file.name == file
    assert str(raised.value).startswith(str(tmp_path))


def test_yaml_that_is_not_a_mapping_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "map.yaml"
    path.write_text("- just\n- a list\n")
    with pytest.raises(MapError, match="mapping"):
        read_ros_map(path)
    path.write_text("image: [unclosed\n")
    with pytest.raises(MapError, match="not valid YAML"):
        read_ros_map(path)


def test_the_example_bundle_map_reads(example_bundle: Path) -> None:
    example = read_ros_map(example_bundle / "map.yaml")
    assert example.occupancy.shape == (160, 200)
    assert example.origin_m == (-1.0, -1.0, 0.0)
    assert set(np.unique(example.occupancy).tolist()) == {UNKNOWN, FREE, OCCUPIED}


def cell_at(occupancy_map: OccupancyMap, x_m: float, y_m: float) -> int:
    column = int((x_m - occupancy_map.origin_m[0]) // occupancy_map.resolution_m)
    row = int((y_m - occupancy_map.origin_m[1]) // occupancy_map.resolution_m)
    return int(occupancy_map.occupancy[row, column])


def test_the_arena_map_draws_walls_inside_and_outside() -> None:
    room = Room(size_m=(6.0, 4.0), walls=[Wall(from_m=(3.0, 0.0), to_m=(3.0, 2.0))])
    arena = arena_map(room)
    assert arena.resolution_m == MAP_RESOLUTION_M
    assert arena.origin_m == (-MAP_MARGIN_M, -MAP_MARGIN_M, 0.0)
    assert arena.size_m == pytest.approx((6.0 + 2 * MAP_MARGIN_M, 4.0 + 2 * MAP_MARGIN_M))
    assert cell_at(arena, 1.0, 1.0) == FREE
    assert cell_at(arena, 5.0, 3.0) == FREE
    assert cell_at(arena, 3.0, 3.0) == FREE  # past the partition's end
    assert cell_at(arena, 3.01, 1.0) == OCCUPIED  # the partition
    assert cell_at(arena, 0.01, 2.0) == OCCUPIED  # outer walls, all four
    assert cell_at(arena, 5.99, 2.0) == OCCUPIED
    assert cell_at(arena, 2.0, 0.01) == OCCUPIED
    assert cell_at(arena, 2.0, 3.99) == OCCUPIED
    assert cell_at(arena, -0.3, 2.0) == UNKNOWN
    assert cell_at(arena, 2.0, 4.3) == UNKNOWN


def test_a_bundle_written_with_a_map_names_it(tmp_path: Path) -> None:
    pose = Pose(1.0, 1.0, 0.0)
    samples = np.zeros((2, 480), dtype=np.float32)
    track = RobotTrack(
        "r1",
        ((0.0, 0.1), (0.0, -0.1)),
        [TimedPose(0.0, pose), TimedPose(0.01, pose)],
        [Block(samples, 48000.0, 0.0)],
    )
    arena = arena_map(Room(size_m=(4.0, 3.0)))
    index = write_bundle(tmp_path / "bundle", "mapped", [track], ladar_map=arena)
    assert index.map == "map.yaml"
    bundle = open_bundle(tmp_path / "bundle")
    assert bundle.map_path == (tmp_path / "bundle" / "map.yaml").resolve()
    assert np.array_equal(read_ros_map(bundle.map_path).occupancy, arena.occupancy)
