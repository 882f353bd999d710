"""Runtime failures on 2 ranks: every fault ends both ranks promptly with one message and an exit
code (docs/errors.md), and what can be checkpointed is, so that --restart continues.

Faults are injected with MPISPH_TEST_FAULT="kind:rank:step" (tests/mpi_scripts/with_faults.py, at
the end of that step) or sent as real signals to one rank. Each run is a 220-particle tank a few dozen
steps long in its own mpiexec, killed by the subprocess timeout if anything hangs.
"""

import contextlib
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import final_checkpoint, ROOT, mpisph_command, run_mpisph

from mpisph.config import dumps_toml
from mpisph.errors import EXIT_RUNTIME
from mpisph.state import FIELDS
from mpisph.io.checkpoint import has_checkpoint

pytestmark = pytest.mark.mpi

# ~22 steps of ~4.6e-4 s, a checkpoint every ~5 steps, one elevation gauge sampled every step
CASE = {
    "case": {"name": "faults"},
    "geometry": {"kind": "tank", "length": 0.4, "height": 0.3, "water_depth": 0.12},
    "particles": {"dx": 0.02},
    "gauges": {"elevation_x": [0.2], "sample_rate": 10000.0},
    "run": {"t_end": 0.01, "checkpoint_interval": 0.002, "progress_interval": 0.0},
}
# the bound is 10 s from the fault to both ranks gone; this margin absorbs a loaded machine
FAULT_TO_END_BOUND_S = 30.0
TIMEOUT_S = 120  # startup (imports, cached kernels) included: only a hang gets near it


@pytest.fixture(scope="module")
def case_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("case") / "faults.toml"
    path.write_text(dumps_toml(CASE))
    return path


def _run(args, env=None, ranks=2):
    start = time.monotonic()
    proc = run_mpisph([str(a) for a in args], ranks=ranks, env=env, timeout=TIMEOUT_S)
    proc.wall = time.monotonic() - start
    proc.ended = time.time()
    return proc


def _fault_to_end(proc, out: Path) -> float:
    """Upper bound on fault-to-exit: case.toml is written just before the first step, and every
    fault here comes within a few steps (milliseconds) of it. Printed for pytest -s."""
    seconds = proc.ended - (out / "case.toml").stat().st_mtime
    print(f"fault to end of both ranks <= {seconds:.2f} s (whole mpiexec {proc.wall:.2f} s)")
    return seconds


def _error_lines(proc):
    return [ln for ln in proc.stderr.splitlines() if ln.startswith("mpisph:")]


def _abort_lines(proc):
    """The lines of ranks that ended the job through MPI_Abort (parallel.mpi.abort pauses before the
    call, so that MPICH's mpiexec passes them on: it dropped them in 3 of 19 runs without the pause)."""
    lines = _error_lines(proc)
    assert lines, f"no message from the aborting rank in {proc.stderr!r}"
    return lines



def _assert_same_state(a, b):
    (state_a, fields_a), (state_b, fields_b) = a, b
    assert state_a["step"] == state_b["step"] and state_a["time"] == state_b["time"]
    for name in FIELDS:
        assert np.array_equal(fields_a[name], fields_b[name]), name


