"""What a run tells its user: the progress line on rank 0 and summary.json at the end."""

from __future__ import annotations

import functools
import math
import subprocess
import time
from pathlib import Path

from .. import __version__


def clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    seconds = int(seconds)
    return f"{seconds // 3600:d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def progress_line(sim, wall0: float, t_start: float, steps0: int, last_dt: float) -> str:
    """Simulated time, step, dt, simulated seconds per wall minute, particle-steps per second, time left."""
    elapsed = time.perf_counter() - wall0
    t_end = sim.case.run.t_end
    rate = (sim.t - t_start) / elapsed if elapsed > 0 else 0.0
    left = (t_end - sim.t) / rate if rate > 0 else math.inf
    n = int(sim.initial_counts.sum())
    psps = n * (sim.step_count - steps0) / elapsed if elapsed > 0 else 0.0
    return (f"t = {sim.t:8.4f} / {t_end:g} s  step {sim.step_count:7d}  dt {last_dt:.3e} s  "
            f"{rate * 60:7.3f} sim-s/min  {psps / 1e6:5.2f} M particle-steps/s  {clock(left)} left")


@functools.lru_cache(maxsize=1)
def code_commit() -> dict:
    """The git commit of the checkout mpisph runs from and whether its tracked files differ from it;
    None for both where mpisph is not run from its own checkout (an installed copy). Two runs of one
    case give the same bits only on the same code, and the SPH amplifies a round-off into millimetres
    within seconds, so a run says which code made it."""
    package = Path(__file__).resolve().parent.parent

    def git(*args):
        return subprocess.run(["git", "-C", str(package), *args], capture_output=True, text=True, timeout=10)

    try:
        # the package must be tracked in the checkout git finds, not merely lie inside some repository
        if git("ls-files", "--error-unmatch", "__init__.py").returncode != 0:
            return {"commit": None, "modified": None}
        head = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.TimeoutExpired):
        return {"commit": None, "modified": None}
    if head.returncode != 0 or status.returncode != 0:
        return {"commit": None, "modified": None}
    return {"commit": head.stdout.strip(), "modified": bool(status.stdout.strip())}


def summary(sim, runner, output) -> dict:
    """The run's figures (every rank takes part; the dict is complete on rank 0)."""
    f = sim.fields
    decomp = sim.decomp
    mass = float(decomp.sum([f["mass"].sum()])[0])
    counts = decomp.gather_counts(f["x"].size)
    pairs = float(decomp.sum([sim.pairs])[0])
    n = int(sim.initial_counts.sum())
    timers = {k: float(v) for k, v in sim.timers.items()}
    timers.update({k: float(v) for k, v in decomp.timers.items()})
    out = {
        "mpisph_version": __version__,
        "code": code_commit() if decomp.rank == 0 else {},
        "case": sim.case.case.name,
        "ranks": decomp.size,
        "steps": sim.step_count,
        "steps_this_run": runner.steps_run,
        "simulated_time_s": sim.t,
        "wall_time_s": runner.wall,
        "particles": {"fluid": int(sim.initial_counts[0]), "wall": int(sim.initial_counts[1]),
                      "paddle": int(sim.initial_counts[2]), "total": n},
        "fluid_particles_removed": sim.removed,
        "fluid_particles_below_bed": sim.count_below_bed(),
        "particle_steps_per_s": n * runner.steps_run / runner.wall if runner.wall > 0 else 0.0,
        "pair_interactions": pairs,
        "mass_start_kg_per_m": sim.initial_mass,
        "mass_end_kg_per_m": mass,
        "particles_per_rank": counts,
        "largest_shift_m": -float(decomp.min([-sim.largest_shift])[0]),
        "load_imbalance": decomp.last_imbalance,
        "rebalances": decomp.rebalances,
        "strip_edges_m": [float(e) for e in decomp.edges[1:-1]],
        "time_split_s_rank0": timers,
        "paddle_stroke_m": sim.wavemaker.stroke,
        "h_m": sim.h,
        "c0_m_per_s": sim.c0,
    }
    if output is not None:
        out["output_bytes"] = output.bytes_written()
        out["output_seconds"] = timers["output"]
    return out
