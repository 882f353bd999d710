"""Run output: HDF5 snapshots, restart checkpoints and one index file per run (docs/output.md).

Each snapshot and checkpoint is its own HDF5 file, written under a temporary name and renamed
into place once complete, so a kill at any moment leaves every earlier file whole. RUN_DIR/run.h5
is the file to open: it holds HDF5 external links to every snapshot and checkpoint, the gauge
tables, the resolved case and the mpisph version, and is itself rewritten by rename.

With h5py built against parallel HDF5 all ranks write each file together through MPI-IO
(driver="mpio"); otherwise rank 0 gathers the particles and writes alone. Both give the same
datasets: particles in global-id order.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from .errors import CaseError
from .geometry import FIELDS, PREVIOUS_STEP_FIELDS

LAYOUT = "mpisph-run/1"
INDEX = "run.h5"
SNAPSHOT_FIELDS = ("x", "z", "u", "w", "rho", "p", "mass", "kind", "gid")
CHECKPOINT_FIELDS = FIELDS + ("p",)  # the full state, and p so a checkpoint reads like a snapshot
UNITS = {"x": "m", "z": "m", "u": "m/s", "w": "m/s", "rho": "kg/m^3", "p": "Pa", "mass": "kg/m",
         "kind": "0 fluid, 1 wall, 2 paddle", "gid": "", "x_rest": "m", "u_prev": "m/s", "w_prev": "m/s",
         "rho_prev": "kg/m^3"}
DESCRIPTIONS = {"x": "position along the flume", "z": "height", "u": "horizontal velocity",
                "w": "vertical velocity", "rho": "density", "p": "pressure (Tait, from rho)",
                "mass": "mass per unit width", "kind": "particle kind", "gid": "global id",
                "x_rest": "rest position of a paddle particle (x for the others)"}
KEEP_CHECKPOINTS = 2
DRIVER_ENV = "MPISPH_HDF5_DRIVER"  # auto (default), mpio or serial
# the simulation's test-only fault injection variable; output.py owns the kind "sigkill_in_write"
FAULT_ENV = "MPISPH_TEST_FAULT"


def parallel_hdf5_available() -> bool:
    return bool(h5py.get_config().mpi)


def choose_driver(size: int) -> str:
    """'mpio' or 'serial' from MPISPH_HDF5_DRIVER; raises CaseError on a value that cannot work."""
    wanted = os.environ.get(DRIVER_ENV, "auto").strip().lower() or "auto"
    if wanted not in ("auto", "mpio", "serial"):
        raise CaseError(f"{DRIVER_ENV}={wanted!r} is not one of auto, mpio, serial; unset it or pick one")
    if wanted == "mpio" and not parallel_hdf5_available():
        raise CaseError(f"{DRIVER_ENV}=mpio but this h5py is built without MPI; install the parallel "
                        f"stack with tools/install_parallel_hdf5.sh or unset {DRIVER_ENV}")
    if wanted == "auto":
        # one rank gains nothing from MPI-IO and avoids its file-system quirks
        return "mpio" if size > 1 and parallel_hdf5_available() else "serial"
    return wanted


def _write_fault(rank: int, step: int) -> bool:
    """True if this write must be killed halfway ('sigkill_in_write:RANK:STEP' kills the first
    snapshot or checkpoint write at or after STEP on RANK)."""
    spec = os.environ.get(FAULT_ENV, "")
    if not spec.startswith("sigkill_in_write:"):
        return False
    _, fault_rank, fault_step = spec.split(":")
    return int(fault_rank) == rank and step >= int(fault_step)


def _die_halfway(fh, dying: bool = True) -> None:
    fh.flush()  # some datasets are on disk, the rest are not: the worst moment to die
    if dying:
        os.kill(os.getpid(), signal.SIGKILL)


def pressure(rho: np.ndarray, case) -> np.ndarray:
    """Tait: P = B ((rho/rho0)^gamma - 1), B = c0^2 rho0 / gamma, as the solver uses it."""
    ph = case.physics
    b_coef = case.c0 ** 2 * ph.rho0 / ph.gamma
    return b_coef * ((rho / ph.rho0) ** ph.gamma - 1.0)


def _set_attrs(obj, attrs: dict) -> None:
    for k, v in attrs.items():
        obj.attrs[k] = v


def _create_datasets(fh, names, total: int, dtypes: dict) -> dict:
    out = {}
    for name in names:
        ds = fh.create_dataset(name, shape=(total,), dtype=dtypes[name])
        ds.attrs["unit"] = UNITS.get(name, "")
        ds.attrs["description"] = DESCRIPTIONS.get(name, "")
        out[name] = ds
    return out


class SerialWriter:
    """Rank 0 gathers every particle (sorted by global id) and writes the file alone."""

    driver = "serial"

    def __init__(self, decomp):
        self.decomp = decomp

    def write(self, path: Path, fields: dict, names, attrs: dict, step: int) -> int:
        everything = self.decomp.gather_to_root(fields, names)
        size = 0
        if everything is not None:
            tmp = path.with_name(path.name + ".part")
            with h5py.File(tmp, "w") as fh:
                _set_attrs(fh, attrs)
                datasets = _create_datasets(fh, names, everything["gid"].size,
                                            {n: everything[n].dtype for n in names})
                for k, name in enumerate(names):
                    datasets[name][...] = everything[name]
                    if k == 0 and _write_fault(0, step):
                        _die_halfway(fh)
            os.replace(tmp, path)
            size = path.stat().st_size
        self.decomp.barrier()
        return size


class MPIIOWriter:
    """Every rank writes its own slice of each dataset, collectively, through MPI-IO.

    The particles are first sent by global id to rank gid * size // (max gid + 1), so that each
    rank holds one contiguous run of the gid-sorted file: the same order as the serial writer, and
    one hyperslab per rank and dataset."""

    driver = "mpio"

    def __init__(self, decomp):
        from mpi4py import MPI

        self.MPI = MPI
        self.comm = decomp.comm
        self.rank, self.size = decomp.rank, decomp.size
        self.decomp = decomp

    def _by_gid(self, fields: dict, names) -> dict:
        from .decomposition import pack, unpack

        MPI, comm = self.MPI, self.comm
        gid = fields["gid"]
        # a rank without particles offers -1, so the maximum is still the largest real gid
        top = comm.allreduce(int(gid.max()) if gid.size else -1, op=MPI.MAX) + 1
        dest = (gid.astype(np.int64) * self.size) // max(top, 1)
        order = np.argsort(dest, kind="stable")
        send = pack(fields, names)[order] if gid.size else np.empty((0, len(names)))
        send_counts = np.bincount(dest, minlength=self.size).astype(np.int64)
        recv_counts = np.empty(self.size, np.int64)
        comm.Alltoall(send_counts, recv_counts)
        width = len(names)
        recv = np.empty((int(recv_counts.sum()), width))
        comm.Alltoallv([np.ascontiguousarray(send), send_counts * width, MPI.DOUBLE],
                       [recv, recv_counts * width, MPI.DOUBLE])
        mine = unpack(recv, names, {n: fields[n].dtype for n in names})
        order = np.argsort(mine["gid"], kind="stable")
        return {n: np.ascontiguousarray(v[order]) for n, v in mine.items()}

    def write(self, path: Path, fields: dict, names, attrs: dict, step: int) -> int:
        MPI, comm = self.MPI, self.comm
        mine = self._by_gid(fields, names)
        count = int(mine["gid"].size)
        offset = comm.exscan(count) or 0  # exscan leaves rank 0 with None
        total = comm.allreduce(count, op=MPI.SUM)
        dxpl = h5py.h5p.create(h5py.h5p.DATASET_XFER)
        dxpl.set_dxpl_mpio(h5py.h5fd.MPIO_COLLECTIVE)
        tmp = path.with_name(path.name + ".part")
        dying = _write_fault(self.rank, step)
        # flushing an MPI-IO file is collective: every rank flushes if one is about to die
        flush = comm.allreduce(dying, op=MPI.LOR)
        with h5py.File(tmp, "w", driver="mpio", comm=comm) as fh:
            # attributes and dataset creation are collective: every rank passes the same values
            _set_attrs(fh, attrs)
            datasets = _create_datasets(fh, names, total, {n: mine[n].dtype for n in names})
            for k, name in enumerate(names):
                ds = datasets[name]
                fspace = ds.id.get_space()
                data = mine[name]
                # exactly one collective write per rank and dataset, even from a rank with nothing
                # to write (an empty selection): a collective call that one rank leaves out hangs
                # the others, so this does not go through h5py's slicing, whose handling of an
                # empty slice is not ours to rely on
                if count:
                    fspace.select_hyperslab((offset,), (count,))
                    mspace = h5py.h5s.create_simple((count,))
                else:
                    fspace.select_none()
                    mspace = h5py.h5s.create_simple((1,))
                    mspace.select_none()
                    data = np.zeros(1, data.dtype)
                ds.id.write(mspace, fspace, data, dxpl=dxpl)
                if k == 0 and flush:
                    _die_halfway(fh, dying)
        comm.Barrier()  # every rank has closed the file before it is renamed
        size = 0
        if self.rank == 0:
            os.replace(tmp, path)
            size = path.stat().st_size
        comm.Barrier()
        return size


def make_writer(decomp, driver: str | None = None):
    driver = driver or choose_driver(decomp.size)
    return MPIIOWriter(decomp) if driver == "mpio" else SerialWriter(decomp)


def _step_of(path: Path) -> int:
    return int(path.stem.split("_")[1])


def _snapshot_files(run_dir: Path) -> list[Path]:
    return sorted((Path(run_dir) / "snapshots").glob("snap_*.h5"), key=_step_of)


def _checkpoint_files(run_dir: Path) -> list[Path]:
    return sorted((Path(run_dir) / "checkpoints").glob("ckpt_*.h5"), key=_step_of)


def _read_table(path: Path):
    """(header, rows) of a gauge CSV written by the simulation; None if absent."""
    if not path.is_file():
        return None
    lines = path.read_text().splitlines()
    if not lines:
        return None
    header = lines[0].split(",")
    rows = [[float(v) for v in ln.split(",")] for ln in lines[1:] if ln.strip()]
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    return header, data


class RunOutput:
    """Snapshots, checkpoints and the run index of one run directory."""

    def __init__(self, run_dir: Path, decomp, case, restart: bool = False, driver: str | None = None):
        self.run_dir = Path(run_dir)
        self.decomp = decomp
        self.case = case
        self.writer = make_writer(decomp, driver)
        self._bytes = 0
        self._times: dict[int, float] = {}  # step -> time of each snapshot, so the index reads none
        self._tables: dict = {}
        if decomp.rank == 0:
            for sub in ("snapshots", "checkpoints"):
                (self.run_dir / sub).mkdir(parents=True, exist_ok=True)
                for part in (self.run_dir / sub).glob("*.part"):
                    part.unlink()  # what a killed write left behind
            if restart:
                # snapshots after the checkpoint belong to the abandoned stretch of the run; the
                # restarted run writes them again
                resume = _step_of(_complete_checkpoints(self.run_dir)[-1])  # as load_checkpoint
                stale = [p for p in _snapshot_files(self.run_dir) if _step_of(p) > resume]
            else:
                stale = _snapshot_files(self.run_dir) + _checkpoint_files(self.run_dir)
                stale.append(self.run_dir / INDEX)
            for path in stale:
                path.unlink(missing_ok=True)
            self._refresh_tables()
            self._write_index(complete=False)
        decomp.barrier()

    def _attrs(self, step: int, t: float) -> dict:
        return {"layout": LAYOUT, "time": t, "time_unit": "s", "step": step, "mpisph_version": __version__,
                "case": self.case.to_toml()}

    def _with_pressure(self, fields: dict) -> dict:
        out = dict(fields)
        out["p"] = pressure(fields["rho"], self.case)
        return out

    def snapshot(self, step: int, t: float, fields: dict) -> None:
        path = self.run_dir / "snapshots" / f"snap_{step:08d}.h5"
        self._bytes += self.writer.write(path, self._with_pressure(fields), SNAPSHOT_FIELDS,
                                         self._attrs(step, t), step)
        self._times[step] = t
        self._update_index()

    def checkpoint(self, step: int, t: float, fields: dict, state: dict) -> None:
        attrs = self._attrs(step, t)
        # state holds one rank-local counter; rank 0's copy is the one restored, and a collective
        # attribute write needs the same value on every rank
        attrs["state"] = json.dumps(self.decomp.bcast(state))
        folder = self.run_dir / "checkpoints"
        # the Verlet integrator's previous step too, or a restart would not continue it bitwise
        names = CHECKPOINT_FIELDS + tuple(k for k in PREVIOUS_STEP_FIELDS if k in fields)
        self._bytes += self.writer.write(folder / f"ckpt_{step:08d}.h5", self._with_pressure(fields),
                                         names, attrs, step)
        if self.decomp.rank == 0:
            for old in _checkpoint_files(self.run_dir)[:-KEEP_CHECKPOINTS]:
                old.unlink()
            self._refresh_tables()  # the simulation flushes its gauge rows before a checkpoint
        self._update_index()

    def _update_index(self, complete: bool = False) -> None:
        if self.decomp.rank == 0:
            self._write_index(complete)
        self.decomp.barrier()

    def _write_index(self, complete: bool) -> None:
        """Rewrite run.h5 under a temporary name and rename it: links to every file on disk."""
        path = self.run_dir / INDEX
        tmp = path.with_name(path.name + ".part")
        snaps = _snapshot_files(self.run_dir)
        for snap in snaps:
            if _step_of(snap) not in self._times:  # from before a restart
                with h5py.File(snap, "r") as fh:
                    self._times[_step_of(snap)] = float(fh.attrs["time"])
        times = [self._times[_step_of(s)] for s in snaps]
        with h5py.File(tmp, "w") as fh:
            _set_attrs(fh, {"layout": LAYOUT, "mpisph_version": __version__, "case": self.case.to_toml(),
                            "complete": complete, "driver": self.writer.driver,
                            "units": json.dumps(UNITS)})
            group = fh.create_group("snapshots")
            for snap in snaps:
                # relative target: HDF5 looks for it beside run.h5, so the run directory can move
                group[f"{_step_of(snap):08d}"] = h5py.ExternalLink(f"snapshots/{snap.name}", "/")
            fh.create_dataset("snapshot_step", data=np.array([_step_of(s) for s in snaps], dtype=np.int64))
            ds = fh.create_dataset("snapshot_time", data=np.array(times, dtype=np.float64))
            ds.attrs["unit"] = "s"
            group = fh.create_group("checkpoints")
            for ckpt in _checkpoint_files(self.run_dir):
                group[f"{_step_of(ckpt):08d}"] = h5py.ExternalLink(f"checkpoints/{ckpt.name}", "/")
            gauges = fh.create_group("gauges")
            for name, table in self._tables.items():
                if name == "gauges.json":
                    gauges.attrs["gauges_json"] = table
                else:
                    ds = gauges.create_dataset(name, data=table[1])
                    ds.attrs["columns"] = table[0]
        os.replace(tmp, path)
        self._bytes += path.stat().st_size

    def _refresh_tables(self) -> None:
        """Read the gauge files rank 0 keeps beside the index (read again only when complete)."""
        self._tables = {}
        for name in ("gauges", "profile"):
            table = _read_table(self.run_dir / f"{name}.csv")
            if table is not None:
                self._tables[name] = table
        described = self.run_dir / "gauges.json"
        if described.is_file():
            self._tables["gauges.json"] = described.read_text()

    def bytes_written(self) -> int:
        return int(self.decomp.bcast(self._bytes))

    def close(self) -> None:
        """Final index, with the complete gauge tables (written by now)."""
        if self.decomp.rank == 0:
            self._refresh_tables()
        self._update_index(complete=True)


# -- reading -------------------------------------------------------------------------------------
def _readable(path: Path, names) -> bool:
    try:
        with h5py.File(path, "r") as fh:
            return all(n in fh for n in names) and "state" in fh.attrs
    except OSError:
        return False


def _complete_checkpoints(run_dir: Path) -> list[Path]:
    return [p for p in _checkpoint_files(run_dir) if _readable(p, FIELDS)]


def has_checkpoint(run_dir: Path) -> bool:
    return bool(_complete_checkpoints(run_dir))


def load_checkpoint(run_dir: Path):
    """(state, fields) of the newest complete checkpoint; every rank reads all particles."""
    path = _complete_checkpoints(run_dir)[-1]
    with h5py.File(path, "r") as fh:
        state = json.loads(fh.attrs["state"])
        fields = {k: fh[k][...] for k in FIELDS + tuple(k for k in PREVIOUS_STEP_FIELDS if k in fh)}
    return state, fields


def snapshots(run_dir) -> list[tuple[int, float, Path]]:
    """(step, time, path) of every snapshot of a run; CaseError if there is none."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise CaseError(f"run directory '{run_dir}' does not exist; give the --out directory of a run")
    files = _snapshot_files(run_dir)
    if not files:
        raise CaseError(f"'{run_dir}' holds no snapshots; run the case with --set run.snapshot_interval=... "
                        f"(seconds between snapshots) first")
    out = []
    for path in files:
        try:
            with h5py.File(path, "r") as fh:
                out.append((int(fh.attrs["step"]), float(fh.attrs["time"]), path))
        except OSError as exc:
            raise CaseError(f"snapshot '{path}' cannot be read ({exc}); delete it or rerun the "
                            f"case") from None
    return out


def read_snapshot(path) -> tuple[dict, dict]:
    """(attributes, fields) of one snapshot or checkpoint file."""
    with h5py.File(path, "r") as fh:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in fh.attrs.items()}
        fields = {k: fh[k][...] for k in fh if isinstance(fh[k], h5py.Dataset)}
    return attrs, fields
