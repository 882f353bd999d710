"""Incident and reflected spectra from three gauges on a flat stretch, and the reflection coefficient.

Mansard & Funke (1980), The measurement of incident and reflected spectra using a least squares
method, Proc. 17th Int. Conf. Coastal Eng., 154-172. At each frequency f the Fourier coefficient at
gauge p, x_p from the first gauge, is modelled as an incident and a reflected linear wave,

    B_p = A_I exp(-i k x_p) + A_R exp(+i k x_p) + noise,   omega^2 = g k tanh(k d),

(eta = Re(A exp(i(omega t - k x))) travels towards +x, away from the paddle) and A_I, A_R are the
least-squares fit over the three gauges. Two waves with wavenumbers k1, k2 are told apart by P
gauges with the determinant of the normal equations,

    P^2 - |sum_p exp(i (k1 - k2) x_p)|^2 = 4 sum_{p<q} sin^2((k1 - k2)(x_q - x_p) / 2),

here (k1 - k2 = 2k) 4 [sin^2(k x12) + sin^2(k x13) + sin^2(k x23)], Mansard & Funke's singularity:
it vanishes when every spacing is a whole number of half wavelengths. A frequency counts as
separable when sum_{p<q} sin^2(...) >= sin^2(pi / 10), the value of one pair of gauges at the limit
0.05 < x12 / L < 0.45 of Goda & Suzuki's (1976) two-gauge method; elsewhere the spectra are NaN and
a band that holds such a frequency is an error. Mansard & Funke's recommended spacings at the peak
wavelength L are x12 = L/10, L/6 < x13 < L/3, x13 not L/5 nor 3L/10; they are checked, and a
departure is reported as a note. The least squares run on each Welch segment (spectra.py) and the
densities are averaged over them, so the incident and reflected spectra have the gauges' degrees of
freedom. Over a band, Kr = sqrt(m0_reflected / m0_incident).

The Hann window spreads each frequency over its neighbouring bins, and each bin is separated with
its own wavenumber, which differs from a neighbour's by delta = 2 pi df / c_g (df = 1 / T_segment).
Across the gauges that is a phase error of delta * x13: the separated amplitudes of a regular wave
are off by about (delta x13)^2 / 3 (1/3 being the Hann main lobe's mean square width in bins^2), and a
purely incident irregular record shows a spurious Kr that grows as delta x13 (docs/wave-analysis.md).
Segments long against the time a wave group takes to cross the gauges keep both small; a note says
when delta x13 at the peak exceeds LEAKAGE_PHASE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError
from ..wavemaker.linear import group_velocity, wavenumber
from ..wavemaker.spectra import spectral_moment
from .spectra import in_band, segment_samples, segment_transforms, uniform_record, welch_dof
from .windows import steady_flat_gauges

MIN_SEPARABILITY = math.sin(0.1 * math.pi) ** 2
BAND_AROUND_PEAK = (0.5, 2.0)  # default band for Kr, in units of the incident peak frequency
RECOMMENDED = "x12 = L/10 and L/6 < x13 < L/3, x13 not L/5 nor 3L/10 (Mansard & Funke 1980)"
# how near a spacing may come to the recommended x12 = L/10 (a factor of 2) and to the excluded
# x13 = L/5, 3L/10 (L/100) before a note: the paper gives the values, not tolerances
X12_FACTOR = 2.0
EXCLUDED_NEARNESS = 0.01
LEAKAGE_PHASE = 0.1  # rad: above it a note asks for longer segments (module doc)


def two_wave_least_squares(x, coefficients, k_first, k_second):
    """(A, C, separability) of B_p = A exp(-i k_first x_p) + C exp(-i k_second x_p) in least squares.

    coefficients: shape (P, ..., F), one B per gauge (first axis) and frequency (last axis); k_first,
    k_second: shape (F,) or scalars. separability = sum_{p<q} sin^2((k_first - k_second)(x_q - x_p)/2),
    a quarter of the normal equations' determinant (module doc); A and C are NaN where it is zero.
    """
    x = np.asarray(x, dtype=np.float64)
    b = np.asarray(coefficients, dtype=np.complex128)
    shape = (x.size,) + (1,) * (b.ndim - 2) + (-1,)
    first = np.exp(-1j * np.outer(x, np.atleast_1d(k_first))).reshape(shape)
    second = np.exp(-1j * np.outer(x, np.atleast_1d(k_second))).reshape(shape)
    cross = np.sum(np.conj(first) * second, axis=0)
    u, v = np.sum(np.conj(first) * b, axis=0), np.sum(np.conj(second) * b, axis=0)
    det = x.size**2 - np.abs(cross) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(det > 0, (x.size * u - cross * v) / det, np.nan)
        c = np.where(det > 0, (x.size * v - np.conj(cross) * u) / det, np.nan)
    return a, c, np.squeeze(0.25 * det.real)


@dataclass(frozen=True)
class ReflectionSpectra:
    """Incident and reflected densities (m^2/Hz, NaN where inseparable) at f (Hz)."""

    f: np.ndarray
    incident: np.ndarray
    reflected: np.ndarray
    separability: np.ndarray
    wavenumber: np.ndarray
    x: np.ndarray  # gauge positions from the first gauge (m)
    segments: int
    dof: float


def wavenumbers(f: np.ndarray, depth: float, gravity: float) -> np.ndarray:
    """k(f) by linear dispersion; 0 at f = 0."""
    return np.array([wavenumber(1.0 / fi, depth, gravity) if fi > 0 else 0.0 for fi in f])


def separate_reflection(t, records, x, depth: float, segment_duration: float, rate: float, start: float,
                        end: float, gravity: float = 9.81) -> ReflectionSpectra:
    """Mansard & Funke's incident and reflected spectra of three records eta_p(t) at x_p (m)."""
    grid = np.array([uniform_record(t, eta, start, end, rate) for eta in records])
    samples = segment_samples(segment_duration, rate)
    transforms, scale = segment_transforms(grid, samples, rate)
    f = np.fft.rfftfreq(samples, 1.0 / rate)
    k = wavenumbers(f, depth, gravity)
    relative = np.asarray(x, dtype=np.float64) - float(x[0])
    incident, reflected, separability = two_wave_least_squares(relative, transforms, k, -k)
    separable = separability >= MIN_SEPARABILITY
    density_i = np.where(separable, scale * np.mean(np.abs(incident) ** 2, axis=0), np.nan)
    density_r = np.where(separable, scale * np.mean(np.abs(reflected) ** 2, axis=0), np.nan)
    segments = transforms.shape[1]
    return ReflectionSpectra(f, density_i, density_r, separability, k, relative, segments,
                             welch_dof(segments, samples))


