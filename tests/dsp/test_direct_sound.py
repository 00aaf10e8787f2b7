import itertools
import math

import numpy as np
import pytest

from earshot.dsp.direct_sound import (
    NOISE_FLOOR_MARGIN,
    DirectCross,
    DirectSound,
    NoiseFloor,
    reverberation_decay_per_hop,
)
from earshot.dsp.gcc import FLOOR_ONLY_SHARE, weighted_spectrum
from earshot.dsp.spectra import FrameLayout, WindowSpectra
from earshot.params import Parameters

LAYOUT = FrameLayout.for_rate(48000.0, Parameters())


def power(*rows: list[float]) -> np.ndarray:
    return np.array(rows, dtype=np.float32)


def test_a_windows_floor_is_the_minimum_over_the_windows_around_it() -> None:
    floor = NoiseFloor(memory_windows=2, lookahead_windows=1)
    # Each window against itself and the one after it, the later windows also against
    # the two before.
    assert floor.update(power([5, 1], [3, 4]), power([4, 9])).tolist() == [[3, 1], [3, 1]]
    # remembered: the last two windows, [5, 1] and [3, 4]
    assert floor.update(power([4, 9]), power([6, 6], [0, 0])).tolist() == [[3, 1]]
    # remembered now: [3, 4] and [4, 9]; [5, 1] is forgotten; the stream ends after [6, 6]
    assert floor.update(power([6, 6])).tolist() == [[3, 4]]
    assert floor.update(power([8, 8], [7, 7])).tolist() == [[4, 6], [6, 6]]


def test_an_empty_first_block_has_no_floor_and_is_not_remembered() -> None:
    floor = NoiseFloor()
    assert floor.update(np.zeros((0, 3), dtype=np.float32)).shape == (0, 3)
    assert floor.update(power([2, 3, 4])).tolist() == [[2, 3, 4]]


@pytest.mark.parametrize("cut", [[1] * 12, [3, 3, 3, 3], [12], [5, 1, 6], [2, 0, 10]])
def test_a_stream_cut_into_any_blocks_has_the_same_floors(cut: list[int]) -> None:
    rng = np.random.default_rng(3)
    stream = rng.exponential(1.0, (12, 5)).astype(np.float32)
    whole = NoiseFloor(memory_windows=4, lookahead_windows=2).update(stream)
    floor = NoiseFloor(memory_windows=4, lookahead_windows=2)
    starts = np.cumsum([0, *cut])
    pieces = [floor.update(stream[a:b], stream[b:]) for a, b in itertools.pairwise(starts)]
    assert np.array_equal(np.concatenate(pieces), whole)
    # Window 7's floor is the minimum of windows 3 to 9.
    assert np.array_equal(whole[7], stream[3:10].min(axis=0))


def test_the_tail_falls_by_60_db_over_the_reverberation_time() -> None:
    gamma = reverberation_decay_per_hop(LAYOUT, 0.5)
    hops_per_rt60 = 0.5 / (LAYOUT.hop / LAYOUT.sample_rate_hz)
    assert gamma**hops_per_rt60 == pytest.approx(1e-6, rel=1e-9)


def frames_of(power_per_frame: np.ndarray, lag_samples: float) -> np.ndarray:
    """(2, 1 window, frames, bins) spectra: every bin at this power, mic 1 `lag` later."""
    omega = 2 * math.pi * LAYOUT.band_frequencies_hz / LAYOUT.sample_rate_hz
    amplitude = np.sqrt(power_per_frame)[np.newaxis, :, np.newaxis] * np.ones(omega.size)
    x0 = amplitude.astype(np.complex64)
    x1 = (amplitude * np.exp(-1j * omega * lag_samples)).astype(np.complex64)
    return np.stack([x0, x1])


def cross_of(frames: np.ndarray) -> np.ndarray:
    """Each frame's X1·conj(X0), as `window_spectra` hands it on."""
    return frames[1] * np.conj(frames[0])


def weigh(direct: DirectSound, frames: np.ndarray, window_power: np.ndarray) -> DirectCross:
    """`DirectSound.weigh` of the frames' cross and its mean, as `window_spectra` gives them."""
    cross = cross_of(frames)
    return direct.weigh(cross, window_power, cross.mean(axis=1))


