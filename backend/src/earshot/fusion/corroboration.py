"""Corroboration: of the poses that could hear a place, the share that heard a source there.

A source that sounds through a mission is heard from nearly every pose that covers it:
each such pose's evidence stands high at the lag the place makes there. Where bearings
only cross (two or three poses' echoes, mirror images or a tone's aliases meeting at a
ghost) the other poses that cover the place hold nothing at its lag. Explaining away
(`candidates.explain_away`) weighs bearings, the peaks poses detected; corroboration
weighs every pose that covers the place, heard there or not, and so tells the two
apart.

A pose covers a place within the reliable range D whose direction lies in its focus
area, unless the pose was silent (its energy below T: nothing sounded, so nothing could
be heard from it) or deafened: its robot makes its own noise (`fusion.egonoise`) and
the pose detected nothing else, as under a robot's motors on a listening drive, so that
it could not tell whether a source sounded there unless it heard one there anyway (in
100 rooms drawn at random with robots noisy and listening on drives, 33 of 162 sources
found in 82 candidates, against 18 in 56 while those poses counted). It heard a
source there when its evidence at the place's lag stands
`HEARD_SIGNIFICANCE` noise deviations high, or when one of its peaks' zones holds the
place (a source masked in the mean by a louder one is still among its peaks, see
`measurement.pose_reading`).

A pose that did not hear a place counts as likely as it was to hear there what the
poses that did heard (`detection_probability`): a pose loud with its robot's motors,
or one of a single window where the others are means of many, could not have heard a
source that the quiet poses heard at a few deviations, and its silence there says
little (in the 100 rooms with noisy robots, 42 sources found in 84 candidates,
against 34 in 74 while every such pose counted whole).

A count weighs a pose that heard a place at 3 deviations as one that heard it at 30.
The covering poses' mean evidence at the place's lag weighs them by how loud it was
there: a source is loud at every pose that covers it, while where echoes' bearings
cross, the crossing poses' lesser peaks and the others' noise make a low mean. A
place is corroborated (`corroborated`) when both stand high enough.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.special

from earshot.dsp.geometry import elevation_factor
from earshot.fusion.measurement import Measurement
from earshot.fusion.sensor_models import silent, zone_half_width_samples
from earshot.params import Parameters

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

CERTAIN_DEVIATIONS = 5.0
"""A pose expected this many noise deviations above `HEARD_SIGNIFICANCE` is sure to hear.

Its chance to miss is then below 3·10⁻⁷ (Φ(-5)); taking it as nought keeps the counts
of poses sure to hear whole, so that a share such as 4 of 5 stands where it is."""

HEARD_SIGNIFICANCE = 3.0
"""Evidence this many noise deviations high at a place's lag says the pose heard it.

Uncorrelated noise alone stands so high at a given lag in 0.13 % of poses (one-sided
Gaussian tail); a source the pose heard, even one too weak or too masked to be detected
as a peak of its own (`peak_significance_min`), mostly does."""


@dataclass(frozen=True)
class Corroboration:
    """How many poses heard a source at a place, of how many that cover it (`covering`).

    A covering pose that did not hear the place counts in `covering` by its chance to
    have heard it (`detection_probability`), and so in `significance_sum`, the covering
    poses' evidence at the place's lag summed, in noise deviations.
    """

    heard: int
    covering: float
    significance_sum: float

    @property
    def share(self) -> float:
        """The share of the covering poses that heard the place; 1 when none covers it."""
        return self.heard / self.covering if self.covering else 1.0

    @property
    def mean_significance(self) -> float:
        """The covering poses' mean evidence at its lag (σ); infinite when none covers it."""
        return self.significance_sum / self.covering if self.covering else math.inf


def corroborated(corroboration: Corroboration, params: Parameters) -> bool:
    """Whether the poses covering a place say a source is there.

    At least `corroboration_share_min` of them heard it, and their evidence at its lag
    stands `corroboration_significance_min` noise deviations high on average. Held out
    (12 draws of the suite, 348 sources), the mean at 7 σ dropped 7 of 31 false
    candidates and one of 286 sources found; in 100 rooms drawn at random, 7 of 48 and
    none of 84, and in 150 other rooms 6 of 81 and one of 136. Of the regions explaining
    away kept, a source's covering poses stood 10 to 65 deviations high on average there
    (10th to 90th percentile), a ghost's, where two or three lesser peaks cross, 6 to 19.
    """
    return (
        corroboration.share >= params.corroboration_share_min
        and corroboration.mean_significance >= params.corroboration_significance_min
    )


