"""Delay-estimation benchmark: sector accuracy against SNR, and throughput on one core.

Run from backend/: ``uv run python ../bench/bench_delay.py [--quick] [--out DIR]``.
See bench/README.md for the setup and what each figure means.
"""

from __future__ import annotations

import os

for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_variable] = "1"  # one core: set before numpy loads its BLAS

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from fractions import Fraction  # noqa: E402
from pathlib import Path  # noqa: E402

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402
import scipy.fft  # noqa: E402
import scipy.signal  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402

from earshot.audio.block import Block  # noqa: E402
from earshot.dsp.estimator import DelayEstimator, lag_rate_hz  # noqa: E402
from earshot.dsp.geometry import PairGeometry  # noqa: E402
from earshot.dsp.sectors import SectorMap  # noqa: E402
from earshot.dsp.spectra import FrameLayout  # noqa: E402
from earshot.params import Parameters, WeightingName  # noqa: E402
from earshot.sim.freefield import PointSource, add_white_noise, render_free_field  # noqa: E402
from earshot.sim.signals import (  # noqa: E402
    SignalGenerator,
    beeper,
    broadband,
    knocking,
    voice,
)
from speech import espeak_takes  # noqa: E402

FloatArray = npt.NDArray[np.float64]

RATE_HZ = 48000.0
SPEED_OF_SOUND_M_S = 343.0
MICS_M = ((0.0, 0.10), (0.0, -0.10))
SOURCE_DISTANCE_M = 3.0
SOURCE_LEVEL_DBFS = -20.0  # at 1 m: about -29.5 dBFS at the pair, far above T
FOCUS_HALF_ANGLE_RAD = math.radians(60.0)
PAPER_SNR_DB = -8.0
HOLDS_SHARE = 0.9
LEAD_S = 0.02  # rendered, then cut, so every window starts with sound already arriving
WEIGHTINGS: tuple[WeightingName, ...] = ("phat", "phat-beta", "scot", "none")
"""The weightings of the SNR curves. phat-snr is not among them: its floor and tail carry
over from one window to the next, and the curves feed one estimator windows of other
directions and SNRs in turn, which no stream of a robot's would hear."""
TIMED_WEIGHTINGS: tuple[WeightingName, ...] = ("phat-snr", *WEIGHTINGS)
"""The weightings timed: every one, the default (phat-snr, with its noise floor) first."""


@dataclasses.dataclass(frozen=True)
class Setup:
    """How much the run measures: full, or --quick."""

    directions: int
    windows_per_direction: int
    snrs_db: tuple[float, ...]
    throughput_audio_s: float
    throughput_repeats: int


FULL = Setup(40, 8, tuple(float(s) for s in range(-20, 21, 2)), 180.0, 3)
QUICK = Setup(12, 4, tuple(float(s) for s in range(-20, 21, 4)), 30.0, 2)


