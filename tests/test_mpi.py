"""MPI strips: halos, migration and bitwise rank-count independence, each in its own mpiexec."""

import sys

import numpy as np
import pytest

from conftest import MPIEXEC, ROOT
from mpisph.state import PREVIOUS_STEP_FIELDS
from mpisph.io.checkpoint import complete_checkpoints, load_checkpoint
from mpisph.io.rundir import read_snapshot

pytestmark = pytest.mark.mpi


def _final_state(run_dir):
    """(state, every dataset of the newest checkpoint) sorted by global id."""
    state, _ = load_checkpoint(run_dir)
    _, fields = read_snapshot(complete_checkpoints(run_dir)[-1])
    order = np.argsort(fields["gid"])
    return state, {k: v[order] for k, v in fields.items()}


def final_states(mpisph_run, tmp_path, args, ranks=(1,), env=None, timeout=120, label="r"):
    """{count: _final_state} of the run `args` on each rank count (or, with env a function of the
    count, each environment), each in its own run directory under tmp_path."""
    states = {}
    for count in ranks:
        out = tmp_path / f"{label}{count}"
        proc = mpisph_run(args + ["--out", out], ranks=1 if env else count, timeout=timeout,
                          **({"env": env(count)} if env else {}))
        assert proc.returncode == 0, proc.stderr
        states[count] = _final_state(out)
    return states


def assert_same_bits(reference, other, what):
    """Every dataset of two _final_state results bitwise equal, after the same number of steps."""
    (ref_state, ref), (state, fields) = reference, other
    assert state["step"] == ref_state["step"]
    assert fields.keys() == ref.keys()
    for name in ref:  # every written dataset, pressure included
        assert np.array_equal(fields[name], ref[name]), f"{name} differs on {what}"


@pytest.mark.timeout(200)
@pytest.mark.parametrize("ranks", [2, 3])
def test_ghosts_and_migration_against_brute_force(ranks):
    import subprocess

    script = ROOT / "tests" / "mpi_scripts" / "strips.py"
    proc = subprocess.run([MPIEXEC, "-n", str(ranks), sys.executable, str(script)], capture_output=True,
                          text=True, timeout=180)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "all checks passed" in proc.stdout


@pytest.mark.timeout(400)
@pytest.mark.parametrize("scheme", ["symplectic", "verlet"])
def test_dam_break_bitwise_identical_on_1_2_3_ranks(tmp_path, mpisph_run, scheme):
    """Sorted by global id, every field after ~650 steps (with 13 rebalances on the way) is
    bitwise the same: the pair sums are independent of the decomposition by construction.
    Particle shifting is on, so its sums over neighbours are held to the same standard; with the
    Verlet scheme the previous step's values migrate with the particles and are checked too."""
    common = ["run/dam_break.toml", "--t-end", "0.05", "--set", "particles.dx=0.01", "--set",
              "physics.shifting=2", "--set", f'integrator.scheme="{scheme}"', "--set",
              "decomposition.rebalance_interval=50", "--set", "decomposition.imbalance_threshold=0.0",
              "--quiet"]
    states = final_states(mpisph_run, tmp_path, common, ranks=(1, 2, 3))
    assert states[1][0]["step"] > 300
    assert set(PREVIOUS_STEP_FIELDS) <= states[1][1].keys() or scheme != "verlet"
    for ranks in (2, 3):
        assert_same_bits(states[1], states[ranks], f"{ranks} ranks")


@pytest.mark.timeout(400)
@pytest.mark.parametrize("lever", [("physics.riemann=true",), ('physics.viscosity="laminar_sps"',),
                                   ("physics.kernel_correction=true",),
                                   ("physics.kernel_correction=true", 'physics.kernel_correction_pressure="dynamic"')],
                         ids=["riemann", "laminar_sps", "kernel_correction", "kernel_correction_dynamic"])
def test_dam_break_with_each_scheme_lever_bitwise_identical_on_1_2_3_ranks(tmp_path, mpisph_run, lever):
    """The low-dissipation levers (docs/schemes.md) keep every field bitwise independent of the rank
    count: the SPS stress and the correction matrix are computed for every local particle over its own
    windows, and with either the halo reaches a support further, so that every ghost an owned
    particle meets has its whole neighbourhood on the rank (without it the correction's
    2-rank run differs). Symplectic steps with shifting and rebalancing, as above."""
    common = ["run/dam_break.toml", "--t-end", "0.05", "--set", "particles.dx=0.01", "--set",
              "physics.shifting=2", "--set", "decomposition.rebalance_interval=50", "--set",
              "decomposition.imbalance_threshold=0.0", "--quiet"]
    for setting in lever:
        common += ["--set", setting]
    states = final_states(mpisph_run, tmp_path, common, ranks=(1, 2, 3))
    assert states[1][0]["step"] > 300
    for ranks in (2, 3):
        assert_same_bits(states[1], states[ranks], f"{ranks} ranks")


@pytest.mark.timeout(120)
def test_too_many_ranks_is_refused_before_compute(tmp_path, mpisph_run):
    # particles spanning about three kernel supports cannot be cut into five strips
    proc = mpisph_run(["run/still_water.toml", "--set", "geometry.length=0.1", "--set",
                       "geometry.water_depth=0.1", "--set", "geometry.height=0.2", "--out", tmp_path / "o"],
                      ranks=5, timeout=100)
    assert proc.returncode == 2
    assert "ranks" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
