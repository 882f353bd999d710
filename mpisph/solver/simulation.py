"""The particles of one rank's strip and the step that advances them.

A Simulation owns this rank's fields, the decomposition and the integrator; a step takes the pair
sums it needs (each after a halo exchange), chooses the Monaghan & Kos time step from the first,
lets the integrator advance, moves the paddle, removes escaped particles, migrates and checks the
state on every rank. The run loop (solver/loop.py) adds the gauges, output and progress around it.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..errors import CaseError, Interrupted, RunError
from ..geometry.flume import build, fill_level
from ..geometry.gauges import make_gauges
from ..parallel.decomposition import Decomposition
from ..physics.correction import CORRECTION_WALLS
from ..physics.damping import damp_velocities
from ..physics.eos import hydrostatic_density, tait_b
from ..physics.interpolation import surface_elevations
from ..physics.kernels import KERNELS
from ..physics.neighbours import COLUMNS_PER_SUPPORT, local_grid
from ..physics.rates import PairParameters, empty_rates, prepare
from ..physics.schemes import pair_sum_function, uses_pre_pass
from ..physics.shepard import shepard_density
from ..physics.timestep import time_step
from ..state import FIELDS, FLUID, PADDLE, count_by_kind, owned_then_ghosts, particles_of
from ..wavemaker.absorption import ActiveAbsorber
from ..wavemaker.piston import make_wavemaker
from . import health
from .boundaries import make_boundary
from .integrators import make_integrator
from .memory import keep_freed_memory
from .schedule import Schedule
from .threads import ThreadTeam, threads_from_environment

# Called at the end of every step, after migration and before the check, with the Simulation: the
# tests install fault injections here. Empty in a run.
STEP_HOOKS = []
TIMERS = ("neighbours_and_forces", "integration", "gauges", "output", "shepard")


def check_density_band(case) -> None:
    """CaseError if physics.density_band is narrower than the hydrostatic density range of the water
    at rest: the run would stop at step 0 with a message about instability."""
    g, ph = case.geometry, case.physics
    water = g.column_height if g.kind == "dam_break" else g.water_depth
    deepest = water - min([0.0] + list(g.bottom_z) if g.kind == "flume" else [0.0])
    start = float(hydrostatic_density(deepest, ph.rho0, ph.gravity, case.c0, ph.gamma)) / ph.rho0 - 1.0
    if start >= ph.density_band:
        raise CaseError(f"physics.density_band = {ph.density_band:g} is narrower than the hydrostatic "
                        f"density range of the water at rest ({start:.3g}); widen the band or raise "
                        f"physics.coefsound")


class Simulation:
    def __init__(self, case, comm, log=print, restart_from: Path | None = None):
        check_density_band(case)
        self.threads = ThreadTeam(threads_from_environment())
        self.case = case
        self.log = log
        keep_freed_memory()
        self.kernel = KERNELS[case.particles.kernel]
        self.h = case.h
        self.support = self.kernel.support * self.h
        ph = case.physics
        self.rho0, self.gamma, self.c0, self.gravity = ph.rho0, ph.gamma, case.c0, ph.gravity
        self.b_coef = tait_b(self.c0, self.rho0, self.gamma)
        self.shifting = ph.shifting > 0.0
        self.pair_parameters = PairParameters(self.kernel.kid, self.h, self.kernel.support, self.rho0,
                                              self.b_coef, self.gamma, self.c0, self.gravity, ph.alpha,
                                              ph.boundary_viscosity_factor, ph.xsph, ph.delta,
                                              case.boundary.kind == "dbc", ph.riemann, ph.riemann_limiter,
                                              ph.viscosity == "laminar_sps", ph.kinematic_viscosity,
                                              ph.sps_smagorinsky, ph.sps_blin, case.particles.dx,
                                              ph.kernel_correction, ph.kernel_correction_continuity,
                                              CORRECTION_WALLS[ph.kernel_correction_walls],
                                              ph.kernel_correction_pressure == "dynamic", fill_level(case.geometry))
        self.integrator = make_integrator(case)
        self.wavemaker = make_wavemaker(case)
        self.absorber = self.wavemaker if isinstance(self.wavemaker, ActiveAbsorber) else None
        self.damping = case.damping if case.damping.x_end > 0 else None
        particles, self.domain = build(case, stroke=self.wavemaker.stroke)
        self.gauges = make_gauges(case, self.domain)
        d = self.domain
        self.cell_size = self.support / COLUMNS_PER_SUPPORT  # the width of the neighbour grid's columns
        self.x_origin = d.x_min
        ncols_global = int(math.ceil((d.x_max - d.x_min) / self.cell_size)) + 1
        self.boundary = make_boundary(case, particles, self.kernel, self.h)
        # the halo holds whole columns as far as any owned particle's sums reach: one support, and
        # with mDBC as far again as a ghost node lies from its particle; with a pre-pass (the SPS
        # stress, the gradient correction) a support more, so that every ghost an owned particle
        # meets has its whole neighbourhood here
        pre_pass = self.support if uses_pre_pass(self.pair_parameters) else 0.0
        halo_columns = int(math.ceil((self.support + self.boundary.reach + pre_pass) / self.cell_size - 1e-9))
        self.decomp = Decomposition(comm, self.support, self.x_origin, self.cell_size, ncols_global,
                                    case.decomposition.boundary_weight, halo_columns)
        self.rank = self.decomp.rank
        # every rank builds the same particles, then keeps its strip: no communication needed
        self.decomp.split(particles["x"], particles["kind"])
        self.initial_counts = np.array(count_by_kind(particles["kind"]))
        self.initial_mass = float(particles["mass"].sum())
        self.t = 0.0
        self.step_count = 0
        self.removed = 0  # fluid particles that left the domain (or the density band), on every rank
        self.removed_here = 0  # of those, the ones counted on this rank
        self.pairs = 0
        self.largest_shift = 0.0  # the largest particle-shifting displacement so far, m
        self.busy_seconds = 0.0  # in the pair sums since the last balance check: what balance_by time uses
        self.timers = {k: 0.0 for k in TIMERS}
        self.schedule = Schedule(case)
        mine = self.decomp.mine(particles["x"])
        self.fields = {k: np.ascontiguousarray(particles[k][mine]) for k in FIELDS}
        for name in self.integrator.carried_fields:
            self.fields[name] = self.fields[name.removesuffix("_prev")].copy()
        self.health = health.Health(self)
        if restart_from is not None:
            self.restore(restart_from)

    # -- the pair sums ---------------------------------------------------------------------------
    def local_particles(self, fields):
        """Owned particles then ghosts, the count of owned ones, and the grid they span."""
        local, n_owned = owned_then_ghosts(fields, self.decomp.exchange_ghosts(fields))
        return local, n_owned, local_grid(local["x"], self.x_origin, self.cell_size)

    def rates(self, fields, shifting: bool = False):
        """The rates of this rank's particles (physics/rates.py) after a halo exchange."""
        t0 = time.perf_counter()
        local, n_owned, grid = self.local_particles(self.boundary.fields_for_pairs(self, fields))
        out = empty_rates(n_owned, shifting)
        t_busy = time.perf_counter()
        prepared = prepare(particles_of(local), grid, self.pair_parameters)
        pair_slice, levers = pair_sum_function(prepared, self.pair_parameters)
        self.pairs += self.threads.sum_over_slices(pair_slice, prepared.order.size, n_owned, prepared,
                                                   self.pair_parameters, shifting, out, *levers)
        now = time.perf_counter()
        self.busy_seconds += now - t_busy
        self.timers["neighbours_and_forces"] += now - t0
        return out

    def shepard_due(self) -> bool:
        """Whether the Shepard filter runs after the step just taken (every physics.shepard_interval)."""
        interval = self.case.physics.shepard_interval
        return interval > 0 and self.step_count % interval == 0

    def shepard(self):
        t0 = time.perf_counter()
        f = self.fields
        local, n_owned, grid = self.local_particles(f)
        new_rho = np.empty(n_owned)
        shepard_density(n_owned, particles_of(local), grid, self.kernel.kid, self.h, self.kernel.support, new_rho)
        f["rho"] = new_rho
        self.timers["shepard"] += time.perf_counter() - t0

    # -- one step --------------------------------------------------------------------------------
    def step(self) -> float:
        """Advance by one time step on every rank; returns dt."""
        f = self.fields
        if self.health.signal_seen:
            raise Interrupted(self.health.signal_seen, f"stopped by signal {self.health.signal_seen} at step "
                              f"{self.step_count}, t = {self.t:.6f} s")
        first = self.rates(f, self.shifting and self.integrator.shifting_in_first_sum)
        dt = self._time_step(f, first)
        t1 = time.perf_counter()
        shift = self.integrator.advance(self, f, first, dt)
        self.largest_shift = max(self.largest_shift, shift)
        self.timers["integration"] += time.perf_counter() - t1
        self.t += dt
        self.step_count += 1
        if self.damping is not None:
            self._damp(f, dt)
        if self.absorber is not None:
            self.absorber.update(self.t, dt, self.absorber_elevations())
        self.move_paddle(f, self.t)
        self._remove_escaped()
        self.fields = self.decomp.migrate_step(self.fields, self.step_count)
        if self.step_count % self.case.decomposition.rebalance_interval == 0:
            self.balance()
        for hook in STEP_HOOKS:
            hook(self)
        self.health.check()
        return dt

    def _time_step(self, f, first) -> float:
        integ = self.case.integrator
        dt_f, dt_cv = time_step(f["x"].size, f["kind"], first.ax, first.az, first.mu, f["rho"], self.rho0,
                                self.c0, self.gamma, self.h)
        reduced = self.decomp.min([dt_f, dt_cv])
        dt = integ.cfl * min(reduced[0], reduced[1])
        # the floor applies to the stable step, not to a last step shortened to land on t_end
        if not dt >= integ.dt_min:
            raise RunError(f"the time step collapsed to {dt:.3e} s (below integrator.dt_min = "
                           f"{integ.dt_min:g} s) at step {self.step_count}, t = {self.t:.6f} s;"
                           f" particles are colliding, or the floor is above the acoustic step h / c0: "
                           f"check the geometry, or lower integrator.dt_min or physics.c0")
        # the last step is not shortened to land on t_end: a run extended with --restart --t-end
        # then takes exactly the steps of one run straight to the later t_end (bitwise the same)
        return min(dt, integ.dt_max)

    def move_paddle(self, f, t):
        paddle = f["kind"] == PADDLE
        if paddle.any():
            f["x"][paddle] = f["x_rest"][paddle] + self.wavemaker.position(t)
            f["u"][paddle] = self.wavemaker.velocity(t)

    def absorber_elevations(self) -> np.ndarray:
        """The elevations at the absorber's gauges, on every rank: each computed by the rank owning its
        x over its particles and ghosts, taken in global-id order so that any rank count adds them up
        alike, and summed (NaN where the vertical holds no water)."""
        t0 = time.perf_counter()
        local, _, _ = self.local_particles(self.fields)
        gauges = np.array(self.absorber.gauge_positions())
        eta = np.zeros(gauges.size)
        for i in np.flatnonzero(self.decomp.mine(gauges)):
            near = np.flatnonzero((local["kind"] == FLUID) & (np.abs(local["x"] - gauges[i]) < self.support))
            near = near[np.argsort(local["gid"][near])]
            out = np.empty(1)
            surface_elevations(gauges[i:i + 1], self.domain.bed(gauges[i:i + 1]), local["x"][near], local["z"][near],
                               local["rho"][near], local["mass"][near], local["kind"][near], self.kernel.kid, self.h,
                               self.kernel.support, self.case.particles.dx, out)
            eta[i] = out[0] - self.domain.still_water
        self.timers["gauges"] += time.perf_counter() - t0
        return self.decomp.sum(eta)

    def _damp(self, f, dt):
        """The damping zone's reduction (physics/damping.py), on the velocities of both of the Verlet
        scheme's chains: on the newest alone each chain would be damped every other step."""
        d, n = self.damping, f["x"].size
        for u, w in (("u", "w"), ("u_prev", "w_prev")):
            if u in f:
                damp_velocities(n, f["kind"], f["x"], f[u], f[w], d.x_start, d.x_end, d.strength, dt)

    def _remove_escaped(self):
        f = self.fields
        d = self.domain
        self.remove_fluid((f["kind"] == FLUID) & ((f["x"] < d.x_min) | (f["x"] > d.x_max) | (f["z"] < d.z_min)
                                                  | (f["z"] > d.z_max)))

    def remove_fluid(self, out):
        """Drop the particles of the mask `out` (fluid ones) from this rank and count them as lost."""
        if out.any():
            self.removed_here += int(out.sum())
            self.fields = {k: v[~out] for k, v in self.fields.items()}

    def balance(self):
        """Check the load balance and move the strip edges if it is off by more than the threshold."""
        dc = self.case.decomposition
        busy = self.busy_seconds if dc.balance_by == "time" else None
        self.fields = self.decomp.rebalance(self.fields, dc.imbalance_threshold, busy)
        self.busy_seconds = 0.0

    def count_below_bed(self) -> int:
        """Fluid particles that got through the bottom or the beach (SPHysics leaks some there):
        past the outer of the bed's two boundary layers, half a spacing below the bed line."""
        f = self.fields
        below = (f["kind"] == FLUID) & (f["z"] < self.domain.bed(f["x"]) - 0.5 * self.case.particles.dx)
        return int(self.decomp.sum([below.sum()])[0])

    # -- restart ---------------------------------------------------------------------------------
    def checkpoint_state(self) -> dict:
        return {"time": self.t, "step": self.step_count, "removed": self.removed,
                "removed_local": self.removed_here, **self.schedule.state(),
                "initial_counts": [int(c) for c in self.initial_counts], "initial_mass": self.initial_mass,
                **({"absorber": self.absorber.state()} if self.absorber is not None else {})}

    def restore(self, run_dir: Path):
        from ..io.checkpoint import load_checkpoint

        state, everything = load_checkpoint(run_dir)
        mine = self.decomp.mine(everything["x"])
        kept = FIELDS + self.integrator.carried_fields
        self.fields = {k: np.ascontiguousarray(everything[k][mine]) for k in kept}
        self.t = float(state["time"])
        self.step_count = int(state["step"])
        self.removed = int(state["removed"])
        # the lost particles are counted on rank 0 from now on
        self.removed_here = self.removed if self.rank == 0 else 0
        self.schedule.restore(state)
        self.initial_counts = np.array(state["initial_counts"], dtype=np.int64)
        self.initial_mass = float(state["initial_mass"])
        if self.absorber is not None:
            self.absorber.restore(state["absorber"])
