"""`earshot replay`: a bundle in, the victim export out, with progress on a terminal."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from earshot.audio.bundle import Bundle
from earshot.params import Parameters
from earshot.replay import replay, victim_export


def run_replay(bundle: Bundle, params: Parameters, export_path: Path) -> str:
    """Replay the bundle, write its export atomically, and return a one-line summary."""
    total_s = sum(
        (r.usable_last_frame - r.usable_first_frame) / r.sample_rate_hz
        for robot in bundle.robots
        for r in robot.recordings
    )
    with Progress(
        TextColumn("replaying {task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f} s of audio"),
        TimeRemainingColumn(),
        disable=not sys.stderr.isatty(),
        transient=True,
    ) as progress:
        task = progress.add_task(bundle.name, total=total_s)
        result = replay(bundle, params, lambda seconds: progress.advance(task, seconds))
    document = victim_export(bundle.name, result, params)
    write_atomically(export_path, document.model_dump_json(indent=2) + "\n")
    counts = result.fusion.counts
    return (
        f"{len(document.victims)} candidate(s) from {counts.fused} readings at "
        f"{counts.poses} poses ({counts.ignored} without a reliable direction, "
        f"{result.unposed} without a pose) → {export_path}"
    )


def write_atomically(path: Path, text: str) -> None:
    """Write a whole file or nothing: a temporary file beside it, then a rename."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise
