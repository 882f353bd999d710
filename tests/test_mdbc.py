"""mDBC (English et al. 2022): the ghost-node kernel of physics/mdbc.py against known values, and the
builder's normals and ghost nodes of geometry/flume.py against the geometry they mirror through."""

import dataclasses

import numpy as np
import pytest

from mpisph.config import load_case, parse_override
from mpisph.geometry import flume
from mpisph.geometry.domain import Domain, bed_polyline
from mpisph.physics.eos import hydrostatic_density
from mpisph.physics.kernels import KERNELS
from mpisph.physics.mdbc import (
    FIRST_ORDER,
    NO_FLUID,
    NOT_BOUNDARY,
    SHEPARD,
    GhostNodes,
    empty_result,
    ghost_nodes,
    mdbc_correction,
    mdbc_parameters,
)
from mpisph.physics.neighbours import COLUMNS_PER_SUPPORT, local_grid
from mpisph.state import BOUNDARY_FIELDS, FLUID, PADDLE, WALL, Particles, boundary_geometry_of, particles_of

RHO0 = 1000.0
DX = 0.02
H = 1.3 * DX
EPS = np.finfo(float).eps


def _lattice(nx, nz, jitter=0.0, seed=1):
    """Fluid on a square lattice of spacing DX from (0, DX/2), each particle moved by up to
    jitter * DX in x and z."""
    gx, gz = np.meshgrid(DX * np.arange(nx), 0.5 * DX + DX * np.arange(nz), indexing="ij")
    x, z = gx.ravel(), gz.ravel()
    if jitter:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, x.size) * DX
        z = z + rng.uniform(-jitter, jitter, z.size) * DX
    return x, z


def _correct(fluid, boundary, ghosts, kernel="cubic_spline", mode="original", normals=None, wall=None,
             n_owned=None, order=None, **options):
    """Run mdbc_correction on fluid (x, z, rho, u, w) and boundary particles (x, z) with ghost nodes
    (x, z); boundary particles come first, then the fluid, or in `order` (indices into that), the
    first n_owned owned. Returns (result, counts)."""
    fx, fz, frho, fu, fw = (np.asarray(v, dtype=float) for v in fluid)
    bx, bz = (np.atleast_1d(np.asarray(v, dtype=float)) for v in boundary)
    nb, n = bx.size, bx.size + fx.size
    x, z = np.concatenate([bx, fx]), np.concatenate([bz, fz])
    kind = np.concatenate([np.full(nb, WALL), np.full(fx.size, FLUID)]).astype(np.int8)
    particles = Particles(x, z, np.concatenate([np.zeros(nb), fu]), np.concatenate([np.zeros(nb), fw]),
                          np.concatenate([np.full(nb, RHO0), frho]), np.full(n, RHO0 * DX * DX), kind,
                          np.arange(n, dtype=np.int64))
    k = KERNELS[kernel]
    cell = k.support * H
    grid = local_grid(x, x.min() - 2 * cell, cell / COLUMNS_PER_SUPPORT)
    pad = np.zeros(n - nb)
    normals = normals if normals is not None else (np.zeros(nb), np.ones(nb))
    wall = wall if wall is not None else (np.zeros(nb), np.zeros(nb))
    nodes = GhostNodes(*(np.concatenate([np.atleast_1d(np.asarray(v, dtype=float)), pad])
                         for v in (*ghosts, *normals, *wall)))
    if order is not None:
        particles = Particles(*(v[order] for v in particles))
        nodes = GhostNodes(*(v[order] for v in nodes))
    n_owned = n if n_owned is None else n_owned
    out = empty_result(n_owned)
    counts = mdbc_correction(n_owned, particles, nodes, grid, mdbc_parameters(k.kid, H, k.support, RHO0, mode,
                                                                              **options), out)
    return out, counts


def _linear(x, z):
    # strong enough gradients that dropping the gradient term, or its sign, misses by kg/m^3
    return RHO0 + 50.0 * x - 400.0 * z


# -- the extrapolation -------------------------------------------------------------------------------


