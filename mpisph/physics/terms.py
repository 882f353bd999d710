"""The pair terms of weakly compressible SPH, one small function each, inlined into the pair loop.

Notation: a receives, b is the neighbour; r_ab = r_a - r_b, v_ab = v_a - v_b, and the kernel
gradient is grad_a W_ab = r_ab g with g = (dW/dq) / (q h^4) (physics/kernels.py). inv_r2eta =
1 / (r_ab^2 + eta^2), eta^2 = 0.01 h^2. Formulas as in SPHysics (Gomez-Gesteira et al. 2012) and
DualSPHysics (Dominguez et al. 2022); docs/reference.md has them with their sources.
"""

from __future__ import annotations

import numba as nb

from .eos import FASTMATH

TERM = {"cache": True, "fastmath": FASTMATH, "inline": "always"}


@nb.njit(**TERM)
def continuity(vdotr, g):
    """v_ab . grad_a W_ab: d rho_a/dt = sum_b m_b v_ab . grad_a W_ab (continuity, SPHysics)."""
    return vdotr * g


@nb.njit(**TERM)
def density_diffusion(diffusion, rho_a, rho_b, hydrostatic_gradient, rz, r2, g, inv_r2eta):
    """Molteni & Colagrossi's (2009) delta-SPH term without its hydrostatic part (Antuono et al. 2012):
    d rho_a/dt += delta h c0 sum_b psi_ab . grad_a W_ab V_b, psi_ab = 2 (rho_b - rho_a - rho0 g z_ab / c0^2)
    r_ba / (r_ab^2 + eta^2). This returns psi_ab . grad_a W_ab times delta h c0 (diffusion = 2 delta h c0,
    hydrostatic_gradient = rho0 g / c0^2); the rate of a is V_b times it, of b -V_a times it."""
    return diffusion * ((rho_b - rho_a) - hydrostatic_gradient * rz) * (-r2 * g) * inv_r2eta


@nb.njit(**TERM)
def pressure_coefficient(p_over_rho2_a, p_over_rho2_b):
    """P_a / rho_a^2 + P_b / rho_b^2, the symmetric pressure gradient of Monaghan (1992)."""
    return p_over_rho2_a + p_over_rho2_b


@nb.njit(**TERM)
def artificial_viscosity(alpha_ab, c_a, c_b, rho_a, rho_b, h, vdotr, inv_r2eta):
    """Monaghan's (1992) Pi_ab = -alpha c_ab mu_ab / rho_ab for approaching pairs (v_ab . r_ab < 0),
    0 otherwise; mu_ab = h v_ab . r_ab / (r_ab^2 + eta^2), c_ab and rho_ab the pair means. The
    approach test is min(v.r, 0), not a branch that half the pairs take at random."""
    approach = h * min(vdotr, 0.0) * inv_r2eta
    return -(alpha_ab * (c_a + c_b) * approach / (rho_a + rho_b))


@nb.njit(**TERM)
def momentum(pair_coefficient, g, r_component):
    """(P_a/rho_a^2 + P_b/rho_b^2 + Pi_ab) grad_a W_ab along one axis: d v_a/dt = -sum_b m_b times it + g."""
    return pair_coefficient * g * r_component


@nb.njit(**TERM)
def signal_velocity(h, vdotr, inv_r2eta):
    """|mu_ab| = |h v_ab . r_ab / (r_ab^2 + eta^2)|, whose largest value over b enters the
    Monaghan & Kos (1999) time step h / (c_a + max_b |mu_ab|)."""
    return abs(h * vdotr * inv_r2eta)


@nb.njit(**TERM)
def xsph_weight(xsph, w, inv_h2, rho_a, rho_b):
    """eps W_ab / rho_ab: XSPH (Monaghan 1989) moves a with v_a + eps sum_b m_b / rho_ab v_ba W_ab."""
    return xsph * w * inv_h2 / (0.5 * (rho_a + rho_b))


@nb.njit(**TERM)
def shifting_divergence(volume_b, r2, g):
    """-V_b r_ab . grad_a W_ab: div r = -sum_b V_b r_ab . grad_a W_ab, about 2 inside 2D fluid and less
    at a free surface, where particle shifting stops (Lind et al. 2012)."""
    return -(volume_b * r2 * g)


@nb.njit(**TERM)
def shifting_gradient(volume_b, g, r_component):
    """V_b grad_a W_ab along one axis: the concentration gradient grad C_a = sum_b V_b grad_a W_ab that
    particle shifting moves a down (Lind et al. 2012)."""
    return volume_b * g * r_component


