"""The time loop: particles on strips, one or two pair sums a step, gauges, output, failure handling."""

from __future__ import annotations

import ctypes
import json
import math
import os
import signal
import time
from pathlib import Path

import numba as nb
import numpy as np

from . import __version__
from .decomposition import Decomposition
from .errors import Interrupted, RunError
from .gauges import make_gauges, point_velocities, surface_elevations
from .geometry import FIELDS, PREVIOUS_STEP_FIELDS, build
from .kernels import KERNELS
from .sph import (FLUID, PADDLE, WALL, compute_rates, shepard_density, shift_particles, state_is_bad,
                  time_step)
from .wavemaker import make_wavemaker

RATE_NAMES = ("drho", "ax", "az", "xu", "xw", "mu")
GAUGE_ROWS_PER_FLUSH = 250
FAULT_ENV = "MPISPH_TEST_FAULT"  # test-only fault injection: "kind:rank:step"
FAULT_KINDS = ("exception", "nan", "density", "escape", "sigterm", "sigkill", "hang",
               "sigkill_in_write")  # the last one is injected by output.py, halfway through a write


def keep_freed_memory() -> bool:
    """Ask glibc's malloc to keep freed blocks for reuse instead of handing them back to the system.

    Every pair sum allocates a few dozen arrays of one number per particle. glibc returns blocks of
    that size to the kernel when they are freed (its mmap threshold and heap trimming), so each new
    one page-faults in freshly zeroed pages: a 2-rank Test 1 run took 83 million page faults and 5%
    of its time in the kernel, and without them one rank runs 14% faster, two 47%
    (docs/performance.md). The cost is that a process keeps its peak heap, which is what the memory
    figures report anyway. Elsewhere than glibc (macOS, musl) nothing is changed."""
    try:
        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    # 32 MB is glibc's largest mmap threshold: blocks above it (arrays of 4 million doubles) still map
    return bool(mallopt(m_mmap_threshold, 32 << 20)) and bool(mallopt(m_trim_threshold, 1 << 30))


@nb.njit(cache=True)
def _predict(n, kind, x, z, u, w, rho, drho, ax, az, xu, xw, dt_half, rho0, symplectic,
             ox, oz, ou, ow, orho):
    """Half step: SPHysics predictor (positions with XSPH) or the symplectic predictor."""
    for i in range(n):
        r = rho[i] + dt_half * drho[i]
        if kind[i] == FLUID:
            ou[i] = u[i] + dt_half * ax[i]
            ow[i] = w[i] + dt_half * az[i]
            if symplectic:
                ox[i] = x[i] + dt_half * u[i]
                oz[i] = z[i] + dt_half * w[i]
            else:
                ox[i] = x[i] + dt_half * (u[i] + xu[i])
                oz[i] = z[i] + dt_half * (w[i] + xw[i])
            orho[i] = r
        else:
            # dynamic boundaries never go below rho0, so they never pull fluid in (DualSPHysics)
            ox[i] = x[i]
            oz[i] = z[i]
            ou[i] = u[i]
            ow[i] = w[i]
            orho[i] = max(r, rho0)


@nb.njit(cache=True)
def _correct(n, kind, x, z, u, w, rho, hu, hw, hrho, drho, ax, az, xu, xw, dt, rho0, symplectic):
    """Full step from the rates at the half step, in place on (x, z, u, w, rho).

    predictor-corrector: phi^{n+1} = phi^n + dt dphi/dt|^{n+1/2} (SPHysics);
    symplectic: v^{n+1} = v^n + dt F^{n+1/2}, r^{n+1} = r^n + dt (v^n + v^{n+1}) / 2,
    rho^{n+1} = rho^n (2 - eps) / (2 + eps), eps = -dt D^{n+1/2} / rho^{n+1/2} (DualSPHysics)."""
    for i in range(n):
        if symplectic:
            eps = -dt * drho[i] / hrho[i]
            r = rho[i] * (2.0 - eps) / (2.0 + eps)
        else:
            r = rho[i] + dt * drho[i]
        if kind[i] == FLUID:
            un = u[i] + dt * ax[i]
            wn = w[i] + dt * az[i]
            if symplectic:
                x[i] += 0.5 * dt * (u[i] + un) + dt * xu[i]
                z[i] += 0.5 * dt * (w[i] + wn) + dt * xw[i]
            else:
                x[i] += dt * (hu[i] + xu[i])
                z[i] += dt * (hw[i] + xw[i])
            u[i] = un
            w[i] = wn
            rho[i] = r
        else:
            rho[i] = max(r, rho0)


