"""How a pair's microphones are wired, as its recordings tell it.

A pair wired right hears every sound with the same polarity at both microphones. Below
c/4d (430 Hz for a 20 cm pair, 860 Hz for 10 cm) a sound's phase across the pair stays
within ±π/2 whatever its direction (a lag is at most d/c), and a room's diffuse field,
whose coherence sin(kd)/kd is positive there, adds a positive real part too: the cross
spectrum's bins lean to a positive real part. A microphone wired with inverted polarity
(its leads swapped, an inverting preamplifier) negates the cross spectrum: every
correlation peak becomes a trough, every bearing is a side lobe's, and the map is wrong
everywhere. `WiringEvidence.polarity_lean` is the coherent bins' mean cosine, above zero
for a pair wired right and below with one microphone inverted. Where the channels hold
only their own noise, or a tone (a room's makes its phase across the pair anything),
too few bins are coherent to tell.

A microphone that is dead, unplugged or turned down leaves its channel's noise against
the other's sound: `WiringEvidence.level_difference_db` compares the channels' band
levels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.spectra import FrameLayout, RealArray, window_spectra

WIRING_BAND_LOW_HZ = 50.0
"""The check's band starts here, below the estimator's: a robot's motors and fans and a
building's rumble, which the estimator leaves out, are sounds both microphones hear,
and c/4d leaves a 20 cm pair only 300–430 Hz above the estimator's 300 Hz."""

COHERENCE_MIN = 0.3
"""A bin is coherent when the magnitude of its mean cross spectrum over the pair's power
is at least this. Unrelated noise averaged over a 2 s recording's 88 frames stays near
0.1."""

COHERENT_BINS_MIN = 8
"""A recording tells the pair's polarity when this many bins below c/4d are coherent:
twice the main lobe of a 40 ms Hann frame (±2 bins), so that a steady hum, whose phase
across the pair is the room's (anything), cannot pass for the pair's wiring alone."""

POLARITY_LEAN_MAX = 0.0
"""A pair whose telling recordings' median lean is below this is likely inverted.

Of the scenario suite's and 100 random rooms' 159 robots (voices, knocking, broadband
noise, whistles and beepers, free fields and rooms with RT60 0.25–0.8 s, ego-noise, 10
and 20 cm pairs at 16 to 48 kHz), 114 had recordings that tell; their median leans were
0.60 to 1 wired right and −1 to −0.60 with one channel negated. Of the 288 robots of the
suite's twelve other draws, 236: 0.46 to 1, and −1 to −0.46. The others heard only
tones, or too little below c/4d, and are not judged."""

CHANNEL_LEVEL_DIFFERENCE_MAX_DB = 20.0
"""Channels this far apart in band level are not one pair hearing one sound field.

Two microphones 10–20 cm apart on one robot differ by a few dB (the body's shadow); 20 dB
is a channel that hears next to nothing."""


@dataclass(frozen=True)
class PolarityLean:
    """A recording's lean (its coherent bins' mean cosine) and how many bins it is over."""

    lean: float
    coherent_bins: int


class WiringEvidence:
    """One recording's frame-averaged cross and auto spectra, gathered block by block."""

    def __init__(self, layout: FrameLayout, pair: PairGeometry) -> None:
        """Gather spectra cut as `layout` cuts them, for a pair at the layout's audio rate."""
        self.layout = layout
        quarter_wave_hz = pair.speed_of_sound_m_s / (4.0 * pair.spacing_m)
        self.below_quarter_wave = layout.band_frequencies_hz < quarter_wave_hz
        """The band's bins below c/4d, where every sound's phase is within ±π/2."""
        bins = self.below_quarter_wave.size
        self._cross = np.zeros(bins, dtype=np.complex128)
        self._power = np.zeros((2, bins), dtype=np.float64)
        self.windows = 0

    def add(self, samples: RealArray) -> None:
        """Take a block of samples shaped (2, frames); a partial last window is left out."""
        spectra = window_spectra(samples, self.layout)
        self._cross += spectra.cross.sum(axis=0, dtype=np.complex128)
        self._power[0] += spectra.power0.sum(axis=0, dtype=np.float64)
        self._power[1] += spectra.power1.sum(axis=0, dtype=np.float64)
        self.windows += spectra.cross.shape[0]

    def polarity_lean(self) -> PolarityLean | None:
        """The mean cosine of the coherent bins below c/4d, and how many they are.

        A bin's coherence is |Σ X1·conj(X0)| / √(Σ|X0|² · Σ|X1|²) over the windows
        taken, its cosine the real part of its mean cross over its magnitude. None when
        fewer than `COHERENT_BINS_MIN` bins below c/4d are coherent (no window, no such
        bin, unrelated noise, a hum alone): the recording cannot tell.
        """
        low = self.below_quarter_wave
        cross = self._cross[low]
        pair_power = np.sqrt(self._power[0][low] * self._power[1][low])
        heard = pair_power > 0.0
        coherence = np.where(heard, np.abs(cross) / np.where(heard, pair_power, 1.0), 0.0)
        coherent = coherence >= COHERENCE_MIN
        count = int(coherent.sum())
        if count < COHERENT_BINS_MIN:  # no window taken leaves every bin at 0
            return None
        cosine = cross[coherent].real / np.abs(cross[coherent])
        return PolarityLean(float(cosine.mean()), count)

    def level_difference_db(self) -> float | None:
        """Channel 1's band level less channel 0's, in dB (None: no window, or both silent).

        A silent channel 1 is −inf dB, a silent channel 0 +inf.
        """
        if self.windows == 0:
            return None
        power0, power1 = float(self._power[0].sum()), float(self._power[1].sum())
        if power0 == 0.0 and power1 == 0.0:
            return None
        if power0 == 0.0:
            return math.inf
        if power1 == 0.0:
            return -math.inf
        return 10.0 * math.log10(power1 / power0)
