"""Live capture: a microphone pair's audio from a sound card, through PortAudio.

`sounddevice` (PortAudio's Python binding) is imported on first use, so that every other
part of Earshot works on a machine without PortAudio; `CaptureError` then says what to
install. A capture reads whole blocks with PortAudio's blocking read: each block is one
analysis window (or any number of frames), its two channels the pair's microphones in
order, its `start_s` on the robot clock. That clock counts the sound card's frames from
the first block, anchored once to the computer's clock (seconds since the Unix epoch, as
a robot's navigation stamps its poses) when that block arrives, so within the input's
latency (PortAudio's "high" latency for the device by default); the blocks are
contiguous and exactly as far apart as their samples, and a crystal specified to
±50 ppm drifts up to 0.18 s an hour from the computer's clock. A block PortAudio could
not deliver in time (the listener was slower than the sound card) is counted in
`Capture.overflows`: samples were lost before it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import ModuleType, TracebackType
from typing import Any

import numpy as np

from earshot.audio.block import Block


class CaptureError(Exception):
    """A capture that cannot start or go on: the message says what is wrong and where."""


@dataclass(frozen=True)
class InputDevice:
    """A sound card input PortAudio offers: its index, name, host API and channels."""

    index: int
    name: str
    host_api: str
    input_channels: int
    default_rate_hz: float


def portaudio() -> ModuleType:
    """The `sounddevice` module, imported now; CaptureError when PortAudio is missing."""
    try:
        import sounddevice  # type: ignore[import-untyped]  # the binding has no stubs
    except OSError as error:  # the binding loads the PortAudio library at import
        raise CaptureError(
            f"PortAudio cannot be loaded ({error}): install it (Debian: apt-get install "
            "libportaudio2; macOS: brew install portaudio)"
        ) from None
    module: ModuleType = sounddevice
    return module


def input_devices() -> list[InputDevice]:
    """Every device PortAudio can capture from (at least one input channel), by index."""
    sd = portaudio()
    host_apis = [api["name"] for api in sd.query_hostapis()]
    return [
        InputDevice(
            index=int(device["index"]),
            name=str(device["name"]),
            host_api=host_apis[int(device["hostapi"])],
            input_channels=int(device["max_input_channels"]),
            default_rate_hz=float(device["default_samplerate"]),
        )
        for device in sd.query_devices()
        if int(device["max_input_channels"]) > 0
    ]


def input_device(spec: str | None) -> InputDevice:
    """The input `spec` names: an index, a name, or a part of one name (any case).

    None is PortAudio's default input. CaptureError, listing the inputs there are, when
    it names none, or several by a part of their names.
    """
    devices = input_devices()
    if spec is None:
        default_index = int(portaudio().default.device[0])
        for device in devices:
            if device.index == default_index:
                return device
        raise CaptureError(f"there is no default input device; {_offered(devices)}")
    if spec.strip().isdigit():
        for device in devices:
            if device.index == int(spec):
                return device
        raise CaptureError(f"device {spec}: no input has that index; {_offered(devices)}")
    exact = [device for device in devices if device.name == spec]
    if exact:
        return exact[0]
    matching = [device for device in devices if spec.casefold() in device.name.casefold()]
    if len(matching) == 1:
        return matching[0]
    if not matching:
        raise CaptureError(f"device {spec!r}: no input is named so; {_offered(devices)}")
    raise CaptureError(f"device {spec!r} names several inputs; {_offered(matching)}")


def _offered(devices: list[InputDevice]) -> str:
    if not devices:
        return "PortAudio offers no input at all (is a sound card connected?)"
    listed = "; ".join(f"{d.index}: {d.name} ({d.input_channels} in)" for d in devices)
    return f"the inputs are {listed}"


class Capture:
    """Two channels of a sound card input, read in blocks of `block_frames` frames.

    `inputs` are the device's channels (from 0) that hold microphones 0 and 1. Use as a
    context manager: the stream opens on entry and closes on exit.
    """

    def __init__(
        self,
        device: InputDevice,
        rate_hz: float,
        block_frames: int,
        inputs: tuple[int, int] = (0, 1),
        latency_s: float | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        """Check the settings against the device; CaptureError for what it cannot do.

        `latency_s` is the input buffer PortAudio is asked for (its "high" latency for
        the device by default): audio the listener may fall behind by without losing any.
        """
        if inputs[0] == inputs[1]:
            raise CaptureError(f"inputs: both microphones on channel {inputs[0] + 1}")
        if min(inputs) < 0 or max(inputs) >= device.input_channels:
            raise CaptureError(
                f"inputs {inputs[0] + 1},{inputs[1] + 1}: {device.name} has channels "
                f"1 to {device.input_channels}"
            )
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise CaptureError(f"rate {rate_hz:g} Hz: a sample rate is positive")
        if latency_s is not None and not (math.isfinite(latency_s) and latency_s > 0):
            raise CaptureError(f"latency {latency_s:g} s: a latency is positive")
        if block_frames < 1:
            raise CaptureError(f"a block holds at least one frame, not {block_frames}")
        self.device = device
        self.rate_hz = rate_hz
        self.block_frames = block_frames
        self.inputs = inputs
        self.channels = max(inputs) + 1
        self.latency_s = latency_s
        self.overflows = 0
        """Blocks before which PortAudio lost samples (the listener fell behind)."""
        self.frames_read = 0
        self._clock = clock
        self._start_s: float | None = None
        self._sd = portaudio()
        try:
            self._sd.check_input_settings(
                device=device.index, channels=self.channels, dtype="float32", samplerate=rate_hz
            )
        except self._sd.PortAudioError as error:
            raise CaptureError(
                f"{device.name}: cannot capture {self.channels} channels at {rate_hz:g} Hz "
                f"({_reason(error)})"
            ) from None
        self._stream: Any = None

    def __enter__(self) -> Capture:
        """Open and start the stream."""
        try:
            self._stream = self._sd.InputStream(
                device=self.device.index,
                channels=self.channels,
                samplerate=self.rate_hz,
                dtype="float32",
                blocksize=self.block_frames,
                latency="high" if self.latency_s is None else self.latency_s,
            )
            self._stream.start()
        except self._sd.PortAudioError as error:
            self._stream = None
            raise CaptureError(f"{self.device.name}: cannot open ({_reason(error)})") from None
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        """Stop and close the stream."""
        stream, self._stream = self._stream, None
        if stream is not None:
            stream.stop()
            stream.close()

    def read(self) -> Block:
        """The next block of the pair's two channels; waits for the sound card to fill it."""
        if self._stream is None:
            raise CaptureError("the capture is not open")
        try:
            frames, overflowed = self._stream.read(self.block_frames)
        except self._sd.PortAudioError as error:
            raise CaptureError(
                f"{self.device.name}: the capture failed ({_reason(error)})"
            ) from None
        if self._start_s is None:
            # Anchored once: the first block ended about now (within the input's latency).
            self._start_s = self._clock() - self.block_frames / self.rate_hz
        if overflowed:
            self.overflows += 1
        pair = np.ascontiguousarray(frames[:, list(self.inputs)].T, dtype=np.float32)
        block = Block(pair, self.rate_hz, self._start_s + self.frames_read / self.rate_hz)
        self.frames_read += self.block_frames
        return block

    def blocks(self, seconds: float | None = None) -> Iterator[Block]:
        """Blocks one after the other: those that start within `seconds`, or until stopped."""
        while seconds is None or self.frames_read < seconds * self.rate_hz:
            yield self.read()


def _reason(error: Exception) -> str:
    """PortAudio's own words, without the binding's error-code suffix."""
    text = str(error)
    return text.split(" [PaErrorCode")[0] or type(error).__name__
