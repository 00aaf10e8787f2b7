"""The LADAR map a robot would have built of a simulated arena: its walls, what is inside."""

from __future__ import annotations

import numpy as np

from earshot.maps import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from earshot.sim.scenario import Room, distance_to_segment_m

MAP_RESOLUTION_M = 0.05
"""5 cm cells: the map resolution Kenn & Pfeil found best."""

WALL_THICKNESS_M = 0.10
"""How thick walls are drawn: cells whose centre is within half of this of a wall are occupied."""

MAP_MARGIN_M = 0.5
"""Unknown border drawn around the room, as a LADAR never sees behind the outer walls."""


def arena_map(room: Room) -> OccupancyMap:
    """Rasterise a room into a trinary occupancy map at `MAP_RESOLUTION_M`.

    The outer walls (the room's rectangle, from (0, 0) to its size) and every interior
    wall are occupied, `WALL_THICKNESS_M` thick; the rest of the inside is free and the
    `MAP_MARGIN_M` border outside the room unknown. The map's origin is the lower-left
    corner of the margin.
    """
    size_x_m, size_y_m = room.size_m
    columns = round((size_x_m + 2 * MAP_MARGIN_M) / MAP_RESOLUTION_M)
    rows = round((size_y_m + 2 * MAP_MARGIN_M) / MAP_RESOLUTION_M)
    centres_x_m = -MAP_MARGIN_M + (np.arange(columns) + 0.5) * MAP_RESOLUTION_M
    centres_y_m = -MAP_MARGIN_M + (np.arange(rows) + 0.5) * MAP_RESOLUTION_M
    x_m, y_m = np.meshgrid(centres_x_m, centres_y_m)
    inside = (x_m > 0) & (x_m < size_x_m) & (y_m > 0) & (y_m < size_y_m)
    corners = [(0.0, 0.0), (size_x_m, 0.0), (size_x_m, size_y_m), (0.0, size_y_m)]
    segments = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    segments += [(wall.from_m, wall.to_m) for wall in room.walls]
    wall = np.zeros(x_m.shape, dtype=bool)
    for start_m, end_m in segments:
        wall |= distance_to_segment_m(x_m, y_m, start_m, end_m) <= WALL_THICKNESS_M / 2
    occupancy = np.full(x_m.shape, UNKNOWN, dtype=np.int8)
    occupancy[inside] = FREE
    occupancy[wall] = OCCUPIED
    return OccupancyMap(occupancy, MAP_RESOLUTION_M, (-MAP_MARGIN_M, -MAP_MARGIN_M, 0.0))
