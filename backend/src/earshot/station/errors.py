"""What the station refuses, and the HTTP status each refusal answers with."""

from __future__ import annotations


class StationError(Exception):
    """A request the station refuses; `status` is its HTTP status, `str()` says why."""

    status = 400


class NotFoundError(StationError):
    """An unknown session, robot or victim."""

    status = 404


class ConflictError(StationError):
    """A request at odds with what is stored (a robot with other microphones, a batch kind)."""

    status = 409


class InvalidError(StationError):
    """A well-formed request whose values cannot be used."""

    status = 422


class TooBusyError(StationError):
    """Too much is waiting already (observation batches waiting for poses)."""

    status = 429
