"""The low-dissipation levers (physics/schemes.py, docs/schemes.md) against their published formulas,
the conservation laws and the analytic values of simple fields.

Tolerances: where the code and a by-hand evaluation compute the same formula in a different order
(two particles; an exact lattice identity), they differ by a few roundings of a few tens of
operations, so 1e-12 relative, or 1e-10 where a sum runs over some hundred neighbours. Conservation
holds pair by pair to round-off: the net of equal and opposite pair forces is some 1e-17 of the sum
of the forces' sizes, held here to 1e-13. Against a continuum value (the SPH Laplacian of a quadratic
field, the stress of a shear) the bound is the discretisation's own error, stated where it is used.
"""

import math

import numpy as np
import pytest
from mpi4py import MPI
from test_physics import still_tank_interior

from mpisph.config import load_case, parse_override
from mpisph.physics.correction import CORRECTION_WALLS, correction_matrices
from mpisph.physics.eos import equation_of_state, hydrostatic_density
from mpisph.physics.kernels import KERNELS
from mpisph.physics.neighbours import Grid, local_grid
from mpisph.physics.rates import PairParameters, compute_rates, empty_rates, prepare
from mpisph.physics.schemes import compute_scheme_rates
from mpisph.physics.sps import sps_stress
from mpisph.solver.loop import run_in_memory
from mpisph.solver.simulation import Simulation
from mpisph.state import FLUID, WALL, Particles

RHO0, C0, GAMMA = 1000.0, 20.0, 7.0
B_COEF = C0 * C0 * RHO0 / GAMMA
CUBIC = KERNELS["cubic_spline"]


def _params(h, gravity=0.0, alpha=0.0, dx=0.0, **levers):
    """Cubic spline pair parameters, no delta-SPH or XSPH; levers as PairParameters' fields."""
    return PairParameters(CUBIC.kid, h, CUBIC.support, RHO0, B_COEF, GAMMA, C0, gravity, alpha, 1.0, 0.0, 0.0,
                          True, dx=dx)._replace(**levers)


def _tait(rho):
    p, c = np.empty(1), np.empty(1)
    equation_of_state(np.array([rho]), RHO0, B_COEF, GAMMA, C0, p, c)
    return p[0], c[0]


def _rates(x, z, u, w, rho, mass, params):
    """compute_scheme_rates on fluid particles that are all owned (no ghosts)."""
    n = x.size
    particles = Particles(x, z, u, w, rho, mass, np.full(n, FLUID, np.int8), np.arange(n, dtype=np.int64))
    out = empty_rates(n, False)
    grid = local_grid(x, x.min() - 1.0, CUBIC.support * params.h)
    compute_scheme_rates(n, particles, grid, params, False, out)
    return out


# -- the Riemann solver on two particles --------------------------------------------------------------

H2 = 0.02  # the pair's smoothing length
MASS2 = 0.4
RB = np.array([0.015, 0.006])  # b's position; a sits at the origin; |r_ab| = 0.81 h


def _cubic_grad(r_ab):
    """grad_a W_ab of the 2D cubic spline, from dW/dr (Monaghan & Lattanzio, 10 / (7 pi h^2) form)."""
    r = np.linalg.norm(r_ab)
    q = r / H2
    a = 10.0 / (7.0 * math.pi * H2 * H2)
    dwdr = a / H2 * ((-3.0 * q + 2.25 * q * q) if q < 1 else -0.75 * (2.0 - q) ** 2)
    return r_ab / r * dwdr


