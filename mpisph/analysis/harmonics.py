"""The first and second harmonics of a regular wave along the flat part of a flume, the second split
into its bound and free parts, and Stokes' second-order bound amplitude.

A piston's sinusoidal motion makes, besides the wave of frequency omega, spurious free waves at
2 omega (Madsen 1971, J. Geophys. Res. 76, 8672-8683; Schaeffer 1996, Ocean Eng. 23, 47-88). At
2 omega two waves then travel: the bound harmonic, phase-locked to the primary wave and so with
wavenumber 2 k(omega), and the free harmonic with the dispersion relation's k(2 omega). Their complex
amplitudes B (bound) and F (free) are the least-squares fit, over P >= 2 gauges at x_p, of

    a2_p = B exp(-i 2 k(omega) x_p) + F exp(-i k(2 omega) x_p),

a2_p the complex amplitude at 2 omega at gauge p (eta = Re(a2 exp(2 i omega t)) + ...), the two-wave
least squares of reflection.py with k1 = 2 k(omega), k2 = k(2 omega). They separate when the gauges
span a good part of the beat length 2 pi / (2 k(omega) - k(2 omega)) and not a whole number of them
(reflection.MIN_SEPARABILITY). Complex amplitudes of order n at gauge p are Fourier integrals over
whole periods, a_n = (2 / T_w) integral eta exp(-i n omega t) dt, by the trapezoid weights of
statistics.window_weights (exact for the piecewise-linear interpolant of uneven samples).

Stokes' second-order bound amplitude of a regular wave of amplitude a in depth d (Dean & Dalrymple,
Water Wave Mechanics, sec. 11.2): a2 = k a^2 cosh(kd) (2 + cosh 2kd) / (4 sinh^3 kd); k a^2 / 2 in
deep water, 3 a^2 / (4 k^2 d^3) in shallow.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CaseError
from ..wavemaker.linear import wavenumber
from .reflection import MIN_SEPARABILITY, two_wave_least_squares
from .statistics import window_weights
from .windows import steady_flat_gauges


def stokes_bound_amplitude(amplitude: float, period: float, depth: float, gravity: float = 9.81) -> float:
    """Stokes' second-order (bound) amplitude k a^2 cosh(kd) (2 + cosh 2kd) / (4 sinh^3 kd)."""
    k = wavenumber(period, depth, gravity)
    kd = k * depth
    return k * amplitude**2 * math.cosh(kd) * (2.0 + math.cosh(2.0 * kd)) / (4.0 * math.sinh(kd) ** 3)


def harmonic_amplitudes(t: np.ndarray, eta: np.ndarray, period: float, start: float, end: float,
                        orders=(1, 2)) -> np.ndarray:
    """Complex amplitudes a_n, eta ~ sum_n Re(a_n exp(i n omega t)), over [start, end] (whole periods);
    NaN if the gauge is dry (NaN) in the window."""
    weights = window_weights(t, start, end)
    used = weights > 0
    if not np.isfinite(eta[used]).all():
        return np.full(len(orders), np.nan + 0j)
    omega = 2.0 * math.pi / period
    phases = np.exp(-1j * omega * np.outer(orders, t[used]))
    return 2.0 / (end - start) * phases @ (weights[used] * eta[used])


