import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from earshot.audio.bundle import open_bundle
from earshot.dsp.gcc import steering
from earshot.dsp.geometry import PairGeometry
from earshot.dsp.peaks import evidence_peaks
from earshot.dsp.phase_kernel import frame_votes
from earshot.dsp.spectra import FrameLayout
from earshot.fusion.candidates import (
    CANDIDATE_PARAMETERS,
    CandidateTracker,
    HearingIndex,
    Region,
    alias_groups,
    crossing,
    explain_away,
    find_regions,
    hearing,
    same_map,
    triangulated,
)
from earshot.fusion.footprint import lag_table
from earshot.fusion.fuse import Fusion
from earshot.fusion.grid import GridGeometry
from earshot.fusion.measurement import Measurement
from earshot.fusion.sensor_models import (
    detected_sectors,
    lag_uncertainty_samples,
    zone_half_width_samples,
    zone_residuals,
)
from earshot.params import Parameters
from earshot.replay import bundle_measurements, mission_grid

GRID = GridGeometry.spanning(-1.0, -1.0, 7.0, 7.0, 0.05)


def reading(
    pose: tuple[float, float, float],
    sources: list[tuple[float, float]],
    t_s: float,
    rate_hz: float = 48000.0,
) -> Measurement:
    x, y, facing = pose
    pair = PairGeometry(0.2, facing + math.pi / 2, (x, y), rate_hz, 343.0)
    lags = tuple(pair.lag_samples_of_direction(math.atan2(sy - y, sx - x)) for sx, sy in sources)
    integer_lags = np.arange(-pair.max_integer_lag, pair.max_integer_lag + 1)
    # A clear source, 30 noise deviations high: a pose's mean over its windows holds one
    # so high, and the soft model adds such evidence up over poses (0.03 a deviation).
    evidence = sum(
        (30.0 * np.maximum(0.0, 1.0 - np.abs(integer_lags - lag)) for lag in lags),
        np.zeros(integer_lags.size),
    )
    return Measurement(
        robot="r2" if x > 3 else "r1",
        t_s=t_s,
        pair=pair,
        energy_dbfs=-20.0,
        evidence=evidence.astype(np.float32),
        noise_deviation=1.0,
        peak_lags_samples=lags,
        peak_scores=(0.8,) * len(lags),
    )


def facing(pose_xy: tuple[float, float], target: tuple[float, float]) -> float:
    return math.atan2(target[1] - pose_xy[1], target[0] - pose_xy[0])


SOURCES = [(2.0, 4.0), (4.5, 2.5)]
MIDDLE = (3.2, 3.2)
POSES = [(0.0, 0.5), (6.0, 0.5), (0.2, 6.2), (6.2, 5.8)]


def two_source_measurements() -> list[Measurement]:
    measurements = []
    for i, xy in enumerate(POSES):
        pose = (*xy, facing(xy, MIDDLE))
        audible = [s for s in SOURCES if math.dist(xy, s) <= 5.0]
        measurements += [reading(pose, audible, 10.0 * i + j) for j in range(4)]
    return measurements


# The paper's model spreads a region along the zones it saturates: a looser bound for it.
@pytest.mark.parametrize(("model", "within_m"), [("paper", 0.5), ("log-odds", 0.3), ("soft", 0.3)])
def test_two_simultaneous_sources_are_two_candidates(model: str, within_m: float) -> None:
    params = Parameters(sensor_model=model)  # type: ignore[arg-type]
    fusion = Fusion(GRID, params)
    measurements = two_source_measurements()
    fusion.add_all(measurements)
    regions = find_regions(fusion.layers, params)
    near = {s: [r for r in regions if math.dist((r.x_m, r.y_m), s) < within_m] for s in SOURCES}
    assert all(near.values()), regions
    for found in near.values():
        heard = hearing(measurements, found[0].x_m, found[0].y_m, params)
        assert heard.observations >= 8
        assert heard.first_heard_s is not None
        assert heard.last_heard_s is not None
        assert heard.first_heard_s <= heard.last_heard_s
        assert set(heard.robots) <= {"r1", "r2"}
        covariance = np.array(found[0].covariance_m2)
        assert np.all(np.linalg.eigvalsh(covariance) > 0)
        assert found[0].area_m2 == pytest.approx(found[0].cells * 0.05**2)
        assert 0.0 < found[0].confidence <= 1.0


def test_the_touch_filter_and_triangulation_filter_remove_single_pose_areas() -> None:
    params = Parameters(sensor_model="paper", touch_min=1, hits_min=1, require_triangulation=False)
    fusion = Fusion(GRID, params)
    pose = (0.0, 0.5, facing((0.0, 0.5), SOURCES[0]))
    fusion.add_all([reading(pose, [SOURCES[0]], t) for t in range(8)])
    assert find_regions(fusion.layers, params)  # one pose alone makes a region
    for strict in ({"touch_min": 2}, {"hits_min": 2}, {"require_triangulation": True}):
        assert find_regions(fusion.layers, params.model_copy(update=strict)) == []


