"""`earshot score`: a real replay's export against a truth file, and bad inputs."""

import json
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]

EXAMPLE_TRUTH = {
    "format": "earshot-truth/1",
    "scenario": "example",
    "tier": "example",
    "sources": [
        {"id": "v1", "kind": "voice", "x_m": 5.2, "y_m": 3.9, "level_dbfs": -30.0},
        {"id": "v2", "kind": "knocking", "x_m": 1.0, "y_m": 1.0, "level_dbfs": -30.0},
    ],
    "robots": [],
}


@pytest.fixture
def replayed(run_earshot: RunEarshot, example_bundle: Path, tmp_path: Path) -> Path:
    """The example bundle replayed with the defaults: its export."""
    export = tmp_path / "victims.json"
    result = run_earshot("replay", example_bundle, "--export", export)
    assert result.returncode == 0, result.stderr
    return export


def test_the_example_replay_finds_its_source_and_misses_the_one_it_never_heard(
    run_earshot: RunEarshot, replayed: Path, tmp_path: Path
) -> None:
    truth = tmp_path / "truth.json"
    truth.write_text(json.dumps(EXAMPLE_TRUTH))
    result = run_earshot("score", replayed, truth)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("found   v1 (voice) at (5.20, 3.90): candidate ")
    assert lines[1] == "missed  v2 (knocking) at (1.00, 1.00): no candidate within 0.75 m"
    assert lines[-1].startswith("1 of 2 sources found by 1 candidate: recall 0.50, precision 1.00")

    as_json = run_earshot("score", replayed, truth, "--json")
    assert as_json.returncode == 0, as_json.stderr
    document = json.loads(as_json.stdout)
    assert (document["found"], document["candidates"]) == (1, 1)
    assert document["recall"] == 0.5
    assert document["sources"][0]["error_m"] < 0.3
    assert document["sources"][1]["victim_id"] is None
    assert document["false_candidates"] == []

    # Within a 1 mm radius the candidate finds nothing and is a false one.
    tight = json.loads(
        run_earshot("score", replayed, truth, "--json", "--radius-m", "0.001").stdout
    )
    assert tight["found"] == 0
    assert [f["victim_id"] for f in tight["false_candidates"]] == [
        document["sources"][0]["victim_id"]
    ]


def test_bad_inputs_exit_2_naming_the_file_and_what_is_wrong(
    run_earshot: RunEarshot, replayed: Path, tmp_path: Path
) -> None:
    truth = tmp_path / "truth.json"
    truth.write_text(json.dumps(EXAMPLE_TRUTH))
    not_json = tmp_path / "broken.json"
    not_json.write_text("{ not json")
    wrong_kind = tmp_path / "kind.json"
    wrong_kind.write_text(json.dumps({**EXAMPLE_TRUTH, "sources": [{"id": "x", "kind": "siren"}]}))
    cases = [
        ((tmp_path / "missing.json", truth), ["missing.json", "cannot read"]),
        ((not_json, truth), ["broken.json", "not an earshot-victims/1 export"]),
        ((truth, truth), ["truth.json", "not an earshot-victims/1 export"]),
        ((replayed, replayed), ["victims.json", "not an earshot-truth/1 truth file"]),
        ((replayed, wrong_kind), ["kind.json", "sources.0.kind"]),
    ]
    for (victims, truth_file), expected in cases:
        result = run_earshot("score", victims, truth_file)
        assert result.returncode == 2, (victims, truth_file, result.stdout)
        assert len(result.stderr.strip().splitlines()) == 1
        assert all(text in result.stderr for text in expected), result.stderr
        assert result.stdout == ""
    for radius in ("0", "-1", "nan"):
        result = run_earshot("score", replayed, truth, "--radius-m", radius)
        assert result.returncode == 2
        assert "positive distance" in result.stderr
