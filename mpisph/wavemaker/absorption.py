"""Active absorption at the piston (Schaffer & Klopman 2000, Review of multidirectional active wave
absorption methods, J. Waterway, Port, Coastal, Ocean Eng. 126; in the shallow-water form of
DualSPHysics' AWAS, Altomare et al. 2017, Coastal Eng. 127).

A wave coming back to the paddle is absorbed if the paddle moves with the water of that wave. In
shallow water the fluid velocity of a wave travelling towards the paddle (in -x) is
-sqrt(g/d) eta_R, so the paddle adds to its target velocity
    U_c = -sqrt(g/d) eta_R,    eta_R = eta_measured - eta_target,
eta_measured by a gauge a small distance in front of the paddle that moves with it, eta_target the
elevation the target motion makes there (its progressive wave and near field: motion.py). Whatever
the correction itself radiates is part of the measured elevation too, so eta_R is the incoming wave
alone and the paddle sends out the target wave only. Two things make this exact only for long waves
(absorption_tuning = "shallow_water", as AWAS):
- the gain: a piston moving at U sends out a wave of amplitude (H/S) U / omega, so the gain that
  cancels a wave of frequency omega is G0 = omega / (H/S), Biesel's H/S at that frequency, and any
  other gain G leaves |G - G0| / (G + G0) reflected (5.5% of the seed's T = 2 s in 0.70 m with
  sqrt(g/d));
- the gauge's place: the incoming wave passes the gauge x_g before it reaches the paddle, so its
  reading leads the water at the paddle by k x_g of phase (0.34 rad for T = 1.5 s in 0.5 m and the
  default offset at dx = 0.04 m), and a correction of the right size but phase phi off leaves
  |1 - exp(i phi)| / |1 + exp(i phi)| = tan(phi / 2) reflected.
absorption_tuning = "wave_period" takes G0 and delays the reading by x_g / c, both at the wave
period: exact for a regular wave in any depth, for an irregular sea exact at Tp only (Schaffer &
Klopman's frequency-dependent filters are not implemented). absorption_reflection_coefficient gives
what a gain and a phase error leave.

The correction's displacement D(t) = integral of U_c is what can drift: a piston cannot absorb a
change of the mean level (the water settling, a set-down under wave groups, a gauge's bias), and
integrated it walks the paddle away. The drift limiter therefore (1) takes the running mean m of
eta_R (a first-order low-pass, m' = (eta_R - m) / tau) out of it, (2) pulls D back with the same time
constant, U_c = -sqrt(g/d) (eta_R - m) - D / tau: both are high-passes with the corner
1 / (2 pi tau), which with tau a few wave periods leaves the waves' correction within a few degrees
of phase and returns the paddle to its target after a step in the level; and (3) holds |D| <= D_max
(no push outward at the bound), so the paddle never leaves its target motion by more than D_max and
the geometry knows how far behind the paddle to lay the bed. What the gauge reads at the first step
beyond the target wave (still tiny there: the ramp has only begun) is taken as its zero, which
removes the gauge's own bias (an SPH surface gauge reads still water to within dx/4), and the
correction starts when the ramp ends (as AWAS does: the ramp's own transient is no reflection).

The class is pure: given the time, the time step just taken and the measured elevation it returns
the paddle's velocity and position, and between two updates it moves the paddle on with the last
correction velocity (the half step of a two-stage integrator asks for those). Its state is
state() and restore(state), kept in the checkpoints so a restart continues bitwise.
"""

from __future__ import annotations

import math

from .linear import piston_height_over_stroke, wavenumber


def absorption_gain(tuning: str, period: float, depth: float, gravity: float) -> float:
    """The gain G of U_c = -G eta_R: sqrt(g/d) ("shallow_water") or omega / (H/S) at period ("wave_period")."""
    if tuning == "wave_period":
        return 2.0 * math.pi / period / piston_height_over_stroke(period, depth, gravity)
    return math.sqrt(gravity / depth)


def absorption_delay(tuning: str, period: float, depth: float, gauge_offset: float, gravity: float) -> float:
    """How long the gauge's reading is held back: 0 ("shallow_water") or the incoming wave's travel time
    from the gauge to the paddle at the phase speed of period ("wave_period")."""
    if tuning == "wave_period":
        return gauge_offset * wavenumber(period, depth, gravity) * period / (2.0 * math.pi)
    return 0.0


def absorption_reflection_coefficient(gain: float, period: float, depth: float, phase_error: float = 0.0,
                                      gravity: float = 9.81) -> float:
    """What is left reflected of a wave of the given period by a correction of gain G and phase error
    phi: |1 - a| / |1 + a|, a = (G / G0) exp(i phi), G0 = omega / (H/S)."""
    a = gain / absorption_gain("wave_period", period, depth, gravity) * complex(math.cos(phase_error),
                                                                                 math.sin(phase_error))
    return abs(1.0 - a) / abs(1.0 + a)


