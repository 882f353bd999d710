"""Where one pair sum's time goes: binning, sorted copy, windows and the sums, on one rank.

    python tools/pair_parts.py [CASE.toml] [--repeats 20] [--set section.key=value ...]

Builds the case's initial particles (still water), then times each part of mpisph's pair sum
(physics/rates.py: `prepare` is the binning, the sorted copy and the windows; `compute_rates` is
all of it) as the mean of --repeats calls after one warm call, and counts the candidates a particle
visits: in the windows as they are (widened to multiples of neighbours.WINDOW_MULTIPLE), as they
would be without the widening, and with each side column's window cut to the particle's own reach
sqrt(support^2 - gap^2). These are the figures the decisions of docs/performance.md ("Measured and
not adopted") rest on; as with tools/bench.py, compare within one sitting.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def mean_ms(call, repeats):
    call()
    start = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - start) / repeats * 1e3


def candidates_per_particle(sorted_z, sorted_x, column_start, grid, support, own_reach, widen):
    """Mean candidates a particle would visit in the three columns around its own: within the support
    of its height (or its own reach in a side column), optionally widened as neighbours._widened does."""
    from mpisph.physics.neighbours import WINDOW_MULTIPLE

    total = 0
    for column in range(column_start.size - 1):
        for a in range(column_start[column], column_start[column + 1]):
            for offset in (-1, 0, 1):
                other = column + offset
                if other < 0 or other >= column_start.size - 1:
                    continue
                reach = support
                if own_reach and offset:
                    edge = grid.x_origin + (column + grid.col_lo + (offset > 0)) * grid.column_width
                    gap = abs(sorted_x[a] - edge)
                    reach = math.sqrt(max(support * support - gap * gap, 0.0))
                heights = sorted_z[column_start[other]:column_start[other + 1]]
                count = int(np.searchsorted(heights, sorted_z[a] + reach, "right")
                            - np.searchsorted(heights, sorted_z[a] - reach, "left"))
                if widen and count:
                    count = min(count + (-count) % WINDOW_MULTIPLE, heights.size)
                total += count
    return total / sorted_z.size


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default="run/depadova_test1.toml")
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--set", action="append", default=[], metavar="section.key=value")
    args = p.parse_args(argv)

    from still_pairs import still_pairs

    from mpisph.physics import neighbours, rates
    from mpisph.state import FLUID

    particles, n_owned, grid, params = still_pairs(args.case, args.set)
    support = params.support * params.h
    order, column_start = neighbours.bin_by_column(particles.x, particles.z, particles.gid, grid)
    s = rates.sorted_copy(particles, order, params.rho0, params.b_coef, params.gamma, params.c0)
    reach = neighbours.column_reach(support, grid.column_width)
    out = rates.empty_rates(n_owned, False)
    fluid = int(np.count_nonzero(particles.kind == FLUID))
    print(f"{args.case}: {particles.x.size} particles ({fluid} fluid), support {support:.4f} m")
    parts = {
        "binning": lambda: neighbours.bin_by_column(particles.x, particles.z, particles.gid, grid),
        "sorted copy": lambda: rates.sorted_copy(particles, order, params.rho0, params.b_coef, params.gamma,
                                                 params.c0),
        "windows": lambda: neighbours.candidate_ranges(s.z, column_start, reach),
        "whole pair sum": lambda: rates.compute_rates(n_owned, particles, grid, params, False, out),
    }
    for name, call in parts.items():
        print(f"{name:>15}: {mean_ms(call, args.repeats):8.2f} ms")
    ranges = neighbours.candidate_ranges(s.z, column_start, reach)
    as_they_are = (ranges[:, :, 1] - ranges[:, :, 0]).sum(axis=1).mean()
    print(f"candidates a particle, windows as they are: {as_they_are:.2f}")
    for label, own_reach, widen in (("without the widening", False, False),
                                    ("reach per particle, widened", True, True),
                                    ("reach per particle, exact", True, False)):
        count = candidates_per_particle(s.z, s.x, column_start, grid, support, own_reach, widen)
        print(f"candidates a particle, {label}: {count:.2f}")


if __name__ == "__main__":
    main()
