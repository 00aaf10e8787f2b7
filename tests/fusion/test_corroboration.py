import dataclasses
import math
import statistics
from statistics import NormalDist

import numpy as np
import pytest

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.sectors import in_focus
from earshot.fusion.candidates import Region, explain_away, find_regions
from earshot.fusion.corroboration import (
    CERTAIN_DEVIATIONS,
    HEARD_SIGNIFICANCE,
    Corroboration,
    PoseEvidence,
    corroborated,
)
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry
from earshot.fusion.measurement import Measurement
from earshot.fusion.sensor_models import silent, zone_residuals
from earshot.params import Parameters

PARAMS = Parameters()


def pose_reading(
    xy: tuple[float, float],
    axis_rad: float,
    heard: list[tuple[float, float]],
    peaks: list[tuple[float, float]] | None = None,
    energy_dbfs: float = -30.0,
    noise_deviation: float = 1.0,
    height: float = 10.0,
) -> Measurement:
    """A pose's reading whose evidence holds a lobe `height` high at each place `heard`."""
    pair = PairGeometry(0.2, axis_rad, xy, 48000.0, 343.0)
    lags = [pair.lag_samples_of_direction(math.atan2(y - xy[1], x - xy[0])) for x, y in heard]
    integer_lags = np.arange(-pair.max_integer_lag, pair.max_integer_lag + 1)
    evidence = np.zeros(integer_lags.size)
    for lag in lags:
        evidence += height * np.maximum(0.0, 1.0 - np.abs(integer_lags - lag) / 2.0)
    peak_lags = [
        pair.lag_samples_of_direction(math.atan2(y - xy[1], x - xy[0]))
        for x, y in (heard if peaks is None else peaks)
    ]
    return Measurement(
        robot="r1",
        t_s=0.0,
        pair=pair,
        energy_dbfs=energy_dbfs,
        evidence=evidence.astype(np.float32),
        noise_deviation=noise_deviation,
        peak_lags_samples=tuple(peak_lags),
        peak_scores=(height,) * len(peak_lags),
    )


def counts(corroboration: Corroboration) -> tuple[int, int]:
    """Who heard the place, of how many covering it."""
    return corroboration.heard, corroboration.covering


def index_of(readings: list[Measurement]) -> PoseEvidence:
    index = PoseEvidence(PARAMS)
    for r in readings:
        index.add(r)
    return index


SOURCE = (3.0, 3.0)


def test_the_poses_covering_a_place_and_those_that_heard_it_are_counted() -> None:
    # Four poses around the source, each facing it broadside; a place beside the source
    # is covered by all of them but heard by none (their lobes are at the source's lag).
    poses = [(0.5, 0.5), (5.5, 0.5), (5.5, 5.5), (0.5, 5.5)]
    readings = [pose_reading(xy, math.atan2(3 - xy[1], 3 - xy[0]) + 1.2, [SOURCE]) for xy in poses]
    index = index_of(readings)
    assert counts(index.corroboration(*SOURCE, count=4)) == (4, 4)
    beside = index.corroboration(3.0, 4.2, count=4)
    assert beside.covering == 4
    assert beside.heard < 4
    assert Corroboration(0, 0, 0.0).share == 1.0
    assert Corroboration(3, 4, 0.0).share == 0.75
    assert Corroboration(0, 0, 0.0).mean_significance == math.inf  # nothing covers it
    assert Corroboration(3, 4, 10.0).mean_significance == 2.5


def test_a_place_out_of_range_out_of_focus_or_heard_by_a_silent_pose_is_not_covered() -> None:
    near = pose_reading((0.0, 0.0), math.pi / 2, [SOURCE])
    far = pose_reading((0.0, -4.0), math.pi / 2, [SOURCE])  # 8.1 m away, beyond D = 5 m
    # A pair whose axis points at the source hears it at the end fire, outside the focus.
    on_axis = pose_reading((1.0, 1.0), math.pi / 4, [SOURCE])
    quiet = pose_reading((6.0, 0.0), math.pi / 2, [], peaks=[], energy_dbfs=-90.0)
    assert silent(quiet, PARAMS)
    index = index_of([near, far, on_axis, quiet])
    assert counts(index.corroboration(*SOURCE, count=len(index))) == (1, 1)