class PoseEvidence:
    """A map's pose readings, silent ones aside, as arrays to ask who heard a place.

    Readings are taken one by one as the map is fused (`add`, cheap: a reference) and
    turned into arrays when a question first needs them. The log only grows: a question
    about the map as it stood after its first `count` readings reads those rows only,
    so a snapshot may be asked while more readings arrive (from another thread too); it
    is asked by one thread at a time (a station session's refreshes take turns).
    """

    def __init__(self, params: Parameters) -> None:
        """No reading yet, for a map fused with `params`."""
        self.params = params
        self._taken: list[Measurement] = []
        self._rows = 0
        """How many of `_taken` the arrays hold."""
        self._place = np.zeros((0, 7))
        """Per row: the pair's centre x and y, its axis, its maximum lag K (samples), the
        L of the integer lags -L … L its evidence is given at, the band's power (the
        energy as a power ratio to full scale) and the evidence's noise deviation."""
        self._evidence = np.zeros((0, 1))
        """Per row: the evidence at lags -K … K, then zeros to the widest row's width."""
        self._peaks = np.zeros((0, 1, 2))
        """Per row and peak: its lag and its zone's half width (NaN: no peak)."""
        self._robot_codes: dict[str, int] = {}
        """Each robot of the rows, numbered in the order they came."""
        self._robot_rows = np.zeros(0, dtype=np.intp)
        """Per row: its robot's number."""

    def __len__(self) -> int:
        """How many readings were taken so far."""
        return len(self._taken)

    def add(self, reading: Measurement) -> None:
        """Take the map's next pose reading (a silent one is left out: it heard nothing)."""
        if not silent(reading, self.params):
            self._taken.append(reading)

    def corroboration(
        self,
        x_m: float,
        y_m: float,
        count: int,
        pending: Sequence[Measurement] = (),
        ego_lags: Mapping[str, tuple[float, ...]] | None = None,
    ) -> Corroboration:
        """Who of the first `count` readings taken, and of `pending`, heard the place.

        A reading's peaks within `ego_lag_tolerance_samples` of its robot's `ego_lags`
        (the robot's own noise, found by then) are no detection of its.
        """
        self._grow(count)
        place, evidence, peaks = self._place[:count], self._evidence[:count], self._peaks[:count]
        lags = ego_lags or {}
        ego = _ego_table(list(self._robot_codes), lags)[self._robot_rows[:count]]
        found = _heard(place, evidence, peaks, ego, x_m, y_m, self.params)
        extra = [r for r in pending if not silent(r, self.params)]
        if extra:
            ego = _ego_table([r.robot for r in extra], lags)
            more = _heard(*_rows(extra, self.params), ego, x_m, y_m, self.params)
            found = Corroboration(
                found.heard + more.heard,
                found.covering + more.covering,
                found.significance_sum + more.significance_sum,
            )
        return found

    def _grow(self, count: int) -> None:
        """Turn the readings taken up to `count` into rows of the arrays."""
        if count <= self._rows:
            return
        place, evidence, peaks = _rows(self._taken[self._rows : count], self.params)
        self._place = np.concatenate([self._place, place])
        self._evidence = _stack_padded([self._evidence, evidence], fill=0.0)
        self._peaks = _stack_padded([self._peaks, peaks], fill=np.nan)
        codes = [
            self._robot_codes.setdefault(reading.robot, len(self._robot_codes))
            for reading in self._taken[self._rows : count]
        ]
        self._robot_rows = np.concatenate([self._robot_rows, np.array(codes, dtype=np.intp)])
        self._rows = count


def _ego_table(robots: Sequence[str], ego_lags: Mapping[str, tuple[float, ...]]) -> FloatArray:
    """Per robot, its ego lags (NaN past them): a row each, in the order given."""
    width = max((len(ego_lags.get(robot, ())) for robot in robots), default=0)
    table = np.full((len(robots), max(width, 1)), np.nan)
    for row, robot in enumerate(robots):
        own = ego_lags.get(robot, ())
        table[row, : len(own)] = own
    return table


