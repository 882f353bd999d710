"""Second-order generation of regular waves by a piston: the full theory (the regular-wave case of
Schaffer 1996, Second-order wavemaker theory for irregular waves, Ocean Eng. 23) or its long-wave
form (Madsen 1971, On the generation of long waves, J. Geophys. Res. 76).

A piston moving only X1 = (S/2) sin(omega t) makes, besides the Stokes wave it aims at, a free
second harmonic that travels at its own, slower speed and beats with the bound one along the flume.
A second harmonic X2(t) = X2s sin(2 omega t) + X2c cos(2 omega t) added to the paddle motion cancels it.

The full theory (`second_order_theory = "schaffer"`; the machinery is pairs.py's, for the component
with itself) solves the second-order boundary-value problem of potential flow in front of the paddle. The first-order potential is Biesel's progressive wave and
the evanescent modes cos k_n(d + z) e^(-k_n x) (nearfield.py). At 2 omega the free-surface condition
    phi2_tt + g phi2_z = -d/dt |grad phi1|^2 + (1/g) phi1_t d/dz (phi1_tt + g phi1_z)    at z = 0
is forced by every pair of first-order modes, each pair (i, j) answered by its own forced potential
A_ij cosh K_ij(d + z) e^(-i K_ij x), K_ij = k_i + k_j (the progressive pair is Stokes' bound wave);
the paddle condition at the mean paddle position,
    phi2_x(0, z) = dX2/dt - X1 phi1_xx(0, z),
is met by the free modes at 2 omega, and the progressive free mode's amplitude is the projection of
what the forced potentials and the paddle's excursion leave on cosh K(d + z), K = k(2 omega). X2 is
the paddle motion that makes that projection zero. The sums over the modes converge as 1/modes (the
corner of the paddle and the free surface is singular); extrapolated from MODES and MODES / 2 modes
they give X2 to some 1e-5.

Madsen (`second_order_theory = "madsen"`) balances the depth-integrated volume flux instead,
    X2s = H^2 / (32 d) (3 cosh(kd) / sinh^3(kd) - 2 / m1),   X2c = 0,   m1 = H/S (Biesel),
the bound harmonic's flux int u2 dz = (3/4) a^2 omega cosh(kd)/sinh^3(kd) cos 2(omega t - kx) plus
the change of the first-order flux c eta1 over the paddle's excursion X1 (the form DualSPHysics uses,
Altomare et al. 2017). It is the full theory's shallow-water limit: the two agree to 1e-4 at kd = 0.05,
and Madsen's X2 is 0.70 of the full one at kd = 0.78 (T = 2 s in 0.5 m of water), where a paddle
driven by it leaves 30% of the free harmonic in the flume. Both leave out the steady part of the
second-order flux, which would walk the paddle away.

The wave either makes is Stokes' second-order wave:
    eta = (H/2) cos(theta) + a2 cos(2 theta),   theta = omega t - kx,
    a2 = (k H^2 / 16) cosh(kd) (2 + cosh 2kd) / sinh^3(kd).
During the ramp r(t) the first harmonic grows with r and the second, being quadratic in the
height, with r^2. The theory holds while the second harmonic stays small (see validity.py).
"""

from __future__ import annotations

import math

from .linear import piston_height_over_stroke, wavenumber
from .motion import half_cosine_ramp, largest_excursion
from .nearfield import piston_near_field
from .pairs import Components, cancelling_motion, free_wave

THEORIES = ("schaffer", "madsen")
# evanescent modes of the first-order potential in the full theory
MODES = 200


def madsen_second_harmonic(height: float, period: float, depth: float, gravity: float = 9.81) -> float:
    """X2, m: the amplitude of the paddle's sin(2 omega t) motion (Madsen 1971)."""
    kd = wavenumber(period, depth, gravity) * depth
    m1 = piston_height_over_stroke(period, depth, gravity)
    return height * height / (32.0 * depth) * (3.0 * math.cosh(kd) / math.sinh(kd) ** 3 - 2.0 / m1)


def _self_pair(height: float, period: float, depth: float, gravity: float, modes: int) -> Components:
    """The first-order piston X1 = (S/2) sin(omega t), S = H / m1, as one component."""
    stroke = height / piston_height_over_stroke(period, depth, gravity)
    return Components([2.0 * math.pi / period], [-0.5j * stroke], depth, gravity, modes)