def region(x: float, y: float) -> Region:
    return Region(x, y, ((0.01, 0.0), (0.0, 0.01)), 0.1, 0.9, 40)


def test_tracker_keeps_ids_while_candidates_move_a_little() -> None:
    tracker = CandidateTracker(match_radius_m=0.5)
    first = tracker.update([region(1.0, 1.0), region(4.0, 4.0)])
    assert [t.id for t in first] == [1, 2]
    moved = tracker.update([region(4.1, 3.9), region(1.2, 1.1), region(8.0, 8.0)])
    assert [t.id for t in moved] == [2, 1, 3]


def test_tracker_merge_keeps_the_older_id_and_a_split_gets_a_new_one() -> None:
    tracker = CandidateTracker(match_radius_m=0.5)
    tracker.update([region(1.0, 1.0)])
    tracker.update([region(1.0, 1.0), region(1.6, 1.0)])  # id 2 appears beside id 1
    merged = tracker.update([region(1.3, 1.0)])
    assert [t.id for t in merged] == [1]
    split = tracker.update([region(1.5, 1.0), region(1.25, 1.0)])
    assert sorted(t.id for t in split) == [1, 3]
    assert next(t.id for t in split if t.region.x_m == 1.25) == 1
    gone = tracker.update([])
    assert gone == []
    assert [t.id for t in tracker.update([region(1.3, 1.0)])] == [4]  # ids are never reused


def test_a_ghost_crossing_is_explained_away() -> None:
    # Two sources heard from three poses below them: the bearings cross at the sources
    # and at two ghosts nearer the robot; the sources spend the bearings first.
    params = Parameters()
    sources = [(2.0, 4.0), (4.5, 4.0)]
    poses = [(1.0, 1.0), (5.5, 1.0), (3.2, 0.5)]
    measurements = []
    for i, xy in enumerate(poses):
        pose = (*xy, facing(xy, (3.25, 4.0)))
        measurements += [reading(pose, sources, 10.0 * i + j) for j in range(4)]
    fusion = Fusion(GRID, params)
    fusion.add_all(measurements)
    everything = find_regions(fusion.layers, params)
    explained = find_regions(fusion.layers, params, fusion.looks)
    assert len(everything) == 4
    assert len(explained) == 2
    for source in sources:
        assert min(math.dist((r.x_m, r.y_m), source) for r in explained) < 0.3


def test_explaining_away_keeps_the_region_most_bearings_cross_first() -> None:
    # A ghost more confident than the source, crossed by one bearing that also passes
    # through the source (A's, along x = 3) and one stray (D's). The source, crossed by
    # three poses' bearings, explains A's; the ghost is left with one and goes.
    params = Parameters()
    source, ghost = (3.0, 3.0), (3.0, 4.0)
    looks = [
        reading((3.0, 0.0, facing((3.0, 0.0), source)), [source], 0.0),
        reading((0.0, 3.0, facing((0.0, 3.0), source)), [source], 1.0),
        reading((6.0, 3.0, facing((6.0, 3.0), source)), [source], 2.0),
        reading((1.0, 6.0, facing((1.0, 6.0), ghost)), [ghost], 3.0),
    ]
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*ghost, spread, 0.1, 0.9, 40), Region(*source, spread, 0.1, 0.6, 40)]
    kept = explain_away(regions, looks, params)
    assert [(r.x_m, r.y_m) for r in kept] == [source]


def test_of_rivals_heard_from_the_same_poses_the_best_crossed_is_kept() -> None:
    # A source and a more confident region 0.2 m beside it, both inside the zones of
    # the bearings that A and B hear (exactly through the source); C hears two peaks,
    # one through each. Both are heard from the same three poses and share A's and
    # B's bearings: rival explanations of one hearing. The source, on all three of its
    # bearings, is kept; the other, grazed by two of them, keeps only C's second peak.
    params = Parameters()
    source, rival = (3.0, 3.0), (3.15, 3.15)
    looks = [
        reading((3.0, 0.0, facing((3.0, 0.0), source)), [source], 0.0),
        reading((0.0, 3.0, facing((0.0, 3.0), source)), [source], 1.0),
        reading((6.0, 0.0, facing((6.0, 0.0), source)), [source, (3.6, 3.6)], 2.0),
    ]
    # C's second peak points through the rival (and on, to (3.6, 3.6)).
    pair = looks[2].pair
    cx, cy = pair.center_m
    to_rival = pair.lag_samples_of_direction(math.atan2(rival[1] - cy, rival[0] - cx))
    looks[2] = dataclasses.replace(
        looks[2], peak_lags_samples=(looks[2].peak_lags_samples[0], to_rival)
    )
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*rival, spread, 0.1, 0.9, 40), Region(*source, spread, 0.1, 0.6, 40)]
    residuals = [zone_residuals(look, *rival, params) for look in looks]
    assert all(len(r) >= 1 for r in residuals)  # the rival is heard from all three poses
    assert 0.5 < residuals[0][0] < 1.0  # A's bearing grazes it
    assert 0.5 < residuals[1][0] < 1.0  # and so does B's
    kept = explain_away(regions, looks, params)
    assert [(r.x_m, r.y_m) for r in kept] == [source]


