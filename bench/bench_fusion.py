"""Fusion speed: measurements fused per second into an 800 × 800 grid with D = 5 m.

Prints, per sensor model, the rate for a robot that stops and listens (8 readings per
pose, the usual mission) and for one that never stands still (every reading a new pose,
the worst case), both on one core; the time to re-fuse a 100 000-measurement mission
from scratch (what a live parameter change costs: wall seconds, with each pose applied
by a thread of its own as `Fusion.add_all` does it, and on one thread); and the floor
set by memory traffic: the same bytes the update of one pose touches, moved by bare
numpy copies over the same footprint (one window, so cache-warm: a floor, not a
reachable rate). Both for windows whose evidence holds the peaks they claim and for the
old synthetic windows that claim peaks their evidence does not hold (see `mission`).
Then what bounds the rate: per pose of the moving robot, the time in the compiled
per-cell kernel (its calls replayed alone) and the time in Python around it. And what
corroborating a candidate against every pose of the re-fused mission costs
(`fusion.corroboration`, once per candidate at every candidate refresh). With
``--set NAME=VALUE`` every model runs with that parameter too (``source_height_m=0.1``:
the bent zones of victims lying below the pairs).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import math
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import evidence_peaks
from earshot.fusion import fuse
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry
from earshot.fusion.measurement import Measurement
from earshot.params import Parameters, with_overrides
from parameter_settings import add_settings_option, checked_settings

GRID = GridGeometry(0.0, 0.0, 0.05, 800, 800)
RANGE_M = 5.0


def mission(
    count: int, readings_per_pose: int, seed: int = 1, held: bool = True
) -> list[Measurement]:
    """A robot wandering the 40 m grid, hearing a source now and then.

    With `held`, every reading is what a pair would hear: a source in a random
    direction puts a lobe at its lag into the evidence of the 60 % of windows that hear
    it, and the peaks the window claims are the ones `evidence_peaks` finds there; the
    other windows are quiet (below T), so every pose changes the map. Without it, the
    old synthetic windows: noise evidence claiming a peak at a random lag, all loud, so
    the pose's mean (the log-odds and soft models' look) mostly holds nothing and the
    pose changes nothing.
    """
    rng = np.random.default_rng(seed)
    measurements = []
    pose_count = math.ceil(count / readings_per_pose)
    xs, ys = rng.uniform(6.0, 34.0, pose_count), rng.uniform(6.0, 34.0, pose_count)
    axes = rng.uniform(-math.pi, math.pi, pose_count)
    directions = rng.uniform(-math.pi, math.pi, pose_count)
    params = Parameters()
    for i in range(count):
        p = i // readings_per_pose
        pair = PairGeometry(0.2, float(axes[p]), (float(xs[p]), float(ys[p])), 48000.0, 343.0)
        detected = rng.random() < 0.6
        evidence = rng.normal(0.0, 0.05, 57).astype(np.float32)
        if not held:
            lag = float(rng.uniform(-20, 20))
            peaks: tuple[tuple[float, float], ...] = ((lag, 0.5),) if detected else ()
            energy = -30.0
        elif detected:
            source_lag = pair.lag_samples_of_direction(float(directions[p]))
            lags = np.arange(-28, 29)
            evidence += (0.6 * np.exp(-(((lags - source_lag) / 1.5) ** 2))).astype(np.float32)
            peaks = evidence_peaks(
                evidence,
                0.05,
                pair.max_lag_samples,
                params.peak_significance_min,
                params.max_sources,
                params.secondary_peak_ratio_min,
            )
            energy = -30.0
        else:
            peaks, energy = (), -70.0
        measurements.append(
            Measurement(
                robot="r1",
                t_s=0.25 * i,
                pair=pair,
                energy_dbfs=energy,
                evidence=evidence,
                noise_deviation=0.05,
                peak_lags_samples=tuple(lag for lag, _ in peaks),
                peak_scores=tuple(score for _, score in peaks),
            )
        )
    return measurements


def fused_in_turn(measurements: list[Measurement], params: Parameters) -> Fusion:
    """The measurements fused into a fresh grid on one thread, each pose applied in turn."""
    fusion = Fusion(GRID, params)
    for measurement in measurements:
        fusion.add(measurement)
    fusion.flush()
    return fusion


def timed_fusion(measurements: list[Measurement], params: Parameters) -> tuple[Fusion, float]:
    """The measurements fused on one thread, and the CPU seconds it took (one core's)."""
    start = time.process_time()
    fusion = fused_in_turn(measurements, params)
    return fusion, time.process_time() - start


def refuse_seconds(
    measurements: list[Measurement], params: Parameters, repeats: int = 3
) -> tuple[Fusion, float, float]:
    """A re-fuse from scratch, and the wall seconds (best of `repeats`) it takes.

    Wall seconds: what the operator waits. As `Fusion.add_all` does it (each pose
    applied by a thread of its own while the next is composed), and on one thread with
    every pose applied in turn (`fused_in_turn`).
    """
    pipelined_s, in_turn_s = math.inf, math.inf
    for _ in range(repeats):
        fusion = Fusion(GRID, params)
        start = time.perf_counter()
        fusion.add_all(measurements)
        pipelined_s = min(pipelined_s, time.perf_counter() - start)
        start = time.perf_counter()
        fused_in_turn(measurements, params)
        in_turn_s = min(in_turn_s, time.perf_counter() - start)
    return fusion, pipelined_s, in_turn_s


def fuse_seconds(measurements: list[Measurement], params: Parameters) -> float:
    """CPU seconds to fuse the measurements into a fresh grid."""
    return timed_fusion(measurements, params)[1]


def kernel_seconds(measurements: list[Measurement], params: Parameters) -> tuple[float, int]:
    """CPU seconds the compiled per-cell kernel alone takes for the measurements' poses.

    The kernel's calls of one fusion are recorded, then replayed (on the same layers).
    Returns those seconds and the number of poses.
    """
    calls: list[tuple[object, ...]] = []
    namespace = vars(fuse)  # where Fusion.flush finds the kernel
    kernel = namespace["apply_pose"]

    def recording(*arguments: object) -> None:
        calls.append(arguments)
        kernel(*arguments)

    namespace["apply_pose"] = recording
    try:
        fused_in_turn(measurements, params)
    finally:
        namespace["apply_pose"] = kernel
    start = time.process_time()
    for arguments in calls:
        kernel(*arguments)
    return time.process_time() - start, len(calls)


def corroboration_seconds(fusion: Fusion, questions: int = 200) -> tuple[float, float, int]:
    """CPU seconds to corroborate places against a fused mission's pose readings.

    Returns the first question's seconds (which turns every pose reading into the
    index's arrays), then the seconds per question at random places, and the number of
    pose readings asked against: what a candidate refresh costs per candidate.
    """
    rng = np.random.default_rng(7)
    places = rng.uniform(6.0, 34.0, (questions, 2))
    start = time.process_time()
    fusion.corroboration(20.0, 20.0)
    first_s = time.process_time() - start
    start = time.process_time()
    for x_m, y_m in places:
        fusion.corroboration(float(x_m), float(y_m))
    return first_s, (time.process_time() - start) / questions, len(fusion.pose_evidence)


def memory_floor_s(poses: int) -> float:
    """Seconds that bare numpy copies need for the bytes one pose's update touches, × poses.

    Per footprint cell: value (float32), touches (uint16), sector (int16) and flag read
    and written, entry (int32) and world sector (int16) read.
    """
    reach = math.ceil(RANGE_M / GRID.cell_m)
    side = 2 * reach + 1
    window = (slice(100, 100 + side), slice(100, 100 + side))
    layers = [np.zeros((800, 800), dtype=t) for t in (np.float32, np.uint16, np.int16, np.uint8)]
    sources = [np.ones((side, side), dtype=t) for t in (np.float32, np.uint16, np.int16, np.uint8)]
    reads = [np.ones((side, side), dtype=t) for t in (np.int32, np.int16)]
    sink = [np.empty((side, side), dtype=t) for t in (np.int32, np.int16)]
    start = time.process_time()
    for _ in range(poses):
        for layer, source in zip(layers, sources, strict=True):
            np.copyto(source, layer[window])
            np.copyto(layer[window], source)
        for read, out in zip(reads, sink, strict=True):
            np.copyto(out, read)
    return time.process_time() - start


def main() -> None:
    """Run the fusion benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer measurements")
    parser.add_argument(
        "--models", default="paper,log-odds,soft", help="comma-separated sensor models"
    )
    add_settings_option(parser, "source_height_m=0.1 (the zones of victims below the pairs)")
    args = parser.parse_args()
    checked_settings(parser, args)
    console = Console()
    rate_count = 4_000 if args.quick else 20_000
    refuse_count = 20_000 if args.quick else 100_000
    table = Table(title=f"fusion into {GRID.width}×{GRID.height} cells of 5 cm, D = {RANGE_M:g} m")
    for column in (
        "model",
        "windows",
        "stop & listen /s",
        "moving /s",
        f"re-fuse {refuse_count:,} s",
        "poses in turn s",
        "memory bound /s (moving)",
        "moving: share of bound",
    ):
        table.add_column(column, justify="right")
    floor_s = memory_floor_s(rate_count // 4)
    bounds, corroborations = [], []
    for held in (True, False):
        stop_and_listen = mission(refuse_count, 8, held=held)
        moving = mission(rate_count // 4, 1, seed=2, held=held)
        for model in args.models.split(","):
            params = with_overrides(
                Parameters(sensor_model=model, reliable_range_m=RANGE_M),  # type: ignore[arg-type]
                args.settings,
            )
            # Warm the caches and compile the kernels (or load them from numba's cache).
            fuse_seconds(stop_and_listen[:800], params)
            stop_rate = rate_count / fuse_seconds(stop_and_listen[:rate_count], params)
            moving_s = fuse_seconds(moving, params)
            refused, refuse_s, in_turn_s = refuse_seconds(stop_and_listen, params)
            table.add_row(
                model,
                "peaks held" if held else "peaks claimed (old)",
                f"{stop_rate:,.0f}",
                f"{len(moving) / moving_s:,.0f}",
                f"{refuse_s:.2f}",
                f"{in_turn_s:.2f}",
                f"{len(moving) / floor_s:,.0f}",
                f"{floor_s / moving_s:.2f}",
            )
            if held and model != "paper":  # the paper's model corroborates nothing
                first_s, question_s, readings = corroboration_seconds(refused)
                corroborations.append(
                    f"{model}: {readings:,} pose readings, the first question (arrays made)"
                    f" {first_s * 1e3:.0f} ms, then {question_s * 1e6:.0f} µs a question"
                    f" ({question_s / readings * 1e9:.0f} ns a pose)"
                )
            if held:
                kernel_s, poses = kernel_seconds(moving, params)
                bounds.append(
                    f"{model}: {kernel_s / poses * 1e6:.0f} µs in the compiled kernel, "
                    f"{(moving_s - kernel_s) / poses * 1e6:.0f} µs in Python around it"
                )
    console.print(table)
    console.print(
        "what bounds it, per pose (peaks held, moving; the floor's copies take"
        f" {floor_s / (rate_count // 4) * 1e6:.0f} µs): " + "; ".join(bounds)
    )
    console.print(
        "aims: 20,000 measurements/s on one core; a 100,000-measurement re-fuse under 2 s"
        " (wall seconds, best of 3: each pose applied by a thread of its own while the next"
        " is composed, and in turn on one thread)"
    )
    if corroborations:
        console.print(
            f"corroborating a candidate against the {refuse_count:,}-measurement mission: "
            + "; ".join(corroborations)
        )
    console.print(
        "peaks held: windows whose evidence holds the peaks they claim (every pose changes"
        " the map); peaks claimed (old): noise evidence claiming random peaks"
    )


if __name__ == "__main__":
    main()