def _riemann_by_hand(va, vb, rho_a, rho_b, eta, offset=RB):
    """Zhang, Hu & Adams (2017) for the pair, written out for the particle receiving it, its neighbour at
    offset = r_b - r_a: the 1D problem along e_ab = offset / |offset|, the unit vector from a to b, with
    (rho_L, U_L, P_L) = (rho_a, v_a . e_ab, P_a) and (rho_R, U_R, P_R) = (rho_b, v_b . e_ab, P_b); the
    linearised solution for equal sound speeds c_bar; the limiter; the momentum and continuity
    equations. Returns a's acceleration, a's density rate, beta and c_bar."""
    e = offset / np.linalg.norm(offset)
    ul, ur = va @ e, vb @ e
    (pl, cl), (pr, cr) = _tait(rho_a), _tait(rho_b)
    c_bar = 0.5 * (cl + cr)
    beta = min(eta * max(ul - ur, 0.0), c_bar)
    p_star = (rho_a * pr + rho_b * pl) / (rho_a + rho_b) + beta * rho_a * rho_b * (ul - ur) / (rho_a + rho_b)
    u_star = (rho_a * ul + rho_b * ur) / (rho_a + rho_b) + (pl - pr) / (c_bar * (rho_a + rho_b))
    v_bar = (rho_a * va + rho_b * vb) / (rho_a + rho_b)
    v_star = u_star * e + (v_bar - (v_bar @ e) * e)
    grad = _cubic_grad(-offset)
    acceleration = -2.0 * MASS2 * p_star / (rho_a * rho_b) * grad
    drho = 2.0 * rho_a * (MASS2 / rho_b) * (va - v_star) @ grad
    return acceleration, drho, beta, c_bar


def _pair(va, vb, rho_a, rho_b, eta=3.0):
    """The code's rates of the pair (gravity on, alpha = 0.1 that the Riemann solver must replace)."""
    params = _params(H2, gravity=9.81, alpha=0.1, riemann=True, riemann_limiter=eta)
    x, z = np.array([0.0, RB[0]]), np.array([0.0, RB[1]])
    particles = Particles(x, z, np.array([va[0], vb[0]]), np.array([va[1], vb[1]]), np.array([rho_a, rho_b]),
                          np.full(2, MASS2), np.full(2, FLUID, np.int8), np.arange(2, dtype=np.int64))
    out = empty_rates(2, False)
    compute_scheme_rates(2, particles, Grid(-1.0, H2, 0, int(2.0 / H2) + 2), params, False, out)
    return out


# (b's velocity, what the limiter does): a moves at (0.05, -0.02) m/s in every case
PAIR_CASES = {
    "approaching, limiter active": ((-0.3, 0.1), "active"),
    "approaching fast, limiter saturated": ((-12.0, 2.0), "saturated"),
    "separating": ((0.4, 0.3), "off"),
}


@pytest.mark.parametrize("case", PAIR_CASES)
def test_riemann_pair_terms_by_hand(case):
    """Accelerations and density rates of both particles against the paper's formulas (1e-12: the same
    formulas in another order); the artificial viscosity (alpha = 0.1 in the parameters) is gone."""
    vb, regime = PAIR_CASES[case]
    va, vb = np.array([0.05, -0.02]), np.array(vb)
    rho_a, rho_b = 1002.0, 1004.5
    out = _pair(va, vb, rho_a, rho_b)
    accel_a, drho_a, beta, c_bar = _riemann_by_hand(va, vb, rho_a, rho_b, 3.0)
    assert {"active": 0.0 < beta < c_bar, "saturated": beta == c_bar, "off": beta == 0.0}[regime]
    assert out.ax[0] == pytest.approx(accel_a[0], rel=1e-12)
    assert out.az[0] + 9.81 == pytest.approx(accel_a[1], rel=1e-12)
    assert out.drho[0] == pytest.approx(drho_a, rel=1e-12)
    # b's rates from its own Riemann problem, along e_ba = -e_ab
    accel_b, drho_b, _, _ = _riemann_by_hand(vb, va, rho_b, rho_a, 3.0, offset=-RB)
    assert out.ax[1] == pytest.approx(accel_b[0], rel=1e-12)
    assert out.az[1] + 9.81 == pytest.approx(accel_b[1], rel=1e-12)
    assert out.drho[1] == pytest.approx(drho_b, rel=1e-12)


@pytest.mark.parametrize("case", PAIR_CASES)
def test_riemann_conserves_momentum(case):
    """Equal masses: equal and opposite accelerations, to round-off of the larger (1e-13)."""
    out = _pair(np.array([0.05, -0.02]), np.array(PAIR_CASES[case][0]), 1002.0, 1004.5)
    assert abs(out.ax[0] + out.ax[1]) <= 1e-13 * abs(out.ax[0])
    assert abs((out.az[0] + 9.81) + (out.az[1] + 9.81)) <= 1e-13 * abs(out.az[0] + 9.81)