def incident_peak(spectra: ReflectionSpectra) -> float:
    """The frequency of the incident spectrum's largest density (Hz)."""
    finite = np.isfinite(spectra.incident) & (spectra.f > 0)
    if not finite.any():
        raise CaseError("--reflection: the gauges separate incident from reflected waves at no frequency; "
                        f"space them as {RECOMMENDED}")
    return float(spectra.f[finite][np.argmax(spectra.incident[finite])])


def _inseparable_message(spectra: ReflectionSpectra, bad: np.ndarray) -> str:
    worst = int(np.flatnonzero(bad)[np.argmin(spectra.separability[bad])])
    wavelength = 2.0 * math.pi / spectra.wavenumber[worst] if spectra.wavenumber[worst] > 0 else math.inf
    x = spectra.x
    pairs = ((x[0], x[1]), (x[0], x[2]), (x[1], x[2]))
    spacings = ", ".join(f"{abs(b - a) / wavelength:.2f}" for a, b in pairs)
    return (f"--reflection: at {spectra.f[bad].min():.4g} to {spectra.f[bad].max():.4g} Hz the gauge "
            f"spacings x12, x13, x23 ({spacings} wavelengths at {spectra.f[worst]:.4g} Hz) are all near "
            f"whole half wavelengths (or zero), where incident and reflected waves cannot be told apart; "
            f"give a --band F0 F1 without these frequencies, or gauges spaced {RECOMMENDED}")


