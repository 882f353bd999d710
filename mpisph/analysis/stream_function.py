"""Steady nonlinear waves by Fourier's stream function (Rienecker & Fenton 1981; Fenton 1988), and the
shoaling of a wave that keeps its energy flux, the yardstick for a wave too steep for linear theory.

In the frame that moves with the wave at its phase speed c the flow is steady. With z up from the
bed, X along the flume and the crest at X = 0, the stream function

    psi(X, z) = -U z + sum_j B_j sinh(j k z) / cosh(j k d) cos(j k X),   j = 1 .. N,

satisfies Laplace's equation and psi = 0 on the bed; U is the mean speed of the fluid in that frame.
At N + 1 points from crest to trough the free surface eta_m must be a streamline, psi(X_m, eta_m) =
-Q, and keep Bernoulli's constant, (u^2 + w^2) / 2 + g eta_m = R. With the mean of eta equal to the
depth d, the crest-to-trough height H, the period k c T = 2 pi, and the current that the flume
imposes, these are 2N + 6 equations in the 2N + 6 unknowns k, eta_0 .. eta_N, B_1 .. B_N, U, c, Q, R,
solved by Newton's method with the height raised in steps from linear theory's wave. A closed flume
carries no net mass (c d = Q, Stokes' second definition of the phase speed); the Eulerian criterion
(the mean current at a fixed point is zero, c = U) is the one of Stokes' expansions.

The energy flux through a fixed section, time-averaged: with Bernoulli's pressure p / rho = R - g z -
(u^2 + w^2) / 2 (velocities of the moving frame, u = dpsi/dz, w = -dpsi/dX) and the fixed frame's
horizontal velocity u + c, the energy density p / rho + ((u + c)^2 + w^2) / 2 + g z is R + c^2 / 2 + c u,
so under zero mass flux (< int_0^eta (u + c) dz > = 0)

    F = rho c < int_0^eta (u + c)^2 dz >,

the mean over a wavelength, integrated by Gauss-Legendre in z under the Fourier series of eta. It is
written with the fixed frame's velocity u + c, which is of the wave's size, because the equal form
rho c < int u^2 dz > - rho c^3 d loses a small wave's flux to cancellation. For a small wave F is
linear theory's E c_g = rho g H^2 c_g / 8. A wave that shoals over a mild slope without loss
keeps F and its period (as Sakai & Battjes 1980 do with Cokelet's theory, the nonlinear shoaling
coefficient of the Coastal Engineering Manual, II-3): `stream_function_shoaling_height` marches the
depth down the beach and solves F(H, d) = F_0 for H at each depth.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CaseError
from ..geometry.domain import still_water_depth
from ..wavemaker.linear import wavenumber

GRAVITY = 9.81
# N: for the seed's wave at section 55 (H = 0.13 m, d = 0.304 m) the energy flux with 32 modes is within
# 1e-14 of 48's (24 modes: 1e-11), and the surface is a streamline between the nodes to 1e-9 of Q
FOURIER_MODES = 32
HEIGHT_STEPS = 8  # the height is raised to its target in this many solutions
NEWTON_LIMIT = 40
NEWTON_TOLERANCE = 1e-12  # largest correction, in units of the depth and sqrt(g d)
DEPTH_INTEGRATION_POINTS = 48  # Gauss-Legendre points in z
PHASE_POINTS = 256  # points over a wavelength for the energy flux
SHOALING_STEPS = 200  # depth steps of the march down the beach
# Fenton's (1990) fit to Williams' (1981) highest waves: H_max / d against L / d, taken at linear
# theory's L (shorter than the steep wave's own, so the limit errs low). A solution above
# HIGHEST_FRACTION of it is not sought: the series converges ever more slowly there and the wave is
# about to break.
HIGHEST_FRACTION = 0.95


class StreamFunctionError(CaseError):
    """Newton's method found no wave for the given height, depth and period."""


