"""Localisation accuracy over the scenario suite: recall, precision and position error.

Run from backend/: ``uv run python ../bench/bench_accuracy.py [--quick] [--models ...]
[--seed-offset N]``.

Every scenario of tests/scenarios/ is simulated into a session bundle (cached under
bench/out/scenarios/<name>/, keyed on a hash of the scenario file and the simulator's
code), then replayed with each sensor model. A source is found when a candidate that
is not rejected lies within `MATCH_RADIUS_M` of it, one candidate per source (greedy
one-to-one matching, nearest pairs first). Per tier and sensor model, and over all
tiers, it prints recall (found sources / sources), precision (matched candidates /
candidates) and the median and 90th-percentile error of the matched positions, and
writes the same table, with every scenario's figures, to bench/out/accuracy.json; then,
per source kind in free field and in reverberant rooms, how many sources were found (a
tone's direction in a room is its echoes' as much as its own: the kinds tell the
estimator's limits from the map's).

With ``--seed-offset N`` every scenario is simulated with its seed plus N (cached
apart, written to accuracy-seed+N.json): the same rooms, sources and routes with other
signals and noise. With ``--held-out K`` the suite is also drawn K more times (seeds
plus N + 1000, N + 2000, ...), and the table pooled over those draws is printed after
the suite's own: the held-out check that a change does not fit the suite's draws. With
``--sample-rate HZ`` every scenario is recorded at that rate instead of its own (cached
and written apart, accuracy-<HZ>hz.json): robots' recorders run at 16 or 44.1 kHz as
often as at 48 kHz, and what the estimator and the map count in samples must not
depend on it. With ``--random-rooms N`` N rooms drawn at random (see `random_rooms`,
seeds from ``--rooms-seed``) are scored too, pooled in a table of their own: geometry
no default was chosen on; with ``--lying-victims`` their victims lie below the robots'
pairs (cached apart, in random-rooms-lying/); with ``--moving-robots`` their robots
make their own noise (a fan, motors while driving) and listen while they drive between
near stops (cached apart, in random-rooms-moving/). With ``--real-speech`` every voice, in the
suite and in the random rooms, says espeak-ng's speech (`speech.write_calls`, written to
real-speech.wav under ``--out``) instead of `sim.signals.voice`, the voice the defaults
were chosen on (cached and written apart, with -speech in the names).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import hashlib
import json
import shutil
import time
import typing
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.stats
from rich.console import Console
from rich.table import Table

import earshot
from earshot.audio.bundle import open_bundle
from earshot.params import Parameters, SensorModelName, with_overrides
from earshot.replay import replay_bundle
from earshot.scoring import MATCH_RADIUS_M, score_export
from earshot.sim.mission import simulate_to_bundle
from earshot.sim.scenario import Scenario, Source, load_scenario
from earshot.sim.truth import TRUTH_FILE, read_truth
from parameter_settings import add_settings_option, checked_settings
from random_rooms import write_random_rooms
from speech import write_calls

REPO = Path(__file__).resolve().parents[1]
SUITE = REPO / "tests" / "scenarios"
OUT = REPO / "bench" / "out"
MODELS: tuple[str, ...] = typing.get_args(SensorModelName)
WORKERS = 2
HELD_OUT_STEP = 1000
"""Seed offsets between the held-out draws."""
KEY_FILE = "scenario.sha256"
REAL_SPEECH_S = 120.0
"""How long the voices' recording is: each leg plays it from a random offset."""


