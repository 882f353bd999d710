"""python -m mpisph.analysis RUN_DIR [RUN_DIR ...] [--out DIR] [--window T0 T1] [--labels A B ...]
[--reference CSV]: the gauge statistics table and the seed paper's figures (docs/analysis.md);
with --spectra and/or --reflection G1 G2 G3 (one RUN_DIR), the irregular-wave analysis instead
(spectra, wave-by-wave statistics, incident and reflected spectra: docs/wave-analysis.md)."""

from __future__ import annotations

from pathlib import Path

from ..errors import CaseError, OneLineParser, report
from . import figures
from .profile import breaking_point, height_profile, read_reference_profile
from .run import load_run
from .statistics import CROSSINGS, gauge_statistics
from .tables import markdown_table, write_csv_table
from .wave_report import SEGMENT_PERIODS, analyse_waves

# The paper's figures: time series at sections 55 and 49 (Figs. 3, 4); statistics at 76..45 (5, 6).
TIMESERIES_GAUGES = ("section 55", "section 49")


def make_parser() -> OneLineParser:
    p = OneLineParser(prog="python -m mpisph.analysis",
                description="Wave statistics per gauge (table) and the seed paper's figures from run "
                            "directories; see docs/analysis.md.")
    p.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run directories (the --out of mpisph runs)")
    p.add_argument("--out", help="where to write (default RUN_DIR/analysis for one run, ./analysis for several)")
    p.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="use the whole periods back from T1 to T0 (s) instead of the automatic window")
    p.add_argument("--labels", nargs="+", help="one legend label per run (default: the directory names)")
    p.add_argument("--reference", metavar="CSV",
                   help="overlay a reference height profile (x_m,H_... columns; its mean is drawn)")
    waves = p.add_argument_group("irregular waves (one RUN_DIR; docs/wave-analysis.md)")
    waves.add_argument("--spectra", action="store_true",
                       help="spectra and wave-by-wave statistics per elevation gauge (spectra.csv, "
                            "spectral_statistics.csv, figures; transfer.csv for an irregular-wave case)")
    waves.add_argument("--reflection", nargs=3, metavar=("G1", "G2", "G3"),
                       help="incident and reflected spectra and Kr from three gauges on a flat stretch "
                            "(names as in gauges.json), by Mansard & Funke")
    waves.add_argument("--segment", type=float, metavar="SECONDS",
                       help=f"Welch segment length (default {SEGMENT_PERIODS} wave periods)")
    waves.add_argument("--band", nargs=2, type=float, metavar=("F0", "F1"),
                       help="frequency band (Hz) of the spectral moments and of Kr (default: the whole "
                            "spectrum; for Kr 0.5 to 2 times the incident peak frequency)")
    waves.add_argument("--crossing", choices=CROSSINGS,
                       help="zero down- (default, the laboratory convention) or up-crossing waves")
    return p


def _labels(args) -> list[str]:
    if args.labels is None:
        names = [Path(r).resolve().name for r in args.runs]
        return names if len(set(names)) == len(names) else [str(r) for r in args.runs]
    if len(args.labels) != len(args.runs):
        raise CaseError(f"--labels gives {len(args.labels)} labels for {len(args.runs)} runs; give one per run")
    if len(set(args.labels)) != len(args.labels):
        raise CaseError("--labels repeats a label; give each run its own")
    return list(args.labels)


def _wave_flags_alone(args) -> bool:
    """True for the irregular-wave analysis; CaseError where its flags are mixed with the other's."""
    wave = bool(args.spectra or args.reflection)
    if not wave:
        given = [flag for flag, value in (("--segment", args.segment), ("--band", args.band),
                                          ("--crossing", args.crossing)) if value is not None]
        if given:
            raise CaseError(f"{given[0]} belongs to --spectra or --reflection; add one of them or drop it")
        return False
    if len(args.runs) != 1:
        raise CaseError(f"--spectra and --reflection analyse one run, not {len(args.runs)}; run the command "
                        f"once per run")
    if args.labels or args.reference:
        flag = "--labels" if args.labels else "--reference"
        raise CaseError(f"{flag} belongs to the regular-wave figures, not to --spectra or --reflection; "
                        f"drop it")
    return True


def _out_dir(args) -> Path:
    out = Path(args.out) if args.out else (Path(args.runs[0]) / "analysis" if len(args.runs) == 1
                                           else Path("analysis"))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CaseError(f"cannot create the output directory {out} ({exc.strerror}); choose another --out")
    return out


def analyse(args) -> tuple[list[Path], list[str]]:
    """Everything the command writes; returns the paths written and the lines to print after them."""
    if _wave_flags_alone(args):
        return analyse_waves(args, load_run(args.runs[0]), lambda: _out_dir(args))
    labels = _labels(args)
    runs = [load_run(r) for r in args.runs]
    reference = None
    if args.reference:
        reference = (*read_reference_profile(args.reference), Path(args.reference).stem)
    window = tuple(args.window) if args.window else None
    results = {label: gauge_statistics(run, window) for label, run in zip(labels, runs)}
    profiled = [(run, label) for run, label in zip(runs, labels) if run.profile_x.size and run.profile_time.size > 1]
    profiles = [height_profile(run, window) for run, _ in profiled]
    breaking = {label: breaking_point(x, mean) for (_, label), (x, mean, _) in zip(profiled, profiles)}
    out = _out_dir(args)
    written = [out / "gauge_statistics.csv", out / "gauge_statistics.md"]
    write_csv_table(results, written[0])
    written[1].write_text(markdown_table(results, breaking))
    for name in TIMESERIES_GAUGES:
        if any(f"u {name} [m/s]" in r.series or f"eta {name} [m]" in r.series for r in runs):
            written.append(out / f"timeseries_{figures.slug(name)}.png")
            figures.plot_timeseries(runs, labels, name, window, written[-1])
    written += [out / "std.png", out / "skewness.png"]
    figures.plot_section_statistic(results, "std", "standard deviation of elevation (m)", written[-2])
    figures.plot_section_statistic(results, "skewness", "skewness of elevation", written[-1])
    if profiled:
        written.append(out / "height_profile.png")
        figures.plot_height_profile([r for r, _ in profiled], profiles, [lb for _, lb in profiled], reference,
                            written[-1])
    return written, _late_gauge_notes(results)


def _late_gauge_notes(results: dict) -> list[str]:
    notes = []
    for label, stats in results.items():
        late = [s["name"] for s in stats if s["periods"] == 0]
        if late:
            notes.append(f"note: {label}: no whole steady period at {', '.join(late)}; run the case longer "
                         f"or give --window")
    return notes


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    try:
        written, lines = analyse(args)
    except CaseError as exc:
        return report(exc)
    for path in written:
        print(f"mpisph.analysis: wrote {path}")
    for line in lines:
        print(f"mpisph.analysis: {line}")
    return 0
