"""The session's LADAR map (ROS map_server YAML + PGM)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Response, UploadFile

from earshot.station.errors import InvalidError, NotFoundError
from earshot.station.ladar import LadarUploadError, read_upload
from earshot.station.routes.common import SessionDep
from earshot.station.wire import LadarMapOut

router = APIRouter(prefix="/api/sessions/{sid}/map", tags=["map"])


@router.put("")
def put_map(
    live: SessionDep,
    yaml: Annotated[UploadFile, File(description="The map_server YAML file.")],
    image: Annotated[UploadFile, File(description="The PGM image its `image` key names.")],
) -> LadarMapOut:
    """Load the session's LADAR map; the sound grid moves onto its extent (a re-fuse)."""
    try:
        yaml_text = yaml.file.read().decode("utf-8")
    except UnicodeDecodeError:
        raise InvalidError("the map YAML is not UTF-8 text") from None
    pixels = image.file.read()
    try:
        name, occupancy = read_upload(yaml_text, pixels)
    except LadarUploadError as error:
        raise InvalidError(str(error)) from None
    return live.load_map(yaml_text, name, pixels, occupancy)


@router.get("")
def get_map(live: SessionDep) -> LadarMapOut:
    """The LADAR map's YAML, extent and where to fetch its image."""
    out = live.map_out()
    if out is None:
        raise NotFoundError(f"session {live.id} has no LADAR map")
    return out


@router.get("/image", response_class=Response)
def get_map_image(live: SessionDep) -> Response:
    """The LADAR map's PGM image, as loaded."""
    stored = live.ladar_map()
    if stored is None:
        raise NotFoundError(f"session {live.id} has no LADAR map")
    return Response(
        stored.image,
        media_type="image/x-portable-graymap",
        headers={"Content-Disposition": f'attachment; filename="{stored.image_name}"'},
    )
