"""Modified dynamic boundary conditions (mDBC; English et al. 2022, Comp. Part. Mech.), as
DualSPHysics implements them (JSphCpu_mdbc.cpp): a boundary particle's density and velocity from
the fluid around its ghost node, its mirror image through the boundary interface.

At the ghost node g the fluid's density and its gradient solve the first-order corrected system
(Liu & Liu 2006), summed over the fluid particles j within the kernel support of g:

    A_g [rho_g, d rho/dx, d rho/dz]^T = b_g,    V_j = m_j / rho_j,   (x_gj, z_gj) = r_j - r_g,
    A_g = sum_j V_j [[W, x_gj W, z_gj W], [W_x, x_gj W_x, z_gj W_x], [W_z, x_gj W_z, z_gj W_z]],
    b_g = sum_j m_j [W, W_x, W_z],

W = W(|r_g - r_j|, h) and (W_x, W_z) its gradient with respect to the ghost node's position,
(r_g - r_j) g(q) / h^4, as DualSPHysics' frx = fac * (gpos.x - pos.x). With the separations taken
r_j - r_g the solution is the gradient itself (DualSPHysics' SlipMode 1 sums r_g - r_j and negates it).
The boundary particle b then takes one of three branches:
- FIRST_ORDER where |det A_g| >= determinant_limit: rho_b = rho_g + (r_b - r_g) . grad rho_g.
  det A_g is dimensionless (its rows scale as 1, 1/L, 1/L and its columns as 1, L, L) and 1 for a
  full kernel support, so DualSPHysics' absolute 1e-3 means the same at any dx or in any units;
- SHEPARD where the ghost node has fluid but too little or too one-sided for that:
  rho_b = sum_j m_j W / sum_j V_j W;
- NO_FLUID where it has none: rho_b = rho0.
The ghost node's velocity is the Shepard mean v_g = sum_j V_j v_j W / sum_j V_j W (zeroth order, as
DualSPHysics), and the boundary particle's velocity follows the velocity mode, with v_wall the
particle's prescribed velocity (zero, or the paddle's) and n the interface's unit normal:
- ORIGINAL:  v_b = v_wall (DualSPHysics' SlipMode 1, "DBC vel=0");
- NO_SLIP:   v_b = 2 v_wall - v_g, so the mean of v_b and v_g on the interface is v_wall;
- FREE_SLIP: v_b = v_g - 2 ((v_g - v_wall) . n) n, the relative velocity mirrored in the wall:
  its tangential part kept, its normal part reversed, so on the interface the fluid neither
  enters the wall nor feels a shear.
With no fluid at all the particle keeps v_wall in every mode (DualSPHysics' mDBC2 does so for a
ghost node out of the water).

The HYDROSTATIC density mode is DualSPHysics 5.4's mDBC2 (InteractionMdbc2CorrectionT2) with the
Tait equation: rho_g alone (no gradient) from the system where |det A_g| >= the limit and the
system is well conditioned (dx^2 ||A_g||_inf ||A_g^-1||_inf <= 50), else the Shepard value,
floored at rho0 where sum_j V_j W < 0.1; then the ghost node's pressure is carried to the particle
along the normal, p_b = p(rho_g) + rho0 (g . n) ((r_b - r_g) . n), and rho_b = p^-1(p_b). On a bed
that adds rho0 g times the particle's distance below its ghost node, whatever the fluid's density
gradient: bounded where a thin film over the beach leaves the gradient undetermined. The wall's
own acceleration (DualSPHysics' motace, the paddle's) is left out. DualSPHysics does not floor the mDBC density at rho0 (its DBC floor
acts on the integrated density it then overwrites); floor_at_rho0 applies physics/boundary.py's.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba as nb
import numpy as np

from ..state import FLUID
from .boundary import floor_density
from .kernels import kernel_g, kernel_w
from .neighbours import bin_by_column, column_reach, window

ORIGINAL, NO_SLIP, FREE_SLIP = 0, 1, 2
VELOCITY_MODES = {"original": ORIGINAL, "no_slip": NO_SLIP, "free_slip": FREE_SLIP}
# the three branches of the density, the rows of the count mdbc_correction returns
FIRST_ORDER, SHEPARD, NO_FLUID = 0, 1, 2
BRANCH_NAMES = ("first_order", "shepard", "no_fluid")
NOT_BOUNDARY = -1  # the branch of an owned fluid particle, which mDBC leaves alone
# DualSPHysics' determlimit: |det A_g| below it falls back to the Shepard value (1e+3 forces it)
DETERMINANT_LIMIT = 1e-3
# how rho_b follows from the ghost node (see the module docstring)
GRADIENT, HYDROSTATIC = 0, 1
DENSITY_MODES = {"gradient": GRADIENT, "hydrostatic": HYDROSTATIC}
# mDBC2's limits: the scaled condition number above which A_g is ill conditioned, and the kernel
# sum sum_j V_j W below which the ghost node counts as barely wet
CONDITION_LIMIT = 50.0
WET_LIMIT = 0.1

# what the correction needs of the case: kernel id, h and support (in h), rho0, the velocity mode
# (VELOCITY_MODES), the determinant limit, whether rho_b is floored at rho0, the density mode
# (DENSITY_MODES) and, for HYDROSTATIC, gravity, the Tait B and gamma and the particle spacing
MdbcParameters = namedtuple("MdbcParameters", "kid h support rho0 velocity_mode determinant_limit "
                                              "floor_at_rho0 density_mode gravity b_coef gamma dx")
# per owned particle (rows up to n_owned; fluid rows: ghost_x, ghost_z and the normal unused):
# the ghost node's position, the interface's unit normal and the prescribed (wall) velocity
GhostNodes = namedtuple("GhostNodes", "x z normal_x normal_z wall_u wall_w")
# the outputs, one row per owned particle: the boundary particle's density and velocity, the
# ghost node's Shepard velocity and the branch taken (fluid rows: their own rho, u, w, branch -1)
MdbcResult = namedtuple("MdbcResult", "rho u w ghost_u ghost_w branch")

# the layout of the sums at one ghost node: A_g row by row, b_g, then sum V_j W u_j and V_j W w_j
_A = 0
_B = 9
_VELOCITY = 12
_SUMS = 14


def mdbc_parameters(kid: int, h: float, support: float, rho0: float, velocity_mode: str,
                    determinant_limit: float = DETERMINANT_LIMIT, floor_at_rho0: bool = False,
                    density_mode: str = "gradient", gravity: float = 9.81, b_coef: float = 1.0,
                    gamma: float = 7.0, dx: float = 1.0):
    if velocity_mode not in VELOCITY_MODES:
        raise ValueError(f"unknown mDBC velocity mode {velocity_mode!r}: one of {', '.join(VELOCITY_MODES)}")
    if density_mode not in DENSITY_MODES:
        raise ValueError(f"unknown mDBC density mode {density_mode!r}: one of {', '.join(DENSITY_MODES)}")
    return MdbcParameters(kid, h, support, rho0, VELOCITY_MODES[velocity_mode], determinant_limit,
                          floor_at_rho0, DENSITY_MODES[density_mode], gravity, b_coef, gamma, dx)


def ghost_nodes(x, z, geometry, wall_u, wall_w) -> GhostNodes:
    """The ghost nodes of particles at (x, z) with their state.BoundaryGeometry, which holds the
    offsets: a paddle particle's ghost node moves with it."""
    return GhostNodes(x + geometry.ghost_dx, z + geometry.ghost_dz, geometry.normal_x, geometry.normal_z,
                      wall_u, wall_w)