@pytest.mark.parametrize("jitter", [0.0, 0.25])
@pytest.mark.parametrize("kernel", list(KERNELS))
def test_a_linear_density_field_is_extrapolated_exactly(kernel, jitter):
    """A_g [rho_g, grad rho] = b_g holds exactly for a linear field on any particle arrangement
    (V_j = m/rho_j makes b_g = sum V_j rho_j [W, W_x, W_z]), so the boundary particles below the
    lattice, mirrored through z = DX/2 as the builder's first six layers are, get the field's own
    value at their positions. Round-off only, bounded by n eps rho (n <= 46 neighbours, the quintic's)
    times cond(A_g) (<= 2.3 with its columns scaled to DX) times 1 + |r_b - r_g| / DX (<= 7):
    2e-10 kg/m^3 at 1000 kg/m^3, under the tolerance of 1e-9 kg/m^3 (1e-12 relative)."""
    fx, fz = _lattice(31, 14, jitter)
    frho = _linear(fx, fz)
    bx = 15 * DX + np.array([0.0, 0.5, 0.0, 0.5, 0.0, 0.5, 0.25, 0.7]) * DX
    bz = -0.5 * DX * np.array([0, 1, 2, 3, 4, 5, 1, 3])
    out, counts = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), (bx, DX - bz), kernel)
    assert counts.tolist() == [bx.size, 0, 0]
    assert np.all(out.branch[:bx.size] == FIRST_ORDER)
    assert np.abs(out.rho[:bx.size] - _linear(bx, bz)).max() < 1e-12 * RHO0
    # the fluid rows are left as they are
    assert np.array_equal(out.rho[bx.size:], frho) and np.all(out.branch[bx.size:] == NOT_BOUNDARY)


def test_the_floor_at_rho0_is_optional():
    """A field falling below rho0 towards the wall is extrapolated below it; floor_at_rho0 floors it
    there, as physics/boundary.py floors the DBC density (DualSPHysics does not floor mDBC's)."""
    fx, fz = _lattice(31, 14)
    frho = RHO0 + 400.0 * (fz - 2 * DX)
    bx, bz = np.array([15 * DX]), np.array([-DX])
    exact = RHO0 + 400.0 * (bz - 2 * DX)
    plain, _ = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), (bx, DX - bz))
    floored, _ = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), (bx, DX - bz), floor_at_rho0=True)
    assert plain.rho[0] == pytest.approx(exact[0], abs=1e-12 * RHO0)  # the tolerance of the test above
    assert floored.rho[0] == RHO0


C0 = 20.0
B_COEF = RHO0 * C0 ** 2 / 7.0
GRAVITY = 9.81


def _tait(rho):
    return B_COEF * ((rho / RHO0) ** 7 - 1.0)


def _tait_inverse(p):
    return RHO0 * (1.0 + p / B_COEF) ** (1.0 / 7.0)


HYDROSTATIC = dict(density_mode="hydrostatic", gravity=GRAVITY, b_coef=B_COEF, gamma=7.0, dx=DX)


def test_hydrostatic_mode_carries_still_water_pressure_to_the_bed():
    """mDBC2's pressure cloning: in water at rest (the Tait density of rho0 g (d - z), whose
    pressure the clone's rho0 g continues exactly) every bed particle gets the hydrostatic density
    at its own depth. rho_g is exact only for a linear field, and with c0 = 20 m/s the Tait density
    is curved: half its second derivative (0.14 kg/m^3 over the 0.28 m depth squared) times the
    support squared is 1.2e-3 kg/m^3, the tolerance's 2e-3 (measured: 3.6e-4)."""
    depth = 14 * DX
    fx, fz = _lattice(31, 14)
    frho = hydrostatic_density(depth - fz, RHO0, GRAVITY, C0, 7.0)
    bx = 15 * DX + np.array([0.0, 0.5, 0.0, 0.5, 0.0, 0.5]) * DX
    bz = -0.5 * DX * np.arange(6)
    out, counts = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), (bx, DX - bz), **HYDROSTATIC)
    assert counts.tolist() == [bx.size, 0, 0]
    exact = hydrostatic_density(depth - bz, RHO0, GRAVITY, C0, 7.0)
    assert np.abs(out.rho[:bx.size] - exact).max() < 2e-3


