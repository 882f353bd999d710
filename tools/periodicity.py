"""Where a regular wave's flow stops repeating: the velocity's non-periodic part over the flume.

    python tools/periodicity.py RUN [--from T0] [--to T1] [--cell 0.06] [--x-max 6] [--png PATH] [--json PATH]

An exactly periodic paddle makes, in a flume without reflections, a flow that repeats with the wave
period T. The snapshots at one phase (t0, t0 + T, t0 + 2T, ...) are gridded (cloud-in-cell, cells of
--cell metres) and the phase's mean over the cycles taken out: what is left is the part of the flow
that does not repeat. Its RMS speed is printed by distance from the paddle and height above the bed
(cells wet in every cycle only), with the mean flow over each cycle near the paddle, and mapped with
--png. The run needs snapshots a whole fraction of T apart (run.snapshot_interval = T / n). A run
with no wavemaker (still water) should stay at rest: there the whole velocity is what is left, from
every snapshot from --from on.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from mpisph.analysis.theory import wave_period
from mpisph.config import load_case
from mpisph.errors import CaseError
from mpisph.io.rundir import read_snapshot, snapshots
from mpisph.state import FLUID

# distance from the paddle's rest position (m) and height above the bed (fractions of the depth)
X_BANDS = [0.0, 0.12, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0]
HEIGHT_BANDS = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
NEAR_PADDLE_M = 0.4  # the box whose cycle-mean flow is reported, as wide as the paddle's vortex


def grid(x, z, u, w, cell: float, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cloud-in-cell weights and weighted mean velocities on cells of `cell` metres from (0, 0), the cell
    centres at (i + 1/2) cell; NaN where no particle reaches."""
    nx, nz = shape
    fx, fz = x / cell - 0.5, z / cell - 0.5
    ix, iz = np.floor(fx).astype(np.int64), np.floor(fz).astype(np.int64)
    ax, az = fx - ix, fz - iz
    weight, su, sw = (np.zeros(nx * nz) for _ in range(3))
    for jx, wx in ((ix, 1.0 - ax), (ix + 1, ax)):
        for jz, wz in ((iz, 1.0 - az), (iz + 1, az)):
            inside = (jx >= 0) & (jx < nx) & (jz >= 0) & (jz < nz)
            flat = jx[inside] * nz + jz[inside]
            wt = (wx * wz)[inside]
            weight += np.bincount(flat, wt, nx * nz)
            su += np.bincount(flat, wt * u[inside], nx * nz)
            sw += np.bincount(flat, wt * w[inside], nx * nz)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (weight.reshape(shape), (su / weight).reshape(shape), (sw / weight).reshape(shape))