def empty_result(n_owned: int) -> MdbcResult:
    return MdbcResult(*(np.empty(n_owned) for _ in range(5)), np.empty(n_owned, np.int8))


@nb.njit(cache=True)
def _ghost_sums(xg, zg, particles, order, sorted_z, column_start, reach, grid, kid, h, support, sums):
    """A_g, b_g and the velocity sums at the ghost node (xg, zg) into sums, over the fluid in the
    columns around its own, each within that column's reach in z (physics/neighbours.py); columns
    off this rank's grid hold none. Columns in order, particles in the binning's order: the same
    additions on any rank."""
    sums[:] = 0.0
    x = particles.x
    z = particles.z
    inv_h = 1.0 / h
    inv_h2 = inv_h * inv_h
    inv_h4 = inv_h2 * inv_h2
    support2 = (support * h) ** 2
    half = (reach.size - 1) // 2
    cx = math.floor((xg - grid.x_origin) / grid.column_width) - grid.col_lo
    for k in range(reach.size):
        col = cx + k - half
        if col < 0 or col >= grid.ncols:
            continue
        j0, j1 = window(sorted_z, column_start[col], column_start[col + 1], zg - reach[k], zg + reach[k])
        for kk in range(j0, j1):
            j = order[kk]
            if particles.kind[j] != FLUID:
                continue
            sx = x[j] - xg
            sz = z[j] - zg
            r2 = sx * sx + sz * sz
            if r2 >= support2:
                continue
            q = math.sqrt(r2) * inv_h
            w = kernel_w(kid, q) * inv_h2
            g = kernel_g(kid, q) * inv_h4
            wx = -sx * g
            wz = -sz * g
            m = particles.mass[j]
            vol = m / particles.rho[j]
            for row_k, value in ((0, w), (1, wx), (2, wz)):
                sums[_A + 3 * row_k] += vol * value
                sums[_A + 3 * row_k + 1] += vol * sx * value
                sums[_A + 3 * row_k + 2] += vol * sz * value
                sums[_B + row_k] += m * value
            sums[_VELOCITY] += vol * w * particles.u[j]
            sums[_VELOCITY + 1] += vol * w * particles.w[j]


