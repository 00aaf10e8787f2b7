"""Victims: the map's candidate regions joined with the operator's stored decisions.

A decision (confirm, reject, undo, note, signs of life, a victim added by hand) is a fact
about one victim id and carries the victim's position when it was made (`x_m`, `y_m` in
its payload). Folding a session's decisions in order gives each judged victim its status,
notes, signs of life and its anchor: the position of its latest decision. An undo restores
the status from before the latest confirm or reject still standing; a victim added by hand
(the operator saw someone) is confirmed where it was placed. Every time the candidates
change (new measurements, a re-fuse with other parameters, a restart), each judged victim
is matched to the nearest candidate region within `merge_radius_m` of its anchor, one
region a victim; a confirmed victim also absorbs every other region within that radius
(confirming merges its near duplicates). The regions left over are candidates, tracked by
a `CandidateTracker` and given ids past every id a decision names or a candidate had, so
ids never clash. A judged victim whose region is gone stays listed at its anchor with
confidence 0: an operator's decision is never lost to a re-fuse.

The candidates' ids are published (stored with their positions) so that a restart, which
sees the whole log's map at once rather than the maps that led to it, gives each region
its id back: the tracker starts from the published candidates.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from earshot.export.victims import SignsOfLife, Victim, VictimStatus
from earshot.fusion.candidates import CandidateTracker, Hearing, Region
from earshot.store import Decision, PublishedCandidate

SIGNS = ("sound", "visual", "heat", "co2", "motion")
STATUS_OF_KIND: dict[str, VictimStatus] = {"confirm": "confirmed", "reject": "rejected"}
"""The decisions that set a victim's status, and so can be undone."""
PUBLISHED_DRIFT_FRACTION = 0.25
"""The published candidates are stored again when their ids change or one of them moved by
more than this fraction of the match radius: a restart then finds each region well within
the radius of where it was stored, and the store is not written at every refresh."""


@dataclass
class Judgement:
    """What the operator said about one victim, folded from its decisions.

    `earlier` holds, for each confirm or reject still standing, the status before it: what
    an undo restores.
    """

    id: int
    x_m: float
    y_m: float
    status: VictimStatus = "candidate"
    notes: str = ""
    signs_of_life: dict[str, bool | None] = field(default_factory=dict)
    earlier: list[VictimStatus] = field(default_factory=list)

    def apply(self, decision: Decision) -> None:
        """Fold one more decision about this victim in (an undo with nothing to undo: none)."""
        payload = decision.payload
        kind = decision.kind
        if isinstance(payload.get("x_m"), int | float) and isinstance(
            payload.get("y_m"), int | float
        ):
            self.x_m, self.y_m = float(payload["x_m"]), float(payload["y_m"])
        if kind in STATUS_OF_KIND:
            self.earlier.append(self.status)
            self.status = STATUS_OF_KIND[kind]
        elif kind == "undo" and self.earlier:
            self.status = self.earlier.pop()
        elif kind == "manual_add":
            self.status = "confirmed"
        if kind in ("note", "manual_add") and isinstance(payload.get("notes"), str):
            self.notes = payload["notes"]
        elif kind == "signs_of_life" and isinstance(payload.get("signs_of_life"), dict):
            for name, value in payload["signs_of_life"].items():
                if name in SIGNS and (value is None or isinstance(value, bool)):
                    self.signs_of_life[name] = value


def fold(decisions: Iterable[Decision]) -> dict[int, Judgement]:
    """Every judged victim of a session, from its decisions in the order they were made."""
    judged: dict[int, Judgement] = {}
    for decision in decisions:
        fold_one(judged, decision)
    return judged


def fold_one(judged: dict[int, Judgement], decision: Decision) -> None:
    """Fold one decision into the judged victims (a first decision judges a new one)."""
    judgement = judged.get(decision.victim_id)
    if judgement is None:
        judgement = Judgement(decision.victim_id, 0.0, 0.0)
        judged[decision.victim_id] = judgement
    judgement.apply(decision)


@dataclass(frozen=True)
class Placed:
    """A victim id and where it stands: its region (None: lost) and its judgement (None: new)."""

    id: int
    region: Region | None
    judgement: Judgement | None