def reflection_coefficient(spectra: ReflectionSpectra, band) -> dict:
    """Kr = sqrt(m0_R / m0_I) and both m0 and Hm0 over the band (Hz); CaseError if the band holds no
    frequency, or one where the gauges cannot separate the waves."""
    f0, f1 = band
    if not 0.0 <= f0 < f1:
        raise CaseError(f"--band {f0:g} {f1:g}: give 0 <= F0 < F1 (Hz)")
    chosen = in_band(spectra.f, band) & (spectra.f > 0)
    if chosen.sum() < 2:
        raise CaseError(f"--band {f0:g} {f1:g} holds fewer than two frequencies of the spectrum (one "
                        f"every {spectra.f[1]:.4g} Hz up to {spectra.f[-1]:.4g} Hz); widen it or lengthen "
                        f"--segment")
    bad = chosen & (spectra.separability < MIN_SEPARABILITY)
    if bad.any():
        raise CaseError(_inseparable_message(spectra, bad))
    f = spectra.f[chosen]
    m0_i = spectral_moment(f, spectra.incident[chosen], 0)
    m0_r = spectral_moment(f, spectra.reflected[chosen], 0)
    return {"band": (float(f0), float(f1)), "m0_incident": m0_i, "m0_reflected": m0_r,
            "hm0_incident": 4.0 * math.sqrt(m0_i), "hm0_reflected": 4.0 * math.sqrt(m0_r),
            "kr": math.sqrt(m0_r / m0_i) if m0_i > 0 else math.nan}


def spacing_notes(x, wavelength: float) -> list[str]:
    """Departures of the spacings x12 = |x2 - x1|, x13 = |x3 - x1| from Mansard & Funke's
    recommendations at the wavelength L (module doc); empty if there are none."""
    x12, x13 = abs(x[1] - x[0]) / wavelength, abs(x[2] - x[0]) / wavelength
    problems = []
    if not 0.1 / X12_FACTOR <= x12 <= 0.1 * X12_FACTOR:
        problems.append(f"x12 = {x12:.3f} L is far from L/10")
    if not 1 / 6 < x13 < 1 / 3:
        problems.append(f"x13 = {x13:.3f} L is outside L/6 to L/3")
    if min(abs(x13 - 0.2), abs(x13 - 0.3)) < EXCLUDED_NEARNESS:
        problems.append(f"x13 = {x13:.3f} L is at L/5 or 3L/10")
    if not problems:
        return []
    problem = "; ".join(problems)
    return [(f"--reflection: at the incident peak (L = {wavelength:.3g} m) {problem}; Mansard & Funke "
             f"recommend {RECOMMENDED}")]


def reflection_analysis(run, names, segment_duration: float, window=None, band=None) -> dict:
    """Incident and reflected spectra, Kr and spacing notes from three named gauges of a run.

    The window is that of the gauge farthest from the paddle (the last to settle, windows.steady_window),
    used at all three; the band defaults to BAND_AROUND_PEAK times the incident peak frequency.
    """
    flag = "--reflection " + " ".join(f"'{name}'" for name in names)
    if len(names) != 3:
        raise CaseError(f"{flag}: give three elevation gauges")
    gauges, x, depth, win = steady_flat_gauges(run, names, flag, window)
    gravity = run.case.physics.gravity
    spectra = separate_reflection(run.time, [run.eta(g["name"]) for g in gauges], x, depth, segment_duration,
                                  run.case.gauges.sample_rate, win.start, win.end, gravity)
    peak = incident_peak(spectra)
    result = reflection_coefficient(spectra, tuple(band) if band else (BAND_AROUND_PEAK[0] * peak,
                                                                       BAND_AROUND_PEAK[1] * peak))
    notes = spacing_notes(x, 2.0 * math.pi / wavenumber(1.0 / peak, depth, gravity))
    crossing_time = float(np.ptp(x)) / group_velocity(1.0 / peak, depth, gravity)
    phase = 2.0 * math.pi * crossing_time / segment_duration
    if phase > LEAKAGE_PHASE:
        notes.append(f"--reflection: the Welch segments ({segment_duration:g} s) are short against the "
                     f"{crossing_time:.3g} s a wave group takes across the gauges: neighbouring frequencies "
                     f"mix with a phase error of {phase:.2f} rad, which shows as spurious reflection; "
                     f"lengthen --segment to lower it")
    return {"gauges": list(names), "x": x, "window": (win.start, win.end), "depth": depth, "spectra": spectra,
            "notes": notes, **result}
