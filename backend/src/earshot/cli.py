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
from earshot.scoring import MATCH_RADIUS_M

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Earshot: find people by sound, from a microphone pair on a rescue robot.",
)

REPO_SHARED_SCHEMA = Path(__file__).resolve().parents[3] / "shared-schema"

DEFAULT_DB = Path("var/earshot.db")
DbOption = Annotated[Path, typer.Option(help="The station's SQLite store.")]
HostOption = Annotated[str, typer.Option(help="Address to listen on.")]
PortOption = Annotated[int, typer.Option(help="TCP port to listen on.")]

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


def bundle_or_exit(directory: Path, params: Parameters) -> Bundle:
    """Open and check a bundle; exit 2 if it is bad.

    Says on stderr what audio it skips, and what its recordings say is wrong with a
    robot's microphones (`wiring_check`): the files are good, the map would not be.
    """
    from earshot.wiring_check import wiring_lines

    try:
        opened = open_bundle(directory)
    except BundleError as error:
        fail(str(error))
    for line in opened.skipped_audio_lines() + wiring_lines(opened, params):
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
    opened = bundle_or_exit(bundle, params)
    for record in bearing_records(opened, params, per_recording):
        sys.stdout.write(json.dumps(record) + "\n")


@app.command()
def devices() -> None:
    """List the sound card inputs PortAudio offers, for `earshot listen --device`."""
    from earshot.audio.capture import CaptureError, input_devices

    try:
        inputs = input_devices()
    except CaptureError as error:
        fail(str(error))
    if not inputs:
        fail("PortAudio offers no input at all (is a sound card connected?)")
    for device in inputs:
        typer.echo(
            f"{device.index}: {device.name} ({device.host_api}, {device.input_channels} in, "
            f"{device.default_rate_hz:g} Hz)"
        )


