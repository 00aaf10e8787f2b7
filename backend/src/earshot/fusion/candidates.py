"""Victim candidates: the connected regions of cells that pass the paper's filters.

A cell is a candidate cell when its confidence reaches `candidate_confidence_min`, it was
covered from at least `touch_min` poses (the touch-count filter of the paper's Figure 6)
and, when `require_triangulation` is set, it carries the true-triangulation flag.
Connected candidate cells (8-neighbourhood) form a region; each region is a candidate.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt
import scipy.ndimage
import scipy.optimize

from earshot.dsp.geometry import elevation_factor
from earshot.dsp.phase_kernel import tone_trough_ratio, voting_alpha
from earshot.fusion.corroboration import Corroboration, corroborated
from earshot.fusion.footprint import LagTable, lag_table
from earshot.fusion.grid import Layers
from earshot.fusion.measurement import Measurement
from earshot.fusion.sensor_models import SENSOR_MODELS, detected_sectors, zone_residuals
from earshot.params import Parameters

EIGHT_NEIGHBOURS = np.ones((3, 3), dtype=bool)

CANDIDATE_PARAMETERS = frozenset(
    {
        "candidate_confidence_min",
        "touch_min",
        "hits_min",
        "require_triangulation",
        "candidate_area_min_m2",
        "merge_radius_m",
        "corroboration_share_min",
        "corroboration_significance_min",
        "candidate_position",
    }
)
"""The parameters only finding candidates on a fused map reads (this module, and the
victims placed from them): a change of these alone leaves every cell, look and pose
reading of the map as it was, and an operator tuning them live needs no re-fuse."""


def same_map(fused: Parameters, wanted: Parameters) -> bool:
    """Whether a map fused with `fused` is the one `wanted` fuses (`CANDIDATE_PARAMETERS` aside)."""
    return all(
        getattr(fused, name) == getattr(wanted, name)
        for name in type(fused).model_fields
        if name not in CANDIDATE_PARAMETERS
    )


@dataclass(frozen=True)
class Region:
    """One connected region of candidate cells.

    Position is the confidence-weighted centroid; `covariance_m2` the weighted spread of
    the cell centres (plus each cell's own extent, cell²/12); `confidence` the highest
    cell confidence in the region.
    """

    x_m: float
    y_m: float
    covariance_m2: tuple[tuple[float, float], tuple[float, float]]
    area_m2: float
    confidence: float
    cells: int


def candidate_cells(layers: Layers, params: Parameters) -> npt.NDArray[np.bool_]:
    """The mask of cells that pass the confidence, touch-count and triangulation filters."""
    confidence = SENSOR_MODELS[params.sensor_model].confidence(layers.value, params)
    mask = (confidence >= params.candidate_confidence_min) & (confidence > 0)
    mask &= layers.touches >= params.touch_min
    mask &= layers.hits >= params.hits_min
    if params.require_triangulation:
        mask &= layers.triangulated
    return mask


def find_regions(
    layers: Layers,
    params: Parameters,
    looks: list[Measurement] | None = None,
    corroboration: Callable[[float, float], Corroboration] | None = None,
) -> list[Region]:
    """The candidate regions, most confident first.

    Connected regions of candidate cells, without slivers smaller than
    `candidate_area_min_m2`, and of regions within `merge_radius_m` of a more confident
    one only that one. Given the `looks` that put sources on the map (and for every
    model but the paper's), regions their bearings do not explain are ghosts and go
    (see `explain_away`), and with `candidate_position` "bearings" each kept region is
    placed where its looks' bearings cross best (see `triangulated`). Given
    `corroboration` (who of the poses covering a place heard it, see
    `fusion.corroboration`), a region they do not corroborate goes too (too few of them
    heard it, or too faintly: see `corroboration.corroborated`): its bearings only
    cross. It is passed over in explaining away, before it can spend the bearings of the
    sources they hold, and asked again where it is placed.
    """
    mask = candidate_cells(layers, params)
    labels, count = scipy.ndimage.label(mask, structure=EIGHT_NEIGHBOURS)
    if count == 0:
        return []
    confidence = SENSOR_MODELS[params.sensor_model].confidence(layers.value, params)
    grid = layers.geometry
    regions = []
    for label, (rows, cols) in enumerate(scipy.ndimage.find_objects(labels), start=1):
        inside = labels[rows, cols] == label
        weights = confidence[rows, cols][inside].astype(np.float64)
        ys = grid.centers_y_m()[rows][:, np.newaxis].repeat(inside.shape[1], axis=1)[inside]
        xs = grid.centers_x_m()[cols][np.newaxis, :].repeat(inside.shape[0], axis=0)[inside]
        total = float(weights.sum())
        x, y = float(weights @ xs / total), float(weights @ ys / total)
        dx, dy = xs - x, ys - y
        cell_spread = grid.cell_m**2 / 12.0
        sxx = float(weights @ (dx * dx) / total) + cell_spread
        syy = float(weights @ (dy * dy) / total) + cell_spread
        sxy = float(weights @ (dx * dy) / total)
        regions.append(
            Region(
                x_m=x,
                y_m=y,
                covariance_m2=((sxx, sxy), (sxy, syy)),
                area_m2=int(inside.sum()) * grid.cell_m**2,
                confidence=float(weights.max()),
                cells=int(inside.sum()),
            )
        )
    regions.sort(key=lambda region: -region.confidence)
    regions = suppress_neighbours(
        [r for r in regions if r.area_m2 >= params.candidate_area_min_m2], params.merge_radius_m
    )
    if looks is None or params.sensor_model == "paper":
        return regions
    kept = explain_away(regions, looks, params, corroboration)
    if params.candidate_position == "bearings":
        kept = [triangulated(region, looks, params) for region in kept]
    if corroboration is None:
        return kept
    return [
        region for region in kept if corroborated(corroboration(region.x_m, region.y_m), params)
    ]


Bearing = tuple[int, int]
"""A look's peak: (look index, peak index)."""


def explain_away(
    regions: list[Region],
    looks: list[Measurement],
    params: Parameters,
    corroboration: Callable[[float, float], Corroboration] | None = None,
) -> list[Region]:
    """Keep the regions that explain bearings no other kept region explains.

    Two bearings always cross; with several sources and echoes they cross at ghosts
    too. Each bearing (a look's peak) explains at most one source. Greedily, as a
    consensus search does, the region crossed by the most poses' unspent bearings is
    kept first (the more confident of a tie), and spends them; a region needs
    `hits_min` such poses, and one more (`SECONDARY_EXTRA_POSES`) when none of them
    is its look's strongest peak: an echo is weaker than the sound it repeats, so
    echoes' bearings crossing at a ghost are all lesser peaks, while a source is the
    strongest sound of some pose that hears it alone. A region most of whose bearings
    are a tone's aliases needs one pose more too (`ALIAS_EXTRA_POSES`): two poses'
    alias fans cross at several places, one of them right. Regions heard from the same
    poses that share `hits_min` of those bearings are rival explanations of one
    hearing (they differ in which of a pose's peaks they take, or in where along the
    shared bearings they lie): of them the one the bearings cross best is kept (see
    `crossing`). A tone's aliases are one sound (see `alias_groups`): a kept region
    that spends one spends them all. The result keeps the regions' order (most
    confident first). Given `corroboration`, a region the poses that cover it do not
    corroborate (`corroboration.corroborated`) is passed over before it spends any
    bearing: its bearings only cross there, and are left to the sources they hold.
    """
    residuals = [
        {
            (look, peak): residual
            for look, measurement in enumerate(looks)
            for peak, residual in zone_residuals(
                measurement, region.x_m, region.y_m, params
            ).items()
        }
        for region in regions
    ]
    one_sound = {
        (look, peak): {(look, other) for other in group}
        for look, measurement in enumerate(looks)
        for group in alias_groups(measurement, params)
        for peak in group
    }
    spent: set[Bearing] = set()
    kept: list[int] = []
    remaining = list(range(len(regions)))

    def unspent(index: int) -> set[Bearing]:
        return set(residuals[index]) - spent

    def poses(bearings: set[Bearing]) -> frozenset[int]:
        return frozenset(look for look, _ in bearings)

    while remaining:
        best = max(
            remaining, key=lambda index: (len(poses(unspent(index))), regions[index].confidence)
        )
        claimed = unspent(best)
        heard = poses(claimed)
        if len(heard) < params.hits_min:
            break
        if len(heard) < params.hits_min + _extra_poses(claimed, looks, one_sound):
            remaining.remove(best)  # an echoes' or a tone's aliases' chance crossing
            continue
        if corroboration is not None and not corroborated(
            corroboration(regions[best].x_m, regions[best].y_m), params
        ):
            remaining.remove(best)  # asked after the count above, which costs nothing
            continue
        rivals = [
            index
            for index in remaining
            if poses(unspent(index)) == heard and len(unspent(index) & claimed) >= params.hits_min
        ]
        best = max(rivals, key=lambda index: crossing(residuals[index], unspent(index)))
        kept.append(best)
        for bearing in residuals[best]:
            spent |= one_sound.get(bearing, {bearing})
        remaining.remove(best)
    return [regions[index] for index in sorted(kept)]


SECONDARY_EXTRA_POSES = 1
"""Poses beyond `hits_min` a region needs when it holds none of its looks' strongest peaks.

A wall's echo travels farther and loses some of its energy to the wall: it is always
weaker than the direct sound at a pose, never its strongest peak. A second source is
its poses' lesser peak wherever a louder one is heard too, and its poses' strongest
where it is heard alone or is the nearer. Held out, regions of only lesser peaks needing
one pose more dropped 28 of 104 false candidates (echo and alias crossings) and one of
312 sources."""


ALIAS_EXTRA_POSES = 1
"""Poses beyond `hits_min` a region needs when most of its bearings are a tone's aliases.

A pair hears a tone at every lag a period apart (3–4 lags of a 20 cm pair for a
3.2 kHz beeper): two poses' fans of aliases cross at as many as 16 places, of which one
is the tone's, where two plain bearings cross at one. A third pose's fan passes through
the tone's place and through few of the others. Held out, 2 of 24 false candidates
fewer and no source lost; in 100 rooms drawn at random 3 of 40 fewer and one of 86
sources lost (a beeper heard from two stops only); two poses more dropped no other
false candidate held out."""


def _extra_poses(
    bearings: set[Bearing], looks: list[Measurement], one_sound: dict[Bearing, set[Bearing]]
) -> int:
    """The poses beyond `hits_min` a region these bearings hold needs.

    `SECONDARY_EXTRA_POSES` when none is its look's strongest peak (only lesser peaks:
    echoes cross so), `ALIAS_EXTRA_POSES` when half or more are a tone's aliases (of a
    group of several in `one_sound`), the more of the two when both hold, else none.
    """
    lesser_only = not any(_is_strongest(looks[look], peak) for look, peak in bearings)
    aliases = sum(len(one_sound.get(bearing, {bearing})) > 1 for bearing in bearings)
    return max(
        SECONDARY_EXTRA_POSES if lesser_only else 0,
        ALIAS_EXTRA_POSES if 2 * aliases >= len(bearings) else 0,
    )


ALIAS_DIP = 0.9
"""How far below zero, as a fraction of how far a tone's evidence falls midway between
its aliases (`phase_kernel.tone_trough_ratio`: minus its peak for the plain correlation,
a third of it for the nonlinear vote), the evidence between two neighbouring peaks must
swing for them to be one tone's aliases; between two sources of some bandwidth it stays
near zero."""

ALIAS_HEIGHT_RATIO = 0.8
"""The weaker of two aliases is at least this fraction of the stronger: a tone's
aliases are equally high but for noise."""

ALIAS_TROUGH_OFF_MIDDLE = 0.15
"""The trough between two aliases lies midway (a cosine's), within this fraction of
their spacing; a strong peak's side lobe beside it does not."""


def _is_strongest(measurement: Measurement, peak: int) -> bool:
    """Whether the peak is as high as the look's highest (a tone's aliases all are)."""
    return measurement.peak_scores[peak] >= max(measurement.peak_scores)


def alias_groups(measurement: Measurement, params: Parameters) -> list[set[int]]:
    """The look's peaks (indices) grouped by the sound they are aliases of, several only.

    A pair spaced wider than half a tone's wavelength hears the tone at several lags, a
    period (fs / f samples) apart, all as high as the true one; they are one bearing of
    which only one can be right. Peaks next to each other in lag are aliases when they
    are about as high and the evidence between them dips, midway, below `ALIAS_DIP` ×
    the weaker one × the trough of a tone's evidence as the estimator votes it with
    `params` (see the `ALIAS_` constants).
    """
    dip = ALIAS_DIP * tone_trough_ratio(voting_alpha(params))
    evidence = measurement.evidence
    max_integer_lag = (evidence.size - 1) // 2
    order = sorted(
        range(len(measurement.peak_lags_samples)), key=measurement.peak_lags_samples.__getitem__
    )
    groups: list[set[int]] = []
    for previous, peak in itertools.pairwise(order):
        low = round(measurement.peak_lags_samples[previous]) + max_integer_lag
        high = round(measurement.peak_lags_samples[peak]) + max_integer_lag
        scores = (measurement.peak_scores[previous], measurement.peak_scores[peak])
        weaker = min(scores)
        if high - low < 2 or weaker < ALIAS_HEIGHT_RATIO * max(scores):
            continue
        between = evidence[low : high + 1]
        trough = int(between.argmin())
        midway = abs(trough - (high - low) / 2) <= ALIAS_TROUGH_OFF_MIDDLE * (high - low)
        if midway and float(between[trough]) <= dip * weaker:
            if groups and previous in groups[-1]:
                groups[-1].add(peak)
            else:
                groups.append({previous, peak})
    return groups


def crossing(residuals: dict[Bearing, float], bearings: set[Bearing]) -> float:
    """How well bearings cross a place: per pose its best bearing's 1 − residual², summed.

    A residual is the lag off the peak's in units of its zone's half width (see
    `sensor_models.zone_residuals`): 1 on the bearing, 0 at the zone's edge, where a
    bearing only grazes the place.
    """
    best: dict[int, float] = {}
    for look, peak in bearings:
        best[look] = max(best.get(look, 0.0), 1.0 - residuals[(look, peak)] ** 2)
    return sum(best.values())


def triangulated(region: Region, looks: list[Measurement], params: Parameters) -> Region:
    """The region placed where the bearings that hold it cross best, in lag time.

    The region's centroid is the middle of where its zones overlap, which a zone wider on
    one side (towards a pair's axis) or a few grazing bearings pull aside. Each look whose
    zone holds the centroid gives its nearest peak's lag; the place whose lags differ
    least from them is the maximum-likelihood position under lag errors that are alike
    in time at every angle and rate (a soft-L1 loss of scale `lag_uncertainty_us` keeps
    an echo-pulled lag from dragging it). With fewer than `hits_min` such looks, or a place
    farther than `merge_radius_m` from the centroid (another victim's), the centroid stays.
    """
    bearings = []
    for look in looks:
        residuals = zone_residuals(look, region.x_m, region.y_m, params)
        if residuals:
            nearest = min(residuals, key=lambda peak: residuals[peak])
            bearings.append((look.pair, look.peak_lags_samples[nearest]))
    if len(bearings) < max(params.hits_min, 2):
        return region

    height_offset_m = params.source_height_offset_m

    def lag_errors_us(point: npt.NDArray[np.float64]) -> list[float]:
        return [
            (pair.lag_samples_of_place(point[0], point[1], height_offset_m) - lag)
            * 1e6
            / pair.sample_rate_hz
            for pair, lag in bearings
        ]

    uncertainty = params.lag_uncertainty_us
    solution = scipy.optimize.least_squares(
        lag_errors_us,
        np.array([region.x_m, region.y_m]),
        loss="soft_l1" if uncertainty > 0 else "linear",
        f_scale=uncertainty or 1.0,
    )
    x_m, y_m = (float(value) for value in solution.x)
    if not solution.success or math.hypot(x_m - region.x_m, y_m - region.y_m) > (
        params.merge_radius_m
    ):
        return region
    return replace(region, x_m=x_m, y_m=y_m)


def suppress_neighbours(regions: list[Region], radius_m: float) -> list[Region]:
    """Keep, of regions closer than `radius_m`, only the most confident (one source, one candidate).

    `regions` must come most confident first.
    """
    kept: list[Region] = []
    for region in regions:
        if all(math.hypot(region.x_m - k.x_m, region.y_m - k.y_m) > radius_m for k in kept):
            kept.append(region)
    return kept


@dataclass(frozen=True)
class Hearing:
    """Which measurements heard a place: count, robots, first and last robot-clock time."""

    observations: int
    robots: tuple[str, ...]
    first_heard_s: float | None
    last_heard_s: float | None


def hearing(measurements: list[Measurement], x_m: float, y_m: float, params: Parameters) -> Hearing:
    """The detections whose zone holds the point, within the reliable range."""
    index = HearingIndex(params)
    index.add(measurements)
    return index.hearing(x_m, y_m)


class HearingIndex:
    """A growing log's detections as arrays, to ask who heard a place at numpy's pace.

    A detection hears a place within the reliable range when the place's direction falls
    in one of the merged sectors of the detection's in-focus peaks (`detected_sectors`).
    """

    def __init__(self, params: Parameters) -> None:
        """No detection yet, for maps fused with `params`."""
        self.params = params
        self.seen = 0
        """How many measurements of the log `add` has taken."""
        self._tables: dict[int, tuple[int, LagTable]] = {}
        """By the table's identity: its index among the tables, and the table."""
        self._robots: dict[str, int] = {}
        self._new_rows: list[tuple[float, ...]] = []
        """Per detection taken since the arrays were last grown: t, centre x and y, axis,
        k, its table's index, its robot's index."""
        self._new_sectors: list[tuple[int, ...]] = []
        self._arrays = tuple(np.zeros(0) for _ in range(7))
        self._sector_array = np.zeros((0, 1), dtype=np.int64)
        """Per detection, its detected sectors, padded with -1."""

    def add(self, measurements: Sequence[Measurement]) -> None:
        """Take the log's next measurements, the ones after the `seen` taken so far."""
        params = self.params
        for measurement in measurements:
            if not measurement.detected:
                continue
            pair = measurement.pair
            table = lag_table(
                pair, params.sector_width_rad, params.focus_half_angle_rad, params.reliable_range_m
            )
            table_index, _ = self._tables.setdefault(id(table), (len(self._tables), table))
            robot_index = self._robots.setdefault(measurement.robot, len(self._robots))
            self._new_rows.append(
                (
                    measurement.t_s,
                    *pair.center_m,
                    pair.axis_rad,
                    pair.max_lag_samples,
                    float(table_index),
                    float(robot_index),
                )
            )
            self._new_sectors.append(tuple(sorted(detected_sectors(measurement, table, params))))
        self.seen += len(measurements)

    def _grow(self) -> None:
        """Append the detections taken since the last question to the arrays."""
        if not self._new_rows:
            return
        rows = np.asarray(self._new_rows, dtype=np.float64)
        self._arrays = tuple(
            np.concatenate([old, rows[:, column]]) for column, old in enumerate(self._arrays)
        )
        width = max(self._sector_array.shape[1], *(len(sectors) for sectors in self._new_sectors))
        grown = np.full((len(self._new_sectors), width), -1, dtype=np.int64)
        for row, sectors in enumerate(self._new_sectors):
            grown[row, : len(sectors)] = sectors
        old = self._sector_array
        padded = np.pad(old, ((0, 0), (0, width - old.shape[1])), constant_values=-1)
        self._sector_array = np.concatenate([padded, grown])
        self._new_rows, self._new_sectors = [], []

    def hearing(self, x_m: float, y_m: float) -> Hearing:
        """Which of the detections taken so far hear the place (x, y)."""
        self._grow()
        t_s, cx, cy, axis, k, table_index, robot_index = self._arrays
        dx, dy = x_m - cx, y_m - cy
        ranges_m = np.hypot(dx, dy)
        lag = (
            k
            * np.cos(np.arctan2(dy, dx) - axis)
            * elevation_factor(ranges_m, self.params.source_height_offset_m)
        )
        sector = np.full(lag.shape, -2, dtype=np.int64)
        for index, table in self._tables.values():
            mine = table_index == index
            sector[mine] = table.sectors.sector_of_lags(lag[mine])
        heard = (ranges_m <= self.params.reliable_range_m) & (
            self._sector_array == sector[:, np.newaxis]
        ).any(axis=1)
        times = t_s[heard]
        heard_by = set(np.unique(robot_index[heard]).tolist())
        robots = {robot for robot, index in self._robots.items() if index in heard_by}
        return Hearing(
            int(heard.sum()),
            tuple(sorted(robots)),
            float(times.min()) if times.size else None,
            float(times.max()) if times.size else None,
        )


@dataclass(frozen=True)
class TrackedRegion:
    """A region with the stable id it carries while the map evolves."""

    id: int
    region: Region


class CandidateTracker:
    """Gives regions ids that stay put while the map changes.

    A region within `match_radius_m` of a known candidate takes its id: the oldest
    candidate first (so of two that merge, the older id survives), and of several new
    regions near one candidate the nearest (a split gives the others new ids). Ids are
    never reused.
    """

    def __init__(self, match_radius_m: float) -> None:
        """No candidate known yet; the first id is 1."""
        self.match_radius_m = match_radius_m
        self.tracked: list[TrackedRegion] = []
        self._next_id = 1

    def update(self, regions: list[Region]) -> list[TrackedRegion]:
        """Match the map's current regions to the known candidates; returns them with ids."""
        pairs = sorted(
            (old.id, math.hypot(new.x_m - old.region.x_m, new.y_m - old.region.y_m), i)
            for old in self.tracked
            for i, new in enumerate(regions)
            if math.hypot(new.x_m - old.region.x_m, new.y_m - old.region.y_m) <= self.match_radius_m
        )
        ids: dict[int, int] = {}
        for old_id, _distance, i in pairs:
            if i not in ids and old_id not in ids.values():
                ids[i] = old_id
        tracked = []
        for i, region in enumerate(regions):
            if i not in ids:
                ids[i] = self._next_id
                self._next_id += 1
            tracked.append(TrackedRegion(ids[i], region))
        self.tracked = tracked
        return tracked
