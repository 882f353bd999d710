"""Irregular waves from a spectrum: a piston's motion as a sum of linear components.

The sea is N components at the whole multiples f_j = j df of df = (f_max - f_min) / N that lie in
(f_min, f_max], each of amplitude a_j = sqrt(2 S(f_j) df) (the deterministic-amplitude model; S from
mpisph.wavemaker.spectra, JONSWAP or Pierson-Moskowitz by Hm0 and Tp) or Rayleigh-distributed with
E[a_j^2] = 2 S(f_j) df (the random-amplitude model, Tucker et al. 1984), and of a phase drawn
uniformly from [0, 2 pi) by a generator seeded with wavemaker.seed (phases first, then amplitudes,
so a seed gives the same phases either way). Each is made by the piston through Biesel's transfer
function (linear.py): X_j = a_j / (H/S)_j; with wavemaker.order = 2 the paddle adds the second-order
motion of every sum and difference pair of components that cancels their free waves (pairs.py,
Schaffer 1996), so the sea carries its bound long waves and bound superharmonics and no spurious
free ones. Whole multiples of df make the motion repeat after 1/df: no mean displacement over that
period, and its largest excursion is known exactly (motion.py).
A half-cosine ramp of wavemaker.ramp_periods peak periods starts it.
"""

from __future__ import annotations

import math

import numpy as np

from ..config.checks import frequency_range
from ..errors import CaseError
from .motion import HarmonicMotion
from .pairs import SEA_MODES
from .spectra import spectral_moment, spectrum

# the components' discrete energy must be this close to the range's (the grid resolves the peak)
RESOLUTION_TOLERANCE = 0.1
# a range holding less of the spectrum's energy than this cannot stand for the sea state
LEAST_ENERGY_IN_RANGE = 0.5


def component_frequencies(f_min: float, f_max: float, count: int) -> tuple[np.ndarray, float]:
    """(f_j, df): the count whole multiples of df = (f_max - f_min) / count in (f_min, f_max]."""
    df = (f_max - f_min) / count
    first = math.floor(f_min / df + 1e-9) + 1
    return (first + np.arange(count)) * df, df


def energy_in_range(f_min: float, f_max: float, tp: float, gamma: float, kind: str) -> float:
    """The fraction of the whole spectrum's m0 that lies between f_min and f_max."""
    whole = np.linspace(0.0, 40.0 / tp, 40001)  # the f^-5 tail beyond 40 fp holds < 1e-6 of m0
    s = spectrum(whole, 4.0, tp, gamma, kind)  # m0 = 1 over the whole
    inside = (whole >= f_min) & (whole <= f_max)
    return spectral_moment(whole[inside], s[inside], 0)


def check_resolution(f, df: float, f_min: float, f_max: float, tp: float, gamma: float, kind: str) -> None:
    """CaseError if the range misses the spectrum's energy, or the components miss the range's (too
    few to resolve the peak)."""
    fraction = energy_in_range(f_min, f_max, tp, gamma, kind)
    if fraction < LEAST_ENERGY_IN_RANGE:
        raise CaseError(f"wavemaker.f_min .. f_max ({f_min:g} .. {f_max:g} Hz) hold only {100 * fraction:.0f}% "
                        f"of the spectrum's energy; widen the range around 1/tp = {1 / tp:g} Hz (or set both "
                        f"to 0)")
    fine = np.linspace(f_min, f_max, 20 * f.size + 1)
    s = spectrum(fine, 4.0, tp, gamma, kind)  # m0 = 1 over the range
    discrete = float(np.sum(np.interp(f, fine, s)) * df)
    if not abs(discrete - 1.0) < RESOLUTION_TOLERANCE:
        raise CaseError(f"wavemaker.components = {f.size} are too few to resolve the spectrum's peak (their "
                        f"energy is {100 * discrete:.0f}% of the range's); raise wavemaker.components")


def irregular_components(f, df: float, hm0: float, tp: float, gamma: float, kind: str, seed: int,
                         random_amplitudes: bool) -> tuple[np.ndarray, np.ndarray]:
    """(a_j, phi_j): the amplitudes (m) and random phases (rad) of the components at f."""
    s = spectrum(f, hm0, tp, gamma, kind)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, f.size)
    if random_amplitudes:
        # Rayleigh of scale sigma has E[a^2] = 2 sigma^2 = 2 S df
        return rng.rayleigh(np.sqrt(s * df)), phase
    return np.sqrt(2.0 * s * df), phase


def require_gravity(case) -> None:
    if case.physics.gravity <= 0:
        raise CaseError(f"wavemaker.kind = '{case.wavemaker.kind}' needs physics.gravity > 0 (waves need "
                        f"gravity)")


def piston_components(case, f, wave_amplitude, phase, at_rest: bool = False) -> HarmonicMotion:
    """The piston motion of components at f (Hz), its second order at rest at the start if at_rest
    (HarmonicMotion); CaseError if piston theory cannot make them."""
    wm, g = case.wavemaker, case.geometry
    df = f[1] - f[0]
    try:
        return HarmonicMotion(2.0 * np.pi * f, wave_amplitude, phase, wm.ramp_periods * wm.tp, g.water_depth,
                              case.physics.gravity, repeat_period=1.0 / df,
                              second_order_modes=SEA_MODES if wm.order == 2 else 0, second_order_at_rest=at_rest)
    except (OverflowError, ZeroDivisionError):  # cosh(2kd) overflows for very short waves
        raise CaseError(f"wavemaker.f_max = {f[-1]:g} Hz is too high for piston theory in {g.water_depth:g} m "
                        f"of water; lower wavemaker.f_max (or use wavemaker.order = 1)") from None


def irregular_motion(case) -> HarmonicMotion:
    """The paddle motion of wavemaker.kind = 'irregular'; CaseError if it cannot be made."""
    wm = case.wavemaker
    require_gravity(case)
    f_min, f_max = frequency_range(wm)
    f, df = component_frequencies(f_min, f_max, wm.components)
    check_resolution(f, df, f_min, f_max, wm.tp, wm.gamma, wm.spectrum)
    amplitude, phase = irregular_components(f, df, wm.hm0, wm.tp, wm.gamma, wm.spectrum, wm.seed,
                                            wm.random_amplitudes)
    return piston_components(case, f, amplitude, phase)