def test_riemann_without_velocity_difference_is_the_symmetric_pressure_term():
    """With v_a = v_b, U_L = U_R and beta = 0: the momentum term is 2 P* / (rho_a rho_b) with P* the
    density-weighted mean (rho_a P_b + rho_b P_a) / (rho_a + rho_b); at equal densities that is
    P_a / rho_a^2 + P_b / rho_b^2, the default pair term (compared with the default loop, 1e-12)."""
    v = np.array([0.3, -0.2])
    grad = _cubic_grad(-RB)
    for rho_a, rho_b in ((1002.0, 1004.5), (1003.0, 1003.0)):
        out = _pair(v, v, rho_a, rho_b)
        (pa, _), (pb, _) = _tait(rho_a), _tait(rho_b)
        weighted = (rho_a * pb + rho_b * pa) / (rho_a + rho_b)
        assert out.ax[0] == pytest.approx(-MASS2 * 2.0 * weighted / (rho_a * rho_b) * grad[0], rel=1e-12)
    params = _params(H2, gravity=9.81, alpha=0.1)
    x, z = np.array([0.0, RB[0]]), np.array([0.0, RB[1]])
    default = empty_rates(2, False)
    compute_rates(2, Particles(x, z, np.full(2, v[0]), np.full(2, v[1]), np.full(2, 1003.0),
                               np.full(2, MASS2), np.full(2, FLUID, np.int8), np.arange(2, dtype=np.int64)),
                  Grid(-1.0, H2, 0, int(2.0 / H2) + 2), params, False, default)
    assert out.ax[0] == pytest.approx(default.ax[0], rel=1e-12)
    assert out.az[0] == pytest.approx(default.az[0], rel=1e-12)


# -- conservation on an isolated cloud ----------------------------------------------------------------


