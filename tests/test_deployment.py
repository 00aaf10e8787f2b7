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


def dockerfile_instructions(repo_root: Path) -> list[list[str]]:
    """The Dockerfile's instructions, continuation lines joined, each split into words."""
    text = (repo_root / "backend" / "Dockerfile").read_text().replace("\\\n", " ")
    return [line.split() for line in text.splitlines() if line and not line.startswith("#")]


def test_dockerfile_copies_only_paths_that_exist(repo_root: Path) -> None:
    instructions = dockerfile_instructions(repo_root)
    stages = {words[-1] for words in instructions if words[0] == "FROM" and "AS" in words}
    copies = [words[1:-1] for words in instructions if words[0] == "COPY"]
    assert copies
    for sources in copies:
        if sources[0].startswith("--from="):
            assert sources[0].removeprefix("--from=") in stages, sources
            continue
        for source in sources:
            assert (repo_root / source).exists(), source
    assert ["ENTRYPOINT", '["earshot"]'] in instructions


def test_the_image_serves_the_console_it_builds(repo_root: Path) -> None:
    instructions = dockerfile_instructions(repo_root)
    env = dict(
        word.split("=", 1) for words in instructions if words[0] == "ENV" for word in words[1:]
    )
    console_dir = env["EARSHOT_CONSOLE_DIR"]
    assert ["COPY", "--from=console", console_dir, console_dir] in instructions
