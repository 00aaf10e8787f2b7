"""Robots and their ingest: registration, pose batches, observation batches."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from fastapi import APIRouter, Path, Response

from earshot.dsp.estimator import Observation
from earshot.dsp.peaks import Peak
from earshot.poses import PoseTable
from earshot.station.errors import InvalidError
from earshot.station.routes.common import SessionDep, StationDep
from earshot.station.wire import (
    BatchReceipt,
    ObservationBatch,
    PoseBatch,
    RobotList,
    RobotOut,
    RobotRegistration,
)

router = APIRouter(prefix="/api/sessions/{sid}/robots", tags=["robots"])

RobotId = Annotated[
    str, Path(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$", description="Robot id.")
]


@router.get("")
def list_robots(live: SessionDep) -> RobotList:
    """Every robot: batches received, missing numbers, waiting batches, latest pose."""
    return RobotList(robots=live.robots())


@router.put("/{rid}")
def register_robot(rid: RobotId, body: RobotRegistration, live: SessionDep) -> RobotOut:
    """Register a robot with its microphones (again with the same ones changes nothing)."""
    return live.register_robot(rid, body.mics_m)


@router.post("/{rid}/poses")
def add_poses(rid: RobotId, body: PoseBatch, live: SessionDep, station: StationDep) -> BatchReceipt:
    """A batch of poses (robot clock, map frame); a resent batch is answered `duplicate`."""
    _check_size(len(body.poses), station.settings.max_batch_items)
    columns = np.array([(p.t_s, p.x_m, p.y_m, p.yaw_rad) for p in body.poses], dtype=np.float64)
    try:
        poses = PoseTable(columns[:, 0], columns[:, 1], columns[:, 2], columns[:, 3])
    except ValueError as error:
        raise InvalidError(f"poses: {error}") from None
    return live.add_poses(rid, body.seq, poses)


@router.post("/{rid}/observations")
def add_observations(
    rid: RobotId, body: ObservationBatch, live: SessionDep, station: StationDep, response: Response
) -> BatchReceipt:
    """A batch of observations, joined with the robot's poses into stored measurements.

    202 with `waiting: true` when the robot's poses do not reach the batch yet: it is kept
    in the store (`stored: true`, the robot may drop it) and becomes measurements when a
    pose batch reaches its last window.
    """
    _check_size(len(body.observations), station.settings.max_batch_items)
    rate_hz = body.sample_rate_hz
    observations = [
        Observation(
            t_s=o.t_s,
            duration_s=o.duration_s,
            energy_dbfs=o.energy_dbfs,
            evidence=np.array(o.evidence, dtype=np.float32),
            noise_deviation=o.noise_deviation,
            peaks=tuple(Peak(p.lag_samples, p.lag_samples / rate_hz, p.score) for p in o.peaks),
        )
        for o in body.observations
    ]
    receipt = live.add_observations(rid, body.seq, rate_hz, body.speed_of_sound_m_s, observations)
    if receipt.waiting:
        response.status_code = 202
    return receipt


def _check_size(items: int, most: int) -> None:
    if items > most:
        raise InvalidError(f"a batch holds at most {most} items, this one {items}")