def schaffer_second_harmonic(height: float, period: float, depth: float, gravity: float = 9.81,
                             modes: int = MODES) -> tuple[float, float]:
    """(X2s, X2c), m: the paddle's sin(2 omega t) and cos(2 omega t) motion that cancels the free
    second harmonic in full second-order theory, for X1 = (S/2) sin(omega t), S = H / m1."""
    wave = _self_pair(height, period, depth, gravity, modes)
    xi2 = complex(cancelling_motion(wave, wave, [True])[0])
    return -xi2.imag, xi2.real  # X2 = Re(xi2 e^(2 i omega t)) = Re(xi2) cos - Im(xi2) sin


def free_second_harmonic(height: float, period: float, depth: float, second_sine: float = 0.0,
                         second_cosine: float = 0.0, gravity: float = 9.81, modes: int = MODES) -> complex:
    """The free second harmonic's complex elevation amplitude at the paddle, eta = Re(F e^(i(2 omega t
    - K x))), that the piston X = (S/2) sin(omega t) + X2s sin(2 omega t) + X2c cos(2 omega t) makes
    (full second-order theory): a first-order paddle's spurious wave, or what a paddle motion leaves."""
    wave = _self_pair(height, period, depth, gravity, modes)
    return complex(free_wave(wave, wave, [True], complex(second_cosine, -second_sine))[0])


def paddle_second_harmonic(theory: str, height: float, period: float, depth: float,
                           gravity: float = 9.81) -> tuple[float, float]:
    """(X2s, X2c) of the named theory (THEORIES)."""
    if theory == "madsen":
        return madsen_second_harmonic(height, period, depth, gravity), 0.0
    return schaffer_second_harmonic(height, period, depth, gravity)


def stokes_second_harmonic(height: float, period: float, depth: float, gravity: float = 9.81) -> float:
    """a2, m: the bound second harmonic of Stokes' second-order wave of height H."""
    k = wavenumber(period, depth, gravity)
    kd = k * depth
    return k * height * height / 16.0 * math.cosh(kd) * (2.0 + math.cosh(2.0 * kd)) / math.sinh(kd) ** 3


class SecondOrderPiston:
    """X(t) = r (S/2) sin(omega t) + r^2 X2 sin(2 omega t + phase): regular waves to second order."""

    def __init__(self, stroke: float, period: float, depth: float, ramp_time: float, gravity: float = 9.81,
                 theory: str = "schaffer"):
        self.omega = 2.0 * math.pi / period
        self.first = 0.5 * stroke
        self.height = stroke * piston_height_over_stroke(period, depth, gravity)
        sine, cosine = paddle_second_harmonic(theory, self.height, period, depth, gravity)
        self.second, self.second_phase = math.hypot(sine, cosine), math.atan2(cosine, sine)
        self.bound = stokes_second_harmonic(self.height, period, depth, gravity)
        self.wavenumber = wavenumber(period, depth, gravity)
        self.depth, self.gravity, self.ramp_time = depth, gravity, ramp_time
        self.stroke = 2.0 * largest_excursion([self.first, self.second], [self.omega, 2.0 * self.omega],
                                              [0.0, self.second_phase], period)
        self._near_field = {}

    def position(self, t: float) -> float:
        ramp, _ = half_cosine_ramp(t, self.ramp_time)
        wt = self.omega * t
        return (ramp * self.first * math.sin(wt)
                + ramp * ramp * self.second * math.sin(2.0 * wt + self.second_phase))

    def velocity(self, t: float) -> float:
        ramp, dramp = half_cosine_ramp(t, self.ramp_time)
        wt = self.omega * t
        w = self.omega
        second = 2.0 * wt + self.second_phase
        return (dramp * self.first * math.sin(wt) + ramp * self.first * w * math.cos(wt)
                + 2.0 * ramp * dramp * self.second * math.sin(second)
                + ramp * ramp * self.second * 2.0 * w * math.cos(second))

    def elevation(self, t: float, x: float) -> float:
        """Stokes' wave at distance x > 0 from the paddle, with the first harmonic's evanescent near
        field (the second harmonic's is left out: it is of second order and decays twice as fast)."""
        if x not in self._near_field:
            self._near_field[x] = piston_near_field(self.omega, self.depth, x, self.gravity)
        ramp, _ = half_cosine_ramp(t, self.ramp_time)
        theta = self.omega * t - self.wavenumber * x
        near = self.first * self._near_field[x] * math.sin(self.omega * t)
        return ramp * (0.5 * self.height * math.cos(theta) + near) + ramp * ramp * self.bound * math.cos(2 * theta)
