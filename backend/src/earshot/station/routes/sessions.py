"""Sessions and their parameters."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body
from pydantic import ValidationError

from earshot.params import Parameters, describe_parameter, parameter_names
from earshot.station.errors import InvalidError
from earshot.station.live import LiveSession
from earshot.station.routes.common import OperatorDep, SessionDep, StationDep
from earshot.station.wire import Health, ParametersOut, SessionCreate, SessionList, SessionOut
from earshot.store import SCHEMA_VERSION

router = APIRouter(prefix="/api")


@router.get("/health", tags=["station"])
def health(station: StationDep) -> Health:
    """The station answers; how many sessions it holds."""
    return Health(sessions=len(station.sessions()), store_schema_version=SCHEMA_VERSION)


@router.get("/sessions", tags=["sessions"])
def list_sessions(station: StationDep) -> SessionList:
    """Every session, oldest first."""
    return SessionList(sessions=[live.info() for live in station.sessions()])


@router.post("/sessions", status_code=201, tags=["sessions"])
def create_session(body: SessionCreate, station: StationDep) -> SessionOut:
    """A new session; its `id` is what every other route takes."""
    return station.create_session(body.name, body.settings).info()


@router.get("/sessions/{sid}", tags=["sessions"])
def get_session(live: SessionDep) -> SessionOut:
    """One session, its grid and how far its map is fused."""
    return live.info()


@router.get("/sessions/{sid}/params", tags=["parameters"])
def get_parameters(live: SessionDep) -> ParametersOut:
    """The session's parameters (every one), and who set them when."""
    return _parameters_out(live)


@router.patch("/sessions/{sid}/params", tags=["parameters"])
def patch_parameters(
    live: SessionDep,
    who: OperatorDep,
    changes: Annotated[
        dict[str, Any], Body(description="Parameters to change, by name; the rest stay.")
    ],
) -> ParametersOut:
    """Change some parameters; the map is re-fused with them and a snapshot pushed."""
    live.change_parameters(changed_parameters(live.parameters, changes), who)
    return _parameters_out(live)


def changed_parameters(params: Parameters, changes: dict[str, Any]) -> Parameters:
    """`params` with `changes` applied; InvalidError naming each unknown name or bad value."""
    unknown = sorted(set(changes) - set(Parameters.model_fields))
    if unknown:
        raise InvalidError(
            f"unknown parameter(s) {', '.join(map(repr, unknown))}; "
            f"valid names: {', '.join(parameter_names())}"
        )
    try:
        return Parameters.model_validate(params.model_dump() | changes)
    except ValidationError as error:
        problems = []
        for detail in error.errors(include_url=False):
            name = str(detail["loc"][0]) if detail["loc"] else ""
            valid = f" (valid: {describe_parameter(name)})" if name in changes else ""
            problems.append(f"{name or 'parameters'}: {detail['msg']}{valid}")
        raise InvalidError("; ".join(problems)) from None


def _parameters_out(live: LiveSession) -> ParametersOut:
    change = live.change
    return ParametersOut(
        parameters=live.parameters.model_dump(mode="json"),
        changed_at=None if change is None else change.changed_at,
        who=None if change is None else change.who,
        generation=live.generation,
    )
