"""The pair sums with the low-dissipation levers, each off by default (docs/schemes.md):

- riemann: between fluid particles, Zhang, Hu & Adams's (2017) Riemann-solver WCSPH with its
  low-dissipation limiter instead of Monaghan's artificial viscosity (physics/terms.py has the
  formulas). Between a fluid and a boundary particle the dynamic boundary's pair terms stay: P_a /
  rho_a^2 + P_b / rho_b^2 with the artificial viscosity alpha times the boundary factor, and
  m_b v_ab . grad_a W_ab in the continuity equation (the paper's own walls are dummy particles with
  extrapolated pressures, which mpisph's DBC and mDBC walls are not).
- laminar_sps: Lo & Shao's laminar viscosity nu0 and the SPS stress of Dalrymple & Rogers (2006)
  instead of the artificial viscosity, between every pair (nu0 times the boundary factor between
  fluid and boundary particles, as DualSPHysics' ViscoBoundFactor); the stress from the pre-pass of
  physics/sps.py.
- kernel_correction: Bonet & Lok's renormalised gradient (physics/correction.py). A fluid particle's
  continuity takes L_a grad_a W_ab; its pressure term -sum_b m_b (P_a / rho_a^2 L_a + P_b / rho_b^2 L_b)
  grad_a W_ab, each particle's pressure with its own matrix (with the Riemann solver, each one's share
  of P*), and the dissipation (artificial viscosity, the limited Riemann dissipation) its matrix's
  mean (L_a + L_b) / 2. The pair's forces are equal and opposite, so momentum is conserved, and the
  pressure term is the one whose work matches the corrected continuity equation's compression, so
  the pair sums conserve energy as the uncorrected ones do; the mean (L_a + L_b) / 2 on the pressure
  too conserved momentum but not energy, and a still tank with the recommended flume's kernel blew
  up within 0.4 s. With a boundary b L_a stands for L_b (the wall particle receives no force, and its
  matrix, its support cut by the wall's far side, says nothing of the fluid). The laminar, SPS and
  delta-SPH terms keep the plain gradient; boundary particles' continuity is DBC's, plain. With
  kernel_correction_continuity = false the fluid's continuity keeps the plain gradient too, and the
  correction acts on the momentum equation alone: the density rate is then that of the particles'
  kernel sum, as without the correction (docs/propagation.md: with the corrected continuity the
  flume's water column packs down near the bed over a wave train while its density stays put).

A lever that is off is absent from the compiled loop, not multiplied by zero: its argument is None and
Numba prunes the branch, so each combination of levers is its own loop, compiled when first used.
With every lever off the solver calls physics/rates.py's rates_of_slice, bitwise as before.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .correction import correction_matrices
from .rates import prepare, rates_of_slice, slice_sums
from .sps import sps_stress
from .terms import (artificial_viscosity, corrected_gradient, density_diffusion, laminar_viscosity,
                    riemann_continuity, riemann_dissipation, riemann_limiter, riemann_pressure_parts,
                    signal_velocity, sps_divergence)
from .vector import INNER, VECTOR, float_bits


def uses_pre_pass(params) -> bool:
    """Whether the pair sums need per-particle values of every neighbour's neighbourhood (the SPS stress,
    the correction matrix), so that the halo must reach a support further."""
    return bool(params.laminar_sps or params.kernel_correction)


def pair_sum_function(prepared, params):
    """The slice function of a pair sum (as physics/rates.py rates_of_slice) and the extra arguments it
    takes after out: rates_of_slice and none with every lever off, else scheme_rates_of_slice with the
    limiter (or None), the SPS stress and the correction matrices (each None when off)."""
    if not (params.riemann or uses_pre_pass(params)):
        return rates_of_slice, ()
    riemann = float(params.riemann_limiter) if params.riemann else None
    stress = sps_stress(prepared, params) if params.laminar_sps else None
    correction = correction_matrices(prepared, params) if params.kernel_correction else None
    return scheme_rates_of_slice, (riemann, stress, correction)


def compute_scheme_rates(n_owned, particles, grid, params, shifting, out) -> int:
    """physics/rates.py compute_rates with the levers params switches on (for tests and tools)."""
    prepared = prepare(particles, grid, params)
    function, extra = pair_sum_function(prepared, params)
    return function(0, prepared.order.size, n_owned, prepared, params, shifting, out, *extra)


@nb.njit(nogil=True, **VECTOR)
def scheme_rates_of_slice(first, last, n_owned, prepared, params, shifting, out, riemann, stress, correction):
    """rates_of_slice with the levers: riemann the limiter eta or None, stress the SPS tau / rho^2 of the
    sorted particles (physics/sps.py) or None, correction their L (physics/correction.py) or None. The
    levers go down as arguments of their own: Numba prunes a branch on an argument being None, not on
    an item of a tuple."""
    h = params.h
    factor = params.boundary_viscosity_factor
    # what replaces the artificial viscosity, and where
    alpha_fluid = 0.0 if (riemann is not None or stress is not None) else params.alpha
    alpha_boundary = 0.0 if stress is not None else params.alpha * factor
    coefficients = (h, 1.0 / h, (1.0 / h) ** 4, (params.support * h) ** 2, 0.01 * h * h, alpha_fluid,
                    alpha_boundary, 2.0 * params.delta * h * params.c0,
                    params.rho0 * params.gravity / (params.c0 * params.c0), params.kinematic_viscosity,
                    params.kinematic_viscosity * factor, params.corrected_continuity)
    return slice_sums(scheme_fluid_sums, coefficients, first, last, n_owned, prepared, params, shifting, out,
                      riemann, stress, correction)


@nb.njit(**INNER)
def scheme_fluid_sums(kernel_g, j0, j1, a, s, coefficients, riemann, stress, correction):
    """physics/rates.py fluid_sums with the levers (see the module docstring): a fluid particle a's
    continuity, momentum and largest |mu| over candidates j0 .. j1 - 1. Branches on a lever being None
    are decided when Numba compiles, so the loop holds no branch."""
    (h, inv_h, inv_h4, support2, eta2, alpha_fluid, alpha_boundary, diffusion, hydrostatic_gradient,
     viscosity_fluid, viscosity_boundary, corrected_continuity) = coefficients
    xa = s.x[a]
    za = s.z[a]
    ua = s.u[a]
    wa = s.w[a]
    rhoa = s.rho[a]
    pra = s.p_over_rho2[a]
    pa = pra * rhoa * rhoa
    ca = s.c[a]
    tiny2 = 1e-18 * h * h  # r^2 of a's own candidate, whose pair terms all vanish, is raised to this
    if correction is not None:
        l_xx, l_xz, l_zz = correction[0, a], correction[1, a], correction[2, a]
    if stress is not None:
        tau_xx, tau_xz, tau_zz = stress[0, a], stress[1, a], stress[2, a]
    drho = 0.0
    ax = 0.0
    az = 0.0
    mu_bits = 0
    inside_count = 0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - s.x[b]
        rz = za - s.z[b]
        r2 = rx * rx + rz * rz
        inside = 1 if r2 < support2 else 0
        g = kernel_g(math.sqrt(r2) * inv_h) * inv_h4
        vx = ua - s.u[b]
        vz = wa - s.w[b]
        vdotr = vx * rx + vz * rz
        inv_r2eta = 1.0 / (r2 + eta2)
        fluid_b = s.fluid[b]
        rhob = s.rho[b]
        massb = s.mass[b]
        prb = s.p_over_rho2[b]
        # the pressure term as a's share and b's, and the pair's dissipation
        own = pra
        other = prb
        if riemann is not None:
            inv_r = 1.0 / math.sqrt(max(r2, tiny2))
            compression = -vdotr * inv_r  # U_L - U_R, positive when the pair approaches
            c_bar = 0.5 * (ca + s.c[b])
            riemann_own, riemann_other = riemann_pressure_parts(pra, prb, rhoa, rhob)
            own += fluid_b * (riemann_own - pra)
            other += fluid_b * (riemann_other - prb)
            beta = riemann_limiter(riemann, compression, c_bar)
            dissipation = fluid_b * riemann_dissipation(compression, beta, rhoa, rhob)
        else:
            dissipation = 0.0
        alpha_ab = alpha_fluid * fluid_b + alpha_boundary * (1.0 - fluid_b)
        dissipation += artificial_viscosity(alpha_ab, ca, s.c[b], rhoa, rhob, h, vdotr, inv_r2eta)
        if correction is None:
            gax = g * rx
            gaz = g * rz
            coefficient = own + other + dissipation
            ax -= massb * coefficient * gax
            az -= massb * coefficient * gaz
        else:
            # a's share with L_a, b's with L_b (L_a for a boundary b), the dissipation with their mean
            gax, gaz = corrected_gradient(l_xx, l_xz, l_zz, rx, rz, g)
            gbx, gbz = corrected_gradient(l_xx + fluid_b * (correction[0, b] - l_xx),
                                          l_xz + fluid_b * (correction[1, b] - l_xz),
                                          l_zz + fluid_b * (correction[2, b] - l_zz), rx, rz, g)
            half = 0.5 * dissipation
            ax -= massb * ((own + half) * gax + (other + half) * gbx)
            az -= massb * ((own + half) * gaz + (other + half) * gbz)
        if corrected_continuity:
            continuity = massb * (vx * gax + vz * gaz)
        else:
            continuity = massb * (vx * (g * rx) + vz * (g * rz))
        if riemann is not None:
            e_dot_grad = -(rx * gax + rz * gaz) * inv_r  # e_ab . grad, e_ab = -r_ab / |r_ab| from a to b
            pressure_jump = pa - prb * rhob * rhob
            riemann_rate = riemann_continuity(rhoa, rhob, continuity, s.volume[b], pressure_jump, c_bar,
                                              e_dot_grad)
            continuity += fluid_b * (riemann_rate - continuity)
        diffused = density_diffusion(diffusion, rhoa, rhob, hydrostatic_gradient, rz, r2, g, inv_r2eta)
        drho += continuity + fluid_b * s.volume[b] * diffused
        if stress is not None:
            nu_ab = viscosity_fluid * fluid_b + viscosity_boundary * (1.0 - fluid_b)
            laminar = laminar_viscosity(nu_ab, massb, rhoa, rhob, r2, g, inv_r2eta)
            sps_x, sps_z = sps_divergence(massb, tau_xx + stress[0, b], tau_xz + stress[1, b],
                                          tau_zz + stress[2, b], g * rx, g * rz)
            ax += laminar * vx + sps_x
            az += laminar * vz + sps_z
        mu = float_bits(signal_velocity(h, vdotr, inv_r2eta) * inside)
        mu_bits = mu if mu > mu_bits else mu_bits
        inside_count += inside
    return drho, ax, az, mu_bits, inside_count
