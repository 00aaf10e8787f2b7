"""The nonlinear GCC: each time-frequency bin's phase votes with a kernel sharper than a cosine.

The generalised cross-correlation sums, over the band's bins, each bin's vote for a lag
τ as cos(φ − ωτ), φ being its phase: a vote as wide as the bin's period. A tone's few
bins then lean on every lag of the range, and two sources a main lobe apart (4.5 lags at
48 kHz) are one peak between them. Loesch & Yang (2010) vote instead with
1 − tanh(α·|e^{jφ} − e^{jωτ}|), near 1 on the bin's phase only; Blandin, Ozerov &
Vincent (2012, "Multi-source TDOA estimation in reverberant audio using angular spectra
and clustering", Signal Processing 92(8)) found it the best of the local angular spectra
for several sources in reverberant rooms, with α = 10/K (K the pair's largest lag in
samples). A bin's phase error in a room or in noise does not grow with the spacing, so
here α is one number for every pair: 0.7 halves a vote 45° off its bin's phase.

Each frame's bin votes so, weighed as the `phat-snr` weighting weighs it (its share of
direct sound, times the bin's diffuse-field weight). Under random phases a vote's mean
and variance are the kernel's over the circle: the evidence is the votes less that
mean, scaled so that its deviation under random phases is the plain correlation's
(`peaks.noise_deviation`), so peaks are judged alike.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from earshot.compiled import compiled
from earshot.dsp.peaks import HANN_NOISE_BANDWIDTH_BINS
from earshot.dsp.spectra import ComplexArray, RealArray
from earshot.params import Parameters

KERNEL_QUADRATURE_POINTS = 4096
"""Points over the circle at which a kernel's mean and variance under random phase are taken."""


@functools.lru_cache(maxsize=32)
def kernel_moments(alpha: float) -> tuple[float, float]:
    """The mean and variance of 1 − tanh(α·|e^{ju} − 1|) for u uniform over the circle."""
    u = (np.arange(KERNEL_QUADRATURE_POINTS) + 0.5) * (2.0 * math.pi / KERNEL_QUADRATURE_POINTS)
    votes = 1.0 - np.tanh(alpha * 2.0 * np.abs(np.sin(u / 2.0)))
    return float(votes.mean()), float(votes.var())


def voting_alpha(params: Parameters) -> float:
    """The α windows' evidence is voted with: `phase_kernel_alpha` with `phat-snr`, else 0.

    0 is the plain correlation (the other weightings weigh whole windows, not each frame's
    bins by their direct sound, and keep it).
    """
    return params.phase_kernel_alpha if params.weighting == "phat-snr" else 0.0


@functools.lru_cache(maxsize=32)
def tone_trough_ratio(alpha: float) -> float:
    """The evidence midway between a tone's aliases, as a fraction of theirs (negative).

    A tone's bins all vote with one phase; the evidence, periodic in the tone's period, is
    the kernel less its mean: 1 − mean at the aliases, 1 − tanh(2α) − mean midway, where
    the phases are opposite. A cosine (α = 0: the plain correlation) falls to minus its
    peak; the nonlinear kernel, near 1 on its phase only, less: −0.36 at α = 0.7.
    """
    if alpha <= 0.0:
        return -1.0
    mean, _ = kernel_moments(alpha)
    return (1.0 - math.tanh(2.0 * alpha) - mean) / (1.0 - mean)


@dataclass(frozen=True)
class FrameVotes:
    """Each frame's nonlinear vote at every lag, less its mean under random phases.

    `centred` is (windows, frames, lags) and `spread` (windows, frames) its deviation
    under random phases; a frame of no weight (no direct sound) has 0 for both.
    """

    centred: npt.NDArray[np.float64]
    spread: npt.NDArray[np.float64]

    def evidence(self, deviation: npt.NDArray[np.float64]) -> RealArray:
        """Each window's evidence (its frames' votes summed) at the given deviations.

        Scaled so that its deviation under random phases is `deviation` (windows,); a
        window whose weights are all zero gets zeros.
        """
        spread = np.sqrt(np.sum(self.spread**2, axis=1))
        scale = np.divide(deviation, spread, out=np.zeros_like(spread), where=spread > 0.0)
        evidence: RealArray = (self.centred.sum(axis=1) * scale[:, np.newaxis]).astype(np.float32)
        return evidence

    def significance(self, window: int) -> npt.NDArray[np.float64]:
        """One window's frames' votes in their own noise deviations (frames, lags); 0 unweighed."""
        spread = self.spread[window][:, np.newaxis]
        centred = self.centred[window]
        significance: npt.NDArray[np.float64] = np.divide(
            centred, spread, out=np.zeros_like(centred), where=spread > 0.0
        )
        return significance


def frame_votes(
    frame_phase: ComplexArray,
    frame_weight: RealArray,
    steering_matrix: ComplexArray,
    alpha: float,
) -> FrameVotes:
    """Each frame's nonlinear vote at the steering matrix's lags.

    `frame_phase` (windows, frames, bins) holds each frame's bin phase e^{jφ} (unit
    magnitude, the cross spectrum's: φ = −ω·lag for a source at `lag`), `frame_weight`
    its vote's weight and `steering_matrix` e^{jωτ} per bin (rows) and lag (columns).
    """
    mean, variance = kernel_moments(alpha)
    steering_re = np.ascontiguousarray(steering_matrix.real, dtype=np.float64)
    steering_im = np.ascontiguousarray(steering_matrix.imag, dtype=np.float64)
    windows, frames = frame_phase.shape[:2]
    centred = np.zeros((windows, frames, steering_matrix.shape[1]))
    spread = np.zeros((windows, frames))
    for window in range(windows):
        weight = frame_weight[window].astype(np.float64)
        centred[window] = (
            _votes(
                np.ascontiguousarray(frame_phase[window].real, dtype=np.float64),
                np.ascontiguousarray(frame_phase[window].imag, dtype=np.float64),
                weight,
                steering_re,
                steering_im,
                alpha,
            )
            - mean * np.sum(weight, axis=1)[:, np.newaxis]
        )
        spread[window] = np.sqrt(HANN_NOISE_BANDWIDTH_BINS * variance * np.sum(weight**2, axis=1))
    return FrameVotes(centred, spread)


@compiled
def _votes(
    phase_re: npt.NDArray[np.float64],
    phase_im: npt.NDArray[np.float64],
    weight: npt.NDArray[np.float64],
    steering_re: npt.NDArray[np.float64],
    steering_im: npt.NDArray[np.float64],
    alpha: float,
) -> npt.NDArray[np.float64]:
    """Per frame, Σ over bins of weight · (1 − tanh(α·|e^{jφ}·e^{jωτ} − 1|)), per lag.

    |e^{jφ}·e^{jωτ} − 1| = √(2 − 2·cos(φ + ωτ)) for unit phasors; bins of no weight
    (no direct sound in that frame) are skipped.
    """
    frames, bins = weight.shape
    lags = steering_re.shape[1]
    votes = np.zeros((frames, lags))
    for frame in range(frames):
        for band_bin in range(bins):
            w = weight[frame, band_bin]
            if w == 0.0:
                continue
            re, im = phase_re[frame, band_bin], phase_im[frame, band_bin]
            for lag in range(lags):
                cosine = re * steering_re[band_bin, lag] - im * steering_im[band_bin, lag]
                distance = math.sqrt(max(2.0 - 2.0 * cosine, 0.0))
                votes[frame, lag] += w * (1.0 - math.tanh(alpha * distance))
    return votes
