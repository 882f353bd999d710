"""All MPI communication of mpisph: strips along x, ghosts, migration, balance, reductions.

The flume is cut along x into one strip per rank, strip r owning the particles with
edges[r] <= x < edges[r + 1] (edges[0] = -inf, edges[-1] = +inf). Before each pair sum a rank
receives ghost copies of its neighbours' particles that lie within the kernel support of its
edges; strips are never narrower than that support, so ghosts only ever come from the two
neighbouring ranks. In a step a particle moves a small fraction of h, so the migration after each
step only talks to the two neighbours too; rebalancing moves edges by any distance and uses one
all-to-all. Messages to neighbours are sent without waiting and received by probing for their
size, so an exchange costs one message each way and no collective.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from mpi4py import MPI

from .errors import CaseError, RunError

TAG_GHOST_LEFT = 11
TAG_GHOST_RIGHT = 12
TAG_MIGRATE_LEFT = 21
TAG_MIGRATE_RIGHT = 22

# fields carried by ghosts and by migrating particles, packed as float64 columns
GHOST_FIELDS = ("x", "z", "u", "w", "rho", "mass", "kind", "gid")


def pack(fields: dict, names, mask=None) -> np.ndarray:
    cols = [np.asarray(fields[n] if mask is None else fields[n][mask], dtype=np.float64) for n in names]
    return np.ascontiguousarray(np.stack(cols, axis=1)) if cols[0].size else np.empty((0, len(names)))


def unpack(buffer: np.ndarray, names, dtypes: dict) -> dict:
    return {n: np.ascontiguousarray(buffer[:, k]).astype(dtypes[n]) for k, n in enumerate(names)}


class Decomposition:
    """One strip per rank; answers where particles belong and moves them there."""

    def __init__(self, comm, support: float, x_origin: float, cell_size: float, ncols_global: int,
                 boundary_weight: float = 0.4):
        self.comm = comm
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()
        self.support = support
        self.x_origin = x_origin
        self.cell_size = cell_size
        self.ncols_global = ncols_global
        self.boundary_weight = boundary_weight
        self.edges = np.array([-np.inf] + [np.inf] * self.size)
        self.left = self.rank - 1 if self.rank > 0 else MPI.PROC_NULL
        self.right = self.rank + 1 if self.rank < self.size - 1 else MPI.PROC_NULL
        self.last_imbalance = 0.0
        self.rebalances = 0
        self.timers = {"halo": 0.0, "migration": 0.0}

    # -- placement -------------------------------------------------------------------------------
    @property
    def lo(self) -> float:
        return self.edges[self.rank]

    @property
    def hi(self) -> float:
        return self.edges[self.rank + 1]

    def owner_of(self, x: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.edges[1:-1], x, side="right")

    def column_work(self, x: np.ndarray, kind: np.ndarray) -> np.ndarray:
        """Global work per cell column: fluid particles count 1, boundary ones boundary_weight."""
        col = np.clip(np.floor((x - self.x_origin) / self.cell_size).astype(np.int64), 0,
                      self.ncols_global - 1)
        weight = np.where(kind == 0, 1.0, self.boundary_weight)
        local = np.bincount(col, weights=weight, minlength=self.ncols_global).astype(np.float64)
        total = np.empty_like(local)
        self.comm.Allreduce(local, total, op=MPI.SUM)
        return total

    def balanced_edges(self, work: np.ndarray) -> np.ndarray:
        """Cut at column boundaries so each strip holds about 1/size of the work and is at least
        one kernel support (rounded up to whole columns) wide."""
        min_cols = int(np.ceil(self.support / self.cell_size - 1e-9))
        occupied = np.flatnonzero(work > 0)
        first, last = (int(occupied[0]), int(occupied[-1])) if occupied.size else (0, work.size - 1)
        available = last - first + 1
        if self.size * min_cols > available:
            raise CaseError(f"{self.size} ranks would need strips narrower than the kernel support "
                            f"({self.support:.4g} m) across the particles; use at most "
                            f"{max(1, available // min_cols)} ranks")
        cumulative = np.concatenate([[0.0], np.cumsum(work)])
        cuts = []
        previous = first
        for r in range(1, self.size):
            target = cumulative[-1] * r / self.size
            cut = int(np.searchsorted(cumulative, target))
            cut = max(cut, previous + min_cols)
            cut = min(cut, last + 1 - (self.size - r) * min_cols)
            cuts.append(cut)
            previous = cut
        edges = [-np.inf] + [self.x_origin + c * self.cell_size for c in cuts] + [np.inf]
        return np.array(edges)

    def imbalance(self, work: np.ndarray, edges: np.ndarray) -> float:
        """The largest strip's work over the mean, minus one."""
        owner = self._column_owner(work.size, edges)
        per_rank = np.bincount(owner, weights=work, minlength=self.size)
        mean = per_rank.mean()
        return float(per_rank.max() / mean - 1.0) if mean > 0 else 0.0

    def set_edges(self, edges: np.ndarray) -> None:
        self.edges = np.asarray(edges, dtype=np.float64)
        widths = np.diff(self.edges[1:-1])
        if widths.size and widths.min() < self.support * (1.0 - 1e-9):
            raise RunError(f"a strip became narrower than the kernel support ({widths.min():.4g} m)")

    def rebalance(self, fields: dict, threshold: float, busy_seconds: float | None = None,
                  force: bool = False) -> dict:
        """Move the edges to even out the work if it is unbalanced by more than threshold.

        With busy_seconds (this rank's compute time since the last call) the work is what each rank
        measured: a strip's particle-count work is scaled by its own seconds per unit of that work,
        so the cut follows the real cost, which varies along the flume (neighbour counts, the
        surf zone, ghosts) in ways the counts do not show. Without it, particle counts alone.
        """
        if self.size == 1:
            return fields
        work = self.column_work(fields["x"], fields["kind"])
        owner = self._column_owner(work.size, self.edges)
        model = np.bincount(owner, weights=work, minlength=self.size)
        cost = work
        if busy_seconds is not None:
            seconds = np.array(self.comm.allgather(float(busy_seconds)))
            if seconds.min() > 0.0:
                rate = np.where(model > 0, seconds / np.maximum(model, 1e-300), 0.0)
                rate[model <= 0] = rate[model > 0].mean() if np.any(model > 0) else 1.0
                cost = work * rate[owner]
        self.last_imbalance = self.imbalance(cost, self.edges)
        if force or self.last_imbalance > threshold:
            self.set_edges(self.balanced_edges(cost))
            self.rebalances += 1
            return self.migrate(fields)
        return fields

    def _column_owner(self, ncols: int, edges: np.ndarray) -> np.ndarray:
        """The rank whose strip holds each cell column's centre."""
        centres = self.x_origin + (np.arange(ncols) + 0.5) * self.cell_size
        return np.searchsorted(edges[1:-1], centres, side="right")

    # -- communication ---------------------------------------------------------------------------
    def migrate(self, fields: dict) -> dict:
        """Send every particle to the rank whose strip holds its x; return what this rank now owns."""
        t0 = MPI.Wtime()
        if self.size == 1:
            return fields
        names, dest, leaving = self._destinations(fields)
        if self.comm.allreduce(int(leaving.sum()), op=MPI.SUM) == 0:
            self.timers["migration"] += MPI.Wtime() - t0
            return fields
        # only the particles that leave are packed and sent; the others stay where they are
        order = np.argsort(dest[leaving], kind="stable")
        send = pack(fields, names, leaving)[order]
        send_counts = np.bincount(dest[leaving], minlength=self.size).astype(np.int64)
        recv_counts = np.empty(self.size, np.int64)
        self.comm.Alltoall(send_counts, recv_counts)
        width = len(names)
        recv = np.empty((int(recv_counts.sum()), width))
        self.comm.Alltoallv([send, send_counts * width, MPI.DOUBLE],
                            [recv, recv_counts * width, MPI.DOUBLE])
        out = self._stay_and_arrive(fields, names, leaving, recv)
        self.timers["migration"] += MPI.Wtime() - t0
        return out

    def _destinations(self, fields: dict):
        """(field names, each particle's owning rank, whether it leaves this one)."""
        dest = self.owner_of(fields["x"])
        return tuple(fields), dest, dest != self.rank

    @staticmethod
    def _stay_and_arrive(fields: dict, names, leaving, received: np.ndarray) -> dict:
        """The particles that stay, then the packed rows that arrived."""
        arrived = unpack(received, names, {n: fields[n].dtype for n in names})
        return {n: np.concatenate([fields[n][~leaving], arrived[n]]) for n in names}

    def _swap_with_neighbours(self, to_left, to_right, width: int, tags) -> np.ndarray:
        """Send to_left / to_right (rows of width float64) to the neighbours and return what they
        sent this rank, the right neighbour's rows first."""
        tag_left, tag_right = tags
        requests = []
        for target, payload, tag in ((self.left, to_left, tag_left), (self.right, to_right, tag_right)):
            if target != MPI.PROC_NULL:
                requests.append(self.comm.Isend(payload, dest=target, tag=tag))
        received = []
        status = MPI.Status()
        for source, tag in ((self.right, tag_left), (self.left, tag_right)):
            if source != MPI.PROC_NULL:
                self.comm.Probe(source=source, tag=tag, status=status)
                buffer = np.empty((status.Get_count(MPI.DOUBLE) // width, width))
                self.comm.Recv(buffer, source=source, tag=tag)
                received.append(buffer)
        MPI.Request.Waitall(requests)
        return np.concatenate(received) if received else np.empty((0, width))

    def migrate_step(self, fields: dict, step: int) -> dict:
        """Migration after a step: particles only ever cross into a neighbouring strip."""
        t0 = MPI.Wtime()
        if self.size == 1:
            return fields
        names, dest, leaving = self._destinations(fields)
        if np.any(np.abs(dest[leaving] - self.rank) > 1):
            # only this rank knows, and its neighbours already wait for its particles: end them all
            self.abort(f"a particle crossed a whole strip in step {step}; the strips are at least a "
                       f"kernel support wide, so it moved faster than the time step allows: the run "
                       f"is unstable, lower integrator.cfl")
        width = len(names)
        to_left = pack(fields, names, dest == self.rank - 1) if self.left != MPI.PROC_NULL else None
        to_right = pack(fields, names, dest == self.rank + 1) if self.right != MPI.PROC_NULL else None
        received = self._swap_with_neighbours(to_left, to_right, width, (TAG_MIGRATE_LEFT, TAG_MIGRATE_RIGHT))
        if leaving.any() or received.shape[0]:
            fields = self._stay_and_arrive(fields, names, leaving, received)
        self.timers["migration"] += MPI.Wtime() - t0
        return fields

    def exchange_ghosts(self, fields: dict) -> dict:
        """Ghost copies of the neighbours' particles within the kernel support of this strip."""
        t0 = MPI.Wtime()
        names = GHOST_FIELDS
        dtypes = {n: fields[n].dtype for n in names}
        if self.size == 1:
            return {n: np.empty(0, dtypes[n]) for n in names}
        x = fields["x"]
        to_left = pack(fields, names, x < self.lo + self.support) if self.left != MPI.PROC_NULL else None
        to_right = pack(fields, names, x >= self.hi - self.support) if self.right != MPI.PROC_NULL else None
        ghosts = self._swap_with_neighbours(to_left, to_right, len(names), (TAG_GHOST_LEFT, TAG_GHOST_RIGHT))
        self.timers["halo"] += MPI.Wtime() - t0
        return unpack(ghosts, names, dtypes)

    # -- reductions ------------------------------------------------------------------------------
    def min(self, values) -> np.ndarray:
        """Element-wise global minimum; a rank with no particles passes +inf."""
        local = np.asarray(values, dtype=np.float64)
        out = np.empty_like(local)
        self.comm.Allreduce(local, out, op=MPI.MIN)
        return out

    def gather_all(self, values) -> np.ndarray:
        """Every rank's values, one row per rank, on every rank: one collective for checks that
        need both sums and minima."""
        local = np.asarray(values, dtype=np.float64)
        out = np.empty((self.size, local.size))
        self.comm.Allgather(local, out)
        return out

    def sum(self, values) -> np.ndarray:
        local = np.asarray(values, dtype=np.float64)
        out = np.empty_like(local)
        self.comm.Allreduce(local, out, op=MPI.SUM)
        return out

    def max_to_root(self, values) -> np.ndarray | None:
        """Element-wise maximum on rank 0 (gauges: a rank that does not own a gauge passes -inf)."""
        local = np.asarray(values, dtype=np.float64)
        out = np.empty_like(local) if self.rank == 0 else None
        self.comm.Reduce(local, out, op=MPI.MAX, root=0)
        return out

    def gather_to_root(self, fields: dict, names) -> dict | None:
        """All particles on rank 0, sorted by global id."""
        local = pack(fields, names)
        counts = self.comm.gather(local.shape[0], root=0)
        if self.rank == 0:
            recv = np.empty((sum(counts), len(names)))
            self.comm.Gatherv(local, [recv, np.array(counts) * len(names), MPI.DOUBLE], root=0)
            out = unpack(recv, names, {n: fields[n].dtype for n in names})
            order = np.argsort(out["gid"])
            return {n: v[order] for n, v in out.items()}
        self.comm.Gatherv(local, None, root=0)
        return None

    def bcast(self, value):
        return self.comm.bcast(value, root=0)

    def barrier(self):
        self.comm.Barrier()

    def abort(self, message: str, code: int = 3) -> None:
        """End every rank now: the failing rank's message, then MPI_Abort."""
        tag = f"[rank {self.rank}/{self.size}] " if self.size > 1 else ""
        sys.stderr.write(f"mpisph: error: {tag}{message}\n")
        sys.stderr.flush()
        sys.stdout.flush()
        # MPICH's mpiexec sometimes drops what a rank wrote just before MPI_Abort (3 of 19 runs
        # lost the message); half a second lets it through (24 of 24)
        time.sleep(0.5)
        self.comm.Abort(code)
