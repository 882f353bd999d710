"""Run output: HDF5 snapshots and checkpoints, written so that a kill never spoils earlier files.

Each snapshot and checkpoint is its own HDF5 file, written under a temporary name and renamed
into place once complete.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from .geometry import FIELDS

UNITS = {"x": "m", "z": "m", "u": "m/s", "w": "m/s", "rho": "kg/m^3", "p": "Pa", "mass": "kg/m",
         "kind": "0 fluid, 1 wall, 2 paddle", "gid": "", "x_rest": "m"}
KEEP_CHECKPOINTS = 2


def _write_atomic(path: Path, arrays: dict, attrs: dict) -> int:
    tmp = path.with_name(path.name + ".part")
    with h5py.File(tmp, "w") as fh:
        for k, v in attrs.items():
            fh.attrs[k] = v
        for name, values in arrays.items():
            ds = fh.create_dataset(name, data=values)
            ds.attrs["unit"] = UNITS.get(name, "")
    os.replace(tmp, path)
    return path.stat().st_size


class RunOutput:
    def __init__(self, run_dir: Path, decomp, case, restart: bool = False):
        self.run_dir = Path(run_dir)
        self.decomp = decomp
        self.case = case
        self._bytes = 0
        if decomp.rank == 0:
            (self.run_dir / "snapshots").mkdir(exist_ok=True)
            (self.run_dir / "checkpoints").mkdir(exist_ok=True)
        decomp.barrier()

    def _gather(self, fields):
        return self.decomp.gather_to_root(fields, FIELDS)

    def _attrs(self, step, t):
        return {"time": t, "step": step, "mpisph_version": __version__, "case": self.case.to_toml()}

    def snapshot(self, step: int, t: float, fields: dict) -> None:
        everything = self._gather(fields)
        if everything is not None:
            self._bytes += _write_atomic(self.run_dir / "snapshots" / f"snap_{step:08d}.h5", everything,
                                         self._attrs(step, t))
        self.decomp.barrier()

    def checkpoint(self, step: int, t: float, fields: dict, state: dict) -> None:
        everything = self._gather(fields)
        if everything is not None:
            attrs = self._attrs(step, t)
            attrs["state"] = json.dumps(state)
            folder = self.run_dir / "checkpoints"
            self._bytes += _write_atomic(folder / f"ckpt_{step:08d}.h5", everything, attrs)
            for old in sorted(folder.glob("ckpt_*.h5"))[:-KEEP_CHECKPOINTS]:
                old.unlink()
        self.decomp.barrier()

    def bytes_written(self) -> int:
        return int(self.decomp.bcast(self._bytes))

    def close(self) -> None:
        pass


def _checkpoints(run_dir: Path):
    return sorted((Path(run_dir) / "checkpoints").glob("ckpt_*.h5"))


def has_checkpoint(run_dir: Path) -> bool:
    return bool(_checkpoints(run_dir))


def load_checkpoint(run_dir: Path):
    """(state, fields) of the newest complete checkpoint; every rank reads all particles."""
    path = _checkpoints(run_dir)[-1]
    with h5py.File(path, "r") as fh:
        state = json.loads(fh.attrs["state"])
        fields = {k: fh[k][...] for k in FIELDS}
    return state, fields