def test_a_pose_its_robots_own_noise_deafened_covers_only_what_it_heard() -> None:
    # Four poses round the source: two hear it; two are loud with their robot's noise
    # (its lag known: -10), one with nothing else detected and nothing at the source's
    # lag, one with nothing else detected but the source's lobe in its evidence.
    poses = [(0.5, 0.5), (5.5, 0.5), (5.5, 5.5), (0.5, 5.5)]
    axes = [math.atan2(3 - y, 3 - x) + 1.2 for x, y in poses]
    hearing = [pose_reading(poses[i], axes[i], [SOURCE]) for i in (0, 1)]
    masked = pose_reading(poses[2], axes[2], [], peaks=[])
    faint = pose_reading(poses[3], axes[3], [SOURCE], peaks=[])
    ego_peak = dataclasses.replace(masked, peak_lags_samples=(-10.0,), peak_scores=(30.0,))
    index = index_of([*hearing, masked, faint])
    assert counts(index.corroboration(*SOURCE, count=4)) == (3, 4)
    assert counts(index.corroboration(*SOURCE, count=4, ego_lags={"r1": (-10.0,)})) == (3, 3)
    # Nor does one whose only peak was its robot's noise, found after it was heard.
    index = index_of([*hearing, ego_peak, faint])
    assert counts(index.corroboration(*SOURCE, count=4)) == (3, 4)
    assert counts(index.corroboration(*SOURCE, count=4, ego_lags={"r1": (-10.3,)})) == (3, 3)
    # Another robot's noise deafens none of r1's poses; a pending pose is judged alike.
    assert counts(index.corroboration(*SOURCE, count=4, ego_lags={"r2": (-10.0,)})) == (3, 4)
    pending = index.corroboration(*SOURCE, count=3, pending=[faint], ego_lags={"r1": (-10.0,)})
    assert counts(pending) == (3, 3)
    pending = index_of(hearing).corroboration(
        *SOURCE, count=2, pending=[masked], ego_lags={"r1": (-10.0,)}
    )
    assert counts(pending) == (2, 2)


def test_a_pose_that_did_not_hear_a_place_counts_by_its_chance_to_have_heard_it() -> None:
    # Two quiet poses hear the source 10 deviations high (at every lag). Three more cover
    # it and hold nothing at its lag: as quiet, they were sure to hear it; 10 dB louder
    # (a robot's motors), they held a tenth of its share, 1 deviation expected, Φ(1 - 3)
    # likely heard; as quiet but noisier by 2.5 (one window where the others average
    # several), 4 deviations expected, Φ(4 - 3).
    poses = [(0.5, 0.5), (5.5, 0.5), (5.5, 5.5), (0.5, 5.5), (3.0, 6.0)]
    axes = [math.atan2(3 - y, 3 - x) + 1.2 for x, y in poses]
    hearing = [
        dataclasses.replace(reading, evidence=np.full(reading.evidence.size, 10.0, np.float32))
        for reading in (pose_reading(poses[i], axes[i], [], [SOURCE], -40.0) for i in (0, 1))
    ]

    def missing(energy_dbfs: float, noise_deviation: float) -> list[Measurement]:
        return [
            pose_reading(poses[i], axes[i], [], [], energy_dbfs, noise_deviation) for i in (2, 3, 4)
        ]

    quiet = index_of([*hearing, *missing(-40.0, 1.0)]).corroboration(*SOURCE, count=5)
    assert (quiet.heard, quiet.covering) == (2, 3 + 2)
    assert not corroborated(quiet, PARAMS)
    loud = index_of([*hearing, *missing(-30.0, 1.0)]).corroboration(*SOURCE, count=5)
    assert loud.heard == 2
    assert loud.covering == pytest.approx(2 + 3 * NormalDist().cdf(-2.0), rel=1e-9)
    assert loud.significance_sum == pytest.approx(20.0)  # nothing at its lag: 0 each
    assert corroborated(loud, PARAMS)  # 2 of 2.07, 9.7 deviations on average
    noisy = index_of([*hearing, *missing(-40.0, 2.5)]).corroboration(*SOURCE, count=5)
    assert noisy.covering == pytest.approx(2 + 3 * NormalDist().cdf(1.0), rel=1e-9)
    assert not corroborated(noisy, PARAMS)
    # A pose that heard the place counts whole, however loud or noisy it was.
    louder = [dataclasses.replace(hearing[0], energy_dbfs=-20.0, noise_deviation=2.0)]
    found = index_of([*louder, hearing[1]]).corroboration(*SOURCE, count=2)
    assert (found.heard, found.covering) == (2, 2)
    # Without a pose that heard the place loud enough, every pose counts whole.
    faint = pose_reading(poses[0], axes[0], [SOURCE], [SOURCE], -40.0, 1.0, height=2.0)
    alone = index_of([faint, *missing(-30.0, 1.0)]).corroboration(*SOURCE, count=4)
    assert (alone.heard, alone.covering) == (1, 4)