def drop_pauses(signal: FloatArray, threshold_db: float = 35.0) -> FloatArray:
    """Keep the 10 ms frames within `threshold_db` of the signal's loud frames, joined."""
    frame = round(0.01 * RATE_HZ)
    frames = signal[: signal.size // frame * frame].reshape(-1, frame)
    level_db = 10 * np.log10(np.mean(frames**2, axis=1) + 1e-30)
    keep = level_db > np.percentile(level_db, 95) - threshold_db
    joined: FloatArray = frames[keep].ravel()
    return joined / math.sqrt(float(np.mean(joined**2)))


def espeak_speech(duration_s: float) -> FloatArray:
    """Real synthesised speech from espeak-ng, at 48 kHz, until `duration_s` is filled."""
    pieces: list[FloatArray] = []
    total_s = 0.0
    for samples, rate_hz in espeak_takes():
        ratio = Fraction(int(RATE_HZ), int(rate_hz))
        resampled = scipy.signal.resample_poly(samples, ratio.numerator, ratio.denominator)
        pieces.append(drop_pauses(resampled))
        total_s += pieces[-1].size / RATE_HZ
        if total_s >= duration_s:
            break
    return np.concatenate(pieces)


def pause_free(
    generate: SignalGenerator, duration_s: float, rng: np.random.Generator
) -> FloatArray:
    """A generator's signal without its pauses, at least `duration_s` long."""
    pieces: list[FloatArray] = []
    while sum(piece.size for piece in pieces) < duration_s * RATE_HZ:
        pieces.append(drop_pauses(generate(RATE_HZ, 30.0, rng)))
    return np.concatenate(pieces)


def source_signals(
    duration_s: float, rng: np.random.Generator
) -> tuple[dict[str, FloatArray], str]:
    """Each benchmarked source kind, without its pauses, and where the speech came from."""
    if shutil.which("espeak-ng"):
        speech, speech_from = espeak_speech(duration_s), "espeak-ng (real synthesised speech)"
    else:
        speech = pause_free(voice, duration_s, rng)
        speech_from = "sim.signals.voice (espeak-ng is not on PATH)"
    signals = {
        "broadband": pause_free(broadband, duration_s, rng),
        "speech": speech,
        "knocking": pause_free(knocking, duration_s, rng),
        "beeper 3.2 kHz": pause_free(beeper, duration_s, rng),
    }
    return {
        name: signal[: round(duration_s * RATE_HZ)] for name, signal in signals.items()
    }, speech_from


Shares = dict[str, dict[str, list[float]]]
"""Source kind → weighting → a share of windows at each SNR."""


@dataclasses.dataclass(frozen=True)
class Curve:
    """The SNR curve: which windows came out right, and which had no peak at all."""

    snrs_db: tuple[float, ...]
    windows: int
    speech_from: str
    right: Shares
    no_peak: Shares


def snr_curve(setup: Setup, console: Console) -> Curve:
    """Share of windows with the right sector, by source kind, weighting and SNR."""
    geometry = PairGeometry.from_mics(MICS_M, RATE_HZ, SPEED_OF_SOUND_M_S)
    params = Parameters()
    sectors = SectorMap(geometry, params.sector_width_rad)
    window_s = FrameLayout.for_rate(RATE_HZ, params).window_frames / RATE_HZ
    clip_s = setup.windows_per_direction * window_s + LEAD_S
    rng = np.random.default_rng(20050713)
    directions_rad = rng.uniform(-FOCUS_HALF_ANGLE_RAD, FOCUS_HALF_ANGLE_RAD, setup.directions)
    signals, speech_from = source_signals(setup.directions * clip_s, rng)
    estimators = {w: DelayEstimator(geometry, Parameters(weighting=w)) for w in WEIGHTINGS}
    lead = round(LEAD_S * RATE_HZ)
    clip = round(clip_s * RATE_HZ)
    windows = setup.directions * setup.windows_per_direction
    right: Shares = {}
    no_peak: Shares = {}
    for kind_index, (kind, signal) in enumerate(signals.items()):
        right_count = {w: np.zeros(len(setup.snrs_db)) for w in WEIGHTINGS}
        no_peak_count = {w: np.zeros(len(setup.snrs_db)) for w in WEIGHTINGS}
        for d, direction_rad in enumerate(directions_rad):
            position_m = (
                SOURCE_DISTANCE_M * math.cos(direction_rad),
                SOURCE_DISTANCE_M * math.sin(direction_rad),
            )
            source = PointSource(position_m, signal[d * clip : (d + 1) * clip], SOURCE_LEVEL_DBFS)
            clean = render_free_field([source], MICS_M, RATE_HZ, clip_s, SPEED_OF_SOUND_M_S)
            clean64 = clean[:, lead:].astype(np.float64)
            true_lag = (math.dist(MICS_M[1], position_m) - math.dist(MICS_M[0], position_m)) * (
                RATE_HZ / SPEED_OF_SOUND_M_S
            )
            true_sector = sectors.sector_of_lag(true_lag).index
            for s, snr_db in enumerate(setup.snrs_db):
                noise_rng = np.random.default_rng((kind_index, d, s))
                noisy = add_white_noise(clean64, snr_db, noise_rng).astype(np.float32)
                block = Block(noisy, RATE_HZ, 0.0)
                for weighting, estimator in estimators.items():
                    for observation in estimator.observe(block):
                        if not observation.peaks:
                            no_peak_count[weighting][s] += 1
                        elif sectors.sector_of_lag(observation.peaks[0].lag_samples).index == (
                            true_sector
                        ):
                            right_count[weighting][s] += 1
        right[kind] = {w: (right_count[w] / windows).tolist() for w in WEIGHTINGS}
        no_peak[kind] = {w: (no_peak_count[w] / windows).tolist() for w in WEIGHTINGS}
        console.print(f"  measured {kind}: {windows} windows per SNR and weighting")
    return Curve(setup.snrs_db, windows, speech_from, right, no_peak)


def holds_at(snrs_db: tuple[float, ...], share: list[float]) -> float | None:
    """The lowest SNR from which on every higher SNR has at least HOLDS_SHARE right."""
    lowest = None
    for snr_db, value in sorted(zip(snrs_db, share, strict=True), reverse=True):
        if value < HOLDS_SHARE:
            break
        lowest = snr_db
    return lowest


def print_snr_curve(console: Console, curve: Curve) -> None:
    """Print the curve (percent right per weighting), where each weighting holds, and why not."""
    console.print(f"speech source: {curve.speech_from}")
    detail = Table(title=f"windows with the right sector, % ({curve.windows} windows per cell)")
    detail.add_column("SNR dB", justify="right")
    for kind in curve.right:
        detail.add_column(f"{kind}\n" + " ".join(w[:5] for w in WEIGHTINGS), justify="right")
    for s, snr_db in enumerate(curve.snrs_db):
        cells = [
            " ".join(f"{100 * by_weighting[w][s]:5.0f}" for w in WEIGHTINGS)
            for by_weighting in curve.right.values()
        ]
        detail.add_row(f"{snr_db:+.0f}", *cells)
    console.print(detail)
    holds = Table(
        title=f"lowest SNR (dB) from which ≥ {HOLDS_SHARE:.0%} of windows have the right sector"
    )
    holds.add_column("source")
    for weighting in WEIGHTINGS:
        holds.add_column(weighting, justify="right")
    holds.add_column("paper", justify="right")
    for kind, by_weighting in curve.right.items():
        cells = []
        for weighting in WEIGHTINGS:
            holds_db = holds_at(curve.snrs_db, by_weighting[weighting])
            cells.append("never" if holds_db is None else f"{holds_db:+.0f}")
        holds.add_row(kind, *cells, f"{PAPER_SNR_DB:+.0f}")
    console.print(holds)
    if PAPER_SNR_DB not in curve.snrs_db:
        return
    s = curve.snrs_db.index(PAPER_SNR_DB)
    why = Table(title=f"at the paper's {PAPER_SNR_DB:+.0f} dB: % right / no peak / wrong sector")
    why.add_column("source")
    for weighting in WEIGHTINGS:
        why.add_column(weighting, justify="right")
    for kind, by_weighting in curve.right.items():
        cells = []
        for weighting in WEIGHTINGS:
            right, silent = by_weighting[weighting][s], curve.no_peak[kind][weighting][s]
            cells.append(
                f"{100 * right:.0f} / {100 * silent:.0f} / {100 * (1 - right - silent):.0f}"
            )
        why.add_row(kind, *cells)
    console.print(why)


def plot_snr_curve(path: Path, curve: Curve) -> None:
    """Plot one subplot per source kind, one line per weighting, the paper's -8 dB dashed."""
    figure, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True, sharey=True)
    for axis, (kind, by_weighting) in zip(axes.ravel(), curve.right.items(), strict=True):
        for weighting, share in by_weighting.items():
            axis.plot(curve.snrs_db, 100 * np.array(share), marker=".", label=weighting)
        axis.axvline(PAPER_SNR_DB, color="black", linestyle="--", linewidth=1, label="paper: -8 dB")
        axis.axhline(100 * HOLDS_SHARE, color="grey", linestyle=":", linewidth=1)
        axis.set_title(kind if kind != "speech" else f"speech: {curve.speech_from.split(' (')[0]}")
        axis.set_ylim(0, 102)
        axis.grid(alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel("SNR at mic 0, full band, while the source sounds (dB)")
    for axis in axes[:, 0]:
        axis.set_ylabel("windows with the right 7.5° sector (%)")
    axes[0, 0].legend(loc="lower right")
    figure.suptitle("GCC delay estimation: 20 cm pair, 48 kHz, 0.25 s windows, source 3 m away")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def observe_all(estimator: DelayEstimator, blocks: list[Block]) -> None:
    """Run the estimator over every block, as a live agent does."""
    for _ in estimator.observe_stream(blocks):
        pass


def throughput(setup: Setup, console: Console) -> None:
    """Seconds of stereo audio the estimator handles per second of one core, and the FFT floor."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    geometry = PairGeometry.from_mics(MICS_M, RATE_HZ, SPEED_OF_SOUND_M_S)
    params = Parameters()
    layout = FrameLayout.for_rate(RATE_HZ, params)
    rng = np.random.default_rng(7)
    frames = (
        round(setup.throughput_audio_s * RATE_HZ) // layout.window_frames * layout.window_frames
    )
    audio_s = frames / RATE_HZ
    source = PointSource((2.0, 1.5), broadband(RATE_HZ, audio_s, rng), SOURCE_LEVEL_DBFS)
    clean = render_free_field([source], MICS_M, RATE_HZ, audio_s, SPEED_OF_SOUND_M_S)
    samples = add_white_noise(clean.astype(np.float64), 0.0, rng).astype(np.float32)

    def time_best(work: Callable[[], object]) -> tuple[float, float]:
        best_wall_s, best_cpu_s = math.inf, math.inf
        for _ in range(setup.throughput_repeats):
            wall_start_s, cpu_start_s = time.perf_counter(), time.process_time()
            work()
            best_wall_s = min(best_wall_s, time.perf_counter() - wall_start_s)
            best_cpu_s = min(best_cpu_s, time.process_time() - cpu_start_s)
        return best_wall_s, best_cpu_s

    rows: list[tuple[str, float, float]] = []
    for weighting in TIMED_WEIGHTINGS:
        estimator = DelayEstimator(geometry, Parameters(weighting=weighting))
        for block_s in (params.window_s, 10.0):
            step = round(block_s * RATE_HZ)
            blocks = [
                Block(samples[:, i : i + step], RATE_HZ, i / RATE_HZ)
                for i in range(0, frames, step)
            ]
            wall_s, cpu_s = time_best(functools.partial(observe_all, estimator, blocks))
            rows.append((f"{weighting}, {block_s:g} s blocks", wall_s, cpu_s))
    taper = scipy.signal.get_window("hann", layout.frame_len).astype(np.float32)
    windows = samples.reshape(2, -1, layout.window_frames)
    framed = np.lib.stride_tricks.sliding_window_view(windows, layout.frame_len, axis=2)
    framed = framed[:, :, :: layout.hop][:, :, : layout.frames_per_window]
    tapered = np.ascontiguousarray(framed * taper)
    chunks = np.array_split(tapered, max(1, round(audio_s / 10.0)), axis=1)
    floor_wall_s, floor_cpu_s = time_best(lambda: [scipy.fft.rfft(c, axis=-1) for c in chunks])

    table = Table(
        title=(
            f"throughput on one core: {audio_s:.0f} s of 48 kHz stereo, {layout.frame_len}-sample "
            f"frames, hop {layout.hop}, best of {setup.throughput_repeats}"
        )
    )
    for column in (
        "what",
        "audio s",
        "wall s",
        "cpu s",
        "× real time",
        "FFT floor × real time",
        "estimator / floor",
    ):
        table.add_column(column, justify="right" if column != "what" else "left")
    floor_x = audio_s / floor_cpu_s
    for name, wall_s, cpu_s in rows:
        table.add_row(
            name,
            f"{audio_s:.0f}",
            f"{wall_s:.3f}",
            f"{cpu_s:.3f}",
            f"{audio_s / cpu_s:,.0f}×",
            f"{floor_x:,.0f}×",
            f"{cpu_s / floor_cpu_s:.1f}",
        )
    table.add_row(
        "FFT floor (bare rfft)",
        f"{audio_s:.0f}",
        f"{floor_wall_s:.3f}",
        f"{floor_cpu_s:.3f}",
        f"{floor_x:,.0f}×",
        f"{floor_x:,.0f}×",
        "1.0",
    )
    console.print(table)
    aim_met = all(audio_s / cpu_s >= 1000.0 for _, _, cpu_s in rows)
    console.print(f"aim ≥ 1000× real time on one core: {'met' if aim_met else 'NOT met'}")
    # A 16 kHz recorder's audio: its lags are counted at 48 kHz (`lag_rate_hz`).
    slow_rate_hz = 16000.0
    slow = scipy.signal.resample_poly(samples, 1, 3, axis=1).astype(np.float32)
    slow_estimator = DelayEstimator(
        PairGeometry.from_mics(MICS_M, lag_rate_hz(slow_rate_hz), SPEED_OF_SOUND_M_S),
        params,
        slow_rate_hz,
    )
    step = round(10.0 * slow_rate_hz)
    slow_blocks = [
        Block(slow[:, i : i + step], slow_rate_hz, i / slow_rate_hz)
        for i in range(0, slow.shape[1], step)
    ]
    _, slow_cpu_s = time_best(functools.partial(observe_all, slow_estimator, slow_blocks))
    console.print(
        f"{params.weighting} on 16 kHz audio (lags counted at 48 kHz), 10 s blocks: "
        f"{audio_s / slow_cpu_s:,.0f}× real time on one core"
    )


def main() -> None:
    """Parse the arguments, run both benchmarks, print the figures and write the plot."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer directions, SNRs and seconds")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    arguments = parser.parse_args()
    setup = QUICK if arguments.quick else FULL
    console = Console(width=120)
    arguments.out.mkdir(parents=True, exist_ok=True)
    started_s = time.perf_counter()
    console.rule("1. SNR curve")
    console.print(
        f"20 cm pair, {RATE_HZ:g} Hz, c = {SPEED_OF_SOUND_M_S:g} m/s; source "
        f"{SOURCE_DISTANCE_M:g} m away at {setup.directions} random directions within ±60° of "
        f"broadside, {setup.windows_per_direction} windows each; "
        "default Parameters except the weighting"
    )
    curve = snr_curve(setup, console)
    print_snr_curve(console, curve)
    plot_path = arguments.out / "snr_curve.png"
    plot_snr_curve(plot_path, curve)
    (arguments.out / "snr_curve.json").write_text(json.dumps(dataclasses.asdict(curve), indent=1))
    console.print(f"wrote {plot_path}")
    console.rule("2. Throughput")
    throughput(setup, console)
    console.print(f"bench took {time.perf_counter() - started_s:.0f} s")


if __name__ == "__main__":
    main()
