"""Health of a run: the check every rank makes after each step, the stop signals, the watchdog.

A run that goes wrong stops every rank together with a RunError (one line naming the rank, the step
and the time); a SIGINT or SIGTERM stops it at the next step with Interrupted; a rank that hangs is
ended by the watchdog. docs/errors.md has the messages and what to do about each.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time

import numba as nb
import numpy as np

from ..errors import RunError
from ..state import FLUID, count_by_kind

FINITE, NOT_FINITE, DENSITY_OUT_OF_BAND = 0, 1, 2


@nb.njit(cache=True)
def state_is_bad(n, x, z, u, w, rho, rho_low, rho_high):
    """FINITE if every value is finite and every density inside the band; NOT_FINITE for a
    non-finite value, DENSITY_OUT_OF_BAND for a density outside the band."""
    for i in range(n):
        if not (math.isfinite(x[i]) and math.isfinite(z[i]) and math.isfinite(u[i])
                and math.isfinite(w[i]) and math.isfinite(rho[i])):
            return NOT_FINITE
    for i in range(n):
        if rho[i] < rho_low or rho[i] > rho_high:
            return DENSITY_OUT_OF_BAND
    return FINITE


class StopFlag:
    """Set by SIGINT/SIGTERM; read once a step through the global reduction."""

    # A batch system's SIGTERM reaches each rank directly and again through mpiexec, moments apart:
    # a repeat within this window is that duplicate, not a second request
    REPEAT_WINDOW_S = 2.0

    def __init__(self):
        self.signum = 0
        self.first_at = 0.0

    def install(self):
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, self._handler)

    def _handler(self, signum, frame):
        if self.signum:
            if time.monotonic() - self.first_at < self.REPEAT_WINDOW_S:
                return
            # a second signal: the clean stop is not coming (a rank hangs), so die now and let
            # mpiexec end the others
            os.write(2, f"mpisph: signal {signum} again: ending at once, without a checkpoint\n".encode())
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
        self.signum = signum
        self.first_at = time.monotonic()


class Watchdog:
    """Ends every rank when no step has finished for `timeout` wall-clock seconds.

    A rank that hangs (a deadlock, an endless loop, a stuck file system) leaves the others waiting
    in a collective forever, where no signal handler of ours runs. This thread needs no help from
    the main one: mpi4py releases the GIL inside blocking MPI calls, and MPI_Abort from a second
    thread is allowed at MPI_THREAD_MULTIPLE, the level mpi4py asks for."""

    def __init__(self, timeout: float, on_stall):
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


class Health:
    """The after-step check of one simulation, and the last state that passed it."""

    def __init__(self, sim):
        self.sim = sim
        self.stop = StopFlag()
        self.signal_seen = 0  # set by check from every rank's stop flag
        self.last_good = None  # (fields, checkpoint state) of the last step that passed

    def _density_limits(self):
        band = self.sim.case.physics.density_band
        return self.sim.rho0 * (1 - band), self.sim.rho0 * (1 + band)

    def _status(self) -> int:
        f = self.sim.fields
        return state_is_bad(f["x"].size, f["x"], f["z"], f["u"], f["w"], f["rho"], *self._density_limits())

    def _remove_out_of_band(self) -> None:
        """physics.out_of_band = "remove": drop the fluid particles whose density left the band, as
        DualSPHysics excludes them (RhopOut), counted with those that left the domain."""
        f = self.sim.fields
        low, high = self._density_limits()
        self.sim.remove_fluid((f["kind"] == FLUID) & ((f["rho"] < low) | (f["rho"] > high)))

    def check(self) -> None:
        """Stop every rank together on a bad state anywhere (RunError), a particle count that does
        not add up or too many particles lost; note a signal on any rank for the next step to stop
        on (Interrupted). One collective for all.

        It runs at the end of every step (and once before the first), so the state the next pair
        sums see has passed it: the kernels are compiled assuming no NaN (fastmath), so a NaN in them
        gives nonsense such as a ZeroDivisionError, not a clean stop. What passes is kept as the
        state a failure later on checkpoints. With physics.out_of_band = "remove" the fluid
        particles out of the density band are removed first, so only a boundary particle's stops."""
        sim = self.sim
        if sim.case.physics.out_of_band == "remove":
            self._remove_out_of_band()
        f = sim.fields
        rows = sim.decomp.gather_all([self._status(), float(self.stop.signum)] + count_by_kind(f["kind"]) +
                                     [sim.removed_here])
        bad = np.flatnonzero(rows[:, 0])
        if bad.size:
            rank = int(bad[0])
            cause = {NOT_FINITE: "a non-finite value (NaN or infinity) appeared",
                     DENSITY_OUT_OF_BAND: f"a density left rho0 * (1 +- {sim.case.physics.density_band})"}
            raise RunError(f"{cause[int(rows[rank, 0])]} on rank {rank} at step {sim.step_count}, "
                           f"t = {sim.t:.6f} s; the run is unstable: lower integrator.cfl or raise "
                           f"physics.coefsound")
        total = rows[:, 2:].sum(axis=0)
        sim.removed = int(total[3])
        expected = sim.initial_counts - np.array([sim.removed, 0, 0])
        if not np.array_equal(total[:3].astype(np.int64), expected):
            raise RunError(f"particle count mismatch after migration at step {sim.step_count}: "
                           f"{total[:3].astype(int).tolist()} by kind, expected {expected.tolist()}; "
                           f"this is a bug in mpisph, please report it")
        if sim.removed > sim.case.run.max_lost_fraction * sim.initial_counts[0]:
            lost = "left the domain or the density band" if sim.case.physics.out_of_band == "remove" else \
                "left the domain"
            raise RunError(f"{sim.removed} fluid particles ({100 * sim.removed / sim.initial_counts[0]:.2f}%)"
                           f" {lost} by step {sim.step_count}, t = {sim.t:.4f} s, more than "
                           f"run.max_lost_fraction; the flow is escaping: raise the walls or check the case")
        # a signal stops the run before the next step, once this step's gauges and output are out
        self.signal_seen = int(rows[:, 1].max())
        self._keep_last_good(f)

    def _keep_last_good(self, f):
        """Copy the state into the last-good buffers, reusing them while the particle count holds:
        a fresh copy of every field each step was 2-5% of a step."""
        kept = self.last_good[0] if self.last_good else {}
        for k, v in f.items():
            if k in kept and kept[k].shape == v.shape and kept[k].dtype == v.dtype:
                np.copyto(kept[k], v)
            else:
                kept[k] = v.copy()
        self.last_good = (kept, self.sim.checkpoint_state())