def test_a_peak_whose_zone_holds_the_place_hears_it_though_the_mean_does_not() -> None:
    # A source masked in the mean by a louder one: its evidence is low, but the pose's
    # window detections made it one of the pose's peaks.
    masked = (1.0, 4.0)
    reading = pose_reading((3.0, 0.0), 0.3, [SOURCE], peaks=[SOURCE, masked])
    index = index_of([reading])
    assert counts(index.corroboration(*masked, count=1)) == (1, 1)
    without_peak = index_of([pose_reading((3.0, 0.0), 0.3, [SOURCE])])
    assert counts(without_peak.corroboration(*masked, count=1)) == (0, 1)


@pytest.mark.parametrize(
    ("significance", "share_min", "significance_min", "expected"),
    [
        (7.0, 0.8, 7.0, True),
        (6.99, 0.8, 7.0, False),  # every pose heard it, too faintly
        (3.0, 0.8, 0.0, True),
        (3.0, 1.0, 0.0, True),
        (-0.5, 0.0, 0.0, False),  # a louder source's trough
    ],
)
def test_a_place_is_corroborated_when_enough_poses_heard_it_loudly_enough(
    significance: float, share_min: float, significance_min: float, expected: bool
) -> None:
    # Three poses whose evidence stands `significance` high at every lag (and peaks where
    # it is heard), each covering the source.
    poses = [(0.0, 0.0), (6.0, 0.0), (3.0, 6.0)]
    readings = []
    for xy in poses:
        axis = math.atan2(SOURCE[1] - xy[1], SOURCE[0] - xy[0]) + math.pi / 2
        heard = [SOURCE] if significance >= HEARD_SIGNIFICANCE else []
        reading = pose_reading(xy, axis, [], peaks=heard)
        flat = np.full(reading.evidence.size, significance * 2.0, dtype=np.float32)
        readings.append(dataclasses.replace(reading, evidence=flat, noise_deviation=2.0))
    found = index_of(readings).corroboration(*SOURCE, count=3)
    assert found.covering == 3
    assert found.mean_significance == pytest.approx(significance, rel=1e-6)
    params = PARAMS.model_copy(
        update={
            "corroboration_share_min": share_min,
            "corroboration_significance_min": significance_min,
        }
    )
    assert corroborated(found, params) is expected


@pytest.mark.parametrize(("noise_deviation", "heard"), [(1.0, 1), (1.01, 0)])
def test_heard_means_the_evidence_stands_the_significance_high(
    noise_deviation: float, heard: int
) -> None:
    # Evidence HEARD_SIGNIFICANCE high at every lag: a deviation a little larger puts it
    # just below.
    reading = pose_reading((0.0, 0.0), 0.4, [], peaks=[], noise_deviation=noise_deviation)
    flat = np.full(reading.evidence.size, HEARD_SIGNIFICANCE, dtype=np.float32)
    reading = dataclasses.replace(reading, evidence=flat)
    assert counts(index_of([reading]).corroboration(*SOURCE, count=1)) == (heard, 1)


def test_a_snapshot_reads_its_first_readings_and_its_pending_one_only() -> None:
    heard = pose_reading((0.0, 0.0), 0.4, [SOURCE])
    deaf = pose_reading((6.0, 0.0), 3.93, [(5.0, 4.0)], peaks=[])
    index = index_of([heard])
    assert counts(index.corroboration(*SOURCE, count=1)) == (1, 1)
    index.add(deaf)  # arrives after the snapshot of one reading
    assert counts(index.corroboration(*SOURCE, count=1)) == (1, 1)
    assert counts(index.corroboration(*SOURCE, count=1, pending=(deaf,))) == (1, 2)
    assert counts(index.corroboration(*SOURCE, count=2)) == (1, 2)