def non_periodic_flow(frames, period: float | None, per_period: int | None, cell: float, extent) -> dict:
    """frames: (t, x, z, u, w) of the fluid at times t0 + (n + j / per_period) period, t0 the first's
    (to within a time step: the snapshots fall on the first step past each). Returns the cell centres,
    the RMS non-periodic speed per cell (NaN where a cell is dry in some cycle or its phase has fewer than
    three cycles), and per cycle the RMS of the cycle's mean flow within NEAR_PADDLE_M of x = 0.
    period None: still water, whose every snapshot is measured against rest (one cycle per snapshot)."""
    nx, nz = int(round(extent[0] / cell)), int(round(extent[1] / cell))
    phases, cycles = {}, {}
    t0 = frames[0][0]
    for index, (t, x, z, u, w) in enumerate(frames):
        if period is None:
            cycle, phase = index, 0
        else:
            cycle, phase = divmod(round((t - t0) / period * per_period), per_period)
        weight, gu, gw = grid(x, z, u, w, cell, (nx, nz))
        wet = weight > 0.5
        phases.setdefault(phase, []).append((wet, gu, gw))
        cycles.setdefault(cycle, []).append((wet, gu, gw))
    squares, count = np.zeros((nx, nz)), np.zeros((nx, nz))
    for items in phases.values():
        if len(items) < 3:
            continue
        wet = np.all([i[0] for i in items], axis=0)
        for name in (1, 2):
            values = np.array([np.where(wet, i[name], 0.0) for i in items])
            reference = 0.0 if period is None else values.mean(axis=0)
            squares += ((values - reference) ** 2).sum(axis=0)
        count += np.where(wet, len(items), 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rms = np.where(count > 0, np.sqrt(squares / count), np.nan)
    xs, zs = (np.arange(nx) + 0.5) * cell, (np.arange(nz) + 0.5) * cell
    near = (xs < NEAR_PADDLE_M)[:, None]
    per_cycle = {}
    full = max(len(v) for v in cycles.values())
    for cycle, items in sorted(cycles.items()):
        if len(items) < full:
            continue
        wet = np.all([i[0] for i in items], axis=0) & near
        mean_u = np.mean([np.where(wet, i[1], 0.0) for i in items], axis=0)
        mean_w = np.mean([np.where(wet, i[2], 0.0) for i in items], axis=0)
        per_cycle[cycle] = float(np.sqrt(np.sum((mean_u ** 2 + mean_w ** 2)[wet]) / max(wet.sum(), 1)))
    return {"x": xs, "z": zs, "rms": rms, "cycle_mean_near_paddle": per_cycle}


def read_frames(run_dir: Path, t0: float, t1: float, period):
    """(t, x, z, u, w) of the fluid in every snapshot from t0 to t1, and the snapshots per period (None
    for still water, period None); CaseError if they are not a whole fraction of the period apart or
    too few."""
    chosen = [(t, path) for _, t, path in snapshots(run_dir) if t0 - 1e-6 <= t <= t1 + 1e-6]
    if len(chosen) < 2:
        raise CaseError(f"{run_dir} has fewer than two snapshots from {t0:g} s to {t1:g} s; rerun with "
                        f"--set run.snapshot_interval=... (a fraction of the wave period)")
    per_period = None if period is None else period / (chosen[1][0] - chosen[0][0])
    if per_period is not None and abs(per_period - round(per_period)) > 0.01:
        raise CaseError(f"the snapshots are not a whole fraction of the wave period {period:g} s apart; "
                        f"rerun with --set run.snapshot_interval={period / 8:g}")
    frames = []
    for t, path in chosen:
        _, fields = read_snapshot(path)
        fluid = fields["kind"] == FLUID
        frames.append((t, *(fields[n][fluid].astype(float) for n in ("x", "z", "u", "w"))))
    return frames, None if per_period is None else int(round(per_period))


def band_rms(result: dict, depth: float) -> list[dict]:
    """The RMS speed over the cells of each band of distance from the paddle and height above the bed
    (NaN where no cell of a band is wet throughout)."""
    xs, zs, rms = result["x"], result["z"], result["rms"]
    rows = []
    for lo, hi in zip(X_BANDS[:-1], X_BANDS[1:]):
        if lo >= xs[-1]:
            break
        speeds = []
        for zlo, zhi in zip(HEIGHT_BANDS[:-1], HEIGHT_BANDS[1:]):
            inside = ((xs >= lo) & (xs < hi))[:, None] & ((zs >= zlo * depth) & (zs < zhi * depth))[None, :]
            values = rms[inside]
            values = values[np.isfinite(values)]
            speeds.append(float(np.sqrt(np.mean(values ** 2))) if values.size else float("nan"))
        rows.append({"x_m": [lo, hi], "rms_m_s": speeds})
    return rows


def table(rows: list[dict]) -> list[str]:
    lines = ["x from the paddle (m)  " + " ".join(f"{lo:.1f}-{hi:.1f} d" for lo, hi in
                                             zip(HEIGHT_BANDS[:-1], HEIGHT_BANDS[1:])) + "   (mm/s RMS)"]
    for row in rows:
        cells = " ".join(f"{1000 * v:9.1f}" if np.isfinite(v) else f"{'-':>9}" for v in row["rms_m_s"])
        lines.append(f"{row['x_m'][0]:5.2f} - {row['x_m'][1]:5.2f}          " + cells)
    return lines


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run")
    p.add_argument("--from", dest="t0", type=float, default=10.0, help="first snapshot time (s)")
    p.add_argument("--to", dest="t1", type=float, default=1e9, help="last snapshot time (s)")
    p.add_argument("--cell", type=float, default=0.06, help="grid cell (m)")
    p.add_argument("--x-max", type=float, default=6.0, help="how far from the paddle to map (m)")
    p.add_argument("--png", help="write the map here")
    p.add_argument("--json", help="write the table and the flow near the paddle here")
    a = p.parse_args(argv)
    try:
        case_file = Path(a.run) / "case.toml"
        if not case_file.is_file():
            raise CaseError(f"{a.run} is not an mpisph run directory (it has no case.toml); give the --out "
                            f"directory of a run with snapshots")
        case = load_case(case_file)
        period = None if case.wavemaker.kind == "none" else wave_period(case)
        depth = case.geometry.water_depth
        frames, per_period = read_frames(Path(a.run), a.t0, a.t1, period)
    except CaseError as exc:
        sys.exit(f"periodicity: error: {exc}")
    result = non_periodic_flow(frames, period, per_period, a.cell, (a.x_max, depth * 1.3))
    cycles = result["cycle_mean_near_paddle"]
    what = "still water: the speed" if period is None else f"period {period:g} s: the non-periodic speed"
    print(f"{a.run}: {what}, {len(frames)} snapshots from {frames[0][0]:.2f} s, cells {a.cell:g} m")
    rows = band_rms(result, depth)
    print("\n".join(table(rows)))
    # when each cycle starts (with still water, each snapshot)
    starts = {c: frames[c][0] if period is None else frames[0][0] + c * period for c in cycles}
    what = "at each snapshot" if period is None else "over each cycle"
    print(f"mean flow {what} within {NEAR_PADDLE_M} m of the paddle (mm/s RMS): "
          + " ".join(f"{starts[c]:.1f} s {1000 * v:.0f}" for c, v in cycles.items()))
    if a.json:
        Path(a.json).write_text(json.dumps({
            "run": str(a.run), "still_water": period is None, "from_s": frames[0][0], "to_s": frames[-1][0],
            "cell_m": a.cell, "height_bands_over_depth": HEIGHT_BANDS,
            "bands": [{"x_m": r["x_m"], "rms_m_s": [v if np.isfinite(v) else None for v in r["rms_m_s"]]}
                      for r in rows],
            "near_paddle_m": NEAR_PADDLE_M,
            "near_paddle_flow_m_s": {f"{start:.2f}": cycles[c] for c, start in starts.items()}}, indent=1))
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(12, 3))
        image = ax.pcolormesh(result["x"], result["z"], 1000 * result["rms"].T, shading="nearest",
                              vmin=0.0, vmax=np.nanpercentile(1000 * result["rms"], 99))
        fig.colorbar(image, ax=ax, label="non-periodic speed, RMS (mm/s)")
        ax.set_xlabel("x from the paddle's rest position (m)")
        ax.set_ylabel("z (m)")
        ax.set_aspect("equal")
        fig.tight_layout()
        fig.savefig(a.png, dpi=120)


if __name__ == "__main__":
    main()
