"""Wave spectra of irregular sea states: JONSWAP and Pierson-Moskowitz, given Hm0 and Tp.

S(f) in m^2/Hz over frequency f in Hz, scaled so that 4 sqrt(m0) = Hm0 exactly over the frequencies
given (the usual laboratory convention: the target is the spectrum's shape, its energy is Hm0).

Pierson-Moskowitz (in the Bretschneider form by Hm0 and Tp, fp = 1/Tp):
    S(f) = (5/16) Hm0^2 fp^4 f^-5 exp(-5/4 (fp/f)^4)
JONSWAP (Hasselmann et al. 1973), peak enhancement gamma, sigma = 0.07 below fp and 0.09 above:
    S(f) = alpha_g S_PM(f) gamma^exp(-(f - fp)^2 / (2 sigma^2 fp^2)),
alpha_g normalising m0 to Hm0^2 / 16. gamma = 1 is Pierson-Moskowitz; 3.3 the North Sea mean.
"""

from __future__ import annotations

import numpy as np

SIGMA_BELOW_PEAK = 0.07
SIGMA_ABOVE_PEAK = 0.09
SPECTRA = ("jonswap", "pierson_moskowitz")


# (fp/f)^4 beyond which exp(-5/4 (fp/f)^4) underflows to 0 in float64 (exp(-750)): the shape is 0
# there, and f^-5 would overflow on the way for frequencies near 0 (inf times 0, NaN)
NEGLIGIBLE_PEAK_RATIO4 = 600.0


def pierson_moskowitz_shape(f, tp: float) -> np.ndarray:
    """f^-5 exp(-5/4 (fp/f)^4) fp^4: the Pierson-Moskowitz shape, 0 at f = 0 and as f -> 0."""
    f = np.asarray(f, dtype=np.float64)
    fp = 1.0 / tp
    out = np.zeros_like(f)
    inside = f > fp * NEGLIGIBLE_PEAK_RATIO4 ** -0.25
    fr = fp / f[inside]
    out[inside] = fp ** 4 * f[inside] ** -5 * np.exp(-1.25 * fr ** 4)
    return out


def peak_enhancement(f, tp: float, gamma: float) -> np.ndarray:
    """gamma^exp(-(f - fp)^2 / (2 sigma^2 fp^2)), sigma 0.07 below the peak and 0.09 above."""
    f = np.asarray(f, dtype=np.float64)
    fp = 1.0 / tp
    sigma = np.where(f <= fp, SIGMA_BELOW_PEAK, SIGMA_ABOVE_PEAK)
    return gamma ** np.exp(-((f - fp) ** 2) / (2.0 * sigma ** 2 * fp ** 2))


def spectrum(f, hm0: float, tp: float, gamma: float = 3.3, kind: str = "jonswap") -> np.ndarray:
    """S(f), m^2/Hz, of a JONSWAP (or, with kind 'pierson_moskowitz', gamma = 1) sea state whose
    zeroth moment over the (evenly spaced, increasing) frequencies f is Hm0^2 / 16."""
    if kind not in SPECTRA:
        raise ValueError(f"spectrum kind {kind!r} is not one of {', '.join(SPECTRA)}")
    f = np.asarray(f, dtype=np.float64)
    shape = pierson_moskowitz_shape(f, tp)
    if kind == "jonswap":
        shape = shape * peak_enhancement(f, tp, gamma)
    m0 = np.trapezoid(shape, f) if f.size > 1 else 0.0
    if not m0 > 0:
        return np.zeros_like(f)
    return shape * (hm0 ** 2 / 16.0) / m0


def spectral_moment(f, s, order: int) -> float:
    """m_n = integral f^n S(f) df (trapezoid rule)."""
    f = np.asarray(f, dtype=np.float64)
    return float(np.trapezoid(f ** order * np.asarray(s, dtype=np.float64), f))