def highest_wave(length_over_depth: float) -> float:
    """H_max / d of the highest steady wave of length L (Fenton 1990's fit to Williams 1981)."""
    r = length_over_depth
    return (0.141063 * r + 0.0095721 * r * r + 0.0077829 * r**3) / (1.0 + 0.0788340 * r + 0.0317567 * r * r
                                                                     + 0.0093407 * r**3)


class SteadyWave:
    """A steady wave of height H (m) and period T (s) in water of depth d (m), by the stream function.

    current = "mass" (no net mass flux, a closed flume) or "eulerian" (no mean current at a fixed point).
    Attributes, SI units: k (1/m), wavelength, c (phase speed), mean_speed U, flux Q, bernoulli R,
    eta_nodes (surface from crest to trough above the bed), coefficients B_j. `energy_flux` in W/m (rho =
    1000 kg/m^3)."""

    def __init__(self, height: float, period: float, depth: float, current: str = "mass",
                 modes: int = FOURIER_MODES, gravity: float = GRAVITY, start=None):
        if current not in ("mass", "eulerian"):
            raise ValueError(f"current = {current!r}: choose 'mass' or 'eulerian'")
        if not (height > 0 and period > 0 and depth > 0):
            raise StreamFunctionError(f"a steady wave needs a positive height, period and depth (got H = {height},"
                                      f" T = {period}, d = {depth})")
        self.height, self.period, self.depth, self.current, self.modes, self.gravity = (
            height, period, depth, current, modes, gravity)
        self._solution = _solve(height / depth, period * math.sqrt(gravity / depth), modes, current,
                                start._solution if start is not None else None)
        n = modes
        z = self._solution
        velocity_scale = math.sqrt(gravity * depth)
        self.k = z[0] / depth
        self.wavelength = 2.0 * math.pi / self.k
        self.eta_nodes = z[1:n + 2] * depth
        self.coefficients = z[n + 2:2 * n + 2] * velocity_scale * depth
        self.mean_speed, self.c, self.flux, self.bernoulli = (
            z[2 * n + 2] * velocity_scale, z[2 * n + 3] * velocity_scale, z[2 * n + 4] * velocity_scale * depth,
            z[2 * n + 5] * gravity * depth)

    def energy_flux(self, density: float = 1000.0) -> float:
        """The time-averaged energy flux through a fixed section, W per m of crest (zero mass flux only)."""
        if self.current != "mass":
            raise ValueError("the energy flux formula here assumes no net mass flux (current = 'mass')")
        dimensionless = _energy_flux(self._solution, self.modes)
        return density * self.gravity ** 1.5 * self.depth ** 2.5 * dimensionless

    def stream_function(self, phase, z) -> np.ndarray:
        """psi (m^2/s) in the frame of the wave at phase k X (crest at 0) and height z above the bed."""
        phase, z = np.broadcast_arrays(np.asarray(phase, float), np.asarray(z, float))
        j = np.arange(1, self.modes + 1)
        jk = j * self.k
        ratio = (np.exp(np.multiply.outer(z - self.depth, jk)) - np.exp(-np.multiply.outer(z + self.depth, jk))) / (
            1.0 + np.exp(-2.0 * jk * self.depth))
        return -self.mean_speed * z + (ratio * np.cos(np.multiply.outer(phase, j))) @ self.coefficients

    def elevation(self, phase) -> np.ndarray:
        """The surface above the mean level at phase k X (crest at 0), m."""
        cosines = _surface_cosines(self._solution[1:self.modes + 2])
        j = np.arange(cosines.size)
        return np.cos(np.multiply.outer(np.asarray(phase, float), j)) @ cosines * self.depth - self.depth


