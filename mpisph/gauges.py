"""Surface-elevation and velocity gauges, computed where the particles are.

Free surface (as DualSPHysics' free-surface gauges): the highest point on the gauge's vertical
where the kernel-interpolated fluid fraction sum_b (m_b / rho_b) W_ab is at least 0.5, found by a
downward scan in steps of dx/2 and refined by bisection to dx/2^13. Velocity: the Shepard-normalised
interpolation sum_b V_b v_b W_ab / sum_b V_b W_ab over fluid particles, NaN where the fluid fraction
at the point is below 0.25 (the point is in air).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from .errors import CaseError
from .kernels import kernel_w
from .sph import FLUID

SURFACE_FRACTION = 0.5
WET_FRACTION = 0.25


@nb.njit(cache=True)
def _fraction(px, pz, cand_x, cand_z, cand_v, kid, h, support2):
    inv_h = 1.0 / h
    total = 0.0
    for k in range(cand_x.size):
        rx = px - cand_x[k]
        rz = pz - cand_z[k]
        r2 = rx * rx + rz * rz
        if r2 < support2:
            total += cand_v[k] * kernel_w(kid, math.sqrt(r2) * inv_h)
    return total * inv_h * inv_h


@nb.njit(cache=True)
def surface_elevations(gauge_x, gauge_bed, x, z, rho, mass, kind, kid, h, support, dx, out):
    """z of the free surface above each gauge_x; NaN where the vertical holds no fluid."""
    support2 = (support * h) ** 2
    reach = support * h
    for g in range(gauge_x.size):
        gx = gauge_x[g]
        sel = np.empty(x.size, np.int64)
        count = 0
        top = -np.inf
        for i in range(x.size):
            if kind[i] == FLUID and abs(x[i] - gx) < reach:
                sel[count] = i
                count += 1
                top = max(top, z[i])
        out[g] = np.nan
        if count == 0:
            continue
        cx = x[sel[:count]]
        cz = z[sel[:count]]
        cv = mass[sel[:count]] / rho[sel[:count]]
        step = 0.5 * dx
        zc = top + reach
        bottom = gauge_bed[g] - reach
        above = zc
        found = False
        while zc > bottom:
            if _fraction(gx, zc, cx, cz, cv, kid, h, support2) >= SURFACE_FRACTION:
                found = True
                break
            above = zc
            zc -= step
        if not found:
            continue
        lo = zc
        hi = above
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            if _fraction(gx, mid, cx, cz, cv, kid, h, support2) >= SURFACE_FRACTION:
                lo = mid
            else:
                hi = mid
        out[g] = 0.5 * (lo + hi)


@nb.njit(cache=True)
def point_velocities(gauge_x, gauge_z, x, z, u, w, rho, mass, kind, kid, h, support, out_u, out_w):
    support2 = (support * h) ** 2
    inv_h = 1.0 / h
    for g in range(gauge_x.size):
        vol = 0.0
        su = 0.0
        sw = 0.0
        for i in range(x.size):
            if kind[i] != FLUID:
                continue
            rx = gauge_x[g] - x[i]
            rz = gauge_z[g] - z[i]
            r2 = rx * rx + rz * rz
            if r2 < support2:
                wv = mass[i] / rho[i] * kernel_w(kid, math.sqrt(r2) * inv_h)
                vol += wv
                su += wv * u[i]
                sw += wv * w[i]
        if vol * inv_h * inv_h < WET_FRACTION:
            out_u[g] = np.nan
            out_w[g] = np.nan
        else:
            out_u[g] = su / vol
            out_w[g] = sw / vol


@dataclass(frozen=True)
class GaugeSet:
    """The gauges of a case: names, positions and the columns of gauges.csv."""

    elevation_names: tuple
    elevation_x: np.ndarray
    elevation_bed: np.ndarray
    velocity_names: tuple
    velocity_x: np.ndarray
    velocity_z: np.ndarray
    profile_x: np.ndarray
    profile_bed: np.ndarray

    @property
    def columns(self) -> list[str]:
        cols = ["time [s]"]
        cols += [f"eta {n} [m]" for n in self.elevation_names]
        for n in self.velocity_names:
            cols += [f"u {n} [m/s]", f"w {n} [m/s]"]
        return cols

    def describe(self, still_water: float) -> dict:
        return {
            "still_water_level_m": still_water,
            "elevation": [{"name": n, "x_m": float(x), "bed_z_m": float(b), "still_water_depth_m":
                           float(still_water - b)} for n, x, b in
                          zip(self.elevation_names, self.elevation_x, self.elevation_bed)],
            "velocity": [{"name": n, "x_m": float(x), "z_m": float(z)} for n, x, z in
                         zip(self.velocity_names, self.velocity_x, self.velocity_z)],
            "profile_x_m": [float(x) for x in self.profile_x],
        }


def _section_x(cfg, section):
    return (cfg.section_at_paddle - section) * cfg.section_spacing


def _label(section):
    return f"section {section:g}"


def make_gauges(case, domain) -> GaugeSet:
    """Gauge positions from the case; a gauge outside the flume or in air is a CaseError."""
    cfg = case.gauges
    length = case.geometry.length
    still = domain.still_water
    ex, en = [], []
    for s in cfg.elevation_sections:
        ex.append(_section_x(cfg, s))
        en.append(_label(s))
    for x in cfg.elevation_x:
        ex.append(x)
        en.append(f"x {x:g} m")
    vx, vn = [], []
    for s in cfg.velocity_sections:
        vx.append(_section_x(cfg, s))
        vn.append(_label(s))
    for x in cfg.velocity_x:
        vx.append(x)
        vn.append(f"x {x:g} m")
    for name, x in zip(en + vn, ex + vx):
        if not 0.0 < x < length:
            raise CaseError(f"gauge '{name}' at x = {x:.3f} m lies outside the flume (0 to {length} m); "
                            f"move it or lengthen geometry.length")
    ex, vx = np.array(ex, dtype=np.float64), np.array(vx, dtype=np.float64)
    vz = domain.bed(vx) + cfg.velocity_above_bottom
    for name, x, z in zip(vn, vx, vz):
        if z >= still:
            raise CaseError(f"velocity gauge '{name}' at x = {x:.3f} m, z = {z:.3f} m is above the "
                            f"still-water level ({still} m); move it offshore or lower "
                            f"gauges.velocity_above_bottom")
    for name, x in zip(en, ex):
        if domain.bed(x) >= still:
            raise CaseError(f"elevation gauge '{name}' at x = {x:.3f} m stands on dry beach (bed "
                            f"{domain.bed(x):.3f} m above z = 0); move it offshore")
    if cfg.profile_spacing > 0:
        px = np.arange(cfg.profile_spacing, length, cfg.profile_spacing)
        px = px[domain.bed(px) < still]
    else:
        px = np.empty(0)
    return GaugeSet(tuple(en), ex, domain.bed(ex), tuple(vn), vx, vz, px, domain.bed(px))
