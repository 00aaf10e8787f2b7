import csv
import datetime
import io
from collections.abc import Callable

import pytest

from earshot.export.pois_csv import POIS_HEADER, clock_hms, pois_csv, safe_cell
from earshot.export.victims import Victim, VictimExport

GENERATED = datetime.datetime(2026, 12, 14, 10, 21, 7, tzinfo=datetime.UTC)

MakeVictim = Callable[..., Victim]
MakeExport = Callable[[list[Victim]], VictimExport]


def read_back(text: str) -> list[list[str]]:
    return list(csv.reader(io.StringIO(text, newline="")))


def sheet(export: VictimExport, team: str = "Earshot", mission: str = "Prelim 1") -> str:
    return pois_csv(export, team, "Germany", mission, GENERATED)


def test_header_block_is_exact(make_export: MakeExport) -> None:
    text = sheet(make_export([]))
    assert text == (
        '"pois"\r\n"1.2"\r\n"Earshot"\r\n"Germany"\r\n"2026-12-14"\r\n"10:21:07"\r\n'
        '"Prelim 1"\r\n\r\nid,time,text,x,y,z,robot,mode,type\r\n'
    )
    rows = read_back(text)
    assert rows == [
        ["pois"],
        ["1.2"],
        ["Earshot"],
        ["Germany"],
        ["2026-12-14"],
        ["10:21:07"],
        ["Prelim 1"],
        [],
        list(POIS_HEADER),
    ]


def test_one_row_per_victim_by_id_without_rejected(
    make_victim: MakeVictim, make_export: MakeExport
) -> None:
    victims = [
        make_victim(3, "candidate", 1.5, -2.25, first_heard_s=3725.9),
        make_victim(1, "confirmed", 5.2, 3.9, notes="behind the door"),
        make_victim(2, "rejected"),
        make_victim(4, "confirmed", 0.0, 1.0, robots=[], first_heard_s=None, last_heard_s=None),
    ]
    rows = read_back(sheet(make_export(victims)))[9:]
    assert rows == [
        [
            "1",
            "00:00:12",
            "behind the door",
            "5.200",
            "3.900",
            "0.000",
            "r1",
            "autonomous",
            "victim",
        ],
        ["3", "01:02:05", "", "1.500", "-2.250", "0.000", "r1", "autonomous", "candidate"],
        ["4", "", "", "0.000", "1.000", "0.000", "", "teleop", "victim"],
    ]


def test_a_formula_note_comes_back_with_a_leading_quote(
    make_victim: MakeVictim, make_export: MakeExport
) -> None:
    export = make_export([make_victim(1, notes="=SUM(A1)")])
    (row,) = read_back(sheet(export))[9:]
    assert row[2] == "'=SUM(A1)"


@pytest.mark.parametrize("start", ["=", "+", "-", "@", "\t", "\r"])
def test_every_formula_start_is_guarded_in_every_text_field(
    start: str, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    export = make_export([make_victim(1, notes=f"{start}1+1", robots=[f"{start}r1"])])
    rows = read_back(sheet(export, team=f"{start}team", mission=f"{start}run"))
    assert rows[2] == [f"'{start}team"]
    assert rows[6] == [f"'{start}run"]
    assert rows[9][2] == f"'{start}1+1"
    assert rows[9][6] == f"'{start}r1"


def test_commas_quotes_and_newlines_in_notes_survive(
    make_victim: MakeVictim, make_export: MakeExport
) -> None:
    note = 'under "the" table, left\nsecond line, with 2 commas\r\nand a bare\rCR'
    export = make_export([make_victim(1, notes=note), make_victim(2, notes="plain")])
    rows = read_back(sheet(export))[9:]
    assert [row[2] for row in rows] == [note, "plain"]
    assert all(len(row) == len(POIS_HEADER) for row in rows)


def test_negative_coordinates_are_numbers_not_guarded_text(
    make_victim: MakeVictim, make_export: MakeExport
) -> None:
    (row,) = read_back(sheet(make_export([make_victim(1, x_m=-3.5, y_m=-0.25)])))[9:]
    assert (float(row[3]), float(row[4]), float(row[5])) == (-3.5, -0.25, 0.0)


def test_safe_cell_leaves_ordinary_text_alone() -> None:
    assert safe_cell("victim 1 = conscious") == "victim 1 = conscious"
    assert safe_cell("") == ""
    assert safe_cell("'=already") == "'=already"


@pytest.mark.parametrize(
    ("time_s", "expected"),
    [
        (None, ""),
        (0.0, "00:00:00"),
        (59.99, "00:00:59"),
        (3725.9, "01:02:05"),
        (1_781_432_467.0, "10:21:07"),
    ],
)
def test_clock_hms(time_s: float | None, expected: str) -> None:
    assert clock_hms(time_s) == expected
