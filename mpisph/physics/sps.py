"""The sub-particle-scale (SPS) stress of the laminar + SPS viscosity (Dalrymple & Rogers 2006).

Per fluid particle, from the velocity gradient over every neighbour b (fluid and boundary, whose
velocity is the wall's, as DualSPHysics' JSphCpu sums it):

    d v_i / d x_j = sum_b V_b (v_b,i - v_a,i) d W_ab / d x_a,j,    S_ij = (dv_i/dx_j + dv_j/dx_i) / 2,
    |S| = sqrt(2 S_ij S_ij),    nu_t = (C_s dx)^2 |S|   (Smagorinsky, C_s = physics.sps_smagorinsky),
    tau_ij / rho = 2 nu_t S_ij - (2/3) (nu_t S_kk + C_I dx^2 |S|^2) delta_ij   (C_I = physics.sps_blin),

the isotropic part being Dalrymple & Rogers' (2/3) k with k = nu_t S_kk as SPHysics and DualSPHysics
take it, and Blin et al.'s (2/3) C_I dx^2 |S|^2. The pair sums (physics/schemes.py) take
sum_b m_b (tau_a / rho_a^2 + tau_b / rho_b^2) . grad_a W_ab, so this returns tau / rho^2; boundary
particles carry none (zeros).

Where this differs from DualSPHysics (JSph.cpp ConfigConstants2, JSphCpu.cpp ComputeSpsTau): it folds
2/3 into its Smagorinsky constant, which makes its deviatoric stress (4/3) nu_t S_ij instead of
2 nu_t S_ij, and takes the filter width as dx / sqrt(2) in 2D; and it computes the strain in the pair
loop and the stress after it, so each pair sum uses the previous one's stress. Here the filter width
is dx and the stress comes from the velocities of the pair sum that uses it, in a pre-pass over
every local particle with the pair sums' own windows (bitwise independent of the decomposition, as
for physics/correction.py; the solver widens the halo by a support).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import CUBIC, QUINTIC, WENDLAND, cubic_g, gaussian_g, quintic_g, wendland_g
from .vector import INNER, VECTOR


@nb.njit(**INNER)
def _gradient_sums(kernel_g, j0, j1, a, s, inv_h, inv_h4):
    """du/dx, du/dz, dw/dx, dw/dz of particle a's sum over candidates j0 .. j1 - 1."""
    xa = s.x[a]
    za = s.z[a]
    ua = s.u[a]
    wa = s.w[a]
    du_dx = 0.0
    du_dz = 0.0
    dw_dx = 0.0
    dw_dz = 0.0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - s.x[b]
        rz = za - s.z[b]
        weight = s.volume[b] * kernel_g(math.sqrt(rx * rx + rz * rz) * inv_h) * inv_h4
        du = (s.u[b] - ua) * weight
        dw = (s.w[b] - wa) * weight
        du_dx += du * rx
        du_dz += du * rz
        dw_dx += dw * rx
        dw_dz += dw * rz
    return du_dx, du_dz, dw_dx, dw_dz


@nb.njit(cache=True, inline="always")
def sps_stress_over_rho(du_dx, du_dz, dw_dx, dw_dz, smagorinsky_length2, blin_length2):
    """(tau_xx, tau_xz, tau_zz) / rho of a velocity gradient; smagorinsky_length2 = (C_s dx)^2,
    blin_length2 = C_I dx^2."""
    s_xz = 0.5 * (du_dz + dw_dx)
    s2 = 2.0 * (du_dx * du_dx + dw_dz * dw_dz + 2.0 * s_xz * s_xz)  # |S|^2
    nu_t = smagorinsky_length2 * math.sqrt(s2)
    isotropic = (2.0 / 3.0) * (nu_t * (du_dx + dw_dz) + blin_length2 * s2)
    return 2.0 * nu_t * du_dx - isotropic, 2.0 * nu_t * s_xz, 2.0 * nu_t * dw_dz - isotropic


@nb.njit(**INNER)
def _stresses(kernel_g, ranges, s, params, out):
    inv_h = 1.0 / params.h
    inv_h4 = inv_h ** 4
    smagorinsky_length2 = (params.sps_smagorinsky * params.dx) ** 2
    blin_length2 = params.sps_blin * params.dx * params.dx
    for a in range(out.shape[1]):
        if s.fluid_count[a] == 0:
            out[0, a], out[1, a], out[2, a] = 0.0, 0.0, 0.0
            continue
        du_dx = 0.0
        du_dz = 0.0
        dw_dx = 0.0
        dw_dz = 0.0
        for k in range(ranges.shape[1]):
            ux, uz, wx, wz = _gradient_sums(kernel_g, ranges[a, k, 0], ranges[a, k, 1], a, s, inv_h, inv_h4)
            du_dx += ux
            du_dz += uz
            dw_dx += wx
            dw_dz += wz
        tau_xx, tau_xz, tau_zz = sps_stress_over_rho(du_dx, du_dz, dw_dx, dw_dz, smagorinsky_length2,
                                                     blin_length2)
        inv_rho = 1.0 / s.rho[a]
        out[0, a], out[1, a], out[2, a] = tau_xx * inv_rho, tau_xz * inv_rho, tau_zz * inv_rho


@nb.njit(**VECTOR)
def sps_stress(prepared, params):
    """tau_xx, tau_xz and tau_zz / rho^2 (the rows) of every sorted particle (the columns) of a prepared pair
    sum (physics/rates.py prepare), zero for boundary particles; each row contiguous, so the pair loop
    loads a neighbour's as a vector."""
    out = np.empty((3, prepared.order.size))
    if params.kid == CUBIC:
        _stresses(cubic_g, prepared.ranges, prepared.sorted, params, out)
    elif params.kid == WENDLAND:
        _stresses(wendland_g, prepared.ranges, prepared.sorted, params, out)
    elif params.kid == QUINTIC:
        _stresses(quintic_g, prepared.ranges, prepared.sorted, params, out)
    else:
        _stresses(gaussian_g, prepared.ranges, prepared.sorted, params, out)
    return out
