"""Where the wave theories hold: the notes the command line prints (rank 0) before a run.

- Stokes' second-order expansion (and the second-order generation built on it) holds while the
  second harmonic is small against the first. In shallow water a2 / a1 = 3 U / (32 pi^2) with the
  Ursell number U = H L^2 / d^3; a2 < a1 / 4 keeps the trough free of a secondary crest (beyond that
  the series no longer describes the wave, and cnoidal theory does), which is U < 8 pi^2 / 3 = 26.3,
  the limit Madsen's theory is given with in DualSPHysics (Altomare et al. 2017).
- Miche (1944): a wave breaks when H / L > 0.142 tanh(kd).
- McCowan (1894): in shallow water when H > 0.78 d.
For irregular seas the notes take the significant wave (Hm0, Tp) and, for a focused group, the
crest-to-trough height 2A of its peak; the seas repeat after 1/df, which a longer run should know.
Each note is one line; nothing here prints.
"""

from __future__ import annotations

import math

from ..config.checks import frequency_range
from .irregular import LEAST_ENERGY_IN_RANGE, component_frequencies, energy_in_range
from .linear import piston_height_over_stroke, wavenumber

URSELL_LIMIT = 8.0 * math.pi ** 2 / 3.0
MICHE = 0.142
MCCOWAN = 0.78
# a range with less of the spectrum's energy than this is noted (below LEAST_ENERGY_IN_RANGE it is an error)
NOTED_ENERGY_IN_RANGE = 0.95
# components shorter than this many particle spacings are damped away by the SPH within a few wavelengths
SHORTEST_RESOLVED_WAVELENGTH = 10.0


def ursell_number(height: float, period: float, depth: float, gravity: float = 9.81) -> float:
    wavelength = 2.0 * math.pi / wavenumber(period, depth, gravity)
    return height * wavelength ** 2 / depth ** 3


def regular_wave_notes(height: float, period: float, depth: float, gravity: float, order: int,
                       what: str = "the wave") -> list[str]:
    """The limits a wave of this height and period passes in this depth, as one-line notes."""
    k = wavenumber(period, depth, gravity)
    notes = []
    ursell = ursell_number(height, period, depth, gravity)
    if order == 2 and ursell > URSELL_LIMIT:
        notes.append(f"{what} (H = {height:.3g} m, T = {period:g} s, d = {depth:g} m) has the Ursell number "
                     f"H L^2/d^3 = {ursell:.1f}, above 8 pi^2/3 = {URSELL_LIMIT:.1f}: second-order theory does "
                     f"not hold (a secondary crest in the trough); use a shorter period, a lower wave or deeper water")
    steepness, miche = height * k / (2.0 * math.pi), MICHE * math.tanh(k * depth)
    if steepness > miche:
        notes.append(f"{what} is steeper (H/L = {steepness:.3f}) than Miche's breaking limit 0.142 tanh(kd) = "
                     f"{miche:.3f}: it breaks at the paddle")
    if height > MCCOWAN * depth:
        notes.append(f"{what} (H = {height:.3g} m) is higher than McCowan's 0.78 d = {MCCOWAN * depth:.3g} m: it "
                     f"breaks at the paddle")
    return notes


def spectrum_notes(case) -> list[str]:
    wm, g = case.wavemaker, case.geometry
    f_min, f_max = frequency_range(wm)
    notes = []
    fraction = energy_in_range(f_min, f_max, wm.tp, wm.gamma, wm.spectrum)
    if LEAST_ENERGY_IN_RANGE <= fraction < NOTED_ENERGY_IN_RANGE:
        notes.append(f"wavemaker.f_min .. f_max hold {100 * fraction:.0f}% of the spectrum's energy: the sea is "
                     f"the spectrum cut to that range, scaled to Hm0")
    shortest = 2.0 * math.pi / wavenumber(1.0 / f_max, g.water_depth, case.physics.gravity)
    if shortest < SHORTEST_RESOLVED_WAVELENGTH * case.particles.dx:
        notes.append(f"the shortest components ({shortest:.3g} m at {f_max:g} Hz) are less than "
                     f"{SHORTEST_RESOLVED_WAVELENGTH:g} particle spacings long and are damped within a few "
                     f"wavelengths; lower wavemaker.f_max or particles.dx")
    _, df = component_frequencies(f_min, f_max, wm.components)
    if case.run.t_end > 1.0 / df:
        notes.append(f"the paddle motion repeats after 1/df = {1 / df:.1f} s, within run.t_end; raise "
                     f"wavemaker.components for a longer sea")
    return notes


def piston_height(case) -> float:
    """The height of the piston's wave: wavemaker.height, or Biesel's for wavemaker.stroke."""
    wm, g = case.wavemaker, case.geometry
    if not wm.stroke > 0:
        return wm.height
    try:
        return wm.stroke * piston_height_over_stroke(wm.period, g.water_depth, case.physics.gravity)
    except OverflowError:  # cosh(2kd) overflows: deep water, where H/S has long reached its limit 2
        return 2.0 * wm.stroke


def wavemaker_notes(case) -> list[str]:
    """Notes on a wave beyond its theory's range or breaking at the paddle: one line each."""
    wm, g, gravity = case.wavemaker, case.geometry, case.physics.gravity
    if wm.kind == "none" or gravity <= 0:
        return []
    if wm.kind == "piston":
        return regular_wave_notes(piston_height(case), wm.period, g.water_depth, gravity, wm.order)
    if wm.kind == "irregular":
        what = "the significant wave"
        notes = regular_wave_notes(wm.hm0, wm.tp, g.water_depth, gravity, 1, what)
    else:
        what = "the focused group's crest"
        notes = regular_wave_notes(2.0 * wm.focus_amplitude, wm.tp, g.water_depth, gravity, 1, what)
    return notes + spectrum_notes(case)
