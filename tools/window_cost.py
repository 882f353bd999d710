"""What one window of the pair loop costs against its length: the figures behind neighbours.WINDOW_MULTIPLE.

    python tools/window_cost.py [CASE.toml] [--lengths 8,12,15,16,20,22,24,28,30,32,40,48] [--repeats 7]
                                [--set section.key=value ...]

Builds the case's initial particles (still water) on one rank, bins them as a pair sum does, and
times the fluid sums of physics/rates.py (no optional terms) over windows of each given length,
starting at the start of each third fluid particle's window in its own column: the best of
--repeats sweeps, in ns a window and ns a candidate. The length, not which particles the window
holds, sets the cost (the loop has no branch), so the curve says which lengths LLVM's vector code
takes whole and which it finishes in scalar code. Loaded machines move the figures; compare within
one sitting.
"""

from __future__ import annotations

import argparse
import time

import numba as nb
import numpy as np


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default="run/depadova_test1_recommended.toml")
    p.add_argument("--lengths", default="8,12,15,16,20,22,24,28,30,32,40,48")
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--set", action="append", default=[], metavar="section.key=value")
    args = p.parse_args(argv)

    from still_pairs import still_pairs

    from mpisph.physics import rates
    from mpisph.physics.kernels import CUBIC, QUINTIC, WENDLAND, cubic_g, gaussian_g, quintic_g, wendland_g

    particles, _, grid, params = still_pairs(args.case, args.set)
    prepared = rates.prepare(particles, grid, params)
    s = prepared.sorted
    kernel_g = {CUBIC: cubic_g, WENDLAND: wendland_g, QUINTIC: quintic_g}.get(params.kid, gaussian_g)
    constants = rates.pair_constants(params._replace(delta=0.0), None, None)

    @nb.njit(**rates.VECTOR)
    def sweep(s, receivers, starts, length, constants):
        total = 0.0
        for k in range(starts.size):
            d, fx, fz, mu, count = rates.fluid_sums(kernel_g, starts[k], starts[k] + length, receivers[k], s,
                                                    constants, None, None, None)
            total += d + fx + fz + mu + count
        return total

    lengths = [int(v) for v in args.lengths.split(",")]
    receivers = np.flatnonzero(s.fluid_count == 1)[::3].astype(np.int64)
    own_column = (prepared.ranges.shape[1] - 1) // 2
    starts = prepared.ranges[receivers, own_column, 0].astype(np.int64)
    keep = starts + max(lengths) <= s.x.size
    receivers, starts = receivers[keep], starts[keep]
    print(f"{args.case}: {s.x.size} particles, {receivers.size} windows a sweep")
    for length in lengths:
        sweep(s, receivers, starts, length, constants)
        best = float("inf")
        for _ in range(args.repeats):
            start = time.perf_counter()
            sweep(s, receivers, starts, length, constants)
            best = min(best, time.perf_counter() - start)
        per_window = best / receivers.size * 1e9
        print(f"{length:4d} candidates: {per_window:7.1f} ns a window, {per_window / length:5.2f} ns a candidate")


if __name__ == "__main__":
    main()
