"""A room's diffuse field between two microphones: its coherence, and its share of the cross.

A reverberant room's late sound arrives from every direction at once. Between two
microphones d apart, a spherically isotropic field's coherence is Γ(f) = sin(kd)/(kd),
k = 2πf/c: real, as a source's at the broadside is, and near 1 below c/2d (860 Hz for a
20 cm pair, 1.7 kHz for 10 cm). Where the field is coherent, the room's tail of every
sound votes for the broadside and pulls a source's delay towards it.

A bin's measured coherence Γx = Φ01/Φ mixes the direct sound's e^(−jωτ) with the
field's Γ in the proportion of their powers, the coherent-to-diffuse ratio (CDR):
Γx = (CDR · e^(−jωτ) + Γ)/(CDR + 1). Schwarz & Kellermann (2015, "Coherent-to-Diffuse
Power Ratio Estimation for Dereverberation", IEEE/ACM TASLP 23(6)) solve this for the
CDR without knowing τ (their DOA-independent estimator): |Γx(CDR + 1) − Γ| = CDR. The
field's share of the cross spectrum, Φ·Γ/(CDR + 1), is then known bin by bin, and what
is left, Φ01 − Φ·Γ/(CDR + 1) = Φ·CDR/(CDR + 1)·e^(−jωτ), has the direct sound's phase.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

ComplexArray = npt.NDArray[np.complex64]
RealArray = npt.NDArray[np.float32]

COHERENCE_MAGNITUDE_MAX = 0.999
"""A measured coherence's magnitude is taken as at most this: at 1 (a single plane wave,
or rounding) the CDR is infinite and the field's share nothing, as it is near it."""


def diffuse_field_coherence(
    band_frequencies_hz: npt.NDArray[np.float64], spacing_m: float, speed_of_sound_m_s: float
) -> npt.NDArray[np.float64]:
    """Γ(f) = sin(kd)/(kd), k = 2πf/c: a spherically isotropic field's coherence."""
    coherence: npt.NDArray[np.float64] = np.sinc(
        2.0 * band_frequencies_hz * spacing_m / speed_of_sound_m_s
    )
    return coherence


def coherent_to_diffuse_ratio(
    coherence: ComplexArray, diffuse_coherence: npt.NDArray[np.float64]
) -> RealArray:
    """Each bin's CDR: the non-negative root of |Γx(CDR + 1) − Γ|² = CDR².

    Γx is the bin's measured coherence, Γ the field's (any shapes that broadcast).
    Expanded, (|Γx|² − 1)·CDR² + 2(|Γx|² − Γ·Re Γx)·CDR + |Γx − Γ|² = 0; with |Γx| < 1
    the quadratic's leading coefficient is negative and its constant not, so exactly one
    root is non-negative. A bin whose coherence is the field's alone has CDR 0.
    """
    magnitude2 = np.minimum(np.abs(coherence) ** 2, COHERENCE_MAGNITUDE_MAX**2)
    a = magnitude2 - 1.0
    b = 2.0 * (magnitude2 - diffuse_coherence * coherence.real)
    c = np.abs(coherence - diffuse_coherence) ** 2
    root = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
    ratio: RealArray = np.maximum((-b - root) / (2.0 * a), 0.0).astype(np.float32)
    return ratio


def diffuse_cross(
    cross: ComplexArray, pair_power: RealArray, diffuse_coherence: npt.NDArray[np.float64]
) -> RealArray:
    """The diffuse field's part of each window's cross spectrum: Φ·Γ/(CDR + 1).

    `cross` is Φ01 and `pair_power` Φ = √(Φ00·Φ11), both (windows, bins); Γ one per bin.
    Real, as the field's cross spectrum is.
    """
    power = np.maximum(pair_power, np.float32(1e-30))
    ratio = coherent_to_diffuse_ratio((cross / power).astype(np.complex64), diffuse_coherence)
    part: RealArray = (power * diffuse_coherence / (ratio + 1.0)).astype(np.float32)
    return part
