"""What every paddle motion shares: the smooth start, and a sum of harmonic components.

Every motion has position(t) and velocity(t) (the paddle's displacement from its rest position at
x = 0, m, and its velocity, m/s), `stroke` (twice its largest excursion, m: the geometry lays the bed
that far behind the paddle), `ramp_time` (s) and elevation(t, x) (the linear target elevation at
distance x in front of the paddle, m, which active absorption compares with what it measures).

A sum of components (irregular seas, focused groups) is
    X(t) = r(t) sum_j X_j sin(omega_j t + phi_j),
each component making, by Biesel's transfer function F_j = H/S = a_j / X_j, the progressive wave
    eta_j(x, t) = r(t) a_j cos(omega_j t + phi_j - k_j x)
(the crest passes x = 0 when the paddle moves forward fastest) and the evanescent near field of
mpisph.wavemaker.nearfield. Components at whole multiples of df repeat after 1/df: the motion then
has no mean over that period (no drift), and its largest excursion over one period is its largest
ever, found by sampling with a bound on what lies between the samples.
"""

from __future__ import annotations

import math

import numpy as np

from .linear import piston_height_over_stroke, wavenumber
from .nearfield import piston_near_field
from .pairs import second_order_components

# samples per period of the fastest component when searching for the largest excursion
SAMPLES_PER_PERIOD = 128


def half_cosine_ramp(t: float, ramp_time: float) -> tuple[float, float]:
    """(r, dr/dt): r = (1 - cos(pi t / T_ramp)) / 2 for 0 < t < T_ramp, 0 before and 1 after."""
    if ramp_time <= 0.0 or t >= ramp_time:
        return 1.0, 0.0
    if t <= 0.0:
        return 0.0, 0.0
    a = math.pi / ramp_time
    return 0.5 * (1.0 - math.cos(a * t)), 0.5 * a * math.sin(a * t)


