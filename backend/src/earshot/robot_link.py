"""A robot's link to the control station: its ingest over HTTP, batch by batch.

What a robot sends (see `earshot.station.wire`): its registration with its microphone
pair, then numbered batches of poses and of observations, the numbers shared by both
and counted on from what the station has already received from this robot (its
registration says so), so that a robot that restarts goes on where it stopped. A batch
the station does not answer (it is away, the radio link is down) stays queued and is sent
again, in order, with the same number, on the next send or `flush`: the station takes a
resent batch once. A batch the station refuses (4xx) is a fault of the robot's own:
`LinkError` with the station's reason.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import httpx

from earshot.dsp.estimator import Observation
from earshot.poses import Pose
from earshot.station.wire import ObservationIn

MicPair = tuple[tuple[float, float], tuple[float, float]]


class LinkError(Exception):
    """The station refused what the robot sent, or could not be reached in time."""


@dataclass(frozen=True)
class _Batch:
    path: str
    body: dict[str, Any]


class StationLink:
    """One robot's ingest into one session of a station at `base_url`."""

    def __init__(
        self,
        base_url: str,
        session_id: int,
        robot: str,
        token: str | None = None,
        timeout_s: float = 10.0,
    ) -> None:
        """A link not yet registered: `register` first. `token` is the robot's own."""
        headers = {} if token is None else {"Authorization": f"Bearer {token}"}
        self.base_url = base_url.rstrip("/")
        self._client = httpx.Client(base_url=self.base_url, headers=headers, timeout=timeout_s)
        self._robot_path = f"/api/sessions/{session_id}/robots/{robot}"
        self._queue: collections.deque[_Batch] = collections.deque()
        self._next_seq = 0
        self.sent = 0
        """Batches the station has taken (stored, or kept waiting for poses)."""

    def close(self) -> None:
        """Close the HTTP connection (queued batches stay unsent: see `pending`)."""
        self._client.close()

    @property
    def pending(self) -> int:
        """Batches queued and not yet taken by the station."""
        return len(self._queue)

    def register(self, mics_m: MicPair, wait_s: float = 30.0) -> None:
        """Register the robot's pair, waiting up to `wait_s` for the station to answer.

        Later batches are numbered on from every batch the station has of this robot.
        """
        deadline = time.monotonic() + wait_s
        while True:
            try:
                response = self._client.put(self._robot_path, json={"mics_m": mics_m})
                break
            except httpx.TransportError as error:
                if time.monotonic() >= deadline:
                    raise LinkError(
                        f"the station at {self.base_url} did not answer in {wait_s:g} s ({error})"
                    ) from None
                time.sleep(0.5)
        robot = answer(response)
        self._next_seq = int(robot["batches"]) + int(robot["missing_batches"])

    def send_poses(self, poses: Sequence[tuple[float, Pose]]) -> bool:
        """Queue a batch of poses (robot clock, map frame) and send the queue.

        True when everything queued has been taken.
        """
        rows = [{"t_s": t, "x_m": p.x_m, "y_m": p.y_m, "yaw_rad": p.yaw_rad} for t, p in poses]
        return self._send("/poses", {"poses": rows})

    def send_observations(
        self,
        observations: Sequence[Observation],
        lag_rate_hz: float,
        speed_of_sound_m_s: float,
    ) -> bool:
        """Queue a batch of observations (lags counted at `lag_rate_hz`) and send the queue."""
        return self._send(
            "/observations",
            {
                "sample_rate_hz": lag_rate_hz,
                "speed_of_sound_m_s": speed_of_sound_m_s,
                "observations": [ObservationIn.of(o).model_dump() for o in observations],
            },
        )

    def flush(self) -> bool:
        """Send the queued batches in order; True when the station has taken them all.

        A batch it does not answer stays queued, and so do those after it.
        """
        while self._queue:
            batch = self._queue[0]
            try:
                response = self._client.post(batch.path, json=batch.body)
            except httpx.TransportError:
                return False
            answer(response)
            self._queue.popleft()
            self.sent += 1
        return True

    def _send(self, path: str, body: dict[str, Any]) -> bool:
        self._queue.append(_Batch(self._robot_path + path, {"seq": self._next_seq, **body}))
        self._next_seq += 1
        return self.flush()


def answer(response: httpx.Response) -> dict[str, Any]:
    """The station's JSON answer; LinkError with its reason when it refused."""
    if response.status_code >= 300:
        try:
            reason = response.json().get("detail", response.text)
        except ValueError:
            reason = response.text
        raise LinkError(
            f"{response.request.method} {response.request.url.path}: the station answered "
            f"{response.status_code}: {reason}"
        )
    answer: dict[str, Any] = response.json()
    return answer
