"""The pair loop vectorises, threads leave the bits alone, and so do eight ranks."""

import os
from pathlib import Path

import numba
import pytest
from mpi4py import MPI
from test_mpi import assert_same_bits, final_states

from mpisph.config import load_case
from mpisph.physics.neighbours import WINDOW_MULTIPLE
from mpisph.physics.rates import VECTOR, empty_rates, prepare, rates_of_slice
from mpisph.solver.simulation import Simulation
from mpisph.state import particles_of


def _cpu_flags() -> set:
    info = Path("/proc/cpuinfo")
    if not info.exists():
        return set()
    line = next((ln for ln in info.read_text().splitlines() if ln.startswith("flags")), "")
    return set(line.split(":", 1)[-1].split())


@pytest.mark.skipif("avx2" not in _cpu_flags(), reason="the packed-instruction check is for AVX2 machines")
def test_the_pair_loop_is_vectorised():
    """LLVM turns the inner pair loops into packed double-precision instructions on vector registers,
    256-bit (ymm, AVX2) or 512-bit where the machine has AVX-512 (zmm): square roots, divisions and
    fused multiply-adds of four or eight candidates at once (the check on the generated assembly).
    Compiled afresh, with the production options, so that it can be inspected. The windows are widened
    to multiples of the lanes LLVM filled (physics/neighbours.py's guess from the CPU's name)."""
    import re

    case = load_case("run/still_water.toml")
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    local, n_owned, grid = sim.local_particles(sim.fields)
    prepared = prepare(particles_of(local), grid, sim.pair_parameters)
    options = {k: v for k, v in VECTOR.items() if k != "cache"}
    compiled = numba.njit(nogil=True, **options)(rates_of_slice.py_func)
    compiled(0, prepared.order.size, n_owned, prepared, sim.pair_parameters, False, empty_rates(n_owned, False))
    asm = compiled.inspect_asm(compiled.signatures[0])
    assert re.search(r"vsqrtpd\s+[^\n]*%[yz]mm", asm), "no packed square root"
    assert re.search(r"vdivpd\s+[^\n]*%[yz]mm", asm), "no packed division"
    assert len(re.findall(r"vfn?m(add|sub)\d+pd\s+[^\n]*%[yz]mm", asm)) > 20, "few packed fused multiply-adds"
    # the windows end on whole vectors of the width LLVM chose (physics/neighbours.py)
    lanes = 8 if len(re.findall(r"vfn?m(add|sub)\d+pd\s+[^\n]*%zmm", asm)) > 20 else 4
    assert WINDOW_MULTIPLE == lanes, f"windows widened to multiples of {WINDOW_MULTIPLE}, vectors of {lanes}"


@pytest.mark.mpi
@pytest.mark.timeout(400)
@pytest.mark.parametrize("case", [["run/dam_break.toml", "--set", "particles.dx=0.01", "--t-end", "0.05"],
                                  ["run/depadova_test1_recommended.toml", "--set", "particles.dx=0.04",
                                   "--set", "particles.h_over_dx=1.6667", "--set", "geometry.length=4.0",
                                   "--set", "geometry.bottom_x=[0.0, 2.0, 4.0]", "--set",
                                   "geometry.bottom_z=[0.0, 0.0, 0.2]", "--set", "gauges.elevation_sections=[]",
                                   "--set", "gauges.velocity_sections=[]", "--set", "gauges.elevation_x=[1.0]",
                                   "--set", "gauges.profile_spacing=0", "--set", "run.snapshot_interval=0",
                                   "--set", "run.checkpoint_interval=0", "--t-end", "0.5"]],
                         ids=["dam_break", "short_flume"])
def test_one_and_two_threads_give_the_same_bits(tmp_path, mpisph_run, case):
    """MPISPH_THREADS=2 shares each pair sum's particles out to two threads; every particle's sums
    are its own, so the final state is bitwise what one thread gives, every field."""
    states = final_states(mpisph_run, tmp_path, [*case, "--quiet"], ranks=(1, 2), timeout=200, label="t",
                          env=lambda threads: {"MPISPH_THREADS": str(threads)})
    assert states[1][0]["step"] > 100
    assert_same_bits(states[1], states[2], "2 threads")


@pytest.mark.mpi
@pytest.mark.timeout(600)
def test_dam_break_bitwise_identical_on_8_ranks(tmp_path, mpisph_run):
    """Eight strips of the dam break (oversubscribed here: the counts, not the speed, are tested)
    give bitwise the particles of one rank: every strip only a few columns wide, the halos the
    largest part of each rank's particles."""
    common = ["run/dam_break.toml", "--t-end", "0.02", "--set", "particles.dx=0.01", "--quiet"]
    states = final_states(mpisph_run, tmp_path, common, ranks=(1, 8), timeout=500)
    assert states[1][0]["step"] > 100
    assert_same_bits(states[1], states[8], "8 ranks")


def test_a_bad_thread_count_is_refused(monkeypatch):
    from mpisph.errors import CaseError
    from mpisph.solver.threads import threads_from_environment

    for bad in ("two", "0", str((os.cpu_count() or 1) + 1)):
        monkeypatch.setenv("MPISPH_THREADS", bad)
        with pytest.raises(CaseError, match="MPISPH_THREADS"):
            threads_from_environment()
