"""The pair sums in gather form: every owned particle sums over its candidates itself.

Particles are binned in the global columns (physics/neighbours.py: columns half a support wide,
each sorted by height) and copied into that order, so that a particle's candidates in each
neighbouring column are one contiguous index range. The inner loop runs over such a range with no
index list and no branch: the support test is a mask folded into the arithmetic (the kernel
itself vanishes from the support on), and so is which pairs interact. Each directed pair is evaluated by the particle that receives it, so nothing is
written to a neighbour and the sums live in scalar registers: LLVM turns the loop into packed
vector instructions. A particle's candidates are the same particles in the same order on any
decomposition (the halo carries whole columns), so its sums, however the vectorised reduction
groups them, are bitwise the same on 1, 2 or 3 ranks and on any number of threads.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba as nb
import numpy as np

from ..state import FLUID
from .eos import equation_of_state
from .kernels import (CUBIC, QUINTIC, WENDLAND, cubic_g, cubic_w, gaussian_g, gaussian_w, quintic_g, quintic_w,
                      wendland_g, wendland_w)
from .terms import (artificial_viscosity, continuity, corrected_gradient, density_diffusion, laminar_viscosity,
                    momentum, pressure_coefficient, riemann_continuity, riemann_dissipation, riemann_limiter,
                    riemann_pressure_parts, shifting_divergence, shifting_gradient, signal_velocity,
                    sps_divergence, xsph_weight)
from .neighbours import bin_by_column, candidate_ranges, column_reach
from .vector import INNER, VECTOR, bits_float, float_bits

# what the pair sums need of the case: kernel id and support (in h), h, the equation of state,
# gravity, the coefficients of the optional terms (0 = off), whether boundary particles take
# their density from the continuity equation (DBC; mDBC sets it from the fluid instead), and the
# low-dissipation levers of physics/schemes.py, all off by default: the Riemann solver and its
# limiter eta, laminar + SPS viscosity (nu0, C_s, C_I and the spacing dx, the SPS filter width) and
# the kernel gradient correction
PairParameters = namedtuple("PairParameters", "kid h support rho0 b_coef gamma c0 gravity alpha "
                                              "boundary_viscosity_factor xsph delta boundary_continuity "
                                              "riemann riemann_limiter laminar_sps kinematic_viscosity "
                                              "sps_smagorinsky sps_blin dx kernel_correction "
                                              "corrected_continuity correction_walls "
                                              "correction_dynamic still_water_level",
                            defaults=(False, 3.0, False, 0.0, 0.12, 0.0066, 0.0, False, True, 0, False, 0.0))
# the outputs, one row per owned particle; shift has 4 columns with shifting and 0 rows without
Rates = namedtuple("Rates", "drho ax az xu xw mu shift")
RATE_NAMES = ("drho", "ax", "az", "xu", "xw", "mu")


def empty_rates(n_owned: int, shifting: bool) -> Rates:
    return Rates(*(np.empty(n_owned) for _ in RATE_NAMES), np.empty((n_owned if shifting else 0, 4)))


@nb.njit(**INNER)
def fluid_sums(kernel_g, j0, j1, a, s, constants, riemann, stress, correction, hydrostatic):
    """A fluid particle a's continuity, momentum and largest |mu| over candidates j0 .. j1 - 1.

    Every candidate interacts with a fluid particle; delta-SPH (diffusion, 0 = off) only between
    fluid particles, and the viscosity between fluid and boundary particles is alpha times the
    boundary factor. Candidates outside the support contribute nothing: the kernel gradient is 0
    there; the particle itself contributes nothing either (r_aa = 0, v_aa = 0). constants are
    pair_constants'. The levers (physics/schemes.py: riemann the limiter eta, stress the SPS
    tau / rho^2 of the sorted particles, correction their L, hydrostatic the share of their P / rho^2
    that keeps the plain gradient under the correction) are None when off; Numba decides each
    branch on a lever being None when it compiles, so the loop holds no branch and a lever that is
    off is absent from it."""
    (h, inv_h, inv_h4, support2, eta2, alpha_fluid, alpha_boundary, diffusion, hydrostatic_gradient,
     viscosity_fluid, viscosity_boundary, corrected_continuity) = constants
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
        if hydrostatic is not None:
            hydrostatic_a = hydrostatic[a]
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
        alpha_ab = alpha_fluid * fluid_b + alpha_boundary * (1.0 - fluid_b)
        dissipation = artificial_viscosity(alpha_ab, ca, s.c[b], rhoa, rhob, h, vdotr, inv_r2eta)
        # the pressure term as a's share and b's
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
            dissipation += fluid_b * riemann_dissipation(compression, beta, rhoa, rhob)
        if correction is None:
            gax = g * rx
            gaz = g * rz
            coefficient = pressure_coefficient(own, other) + dissipation
            ax -= massb * momentum(coefficient, g, rx)
            az -= massb * momentum(coefficient, g, rz)
            continuity_ab = massb * continuity(vdotr, g)
        else:
            # a's share with L_a, b's with L_b (L_a for a boundary b), the dissipation with their mean
            gax, gaz = corrected_gradient(l_xx, l_xz, l_zz, rx, rz, g)
            gbx, gbz = corrected_gradient(l_xx + fluid_b * (correction[0, b] - l_xx),
                                          l_xz + fluid_b * (correction[1, b] - l_xz),
                                          l_zz + fluid_b * (correction[2, b] - l_zz), rx, rz, g)
            half = 0.5 * dissipation
            if hydrostatic is not None:
                # the still water's hydrostatic pressure keeps the plain gradient (physics/correction.py)
                hydrostatic_b = hydrostatic[b]
                own -= hydrostatic_a
                other -= hydrostatic_b
                plain = massb * (hydrostatic_a + hydrostatic_b) * g
                ax -= plain * rx
                az -= plain * rz
            ax -= massb * ((own + half) * gax + (other + half) * gbx)
            az -= massb * ((own + half) * gaz + (other + half) * gbz)
            if corrected_continuity:
                continuity_ab = massb * (vx * gax + vz * gaz)
            else:
                continuity_ab = massb * continuity(vdotr, g)
        if riemann is not None:
            e_dot_grad = -(rx * gax + rz * gaz) * inv_r  # e_ab . grad, e_ab = -r_ab / |r_ab| from a to b
            pressure_jump = pa - prb * rhob * rhob
            riemann_rate = riemann_continuity(rhoa, rhob, continuity_ab, s.volume[b], pressure_jump, c_bar,
                                              e_dot_grad)
            continuity_ab += fluid_b * (riemann_rate - continuity_ab)
        drho += continuity_ab + fluid_b * s.volume[b] * density_diffusion(
            diffusion, rhoa, rhob, hydrostatic_gradient, rz, r2, g, inv_r2eta)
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


@nb.njit(**INNER)
def boundary_sums(kernel_g, j0, j1, a, s, h, inv_h, inv_h4, support2, eta2):
    """A boundary particle a's continuity and largest |mu| over the fluid among candidates j0 .. j1 - 1
    (two boundary particles do not interact)."""
    xa = s.x[a]
    za = s.z[a]
    ua = s.u[a]
    wa = s.w[a]
    drho = 0.0
    mu_bits = 0
    inside_count = 0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - s.x[b]
        rz = za - s.z[b]
        r2 = rx * rx + rz * rz
        inside = s.fluid_count[b] if r2 < support2 else 0
        g = kernel_g(math.sqrt(r2) * inv_h) * inv_h4 * s.fluid[b]
        vdotr = (ua - s.u[b]) * rx + (wa - s.w[b]) * rz
        drho += s.mass[b] * continuity(vdotr, g)
        mu = float_bits(signal_velocity(h, vdotr, 1.0 / (r2 + eta2)) * inside)
        mu_bits = mu if mu > mu_bits else mu_bits
        inside_count += inside
    return drho, mu_bits, inside_count


@nb.njit(**INNER)
def xsph_and_shifting_sums(kernel_g, kernel_w, j0, j1, a, s, h, inv_h, inv_h2, inv_h4, support2, xsph):
    """A fluid particle a's XSPH velocity (eps sum_b m_b / rho_ab v_ba W_ab, fluid b) and shifting
    sums: grad C over fluid b, div r over every b, and the number of boundary b in the support."""
    xa = s.x[a]
    za = s.z[a]
    ua = s.u[a]
    wa = s.w[a]
    rhoa = s.rho[a]
    xu = 0.0
    xw = 0.0
    grad_cx = 0.0
    grad_cz = 0.0
    div_r = 0.0
    boundary_near = 0
    for b in range(np.uint64(j0), np.uint64(j1)):
        rx = xa - s.x[b]
        rz = za - s.z[b]
        r2 = rx * rx + rz * rz
        q = math.sqrt(r2) * inv_h
        g = kernel_g(q) * inv_h4
        fluid_b = s.fluid[b]
        weight = fluid_b * s.mass[b] * xsph_weight(xsph, kernel_w(q), inv_h2, rhoa, s.rho[b])
        xu -= weight * (ua - s.u[b])
        xw -= weight * (wa - s.w[b])
        volume_b = s.volume[b]
        div_r += shifting_divergence(volume_b, r2, g)
        grad_cx += fluid_b * shifting_gradient(volume_b, g, rx)
        grad_cz += fluid_b * shifting_gradient(volume_b, g, rz)
        boundary_near += (1 - s.fluid_count[b]) if r2 < support2 else 0
    return xu, xw, grad_cx, grad_cz, div_r, boundary_near


# the particles' fields in pair order, with what the pair terms need precomputed once per particle:
# fluid 1.0 or 0.0 (a mask), fluid_count 1 or 0, the volume m / rho, P / rho^2 and the sound speed;
# fluid_before[k], the number of fluid particles before the k-th, counts the fluid of any range
SortedParticles = namedtuple("SortedParticles", "x z u w rho mass volume fluid fluid_count p_over_rho2 c "
                                                "fluid_before")


@nb.njit(**VECTOR)
def sorted_copy(particles, order, rho0, b_coef, gamma, c0):
    n = order.size
    x = np.empty(n)
    z = np.empty(n)
    u = np.empty(n)
    w = np.empty(n)
    rho = np.empty(n)
    mass = np.empty(n)
    fluid = np.empty(n)
    fluid_count = np.empty(n, np.int64)
    for k in range(n):
        i = order[k]
        x[k] = particles.x[i]
        z[k] = particles.z[i]
        u[k] = particles.u[i]
        w[k] = particles.w[i]
        rho[k] = particles.rho[i]
        mass[k] = particles.mass[i]
        is_fluid = particles.kind[i] == FLUID
        fluid[k] = 1.0 if is_fluid else 0.0
        fluid_count[k] = 1 if is_fluid else 0
    p = np.empty(n)
    c = np.empty(n)
    equation_of_state(rho, rho0, b_coef, gamma, c0, p, c)
    fluid_before = np.zeros(n + 1, np.int64)
    for k in range(n):
        fluid_before[k + 1] = fluid_before[k] + fluid_count[k]
    return SortedParticles(x, z, u, w, rho, mass, mass / rho, fluid, fluid_count, p / (rho * rho), c,
                           fluid_before)


# What a pair sum needs of the binning, made once before the particles' sums: the binning's order,
# the particles' fields in that order and each particle's windows (physics/neighbours.py).
Prepared = namedtuple("Prepared", "order ranges sorted")


@nb.njit(**VECTOR)
def prepare(particles, grid, params):
    order, column_start = bin_by_column(particles.x, particles.z, particles.gid, grid)
    s = sorted_copy(particles, order, params.rho0, params.b_coef, params.gamma, params.c0)
    ranges = candidate_ranges(s.z, column_start, column_reach(params.support * params.h, grid.column_width))
    return Prepared(order, ranges, s)


@nb.njit(**VECTOR)
def compute_rates(n_owned, particles, grid, params, shifting, out):
    """Rates of the owned particles (the first n_owned) into out (a Rates); returns the number of
    directed interacting pairs they received.

    continuity  d rho_a/dt = sum_b m_b v_ab . grad_a W_ab  (+ delta-SPH diffusion, fluid pairs)
    momentum    d v_a/dt   = -sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2 + Pi_ab) grad_a W_ab + g
    XSPH eps sum_b m_b / rho_ab v_ba W_ab into xu, xw; mu the largest |mu_ab| for the time step.
    Boundary particles get continuity from the fluid only. With shifting, shift[a] of a fluid
    particle holds grad C (columns 0, 1, over fluid neighbours), div r (2, over all neighbours) and
    1.0 in column 3 if any neighbour is a boundary particle.
    """
    prepared = prepare(particles, grid, params)
    return rates_of_slice(0, prepared.order.size, n_owned, prepared, params, shifting, out)


@nb.njit(nogil=True, **VECTOR)
def rates_of_slice(first, last, n_owned, prepared, params, shifting, out):
    """compute_rates for the sorted particles first .. last - 1 alone. Without the GIL: threads may
    take disjoint slices at once (solver/threads.py), and as every particle's sums are its own, the
    bits do not depend on how the particles are shared out."""
    return slice_sums(pair_constants(params, None, None), first, last, n_owned, prepared, params, shifting,
                      out, None, None, None, None)


@nb.njit(**INNER)
def pair_constants(params, riemann, stress):
    """What fluid_sums takes of the case, computed once a pair sum: h, 1/h, 1/h^4, the support and
    eta^2 (0.01 h^2), the artificial viscosity's alpha between fluid particles and between fluid and
    boundary (alpha times the boundary factor), delta-SPH's 2 delta h c0 and its hydrostatic
    gradient rho0 g / c0^2, the laminar viscosity of the same two kinds of pair, and whether the
    corrected gradient enters the continuity equation. The Riemann solver's dissipation replaces
    the artificial viscosity between fluid particles, the laminar and SPS viscosity replaces it
    everywhere."""
    h = params.h
    inv_h = 1.0 / h
    inv_h2 = inv_h * inv_h
    factor = params.boundary_viscosity_factor
    alpha_fluid = 0.0 if (riemann is not None or stress is not None) else params.alpha
    alpha_boundary = 0.0 if stress is not None else params.alpha * factor
    return (h, inv_h, inv_h2 * inv_h2, (params.support * h) ** 2, 0.01 * h * h, alpha_fluid, alpha_boundary,
            2.0 * params.delta * h * params.c0, params.rho0 * params.gravity / (params.c0 * params.c0),
            params.kinematic_viscosity, params.kinematic_viscosity * factor, params.corrected_continuity)


@nb.njit(**INNER)
def slice_sums(constants, first, last, n_owned, prepared, params, shifting, out, riemann, stress, correction,
               hydrostatic):
    """The pair sums of the sorted particles first .. last - 1, with the levers riemann, stress,
    correction and hydrostatic (None when off; physics/schemes.py). Each kernel has its own copy of
    the loops (the kernel is an argument of the inlined sums), so no kernel's branches sit in the loop
    of another."""
    order = prepared.order
    ranges = prepared.ranges
    s = prepared.sorted
    kid = params.kid
    if kid == CUBIC:
        return _traverse(constants, cubic_g, cubic_w, first, last, n_owned, order, ranges, s,
                         params, shifting, out, riemann, stress, correction, hydrostatic)
    if kid == WENDLAND:
        return _traverse(constants, wendland_g, wendland_w, first, last, n_owned, order, ranges,
                         s, params, shifting, out, riemann, stress, correction, hydrostatic)
    if kid == QUINTIC:
        return _traverse(constants, quintic_g, quintic_w, first, last, n_owned, order, ranges,
                         s, params, shifting, out, riemann, stress, correction, hydrostatic)
    return _traverse(constants, gaussian_g, gaussian_w, first, last, n_owned, order, ranges, s,
                     params, shifting, out, riemann, stress, correction, hydrostatic)


@nb.njit(**INNER)
def _traverse(constants, kernel_g, kernel_w, first, last, n_owned, order, ranges, s, params,
              shifting, out, riemann, stress, correction, hydrostatic):
    optional = shifting or params.xsph > 0.0
    h, inv_h, inv_h4, support2, eta2 = constants[0], constants[1], constants[2], constants[3], constants[4]
    pairs = 0
    for a in range(first, last):
        i = order[a]
        if i >= n_owned:
            continue
        drho = 0.0
        ax = 0.0
        az = 0.0
        mu_bits = 0
        received = 0
        is_fluid = s.fluid_count[a] == 1
        for k in range(ranges.shape[1]):
            j0 = ranges[a, k, 0]
            j1 = ranges[a, k, 1]
            if is_fluid:
                d, fx, fz, m, count = fluid_sums(kernel_g, j0, j1, a, s, constants, riemann, stress, correction,
                                                  hydrostatic)
                ax += fx
                az += fz
            elif params.boundary_continuity and s.fluid_before[j1] > s.fluid_before[j0]:  # else no fluid near
                d, m, count = boundary_sums(kernel_g, j0, j1, a, s, h, inv_h, inv_h4, support2, eta2)
            else:
                continue
            drho += d
            mu_bits = max(mu_bits, m)
            received += count
        out.drho[i] = drho
        out.ax[i] = ax
        out.az[i] = az - params.gravity if is_fluid else 0.0
        out.mu[i] = bits_float(mu_bits)
        pairs += received - 1 if is_fluid else received  # a fluid particle is inside its own support
        # guarded here, not returned from early inside: an early return in the inlined body keeps Numba
        # from pruning the reference counts of every array of s and out, on every particle
        if optional:
            optional_sums(kernel_g, kernel_w, a, i, is_fluid, ranges, s, params, shifting, out)
        else:
            out.xu[i] = 0.0
            out.xw[i] = 0.0
    return pairs


@nb.njit(**INNER)
def optional_sums(kernel_g, kernel_w, a, i, is_fluid, ranges, s, params, shifting, out):
    """Sorted particle a's (owned particle i's) XSPH velocity and shifting sums into out (XSPH, shifting
    or both on)."""
    h = params.h
    inv_h = 1.0 / h
    inv_h2 = inv_h * inv_h
    inv_h4 = inv_h2 * inv_h2
    support2 = (params.support * h) ** 2
    xu = 0.0
    xw = 0.0
    grad_cx = 0.0
    grad_cz = 0.0
    div_r = 0.0
    near = 0
    if is_fluid:
        for k in range(ranges.shape[1]):
            u, w, gcx, gcz, divr, boundary_near = xsph_and_shifting_sums(
                kernel_g, kernel_w, ranges[a, k, 0], ranges[a, k, 1], a, s, h, inv_h, inv_h2, inv_h4,
                support2, params.xsph)
            xu += u
            xw += w
            grad_cx += gcx
            grad_cz += gcz
            div_r += divr
            near += boundary_near
    out.xu[i] = xu
    out.xw[i] = xw
    if shifting:
        out.shift[i, 0] = grad_cx
        out.shift[i, 1] = grad_cz
        out.shift[i, 2] = div_r
        out.shift[i, 3] = 1.0 if near > 0 else 0.0