def largest_excursion(amplitude, omega, phase, repeat_period: float) -> float:
    """max |sum_j X_j sin(omega_j t + phi_j)| over all t, for components repeating after repeat_period.

    The sum is sampled over one period at SAMPLES_PER_PERIOD points per period of the fastest
    component, by an inverse FFT (each component is a whole number m_j of cycles per period, so it
    sits on bin m_j with the coefficient -i (M/2) X_j e^(i phi_j)); a maximum between two samples dt
    apart exceeds the nearer one by at most max|X''| dt^2 / 8, which is added, so the result is
    never below the true maximum."""
    amplitude, omega, phase = (np.asarray(v, dtype=np.float64) for v in (amplitude, omega, phase))
    cycles = omega * repeat_period / (2.0 * np.pi)
    bins = np.rint(cycles).astype(np.int64)
    if not np.allclose(cycles, bins, rtol=0.0, atol=1e-6):
        raise ValueError("every component must complete a whole number of cycles in the repeat period")
    samples = SAMPLES_PER_PERIOD * int(bins.max()) + 2
    coefficients = np.zeros(samples // 2 + 1, dtype=np.complex128)
    np.add.at(coefficients, bins, -0.5j * samples * amplitude * np.exp(1j * phase))
    largest = float(np.abs(np.fft.irfft(coefficients, samples)).max())
    dt = repeat_period / samples
    return largest + float(np.sum(np.abs(amplitude) * omega ** 2)) * dt * dt / 8.0


class HarmonicMotion:
    """X(t) = r(t) sum_j X_j sin(omega_j t + phi_j) + r(t)^2 sum_l Y_l sin(Omega_l t + psi_l): irregular
    seas and focused groups, to first or second order.

    omega (rad/s), wave_amplitude a_j (m) and phase (rad) of each component; depth (m) and gravity
    give k_j and the paddle amplitude X_j = a_j / F_j; repeat_period (s) is 2 pi over the greatest
    common divisor of the omega_j (1/df). second_order_modes > 0 adds the second-order motion
    (Omega_l, Y_l, psi_l) of mpisph.wavemaker.pairs with that many evanescent modes: the sum and
    difference frequencies' paddle motion that cancels their free waves, ramped with r^2 as it is
    quadratic in the heights. The stroke is then twice the first order's largest excursion plus the
    second order's, a bound that holds through the ramp too.

    second_order_at_rest (a focused group): the second-order motion less its value and its velocity at
    t = 0, Y(t) - Y(0) - Y'(0) t. The sum over the difference pairs has no zero frequency, so away
    from the group its long-wave part creeps at the constant velocity Y'(0) that supplies minus the
    group's mean flux over the repeat period, and at t = 0 it stands at Y(0), some centimetres out:
    ramped in, that step would send a free long wave down the flume. Taking both off adds the zero
    frequency's flux (a paddle at rest before the group comes, displaced by the set-down's volume
    after it has gone) and starts the paddle where it is; the group is absent at t = 0 (the focus
    time's check), so that is the whole correction. Its excursion is then sampled over one repeat
    period: the motion no longer repeats."""

    def __init__(self, omega, wave_amplitude, phase, ramp_time: float, depth: float, gravity: float,
                 repeat_period: float, second_order_modes: int = 0, second_order_at_rest: bool = False):
        self.omega = np.ascontiguousarray(omega, dtype=np.float64)
        self.wave_amplitude = np.ascontiguousarray(wave_amplitude, dtype=np.float64)
        self.phase = np.ascontiguousarray(phase, dtype=np.float64)
        self.ramp_time = ramp_time
        self.depth, self.gravity = depth, gravity
        self.repeat_period = repeat_period
        periods = 2.0 * np.pi / self.omega
        self.wavenumber = np.array([wavenumber(T, depth, gravity) for T in periods])
        self.transfer = np.array([piston_height_over_stroke(T, depth, gravity) for T in periods])
        self.amplitude = self.wave_amplitude / self.transfer
        self.first_order_stroke = 2.0 * largest_excursion(self.amplitude, self.omega, self.phase, repeat_period)
        self.stroke = self.first_order_stroke
        self.second_omega = self.second_amplitude = self.second_phase = np.zeros(0)
        # the second order's offset and drift velocity, Y(0) and Y'(0), taken off when at rest
        self.second_offset = self.second_drift = 0.0
        if second_order_modes > 0:
            self.second_omega, self.second_amplitude, self.second_phase = second_order_components(
                self.omega, self.amplitude, self.phase, depth, gravity, repeat_period, second_order_modes)
            if second_order_at_rest:
                self.second_offset = float(self.second_amplitude @ np.sin(self.second_phase))
                self.second_drift = float((self.second_amplitude * self.second_omega) @ np.cos(self.second_phase))
                self.stroke += 2.0 * self._second_excursion_at_rest()
            else:
                self.stroke += 2.0 * largest_excursion(self.second_amplitude, self.second_omega,
                                                       self.second_phase, repeat_period)
        self._near_field = {}

    def _second_position(self, t: float) -> float:
        return (float(self.second_amplitude @ np.sin(self.second_omega * t + self.second_phase))
                - self.second_offset - self.second_drift * t)

    def _second_velocity(self, t: float) -> float:
        return (float((self.second_amplitude * self.second_omega) @ np.cos(self.second_omega * t + self.second_phase))
                - self.second_drift)

    def _second_excursion_at_rest(self) -> float:
        """max |Y(t) - Y(0) - Y'(0) t| over one repeat period, sampled at SAMPLES_PER_PERIOD points per
        period of the fastest component, plus the most a maximum between samples can exceed them."""
        fastest = float(self.second_omega.max())
        dt = 2.0 * np.pi / fastest / SAMPLES_PER_PERIOD
        largest = 0.0
        for start in np.arange(0.0, self.repeat_period, 4096 * dt):
            t = start + dt * np.arange(4096)
            y = (np.sin(np.multiply.outer(t, self.second_omega) + self.second_phase) @ self.second_amplitude
                 - self.second_offset - self.second_drift * t)
            largest = max(largest, float(np.abs(y).max()))
        return largest + float(np.sum(self.second_amplitude * self.second_omega ** 2)) * dt * dt / 8.0

    def position(self, t: float) -> float:
        ramp, _ = half_cosine_ramp(t, self.ramp_time)
        second = self._second_position(t) if self.second_amplitude.size else 0.0
        return ramp * float(self.amplitude @ np.sin(self.omega * t + self.phase)) + ramp * ramp * second

    def velocity(self, t: float) -> float:
        ramp, dramp = half_cosine_ramp(t, self.ramp_time)
        angle = self.omega * t + self.phase
        first = dramp * float(self.amplitude @ np.sin(angle)) + ramp * float((self.amplitude * self.omega) @ np.cos(angle))
        if not self.second_amplitude.size:
            return first
        return (first + 2.0 * ramp * dramp * self._second_position(t)
                + ramp * ramp * self._second_velocity(t))

    def elevation(self, t: float, x: float) -> float:
        """The linear elevation at distance x > 0 in front of the paddle: progressive waves and
        the evanescent near field of every component."""
        if x not in self._near_field:
            self._near_field[x] = np.array([piston_near_field(w, self.depth, x, self.gravity)
                                            for w in self.omega])
        ramp, _ = half_cosine_ramp(t, self.ramp_time)
        angle = self.omega * t + self.phase
        progressive = self.wave_amplitude @ np.cos(angle - self.wavenumber * x)
        near = (self.amplitude * self._near_field[x]) @ np.sin(angle)
        return ramp * float(progressive + near)

    def far_field_elevation(self, t, x):
        """The progressive waves alone at x (arrays of t allowed), without the ramp: the sea the
        components stand for, as a gauge far from the paddle sees it."""
        t = np.asarray(t, dtype=np.float64)
        angle = np.multiply.outer(t, self.omega) + self.phase - self.wavenumber * x
        return np.cos(angle) @ self.wave_amplitude
