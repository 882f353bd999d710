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

absorption_tuning = "two_gauges" takes G0 too, but reads the incoming wave by separating it from the
outgoing one at two gauges that stand still at x1 < x2, beyond the paddle's near field (Frigaard &
Christensen 1994, An absorbing wave-maker based on digital filters, Proc. 24th ICCE, with pure delays
for the filters): at the wave frequency omega the elevation there is
Re(A exp(i(omega t - k x)) + R exp(i(omega t + k x))), and with the delays s1 = ((k x2 - pi/2) / omega)
mod T and s2 = (s1 - k (x2 - x1) / omega) mod T,
    eta_R(t) = (eta_1(t - s1) - eta_2(t - s2)) / (2 sin(k (x2 - x1)))
is Re(R exp(i omega t)), the incoming wave at the paddle's rest position, whatever A is: the outgoing
wave (the target's and the correction's alike) cancels, so nothing the paddle makes feeds back into
its reading and no target wave is subtracted. Exact for a regular wave of the period (and of the
linear wavenumber k) outside the near field. Other frequencies pass with the wrong weight, the
outgoing waves among them, and the paddle then feeds them back: in a 2.4 m flume closed by a wall a
mode at 1.5 omega grew from the first periods. So eta_R goes through a band-pass at omega,
    y'' + (omega / Q) y' + omega^2 y = (omega / Q) x',   Q = BAND_QUALITY = 3,
