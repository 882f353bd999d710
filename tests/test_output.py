"""Run output: the HDF5 layout, MPI-IO against the serial writer, bitwise restarts on 1 and 2
ranks, a kill in the middle of a write, VTU/PVD for ParaView, rendered pictures, bad input.

The cases are tiny (a 720-particle dam break, dx = 0.01) and a few dozen steps long. For the
restart tests the time step is pinned to integrator.dt_max = 2^-14 s (below the CFL step of this
case), so every time is a multiple of 2^-14 and exact in binary: a first run then ends on t1 with
a full step, as an uninterrupted run passes through it (see docs/output.md, "Restart").
"""

import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest
from conftest import final_checkpoint, MPIEXEC, ROOT, run_mpisph

from mpisph.config import load_case
from mpisph.state import FIELDS, PREVIOUS_STEP_FIELDS
from mpisph.io.checkpoint import has_checkpoint
from mpisph.io.hdf5 import DRIVER_ENV, UNITS, parallel_hdf5_available
from mpisph.io.rundir import SNAPSHOT_FIELDS
from mpisph.physics.eos import pressure

DT = 2.0 ** -14
DAM = ["run/dam_break.toml", "--set", "particles.dx=0.01", "--set", f"integrator.dt_max={DT!r}",
       "--set", f"run.snapshot_interval={10 * DT!r}", "--set", f"run.checkpoint_interval={20 * DT!r}",
       "--quiet"]
T_END = 40 * DT
T_STOP = 25 * DT  # the first leg of a restarted run: not on a checkpoint, so the final one is used
SERIAL = {DRIVER_ENV: "serial"}
MPIO = {DRIVER_ENV: "mpio"}
# CI's parallel-HDF5 stage sets this, so that a broken parallel build fails instead of skipping
REQUIRE_MPIO = os.environ.get("MPISPH_REQUIRE_PARALLEL_HDF5") == "1"
needs_mpio = pytest.mark.skipif(not parallel_hdf5_available() and not REQUIRE_MPIO,
                                reason="h5py is built without MPI (tools/install_parallel_hdf5.sh)")


def _run(args, ranks=1, env=None, ok=True, timeout=180):
    proc = run_mpisph([str(a) for a in args], ranks=ranks, env=env, timeout=timeout)
    if ok:
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


def _tool(module, *args, timeout=180):
    return subprocess.run([sys.executable, "-m", module, *map(str, args)], check=False, capture_output=True,
                          text=True,
                          timeout=timeout, cwd=ROOT)


def _datasets(path):
    with h5py.File(path, "r") as fh:
        return {k: fh[k][...] for k in fh}, dict(fh.attrs)



def _assert_same_run_state(a, b):
    (state_a, fields_a), (state_b, fields_b) = a, b
    assert state_a == state_b
    for name in FIELDS:
        assert fields_a[name].dtype == fields_b[name].dtype
        assert np.array_equal(fields_a[name], fields_b[name]), name  # bitwise, not approximately


