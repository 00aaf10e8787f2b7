"""Peaks of the generalised cross-correlation: several sources, each to a sub-sample lag.

The search runs over the integer lags of the physically possible range only. Each peak
is refined by frequency-domain upsampling (the band-limited correlation evaluated
exactly on a grid 1/U sample apart around the integer peak) followed by a parabolic fit
on that fine grid: a parabola through three *integer* lags of a PHAT peak is biased by
up to about 0.1 sample, one through points 1/U apart is not.

Several sources are found one after the other, CLEAN-style: the found peak's response
(main lobe and side lobes of a whitened source) is subtracted, and the lobe it stood on
(at least the band's main lobe, and as far as the correlation stays positive) is barred,
before the next peak is sought.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import scipy.special

from earshot.compiled import compiled
from earshot.dsp.gcc import correlation, steering
from earshot.dsp.geometry import integer_lag_reach
from earshot.dsp.spectra import ComplexArray, FrameLayout, RealArray
from earshot.params import Parameters

JOINT_REFINEMENT_PASSES = 3
"""Passes of re-fitting each of several peaks with the others removed."""

HANN_NOISE_BANDWIDTH_BINS = 1.5
"""Equivalent noise bandwidth of the Hann window, in bins."""


AGREEMENT_SAMPLES = 1.5
"""Detections whose lags lie this close agree on one source: a pose's windows' (see
`measurement.pose_peaks`), a window's frames' (see `dsp.frame_dominance`)."""


@lru_cache(maxsize=64)
def raised_significance_min(significance_min: float, tries: int) -> float:
    """The significance the best of `tries` detections needs, for noise to pass as rarely.

    A pose offers each loud window's detections as peaks of its own, and a window its
    frames' (see `dsp.frame_dominance`): the more tries, the likelier noise passes
    `significance_min` in one of them (the look-elsewhere effect). The bar is raised so
    that noise passes it in any of them as rarely as in one at `significance_min`
    (Bonferroni's correction of the one-sided Gaussian tail Q: Q(z) = Q(significance_min)
    / tries); 4 noise deviations become 4.3 for 4 tries, 4.5 for 8 or 11 and 4.6 for 16.
    """
    if tries <= 1:
        return significance_min
    tail = scipy.special.ndtr(-significance_min) / tries
    return float(-scipy.special.ndtri(tail))


@dataclass(frozen=True)
class Peak:
    """One source's delay: the lag at mic 1 after mic 0, and its correlation score."""

    lag_samples: float
    lag_s: float
    score: float