@nb.njit(cache=True)
def _first_order(sums):
    """det A_g and, by Cramer's rule, (rho_g, d rho/dx, d rho/dz) (zeros when det is 0)."""
    a00, a01, a02 = sums[_A], sums[_A + 1], sums[_A + 2]
    a10, a11, a12 = sums[_A + 3], sums[_A + 4], sums[_A + 5]
    a20, a21, a22 = sums[_A + 6], sums[_A + 7], sums[_A + 8]
    b0, b1, b2 = sums[_B], sums[_B + 1], sums[_B + 2]
    c0 = a11 * a22 - a12 * a21
    c1 = a10 * a22 - a12 * a20
    c2 = a10 * a21 - a11 * a20
    det = a00 * c0 - a01 * c1 + a02 * c2
    if det == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    rho_g = (b0 * c0 - a01 * (b1 * a22 - a12 * b2) + a02 * (b1 * a21 - a11 * b2)) / det
    grad_x = (a00 * (b1 * a22 - a12 * b2) - b0 * c1 + a02 * (a10 * b2 - b1 * a20)) / det
    grad_z = (a00 * (a11 * b2 - b1 * a21) - a01 * (a10 * b2 - b1 * a20) + b0 * c2) / det
    return det, rho_g, grad_x, grad_z


@nb.njit(cache=True)
def _scaled_condition(sums, det, dx):
    """dx^2 ||A_g||_inf ||A_g^-1||_inf, mDBC2's test of a well-conditioned A_g (det != 0); the
    inverse's rows are the cofactors' columns over det."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = sums[_A:_A + 9]
    norm = max(abs(a0) + abs(a1) + abs(a2), abs(a3) + abs(a4) + abs(a5), abs(a6) + abs(a7) + abs(a8))
    inverse_norm = max(abs(a4 * a8 - a5 * a7) + abs(a2 * a7 - a1 * a8) + abs(a1 * a5 - a2 * a4),
                       abs(a5 * a6 - a3 * a8) + abs(a0 * a8 - a2 * a6) + abs(a2 * a3 - a0 * a5),
                       abs(a3 * a7 - a4 * a6) + abs(a1 * a6 - a0 * a7) + abs(a0 * a4 - a1 * a3)) / abs(det)
    return dx * dx * norm * inverse_norm


@nb.njit(cache=True)
def _hydrostatic_density(sums, det, rho_g, offset_x, offset_z, normal_x, normal_z, params):
    """HYDROSTATIC: rho_b and its branch from the ghost node's sums (offset = r_b - r_g)."""
    shepard_sum = sums[_A]
    if shepard_sum <= 0.0:
        return params.rho0, NO_FLUID
    shepard = sums[_B] / shepard_sum
    if shepard_sum < WET_LIMIT:
        rho_ghost, branch = max(params.rho0, shepard), SHEPARD
    elif abs(det) >= params.determinant_limit and _scaled_condition(sums, det, params.dx) <= CONDITION_LIMIT:
        rho_ghost, branch = rho_g, FIRST_ORDER
    else:
        rho_ghost, branch = shepard, SHEPARD
    p_ghost = params.b_coef * ((rho_ghost / params.rho0) ** params.gamma - 1.0)
    along_normal = offset_x * normal_x + offset_z * normal_z
    p_b = p_ghost + params.rho0 * (-params.gravity * normal_z) * along_normal
    return params.rho0 * max(1.0 + p_b / params.b_coef, 0.0) ** (1.0 / params.gamma), branch


