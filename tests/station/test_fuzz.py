"""Schemathesis against a running station: no route answers a 5xx, whatever it is sent.

The cases come from the station's own OpenAPI document (served at /openapi.json), a bounded
number per operation and derandomised, so the run is the same every time and short. Every
path's `sid` is pointed at a real session, so that the bodies reach the routes' own checks
rather than stopping at 404.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis import Case
from station_harness import Station, create_session, running_station, upload_map

from earshot.station.app import create_app
from earshot.station.settings import StationSettings

EXAMPLES_PER_OPERATION = 50


@pytest.fixture(scope="module")
def station(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Station]:
    with running_station(tmp_path_factory.mktemp("fuzz")) as running:
        yield running


@pytest.fixture(scope="module")
def session_id(station: Station, example_bundle: Path) -> int:
    with station.client() as client:
        sid = create_session(client, "fuzzed")
        assert upload_map(client, sid, example_bundle).status_code == 200
    return sid


@pytest.fixture(scope="module")
def api_schema(station: Station) -> schemathesis.BaseSchema:
    """The schema the running station serves."""
    return schemathesis.openapi.from_dict(httpx.get(f"{station.url}/openapi.json").json())


def operation_labels() -> list[str]:
    """Every operation of the station (its application builds the same document it serves)."""
    document = create_app(StationSettings()).openapi()
    return [
        result.ok().label
        for result in schemathesis.openapi.from_dict(document).get_all_operations()
    ]


@pytest.mark.parametrize("label", operation_labels())
def test_no_route_answers_5xx(
    label: str, api_schema: schemathesis.BaseSchema, station: Station, session_id: int
) -> None:
    operation = api_schema.find_operation_by_label(label)
    assert operation is not None, f"the station does not serve {label}"

    @given(operation.as_strategy())
    @settings(
        max_examples=EXAMPLES_PER_OPERATION,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    def answered(case: Case) -> None:
        if case.path_parameters and "sid" in case.path_parameters:
            case.path_parameters["sid"] = session_id
        response = case.call(base_url=station.url, timeout=60)
        assert response.status_code < 500, (
            f"{case.method} {case.formatted_path} → {response.status_code}: {response.text[:500]}"
        )

    answered()
