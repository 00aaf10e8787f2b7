"""The `earshot` command line."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from earshot.audio.bundle import Bundle, BundleError, open_bundle
from earshot.bearings import bearing_records
from earshot.params import (
    ParameterError,
    Parameters,
    describe_parameter,
    parameter_names,
    with_overrides,
)

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Earshot: find people by sound, from a microphone pair on a rescue robot.",
)

REPO_SHARED_SCHEMA = Path(__file__).resolve().parents[3] / "shared-schema"

REPO_SHARED_SCHEMA = Path(__file__).resolve().parents[3] / "shared-schema"

SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set", metavar="NAME=VALUE", help="Override a parameter (see `earshot params`)."
    ),
]


def fail(message: str) -> NoReturn:
    """Print one line on stderr and exit with status 2 (bad input)."""
    typer.echo(f"earshot: {' '.join(message.splitlines())}", err=True)
    raise typer.Exit(2)


def parameters_from(assignments: list[str] | None) -> Parameters:
    """The default parameters with the command line's ``--set`` overrides applied."""
    try:
        return with_overrides(Parameters(), assignments or [])
    except ParameterError as error:
        fail(str(error))


def bundle_or_exit(directory: Path) -> Bundle:
    """Open and check a bundle, saying on stderr what audio it skips; exit 2 if it is bad."""
    try:
        opened = open_bundle(directory)
    except BundleError as error:
        fail(str(error))
    for line in opened.skipped_audio_lines():
        typer.echo(f"earshot: {line}", err=True)
    return opened


@app.command()
def bearings(
    bundle: Annotated[Path, typer.Argument(help="Session bundle directory.")],
    per_recording: Annotated[
        bool, typer.Option("--per-recording", help="One line per recording instead of per window.")
    ] = False,
    overrides: SetOption = None,
) -> None:
    """Print the bearings heard in a session bundle, one JSON object a line."""
    params = parameters_from(overrides)
    opened = bundle_or_exit(bundle)
    for record in bearing_records(opened, params, per_recording):
        sys.stdout.write(json.dumps(record) + "\n")


@app.command()
def demo(
    out: Annotated[
        Path | None, typer.Option(help="Write the simulated bundle here (default: a temp dir).")
    ] = None,
    seed: Annotated[int, typer.Option(help="Random seed of the simulation.")] = 7,
    overrides: SetOption = None,
) -> None:
    """Simulate a short mission, then show its bearings and where the victim is heard from."""
    from rich.console import Console

    from earshot.demo import run_demo

    params = parameters_from(overrides)
    directory = out or Path(tempfile.mkdtemp(prefix="earshot-demo-"))
    if (directory / "session.json").exists():
        fail(f"{directory}: already holds a session bundle; choose another --out")
    run_demo(directory, params, Console(), seed)


@app.command()
def replay(
    bundle: Annotated[Path, typer.Argument(help="Session bundle directory.")],
    export: Annotated[Path, typer.Option("--export", help="Write the victim export here.")],
    overrides: SetOption = None,
) -> None:
    """Replay a bundle through the whole pipeline and write its victims (earshot-victims/1)."""
    from earshot.replay_job import run_replay

    params = parameters_from(overrides)
    if export.is_dir() or not export.parent.is_dir():
        fail(f"{export}: cannot write the export there (not a file in an existing directory)")
    typer.echo(run_replay(bundle_or_exit(bundle), params, export))


@app.command()
def simulate(
    scenario: Annotated[Path, typer.Argument(help="Scenario file (YAML or JSON).")],
    out: Annotated[Path, typer.Option("--out", help="Write the session bundle here.")],
) -> None:
    """Simulate a scenario into a session bundle, with its truth in truth.json beside it."""
    from earshot.sim.mission import simulate_command
    from earshot.sim.scenario import ScenarioError

    try:
        lines = simulate_command(scenario, out)
    except (ScenarioError, FileExistsError) as error:
        fail(str(error))
    for line in lines:
        typer.echo(line)


@app.command()
def figures(
    out_dir: Annotated[Path, typer.Argument(help="Directory for the PNGs (made if missing).")],
) -> None:
    """Reproduce the paper's Figures 4, 5 and 6 with the project's fusion, as PNGs."""
    from earshot.figures import figures_command

    try:
        paths = figures_command(out_dir)
    except OSError as error:
        fail(str(error))
    for path in paths:
        typer.echo(f"wrote {path}")


@app.command()
def params() -> None:
    """List every parameter with its default, unit, range and meaning."""
    for name in parameter_names():
        typer.echo(describe_parameter(name))


@app.command()
def schema(
    write: Annotated[
        bool, typer.Option("--write", help="Rewrite the files instead of checking them.")
    ] = False,
    directory: Annotated[
        Path | None, typer.Option(help="The shared-schema directory (default: the repo's).")
    ] = None,
) -> None:
    """Check (or rewrite) the JSON Schemas in shared-schema/ against the backend's models."""
    from earshot.contracts import stale_schemas, write_schemas

    directory = directory or REPO_SHARED_SCHEMA
    directory = directory or REPO_SHARED_SCHEMA
    if write:
        for path in write_schemas(directory):
            typer.echo(f"wrote {path}")
        return
    stale = stale_schemas(directory)
    if stale:
        fail(f"{directory}: stale or missing {', '.join(stale)}; run `make schema`")
    typer.echo(f"{directory}: up to date")


@app.command()
def serve(
    db: Annotated[Path, typer.Option(help="The station's SQLite store.")] = Path("var/earshot.db"),
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="TCP port to listen on.")] = 8000,
) -> None:
    """Run the control station: REST under /api, the console stream under /ws."""
    from pydantic import ValidationError

    from earshot.station.serve import serve as run_station
    from earshot.station.settings import StationSettings
    from earshot.store import StoreError

    try:
        settings = StationSettings(db=db, host=host, port=port)
    except ValidationError as error:
        fail(str(error.errors(include_url=False)[0]["msg"]))
    try:
        run_station(settings)
    except StoreError as error:
        fail(str(error))