def test_hydrostatic_mode_ignores_the_density_gradient():
    """Under a thin film whose density gradient is steep (as in a swash whose particles are
    compressed against the beach) the gradient mode extrapolates the gradient over the particle's
    distance from its ghost node, the hydrostatic mode does not: rho_b is the Tait inverse of
    p(rho_g) + rho0 g (z_g - z_b), rho_g the corrected system's value at the ghost node (the linear
    field's own, to round-off)."""
    fx, fz = _lattice(31, 3)
    frho = RHO0 + 2000.0 * (0.09 - fz)  # 0.09 m: the field rises towards the bed
    bx, bz = np.array([15 * DX]), np.array([-2.5 * DX])
    ghost_z = DX - bz
    gradient, _ = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), (bx, ghost_z))
    hydrostatic, counts = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), (bx, ghost_z), **HYDROSTATIC)
    rho_g = RHO0 + 2000.0 * (0.09 - ghost_z[0])
    assert gradient.rho[0] == pytest.approx(RHO0 + 2000.0 * (0.09 - bz[0]), rel=1e-9)
    assert counts.tolist() == [1, 0, 0]
    expected = _tait_inverse(_tait(rho_g) + RHO0 * GRAVITY * (ghost_z[0] - bz[0]))
    assert hydrostatic.rho[0] == pytest.approx(expected, rel=1e-12)
    assert hydrostatic.rho[0] < gradient.rho[0] - 100.0


def test_the_scaled_condition_number_is_that_of_the_matrix():
    """mDBC2's test, dx^2 ||A||_inf ||A^-1||_inf, from the cofactors against NumPy's inverse: the
    same to round-off (1e-12 relative) on random matrices."""
    from mpisph.physics.mdbc import _SUMS, _scaled_condition

    rng = np.random.default_rng(3)
    for _ in range(5):
        a = rng.normal(size=(3, 3))
        sums = np.zeros(_SUMS)
        sums[:9] = a.ravel()
        expected = DX ** 2 * np.abs(a).sum(axis=1).max() * np.abs(np.linalg.inv(a)).sum(axis=1).max()
        assert _scaled_condition(sums, np.linalg.det(a), DX) == pytest.approx(expected, rel=1e-12)


def test_hydrostatic_mode_on_a_barely_wet_ghost_node_takes_the_shepard_value_floored_at_rho0():
    """Sum V_j W below 0.1 (one particle at the edge of the support): the Shepard density, floored at
    rho0 (mDBC2 keeps such a node from pulling), then the clone."""
    gx, gz = 0.3, 0.4
    x, z, rho = np.array([gx + 1.8 * H]), np.array([gz]), np.array([990.0])
    out, counts = _correct((x, z, rho, 0 * x, 0 * x), ([gx], [gz - DX]), ([gx], [gz]), **HYDROSTATIC)
    assert counts.tolist() == [0, 1, 0]
    assert out.rho[0] == pytest.approx(_tait_inverse(RHO0 * GRAVITY * DX), rel=1e-12)


def _shepard(ghost, x, z, rho, kernel="cubic_spline"):
    k = KERNELS[kernel]
    w = k.w(np.hypot(x - ghost[0], z - ghost[1]) / H) / H ** 2
    m = RHO0 * DX * DX
    return np.sum(m * w) / np.sum(m / rho * w)


@pytest.mark.parametrize("count", [1, 2, 3])
def test_too_few_fluid_neighbours_fall_back_to_the_shepard_value(count):
    """One fluid neighbour makes A_g of rank one, two make it rank two, and three on one line do
    too (A_g = sum V_j [W, W_x, W_z]_j [1, x_gj, z_gj]_j^T): det A_g is zero up to round-off, far
    below 1e-3, and the density is the Shepard value, a ratio of sums of three terms at most,
    computed here from the kernel's w: 1e-12 relative is some 1000 ulps."""
    gx, gz = 0.3, 0.4
    x = gx + np.array([0.5, -0.4, 1.4])[:count] * H
    z = gz + np.array([0.3, -0.24, 0.84])[:count] * H  # on one line through the first
    rho = np.array([1010.0, 995.0, 1003.0])[:count]
    out, counts = _correct((x, z, rho, 0 * x, 0 * x), ([gx], [gz - DX]), ([gx], [gz]))
    assert counts.tolist() == [0, 1, 0]
    assert out.branch[0] == SHEPARD
    assert out.rho[0] == pytest.approx(_shepard((gx, gz), x, z, rho), rel=1e-12)


