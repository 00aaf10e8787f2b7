"""What every route needs: the station, the session a path names, who the operator is."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Header, Request

from earshot.station.errors import InvalidError
from earshot.station.live import LiveSession
from earshot.station.station import Station


def station(request: Request) -> Station:
    """The station the application serves."""
    opened: Station = request.app.state.station
    return opened


def live_session(sid: int, request: Request) -> LiveSession:
    """The live session of the path's `sid` (404 if there is none)."""
    return station(request).session(sid)


def operator(
    x_operator: Annotated[
        str | None, Header(description="Who makes the change (stored with it).")
    ] = None,
) -> str:
    """The operator named by the X-Operator header, "operator" when there is none."""
    who = "operator" if x_operator is None else x_operator.strip()
    if not who or len(who) > 100:
        raise InvalidError("X-Operator must name the operator in 1 to 100 characters")
    return who


StationDep = Annotated[Station, Depends(station)]
SessionDep = Annotated[LiveSession, Depends(live_session)]
OperatorDep = Annotated[str, Depends(operator)]