@app.command()
def listen(
    device: Annotated[
        str | None,
        typer.Option(help="Input: its index or (part of) its name (`earshot devices`)."),
    ] = None,
    rate_hz: Annotated[
        float | None,
        typer.Option("--rate-hz", help="Sample rate; the device's own by default.", min=1.0),
    ] = None,
    inputs: Annotated[
        str, typer.Option(help="The device's channels (from 1) of microphones 0 and 1.")
    ] = "1,2",
    latency_s: Annotated[
        float | None,
        typer.Option(
            "--latency-s", help="Input buffer to ask for (the device's high latency).", min=0.001
        ),
    ] = None,
    mic_spacing_m: Annotated[
        float,
        typer.Option(
            "--mic-spacing-m", help="A pair across the robot: mic 0 on the left (+y).", min=0.0
        ),
    ] = 0.2,
    mics: Annotated[
        str | None,
        typer.Option(help="Or the pair as X0,Y0,X1,Y1 (robot frame, m)."),
    ] = None,
    speed_of_sound_m_s: Annotated[float, typer.Option("--speed-of-sound-m-s", min=1.0)] = 343.0,
    seconds: Annotated[
        float | None,
        typer.Option(help="Stop after this much audio (else at Ctrl-C).", min=0.0),
    ] = None,
    robot: Annotated[str, typer.Option(help="The robot's id.")] = "r1",
    pose: Annotated[
        str | None,
        typer.Option(help="The robot stands at X,Y,YAW (map frame, m and rad)."),
    ] = None,
    poses: Annotated[
        Path | None,
        typer.Option(
            help="Or its poses as CSV rows t_s,x_m,y_m,yaw_rad (robot clock) from a pipe or "
            "file; - is standard input."
        ),
    ] = None,
    station: Annotated[
        str | None, typer.Option(help="Send to the station at this URL (needs --session).")
    ] = None,
    session: Annotated[int | None, typer.Option(help="The station's session id.")] = None,
    token: Annotated[
        str | None,
        typer.Option(envvar="EARSHOT_ROBOT_TOKEN", help="The robot's token at the station."),
    ] = None,
    station_wait_s: Annotated[
        float,
        typer.Option(
            "--station-wait-s", help="How long to wait for the station, at start and end.", min=0.0
        ),
    ] = 30.0,
    bundle: Annotated[
        Path | None, typer.Option(help="Record a session bundle into this directory.")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="No bearings on standard output.")] = False,
    overrides: SetOption = None,
) -> None:
    """Listen through a sound card: bearings out, to a station, into a bundle (Ctrl-C stops)."""
    from earshot.audio.capture import CaptureError
    from earshot.listen import ListenOptions, listened_lines, numbers, run_listen
    from earshot.poses import Pose, PoseTableError
    from earshot.robot_link import LinkError

    params = parameters_from(overrides)
    try:
        channels = numbers("--inputs", inputs, 2)
        pair = numbers("--mics", mics, 4) if mics is not None else None
        standing = numbers("--pose", pose, 3) if pose is not None else None
    except ValueError as error:
        fail(str(error))
    if not all(channel >= 1 and channel.is_integer() for channel in channels):
        fail(f"--inputs {inputs!r}: channel numbers count from 1")
    if pose is not None and poses is not None:
        fail("--pose and --poses: the robot stands at one pose, or its poses stream in")
    if (station is None) != (session is None):
        fail("--station and --session go together: the station's URL and its session id")
    if (station is not None or bundle is not None) and pose is None and poses is None:
        fail("--station and --bundle need the robot's poses: --pose X,Y,YAW or --poses FILE")
    half = mic_spacing_m / 2.0
    options = ListenOptions(
        robot=robot,
        mics_m=((pair[0], pair[1]), (pair[2], pair[3])) if pair else ((0.0, half), (0.0, -half)),
        device=device,
        rate_hz=rate_hz,
        inputs=(int(channels[0]) - 1, int(channels[1]) - 1),
        latency_s=latency_s,
        speed_of_sound_m_s=speed_of_sound_m_s,
        seconds=seconds,
        pose=Pose(*standing) if standing is not None else None,
        poses=poses,
        station=station,
        session_id=session,
        token=token,
        station_wait_s=station_wait_s,
        bundle=bundle,
    )

    def print_bearing(record: dict[str, object]) -> None:
        sys.stdout.write(json.dumps(record) + "\n")
        sys.stdout.flush()

    try:
        listened = run_listen(options, params, None if quiet else print_bearing)
    except (CaptureError, LinkError, PoseTableError, FileExistsError, OSError, ValueError) as error:
        fail(str(error))
    except KeyboardInterrupt:  # while waiting for the station (the bundle is closed first)
        typer.echo("earshot: interrupted before the station took everything", err=True)
        raise typer.Exit(130) from None
    for line in listened_lines(listened):
        typer.echo(f"earshot: {line}", err=True)