def test_a_determinant_limit_of_1e3_forces_the_shepard_value():
    """DualSPHysics' switch to zeroth order: with the limit above any det A_g (1 for a full
    support) the same linear field gives the Shepard value at the ghost node, which is not the
    field's value at the boundary particle (it misses by the gradient times 2 DX = 16 kg/m^3)."""
    fx, fz = _lattice(31, 14)
    frho = _linear(fx, fz)
    bx, bz, ghost = np.array([15 * DX]), np.array([-0.5 * DX]), (np.array([15 * DX]), np.array([1.5 * DX]))
    out, counts = _correct((fx, fz, frho, 0 * fx, 0 * fx), (bx, bz), ghost, determinant_limit=1e3)
    assert counts.tolist() == [0, 1, 0]
    assert out.rho[0] == pytest.approx(_shepard((bx[0], 1.5 * DX), fx, fz, frho), rel=1e-12)
    assert abs(out.rho[0] - _linear(bx, bz)[0]) > 10.0


def test_no_fluid_gives_rho0_and_the_wall_velocity():
    """A ghost node with no fluid in its support: rho0, v_g = 0 and v_b = v_wall in any mode."""
    fx, fz = _lattice(5, 5)
    out, counts = _correct((fx, fz, _linear(fx, fz), 0 * fx + 0.3, 0 * fx), ([3.0], [3.0]), ([3.0], [3.1]),
                           mode="no_slip", wall=([0.2], [0.0]))
    assert counts.tolist() == [0, 0, 1]
    assert out.branch[0] == NO_FLUID and out.rho[0] == RHO0
    assert (out.ghost_u[0], out.ghost_w[0]) == (0.0, 0.0) and (out.u[0], out.w[0]) == (0.2, 0.0)


# -- the velocity --------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["original", "no_slip", "free_slip"])
def test_velocity_modes_on_a_uniform_flow(mode):
    """A uniform flow's Shepard mean is the flow (a ratio of two sums of the same terms: 1e-14
    relative, some 50 ulps). The modes' defining properties, with a moving wall (the paddle's
    velocity) and a slope's normal: original keeps v_wall; no-slip makes the mean of v_b and v_g
    v_wall; free-slip keeps v_g's tangential part and reverses its normal part relative to the wall."""
    fx, fz = _lattice(31, 14, jitter=0.2)
    flow = np.array([0.3, -0.1])
    wall = np.array([0.2, 0.0])
    n = np.array([-0.05, 1.0]) / np.hypot(0.05, 1.0)
    t = np.array([n[1], -n[0]])
    bx, bz = np.array([15 * DX]), np.array([-DX])
    out, _ = _correct((fx, fz, _linear(fx, fz), 0 * fx + flow[0], 0 * fx + flow[1]), (bx, bz), (bx, 2 * DX - bz),
                      mode=mode, normals=([n[0]], [n[1]]), wall=([wall[0]], [wall[1]]))
    v_g = np.array([out.ghost_u[0], out.ghost_w[0]])
    v_b = np.array([out.u[0], out.w[0]])
    assert v_g == pytest.approx(flow, rel=1e-14)
    if mode == "original":
        assert np.array_equal(v_b, wall)
    elif mode == "no_slip":
        assert (v_b + v_g) / 2 == pytest.approx(wall, abs=1e-15)
    else:
        assert v_b @ t == pytest.approx(v_g @ t, abs=1e-15)
        assert (v_b - wall) @ n == pytest.approx(-(v_g - wall) @ n, abs=1e-15)
        assert abs((v_g - wall) @ n) > 0.05  # the normal part is there to be reversed


# -- ranks ---------------------------------------------------------------------------------------------


def test_only_owned_boundary_particles_are_computed_from_all_local_fluid():
    """Boundary particles among the ghost copies are not computed, fluid among them is used: with
    half the fluid and one boundary particle moved behind n_owned the owned boundary particle gets
    bitwise the same result, as the sums run in the binning's global-id order."""
    fx, fz = _lattice(31, 14, jitter=0.2)
    frho = _linear(fx, fz) + 3.0 * np.sin(40 * fx)
    fluid = (fx, fz, frho, np.cos(30 * fz), 0 * fx)
    bx, bz = np.array([15 * DX, 16 * DX]), np.array([-DX, -DX])
    ghosts = (bx, DX - bz)
    alone, counts = _correct(fluid, (bx, bz), ghosts, mode="no_slip")
    half = fx.size // 2
    # owned: the first boundary particle and half the fluid; ghost copies: the other two halves
    order = np.concatenate([[0], 2 + np.arange(half), [1], 2 + np.arange(half, fx.size)])
    split, split_counts = _correct(fluid, (bx, bz), ghosts, mode="no_slip", n_owned=1 + half, order=order)
    assert counts.tolist() == [2, 0, 0] and split_counts.tolist() == [1, 0, 0]
    assert split.rho.size == 1 + half
    for name in ("rho", "u", "w", "ghost_u", "ghost_w"):
        assert getattr(split, name)[0] == getattr(alone, name)[0]


