"""A window's further sources: the lags that are the strongest of frames of their own.

Within one analysis window a source that sounds throughout (a voice's words, a fan)
holds most of the evidence, and a second source that sounds in a few frames only (a
knock, a beep between words) is lost in it: the window's correlation holds it, if at
all, on the louder source's lobe, as high as the louder source's echoes. The window's
peaks beyond its strongest are then mostly echoes, which the secondary-peak ratio
keeps out, and with them the sources. Frame by frame the two differ: the second source
is the strongest sound of the frames it sounds in, while an echo never is. It arrives
after its direct sound, weaker, in the same frames (a wall's reflection is 1–20 ms late;
a frame is 40 ms), so the frames it is heard in are its source's, and its source
out-votes it in each.

So a window's further peaks are the lags that are the strongest vote of at least
`FRAMES_AGREEING_MIN` of its frames (within `peaks.AGREEMENT_SAMPLES` of each other),
each frame's vote standing high in its own noise deviations (the window's bar raised for
its frames, see `peaks.raised_significance_min`), outside the main lobe of the window's
strongest peak and of each other, and out-voting the window's strongest lag in those
frames by `significance_min` noise deviations of the difference (a tone's aliases are
voted alike in every frame, and the frames' strongest flips between them by noise). Each
is placed where those frames' summed votes peak, and scored by that sum in its noise
deviations.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from earshot.dsp.peaks import (
    AGREEMENT_SAMPLES,
    Peak,
    first_argmax,
    lags_within,
    parabolic_lag,
    raised_significance_min,
)

FRAMES_AGREEING_MIN = 2
"""Frames a further source must be the strongest of.

Frames overlap by half: any sound as long as a hop (20 ms) is heard in two, while one
frame's strongest vote elsewhere may be that frame's noise or a click."""


def frame_dominant_peaks(
    frame_significance: npt.NDArray[np.float64],
    strongest_lag_samples: float,
    resolution_samples: float,
    max_lag_samples: float,
    significance_min: float,
    most: int,
    noise_deviation: float,
    sample_rate_hz: float,
) -> tuple[Peak, ...]:
    """The sources besides the window's strongest that are the strongest of frames of their own.

    `frame_significance` is each frame's vote at the integer lags -K … K in its own noise
    deviations (frames, lags; see `phase_kernel.FrameVotes.significance`). A frame
    counts whose strongest vote reaches `significance_min` raised for the window's
    frames and lies `resolution_samples` (the band's main lobe) or farther from
    `strongest_lag_samples` and from every source taken before; a source's frames must
    out-vote `strongest_lag_samples` by `significance_min` (see the module). At most `most` are
    returned, those more frames agree on first, then the more significant; each is
    scored its frames' summed vote, in noise deviations, times `noise_deviation` (the
    window's, as its own peaks are scored).
    """
    frames, lag_count = frame_significance.shape
    max_integer_lag = (lag_count - 1) // 2
    bar = raised_significance_min(significance_min, frames)
    strongest = frame_significance.argmax(axis=1)
    height = frame_significance[np.arange(frames), strongest]
    frame_lags = strongest - max_integer_lag
    outside = np.abs(frame_lags - strongest_lag_samples) >= resolution_samples
    heard = set(np.flatnonzero((height >= bar) & outside).tolist())
    if len(heard) < FRAMES_AGREEING_MIN:
        return ()  # most windows: every frame's strongest is the window's, or noise
    window_strongest = min(max(round(strongest_lag_samples), -max_integer_lag), max_integer_lag)
    taken = [strongest_lag_samples]
    found: list[Peak] = []
    while len(found) < most:
        open_frames = [
            frame
            for frame in sorted(heard)
            if all(abs(frame_lags[frame] - lag) >= resolution_samples for lag in taken)
        ]
        agreeing = {
            frame: [
                other
                for other in open_frames
                if abs(frame_lags[other] - frame_lags[frame]) <= AGREEMENT_SAMPLES
            ]
            for frame in open_frames
        }
        best = max(
            open_frames,
            key=lambda frame: (len(agreeing[frame]), height[frame]),
            default=None,
        )
        if best is None or len(agreeing[best]) < FRAMES_AGREEING_MIN:
            break
        members = agreeing[best]
        summed = frame_significance[members].sum(axis=0)
        low, high = lags_within(float(frame_lags[best]), AGREEMENT_SAMPLES, max_integer_lag)
        peak_index = low + first_argmax(summed[low:high])
        # By how much it out-votes the window's strongest lag in those frames, in noise
        # deviations of the difference of two sums of votes: a tone's alias does not.
        margin = float(summed[peak_index] - summed[window_strongest + max_integer_lag])
        if margin / math.sqrt(2 * len(members)) < significance_min:
            heard -= set(members)
            continue
        lag = parabolic_lag(summed, peak_index, max_lag_samples)
        significance = float(summed[peak_index]) / math.sqrt(len(members))
        found.append(Peak(lag, lag / sample_rate_hz, significance * noise_deviation))
        taken.append(lag)
    return tuple(found)
