"""Cross-power spectra of a stereo pair, averaged over the frames of each analysis window."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import scipy.fft

from earshot.params import Parameters

if TYPE_CHECKING:
    from earshot.dsp.direct_sound import DirectCross, DirectSound

ComplexArray = npt.NDArray[np.complex64]
RealArray = npt.NDArray[np.float32]

FULL_SCALE_SINE_POWER = 0.5
"""Mean square of a full-scale sine: 0 dBFS by AES17."""


@dataclass(frozen=True)
class FrameLayout:
    """How a sample rate and the parameters cut audio into windows and frames."""

    sample_rate_hz: float
    window_frames: int
    frame_len: int
    hop: int
    frames_per_window: int
    band_bins: slice

    @classmethod
    def for_rate(cls, sample_rate_hz: float, params: Parameters) -> FrameLayout:
        """Window and frame sizes in samples, and the FFT bins inside the band."""
        window_frames = max(1, round(params.window_s * sample_rate_hz))
        frame_len = min(
            scipy.fft.next_fast_len(max(8, round(params.frame_s * sample_rate_hz))), window_frames
        )
        hop = max(1, frame_len // 2)
        frames_per_window = 1 + (window_frames - frame_len) // hop
        resolution_hz = sample_rate_hz / frame_len
        nyquist_bin = frame_len // 2
        low = max(1, int(np.ceil(params.band_low_hz / resolution_hz)))
        high = min(nyquist_bin - 1, int(np.floor(params.band_high_hz / resolution_hz)))
        if high < low:
            raise ValueError(
                f"the band {params.band_low_hz:g}–{params.band_high_hz:g} Hz holds no FFT bin "
                f"at {sample_rate_hz:g} Hz with {frame_len}-sample frames"
            )
        return cls(
            sample_rate_hz, window_frames, frame_len, hop, frames_per_window, slice(low, high + 1)
        )

    @property
    def band_frequencies_hz(self) -> npt.NDArray[np.float64]:
        """Centre frequency of every bin in the band."""
        bins = np.arange(self.band_bins.start, self.band_bins.stop)
        return bins * (self.sample_rate_hz / self.frame_len)

    def window_count(self, frames: int) -> int:
        """How many whole analysis windows fit in this many samples."""
        return frames // self.window_frames


@dataclass(frozen=True)
class WindowSpectra:
    """Frame-averaged spectra of each analysis window, over the band's bins only.

    `cross` is mean(X1 · conj(X0)): its phase is -ω·lag for a source whose sound reaches
    microphone 1 `lag` samples after microphone 0. `power0`, `power1` are the mean
    auto-spectra. `energy_dbfs` is the band's mean-square level of both channels.
    `direct`, when a weighting needs it, is the windows' cross spectra as the frames'
    direct sound hears them (see `dsp.direct_sound`); `onset`, when asked for, their
    onset cross spectra (see `dsp.onsets`).
    """

    cross: ComplexArray
    power0: RealArray
    power1: RealArray
    energy_dbfs: npt.NDArray[np.float64]
    direct: DirectCross | None = None
    onset: ComplexArray | None = None

    @property
    def pair_power(self) -> RealArray:
        """√(S00·S11) of each window and bin: the pair's power, as SCOT weighs it."""
        power: RealArray = np.sqrt(self.power0 * self.power1)
        return power


def band_spectra(samples: RealArray, layout: FrameLayout) -> ComplexArray:
    """Hann-windowed spectra, over the band's bins, of every frame of every whole window.

    Takes samples shaped (2, frames) and returns (2, windows, frames_per_window, bins).
    The periodic Hann window is applied in the frequency domain, where it is the exact
    three-tap kernel ½·X[k] − ¼·(X[k−1] + X[k+1]), on the band's bins only: cheaper than
    tapering every sample of every frame before the transform.
    """
    windows = layout.window_count(samples.shape[1])
    whole = samples[:, : windows * layout.window_frames].reshape(2, windows, layout.window_frames)
    return hann_band_spectra(
        whole, layout.frame_len, layout.hop, layout.frames_per_window, layout.band_bins
    )