def _cloud(jitter, seed=3, n=24, dx=0.02):
    """n x n fluid particles on a lattice jittered by up to jitter * dx, random velocities and densities."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = (i.ravel() + 0.5 + rng.uniform(-jitter, jitter, n * n)) * dx
    z = (j.ravel() + 0.5 + rng.uniform(-jitter, jitter, n * n)) * dx
    u, w = rng.normal(0.0, 0.3, n * n), rng.normal(0.0, 0.3, n * n)
    rho = RHO0 * (1.0 + rng.normal(0.0, 3e-3, n * n))
    return x, z, u, w, rho, np.full(n * n, RHO0 * dx * dx), dx


CLOUD_LEVERS = {
    "kernel correction": {"kernel_correction": True},
    "riemann": {"riemann": True},
    "laminar": {"laminar_sps": True, "kinematic_viscosity": 1e-3, "sps_smagorinsky": 0.0, "sps_blin": 0.0},
    "laminar + sps": {"laminar_sps": True, "kinematic_viscosity": 1e-6},
    "all three": {"riemann": True, "laminar_sps": True, "kinematic_viscosity": 1e-6,
                  "kernel_correction": True},
}


@pytest.mark.parametrize("lever", CLOUD_LEVERS)
def test_levers_conserve_momentum_and_conserve_or_dissipate_energy(lever):
    """No gravity, no walls, no artificial viscosity: the pair forces cancel (net momentum rate 1e-13 of
    sum_a m_a |dv_a/dt|), and the energy rate dE/dt = sum_a m_a (v_a . dv_a/dt + P_a / rho_a^2 drho_a/dt)
    is zero where the scheme is conservative (the corrected gradient: each pressure with its own
    particle's matrix is the force whose work the corrected continuity equation's compression
    matches; 1e-13 of the sum of the terms' sizes) and negative where it dissipates (the Riemann
    solver's limited P* and its continuity term; the laminar viscosity, a negative-definite form)."""
    x, z, u, w, rho, mass, dx = _cloud(0.2)
    h = 1.3 * dx
    out = _rates(x, z, u, w, rho, mass, _params(h, dx=dx, **CLOUD_LEVERS[lever]))
    force = mass[:, None] * np.stack([out.ax, out.az], axis=1)
    assert np.all(np.abs(force.sum(axis=0)) <= 1e-13 * np.abs(force).sum())
    p = np.array([_tait(r)[0] for r in rho])
    power = mass * (u * out.ax + w * out.az)
    compression = mass * p / rho ** 2 * out.drho
    rate, scale = power.sum() + compression.sum(), np.abs(power).sum() + np.abs(compression).sum()
    if lever == "kernel correction":
        assert abs(rate) <= 1e-13 * scale
    elif lever != "laminar + sps":  # the SPS stress's isotropic part works like a pressure: no sign
        assert rate < -1e-3 * scale


def test_correction_of_the_momentum_alone_leaves_the_plain_density_rate():
    """kernel_correction_continuity = false: the continuity equation is the uncorrected one (the density
    rate of the particles' kernel sum), to rounding, while the forces are the corrected ones and still
    cancel in pairs (1e-13, as above)."""
    x, z, u, w, rho, mass, dx = _cloud(0.2)
    h = 1.3 * dx
    plain = _rates(x, z, u, w, rho, mass, _params(h, dx=dx))
    both = _rates(x, z, u, w, rho, mass, _params(h, dx=dx, kernel_correction=True))
    momentum_only = _rates(x, z, u, w, rho, mass, _params(h, dx=dx, kernel_correction=True,
                                                          corrected_continuity=False))
    scale = np.abs(plain.drho).max()
    assert np.abs(momentum_only.drho - plain.drho).max() <= 1e-12 * scale
    assert np.abs(both.drho - plain.drho).max() > 1e-3 * scale  # the correction does act on this cloud
    np.testing.assert_array_equal(momentum_only.ax, both.ax)
    np.testing.assert_array_equal(momentum_only.az, both.az)
    force = mass[:, None] * np.stack([momentum_only.ax, momentum_only.az], axis=1)
    assert np.all(np.abs(force.sum(axis=0)) <= 1e-13 * np.abs(force).sum())


def test_correction_of_the_dynamic_pressure_alone():
    """kernel_correction_pressure = "dynamic": the still water's hydrostatic pressure rho0 g (d - z) keeps
    the plain gradient and the correction acts on the rest. On the jittered cloud under gravity, at rest
    with the hydrostatic density of a level d above it, the rest is round-off, so the accelerations are
    the uncorrected scheme's (1e-10 of the largest pressure acceleration: the Tait pressure and rho0 g
    (d - z) agree to a few roundings, amplified by the sums), while the full correction's differ (the
    jitter makes L differ from I by some per cent); in motion, with a perturbed density, the pair forces
    still cancel (1e-13, as above)."""
    x, z, u, w, rho, mass, dx = _cloud(0.2)
    h = 1.3 * dx
    gravity = 9.81
    level = z.max() + dx
    at_rest = hydrostatic_density(level - z, RHO0, gravity, C0, GAMMA)
    still = np.zeros_like(x)
    plain = _rates(x, z, still, still, at_rest, mass, _params(h, gravity=gravity, dx=dx))
    total = _rates(x, z, still, still, at_rest, mass, _params(h, gravity=gravity, dx=dx, kernel_correction=True))
    dynamic = _rates(x, z, still, still, at_rest, mass, _params(h, gravity=gravity, dx=dx, kernel_correction=True,
                                                                correction_dynamic=True, still_water_level=level))
    scale = np.hypot(plain.ax, plain.az + gravity).max()
    for got in (dynamic.ax - plain.ax, dynamic.az - plain.az):
        assert np.abs(got).max() <= 1e-10 * scale
    assert np.hypot(total.ax - plain.ax, total.az - plain.az).max() > 1e-3 * scale
    moving = _rates(x, z, u, w, rho * at_rest / RHO0, mass, _params(h, gravity=gravity, dx=dx, kernel_correction=True,
                                                                    correction_dynamic=True, still_water_level=level))
    force = mass[:, None] * np.stack([moving.ax, moving.az + gravity], axis=1)
    assert np.all(np.abs(force.sum(axis=0)) <= 1e-13 * np.abs(force).sum())


# -- laminar viscosity and the SPS stress on a lattice ------------------------------------------------

NU0 = 1e-6
LATTICE_N, LATTICE_DX = 40, 0.02
LATTICE_H = 1.3 * LATTICE_DX


def _lattice():
    i, j = np.meshgrid(np.arange(LATTICE_N), np.arange(LATTICE_N), indexing="ij")
    x, z = (i.ravel() + 0.5) * LATTICE_DX, (j.ravel() + 0.5) * LATTICE_DX
    return x, z, np.full(x.size, RHO0), np.full(x.size, RHO0 * LATTICE_DX ** 2)


def _interior(x, z, margin):
    size = LATTICE_N * LATTICE_DX
    return (x > margin) & (x < size - margin) & (z > margin) & (z < size - margin)


def _second_moment(x, z, a, eta2=0.0):
    """-sum_b V_b g r_ab,z^2 r^2 / (r^2 + eta2) at particle a of the lattice: the discrete value of the
    continuum integral (1) behind the SPH Laplacian and gradient of linear and quadratic fields."""
    rx, rz = x[a] - x, z[a] - z
    r2 = rx * rx + rz * rz
    g = CUBIC.g(np.sqrt(r2) / LATTICE_H) / LATTICE_H ** 4
    regularised = np.divide(r2, r2 + eta2, out=np.zeros_like(r2), where=r2 > 0)  # a itself adds nothing
    return -(LATTICE_DX ** 2 * g * rz * rz * regularised).sum()


def _laminar_only():
    return _params(LATTICE_H, dx=LATTICE_DX, laminar_sps=True, kinematic_viscosity=NU0, sps_smagorinsky=0.0,
                   sps_blin=0.0)


def _laplacian_tolerance(x, z, centre):
    """How far the SPH Laplacian of the lattice may be from the continuum: the lattice's quadrature
    error of the second moment (1.05% for the cubic spline at h = 1.3 dx) plus the eta^2 = 0.01 h^2
    regularisation, which lowers every pair's term by at most 0.01 h^2 / dx^2 (1.7%, the nearest pair)."""
    return abs(1.0 - _second_moment(x, z, centre)) + 0.01 * LATTICE_H ** 2 / LATTICE_DX ** 2


def test_laminar_viscosity_of_a_linear_shear_vanishes_inside():
    """u = S z: the SPH Laplacian of a linear field is zero wherever the support is whole (each
    neighbour's term cancels its mirror image's). With the SPS stress on too: uniform there, so
    its divergence vanishes as well. Zero to round-off of the terms, (nu0 + nu_t) S / h."""
    x, z, rho, mass = _lattice()
    shear = 2.0
    params = _params(LATTICE_H, dx=LATTICE_DX, laminar_sps=True, kinematic_viscosity=NU0)
    out = _rates(x, z, shear * z, np.zeros_like(z), rho, mass, params)
    inside = _interior(x, z, 2 * CUBIC.support * LATTICE_H)  # a support for the strain, one for the stress
    nu_t = (params.sps_smagorinsky * LATTICE_DX) ** 2 * shear
    scale = (NU0 + nu_t) * shear / LATTICE_H
    assert inside.sum() > 400
    assert np.abs(out.ax[inside]).max() < 1e-10 * scale and np.abs(out.az[inside]).max() < 1e-10 * scale


def test_laminar_viscosity_of_a_quadratic_profile_is_nu0_times_its_laplacian():
    """u = a z^2: the acceleration is nu0 d2u/dz2 = 2 a nu0, within the discretisation's bound
    (_laplacian_tolerance, 2.7% here); and exactly (1e-10) the lattice's own value 2 a nu0 times the
    eta-regularised second moment, which the Lo & Shao term reduces to on a symmetric lattice."""
    x, z, rho, mass = _lattice()
    curvature = 3.0
    out = _rates(x, z, curvature * z * z, np.zeros_like(z), rho, mass, _laminar_only())
    centre = int(np.argmin((x - 0.4) ** 2 + (z - 0.4) ** 2))
    expected = 2.0 * curvature * NU0
    assert out.ax[centre] == pytest.approx(expected, rel=_laplacian_tolerance(x, z, centre))
    exact = expected * _second_moment(x, z, centre, 0.01 * LATTICE_H ** 2)
    assert out.ax[centre] == pytest.approx(exact, rel=1e-10)
    assert out.az[centre] == 0.0


def test_laminar_stress_of_a_shear_layer_is_rho_nu0_s():
    """u = S max(z - z0, 0), still below z0 and sheared above: the layer above drags the one below
    with the stress rho nu0 S per unit length of the interface. Summed over one lattice column across
    the kink (every particle farther from it feels nothing, a linear field's Laplacian being zero)
    and divided by dx, the viscous force matches it within the Laplacian's bound."""
    x, z, rho, mass = _lattice()
    shear, z0 = 2.0, 0.4
    out = _rates(x, z, shear * np.maximum(z - z0, 0.0), np.zeros_like(z), rho, mass, _laminar_only())
    centre = int(np.argmin((x - 0.4) ** 2 + (z - z0) ** 2))
    column = np.abs(x - x[centre]) < 1e-9
    near_kink = column & (np.abs(z - z0) < 2 * CUBIC.support * LATTICE_H)
    force_per_length = (mass * out.ax)[near_kink].sum() / LATTICE_DX
    assert force_per_length == pytest.approx(RHO0 * NU0 * shear, rel=_laplacian_tolerance(x, z, centre))
    away = column & ~near_kink & _interior(x, z, CUBIC.support * LATTICE_H)
    assert np.abs(out.ax[away]).max() < 1e-10 * NU0 * shear / LATTICE_H


def test_smagorinsky_viscosity_of_a_uniform_shear():
    """u = S z: the pre-pass's velocity gradient is S M exactly (M the lattice's second moment, 1.0105,
    the SPH gradient of a linear field on this lattice), so |S| = sqrt(2 S_ij S_ij) = S M and the eddy
    viscosity nu_t = tau_xz / (rho S M) is (C_s dx)^2 |S| (1e-12); against the exact shear S it is
    within M's 1.05% quadrature error. The isotropic part is Blin's -(2/3) C_I dx^2 |S|^2 (1e-12)."""
    x, z, rho, mass = _lattice()
    shear = 2.0
    params = _params(LATTICE_H, dx=LATTICE_DX, laminar_sps=True, kinematic_viscosity=NU0)
    particles = Particles(x, z, shear * z, np.zeros_like(z), rho, mass, np.full(x.size, FLUID, np.int8),
                          np.arange(x.size, dtype=np.int64))
    prepared = prepare(particles, local_grid(x, -1.0, CUBIC.support * LATTICE_H), params)
    tau_over_rho2 = np.empty((x.size, 3))
    tau_over_rho2[prepared.order] = sps_stress(prepared, params).T
    centre = int(np.argmin((x - 0.4) ** 2 + (z - 0.4) ** 2))
    tau_xx, tau_xz, tau_zz = tau_over_rho2[centre] * RHO0  # tau / rho
    strain = shear * _second_moment(x, z, centre)  # |S|
    smagorinsky = (params.sps_smagorinsky * LATTICE_DX) ** 2
    nu_t = tau_xz / strain
    assert nu_t == pytest.approx(smagorinsky * strain, rel=1e-12)
    assert nu_t == pytest.approx(smagorinsky * shear, rel=abs(1.0 - strain / shear) + 1e-12)
    blin = -(2.0 / 3.0) * params.sps_blin * LATTICE_DX ** 2 * strain ** 2
    assert tau_xx == pytest.approx(blin, rel=1e-12) and tau_zz == pytest.approx(blin, rel=1e-12)


# -- kernel gradient correction ----------------------------------------------------------------------


def _matrices(x, z, rho, mass, params):
    zero = np.zeros_like(x)
    particles = Particles(x, z, zero, zero, rho, mass, np.full(x.size, FLUID, np.int8),
                          np.arange(x.size, dtype=np.int64))
    prepared = prepare(particles, local_grid(x, x.min() - 1.0, CUBIC.support * params.h), params)
    matrices = np.empty((x.size, 3))
    matrices[prepared.order] = correction_matrices(prepared, params).T
    return matrices


def test_correction_is_the_identity_on_a_regular_lattice():
    """On a square lattice A = M I (M the second moment; A_xz vanishes by symmetry), so L = I / M to
    1e-12, which is the identity to the lattice's quadrature error of M, 1.05% for the cubic spline at
    h = 1.3 dx: held to 1.5%."""
    x, z, rho, mass = _lattice()
    matrices = _matrices(x, z, rho, mass, _params(LATTICE_H, kernel_correction=True))
    centre = int(np.argmin((x - 0.4) ** 2 + (z - 0.4) ** 2))
    moment = _second_moment(x, z, centre)
    l_xx, l_xz, l_zz = matrices[centre]
    assert l_xx == pytest.approx(1.0 / moment, rel=1e-12) and l_zz == pytest.approx(1.0 / moment, rel=1e-12)
    assert abs(l_xz) < 1e-12
    inside = _interior(x, z, CUBIC.support * LATTICE_H)
    assert np.abs(matrices[inside] - [1.0, 0.0, 1.0]).max() < 0.015


def test_correction_beside_walls_can_be_left_out():
    """A lattice on a bed beside a vertical wall, both staggered walls of two layers dx/2 apart. With
    kernel_correction_walls = "none" every fluid particle with a wall particle in its support has L = I
    exactly, with "beds" every one whose wall particles lie more beside it than below, and every other
    one the bitwise same L as with "all"; with "all" the particles beside the walls have L near 0.7 I
    (the walls' overweight), so the choices differ there."""
    dx = LATTICE_DX
    h = LATTICE_H
    fx, fz = (a.ravel() for a in np.meshgrid(np.arange(0.5 * dx, 0.6, dx), np.arange(0.5 * dx, 0.6, dx),
                                             indexing="ij"))
    rows = np.arange(-0.5 * dx, 0.6, dx)
    columns = np.arange(-dx, 0.6, dx)
    wx = np.concatenate([np.full(rows.size, 0.0), np.full(rows.size, -0.5 * dx), columns, columns + 0.5 * dx])
    wz = np.concatenate([rows + 0.5 * dx, rows, np.full(columns.size, 0.0), np.full(columns.size, -0.5 * dx)])
    x, z = np.concatenate([fx, wx]), np.concatenate([fz, wz])
    kind = np.concatenate([np.full(fx.size, FLUID), np.full(wx.size, WALL)]).astype(np.int8)
    zero = np.zeros_like(x)
    particles = Particles(x, z, zero, zero, np.full(x.size, RHO0), np.full(x.size, RHO0 * dx * dx), kind,
                          np.arange(x.size, dtype=np.int64))
    matrices = {}
    for walls, code in CORRECTION_WALLS.items():
        params = _params(h, kernel_correction=True, correction_walls=code)
        prepared = prepare(particles, local_grid(x, x.min() - 1.0, CUBIC.support * h), params)
        out = np.empty((x.size, 3))
        out[prepared.order] = correction_matrices(prepared, params).T
        matrices[walls] = out[:fx.size]
    reach = CUBIC.support * h
    near = [((wx - a) ** 2 + (wz - b) ** 2 < reach ** 2) for a, b in zip(fx, fz)]
    beside_wall = np.array([n.any() for n in near])
    # where the walls in the support lie, weighted as the kernel weights them
    weights = [CUBIC.w(np.sqrt((wx[n] - a) ** 2 + (wz[n] - b) ** 2) / h) for n, a, b in zip(near, fx, fz)]
    sideways = np.array([n.any() and abs(np.sum(g * (wx[n] - a))) > abs(np.sum(g * (wz[n] - b)))
                         for n, g, a, b in zip(near, weights, fx, fz)])
    assert sideways.sum() > 10 and (beside_wall & ~sideways).sum() > 10 and (~beside_wall).sum() > 100
    identity = [1.0, 0.0, 1.0]
    assert np.all(matrices["none"][beside_wall] == identity)
    assert np.all(matrices["beds"][sideways] == identity)
    assert np.array_equal(matrices["beds"][~sideways], matrices["all"][~sideways])
    assert np.array_equal(matrices["none"][~beside_wall], matrices["all"][~beside_wall])
    assert np.abs(matrices["all"][sideways] - identity).max() > 0.2
    assert np.abs(matrices["beds"][beside_wall & ~sideways] - identity).max() > 0.2


def test_corrected_gradient_of_a_linear_field_is_exact_on_a_jittered_lattice():
    """Particles jittered by up to 0.1 dx: the corrected gradient sum_b V_b (f_b - f_a) L_a grad_a W_ab of
    f = 0.7 x - 1.3 z is (0.7, -1.3) to round-off (1e-10) at every particle with a full support, where
    the plain gradient is off by more than 1e-3. And the pair sums use it: with the velocity v = G r the
    corrected continuity equation gives drho_a/dt = -rho_a tr G exactly (1e-10 of rho |G|)."""
    x, z, _, _, _, mass, dx = _cloud(0.1)
    rho = np.full(x.size, RHO0)
    h = 1.3 * dx
    params = _params(h, dx=dx, kernel_correction=True)
    matrices = _matrices(x, z, rho, mass, params)
    inside = (x > 2 * h) & (x < x.max() - 2 * h) & (z > 2 * h) & (z < z.max() - 2 * h)
    assert np.all(np.abs(matrices[inside] - [1.0, 0.0, 1.0]).max(axis=1) > 0)  # every one corrected
    slope = np.array([0.7, -1.3])
    worst_plain = 0.0
    for a in np.flatnonzero(inside):
        rx, rz = x[a] - x, z[a] - z
        g = CUBIC.g(np.hypot(rx, rz) / h) / h ** 4
        df = slope[0] * (x - x[a]) + slope[1] * (z - z[a])
        plain = np.array([(mass / rho * df * g * rx).sum(), (mass / rho * df * g * rz).sum()])
        l_xx, l_xz, l_zz = matrices[a]
        corrected = np.array([l_xx * plain[0] + l_xz * plain[1], l_xz * plain[0] + l_zz * plain[1]])
        assert np.allclose(corrected, slope, rtol=0, atol=1e-10)
        worst_plain = max(worst_plain, np.abs(plain - slope).max())
    assert worst_plain > 1e-3
    gradient = np.array([[0.4, -0.9], [1.1, -0.25]])  # v = G r
    u, w = gradient[0, 0] * x + gradient[0, 1] * z, gradient[1, 0] * x + gradient[1, 1] * z
    out = _rates(x, z, u, w, rho, mass, params)
    expected = -RHO0 * np.trace(gradient)
    assert np.abs(out.drho[inside] - expected).max() < 1e-10 * RHO0 * np.abs(gradient).max()
    plain = _rates(x, z, u, w, rho, mass, _params(h, dx=dx))
    assert np.abs(plain.drho[inside] - expected).max() > 1e-3 * RHO0 * np.abs(gradient).max()


# -- the still tank -----------------------------------------------------------------------------------


def _still_tank_lever(case):
    """Each lever's keys; laminar_sps with the artificial viscosity's own equivalent nu = alpha h c0 / 8
    (docs/reference.md, section 6): with water's 1e-6 m^2/s nothing damps the lattice's start-up at this
    resolution, and the tank moves as with alpha = 0 (docs/schemes.md)."""
    nu = case.physics.alpha * case.h * case.c0 / 8.0
    return {"riemann": ["physics.riemann=true"], "kernel_correction": ["physics.kernel_correction=true"],
            "laminar_sps": ['physics.viscosity="laminar_sps"', f"physics.kinematic_viscosity={nu!r}"]}


@pytest.mark.parametrize("lever", ["riemann", "kernel_correction", "laminar_sps"])
def test_still_water_stays_at_rest(lever):
    """run/still_water.toml for 0.5 s with the lever: the fluid at least 3h from the walls and the surface
    moves at under a tenth of sqrt(g d). The default scheme's own start-up transient (the lattice
    settling against the dynamic boundaries) reaches 2% there at 0.5 s, the Riemann solver's, with less
    dissipation, 7%; an instability, or a pair term of the wrong sign, drives particles at the order of
    sqrt(g d) itself within that time."""
    plain = load_case("run/still_water.toml")
    sets = _still_tank_lever(plain)[lever] + ["run.t_end=0.5"]
    case = load_case("run/still_water.toml", overrides=[parse_override(s) for s in sets])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    run_in_memory(sim)
    f = sim.fields
    d = case.geometry.water_depth
    inner = still_tank_interior(case, f)
    assert np.hypot(f["u"], f["w"])[inner].max() < 0.1 * math.sqrt(case.physics.gravity * d)
    assert sim.removed == 0
