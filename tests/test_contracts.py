import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from pydantic import ValidationError

from earshot.audio.session_model import parse_session_index
from earshot.contracts import (
    JSON_SCHEMA_DIALECT,
    OPENAPI_FILE,
    openapi_document,
    schema_documents,
    stale_schemas,
    write_schemas,
)


@pytest.fixture(scope="module")
def committed_session_schema(repo_root: Path) -> dict[str, Any]:
    schema: dict[str, Any] = json.loads(
        (repo_root / "shared-schema" / "session.schema.json").read_text()
    )
    return schema


@pytest.fixture(scope="module")
def example_session(example_bundle: Path) -> dict[str, Any]:
    session: dict[str, Any] = json.loads((example_bundle / "session.json").read_text())
    return session


def test_committed_schemas_are_up_to_date(repo_root: Path) -> None:
    assert stale_schemas(repo_root / "shared-schema") == [], "run `earshot schema` and commit"


def test_documents_name_their_dialect_and_identity() -> None:
    documents = schema_documents()
    assert "session.schema.json" in documents
    for file_name, document in documents.items():
        assert document["$schema"] == JSON_SCHEMA_DIALECT
        assert document["$id"].endswith(file_name)
        assert document["title"]
        jsonschema.Draft202012Validator.check_schema(document)


def test_written_schemas_are_stable_text(tmp_path: Path) -> None:
    paths = write_schemas(tmp_path / "out")
    assert [path.name for path in paths] == [*schema_documents(), OPENAPI_FILE]
    for path in paths[:-1]:
        text = path.read_text()
        assert text.endswith("}\n")
        assert text.startswith('{\n  "$schema": ')
        assert json.loads(text) == schema_documents()[path.name]
    openapi = paths[-1].read_text()
    assert openapi.endswith("}\n")
    assert json.loads(openapi) == openapi_document()
    resorted = json.dumps(json.loads(openapi), indent=2, sort_keys=True, ensure_ascii=False)
    assert openapi == resorted + "\n"
    assert stale_schemas(tmp_path / "out") == []


def test_stale_names_missing_and_changed_files(tmp_path: Path) -> None:
    assert stale_schemas(tmp_path) == [*schema_documents(), OPENAPI_FILE]
    write_schemas(tmp_path)
    path = tmp_path / "session.schema.json"
    path.write_text(path.read_text().replace('"title"', '"Title"', 1))
    assert stale_schemas(tmp_path) == ["session.schema.json"]


def test_a_stale_openapi_document_is_named(tmp_path: Path) -> None:
    write_schemas(tmp_path)
    path = tmp_path / OPENAPI_FILE
    document = json.loads(path.read_text())
    del document["paths"]["/api/health"]
    path.write_text(json.dumps(document, indent=2, sort_keys=True) + "\n")
    assert stale_schemas(tmp_path) == [OPENAPI_FILE]


def test_the_openapi_document_covers_the_station() -> None:
    document = openapi_document()
    assert document["openapi"].startswith("3.")
    paths = document["paths"]
    assert "/api/health" in paths
    assert "post" in paths["/api/sessions/{sid}/robots/{rid}/observations"]
    assert document["components"]["securitySchemes"]["bearer"]["scheme"] == "bearer"


def mutated(session: dict[str, Any], dotted: str, value: object) -> dict[str, Any]:
    document = copy.deepcopy(session)
    keys: list[Any] = [int(key) if key.isdigit() else key for key in dotted.split(".")]
    target: Any = document
    for key in keys[:-1]:
        target = target[key]
    if value is DELETE:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    return document


DELETE = object()

VALID = [
    ("speed_of_sound_m_s", DELETE),
    ("map", DELETE),
    ("map", None),
    ("speed_of_sound_m_s", 340),
    ("robots.0.mics", [[0, 1], [0, -1]]),
    ("robots.0.recordings", []),
    ("robots.0.recordings.0.start_s", -3),
    ("operator", "extension keys are allowed"),
    ("robots.0.recordings.0.gain_db", 12.0),
]

INVALID = [
    ("format", "earshot-session/2"),
    ("format", DELETE),
    ("name", DELETE),
    ("name", None),
    ("robots", []),
    ("robots", DELETE),
    ("robots.0.id", ""),
    ("robots.0.id", 7),
    ("robots.0.mics", [[0.0, 0.1]]),
    ("robots.0.mics", [[0.0, 0.1], [0.0, -0.1], [0.1, 0.0]]),
    ("robots.0.mics", [[0.0, 0.1], [0.0, -0.1, 0.0]]),
    ("robots.0.mics", [[0.0, 0.1], [0, 0.1]]),
    ("robots.0.mics", [[0.0, "0.1"], [0.0, -0.1]]),
    ("robots.0.poses", DELETE),
    ("robots.0.poses", ""),
    ("robots.0.recordings", DELETE),
    ("robots.0.recordings.0.file", DELETE),
    ("robots.0.recordings.0.start_s", "0.0"),
    ("robots.0.recordings.0.start_s", True),
    ("speed_of_sound_m_s", 0),
    ("speed_of_sound_m_s", "343"),
    ("map", 3),
]


def model_accepts(document: object) -> bool:
    try:
        parse_session_index(json.dumps(document))
    except ValidationError:
        return False
    return True


def schema_accepts(schema: dict[str, Any], document: object) -> bool:
    return bool(jsonschema.Draft202012Validator(schema).is_valid(document))


def test_the_example_session_is_valid(
    committed_session_schema: dict[str, Any], example_session: dict[str, Any]
) -> None:
    assert schema_accepts(committed_session_schema, example_session)
    assert model_accepts(example_session)


@pytest.mark.parametrize(("dotted", "value"), VALID)
def test_schema_and_model_accept_the_same(
    committed_session_schema: dict[str, Any],
    example_session: dict[str, Any],
    dotted: str,
    value: object,
) -> None:
    document = mutated(example_session, dotted, value)
    assert schema_accepts(committed_session_schema, document)
    assert model_accepts(document)


@pytest.mark.parametrize(("dotted", "value"), INVALID)
def test_schema_and_model_refuse_the_same(
    committed_session_schema: dict[str, Any],
    example_session: dict[str, Any],
    dotted: str,
    value: object,
) -> None:
    document = mutated(example_session, dotted, value)
    assert not schema_accepts(committed_session_schema, document)
    assert not model_accepts(document)


def test_not_an_object_is_refused_by_both(committed_session_schema: dict[str, Any]) -> None:
    assert not schema_accepts(committed_session_schema, [])
    assert not model_accepts([])


def test_unique_robot_ids_are_checked_by_the_model_only(
    committed_session_schema: dict[str, Any], example_session: dict[str, Any]
) -> None:
    document = copy.deepcopy(example_session)
    twin = copy.deepcopy(document["robots"][0])
    twin["poses"] = "other.csv"
    document["robots"].append(twin)
    assert schema_accepts(committed_session_schema, document)
    assert not model_accepts(document)
    assert "unique" in committed_session_schema["description"]
