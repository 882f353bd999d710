"""The wave flume: geometry, piston stroke, gauges and the generated wave against linear theory."""

import math

import numpy as np
import pytest
from mpi4py import MPI

from mpisph.analysis import heights_per_period
from mpisph.config import load_case, parse_override
from mpisph.errors import CaseError
from mpisph.geometry.flume import build
from mpisph.geometry.gauges import make_gauges
from mpisph.solver.loop import run_in_memory
from mpisph.solver.sampling import GaugeSampler
from mpisph.solver.simulation import Simulation
from mpisph.state import FLUID, PADDLE, WALL
from mpisph.wavemaker.linear import piston_stroke, wavenumber
from mpisph.wavemaker.piston import Piston

TEST1 = "run/depadova_test1.toml"


def _case(*sets, path=TEST1):
    return load_case(path, overrides=[parse_override(s) for s in sets])


def test_stroke_for_the_seed_wave():
    # Biesel: H/S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd) = 0.937 at d = 0.70 m, T = 2 s
    assert piston_stroke(0.11, 2.0, 0.70) == pytest.approx(0.1174, abs=5e-4)
    assert 2 * math.pi / wavenumber(2.0, 0.70) == pytest.approx(4.624, abs=2e-3)


def test_piston_ramp_is_smooth():
    paddle = Piston(0.1174, 2.0, 4.0)
    t = np.linspace(0, 8, 8001)
    x = np.array([paddle.position(s) for s in t])
    v = np.array([paddle.velocity(s) for s in t])
    assert x[0] == 0 and v[0] == 0
    assert np.allclose(np.gradient(x, t), v, atol=2e-4)  # velocity is the derivative of position
    assert np.max(np.abs(x[t > 4])) == pytest.approx(0.1174 / 2, rel=1e-3)


def test_test1_geometry_counts_and_clearances():
    case = _case()
    particles, domain = build(case, stroke=0.1174)
    kind = particles["kind"]
    n_fluid = int(np.sum(kind == FLUID))
    assert 25000 < n_fluid < 29000
    # the paper's about 30,000 particles in all count SPHysics' two boundary layers
    two_layers = build(_case("geometry.boundary_layers=2"), stroke=0.1174)[0]["kind"].size
    assert 28000 < two_layers < 32000
    assert np.sum(kind == PADDLE) > 0 and np.sum(kind == WALL) > 0
    fluid = kind == FLUID
    x, z = particles["x"][fluid], particles["z"][fluid]
    # every fluid particle at least dx/2 from every boundary particle
    bx, bz = particles["x"][~fluid], particles["z"][~fluid]
    dx = case.particles.dx
    nearest = np.full(x.size, np.inf)
    for k in range(0, bx.size, 500):
        d = np.hypot(x[:, None] - bx[None, k:k + 500], z[:, None] - bz[None, k:k + 500]).min(axis=1)
        nearest = np.minimum(nearest, d)
    assert nearest.min() >= 0.5 * dx * (1 - 1e-6)
    # the bottom layer has no gap where the slope meets the flat part (spacing about dx)
    bed = (kind == WALL) & (particles["z"] < 0.9) & (particles["x"] > 0.1) & (particles["x"] < 29.8)
    first_layer = bed & (np.abs(particles["z"] - domain.bed(particles["x"])) < 1e-9)
    xs = np.sort(particles["x"][first_layer])
    assert np.diff(xs).max() < 1.05 * dx



@pytest.mark.parametrize("boundary", ["dbc", "mdbc"])
def test_the_fluid_fills_the_still_water_down_to_the_bed(boundary):
    """Every lattice column starts within one spacing of the dx/2 clearance from the bed line (no
    row left out, on the flat part or on the slope), and a column over the flat bottom holds
    depth/dx particles from dx/2 up: the water the case states, all of it."""
    case = _case(f"boundary.kind=\"{boundary}\"")
    particles, domain = build(case, stroke=0.1174)
    dx, depth = case.particles.dx, case.geometry.water_depth
    fluid = particles["kind"] == FLUID
    x, z = particles["x"][fluid], particles["z"][fluid]
    columns = np.round(x / dx - 0.5).astype(int)
    lowest = np.full(columns.max() + 1, np.inf)
    np.minimum.at(lowest, columns, z)
    column_x = (np.arange(lowest.size) + 0.5) * dx
    wet = np.isfinite(lowest) & (domain.bed(column_x) < depth - dx)
    # the distance to a straight bed line is the height above it times the cosine of its slope
    slope = (domain.bed(column_x + 0.5 * dx) - domain.bed(column_x - 0.5 * dx)) / dx
    straight = np.abs(np.gradient(slope)) < 1e-9  # away from the toe, where the bed turns
    wet &= straight
    clearance = (lowest[wet] - domain.bed(column_x[wet])) / np.sqrt(1 + slope[wet] ** 2)
    assert clearance.min() >= 0.5 * dx * (1 - 1e-6)
    assert clearance.max() < 1.5 * dx
    flat = np.flatnonzero(wet & (column_x < case.geometry.bottom_x[1] - dx))
    assert np.allclose(lowest[flat], 0.5 * dx)
    rows = np.bincount(columns)[flat]
    assert np.all(rows == round(depth / dx))

