"""What damps the wave: run the Test 1 flume with one setting changed at a time.

    python tools/propagation_study.py [--dx 0.022] [--t-end 24] [--ranks 2] [--out DIR]
                                      [--only NAME,NAME] [--jobs 1] [--window T0 T1]

Each variant is the paper-stated Test 1 case (run/depadova_test1.toml) with the overrides listed in
VARIANTS; h follows dx at the paper's dx/h = 0.7213 unless the variant sets h_over_dx. For each
variant the table gives the decay rate of the height on the flat part (a line through the log of
the crest-to-trough heights, and the first harmonic's with the reflected wave fitted beside it,
mpisph/analysis/decay.py), the wave height
at the reference point (0.5 m offshore of section 76), at sections 76 and 55, the largest
height and where it stands (the breaking point when the wave breaks), the cost (steps, wall time)
and whether the run stayed stable. Writes DIR/propagation.md, DIR/propagation.csv and
DIR/height_profiles.png (all variants on one plot). A variant that already ran in DIR, to its end or
to a failure, is reused (delete its directory and DIR/NAME.log to run it again).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from mpisph.parallel import launch

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "run" / "depadova_test1.toml"
DX_OVER_H = 0.022 / 0.0305
STREAM_FUNCTION_STEPS = 30  # depth steps from section 76 to 55; each solution is exact at its depth

# Every variant states all of its settings on top of the Test 1 case file, so the table does not
# change meaning when the case file does. PAPER holds what the paper states plus SPHysics' choices
# for what it leaves open (the paper's code family); CHOSEN is mpisph's choice for Test 1, with the
# symplectic steps the study was run with (the case file has since taken Verlet steps, which give
# the same wave within 2%: docs/propagation.md).
PAPER = ["integrator.scheme=\"predictor_corrector\"", "physics.shepard_interval=30",
         "physics.boundary_viscosity_factor=1", "physics.delta=0", "physics.xsph=0",
         "wavemaker.ramp_periods=2", "physics.alpha=0.055", "particles.kernel=\"cubic_spline\"",
         "physics.shifting=0"]
CHOSEN = ["integrator.scheme=\"symplectic\"", "physics.shepard_interval=0",
          "physics.boundary_viscosity_factor=0", "physics.delta=0.1", "physics.xsph=0",
          "wavemaker.ramp_periods=1", "physics.alpha=0.055", "particles.kernel=\"cubic_spline\"",
          "physics.shifting=0"]
# The levers' base: run/depadova_test1_recommended.toml as it was when they were measured (sixth
# delta-SPH), as overrides of the Test 1 file. The file has since taken the Shepard filter
# instead, the lever rec_shepard_not_delta. (h/dx as the file's h over its dx, so that at dx = 0.022
# m the variant has the file's h exactly)
RECOMMENDED = CHOSEN + ["particles.kernel=\"wendland_c2\"", f"particles.h_over_dx={0.036667 / 0.022!r}",
                        "geometry.boundary_layers=8", "physics.alpha=0.002", "wavemaker.stroke=0.131"]
VARIANTS = {
    "sphysics_like": PAPER + ["physics.xsph=0.5", "wavemaker.ramp_periods=0"],
    "paper_case": PAPER,
    "no_boundary_viscosity": PAPER + ["physics.boundary_viscosity_factor=0"],
    "boundary_viscosity_x2": PAPER + ["physics.boundary_viscosity_factor=2"],
    "delta_sph": PAPER + ["physics.delta=0.1"],
    "no_shepard": PAPER + ["physics.shepard_interval=0"],
    "symplectic": PAPER + ["integrator.scheme=\"symplectic\""],
    "wendland": PAPER + ["particles.kernel=\"wendland_c2\""],
    "coefsound_15": PAPER + ["physics.coefsound=15"],
    "no_ramp": PAPER + ["wavemaker.ramp_periods=0"],
    "chosen": CHOSEN,
    "chosen_wendland": CHOSEN + ["particles.kernel=\"wendland_c2\""],
    "recommended": CHOSEN + ["physics.alpha=0.01"],
    "recommended_dx_h_1.0377": CHOSEN + ["physics.alpha=0.01", "particles.h_over_dx=0.9637"],
    "recommended_shifting": CHOSEN + ["physics.alpha=0.01", "physics.shifting=2"],
    "recommended_wendland": CHOSEN + ["physics.alpha=0.01", "particles.kernel=\"wendland_c2\"",
                                      "particles.h_over_dx=1.666667", "geometry.boundary_layers=8"],
    "paper_case_shifting": PAPER + ["physics.shifting=2"],
    # The same levers, one at a time, on the scheme that carries the wave
    # (run/depadova_test1_recommended.toml, with delta-SPH): with the cubic spline at dx/h = 0.7213
    # the particle noise damps the wave whatever else is set, so the levers can only show on this one.
    "rec_base": RECOMMENDED,
    "rec_alpha_0.01": RECOMMENDED + ["physics.alpha=0.01"],
    "rec_boundary_viscosity": RECOMMENDED + ["physics.boundary_viscosity_factor=1"],
    "rec_predictor_corrector": RECOMMENDED + ["integrator.scheme=\"predictor_corrector\""],
    "rec_verlet": RECOMMENDED + ["integrator.scheme=\"verlet\""],
    "rec_shepard_not_delta": RECOMMENDED + ["physics.delta=0", "physics.shepard_interval=30"],
    "rec_no_delta": RECOMMENDED + ["physics.delta=0"],
    "rec_coefsound_15": RECOMMENDED + ["physics.coefsound=15"],
    "rec_ramp_2": RECOMMENDED + ["wavemaker.ramp_periods=2"],
    "rec_shifting": RECOMMENDED + ["physics.shifting=2"],
}
# The low-dissipation levers, one at a time, on the recommended file as it is (the Shepard filter
# instead of delta-SPH) with Biesel's theoretical stroke instead of the calibrated one
NOW = RECOMMENDED + ["physics.delta=0", "physics.shepard_interval=30"]
BIESEL = NOW + ["wavemaker.stroke=0"]
CUBIC_VERLET = BIESEL + ["integrator.scheme=\"verlet\"", "particles.kernel=\"cubic_spline\"",
                        f"particles.h_over_dx={1 / DX_OVER_H!r}"]
VARIANTS.update({
    "now": NOW,
    "biesel": BIESEL,
    "mdbc": BIESEL + ["boundary.kind=\"mdbc\""],
    "mdbc_no_slip": BIESEL + ["boundary.kind=\"mdbc\"", "boundary.velocity=\"no_slip\""],
    "mdbc_free_slip": BIESEL + ["boundary.kind=\"mdbc\"", "boundary.velocity=\"free_slip\""],
    "mdbc_hydrostatic": BIESEL + ["boundary.kind=\"mdbc\"", "boundary.density=\"hydrostatic\""],
    "mdbc_hydrostatic_no_slip": BIESEL + ["boundary.kind=\"mdbc\"", "boundary.density=\"hydrostatic\"",
                                          "boundary.velocity=\"no_slip\""],
    "mdbc_hydrostatic_free_slip": BIESEL + ["boundary.kind=\"mdbc\"", "boundary.density=\"hydrostatic\"",
                                            "boundary.velocity=\"free_slip\""],
    "kgc": BIESEL + ["physics.kernel_correction=true"],
    "kgc_mdbc_hydrostatic": BIESEL + ["physics.kernel_correction=true", "boundary.kind=\"mdbc\"",
                                      "boundary.density=\"hydrostatic\""],
    # the same with Verlet steps, at half the cost, for full-resolution runs
    "biesel_verlet": BIESEL + ["integrator.scheme=\"verlet\""],
    "kgc_verlet": BIESEL + ["physics.kernel_correction=true", "integrator.scheme=\"verlet\""],
    # the correction in the momentum equation alone (the corrected continuity packs the water down)
    "kgc_momentum_verlet": BIESEL + ["physics.kernel_correction=true",
                                     "physics.kernel_correction_continuity=false", "integrator.scheme=\"verlet\""],
    # Test 2's h (run/depadova_test2_recommended.toml) with and without the correction
    "biesel_verlet_dx_h_1.0377": BIESEL + ["integrator.scheme=\"verlet\"", "particles.h_over_dx=0.9637"],
    "kgc_verlet_dx_h_1.0377": BIESEL + ["physics.kernel_correction=true", "integrator.scheme=\"verlet\"",
                                        "particles.h_over_dx=0.9637"],
    "kgc_mdbc_hydrostatic_verlet": BIESEL + ["physics.kernel_correction=true", "boundary.kind=\"mdbc\"",
                                             "boundary.density=\"hydrostatic\"", "integrator.scheme=\"verlet\""],
    "riemann": BIESEL + ["physics.riemann=true"],
    # the seed paper's question on the best scheme: its cubic spline at Test 1's dx/h = 0.7213 and
    # Test 2's 1.0377, with and without the kernel gradient correction (in both equations or in the
    # momentum equation alone)
    "cubic_verlet": CUBIC_VERLET,
    "cubic_verlet_dx_h_1.0377": CUBIC_VERLET + ["particles.h_over_dx=0.9637"],
    "kgc_cubic_verlet": CUBIC_VERLET + ["physics.kernel_correction=true"],
    "kgc_cubic_verlet_dx_h_1.0377": CUBIC_VERLET + ["physics.kernel_correction=true",
                                                    "particles.h_over_dx=0.9637"],
    "kgc_momentum_cubic_verlet": CUBIC_VERLET + ["physics.kernel_correction=true",
                                                 "physics.kernel_correction_continuity=false"],
    "kgc_momentum_cubic_verlet_dx_h_1.0377": CUBIC_VERLET + ["physics.kernel_correction=true",
                                                             "physics.kernel_correction_continuity=false",
                                                             "particles.h_over_dx=0.9637"],
    "kgc_momentum_verlet_dx_h_1.0377": BIESEL + ["physics.kernel_correction=true",
                                                 "physics.kernel_correction_continuity=false",
                                                 "integrator.scheme=\"verlet\"", "particles.h_over_dx=0.9637"],
    # with its fluid particles out of the density band removed, as DualSPHysics does: at dx = 0.022 m
    # the health check stops it at t = 20.95 s otherwise (docs/propagation.md)
    "kgc_momentum_mdbc_hydrostatic_verlet": BIESEL + ["physics.kernel_correction=true",
                                                      "physics.kernel_correction_continuity=false",
                                                      "boundary.kind=\"mdbc\"", "boundary.density=\"hydrostatic\"",
                                                      "integrator.scheme=\"verlet\"",
                                                      "physics.out_of_band=\"remove\""],
    "laminar_sps": BIESEL + ["physics.viscosity=\"laminar_sps\""],
})

DECAY_FROM_X = 1.0  # m from the paddle: clear of its evanescent modes
SECTIONS = (76.0, 55.0, 49.0)


def flume_of(case):
    """(x of the reference gauge, x of the toe of the slope, x of each of SECTIONS) of a run's case:
    the reference gauge is the first gauge placed by x (the paper's 0.5 m offshore of section 76)."""
    from mpisph.geometry.domain import bed_polyline

    bed_x, bed_z = bed_polyline(case.geometry)
    rising = np.flatnonzero(np.diff(bed_z) > 0)
    toe = float(bed_x[rising[0]]) if rising.size else float(bed_x[-1])
    g = case.gauges
    reference = g.elevation_x[0] if g.elevation_x else (g.section_at_paddle - SECTIONS[0]) * g.section_spacing
    return reference, toe, {f"{n:g}": (g.section_at_paddle - n) * g.section_spacing for n in SECTIONS}


def run_variant(name, sets, args, out: Path):
    run_dir = out / name.replace("+", "plus_")
    # a variant that ran, to its end or to a failure (its log is written when the run is over), is
    # reused: delete its directory and log to run it again
    if (run_dir / "summary.json").is_file() or (out / f"{run_dir.name}.log").is_file():
        return run_dir
    dx = args.dx
    explicit_h = [s for s in sets if s.startswith("particles.h_over_dx=")]
    # the last h_over_dx wins, as the last --set of a key does
    h = dx * float(explicit_h[-1].split("=")[1]) if explicit_h else dx / DX_OVER_H
    cmd = [sys.executable, "-m", "mpisph", str(CASE), "--out", str(run_dir), "--quiet", "--overwrite",
           "--t-end", str(args.t_end), "--set", f"particles.dx={dx}", "--set", f"particles.h={h}",
           "--set", "case.name=\"study\""]
    sets = [s for s in sets if not s.startswith("particles.h_over_dx=")]
    for s in sets:
        cmd += ["--set", s]
    cmd = launch.command(args.ranks, cmd)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    (out / f"{run_dir.name}.log").write_text(proc.stdout + proc.stderr + f"\nwall {time.perf_counter() - t0:.1f} s\n")
    return run_dir


def comparison_window(run_dir: Path, window=None, count: int = 2):
    """`window` if given, else the last `count` wave periods of the run: at 14 s or so the train has
    not settled at every x, so the study compares the variants over the same, latest periods. A
    fixed window lets a longer run stand in for a variant."""
    if window:
        return tuple(window)
    from mpisph.config import load_case

    case = load_case(run_dir / "case.toml")
    t_end = json.loads((run_dir / "summary.json").read_text())["simulated_time_s"]
    return (max(0.0, t_end - count * case.wavemaker.period), t_end)


def summarise(name, run_dir: Path, window=None) -> dict:
    from mpisph.analysis import height_profile

    row = {"variant": name}
    summary_path = run_dir / "summary.json"
    if not summary_path.is_file():
        log = (run_dir.parent / f"{run_dir.name}.log")
        lines = log.read_text().splitlines() if log.is_file() else []
        # the run's last message, above the wall time this tool appends
        messages = [line for line in lines if line.strip() and not line.startswith("wall ")]
        row["stable"] = "failed: " + (messages[-1][:160] if messages else "?")
        return row
    summary = json.loads(summary_path.read_text())
    try:
        x, height, _ = height_profile(run_dir, window=comparison_window(run_dir, window))
    except Exception as exc:  # noqa: BLE001 - a variant whose wave never arrived still gets a row
        row["stable"] = f"no profile: {exc}"
        return row
    from mpisph.config import load_case

    case = load_case(run_dir / "case.toml")
    reference_x, toe, sections = flume_of(case)
    ok = np.isfinite(height)
    row["H_reference_m"] = float(np.interp(reference_x, x[ok], height[ok]))
    # exponential decay on the flat part, clear of the paddle's evanescent modes and of the slope
    flat = ok & (x >= DECAY_FROM_X) & (x <= reference_x) & (height > 0)
    row["decay_per_m"] = float(-np.polyfit(x[flat], np.log(height[flat]), 1)[0])
    # the first harmonic's decay with the beach's reflection fitted beside it (mpisph/analysis/decay.py)
    from mpisph.analysis import flat_part_decay
    from mpisph.errors import CaseError

    try:
        fit = flat_part_decay(run_dir, DECAY_FROM_X, reference_x, comparison_window(run_dir, window))
        row["decay_first_harmonic_per_m"] = fit["decay_per_m"]
        row["k_over_linear"] = fit["k"] / fit["k_linear"]
        row["flat_reflection"] = fit["reflection_ratio"]
    except CaseError:  # an unsteady or dry flat part leaves the columns empty
        pass
    for s, xs in sections.items():
        row[f"H_section_{s}_m"] = float(np.interp(xs, x[ok], height[ok])) if x[ok].max() >= xs else float("nan")
    beyond = ok & (x > toe)
    if beyond.any():
        k = np.flatnonzero(beyond)[np.argmax(height[beyond])]
        g = case.gauges
        row["H_max_on_slope_m"] = float(height[k])
        row["x_of_H_max_m"] = float(x[k])
        row["section_of_H_max"] = float(g.section_at_paddle - x[k] / g.section_spacing)
    _gauge_figures(row, run_dir, comparison_window(run_dir, window), case, x, height, toe, sections)
    row["steps"] = summary["steps"]
    row["wall_s"] = summary["wall_time_s"]
    row["removed"] = summary["fluid_particles_removed"]
    row["below_bed"] = summary.get("fluid_particles_below_bed", "")
    row["stable"] = "yes"
    return row


def _gauge_figures(row, run_dir, window, case, x, height, toe, sections):
    """sigma, skewness and mean level at the elevation gauges, and the height gained from section 76 to 55
    against linear, Shuto's and the stream function's shoaling of section 76's height
    (analysis.linear_shoaling_height, nonlinear_shoaling_height, stream_function_shoaling_height)."""
    from mpisph import analysis

    try:
        stats = analysis.gauge_statistics(run_dir, window)
    except Exception:  # noqa: BLE001 - a window the record does not cover leaves the columns empty
        return
    for s in stats:
        if s["name"].startswith("section "):
            label = s["name"].removeprefix("section ")
            row[f"sigma_{label}_m"] = s["std"]
            row[f"skewness_{label}"] = s["skewness"]
            row[f"mean_level_{label}_m"] = s["mean"]
    h76, h55 = row.get("H_section_76_m"), row.get("H_section_55_m")
    if h76 and h55 and math.isfinite(h76) and math.isfinite(h55):
        linear = analysis.linear_shoaling_height(case, np.array([sections["55"]]), sections["76"], h76)[0]
        row["gain_76_55"] = h55 / h76 - 1.0
        row["linear_gain_76_55"] = linear / h76 - 1.0
        nonlinear = analysis.nonlinear_shoaling_height(case, np.array([sections["55"]]), sections["76"], h76)[0]
        row["nonlinear_gain_76_55"] = nonlinear / h76 - 1.0
        steady = analysis.stream_function_shoaling_height(case, np.array([sections["55"]]), sections["76"], h76,
                                                          steps=STREAM_FUNCTION_STEPS)[0]
        row["stream_function_gain_76_55"] = steady / h76 - 1.0


def write_outputs(rows, run_dirs, out: Path, window=None):
    gauges = [f"{kind}_{n}" for n in ("76", "55", "49", "47", "45") for kind in ("sigma", "skewness")]
    keys = ["variant", "decay_per_m", "decay_first_harmonic_per_m", "k_over_linear", "flat_reflection",
            "H_reference_m", "H_section_76_m", "H_section_55_m", "H_section_49_m",
            "gain_76_55", "linear_gain_76_55", "nonlinear_gain_76_55", "stream_function_gain_76_55", "H_max_on_slope_m", "x_of_H_max_m", "section_of_H_max",
            *[f"{g}_m" if g.startswith("sigma") else g for g in gauges], "mean_level_76_m", "mean_level_55_m",
            "steps", "wall_s", "removed",
            "below_bed", "stable"]
    with open(out / "propagation.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=keys)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: r.get(k, "") for k in keys})
    lines = ["| variant | decay 1-10 m (1/m) | first harmonic's decay (1/m) | H ref (m) | H s76 (m) | H s55 (m) | H s49 (m) | H max on slope (m) | at section | "
             "steps | wall (s) | removed | stable |", "|" + " --- |" * 13]
    f = lambda v, d=3: (f"{v:.{d}f}" if isinstance(v, float) else str(v)) if v != "" else ""  # noqa: E731
    for r in rows:
        lines.append("| " + " | ".join([r["variant"], f(r.get("decay_per_m", ""), 4),
                                        f(r.get("decay_first_harmonic_per_m", ""), 4), f(r.get("H_reference_m", "")), f(r.get("H_section_76_m", "")),
                                        f(r.get("H_section_55_m", "")), f(r.get("H_section_49_m", "")),
                                        f(r.get("H_max_on_slope_m", "")), f(r.get("section_of_H_max", ""), 1),
                                        str(r.get("steps", "")), f(r.get("wall_s", ""), 0),
                                        str(r.get("removed", "")), r.get("stable", "")]) + " |")
    (out / "propagation.md").write_text("\n".join(lines) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mpisph.analysis import height_profile
    from mpisph.config import load_case

    fig, ax = plt.subplots(figsize=(10, 4.5))
    for name, run_dir in run_dirs.items():
        try:
            x, height, _ = height_profile(run_dir, window=comparison_window(run_dir, window))
        except Exception:  # noqa: BLE001
            continue
        ax.plot(x, height, label=name)
    from mpisph.analysis import linear_shoaling_height, nonlinear_shoaling_height, stream_function_shoaling_height

    case = load_case(CASE)
    reference_x, toe, _ = flume_of(case)
    ax.axvline(reference_x, color="k", lw=0.6, ls=":")
    ax.axvline(toe, color="0.5", lw=0.6, ls="--")
    ax.axhline(0.11, color="k", lw=0.6)
    shore = np.linspace(reference_x, case.geometry.length, 400)
    ax.plot(shore, linear_shoaling_height(case, shore, reference_x, 0.11), color="k", lw=1.0, ls="--",
            label="linear shoaling of 0.11 m (to McCowan's break)")
    ax.plot(shore, nonlinear_shoaling_height(case, shore, reference_x, 0.11), color="k", lw=1.2, ls=":",
            label="nonlinear (Shuto 1974) shoaling of 0.11 m")
    ax.plot(shore, stream_function_shoaling_height(case, shore, reference_x, 0.11), color="k", lw=1.0, ls="-.",
            label="stream-function shoaling of 0.11 m (to 95% of the highest wave)")
    ax.set_xlabel("x from the paddle (m)")
    ax.set_ylabel("wave height (m)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "height_profiles.png", dpi=110)
    print((out / "propagation.md").read_text())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dx", type=float, default=0.022)
    # 24 s, not the paper's 20: the train is steady at section 47 only from 19.9 s (docs/propagation.md)
    p.add_argument("--t-end", type=float, default=24.0)
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--out", default="runs/propagation")
    p.add_argument("--only", default="")
    p.add_argument("--jobs", type=int, default=1, help="variants run side by side")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="compare the variants over T0-T1 s (default: each run's last two periods)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = [n for n in VARIANTS if not args.only or n in args.only.split(",")]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        run_dirs = dict(zip(names, pool.map(lambda n: run_variant(n, VARIANTS[n], args, out), names)))
    rows = [summarise(n, d, args.window) for n, d in run_dirs.items()]
    write_outputs(rows, run_dirs, out, args.window)


if __name__ == "__main__":
    main()
