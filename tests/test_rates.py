"""The vectorised gather-form pair loop (physics/rates.py) against the scatter loop it replaced
(tests/reference_rates.py), on lattice and random particle sets, still and flowing.

Both sum the same pair terms over the same pairs in different orders and found in different ways:
the gather loop takes every directed pair from the particle that receives it, in vector lanes, from
height windows of columns half a support wide; the reference visits each pair once from square
cells one support wide. A sum of N terms reordered
changes by at most about N eps sum|terms|; with N ~ 100 neighbours, terms up to ten times the
field's typical size and eps = 2.2e-16 that is ~2e-12 of the field's RMS. The tolerance is 1e-10 of
the RMS: 50 times that bound, far below any physical difference (a term left out or counted twice
changes a rate by ~1e-2 of its RMS). The largest |mu_ab| is a maximum, the same in any order: it
may differ only by where a fused multiply-add falls in v.r = vx rx + vz rz, a rounding of eps |v||r|,
large against mu itself where v.r cancels: 1e-13 of the largest mu. Pair counts are exact.
"""

import numpy as np
import pytest
from mpi4py import MPI
from reference_rates import compute_rates as reference_rates
from reference_rates import reference_grid

from mpisph.config import load_case, parse_override
from mpisph.physics.neighbours import Grid
from mpisph.physics.rates import PairParameters, compute_rates, empty_rates
from mpisph.solver.simulation import Simulation
from mpisph.state import FLUID, WALL, Particles, particles_of

KERNELS = ("cubic_spline", "wendland_c2", "quintic_spline", "gaussian")


def _both(n_owned, particles, grid, params, shifting):
    new, old = empty_rates(n_owned, shifting), empty_rates(n_owned, shifting)
    directed = compute_rates(n_owned, particles, grid, params, shifting, new)
    cells = reference_grid(particles.x, particles.z, params.support * params.h)
    unordered = reference_rates(n_owned, particles, cells, params, shifting, old)
    return new, old, directed, unordered


def _assert_close(new, old, shifting):
    for name in ("drho", "ax", "az", "xu", "xw"):
        a, b = getattr(new, name), getattr(old, name)
        scale = np.sqrt(np.mean(b * b))
        assert np.allclose(a, b, rtol=0, atol=1e-10 * scale), name
    assert np.allclose(new.mu, old.mu, rtol=1e-14, atol=1e-13 * old.mu.max())
    if shifting:
        for column in range(3):
            scale = np.sqrt(np.mean(old.shift[:, column] ** 2))
            assert np.allclose(new.shift[:, column], old.shift[:, column], rtol=0, atol=1e-10 * scale)
        assert np.array_equal(new.shift[:, 3], old.shift[:, 3])


def _flume_state(kernel, flowing, *sets):
    case = load_case("run/depadova_test1.toml", overrides=[parse_override(s) for s in (
        f"particles.kernel={kernel}", "geometry.length=3.0", "geometry.bottom_x=[0.0, 1.5, 3.0]",
        "geometry.bottom_z=[0.0, 0.0, 0.3]", "geometry.boundary_layers=8", "gauges.elevation_sections=[]",
        "gauges.elevation_x=[]", "gauges.velocity_sections=[]", "gauges.profile_spacing=0", *sets)])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    f = sim.fields
    if flowing:  # a jittered lattice with random velocities and densities, as in a breaking wave
        rng = np.random.default_rng(11)
        fluid = f["kind"] == FLUID
        dx = case.particles.dx
        f["x"][fluid] += rng.uniform(-0.25, 0.25, fluid.sum()) * dx
        f["z"][fluid] += rng.uniform(-0.25, 0.25, fluid.sum()) * dx
        f["u"][fluid] = rng.normal(0.0, 0.5, fluid.sum())
        f["w"][fluid] = rng.normal(0.0, 0.3, fluid.sum())
        f["rho"] *= 1.0 + rng.normal(0.0, 2e-3, f["rho"].size)
    local, n_owned, grid = sim.local_particles(f)
    return sim, particles_of(local), n_owned, grid


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("flowing", [False, True])
def test_the_gather_loop_gives_the_scatter_loops_rates_on_a_flume(kernel, flowing):
    """A 3 m flume with its bed, slope, end wall and paddle (delta-SPH on, as in Test 1)."""
    sim, particles, n_owned, grid = _flume_state(kernel, flowing, "physics.delta=0.1")
    new, old, directed, unordered = _both(n_owned, particles, grid, sim.pair_parameters, False)
    assert directed == 2 * unordered
    _assert_close(new, old, False)


@pytest.mark.parametrize("kernel", ["cubic_spline", "quintic_spline"])
def test_xsph_shifting_and_boundary_viscosity_agree_too(kernel):
    sim, particles, n_owned, grid = _flume_state(kernel, True, "physics.xsph=0.5", "physics.shifting=2",
                                                 "physics.boundary_viscosity_factor=0.5", "physics.delta=0")
    new, old, directed, unordered = _both(n_owned, particles, grid, sim.pair_parameters, True)
    assert directed == 2 * unordered
    _assert_close(new, old, True)


def test_a_random_cloud_of_fluid_and_boundary_particles():
    """Particles at random (not a lattice), a third of them boundary particles: which pairs
    interact (not two boundary particles) and the cell ranges at the grid's edges."""
    rng = np.random.default_rng(5)
    n, h = 3000, 0.02
    x = rng.uniform(0.0, 1.0, n)
    z = rng.uniform(0.0, 0.5, n)
    kind = np.where(rng.random(n) < 0.33, WALL, FLUID).astype(np.int8)
    particles = Particles(x, z, rng.normal(0, 0.5, n), rng.normal(0, 0.5, n), 1000.0 + rng.normal(0, 3, n),
                          np.full(n, 0.4), kind, rng.permutation(n).astype(np.int64))
    support = 2.0 * h
    grid = Grid(-support, support / 2, 0, int(2.0 / support) + 6)
    params = PairParameters(1, h, 2.0, 1000.0, 20.0 ** 2 * 1000.0 / 7.0, 7.0, 20.0, 9.81, 0.05, 0.3, 0.0, 0.1, True)
    for n_owned in (n, 2000):  # all owned, or the last third ghosts
        new, old, directed, unordered = _both(n_owned, particles, grid, params, False)
        _assert_close(new, old, False)
        r = np.hypot(x[:n_owned, None] - x[None, :], z[:n_owned, None] - z[None, :])
        fluid = kind == FLUID
        received = (r < support) & (fluid[:n_owned, None] | fluid[None, :])
        received[np.arange(n_owned), np.arange(n_owned)] = False
        assert directed == received.sum()