@nb.njit(cache=True)
def _verlet(n, kind, x, z, u, w, rho, u_prev, w_prev, rho_prev, drho, ax, az, xu, xw, dt, rho0, euler):
    """One step of DualSPHysics' Verlet scheme (one pair sum a step), in place; the *_prev arrays
    hold the previous step's values on entry and this step's on return.

    v^{n+1} = v^{n-1} + 2 dt F^n, rho^{n+1} = rho^{n-1} + 2 dt D^n, r^{n+1} = r^n + dt v^n + dt^2 F^n / 2;
    on an Euler step (every integrator.verlet_steps-th, the first, and the one after a Shepard
    filter) v^n and rho^n stand in for v^{n-1} and rho^{n-1} with dt for 2 dt, which ties the
    leapfrog's odd and even steps together."""
    for i in range(n):
        if euler:
            r = rho[i] + dt * drho[i]
        else:
            r = rho_prev[i] + 2.0 * dt * drho[i]
        rho_prev[i] = rho[i]
        if kind[i] == FLUID:
            if euler:
                un = u[i] + dt * ax[i]
                wn = w[i] + dt * az[i]
            else:
                un = u_prev[i] + 2.0 * dt * ax[i]
                wn = w_prev[i] + 2.0 * dt * az[i]
            x[i] += dt * (u[i] + xu[i]) + 0.5 * dt * dt * ax[i]
            z[i] += dt * (w[i] + xw[i]) + 0.5 * dt * dt * az[i]
            u_prev[i] = u[i]
            w_prev[i] = w[i]
            u[i] = un
            w[i] = wn
            rho[i] = r
        else:
            # the paddle's and walls' motion is prescribed; their density is floored as in the
            # other schemes, so that they never pull fluid in
            u_prev[i] = u[i]
            w_prev[i] = w[i]
            rho[i] = max(r, rho0)


class StopFlag:
    """Set by SIGINT/SIGTERM; read once a step through the global reduction."""

    def __init__(self):
        self.signum = 0

    def install(self):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, self._handler)

    # A batch system's SIGTERM reaches each rank directly and again through mpiexec, moments apart:
    # a repeat within this window is that duplicate, not a second request
    REPEAT_WINDOW_S = 2.0

    def _handler(self, signum, frame):
        if self.signum:
            if time.monotonic() - self._first < self.REPEAT_WINDOW_S:
                return
            # a second signal: the clean stop is not coming (a rank hangs), so die now and let
            # mpiexec end the others
            os.write(2, f"mpisph: signal {signum} again: ending at once, without a checkpoint\n".encode())
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
        self.signum = signum
        self._first = time.monotonic()


class Watchdog:
    """Ends every rank when no step has finished for `timeout` wall-clock seconds.

    A rank that hangs (a deadlock, an endless loop, a stuck file system) leaves the others waiting
    in a collective forever, where no signal handler of ours runs. This thread needs no help from
    the main one: mpi4py releases the GIL inside blocking MPI calls, and MPI_Abort from a second
    thread is allowed at MPI_THREAD_MULTIPLE, the level mpi4py asks for."""

    def __init__(self, timeout: float, on_stall):
        import threading

        self.timeout = timeout
        self.on_stall = on_stall
        self.last = None  # armed by the first beat
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="mpisph-watchdog", daemon=True)

    def start(self):
        if self.timeout > 0:
            self._thread.start()

    def beat(self):
        self.last = time.monotonic()

    def stop(self):
        self._done.set()

    def _watch(self):
        while not self._done.wait(min(1.0, self.timeout / 4)):
            if self.last is not None and time.monotonic() - self.last > self.timeout:
                self.on_stall(time.monotonic() - self.last)
                return


