"""What the team hands in: victims JSON, pois CSV, PDF sheet, map TIFF and world file."""

from __future__ import annotations

from fastapi import APIRouter, Response

from earshot.station import exports
from earshot.station.routes.common import SessionDep

router = APIRouter(prefix="/api/sessions/{sid}/export", tags=["exports"])


@router.get("/victims.json", response_class=Response)
def victims_json(live: SessionDep) -> Response:
    """The victims as earshot-victims/1, with every parameter the map was made with."""
    document, _picture = exports.victim_export(live)
    return _file(document.model_dump_json(indent=2) + "\n", "application/json", "victims.json")


@router.get("/pois.csv", response_class=Response)
def pois_csv(live: SessionDep) -> Response:
    """The RoboCup pois sheet 1.2."""
    return _file(exports.pois(live), "text/csv; charset=utf-8", "pois.csv")


@router.get("/sheet.pdf", response_class=Response)
def sheet_pdf(live: SessionDep) -> Response:
    """The printable victim sheet: the map with numbered victims, then their table."""
    return _file(exports.sheet(live), "application/pdf", "sheet.pdf")


@router.get("/map.tif", response_class=Response)
def map_tif(live: SessionDep) -> Response:
    """The map image with the victims as numbered red circles (hector_geotiff's style)."""
    return _file(exports.tiff(live), "image/tiff", "map.tif")


@router.get("/map.tfw", response_class=Response)
def map_tfw(live: SessionDep) -> Response:
    """The ESRI world file that places map.tif in the map frame."""
    return _file(exports.tfw(live), "text/plain; charset=utf-8", "map.tfw")


def _file(content: str | bytes, media_type: str, name: str) -> Response:
    return Response(
        content,
        media_type=media_type,
        headers={"Content-Disposition": f'attachment; filename="{name}"'},
    )
