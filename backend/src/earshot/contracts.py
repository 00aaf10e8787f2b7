"""The contracts in shared-schema/, all generated: JSON Schemas and the OpenAPI document.

The JSON Schemas come from the backend's pydantic models, openapi.json from the station's
FastAPI application; none is edited by hand.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel

from earshot.audio.session_model import SessionIndex
from earshot.export.victims import VictimExport
from earshot.params import Parameters
from earshot.sim.scenario import Scenario
from earshot.sim.truth import Truth
from earshot.station.wire import StationMessage

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

_SCHEMA_MODELS: dict[str, tuple[type[BaseModel], str]] = {
    "session.schema.json": (SessionIndex, "Earshot session bundle index (session.json)"),
    "victims.schema.json": (VictimExport, "Earshot victim export (earshot-victims/1)"),
    "parameters.schema.json": (Parameters, "Earshot parameters, with units and ranges"),
    "scenario.schema.json": (Scenario, "Earshot simulation scenario (earshot simulate)"),
    "truth.schema.json": (Truth, "Earshot simulated mission truth (earshot-truth/1)"),
    "station-messages.schema.json": (
        StationMessage,
        "Earshot station: the JSON messages of WS /ws/sessions/{sid} (frames.md)",
    ),
}


def schema_documents() -> dict[str, dict[str, Any]]:
    """Return each shared-schema file name mapped to its JSON Schema document."""
    documents = {}
    for file_name, (model, title) in _SCHEMA_MODELS.items():
        # The station's messages are what it sends: their schema is of the serialised form.
        mode: Literal["validation", "serialization"] = (
            "serialization" if model is StationMessage else "validation"
        )
        schema = model.model_json_schema(mode=mode)
        schema.pop("title", None)
        documents[file_name] = {
            "$schema": JSON_SCHEMA_DIALECT,
            "$id": f"urn:earshot:shared-schema:{file_name}",
            "title": title,
            **schema,
        }
    return documents


OPENAPI_FILE = "openapi.json"


def openapi_document() -> dict[str, Any]:
    """The station's OpenAPI document, as its application (default settings) serves it."""
    from earshot.station.app import create_app
    from earshot.station.settings import StationSettings

    return create_app(StationSettings()).openapi()


def write_schemas(directory: Path) -> list[Path]:
    """Write every schema document into `directory` (created if missing); return the paths."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for file_name, text in _schema_texts().items():
        path = directory / file_name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


def stale_schemas(directory: Path) -> list[str]:
    """Return the names of the schema files in `directory` that are missing or out of date."""
    stale = []
    for file_name, text in _schema_texts().items():
        path = directory / file_name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            stale.append(file_name)
    return stale


def _schema_texts() -> dict[str, str]:
    """Each document as the exact text of its file: 2-space indent, final newline.

    The JSON Schemas keep their keys' order ($schema first); the OpenAPI document, whose
    order follows route registration, is written with sorted keys.
    """
    texts = {
        file_name: json.dumps(document, indent=2, ensure_ascii=False) + "\n"
        for file_name, document in schema_documents().items()
    }
    texts[OPENAPI_FILE] = (
        json.dumps(openapi_document(), indent=2, ensure_ascii=False, sort_keys=True) + "\n"
    )
    return texts
