"""Scoring victims against the truth: greedy one-to-one matching within the radius."""

import math

import pytest

from earshot.export.victims import Victim, VictimExport
from earshot.scoring import MATCH_RADIUS_M, match, score_export
from earshot.sim.truth import Truth, TruthSource


def _victim(victim_id: int, x_m: float, y_m: float, status: str = "candidate") -> Victim:
    return Victim.model_validate(
        {
            "id": victim_id,
            "status": status,
            "x_m": x_m,
            "y_m": y_m,
            "confidence": 0.9,
            "covariance_m2": [[0.01, 0.0], [0.0, 0.01]],
            "area_m2": 0.1,
            "observations": 4,
            "robots": ["r1"],
            "first_heard_s": 1.0,
            "last_heard_s": 9.0,
        }
    )


def _export(*victims: Victim) -> VictimExport:
    return VictimExport(
        session="s", generated_at="2026-12-17T00:00:00Z", parameters={}, victims=list(victims)
    )


def _truth(*places: tuple[float, float]) -> Truth:
    sources = [
        TruthSource(id=f"s{i}", kind="voice", x_m=x, y_m=y, level_dbfs=-30.0)
        for i, (x, y) in enumerate(places, start=1)
    ]
    return Truth(format="earshot-truth/1", scenario="m", tier="t", sources=sources, robots=[])


def test_matching_is_one_to_one_nearest_pair_first() -> None:
    sources = [(0.0, 0.0), (1.0, 0.0)]
    # Candidate 0 lies between the sources, nearer the second; candidate 1 is on the first.
    candidates = [(0.6, 0.0), (0.1, 0.0), (0.05, 0.0)]
    found = match(sources, candidates)
    assert [(m.source, m.candidate) for m in found] == [(0, 2), (1, 0)]
    assert found[0].error_m == pytest.approx(0.05)
    assert found[1].error_m == pytest.approx(0.4)


def test_the_radius_is_inclusive_and_nothing_beyond_it_matches() -> None:
    assert [m.candidate for m in match([(0.0, 0.0)], [(MATCH_RADIUS_M, 0.0)])] == [0]
    assert match([(0.0, 0.0)], [(MATCH_RADIUS_M + 1e-9, 0.0)]) == []
    assert [m.candidate for m in match([(0.0, 0.0)], [(2.0, 0.0)], radius_m=2.0)] == [0]


def test_a_score_counts_found_missed_and_false_and_leaves_rejected_victims_out() -> None:
    export = _export(
        _victim(7, 5.25, 3.9),  # 0.05 m from s1
        _victim(8, 5.3, 3.9),  # a second candidate on s1: false
        _victim(9, 0.0, 0.0, status="rejected"),  # on s2, but the operator rejected it
        _victim(10, 20.0, 20.0, status="confirmed"),  # far from both: false
    )
    score = score_export(export, _truth((5.2, 3.9), (0.0, 0.3)))
    assert score.candidates == 3
    assert [(o.id, o.victim_id) for o in score.sources] == [("s1", 7), ("s2", None)]
    assert score.sources[0].error_m == pytest.approx(0.05)
    assert [f.victim_id for f in score.false_candidates] == [8, 10]
    assert score.false_candidates[0].nearest_source_m == pytest.approx(0.1)
    assert score.false_candidates[1].nearest_source_m == pytest.approx(
        math.dist((20, 20), (5.2, 3.9))
    )
    assert score.found == 1
    assert score.recall == pytest.approx(0.5)
    assert score.precision == pytest.approx(1 / 3)
    assert score.error_percentile_m(50) == pytest.approx(0.05)


def test_an_empty_mission_has_no_shares() -> None:
    score = score_export(_export(), _truth())
    assert (score.recall, score.precision, score.error_percentile_m(90)) == (None, None, None)
    lonely = score_export(_export(_victim(1, 1.0, 1.0)), _truth())
    assert lonely.precision == 0.0
    assert lonely.false_candidates[0].nearest_source_m is None