def _rows(
    readings: Sequence[Measurement], params: Parameters
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The arrays' rows (see `PoseEvidence`) of these readings."""
    place = np.array(
        [
            (
                *r.pair.center_m,
                r.pair.axis_rad,
                r.pair.max_lag_samples,
                r.pair.max_integer_lag,
                10.0 ** (r.energy_dbfs / 10.0),
                max(r.noise_deviation, 1e-12),
            )
            for r in readings
        ],
        dtype=np.float64,
    ).reshape(-1, 7)
    width = max((r.evidence.size for r in readings), default=1)
    evidence = np.zeros((len(readings), width))
    most_peaks = max((len(r.peak_lags_samples) for r in readings), default=1)
    peaks = np.full((len(readings), max(most_peaks, 1), 2), np.nan)
    for row, reading in enumerate(readings):
        evidence[row, : reading.evidence.size] = reading.evidence / place[row, 6]
        zones = [
            (lag, zone_half_width_samples(reading.pair, lag, params))
            for lag in reading.peak_lags_samples
        ]
        if zones:
            peaks[row, : len(zones)] = zones
    return place, evidence, peaks


def _stack_padded(parts: list[FloatArray], fill: float) -> FloatArray:
    """Rows of every part, one after the other, padded with `fill` along axis 1."""
    width = max(part.shape[1] for part in parts)
    padded = [
        np.pad(
            part,
            [(0, 0), (0, width - part.shape[1])] + [(0, 0)] * (part.ndim - 2),
            constant_values=fill,
        )
        for part in parts
    ]
    stacked: FloatArray = np.concatenate(padded)
    return stacked


def _heard(
    place: FloatArray,
    evidence: FloatArray,
    peaks: FloatArray,
    ego_lags: FloatArray,
    x_m: float,
    y_m: float,
    params: Parameters,
) -> Corroboration:
    """Who of the rows cover the place (x, y), who heard it, and how loud it was there."""
    # Most poses of a long mission lie beyond D of any one place: the rest is theirs only.
    ranges_m = np.hypot(x_m - place[:, 0], y_m - place[:, 1])
    near = np.flatnonzero(ranges_m <= params.reliable_range_m)
    cx, cy, axis, k, max_integer_lag, power, deviation = place[near].T
    level_lag = k * np.cos(np.arctan2(y_m - cy, x_m - cx) - axis)
    covering = np.abs(level_lag) <= k * math.sin(params.focus_half_angle_rad)
    # The lag a source there makes, off the pairs' height: what each pose heard it at.
    lag = level_lag * elevation_factor(ranges_m[near], params.source_height_offset_m)
    # The evidence at the place's lag, interpolated between the integer lags around it.
    position = np.clip(lag + max_integer_lag, 0.0, 2.0 * max_integer_lag)
    below = np.minimum(np.floor(position), np.maximum(2.0 * max_integer_lag - 1.0, 0.0))
    fraction = position - below
    low = below.astype(np.intp)
    high = np.minimum(low + 1, evidence.shape[1] - 1)
    significance = (1.0 - fraction) * evidence[near, low] + fraction * evidence[near, high]
    peak_lags, half_widths = peaks[near, :, 0], peaks[near, :, 1]
    with np.errstate(invalid="ignore"):
        # The peaks `egonoise.without_lags` would leave out of a look, row by row at once.
        own_noise = (
            np.abs(peak_lags[:, :, np.newaxis] - ego_lags[near, np.newaxis, :])
            <= params.ego_lag_tolerance_samples
        ).any(axis=2)
        peak_lags = np.where(own_noise, np.nan, peak_lags)
        in_zone = (np.abs(lag[:, np.newaxis] - peak_lags) <= half_widths).any(axis=1)
    loud = significance >= HEARD_SIGNIFICANCE
    # A pose of a robot that makes its own noise, and that detected nothing else, was
    # deafened by it: it could not tell whether a source sounded there, unless it heard
    # one there anyway.
    deafened = ~np.isnan(ego_lags[near]).all(axis=1) & np.isnan(peak_lags).all(axis=1)
    covering &= loud | ~deafened
    heard = covering & (loud | in_zone)
    weight = np.where(
        heard, 1.0, detection_probability(significance, deviation, power, heard & loud)
    )[covering]
    return Corroboration(
        int(heard.sum()), float(weight.sum()), float((weight * significance[covering]).sum())
    )


def detection_probability(
    significance: FloatArray, deviation: FloatArray, power: FloatArray, reference: BoolArray
) -> FloatArray:
    """Per pose, its chance to hear at a place what the `reference` poses heard there.

    `significance` is each pose's evidence at the place's lag in noise deviations,
    `deviation` its evidence's noise deviation and `power` its band's. The reference
    poses' median evidence at the lag (`significance` times `deviation`: the
    correlation's own height, which averaging windows leaves where it is) is what a
    pose as loud as their median power would hold there; a louder pose holds less of
    it in proportion (at a low signal-to-noise ratio the normalised correlation of a
    source is its share of the band's power), a quieter one no more (a source's
    share saturates). Each pose's chance is that its expected evidence, give or take
    its noise (one deviation, Gaussian), stands `HEARD_SIGNIFICANCE` high. With no
    reference pose there is no telling: every chance is one.
    """
    if not reference.any():
        return np.ones(significance.shape)
    height = float(np.median(significance[reference] * deviation[reference]))
    reference_power = float(np.median(power[reference]))
    expected = height * np.minimum(1.0, reference_power / power) / deviation
    margin = expected - HEARD_SIGNIFICANCE
    chance: FloatArray = np.where(margin >= CERTAIN_DEVIATIONS, 1.0, scipy.special.ndtr(margin))
    return chance
