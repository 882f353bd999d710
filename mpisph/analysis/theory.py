"""Wave theory along the flume: when the wave train arrives at a gauge, how high a wave that shoals
without loss would be by linear theory (Dean & Dalrymple, Water Wave Mechanics) and by Shuto's
nonlinear shoaling, and whether gauges stand on a flat stretch of bed."""

from __future__ import annotations

import math

import numpy as np

from ..errors import CaseError
from ..geometry.domain import bed_polyline, still_water_depth
from ..wavemaker.linear import group_velocity, shoaling_coefficient

# A stretch of bed is flat for the analysis of several gauges when its still-water depth varies by
# less than 1%: the wavenumber then varies by at most 0.5% (shallow water, k ~ d^-1/2) and the
# phase k dx between gauges a wavelength apart by 0.03 rad.
FLAT_DEPTH_TOLERANCE = 0.01
ARRIVAL_STEPS = 2000  # midpoint-rule segments of the travel-time integral along the flume
# McCowan's breaking index H_b = 0.78 d (the solitary wave's limit), the usual first estimate of where
# a shoaling wave breaks; the reference notes put the seed's break at section 49.1 by it.
MCCOWAN_INDEX = 0.78
# Shuto's (1974) nonlinear shoaling, in the form Goda (Random Seas and Design of Maritime Structures,
# 2000, section 3.5) gives it, in the parameter U_s = g H T^2 / d^2 of the local height and depth:
# linear shoaling while U_s < 30, then H d^(2/7) constant up to U_s = 50, then
# H d^(5/2) (sqrt(U_s) - 2 sqrt 3) constant.
SHUTO_LINEAR_LIMIT = 30.0
SHUTO_TRANSITION_LIMIT = 50.0
SHUTO_STEPS = 4000  # depth steps of the march from x_from to the shoreward end


def wave_period(case) -> float:
    """The period the analysis counts in: wavemaker.period of a piston, the peak period wavemaker.tp of
    irregular and focused waves (whose ramp_periods count peak periods)."""
    wm = case.wavemaker
    return wm.tp if wm.kind in ("irregular", "focused") else wm.period


def front_arrival_time(case, x) -> np.ndarray:
    """t at which the full-height train reaches x: ramp + integral_0^x dx' / c_g(d(x')), linear theory.

    Midpoint rule on ARRIVAL_STEPS segments; c_g = (omega/2k)(1 + 2kd / sinh 2kd) at the local depth,
    of the wave_period (for irregular waves the peak's group). Beyond the still-water shoreline the
    train never arrives (inf).
    """
    x = np.asarray(x, dtype=np.float64)
    wm, gravity, period = case.wavemaker, case.physics.gravity, wave_period(case)
    far = max(float(np.max(x, initial=0.0)), 1e-9)
    edges = np.linspace(0.0, far, ARRIVAL_STEPS + 1)
    depth = still_water_depth(case.geometry, 0.5 * (edges[1:] + edges[:-1]))
    slowness = np.array([1.0 / group_velocity(period, d, gravity) if d > 0 else np.inf for d in depth])
    travel = np.concatenate([[0.0], np.cumsum(slowness * np.diff(edges))])
    return wm.ramp_periods * period + np.interp(x, edges, travel)


def linear_shoaling_height(case, x, x_from: float, height_from: float) -> np.ndarray:
    """H along x (increasing) of a wave of height_from at x_from that shoals without loss by linear
    theory (H proportional to the shoaling coefficient at the local depth); NaN from the first x where
    it would have broken by McCowan's index, and on the dry beach."""
    x = np.asarray(x, dtype=np.float64)
    period, gravity = wave_period(case), case.physics.gravity
    depth = still_water_depth(case.geometry, x)
    start = shoaling_coefficient(period, float(still_water_depth(case.geometry, x_from)), gravity)
    wet = depth > 0
    height = np.full(x.size, np.nan)
    height[wet] = [height_from * shoaling_coefficient(period, d, gravity) / start for d in depth[wet]]
    broken = np.logical_or.accumulate(~wet | (height > MCCOWAN_INDEX * depth))
    return np.where(broken, np.nan, height)


