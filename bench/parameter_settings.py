"""The ``--set NAME=VALUE`` option the benchmarks take, as `earshot replay --set` does."""

from __future__ import annotations

import argparse

from earshot.params import ParameterError, Parameters, with_overrides


def add_settings_option(parser: argparse.ArgumentParser, example: str = "") -> None:
    """Add the repeatable ``--set NAME=VALUE`` option (into ``args.settings``)."""
    parser.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter for every model (repeatable), as `earshot replay --set` takes it"
        + (f", e.g. {example}" if example else ""),
    )


def checked_settings(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list[str]:
    """The settings given, or the parser's error (exit 2) naming what is valid."""
    settings: list[str] = args.settings
    try:
        with_overrides(Parameters(), settings)
    except ParameterError as error:
        parser.error(str(error))
    return settings