def test_boundary_layers_are_staggered_half_a_spacing_apart():
    """Under the flat bottom, layer k lies k dx/2 below the bed line, shifted dx/2 along it from
    layer k - 1, each with spacing dx (Test 1's six layers)."""
    case = _case()
    particles, _ = build(case, stroke=0.1174)
    dx = case.particles.dx
    wall = particles["kind"] == WALL
    flat = wall & (particles["x"] > 1.0) & (particles["x"] < 11.0)
    x, z = particles["x"][flat], particles["z"][flat]
    depths = np.unique(np.round(-z / (0.5 * dx), 6))
    assert depths.tolist() == list(range(case.geometry.boundary_layers))
    first = np.sort(x[z == 0.0])
    for k in depths.astype(int):
        xs = np.sort(x[np.isclose(z, -0.5 * dx * k)])
        assert np.allclose(np.diff(xs), dx, rtol=1e-3)
        shift = ((xs[0] - first[0]) / dx) % 1.0
        assert shift == pytest.approx(0.5 * (k % 2), abs=0.02)


def test_gauges_by_section_and_errors():
    case = _case()
    _, domain = build(case, stroke=0.1174)
    g = make_gauges(case, domain)
    assert g.elevation_x[:5] == pytest.approx([10.56, 19.80, 22.44, 23.32, 24.20])
    assert g.velocity_z == pytest.approx(domain.bed(g.velocity_x) + 0.1)
    with pytest.raises(CaseError, match="outside the flume"):
        make_gauges(_case("gauges.elevation_x=[31.0]"), domain)
    with pytest.raises(CaseError, match="dry beach"):
        make_gauges(_case("gauges.elevation_sections=[40.0]"), domain)
    with pytest.raises(CaseError, match="above the still-water level"):
        make_gauges(_case("gauges.velocity_above_bottom=0.8"), domain)


def test_elevation_gauge_in_a_still_tank_reads_the_still_water_level():
    """A surface gauge in water at rest reads the still-water level within dx/4."""
    case = load_case("run/still_water.toml", overrides=[parse_override("gauges.elevation_x=[0.3, 0.5, 0.71]")])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    sampler = GaugeSampler(sim, None)
    sampler.sample()
    eta = np.array(sampler.gauge_rows[-1][1:])
    assert np.all(np.abs(eta) < case.particles.dx / 4), eta


GAUGE_X = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
# A 10 m flat flume closed by a wall: the reflection from it reaches the gauges only after the
# analysis window (the front reaches the wall at about 7.5 s, its reflection x = 5 m after 10 s).
SHORT_FLUME = ["geometry.length=10.0", "geometry.bottom_x=[0.0]", "geometry.bottom_z=[0.0]",
               "geometry.height=1.0", "gauges.elevation_sections=[]", f"gauges.elevation_x={GAUGE_X}",
               "gauges.velocity_sections=[]", "gauges.profile_spacing=0", "wavemaker.ramp_periods=1",
               "run.t_end=8.0"]


def _phase(t, eta, omega):
    """Phase of the component at omega, by least squares over the samples given."""
    basis = np.stack([np.cos(omega * t), np.sin(omega * t), np.ones(t.size)], 1)
    coef = np.linalg.lstsq(basis, eta, rcond=None)[0]
    return math.atan2(coef[1], coef[0])


@pytest.fixture(scope="module")
def short_flume_run():
    """A 8 s run of the short flume at dx = 0.03 m, shared by the checks below. At twice the
    paper's spacing the SPH wave ran 3.1% long (its phase error shrinks with the spacing), so this
    is the coarsest spacing fit for the wavelength check. The run may lose up to 5% of its fluid so
    that a leak does not stop it before the wavelength check: the leak has its own test below."""
    case = _case(*SHORT_FLUME, "particles.dx=0.03", "particles.h=0.0416", "run.max_lost_fraction=0.05")
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    return case, sim, run_in_memory(sim)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_generated_wave_period_and_wavelength_match_linear_theory(short_flume_run):
    """Period within 1% of 2 s; wavelength from the phase lag along eight gauges 1.5 to 5 m from
    the paddle within 3% of linear theory's 4.62 m, the issue's bounds."""
    case, sim, sampler = short_flume_run
    rows = np.array(sampler.gauge_rows)
    t = rows[:, 0]
    period = case.wavemaker.period
    window = (t >= sim.t - 2 * period - 1e-9)  # the last two whole periods, after the front passed
    omega = 2 * math.pi / period
    phases = np.unwrap([_phase(t[window], rows[window, 1 + k], omega) for k in range(len(GAUGE_X))])
    wavenumber_sph = np.polyfit(GAUGE_X, phases, 1)[0]
    assert 2 * math.pi / wavenumber_sph == pytest.approx(2 * math.pi / wavenumber(2.0, 0.7), rel=0.03)
    # zero up-crossings of the gauge nearest the paddle
    e = rows[window, 1] - rows[window, 1].mean()
    tw = t[window]
    up = np.flatnonzero((e[:-1] < 0) & (e[1:] >= 0))
    crossings = tw[up] - e[up] * (tw[up + 1] - tw[up]) / (e[up + 1] - e[up])
    assert np.mean(np.diff(crossings)) == pytest.approx(period, rel=0.01)