def test_regions_heard_from_other_poses_are_no_rivals() -> None:
    # The same two regions, but the rival heard from a fourth pose too (D, 1.5 m off
    # across the line between them, through the rival only):
    # it explains more poses, so it is kept first, as the consensus order has it.
    params = Parameters()
    source, rival = (3.0, 3.0), (3.15, 3.15)
    looks = [
        reading((3.0, 0.0, facing((3.0, 0.0), source)), [source], 0.0),
        reading((0.0, 3.0, facing((0.0, 3.0), source)), [source], 1.0),
        reading((6.0, 0.0, facing((6.0, 0.0), source)), [source], 2.0),
        reading((2.09, 4.21, facing((2.09, 4.21), rival)), [rival], 3.0),
    ]
    assert zone_residuals(looks[2], *rival, params)  # C's bearing holds both
    assert not zone_residuals(looks[3], *source, params)  # D's holds the rival only
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*rival, spread, 0.1, 0.9, 40), Region(*source, spread, 0.1, 0.6, 40)]
    kept = explain_away(regions, looks, params)
    assert [(r.x_m, r.y_m) for r in kept] == [rival]


def echo_looks(echo_scores: tuple[float, ...]) -> tuple[list[Measurement], tuple[float, float]]:
    """A source heard from three poses, and two more poses' second peaks crossing beside it.

    Poses A, B and C hear the source alone (peak score 1). D and E hear it too, and a
    second peak each, with `echo_scores`, whose bearings cross at a ghost 2 m off.
    """
    source, ghost = (3.0, 3.0), (1.0, 4.5)
    looks = [
        reading((x, y, facing((x, y), source)), [source], float(i))
        for i, (x, y) in enumerate([(3.0, 0.0), (6.0, 3.0), (5.5, 5.5)])
    ]
    for i, xy in enumerate([(0.0, 2.0), (3.5, 6.0)]):
        between = ((source[0] + ghost[0]) / 2, (source[1] + ghost[1]) / 2)
        look = reading((*xy, facing(xy, between)), [source, ghost], 3.0 + i)
        looks.append(dataclasses.replace(look, peak_scores=(1.0, echo_scores[i])))
    return looks, ghost


@pytest.mark.parametrize(
    ("echo_scores", "hits_min", "ghost_kept"),
    [
        ((0.6, 0.5), 2, False),  # echoes: two lesser peaks are one pose short
        ((0.6, 0.5), 1, True),  # a second source's lesser peaks, one pose more than asked
        ((1.0, 0.5), 2, True),  # D hears the second sound as loud as the first
    ],
)
def test_a_region_of_lesser_peaks_only_needs_a_pose_more(
    echo_scores: tuple[float, float], hits_min: int, ghost_kept: bool
) -> None:
    params = Parameters(hits_min=hits_min)
    looks, ghost = echo_looks(echo_scores)
    source = (3.0, 3.0)
    for look in looks[3:]:
        assert zone_residuals(look, *source, params)
        assert len(zone_residuals(look, *ghost, params)) == 1
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*source, spread, 0.1, 0.9, 40), Region(*ghost, spread, 0.1, 0.8, 40)]
    kept = [(r.x_m, r.y_m) for r in explain_away(regions, looks, params)]
    assert kept == ([source, ghost] if ghost_kept else [source])


TONE_HZ = 3200.0
TONE_PERIOD_SAMPLES = 48000.0 / TONE_HZ  # 15: a 20 cm pair hears the tone every 15 lags


def tone_look(pose_xy: tuple[float, float], source: tuple[float, float], t_s: float) -> Measurement:
    """A look at a tone: a cosine of evidence, peaks at its true lag (first) and aliases."""
    look = reading((*pose_xy, facing(pose_xy, source)), [source], t_s)
    true_lag = look.peak_lags_samples[0]
    integer_lags = np.arange(look.evidence.size) - (look.evidence.size - 1) // 2
    evidence = np.cos(2 * math.pi * (integer_lags - true_lag) / TONE_PERIOD_SAMPLES)
    top = look.pair.max_lag_samples
    aliases = [true_lag + k * TONE_PERIOD_SAMPLES for k in (-4, -3, -2, -1, 1, 2, 3, 4)]
    lags = (true_lag, *(lag for lag in aliases if abs(lag) <= top))  # the true one first
    return dataclasses.replace(
        look,
        evidence=evidence.astype(np.float32),
        peak_lags_samples=lags,
        peak_scores=(1.0,) * len(lags),
    )


