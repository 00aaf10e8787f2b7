"""The RoboCup Rescue `pois` sheet, version 1.2, as the league's mapping reports use it.

A header block of quoted lines (`"pois"`, `"1.2"`, team, country, date YYYY-MM-DD, time
HH:MM:SS, mission), a blank line, then `id,time,text,x,y,z,robot,mode,type` and one row
per point of interest. Every text cell is guarded against spreadsheet formula injection.
"""

from __future__ import annotations

import csv
import datetime
import io
import math

from earshot.export.victims import Victim, VictimExport

POIS_HEADER = ("id", "time", "text", "x", "y", "z", "robot", "mode", "type")

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
"""Cell starts a spreadsheet may read as a formula (OWASP, CSV injection)."""

SECONDS_PER_DAY = 86400


def pois_csv(
    export: VictimExport, team: str, country: str, mission: str, generated: datetime.datetime
) -> str:
    """The export's victims as a `pois` 1.2 sheet; `generated` gives its date and time.

    One row per victim, by id; rejected victims are left out. `type` is `victim` for a
    confirmed victim and `candidate` for one the map found that the operator has not
    judged yet. `time` is when it was first heard (`clock_hms`), empty when no robot heard
    it; `text` its notes; `x`, `y` its position in the map frame in metres and `z` 0;
    `robot` the first of the robots that heard it; `mode` `autonomous` when robots heard it
    (the map found it) and `teleop` when none did (the operator added it). Lines end in
    CRLF as RFC 4180 has them, so that a CR or LF inside a note is always quoted;
    `generated` is written in its own time zone.
    """
    buffer = io.StringIO()
    header_block = csv.writer(buffer, quoting=csv.QUOTE_ALL)
    for line in (
        "pois",
        "1.2",
        safe_cell(team),
        safe_cell(country),
        generated.strftime("%Y-%m-%d"),
        generated.strftime("%H:%M:%S"),
        safe_cell(mission),
    ):
        header_block.writerow([line])
    table = csv.writer(buffer)
    table.writerow([])
    table.writerow(POIS_HEADER)
    for victim in sorted(export.victims, key=lambda victim: victim.id):
        if victim.status != "rejected":
            table.writerow(_row(victim))
    return buffer.getvalue()


def safe_cell(text: str) -> str:
    """`text` with a `'` before it when it starts like a formula (= + - @ tab CR)."""
    return "'" + text if text.startswith(FORMULA_STARTS) else text


def clock_hms(time_s: float | None) -> str:
    """A robot-clock time as HH:MM:SS (the time of day of an epoch clock), "" for None."""
    if time_s is None:
        return ""
    seconds = math.floor(time_s) % SECONDS_PER_DAY
    return f"{seconds // 3600:02d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def _row(victim: Victim) -> list[str]:
    """One victim's cells, in `POIS_HEADER` order."""
    return [
        str(victim.id),
        clock_hms(victim.first_heard_s),
        safe_cell(victim.notes),
        f"{victim.x_m:.3f}",
        f"{victim.y_m:.3f}",
        "0.000",
        safe_cell(victim.robots[0]) if victim.robots else "",
        "autonomous" if victim.robots else "teleop",
        "victim" if victim.status == "confirmed" else "candidate",
    ]