which passes omega with gain 1 and phase 0, and 1.5 omega at 1 / sqrt(1 + Q^2 (1.5 - 1/1.5)^2) = 0.37
of itself (integrated by the trapezoidal rule over each step: phase error (omega dt)^2 / 12, below
1e-5 at the steps of a run); it settles within 2 Q / omega, about a period. Q is a trade: at
dx = 0.04 m Q = 1.5 let the closed flume's standing wave grow to twice its height and Q = 5 was
slower to settle (docs/waves.md).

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
    """The gain G of U_c = -G eta_R: sqrt(g/d) ("shallow_water") or omega / (H/S) at period ("wave_period",
    "two_gauges")."""
    if tuning in ("wave_period", "two_gauges"):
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
                 delay: float = 0.0, separation: "Separation | None" = None):
        self.target = target
        self.gain = gain
        self.delay = delay
        self.separation = separation
        self.history = []  # (t, eta_R) over the last delay, or (t, eta_1, eta_2) with two gauges; oldest first
        self.gauge_offset = gauge_offset
        self.drift_time = drift_time
        self.max_correction = max_correction
        self.start = target.ramp_time
        self.ramp_time = target.ramp_time
        self.stroke = target.stroke + 2.0 * max_correction
        self.time = 0.0  # of the last update
        self.correction = 0.0  # D at self.time, m
        self.correction_velocity = 0.0  # U_c from self.time on, m/s
        self.rest_reading = 0.0  # the gauge's reading in still water, m (the first gauge's with two)
        self.rest_second = 0.0  # the second gauge's, with two
        self.second = 0.0  # the second gauge's last reading, m
        self.read_rest = False
        self.mean_reflected = 0.0  # the running mean m of eta_R, m
        self.measured = 0.0  # the (first) gauge's last reading less its zero, m (recorded in absorber.csv)
        self.reflected = 0.0  # the last eta_R the correction took (after the delay), m

    def position(self, t: float) -> float:
        return self.target.position(t) + self.correction + self.correction_velocity * (t - self.time)

    def velocity(self, t: float) -> float:
        return self.target.velocity(t) + self.correction_velocity

    def gauge_x(self) -> float:
        """Where the (first) measured elevation is wanted: the gauge offset in front of the paddle's
        present position (relative to its rest position at x = 0), or the first still gauge."""
        if self.separation is not None:
            return self.separation.x1
        return self.position(self.time) + self.gauge_offset

    def gauge_positions(self) -> list[float]:
        """Every x whose elevation update() takes, in its order."""
        if self.separation is not None:
            return [self.separation.x1, self.separation.x2]
        return [self.gauge_x()]

    def reflected_elevation(self, t: float, measured: float) -> float:
        """eta_R = eta_measured - eta_target; 0 before the ramp's end or where the gauge found no water."""
        if t < self.start or not math.isfinite(measured):
            return 0.0
        return measured - self.rest_reading - self.target.elevation(t, self.gauge_offset)

    def update(self, t: float, dt: float, measured) -> tuple[float, float]:
        """Advance to time t (after a step of dt at the last correction velocity) with the elevations
        measured at gauge_positions(), in its order; returns the paddle's (velocity, position) at t."""
        bound = self.max_correction
        self.correction = min(bound, max(-bound, self.correction + dt * self.correction_velocity))
        self.time = t
        if self.separation is not None:
            reflected = self.separated(t, float(measured[0]), float(measured[1]))
        else:
            measured = float(measured[0])
            if not self.read_rest:  # what the gauge reads beyond the (still tiny) target wave is its zero
                target = self.target.elevation(t, self.gauge_offset)
                self.rest_reading = measured - target if math.isfinite(measured) else 0.0
                self.read_rest = True
            reflected = self.delayed(t, self.reflected_elevation(t, measured))
            self.measured = measured - self.rest_reading
        self.reflected = reflected
        if t >= self.start:
            self.mean_reflected += dt / self.drift_time * (reflected - self.mean_reflected)
        u = -self.gain * (reflected - self.mean_reflected) - self.correction / self.drift_time
        if abs(self.correction) >= bound and u * self.correction > 0.0:
            u = 0.0
        self.correction_velocity = u
        return self.velocity(t), self.position(t)

    def separated(self, t: float, first: float, second: float) -> float:
        """eta_R at the paddle from the two still gauges (the module's formula), 0 before the ramp's end
        or while either gauge finds no water; their first readings are their zeros."""
        if not self.read_rest:
            self.rest_reading = first if math.isfinite(first) else 0.0
            self.rest_second = second if math.isfinite(second) else 0.0
            self.read_rest = True
        self.measured, self.second = first - self.rest_reading, second - self.rest_second
        sep = self.separation
        if not (math.isfinite(self.measured) and math.isfinite(self.second)):
            return 0.0  # a dry gauge: no reading is kept, and the delays interpolate across the gap
        history = self.history
        # one sample every period / SAMPLES_PER_PERIOD is enough to interpolate a period's delays to
        # 1e-4 of the wave, and keeps the checkpointed history small
        if not history or t - history[-1][0] >= sep.period / sep.SAMPLES_PER_PERIOD:
            history.append((t, self.measured, self.second))
        while len(history) > 2 and history[1][0] < t - sep.period - sep.period / sep.SAMPLES_PER_PERIOD:
            history.pop(0)
        if t < self.start:
            return 0.0
        samples = history if history[-1][0] == t else history + [(t, self.measured, self.second)]
        eta_1 = _interpolated(samples, t - sep.delay_1, 1)
        eta_2 = _interpolated(samples, t - sep.delay_2, 2)
        return sep.band.step(t, (eta_1 - eta_2) * sep.scale)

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
    SECOND_GAUGE_COLUMNS = ("second gauge x [m]", "second measured eta [m]")

    @property
    def record_columns(self) -> tuple:
        return self.RECORD_COLUMNS + (self.SECOND_GAUGE_COLUMNS if self.separation is not None else ())

    def record(self) -> list[float]:
        """One row of absorber.csv at the last update (record_columns): what the (first) gauge read
        (less its still-water zero), what the target wave makes there, the eta_R the correction took
        after the delay, its running mean, where that put the paddle; and the second still gauge."""
        t = self.time
        x = self.gauge_x()
        row = [t, self.position(t), self.velocity(t), self.correction, x, self.measured,
               self.target.elevation(t, x if self.separation is not None else self.gauge_offset), self.reflected,
               self.mean_reflected]
        if self.separation is not None:
            row += [self.separation.x2, self.second]
        return row

    def state(self) -> dict:
        return {"time": self.time, "correction": self.correction, "correction_velocity": self.correction_velocity,
                "rest_reading": self.rest_reading, "read_rest": self.read_rest, "mean_reflected": self.mean_reflected,
                "measured": self.measured, "reflected": self.reflected, "rest_second": self.rest_second,
                "second": self.second,
                **({"band": self.separation.band.state()} if self.separation is not None else {}),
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
        self.rest_second = float(state.get("rest_second", 0.0))
        self.second = float(state.get("second", 0.0))
        if self.separation is not None:
            self.separation.band.restore(state["band"])
        self.history = [tuple(float(v) for v in sample) for sample in state.get("history", [])]


def _interpolated(samples, when: float, column: int) -> float:
    """A reading of `column` at time `when`, linear between the samples (t, eta_1, eta_2) around it,
    oldest first; the oldest before them."""
    if when <= samples[0][0]:
        return samples[0][column]
    lo, hi = 0, len(samples) - 1
    while hi - lo > 1:  # bisection: the history holds a period's samples
        mid = (lo + hi) // 2
        if samples[mid][0] <= when:
            lo = mid
        else:
            hi = mid
    (t0, *v0), (t1, *v1) = samples[lo], samples[hi]
    a, b = v0[column - 1], v1[column - 1]
    return a if t1 == t0 else a + (b - a) * (when - t0) / (t1 - t0)


class BandPass:
    """The band-pass y'' + (omega / Q) y' + omega^2 y = (omega / Q) x' of the separated reading, as
    z' = v, v' = x - (omega / Q) v - omega^2 z, y = (omega / Q) v, by the trapezoidal rule between the
    readings (the module doc)."""

    def __init__(self, omega: float, quality: float):
        self.omega, self.width = omega, omega / quality
        self.time, self.z, self.v, self.x = None, 0.0, 0.0, 0.0

    def step(self, t: float, x: float) -> float:
        if self.time is None:
            self.time, self.x = t, x
            return 0.0
        h = 0.5 * (t - self.time)
        w2, c = self.omega * self.omega, self.width
        # (I - h A) s_new = (I + h A) s + h B (x_old + x_new), A = [[0, 1], [-w2, -c]], B = [0, 1]
        rhs_z = self.z + h * self.v
        rhs_v = self.v + h * (-w2 * self.z - c * self.v) + h * (self.x + x)
        det = (1.0 + h * c) + h * h * w2
        self.z = ((1.0 + h * c) * rhs_z + h * rhs_v) / det
        self.v = (rhs_v - h * w2 * rhs_z) / det
        self.time, self.x = t, x
        return self.width * self.v

    def state(self) -> list:
        return [self.time, self.z, self.v, self.x]

    def restore(self, state) -> None:
        self.time = None if state[0] is None else float(state[0])
        self.z, self.v, self.x = (float(v) for v in state[1:])


class Separation:
    """The two still gauges of absorption_tuning = "two_gauges", their delays at the wave period and
    the band-pass of their reading."""

    SAMPLES_PER_PERIOD = 200
    BAND_QUALITY = 3.0

    def __init__(self, x1: float, x2: float, period: float, depth: float, gravity: float):
        self.x1, self.x2, self.period = float(x1), float(x2), float(period)
        k = wavenumber(period, depth, gravity)
        omega = 2.0 * math.pi / period
        spread = k * (x2 - x1)
        self.delay_1 = ((k * x2 - 0.5 * math.pi) / omega) % period
        self.delay_2 = (self.delay_1 - spread / omega) % period
        self.scale = 1.0 / (2.0 * math.sin(spread))
        self.band = BandPass(omega, self.BAND_QUALITY)
