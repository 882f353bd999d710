"""Cost against particle count: the Test 1 flume at several dx (dx/h fixed), a few steps each, one rank.

    python tools/scaling.py [--dx 0.044 0.022 0.011 0.0066 0.0055] [--steps 40] [--ranks 1]
                            [--png scaling.png] [--json scaling.json]

Each spacing runs the benchmark worker of tools/bench.py in its own process (so its peak memory is
its own) and prints particles, particle-steps per second, their ratio to the first row, neighbours
per particle and peak memory per rank. Cost that grows linearly with the particle count shows as a
flat particle-steps-per-second curve. The flume and its physics are Test 1's, h = dx / 0.7213;
gauges are off so their fixed cost does not favour the large cases.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench  # noqa: E402

DX_OVER_H = 0.7213  # the paper's Test 1


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default=str(bench.DEFAULT_CASE))
    p.add_argument("--dx", nargs="+", type=float, default=[0.044, 0.022, 0.011, 0.0066, 0.0055])
    p.add_argument("--steps", type=int, default=40)
    p.add_argument("--warmup", type=int, default=6)
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--png")
    p.add_argument("--json")
    args = p.parse_args(argv)
    rows = []
    for dx in args.dx:
        run_args = argparse.Namespace(
            case=args.case, steps=args.steps, warmup=args.warmup,
            set=[f"particles.dx={dx}", f"particles.h={dx / DX_OVER_H:.6g}", "gauges.elevation_sections=[]",
                 "gauges.elevation_x=[]", "gauges.velocity_sections=[]", "gauges.profile_spacing=0"])
        result = bench.run_ranks(args.ranks, run_args, dict(os.environ))
        result["dx"] = dx
        rows.append(result)
        base = rows[0]["particle_steps_per_s"]
        print(f"dx {dx:<7g} {result['particles']:>9,d} particles  "
              f"{result['particle_steps_per_s'] / 1e6:6.3f} M particle-steps/s "
              f"({result['particle_steps_per_s'] / base:5.2f} of the first)  "
              f"{result['neighbours_per_particle']:5.1f} neighbours  "
              f"{result['peak_memory_mb_per_rank']:7.0f} MB/rank", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.5))
        n = [r["particles"] for r in rows]
        rate = [r["particle_steps_per_s"] / 1e6 for r in rows]
        ax.semilogx(n, rate, "o-")
        ax.axhspan(0.8 * rate[0], 1.2 * rate[0], color="0.9", label="within 20% of the smallest case")
        ax.set_xlabel("particles")
        ax.set_ylabel("M particle-steps/s, 1 rank")
        ax.set_ylim(0, 1.3 * max(rate))
        ax.legend(loc="lower left")
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.png, dpi=100)
        print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
