import datetime
import io
from collections.abc import Callable

import pytest
from pypdf import PdfReader

from earshot.export.picture import MapPicture
from earshot.export.sheet_pdf import scale_bar_length_m, sheet_pdf
from earshot.export.victims import SignsOfLife, Victim, VictimExport

GENERATED = datetime.datetime(2026, 12, 14, 10, 21, 7, tzinfo=datetime.UTC)

MakeVictim = Callable[..., Victim]
MakeExport = Callable[[list[Victim]], VictimExport]


def read_pdf(data: bytes) -> PdfReader:
    assert data.startswith(b"%PDF-")
    return PdfReader(io.BytesIO(data))


def page_texts(reader: PdfReader) -> list[str]:
    return [page.extract_text() for page in reader.pages]


def test_map_page_then_a_table_of_every_victim(
    picture: MapPicture, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    victims = [
        make_victim(1, "confirmed", 5.2, 3.9, notes="under the stairs, <b>breathing</b> & calling"),
        make_victim(2, "candidate", 1.5, 5.0, notes="knocking"),
        make_victim(17, "rejected", 7.0, 1.0, notes="radio left on", robots=["r2"]),
    ]
    data = sheet_pdf(make_export(victims), picture, "Earshot <Rescue>", "Prelim 1", GENERATED)
    reader = read_pdf(data)
    assert len(reader.pages) == 2
    title_page, table_page = page_texts(reader)
    assert "Victim sheet: arena-run-3" in title_page
    assert "Earshot <Rescue>" in title_page
    assert "Prelim 1" in title_page
    assert "2026-12-14" in title_page
    assert "1 m" in title_page, "the scale bar is labelled"
    assert len(reader.pages[0].images) == 1
    for victim in victims:
        assert f"\n{victim.id} {victim.status}" in f"\n{table_page}"
    assert "under the stairs, <b>breathing</b> & calling" in table_page
    assert "knocking" in table_page
    assert "radio left on" in table_page
    assert "5.20 3.90 0.90 yes – no" in table_page


def test_signs_of_life_read_yes_no_and_dash(
    picture: MapPicture, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    signs = SignsOfLife(sound=True, visual=False, heat=None, co2=True, motion=False)
    export = make_export([make_victim(4, signs_of_life=signs)])
    _, table_page = page_texts(read_pdf(sheet_pdf(export, picture, "t", "m", GENERATED)))
    assert "yes no – yes no" in table_page
    assert "CO" in table_page


def test_a_long_table_runs_over_pages_with_every_id(
    picture: MapPicture, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    victims = [make_victim(number, notes=f"note {number}\nsecond line") for number in range(1, 61)]
    reader = read_pdf(sheet_pdf(make_export(victims), picture, "t", "m", GENERATED))
    assert len(reader.pages) > 2
    tables = "\n" + "\n".join(page_texts(reader)[1:])
    for number in range(1, 61):
        assert f"\n{number} confirmed" in tables
        assert f"note {number}" in tables


def test_the_same_input_gives_the_same_bytes_dated_as_generated(
    picture: MapPicture, make_victim: MakeVictim, make_export: MakeExport
) -> None:
    export = make_export([make_victim(1)])
    data = sheet_pdf(export, picture, "Earshot", "m", GENERATED)
    assert data == sheet_pdf(export, picture, "Earshot", "m", GENERATED)
    metadata = read_pdf(data).metadata
    assert metadata is not None
    assert metadata.creation_date == GENERATED
    assert metadata.title == "Victim sheet: arena-run-3"
    assert metadata.author == "Earshot"


@pytest.mark.parametrize(
    ("longest_m", "expected_m"),
    [(2.5, 2.0), (10.0, 10.0), (0.7, 0.5), (4.9, 2.0), (19.0, 10.0), (0.12, 0.1)],
)
def test_scale_bar_length(longest_m: float, expected_m: float) -> None:
    assert scale_bar_length_m(longest_m) == pytest.approx(expected_m)
