"""The printable victim sheet: the map with the numbered victims, then a table of them all.

A4 landscape. Page 1: a title (session, team, mission, date), the map picture scaled to
the page with a scale bar, and a legend. Then a table of every victim, rejected ones too
(greyed), with position, confidence, signs of life, notes, robots and hearing times.
Text is set in Bitstream Vera, which ships with reportlab; every text from outside is
escaped for reportlab's paragraph markup.
"""

from __future__ import annotations

import datetime
import io
import math
from collections.abc import Callable
from xml.sax.saxutils import escape

from PIL import Image
from reportlab.lib import colors
from reportlab.lib.pagesizes import A4, landscape
from reportlab.lib.styles import ParagraphStyle
from reportlab.lib.units import mm
from reportlab.lib.utils import ImageReader
from reportlab.pdfbase import pdfmetrics
from reportlab.pdfbase.ttfonts import TTFont
from reportlab.platypus import (
    Flowable,
    PageBreak,
    Paragraph,
    SimpleDocTemplate,
    Spacer,
    Table,
    TableStyle,
)

from earshot.export.picture import MapPicture, PictureFrame, render
from earshot.export.pois_csv import clock_hms
from earshot.export.victims import Victim, VictimExport

PAGE_SIZE = landscape(A4)
MARGIN_PT = 12 * mm
SCALE_BAR_HEIGHT_PT = 30.0
"""Room under the map for the scale bar and its labels."""

SCALE_BAR_FRACTION = 0.25
"""The scale bar is the longest 1, 2 or 5 × 10ⁿ m that fits this fraction of the map."""

FONT = "Vera"
FONT_BOLD = "VeraBd"

SIGNS_OF_LIFE = (
    ("sound", "sound"),
    ("visual", "visual"),
    ("heat", "heat"),
    ("co2", "CO<sub>2</sub>"),
    ("motion", "motion"),
)
"""Signs of life in table order: the field and its column heading (paragraph markup)."""

COLUMN_WIDTHS_MM = (8, 19, 13, 13, 20, 12, 12, 10, 10, 14, 80, 22, 17, 17)

LEGEND = (
    "Victims are numbered by id, as on every export: a filled red circle is a confirmed "
    "victim, a red ring a candidate; rejected ones are not drawn. Heatmap: red where sound "
    "was heard, green where the robots listened and heard nothing. LADAR map: walls dark "
    "blue, free space white, unexplored grey. North (+y) is up."
)

TITLE_STYLE = ParagraphStyle("title", fontName=FONT_BOLD, fontSize=16, leading=20)
TEXT_STYLE = ParagraphStyle("text", fontName=FONT, fontSize=9, leading=11)
CELL_STYLE = ParagraphStyle("cell", fontName=FONT, fontSize=8, leading=10)
HEAD_STYLE = ParagraphStyle("head", fontName=FONT_BOLD, fontSize=8, leading=10)


def sheet_pdf(
    export: VictimExport,
    picture: MapPicture,
    team: str,
    mission: str,
    generated: datetime.datetime,
) -> bytes:
    """The victim sheet as a PDF file: the map page, then the table of every victim.

    The file is dated `generated` and holds nothing else that changes from run to run:
    the same input gives the same bytes.
    """
    _register_fonts()
    buffer = io.BytesIO()
    document = SimpleDocTemplate(
        buffer,
        pagesize=PAGE_SIZE,
        leftMargin=MARGIN_PT,
        rightMargin=MARGIN_PT,
        topMargin=MARGIN_PT,
        bottomMargin=MARGIN_PT,
        title=f"Victim sheet: {export.session}",
        author=team,
        creator="Earshot",
        invariant=True,
    )
    heading = Paragraph(escape(f"Victim sheet: {export.session}"), TITLE_STYLE)
    stamp = generated.strftime("%Y-%m-%d %H:%M %Z").strip()
    byline = Paragraph(escape(f"team: {team} · mission: {mission} · {stamp}"), TEXT_STYLE)
    legend = Paragraph(LEGEND, TEXT_STYLE)
    spare_pt = 4 * TEXT_STYLE.leading + TITLE_STYLE.leading + 8 * mm
    figure = MapFigure(
        picture.frame(),
        render(picture, export.victims),
        document.width,
        document.height - spare_pt,
    )
    story: list[Flowable] = [heading, byline, Spacer(0, 3 * mm), figure, Spacer(0, 2 * mm)]
    story += [legend, PageBreak(), Paragraph(escape(f"Victims: {export.session}"), TITLE_STYLE)]
    story += [Spacer(0, 3 * mm), victim_table(export.victims)]
    pdf_date = _pdf_date(generated)
    document.build(story, onFirstPage=lambda canvas, _: canvas.setDateFormatter(pdf_date))
    return buffer.getvalue()