def test_a_tones_aliases_are_one_group_and_two_sources_none() -> None:
    look = tone_look((0.0, 0.0), (1.0, 3.0), 0.0)
    assert len(look.peak_lags_samples) >= 3
    assert alias_groups(look, Parameters()) == [set(range(len(look.peak_lags_samples)))]
    # two sources of some bandwidth: narrow peaks, the evidence near zero between them
    two = reading((0.0, 0.0, 0.3), [(1.0, 3.0), (3.0, 0.5)], 0.0)
    assert alias_groups(two, Parameters()) == []


def voted_look(bin_lags: dict[int, float], frequencies_hz: np.ndarray) -> Measurement:
    """A look whose evidence the nonlinear vote makes of bins each at its lag, and its peaks."""
    pair = PairGeometry(0.2, 0.0, (0.0, 0.0), 48000.0, 343.0)
    k = pair.max_integer_lag
    omega = 2 * math.pi * frequencies_hz / pair.sample_rate_hz
    phases = np.ones((1, 4, omega.size), dtype=np.complex64)
    weight = np.zeros((1, 4, omega.size), dtype=np.float32)
    for band_bin, lag in bin_lags.items():
        phases[..., band_bin] = np.exp(-1j * omega[band_bin] * lag)
        weight[..., band_bin] = 1.0
    lags = np.arange(-k, k + 1).astype(np.float64)
    alpha = Parameters().phase_kernel_alpha
    evidence = frame_votes(phases, weight, steering(omega, lags), alpha).evidence(np.ones(1))[0]
    lags_and_scores = evidence_peaks(evidence, 1.0, pair.max_lag_samples, 4.0, 4, 0.5)
    peak_lags, peak_scores = zip(*lags_and_scores, strict=True)
    return Measurement("r1", 0.0, pair, -20.0, evidence, 1.0, peak_lags, peak_scores)


def test_a_tones_aliases_as_the_nonlinear_vote_hears_them_are_one_group() -> None:
    # The nonlinear vote's evidence dips a third as far below zero between a tone's
    # aliases as the correlation's cosine: aliases to phat-snr's evidence, not to a bar
    # set for the plain correlation's.
    frequencies_hz = FrameLayout.for_rate(48000.0, Parameters()).band_frequencies_hz
    tone = int(np.argmin(np.abs(frequencies_hz - TONE_HZ)))
    look = voted_look({tone - 1: 6.0, tone: 6.0, tone + 1: 6.0}, frequencies_hz)
    assert len(look.peak_lags_samples) >= 3
    assert sorted(look.peak_lags_samples) == pytest.approx(
        [6.0 - 2 * TONE_PERIOD_SAMPLES, 6.0 - TONE_PERIOD_SAMPLES, 6.0, 6.0 + TONE_PERIOD_SAMPLES][
            -len(look.peak_lags_samples) :
        ],
        abs=0.5,
    )
    assert alias_groups(look, Parameters()) == [set(range(len(look.peak_lags_samples)))]
    assert alias_groups(look, Parameters(weighting="phat")) == []
    # Two broadband sources voted alike: the evidence between them stays near zero.
    every_bin = {b: (-10.0 if b % 2 else 12.0) for b in range(frequencies_hz.size)}
    two = voted_look(every_bin, frequencies_hz)
    assert sorted(two.peak_lags_samples) == pytest.approx([-10.0, 12.0], abs=0.2)
    assert alias_groups(two, Parameters()) == []


def test_peaks_of_unequal_height_or_with_an_off_centre_trough_are_no_aliases() -> None:
    look = tone_look((0.0, 0.0), (1.0, 3.0), 0.0)
    first, second = look.peak_lags_samples[:2]
    weaker = dataclasses.replace(look, peak_lags_samples=(first, second), peak_scores=(1.0, 0.5))
    assert alias_groups(weaker, Parameters()) == []
    # a strong source's negative side lobe next to it, a weaker source beyond it
    evidence = np.zeros_like(look.evidence)
    centre = (evidence.size - 1) // 2
    evidence[centre - 10], evidence[centre - 8], evidence[centre + 10] = 1.0, -1.0, 1.0
    lobed = dataclasses.replace(
        look, evidence=evidence, peak_lags_samples=(-10.0, 10.0), peak_scores=(1.0, 1.0)
    )
    assert alias_groups(lobed, Parameters()) == []