def test_each_frame_votes_with_its_share_of_sound_above_the_floor_and_the_tail() -> None:
    # One window of 4 frames over a floor of 1: silence, a burst of 100, its echo of 10
    # and silence again.
    params = Parameters(reverberation_time_s=0.5, reverberation_level=0.2)
    direct = DirectSound(LAYOUT, params)
    frames = frames_of(np.array([1.0, 100.0, 10.0, 1.0]), lag_samples=5.0)
    floor_power = np.ones((1, frames.shape[-1]), dtype=np.float32)
    result = weigh(direct, frames, floor_power)
    gamma, floor = direct.decay_per_hop, NOISE_FLOOR_MARGIN * 1.0
    powers = [1.0, 100.0, 10.0, 1.0]
    tail, shares = 0.0, []
    for index, p in enumerate(powers):
        if index:  # tail[t] = γ·tail[t−1] + (1 − γ)·δ·(power[t−1] − floor)⁺
            tail = gamma * tail + (1 - gamma) * 0.2 * max(powers[index - 1] - floor, 0.0)
        snr = max(p / (floor + tail) - 1.0, 0.0)
        shares.append(snr / (1 + snr))
    omega = 2 * math.pi * LAYOUT.band_frequencies_hz / LAYOUT.sample_rate_hz
    assert result.cross[0] == pytest.approx(sum(shares) * np.exp(-1j * omega * 5.0), rel=1e-4)
    assert result.share[0] == pytest.approx(np.mean(shares), rel=1e-5)


def test_the_tail_is_carried_into_the_next_block() -> None:
    params = Parameters()
    loud = frames_of(np.array([1.0, 1.0, 1.0, 100.0]), lag_samples=0.0)
    quiet = frames_of(np.array([10.0, 10.0, 10.0, 10.0]), lag_samples=0.0)
    floor_power = np.ones((1, loud.shape[-1]), dtype=np.float32)
    after_burst = DirectSound(LAYOUT, params)
    weigh(after_burst, loud, floor_power)
    fresh = DirectSound(LAYOUT, params)
    weigh(fresh, frames_of(np.ones(4), 0.0), floor_power)
    # the same quiet block, after a burst's tail and after none: less of it is new
    assert (
        weigh(after_burst, quiet, floor_power).share[0] < weigh(fresh, quiet, floor_power).share[0]
    )


def spectra(direct: DirectCross | None) -> WindowSpectra:
    p = np.array([[1.0, 2.0, 3.0, 4.0]], dtype=np.float32)
    cross = (p * np.exp(1j * np.arange(p.size))).astype(np.complex64)
    return WindowSpectra(cross, p, p, np.zeros(1), direct)


def test_phat_snr_is_the_direct_cross_normalised() -> None:
    direct_cross = np.array([[0.5, 0.0, 1.5j, -2.0]], dtype=np.complex64)
    weighted = weighted_spectrum(
        spectra(DirectCross(direct_cross, np.array([0.5], np.float32))),
        Parameters(weighting="phat-snr"),
    )
    assert weighted[0] == pytest.approx(direct_cross[0] / 4.0, rel=1e-6)


def test_a_window_with_nothing_above_its_floor_is_weighed_as_phat() -> None:
    quiet = DirectCross(
        np.array([[1.0, 0.0, 0.0, 0.0]], np.complex64),
        np.array([FLOOR_ONLY_SHARE / 2], np.float32),
    )
    weighted = weighted_spectrum(spectra(quiet), Parameters(weighting="phat-snr"))
    phat = weighted_spectrum(spectra(None), Parameters(weighting="phat"))
    assert weighted[0] == pytest.approx(phat[0], rel=1e-6)
    assert np.abs(weighted[0]) == pytest.approx([0.25] * 4, rel=1e-5)


def test_phat_snr_without_direct_sound_is_refused() -> None:
    with pytest.raises(ValueError, match="direct sound"):
        weighted_spectrum(spectra(None), Parameters(weighting="phat-snr"))
