"""The gauge tables of a run directory, gauges.csv, profile.csv and absorber.csv: one writer and one reader.

Rank 0 writes them: a header of column names with units, then one row per sample, the time with 6
decimals and every value with 6 significant digits. Rows are appended as the run goes, so a long
run can be watched; a restart drops the rows written after the checkpoint it continues from.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import CaseError

GAUGES = "gauges.csv"
PROFILE = "profile.csv"
ABSORBER = "absorber.csv"  # with active absorption: what the absorbing paddle read and did
TABLES = (GAUGES, PROFILE, ABSORBER)
TIME_DECIMALS = 6


def format_row(row) -> str:
    return ",".join(f"{v:.6g}" if i else f"{v:.{TIME_DECIMALS}f}" for i, v in enumerate(row)) + "\n"


def write_header(path: Path, columns) -> None:
    path.write_text(",".join(columns) + "\n")


def append_rows(path: Path, rows) -> None:
    with open(path, "a") as fh:
        fh.writelines(format_row(r) for r in rows)


def truncate_after(path: Path, t: float) -> None:
    """Drop the rows after time t (a restart continues from a checkpoint at t)."""
    if not path.exists():
        return
    lines = path.read_text().splitlines(keepends=True)
    # the rows hold t rounded to 6 decimals: compare rounded with rounded, or the checkpoint's own
    # row is dropped whenever its time rounds up
    until = float(f"{t:.{TIME_DECIMALS}f}")
    kept = lines[:1] + [ln for ln in lines[1:] if float(ln.split(",", 1)[0]) <= until]
    tmp = path.with_suffix(".csv.tmp")
    tmp.write_text("".join(kept))
    os.replace(tmp, path)


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """(header, rows sorted by time) of a gauge table; CaseError if it cannot be read.

    A last line cut short by a running or killed job is dropped, and so is a repeated time.
    """
    try:
        lines = Path(path).read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path} cannot be read ({exc.__class__.__name__}); check the file") from None
    if not lines:
        raise CaseError(f"{path} is empty; the run wrote no header (was it started?)")
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:] if ln.strip()]
    rows = [r for r in rows if len(r) == len(header)]
    try:
        data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    except ValueError:
        raise CaseError(f"{path} holds a row that is not numbers; rewrite it or rerun the case") from None
    data = data[np.argsort(data[:, 0], kind="stable")]
    keep = np.concatenate([[True], np.diff(data[:, 0]) > 0]) if len(rows) else np.zeros(0, bool)
    return header, data[keep]
