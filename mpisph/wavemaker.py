"""Linear wave theory and the piston paddle (Dean & Dalrymple, Water Wave Mechanics)."""

from __future__ import annotations

import math


def wavenumber(period: float, depth: float, gravity: float = 9.81) -> float:
    """k from omega^2 = g k tanh(k d), by Newton's method from the deep-water guess."""
    omega = 2.0 * math.pi / period
    k = max(omega * omega / gravity, omega / math.sqrt(gravity * depth))
    for _ in range(100):
        t = math.tanh(k * depth)
        f = gravity * k * t - omega * omega
        df = gravity * t + gravity * k * depth * (1.0 - t * t)
        step = f / df
        k -= step
        if abs(step) < 1e-14 * k:
            break
    return k


def group_velocity(period: float, depth: float, gravity: float = 9.81) -> float:
    k = wavenumber(period, depth, gravity)
    omega = 2.0 * math.pi / period
    return omega / (2.0 * k) * (1.0 + 2.0 * k * depth / math.sinh(2.0 * k * depth))


def shoaling_coefficient(period: float, depth: float, gravity: float = 9.81) -> float:
    """Ks = H / H0 = sqrt(c_g0 / c_g): the height of a wave that has come from deep water to this depth
    without loss, the energy flux E c_g conserved (c_g0 = g T / 4 pi)."""
    deep_water_group_velocity = gravity * period / (4.0 * math.pi)
    return math.sqrt(deep_water_group_velocity / group_velocity(period, depth, gravity))


def piston_height_over_stroke(period: float, depth: float, gravity: float = 9.81) -> float:
    """Biesel's transfer function H/S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd)."""
    kd2 = 2.0 * wavenumber(period, depth, gravity) * depth
    return 2.0 * (math.cosh(kd2) - 1.0) / (math.sinh(kd2) + kd2)


def piston_stroke(height: float, period: float, depth: float, gravity: float = 9.81) -> float:
    """Full stroke S that makes a wave of height H."""
    return height / piston_height_over_stroke(period, depth, gravity)


class Piston:
    """X(t) = ramp(t) (S/2) sin(omega t), ramp = (1 - cos(pi t / T_ramp)) / 2 for t < T_ramp."""

    def __init__(self, stroke: float, period: float, ramp_time: float):
        self.stroke = stroke
        self.omega = 2.0 * math.pi / period
        self.ramp_time = ramp_time

    def _ramp(self, t: float) -> tuple[float, float]:
        if self.ramp_time <= 0.0 or t >= self.ramp_time:
            return 1.0, 0.0
        if t <= 0.0:
            return 0.0, 0.0
        a = math.pi / self.ramp_time
        return 0.5 * (1.0 - math.cos(a * t)), 0.5 * a * math.sin(a * t)

    def position(self, t: float) -> float:
        ramp, _ = self._ramp(t)
        return ramp * 0.5 * self.stroke * math.sin(self.omega * t)

    def velocity(self, t: float) -> float:
        ramp, dramp = self._ramp(t)
        s = 0.5 * self.stroke
        return dramp * s * math.sin(self.omega * t) + ramp * s * self.omega * math.cos(self.omega * t)


class Still:
    """No wavemaker: the paddle wall stays where it is."""

    stroke = 0.0

    def position(self, t: float) -> float:
        return 0.0

    def velocity(self, t: float) -> float:
        return 0.0


def make_wavemaker(case):
    wm = case.wavemaker
    if wm.kind == "none":
        return Still()
    stroke = wm.stroke if wm.stroke > 0 else piston_stroke(wm.height, wm.period, case.geometry.water_depth,
                                                            case.physics.gravity)
    return Piston(stroke, wm.period, wm.ramp_periods * wm.period)
