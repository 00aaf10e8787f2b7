"""`earshot score`: an export's victims against a truth file, as lines or as JSON.

Reads an earshot-victims/1 export (what `earshot replay` and the station write) and an
earshot-truth/1 file (what `earshot simulate` writes beside its bundle; for a recorded
mission, the surveyed victims with `robots` left empty), scores them (`scoring`) and
reports each source found or missed, each false candidate, and the totals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any, TypeVar

import pydantic

from earshot.export.victims import VictimExport
from earshot.scoring import MissionScore, score_export
from earshot.sim.truth import Truth, read_truth

Model = TypeVar("Model", bound=pydantic.BaseModel)


class ScoreInputError(ValueError):
    """A file `earshot score` reads is missing or not in its format; says which and why."""


def read_export(path: Path) -> VictimExport:
    """Read a victim export; raises `ScoreInputError` naming the file and what is wrong."""
    return _read(
        path,
        lambda file: VictimExport.model_validate_json(file.read_text(encoding="utf-8")),
        "an earshot-victims/1 export",
    )


def read_truth_file(path: Path) -> Truth:
    """Read a truth file as `sim.truth.read_truth` does; raises `ScoreInputError` if bad."""
    return _read(path, read_truth, "an earshot-truth/1 truth file")


def _read(path: Path, reader: Callable[[Path], Model], what: str) -> Model:
    try:
        return reader(path)
    except OSError as error:
        raise ScoreInputError(f"{path}: cannot read it ({error.strerror or error})") from error
    except pydantic.ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(part) for part in first["loc"]) or "the document"
        raise ScoreInputError(f"{path}: not {what}: {where}: {first['msg']}") from error


def score_files(victims: Path, truth: Path, radius_m: float) -> MissionScore:
    """Score the export at `victims` against the truth at `truth`."""
    if not (math.isfinite(radius_m) and radius_m > 0.0):
        raise ScoreInputError(f"--radius-m {radius_m:g}: a match radius is a positive distance")
    return score_export(read_export(victims), read_truth_file(truth), radius_m)


def report_lines(score: MissionScore) -> list[str]:
    """A line per source and per false candidate, then the totals."""
    lines = []
    for source in score.sources:
        where = f"{source.id} ({source.kind}) at ({source.x_m:.2f}, {source.y_m:.2f})"
        if source.victim_id is None:
            lines.append(f"missed  {where}: no candidate within {score.radius_m:g} m")
        else:
            lines.append(
                f"found   {where}: candidate {source.victim_id}, {source.error_m:.3f} m off"
            )
    for false in score.false_candidates:
        nearest = (
            "no source"
            if false.nearest_source_m is None
            else f"{false.nearest_source_m:.2f} m from the nearest source"
        )
        lines.append(
            f"false   candidate {false.victim_id} at ({false.x_m:.2f}, {false.y_m:.2f}): {nearest}"
        )
    lines.append(
        f"{score.found} of {len(score.sources)} sources found by {score.candidates}"
        f" candidate{'' if score.candidates == 1 else 's'}:"
        f" recall {_share(score.recall)}, precision {_share(score.precision)},"
        f" error median {_metres(score.error_percentile_m(50))},"
        f" p90 {_metres(score.error_percentile_m(90))}"
    )
    return lines


def score_document(score: MissionScore) -> dict[str, Any]:
    """The score as a JSON-ready document (the same figures as `report_lines`)."""
    return {
        "match_radius_m": score.radius_m,
        "sources": [asdict(source) for source in score.sources],
        "false_candidates": [asdict(false) for false in score.false_candidates],
        "candidates": score.candidates,
        "found": score.found,
        "recall": score.recall,
        "precision": score.precision,
        "median_error_m": score.error_percentile_m(50),
        "p90_error_m": score.error_percentile_m(90),
    }


def _share(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def _metres(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f} m"