# -- the low-dissipation levers (physics/schemes.py; docs/schemes.md) ---------------------------------


@nb.njit(**TERM)
def riemann_limiter(limiter, compression, c_bar):
    """beta = min(eta max(U_L - U_R, 0), c_bar): Zhang, Hu & Adams's (2017) low-dissipation limiter. Zero
    for a separating pair, eta (U_L - U_R) for a slow approach (a dissipation quadratic in the approach
    speed, like von Neumann and Richtmyer's), the full acoustic c_bar from U_L - U_R = c_bar / eta on."""
    return min(limiter * max(compression, 0.0), c_bar)


@nb.njit(**TERM)
def riemann_pressure_parts(p_over_rho2_a, p_over_rho2_b, rho_a, rho_b):
    """The pressure part of 2 P* / (rho_a rho_b), P* = (rho_L P_R + rho_R P_L) / (rho_L + rho_R) + beta rho_L
    rho_R (U_L - U_R) / (rho_L + rho_R) the intermediate pressure of the linearised Riemann problem with
    equal sound speeds (Zhang et al. 2017), as a's share and b's: 2 P_a / (rho_a (rho_a + rho_b)) and
    2 P_b / (rho_b (rho_a + rho_b)). d v_a/dt = -sum_b m_b (their sum + the dissipation) grad_a W_ab;
    symmetric in a and b, so the pair's forces are equal and opposite."""
    inv_sum = 2.0 / (rho_a + rho_b)
    return p_over_rho2_a * rho_a * inv_sum, p_over_rho2_b * rho_b * inv_sum


@nb.njit(**TERM)
def riemann_dissipation(compression, beta, rho_a, rho_b):
    """The limited dissipation of 2 P* / (rho_a rho_b): 2 beta (U_L - U_R) / (rho_a + rho_b)."""
    return 2.0 * beta * compression / (rho_a + rho_b)


@nb.njit(**TERM)
def riemann_continuity(rho_a, rho_b, mass_v_dot_grad, volume_b, pressure_jump, c_bar, e_dot_grad):
    """2 rho_a V_b (v_a - v*) . grad_a W_ab with the intermediate velocity of the same solution,
    U* = (rho_L U_L + rho_R U_R) / (rho_L + rho_R) + (P_L - P_R) / (c_bar (rho_L + rho_R)) and
    v* = U* e_ab + (v_bar - U_bar e_ab), v_bar and U_bar the density-weighted means: v_a - v* =
    rho_b v_ab / (rho_a + rho_b) - (P_a - P_b) / (c_bar (rho_a + rho_b)) e_ab. mass_v_dot_grad =
    m_b v_ab . grad_a W_ab, e_dot_grad = e_ab . grad_a W_ab with e_ab the unit vector from a to b. The
    second part is the solver's dissipation in the continuity equation, a pressure (hence density)
    diffusion that the limiter leaves on."""
    weight = 2.0 * rho_a / (rho_a + rho_b)
    return weight * (mass_v_dot_grad - volume_b * pressure_jump / c_bar * e_dot_grad)


@nb.njit(**TERM)
def laminar_viscosity(nu, mass_b, rho_a, rho_b, r2, g, inv_r2eta):
    """m_b 4 nu r_ab . grad_a W_ab / ((rho_a + rho_b) (r_ab^2 + eta^2)): Lo & Shao's (2002) laminar viscous
    term, d v_a/dt += sum_b times it v_ab (as DualSPHysics' laminar viscosity); r_ab . grad_a W_ab = r^2 g."""
    return mass_b * 4.0 * nu * r2 * g * inv_r2eta / (rho_a + rho_b)


@nb.njit(**TERM)
def sps_divergence(mass_b, tau_xx, tau_xz, tau_zz, grad_x, grad_z):
    """m_b (tau_a / rho_a^2 + tau_b / rho_b^2) . grad_a W_ab, both components, with tau_xx .. the pair's sum
    of tau / rho^2: the divergence of the SPS stress (Dalrymple & Rogers 2006), d v_a/dt += sum_b of it."""
    return mass_b * (tau_xx * grad_x + tau_xz * grad_z), mass_b * (tau_xz * grad_x + tau_zz * grad_z)


@nb.njit(**TERM)
def corrected_gradient(l_xx, l_xz, l_zz, rx, rz, g):
    """L grad_a W_ab for a symmetric 2x2 L: the kernel gradient corrected by Bonet & Lok's (1999)
    renormalisation matrix (physics/correction.py); grad_a W_ab = r_ab g."""
    return (l_xx * rx + l_xz * rz) * g, (l_xz * rx + l_zz * rz) * g
