"""The run directory: its checks before a run, its snapshots and checkpoints, and run.h5, its index.

RUN_DIR/run.h5 is the file to open: it holds HDF5 external links to every snapshot and checkpoint,
the gauge tables, the resolved case and the mpisph version, and is itself rewritten by rename.
Layout and reading in docs/output.md.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..errors import CaseError
from ..physics.eos import pressure
from ..state import FIELDS, PREVIOUS_STEP_FIELDS
from . import checkpoint as ckpt
from . import gauge_csv
from .hdf5 import UNITS, make_writer, read_particles

LAYOUT = "mpisph-run/1"
INDEX = "run.h5"
CASE_FILE = "case.toml"
SUMMARY = "summary.json"
GAUGE_DESCRIPTION = "gauges.json"
SNAPSHOT_FIELDS = ("x", "z", "u", "w", "rho", "p", "mass", "kind", "gid")
CHECKPOINT_FIELDS = FIELDS + ("p",)  # the full state, and p so a checkpoint reads like a snapshot
# what a new run removes from a run directory it is allowed to reuse
STALE = (*gauge_csv.TABLES, SUMMARY)


def make_output_dir(out_dir: Path) -> None:
    """Create a converter's output directory (and its parents); CaseError if it cannot be created."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CaseError(f"cannot create {out_dir} ({exc.strerror}); give a writable --out") from None


def check_run_dir(run_dir: Path, case_toml: str, overwrite: bool) -> None:
    """CaseError if a run cannot write run_dir: a file, not writable, or holding another run."""
    if run_dir.exists() and not run_dir.is_dir():
        raise CaseError(f"--out {run_dir} is a file, not a directory; choose another --out")
    # the nearest existing ancestor must be a writable directory, or mkdir fails after the checks
    ancestor = run_dir.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
        raise CaseError(f"cannot create or write {run_dir}: {ancestor} is not a writable directory; "
                        f"choose another --out")
    existing = run_dir / CASE_FILE
    if existing.is_file() and not overwrite and existing.read_text() != case_toml:
        raise CaseError(f"{run_dir} holds a different run; choose another --out, or add --overwrite")
    if run_dir.is_dir() and not existing.is_file() and any(run_dir.iterdir()) and not overwrite:
        raise CaseError(f"{run_dir} is not empty and holds no mpisph run; choose another --out")


def check_restart_dir(run_dir: Path) -> None:
    if not (run_dir / CASE_FILE).is_file():
        raise CaseError(f"--restart {run_dir}: no case.toml there; give the directory of an earlier run")
    if not ckpt.has_checkpoint(run_dir):
        raise CaseError(f"--restart {run_dir}: no complete checkpoint there; start the run afresh")


def start_run_dir(run_dir: Path, case_toml: str, restart: bool) -> None:
    """Rank 0, once every check has passed: create the directory and write the resolved case (on a
    restart too: it then holds the new run.t_end); a new run drops the tables of an earlier one."""
    run_dir.mkdir(parents=True, exist_ok=True)
    if not restart:
        for stale in STALE:
            (run_dir / stale).unlink(missing_ok=True)
    (run_dir / CASE_FILE).write_text(case_toml)


def _snapshot_files(run_dir: Path) -> list[Path]:
    return sorted((Path(run_dir) / "snapshots").glob("snap_*.h5"), key=ckpt.step_of)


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
    return read_particles(path)