class VictimBook:
    """Gives the map's regions victim ids, honouring the operator's decisions."""

    def __init__(
        self,
        judged: dict[int, Judgement],
        match_radius_m: float,
        published: Sequence[PublishedCandidate] = (),
    ) -> None:
        """Start from the folded decisions and the candidates published before (a restart).

        The tracker knows the published candidates still listed, so that their regions get
        their ids back; new ids start past every judged and every published one.
        """
        self.judged = judged
        self._tracker = CandidateTracker(match_radius_m)
        self._ids: dict[int, int] = {}
        """Victim id of each tracker id."""
        self._last_id = max([*judged, *(p.victim_id for p in published)], default=0)
        self._stored = {p.victim_id: (p.x_m, p.y_m) for p in published if p.listed}
        """The unjudged candidates the store lists: victim id → (x_m, y_m)."""
        self._listed = dict(self._stored)
        """The unjudged candidates of the latest `place`."""
        seeds = [p for p in published if p.listed and p.victim_id not in judged]
        known = [Region(p.x_m, p.y_m, ((0.0, 0.0), (0.0, 0.0)), 0.0, 0.0, 0) for p in seeds]
        for seed, tracked in zip(seeds, self._tracker.update(known), strict=True):
            self._ids[tracked.id] = seed.victim_id

    def record(self, decision: Decision) -> None:
        """Fold a new decision in."""
        fold_one(self.judged, decision)

    def undoable(self, victim_id: int) -> bool:
        """Whether the victim has a confirm or reject still standing, which an undo reverts."""
        judgement = self.judged.get(victim_id)
        return judgement is not None and bool(judgement.earlier)

    def place(self, regions: Sequence[Region], radius_m: float) -> list[Placed]:
        """Every victim, by id: judged ones matched to regions, the other regions tracked."""
        pairs = sorted(
            (math.hypot(r.x_m - j.x_m, r.y_m - j.y_m), j.id, i)
            for j in self.judged.values()
            for i, r in enumerate(regions)
            if math.hypot(r.x_m - j.x_m, r.y_m - j.y_m) <= radius_m
        )
        matched: dict[int, int] = {}
        for _distance, victim_id, i in pairs:
            if victim_id not in matched and i not in matched.values():
                matched[victim_id] = i
        taken = set(matched.values())
        for victim_id, judgement in self.judged.items():
            if judgement.status != "confirmed":
                continue
            centre = regions[matched[victim_id]] if victim_id in matched else judgement
            taken |= {
                i
                for i, r in enumerate(regions)
                if math.hypot(r.x_m - centre.x_m, r.y_m - centre.y_m) <= radius_m
            }
        placed = [
            Placed(victim_id, regions[matched[victim_id]] if victim_id in matched else None, j)
            for victim_id, j in self.judged.items()
        ]
        free = [r for i, r in enumerate(regions) if i not in taken]
        self._listed = {}
        for tracked in self._tracker.update(free):
            given = self._ids.get(tracked.id)
            if given is None or given in self.judged:
                given = self.new_id()
                self._ids[tracked.id] = given
            placed.append(Placed(given, tracked.region, None))
            self._listed[given] = (tracked.region.x_m, tracked.region.y_m)
        return sorted(placed, key=lambda p: p.id)

    def new_id(self) -> int:
        """An id no victim had: past every judged one and every one given before."""
        self._last_id = max(self._last_id, *self.judged, 0) + 1
        return self._last_id

    def unpublished(self) -> dict[int, tuple[float, float]] | None:
        """The unjudged candidates to publish (id → x_m, y_m); None while the stored ones hold.

        They hold while the ids are the same and none moved by more than
        PUBLISHED_DRIFT_FRACTION of the match radius.
        """
        drift_m = PUBLISHED_DRIFT_FRACTION * self._tracker.match_radius_m
        stored = self._stored
        if stored.keys() == self._listed.keys() and all(
            math.hypot(x_m - stored[i][0], y_m - stored[i][1]) <= drift_m
            for i, (x_m, y_m) in self._listed.items()
        ):
            return None
        return dict(self._listed)

    def published(self, listed: dict[int, tuple[float, float]]) -> None:
        """The store now lists these candidates (what `unpublished` gave)."""
        self._stored = dict(listed)


def victim_of(placed: Placed, heard: Hearing) -> Victim:
    """The export item of one placed victim."""
    judgement = placed.judgement
    status: VictimStatus = "candidate" if judgement is None else judgement.status
    signs: Mapping[str, Any] = {} if judgement is None else judgement.signs_of_life
    notes = "" if judgement is None else judgement.notes
    region = placed.region
    if region is None:
        assert judgement is not None
        x_m, y_m, confidence, area_m2 = judgement.x_m, judgement.y_m, 0.0, 0.0
        covariance = ((0.0, 0.0), (0.0, 0.0))
    else:
        x_m, y_m = region.x_m, region.y_m
        confidence, area_m2, covariance = region.confidence, region.area_m2, region.covariance_m2
    return Victim(
        id=placed.id,
        status=status,
        x_m=round(x_m, 4),
        y_m=round(y_m, 4),
        confidence=round(min(1.0, max(0.0, confidence)), 4),
        covariance_m2=covariance,
        area_m2=round(area_m2, 4),
        observations=heard.observations,
        robots=list(heard.robots),
        first_heard_s=heard.first_heard_s,
        last_heard_s=heard.last_heard_s,
        signs_of_life=SignsOfLife.model_validate({"sound": True} | dict(signs)),
        notes=notes,
        located=region is not None,
    )
