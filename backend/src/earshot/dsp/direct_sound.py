"""How much of each frame's sound, bin by bin, is new: above the steady floor and the tail.

The `phat-snr` weighting (see `dsp.gcc`) lets each time-frequency bin vote with its
share of direct sound, ξ/(1 + ξ), ξ being its power over what was there anyway: the
stationary floor and the room's reverberant tail (Valin, Michaud & Rouat 2007 weight
PHAT so for robot audition).

- The floor: a source that stops now and then (a voice between words, knocks, beeps)
  leaves, in each bin, windows where only the steady sounds remain: sensor noise, the
  robot's fan, a machine running. The minimum of a bin's window power over the last
  couple of seconds estimates that floor (Martin 2001's minimum statistics, without
  its bias correction: the weighting only asks how far above it a bin stands).
- The tail: a room returns a share of every sound heard, decaying by 60 dB over its
  reverberation time; a frame's power that is only the tail of earlier frames is not
  new sound, and its direction is the walls'. The tail is followed per bin, frame by
  frame, as Valin et al. do: tail[t] = γ · tail[t−1] + (1 − γ) · δ · new[t−1], with γ
  the decay over one hop, δ `reverberation_level` and new[t] the frame's power above
  the floor (times its margin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.signal

from earshot.dsp.diffuse_field import diffuse_cross
from earshot.dsp.spectra import ComplexArray, FrameLayout, RealArray
from earshot.params import Parameters

NOISE_FLOOR_WINDOWS = 8
"""Windows before each window that its floor is the minimum over (2 s of 0.25 s)."""

NOISE_FLOOR_LOOKAHEAD_WINDOWS = 7
"""Windows after each window that its floor is the minimum over too (1.75 s).

A robot that stops and listens for 2 s hears eight windows; each is judged against the
quietest of all eight, its last windows' calls against the first windows' quiet and the
other way round. Judged against the windows before it only, a stop's first calls are
their own floor: held out 278 of 348 sources found instead of 285, in the random rooms
79 of 162 instead of 84. The estimator holds each window back until the seven after it
are heard (`DelayEstimator.observe`), so a stream is judged alike however it is cut
into blocks, a window at a time as heard live or 32 at a time as replayed."""

NOISE_FLOOR_MARGIN = 3.0
"""A frame's bin holds new sound by how far its power exceeds this × its floor (5 dB).

The floor is the minimum of a few windows' averaged periodograms, below their mean (for
white noise over eight windows of eleven frames, the median bin's mean is 1.4 × its
minimum). A frame's power is a single periodogram, exponentially spread: steady noise
still passes 3 × its floor (2.1 × its mean) in e^−2.1, about one bin in eight, with a
small share. Margins of 4
and 5 kept more of a fan's hum out but lost voices whose frames stand only a little
above it (see `docs/accuracy.md`, the weighting)."""


class NoiseFloor:
    """Running per-bin minimum of the pair's power over the windows around each window."""

    def __init__(
        self,
        memory_windows: int = NOISE_FLOOR_WINDOWS,
        lookahead_windows: int = NOISE_FLOOR_LOOKAHEAD_WINDOWS,
    ) -> None:
        """A floor over each window and the windows around it (see `update`)."""
        self.memory_windows = memory_windows
        self.lookahead_windows = lookahead_windows
        self._recent: RealArray | None = None

    def update(self, power: RealArray, following: RealArray | None = None) -> RealArray:
        """The floors (windows, bins) of the stream's next windows, given their power.

        `following` is the power of the windows heard after them (the first
        `lookahead_windows` count): a window's floor is the minimum over it, the
        `memory_windows` before it (of earlier calls too) and the `lookahead_windows`
        after it (in `power` or `following`); the first window of a stream has none
        before it, the last none after. The windows of `power` are then remembered.
        """
        after = power[:0] if following is None else following[: self.lookahead_windows]
        earlier = 0 if self._recent is None else self._recent.shape[0]
        history = np.concatenate(
            [power[:0] if self._recent is None else self._recent, power, after]
        )
        floors: RealArray = np.empty(power.shape, dtype=np.float32)
        for window in range(power.shape[0]):
            here = earlier + window
            start = max(0, here - self.memory_windows)
            floors[window] = history[start : here + self.lookahead_windows + 1].min(axis=0)
        if power.shape[0]:
            self._recent = history[: earlier + power.shape[0]][-self.memory_windows :].copy()
        return floors


