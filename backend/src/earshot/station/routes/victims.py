"""Victims and the operator's decisions about them."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from earshot.export.victims import Victim
from earshot.station.errors import InvalidError
from earshot.station.routes.common import OperatorDep, SessionDep
from earshot.station.wire import VictimList, VictimPatch

router = APIRouter(prefix="/api/sessions/{sid}/victims", tags=["victims"])


@router.get("")
def list_victims(live: SessionDep) -> VictimList:
    """Every victim and candidate, by id, shaped as in the victim export."""
    return VictimList(victims=live.victims())


@router.post("/{vid}/confirm")
def confirm(vid: int, live: SessionDep, who: OperatorDep) -> Victim:
    """Confirm a victim: it stays confirmed through re-fuses and absorbs near candidates."""
    return live.decide(vid, "confirm", {}, who)


@router.post("/{vid}/reject")
def reject(vid: int, live: SessionDep, who: OperatorDep) -> Victim:
    """Reject a candidate: it stays rejected (and off the exported sheets)."""
    return live.decide(vid, "reject", {}, who)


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