@pytest.fixture(scope="module")
def uninterrupted(case_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "run"
    proc = _run([case_file, "--out", out, "--quiet"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] >= 15 and summary["fluid_particles_removed"] == 0
    return out


@pytest.mark.timeout(200)
def test_exception_on_rank_1_aborts_both_ranks(case_file, uninterrupted, tmp_path):
    out = tmp_path / "run"
    proc = _run([case_file, "--out", out, "--quiet"], env={"MPISPH_TEST_FAULT": "exception:1:3"})
    # Decomposition.abort -> MPI_Abort(3): MPICH's mpiexec reports the abort code as its exit code
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    assert _fault_to_end(proc, out) < FAULT_TO_END_BOUND_S
    lines = _abort_lines(proc)
    expected = ("mpisph: error: [rank 1/2] RuntimeError: injected test fault at step 3 "
                f"(step 3, t = {_time_at(uninterrupted, 3)} s)")
    assert lines == [expected], proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.timeout(200)
@pytest.mark.parametrize("kind, rank, cause", [
    ("nan", 0, "a non-finite value (NaN or infinity) appeared on rank 0 at step 3, t = {t3} s"),
    ("density", 1, "a density left rho0 * (1 +- 0.3) on rank 1 at step 3, t = {t3} s"),
])
def test_bad_state_stops_both_ranks_with_the_last_good_state(case_file, uninterrupted, tmp_path, kind, rank,
                                                              cause):
    out = tmp_path / "run"
    proc = _run([case_file, "--out", out, "--quiet"], env={"MPISPH_TEST_FAULT": f"{kind}:{rank}:3"})
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    cause = cause.format(t3=_time_at(uninterrupted, 3))
    expected = (f"mpisph: error: {cause}; the run is unstable: lower integrator.cfl or raise "
                f"physics.coefsound; the last good state is checkpointed in {out}")
    assert proc.stderr.splitlines() == [expected]
    assert _fault_to_end(proc, out) < FAULT_TO_END_BOUND_S
    # the value was spoiled at the end of step 3; the last state that passed the check is step 2's
    state, fields = final_checkpoint(out)
    assert state["step"] == 2
    assert all(np.isfinite(fields[k]).all() for k in FIELDS)
    assert fields["rho"].max() < 1.3 * 1000.0
    # and it is a real state of the run: continuing from it ends where the uninterrupted run ends
    proc = _run(["--restart", out, "--quiet"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _assert_same_state(final_checkpoint(out), final_checkpoint(uninterrupted))


@pytest.mark.timeout(200)
def test_time_step_below_the_floor_stops_the_run(case_file, tmp_path):
    out = tmp_path / "run"
    # the stable step of this case is ~4.6e-4 s: a floor above it is hit at once
    proc = _run([case_file, "--out", out, "--quiet", "--set", "integrator.dt_min=9e-4"])
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith("mpisph: error: the time step collapsed to ") and "e-04 s (below" in line
    assert "below integrator.dt_min = 0.0009 s) at step 0, t = 0.000000 s" in line
    assert final_checkpoint(out)[0]["step"] == 0  # the initial state, checkpointed


@pytest.mark.timeout(200)
def test_particles_thrown_out_are_removed_and_counted(case_file, uninterrupted, tmp_path):
    # rank 1's fluid leaves the domain at step 3: tolerated, it is removed and counted
    out = tmp_path / "tolerated"
    proc = _run([case_file, "--out", out, "--quiet", "--set", "run.max_lost_fraction=1.0"],
                env={"MPISPH_TEST_FAULT": "escape:1:3"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    removed = summary["fluid_particles_removed"]
    fluid = summary["particles"]["fluid"]
    assert 0 < removed < fluid
    fluid_mass = 1000.0 * 0.02 ** 2
    mass = summary["mass_start_kg_per_m"] - removed * fluid_mass
    assert summary["mass_end_kg_per_m"] == pytest.approx(mass)
    _, fields = final_checkpoint(out)
    assert int(np.sum(fields["kind"] == 0)) == fluid - removed
    whole = json.loads((uninterrupted / "summary.json").read_text())
    assert summary["steps"] == whole["steps"]
    # the default run.max_lost_fraction (1%) stops the run instead, on both ranks
    out = tmp_path / "stopped"
    proc = _run([case_file, "--out", out, "--quiet"], env={"MPISPH_TEST_FAULT": "escape:1:3"})
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    (line,) = proc.stderr.splitlines()
    assert f"mpisph: error: {removed} fluid particles" in line
    assert "left the domain by step 4" in line and "more than run.max_lost_fraction" in line


@pytest.mark.timeout(200)
def test_a_fluid_particle_out_of_the_density_band_is_removed_when_asked(case_file, uninterrupted, tmp_path):
    """physics.out_of_band = "remove" (DualSPHysics' RhopOut): the particle goes, is counted, and
    the run goes on to the end; its mass leaves with it. Under the default it stops the run."""
    out = tmp_path / "removed"
    proc = _run([case_file, "--out", out, "--quiet", "--set", "physics.out_of_band=\"remove\""],
                env={"MPISPH_TEST_FAULT": "fluid_density:1:3"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fluid_particles_removed"] == 1
    whole = json.loads((uninterrupted / "summary.json").read_text())
    assert summary["simulated_time_s"] == pytest.approx(whole["simulated_time_s"], abs=1e-3)
    assert summary["mass_end_kg_per_m"] == pytest.approx(summary["mass_start_kg_per_m"] - 1000.0 * 0.02 ** 2)
    _, fields = final_checkpoint(out)
    assert int(np.sum(fields["kind"] == 0)) == summary["particles"]["fluid"] - 1
    assert fields["rho"].min() > 0.7 * 1000.0
    proc = _run([case_file, "--out", tmp_path / "stopped", "--quiet"], env={"MPISPH_TEST_FAULT": "fluid_density:1:3"})
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    assert "a density left rho0 * (1 +- 0.3) on rank 1 at step 3" in proc.stderr


@pytest.mark.timeout(300)
@pytest.mark.parametrize("rank", [0, 1])
def test_sigterm_on_one_rank_checkpoints_and_restarts(case_file, uninterrupted, tmp_path, rank):
    out = tmp_path / "run"
    proc = _run([case_file, "--out", out, "--quiet"], env={"MPISPH_TEST_FAULT": f"sigterm:{rank}:7"})
    assert proc.returncode == 128 + signal.SIGTERM, proc.stdout + proc.stderr
    expected = (f"mpisph: stopped by signal 15 at step 7, t = {_time_at(uninterrupted, 7)} s; checkpoint "
                f"written, continue with --restart {out}")
    assert proc.stderr.splitlines() == [expected]
    assert _fault_to_end(proc, out) < FAULT_TO_END_BOUND_S
    assert final_checkpoint(out)[0]["step"] == 7
    proc = _run(["--restart", out, "--quiet"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _assert_same_state(final_checkpoint(out), final_checkpoint(uninterrupted))
    assert (out / "gauges.csv").read_text() == (uninterrupted / "gauges.csv").read_text()


def _time_at(run_dir, step):
    """t after `step` steps of the uninterrupted run, as the messages print it."""
    rows = (run_dir / "gauges.csv").read_text().splitlines()[1:]
    return rows[step].split(",")[0]  # a gauge row every step (10 kHz > 1/dt); row 0 is t = 0


def _rank_pids(out: Path, timeout=60.0) -> dict:
    """{rank: pid} of the rank processes writing to `out` (Linux /proc; MPICH sets PMI_RANK in theirs,
    not in mpiexec's)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = {}
        for proc_dir in Path("/proc").iterdir():
            try:
                cmd = (proc_dir / "cmdline").read_bytes().split(b"\0")
                if str(out).encode() not in cmd:
                    continue
                items = (proc_dir / "environ").read_bytes().split(b"\0")
                env = dict(v.split(b"=", 1) for v in items if b"=" in v)
                if b"PMI_RANK" in env:
                    found[int(env[b"PMI_RANK"])] = int(proc_dir.name)
            except (OSError, ValueError):
                continue
        if len(found) == 2:
            return found
        time.sleep(0.2)
    raise AssertionError(f"the two ranks writing {out} did not appear")


@contextlib.contextmanager
def _stepping_run(args, out: Path, env=None):
    """A 2-rank run of args started in the background: yields (process, {rank: pid}) once it has
    written its first checkpoint (it is stepping), and kills it on the way out if it still runs."""
    cmd = mpisph_command(args, ranks=2, env=env)
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        pids = _rank_pids(out)
        deadline = time.monotonic() + 60
        while not list((out / "checkpoints").glob("ckpt_*.h5")):
            assert time.monotonic() < deadline and proc.poll() is None, "the run did not start stepping"
            time.sleep(0.1)
        yield proc, pids
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="finds the rank processes through /proc")
@pytest.mark.timeout(300)
def test_sigint_sent_to_one_rank_stops_both(case_file, tmp_path):
    """A real signal from outside to rank 1 only, in the middle of a long run, twice in a row as a
    batch system's SIGTERM arrives (directly and through mpiexec): still one clean stop."""
    out = tmp_path / "run"
    with _stepping_run([case_file, "--out", out, "--quiet", "--t-end", "100"], out) as (proc, pids):
        sent = time.monotonic()
        os.kill(pids[1], signal.SIGINT)
        time.sleep(0.05)
        os.kill(pids[1], signal.SIGINT)
        _, err = proc.communicate(timeout=TIMEOUT_S)
        took = time.monotonic() - sent
    assert proc.returncode == 128 + signal.SIGINT, err
    (line,) = err.splitlines()
    assert line.startswith("mpisph: stopped by signal 2 at step ") and f"--restart {out}" in line
    step = int(line.split("at step ")[1].split(",")[0])
    assert final_checkpoint(out)[0]["step"] == step
    assert took < FAULT_TO_END_BOUND_S


@pytest.mark.timeout(300)
def test_sigkill_mid_run_then_restart_matches_the_uninterrupted_run(case_file, uninterrupted, tmp_path):
    out = tmp_path / "run"
    proc = _run([case_file, "--out", out, "--quiet"], env={"MPISPH_TEST_FAULT": "sigkill:1:12"})
    # no message of ours can be printed; MPICH's mpiexec ends the other rank and exits with 9
    assert proc.returncode != 0, proc.stdout + proc.stderr
    assert _fault_to_end(proc, out) < FAULT_TO_END_BOUND_S
    assert has_checkpoint(out)
    killed_at = final_checkpoint(out)[0]["step"]
    assert 5 <= killed_at < 12  # a periodic checkpoint before the kill, none after it
    proc = _run(["--restart", out, "--quiet"])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _assert_same_state(final_checkpoint(out), final_checkpoint(uninterrupted))
    assert (out / "gauges.csv").read_text() == (uninterrupted / "gauges.csv").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == json.loads((uninterrupted / "summary.json").read_text())["steps"]


@pytest.mark.timeout(200)
def test_a_hanging_rank_is_ended_by_the_watchdog(case_file, uninterrupted, tmp_path):
    """Rank 1 sleeps for an hour at step 3; rank 0 waits in a collective, where no signal handler
    runs. The watchdog of run.stall_timeout ends both."""
    out = tmp_path / "run"
    proc = _run([case_file, "--out", out, "--quiet", "--set", "run.stall_timeout=2"],
                env={"MPISPH_TEST_FAULT": "hang:1:3"})
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    assert _fault_to_end(proc, out) < FAULT_TO_END_BOUND_S
    lines = _abort_lines(proc)
    assert lines, proc.stderr
    # every rank's watchdog may fire before MPI_Abort lands; each names the same place
    for line in lines:
        pattern = (r"no step finished for \d+ s \(after step 3, t = " + re.escape(_time_at(uninterrupted, 3))
                   + r" s\): a rank hangs")
        assert re.search(pattern, line), line


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="finds the rank processes through /proc")
@pytest.mark.timeout(300)
def test_a_second_signal_ends_a_run_that_cannot_stop_cleanly(case_file, tmp_path):
    """Rank 1 hangs at step 8 and the watchdog is off: the first SIGTERM cannot be acted on (the clean stop
    needs every rank at the next step), the second one ends the rank at once and mpiexec the rest."""
    out = tmp_path / "run"
    env = dict(os.environ, MPISPH_TEST_FAULT="hang:1:8")
    args = [case_file, "--out", out, "--quiet", "--set", "run.stall_timeout=0"]
    with _stepping_run(args, out, env) as (proc, pids):  # past its checkpoint at step 5
        time.sleep(1.0)  # past step 8 (milliseconds away): rank 1 sleeps, rank 0 waits for it
        os.kill(pids[1], signal.SIGTERM)
        with pytest.raises(subprocess.TimeoutExpired):
            proc.communicate(timeout=3)
        sent = time.monotonic()
        os.kill(pids[1], signal.SIGTERM)
        _, err = proc.communicate(timeout=TIMEOUT_S)
        took = time.monotonic() - sent
    assert proc.returncode not in (0, 128 + signal.SIGTERM), err
    assert "mpisph: signal 15 again: ending at once, without a checkpoint" in err
    assert took < FAULT_TO_END_BOUND_S


# A wave 0.12 m high in 0.30 m of water runs up the end wall, which stands 0.03 m above the still
# level, and some of it spills over and falls out of the domain behind the wall: 6 particles by 4 s.
OVERTOPPED_FLUME = {
    "case": {"name": "overtopping"},
    "geometry": {"kind": "flume", "length": 1.5, "height": 0.33, "water_depth": 0.3},
    "particles": {"dx": 0.025},
    "wavemaker": {"kind": "piston", "height": 0.12, "period": 1.5, "ramp_periods": 0.5},
    "run": {"t_end": 4.0, "progress_interval": 0.0},
}


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_a_wave_that_overtops_the_end_wall_loses_fluid_and_it_is_counted(tmp_path):
    """Particles that leave the domain are removed and counted, the same on 1 and 2 ranks, the
    mass of the rest conserved exactly; with run.max_lost_fraction below the loss the run stops
    with one line naming how many left and when, and checkpoints the last good state."""
    case = tmp_path / "overtopping.toml"
    case.write_text(dumps_toml(OVERTOPPED_FLUME))
    summaries = []
    for ranks in (1, 2):
        out = tmp_path / f"tolerated_{ranks}"
        proc = _run([case, "--out", out, "--quiet", "--set", "run.max_lost_fraction=1.0"], ranks=ranks)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        summaries.append(json.loads((out / "summary.json").read_text()))
    one, two = summaries
    lost = one["fluid_particles_removed"]
    assert lost > 0 and two["fluid_particles_removed"] == lost and two["steps"] == one["steps"]
    particle_mass = 1000.0 * 0.025 ** 2  # rho0 dx^2, every particle alike
    assert one["mass_end_kg_per_m"] == pytest.approx(one["mass_start_kg_per_m"] - lost * particle_mass, rel=1e-12)
    out = tmp_path / "stopped"
    tolerated = 0.5 * lost / one["particles"]["fluid"]
    proc = _run([case, "--out", out, "--quiet", "--set", f"run.max_lost_fraction={tolerated!r}"])
    assert proc.returncode == EXIT_RUNTIME, proc.stdout + proc.stderr
    (line,) = proc.stderr.splitlines()
    pattern = r"mpisph: error: \d+ fluid particles \(\d+\.\d\d%\) left the domain by step \d+, t = "
    assert re.match(pattern, line), line
    assert final_checkpoint(out)[0]["step"] < one["steps"]