class RunOutput:
    """Snapshots, checkpoints and the run index of one run directory."""

    def __init__(self, run_dir: Path, decomp, case, restart: bool = False, driver: str | None = None):
        self.run_dir = Path(run_dir)
        self.decomp = decomp
        self.case = case
        self.writer = make_writer(decomp, driver)
        self.snapshot_dtype = np.float32 if case.run.snapshot_precision == "float32" else np.float64
        self._bytes = 0
        self._times: dict[int, float] = {}  # step -> time of each snapshot, so the index reads none
        self._tables: dict = {}
        if decomp.rank == 0:
            self._clear(restart)
            self._refresh_tables()
            self._write_index(complete=False)
        decomp.barrier()

    def _clear(self, restart: bool) -> None:
        for sub in ("snapshots", ckpt.FOLDER):
            (self.run_dir / sub).mkdir(parents=True, exist_ok=True)
            for part in (self.run_dir / sub).glob("*.part"):
                part.unlink()  # what a killed write left behind
        if restart:
            # snapshots after the checkpoint belong to the abandoned stretch of the run; the
            # restarted run writes them again
            resume = ckpt.step_of(ckpt.complete_checkpoints(self.run_dir)[-1])  # as load_checkpoint
            stale = [p for p in _snapshot_files(self.run_dir) if ckpt.step_of(p) > resume]
        else:
            stale = _snapshot_files(self.run_dir) + ckpt.checkpoint_files(self.run_dir)
            stale.append(self.run_dir / INDEX)
        for path in stale:
            path.unlink(missing_ok=True)

    def _attrs(self, step: int, t: float) -> dict:
        return {"layout": LAYOUT, "time": t, "time_unit": "s", "step": step, "mpisph_version": __version__,
                "case": self.case.to_toml()}

    def _with_pressure(self, fields: dict) -> dict:
        out = dict(fields)
        ph = self.case.physics
        out["p"] = pressure(fields["rho"], ph.rho0, self.case.c0, ph.gamma)
        return out

    def snapshot(self, step: int, t: float, fields: dict) -> None:
        path = self.run_dir / "snapshots" / f"snap_{step:08d}.h5"
        written = self._with_pressure(fields)
        for name in SNAPSHOT_FIELDS:
            if written[name].dtype == np.float64:
                written[name] = written[name].astype(self.snapshot_dtype)
        self._bytes += self.writer.write(path, written, SNAPSHOT_FIELDS, self._attrs(step, t), step)
        self._times[step] = t
        self._update_index()

    def checkpoint(self, step: int, t: float, fields: dict, state: dict) -> None:
        attrs = self._attrs(step, t)
        # state holds one rank-local counter; rank 0's copy is the one restored, and a collective
        # attribute write needs the same value on every rank
        attrs["state"] = json.dumps(self.decomp.bcast(state))
        # the Verlet integrator's previous step too, or a restart would not continue it bitwise
        names = CHECKPOINT_FIELDS + tuple(k for k in PREVIOUS_STEP_FIELDS if k in fields)
        self._bytes += self.writer.write(ckpt.checkpoint_path(self.run_dir, step), self._with_pressure(fields),
                                         names, attrs, step)
        if self.decomp.rank == 0:
            for old in ckpt.checkpoint_files(self.run_dir)[:-ckpt.KEEP]:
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
            if ckpt.step_of(snap) not in self._times:  # from before a restart
                with h5py.File(snap, "r") as fh:
                    self._times[ckpt.step_of(snap)] = float(fh.attrs["time"])
        with h5py.File(tmp, "w") as fh:
            for k, v in {"layout": LAYOUT, "mpisph_version": __version__, "case": self.case.to_toml(),
                         "complete": complete, "driver": self.writer.driver, "units": json.dumps(UNITS)}.items():
                fh.attrs[k] = v
            self._link_files(fh, "snapshots", snaps)
            fh.create_dataset("snapshot_step", data=np.array([ckpt.step_of(s) for s in snaps], dtype=np.int64))
            ds = fh.create_dataset("snapshot_time", data=np.array([self._times[ckpt.step_of(s)] for s in snaps],
                                                                  dtype=np.float64))
            ds.attrs["unit"] = "s"
            self._link_files(fh, ckpt.FOLDER, ckpt.checkpoint_files(self.run_dir))
            gauges = fh.create_group("gauges")
            for name, table in self._tables.items():
                if name == GAUGE_DESCRIPTION:
                    gauges.attrs["gauges_json"] = table
                else:
                    ds = gauges.create_dataset(name, data=table[1])
                    ds.attrs["columns"] = table[0]
        os.replace(tmp, path)
        self._bytes += path.stat().st_size

    @staticmethod
    def _link_files(fh, group_name: str, files) -> None:
        group = fh.create_group(group_name)
        for path in files:
            # relative target: HDF5 looks for it beside run.h5, so the run directory can move
            group[f"{ckpt.step_of(path):08d}"] = h5py.ExternalLink(f"{group_name}/{path.name}", "/")

    def _refresh_tables(self) -> None:
        """Read the gauge files rank 0 keeps beside the index (read again only when complete)."""
        self._tables = {}
        for name in gauge_csv.TABLES:
            if (self.run_dir / name).is_file():
                self._tables[name.removesuffix(".csv")] = gauge_csv.read_table(self.run_dir / name)
        described = self.run_dir / GAUGE_DESCRIPTION
        if described.is_file():
            self._tables[GAUGE_DESCRIPTION] = described.read_text()

    def bytes_written(self) -> int:
        return int(self.decomp.bcast(self._bytes))

    def close(self) -> None:
        """Final index, with the complete gauge tables (written by now)."""
        if self.decomp.rank == 0:
            self._refresh_tables()
        self._update_index(complete=True)