def test_a_tones_aliases_explain_no_ghost_once_its_place_is_kept() -> None:
    # A beeper heard from three poses: every pose hears it at its true lag and at its
    # aliases. The source is crossed by all three true bearings; a ghost where two
    # poses' aliases cross is left with bearings of sounds already explained.
    params = Parameters()
    source = (3.0, 3.0)
    poses = [(3.0, 0.0), (0.0, 3.0), (6.0, 0.5)]
    looks = [tone_look(xy, source, float(i)) for i, xy in enumerate(poses)]
    ghost = _alias_crossing(looks[0], looks[1])
    assert ghost is not None
    spread = ((0.01, 0.0), (0.0, 0.01))
    regions = [Region(*ghost, spread, 0.1, 0.9, 40), Region(*source, spread, 0.1, 0.6, 40)]
    assert sum(bool(zone_residuals(look, *ghost, params)) for look in looks) >= 2
    kept = explain_away(regions, looks, params)
    assert [(r.x_m, r.y_m) for r in kept] == [source]
    # Without the tone's evidence (each alias a source of its own) the ghost stays.
    apart = [dataclasses.replace(look, evidence=np.zeros_like(look.evidence)) for look in looks]
    assert len(explain_away(regions, apart, params)) == 2


def test_a_tone_heard_from_two_poses_is_no_candidate_and_from_three_it_is() -> None:
    # Two poses' fans of a beeper's aliases cross at the beeper and at ghosts alike: a
    # region of aliases needs a third pose. Two plain bearings still make a source.
    params = Parameters()
    source = (3.0, 3.0)
    poses = [(3.0, 0.0), (0.0, 3.0), (6.0, 0.5)]
    looks = [tone_look(xy, source, float(i)) for i, xy in enumerate(poses)]
    assert all(alias_groups(look, params) for look in looks)
    spread = ((0.01, 0.0), (0.0, 0.01))
    at_source = [Region(*source, spread, 0.1, 0.9, 40)]
    assert explain_away(at_source, looks[:2], params) == []
    assert [(r.x_m, r.y_m) for r in explain_away(at_source, looks, params)] == [source]
    plain = [reading((*xy, facing(xy, source)), [source], float(i)) for i, xy in enumerate(poses)]
    assert [(r.x_m, r.y_m) for r in explain_away(at_source, plain[:2], params)] == [source]


def _alias_crossing(a: Measurement, b: Measurement) -> tuple[float, float] | None:
    """A point 1–5 m from both looks where an alias (not the true lag) of each passes."""
    for x in np.arange(0.5, 6.0, 0.05):
        for y in np.arange(0.5, 6.0, 0.05):
            point = (float(x), float(y))
            if math.dist(point, (3.0, 3.0)) < 1.0:
                continue
            held = [zone_residuals(look, *point, Parameters()) for look in (a, b)]
            if all(h and 0 not in h and min(h.values()) < 0.2 for h in held):
                return point
    return None


def test_zone_residuals_are_the_lag_off_the_peak_in_zone_half_widths() -> None:
    params = Parameters()
    pose = (0.0, 0.0, 0.0)  # facing +x: a source on the x axis is at the broadside
    look = reading(pose, [(3.0, 0.0)], 0.0)
    pair = look.pair
    half = zone_half_width_samples(pair, 0.0, params)
    assert half == pytest.approx(pair.max_lag_samples * params.sector_width_rad / 2)

    def at_lag(lag: float, range_m: float = 3.0) -> tuple[float, float]:
        direction = pair.zone(lag).front_rad
        return range_m * math.cos(direction), range_m * math.sin(direction)

    assert zone_residuals(look, 3.0, 0.0, params) == {0: pytest.approx(0.0, abs=1e-9)}
    (residual,) = zone_residuals(look, *at_lag(0.5 * half), params).values()
    assert residual == pytest.approx(0.5, abs=1e-6)
    assert zone_residuals(look, *at_lag(1.1 * half), params) == {}
    # Beyond the reliable range the bearing still points at its source.
    assert zone_residuals(look, 9.0, 0.0, params) == {0: pytest.approx(0.0, abs=1e-9)}
    assert crossing({(0, 0): 0.0, (0, 1): 0.5, (1, 0): 1.0}, {(0, 0), (0, 1), (1, 0)}) == 1.0


