"""The fast paths of pose readings and of the compiled kernels against plain numpy.

Each must give numpy's result bit for bit: `lags_within` the mask numpy computes over
every lag, `positive_lobe` and the first `np.argmax` their numpy forms, `mean_evidence`
`np.mean`, `evidence_peaks` its straightforward form (a new mask and `np.where` per
peak), `pose_reading` its plain Python form (lists of detections, `sorted`), the
kernels' clamps `np.clip` and `np.maximum` / `np.minimum`, NaN, infinities, signed zeros
and values equal to a bound included (a NaN's payload aside, which the compiler may take
from either operand).
"""

import math

import numpy as np
import pytest
import scipy.stats

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import (
    band_main_lobe_half_width,
    evidence_peaks,
    first_argmax,
    lags_within,
    positive_lobe,
)
from earshot.dsp.sectors import in_focus
from earshot.fusion.footprint import COVERED, lag_table, range_bin_centres_m
from earshot.fusion.kernel import apply_pose, clip, compose_reading
from earshot.fusion.measurement import Measurement, mean_evidence, pose_reading
from earshot.fusion.sensor_models import (
    centred_zone,
    lag_uncertainty_samples,
    zone_half_width_samples,
)
from earshot.params import Parameters

SPECIAL = np.array([np.nan, 0.0, -0.0, np.inf, -np.inf, 1.5, -2.0, 3.0], dtype=np.float32)
BOUNDS = [(-2.0, 3.0), (0.0, 3.0), (-2.0, 0.0), (-0.0, 1.0)]


def _same(got: np.ndarray, expected: np.ndarray) -> bool:
    """NaN at the same places and, elsewhere, the same bits (signed zeros told apart)."""
    nan = np.isnan(expected)
    return bool((np.isnan(got) == nan).all()) and got[~nan].tobytes() == expected[~nan].tobytes()


def _reference_evidence_peaks(
    evidence: np.ndarray,
    noise_deviation: float,
    max_lag_samples: float,
    significance_min: float,
    max_sources: int,
    secondary_ratio_min: float,
    set_aside: np.ndarray | None = None,
) -> tuple[tuple[float, float], ...]:
    max_integer_lag = (evidence.size - 1) // 2
    lags = np.arange(-max_integer_lag, max_integer_lag + 1, dtype=np.float64)
    barred = np.zeros(evidence.shape, dtype=bool) if set_aside is None else set_aside.copy()
    found: list[tuple[float, float]] = []
    while len(found) < max_sources:
        open_evidence = np.where(barred, -np.inf, evidence)
        best = int(np.argmax(open_evidence))
        score = float(open_evidence[best])
        floor = significance_min * noise_deviation
        if found:
            floor = max(floor, secondary_ratio_min * found[0][1])
        if not score >= floor:
            break
        lag = lags[best]
        if 0 < best < evidence.size - 1:
            left, right = float(evidence[best - 1]), float(evidence[best + 1])
            curvature = left - 2.0 * score + right
            if left <= score >= right and curvature < 0.0:
                lag += 0.5 * (left - right) / curvature
        found.append((float(np.clip(lag, -max_lag_samples, max_lag_samples)), score))
        barred |= positive_lobe(evidence, best) | (np.abs(lags - lag) < 2.0)
    return tuple(found)


def test_lags_within_is_numpys_mask() -> None:
    rng = np.random.default_rng(1)
    for _ in range(3000):
        k = int(rng.integers(1, 40))
        lag = float(rng.choice([rng.uniform(-k - 4, k + 4), rng.integers(-k, k + 1) + 0.5]))
        within = float(rng.choice([2.0, 1.5, rng.uniform(0.01, 9.0)]))
        mask = np.abs(np.arange(-k, k + 1) - lag) < within
        low, high = lags_within(lag, within, k)
        got = np.zeros(mask.shape, dtype=bool)
        got[low:high] = True
        np.testing.assert_array_equal(got, mask)
    assert lags_within(float("nan"), 2.0, 5) == (0, 0)


