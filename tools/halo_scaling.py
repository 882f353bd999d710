"""What the strips exchange, on 1 to 8 ranks, and what that means for 64: counts measured, times modelled.

    python tools/halo_scaling.py [CASE.toml] [--ranks 1,2,3,4,6,8] [--steps 20] [--lengthen 10]
                                 [--json out.json] [--pair-rate M] [--latency-us 2] [--bandwidth-gbs 10]

For each rank count the benchmark worker of tools/bench.py runs a few steps of the case (ranks
oversubscribed on a small machine: the counts are what matter, not the times) and reports per rank
and step the particles it owns, the ghost copies it sends, their bytes and the messages. --lengthen
K repeats the same for a flume K times longer at the same dx (the beach moved out with it).

The model: one step on R ranks costs the slowest rank's share of the pair work, N_max / rate (rate
the measured particle evaluations per second of one rank, --pair-rate, default from a 1-rank run
of the case), plus its halo exchanges, messages * latency + bytes / bandwidth, plus the step's
global reductions, about 3 log2(R) latencies (the time step's minimum, the health check's gather).
Strong scaling holds N fixed; weak scaling grows the flume with R. The network figures are
assumptions to be replaced by a cluster's own.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench  # noqa: E402


def measure(case, ranks, steps, sets):
    run_args = argparse.Namespace(case=case, steps=steps, warmup=3, set=sets, start_from=None)
    result = bench.run_ranks(ranks, run_args, dict(os.environ))
    per_rank = result["halo_per_rank_per_step"]
    return {"ranks": ranks, "particles": result["particles"], "pair_sums_per_step": result["force_evaluations_per_s_particles"]
            / result["particle_steps_per_s"],
            "owned_max": max(r["owned"] for r in per_rank), "owned_mean": sum(r["owned"] for r in per_rank) / ranks,
            "ghosts_sent_max": max(r["ghosts_sent"] for r in per_rank),
            "ghost_bytes_sent_max": max(r["ghost_bytes_sent"] for r in per_rank),
            "ghost_messages_sent_max": max(r["ghost_messages_sent"] for r in per_rank),
            "particle_steps_per_s": result["particle_steps_per_s"]}


def modelled_step(row, rate, latency, bandwidth):
    """Seconds per step on row["ranks"] ranks by the model of the module docstring."""
    compute = row["owned_max"] * row["pair_sums_per_step"] / rate
    halo = row["ghost_messages_sent_max"] * latency + row["ghost_bytes_sent_max"] / bandwidth
    reductions = 3 * math.log2(max(row["ranks"], 1)) * latency if row["ranks"] > 1 else 0.0
    return compute + halo + reductions


def extrapolate(rows, ranks):
    """The halo of a strip does not depend on how many strips there are (two neighbours, one column
    each side): what the measured rows give at their largest rank count, with N / R owned."""
    last = rows[-1]
    return dict(last, ranks=ranks, owned_max=last["owned_max"] * last["ranks"] / ranks,
                owned_mean=last["owned_mean"] * last["ranks"] / ranks)


def flume_sets(case_path, lengthen):
    from mpisph.config import load_case

    case = load_case(case_path)
    g = case.geometry
    # strips cut on particle counts: cut on measured times they would follow the noise of the
    # oversubscribed ranks, and the counts would not be those of a machine with a core per rank
    quiet = ["gauges.elevation_sections=[]", "gauges.elevation_x=[]", "gauges.velocity_sections=[]",
             "gauges.profile_spacing=0", "run.snapshot_interval=0", "run.checkpoint_interval=0",
             'decomposition.balance_by="count"']
    if lengthen == 1:
        return quiet
    extra = g.length * (lengthen - 1)
    bottom_x = [0.0] + [x + extra for x in g.bottom_x[1:]]
    return quiet + [f"geometry.length={g.length + extra!r}", f"geometry.bottom_x={bottom_x}"]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(bench.DEFAULT_CASE))
    p.add_argument("--ranks", default="1,2,3,4,6,8")
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--lengthen", type=int, default=10)
    p.add_argument("--pair-rate", type=float, help="particle evaluations per second of one rank (default: measured)")
    p.add_argument("--latency-us", type=float, default=2.0)
    p.add_argument("--bandwidth-gbs", type=float, default=10.0)
    p.add_argument("--json")
    args = p.parse_args(argv)
    ranks = [int(r) for r in args.ranks.split(",")]
    latency, bandwidth = args.latency_us * 1e-6, args.bandwidth_gbs * 1e9
    case_path = Path(args.case).resolve()
    root = Path(__file__).resolve().parent.parent
    shown = str(case_path.relative_to(root)) if case_path.is_relative_to(root) else case_path.name
    report = {"case": shown, "latency_s": latency, "bandwidth_b_per_s": bandwidth, "flumes": {}}
    for label, lengthen in (("case", 1), (f"{args.lengthen}x longer", args.lengthen)):
        sets = flume_sets(args.case, lengthen)
        rows = [measure(args.case, r, args.steps, sets) for r in ranks]
        rate = args.pair_rate or rows[0]["particle_steps_per_s"] * rows[0]["pair_sums_per_step"]
        print(f"\n{label}: {rows[0]['particles']:,d} particles; one rank {rate / 1e6:.2f} M particle evaluations/s")
        print(f"{'ranks':>5} {'owned max':>10} {'ghosts/step':>11} {'kB/step':>8} {'msgs/step':>9} "
              f"{'model s/step':>12} {'strong eff':>10}")
        single = modelled_step(rows[0], rate, latency, bandwidth)
        model = []
        for row in rows + [extrapolate(rows, r) for r in (16, 32, 64)]:
            step = modelled_step(row, rate, latency, bandwidth)
            efficiency = single / (row["ranks"] * step)
            measured = row in rows
            model.append(dict(row, modelled_step_s=step, strong_efficiency=efficiency, measured=measured))
            print(f"{row['ranks']:>5} {row['owned_max']:>10,.0f} {row['ghosts_sent_max']:>11,.0f} "
                  f"{row['ghost_bytes_sent_max'] / 1e3:>8.1f} {row['ghost_messages_sent_max']:>9.1f} "
                  f"{step * 1e3:>10.3f}ms {efficiency:>10.2f}" + ("" if measured else "  (extrapolated)"))
        report["flumes"][label] = model
    print("\nweak scaling (the flume grown with the ranks, each rank the case's particles): the halo of a strip "
          "stays what it is, so the modelled step grows only by the reductions' 3 log2(R) latencies")
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