def reference(readings: list[Measurement], x_m: float, y_m: float) -> Corroboration:
    """Reading by reading, with the sensor models' own functions."""
    covering: list[tuple[Measurement, float, bool]] = []
    for r in readings:
        pair = r.pair
        cx, cy = pair.center_m
        lag = pair.lag_samples_of_direction(math.atan2(y_m - cy, x_m - cx))
        if silent(r, PARAMS) or math.hypot(x_m - cx, y_m - cy) > PARAMS.reliable_range_m:
            continue
        if not in_focus(pair.angle_from_broadside_rad(lag), PARAMS.focus_half_angle_rad):
            continue
        k = pair.max_integer_lag
        value = float(np.interp(lag, np.arange(-k, k + 1), r.evidence) / r.noise_deviation)
        heard = value >= HEARD_SIGNIFICANCE or bool(zone_residuals(r, x_m, y_m, PARAMS))
        covering.append((r, value, heard))
    loud = [(r, value) for r, value, heard in covering if heard and value >= HEARD_SIGNIFICANCE]
    chance = {}
    for r, _, heard in covering:
        chance[id(r)] = 1.0
        if loud and not heard:
            height = statistics.median(v * m.noise_deviation for m, v in loud)
            power = statistics.median(10 ** (m.energy_dbfs / 10) for m, _ in loud)
            share = min(1.0, power / 10 ** (r.energy_dbfs / 10))
            margin = height * share / r.noise_deviation - HEARD_SIGNIFICANCE
            chance[id(r)] = 1.0 if margin >= CERTAIN_DEVIATIONS else NormalDist().cdf(margin)
    return Corroboration(
        sum(heard for _, _, heard in covering),
        sum(chance[id(r)] for r, _, _ in covering),
        sum(chance[id(r)] * value for r, value, _ in covering),
    )


def test_the_index_counts_as_reading_by_reading_for_mixed_pairs_asked_between_additions() -> None:
    rng = np.random.default_rng(5)
    readings = []
    for i in range(60):
        spacing = (0.1, 0.2, 0.3)[i % 3]
        pair = PairGeometry(
            spacing,
            float(rng.uniform(-math.pi, math.pi)),
            tuple(rng.uniform(0, 8, 2)),
            48000.0,
            343.0,
        )
        evidence = rng.normal(0.0, 2.0, pair.lag_count).astype(np.float32)
        peaks = tuple(rng.uniform(-pair.max_lag_samples, pair.max_lag_samples, i % 4))
        readings.append(
            Measurement(
                robot="r1",
                t_s=float(i),
                pair=pair,
                energy_dbfs=-90.0 if i % 7 == 0 else float(rng.uniform(-45.0, -25.0)),
                evidence=evidence,
                noise_deviation=float(rng.uniform(0.5, 1.5)),
                peak_lags_samples=peaks,
                peak_scores=(1.0,) * len(peaks),
            )
        )
    index = PoseEvidence(PARAMS)
    places = rng.uniform(0.0, 8.0, (25, 2))
    added = 0
    for done in (10, 35, 60):
        for r in readings[added:done]:
            index.add(r)
        added = done
        kept = [r for r in readings[:done] if not silent(r, PARAMS)]
        assert len(index) == len(kept)
        for x, y in places:
            found, expected = index.corroboration(x, y, count=len(index)), reference(kept, x, y)
            assert found.heard == expected.heard
            assert found.covering == pytest.approx(expected.covering, abs=1e-9)
            assert found.significance_sum == pytest.approx(expected.significance_sum, abs=1e-4)


def test_a_crossing_the_other_poses_did_not_hear_is_no_candidate() -> None:
    # Five poses hear a source; three of them also hear an echo whose bearings cross at
    # a ghost, which the other two cover but heard nothing at.
    grid = GridGeometry.spanning(-1.0, -1.0, 8.0, 8.0, 0.05)
    ghost = (5.0, 4.2)
    middle = (4.0, 3.6)
    poses = [(2.0, 1.0), (6.0, 1.5), (4.0, 0.5), (6.0, 6.5), (2.0, 5.5)]
    measurements = []
    for i, xy in enumerate(poses):
        axis = math.atan2(middle[1] - xy[1], middle[0] - xy[0]) + math.pi / 2
        places = [SOURCE, ghost] if i < 3 else [SOURCE]
        measurements += [pose_reading(xy, axis, places) for _ in range(4)]
    measurements = [dataclasses.replace(m, t_s=float(i)) for i, m in enumerate(measurements)]
    # Misses that weigh little, so that the map keeps the ghost as echoes make it do.
    params = PARAMS.model_copy(update={"miss_probability": 0.49})
    fusion = Fusion(grid, params)
    fusion.add_all(measurements)
    assert counts(fusion.corroboration(*ghost)) == (3, 5)
    looks = fusion.source_looks()
    everything = find_regions(fusion.layers, params, looks)
    assert any(math.dist((r.x_m, r.y_m), ghost) < 0.3 for r in everything)
    corroborated = find_regions(fusion.layers, params, looks, fusion.corroboration)
    assert [math.dist((r.x_m, r.y_m), SOURCE) < 0.3 for r in corroborated] == [True]
    lenient = params.model_copy(update={"corroboration_share_min": 0.5})
    assert len(find_regions(fusion.layers, lenient, looks, fusion.corroboration)) == 2


