"""Snapshots to VTK for ParaView (the command python -m mpisph.vtu RUN_DIR [--out DIR]).

One .vtu per snapshot (every particle a VTK_VERTEX cell, so ParaView draws it without a glyph
filter; points at (x, 0, z)) with every particle field as point data, and run.pvd, the collection
with the snapshot times, so that ParaView opens the whole run as one time series.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import CaseError, OneLineParser, report
from .rundir import make_output_dir, read_snapshot, snapshots


def to_mesh(fields: dict):
    import meshio

    n = fields["x"].size
    points = np.column_stack([fields["x"], np.zeros(n), fields["z"]])
    point_data = {name: np.ascontiguousarray(v) for name, v in fields.items()}
    # a vector ParaView can colour by magnitude or draw as glyphs
    point_data["velocity"] = np.column_stack([fields["u"], np.zeros(n), fields["w"]])
    cells = [meshio.CellBlock("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]
    return meshio.Mesh(points, cells, point_data=point_data)


def write_pvd(path: Path, entries) -> None:
    """entries: (time, file name relative to path's folder)."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{t!r}" group="" part="0" file={quoteattr(name)}/>'
              for t, name in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines))


def convert(run_dir, out_dir=None) -> Path:
    """Write the .vtu files and run.pvd; return the .pvd path. Raises CaseError."""
    run_dir = Path(run_dir)
    found = snapshots(run_dir)
    out_dir = Path(out_dir) if out_dir else run_dir / "vtu"
    make_output_dir(out_dir)
    entries = []
    for step, t, path in found:
        _, fields = read_snapshot(path)
        name = f"snap_{step:08d}.vtu"
        to_mesh(fields).write(out_dir / name, file_format="vtu", binary=True)
        entries.append((t, name))
    pvd = out_dir / "run.pvd"
    write_pvd(pvd, entries)
    return pvd


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m mpisph.vtu", description=__doc__.splitlines()[0])
    p.add_argument("run_dir", help="directory of a run (its --out)")
    p.add_argument("--out", help="folder for the .vtu files and run.pvd (default RUN_DIR/vtu)")
    args = p.parse_args(argv)
    try:
        pvd = convert(args.run_dir, args.out)
    except CaseError as exc:
        return report(exc)
    print(f"mpisph.vtu: wrote {pvd} (open it in ParaView)")
    return 0

