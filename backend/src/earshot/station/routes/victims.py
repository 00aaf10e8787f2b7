"""Victims and the operator's decisions about them."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from earshot.export.victims import Victim
from earshot.station.errors import InvalidError
from earshot.station.routes.common import OperatorDep, SessionDep
from earshot.station.wire import VictimCreate, VictimList, VictimPatch

router = APIRouter(prefix="/api/sessions/{sid}/victims", tags=["victims"])


@router.get("")
def list_victims(live: SessionDep) -> VictimList:
    """Every victim and candidate, by id, shaped as in the victim export."""
    return VictimList(victims=live.victims())


@router.post("", status_code=201)
def add_victim(body: VictimCreate, live: SessionDep, who: OperatorDep) -> Victim:
    """Add a victim the operator saw at a place on the map: confirmed, with a new id.

    A candidate region within the merge radius is matched to it, as to any judged victim;
    a place off the session's grid is refused (422, saying where the grid is).
    """
    return live.add_victim(body.x_m, body.y_m, body.notes, who)


@router.post("/{vid}/confirm")
def confirm(vid: int, live: SessionDep, who: OperatorDep) -> Victim:
    """Confirm a victim: it stays confirmed through re-fuses and absorbs near candidates."""
    return live.decide(vid, "confirm", {}, who)


@router.post("/{vid}/reject")
def reject(vid: int, live: SessionDep, who: OperatorDep) -> Victim:
    """Reject a candidate: it stays rejected (and off the exported sheets)."""
    return live.decide(vid, "reject", {}, who)


@router.post("/{vid}/undo")
def undo(vid: int, live: SessionDep, who: OperatorDep) -> Victim:
    """Undo the victim's latest confirm or reject: it gets back the status it had before.

    Each undo goes one decision further back; with none left to undo: 409.
    """
    return live.decide(vid, "undo", {}, who)


@router.patch("/{vid}")
def patch_victim(vid: int, body: VictimPatch, live: SessionDep, who: OperatorDep) -> Victim:
    """Set a victim's notes and signs of life (absent fields stay as they are)."""
    if body.notes is None and body.signs_of_life is None:
        raise InvalidError("give notes, signs_of_life or both")
    victim = None
    if body.notes is not None:
        victim = live.decide(vid, "note", {"notes": body.notes}, who)
    if body.signs_of_life is not None:
        signs: dict[str, Any] = body.signs_of_life.model_dump(exclude_unset=True)
        victim = live.decide(vid, "signs_of_life", {"signs_of_life": signs}, who)
    assert victim is not None
    return victim
