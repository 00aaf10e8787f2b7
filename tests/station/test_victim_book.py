"""Victim ids and decisions over changing regions, without a server."""

import datetime
from typing import Any

from earshot.fusion.candidates import Region
from earshot.station.victim_book import VictimBook, fold
from earshot.store import Decision, DecisionKind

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