def victim_table(victims: list[Victim]) -> Table:
    """Every victim by id: one row each, rejected ones greyed, the heading on every page."""
    heads = ["id", "status", "x (m)", "y (m)", "confidence"]
    heads += [heading for _, heading in SIGNS_OF_LIFE]
    heads += ["notes", "robots", "first heard", "last heard"]
    rows: list[list[Paragraph]] = [[Paragraph(head, HEAD_STYLE) for head in heads]]
    style = TableStyle(
        [
            ("GRID", (0, 0), (-1, -1), 0.4, colors.grey),
            ("BACKGROUND", (0, 0), (-1, 0), colors.HexColor("#e6e6e6")),
            ("VALIGN", (0, 0), (-1, -1), "TOP"),
            ("LEFTPADDING", (0, 0), (-1, -1), 3),
            ("RIGHTPADDING", (0, 0), (-1, -1), 3),
        ]
    )
    for number, victim in enumerate(sorted(victims, key=lambda victim: victim.id), start=1):
        rows.append([Paragraph(text, CELL_STYLE) for text in _cells(victim)])
        if victim.status == "rejected":
            style.add("BACKGROUND", (0, number), (-1, number), colors.HexColor("#f2f2f2"))
    widths = [width * mm for width in COLUMN_WIDTHS_MM]
    return Table(rows, colWidths=widths, repeatRows=1, style=style)


class MapFigure(Flowable):
    """The rendered map, scaled to fit the width and height given, with a scale bar below."""

    def __init__(
        self,
        frame: PictureFrame,
        image: Image.Image,
        available_width_pt: float,
        available_height_pt: float,
    ) -> None:
        """Fit `image` (of `frame`) into the space, keeping its aspect and the bar's room."""
        super().__init__()
        self.image = image
        self.map_width_m = frame.width_px * frame.pixel_m
        map_height_pt = available_height_pt - SCALE_BAR_HEIGHT_PT
        fit = min(available_width_pt / frame.width_px, map_height_pt / frame.height_px)
        self.image_width_pt = frame.width_px * fit
        self.image_height_pt = frame.height_px * fit
        self.width = self.image_width_pt
        self.height = self.image_height_pt + SCALE_BAR_HEIGHT_PT

    def wrap(self, aW: float, aH: float) -> tuple[float, float]:  # noqa: N803 (reportlab's names)
        """The figure's size, whatever space is offered (it was sized for the page)."""
        return self.width, self.height

    def draw(self) -> None:
        """Draw the image above the scale bar, both left-aligned."""
        canvas = self.canv
        canvas.drawImage(
            ImageReader(self.image),
            0,
            SCALE_BAR_HEIGHT_PT,
            self.image_width_pt,
            self.image_height_pt,
        )
        canvas.setStrokeColor(colors.black)
        canvas.setLineWidth(0.5)
        canvas.rect(0, SCALE_BAR_HEIGHT_PT, self.image_width_pt, self.image_height_pt)
        length_m = scale_bar_length_m(SCALE_BAR_FRACTION * self.map_width_m)
        segment_pt = length_m / 2 * self.image_width_pt / self.map_width_m
        bar_y_pt, bar_height_pt = 12.0, 5.0
        for segment, fill in enumerate((colors.black, colors.white)):
            canvas.setFillColor(fill)
            canvas.rect(segment * segment_pt, bar_y_pt, segment_pt, bar_height_pt, fill=1)
        canvas.setFillColor(colors.black)
        canvas.setFont(FONT, 8)
        for position, label_m in ((0, 0.0), (1, length_m / 2), (2, length_m)):
            canvas.drawCentredString(position * segment_pt, bar_y_pt - 9, f"{label_m:g} m")


def scale_bar_length_m(longest_m: float) -> float:
    """The longest 1, 2 or 5 × 10ⁿ metres that is at most `longest_m`."""
    power = 10.0 ** math.floor(math.log10(longest_m))
    return max(step * power for step in (1.0, 2.0, 5.0) if step * power <= longest_m)


def _cells(victim: Victim) -> list[str]:
    """One victim's table cells as paragraph markup, in heading order."""
    signs = [_yes_no(getattr(victim.signs_of_life, name)) for name, _ in SIGNS_OF_LIFE]
    notes = "<br/>".join(escape(line) for line in victim.notes.splitlines())
    return [
        str(victim.id),
        victim.status,
        f"{victim.x_m:.2f}",
        f"{victim.y_m:.2f}",
        f"{victim.confidence:.2f}",
        *signs,
        notes,
        escape(", ".join(victim.robots)) or "–",
        clock_hms(victim.first_heard_s) or "–",
        clock_hms(victim.last_heard_s) or "–",
    ]


def _yes_no(sign: bool | None) -> str:
    """yes, no, or – for not assessed."""
    return "–" if sign is None else ("yes" if sign else "no")


def _pdf_date(generated: datetime.datetime) -> Callable[..., str]:
    """A reportlab date formatter that dates the file `generated` (PDF date syntax)."""
    offset = generated.utcoffset()
    stamp = generated.strftime("D:%Y%m%d%H%M%S")
    if offset is not None:
        minutes = round(offset.total_seconds() / 60)
        sign = "-" if minutes < 0 else "+"
        stamp += f"{sign}{abs(minutes) // 60:02d}'{abs(minutes) % 60:02d}'"
    return lambda *_: stamp


def _register_fonts() -> None:
    """Register Vera and Vera Bold, which ship with reportlab, once per process."""
    registered = pdfmetrics.getRegisteredFontNames()
    for name, file in ((FONT, "Vera.ttf"), (FONT_BOLD, "VeraBd.ttf")):
        if name not in registered:
            pdfmetrics.registerFont(TTFont(name, file))
