"""The Shepard density filter (Colagrossi & Landrini 2003), as SPHysics applies it every 30 steps.

rho_a = sum_b m_b W_ab / sum_b (m_b / rho_b) W_ab over fluid particles b, a itself included: a
zeroth-order re-initialisation that removes the density noise the continuity equation accumulates.
Boundary particles keep their density. Gather form over the same contiguous column ranges as the
pair sums (physics/rates.py): vectorised, and bitwise independent of the decomposition.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..state import FLUID
from .kernels import CUBIC, QUINTIC, WENDLAND, cubic_w, gaussian_w, quintic_w, wendland_w
from .neighbours import bin_by_column, candidate_ranges, column_reach
from .vector import INNER, VECTOR


@nb.njit(**INNER)
def _sums(kernel_w, j0, j1, xa, za, x, z, mass, volume, inv_h, inv_h2):
    """sum_b m_b W_ab and sum_b V_b W_ab over candidates j0 .. j1 - 1 (masses and volumes of boundary
    candidates are zero here, so only fluid counts)."""
    numerator = 0.0
    denominator = 0.0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - x[b]
        rz = za - z[b]
        w = kernel_w(math.sqrt(rx * rx + rz * rz) * inv_h) * inv_h2
        numerator += mass[b] * w
        denominator += volume[b] * w
    return numerator, denominator


@nb.njit(**INNER)
def _filter(kernel_w, n_owned, rho, kind, order, ranges, x, z, mass, volume, h, rho_out):
    inv_h = 1.0 / h
    inv_h2 = inv_h * inv_h
    for a in range(order.size):
        i = order[a]
        if i >= n_owned:
            continue
        if kind[i] != FLUID:
            rho_out[i] = rho[i]
            continue
        numerator = 0.0
        denominator = 0.0
        for k in range(ranges.shape[1]):
            num, den = _sums(kernel_w, ranges[a, k, 0], ranges[a, k, 1], x[a], z[a], x, z, mass, volume, inv_h,
                             inv_h2)
            numerator += num
            denominator += den
        rho_out[i] = numerator / denominator


@nb.njit(**VECTOR)
def shepard_density(n_owned, particles, grid, kid, h, support, rho_out):
    """The filtered density of the owned particles (the first n_owned) into rho_out; support in h."""
    order, column_start = bin_by_column(particles.x, particles.z, particles.gid, grid)
    n = order.size
    x = np.empty(n)
    z = np.empty(n)
    mass = np.empty(n)
    volume = np.empty(n)
    for k in range(n):
        i = order[k]
        x[k] = particles.x[i]
        z[k] = particles.z[i]
        fluid = particles.kind[i] == FLUID
        mass[k] = particles.mass[i] if fluid else 0.0
        volume[k] = particles.mass[i] / particles.rho[i] if fluid else 0.0
    ranges = candidate_ranges(z, column_start, column_reach(support * h, grid.column_width))
    rho, kind = particles.rho, particles.kind
    if kid == CUBIC:
        _filter(cubic_w, n_owned, rho, kind, order, ranges, x, z, mass, volume, h, rho_out)
    elif kid == WENDLAND:
        _filter(wendland_w, n_owned, rho, kind, order, ranges, x, z, mass, volume, h, rho_out)
    elif kid == QUINTIC:
        _filter(quintic_w, n_owned, rho, kind, order, ranges, x, z, mass, volume, h, rho_out)
    else:
        _filter(gaussian_w, n_owned, rho, kind, order, ranges, x, z, mass, volume, h, rho_out)