@nb.njit(cache=True)
def boundary_velocity(mode, ghost_u, ghost_w, wall_u, wall_w, normal_x, normal_z):
    """v_b of the velocity mode (ORIGINAL, NO_SLIP, FREE_SLIP) from v_g, v_wall and the normal."""
    if mode == NO_SLIP:
        return 2.0 * wall_u - ghost_u, 2.0 * wall_w - ghost_w
    if mode == FREE_SLIP:
        towards_wall = (ghost_u - wall_u) * normal_x + (ghost_w - wall_w) * normal_z
        return ghost_u - 2.0 * towards_wall * normal_x, ghost_w - 2.0 * towards_wall * normal_z
    return wall_u, wall_w


@nb.njit(cache=True)
def mdbc_correction_binned(n_owned, particles, order, column_start, nodes, grid, params, out):
    """mDBC's density and velocity of the owned boundary particles (the first n_owned) into out (an
    MdbcResult), from all the local fluid (owned and ghost copies), binned by bin_by_column on grid.

    Returns the count of boundary particles that took each branch (FIRST_ORDER, SHEPARD, NO_FLUID).
    """
    counts = np.zeros(3, np.int64)
    sums = np.empty(_SUMS)
    sorted_z = particles.z[order]
    reach = column_reach(params.support * params.h, grid.column_width)
    for b in range(n_owned):
        if particles.kind[b] == FLUID:
            out.rho[b] = particles.rho[b]
            out.u[b] = particles.u[b]
            out.w[b] = particles.w[b]
            out.ghost_u[b] = 0.0
            out.ghost_w[b] = 0.0
            out.branch[b] = NOT_BOUNDARY
            continue
        xg = nodes.x[b]
        zg = nodes.z[b]
        _ghost_sums(xg, zg, particles, order, sorted_z, column_start, reach, grid, params.kid, params.h,
                    params.support, sums)
        det, rho_g, grad_x, grad_z = _first_order(sums)
        shepard_sum = sums[_A]
        if params.density_mode == HYDROSTATIC:
            rho_b, branch = _hydrostatic_density(sums, det, rho_g, particles.x[b] - xg, particles.z[b] - zg,
                                                 nodes.normal_x[b], nodes.normal_z[b], params)
        elif abs(det) >= params.determinant_limit:
            branch = FIRST_ORDER
            rho_b = rho_g + (particles.x[b] - xg) * grad_x + (particles.z[b] - zg) * grad_z
        elif shepard_sum > 0.0:
            branch = SHEPARD
            rho_b = sums[_B] / shepard_sum
        else:
            branch = NO_FLUID
            rho_b = params.rho0
        out.rho[b] = floor_density(rho_b, params.rho0) if params.floor_at_rho0 else rho_b
        out.branch[b] = branch
        counts[branch] += 1
        if branch == NO_FLUID:
            out.ghost_u[b] = 0.0
            out.ghost_w[b] = 0.0
            out.u[b] = nodes.wall_u[b]
            out.w[b] = nodes.wall_w[b]
            continue
        ghost_u = sums[_VELOCITY] / shepard_sum
        ghost_w = sums[_VELOCITY + 1] / shepard_sum
        out.ghost_u[b] = ghost_u
        out.ghost_w[b] = ghost_w
        out.u[b], out.w[b] = boundary_velocity(params.velocity_mode, ghost_u, ghost_w, nodes.wall_u[b],
                                               nodes.wall_w[b], nodes.normal_x[b], nodes.normal_z[b])
    return counts


@nb.njit(cache=True)
def mdbc_correction(n_owned, particles, nodes, grid, params, out):
    """mdbc_correction_binned after binning the local particles (a state.Particles, owned first)."""
    order, column_start = bin_by_column(particles.x, particles.z, particles.gid, grid)
    return mdbc_correction_binned(n_owned, particles, order, column_start, nodes, grid, params, out)
