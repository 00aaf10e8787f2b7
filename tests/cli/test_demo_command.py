import json
import math
import re
import subprocess
from collections.abc import Callable
from pathlib import Path

from earshot.sim.demo_mission import STOPS, VICTIM_M

RunEarshot = Callable[..., subprocess.CompletedProcess[str]]


def test_demo_hears_the_victim_from_every_stop_and_maps_it(
    run_earshot: RunEarshot, tmp_path: Path
) -> None:
    out = tmp_path / "demo-bundle"
    result = run_earshot("demo", "--offline", "--out", out)
    assert result.returncode == 0, result.stderr
    assert result.stdout.count(".wav") == len(STOPS)
    match = re.search(r"candidate 1 at x = ([-\d.]+) m, y = ([-\d.]+) m", result.stdout)
    assert match, result.stdout
    x_m, y_m = float(match[1]), float(match[2])
    assert math.hypot(x_m - VICTIM_M[0], y_m - VICTIM_M[1]) < 0.3
    index = json.loads((out / "session.json").read_text())
    assert index["format"] == "earshot-session/1"


def test_demo_refuses_to_overwrite_a_bundle(run_earshot: RunEarshot, tmp_path: Path) -> None:
    (tmp_path / "session.json").write_text("{}")
    result = run_earshot("demo", "--out", tmp_path)
    assert result.returncode == 2
    assert "already holds a session bundle" in result.stderr
