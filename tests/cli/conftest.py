"""Run the real `earshot` console script, as a user would."""

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

EARSHOT = Path(sys.executable).with_name("earshot")

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]


@pytest.fixture
def run_earshot(tmp_path: Path) -> RunEarshot:
    """Run `earshot ARGS...` in a scratch directory; returns the finished process."""

    def run(
        *args: str | Path | float,
        env: dict[str, str] | None = None,
        stdin: str | None = None,
    ) -> subprocess.CompletedProcess[str]:
        """`env` is added to the environment, `stdin` fed to the command."""
        return subprocess.run(
            [str(EARSHOT), *map(str, args)],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
            env=None if env is None else {**os.environ, **env},
            input=stdin,
            check=False,
        )

    return run
