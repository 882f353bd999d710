"""How far two runs of the same flume drift apart: the RMS difference of their surface elevations
over the gauges they share, interval by interval, and over a window the difference of each gauge's
first and second harmonics.

    python tools/divergence.py RUN_A RUN_B [--interval 2] [--window T0 T1] [--json PATH]

Two runs whose cases differ by a round-off (a wave height changed by 1e-6, another code path with
the same arithmetic to rounding) show how fast the SPH amplifies a small difference and the level
it settles at: the part of a record that no run can repeat (docs/waves.md). The records are
compared at 50 Hz on the later start and the earlier end; the window (whole periods of run A's wave)
defaults to the last four periods both runs hold.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from mpisph import analysis
from mpisph.analysis import harmonics
from mpisph.errors import CaseError

COMPARE_RATE = 50.0


def compare(run_a, run_b, interval: float, window=None) -> dict:
    names = [g["name"] for g in run_a.elevation if g["name"] in {h["name"] for h in run_b.elevation}]
    if not names:
        raise CaseError("the two runs share no elevation gauge; give runs of the same flume and gauges")
    end = min(run_a.time[-1], run_b.time[-1])
    t = np.arange(max(run_a.time[0], run_b.time[0]), end, 1.0 / COMPARE_RATE)
    difference = np.array([np.interp(t, run_a.time, run_a.eta(n)) - np.interp(t, run_b.time, run_b.eta(n))
                           for n in names])
    intervals = []
    for start in np.arange(t[0], end - interval + 1e-9, interval):
        inside = (t >= start) & (t < start + interval)
        intervals.append({"start": float(start), "rms_m": float(np.sqrt(np.mean(difference[:, inside] ** 2)))})
    period = run_a.period
    if window is None:
        window = (end - 4 * period, end)
    amplitudes = [[harmonics.harmonic_amplitudes(run.time, run.eta(n), period, *window) for n in names]
                  for run in (run_a, run_b)]
    a, b = np.array(amplitudes[0]), np.array(amplitudes[1])
    return {"gauges": names, "intervals": intervals, "window": list(window),
            "first_difference_m": np.abs(np.abs(a[:, 0]) - np.abs(b[:, 0])).tolist(),
            "second_difference_m": np.abs(a[:, 1] - b[:, 1]).tolist()}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_a")
    p.add_argument("run_b")
    p.add_argument("--interval", type=float, default=2.0, help="seconds per RMS difference")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="the harmonics' window (s); the last four periods both runs hold by default")
    p.add_argument("--json", help="write the comparison here")
    args = p.parse_args(argv)
    try:
        result = compare(analysis.load_run(Path(args.run_a)), analysis.load_run(Path(args.run_b)),
                         args.interval, args.window)
    except CaseError as error:
        sys.exit(f"divergence: error: {error}")
    print(f"{len(result['gauges'])} gauges; RMS difference of the elevations (mm), every {args.interval:g} s:")
    print("  " + "  ".join(f"{row['start']:.0f}: {row['rms_m'] * 1e3:.3g}" for row in result["intervals"]))
    first, second = np.array(result["first_difference_m"]), np.array(result["second_difference_m"])
    t0, t1 = result["window"]
    print(f"over {t0:.1f}-{t1:.1f} s: first harmonic's amplitude differs by {first.max() * 1e3:.2f} mm at most; "
          f"second harmonic's complex amplitude by {np.sqrt(np.mean(second ** 2)) * 1e3:.2f} mm RMS, "
          f"{second.max() * 1e3:.2f} mm at most")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