def flat_depth(case, x, flag: str) -> float:
    """The still-water depth of the bed from min(x) to max(x) if it is flat there (within
    FLAT_DEPTH_TOLERANCE); CaseError naming the flag if it is not. The bed is a polyline, so its
    depth is extreme at the ends or at a vertex between them."""
    first, last = float(np.min(x)), float(np.max(x))
    vertices, _ = bed_polyline(case.geometry)
    xs = np.concatenate([[first], vertices[(vertices > first) & (vertices < last)], [last]])
    depth = still_water_depth(case.geometry, xs)
    deepest, shallowest = float(depth.max()), float(depth.min())
    if not shallowest > 0 or deepest - shallowest > FLAT_DEPTH_TOLERANCE * deepest:
        raise CaseError(f"{flag}: the gauges are not on a flat stretch of one depth (the still-water depth "
                        f"goes from {deepest:.3f} to {shallowest:.3f} m between x = {xs[0]:g} and "
                        f"{xs[-1]:g} m); choose gauges on the flat part of the flume")
    return float(depth.mean())


def shuto_parameter(height, depth, period: float, gravity: float = 9.81):
    """Shuto's U_s = g H T^2 / d^2: the Ursell number H L^2 / d^3 with shallow water's L^2 = g d T^2."""
    return gravity * np.asarray(height) * period * period / np.asarray(depth) ** 2


def nonlinear_shoaling_height(case, x, x_from: float, height_from: float) -> np.ndarray:
    """H along x (increasing) of a wave of height_from at x_from that shoals without loss by Shuto's
    (1974) nonlinear theory (SHUTO_* above): linear shoaling while U_s < 30, then the invariants
    H d^(2/7) and H d^(5/2) (sqrt(U_s) - 2 sqrt 3), each fixed where its regime begins, so the height
    is continuous. Nonlinear shoaling gains more height than linear theory in shallow water (the seed's
    wave: +15% from section 76 to 55 where linear theory gives +11%). Marched in SHUTO_STEPS depth steps
    from x_from; NaN where it has broken by McCowan's index, on the dry beach and before x_from."""
    x = np.asarray(x, dtype=np.float64)
    period, gravity = wave_period(case), case.physics.gravity
    march = np.linspace(x_from, max(float(np.max(x, initial=x_from)), x_from), SHUTO_STEPS + 1)
    depth = still_water_depth(case.geometry, march)
    height = np.full(march.size, np.nan)
    height[0] = height_from
    invariant, regime = None, "linear"
    for k in range(1, march.size):
        d_before, d, h_before = float(depth[k - 1]), float(depth[k]), float(height[k - 1])
        if not d > 0 or not math.isfinite(h_before) or h_before > MCCOWAN_INDEX * d_before:
            break
        u_before = float(shuto_parameter(h_before, d_before, period, gravity))
        if regime == "linear" and u_before >= SHUTO_LINEAR_LIMIT:
            regime, invariant = "transition", h_before * d_before ** (2.0 / 7.0)
        if regime == "transition" and u_before >= SHUTO_TRANSITION_LIMIT:
            regime = "shallow"
            invariant = h_before * d_before**2.5 * (math.sqrt(u_before) - 2.0 * math.sqrt(3.0))
        if regime == "linear":
            height[k] = h_before * (shoaling_coefficient(period, d, gravity)
                                    / shoaling_coefficient(period, d_before, gravity))
        elif regime == "transition":
            height[k] = invariant / d ** (2.0 / 7.0)
        else:
            height[k] = _shuto_shallow_height(invariant, d, period, gravity, h_before)
    height[~(height <= MCCOWAN_INDEX * depth)] = np.nan
    height[np.logical_or.accumulate(np.isnan(height))] = np.nan
    result = np.interp(x, march, height, left=np.nan, right=np.nan)
    return np.where(x < x_from, np.nan, result)


def _shuto_shallow_height(invariant: float, depth: float, period: float, gravity: float, guess: float) -> float:
    """The H with H d^(5/2) (sqrt(g H T^2 / d^2) - 2 sqrt 3) = invariant, by Newton's method from guess
    (the left side grows with H wherever U_s > 12, so the root is unique in the regime U_s >= 50)."""
    a = depth**2.5
    b = math.sqrt(gravity) * period / depth
    height = guess
    for _ in range(50):
        f = a * height * (b * math.sqrt(height) - 2.0 * math.sqrt(3.0)) - invariant
        slope = a * (1.5 * b * math.sqrt(height) - 2.0 * math.sqrt(3.0))
        step = f / slope
        height -= step
        if abs(step) < 1e-14 * height:
            break
    return height