def test_positive_lobe_and_argmax_are_numpys() -> None:
    rng = np.random.default_rng(5)
    for trial in range(2000):
        evidence = rng.normal(0.0, 1.0, int(rng.integers(1, 60))).astype(np.float32)
        if trial % 3 == 0:
            evidence[rng.random(evidence.size) < 0.3] = rng.choice(SPECIAL)
        peak = int(rng.integers(0, evidence.size))
        positive = evidence > 0
        expected = np.zeros(evidence.size, dtype=bool)
        expected[peak] = True
        for step in (-1, 1):
            lag = peak + step
            while 0 <= lag < evidence.size and positive[lag]:
                expected[lag] = True
                lag += step
        np.testing.assert_array_equal(positive_lobe(evidence, peak), expected)
        assert first_argmax(evidence) == int(np.argmax(evidence))


def test_mean_evidence_is_np_mean() -> None:
    rng = np.random.default_rng(2)
    for trial in range(500):
        count = int(rng.integers(1, 12)) if trial % 5 else int(rng.integers(12, 60))
        scales = 10.0 ** rng.uniform(-3, 3, (count, 1))
        rows = (rng.normal(0.0, 1.0, (count, 57)) * scales).astype(np.float32)
        if trial % 3 == 0:
            rows[rng.random(rows.shape) < 0.3] = -0.0
        if trial % 7 == 0:
            rows = rows.astype(np.float64) * (1.0 + 1e-9)
        expected = np.mean(list(rows), axis=0).astype(np.float32)
        assert mean_evidence(rows).tobytes() == expected.tobytes()


