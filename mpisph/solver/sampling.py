"""Sampling the gauges: each computed by the rank owning its x, summed on rank 0, written by rank 0.

Rows are kept on rank 0 and appended to gauges.csv and profile.csv every GAUGE_ROWS_PER_FLUSH
samples (so a long run can be watched as it goes) and before every checkpoint. With active absorption
absorber.csv gets a row at each sample too: the absorbing paddle's reading and motion (every rank
updates the absorber alike, so rank 0's is the run's).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..io import gauge_csv
from ..io.rundir import GAUGE_DESCRIPTION
from ..physics.interpolation import point_velocities, surface_elevations

GAUGE_ROWS_PER_FLUSH = 250


class GaugeSampler:
    def __init__(self, sim, run_dir: Path | None):
        self.sim = sim
        self.gauges = sim.gauges
        self.run_dir = run_dir if sim.rank == 0 else None  # only rank 0 writes the tables
        self.gauge_rows: list[list[float]] = []
        self.profile_rows: list[list[float]] = []
        self.absorber_rows: list[list[float]] = []

    @property
    def active(self) -> bool:
        g = self.gauges
        return bool(g.elevation_x.size + g.velocity_x.size + g.profile_x.size)

    def sample(self) -> None:
        """One row of every gauge at the present time (rank 0 keeps it)."""
        sim = self.sim
        t0 = time.perf_counter()
        g = self.gauges
        local, _, _ = sim.local_particles(sim.fields)
        args = (local["x"], local["z"], local["rho"], local["mass"], local["kind"], sim.kernel.kid, sim.h,
                sim.kernel.support)
        xs = np.concatenate([g.elevation_x, g.profile_x])
        beds = np.concatenate([g.elevation_bed, g.profile_bed])
        own = sim.decomp.mine(xs)
        eta = np.zeros(xs.size)
        if own.any():
            vals = np.empty(int(own.sum()))
            surface_elevations(xs[own], beds[own], *args, sim.case.particles.dx, vals)
            eta[own] = vals - sim.domain.still_water
        vel = np.zeros(2 * g.velocity_x.size)
        own_v = sim.decomp.mine(g.velocity_x)
        if own_v.any():
            uu = np.empty(int(own_v.sum()))
            ww = np.empty(int(own_v.sum()))
            point_velocities(g.velocity_x[own_v], g.velocity_z[own_v], local["x"], local["z"], local["u"],
                             local["w"], local["rho"], local["mass"], local["kind"], sim.kernel.kid, sim.h,
                             sim.kernel.support, uu, ww)
            vel[0::2][own_v] = uu
            vel[1::2][own_v] = ww
        total = sim.decomp.sum(np.concatenate([eta, vel]))  # exactly one rank gives each value
        if sim.rank == 0:
            ne = g.elevation_x.size
            self.gauge_rows.append([sim.t] + total[:ne].tolist() + total[xs.size:].tolist())
            if g.profile_x.size:
                self.profile_rows.append([sim.t] + total[ne:xs.size].tolist())
            if sim.absorber is not None:
                self.absorber_rows.append(sim.absorber.record())
            if len(self.gauge_rows) >= GAUGE_ROWS_PER_FLUSH:
                self.flush()
        sim.timers["gauges"] += time.perf_counter() - t0

    def write_headers(self, restart: bool) -> None:
        """gauges.json always; the CSV headers on a new run (a restart first drops the rows written
        after its checkpoint)."""
        if self.run_dir is None:
            return
        (self.run_dir / GAUGE_DESCRIPTION).write_text(json.dumps(self.gauges.describe(self.sim.domain.still_water),
                                                                 indent=1))
        if restart:
            for name in gauge_csv.TABLES:
                gauge_csv.truncate_after(self.run_dir / name, self.sim.t)
            return
        gauge_csv.write_header(self.run_dir / gauge_csv.GAUGES, self.gauges.columns)
        if self.gauges.profile_x.size:
            header = ["time [s]"] + [f"eta x {x:.3f} m [m]" for x in self.gauges.profile_x]
            gauge_csv.write_header(self.run_dir / gauge_csv.PROFILE, header)
        if self.sim.absorber is not None:
            gauge_csv.write_header(self.run_dir / gauge_csv.ABSORBER, self.sim.absorber.record_columns)

    def flush(self) -> None:
        if self.run_dir is None:
            return
        for name, rows in ((gauge_csv.GAUGES, self.gauge_rows), (gauge_csv.PROFILE, self.profile_rows),
                           (gauge_csv.ABSORBER, self.absorber_rows)):
            if rows:
                gauge_csv.append_rows(self.run_dir / name, rows)
                rows.clear()
