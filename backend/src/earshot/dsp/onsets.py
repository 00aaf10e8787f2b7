"""Onsets: the first milliseconds of a sound, before the room's echoes reach the pair.

In a room, a sound that lasts (a beep, a note) soon reaches the microphones by every
wall as well as directly, and at a source a few metres off the echoes carry most of
its power: a tone's steady phase between the microphones is the room's, not the
direction's. Only where the sound begins does the direct path arrive alone: the walls'
echoes follow it by a few milliseconds (the floor's, which comes from the same
direction, sooner). Listeners localise by those first milliseconds (the precedence
effect: Wallach, Newman & Rosenzweig 1949; Zurek 1987), and so can a pair
(Huang, Ohnishi & Sugie 1995 place sources by their onsets in reverberant rooms).

So each window is cut again into frames of `ONSET_FRAME_S`, `ONSET_HOP_S` apart, and
each frame's bin votes for its phase by how far its power has risen within the last
`ONSET_MEMORY_S`: a bin whose power is `ONSET_RISE` times the highest it had over that
time votes with 1 − `ONSET_RISE` × that highest / its power (0 for no such rise).
A steady sound, its echoes, and a tail that decays, never rise so. The votes, whitened
and summed per bin, are the window's onset cross spectrum (`onset_cross`).

A tone is where the room turns the phase most: it has one frequency, so no other bins
outvote its echoes, and its steady phase is the room's standing field. Where a window's
onset votes hold a tone's onset (`tone_onset`), the estimator phases the tone's bins by
the onset's delay while the tone lasts (`onset_phased`): the Franssen effect, by which a
listener in a room hears a tone where it began.

Measured offline on the random rooms' reverberant beepers (RT60 0.3–0.8 s, 35 stops
heard within D): the phase of the first 3 ms of a beep lies within 0.5 rad of the
direct path's in 77 % of its onsets, against 15 % for its steady tone. The onset votes
of a stop put a peak within 1.5 lags of the beeper's lag or of one of its aliases in 34
of the 35 stops; the stop's plain PHAT correlation does so in 7. In free fields both
do in all 16 stops.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
import scipy.fft

from earshot.compiled import compiled
from earshot.dsp.peaks import PeakFinder, evidence_peaks
from earshot.dsp.spectra import (
    ComplexArray,
    FrameLayout,
    RealArray,
    WindowSpectra,
    hann_band_spectra,
)
from earshot.params import Parameters

ONSET_FRAME_S = 0.004
"""An onset frame: 4 ms, shorter than the time a wall's echo takes to follow the direct
sound (a wall a metre beyond the source or the pair delays it by 6 ms)."""

ONSET_HOP_S = 0.001
"""Onset frames start 1 ms apart: an onset is seen rising in the first frames that hold it."""

ONSET_MEMORY_S = 0.02
"""A bin's power is judged against the highest it had over the last 20 ms."""

ONSET_RISE = 4.0
"""A bin votes when its power has risen above 4 times (6 dB) its highest of the memory."""