# -- on the builder's particles ------------------------------------------------------------------------


def _direct_mdbc(p, kernel, h, rho0):
    """mDBC of every boundary particle by a plain sum over all fluid particles (numpy), its 3 x 3
    systems solved by numpy.linalg: an independent reference for the kernel's cell traversal."""
    k = KERNELS[kernel]
    fluid = p["kind"] == FLUID
    fx, fz, frho, fu = p["x"][fluid], p["z"][fluid], p["rho"][fluid], p["u"][fluid]
    vol = p["mass"][fluid] / frho
    rho, ghost_u, branch = {}, {}, {}
    for b in np.nonzero(~fluid)[0]:
        xg, zg = p["x"][b] + p["ghost_dx"][b], p["z"][b] + p["ghost_dz"][b]
        sx, sz = fx - xg, fz - zg
        q = np.hypot(sx, sz) / h
        near = q < k.support
        if not near.any():
            rho[b], ghost_u[b], branch[b] = rho0, 0.0, NO_FLUID
            continue
        w = k.w(q[near]) / h ** 2
        g = k.g(q[near]) / h ** 4
        rows = np.array([w, -sx[near] * g, -sz[near] * g])
        cols = np.array([np.ones(w.size), sx[near], sz[near]])
        a = np.einsum("j,rj,cj->rc", vol[near], rows, cols)
        rhs = rows @ p["mass"][fluid][near]
        if abs(np.linalg.det(a)) >= 1e-3:
            rho_g, gx, gz = np.linalg.solve(a, rhs)
            rho[b] = rho_g - p["ghost_dx"][b] * gx - p["ghost_dz"][b] * gz
            branch[b] = FIRST_ORDER
        else:
            rho[b], branch[b] = rhs[0] / a[0, 0], SHEPARD
        ghost_u[b] = np.sum(vol[near] * w * fu[near]) / a[0, 0]
    return rho, ghost_u, branch


def _run_on_build(p, domain, case, mode="original"):
    k = KERNELS[case.particles.kernel]
    cell = k.support * case.h
    n = p["x"].size
    grid = local_grid(p["x"], domain.x_min, cell / COLUMNS_PER_SUPPORT)
    nodes = ghost_nodes(p["x"], p["z"], boundary_geometry_of(p), np.zeros(n), np.zeros(n))
    out = empty_result(n)
    counts = mdbc_correction(n, particles_of(p), nodes, grid, mdbc_parameters(k.kid, case.h, k.support,
                                                                             case.physics.rho0, mode), out)
    return out, counts


def test_the_cell_traversal_finds_every_fluid_neighbour_of_a_ghost_node():
    """In the still-water tank, with a density and velocity that vary (not linear, so every
    neighbour counts), the kernel agrees with a plain sum over all fluid particles on every boundary
    particle and branch. The two differ only in the order of the sums and in the 3 x 3 solver
    (Cramer's rule, LU): round-off, bounded as in the linear test, 1e-12 relative to the density
    (the largest difference seen is 2.7e-12 kg/m^3); the velocity, a Shepard mean of |u| <= 0.1 m/s,
    to 1e-13 m/s, the same 1e-12 relative."""
    case = load_case("run/still_water.toml")
    p, domain = flume.build(case)
    fluid = p["kind"] == FLUID
    p["rho"] = np.where(fluid, p["rho"] + 2.0 * np.sin(13.0 * p["x"]) * np.cos(7.0 * p["z"]), p["rho"])
    p["u"] = np.where(fluid, 0.1 * np.sin(11.0 * p["z"] + 3.0 * p["x"]), 0.0)
    out, counts = _run_on_build(p, domain, case)
    rho, ghost_u, branch = _direct_mdbc(p, case.particles.kernel, case.h, case.physics.rho0)
    boundary = np.array(sorted(rho))
    assert np.array_equal(out.branch[boundary], [branch[b] for b in boundary])
    assert np.allclose(out.rho[boundary], [rho[b] for b in boundary], rtol=1e-12, atol=0)
    assert np.allclose(out.ghost_u[boundary], [ghost_u[b] for b in boundary], rtol=0, atol=1e-13)
    # every branch occurs: the bed and the walls under water, their top near the surface, above it
    assert min(counts) > 0 and counts.sum() == boundary.size


