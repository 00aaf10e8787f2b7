"""The delay-estimation stage: blocks of stereo audio in, observations out."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from earshot.audio.block import Block
from earshot.dsp.diffuse_field import diffuse_field_coherence
from earshot.dsp.direct_sound import NOISE_FLOOR_LOOKAHEAD_WINDOWS, DirectSound
from earshot.dsp.frame_dominance import frame_dominant_peaks
from earshot.dsp.gcc import diffuse_field_weights, direct_sound_heard, weighted_spectrum
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.onsets import (
    TONE_HELD_SHARE,
    OnsetLayout,
    ToneOnset,
    onset_cross,
    onset_phased,
    tone_onset,
)
from earshot.dsp.peaks import Peak, PeakFinder, noise_deviation
from earshot.dsp.phase_kernel import FrameVotes, frame_votes, voting_alpha
from earshot.dsp.spectra import (
    ComplexArray,
    FrameLayout,
    RealArray,
    WindowSpectra,
    joined,
    window_and_frame_spectra,
    windows_of,
    with_direct_sound,
)
from earshot.params import Parameters


@dataclass(frozen=True)
class Observation:
    """What one analysis window (or a whole recording) says about sound directions.

    `t_s` is the robot-clock time of the middle of the audio it was computed from;
    `evidence` the normalised correlation at every integer lag -K … K (the compact
    record the map can be recomputed from) and `noise_deviation` its standard deviation
    were there only uncorrelated noise; `peaks` the detected sources, strongest first,
    empty when nothing passed the energy threshold and the significance threshold. With
    the phase kernel (`phat-snr`), the peaks after the strongest are the sources that
    are the strongest of frames of their own (`dsp.frame_dominance`), scored by their
    significance in those frames; otherwise the correlation's further peaks.
    """

    t_s: float
    duration_s: float
    energy_dbfs: float
    evidence: RealArray
    noise_deviation: float
    peaks: tuple[Peak, ...]


@dataclass(frozen=True)
class _HeardFrames:
    """The windows (indices, ascending) whose direct sound was heard, and their frames' votes."""

    windows: npt.NDArray[np.intp]
    votes: FrameVotes


@dataclass(frozen=True)
class _Waiting:
    """Windows heard and not yet judged: their spectra, their frames' cross, their middles."""

    spectra: WindowSpectra
    frame_cross: ComplexArray
    middles_s: npt.NDArray[np.float64]


LAG_RATE_MIN_HZ = 48000.0
"""Lags are counted at this rate at least, whatever rate the audio was recorded at."""


def lag_rate_hz(audio_rate_hz: float) -> float:
    """The rate a recording's lags are counted at: its own, or `LAG_RATE_MIN_HZ` if higher.

    A 300 Hz–5 kHz band holds the same information recorded at 16 kHz as at 48 kHz, and
    the correlation is a sum over the band's bins, given at any lag: counted in 16 kHz
    samples, its peaks were placed between samples three times as far apart (by a
    parabola the per-bin vote's sharp peak biases), and a source's bearing came out
    coarser than the recording holds.
    """
    return max(float(audio_rate_hz), LAG_RATE_MIN_HZ)