def test_a_source_on_a_poses_axis_is_still_its_bearing_when_bearings_are_counted() -> None:
    # One pose hears the source at its broadside, another along its axis (out of its
    # focus area, so its reading changes no cell there): two poses' bearings hold it.
    params = Parameters()
    source = (3.0, 3.0)
    broadside = reading((3.0, 0.0, facing((3.0, 0.0), source)), [source], 0.0)
    along_axis = reading((0.5, 3.2, facing((0.5, 3.2), source) - math.pi / 2), [source], 1.0)
    (lag,) = along_axis.peak_lags_samples
    theta = along_axis.pair.angle_from_broadside_rad(lag)
    assert abs(theta) > params.focus_half_angle_rad
    table = lag_table(
        along_axis.pair,
        params.sector_width_rad,
        params.focus_half_angle_rad,
        params.reliable_range_m,
    )
    assert detected_sectors(along_axis, table, params) == set()
    (residual,) = zone_residuals(along_axis, *source, params).values()
    assert residual == pytest.approx(0.0, abs=1e-6)
    # A point 1 m off the axis at 2.5 m is 22° off it: beyond a lag error's zone there.
    assert zone_residuals(along_axis, 3.0, 4.2, params) == {}
    spread = ((0.01, 0.0), (0.0, 0.01))
    kept = explain_away([Region(*source, spread, 0.1, 0.9, 40)], [broadside, along_axis], params)
    assert [(r.x_m, r.y_m) for r in kept] == [source]
    placed = triangulated(Region(3.1, 2.9, spread, 0.1, 0.9, 40), [broadside, along_axis], params)
    assert math.dist((placed.x_m, placed.y_m), source) < 0.05


def test_poses_beyond_the_reliable_range_explain_the_source_they_point_at() -> None:
    # Four poses near a source hear it; two poses 8.6 m away hear it too, and their
    # bearings' mirror images cross near them, within D of both, where nothing sounds.
    params = Parameters()
    source = (1.16, 4.73)
    near = [(3.68, 5.12, -38.0), (3.17, 2.86, 21.0), (0.97, 5.82, 169.0), (3.60, 4.29, 256.0)]
    far = [(8.91, 1.01, -70.0), (9.74, 4.17, 220.0)]
    measurements = [
        reading((x, y, math.radians(axis_deg) - math.pi / 2), [source], 10.0 * i + j)
        for i, (x, y, axis_deg) in enumerate(near + far)
        for j in range(4)
    ]
    assert all(math.dist(source, xy[:2]) > params.reliable_range_m for xy in far)
    fusion = Fusion(GridGeometry.spanning(-1.0, -1.0, 11.0, 9.0, 0.05), params)
    fusion.add_all(measurements)
    everything = find_regions(fusion.layers, params)
    assert any(math.dist((r.x_m, r.y_m), (9.5, 2.3)) < 0.5 for r in everything)  # the ghost
    kept = find_regions(fusion.layers, params, fusion.source_looks(), fusion.corroboration)
    assert len(kept) == 1
    assert math.dist((kept[0].x_m, kept[0].y_m), source) < 0.1


def test_a_zone_towards_the_axis_is_a_lag_error_wide_and_wider_on_the_axis_side() -> None:
    params = Parameters()
    pair = reading((0.0, 0.0, 0.0), [(3.0, 0.0)], 0.0).pair
    peak = 0.85 * pair.max_lag_samples
    half = zone_half_width_samples(pair, peak, params)
    assert half == lag_uncertainty_samples(pair, params)  # half a sector spans less here
    theta = pair.angle_from_broadside_rad(peak)
    towards_axis = pair.angle_from_broadside_rad(peak + half) - theta
    towards_broadside = theta - pair.angle_from_broadside_rad(peak - half)
    # The linearised width, dθ = dlag / (k·cos θ), lies between the two sides.
    linearised = half / (pair.max_lag_samples * math.cos(theta))
    assert towards_axis > linearised > towards_broadside


def test_a_lag_error_is_a_time_so_a_zone_spans_one_angle_at_every_rate() -> None:
    # Echoes pull a lag by a time: at 16 kHz the zone is a third as many samples wide.
    params = Parameters()
    spans = {}
    for rate_hz in (16000.0, 44100.0, 48000.0):
        pair = PairGeometry(0.2, 0.0, (0.0, 0.0), rate_hz, 343.0)
        peak = 0.9 * pair.max_lag_samples
        half = zone_half_width_samples(pair, peak, params)
        assert half == pytest.approx(params.lag_uncertainty_us * 1e-6 * rate_hz, rel=1e-12)
        spans[rate_hz] = pair.angle_from_broadside_rad(peak + half) - pair.angle_from_broadside_rad(
            peak - half
        )
    assert spans[16000.0] == pytest.approx(spans[48000.0], rel=1e-9)
    assert spans[44100.0] == pytest.approx(spans[48000.0], rel=1e-9)


def _region_at(x_m: float, y_m: float) -> Region:
    return Region(x_m, y_m, ((0.01, 0.0), (0.0, 0.01)), 0.1, 0.9, 40)


