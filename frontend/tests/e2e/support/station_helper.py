"""What the console's browser tests ask of the backend: the demo's truth, demo sessions.

    python station_helper.py truth
        The demo mission's victims (`earshot demo`), as JSON: [{"name", "x_m", "y_m"}].
    python station_helper.py feed BASE_URL NAME
        Drive the demo robot's whole route into a running station, as fast as it can
        compute, into a new session called NAME; prints {"session": id} as JSON.

Run with the backend's Python (backend/.venv/bin/python, or `uv run python`).
"""

from __future__ import annotations

import json
import sys
from typing import Any

from earshot.station import demo_robot


def truth() -> list[dict[str, Any]]:
    """Where the demo's victims are, in the map frame."""
    return [{"name": v.name, "x_m": v.x_m, "y_m": v.y_m} for v in demo_robot.VICTIMS]


def feed(base_url: str, name: str) -> int:
    """The demo robot's route, as fast as it computes, into a new session called `name`."""
    robot = demo_robot.DemoRobot(base_url, speed=1000.0, session_name=name)
    robot.drive(demo_robot.DEMO_SEED)
    if robot.session_id is None:
        raise SystemExit("the demo robot made no session")
    return robot.session_id


def main(argv: list[str]) -> None:
    """Run the command `argv` names (see the module's docstring)."""
    if argv[:1] == ["truth"]:
        print(json.dumps(truth()))
    elif argv[:1] == ["feed"] and len(argv) == 3:
        print(json.dumps({"session": feed(argv[1], argv[2])}))
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