def test_a_ghost_its_covering_poses_did_not_hear_spends_no_bearing_of_a_source() -> None:
    # Poses P0 and P1 detect a source; P0's bearing runs on through a ghost, where three
    # poses' echoes cross. The ghost, crossed by four poses' bearings, is kept first
    # and spends P0's, which leaves the source one pose; but two quiet poses and P1
    # cover the ghost and heard nothing there, while every pose covering the source heard
    # it.
    ghost = (4.3, 4.3)  # on P0's bearing to the source, 4.7 m from it
    middle = (3.6, 3.6)

    def axis_at(xy: tuple[float, float]) -> float:
        return math.atan2(middle[1] - xy[1], middle[0] - xy[0]) + math.pi / 2

    detecting = [((1.0, 1.0), [SOURCE]), ((6.2, 1.6), [SOURCE])]
    echoing = [(xy, [ghost]) for xy in ((6.8, 4.0), (4.2, 7.4), (2.6, 6.6))]
    quiet = [(xy, []) for xy in ((1.2, 4.4), (6.6, 6.6))]
    readings = [
        pose_reading(xy, axis_at(xy), [SOURCE, *(p for p in peaks if p != SOURCE)], peaks)
        for xy, peaks in detecting + echoing + quiet
    ]
    index = index_of(readings)

    def corroboration(x_m: float, y_m: float) -> Corroboration:
        return index.corroboration(x_m, y_m, count=len(index))

    looks = [r for r in readings if r.detected]
    assert {look for look, r in enumerate(looks) if zone_residuals(r, *ghost, PARAMS)} == {
        0,
        2,
        3,
        4,
    }
    assert corroboration(*SOURCE).share == 1.0
    assert corroboration(*ghost).share < PARAMS.corroboration_share_min
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*ghost, spread, 0.1, 0.9, 40), Region(*SOURCE, spread, 0.1, 0.8, 40)]
    # Without asking who heard them, the ghost is kept and the source is lost.
    assert [(r.x_m, r.y_m) for r in explain_away(regions, looks, PARAMS)] == [ghost]
    kept = explain_away(regions, looks, PARAMS, corroboration)
    assert [(r.x_m, r.y_m) for r in kept] == [SOURCE]


def test_a_ghost_its_poses_heard_only_faintly_is_passed_over() -> None:
    # Three poses hear a source loudly (20 σ); three others, beyond D of it, hear a
    # faint sound (5 σ) whose bearings cross at a ghost 6 m away. Every pose covering
    # the ghost heard it, but faintly: a share cannot tell it from a source, the mean can.
    ghost = (9.0, 3.0)

    def facing(xy: tuple[float, float], place: tuple[float, float], height: float) -> Measurement:
        axis = math.atan2(place[1] - xy[1], place[0] - xy[0]) + math.pi / 2
        return pose_reading(xy, axis, [place], height=height)

    readings = [facing(xy, SOURCE, 20.0) for xy in ((1.0, 1.0), (3.0, 0.5), (3.0, 5.5))]
    readings += [facing(xy, ghost, 5.0) for xy in ((8.0, 1.0), (10.5, 5.0), (7.5, 5.5))]
    index = index_of(readings)

    def corroboration(x_m: float, y_m: float) -> Corroboration:
        return index.corroboration(x_m, y_m, count=len(index))

    assert counts(corroboration(*ghost)) == (3, 3)
    assert 3.75 <= corroboration(*ghost).mean_significance <= 5.0
    assert corroboration(*SOURCE).mean_significance >= 15.0
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*ghost, spread, 0.1, 0.9, 40), Region(*SOURCE, spread, 0.1, 0.8, 40)]
    kept = explain_away(regions, readings, PARAMS, corroboration)
    assert [(r.x_m, r.y_m) for r in kept] == [SOURCE]
    lenient = PARAMS.model_copy(update={"corroboration_significance_min": 0.0})
    kept = explain_away(regions, readings, lenient, corroboration)
    assert [(r.x_m, r.y_m) for r in kept] == [ghost, SOURCE]