def test_evidence_peaks_are_the_straightforward_search() -> None:
    rng = np.random.default_rng(3)
    for trial in range(2000):
        n = 57 if trial % 3 else int(rng.integers(3, 120)) | 1
        evidence = rng.normal(0.0, 0.05, n).astype(np.float32)
        for _ in range(int(rng.integers(0, 4))):
            centre = rng.uniform(-(n // 2), n // 2)
            width = rng.uniform(0.5, 3.0)
            lobe = np.exp(-(((np.arange(n) - n // 2 - centre) / width) ** 2))
            evidence += (rng.uniform(0.0, 1.0) * lobe).astype(np.float32)
        if trial % 11 == 0:
            evidence = np.round(evidence * 20) / 20  # ties
        set_aside = None if trial % 4 else rng.random(n) < 0.2
        arguments = (
            evidence,
            0.05,
            (n // 2) * rng.uniform(0.95, 1.02),
            rng.uniform(0.0, 6.0),
            int(rng.integers(1, 5)),
            rng.uniform(0.0, 0.9),
        )
        assert evidence_peaks(*arguments, set_aside) == _reference_evidence_peaks(
            *arguments, set_aside
        )


def _reference_pose_reading(
    readings: list[Measurement], params: Parameters, set_aside_lags: tuple[float, ...]
) -> Measurement:
    """`pose_reading` in plain numpy and Python: masks, lists and `sorted`."""
    loud = [m for m in readings if m.energy_dbfs >= params.energy_threshold_dbfs]
    averaged = loud or readings
    middle = readings[len(readings) // 2]
    evidence = np.mean([m.evidence for m in averaged], axis=0).astype(np.float32)
    k = (evidence.size - 1) // 2
    lags = np.arange(-k, k + 1)
    set_aside = np.zeros(evidence.size, dtype=bool)
    for lag in set_aside_lags:
        nearest = int(np.clip(round(lag) + k, 0, evidence.size - 1))
        set_aside |= positive_lobe(evidence, nearest) | (np.abs(lags - lag) < 2.0)
    deviation = math.sqrt(sum(m.noise_deviation**2 for m in averaged)) / len(averaged)
    found = list(
        _reference_evidence_peaks(
            evidence,
            deviation,
            middle.pair.max_lag_samples,
            params.peak_significance_min,
            params.max_sources,
            params.secondary_peak_ratio_min,
            set_aside,
        )
    )
    resolution = band_main_lobe_half_width(middle.pair.sample_rate_hz, params)
    if len(found) == 1:
        found[0] = (
            _reference_placed_by_its_windows(averaged, found[0][0], resolution, lags),
            found[0][1],
        )
    if found:
        barred = set_aside.copy()
        for lag, _ in found:
            barred |= np.abs(lags - lag) < resolution

        def index(lag: float) -> int:
            return min(max(round(lag) + k, 0), 2 * k)

        # Bonferroni's bar for one of the loud windows: Q(bar) = Q(significance_min) / n.
        bar = params.peak_significance_min
        if len(loud) > 1:
            bar = float(scipy.stats.norm.isf(scipy.stats.norm.sf(bar) / len(loud)))
        detections = [
            (lag, score / max(m.noise_deviation, 1e-12))
            for m in loud
            for lag, score in zip(m.peak_lags_samples, m.peak_scores, strict=True)
            if not barred[index(lag)]
        ]
        detections = [
            (lag, significance) for lag, significance in detections if significance >= bar
        ]
        agreeing = [
            sum(abs(other - lag) <= 1.5 for other, _ in detections) for lag, _ in detections
        ]
        ranked = sorted(zip(detections, agreeing, strict=True), key=lambda d: (-d[1], -d[0][1]))
        for (lag, significance), _ in ranked:
            if len(found) >= params.max_sources:
                break
            if not barred[index(lag)]:
                found.append((lag, significance * deviation))
                barred |= np.abs(lags - lag) < resolution
    mean_power = sum(10.0 ** (m.energy_dbfs / 10.0) for m in averaged) / len(averaged)
    return Measurement(
        middle.robot,
        middle.t_s,
        middle.pair,
        10.0 * math.log10(mean_power),
        evidence,
        deviation,
        tuple(lag for lag, _ in found),
        tuple(score for _, score in found),
    )


def _reference_placed_by_its_windows(
    averaged: list[Measurement], lag: float, within: float, lags: np.ndarray
) -> float:
    """`_placed_by_its_windows` in plain numpy: the peak of the hearing windows' summed evidence."""
    hearing = [
        m for m in averaged if m.peak_lags_samples and abs(m.peak_lags_samples[0] - lag) <= within
    ]
    if not 2 <= len(hearing) < len(averaged):
        return lag
    heard = np.zeros(lags.size)
    for m in hearing:
        heard += m.evidence
    near = np.flatnonzero(np.abs(lags - lag) < within)
    best = int(near[np.argmax(heard[near])])
    placed = float(lags[best])
    if 0 < best < lags.size - 1:
        left, centre, right = heard[best - 1], heard[best], heard[best + 1]
        curvature = left - 2.0 * centre + right
        if left <= centre and centre >= right and curvature < 0.0:
            placed += float(0.5 * (left - right) / curvature)
    max_lag = averaged[0].pair.max_lag_samples
    return min(max(placed, -max_lag), max_lag)


def _taking_turns(
    rng: np.random.Generator, pair: PairGeometry, params: Parameters
) -> list[Measurement]:
    """A pose's windows: sources taking turns, loud and quiet, peaks found or claimed."""
    k = pair.max_integer_lag
    lags = np.arange(-k, k + 1)
    sources = rng.uniform(-k, k, int(rng.integers(1, 4)))
    if rng.random() < 0.3:
        sources = np.round(sources * 2) / 2  # windows agreeing exactly, rounding half to even
    windows = []
    for t in range(int(rng.integers(1, 13))):
        evidence = rng.normal(0.0, 0.05, lags.size)
        for lag in sources[rng.random(sources.size) < 0.6]:
            evidence += rng.uniform(0.1, 0.8) * np.exp(-(((lags - lag) / 1.5) ** 2))
        evidence = evidence.astype(np.float32)
        deviation = float(rng.choice([0.05, 0.03, 0.08, 0.0]))
        if rng.random() < 0.7:
            found = _reference_evidence_peaks(
                evidence, max(deviation, 0.02), pair.max_lag_samples, 4.0, 3, 0.5
            )
        else:  # claimed peaks, some tied in score
            claimed = rng.uniform(-k - 2, k + 2, int(rng.integers(0, 3)))
            found = tuple((float(lag), float(rng.choice([0.5, 0.7]))) for lag in claimed)
        energy = float(rng.choice([params.energy_threshold_dbfs, -30.0, -70.0]))
        windows.append(
            Measurement(
                "r1",
                0.25 * t,
                pair,
                energy,
                evidence,
                deviation,
                tuple(lag for lag, _ in found),
                tuple(score for _, score in found),
            )
        )
    return windows


def test_pose_reading_is_the_plain_python_one() -> None:
    rng = np.random.default_rng(6)
    parameters = [
        Parameters(),
        Parameters(max_sources=1),
        Parameters(max_sources=5, secondary_peak_ratio_min=0.1, peak_significance_min=2.0),
    ]
    for trial in range(1500):
        spacing_m = 0.2 if trial % 2 else 0.1
        pair = PairGeometry(spacing_m, 0.3, (1.0, 2.0), 48000.0, 343.0)
        params = parameters[trial % len(parameters)]
        windows = _taking_turns(rng, pair, params)
        k = pair.max_integer_lag
        set_aside: tuple[float, ...] = ()
        if trial % 3 == 0:
            set_aside = tuple(float(lag) for lag in rng.uniform(-k - 3, k + 3, 2))
        if trial % 5 == 0:
            set_aside = (float(rng.integers(-k, k)) + 0.5,)
        got = pose_reading(windows, params, set_aside)
        expected = _reference_pose_reading(windows, params, set_aside)
        assert got.evidence.tobytes() == expected.evidence.tobytes()
        assert _fields(got) == _fields(expected), trial


def _fields(reading: Measurement) -> tuple[object, ...]:
    return (
        reading.robot,
        reading.t_s,
        reading.pair,
        reading.energy_dbfs,
        reading.noise_deviation,
        reading.peak_lags_samples,
        reading.peak_scores,
    )


@pytest.mark.parametrize(("low", "high"), BOUNDS)
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_the_kernels_clamp_as_numpy_does(low: float, high: float) -> None:
    rng = np.random.default_rng(4)
    bounds = np.float32(low), np.float32(high)
    values = np.concatenate([SPECIAL, np.array([low, high], dtype=np.float32)])
    clipped = np.array([clip(value, *bounds) for value in values], dtype=np.float32)
    assert _same(clipped, np.clip(values, low, high))

    # A pose's readings composed, as fuse.py did it with numpy.
    total = rng.choice(values, 300).astype(np.float32)
    deltas = [rng.choice(values, 300).astype(np.float32) for _ in range(3)]
    expected_total = total.copy()
    expected_low = np.clip(low + expected_total, low, high)
    expected_high = np.clip(high + expected_total, low, high)
    for delta in deltas:
        expected_total += delta
        np.clip(expected_low + delta, low, high, out=expected_low)
        np.clip(expected_high + delta, low, high, out=expected_high)
    entry_low, entry_high = np.empty_like(total), np.empty_like(total)
    for index, delta in enumerate(deltas):
        compose_reading(total, entry_low, entry_high, delta, bounds, index == 0)
    assert _same(total, expected_total)
    assert _same(entry_low, expected_low)
    assert _same(entry_high, expected_high)

    # The window's clamp: np.clip for one reading, np.maximum then np.minimum for more.
    side, entries = 32, 50
    for single in (True, False):
        value = rng.choice(values, (side, side)).astype(np.float32)
        change = rng.choice(values, entries).astype(np.float32)
        entry_low = np.zeros(0, np.float32) if single else rng.choice(values, entries)
        entry_high = np.zeros(0, np.float32) if single else rng.choice(values, entries)
        entry = rng.integers(0, entries, (side, side))
        moved = value + change[entry]
        if single:
            expected = np.clip(moved, low, high)
        else:
            expected = np.minimum(np.maximum(moved, entry_low[entry]), entry_high[entry])
        apply_pose(
            value,
            np.zeros((side, side), np.uint16),
            np.full((side, side), -1, np.int16),
            np.zeros((side, side), bool),
            np.zeros((side, side), np.uint16),
            (0, side, 0, side),
            (0, 0),
            np.tile(np.array([0, side], dtype=np.intp), (side, 1)),
            np.zeros(1, np.uint32),  # direction 0: a cell's entry is its range bin
            entry.astype(np.uint32),
            np.zeros((side, side), np.int16),
            change,
            bounds,
            np.asarray(entry_low, dtype=np.float32),
            np.asarray(entry_high, dtype=np.float32),
            np.full(entries, COVERED, np.uint8),
            24,
            2,
        )
        assert _same(value, expected)


def test_a_pairs_lag_table_is_made_once_wherever_the_pair_stands() -> None:
    # Every pose of a robot asks for its pair's table; made anew each time, the tables
    # took ten times the kernel's time (a re-fuse of 100,000 readings 19 s, not 2).
    params = Parameters()
    here = PairGeometry(0.2, 0.3, (1.0, 2.0), 48000.0, 343.0)
    there = PairGeometry(0.2, -2.1, (7.5, -3.0), 48000.0, 343.0)
    wider = PairGeometry(0.3, 0.3, (1.0, 2.0), 48000.0, 343.0)

    def table(pair: PairGeometry) -> object:
        return lag_table(pair, params.sector_width_rad, params.focus_half_angle_rad, 5.0)

    assert table(here) is table(there)
    assert table(wider) is not table(here)
    assert not range_bin_centres_m(5.0).flags.writeable


@pytest.mark.parametrize("spacing_m", [0.1, 0.2])
def test_a_lag_tables_entries_within_a_width_are_the_mask_numpy_computes(spacing_m: float) -> None:
    params = Parameters()
    pair = PairGeometry(spacing_m, 0.0, (0.0, 0.0), 48000.0, 343.0)
    table = lag_table(pair, params.sector_width_rad, params.focus_half_angle_rad, 5.0)
    rng = np.random.default_rng(4)
    fine = table.fine_lag_samples
    # Random lags and widths, and ties: centres exactly a width away from the lag.
    lags, widths = rng.uniform(-30, 30, 300), rng.uniform(0, 4, 300)
    cases = [(float(lag), float(w)) for lag, w in zip(lags, widths, strict=True)]
    cases += [(float(fine[i]) - 1.0, 1.0) for i in range(0, fine.size, 7)]
    cases += [(float(fine[i]) + 0.5, 0.5) for i in range(0, fine.size, 5)]
    for lag, width in cases:
        expected = np.abs(table.lag_samples - lag) <= width
        got = np.zeros(expected.shape, dtype=bool)
        got[table.entries_within(lag, width)] = True
        assert (got == expected).all(), (lag, width)
    # So are a merged sector's entries.
    for sector in range(len(table.sectors)):
        got = np.zeros(table.sector.shape, dtype=bool)
        got[table.entries_of_sector(sector)] = True
        assert (got == (table.sector == sector)).all(), sector
    # A centred zone is such runs, one per in-focus peak (-80 lags is outside the focus).
    evidence = np.zeros(pair.lag_count, np.float32)
    reading = Measurement("r", 0.0, pair, -20.0, evidence, 1.0, (3.2, -80.0), (1.0, 1.0))
    width = zone_half_width_samples(pair, 3.2, params)
    run = table.entries_within(3.2, width)
    assert centred_zone(reading, table, params).tolist() == [[run.start, run.stop]]


@pytest.mark.parametrize("spacing_m", [0.1, 0.2])
def test_centred_zones_are_the_plain_runs_of_each_in_focus_peak(spacing_m: float) -> None:
    rng = np.random.default_rng(8)
    pair = PairGeometry(spacing_m, 0.0, (0.0, 0.0), 48000.0, 343.0)
    k = pair.max_lag_samples
    for trial in range(400):
        params = Parameters(
            lag_uncertainty_us=float(rng.choice([0.0, 10.4, 20.8, 62.5])),
            sector_width_rad=float(rng.uniform(0.0, 0.3)),
            focus_half_angle_rad=float(rng.uniform(0.2, math.pi / 2)),
        )
        table = lag_table(pair, params.sector_width_rad, params.focus_half_angle_rad, 5.0)
        # Peaks anywhere, beyond ±k too, at the focus area's edge, and a lag uncertainty
        # away from a fine bin's centre (a tie, where the sector is the narrower).
        lags = [*rng.uniform(-1.2 * k, 1.2 * k, int(rng.integers(0, 4)))]
        if trial % 4 == 0:
            lags.append(k * math.sin(params.focus_half_angle_rad) * float(rng.choice([-1, 1])))
        if trial % 4 == 1:
            centre = float(rng.choice(table.fine_lag_samples))
            uncertainty = lag_uncertainty_samples(pair, params)
            lags.append(centre + uncertainty * float(rng.choice([-1, 1])))
        peaks = tuple(float(lag) for lag in lags)
        evidence = np.zeros(pair.lag_count, np.float32)
        reading = Measurement("r", 0.0, pair, -20.0, evidence, 1.0, peaks, (1.0,) * len(peaks))
        geometry = table.geometry
        expected = [
            table.entries_within(lag, zone_half_width_samples(geometry, lag, params))
            for lag in peaks
            if in_focus(geometry.angle_from_broadside_rad(lag), params.focus_half_angle_rad)
        ]
        runs = centred_zone(reading, table, params).tolist()
        assert runs == [[run.start, run.stop] for run in expected], trial


def test_warm_up_loads_every_kernel_signature_fusion_calls() -> None:
    import subprocess
    import sys

    kernels = (
        "kernel.apply_pose, kernel.compose_reading, measurement.pose_peaks,"
        " sensor_models.zone_entries, sensor_models.centred_runs"
    )
    # After the warm-up, a mission of every kind of pose (heard, quiet, heard out of the
    # focus area, one reading and several) compiles nothing more, in any model.
    script = (
        "import numpy as np\n"
        "from earshot.dsp.geometry import PairGeometry\n"
        "from earshot.fusion import fuse, kernel, measurement, sensor_models\n"
        "from earshot.fusion.grid import GridGeometry\n"
        "from earshot.fusion.measurement import Measurement\n"
        "from earshot.params import Parameters\n"
        f"kernels = [{kernels}]\n"
        "assert not any(k.signatures for k in kernels)\n"
        "fuse.warm_up()\n"
        "print(*(len(k.signatures) for k in kernels))\n"
        "lobe = np.maximum(0.0, 10.0 - 4.0 * np.abs(np.arange(-28, 29))).astype(np.float32)\n"
        "quiet = np.zeros_like(lobe)\n"
        "poses = [PairGeometry(0.2, 0.3 * i, (0.1 * i, 0.0), 48000.0, 343.0) for i in range(4)]\n"
        "readings = [(0, -20.0, lobe, (0.0,)), (0, -160.0, quiet, ()), (1, -160.0, quiet, ()),\n"
        "    (2, -20.0, lobe, (-27.5,)), (3, -20.0, lobe, (0.0,)), (3, -160.0, quiet, ())]\n"
        "mission = [Measurement('r', float(t), poses[pose], energy, evidence, 1.0, peaks,\n"
        "    (10.0,) * len(peaks)) for t, (pose, energy, evidence, peaks) in enumerate(readings)]\n"
        "grid = GridGeometry(-1.0, -1.0, 0.05, 40, 40)\n"
        "for name in ('paper', 'log-odds', 'soft'):\n"
        "    params = Parameters(sensor_model=name, reliable_range_m=0.5)\n"
        "    fuse.fuse(mission, grid, params)\n"
        "print(*(len(k.signatures) for k in kernels))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    # One signature each: the pose's arrays are its own (writable), the tables it reads
    # from shared (read-only), whatever the pose holds.
    assert done.stdout.split() == ["1", "1", "1", "1", "1"] * 2
