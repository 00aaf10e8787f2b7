"""Run the real `earshot` console script, as a user would."""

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

    def run(*args: str | Path) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(EARSHOT), *map(str, args)],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
            check=False,
        )

    return run
