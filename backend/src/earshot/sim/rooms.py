"""Reverberant rooms: a shoebox's impulse responses by the image-source method.

pyroomacoustics renders the room in 3-D, with its floor and ceiling: microphones and
sources sit at their own heights above the floor (a robot's pair, a lying victim), and
floor and ceiling reflect. Every surface absorbs alike.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from types import ModuleType

import numpy as np
import numpy.typing as npt

from earshot.sim.propagation import ImpulseResponse, Point3
from earshot.sim.scenario import LISTENING_HEIGHT_M

FloatArray = npt.NDArray[np.float64]

MICS_PER_ROOM = 16
"""Microphones rendered together, sharing one image-source computation."""

DECAY_TOLERANCE = 0.05
"""The calibrated room's measured RT60 is within this fraction of the one asked for."""

CALIBRATION_ROUNDS = 4
MAX_ABSORPTION = 0.99


class RoomError(ValueError):
    """A room that cannot have the reverberation asked for, or cannot be rendered here."""


@dataclass(frozen=True)
class ReverberantRoom:
    """A shoebox room from (0, 0, 0) to `size_m` whose six surfaces absorb `absorption`.

    `absorption` is the fraction of energy each reflection takes away, `max_order` the
    highest reflection order rendered. Make one with `reverberant_room`.
    """

    size_m: tuple[float, float, float]
    rt60_s: float
    absorption: float
    max_order: int
    sample_rate_hz: int
    speed_of_sound_m_s: float

    def responses(self, source_m: Point3, mic_positions_m: FloatArray) -> list[ImpulseResponse]:
        """Impulse responses from a source to (n, 3) microphone positions (x, y, height).

        Sample 0 is the moment of emission; the direct path has gain 1/r, like the free
        field's, so a source's level means the same in both.
        """
        pra = _pyroomacoustics()
        early = pra.constants.get("frac_delay_length") // 2
        mics = np.asarray(mic_positions_m, dtype=np.float64).reshape(-1, 3)
        responses: list[ImpulseResponse] = []
        for first in range(0, mics.shape[0], MICS_PER_ROOM):
            batch = mics[first : first + MICS_PER_ROOM]
            responses += [
                ImpulseResponse(rir[early:]) for rir in self._render(pra, source_m, batch)
            ]
        return responses

    def _render(self, pra: ModuleType, source_m: Point3, mics_m: FloatArray) -> list[FloatArray]:
        """Render the impulse responses to each microphone; they start a little early."""
        room = pra.ShoeBox(
            list(self.size_m),
            fs=self.sample_rate_hz,
            materials=pra.Material(self.absorption),
            max_order=self.max_order,
        )
        room.set_sound_speed(self.speed_of_sound_m_s)
        room.add_source(list(source_m))
        room.add_microphone_array(mics_m.T)
        room.compute_rir()
        return [np.asarray(room.rir[mic][0], dtype=np.float64) for mic in range(mics_m.shape[0])]


def reverberant_room(
    size_xy_m: tuple[float, float],
    height_m: float,
    rt60_s: float,
    sample_rate_hz: int,
    speed_of_sound_m_s: float,
) -> ReverberantRoom:
    """Make a shoebox room whose impulse responses decay by 60 dB in `rt60_s`.

    Sabine's formula (`pra.inverse_sabine`) gives the first absorption and the
    reflection order. A specular shoebox decays more slowly than Sabine's diffuse room
    (waves running parallel to the floor meet few walls), so the absorption is raised
    until the decay of a probe impulse response (`decay_time_s`, source and microphone
    across the room) is within `DECAY_TOLERANCE` of `rt60_s`. Raises `RoomError` when
    the room is too large (or too absorbent already) for so short a time.
    """
    pra = _pyroomacoustics()
    size_m = (size_xy_m[0], size_xy_m[1], height_m)
    name = f"a {size_m[0]:g} x {size_m[1]:g} x {size_m[2]:g} m room"
    try:
        absorption, max_order = pra.inverse_sabine(rt60_s, list(size_m), c=speed_of_sound_m_s)
    except ValueError as error:
        raise RoomError(f"{name} cannot reverberate for as little as {rt60_s:g} s") from error
    source_m = (0.3 * size_m[0], 0.4 * size_m[1], LISTENING_HEIGHT_M)
    probe_mic_m = np.array([[0.7 * size_m[0], 0.65 * size_m[1], LISTENING_HEIGHT_M]])
    for _ in range(CALIBRATION_ROUNDS):
        room = ReverberantRoom(
            size_m, rt60_s, float(absorption), int(max_order), sample_rate_hz, speed_of_sound_m_s
        )
        probe = room.responses(source_m, probe_mic_m)[0]
        ratio = decay_time_s(probe.samples, sample_rate_hz) / rt60_s
        if abs(ratio - 1.0) <= DECAY_TOLERANCE:
            break
        absorption = 1.0 - math.exp(math.log1p(-absorption) * ratio)
        if absorption > MAX_ABSORPTION:
            raise RoomError(f"{name} cannot reverberate for as little as {rt60_s:g} s")
    return room


def decay_time_s(impulse_response: npt.ArrayLike, sample_rate_hz: float) -> float:
    """Estimate an impulse response's RT60 by Schroeder's backward integration (T20).

    The energy decay curve is the backward-integrated squared response, in dB; a line
    fitted to it from -5 dB to -25 dB is extrapolated to a 60 dB decay.
    """
    energy = np.cumsum(np.asarray(impulse_response, dtype=np.float64)[::-1] ** 2)[::-1]
    if energy.size == 0 or energy[0] <= 0:
        raise ValueError("the impulse response is silent: it has no decay")
    decay_db = 10.0 * np.log10(np.maximum(energy / energy[0], 1e-300))
    first, last = int(np.argmax(decay_db <= -5.0)), int(np.argmax(decay_db <= -25.0))
    if last <= first + 1:
        raise ValueError("the impulse response never decays by 25 dB")
    t_s = np.arange(first, last) / sample_rate_hz
    slope_db_s = float(np.polyfit(t_s, decay_db[first:last], 1)[0])
    return -60.0 / slope_db_s


def _pyroomacoustics() -> ModuleType:
    """Import pyroomacoustics (the `rooms` extra), or say how to install it."""
    try:
        return importlib.import_module("pyroomacoustics")
    except ImportError as error:
        raise RoomError(
            "reverberant rooms need pyroomacoustics, which is not installed: "
            "install earshot's `rooms` extra (uv sync --extra rooms), or set rt60_s to 0"
        ) from error
