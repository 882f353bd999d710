"""The paddle's motion: a piston for regular waves, or a paddle standing still; and make_wavemaker,
which builds the motion a case asks for (piston.py, second_order.py, irregular.py, focused.py),
with active absorption around it if asked (absorption.py)."""

from __future__ import annotations

import math

from ..errors import CaseError
from ..physics.kernels import KERNELS
from .absorption import ActiveAbsorber, Separation, absorption_delay, absorption_gain
from .focused import focused_motion
from .irregular import irregular_motion
from .linear import piston_height_over_stroke, piston_stroke, wavenumber
from .motion import half_cosine_ramp
from .nearfield import piston_near_field
from .second_order import SecondOrderPiston


class Piston:
    """X(t) = ramp(t) (S/2) sin(omega t), ramp = (1 - cos(pi t / T_ramp)) / 2 for t < T_ramp.

    Given the depth, elevation(t, x) is the linear wave it makes (for active absorption)."""

    def __init__(self, stroke: float, period: float, ramp_time: float, depth: float | None = None,
                 gravity: float = 9.81):
        self.stroke = stroke
        self.omega = 2.0 * math.pi / period
        self.ramp_time = ramp_time
        self.period, self.depth, self.gravity = period, depth, gravity
        self._near_field = {}

    def _ramp(self, t: float) -> tuple[float, float]:
        return half_cosine_ramp(t, self.ramp_time)

    def position(self, t: float) -> float:
        ramp, _ = self._ramp(t)
        return ramp * 0.5 * self.stroke * math.sin(self.omega * t)

    def velocity(self, t: float) -> float:
        ramp, dramp = self._ramp(t)
        s = 0.5 * self.stroke
        return dramp * s * math.sin(self.omega * t) + ramp * s * self.omega * math.cos(self.omega * t)

    def elevation(self, t: float, x: float) -> float:
        """Biesel's progressive wave and the evanescent near field at distance x > 0."""
        if x not in self._near_field:
            k = wavenumber(self.period, self.depth, self.gravity)
            transfer = piston_height_over_stroke(self.period, self.depth, self.gravity)
            self._near_field[x] = (k, transfer, piston_near_field(self.omega, self.depth, x, self.gravity))
        k, transfer, near = self._near_field[x]
        ramp, _ = self._ramp(t)
        wt = self.omega * t
        return ramp * 0.5 * self.stroke * (transfer * math.cos(wt - k * x) + near * math.sin(wt))


class Still:
    """No wavemaker: the paddle wall stays where it is."""

    stroke = 0.0
    ramp_time = 0.0

    def position(self, t: float) -> float:
        return 0.0

    def velocity(self, t: float) -> float:
        return 0.0

    def elevation(self, t: float, x: float) -> float:
        return 0.0


def stroke_of(case) -> float:
    """The full stroke: wavemaker.stroke, or Biesel's for wavemaker.height; CaseError if the piston
    cannot make that wave in this flume (a period too short for the theory, a stroke sweeping half
    the flume)."""
    wm, g = case.wavemaker, case.geometry
    if case.physics.gravity <= 0:
        raise CaseError("wavemaker.kind = 'piston' needs physics.gravity > 0 (waves need gravity)")
    try:
        stroke = wm.stroke if wm.stroke > 0 else piston_stroke(wm.height, wm.period, g.water_depth,
                                                                case.physics.gravity)
    except (OverflowError, ZeroDivisionError):  # cosh(2kd) overflows for very short waves
        raise CaseError(f"wavemaker.period = {wm.period:g} s is too short for piston theory in "
                        f"{g.water_depth:g} m of water; use a longer period") from None
    check_reach(stroke, case, "lower wavemaker.height or wavemaker.stroke, or shorten wavemaker.period")
    return stroke


def check_reach(stroke: float, case, fix: str) -> None:
    """CaseError if a paddle of this stroke would sweep through half the flume."""
    if not stroke < 0.5 * case.geometry.length:
        raise CaseError(f"the paddle's stroke ({stroke:.3g} m) is more than half geometry.length; {fix}")


def target_motion(case):
    """The motion the case asks of the paddle, before any absorption; CaseError if it cannot be made."""
    wm, g = case.wavemaker, case.geometry
    if wm.kind == "none":
        return Still()
    if wm.kind == "irregular":
        motion = irregular_motion(case)
    elif wm.kind == "focused":
        motion = focused_motion(case)
    elif wm.order == 2:
        stroke = stroke_of(case)
        try:
            motion = SecondOrderPiston(stroke, wm.period, g.water_depth, wm.ramp_periods * wm.period,
                                       case.physics.gravity, wm.second_order_theory)
        except OverflowError:  # sinh(kd)^3 overflows for very short waves
            raise CaseError(f"wavemaker.period = {wm.period:g} s is too short for second-order theory in "
                            f"{g.water_depth:g} m of water; use a longer period or wavemaker.order = 1") from None
    else:
        return Piston(stroke_of(case), wm.period, wm.ramp_periods * wm.period, g.water_depth, case.physics.gravity)
    check_reach(motion.stroke, case, "lower the waves (wavemaker.height, hm0 or focus_amplitude)")
    return motion