def non_harmonic_part(t: np.ndarray, eta: np.ndarray, period: float, start: float, end: float,
                      highest_order: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """(times, noise): the wet samples in [start, end] and the record there less its mean and
    harmonics 1 to highest_order of the wave (least squares over the window)."""
    inside = (t >= start) & (t <= end) & np.isfinite(eta)
    ti = t[inside]
    omega = 2.0 * math.pi / period
    basis = np.array([np.ones_like(ti)] + [f(n * omega * ti) for n in range(1, highest_order + 1)
                                           for f in (np.cos, np.sin)]).T
    coefficients, *_ = np.linalg.lstsq(basis, eta[inside], rcond=None)
    return ti, eta[inside] - basis @ coefficients


def harmonic_noise(t: np.ndarray, eta: np.ndarray, period: float, start: float, end: float, order: int = 2,
                   band: float = 0.3, highest_order: int = 5) -> tuple[float, float]:
    """(rms, error): the RMS of what the record holds over [start, end] (whole periods) at no harmonic
    of the wave, and the RMS error that gives the complex amplitude of the harmonic `order`.

    What non_harmonic_part leaves is the noise. a_n = (2 / W) integral eta exp(-i n omega t) dt over
    a window of W seconds passes a band 1 / W wide about n omega, so a noise of one-sided density S
    there gives E|da_n|^2 = 2 S / W. S is the noise's periodogram averaged over |f - n / T| <= band
    (Hz), leaving out the harmonics' bins, where the fit has emptied it. The samples are taken as
    evenly spaced at their mean interval (the solver's fall within a time step of it)."""
    ti, noise = non_harmonic_part(t, eta, period, start, end, highest_order)
    step = (ti[-1] - ti[0]) / (ti.size - 1)
    density = 2.0 * step / ti.size * np.abs(np.fft.rfft(noise)) ** 2
    f = np.fft.rfftfreq(ti.size, step)
    off_harmonic = np.abs(f * period - np.round(f * period)) * ti.size * step / period > 0.5
    near = (np.abs(f - order / period) <= band) & off_harmonic
    return float(np.std(noise)), float(np.sqrt(2.0 * density[near].mean() / (end - start)))


def separate_second_harmonic(x, second, period: float, depth: float, gravity: float = 9.81) -> dict:
    """Bound and free complex amplitudes at 2 omega from the complex amplitudes `second` at x (m);
    CaseError if the gauges cannot tell the two apart."""
    x = np.asarray(x, dtype=np.float64)
    k_bound = 2.0 * wavenumber(period, depth, gravity)
    k_free = wavenumber(0.5 * period, depth, gravity)
    bound, free, separability = two_wave_least_squares(x, np.asarray(second)[:, None], k_bound, k_free)
    if not float(separability) >= MIN_SEPARABILITY:
        beat = 2.0 * math.pi / abs(k_bound - k_free)
        raise CaseError(f"the gauges (x = {x.min():g} to {x.max():g} m) cannot tell the bound second "
                        f"harmonic from the free one: their spacings are all near zero or whole beat lengths "
                        f"(2 pi / |2 k(omega) - k(2 omega)| = {beat:.3g} m at T = {period:g} s); spread the "
                        f"gauges over about half a beat length")
    return {"bound": complex(bound[0]), "free": complex(free[0]), "separability": float(separability),
            "k_bound": k_bound, "k_free": k_free}


def harmonic_analysis(run, names, window=None) -> dict:
    """First-harmonic amplitude at each named gauge, and the bound and free second harmonics with the
    Stokes bound amplitude of the gauges' mean first-harmonic amplitude. The gauges share the window
    of the one farthest from the paddle (the last to settle)."""
    flag = f"harmonics at {', '.join(names)}"
    if len(names) < 2:
        raise CaseError(f"{flag}: give at least two gauges on the flat part of the flume")
    gauges, x, depth, win = steady_flat_gauges(run, names, flag, window)
    amplitudes = np.array([harmonic_amplitudes(run.time, run.eta(g["name"]), run.period, win.start, win.end)
                           for g in gauges])
    gravity = run.case.physics.gravity
    second = separate_second_harmonic(x, amplitudes[:, 1], run.period, depth, gravity)
    first = np.abs(amplitudes[:, 0])
    return {"gauges": list(names), "x": x, "depth": depth, "window": (win.start, win.end),
            "first": first, "second": np.abs(amplitudes[:, 1]), "second_complex": amplitudes[:, 1], **second,
            "stokes_bound": stokes_bound_amplitude(float(first.mean()), run.period, depth, gravity)}
