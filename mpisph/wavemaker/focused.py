"""A focused wave group: NewWave (Tromans, Anaturk & Hagemeijer 1991, A new model for the kinematics
of large ocean waves, Proc. 1st ISOPE).

The most probable shape of a large linear crest of elevation A in a sea of spectrum S(f) is the
spectrum's autocorrelation scaled to A:
    eta(x_f, t_f + tau) = A rho(tau),   rho(tau) = integral S(f) cos(2 pi f tau) df / m0.
Made of the components f_j of irregular.py (the same grid, resolution and range checks),
    eta(x, t) = sum_j a_j cos(k_j (x - x_f) - omega_j (t - t_f)),   a_j = A S(f_j) df / sum_i S(f_i) df,
every component crests at (x_f, t_f) with the flat-bottom dispersion relation, where they add up to
A; the paddle phase of each is phi_j = k_j x_f - omega_j t_f + theta (linear; order = 2 adds the
group's second-order paddle motion, pairs.py). theta = focus_phase shifts every component alike:
0 focuses a crest, 180 degrees a trough (the group's linear part changes sign, its second-order part
does not, so the half sum of the two runs is the second-order part alone: Baldock, Swan & Taylor
1996), 90 and 270 degrees give the other two of the four phases that separate the harmonics one by
one. The shape is the spectrum's, so wavemaker.hm0 plays no part. The group repeats after 1/df; the
paddle's motion must be small while the ramp still acts on it, which sets the earliest focus time.
"""

from __future__ import annotations

import numpy as np

from ..config.checks import frequency_range
from ..errors import CaseError
from .irregular import check_resolution, component_frequencies, piston_components, require_gravity
from .linear import wavenumber
from .motion import HarmonicMotion
from .spectra import spectrum

# the paddle's unramped motion before the ramp ends must stay below this fraction of its largest
LARGEST_MOTION_IN_RAMP = 0.05


def newwave_components(f, amplitude: float, focus_x: float, focus_time: float, tp: float, gamma: float,
                       kind: str, depth: float, gravity: float, focus_phase: float = 0.0
                       ) -> tuple[np.ndarray, np.ndarray]:
    """(a_j, phi_j): NewWave's amplitudes (m) and paddle phases (rad) of the components at f (Hz),
    focus_phase in degrees."""
    s = spectrum(f, 1.0, tp, gamma, kind)  # only the shape counts
    a = amplitude * s / np.sum(s)
    k = np.array([wavenumber(1.0 / fj, depth, gravity) for fj in f])
    return a, k * focus_x - 2.0 * np.pi * f * focus_time + np.radians(focus_phase)


def check_focus_time(case, motion: HarmonicMotion) -> None:
    """CaseError if the group is still at the paddle while the ramp acts (its focus is too early)."""
    wm = case.wavemaker
    if motion.ramp_time <= 0:
        return
    t = np.linspace(0.0, motion.ramp_time, 2001)
    early = float(np.abs(np.sin(np.multiply.outer(t, motion.omega) + motion.phase) @ motion.amplitude).max())
    if early > LARGEST_MOTION_IN_RAMP * 0.5 * motion.first_order_stroke:
        raise CaseError(f"wavemaker.focus_time = {wm.focus_time:g} s is too early: the group is already at the "
                        f"paddle during the ramp; raise focus_time to {earliest_focus_time(motion, wm.focus_time):.1f}"
                        f" s or more")


def earliest_focus_time(motion: HarmonicMotion, focus_time: float) -> float:
    """The earliest focus time (to 0.1 s) that keeps the paddle nearly still during the ramp, given
    the motion focused at focus_time: a focus later by s shifts the whole motion by s, so the ramp
    sees the unramped motion of [-s, ramp - s]."""
    step = 0.1
    shifts = np.arange(-round(focus_time / step), round(0.5 * motion.repeat_period / step)) * step
    t = np.arange(-shifts[-1], motion.ramp_time - shifts[0] + step, 0.25 * step)
    unramped = np.abs(np.sin(np.multiply.outer(t, motion.omega) + motion.phase) @ motion.amplitude)
    limit = LARGEST_MOTION_IN_RAMP * 0.5 * motion.first_order_stroke
    for shift in shifts:
        if unramped[(t >= -shift) & (t <= motion.ramp_time - shift)].max() <= limit:
            return focus_time + shift
    return focus_time + shifts[-1]


def focused_motion(case) -> HarmonicMotion:
    """The paddle motion of wavemaker.kind = 'focused'; CaseError if it cannot be made."""
    wm, g = case.wavemaker, case.geometry
    require_gravity(case)
    f_min, f_max = frequency_range(wm)
    f, df = component_frequencies(f_min, f_max, wm.components)
    check_resolution(f, df, f_min, f_max, wm.tp, wm.gamma, wm.spectrum)
    if wm.focus_time > 0.5 / df:
        raise CaseError(f"wavemaker.focus_time = {wm.focus_time:g} s is more than half the group's repeat "
                        f"period 1/df = {1 / df:.1f} s, so an earlier copy of it is at the paddle at the start; "
                        f"raise wavemaker.components or focus earlier")
    amplitude, phase = newwave_components(f, wm.focus_amplitude, wm.focus_x, wm.focus_time, wm.tp, wm.gamma,
                                          wm.spectrum, g.water_depth, case.physics.gravity, wm.focus_phase)
    motion = piston_components(case, f, amplitude, phase, at_rest=True)
    check_focus_time(case, motion)
    return motion