class ActiveAbsorber:
    """The target motion plus the absorbing correction; position, velocity and stroke as every motion."""

    def __init__(self, target, gain: float, gauge_offset: float, drift_time: float, max_correction: float,
                 delay: float = 0.0):
        self.target = target
        self.gain = gain
        self.delay = delay
        self.history = []  # (t, eta_R) over the last delay, oldest first
        self.gauge_offset = gauge_offset
        self.drift_time = drift_time
        self.max_correction = max_correction
        self.start = target.ramp_time
        self.ramp_time = target.ramp_time
        self.stroke = target.stroke + 2.0 * max_correction
        self.time = 0.0  # of the last update
        self.correction = 0.0  # D at self.time, m
        self.correction_velocity = 0.0  # U_c from self.time on, m/s
        self.rest_reading = 0.0  # the gauge's reading in still water, m
        self.read_rest = False
        self.mean_reflected = 0.0  # the running mean m of eta_R, m
        self.measured = 0.0  # the gauge's last reading, m (recorded in absorber.csv)
        self.reflected = 0.0  # the last eta_R the correction took (after the delay), m

    def position(self, t: float) -> float:
        return self.target.position(t) + self.correction + self.correction_velocity * (t - self.time)

    def velocity(self, t: float) -> float:
        return self.target.velocity(t) + self.correction_velocity

    def gauge_x(self) -> float:
        """Where the measured elevation is wanted: the gauge offset in front of the paddle's present
        position (relative to its rest position at x = 0)."""
        return self.position(self.time) + self.gauge_offset

    def reflected_elevation(self, t: float, measured: float) -> float:
        """eta_R = eta_measured - eta_target; 0 before the ramp's end or where the gauge found no water."""
        if t < self.start or not math.isfinite(measured):
            return 0.0
        return measured - self.rest_reading - self.target.elevation(t, self.gauge_offset)

    def update(self, t: float, dt: float, measured: float) -> tuple[float, float]:
        """Advance to time t (after a step of dt at the last correction velocity) with the elevation
        measured at gauge_x(); returns the paddle's (velocity, position) at t."""
        bound = self.max_correction
        self.correction = min(bound, max(-bound, self.correction + dt * self.correction_velocity))
        self.time = t
        if not self.read_rest:  # what the gauge reads beyond the (still tiny) target wave is its zero
            target = self.target.elevation(t, self.gauge_offset)
            self.rest_reading = measured - target if math.isfinite(measured) else 0.0
            self.read_rest = True
        reflected = self.delayed(t, self.reflected_elevation(t, measured))
        self.measured, self.reflected = measured, reflected
        if t >= self.start:
            self.mean_reflected += dt / self.drift_time * (reflected - self.mean_reflected)
        u = -self.gain * (reflected - self.mean_reflected) - self.correction / self.drift_time
        if abs(self.correction) >= bound and u * self.correction > 0.0:
            u = 0.0
        self.correction_velocity = u
        return self.velocity(t), self.position(t)

    def delayed(self, t: float, reflected: float) -> float:
        """eta_R as it was delay ago (linear between the updates around then), 0 before the first."""
        if self.delay <= 0.0:
            return reflected
        self.history.append((t, reflected))
        then = t - self.delay
        while len(self.history) > 1 and self.history[1][0] <= then:
            self.history.pop(0)
        (t0, r0), (t1, r1) = self.history[0], self.history[min(1, len(self.history) - 1)]
        if then < t0:
            return 0.0
        return r0 if t1 == t0 else r0 + (r1 - r0) * (then - t0) / (t1 - t0)

    RECORD_COLUMNS = ("time [s]", "paddle position [m]", "paddle velocity [m/s]", "correction [m]",
                      "gauge x [m]", "measured eta [m]", "target eta [m]", "reflected eta [m]",
                      "mean reflected eta [m]")

    def record(self) -> list[float]:
        """One row of absorber.csv at the last update (the columns of RECORD_COLUMNS): what the gauge
        read (less its still-water zero), what the target wave makes there, the eta_R the correction
        took after the delay, its running mean, and where that put the paddle."""
        t = self.time
        return [t, self.position(t), self.velocity(t), self.correction, self.gauge_x(),
                self.measured - self.rest_reading, self.target.elevation(t, self.gauge_offset), self.reflected,
                self.mean_reflected]

    def state(self) -> dict:
        return {"time": self.time, "correction": self.correction, "correction_velocity": self.correction_velocity,
                "rest_reading": self.rest_reading, "read_rest": self.read_rest, "mean_reflected": self.mean_reflected,
                "measured": self.measured, "reflected": self.reflected,
                "history": [list(sample) for sample in self.history]}

    def restore(self, state: dict) -> None:
        self.time = float(state["time"])
        self.correction = float(state["correction"])
        self.correction_velocity = float(state["correction_velocity"])
        self.rest_reading = float(state["rest_reading"])
        self.read_rest = bool(state["read_rest"])
        self.mean_reflected = float(state["mean_reflected"])
        self.measured = float(state.get("measured", 0.0))
        self.reflected = float(state.get("reflected", 0.0))
        self.history = [(float(t), float(r)) for t, r in state.get("history", [])]