@app.command()
def demo(
    db: DbOption = DEFAULT_DB,
    host: HostOption = "127.0.0.1",
    port: PortOption = 8000,
    speed: Annotated[
        float, typer.Option(min=0.1, max=1000.0, help="Run the mission N times faster.")
    ] = 1.0,
    offline: Annotated[
        bool,
        typer.Option(
            "--offline", help="No station: simulate, replay and print the candidates (CI)."
        ),
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option(help="Offline: write the simulated bundle here (implies --offline)."),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="Random seed of the simulation.", show_default=False)
    ] = None,
    overrides: SetOption = None,
) -> None:
    """The station with a built-in mission fed live by a simulated robot (--offline: no station)."""
    if offline or out is not None:
        from rich.console import Console

        from earshot.demo import run_demo

        params = parameters_from(overrides)
        directory = out or Path(tempfile.mkdtemp(prefix="earshot-demo-"))
        if (directory / "session.json").exists():
            fail(f"{directory}: already holds a session bundle; choose another --out")
        run_demo(directory, params, Console(), 7 if seed is None else seed)
        return
    from pydantic import ValidationError

    from earshot.station.demo_robot import DEMO_SEED, run_live_demo
    from earshot.store import StoreError

    if overrides:
        fail("--set applies to --offline only; change the live session's parameters in the console")
    try:
        run_live_demo(db, host, port, speed, DEMO_SEED if seed is None else seed)
    except (StoreError, ValidationError, ValueError) as error:
        fail(str(error))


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
    typer.echo(run_replay(bundle_or_exit(bundle, params), params, export))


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
def score(
    victims: Annotated[Path, typer.Argument(help="Victim export (earshot-victims/1).")],
    truth: Annotated[Path, typer.Argument(help="Truth file (earshot-truth/1).")],
    radius_m: Annotated[
        float, typer.Option("--radius-m", help="A candidate this close finds a source.")
    ] = MATCH_RADIUS_M,
    as_json: Annotated[bool, typer.Option("--json", help="Print the score as JSON.")] = False,
) -> None:
    """Score a replay's victims against where the sources were: found, missed, false."""
    from earshot.score_report import ScoreInputError, report_lines, score_document, score_files

    try:
        mission = score_files(victims, truth, radius_m)
    except ScoreInputError as error:
        fail(str(error))
    if as_json:
        typer.echo(json.dumps(score_document(mission), indent=2))
        return
    for line in report_lines(mission):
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
    """Check (or rewrite) shared-schema/: the JSON Schemas and the station's OpenAPI document."""
    from earshot.contracts import stale_schemas, write_schemas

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
    db: DbOption = DEFAULT_DB,
    host: HostOption = "127.0.0.1",
    port: PortOption = 8000,
    tokens: Annotated[
        Path | None,
        typer.Option(
            help='Tokens file (TOML or JSON): operator = "…" and a [robots] table of id = '
            'token. Without it: EARSHOT_OPERATOR_TOKEN and EARSHOT_ROBOT_TOKENS="r1:…,r2:…". '
            "Needed to listen beyond 127.0.0.1; given, every API and stream request needs "
            "a token (the console's files need none)."
        ),
    ] = None,
    require_tokens: Annotated[
        bool, typer.Option("--require-tokens", help="Exit 2 unless tokens are configured.")
    ] = False,
    console_dir: Annotated[
        Path | None,
        typer.Option(
            help="The built console (index.html, assets/) to serve at /. Default: "
            "EARSHOT_CONSOLE_DIR, else the repository's frontend/dist (`make console`).",
            show_default=False,
        ),
    ] = None,
    max_upload_mib: Annotated[
        int,
        typer.Option(
            min=1,
            help="Largest session bundle upload (POST /api/sessions/import), MiB; it may "
            "unpack to twice that.",
        ),
    ] = 512,
) -> None:
    """Run the control station: REST under /api, the console stream under /ws, the console at /."""
    from pydantic import ValidationError

    from earshot.station.access import AccessError, load_tokens
    from earshot.station.serve import serve as run_station
    from earshot.station.settings import StationSettings, default_console_dir
    from earshot.store import StoreError

    try:
        access = load_tokens(tokens)
    except AccessError as error:
        fail(str(error))
    if require_tokens and access is None:
        fail("--require-tokens: no tokens (pass --tokens FILE or set EARSHOT_OPERATOR_TOKEN)")
    try:
        settings = StationSettings(
            db=db,
            host=host,
            port=port,
            tokens=access,
            console_dir=console_dir or default_console_dir(),
            max_upload_bytes=max_upload_mib * 1024 * 1024,
        )
    except ValidationError as error:
        fail(str(error.errors(include_url=False)[0]["msg"]))
    try:
        run_station(settings)
    except (AccessError, StoreError) as error:
        fail(str(error))


@app.command()
def export(
    session: Annotated[str, typer.Argument(help="The session's id (as the station shows it).")],
    db: DbOption = DEFAULT_DB,
    export_format: Annotated[
        str,
        typer.Option(
            "--format",
            help="victims.json, pois.csv, sheet.pdf, map.tif, map.tfw or bundle.zip.",
        ),
    ] = "victims.json",
    out: Annotated[
        Path | None, typer.Option(help="Write it here (default: the format's name).")
    ] = None,
) -> None:
    """Write one of a stored session's exports, as the station serves it, to a file."""
    from earshot.station.bundles import export_command
    from earshot.station.errors import StationError
    from earshot.store import StoreError

    if not session.isdigit():
        fail(f"session {session!r}: a session id is a whole number (GET /api/sessions lists them)")
    target = out or Path(export_format)
    if target.is_dir() or not target.absolute().parent.is_dir():
        fail(f"{target}: cannot write the export there (not a file in an existing directory)")
    try:
        written = export_command(db, int(session), export_format, target)
    except (StationError, StoreError) as error:
        fail(str(error))
    typer.echo(f"wrote {written}")