def test_still_water_bed_density_converges_to_hydrostatic_at_second_order():
    """English et al.'s still-water check, as a convergence rate: with the builder's hydrostatic
    fluid in the tank, the first bed layer's density misses the hydrostatic density of its own depth
    only by the Tait profile's curvature over the ghost node's neighbourhood, which scales as
    (support + ghost offset)^2, so as dx^2 on the builder's self-similar lattice. Halving dx twice,
    the observed order is 2 within 0.1 (the next term is smaller by the neighbourhood over the
    profile's own length, c0^2 / g); a zeroth-order (Shepard) value would converge at order 1."""
    errors = []
    for dx in (0.02, 0.01, 0.005):
        case = load_case("run/still_water.toml", overrides=[parse_override(f"particles.dx={dx}")])
        p, domain = flume.build(case)
        out, _ = _run_on_build(p, domain, case)
        ph = case.physics
        exact = hydrostatic_density(domain.still_water - p["z"], ph.rho0, ph.gravity, case.c0, ph.gamma)
        first_layer = (p["kind"] == WALL) & (p["z"] == 0.0) & (p["x"] > 0.2) & (p["x"] < 0.8)
        assert np.all(out.branch[first_layer] == FIRST_ORDER)
        errors.append(np.abs(out.rho[first_layer] - exact[first_layer]).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.1), (errors, orders)


# -- the builder's boundary geometry ------------------------------------------------------------------


def _build_before_mdbc(case, stroke=0.0):
    """geometry.flume.build's body (and its _boundaries') as they were before the boundary geometry
    was added: everything build returned then must be bitwise what it returns now."""
    g, dx = case.geometry, case.particles.dx
    support = KERNELS[case.particles.kernel].support * case.h
    bed_x, bed_z = bed_polyline(g)
    thickness = 0.5 * dx * (g.boundary_layers - 1)
    behind = stroke / 2.0 + thickness + 2.0 * dx if g.kind == "flume" else 0.0
    if g.kind != "flume":
        outline = [(0.0, g.height), (0.0, 0.0), (g.length, 0.0), (g.length, g.height)]
        wx, wz = flume._layers(np.array(outline), dx, -1, g.boundary_layers)
        px, pz = np.empty(0), np.empty(0)
    else:
        floor = ([(-behind, 0.0)] if behind > 0 else []) + list(zip(bed_x, bed_z))
        wx, wz = flume._layers(np.array(floor + [(g.length, g.height)]), dx, -1, g.boundary_layers)
        px, pz = flume._layers(np.array([(0.0, g.height), (0.0, 0.0)]), dx, -1, g.boundary_layers)
    surface = g.column_height if g.kind == "dam_break" else g.water_depth
    fx, fz = flume._fluid(g, dx, bed_x, bed_z, surface)
    x, z = np.concatenate([fx, wx, px]), np.concatenate([fz, wz, pz])
    kind = np.concatenate([np.full(fx.size, FLUID), np.full(wx.size, WALL), np.full(px.size, PADDLE)])
    n = x.size
    rho0 = case.physics.rho0
    particles = {"x": x.astype(np.float64), "z": z.astype(np.float64), "u": np.zeros(n), "w": np.zeros(n),
                 "rho": hydrostatic_density(surface - z, rho0, case.physics.gravity, case.c0, case.physics.gamma),
                 "mass": np.full(n, rho0 * dx * dx), "kind": kind.astype(np.int8),
                 "gid": np.arange(n, dtype=np.int64), "x_rest": x.astype(np.float64).copy()}
    domain = Domain(
        x_min=-behind - thickness - 2 * support, x_max=g.length + thickness + 2 * support,
        z_min=min(0.0, float(bed_z.min())) - thickness - 2 * support, z_max=2.0 * g.height + 2 * support,
        bed_x=tuple(np.concatenate([[-behind], bed_x]) if behind > 0 else bed_x),
        bed_z=tuple(np.concatenate([[0.0], bed_z]) if behind > 0 else bed_z),
        still_water=surface if g.kind != "dam_break" else 0.0)
    return particles, domain


