"""Victim ids and decisions over changing regions, without a server."""

import datetime
from typing import Any

from earshot.fusion.candidates import Region
from earshot.station.victim_book import VictimBook, fold
from earshot.store import Decision, DecisionKind, PublishedCandidate

RADIUS_M = 0.5


def region(x_m: float, y_m: float, confidence: float = 0.9) -> Region:
    return Region(x_m, y_m, ((0.01, 0.0), (0.0, 0.01)), 0.1, confidence, 40)


def decision(victim_id: int, kind: DecisionKind, x_m: float, y_m: float, **extra: Any) -> Decision:
    return Decision(
        1,
        victim_id,
        datetime.datetime(2026, 12, 14, tzinfo=datetime.UTC),
        "op",
        kind,
        {"x_m": x_m, "y_m": y_m, **extra},
    )


def ids(book: VictimBook, regions: list[Region]) -> dict[int, tuple[float, float] | None]:
    return {
        p.id: None if p.region is None else (p.region.x_m, p.region.y_m)
        for p in book.place(regions, RADIUS_M)
    }


def test_candidates_keep_their_ids_as_they_move() -> None:
    book = VictimBook({}, RADIUS_M)
    assert ids(book, [region(1, 1), region(5, 5)]) == {1: (1, 1), 2: (5, 5)}
    assert ids(book, [region(5.1, 5), region(1.1, 1)]) == {1: (1.1, 1), 2: (5.1, 5)}
    assert ids(book, [region(9, 9)]) == {3: (9, 9)}


def test_a_confirmed_victim_absorbs_its_neighbours_and_outlives_its_region() -> None:
    book = VictimBook({}, RADIUS_M)
    ids(book, [region(1, 1)])
    book.record(decision(1, "confirm", 1, 1))
    placed = book.place([region(1.05, 1), region(1.4, 1.1, 0.6), region(4, 4)], RADIUS_M)
    assert [(p.id, p.judgement is not None) for p in placed] == [(1, True), (2, False)]
    assert placed[0].region is not None
    assert placed[0].region.x_m == 1.05
    lost = book.place([], RADIUS_M)
    assert [(p.id, p.region) for p in lost] == [(1, None)]
    assert lost[0].judgement is not None
    assert lost[0].judgement.status == "confirmed"


def test_a_rejected_victim_keeps_its_region_but_absorbs_nothing() -> None:
    book = VictimBook({}, RADIUS_M)
    ids(book, [region(1, 1)])
    book.record(decision(1, "reject", 1, 1))
    placed = book.place([region(1, 1), region(1.4, 1)], RADIUS_M)
    assert [(p.id, None if p.judgement is None else p.judgement.status) for p in placed] == [
        (1, "rejected"),
        (2, None),
    ]


def test_ids_after_a_restart_never_clash_with_judged_ones() -> None:
    judged = fold(
        [
            decision(4, "confirm", 1, 1),
            decision(4, "note", 1.1, 1, notes="under the stairs"),
            decision(7, "signs_of_life", 3, 3, signs_of_life={"heat": True, "bogus": 1}),
        ]
    )
    assert judged[4].status == "confirmed"
    assert judged[4].notes == "under the stairs"
    assert (judged[4].x_m, judged[4].y_m) == (1.1, 1)
    assert judged[7].signs_of_life == {"heat": True}
    book = VictimBook(judged, RADIUS_M)
    placed = ids(book, [region(1.2, 1), region(6, 6)])
    assert placed == {4: (1.2, 1), 7: None, 8: (6, 6)}


def test_undo_goes_back_one_status_decision_at_a_time() -> None:
    book = VictimBook({}, RADIUS_M)
    ids(book, [region(1, 1)])
    assert not book.undoable(1)
    for kind in ("confirm", "reject", "note"):
        book.record(decision(1, kind, 1, 1, notes="by the door"))
    judgement = book.judged[1]
    assert judgement.status == "rejected"
    book.record(decision(1, "undo", 1, 1))
    assert judgement.status == "confirmed"
    assert book.undoable(1)
    book.record(decision(1, "undo", 1, 1))
    assert judgement.status == "candidate"
    assert not book.undoable(1)
    book.record(decision(1, "undo", 1, 1))  # nothing to undo (the station refuses it): no change
    assert (judgement.status, judgement.notes) == ("candidate", "by the door")


def test_a_victim_added_by_hand_is_confirmed_where_it_was_placed() -> None:
    book = VictimBook({}, RADIUS_M)
    ids(book, [region(1, 1)])
    added = book.new_id()
    assert added == 2
    book.record(decision(added, "manual_add", 4, 4, notes="seen on camera"))
    assert not book.undoable(added)
    placed = book.place([region(1, 1)], RADIUS_M)
    assert [(p.id, p.region is None) for p in placed] == [(1, False), (2, True)]
    judgement = placed[1].judgement
    assert judgement is not None
    assert (judgement.status, judgement.notes, judgement.x_m) == ("confirmed", "seen on camera", 4)
    # A region near it is its own, and being confirmed it absorbs the candidate beside it.
    placed = book.place([region(1, 1), region(4.2, 4), region(4.5, 4.3, 0.6)], RADIUS_M)
    assert [(p.id, p.region is None) for p in placed] == [(1, False), (2, False)]
    book.record(decision(added, "reject", 4.2, 4))
    book.record(decision(added, "undo", 4.2, 4))
    assert book.judged[added].status == "confirmed"


def test_published_candidates_get_their_ids_back() -> None:
    published = [
        PublishedCandidate(3, 1.0, 1.0, listed=True),
        PublishedCandidate(5, 5.0, 5.0, listed=True),
        PublishedCandidate(6, 9.0, 9.0, listed=False),
    ]
    book = VictimBook({}, RADIUS_M, published)
    assert book.unpublished() is None
    # Most confident first, as find_regions gives them: still the ids they were published with.
    regions = [region(5.02, 5.0, 0.95), region(1.0, 1.02, 0.7), region(9.0, 9.0)]
    assert ids(book, regions) == {3: (1.0, 1.02), 5: (5.02, 5.0), 7: (9.0, 9.0)}
    listed = book.unpublished()
    assert listed == {3: (1.0, 1.02), 5: (5.02, 5.0), 7: (9.0, 9.0)}
    book.published(listed)
    ids(book, [region(5.1, 5.0), region(1.0, 1.02), region(9.0, 9.0)])
    assert book.unpublished() is None  # moved less than a quarter of the radius
    ids(book, [region(5.2, 5.0), region(1.0, 1.02), region(9.0, 9.0)])
    assert book.unpublished() == {3: (1.0, 1.02), 5: (5.2, 5.0), 7: (9.0, 9.0)}


def test_published_ids_of_judged_victims_stay_theirs() -> None:
    judged = fold([decision(3, "confirm", 1, 1)])
    book = VictimBook(judged, RADIUS_M, [PublishedCandidate(3, 1.0, 1.0, listed=True)])
    placed = book.place([region(1.0, 1.0), region(5, 5)], RADIUS_M)
    assert [(p.id, p.judgement is not None) for p in placed] == [(3, True), (4, False)]
    assert book.unpublished() == {4: (5, 5)}