class DelayEstimator:
    """GCC delay estimation for one microphone pair at one sample rate."""

    def __init__(
        self, geometry: PairGeometry, params: Parameters, audio_rate_hz: float | None = None
    ) -> None:
        """Prepare frame layout and peak search for this pair and these parameters.

        The audio comes at `audio_rate_hz` (by default the pair's rate); lags, the
        evidence's and the peaks', are counted at the pair's `sample_rate_hz`, which may
        be higher (see `lag_rate_hz`).
        """
        self.geometry = geometry
        self.params = params
        self.audio_rate_hz = geometry.sample_rate_hz if audio_rate_hz is None else audio_rate_hz
        if not 0.0 < self.audio_rate_hz <= geometry.sample_rate_hz:
            raise ValueError(
                f"audio at {self.audio_rate_hz:g} Hz for lags counted at "
                f"{geometry.sample_rate_hz:g} Hz: the audio's rate is positive and not higher"
            )
        self.layout = FrameLayout.for_rate(self.audio_rate_hz, params)
        omega_rad = 2.0 * math.pi * self.layout.band_frequencies_hz / geometry.sample_rate_hz
        self.peak_finder = PeakFinder(
            omega_rad,
            geometry.sample_rate_hz,
            geometry.max_lag_samples,
            params.upsampling,
            params.max_sources,
            params.peak_significance_min,
            params.secondary_peak_ratio_min,
        )
        coherence = diffuse_field_coherence(
            self.layout.band_frequencies_hz, geometry.spacing_m, geometry.speed_of_sound_m_s
        )
        self.kernel_alpha = voting_alpha(params)
        """The nonlinear GCC's α (see `dsp.phase_kernel`); 0 for the plain correlation."""
        self.direct_sound = (
            DirectSound(
                self.layout,
                params,
                coherence if params.diffuse_field_subtraction else None,
                keep_frames=self.kernel_alpha > 0.0,
            )
            if params.weighting == "phat-snr"
            else None
        )
        self.bin_weights = (
            diffuse_field_weights(coherence) if params.diffuse_field_weighting else None
        )
        self.onset_layout = OnsetLayout(self.layout, params) if params.tone_onsets else None
        """How windows are cut into onset frames (see `dsp.onsets`); None: no onset votes."""
        self.onset_finder = (
            None
            if self.onset_layout is None
            else PeakFinder(
                2.0 * math.pi * self.onset_layout.band_frequencies_hz / geometry.sample_rate_hz,
                geometry.sample_rate_hz,
                geometry.max_lag_samples,
                params.upsampling,
                1,
                params.peak_significance_min,
            )
        )
        self._onset_tail: tuple[float, RealArray] | None = None
        """When the last block's whole windows ended, and their last samples (see
        `_memory_before`)."""
        self._tone_onset: ToneOnset | None = None
        """The onset of the tone heard now (see `_held_tone_onsets`)."""
        self.lookahead_windows = 0 if self.direct_sound is None else NOISE_FLOOR_LOOKAHEAD_WINDOWS
        """Windows `hear` holds each window back for: those its floor looks ahead to."""
        self._waiting: _Waiting | None = None

    def hear(self, block: Block) -> list[Observation]:
        """The observations of the stream's windows that can be judged, the block heard.

        With `phat-snr`, a window is judged against the windows around it (see
        `direct_sound.NoiseFloor`): it waits until the `lookahead_windows` after it are
        heard, so a stream is judged alike however it is cut into blocks. `flush` judges
        the ones still waiting when the stream ends or pauses. A partial window at the
        block's end is left out.
        """
        return self._observations(*self._heard(block))

    def flush(self) -> list[Observation]:
        """The observations of the windows still waiting for the ones after them (see `hear`).

        For the end of a stream, or a pause in it: the windows are judged with what came
        after them; the floor and tail remember them for what comes next.
        """
        if self._waiting is None:
            return []
        return self._observations(*self._judged_rest())

    def observe(self, block: Block) -> list[Observation]:
        """An observation per whole window of a block heard whole: `hear`, then `flush`."""
        return self.hear(block) + self.flush()

    def observe_stream(self, blocks: Iterable[Block]) -> Iterator[Observation]:
        """An observation per whole window of a recording's blocks: `hear` each, then `flush`."""
        for block in blocks:
            yield from self.hear(block)
        yield from self.flush()

    def observe_recording(self, blocks: Iterable[Block]) -> Observation | None:
        """One observation for a whole recording: what a robot that stops and listens says.

        The weighted spectra of the windows whose energy passes the threshold (a tone's
        bins phased by its onset, as in a stream: see `_onset_placed`) are averaged, and
        the peaks are sought in that average; `t_s` is the middle of the
        audio, `energy_dbfs` the mean level of all its windows. None for no whole window.
        """
        bins = self.layout.band_bins.stop - self.layout.band_bins.start
        weighted_sum: ComplexArray = np.zeros(bins, dtype=np.complex64)
        magnitude_sum: RealArray = np.zeros(bins, dtype=np.float32)
        loud, windows, mean_square_sum = 0, 0, 0.0
        middles_s: list[float] = []
        for spectra, middles in self._recording_spectra(blocks):
            weighted = weighted_spectrum(self._onset_placed(spectra), self.params, self.bin_weights)
            passing = spectra.energy_dbfs >= self.params.energy_threshold_dbfs
            weighted_sum += weighted[passing].sum(axis=0)
            magnitude_sum += np.abs(weighted[passing]).sum(axis=0)
            loud += int(passing.sum())
            windows += spectra.energy_dbfs.size
            mean_square_sum += float(np.sum(10.0 ** (spectra.energy_dbfs / 10.0)))
            middles_s += middles.tolist()
        if windows == 0:
            return None
        weighted_mean: ComplexArray = (weighted_sum / max(loud, 1)).astype(np.complex64)
        evidence = self.peak_finder.evidence(weighted_mean[np.newaxis])[0]
        deviation = noise_deviation(magnitude_sum / max(loud, 1), max(loud, 1))
        peaks: tuple[Peak, ...] = ()
        if loud:
            peaks = self.peak_finder.find(weighted_mean, evidence, deviation)
        half_window_s = self.layout.window_frames / self.audio_rate_hz / 2.0
        first_s, last_s = min(middles_s) - half_window_s, max(middles_s) + half_window_s
        return Observation(
            t_s=(first_s + last_s) / 2,
            duration_s=last_s - first_s,
            energy_dbfs=10.0 * math.log10(max(mean_square_sum / windows, 1e-30)),
            evidence=evidence,
            noise_deviation=deviation,
            peaks=peaks,
        )

    def _recording_spectra(
        self, blocks: Iterable[Block]
    ) -> Iterator[tuple[WindowSpectra, npt.NDArray[np.float64]]]:
        """Each block's judged windows' spectra and middles, then those still waiting."""
        for block in blocks:
            yield self._heard(block)
        if self._waiting is not None:
            yield self._judged_rest()

    def _heard(self, block: Block) -> tuple[WindowSpectra, npt.NDArray[np.float64]]:
        """Take a block; the spectra (with their direct sound) and middles of those judged."""
        self._check(block)
        window, frame_cross = window_and_frame_spectra(block.samples, self.layout)
        if self.onset_layout is not None:
            # Only a window that reaches T can hold a tone (see `_held_tone_onsets`).
            loud = window.energy_dbfs >= self.params.energy_threshold_dbfs
            onset = onset_cross(block.samples, self.onset_layout, loud, self._memory_before(block))
            window = replace(window, onset=onset)
        window_s = self.layout.window_frames / block.sample_rate_hz
        middles_s: npt.NDArray[np.float64] = block.start_s + window_s * (
            np.arange(window.energy_dbfs.size, dtype=np.float64) + 0.5
        )
        if self.direct_sound is None:
            return window, middles_s
        waiting = self._waiting
        if waiting is not None:
            window = joined([waiting.spectra, window])
            frame_cross = np.concatenate([waiting.frame_cross, frame_cross])
            middles_s = np.concatenate([waiting.middles_s, middles_s])
        self._waiting = _Waiting(window, frame_cross, middles_s)
        return self._judged(max(0, middles_s.size - self.lookahead_windows))

    def _judged(self, ready: int) -> tuple[WindowSpectra, npt.NDArray[np.float64]]:
        """Judge the first `ready` waiting windows, the others lending them their power."""
        waiting = self._waiting
        assert waiting is not None
        assert self.direct_sound is not None
        rest = slice(ready, None)
        following = windows_of(waiting.spectra, rest)
        judged = with_direct_sound(
            windows_of(waiting.spectra, slice(0, ready)),
            waiting.frame_cross[:ready],
            self.direct_sound,
            following,
        )
        middles_s = waiting.middles_s[:ready]
        self._waiting = (
            None
            if ready == waiting.middles_s.size
            else _Waiting(following, waiting.frame_cross[rest], waiting.middles_s[rest])
        )
        return judged, middles_s

    def _judged_rest(self) -> tuple[WindowSpectra, npt.NDArray[np.float64]]:
        """Judge every waiting window (the stream ends or pauses)."""
        assert self._waiting is not None
        return self._judged(self._waiting.middles_s.size)

    def _observations(
        self, spectra: WindowSpectra, middles_s: npt.NDArray[np.float64]
    ) -> list[Observation]:
        """The observations of judged windows: evidence, deviation, peaks of the loud ones.

        Each held tone's bins are first phased by its onset (see `_onset_placed`).
        """
        if middles_s.size == 0:
            return []
        spectra = self._onset_placed(spectra)
        weighted = weighted_spectrum(spectra, self.params, self.bin_weights)
        deviations = np.array([noise_deviation(np.abs(row)) for row in weighted])
        correlation = self.peak_finder.evidence(weighted)
        evidence, frames = self._evidence(spectra, correlation, deviations)
        window_s = self.layout.window_frames / self.audio_rate_hz
        observations = []
        for w, energy_dbfs in enumerate(spectra.energy_dbfs):
            deviation = float(deviations[w])
            peaks: tuple[Peak, ...] = ()
            if energy_dbfs >= self.params.energy_threshold_dbfs:
                peaks = self.peak_finder.find(weighted[w], correlation[w], deviation)
                if peaks and frames is not None:
                    peaks = (peaks[0], *self._frame_dominant(frames, w, peaks[0], deviation))
            observations.append(
                Observation(
                    t_s=float(middles_s[w]),
                    duration_s=window_s,
                    energy_dbfs=float(energy_dbfs),
                    evidence=evidence[w],
                    noise_deviation=deviation,
                    peaks=peaks,
                )
            )
        return observations

    def _evidence(
        self,
        spectra: WindowSpectra,
        correlation: RealArray,
        deviations: npt.NDArray[np.float64],
    ) -> tuple[RealArray, _HeardFrames | None]:
        """Each window's evidence at the integer lags, and its frames' votes (with a kernel).

        With a phase kernel, the windows that phat-snr weighs by their direct sound get
        the nonlinear GCC of their frames (`phase_kernel.FrameVotes.evidence`, at the
        correlation's own deviation); the others, weighed as PHAT weighs them, keep the
        plain correlation. A window's own peaks are the correlation's either way, refined
        on its spectrum: the evidence is what poses average and corroborate with. The
        frames' votes, kept, seek the window's further sources (see `_frame_dominant`);
        without a kernel there are none, and a window's further peaks stay the
        correlation's.
        """
        direct = spectra.direct
        if self.kernel_alpha <= 0.0 or direct is None:
            return correlation, None
        # The direct sound keeps its frames whenever the kernel is on (see __init__).
        assert direct.frame_share is not None
        assert direct.frame_phase is not None
        heard = np.flatnonzero(direct_sound_heard(direct.share))
        evidence = correlation.copy()
        weight = direct.frame_share[heard]
        if self.bin_weights is not None:
            weight = weight * self.bin_weights
        votes = frame_votes(
            direct.frame_phase[heard],
            weight.astype(np.float32),
            self.peak_finder.integer_steering,
            self.kernel_alpha,
        )
        evidence[heard] = votes.evidence(deviations[heard])
        return evidence, _HeardFrames(heard, votes)

    def _frame_dominant(
        self, frames: _HeardFrames, window: int, strongest: Peak, deviation: float
    ) -> tuple[Peak, ...]:
        """The window's further sources, those strongest in frames of their own.

        See `dsp.frame_dominance`; a window whose direct sound was not heard has none.
        """
        row = int(np.searchsorted(frames.windows, window))
        if row >= frames.windows.size or frames.windows[row] != window:
            return ()
        return frame_dominant_peaks(
            frames.votes.significance(row),
            strongest.lag_samples,
            self.peak_finder.main_lobe_half_width,
            self.geometry.max_lag_samples,
            self.params.peak_significance_min,
            self.params.max_sources - 1,
            deviation,
            self.geometry.sample_rate_hz,
        )

    def _memory_before(self, block: Block) -> RealArray | None:
        """The samples heard just before the block, if it follows the last one heard.

        The onset frames' memory (`OnsetLayout.memory_samples`); None for a stream's
        first block, or one that does not start where the last one's whole windows ended.
        Keeps this block's own last samples for the next one.
        """
        assert self.onset_layout is not None
        tail, self._onset_tail = self._onset_tail, None
        whole = self.layout.window_count(block.frames) * self.layout.window_frames
        memory = self.onset_layout.memory_samples
        if whole >= memory:
            end_s = block.start_s + whole / block.sample_rate_hz
            self._onset_tail = (end_s, block.samples[:, whole - memory : whole].copy())
        if tail is None or abs(tail[0] - block.start_s) > 0.5 / block.sample_rate_hz:
            return None
        return tail[1]

    def _onset_placed(self, spectra: WindowSpectra) -> WindowSpectra:
        """The judged windows' spectra, each held tone's bins phased as its onset was heard.

        See `onsets.onset_phased`; the windows are taken in stream order, each once.
        """
        return onset_phased(
            spectra,
            self._held_tone_onsets(spectra),
            self.layout.band_frequencies_hz,
            self.peak_finder.omega_rad,
        )

    def _held_tone_onsets(self, spectra: WindowSpectra) -> list[ToneOnset | None]:
        """Each window's tone onset held: its own, or the one its sound began with.

        A window whose onset votes hold a tone's (`onsets.tone_onset`) holds that one
        from then on; a window below the energy threshold T ends the sound, and with it
        the onset held.
        """
        if spectra.onset is None or self.onset_layout is None or self.onset_finder is None:
            return [None] * spectra.energy_dbfs.size
        held: list[ToneOnset | None] = []
        frequencies_hz = self.layout.band_frequencies_hz
        pair_power = spectra.pair_power
        for window, energy_dbfs in enumerate(spectra.energy_dbfs):
            began = tone_onset(spectra.onset[window], self.onset_layout, self.onset_finder)
            kept = self._tone_onset
            if began is not None:
                power = float(pair_power[window, began.bins(frequencies_hz)].sum())
                kept = replace(began, power=power)
            elif kept is not None:
                power = float(pair_power[window, kept.bins(frequencies_hz)].sum())
                if power < TONE_HELD_SHARE * kept.power:
                    kept = None
            if energy_dbfs < self.params.energy_threshold_dbfs:
                kept = None
            self._tone_onset = kept
            held.append(kept)
        return held

    def _check(self, block: Block) -> None:
        if block.channels != 2:
            raise ValueError(f"a microphone pair needs 2 channels, the block has {block.channels}")
        if block.sample_rate_hz != self.audio_rate_hz:
            raise ValueError(
                f"block at {block.sample_rate_hz:g} Hz, estimator built for "
                f"{self.audio_rate_hz:g} Hz"
            )
