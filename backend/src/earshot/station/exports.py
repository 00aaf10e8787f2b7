"""What the team hands in, made from a live session with the export modules."""

from __future__ import annotations

import datetime

from earshot.export.map_image import map_tiff, world_file
from earshot.export.picture import MapPicture, SoundHeat
from earshot.export.pois_csv import pois_csv
from earshot.export.sheet_pdf import sheet_pdf
from earshot.export.victims import VictimExport, utc_now_iso
from earshot.station.live import LiveSession


def victim_export(live: LiveSession) -> tuple[VictimExport, MapPicture]:
    """The session's earshot-victims/1 document and the map picture of its victims."""
    victims, params, layers, ladar = live.export_state()
    document = VictimExport(
        session=live.record.name,
        generated_at=utc_now_iso(),
        parameters=params.model_dump(mode="json"),
        victims=victims,
    )
    return document, MapPicture(ladar, SoundHeat.from_layers(layers, params))


def pois(live: LiveSession) -> str:
    """The RoboCup pois 1.2 sheet, with the session's team, country and mission."""
    document, _picture = victim_export(live)
    settings = live.record.settings
    return pois_csv(document, settings.team, settings.country, settings.mission, _now())


def sheet(live: LiveSession) -> bytes:
    """The printable victim sheet (PDF)."""
    document, picture = victim_export(live)
    settings = live.record.settings
    return sheet_pdf(document, picture, settings.team, settings.mission, _now())


def tiff(live: LiveSession) -> bytes:
    """The map image with the victims, as hector_geotiff writes it."""
    document, picture = victim_export(live)
    return map_tiff(document, picture)


def tfw(live: LiveSession) -> str:
    """The world file of `tiff`'s image."""
    _document, picture = victim_export(live)
    return world_file(picture)


def _now() -> datetime.datetime:
    return datetime.datetime.now(datetime.UTC).replace(microsecond=0)