class Simulation:
    def __init__(self, case, comm, run_dir: Path | None, log=print, restart_from: Path | None = None):
        self.case = case
        self.log = log
        keep_freed_memory()
        self.run_dir = run_dir
        self.kernel = KERNELS[case.particles.kernel]
        self.h = case.h
        self.support = self.kernel.support * self.h
        ph = case.physics
        self.rho0, self.gamma, self.c0, self.gravity = ph.rho0, ph.gamma, case.c0, ph.gravity
        self.b_coef = self.c0 ** 2 * self.rho0 / self.gamma
        self.symplectic = case.integrator.scheme == "symplectic"
        self.verlet = case.integrator.scheme == "verlet"
        self.pair_sums_per_step = 1 if self.verlet else 2
        self.wavemaker = make_wavemaker(case)
        particles, self.domain = build(case, stroke=self.wavemaker.stroke)
        self.gauges = make_gauges(case, self.domain)
        d = self.domain
        self.cell_size = self.support
        self.x_origin, self.z_origin = d.x_min, d.z_min
        self.ncols_global = int(math.ceil((d.x_max - d.x_min) / self.cell_size)) + 1
        self.nrows = int(math.ceil((d.z_max - d.z_min) / self.cell_size)) + 1
        self.decomp = Decomposition(comm, self.support, self.x_origin, self.cell_size, self.ncols_global,
                                    case.decomposition.boundary_weight)
        self.rank = self.decomp.rank
        # every rank builds the same particles, then keeps its strip: no communication needed
        col = np.clip(np.floor((particles["x"] - self.x_origin) / self.cell_size).astype(np.int64), 0,
                      self.ncols_global - 1)
        weight = np.where(particles["kind"] == FLUID, 1.0, case.decomposition.boundary_weight)
        work = np.bincount(col, weights=weight, minlength=self.ncols_global)
        self.decomp.set_edges(self.decomp.balanced_edges(work))  # CaseError if too many ranks
        self.initial_counts = np.array([np.sum(particles["kind"] == k) for k in (FLUID, WALL, PADDLE)])
        self.initial_mass = float(particles["mass"].sum())
        self.t = 0.0
        self.step_count = 0
        self.removed = 0
        self.next_sample = 0.0
        self.next_snapshot = 0.0
        self.next_checkpoint = case.run.checkpoint_interval or math.inf
        self.stop = StopFlag()
        self.pairs = 0
        self.largest_shift = 0.0  # the largest particle-shifting displacement so far, m
        self.busy_seconds = 0.0  # in the pair sums since the last balance check: what balance_by time uses
        self.timers = {k: 0.0 for k in ("neighbours_and_forces", "integration", "gauges", "output",
                                        "shepard")}
        self.gauge_rows: list[list[float]] = []
        self.profile_rows: list[list[float]] = []
        mine = self.decomp.owner_of(particles["x"]) == self.rank
        self.fields = {k: np.ascontiguousarray(v[mine]) for k, v in particles.items()}
        if self.verlet:
            for name in PREVIOUS_STEP_FIELDS:
                self.fields[name] = self.fields[name.removesuffix("_prev")].copy()
        self.output = None
        self._last_good = None
        self._signal_seen = 0  # set by _check from every rank's signal flag
        if restart_from is not None:
            self._restore(restart_from)
        self._fault = self._parse_fault()

    # -- helpers ---------------------------------------------------------------------------------
    @staticmethod
    def _parse_fault():
        spec = os.environ.get(FAULT_ENV, "")
        if not spec:
            return None
        kind, rank, step = spec.split(":")
        if kind not in FAULT_KINDS:  # a typo would silently test nothing
            raise ValueError(f"{FAULT_ENV} kind {kind!r} is not one of {', '.join(FAULT_KINDS)}")
        return kind, int(rank), int(step)

    def _inject_fault(self):
        if self._fault is None:
            return
        kind, rank, step = self._fault
        if rank != self.rank or self.step_count != step:
            return
        if kind == "exception":
            raise RuntimeError(f"injected test fault at step {step}")
        if kind == "nan":
            if self.fields["rho"].size:
                self.fields["rho"][0] = np.nan
        elif kind == "sigterm":
            os.kill(os.getpid(), signal.SIGTERM)
        elif kind == "sigkill":
            os.kill(os.getpid(), signal.SIGKILL)
        elif kind == "hang":
            time.sleep(3600)
        elif kind == "density":  # one density just outside physics.density_band
            if self.fields["rho"].size:
                self.fields["rho"][0] = self.rho0 * (1.0 + 1.5 * self.case.physics.density_band)
        elif kind == "escape":  # this rank's fluid thrown past the end wall, out of the domain
            fluid = self.fields["kind"] == FLUID
            self.fields["x"][fluid] = self.domain.x_max + 1.0

    def _local(self, f):
        """Owned particles then ghosts, as the pair sums want them."""
        ghosts = self.decomp.exchange_ghosts(f)
        if ghosts["x"].size == 0:
            return {k: f[k] for k in ghosts}, f["x"].size
        return {k: np.concatenate([f[k], ghosts[k]]) for k in ghosts}, f["x"].size

    def _columns(self, x):
        if x.size == 0:
            return 0, 1
        lo = int(math.floor((x.min() - self.x_origin) / self.cell_size))
        hi = int(math.floor((x.max() - self.x_origin) / self.cell_size))
        return lo, hi - lo + 1

    def rates(self, f, shifting: bool = False):
        t0 = time.perf_counter()
        local, n_owned = self._local(f)
        out = {k: np.empty(n_owned) for k in RATE_NAMES}
        out["shift"] = np.empty((n_owned if shifting else 0, 4))
        col_lo, ncols = self._columns(local["x"])
        ph = self.case.physics
        t_busy = time.perf_counter()
        self.pairs += compute_rates(
            n_owned, local["x"], local["z"], local["u"], local["w"], local["rho"], local["mass"],
            local["kind"], local["gid"], self.x_origin, self.z_origin, self.cell_size, col_lo, ncols,
            self.nrows, self.kernel.kid, self.h, self.kernel.support, self.rho0, self.b_coef, self.gamma,
            self.c0, self.gravity, ph.alpha, ph.boundary_viscosity_factor, ph.xsph, ph.delta,
            shifting, out["drho"], out["ax"], out["az"], out["xu"], out["xw"], out["mu"], out["shift"])
        now = time.perf_counter()
        self.busy_seconds += now - t_busy
        self.timers["neighbours_and_forces"] += now - t0
        return out

    def _move_paddle(self, f, t):
        paddle = f["kind"] == PADDLE
        if paddle.any():
            f["x"][paddle] = f["x_rest"][paddle] + self.wavemaker.position(t)
            f["u"][paddle] = self.wavemaker.velocity(t)

    def _status(self):
        """Local failure code: 1 non-finite value, 2 density out of band."""
        f = self.fields
        band = self.case.physics.density_band
        return state_is_bad(f["x"].size, f["x"], f["z"], f["u"], f["w"], f["rho"], self.rho0 * (1 - band),
                            self.rho0 * (1 + band))

    def _check(self):
        """Stop every rank together on a bad state anywhere (RunError), a particle count that does
        not add up or too many particles lost; note a signal on any rank for the next step to stop
        on (Interrupted). One collective for all.

        It runs at the end of every step (and once before the first), so the state the next pair
        sums see has passed it: the kernels are compiled assuming no NaN (fastmath), so a NaN in them
        gives nonsense such as a ZeroDivisionError, not a clean stop. What passes is kept as the
        state a failure later on checkpoints."""
        f = self.fields
        counts = [np.sum(f["kind"] == k) for k in (FLUID, WALL, PADDLE)]
        rows = self.decomp.gather_all([self._status(), float(self.stop.signum)] + counts +
                                      [getattr(self, "removed_local", 0)])
        bad = np.flatnonzero(rows[:, 0])
        if bad.size:
            rank = int(bad[0])
            cause = {1: "a non-finite value (NaN or infinity) appeared",
                     2: f"a density left rho0 * (1 +- {self.case.physics.density_band})"}[int(rows[rank, 0])]
            raise RunError(f"{cause} on rank {rank} at step {self.step_count}, "
                           f"t = {self.t:.6f} s; the run is unstable: lower integrator.cfl or raise "
                           f"physics.coefsound")
        total = rows[:, 2:].sum(axis=0)
        self.removed = int(total[3])
        expected = self.initial_counts - np.array([self.removed, 0, 0])
        if not np.array_equal(total[:3].astype(np.int64), expected):
            raise RunError(f"particle count mismatch after migration at step {self.step_count}: "
                           f"{total[:3].astype(int).tolist()} by kind, expected {expected.tolist()}; "
                           f"this is a bug in mpisph, please report it")
        if self.removed > self.case.run.max_lost_fraction * self.initial_counts[0]:
            raise RunError(f"{self.removed} fluid particles ({100 * self.removed / self.initial_counts[0]:.2f}%)"
                           f" left the domain by step {self.step_count}, t = {self.t:.4f} s, more than "
                           f"run.max_lost_fraction; the flow is escaping: raise the walls or check the case")
        # a signal stops the run before the next step, once this step's gauges and output are out
        self._signal_seen = int(rows[:, 1].max())
        self._keep_last_good(f)

    def _keep_last_good(self, f):
        """Copy the state into the last-good buffers, reusing them while the particle count holds:
        a fresh copy of every field each step was 2-5% of a step."""
        kept = self._last_good[0] if self._last_good else {}
        for k, v in f.items():
            if k in kept and kept[k].shape == v.shape and kept[k].dtype == v.dtype:
                np.copyto(kept[k], v)
            else:
                kept[k] = v.copy()
        self._last_good = (kept, self.checkpoint_state())

    # -- one step --------------------------------------------------------------------------------
    def step(self):
        f = self.fields
        n = f["x"].size
        if self._signal_seen:
            raise Interrupted(self._signal_seen, f"stopped by signal {self._signal_seen} at step "
                              f"{self.step_count}, t = {self.t:.6f} s")
        ph = self.case.physics
        shifting = ph.shifting > 0.0
        r0 = self.rates(f, shifting and self.verlet)
        dt_f, dt_cv = time_step(n, f["kind"], r0["ax"], r0["az"], r0["mu"], f["rho"], self.rho0, self.c0,
                                self.gamma, self.h)
        reduced = self.decomp.min([dt_f, dt_cv])
        dt = self.case.integrator.cfl * min(reduced[0], reduced[1])
        # the floor applies to the stable step, not to a last step shortened to land on t_end
        if not dt >= self.case.integrator.dt_min:
            raise RunError(f"the time step collapsed to {dt:.3e} s (below integrator.dt_min = "
                           f"{self.case.integrator.dt_min:g} s) at step {self.step_count}, t = {self.t:.6f} s;"
                           f" particles are colliding, or the floor is above the acoustic step h / c0: "
                           f"check the geometry, or lower integrator.dt_min or physics.c0")
        # the last step is not shortened to land on t_end: a run extended with --restart --t-end
        # then takes exactly the steps of one run straight to the later t_end (bitwise the same)
        dt = min(dt, self.case.integrator.dt_max)
        if self.verlet:
            self._verlet_step(f, r0, dt, shifting)
        else:
            self._two_stage_step(f, r0, dt, shifting)
        self.t += dt
        self.step_count += 1
        self._move_paddle(f, self.t)
        self._remove_escaped()
        self.fields = self.decomp.migrate_step(self.fields, self.step_count)
        if self.step_count % self.case.decomposition.rebalance_interval == 0:
            self.balance()
        self._inject_fault()
        self._check()
        return dt

    def _verlet_step(self, f, r0, dt, shifting):
        t1 = time.perf_counter()
        n = f["x"].size
        ph = self.case.physics
        # a Shepard filter after the last step reset rho^n alone: the leapfrog's other chain
        # (rho^{n-1}) would carry the unfiltered density on until the next Euler step
        euler = self.step_count % self.case.integrator.verlet_steps == 0 or self.shepard_due()
        _verlet(n, f["kind"], f["x"], f["z"], f["u"], f["w"], f["rho"], f["u_prev"], f["w_prev"], f["rho_prev"],
                r0["drho"], r0["ax"], r0["az"], r0["xu"], r0["xw"], dt, self.rho0, euler)
        if shifting:
            # with the velocities the pair sum saw (now in u_prev, w_prev)
            largest = shift_particles(n, f["kind"], f["u_prev"], f["w_prev"], r0["shift"], ph.shifting, self.h, dt,
                                      0.1 * self.case.particles.dx, ph.shifting_surface_threshold, f["x"], f["z"])
            self.largest_shift = max(self.largest_shift, largest)
        self.timers["integration"] += time.perf_counter() - t1

    def _two_stage_step(self, f, r0, dt, shifting):
        """Predictor-corrector or symplectic: a half step, a second pair sum there, the full step."""
        n = f["x"].size
        ph = self.case.physics
        t1 = time.perf_counter()
        half = {k: np.empty(n) for k in ("x", "z", "u", "w", "rho")}
        _predict(n, f["kind"], f["x"], f["z"], f["u"], f["w"], f["rho"], r0["drho"], r0["ax"], r0["az"],
                 r0["xu"], r0["xw"], 0.5 * dt, self.rho0, self.symplectic,
                 half["x"], half["z"], half["u"], half["w"], half["rho"])
        for k in ("mass", "kind", "gid", "x_rest"):
            half[k] = f[k]
        self._move_paddle(half, self.t + 0.5 * dt)
        self.timers["integration"] += time.perf_counter() - t1
        r1 = self.rates(half, shifting)
        t2 = time.perf_counter()
        _correct(n, f["kind"], f["x"], f["z"], f["u"], f["w"], f["rho"], half["u"], half["w"], half["rho"],
                 r1["drho"], r1["ax"], r1["az"], r1["xu"], r1["xw"], dt, self.rho0, self.symplectic)
        if shifting:
            # from the half-step state, whose neighbours the second pair sum has just seen
            largest = shift_particles(n, f["kind"], half["u"], half["w"], r1["shift"], ph.shifting, self.h, dt,
                                      0.1 * self.case.particles.dx, ph.shifting_surface_threshold, f["x"], f["z"])
            self.largest_shift = max(self.largest_shift, largest)
        self.timers["integration"] += time.perf_counter() - t2

    def balance(self):
        """Check the load balance and move the strip edges if it is off by more than the threshold."""
        dc = self.case.decomposition
        busy = self.busy_seconds if dc.balance_by == "time" else None
        self.fields = self.decomp.rebalance(self.fields, dc.imbalance_threshold, busy)
        self.busy_seconds = 0.0

    def _remove_escaped(self):
        f = self.fields
        d = self.domain
        out = (f["kind"] == FLUID) & ((f["x"] < d.x_min) | (f["x"] > d.x_max) | (f["z"] < d.z_min)
                                      | (f["z"] > d.z_max))
        if out.any():
            self.removed_local = getattr(self, "removed_local", 0) + int(out.sum())
            self.fields = {k: v[~out] for k, v in f.items()}

    def shepard_due(self) -> bool:
        """Whether the Shepard filter runs after the step just taken (every physics.shepard_interval)."""
        interval = self.case.physics.shepard_interval
        return interval > 0 and self.step_count % interval == 0

    def shepard(self):
        t0 = time.perf_counter()
        f = self.fields
        local, n_owned = self._local(f)
        col_lo, ncols = self._columns(local["x"])
        new_rho = np.empty(n_owned)
        shepard_density(n_owned, local["x"], local["z"], local["rho"], local["mass"], local["kind"],
                        local["gid"], self.x_origin, self.z_origin, self.cell_size, col_lo, ncols, self.nrows,
                        self.kernel.kid, self.h, self.kernel.support, new_rho)
        f["rho"] = new_rho
        self.timers["shepard"] += time.perf_counter() - t0

    def sample_gauges(self):
        """Gauges at the end of a step, each computed by the rank owning its x, summed on rank 0."""
        t0 = time.perf_counter()
        g = self.gauges
        local, _ = self._local(self.fields)
        mine = lambda xs: self.decomp.owner_of(xs) == self.rank  # noqa: E731
        args = (local["x"], local["z"], local["rho"], local["mass"], local["kind"], self.kernel.kid, self.h,
                self.kernel.support, self.case.particles.dx)
        xs = np.concatenate([g.elevation_x, g.profile_x])
        beds = np.concatenate([g.elevation_bed, g.profile_bed])
        own = mine(xs)
        eta = np.zeros(xs.size)
        if own.any():
            vals = np.empty(int(own.sum()))
            surface_elevations(xs[own], beds[own], *args, vals)
            eta[own] = vals - self.domain.still_water
        vel = np.zeros(2 * g.velocity_x.size)
        own_v = mine(g.velocity_x)
        if own_v.any():
            uu = np.empty(int(own_v.sum()))
            ww = np.empty(int(own_v.sum()))
            point_velocities(g.velocity_x[own_v], g.velocity_z[own_v], local["x"], local["z"], local["u"],
                             local["w"], local["rho"], local["mass"], local["kind"], self.kernel.kid, self.h,
                             self.kernel.support, uu, ww)
            vel[0::2][own_v] = uu
            vel[1::2][own_v] = ww
        total = self.decomp.sum(np.concatenate([eta, vel]))  # exactly one rank gives each value
        if self.rank == 0:
            ne = g.elevation_x.size
            self.gauge_rows.append([self.t] + total[:ne].tolist() + total[xs.size:].tolist())
            if g.profile_x.size:
                self.profile_rows.append([self.t] + total[ne:xs.size].tolist())
            if len(self.gauge_rows) >= GAUGE_ROWS_PER_FLUSH:  # so a long run can be watched as it goes
                self.flush_gauges()
        self.timers["gauges"] += time.perf_counter() - t0

    # -- run -------------------------------------------------------------------------------------
    def progress(self, wall0, steps0):
        elapsed = time.perf_counter() - wall0
        t_end = self.case.run.t_end
        rate = (self.t - self._t_start) / elapsed if elapsed > 0 else 0.0
        left = (t_end - self.t) / rate if rate > 0 else math.inf
        n = int(self.initial_counts.sum())
        psps = n * (self.step_count - steps0) / elapsed if elapsed > 0 else 0.0
        self.log(f"t = {self.t:8.4f} / {t_end:g} s  step {self.step_count:7d}  dt {self._last_dt:.3e} s  "
                 f"{rate * 60:7.3f} sim-s/min  {psps / 1e6:5.2f} M particle-steps/s  "
                 f"{_clock(left)} left")

    def run(self, output=None):
        """Run to t_end. Raises RunError or Interrupted after writing a final checkpoint."""
        self.output = output
        self.stop.install()
        case = self.case
        watchdog = Watchdog(case.run.stall_timeout, self._stalled)
        watchdog.start()
        wall0 = time.perf_counter()
        self._t_start = self.t
        steps0 = self.step_count
        self._last_dt = 0.0
        last_progress = wall0
        sample_dt = 1.0 / case.gauges.sample_rate
        has_gauges = self.gauges.elevation_x.size + self.gauges.velocity_x.size + self.gauges.profile_x.size
        if self.step_count == 0:
            self._move_paddle(self.fields, 0.0)
            if has_gauges:
                self.sample_gauges()
                self.next_sample = sample_dt
            if output is not None and case.run.snapshot_interval > 0:
                self._snapshot()
        try:
            self._check()  # a restart or a case can start from a bad state too
            while self.t < case.run.t_end - 1e-12:
                self._last_dt = self.step()
                watchdog.beat()  # from the end of the first step on: that one compiles the kernels
                if self.shepard_due():
                    self.shepard()
                if has_gauges and self.t >= self.next_sample - 1e-12:
                    self.sample_gauges()
                    while self.next_sample <= self.t + 1e-12:
                        self.next_sample += sample_dt
                if output is not None:
                    if case.run.snapshot_interval > 0 and self.t >= self.next_snapshot - 1e-12:
                        self._snapshot()
                    if self.t >= self.next_checkpoint - 1e-12:
                        self._checkpoint()
                        while self.next_checkpoint <= self.t + 1e-12:
                            self.next_checkpoint += case.run.checkpoint_interval
                    watchdog.beat()  # a long write is not a hang
                now = time.perf_counter()
                if self.rank == 0 and case.run.progress_interval > 0 and now - last_progress >= \
                        case.run.progress_interval:
                    self.progress(wall0, steps0)
                    last_progress = now
        except RunError:
            if output is not None:
                self._checkpoint(last_good=True)
            watchdog.stop()
            raise
        except Interrupted:
            if output is not None:
                self._checkpoint()
            watchdog.stop()
            raise
        if output is not None:
            self._checkpoint()
        watchdog.stop()  # (any other exception ends the process through Decomposition.abort)
        self.wall = time.perf_counter() - wall0
        self.steps_run = self.step_count - steps0

    def _stalled(self, seconds: float):
        """Called by the watchdog thread: end every rank, naming where the run stood."""
        self.decomp.abort(f"no step finished for {seconds:.0f} s (after step {self.step_count}, "
                          f"t = {self.t:.6f} s): a rank hangs or a step is slower than run.stall_timeout = "
                          f"{self.case.run.stall_timeout:g} s; raise it if the steps really are that slow")

    def _snapshot(self):
        t0 = time.perf_counter()
        self.output.snapshot(self.step_count, self.t, self.fields)
        while self.next_snapshot <= self.t + 1e-12:
            self.next_snapshot += self.case.run.snapshot_interval
        self.timers["output"] += time.perf_counter() - t0

    def checkpoint_state(self) -> dict:
        return {"time": self.t, "step": self.step_count, "removed": self.removed,
                "removed_local": getattr(self, "removed_local", 0),
                "next_sample": self.next_sample, "next_snapshot": self.next_snapshot,
                "next_checkpoint": self.next_checkpoint,
                "initial_counts": [int(c) for c in self.initial_counts], "initial_mass": self.initial_mass}

    def _checkpoint(self, last_good: bool = False):
        t0 = time.perf_counter()
        self.flush_gauges()
        fields, state = self._last_good if last_good and self._last_good else (self.fields,
                                                                               self.checkpoint_state())
        self.output.checkpoint(state["step"], state["time"], fields, state)
        self.timers["output"] += time.perf_counter() - t0

    def _restore(self, run_dir: Path):
        from .output import load_checkpoint

        state, everything = load_checkpoint(run_dir)
        mine = self.decomp.owner_of(everything["x"]) == self.rank
        kept = FIELDS + (PREVIOUS_STEP_FIELDS if self.verlet else ())
        self.fields = {k: np.ascontiguousarray(everything[k][mine]) for k in kept}
        self.t = float(state["time"])
        self.step_count = int(state["step"])
        self.removed = int(state["removed"])
        # the lost particles are counted on rank 0 from now on
        self.removed_local = self.removed if self.rank == 0 else 0
        self.next_sample = float(state["next_sample"])
        self.next_snapshot = float(state["next_snapshot"])
        self.next_checkpoint = float(state["next_checkpoint"])
        self.initial_counts = np.array(state["initial_counts"], dtype=np.int64)
        self.initial_mass = float(state["initial_mass"])
        self._truncate_gauges()

    # -- gauge files (rank 0) --------------------------------------------------------------------
    def write_gauge_headers(self):
        if self.rank != 0 or self.run_dir is None:
            return
        (self.run_dir / "gauges.json").write_text(json.dumps(self.gauges.describe(self.domain.still_water),
                                                             indent=1))
        if self.step_count == 0:
            (self.run_dir / "gauges.csv").write_text(",".join(self.gauges.columns) + "\n")
            if self.gauges.profile_x.size:
                header = ["time [s]"] + [f"eta x {x:.3f} m [m]" for x in self.gauges.profile_x]
                (self.run_dir / "profile.csv").write_text(",".join(header) + "\n")

    def flush_gauges(self):
        if self.rank != 0 or self.run_dir is None:
            return
        for name, rows in (("gauges.csv", self.gauge_rows), ("profile.csv", self.profile_rows)):
            if rows:
                with open(self.run_dir / name, "a") as fh:
                    fh.writelines(",".join(f"{v:.6g}" if i else f"{v:.6f}" for i, v in enumerate(r)) + "\n"
                                  for r in rows)
                rows.clear()

    def _truncate_gauges(self):
        """On restart, drop gauge rows written after the checkpoint's time."""
        if self.rank != 0 or self.run_dir is None:
            return
        for name in ("gauges.csv", "profile.csv"):
            path = self.run_dir / name
            if not path.exists():
                continue
            lines = path.read_text().splitlines(keepends=True)
            # the rows hold t rounded to 6 decimals (flush_gauges): compare rounded with rounded, or
            # the checkpoint's own row is dropped whenever its time rounds up
            until = float(f"{self.t:.6f}")
            kept = lines[:1] + [ln for ln in lines[1:] if float(ln.split(",", 1)[0]) <= until]
            tmp = path.with_suffix(".csv.tmp")
            tmp.write_text("".join(kept))
            os.replace(tmp, path)

    def count_below_bed(self) -> int:
        """Fluid particles that got through the bottom or the beach (SPHysics leaks some there):
        past the outer of the bed's two boundary layers, half a spacing below the bed line."""
        f = self.fields
        fluid = f["kind"] == FLUID
        below = fluid & (f["z"] < self.domain.bed(f["x"]) - 0.5 * self.case.particles.dx)
        return int(self.decomp.sum([below.sum()])[0])

    def summary(self) -> dict:
        f = self.fields
        mass = float(self.decomp.sum([f["mass"].sum()])[0])
        local_n = f["x"].size
        counts = self.decomp.comm.gather(local_n, root=0)
        pairs = float(self.decomp.sum([self.pairs])[0])
        n = int(self.initial_counts.sum())
        wall = getattr(self, "wall", 0.0)
        steps = getattr(self, "steps_run", 0)
        timers = {k: float(v) for k, v in self.timers.items()}
        timers.update({k: float(v) for k, v in self.decomp.timers.items()})
        out = {
            "mpisph_version": __version__,
            "case": self.case.case.name,
            "ranks": self.decomp.size,
            "steps": self.step_count,
            "steps_this_run": steps,
            "simulated_time_s": self.t,
            "wall_time_s": wall,
            "particles": {"fluid": int(self.initial_counts[0]), "wall": int(self.initial_counts[1]),
                          "paddle": int(self.initial_counts[2]), "total": n},
            "fluid_particles_removed": self.removed,
            "fluid_particles_below_bed": self.count_below_bed(),
            "particle_steps_per_s": n * steps / wall if wall > 0 else 0.0,
            "pair_interactions": pairs,
            "mass_start_kg_per_m": self.initial_mass,
            "mass_end_kg_per_m": mass,
            "particles_per_rank": counts,
            "largest_shift_m": -float(self.decomp.min([-self.largest_shift])[0]),
            "load_imbalance": self.decomp.last_imbalance,
            "rebalances": self.decomp.rebalances,
            "strip_edges_m": [float(e) for e in self.decomp.edges[1:-1]],
            "time_split_s_rank0": timers,
            "paddle_stroke_m": self.wavemaker.stroke,
            "h_m": self.h,
            "c0_m_per_s": self.c0,
        }
        if self.output is not None:
            out["output_bytes"] = self.output.bytes_written()
            out["output_seconds"] = timers["output"]
        return out


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    seconds = int(seconds)
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"