def hann_band_spectra(
    segments: RealArray, frame_len: int, hop: int, frames: int, band_bins: slice
) -> ComplexArray:
    """Hann-windowed spectra, over `band_bins`, of the first `frames` frames of each segment.

    `segments` are shaped (..., samples); frames of `frame_len` samples start `hop`
    apart; returns (..., frames, bins). The periodic Hann window is applied in the
    frequency domain, as the exact three-tap kernel ½·X[k] − ¼·(X[k−1] + X[k+1]) on the
    band's bins only.
    """
    framed = np.lib.stride_tricks.sliding_window_view(segments, frame_len, axis=-1)
    framed = framed[..., ::hop, :][..., :frames, :]
    low, high = band_bins.start, band_bins.stop
    plain = scipy.fft.rfft(framed, axis=-1)[..., low - 1 : high + 1]
    windowed: ComplexArray = 0.5 * plain[..., 1:-1] - 0.25 * (plain[..., :-2] + plain[..., 2:])
    return windowed


def window_spectra(samples: RealArray, layout: FrameLayout) -> WindowSpectra:
    """Average the cross and auto spectra over the frames of each analysis window."""
    return window_and_frame_spectra(samples, layout)[0]


def window_and_frame_spectra(
    samples: RealArray, layout: FrameLayout
) -> tuple[WindowSpectra, ComplexArray]:
    """The windows' frame-averaged spectra, and each frame's cross (windows, frames, bins)."""
    spectra = band_spectra(samples, layout)
    x0, x1 = spectra[0], spectra[1]
    frame_cross = x1 * np.conj(x0)
    cross = np.mean(frame_cross, axis=1)
    power0 = np.mean(x0.real**2 + x0.imag**2, axis=1)
    power1 = np.mean(x1.real**2 + x1.imag**2, axis=1)
    # One-sided periodogram → mean square of the band-limited signal (Parseval); the
    # periodic Hann window's Σw² is 3N/8.
    scale = 2.0 / (layout.frame_len * (3.0 * layout.frame_len / 8.0))
    mean_square = (
        scale * 0.5 * (power0.sum(axis=1, dtype=np.float64) + power1.sum(axis=1, dtype=np.float64))
    )
    energy_dbfs = 10.0 * np.log10(np.maximum(mean_square, 1e-30) / FULL_SCALE_SINE_POWER)
    return WindowSpectra(cross, power0, power1, energy_dbfs), frame_cross


def with_direct_sound(
    window: WindowSpectra,
    frame_cross: ComplexArray,
    direct_sound: DirectSound,
    following: WindowSpectra | None = None,
) -> WindowSpectra:
    """The windows' spectra with their direct cross, the stream's next windows in order.

    `following`, the windows heard after them, lends its power to their floors (see
    `direct_sound.NoiseFloor`).
    """
    following_power = None if following is None else following.pair_power
    direct = direct_sound.weigh(frame_cross, window.pair_power, window.cross, following_power)
    return replace(window, direct=direct)


def joined(parts: list[WindowSpectra]) -> WindowSpectra:
    """The windows of several spectra (none with direct sound), one after the other.

    Their onset cross spectra are joined too when every part has them.
    """
    if len(parts) == 1:
        return parts[0]
    onsets = [part.onset for part in parts if part.onset is not None]
    return WindowSpectra(
        np.concatenate([part.cross for part in parts]),
        np.concatenate([part.power0 for part in parts]),
        np.concatenate([part.power1 for part in parts]),
        np.concatenate([part.energy_dbfs for part in parts]),
        onset=np.concatenate(onsets) if len(onsets) == len(parts) else None,
    )


def windows_of(spectra: WindowSpectra, windows: slice) -> WindowSpectra:
    """Some of the windows of spectra without direct sound."""
    return WindowSpectra(
        spectra.cross[windows],
        spectra.power0[windows],
        spectra.power1[windows],
        spectra.energy_dbfs[windows],
        onset=None if spectra.onset is None else spectra.onset[windows],
    )