def make_absorber(case, target) -> ActiveAbsorber:
    """The target motion with active absorption (wavemaker.absorption = true)."""
    wm, g = case.wavemaker, case.geometry
    if case.physics.gravity <= 0:
        raise CaseError("wavemaker.absorption = true needs physics.gravity > 0 (the waves it absorbs need it)")
    correction = wm.absorption_max_correction or target.stroke
    if not correction > 0:
        raise CaseError("wavemaker.absorption with wavemaker.kind = 'none' has no stroke to take the largest "
                        "correction from; set wavemaker.absorption_max_correction (m)")
    # the nearest point at which the paddle's wall cuts nothing off the gauge's kernel
    offset = wm.absorption_gauge_offset or KERNELS[case.particles.kernel].support * case.h + 0.5 * case.particles.dx
    if not offset < 0.5 * g.length:
        raise CaseError(f"the absorption gauge ({offset:g} m from the paddle) is beyond half the flume; lower "
                        f"wavemaker.absorption_gauge_offset (0 places it by the kernel)")
    period = wm.tp if wm.kind in ("irregular", "focused") else wm.period
    gain = absorption_gain(wm.absorption_tuning, period, g.water_depth, case.physics.gravity)
    delay = absorption_delay(wm.absorption_tuning, period, g.water_depth, offset, case.physics.gravity)
    separation = separation_gauges(case, period, target.stroke + 2.0 * correction)
    absorber = ActiveAbsorber(target, gain, offset, wm.absorption_drift_periods * period, correction, delay,
                              separation)
    check_reach(absorber.stroke, case, "lower wavemaker.absorption_max_correction or the waves")
    return absorber


# a gauge spacing whose k (x2 - x1) is this close to a multiple of pi divides the separation by
# nearly 0 (sin below 0.3: the reading's noise amplified more than 1.7 times)
MIN_SEPARATION_SINE = 0.3


def separation_gauges(case, period: float, reach: float) -> Separation | None:
    """The two still gauges of absorption_tuning = "two_gauges" (None for the other tunings); CaseError
    if they are not two, not in order, within the paddle's reach or beyond half the flume, or spaced
    near a multiple of half the wavelength."""
    wm, g = case.wavemaker, case.geometry
    if wm.absorption_tuning != "two_gauges":
        if wm.absorption_gauges:
            raise CaseError(f"wavemaker.absorption_gauges is for absorption_tuning = 'two_gauges', not "
                            f"'{wm.absorption_tuning}'; set the tuning or remove the gauges")
        return None
    k = wavenumber(period, g.water_depth, case.physics.gravity)
    if not wm.absorption_gauges:
        x1 = g.water_depth
        x2 = x1 + 0.5 * math.pi / k
    elif len(wm.absorption_gauges) == 2:
        x1, x2 = wm.absorption_gauges
    else:
        raise CaseError(f"wavemaker.absorption_gauges holds {len(wm.absorption_gauges)} values; give two x "
                        f"(m from the paddle's rest position), or none for the default")
    nearest = 0.5 * reach + KERNELS[case.particles.kernel].support * case.h
    if not nearest < x1 < x2 < 0.5 * g.length:
        raise CaseError(f"wavemaker.absorption_gauges = [{x1:g}, {x2:g}] m: give x1 < x2, x1 beyond the "
                        f"paddle's reach and kernel ({nearest:.3g} m) and x2 within half the flume "
                        f"({0.5 * g.length:g} m)")
    if abs(math.sin(k * (x2 - x1))) < MIN_SEPARATION_SINE:
        raise CaseError(f"wavemaker.absorption_gauges = [{x1:g}, {x2:g}] m are {x2 - x1:g} m apart, near a "
                        f"multiple of half the wavelength ({math.pi / k:.3g} m), where they cannot tell the "
                        f"waves apart; space them about a quarter wavelength ({0.5 * math.pi / k:.3g} m)")
    return Separation(x1, x2, period, g.water_depth, case.physics.gravity)


def make_wavemaker(case):
    """The paddle motion of the case; CaseError if it cannot be made (before anything is written)."""
    target = target_motion(case)
    return make_absorber(case, target) if case.wavemaker.absorption else target