def _snapshot_files(run_dir):
    return sorted((run_dir / "snapshots").glob("snap_*.h5"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted 1-rank dam break to T_END, pinned to dt = 2^-14."""
    out = tmp_path_factory.mktemp("output") / "reference"
    _run(DAM + ["--t-end", repr(T_END), "--out", out], env=SERIAL)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == 40, "dt is no longer pinned to dt_max: the restart tests need a new DT"
    return out


@pytest.fixture(scope="module")
def first_legs(tmp_path_factory):
    """The same run stopped at T_STOP, on 1 and on 2 ranks."""
    base = tmp_path_factory.mktemp("legs")
    legs = {}
    for ranks in (1, 2):
        out = base / f"leg_{ranks}"
        _run(DAM + ["--t-end", repr(T_STOP), "--out", out], ranks=ranks)  # MPI-IO where h5py has it
        legs[ranks] = out
    return legs


@pytest.mark.timeout(300)
def test_layout_of_run_file_snapshots_and_gauges(tmp_path):
    out = tmp_path / "tank"
    _run(["run/still_water.toml", "--t-end", "0.008", "--set", "run.snapshot_interval=0.002", "--set",
          "gauges.elevation_x=[0.5]", "--set", "gauges.velocity_x=[0.3]", "--set", "gauges.sample_rate=1000",
          "--quiet", "--out", out])
    summary = json.loads((out / "summary.json").read_text())
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode == 0:  # run from a checkout (CI's clone): the run names its commit
        assert summary["code"]["commit"] == head.stdout.strip()
        assert isinstance(summary["code"]["modified"], bool)
    case = load_case(out / "case.toml")
    with h5py.File(out / "run.h5", "r") as run:
        assert run.attrs["layout"] == "mpisph-run/1"
        assert run.attrs["mpisph_version"] == summary["mpisph_version"]
        assert run.attrs["complete"]
        assert load_case(text=run.attrs["case"]).as_dict() == case.as_dict()
        steps = run["snapshot_step"][...]
        times = run["snapshot_time"][...]
        assert steps[0] == 0 and times[0] == 0.0
        # one snapshot at the first step at or after each multiple of the interval
        assert len(times) == 5 and np.all(np.diff(times) > 0)
        assert np.all(times >= 0.002 * np.arange(5) - 1e-12)
        # the run stops at the first step reaching t_end (the last step is not shortened)
        assert times[-1] == summary["simulated_time_s"] and 0.008 <= times[-1] < 0.008 + case.integrator.dt_max
        assert sorted(run["snapshots"]) == [f"{s:08d}" for s in steps]
        for step, t in zip(steps, times):
            snap = run["snapshots"][f"{step:08d}"]  # an external link, opened through run.h5
            assert snap.attrs["step"] == step and snap.attrs["time"] == t and snap.attrs["time_unit"] == "s"
            assert set(snap) == set(SNAPSHOT_FIELDS)
            for name in SNAPSHOT_FIELDS:
                assert snap[name].shape == (summary["particles"]["total"],)
                assert snap[name].attrs["unit"] == UNITS[name]
            assert np.array_equal(snap["gid"][...], np.arange(summary["particles"]["total"]))
            assert snap["kind"].dtype == np.int8 and snap["gid"].dtype == np.int64
            # real-valued fields in float32 by default (run.snapshot_precision), as DualSPHysics writes
            assert all(snap[k].dtype == np.float32 for k in SNAPSHOT_FIELDS if k not in ("kind", "gid"))
            assert np.count_nonzero(snap["kind"][...] == 0) == summary["particles"]["fluid"]
        last = run["snapshots"][f"{steps[-1]:08d}"]
        ckpt = run["checkpoints"][f"{summary['steps']:08d}"]
        # the final checkpoint is that state: the snapshot holds it rounded to float32 once, and its
        # pressure is the solver's own equation of state of the float64 density
        rho = ckpt["rho"][...]
        assert np.array_equal(last["rho"][...], rho.astype(np.float32))
        assert np.array_equal(ckpt["p"][...], pressure(rho, case.physics.rho0, case.c0, case.physics.gamma))
        assert np.array_equal(last["p"][...], ckpt["p"][...].astype(np.float32))
        assert json.loads(ckpt.attrs["state"])["step"] == summary["steps"]
        gauges = run["gauges/gauges"]
        csv = np.loadtxt(out / "gauges.csv", delimiter=",", skiprows=1, ndmin=2)
        assert gauges.shape == csv.shape and gauges.shape[0] >= 8
        assert list(gauges.attrs["columns"]) == (out / "gauges.csv").read_text().splitlines()[0].split(",")
        assert np.allclose(gauges[...], csv, rtol=1e-5)
        assert json.loads(run["gauges"].attrs["gauges_json"]) == json.loads((out / "gauges.json").read_text())
    on_disk = sum(p.stat().st_size for p in _snapshot_files(out))
    assert summary["output_bytes"] >= on_disk > 0
    assert summary["output_seconds"] > 0


@pytest.mark.mpi
@pytest.mark.timeout(300)
def test_serial_writer_gives_the_same_files_on_1_and_2_ranks(reference, tmp_path):
    out = tmp_path / "two"
    _run(DAM + ["--t-end", repr(T_END), "--out", out], ranks=2, env=SERIAL)
    names = [p.name for p in _snapshot_files(reference)]
    assert names == [p.name for p in _snapshot_files(out)] and len(names) == 5
    for name in names:
        one, attrs_one = _datasets(reference / "snapshots" / name)
        two, attrs_two = _datasets(out / "snapshots" / name)
        assert attrs_one == attrs_two
        for k in SNAPSHOT_FIELDS:
            assert np.array_equal(one[k], two[k]), (name, k)


@needs_mpio
@pytest.mark.mpi
@pytest.mark.timeout(300)
def test_mpiio_and_serial_writers_give_identical_datasets(reference, tmp_path):
    runs = {}
    for label, env in (("mpio", MPIO), ("serial", SERIAL)):
        out = tmp_path / label
        _run(DAM + ["--t-end", repr(T_END), "--out", out], ranks=2, env=env)
        with h5py.File(out / "run.h5", "r") as fh:
            assert fh.attrs["driver"] == label
        runs[label] = out
    names = [p.name for p in _snapshot_files(runs["serial"])]
    assert names == [p.name for p in _snapshot_files(runs["mpio"])] == \
        [p.name for p in _snapshot_files(reference)]
    for folder, pattern in (("snapshots", "snap_*.h5"), ("checkpoints", "ckpt_*.h5")):
        files = sorted(p.name for p in (runs["serial"] / folder).glob(pattern))
        assert files and files == sorted(p.name for p in (runs["mpio"] / folder).glob(pattern))
        for name in files:
            a, attrs_a = _datasets(runs["mpio"] / folder / name)
            b, attrs_b = _datasets(runs["serial"] / folder / name)
            assert attrs_a == attrs_b
            assert a.keys() == b.keys()
            for k in a:
                assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), (folder, name, k)
    # and both equal the 1-rank serial run: the file does not depend on the decomposition
    for name in names:
        a, _ = _datasets(runs["mpio"] / "snapshots" / name)
        b, _ = _datasets(reference / "snapshots" / name)
        assert all(np.array_equal(a[k], b[k]) for k in SNAPSHOT_FIELDS), name


@needs_mpio
@pytest.mark.mpi
@pytest.mark.timeout(120)
def test_mpiio_writer_with_an_empty_rank(tmp_path):
    """A rank with no particles still joins the collective writes (an empty selection)."""
    script = ROOT / "tests" / "mpi_scripts" / "empty_rank_write.py"
    proc = subprocess.run([MPIEXEC, "-n", "2", sys.executable, "-m", "mpi4py", str(script), str(tmp_path)],
                          check=False, capture_output=True, text=True, timeout=100, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with h5py.File(tmp_path / "empty_rank.h5", "r") as fh:
        assert np.array_equal(fh["gid"][...], np.arange(7))
        assert np.array_equal(fh["x"][...], np.arange(7) * 0.5)
        assert fh["kind"].dtype == np.int8
    with h5py.File(tmp_path / "single.h5", "r") as fh:
        assert fh["gid"][...].tolist() == [0] and fh["x"][...].tolist() == [0.0]


@pytest.mark.mpi
@pytest.mark.timeout(300)
@pytest.mark.parametrize("first,second", [(1, 1), (1, 2), (2, 1), (2, 2)])
def test_restart_is_bitwise_identical(reference, first_legs, tmp_path, first, second):
    out = tmp_path / "run"
    shutil.copytree(first_legs[first], out)
    assert final_checkpoint(out)[0]["step"] == 25
    proc = _run(["--restart", out, "--t-end", repr(T_END), "--quiet"], ranks=second)
    assert "error" not in proc.stderr
    assert load_case(out / "case.toml").run.t_end == T_END  # the resolved case holds the new t_end
    _assert_same_run_state(final_checkpoint(out), final_checkpoint(reference))
    # the snapshots after the restart are the uninterrupted run's too
    for name in ("snap_00000030.h5", "snap_00000040.h5"):
        a, attrs_a = _datasets(out / "snapshots" / name)
        b, attrs_b = _datasets(reference / "snapshots" / name)
        assert all(np.array_equal(a[k], b[k]) for k in SNAPSHOT_FIELDS), name
        assert attrs_a["time"] == attrs_b["time"]
    with h5py.File(out / "run.h5", "r") as fh:
        assert list(fh["snapshot_step"][...]) == [0, 10, 20, 30, 40]


@pytest.mark.mpi
@pytest.mark.timeout(300)
def test_verlet_restart_is_bitwise_identical(tmp_path):
    """The Verlet scheme carries the previous step's velocities and densities with the particles:
    the checkpoint holds them, so a run stopped at step 25 on two ranks and continued on one ends
    bitwise as the uninterrupted one-rank run, with an Euler step every 10 steps on both sides of
    the restart."""
    verlet = DAM + ["--set", 'integrator.scheme="verlet"', "--set", "integrator.verlet_steps=10"]
    reference_run = tmp_path / "reference"
    _run(verlet + ["--t-end", repr(T_END), "--out", reference_run])
    out = tmp_path / "run"
    _run(verlet + ["--t-end", repr(T_STOP), "--out", out], ranks=2)
    assert final_checkpoint(out)[0]["step"] == 25
    _run(["--restart", out, "--t-end", repr(T_END), "--quiet"])
    restarted, uninterrupted = final_checkpoint(out), final_checkpoint(reference_run)
    _assert_same_run_state(restarted, uninterrupted)
    for name in PREVIOUS_STEP_FIELDS:
        assert np.array_equal(restarted[1][name], uninterrupted[1][name]), name


@pytest.mark.mpi
@pytest.mark.timeout(300)
def test_restart_after_sigterm_with_free_time_steps(tmp_path):
    """A run stopped by a signal at step 15 (CFL time steps, not pinned) and restarted on another
    rank count ends bitwise where the uninterrupted run ends."""
    common = ["run/dam_break.toml", "--set", "particles.dx=0.01", "--t-end", "0.004", "--set",
              "run.snapshot_interval=0.001", "--quiet"]
    whole, parted = tmp_path / "whole", tmp_path / "parted"
    _run(common + ["--out", whole], env=SERIAL)
    proc = _run(common + ["--out", parted], ranks=2, env={"MPISPH_TEST_FAULT": "sigterm:1:15"}, ok=False)
    assert proc.returncode == 143, proc.stderr
    assert final_checkpoint(parted)[0]["step"] == 15
    _run(["--restart", parted, "--quiet"])
    reference_state = final_checkpoint(whole)
    assert reference_state[0]["step"] > 15
    _assert_same_run_state(final_checkpoint(parted), reference_state)


def _assert_readable(run_dir, steps):
    """run.h5 opens and every snapshot and checkpoint it links holds whole datasets."""
    with h5py.File(run_dir / "run.h5", "r") as fh:
        assert list(fh["snapshot_step"][...]) == steps
        for name in fh["snapshots"]:
            snap = fh["snapshots"][name]
            assert all(snap[k][...].size == snap["gid"].size for k in SNAPSHOT_FIELDS)
        for name in fh["checkpoints"]:
            assert all(k in fh["checkpoints"][name] for k in FIELDS)


@pytest.mark.mpi
@pytest.mark.timeout(300)
@pytest.mark.parametrize("ranks,driver", [(1, "serial"), (2, "serial"), (2, "mpio")])
def test_sigkill_during_a_write_leaves_readable_files_and_restarts(reference, tmp_path, ranks, driver):
    if driver == "mpio" and not parallel_hdf5_available() and not REQUIRE_MPIO:
        pytest.skip("h5py is built without MPI")
    out = tmp_path / "killed"
    env = {DRIVER_ENV: driver, "MPISPH_TEST_FAULT": "sigkill_in_write:0:30"}  # the step-30 snapshot
    proc = _run(DAM + ["--t-end", repr(T_END), "--out", out], ranks=ranks, env=env, ok=False)
    assert proc.returncode != 0
    if ranks == 1:
        assert proc.returncode == -9  # killed, not a clean exit
    assert (out / "snapshots" / "snap_00000030.h5.part").exists()  # the write was cut halfway
    assert not (out / "snapshots" / "snap_00000030.h5").exists()
    _assert_readable(out, [0, 10, 20])
    assert has_checkpoint(out) and final_checkpoint(out)[0]["step"] == 20
    _run(["--restart", out, "--quiet"], ranks=ranks, env={DRIVER_ENV: driver})
    _assert_readable(out, [0, 10, 20, 30, 40])
    assert not list(out.rglob("*.part"))
    _assert_same_run_state(final_checkpoint(out), final_checkpoint(reference))


@pytest.mark.timeout(200)
def test_vtu_and_pvd_read_back_with_pyvista(reference, tmp_path):
    pv = pytest.importorskip("pyvista")
    proc = _tool("mpisph.vtu", reference, "--out", tmp_path / "vtu")
    assert proc.returncode == 0, proc.stderr
    reader = pv.PVDReader(str(tmp_path / "vtu" / "run.pvd"))
    with h5py.File(reference / "run.h5", "r") as fh:
        times = fh["snapshot_time"][...]
        steps = fh["snapshot_step"][...]
    assert np.allclose(reader.time_values, times, rtol=0, atol=1e-15)
    for step, t in zip(steps, times):
        reader.set_active_time_value(t)
        mesh = reader.read()[0]
        fields, _ = _datasets(reference / "snapshots" / f"snap_{step:08d}.h5")
        n = fields["gid"].size
        assert mesh.n_points == n and mesh.n_cells == n
        assert set(np.unique(mesh.celltypes)) == {pv.CellType.VERTEX}
        assert set(SNAPSHOT_FIELDS) <= set(mesh.point_data.keys())
        assert np.array_equal(mesh.points[:, 0], fields["x"])
        assert np.array_equal(mesh.points[:, 2], fields["z"])
        assert not mesh.points[:, 1].any()
        for k in SNAPSHOT_FIELDS:
            assert np.array_equal(np.asarray(mesh.point_data[k]), fields[k]), k
        assert np.array_equal(np.asarray(mesh.point_data["velocity"])[:, 0], fields["u"])


@pytest.mark.timeout(200)
def test_render_png_and_gif(reference, tmp_path):
    pytest.importorskip("pyvista")
    from PIL import Image

    proc = _tool("mpisph.render", reference, "--field", "p", "--size", "320", "160", "--every", "2",
                 "--window", "-0.02", "0.3", "-0.02", "0.32", "--gif", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    pngs = sorted(tmp_path.glob("p_*.png"))
    assert [p.name for p in pngs] == ["p_00000000.png", "p_00000020.png", "p_00000040.png"]
    image = np.asarray(Image.open(pngs[-1]).convert("RGB"))
    assert image.shape == (160, 320, 3)
    white = np.all(image > 245, axis=2)
    grey = (np.ptp(image.astype(int), axis=2) < 8) & ~white  # boundaries, text, colour-bar labels
    coloured = ~white & ~grey
    assert coloured.mean() > 0.05  # the fluid, coloured by p: not a blank picture
    assert len(np.unique(image[coloured].reshape(-1, 3), axis=0)) > 20  # a colour scale, not one colour
    assert grey.mean() > 0.005
    gif = Image.open(tmp_path / "p.gif")
    assert gif.n_frames == 3 and gif.size == (320, 160)


@pytest.mark.timeout(200)
def test_bad_input_gives_one_line_and_exit_2(reference, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = [
        _tool("mpisph.vtu", empty),
        _tool("mpisph.vtu", tmp_path / "missing"),
        _tool("mpisph.vtu"),
        _tool("mpisph.render", reference, "--field", "vorticity", "--out", tmp_path / "f"),
        _tool("mpisph.render", reference, "--window", "1", "0", "0", "1", "--out", tmp_path / "f"),
        _tool("mpisph.render", empty),
    ]
    for proc in cases:
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("mpisph: error: "), proc.stderr
    copy = tmp_path / "copy"
    shutil.copytree(reference, copy)
    for args, env in ((["--restart", copy, "--set", "physics.alpha=0.5"], None),
                      (["--restart", empty], None),
                      (DAM + ["--out", tmp_path / "x"], {DRIVER_ENV: "parallel-please"})):
        proc = run_mpisph([str(a) for a in args], env=env, timeout=120)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("mpisph: error: "), proc.stderr
        assert "Traceback" not in proc.stderr