class OnsetLayout:
    """How the onset frames cut a window, and which of their bins lie in the band."""

    def __init__(self, layout: FrameLayout, params: Parameters) -> None:
        """Onset frames of the windows of `layout`, over the parameters' band."""
        rate_hz = layout.sample_rate_hz
        self.window_frames = layout.window_frames
        self.frame_len = min(
            scipy.fft.next_fast_len(max(8, round(ONSET_FRAME_S * rate_hz))), layout.window_frames
        )
        self.hop = max(1, round(ONSET_HOP_S * rate_hz))
        self.frames_per_window = 1 + (layout.window_frames - self.frame_len) // self.hop
        self.memory_frames = max(1, round(ONSET_MEMORY_S * rate_hz / self.hop))
        self.memory_samples = self.memory_frames * self.hop
        """The samples before a window that its first frames' memory spans."""
        resolution_hz = rate_hz / self.frame_len
        self.resolution_hz = resolution_hz
        low = max(1, int(np.ceil(params.band_low_hz / resolution_hz)))
        high = min(self.frame_len // 2 - 1, int(np.floor(params.band_high_hz / resolution_hz)))
        self.band_bins = slice(low, max(low, high + 1))
        self.band_frequencies_hz: npt.NDArray[np.float64] = (
            np.arange(low, self.band_bins.stop) * resolution_hz
        ).astype(np.float64)


def onset_cross(
    samples: RealArray,
    layout: OnsetLayout,
    judged: npt.NDArray[np.bool_] | None = None,
    before: RealArray | None = None,
) -> ComplexArray:
    """Each whole window's onset cross spectrum: its rising bins' whitened votes, summed.

    `samples` are shaped (2, frames); returns (windows, band bins), zero for the windows
    not `judged` (all are, by default). `before` holds the `layout.memory_samples` heard
    just before `samples` (None when they are not known: a stream's start, a gap), the
    memory of the first window's first frames; each later window's memory is the end of
    the window before it. Where no memory is known, the frames it would serve do not
    vote. The frames are tapered as the estimator's are (`spectra.hann_band_spectra`).
    """
    windows = samples.shape[1] // layout.window_frames
    bins = layout.band_bins.stop - layout.band_bins.start
    summed: ComplexArray = np.zeros((windows, bins), dtype=np.complex64)
    chosen = np.arange(windows) if judged is None else np.flatnonzero(judged[:windows])
    if chosen.size == 0 or bins == 0:
        return summed
    memory = layout.memory_samples
    first_voting = np.full(chosen.size, layout.memory_frames, dtype=np.int64)
    if before is None:  # unknown: the first window's own first frames are its memory
        before = np.zeros((2, memory), dtype=samples.dtype)
        if chosen[0] == 0:
            first_voting[0] = 2 * layout.memory_frames
    heard = np.concatenate([before, samples], axis=1)
    # Each window with the memory before it: its frames from `memory` samples early.
    span = layout.window_frames + memory
    starts = chosen * layout.window_frames
    segments = np.stack([heard[:, start : start + span] for start in starts], axis=1)
    spectra = hann_band_spectra(
        segments,
        layout.frame_len,
        layout.hop,
        layout.frames_per_window + layout.memory_frames,
        layout.band_bins,
    )
    cross = (spectra[1] * np.conj(spectra[0])).astype(np.complex64)
    by_bin = np.ascontiguousarray(cross.transpose(0, 2, 1))  # each bin's frames in a row
    summed[chosen] = rising_votes(by_bin, layout.memory_frames, ONSET_RISE, first_voting)
    return summed


@compiled
def rising_votes(
    cross: ComplexArray, memory_frames: int, rise: float, first_voting: npt.NDArray[np.int64]
) -> ComplexArray:
    """Per window and bin, the frames' whitened cross (windows, bins, frames) summed by vote.

    A frame's bin votes with 1 − `rise` × the most power its bin held over the
    `memory_frames` frames before / its power, where that is positive; a window's frames
    before its `first_voting` only serve as memory. That most power is a running
    maximum: a queue of the frames that may still hold it, each less than the one
    before, so that each frame is taken in and let go once.
    """
    windows, bins, frames = cross.shape
    summed = np.zeros((windows, bins), dtype=np.complex64)
    queue = np.empty(frames, dtype=np.int64)
    for window in range(windows):
        for k in range(bins):
            power = np.abs(cross[window, k])
            total = 0j
            head, tail = 0, 0  # the queue is queue[head:tail]
            for frame in range(frames):
                while head < tail and queue[head] < frame - memory_frames:
                    head += 1
                here = power[frame]
                if frame >= first_voting[window] and here > 0.0:
                    vote = 1.0 - rise * power[queue[head]] / here
                    if vote > 0.0:
                        total += vote / here * cross[window, k, frame]
                while head < tail and power[queue[tail - 1]] <= here:
                    tail -= 1
                queue[tail] = frame
                tail += 1
            summed[window, k] = total
    return summed


ONSET_VOTES_MIN = 2.0
"""A tone's onset holds at least two whole votes (a bin's full rise in two frames)."""

ONSET_AGREEMENT_MIN = 0.8
"""Its votes agree on a delay: their correlation reaches 0.8 of what they would reach all
agreeing (at 3 ms into a reverberant beep the phase is within 0.5 rad of the direct
path's in 77 % of onsets: cos 0.5 is 0.88)."""

TONE_ALIAS_RATIO = 0.8
"""A tone: the onset's correlation holds a second peak (an alias, one period off) at
least 0.8 of its first; a knock's or a word's onset spans the band and holds one."""

TONE_BAND_SHARE = 0.5
"""A tone's band: the onset bins whose votes sum to half the strongest bin's or more."""

TONE_HELD_SHARE = 0.5
"""A tone goes on while its band holds half the power it held in the window it began in
or more: a whistle's glide leaves its onset's band, and the onset no longer holds."""


@dataclass(frozen=True)
class ToneOnset:
    """Where a tone began: its onset's delay, and the band its onset votes lie in."""

    lag_samples: float
    low_hz: float
    high_hz: float
    power: float = 0.0
    """The pair's power in the band, summed over its bins, in the window it began in."""

    def bins(self, band_frequencies_hz: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        """Which of the band's bins (at these frequencies) lie in the tone's band."""
        inside: npt.NDArray[np.bool_] = (band_frequencies_hz >= self.low_hz) & (
            band_frequencies_hz <= self.high_hz
        )
        return inside


def tone_onset(onset: ComplexArray, layout: OnsetLayout, finder: PeakFinder) -> ToneOnset | None:
    """The tone whose onset a window holds, if its onset votes (one row) hold one.

    They must hold `ONSET_VOTES_MIN` votes that agree (`ONSET_AGREEMENT_MIN`) on a
    delay with an alias (`TONE_ALIAS_RATIO`). `finder` correlates at the onset bins.
    """
    magnitude = np.abs(onset)
    total = float(magnitude.sum())
    if total < ONSET_VOTES_MIN:
        return None
    votes = (onset / total).astype(np.complex64)
    evidence = finder.evidence(votes[np.newaxis])[0]
    peaks = evidence_peaks(evidence, 1.0, finder.max_lag_samples, 0.0, 2, TONE_ALIAS_RATIO)
    if len(peaks) < 2 or peaks[0][1] < ONSET_AGREEMENT_MIN:
        return None
    refined = finder.find(votes, evidence, 1e-12)
    lag = refined[0].lag_samples if refined else peaks[0][0]
    held = layout.band_frequencies_hz[magnitude >= TONE_BAND_SHARE * magnitude.max()]
    half_bin_hz = layout.resolution_hz / 2
    return ToneOnset(float(lag), float(held.min()) - half_bin_hz, float(held.max()) + half_bin_hz)


def onset_phased(
    spectra: WindowSpectra,
    onsets: list[ToneOnset | None],
    band_frequencies_hz: npt.NDArray[np.float64],
    omega_rad: npt.NDArray[np.float64],
) -> WindowSpectra:
    """The windows' spectra with each held tone's bins phased as its onset was heard.

    The Franssen effect: in a room, a tone is heard where it began, however the
    echoes turn its steady phase. In each window with a tone onset held (one per
    window, None for none), the bins of the tone's band (`band_frequencies_hz`, at
    ω `omega_rad` per lag sample) take the phase of the onset's delay, in the
    frame-averaged cross spectrum and in the direct-sound cross; each frame's whitened
    cross is turned as its bin's direct-sound cross is, so that the frames scatter
    about the onset's phase as they scattered about the steady one. Their weights, and
    every other bin, are left as they are.
    """
    if all(onset is None for onset in onsets):
        return spectra
    cross = spectra.cross.copy()
    direct = spectra.direct
    direct_cross = None if direct is None else direct.cross.copy()
    kept_phase = None if direct is None else direct.frame_phase
    frame_phase = None if kept_phase is None else kept_phase.copy()
    for window, onset in enumerate(onsets):
        if onset is None:
            continue
        bins = onset.bins(band_frequencies_hz)
        phase = np.exp(-1j * omega_rad[bins] * onset.lag_samples).astype(np.complex64)
        cross[window, bins] = np.abs(cross[window, bins]) * phase
        if direct_cross is not None:
            steady = direct_cross[window, bins]
            direct_cross[window, bins] = np.abs(steady) * phase
            if frame_phase is not None:
                turn = phase * np.conj(steady) / np.maximum(np.abs(steady), 1e-20)
                frame_phase[window][:, bins] *= turn
    if direct is None or direct_cross is None:
        return replace(spectra, cross=cross)
    return replace(
        spectra, cross=cross, direct=replace(direct, cross=direct_cross, frame_phase=frame_phase)
    )
