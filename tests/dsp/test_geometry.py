import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from earshot.angles import wrap_angle_rad
from earshot.dsp.geometry import PairGeometry, integer_lag_reach

PAIR_20CM = ((0.0, 0.10), (0.0, -0.10))


def geometry(spacing_m: float = 0.2, rate_hz: float = 48000.0) -> PairGeometry:
    return PairGeometry.from_mics(((0.0, spacing_m / 2), (0.0, -spacing_m / 2)), rate_hz, 343.0)


def test_paper_k_and_57_lags_for_20_cm_at_48_khz() -> None:
    g = geometry()
    assert g.max_lag_samples == pytest.approx(0.2 * 48000 / 343.0)
    assert g.lag_count == 57


def test_10_cm_pair_distinguishes_29_lags() -> None:
    assert geometry(0.1).lag_count == 29


def test_the_evidence_reaches_the_largest_delay() -> None:
    # 9.33 lags at 16 kHz: the lag it rounds to (9) falls short of it, 10 reaches it.
    assert geometry(rate_hz=16000.0).max_integer_lag == 10
    assert geometry(rate_hz=16000.0).max_rounded_lag == 9  # its last native sector
    assert geometry(rate_hz=44100.0).max_integer_lag == 26  # k = 25.7
    assert integer_lag_reach(28.0) == 28
    assert integer_lag_reach(28.0 + 1e-12) == 28  # a rounding error above an integer
    assert integer_lag_reach(27.2) == 28


def test_broadside_of_left_right_pair_is_forward() -> None:
    g = PairGeometry.from_mics(PAIR_20CM, 48000.0, 343.0)
    assert g.broadside_rad == pytest.approx(0.0)
    assert g.axis_rad == pytest.approx(math.pi / 2)


def test_positive_lag_means_sound_from_mic_0_side() -> None:
    g = geometry()
    zone = g.zone(g.max_lag_samples / 2)
    assert zone.front_rad == pytest.approx(math.radians(30.0))
    assert zone.back_rad == pytest.approx(math.radians(150.0))


def test_zone_halves_mirror_about_the_pair_axis() -> None:
    g = PairGeometry.from_mics(((0.3, 0.2), (0.1, 0.0)), 44100.0, 343.0)
    for lag in np.linspace(-g.max_lag_samples, g.max_lag_samples, 11):
        zone = g.zone(float(lag))
        # Mirror about the axis: reflecting one half gives the other.
        assert wrap_angle_rad(2 * g.axis_rad - zone.front_rad) == pytest.approx(
            zone.back_rad, abs=1e-9
        )
        assert g.lag_samples_of_direction(zone.front_rad) == pytest.approx(lag, abs=1e-9)
        assert g.lag_samples_of_direction(zone.back_rad) == pytest.approx(lag, abs=1e-9)


def test_coincident_mics_are_refused() -> None:
    with pytest.raises(ValueError, match="same place"):
        PairGeometry.from_mics(((0.1, 0.1), (0.1, 0.1)), 48000.0, 343.0)


@given(st.floats(-math.pi / 2, math.pi / 2))
def test_angle_lag_round_trip(theta: float) -> None:
    g = geometry()
    assert g.angle_from_broadside_rad(g.lag_samples_of_angle(theta)) == pytest.approx(
        theta, abs=1e-6
    )


@given(st.floats(-1e3, 1e3))
def test_lag_beyond_the_physical_range_is_clipped_to_endfire(lag: float) -> None:
    g = geometry()
    theta = g.angle_from_broadside_rad(lag)
    assert -math.pi / 2 <= theta <= math.pi / 2
    if abs(lag) >= g.max_lag_samples:
        assert abs(theta) == pytest.approx(math.pi / 2)