def _residuals(z, height, period, n, current):
    k = z[0]
    eta = z[1:n + 2]
    b = z[n + 2:2 * n + 2]
    mean_speed, c, q, r = z[2 * n + 2:2 * n + 6]
    j = np.arange(1, n + 1)
    theta = np.pi * np.arange(n + 1) / n
    cos_jt = np.cos(np.outer(theta, j))
    sin_jt = np.sin(np.outer(theta, j))
    jk = j * k
    # sinh(j k eta) / cosh(j k) and cosh(j k eta) / cosh(j k), written to stay finite for large j k
    grow = np.exp(np.outer(eta - 1.0, jk))
    shrink = np.exp(-np.outer(eta + 1.0, jk))
    norm = 1.0 + np.exp(-2.0 * jk)
    sinh_ratio = (grow - shrink) / norm
    cosh_ratio = (grow + shrink) / norm
    kinematic = -mean_speed * eta + (sinh_ratio * cos_jt) @ b + q
    u = -mean_speed + (cosh_ratio * cos_jt) @ (jk * b)
    w = (sinh_ratio * sin_jt) @ (jk * b)
    dynamic = 0.5 * (u * u + w * w) + eta - r
    mean_level = (eta[0] + eta[-1] + 2.0 * eta[1:-1].sum()) / (2 * n) - 1.0
    current_condition = c - q if current == "mass" else c - mean_speed
    return np.concatenate([kinematic, dynamic, [mean_level, eta[0] - eta[-1] - height, k * c * period - 2.0 * np.pi,
                                                current_condition]])


def _linear_start(height, period, n):
    """Linear theory's wave of this height, as the unknowns (depth 1, g 1)."""
    k = wavenumber(period, 1.0, 1.0)
    c = 2.0 * np.pi / (k * period)
    z = np.zeros(2 * n + 6)
    z[0] = k
    z[1:n + 2] = 1.0 + 0.5 * height * np.cos(np.pi * np.arange(n + 1) / n)
    z[n + 2] = c * 0.5 * height / math.tanh(k)
    z[2 * n + 2:2 * n + 6] = c, c, c, 1.0 + 0.5 * c * c
    return z


def _newton(z, height, period, n, current):
    for _ in range(NEWTON_LIMIT):
        f = _residuals(z, height, period, n, current)
        jacobian = np.empty((z.size, z.size))
        for i in range(z.size):
            step = 1e-7 * max(abs(z[i]), 1e-3)
            shifted = z.copy()
            shifted[i] += step
            jacobian[:, i] = (_residuals(shifted, height, period, n, current) - f) / step
        try:
            correction = np.linalg.solve(jacobian, -f)
        except np.linalg.LinAlgError:
            return None
        z = z + correction
        if not np.all(np.isfinite(z)):
            return None
        if np.max(np.abs(correction)) < NEWTON_TOLERANCE:
            return z if np.max(np.abs(_residuals(z, height, period, n, current))) < 1e-9 else None
    return None


def _solve(height, period, n, current, start):
    """The unknowns of the wave of dimensionless height and period (depth 1, g 1)."""
    length = 2.0 * np.pi / wavenumber(period, 1.0, 1.0)
    if height > HIGHEST_FRACTION * highest_wave(length):
        raise StreamFunctionError(f"H / d = {height:.3f} is within {1 - HIGHEST_FRACTION:.0%} of the highest "
                                  f"steady wave at this period and depth ({highest_wave(length):.3f}): no "
                                  f"stream-function wave is sought there")
    if start is not None and start.size == 2 * n + 6:
        solution = _newton(start.copy(), height, period, n, current)
        if solution is not None:
            return solution
    z = _linear_start(height / HEIGHT_STEPS, period, n)
    for step in range(1, HEIGHT_STEPS + 1):
        z = _newton(z, height * step / HEIGHT_STEPS, period, n, current)
        if z is None:
            raise StreamFunctionError(f"no steady wave of H / d = {height:.3f} at T sqrt(g/d) = {period:.3f}: "
                                      f"Newton's method did not converge at {step} of {HEIGHT_STEPS} height steps")
    return z


def _surface_cosines(eta):
    """eta(theta) = sum_j E_j cos(j theta) through the N + 1 nodes from crest to trough (a cosine
    transform by the trapezoidal rule, exact for a series of N + 1 terms)."""
    n = eta.size - 1
    j = np.arange(n + 1)
    weights = np.ones(n + 1)
    weights[0] = weights[-1] = 0.5
    cosines = (np.cos(np.outer(j, np.pi * np.arange(n + 1) / n)) * weights) @ eta * (2.0 / n)
    cosines[0] *= 0.5
    cosines[-1] *= 0.5
    return cosines