@pytest.mark.slow
def test_no_fluid_through_the_bed_or_the_paddle(short_flume_run):
    """With Test 1's six boundary layers no fluid particle gets past the bed's second layer or behind
    the paddle in 8 s (with SPHysics' two, 142 of 7,600 sank through within 3 s)."""
    case, sim, sampler = short_flume_run
    f = sim.fields
    fluid = f["kind"] == FLUID
    # through the bed: past the outer of its two boundary layers (a particle may settle between them)
    dx = case.particles.dx
    assert np.sum(fluid & (f["z"] < sim.domain.bed(f["x"]) - 0.5 * dx)) == 0 and sim.removed == 0
    assert np.all(f["x"][fluid] > sim.wavemaker.position(sim.t))


RECOMMENDED = "run/depadova_test1_recommended.toml"


@pytest.fixture(scope="module")
def short_flume_recommended_run():
    """The short flume with Test 1's recommended settings (Wendland C2 at dx/h = 0.6 and the rest)
    at dx = 0.03 m, h = dx / 0.6, 8 s."""
    case = load_case(RECOMMENDED, overrides=[parse_override(s) for s in SHORT_FLUME + [
        "particles.dx=0.03", "particles.h=0.05", "run.snapshot_interval=0", "run.checkpoint_interval=0"]])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    return case, sim, run_in_memory(sim)


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_recommended_settings_carry_the_wave(short_flume_recommended_run):
    """Issue 5's first check on a short flume: the wave is carried without loss.

    4 to 5 m from the paddle the height is within 5% of the height at 1.5 and 2 m (two depths out,
    where the evanescent modes have died): linear theory loses nothing on a flat bed (the artificial
    viscosity alpha = 0.002 takes under 0.1% over these 3 m), and 5% is the first check's own
    tolerance. Means over the last two periods and the gauges named, so that the beat of the free
    second harmonic (a few per cent from gauge to gauge) averages out. Measured with the scheme of
    before the kernel correction: 1.1% gained (with delta-SPH instead of the Shepard filter, 1.0%; with
    alpha = 0.01, 1% lost; the cubic spline at dx/h = 0.7213 with alpha = 0.01: 4.7% lost). Not asserted: the height beside the paddle is 5.0%
    below Biesel's transfer function at this spacing (1% at the paper's dx in the full run,
    docs/propagation.md), so the first check proper is made at full resolution only."""
    case, sim, sampler = short_flume_recommended_run
    rows = np.array(sampler.gauge_rows)
    heights = heights_per_period(rows[:, 0], rows[:, 1:], case.wavemaker.period, sim.t, 2).mean(axis=0)
    x = np.array(GAUGE_X)
    near = heights[(x >= 1.5) & (x <= 2.0)].mean()
    far = heights[(x >= 4.0) & (x <= 5.0)].mean()
    assert far == pytest.approx(near, rel=0.05)
    assert sim.removed == 0


@pytest.mark.parametrize("case_file", ["run/depadova_test1.toml", "run/depadova_test2.toml",
                                       "run/depadova_test1_recommended.toml", "run/depadova_test1_recommended_dx011.toml"])
def test_the_flume_cases_fill_the_kernel_support_behind_the_bed(case_file):
    """The layers reach as far behind the bed line as the kernel reaches from the first fluid row
    (dx/2 above it): (layers - 1) dx/2 >= support - dx/2, with the kernel's own support (3h for the
    quintic spline and the Gaussian, 2h for the others). SPHysics' two layers do not, and mpisph says so."""
    from mpisph.geometry.domain import boundary_note, layers_to_fill_support
    from mpisph.physics.kernels import KERNELS

    case = load_case(case_file)
    support = KERNELS[case.particles.kernel].support * case.h
    needed = layers_to_fill_support(support, case.particles.dx)
    assert 0.5 * (needed - 1) >= support / case.particles.dx - 0.5 > 0.5 * (needed - 2)
    assert boundary_note(case.geometry, support, case.particles.dx) is None
    two_layers = load_case(case_file, overrides=[parse_override("geometry.boundary_layers=2")])
    note = boundary_note(two_layers.geometry, support, case.particles.dx)
    assert note is not None and f"{needed} layers fill the support" in note
