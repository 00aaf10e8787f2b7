"""Fixtures for the export tests: victims, an export holding them, and a map picture."""

from collections.abc import Callable

import numpy as np
import pytest

from earshot.export.picture import MapPicture, SoundHeat
from earshot.export.victims import SignsOfLife, Victim, VictimExport, VictimStatus
from earshot.fusion.grid import GridGeometry
from earshot.maps import FREE, OCCUPIED, UNKNOWN, OccupancyMap

MakeVictim = Callable[..., Victim]

LADAR_ORIGIN_M = (-1.0, -0.5, 0.0)
LADAR_RESOLUTION_M = 0.05
LADAR_SHAPE = (160, 200)
"""A 10 m × 8 m arena: x from -1 to 9 m, y from -0.5 to 7.5 m."""


@pytest.fixture
def make_victim() -> MakeVictim:
    def make(
        victim_id: int,
        status: VictimStatus = "confirmed",
        x_m: float = 5.0,
        y_m: float = 4.0,
        **fields: object,
    ) -> Victim:
        values: dict[str, object] = {
            "id": victim_id,
            "status": status,
            "x_m": x_m,
            "y_m": y_m,
            "confidence": 0.9,
            "covariance_m2": ((0.01, 0.0), (0.0, 0.01)),
            "area_m2": 0.1,
            "observations": 12,
            "robots": ["r1", "r2"],
            "first_heard_s": 12.4,
            "last_heard_s": 80.0,
            "signs_of_life": SignsOfLife(sound=True, heat=False),
            "notes": "",
        }
        values.update(fields)
        return Victim.model_validate(values)

    return make


@pytest.fixture
def make_export() -> Callable[[list[Victim]], VictimExport]:
    def make(victims: list[Victim]) -> VictimExport:
        return VictimExport(
            session="arena-run-3",
            generated_at="2026-12-14T10:21:07Z",
            parameters={"cell_m": 0.1},
            victims=victims,
        )

    return make


@pytest.fixture
def arena() -> OccupancyMap:
    """Walls round a free floor, unknown outside them, one inner wall at x = 4 m."""
    occupancy = np.full(LADAR_SHAPE, UNKNOWN, dtype=np.int8)
    occupancy[10:150, 10:190] = FREE
    occupancy[10:12, 10:190] = occupancy[148:150, 10:190] = OCCUPIED
    occupancy[10:150, 10:12] = occupancy[10:150, 188:190] = OCCUPIED
    occupancy[10:100, 100:102] = OCCUPIED
    return OccupancyMap(occupancy, LADAR_RESOLUTION_M, LADAR_ORIGIN_M)


@pytest.fixture
def heat() -> SoundHeat:
    """A 0.1 m sound grid over the arena: a source at (5.2, 3.9), silence round (2, 2)."""
    grid = GridGeometry(-1.0, -0.5, 0.1, 100, 80)
    ys, xs = np.meshgrid(grid.centers_y_m(), grid.centers_x_m(), indexing="ij")
    heard = np.exp(-((xs - 5.2) ** 2 + (ys - 3.9) ** 2) / 0.3)
    silent = np.exp(-((xs - 2.0) ** 2 + (ys - 2.0) ** 2) / 2.0)
    return SoundHeat(grid, (heard - silent).astype(np.float32))


@pytest.fixture
def picture(arena: OccupancyMap, heat: SoundHeat) -> MapPicture:
    return MapPicture(arena, heat)
