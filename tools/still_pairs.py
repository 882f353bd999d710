"""The initial (still-water) particles of a case on one rank, as a pair sum sees them: shared by the
pair-loop tools (pair_parts.py, window_cost.py)."""

from __future__ import annotations


def still_pairs(case_path: str, sets: list[str]):
    """(particles, owned count, column grid, pair parameters) of the case's first step."""
    from mpi4py import MPI

    from mpisph.config import load_case, parse_override
    from mpisph.solver.simulation import Simulation
    from mpisph.state import particles_of

    case = load_case(case_path, overrides=[parse_override(s) for s in sets])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda message: None)
    local, n_owned, grid = sim.local_particles(sim.fields)
    return particles_of(local), n_owned, grid, sim.pair_parameters
