"""Scoring a mission's victims against where the sources really were.

A source is found when a candidate that is not rejected lies within `MATCH_RADIUS_M` of
it, one candidate per source: the pairs are matched greedily, nearest first, so a
candidate between two sources goes to the nearer and a second candidate on one source
is a false one. Recall is the share of sources found, precision the share of
candidates that found one, and the errors are the matched pairs' distances. The
accuracy benchmark (`bench/bench_accuracy.py`) scores its scenarios so, and `earshot
score` a replay's export against a truth file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from earshot.export.victims import VictimExport
from earshot.sim.truth import Truth

MATCH_RADIUS_M = 0.75
"""A candidate this close to a source finds it."""

Point = tuple[float, float]


@dataclass(frozen=True)
class Match:
    """A source and the candidate that found it, by index, and how far apart they are."""

    source: int
    candidate: int
    error_m: float


def match(
    sources: list[Point], candidates: list[Point], radius_m: float = MATCH_RADIUS_M
) -> list[Match]:
    """Greedy one-to-one matching within `radius_m`, nearest pair first (ties: by index).

    Returns the matches, nearest first.
    """
    pairs = sorted(
        (math.dist(source, candidate), s, c)
        for s, source in enumerate(sources)
        for c, candidate in enumerate(candidates)
        if math.dist(source, candidate) <= radius_m
    )
    used_sources: set[int] = set()
    used_candidates: set[int] = set()
    matches = []
    for distance_m, s, c in pairs:
        if s in used_sources or c in used_candidates:
            continue
        used_sources.add(s)
        used_candidates.add(c)
        matches.append(Match(s, c, distance_m))
    return matches


@dataclass(frozen=True)
class SourceOutcome:
    """One true source: found by a candidate (its victim id, and the error) or missed."""

    id: str
    kind: str
    x_m: float
    y_m: float
    victim_id: int | None
    error_m: float | None


@dataclass(frozen=True)
class FalseCandidate:
    """A candidate that found no source, and how far the nearest source is."""

    victim_id: int
    x_m: float
    y_m: float
    nearest_source_m: float | None


@dataclass(frozen=True)
class MissionScore:
    """What an export found of a mission's sources."""

    radius_m: float
    sources: list[SourceOutcome]
    false_candidates: list[FalseCandidate]
    candidates: int
    """Candidates scored: every victim of the export that is not rejected."""

    @property
    def found(self) -> int:
        """How many sources a candidate found."""
        return sum(outcome.victim_id is not None for outcome in self.sources)

    @property
    def recall(self) -> float | None:
        """The share of sources found (None without sources)."""
        return self.found / len(self.sources) if self.sources else None

    @property
    def precision(self) -> float | None:
        """The share of candidates that found a source (None without candidates)."""
        return self.found / self.candidates if self.candidates else None

    def errors_m(self) -> list[float]:
        """The found sources' position errors, in the truth's order."""
        return [o.error_m for o in self.sources if o.error_m is not None]

    def error_percentile_m(self, percent: float) -> float | None:
        """A percentile of the found sources' errors (None when none is found)."""
        errors = self.errors_m()
        return float(np.percentile(errors, percent)) if errors else None


def score_export(
    export: VictimExport, truth: Truth, radius_m: float = MATCH_RADIUS_M
) -> MissionScore:
    """Match an export's candidates that are not rejected to the truth's sources."""
    victims = [victim for victim in export.victims if victim.status != "rejected"]
    sources = [(source.x_m, source.y_m) for source in truth.sources]
    candidates = [(victim.x_m, victim.y_m) for victim in victims]
    matches = match(sources, candidates, radius_m)
    by_source = {m.source: m for m in matches}
    matched = {m.candidate for m in matches}
    outcomes = [
        SourceOutcome(
            source.id,
            source.kind,
            source.x_m,
            source.y_m,
            victims[by_source[s].candidate].id if s in by_source else None,
            by_source[s].error_m if s in by_source else None,
        )
        for s, source in enumerate(truth.sources)
    ]
    false = [
        FalseCandidate(
            victim.id,
            victim.x_m,
            victim.y_m,
            min((math.dist(candidate, source) for source in sources), default=None),
        )
        for c, (victim, candidate) in enumerate(zip(victims, candidates, strict=True))
        if c not in matched
    ]
    return MissionScore(radius_m, outcomes, false, len(victims))