@dataclass(frozen=True)
class Score:
    """One scenario replayed with one sensor model, matched against its truth."""

    scenario: str
    tier: str
    model: str
    seed_offset: int
    sources: int
    candidates: int
    errors_m: list[float]
    seconds: float
    source_kinds: list[str]
    """Each source's kind, in the truth's order."""
    found_sources: list[int]
    """The sources found, by their index in the truth."""
    reverberant: bool
    """Whether the scenario's room reverberates (RT60 above 0)."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one scenario per tier")
    parser.add_argument("--models", default=",".join(MODELS), help="comma-separated models")
    parser.add_argument("--out", type=Path, default=OUT, help="where the cache and JSON go")
    parser.add_argument(
        "--seed-offset", type=int, default=0, help="add this to every scenario's seed"
    )
    parser.add_argument(
        "--held-out", type=int, default=0, help="also score this many other draws, pooled"
    )
    parser.add_argument(
        "--sample-rate",
        type=int,
        default=None,
        metavar="HZ",
        help="record every scenario at this rate instead of its own",
    )
    parser.add_argument(
        "--random-rooms",
        type=int,
        default=0,
        metavar="N",
        help="also score N rooms drawn at random (see random_rooms.py), pooled",
    )
    parser.add_argument("--rooms-seed", type=int, default=0, help="the first random room's seed")
    parser.add_argument(
        "--lying-victims",
        action="store_true",
        help="the random rooms' victims lie below the robots' pairs (see random_rooms.py)",
    )
    parser.add_argument(
        "--moving-robots",
        action="store_true",
        help="the random rooms' robots make their own noise and listen while driving",
    )
    parser.add_argument(
        "--real-speech",
        action="store_true",
        help="every voice says espeak-ng's speech instead of the synthetic voice",
    )
    add_settings_option(parser)
    args = parser.parse_args()
    checked_settings(parser, args)
    models = [name.strip() for name in args.models.split(",") if name.strip()]
    unknown = [model for model in models if model not in MODELS]
    if unknown or not models:
        parser.error(f"--models takes names from {', '.join(MODELS)}; got {args.models!r}")
    if args.held_out < 0:
        parser.error(f"--held-out takes a count of draws, 0 or more; got {args.held_out}")
    if args.random_rooms < 0 or args.rooms_seed < 0:
        parser.error(
            f"--random-rooms and --rooms-seed take 0 or more; got {args.random_rooms}"
            f" and {args.rooms_seed}"
        )
    if args.sample_rate is not None and not 8000 <= args.sample_rate <= 192000:
        parser.error(f"--sample-rate takes 8000 to 192000 Hz; got {args.sample_rate}")
    rate = args.sample_rate
    speech: Path | None = None
    if args.real_speech:
        if shutil.which("espeak-ng") is None:
            parser.error(
                "--real-speech needs espeak-ng on PATH (Debian: apt-get install espeak-ng)"
            )
        speech = args.out / "real-speech.wav"
        if not speech.is_file():
            args.out.mkdir(parents=True, exist_ok=True)
            write_calls(speech, REAL_SPEECH_S)
    console = Console(width=140)
    scenarios = suite(args.quick)
    started = time.perf_counter()
    offsets = [args.seed_offset + HELD_OUT_STEP * draw for draw in range(args.held_out + 1)]
    settings = tuple(args.settings)
    with ProcessPoolExecutor(WORKERS) as pool:
        draws = [
            (path, args.out / f"scenarios{_suffix(offset, rate, speech)}", offset, rate, speech)
            for offset in offsets
            for path in scenarios
        ]
        scores = simulated_and_scored(pool, draws, models, settings)
        console.print(
            f"{len(draws)} scenario draws simulated (or cached) and scored in "
            f"{time.perf_counter() - started:.0f} s"
        )
        rooms_dir = args.out / (
            "random-rooms"
            + ("-lying" if args.lying_victims else "")
            + ("-moving" if args.moving_robots else "")
            + ("-speech" if speech else "")
        )
        rooms = []
        if args.random_rooms:
            rooms = write_random_rooms(
                args.rooms_seed,
                args.random_rooms,
                rooms_dir / "scenarios",
                args.lying_victims,
                args.moving_robots,
            )
        room_jobs = [(path, rooms_dir / "bundles", 0, None, speech) for path in rooms]
        room_scores = simulated_and_scored(pool, room_jobs, models, settings)
    own = [entry for entry in scores if entry.seed_offset == args.seed_offset]
    held_out = [entry for entry in scores if entry.seed_offset != args.seed_offset]
    table = summarise(own, models)
    show(console, table, own, models)
    kinds = by_kind(own, models)
    show_by_kind(console, kinds, models, "The suite's sources found per kind")
    document: dict[str, Any] = {
        "match_radius_m": MATCH_RADIUS_M,
        "models": models,
        "quick": args.quick,
        "seed_offset": args.seed_offset,
        "sample_rate_hz": rate,
        "real_speech": speech is not None,
        "settings": args.settings,
        "table": table,
        "by_kind": kinds,
        "scenarios": [asdict(entry) for entry in own],
    }
    if held_out:
        title = f"Held out: {args.held_out} other draws of the suite (seed offsets {offsets[1:]})"
        document["held_out"] = {
            "seed_offsets": offsets[1:],
            **pooled_section(console, held_out, models, title),
        }
    if room_scores:
        last = args.rooms_seed + args.random_rooms - 1
        lying = ", victims lying below the pairs" if args.lying_victims else ""
        moving = ", robots noisy and listening on drives" if args.moving_robots else ""
        title = (
            f"Random rooms: {args.random_rooms} rooms drawn at random (seeds"
            f" {args.rooms_seed} … {last}{lying}{moving}), whose geometry no default was"
            " chosen on"
        )
        document["random_rooms"] = {
            "seeds": [args.rooms_seed, last],
            "lying_victims": args.lying_victims,
            "moving_robots": args.moving_robots,
            **pooled_section(console, room_scores, models, title),
        }
    args.out.mkdir(parents=True, exist_ok=True)
    written = args.out / f"accuracy{_suffix(args.seed_offset, rate, speech)}.json"
    written.write_text(json.dumps(document, indent=2) + "\n")
    console.print(f"wrote {written} ({time.perf_counter() - started:.0f} s)")


def simulated_and_scored(
    pool: ProcessPoolExecutor,
    draws: Sequence[tuple[Path, Path, int, int | None, Path | None]],
    models: list[str],
    settings: tuple[str, ...],
) -> list[Score]:
    """Each draw (scenario file, cache, seed offset, rate, the voices' recording) simulated
    or cached, then scored with every model."""
    if not draws:
        return []
    bundles = list(pool.map(cached_bundle, *zip(*draws, strict=True)))
    reverberant = [load_scenario(path).room.rt60_s > 0.0 for path, *_ in draws]
    jobs = [
        (bundle, model, offset, reverb, settings)
        for bundle, reverb, (_, _, offset, *_) in zip(bundles, reverberant, draws, strict=True)
        for model in models
    ]
    return list(pool.map(score, *zip(*jobs, strict=True)))


def pooled_section(
    console: Console, scores: list[Score], models: list[str], title: str
) -> dict[str, Any]:
    """Print the pooled table of `scores` under `title`; its part of the JSON document."""
    table = summarise(scores, models)
    show_summary(console, table, models, title)
    kinds = by_kind(scores, models)
    show_by_kind(console, kinds, models, f"{title}: sources found per kind")
    return {"table": table, "by_kind": kinds, "scenarios": [asdict(entry) for entry in scores]}


def _suffix(seed_offset: int, sample_rate_hz: int | None = None, speech: Path | None = None) -> str:
    rate = f"-{sample_rate_hz}hz" if sample_rate_hz is not None else ""
    voices = "-speech" if speech is not None else ""
    return (f"-seed+{seed_offset}" if seed_offset else "") + rate + voices


def suite(quick: bool) -> list[Path]:
    """The suite's scenario files; with `quick`, the fastest of each tier (least reverb)."""
    files = sorted(SUITE.glob("*.yaml"))
    if not quick:
        return files
    chosen: dict[str, tuple[float, Path]] = {}
    for path in files:
        scenario = load_scenario(path)
        best = chosen.get(scenario.tier)
        if best is None or scenario.room.rt60_s < best[0]:
            chosen[scenario.tier] = (scenario.room.rt60_s, path)
    return sorted(path for _, path in chosen.values())


def cached_bundle(
    path: Path,
    cache: Path,
    seed_offset: int = 0,
    sample_rate_hz: int | None = None,
    voice_recording: Path | None = None,
) -> Path:
    """Simulate a scenario into cache/<name>/ unless the bundle there has the same key.

    With a `seed_offset`, the scenario is simulated with its seed plus the offset; with
    a `sample_rate_hz`, recorded at that rate; with a `voice_recording`, its voices
    play that sound file.
    """
    scenario = load_scenario(path)
    if seed_offset:
        scenario = scenario.model_copy(update={"seed": scenario.seed + seed_offset})
    if sample_rate_hz is not None:
        scenario = scenario.model_copy(update={"sample_rate_hz": sample_rate_hz})
    key = scenario_key(path, scenario)
    if seed_offset:
        key += f"+{seed_offset}"
    if sample_rate_hz is not None:
        key += f"@{sample_rate_hz}"
    if voice_recording is not None:
        scenario = scenario.model_copy(
            update={"sources": [_voiced(source, voice_recording) for source in scenario.sources]}
        )
        key += f"~{hashlib.sha256(voice_recording.read_bytes()).hexdigest()}"
    directory = cache / scenario.name
    key_file = directory / KEY_FILE
    if key_file.is_file() and key_file.read_text().strip() == key:
        return directory
    shutil.rmtree(directory, ignore_errors=True)
    simulate_to_bundle(scenario, directory)
    key_file.write_text(key + "\n")
    return directory


def _voiced(source: Source, recording: Path) -> Source:
    """A voice that plays `recording`; any other source as it is."""
    if source.kind != "voice":
        return source
    return source.model_copy(update={"recording": str(recording)})


def scenario_key(path: Path, scenario: Scenario) -> str:
    """A hash of the scenario file, its sources' recordings (`scenario` is the file loaded)
    and the code that simulates it."""
    digest = hashlib.sha256(path.read_bytes())
    for source in scenario.sources:
        if source.recording is not None:
            digest.update(Path(source.recording).read_bytes())
    package = Path(earshot.__file__).parent
    code = [*sorted((package / "sim").glob("*.py")), package / "audio" / "bundle_writer.py"]
    for source in [*code, package / "maps.py"]:
        digest.update(source.read_bytes())
    return digest.hexdigest()


def score(
    bundle_dir: Path,
    model: str,
    seed_offset: int,
    reverberant: bool,
    settings: tuple[str, ...] = (),
) -> Score:
    """Replay a bundle (drawn with `seed_offset`, in a `reverberant` room or not) with one
    model and the `settings` (``NAME=VALUE``); match it to the truth."""
    truth = read_truth(bundle_dir / TRUTH_FILE)
    params = with_overrides(Parameters(sensor_model=model), list(settings))
    started = time.perf_counter()
    export = replay_bundle(open_bundle(bundle_dir), params)
    seconds = time.perf_counter() - started
    mission = score_export(export, truth)
    return Score(
        truth.scenario,
        truth.tier,
        model,
        seed_offset,
        len(mission.sources),
        mission.candidates,
        [round(error_m, 4) for error_m in mission.errors_m()],
        seconds,
        [outcome.kind for outcome in mission.sources],
        [index for index, outcome in enumerate(mission.sources) if outcome.victim_id is not None],
        reverberant,
    )


def summarise(scores: list[Score], models: list[str]) -> dict[str, dict[str, dict[str, Any]]]:
    """Pool the scores per tier and model, and over all tiers ("all")."""
    tiers = sorted({entry.tier for entry in scores})
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for tier in [*tiers, "all"]:
        table[tier] = {}
        for model in models:
            chosen = [
                entry
                for entry in scores
                if entry.model == model and (tier == "all" or entry.tier == tier)
            ]
            table[tier][model] = pooled(chosen)
    return table


def by_kind(scores: list[Score], models: list[str]) -> dict[str, dict[str, dict[str, Any]]]:
    """Sources found per source kind, in free field and in reverberant rooms, per model."""
    counts: dict[str, dict[str, list[int]]] = {}
    for entry in scores:
        room = "reverberant" if entry.reverberant else "free field"
        for index, kind in enumerate(entry.source_kinds):
            cell = counts.setdefault(f"{kind}, {room}", {}).setdefault(entry.model, [0, 0])
            cell[0] += 1
            cell[1] += index in entry.found_sources
    table: dict[str, dict[str, dict[str, Any]]] = {}
    for row in sorted(counts):
        table[row] = {}
        for model in models:
            sources, found = counts[row].get(model, [0, 0])
            table[row][model] = {
                "sources": sources,
                "found": found,
                "recall": round(found / sources, 4) if sources else None,
                "recall_ci95": wilson_interval(found, sources),
            }
    return table


def pooled(scores: list[Score]) -> dict[str, Any]:
    """Recall, precision and matched-error percentiles over several scenarios."""
    sources = sum(entry.sources for entry in scores)
    candidates = sum(entry.candidates for entry in scores)
    errors_m = [error for entry in scores for error in entry.errors_m]
    found = len(errors_m)
    return {
        "scenarios": len(scores),
        "sources": sources,
        "candidates": candidates,
        "found": found,
        "recall": round(found / sources, 4) if sources else None,
        "recall_ci95": wilson_interval(found, sources),
        "precision": round(found / candidates, 4) if candidates else None,
        "precision_ci95": wilson_interval(found, candidates),
        "median_error_m": round(float(np.median(errors_m)), 4) if errors_m else None,
        "p90_error_m": round(float(np.percentile(errors_m, 90)), 4) if errors_m else None,
    }


def wilson_interval(successes: int, trials: int) -> list[float] | None:
    """The 95 % Wilson score interval of a share: how far another draw could move it."""
    if trials == 0:
        return None
    interval = scipy.stats.binomtest(successes, trials).proportion_ci(0.95, method="wilson")
    return [round(float(interval.low), 4), round(float(interval.high), 4)]


def show(
    console: Console,
    table: dict[str, dict[str, dict[str, Any]]],
    scores: list[Score],
    models: list[str],
) -> None:
    """Print the per-scenario figures, then the per-tier table."""
    detail = Table(title="Per scenario: found / sources, candidates")
    detail.add_column("scenario")
    detail.add_column("tier")
    for model in models:
        detail.add_column(model, justify="right")
    for name in sorted({entry.scenario for entry in scores}):
        row = {entry.model: entry for entry in scores if entry.scenario == name}
        first = next(iter(row.values()))
        detail.add_row(
            name,
            first.tier,
            *(f"{len(row[m].errors_m)}/{row[m].sources}, {row[m].candidates}" for m in models),
        )
    console.print(detail)
    show_summary(
        console, table, models, f"Accuracy per tier (found: a candidate within {MATCH_RADIUS_M} m)"
    )


def show_summary(
    console: Console, table: dict[str, dict[str, dict[str, Any]]], models: list[str], title: str
) -> None:
    """Print the per-tier table: recall, precision (with their 95 % intervals) and errors."""
    summary = Table(title=title)
    for column in ("tier", "model", "scen.", "sources", "cand.", "found", "recall", "precision"):
        summary.add_column(column, justify="left" if column in ("tier", "model") else "right")
    summary.add_column("median err m", justify="right")
    summary.add_column("p90 err m", justify="right")
    for tier, by_model in table.items():
        for model in models:
            cell = by_model[model]
            summary.add_row(
                tier,
                model,
                str(cell["scenarios"]),
                str(cell["sources"]),
                str(cell["candidates"]),
                str(cell["found"]),
                _share(cell["recall"], cell["recall_ci95"]),
                _share(cell["precision"], cell["precision_ci95"]),
                _metres(cell["median_error_m"]),
                _metres(cell["p90_error_m"]),
                end_section=model == models[-1],
            )
    console.print(summary)


def show_by_kind(
    console: Console, table: dict[str, dict[str, dict[str, Any]]], models: list[str], title: str
) -> None:
    """Print the found / sources and recall (with its 95 % interval) of each kind and room."""
    summary = Table(title=title)
    summary.add_column("source kind, room")
    for model in models:
        summary.add_column(model, justify="right")
    for row, by_model in table.items():
        cells = (by_model[model] for model in models)
        summary.add_row(
            row,
            *(
                f"{c['found']}/{c['sources']}: {_share(c['recall'], c['recall_ci95'])}"
                for c in cells
            ),
        )
    console.print(summary)


def _share(value: float | None, interval: list[float] | None) -> str:
    if value is None or interval is None:
        return "–"
    low, high = (round(100 * bound) for bound in interval)
    return f"{100 * value:.0f} % ({low}–{high})"


def _metres(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


if __name__ == "__main__":
    main()