@dataclass(frozen=True)
class DirectCross:
    """Each window's cross spectrum as its bins' direct sound hears it.

    `cross` (windows, bins) sums, over the window's frames, each frame's whitened cross
    spectrum times its share of direct sound; `share` (windows,) is the mean share over
    the window's frames and bins: near 0 when nothing stood above the floor and tail.
    `frame_share` and `frame_phase` (windows, frames, bins), kept when asked for (see
    `dsp.phase_kernel`), are each frame's share and whitened cross before the sum.
    """

    cross: ComplexArray
    share: RealArray
    frame_share: RealArray | None = None
    frame_phase: ComplexArray | None = None


class DirectSound:
    """The floor and the reverberant tail of one pair's stream, kept from block to block."""

    def __init__(
        self,
        layout: FrameLayout,
        params: Parameters,
        diffuse_coherence: npt.NDArray[np.float64] | None = None,
        keep_frames: bool = False,
    ) -> None:
        """Follow a stream cut as `layout` cuts it, in a room of the parameters' reverberation.

        `diffuse_coherence` is the room's diffuse field's coherence Γ between the pair's
        microphones, per band bin (`diffuse_field.diffuse_field_coherence`), or None to
        leave the field in the phases. With `keep_frames`, each window's frames' shares
        and phases are kept beside their sum.
        """
        self.diffuse_coherence = diffuse_coherence
        self.keep_frames = keep_frames
        self.decay_per_hop = reverberation_decay_per_hop(layout, params.reverberation_time_s)
        self.level = params.reverberation_level
        self.floor = NoiseFloor()
        self._state: RealArray | None = None

    def weigh(
        self,
        frame_cross: ComplexArray,
        window_power: RealArray,
        window_cross: ComplexArray,
        following_power: RealArray | None = None,
    ) -> DirectCross:
        """The direct-sound cross spectra of the stream's next windows, from their frames'.

        `frame_cross` (windows, frames, bins) is each frame's X1·conj(X0), whose magnitude
        is the frame's pair power |X0|·|X1|; `window_power` (windows, bins) the pair's
        frame-averaged power √(S₀₀S₁₁), from which the floor is updated (with
        `following_power`, that of the windows heard after them: see `NoiseFloor`);
        `window_cross` the frames' mean cross. Given the room's
        `diffuse_coherence`, each frame's bin votes with the phase of its cross less the
        diffuse field's part of its window's (`diffuse_field.diffuse_cross`): what is
        left is the direct sound's. Its share of direct sound is still weighed on its
        whole power.
        """
        windows, per_window, bins = frame_cross.shape
        if windows == 0:  # scipy's lfilter of no frames returns a state of ones, not zi
            nothing = np.zeros((0, per_window, bins), dtype=np.float32)
            return DirectCross(
                np.zeros((0, bins), dtype=np.complex64),
                np.zeros(0, dtype=np.float32),
                nothing if self.keep_frames else None,
                nothing.astype(np.complex64) if self.keep_frames else None,
            )
        floors = self.floor.update(window_power, following_power)
        floor = NOISE_FLOOR_MARGIN * np.repeat(floors, per_window, axis=0)
        magnitude = np.abs(frame_cross)
        power = magnitude.reshape(windows * per_window, bins)
        new = np.maximum(power - floor, 0.0)
        gamma = self.decay_per_hop
        # tail[t] = γ·tail[t−1] + (1 − γ)·δ·new[t−1]: a one-pole filter of the new power,
        # delayed by a frame; its state carries the tail into the next block.
        state = np.zeros((1, bins)) if self._state is None else self._state
        tail, self._state = scipy.signal.lfilter(
            [0.0, (1.0 - gamma) * self.level], [1.0, -gamma], new, axis=0, zi=state
        )
        above = power / np.maximum(floor + tail, 1e-30)
        snr = np.maximum(above - 1.0, 0.0)
        share = (snr / (1.0 + snr)).reshape(windows, per_window, bins)
        phased, phased_magnitude = frame_cross, magnitude
        if self.diffuse_coherence is not None:
            diffuse = diffuse_cross(window_cross, window_power, self.diffuse_coherence)
            phased = frame_cross - diffuse[:, np.newaxis, :]
            phased_magnitude = np.abs(phased)
        whitened = phased / np.maximum(phased_magnitude, 1e-20)
        direct: ComplexArray = (share * whitened).sum(axis=1).astype(np.complex64)
        mean_share: RealArray = share.mean(axis=(1, 2)).astype(np.float32)
        if not self.keep_frames:
            return DirectCross(direct, mean_share)
        return DirectCross(
            direct, mean_share, share.astype(np.float32), whitened.astype(np.complex64)
        )


def reverberation_decay_per_hop(layout: FrameLayout, reverberation_time_s: float) -> float:
    """γ: how much of a bin's reverberant power is left one hop later (60 dB per RT60)."""
    return math.pow(10.0, -6.0 * (layout.hop / layout.sample_rate_hz) / reverberation_time_s)
