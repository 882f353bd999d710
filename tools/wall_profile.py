"""Still water against the bed, DBC and mDBC: where the first fluid row settles and how the pressure
near the bed compares with hydrostatics.

    python tools/wall_profile.py [--t-end 8] [--kinds dbc,mdbc]

Runs `run/still_water.toml` (1 m of tank, 0.4 m of water, dx = 0.02 m) with six boundary layers on
one rank for each boundary kind, averages every particle's pressure over the last second (some
twelve acoustic periods 4 d / c0) and the free surface from an elevation gauge at the centre over
the same second, and prints, from the fluid between x = 0.2 and 0.8 m (clear of the side walls):

- the first fluid row's height above the boundary interface, which lies dx/2 outside the first
  boundary layer (English et al. 2022; with mDBC the builder puts that layer dx/2 behind the bed
  line, with DBC on it), and above the first layer itself;
- the mean pressure of each of the lowest twelve rows (rows of one spacing counted from the lowest
  fluid particle, up to 3h below the surface: above that the surface truncates the kernel sums)
  against rho0 g (eta - z), eta the measured level. Weak compressibility puts the density 0.5-1%
  above rho0 in the lower half of the column, and the level is known to the gauge's dx/8, so a ratio
  within 1% of one is hydrostatic;
- dp/dz fitted over those rows above the first, against the column's mean density times g, and how
  far the first row's pressure lies off that line.
"""

from __future__ import annotations

import argparse

import numpy as np

CASE = "run/still_water.toml"


def still_tank(kind: str, t_end: float):
    """The still-water tank with boundary.kind = kind run to t_end on this process: (case, fields in
    global-id order, each particle's pressure averaged over the last second, the mean level)."""
    from mpi4py import MPI

    from mpisph.config import load_case, parse_override
    from mpisph.physics.eos import pressure
    from mpisph.solver.sampling import GaugeSampler
    from mpisph.solver.simulation import Simulation

    case = load_case(CASE, overrides=[parse_override(s) for s in (
        f"boundary.kind={kind}", "geometry.boundary_layers=6", "gauges.elevation_x=[0.5]")])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    sampler = GaugeSampler(sim, None)
    total, samples, levels = 0.0, 0, []
    while sim.t < t_end:
        sim.step()
        if sim.t > t_end - 1.0 and sim.step_count % 10 == 0:
            order = np.argsort(sim.fields["gid"])
            total = total + pressure(sim.fields["rho"], case.physics.rho0, case.c0, case.physics.gamma)[order]
            samples += 1
            sampler.sample()
            levels.append(sampler.gauge_rows[-1][1])
    fields = {k: v[np.argsort(sim.fields["gid"])] for k, v in sim.fields.items()}
    return case, fields, total / samples, case.geometry.water_depth + float(np.mean(levels))


def wall_profile(case, fields, mean_p, level) -> dict:
    """The first fluid row's place and the pressure by row of one spacing, as the module says; also
    how far the first row's pressure lies off the line fitted through the rows above it."""
    from mpisph.state import FLUID

    dx, g, rho0 = case.particles.dx, case.physics.gravity, case.physics.rho0
    fluid = fields["kind"] == FLUID
    middle = (fields["x"] > 0.2) & (fields["x"] < 0.8)
    first_layer = fields["z"][~fluid & middle & (fields["z"] < 0.5 * dx)].max()
    interface = first_layer + 0.5 * dx
    # below the top rows, whose kernel sums the surface truncates; rows of one spacing counted from
    # the lowest fluid particle, as the lattice settles
    column = fluid & middle & (fields["z"] < level - 3.0 * case.h)
    bottom = fields["z"][column].min()
    row_of = np.round((fields["z"] - bottom) / dx).astype(int)
    rows = [column & (row_of == k) for k in range(int(row_of[column].max()) + 1)]
    rows = [row for row in rows if row.any()]
    z = np.array([fields["z"][row].mean() for row in rows])
    p = np.array([mean_p[row].mean() for row in rows])
    slope, intercept = np.polyfit(z[1:], p[1:], 1)
    rho_g = fields["rho"][column].mean() * g
    return {"dx": dx, "first_row_above_interface": (z[0] - interface) / dx,
            "first_row_above_first_layer": (z[0] - first_layer) / dx,
            "rows_z_above_interface": z - interface, "p_over_hydrostatic": p / (rho0 * g * (level - z)),
            "dp_dz_over_rho_g": -slope / rho_g,
            "first_row_off_the_line": (p[0] - (intercept + slope * z[0])) / p[0]}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--t-end", type=float, default=8.0)
    p.add_argument("--kinds", default="dbc,mdbc")
    args = p.parse_args(argv)
    for kind in args.kinds.split(","):
        profile = wall_profile(*still_tank(kind, args.t_end))
        dx = profile["dx"]
        rows = " ".join(f"{z / dx:.2f}:{r:.3f}" for z, r in
                        zip(profile["rows_z_above_interface"][:12], profile["p_over_hydrostatic"][:12]))
        print(f"{kind}: first fluid row {profile['first_row_above_interface']:.3f} dx above the interface "
              f"({profile['first_row_above_first_layer']:.3f} dx above the first boundary layer); "
              f"p / rho0 g (eta - z) by row (height above the interface in dx: ratio) {rows}; "
              f"dp/dz over the rows above the first: {profile['dp_dz_over_rho_g']:.4f} rho g, the first row "
              f"off that line by {profile['first_row_off_the_line']:+.4f}")


if __name__ == "__main__":
    main()
