"""Kernel gradient correction (Bonet & Lok 1999): the renormalisation matrix of every fluid particle.

    A_a = sum_b V_b (r_b - r_a) (x) grad_a W_ab = -sum_b V_b g r_ab (x) r_ab,    L_a = A_a^(-1),

over every neighbour b, fluid and boundary, with the volumes V_b = m_b / rho_b that the pair sums use.
A is symmetric, so L is, and the corrected gradient L_a grad_a W_ab makes sum_b V_b (f_b - f_a)
L_a grad_a W_ab the exact gradient of any linear field f, whatever the particle arrangement.

Where it applies: only where the support is full, the kernel sum sum_b V_b W_ab (a itself included)
at least FULL_SUPPORT = 0.9. The pair sums' pressure term is the symmetric one, consistent only where
sum_b V_b grad_a W_ab vanishes; on the free surface's top row, where the kernel sum is 0.72 to 0.77
and A about diag(0.75, 0.5), L would amplify its error along with the gradient. DualSPHysics applies
its corrected pressure gradient only above 0.95 (JSphCpu.cpp, the advanced shifting's ncpress); 0.9
because disorder lowers the sum too: a square lattice jittered by up to 0.1 dx already has interior
kernel sums down to 0.93 with the cubic spline at h = 1.3 dx (0.90 at 0.15 dx). And only where
det A is at least DETERMINANT_LIMIT = 0.25, a guard against a near-singular A (a support lined up in
one direction): a full support has det A near 1 (1.009 for the cubic spline at h = 1.3 dx, 0.976 for
Wendland C2 at h = 1.67 dx on the square lattice; 0.75 to 0.9 on the row below the surface).
Elsewhere, and for boundary particles (the pair sums use only the fluid particles' L), L is the
identity. Beside the dynamic boundaries the kernel sum is about 1.4 (a staggered wall holds twice the
particles its volumes account for) and L about 0.7 I: the correction undoes that overweight too.
Beside a vertical wall that L changes across the support while the pressure grows downwards, and the
pressure term's P grad L has a curl that drives a circulation down the wall (docs/schemes.md);
physics.kernel_correction_walls = "beds" keeps L = I where the boundary in the support lies more
beside the particle than below or above it, "none" wherever a boundary particle is in it;
physics.kernel_correction_pressure = "dynamic" keeps the correction everywhere but leaves the still
water's hydrostatic pressure with the plain gradient (hydrostatic_shares), so that L multiplies only
what is left of the pressure.

This is a pre-pass of the pair sums (physics/schemes.py): every local particle's matrix from its own
windows, in their order, so a ghost's matrix is bitwise its owner's as long as the halo holds the
ghost's whole neighbourhood (the solver widens it by a support).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import (CUBIC, QUINTIC, WENDLAND, cubic_g, cubic_w, gaussian_g, gaussian_w, quintic_g,
                      quintic_w, wendland_g, wendland_w)
from .vector import INNER, VECTOR

FULL_SUPPORT = 0.9
DETERMINANT_LIMIT = 0.25
# physics.kernel_correction_walls: beside which boundaries L applies (the boundary particles in a
# support lie more beside the particle than below or above it: a vertical wall)
WALLS_ALL, WALLS_BEDS, WALLS_NONE = 0, 1, 2
CORRECTION_WALLS = {"all": WALLS_ALL, "beds": WALLS_BEDS, "none": WALLS_NONE}


@nb.njit(**INNER)
def _moments(kernel_g, kernel_w, j0, j1, a, s, inv_h, inv_h2, inv_h4):
    """-sum_b V_b g r_ab (x) r_ab over candidates j0 .. j1 - 1 (its xx, xz and zz entries) and the kernel
    sum sum_b V_b W_ab."""
    xa = s.x[a]
    za = s.z[a]
    a_xx = 0.0
    a_xz = 0.0
    a_zz = 0.0
    kernel_sum = 0.0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - s.x[b]
        rz = za - s.z[b]
        q = math.sqrt(rx * rx + rz * rz) * inv_h
        volume = s.volume[b]
        weight = volume * kernel_g(q) * inv_h4
        a_xx -= weight * rx * rx
        a_xz -= weight * rx * rz
        a_zz -= weight * rz * rz
        kernel_sum += volume * kernel_w(q) * inv_h2
    return a_xx, a_xz, a_zz, kernel_sum


@nb.njit(**INNER)
def _boundary_moments(kernel_w, j0, j1, a, s, inv_h, inv_h2):
    """Over the boundary particles among candidates j0 .. j1 - 1: the kernel sum and the first moment
    sum_b V_b W_ab (r_b - r_a), which points to where the boundary lies. A pass of its own so that the
    correction beside every boundary, the default, costs what it did."""
    xa = s.x[a]
    za = s.z[a]
    boundary_sum = 0.0
    moment_x = 0.0
    moment_z = 0.0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - s.x[b]
        rz = za - s.z[b]
        q = math.sqrt(rx * rx + rz * rz) * inv_h
        value = s.volume[b] * kernel_w(q) * inv_h2 * (1.0 - s.fluid[b])
        boundary_sum += value
        moment_x -= value * rx
        moment_z -= value * rz
    return boundary_sum, moment_x, moment_z


@nb.njit(cache=True, inline="always")
def inverse_or_identity(a_xx, a_xz, a_zz, kernel_sum):
    """(L_xx, L_xz, L_zz) of L = A^(-1) for the symmetric A; the identity where the support is not full
    (kernel_sum < FULL_SUPPORT) or det A < DETERMINANT_LIMIT."""
    determinant = a_xx * a_zz - a_xz * a_xz
    if kernel_sum < FULL_SUPPORT or determinant < DETERMINANT_LIMIT:
        return 1.0, 0.0, 1.0
    return a_zz / determinant, -a_xz / determinant, a_xx / determinant


@nb.njit(**INNER)
def _matrices(kernel_g, kernel_w, ranges, s, h, walls, out):
    inv_h = 1.0 / h
    inv_h2 = inv_h * inv_h
    inv_h4 = inv_h2 * inv_h2
    for a in range(out.shape[1]):
        if s.fluid_count[a] == 0:
            out[0, a], out[1, a], out[2, a] = 1.0, 0.0, 1.0
            continue
        a_xx = 0.0
        a_xz = 0.0
        a_zz = 0.0
        kernel_sum = 0.0
        for k in range(ranges.shape[1]):
            m_xx, m_xz, m_zz, m_w = _moments(kernel_g, kernel_w, ranges[a, k, 0], ranges[a, k, 1], a, s,
                                             inv_h, inv_h2, inv_h4)
            a_xx += m_xx
            a_xz += m_xz
            a_zz += m_zz
            kernel_sum += m_w
        if walls != WALLS_ALL:
            boundary_sum = 0.0
            moment_x = 0.0
            moment_z = 0.0
            for k in range(ranges.shape[1]):
                m_b, m_x, m_z = _boundary_moments(kernel_w, ranges[a, k, 0], ranges[a, k, 1], a, s, inv_h, inv_h2)
                boundary_sum += m_b
                moment_x += m_x
                moment_z += m_z
            # "beds": a boundary more beside the particle than below or above it is a vertical wall
            if boundary_sum > 0.0 and (walls == WALLS_NONE or abs(moment_x) > abs(moment_z)):
                out[0, a], out[1, a], out[2, a] = 1.0, 0.0, 1.0
                continue
        out[0, a], out[1, a], out[2, a] = inverse_or_identity(a_xx, a_xz, a_zz, kernel_sum)


@nb.njit(**VECTOR)
def correction_matrices(prepared, params):
    """L_xx, L_xz and L_zz (the rows) of every sorted particle (the columns) of a prepared pair sum
    (physics/rates.py prepare): each row contiguous, so the pair loop loads a neighbour's as a vector."""
    s = prepared.sorted
    out = np.empty((3, prepared.order.size))
    if params.kid == CUBIC:
        _matrices(cubic_g, cubic_w, prepared.ranges, s, params.h, params.correction_walls, out)
    elif params.kid == WENDLAND:
        _matrices(wendland_g, wendland_w, prepared.ranges, s, params.h, params.correction_walls, out)
    elif params.kid == QUINTIC:
        _matrices(quintic_g, quintic_w, prepared.ranges, s, params.h, params.correction_walls, out)
    else:
        _matrices(gaussian_g, gaussian_w, prepared.ranges, s, params.h, params.correction_walls, out)
    return out


@nb.njit(**VECTOR)
def hydrostatic_shares(prepared, params):
    """P_h / rho^2 of every sorted particle for the still water's hydrostatic pressure P_h = rho0 g
    (d - z), d the case's water depth: the share of the pressure that keeps the plain gradient when the
    correction acts on the rest alone (physics.kernel_correction_pressure = "dynamic")."""
    s = prepared.sorted
    rho0_g = params.rho0 * params.gravity
    out = np.empty(prepared.order.size)
    for a in range(out.size):
        out[a] = rho0_g * (params.still_water_level - s.z[a]) / (s.rho[a] * s.rho[a])
    return out
