"""Neighbour search: particles in columns of one global grid, sorted by height in each column.

The flume is divided along x into columns of width support / COLUMNS_PER_SUPPORT numbered from
the global origin, so a particle's column is the same on every rank. A rank bins its owned
particles and its ghosts on the columns col_lo .. col_lo + ncols - 1 that they span and orders each
column by (z, global id). A particle's neighbours then lie in the COLUMNS_PER_SUPPORT columns on
either side of its own, and in each of those columns they are one contiguous run of indices: the
particles whose z is within the column's reach of the particle's z, the reach being the support,
or less for a column whose near edge is already some distance away in x. Those runs hold the same
particles in the same order whatever else a rank holds, which is what makes every pair sum (physics/
rates.py, physics/shepard.py) bitwise independent of the decomposition.

Compared with square cells one support wide (the 3 x 3 cells around a particle, 9 support^2 of
candidates for the pi support^2 that interact), the height windows of columns one support wide
visit 6 support^2, two thirds of the candidates. Narrower columns would visit fewer (4.7 support^2
at two per support), but in twice as many windows, each a loop whose start and end cost more than
the candidates it saves (measured on Test 1).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba as nb
import numpy as np

COLUMNS_PER_SUPPORT = 1


def vector_lanes(cpu_name: str, has_avx512: bool) -> int:
    """Doubles in the vector registers LLVM fills on this CPU: 8 where it takes 512-bit registers
    (AVX-512 on AMD Zen 4 and later, "znver4", "znver5"), else 4 (AVX2; and Intel's AVX-512 cores,
    for which LLVM prefers 256-bit vectors)."""
    return 8 if has_avx512 and cpu_name.startswith("znver") else 4


def _host_vector_lanes() -> int:
    from llvmlite import binding
    from numba.core import config

    return vector_lanes(config.CPU_NAME or binding.get_host_cpu_name(),
                        bool(binding.get_host_cpu_features().get("avx512f")))


# Windows are widened, within their column, to a multiple of the vector lanes, so that LLVM's vector
# code of the pair loops ends on whole vectors instead of a scalar tail, which costs more than the
# added candidates (they lie outside the support and contribute exactly nothing). On AVX2 a window of
# the fluid sums took 51, 70, 63, 83, 73 and 92 ns at 16, 15, 20, 22, 24 and 32 candidates, and Test 1
# stepped 11% faster at a multiple of 4 than of 16; on AVX-512 (Zen 5) 16, 42, 22 and 29 ns at 8, 12,
# 16 and 24, and a pair sum of Test 1 took 3.0 ms at a multiple of 8 against 3.5 at 4
# (tools/window_cost.py, docs/performance.md). Numba's cache is per CPU, so is this.
WINDOW_MULTIPLE = _host_vector_lanes()

# the local part of the global column grid: columns of width column_width from x_origin; this
# rank's columns start at global column col_lo
Grid = namedtuple("Grid", "x_origin column_width col_lo ncols")


def local_grid(x: np.ndarray, x_origin: float, column_width: float) -> Grid:
    """The columns of the global grid that the particles x span (one, if there are none)."""
    if x.size == 0:
        return Grid(x_origin, column_width, 0, 1)
    lo = int(math.floor((x.min() - x_origin) / column_width))
    hi = int(math.floor((x.max() - x_origin) / column_width))
    return Grid(x_origin, column_width, lo, hi - lo + 1)


@nb.njit(cache=True)
def column_reach(support, column_width):
    """How far in z a column at each offset -k .. k from a particle's own can hold neighbours: the
    support for the own and the adjacent columns, sqrt(support^2 - gap^2) beyond them, gap the x
    distance between the two columns' nearest edges. A relative margin of 1e-9 covers the rounding
    of a position that sits on a column edge; it only adds candidates outside the support."""
    k = int(round(support / column_width))
    reach = np.empty(2 * k + 1)
    for offset in range(-k, k + 1):
        gap = max(abs(offset) - 1, 0) * column_width
        reach[offset + k] = math.sqrt(max(support * support - gap * gap, 0.0)) * (1.0 + 1e-9)
    return reach


@nb.njit(cache=True)
def bin_by_column(x, z, gid, grid):
    """Order particles by (column, z, global id): order[k] is the k-th particle, and the particles of
    local column c are order[column_start[c]:column_start[c + 1]], lowest first.

    A counting sort by height in rows a quarter of a column wide, then a stable counting sort by
    column, leaves each column in row order; an insertion sort by (z, gid) then only reorders the
    few particles that share a row. The rows only speed the sort up: the order they leave is the
    same on every rank."""
    n = x.size
    ncols = grid.ncols
    column = np.empty(n, np.int64)
    for i in range(n):
        c = int(math.floor((x[i] - grid.x_origin) / grid.column_width)) - grid.col_lo
        column[i] = min(max(c, 0), ncols - 1)
    by_row = _counting_sort(_rows(z, 0.25 * grid.column_width), np.arange(n))
    order = _counting_sort(column, by_row)
    column_start = np.zeros(ncols + 1, np.int64)
    for i in range(n):
        column_start[column[i] + 1] += 1
    for c in range(ncols):
        column_start[c + 1] += column_start[c]
    for c in range(ncols):
        for k in range(column_start[c] + 1, column_start[c + 1]):
            item = order[k]
            zi = z[item]
            gi = gid[item]
            m = k - 1
            while m >= column_start[c] and (z[order[m]] > zi or (z[order[m]] == zi and gid[order[m]] > gi)):
                order[m + 1] = order[m]
                m -= 1
            order[m + 1] = item
    return order, column_start


@nb.njit(cache=True)
def _rows(z, height):
    rows = np.empty(z.size, np.int64)
    if z.size == 0:
        return rows
    bottom = z.min()
    for i in range(z.size):
        rows[i] = int((z[i] - bottom) / height)
    return rows


@nb.njit(cache=True)
def _counting_sort(key, items):
    """items (indices) reordered by key[item], stably."""
    count = np.zeros(key.max() + 2 if key.size else 1, np.int64)
    for item in items:
        count[key[item] + 1] += 1
    for k in range(count.size - 1):
        count[k + 1] += count[k]
    out = np.empty(items.size, np.int64)
    for item in items:
        out[count[key[item]]] = item
        count[key[item]] += 1
    return out


@nb.njit(cache=True)
def candidate_ranges(sorted_z, column_start, reach):
    """ranges[a, k] = (j0, j1): the particles of the column at offset k - K from particle a's own
    (K = (len(reach) - 1) / 2) whose z lies within reach[k] of a's, as indices into the sorted order,
    widened (_widened); (0, 0) beyond the grid. Two pointers per neighbouring column move up as a
    climbs its column."""
    n = sorted_z.size
    ncols = column_start.size - 1
    width = reach.size
    half = (width - 1) // 2
    ranges = np.zeros((n, width, 2), np.int64)
    for cx in range(ncols):
        for k in range(width):
            other = cx + k - half
            if other < 0 or other >= ncols:
                continue
            lo = column_start[other]
            hi = lo
            end = column_start[other + 1]
            for a in range(column_start[cx], column_start[cx + 1]):
                below = sorted_z[a] - reach[k]
                above = sorted_z[a] + reach[k]
                while lo < end and sorted_z[lo] < below:
                    lo += 1
                hi = max(hi, lo)
                while hi < end and sorted_z[hi] <= above:
                    hi += 1
                ranges[a, k, 0], ranges[a, k, 1] = _widened(lo, hi, column_start[other], end)
    return ranges


@nb.njit(cache=True, inline="always")
def _widened(lo, hi, start, end):
    """[lo, hi) widened to a multiple of WINDOW_MULTIPLE inside the column [start, end): upwards
    first, then downwards; as far as the column allows."""
    missing = (-(hi - lo)) % WINDOW_MULTIPLE
    if hi == lo or missing == 0:
        return lo, hi
    up = min(missing, end - hi)
    down = min(missing - up, lo - start)
    return lo - down, hi + up


@nb.njit(cache=True, inline="always")
def window(sorted_z, j0, j1, below, above):
    """[lo, hi): the indices in j0 .. j1 - 1 (sorted by z) with below <= z <= above, by bisection
    (for points that do not climb a column in order, such as mDBC's ghost nodes)."""
    lo, hi = j0, j1
    while lo < hi:
        mid = (lo + hi) // 2
        if sorted_z[mid] < below:
            lo = mid + 1
        else:
            hi = mid
    start = lo
    hi = j1
    while lo < hi:
        mid = (lo + hi) // 2
        if sorted_z[mid] <= above:
            lo = mid + 1
        else:
            hi = mid
    return start, lo
