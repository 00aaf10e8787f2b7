import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from earshot.dsp.geometry import PairGeometry
from earshot.dsp.sectors import SectorMap, in_focus


def geometry(spacing_m: float = 0.2, rate_hz: float = 48000.0) -> PairGeometry:
    return PairGeometry.from_mics(((0.0, spacing_m / 2), (0.0, -spacing_m / 2)), rate_hz, 343.0)


def test_native_sectors_one_per_lag_with_boundaries_at_half_lags() -> None:
    g = geometry()
    sectors = SectorMap(g)
    assert len(sectors) == 57
    for sector in sectors.sectors:
        assert sector.first_lag == sector.last_lag
        lag = sector.first_lag
        assert math.sin(sector.low_rad) == pytest.approx(max(-1.0, (lag - 0.5) / g.max_lag_samples))
        assert math.sin(sector.high_rad) == pytest.approx(min(1.0, (lag + 0.5) / g.max_lag_samples))


def test_sectors_tile_the_half_circle_and_widen_towards_the_axis() -> None:
    sectors = SectorMap(geometry()).sectors
    assert sectors[0].low_rad == pytest.approx(-math.pi / 2)
    assert sectors[-1].high_rad == pytest.approx(math.pi / 2)
    for a, b in itertools.pairwise(sectors):
        assert a.high_rad == pytest.approx(b.low_rad)
    widths = [s.width_rad for s in sectors[28:]]
    assert widths[0] < widths[10] < widths[20]


def test_merging_to_7_5_degrees_is_symmetric_and_near_the_width_in_front() -> None:
    merged = SectorMap(geometry(), math.radians(7.5))
    lows = [s.low_rad for s in merged.sectors]
    highs = [s.high_rad for s in merged.sectors]
    assert lows == pytest.approx([-h for h in reversed(highs)])
    middle = merged.sector_of_lag(0.0)
    assert middle.low_rad == pytest.approx(-middle.high_rad)
    in_front = [s for s in merged.sectors if abs(s.center_rad) < math.radians(45)]
    for sector in in_front:
        assert math.radians(5.0) < sector.width_rad < math.radians(10.0)


def test_zone_of_a_sector_has_its_mirror_behind() -> None:
    merged = SectorMap(geometry(), math.radians(7.5))
    sector = merged.sector_of_angle(math.radians(20.0))
    zone = merged.zone(sector)
    assert zone.front_rad == pytest.approx((sector.low_rad, sector.high_rad))
    assert zone.back_rad == pytest.approx((math.pi - sector.high_rad, math.pi - sector.low_rad))


def test_focus_area() -> None:
    assert in_focus(math.radians(59.0), math.radians(60.0))
    assert not in_focus(math.radians(-61.0), math.radians(60.0))


@given(
    st.floats(-40.0, 40.0),
    st.sampled_from([0.0, 0.05, 0.13, 0.3]),
    st.sampled_from([48000.0, 16000.0]),  # k = 28.0 and 9.33: the evidence reaches 10
)
def test_every_lag_maps_to_the_sector_holding_its_angle(
    lag: float, width_rad: float, rate_hz: float
) -> None:
    g = geometry(rate_hz=rate_hz)
    sectors = SectorMap(g, width_rad)
    sector = sectors.sector_of_lag(lag)
    nearest = max(-g.max_rounded_lag, min(g.max_rounded_lag, round(lag)))
    assert sector.first_lag <= nearest <= sector.last_lag
    theta = g.angle_from_broadside_rad(nearest)
    assert sector.low_rad - 1e-12 <= theta <= sector.high_rad + 1e-12
    assert sectors.sector_of_angle(theta) == sector


def test_vectorised_lookup_matches_scalar() -> None:
    sectors = SectorMap(geometry(), math.radians(7.5))
    lags = np.linspace(-30, 30, 241)
    indices = sectors.sector_of_lags(lags)
    assert [int(i) for i in indices] == [sectors.sector_of_lag(float(x)).index for x in lags]