def test_a_region_is_placed_where_its_bearings_cross() -> None:
    params = Parameters()
    source = (3.0, 3.0)
    poses = [(0.5, 0.5), (5.5, 0.8), (0.6, 5.2)]
    looks = [reading((*xy, facing(xy, source)), [source], float(i)) for i, xy in enumerate(poses)]
    moved = triangulated(_region_at(3.08, 2.95), looks, params)
    assert math.dist((moved.x_m, moved.y_m), source) < 1e-3
    assert moved.covariance_m2 == _region_at(0, 0).covariance_m2  # only the position moves


@pytest.mark.parametrize("rate_hz", [16000.0, 48000.0])
def test_an_echo_pulled_lag_drags_the_crossing_less_than_least_squares_would(
    rate_hz: float,
) -> None:
    params = Parameters()
    source = (3.0, 3.0)
    poses = [(0.5, 0.5), (5.5, 0.8), (0.6, 5.2), (5.4, 5.5), (3.0, 0.2), (0.2, 3.0)]
    looks = [
        reading((*xy, facing(xy, source)), [source], float(i), rate_hz)
        for i, xy in enumerate(poses)
    ]
    # The last look's peak is pulled 37.5 µs off (1.8 lags at 48 kHz; its zone still
    # holds the region): a time, whatever the rate.
    pull_samples = 37.5e-6 * rate_hz
    pulled = dataclasses.replace(
        looks[-1], peak_lags_samples=(looks[-1].peak_lags_samples[0] + pull_samples,)
    )
    start = _region_at(3.05, 3.05)
    robust = triangulated(start, [*looks[:-1], pulled], params)
    plain = triangulated(start, [*looks[:-1], pulled], Parameters(lag_uncertainty_us=0.0))
    robust_error_m = math.dist((robust.x_m, robust.y_m), source)
    assert robust_error_m < 0.065
    assert robust_error_m < 0.85 * math.dist((plain.x_m, plain.y_m), source)


def test_a_region_held_by_one_look_or_pulled_to_another_victim_stays_where_it_is() -> None:
    params = Parameters()
    source = (3.0, 3.0)
    one = [reading((0.5, 0.5, facing((0.5, 0.5), source)), [source], 0.0)]
    assert triangulated(_region_at(3.1, 3.1), one, params) == _region_at(3.1, 3.1)
    poses = [(0.5, 0.5), (5.5, 0.8)]
    looks = [reading((*xy, facing(xy, source)), [source], float(i)) for i, xy in enumerate(poses)]
    assert triangulated(_region_at(3.0, 3.0), looks, params).x_m == pytest.approx(3.0, abs=1e-3)
    # Two nearly parallel bearings that hold the region but cross 0.85 m farther along
    # them, beyond the merge radius: the crossing is too ill-conditioned to move to.
    crossing_m = (3.6, 3.6)
    near_parallel = [(0.5, 0.5), (0.9, 0.3)]
    far = [reading((*xy, facing(xy, crossing_m)), [crossing_m], 0.0) for xy in near_parallel]
    start = _region_at(3.0, 3.0)
    assert all(zone_residuals(look, 3.0, 3.0, params) for look in far)
    assert triangulated(start, far, params) == start


def test_candidates_sit_at_their_centroid_or_where_their_bearings_cross() -> None:
    found = {}
    for position in ("centroid", "bearings"):
        params = Parameters(candidate_position=position)  # type: ignore[arg-type]
        fusion = Fusion(GRID, params)
        fusion.add_all(two_source_measurements())
        found[position] = find_regions(fusion.layers, params, fusion.source_looks())
        assert len(found[position]) == len(SOURCES)
    plain = find_regions(fusion.layers, Parameters(candidate_position="centroid"))
    assert {(r.x_m, r.y_m) for r in found["centroid"]} <= {(r.x_m, r.y_m) for r in plain}
    for source in SOURCES:
        centroid = min(math.dist((r.x_m, r.y_m), source) for r in found["centroid"])
        crossing_m = min(math.dist((r.x_m, r.y_m), source) for r in found["bearings"])
        assert crossing_m < 0.05  # the pose means' peaks, fitted on integer lags, cross there
        assert crossing_m <= centroid


def _reference_hearing(
    measurements: list[Measurement], x_m: float, y_m: float, params: Parameters
) -> tuple[int, tuple[str, ...], float | None, float | None]:
    """Who heard a place, detection by detection, as the index must find it."""
    times, robots = [], set()
    for measurement in measurements:
        pair = measurement.pair
        cx, cy = pair.center_m
        if not measurement.detected or math.hypot(x_m - cx, y_m - cy) > params.reliable_range_m:
            continue
        table = lag_table(
            pair, params.sector_width_rad, params.focus_half_angle_rad, params.reliable_range_m
        )
        lag = pair.lag_samples_of_direction(math.atan2(y_m - cy, x_m - cx))
        if table.sectors.sector_of_lag(lag).index in detected_sectors(measurement, table, params):
            times.append(measurement.t_s)
            robots.add(measurement.robot)
    return len(times), tuple(sorted(robots)), min(times, default=None), max(times, default=None)