@pytest.mark.parametrize("path, stroke", [("run/still_water.toml", 0.0), ("run/dam_break.toml", 0.0),
                                          ("run/depadova_test1.toml", 0.1174)])
def test_build_returns_what_it_did_bitwise_and_the_boundary_geometry(path, stroke):
    case = load_case(path)
    before, domain_before = _build_before_mdbc(case, stroke)
    now, domain = flume.build(case, stroke)
    assert list(now) == list(before) + list(BOUNDARY_FIELDS)
    for name, values in before.items():
        assert now[name].dtype == values.dtype and now[name].tobytes() == values.tobytes(), name
    assert dataclasses.astuple(domain) == dataclasses.astuple(domain_before)
    fluid = now["kind"] == FLUID
    assert all(np.all(now[name][fluid] == 0.0) for name in BOUNDARY_FIELDS)


def _unit_and_along_the_offset(p, boundary):
    """Every normal is a unit vector (4 ulps) pointing along the ghost offset (a few ulps of 1)."""
    nx, nz = p["normal_x"][boundary], p["normal_z"][boundary]
    gx, gz = p["ghost_dx"][boundary], p["ghost_dz"][boundary]
    assert np.abs(np.hypot(nx, nz) - 1.0).max() <= 4 * EPS
    length = np.hypot(gx, gz)
    assert length.min() > 0
    assert np.abs(nx - gx / length).max() <= 4 * EPS and np.abs(nz - gz / length).max() <= 4 * EPS


def test_tank_ghost_nodes_mirror_through_the_interface():
    """The tank's water side of the interface is the box [dx/2, L - dx/2] x [dx/2, oo), so a
    particle's nearest interface point is its position clipped to the box (an independent
    construction), a corner's the box's corner. Coordinates of a metre with a few roundings: 1e-12 m.
    Six layers, as the flume cases have, for deep corner particles."""
    case = load_case("run/still_water.toml", overrides=[parse_override("geometry.boundary_layers=6")])
    p, _ = flume.build(case)
    half, length = 0.5 * case.particles.dx, case.geometry.length
    boundary = p["kind"] != FLUID
    x, z = p["x"][boundary], p["z"][boundary]
    qx, qz = np.clip(x, half, length - half), np.maximum(z, half)
    gx, gz = x + p["ghost_dx"][boundary], z + p["ghost_dz"][boundary]
    assert np.abs(gx - (2 * qx - x)).max() < 1e-12 and np.abs(gz - (2 * qz - z)).max() < 1e-12
    tol = 1e-12
    assert np.all((gx > half - tol) & (gx < length - half + tol) & (gz > half - tol))  # inside the walls
    _unit_and_along_the_offset(p, boundary)
    nx, nz = p["normal_x"][boundary], p["normal_z"][boundary]
    bed = (x > half - tol) & (x < length - half + tol)
    left, right = (x < half) & (z > half - tol), (x > length - half) & (z > half - tol)
    corner = ~bed & (z < half - tol)  # nearest to a corner of the box, not to one of its sides
    assert bed.sum() > 0 and left.sum() > 0 and right.sum() > 0 and corner.sum() > 0
    assert np.allclose(nx[bed], 0.0, atol=1e-12) and np.allclose(nz[bed], 1.0, atol=1e-12)
    assert np.allclose(nx[left], 1.0, atol=1e-12) and np.allclose(nx[right], -1.0, atol=1e-12)
    assert np.all((np.abs(nx[corner]) > 1e-3) & (nz[corner] > 1e-3))  # towards the corner, into the water


def _half_planes(case):
    """The water side of the flume's interfaces as half-planes n . r >= c (inward unit normals n):
    the flat bed, the 1:20 slope from x = 11.88 m, the end wall, and the paddle's face at rest."""
    g, half = case.geometry, 0.5 * case.particles.dx
    (x0, x1, x2), (z0, z1, z2) = g.bottom_x, g.bottom_z
    slope = np.array([-(z2 - z1), x2 - x1]) / np.hypot(x2 - x1, z2 - z1)
    walls = {"bed": (np.array([0.0, 1.0]), z0 + half),
             "slope": (slope, slope @ np.array([x1, z1]) + half),
             "end": (np.array([-1.0, 0.0]), -g.length + half)}
    paddle = {"bed": walls["bed"], "paddle": (np.array([1.0, 0.0]), x0 + half)}
    return walls, paddle


