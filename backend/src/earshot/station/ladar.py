"""LADAR maps as the station takes them: a map_server YAML and its PGM, checked and read."""

from __future__ import annotations

import tempfile
from pathlib import Path, PurePosixPath

import yaml

from earshot.maps import MapError, OccupancyMap, read_ros_map
from earshot.store import LadarMap


class LadarUploadError(ValueError):
    """A map upload that cannot be used: the message says what is wrong."""


def image_name_of(yaml_text: str) -> str:
    """The plain file name the YAML's `image` key gives (the uploaded PGM is stored under it)."""
    try:
        document = yaml.safe_load(yaml_text)
    except yaml.YAMLError as error:
        raise LadarUploadError(f"map YAML is not valid YAML ({error})") from None
    if not isinstance(document, dict) or not isinstance(document.get("image"), str):
        raise LadarUploadError("map YAML must be a mapping with an `image` file name")
    name = PurePosixPath(document["image"].replace("\\", "/")).name
    if name in {"", ".", ".."}:
        raise LadarUploadError(f"map YAML `image` {document['image']!r} names no file")
    return name


def read_upload(yaml_text: str, image: bytes) -> tuple[str, OccupancyMap]:
    """The image's file name and the map, read exactly as map_server reads the two files.

    LadarUploadError for a YAML or image that map_server would refuse, or a rotated map
    origin (the exports' world files cannot place it).
    """
    name = image_name_of(yaml_text)
    if not image:
        raise LadarUploadError("the map image is empty")
    with tempfile.TemporaryDirectory(prefix="earshot-map-") as directory:
        folder = Path(directory)
        (folder / name).write_bytes(image)
        (folder / "map.yaml").write_text(_with_image(yaml_text, name), encoding="utf-8")
        try:
            occupancy = read_ros_map(folder / "map.yaml")
        except MapError as error:
            raise LadarUploadError(f"{error.file.name}: {error.problem}") from None
    if occupancy.origin_m[2] != 0.0:
        raise LadarUploadError("map origin yaw must be 0 (a rotated map cannot be exported)")
    return name, occupancy


def occupancy_of(stored: LadarMap) -> OccupancyMap:
    """The occupancy grid of a stored map (it was checked when it was loaded)."""
    return read_upload(stored.yaml_text, stored.image)[1]


def _with_image(yaml_text: str, name: str) -> str:
    """The YAML with its `image` pointing at the plain name the image was saved under."""
    document = yaml.safe_load(yaml_text)
    document["image"] = name
    return yaml.safe_dump(document)
