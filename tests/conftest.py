"""Fixtures shared by every test: where the repository is, and the example bundle."""

from pathlib import Path

import pytest

from earshot.audio.bundle import open_bundle
from earshot.export.victims import Victim
from earshot.params import Parameters
from earshot.replay import replay_bundle


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository's top directory."""
    return Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def example_bundle(repo_root: Path) -> Path:
    """The spec's example session bundle, as copied into tests/fixtures (do not modify it)."""
    return repo_root / "tests" / "fixtures" / "example-bundle"


@pytest.fixture(scope="session")
def example_victims(example_bundle: Path) -> list[Victim]:
    """The example bundle's victims, replayed with the default parameters."""
    return replay_bundle(open_bundle(example_bundle), Parameters()).victims