def _check_projection(r, q, planes, tol=1e-12):
    """q is the nearest point to r of the convex region the half-planes bound (the KKT conditions of
    that projection): q inside, on at least one and at most two of the lines (a corner), and r - q
    a non-negative combination of the outward normals of those. Returns the names active at each q.
    tol: coordinates of up to 30 m through a few roundings (an ulp of 30 m is 3.6e-15 m)."""
    normals = np.array([n for n, _ in planes.values()])
    offsets = np.array([c for _, c in planes.values()])
    slack = q @ normals.T - offsets
    assert slack.min() > -tol
    active = slack < tol
    assert np.all((active.sum(axis=1) >= 1) & (active.sum(axis=1) <= 2))
    out = r - q
    for rows in (active.sum(axis=1) == 1, active.sum(axis=1) == 2):
        idx = np.nonzero(active[rows])[1].reshape(rows.sum(), -1)
        if not rows.any():
            continue
        n = normals[idx]  # (m, k, 2): the k active inward normals of each of m particles
        # r - q = -sum_k lam_k n_k in the least-squares sense, then exactly and with lam >= 0
        gram = np.einsum("mkd,mld->mkl", n, n)
        lam = np.linalg.solve(gram, np.einsum("mkd,md->mk", n, -out[rows])[..., None])[..., 0]
        assert np.all(lam > -tol)
        assert np.abs(np.einsum("mk,mkd->md", lam, n) + out[rows]).max() < tol
    names = np.array(list(planes))
    return ["+".join(names[a]) for a in active]


def test_flume_ghost_nodes_mirror_through_the_interface():
    """Test 1's flume: every wall and paddle particle's ghost node is its mirror image through its
    nearest point of the interface (|r_g - r_b| = 2 x the distance), checked by the projection's
    optimality conditions against the half-planes of the geometry; the normals are the bed's,
    the slope's, the end wall's and the paddle's, and bisect the corners between them."""
    case = load_case("run/depadova_test1.toml")
    p, _ = flume.build(case, stroke=0.1174)
    walls, paddle = _half_planes(case)
    for kind, planes in ((WALL, walls), (PADDLE, paddle)):
        mine = p["kind"] == kind
        r = np.column_stack([p["x"][mine], p["z"][mine]])
        offset = np.column_stack([p["ghost_dx"][mine], p["ghost_dz"][mine]])
        active = np.array(_check_projection(r, r + 0.5 * offset, planes))
        ghost = r + offset
        for n, c in planes.values():
            assert np.all(ghost @ n - c > -1e-12)  # the ghost node is in the water region
        _unit_and_along_the_offset(p, mine)
        normal = np.column_stack([p["normal_x"][mine], p["normal_z"][mine]])
        faces, corners = ({"bed", "slope", "end"}, {"bed+slope", "slope+end"}) if kind == WALL else \
            ({"paddle"}, {"bed+paddle"})
        assert set(active) == faces | corners
        for name in faces:
            assert np.abs(normal[active == name] - planes[name][0]).max() < 1e-12, name
        for pair in corners:  # into the water from both faces: between their normals
            for name in pair.split("+"):
                assert np.all(normal[active == pair] @ planes[name][0] > 0), pair
    # the paddle's offsets hold wherever it is in its stroke: its ghost nodes mirror through its
    # moved face and the level bed (x_rest + X(t) + ghost_dx, as physics/mdbc.ghost_nodes takes them)
    mine = p["kind"] == PADDLE
    offset = np.column_stack([p["ghost_dx"][mine], p["ghost_dz"][mine]])
    for stroke_x in (-0.1174 / 2, 0.1174 / 2):
        r = np.column_stack([p["x_rest"][mine] + stroke_x, p["z"][mine]])
        moved = dict(paddle, paddle=(paddle["paddle"][0], paddle["paddle"][1] + stroke_x))
        _check_projection(r, r + 0.5 * offset, moved)
