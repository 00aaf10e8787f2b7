"""Candidates are found without the session's lock: ingest goes on while they are.

The session runs in the test's process on a real store; a refresh is held inside the real
`find_regions` (a profile hook on the refreshing thread: nothing is replaced), so that the
test decides what happens while the candidates are being found.
"""

import functools
import math
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
import pytest
from station_harness import SOURCE_M, RecordedRobot

from earshot.audio.bundle import open_bundle
from earshot.fusion.candidates import find_regions
from earshot.params import Parameters
from earshot.poses import PoseTable
from earshot.replay import replay
from earshot.station.ladar import read_upload
from earshot.station.live import LiveSession
from earshot.station.settings import StationSettings
from earshot.station.station import Station as StationService
from earshot.store import SessionSettings

BATCH = 4


class FindingRegions:
    """Holds a thread inside `find_regions` until released; counts the calls it saw."""

    def __init__(self) -> None:
        self.entered = threading.Event()
        self.release = threading.Event()
        self.calls = 0
        self.hold = True

    def _profile(self, frame: FrameType, event: str, _arg: Any) -> None:
        if event == "call" and frame.f_code is find_regions.__code__:
            self.calls += 1
            self.entered.set()
            if self.hold:
                self.release.wait(timeout=30.0)

    def run(self, work: Callable[[], object]) -> None:
        """Do `work` on this thread, watched."""
        sys.setprofile(self._profile)
        try:
            work()
        finally:
            sys.setprofile(None)

    def background(self, work: Callable[[], object]) -> threading.Thread:
        """Start `work` on a thread of its own and wait until it is inside `find_regions`."""
        thread = threading.Thread(target=self.run, args=(work,), daemon=True)
        thread.start()
        assert self.entered.wait(timeout=10.0), "the refresh never reached find_regions"
        return thread


def finished(work: Callable[[], object], timeout_s: float = 5.0) -> bool:
    """Whether `work`, run on a thread of its own, ends within `timeout_s`."""
    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    thread.join(timeout_s)
    return not thread.is_alive()


@pytest.fixture
def session(
    tmp_path: Path, example_robot: RecordedRobot, example_bundle: Path
) -> Iterator[tuple[StationService, LiveSession]]:
    """A session on the example's map with its robot's poses; the worker refreshes rarely."""
    service = StationService(StationSettings(db=tmp_path / "earshot.db", candidate_refresh_s=10.0))
    live = service.create_session("refresh", SessionSettings())
    yaml_text = (example_bundle / "map.yaml").read_text()
    pixels = (example_bundle / "map.pgm").read_bytes()
    name, occupancy = read_upload(yaml_text, pixels)
    live.load_map(yaml_text, name, pixels, occupancy)
    live.register_robot(example_robot.id, example_robot.mics_m)
    rows = np.array([[p["t_s"], p["x_m"], p["y_m"], p["yaw_rad"]] for p in example_robot.poses])
    live.add_poses(example_robot.id, 0, PoseTable(*rows.T))
    wait_fused(live)
    yield service, live
    service.close()


def wait_fused(live: LiveSession, timeout_s: float = 20.0) -> None:
    """Wait until the session's map shows every requested change."""
    deadline = time.monotonic() + timeout_s
    while (state := live.info().fusion).fused_generation != state.parameters_generation:
        assert time.monotonic() < deadline, f"the map was not re-fused in {timeout_s} s"
        time.sleep(0.02)


def batches(live: LiveSession, robot: RecordedRobot) -> list[Callable[[], object]]:
    """The robot's observation batches in order, each as a call that ingests it."""
    return [
        functools.partial(
            live.add_observations,
            robot.id,
            seq,
            robot.sample_rate_hz,
            robot.speed_of_sound_m_s,
            robot.observations[start : start + BATCH],
        )
        for seq, start in enumerate(range(0, len(robot.observations), BATCH), start=1)
    ]


def test_ingest_goes_on_while_the_candidates_are_found(
    session: tuple[StationService, LiveSession], example_robot: RecordedRobot
) -> None:
    _, live = session
    *early, changed, later, last = batches(live, example_robot)
    for ingest in early:
        ingest()
    (victim,) = live.victims()
    assert math.hypot(victim.x_m - SOURCE_M[0], victim.y_m - SOURCE_M[1]) <= 0.3
    changed()  # the map changed: the next refresh finds its candidates again

    finding = FindingRegions()
    refresh = finding.background(live.refresh_candidates)
    try:
        assert finished(later), "an ingest waited for the candidates being found"
        assert finished(live.info)
    finally:
        finding.release.set()
        refresh.join(timeout=10.0)
    assert not refresh.is_alive()

    # The regions found before `later` came are listed; the map changed since, so asking
    # for the victims finds them again, and asking again does not.
    asking = FindingRegions()
    asking.hold = False
    asking.run(live.victims)
    assert asking.calls == 1
    asking.run(live.victims)
    assert asking.calls == 1
    assert finished(last)


def test_candidates_found_before_a_refuse_are_dropped(
    session: tuple[StationService, LiveSession], example_robot: RecordedRobot
) -> None:
    service, live = session
    *early, later = batches(live, example_robot)
    for ingest in early:
        ingest()
    (victim,) = live.victims()
    later()  # the map changed: the next refresh finds its candidates again

    finding = FindingRegions()
    refresh = finding.background(live.refresh_candidates)
    try:
        # Four poses cannot pass a five-pose touch filter: the re-fused map has no victim.
        live.change_parameters(Parameters(touch_min=5), "alice")
        wait_fused(live)
    finally:
        finding.release.set()
        refresh.join(timeout=10.0)
    assert not refresh.is_alive()
    assert live.victims() == []
    published = service.store.published_candidates(live.id)
    assert [(p.victim_id, p.listed) for p in published] == [(victim.id, False)]


def test_a_candidate_threshold_keeps_the_map_and_finds_its_candidates_again(
    session: tuple[StationService, LiveSession],
    example_robot: RecordedRobot,
    example_bundle: Path,
) -> None:
    _, live = session
    for ingest in batches(live, example_robot):
        ingest()
    (victim,) = live.victims()
    maps = live.info().fusion.maps_fused
    # Four poses cannot pass a five-pose touch filter: no victim, on the same map.
    live.change_parameters(Parameters(touch_min=5), "alice")
    wait_fused(live)
    assert live.victims() == []
    assert live.info().fusion.maps_fused == maps
    # The candidates of the kept map are the ones a replay with these parameters finds.
    tuned = Parameters(candidate_position="centroid", corroboration_share_min=0.5)
    live.change_parameters(tuned, "alice")
    wait_fused(live)
    (again,) = live.victims()
    (expected,) = replay(open_bundle(example_bundle), tuned).candidates
    assert (again.x_m, again.y_m) == (round(expected.region.x_m, 4), round(expected.region.y_m, 4))
    assert (again.x_m, again.y_m) != (victim.x_m, victim.y_m)  # placed by the centroid now
    assert live.info().fusion.maps_fused == maps
    # A parameter the cells depend on fuses the whole log again.
    live.change_parameters(tuned.model_copy(update={"hit_probability": 0.75}), "alice")
    wait_fused(live)
    assert live.info().fusion.maps_fused == maps + 1
    (victim,) = live.victims()
    assert math.hypot(victim.x_m - SOURCE_M[0], victim.y_m - SOURCE_M[1]) <= 0.3
