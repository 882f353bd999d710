"""python tests/mpi_scripts/with_faults.py [mpisph arguments]: mpisph with a test fault installed.

MPISPH_TEST_FAULT="kind:rank:step" names the fault. Most kinds act at the end of that step on that
rank, through the solver's step hooks; "sigkill_in_write" kills that rank halfway through the first
snapshot or checkpoint written at or after that step, through the HDF5 writers' hook. The production
code only offers the hooks; every fault lives here.
"""

import os
import signal
import sys
import time

import numpy as np

from mpisph.io import hdf5
from mpisph.solver import simulation
from mpisph.state import FLUID

KINDS = ("exception", "nan", "density", "fluid_density", "escape", "sigterm", "sigkill", "hang", "sigkill_in_write")


def parse(spec: str):
    kind, rank, step = spec.split(":")
    if kind not in KINDS:  # a typo would silently test nothing
        raise SystemExit(f"MPISPH_TEST_FAULT kind {kind!r} is not one of {', '.join(KINDS)}")
    return kind, int(rank), int(step)


def step_fault(kind: str, rank: int, step: int):
    def hook(sim):
        if sim.rank != rank or sim.step_count != step:
            return
        f = sim.fields
        if kind == "exception":
            raise RuntimeError(f"injected test fault at step {step}")
        if kind == "nan" and f["rho"].size:
            f["rho"][0] = np.nan
        elif kind == "density" and f["rho"].size:  # one density just outside physics.density_band
            f["rho"][0] = sim.rho0 * (1.0 + 1.5 * sim.case.physics.density_band)
        elif kind == "fluid_density":  # this rank's first fluid particle pulled to 0.5 rho0
            f["rho"][np.flatnonzero(f["kind"] == FLUID)[0]] = 0.5 * sim.rho0
        elif kind == "escape":  # this rank's fluid thrown past the end wall, out of the domain
            f["x"][f["kind"] == FLUID] = sim.domain.x_max + 1.0
        elif kind == "sigterm":
            os.kill(os.getpid(), signal.SIGTERM)
        elif kind == "sigkill":
            os.kill(os.getpid(), signal.SIGKILL)
        elif kind == "hang":
            time.sleep(3600)

    return hook


def write_fault(rank: int, step: int):
    def hook(fh, path, written_step, writing_rank):
        if written_step < step:
            return
        # some datasets are on disk, the rest are not: the worst moment to die. Flushing an MPI-IO
        # file is collective, and every writing rank comes here with the same step, so all flush
        fh.flush()
        if writing_rank == rank:
            os.kill(os.getpid(), signal.SIGKILL)

    return hook


if __name__ == "__main__":
    kind, rank, step = parse(os.environ["MPISPH_TEST_FAULT"])
    if kind == "sigkill_in_write":
        hdf5.AFTER_FIRST_DATASET.append(write_fault(rank, step))
    else:
        simulation.STEP_HOOKS.append(step_fault(kind, rank, step))
    sys.argv[0] = "python -m mpisph"
    from mpisph.cli import entry

    entry()
