"""Session bundles: import one into a new session, export a session as one."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Response, UploadFile

from earshot.station import bundles
from earshot.station.routes.common import SessionDep, StationDep
from earshot.station.wire import ImportedSession

IMPORT_PATH = "/api/sessions/import"
"""The bundle upload: the one path whose body streams to its route, up to the station's
max_upload_bytes (app.py's BodyLimit); every other body is held to max_request_bytes."""

router = APIRouter()


@router.post(
    IMPORT_PATH,
    status_code=201,
    tags=["sessions"],
    responses={
        400: {"description": "Not a .zip or .tar.gz, or a member outside the bundle."},
        413: {
            "description": "The upload is over the station's limit (`earshot serve "
            "--max-upload-mib`, 512 MiB by default), or what it unpacks to over twice that."
        },
        422: {"description": "The bundle cannot be read (the message names the file)."},
    },
)
def import_session(
    station: StationDep,
    file: Annotated[UploadFile, File(description="A session bundle, .zip or .tar.gz.")],
) -> ImportedSession:
    """Replay a session bundle into a new session (its audio archived); the new session.

    With it, what the bundle's recordings say is wrong with a robot's microphones.
    """
    imported = bundles.import_bundle(station, file.file, file.filename or "")
    return ImportedSession(**imported.live.info().model_dump(), warnings=imported.warnings)


@router.get("/api/sessions/{sid}/export/bundle.zip", response_class=Response, tags=["exports"])
def bundle_zip(live: SessionDep, station: StationDep) -> Response:
    """The session as a session bundle, with its archived audio (`earshot replay` reads it)."""
    return Response(
        bundles.export_bundle(station, live),
        media_type="application/zip",
        headers={"Content-Disposition": 'attachment; filename="bundle.zip"'},
    )