class PeakFinder:
    """Finds up to `max_sources` peaks within ±`max_lag_samples` of a weighted spectrum."""

    def __init__(
        self,
        omega_rad: npt.NDArray[np.float64],
        sample_rate_hz: float,
        max_lag_samples: float,
        upsampling: int,
        max_sources: int,
        significance_min: float,
        secondary_ratio_min: float = 0.0,
    ) -> None:
        """Prepare the steering matrices for the band's bins (ω in radians per sample)."""
        self.omega_rad = omega_rad
        self.sample_rate_hz = sample_rate_hz
        self.max_lag_samples = max_lag_samples
        max_integer_lag = integer_lag_reach(max_lag_samples)
        self.lags = np.arange(-max_integer_lag, max_integer_lag + 1, dtype=np.float64)
        self.integer_steering = steering(omega_rad, self.lags)
        self.upsampling = upsampling
        self._fine_offsets = np.arange(-upsampling, upsampling + 1) / upsampling
        self._fine_steering = steering(omega_rad, self._fine_offsets)
        self.max_sources = max_sources
        self.significance_min = significance_min
        self.secondary_ratio_min = secondary_ratio_min
        self.main_lobe_half_width = _main_lobe_half_width(omega_rad)

    def evidence(self, weighted: ComplexArray) -> RealArray:
        """Correlation of each weighted spectrum (rows) at every integer lag."""
        return correlation(weighted, self.integer_steering)

    def find(
        self, weighted: ComplexArray, evidence: RealArray, noise_deviation: float
    ) -> tuple[Peak, ...]:
        """The peaks of one window (or of an average of windows), strongest first.

        `weighted` is the normalised weighted spectrum and `evidence` its correlation at
        the integer lags. A peak counts when it stands `significance_min` times the
        `noise_deviation` of the correlation high (see `noise_deviation`), and a further
        peak when it also reaches `secondary_ratio_min` of the first.
        """
        min_score = self.significance_min * noise_deviation
        residual = weighted.astype(np.complex64, copy=True)
        current = evidence
        barred = np.zeros(self.lags.shape, dtype=bool)
        found: list[tuple[float, float]] = []
        while len(found) < self.max_sources:
            open_evidence = np.where(barred, -np.inf, current)
            best = int(np.argmax(open_evidence))
            # A peak stands above zero too: a spectrum weighted to nothing holds none.
            if not open_evidence[best] >= min_score or not open_evidence[best] > 0.0:
                break
            lag, score = self._refine(residual, float(self.lags[best]))
            if score < min_score or (found and score < self.secondary_ratio_min * found[0][1]):
                break
            found.append((lag, score))
            residual -= self._response(lag, score)
            barred |= np.abs(self.lags - lag) < self.main_lobe_half_width
            barred |= positive_lobe(current, best)
            current = correlation(residual[np.newaxis], self.integer_steering)[0]
        found = self._jointly_refined(weighted, found)
        found.sort(key=lambda peak: -peak[1])
        return tuple(Peak(lag, lag / self.sample_rate_hz, score) for lag, score in found)

    def _jointly_refined(
        self, weighted: ComplexArray, found: list[tuple[float, float]]
    ) -> list[tuple[float, float]]:
        """Re-fit each peak with the others' responses removed.

        The greedy search finds the first peak while the others' side lobes still lean
        on it; a few passes of re-fitting each peak alone take that bias out.
        """
        if len(found) < 2:
            return found
        for _ in range(JOINT_REFINEMENT_PASSES):
            for i, (lag, _score) in enumerate(found):
                alone = weighted - sum(
                    (
                        self._response(other_lag, other_score)
                        for j, (other_lag, other_score) in enumerate(found)
                        if j != i
                    ),
                    np.zeros_like(weighted),
                )
                found[i] = self._refine(alone, lag)
        return found

    def _response(self, lag: float, score: float) -> ComplexArray:
        """The weighted spectrum of one whitened source at `lag` whose peak is `score`.

        A whitened source has the same magnitude in every bin of the band, so its
        correlation is the band's own kernel: main lobe and side lobes together.
        """
        response: ComplexArray = (
            (score / self.omega_rad.size) * np.exp(-1j * self.omega_rad * lag)
        ).astype(np.complex64)
        return response

    def _refine(self, residual: ComplexArray, near_lag: float) -> tuple[float, float]:
        """Sub-sample lag and score of the correlation's peak within a sample of `near_lag`."""
        shifted = residual * np.exp(1j * self.omega_rad * near_lag).astype(np.complex64)
        fine = correlation(shifted[np.newaxis], self._fine_steering)[0]
        j = int(np.argmax(fine))
        offset = float(self._fine_offsets[j])
        if 0 < j < fine.size - 1:
            left, centre, right = (float(v) for v in fine[j - 1 : j + 2])
            curvature = left - 2.0 * centre + right
            if curvature < 0.0:
                offset += 0.5 * (left - right) / curvature / self.upsampling
        lag = float(np.clip(near_lag + offset, -self.max_lag_samples, self.max_lag_samples))
        exact = residual @ np.exp(1j * self.omega_rad * lag)
        return lag, float(exact.real)


def noise_deviation(magnitude: npt.NDArray[np.floating], averaged_windows: int = 1) -> float:
    """Standard deviation of the correlation when the bins' phases are pure noise.

    Each bin adds |Φ_k|·cos(random phase): variance Σ|Φ_k|²/2, times the equivalent
    noise bandwidth of the Hann window (1.5 bins: neighbouring bins are not
    independent), divided by the number of independent windows averaged.
    """
    variance = HANN_NOISE_BANDWIDTH_BINS * float(np.sum(magnitude.astype(np.float64) ** 2)) / 2
    return float(np.sqrt(variance / max(1, averaged_windows)))


def evidence_peaks(
    evidence: RealArray,
    noise_deviation: float,
    max_lag_samples: float,
    significance_min: float,
    max_sources: int,
    secondary_ratio_min: float,
    set_aside: npt.NDArray[np.bool_] | None = None,
) -> tuple[tuple[float, float], ...]:
    """Peaks (lag in samples, score) of correlation evidence given at the integer lags only.

    For evidence averaged over readings, where no spectrum is left to refine on: each
    peak is a local maximum standing `significance_min` noise deviations high, placed to
    a sub-sample lag by a parabola through its neighbours (the band-limited correlation
    is smooth at the sample scale), and the positive lobe it stands on is barred. A
    further peak must reach `secondary_ratio_min` of the first. The lags
    `set_aside` (known not to hold sources, such as the lobes of the robot's own
    noise) are barred from the start, so that the first peak is the strongest other.
    """
    # The evidence at the lags still open, -inf at those barred: barring a lag is one write.
    open_evidence = evidence.copy() if set_aside is None else np.where(set_aside, -np.inf, evidence)
    lags, scores = np.empty(max(max_sources, 0)), np.empty(max(max_sources, 0))
    found = open_evidence_peaks(
        evidence,
        open_evidence,
        float(noise_deviation),
        float(max_lag_samples),
        float(significance_min),
        max_sources,
        float(secondary_ratio_min),
        lags,
        scores,
    )
    return tuple(zip(lags[:found].tolist(), scores[:found].tolist(), strict=True))