def _energy_flux(z, n):
    """c < int_0^eta (u + c)^2 dz >, dimensionless (rho, g and d 1)."""
    k = z[0]
    b = z[n + 2:2 * n + 2]
    mean_speed, c = z[2 * n + 2], z[2 * n + 3]
    theta = 2.0 * np.pi * np.arange(PHASE_POINTS) / PHASE_POINTS
    cosines = _surface_cosines(z[1:n + 2])
    eta = np.cos(np.outer(theta, np.arange(cosines.size))) @ cosines
    nodes, weights = np.polynomial.legendre.leggauss(DEPTH_INTEGRATION_POINTS)
    j = np.arange(1, n + 1)
    jk = j * k
    total = 0.0
    for t, height in zip(theta, eta):
        zs = 0.5 * height * (nodes + 1.0)
        cosh_ratio = (np.exp(np.outer(zs - 1.0, jk)) + np.exp(-np.outer(zs + 1.0, jk))) / (1.0 + np.exp(-2.0 * jk))
        u = -mean_speed + cosh_ratio @ (jk * b * np.cos(j * t))
        total += 0.5 * height * float(weights @ ((u + c) ** 2))
    return c * total / PHASE_POINTS


def stream_function_shoaling_height(case, x, x_from: float, height_from: float,
                                    steps: int = SHOALING_STEPS) -> np.ndarray:
    """H along x (increasing) of a wave of height_from at x_from that shoals without loss of energy flux,
    its period kept, by the stream function (no net mass flux): the nonlinear shoaling of a steady wave.
    Marched down the beach in `steps` depth steps, each solution started from the last; NaN where the
    wave is within HIGHEST_FRACTION of the highest steady wave (it breaks about there), where Newton's
    method finds none, on the dry beach and before x_from (everywhere if no steady wave of height_from
    exists at x_from)."""
    from .theory import wave_period

    x = np.asarray(x, dtype=np.float64)
    period, gravity = wave_period(case), case.physics.gravity
    march = np.linspace(x_from, max(float(np.max(x, initial=x_from)), x_from), steps + 1)
    depth = still_water_depth(case.geometry, march)
    height = np.full(march.size, np.nan)
    try:
        wave = SteadyWave(height_from, period, float(depth[0]), gravity=gravity)
    except StreamFunctionError:  # too high (or no water) where it starts: nothing to march
        return np.full(x.size, np.nan)
    flux = wave.energy_flux()
    height[0] = height_from
    for i in range(1, march.size):
        d = float(depth[i])
        if not d > 0:
            break
        try:
            wave = _wave_of_flux(flux, period, d, gravity, wave)
        except StreamFunctionError:
            break
        height[i] = wave.height
    result = np.interp(x, march, height, left=np.nan, right=np.nan)
    return np.where(x < x_from, np.nan, result)


def _wave_of_flux(flux: float, period: float, depth: float, gravity: float, previous: SteadyWave) -> SteadyWave:
    """The steady wave of this energy flux, period and depth, by the secant method on H, starting from the
    previous depth's height scaled by Green's law, H ~ d^(-1/4)."""
    guess = previous.height * math.sqrt(previous.depth / depth) ** 0.5
    waves = []
    heights = [guess, guess * 1.01]
    for h in heights:
        waves.append(SteadyWave(h, period, depth, gravity=gravity, start=previous))
    misfit = [w.energy_flux() / flux - 1.0 for w in waves]
    for _ in range(30):
        if abs(misfit[-1]) < 1e-11 or abs(heights[-1] - heights[-2]) < 1e-12 * heights[-1]:
            return waves[-1]
        slope = (misfit[-1] - misfit[-2]) / (heights[-1] - heights[-2])
        h = heights[-1] - misfit[-1] / slope
        waves.append(SteadyWave(h, period, depth, gravity=gravity, start=waves[-1]))
        heights.append(h)
        misfit.append(waves[-1].energy_flux() / flux - 1.0)
    raise StreamFunctionError(f"no steady wave of energy flux {flux:.4g} W/m at d = {depth:.3f} m")