def test_the_hearing_index_finds_who_heard_a_place_as_detection_by_detection() -> None:
    params = Parameters()
    measurements = two_source_measurements()
    # A third robot with a 10 cm pair (another lag table) and a silent reading.
    ten = dataclasses.replace(measurements[0], robot="r3", t_s=99.0)
    ten = dataclasses.replace(ten, pair=dataclasses.replace(ten.pair, spacing_m=0.1))
    quiet = dataclasses.replace(measurements[1], t_s=98.0, peak_lags_samples=(), peak_scores=())
    log = [*measurements, ten, quiet]
    grown = HearingIndex(params)
    grown.add(log[:5])
    grown.add(log[5:])  # the log grew: its new measurements are taken
    rng = np.random.default_rng(3)
    places = [*SOURCES, MIDDLE, *[tuple(p) for p in rng.uniform(-1.0, 7.0, (60, 2))]]
    heard_somewhere = 0
    for x_m, y_m in places:
        expected = _reference_hearing(log, x_m, y_m, params)
        got = grown.hearing(x_m, y_m)
        assert (got.observations, got.robots, got.first_heard_s, got.last_heard_s) == expected
        assert hearing(log, x_m, y_m, params) == got
        heard_somewhere += expected[0] > 0
    assert heard_somewhere >= 3
    assert grown.seen == len(log)


def test_the_hearing_index_asked_between_additions_grows_as_the_reference() -> None:
    params = Parameters()
    measurements = two_source_measurements()
    ten = dataclasses.replace(measurements[0], robot="r3", t_s=99.0)
    ten = dataclasses.replace(ten, pair=dataclasses.replace(ten.pair, spacing_m=0.1))
    log = [*measurements, ten]
    index = HearingIndex(params)
    rng = np.random.default_rng(4)
    places = [*SOURCES, MIDDLE, *[tuple(p) for p in rng.uniform(-1.0, 7.0, (20, 2))]]
    for end in (1, 3, len(log) - 1, len(log)):  # asked after every addition
        index.add(log[index.seen : end])
        for x_m, y_m in places:
            got = index.hearing(x_m, y_m)
            expected = _reference_hearing(log[:end], x_m, y_m, params)
            assert (got.observations, got.robots, got.first_heard_s, got.last_heard_s) == expected


CANDIDATE_CHANGES: dict[str, object] = {
    "candidate_confidence_min": 0.9,
    "touch_min": 5,
    "hits_min": 3,
    "require_triangulation": not Parameters().require_triangulation,
    "candidate_area_min_m2": 0.3,
    "merge_radius_m": 1.5,
    "corroboration_share_min": 0.4,
    "corroboration_significance_min": 3.0,
    "candidate_position": "centroid",
}


def bearings_of(looks: list[Measurement]) -> list[tuple[object, ...]]:
    return [(m.robot, m.t_s, m.pair, m.peak_lags_samples, m.peak_scores) for m in looks]


def test_candidate_parameters_change_no_cell_look_or_pose_reading(
    example_bundle: Path,
) -> None:
    # What lets the station re-find candidates on the live map when only these change.
    assert set(CANDIDATE_CHANGES) == CANDIDATE_PARAMETERS
    defaults = Parameters()
    bundle = open_bundle(example_bundle)
    measurements, _ = bundle_measurements(bundle, defaults)
    grid = mission_grid(measurements, defaults, bundle.ladar_map)
    base = Fusion(grid, defaults)
    base.add_all(measurements)
    places = [(x, y) for x in np.linspace(1.0, 8.0, 8) for y in np.linspace(1.0, 7.0, 7)]
    for name, value in CANDIDATE_CHANGES.items():
        changed = defaults.model_copy(update={name: value})
        assert same_map(defaults, changed), name
        fusion = Fusion(grid, changed)
        fusion.add_all(measurements)
        for plane in ("value", "touches", "sector_id", "triangulated", "hits"):
            assert np.array_equal(getattr(fusion.layers, plane), getattr(base.layers, plane))
        assert bearings_of(fusion.source_looks()) == bearings_of(base.source_looks()), name
        assert [fusion.corroboration(*p) for p in places] == [
            base.corroboration(*p) for p in places
        ]


def test_any_other_parameter_is_another_map() -> None:
    defaults = Parameters()
    for name, value in {
        "hit_probability": 0.8,
        "lag_uncertainty_us": 30.0,
        "sensor_model": "paper",
        "reliable_range_m": 4.0,
        "ego_lag_tolerance_samples": 2.0,
    }.items():
        assert not same_map(defaults, defaults.model_copy(update={name: value})), name
