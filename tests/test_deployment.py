"""What can be checked of the deployment files without a Docker engine."""

import subprocess
import sys
from pathlib import Path

import yaml

EARSHOT = Path(sys.executable).with_name("earshot")


def test_compose_file_parses_and_builds_from_files_that_exist(repo_root: Path) -> None:
    compose = yaml.safe_load((repo_root / "docker-compose.yml").read_text())
    assert set(compose) <= {"services", "volumes", "networks"}
    for name, service in compose["services"].items():
        build = service["build"]
        context = repo_root / build["context"]
        assert (context / build["dockerfile"]).is_file(), name


def test_compose_commands_are_earshot_commands(repo_root: Path) -> None:
    compose = yaml.safe_load((repo_root / "docker-compose.yml").read_text())
    listed = subprocess.run(
        [str(EARSHOT), "--help"], capture_output=True, text=True, check=True
    ).stdout
    for service in compose["services"].values():
        command = service["command"]
        assert command[0] in listed
        help_result = subprocess.run(
            [str(EARSHOT), *command[:1], "--help"], capture_output=True, text=True, check=False
        )
        assert help_result.returncode == 0, help_result.stderr


def test_dockerfile_copies_only_paths_that_exist(repo_root: Path) -> None:
    dockerfile = (repo_root / "backend" / "Dockerfile").read_text().splitlines()
    copies = [line.split()[1:-1] for line in dockerfile if line.startswith("COPY ")]
    assert copies
    for sources in copies:
        for source in sources:
            assert (repo_root / source).exists(), source
    assert any(line.startswith('ENTRYPOINT ["earshot"]') for line in dockerfile)