@compiled
def open_evidence_peaks(
    evidence: RealArray,
    open_evidence: RealArray,
    noise_deviation: float,
    max_lag_samples: float,
    significance_min: float,
    max_sources: int,
    secondary_ratio_min: float,
    lags_samples: npt.NDArray[np.float64],
    scores: npt.NDArray[np.float64],
) -> int:
    """`evidence_peaks`, compiled: the peaks go to `lags_samples` and `scores`; returns how many.

    `open_evidence` is the evidence with the lags set aside at -inf; the lobes of the
    peaks found are barred in it as they are found.
    """
    max_integer_lag = (evidence.size - 1) // 2
    found = 0
    while found < max_sources:
        best = first_argmax(open_evidence)
        score = np.float64(open_evidence[best])  # numba's float() keeps a float32 one
        floor = significance_min * noise_deviation
        if found and secondary_ratio_min * scores[0] > floor:
            floor = secondary_ratio_min * scores[0]
        if not score >= floor:
            break
        lag = parabolic_lag(evidence, best, max_lag_samples)
        lags_samples[found] = lag
        scores[found] = score
        found += 1
        low, high = positive_lobe_span(evidence, best)
        open_evidence[low:high] = -np.inf
        low, high = lags_within(lag, 2.0, max_integer_lag)
        open_evidence[low:high] = -np.inf
    return found


@compiled
def parabolic_lag(evidence: npt.NDArray[np.floating], best: int, max_lag_samples: float) -> float:
    """The sub-sample lag of a maximum of evidence given at the integer lags -K … K.

    `best` is the maximum's index: a parabola through it and its neighbours places it
    (the band-limited correlation is smooth at the sample scale) when it stands above
    both and the parabola opens downwards; within ±`max_lag_samples` (a NaN stays).
    """
    lag = float(best - (evidence.size - 1) // 2)
    if 0 < best < evidence.size - 1:
        left, centre = np.float64(evidence[best - 1]), np.float64(evidence[best])
        right = np.float64(evidence[best + 1])
        curvature = left - 2.0 * centre + right
        if left <= centre and centre >= right and curvature < 0.0:
            lag += 0.5 * (left - right) / curvature
    clamped = -max_lag_samples if -max_lag_samples > lag else lag
    return max_lag_samples if max_lag_samples < clamped else clamped


@compiled
def first_argmax(values: npt.NDArray[np.floating]) -> int:
    """`np.argmax`: the first of the greatest values, or the first NaN if there is one."""
    best, greatest = 0, values[0]
    if greatest != greatest:
        return 0
    for index in range(1, values.size):
        value = values[index]
        if value != value:
            return index
        if value > greatest:
            best, greatest = index, value
    return best


@compiled
def lags_within(lag: float, within: float, max_integer_lag: int) -> tuple[int, int]:
    """The first and past-the-last index of the integer lags -K … K closer than `within`.

    As `np.abs(lags - lag) < within` decides it over every lag (`within` finite), asked
    of the few near: the difference grows with the lag, so those lags are contiguous.
    """
    if not math.isfinite(lag):
        return 0, 0
    low = max(0, math.floor(lag - within) + max_integer_lag - 1)
    high = min(2 * max_integer_lag, math.ceil(lag + within) + max_integer_lag + 1)
    while low <= high and not abs((low - max_integer_lag) - lag) < within:
        low += 1
    while high >= low and not abs((high - max_integer_lag) - lag) < within:
        high -= 1
    return low, max(low, high + 1)


def positive_lobe(evidence: RealArray, peak: int) -> npt.NDArray[np.bool_]:
    """The lags around `peak` over which the correlation stays positive: its actual lobe.

    A source whose energy sits low in the band (a voice) has a wider main lobe than the
    flat-band model subtracted for it; its shoulders must not pass for other sources.
    """
    low, high = positive_lobe_span(evidence, peak)
    lobe = np.zeros(evidence.shape, dtype=bool)
    lobe[low:high] = True
    return lobe


@compiled
def positive_lobe_span(evidence: RealArray, peak: int) -> tuple[int, int]:
    """The first and past-the-last lag index of `positive_lobe`."""
    low = peak
    while low > 0 and evidence[low - 1] > 0:
        low -= 1
    high = peak
    while high < evidence.size - 1 and evidence[high + 1] > 0:
        high += 1
    return low, high + 1


@lru_cache(maxsize=32)
def band_main_lobe_half_width(sample_rate_hz: float, params: Parameters) -> float:
    """The main lobe's half width, in lags, of the band the parameters analyse at this rate."""
    layout = FrameLayout.for_rate(sample_rate_hz, params)
    return _main_lobe_half_width(2.0 * np.pi * layout.band_frequencies_hz / sample_rate_hz)


def _main_lobe_half_width(omega_rad: npt.NDArray[np.float64]) -> float:
    """Lag of the first zero of a flat-spectrum band's correlation (its main lobe)."""
    taus = np.arange(0.0, 64.0, 1.0 / 32.0)
    kernel = np.cos(np.outer(taus, omega_rad)).sum(axis=1)
    below = np.nonzero(kernel <= 0.0)[0]
    return float(taus[below[0]]) if below.size else float(taus[-1])
