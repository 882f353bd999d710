"""The irregular-wave part of python -m mpisph.analysis: --spectra (spectra and wave-by-wave statistics
per gauge) and --reflection G1 G2 G3 (incident and reflected spectra, Kr); docs/wave-analysis.md."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..wavemaker.piston import target_motion
from . import wave_figures
from .figures import slug
from .reflection import reflection_analysis
from .run import Run
from .spectra import sea_state, target_spectrum, welch_spectrum
from .tables import write_csv
from .transfer import component_transfer
from .wave_by_wave import wave_by_wave
from .windows import check_window, steady_window

# Welch segments of 16 wave periods by default: the peak then falls near bin 16, resolved to 1/16 of
# its frequency, and a record of 100 periods gives 11 segments, about 21 degrees of freedom.
SEGMENT_PERIODS = 16
# A window must hold six periods: H1/3 is then the mean of at least two waves (the highest N // 3).
MIN_WINDOW_PERIODS = 6

SPECTRAL_COLUMNS = ("gauge", "x_m", "still_water_depth_m", "window_start_s", "window_end_s", "segment_s",
                    "segments", "dof", "hm0_m", "tp_s", "tp_parabolic_s", "tm01_s", "tm02_s", "crossing",
                    "waves", "h13_m", "t13_s", "hmax_m", "hrms_m", "hmean_m", "tz_s", "mean_level_m",
                    "setup_m")
REFLECTION_COLUMNS = ("gauges", "x_m", "still_water_depth_m", "window_start_s", "window_end_s", "band_f0_hz",
                      "band_f1_hz", "segments", "dof", "hm0_incident_m", "hm0_reflected_m", "kr")


def segment_duration(run: Run, args) -> float:
    return float(args.segment) if args.segment is not None else SEGMENT_PERIODS * run.period


def check_wave_window(run: Run, window):
    """The --window, if given, checked as for the regular analysis and to hold MIN_WINDOW_PERIODS."""
    if window is None:
        return None
    t0, t1 = check_window(run, window)
    if (t1 - t0) < MIN_WINDOW_PERIODS * run.period - 1e-9:
        raise CaseError(f"--window {t0:g} {t1:g} holds fewer than {MIN_WINDOW_PERIODS} wave periods (T = "
                        f"{run.period:g} s), too few waves for H1/3 and a spectrum; widen it")
    return t0, t1


def gauge_spectra(run: Run, window, segment: float, band, crossing: str) -> tuple[list[dict], list[str]]:
    """One dict per elevation gauge (name, x, depth, window, spectrum, sea state, wave-by-wave); a gauge
    whose steady record is shorter than one segment has spectrum None and a note."""
    rows, notes = [], []
    for gauge in run.elevation:
        win = steady_window(run, gauge["x_m"], window)
        row = {"name": gauge["name"], "x": float(gauge["x_m"]), "depth": float(gauge["still_water_depth_m"]),
               "window": (win.start, win.end), "spectrum": None}
        rows.append(row)
        if win.end - win.start < segment - 1e-9:
            notes.append(f"note: {gauge['name']}: its steady record ({win.end - win.start:.4g} s from "
                         f"{win.start:.4g} s) is shorter than one Welch segment ({segment:g} s); give a "
                         f"shorter --segment or a longer run")
            continue
        eta = run.eta(gauge["name"])
        row["spectrum"] = welch_spectrum(run.time, eta, segment, win.start, win.end,
                                         run.case.gauges.sample_rate)
        row["sea_state"] = sea_state(row["spectrum"], band)
        row["waves"] = wave_by_wave(run.time, eta, win, run.still_water, crossing)
    if all(r["spectrum"] is None for r in rows):
        raise CaseError(f"{run.path}: at every gauge the record analysed (the automatic window, or --window) "
                        f"is shorter than one Welch segment ({segment:g} s); give a shorter --segment or a "
                        f"longer --window, or run the case longer")
    return rows, notes


def _spectral_row(row: dict, crossing: str) -> list:
    head = [row["name"], row["x"], row["depth"], *row["window"]]
    if row["spectrum"] is None:
        return head + [math.nan] * (len(SPECTRAL_COLUMNS) - len(head))
    spec, s, w = row["spectrum"], row["sea_state"], row["waves"]
    return head + [spec.segment_duration, spec.segments, spec.dof, s["hm0"], s["tp"], s["tp_parabolic"],
                   s["tm01"], s["tm02"], crossing, w["waves"], w["h13"], w["t13"], w["hmax"], w["hrms"],
                   w["hmean"], w["tz"], w["mean_level"], w["setup"]]


def write_spectra(run: Run, rows: list[dict], crossing: str, out: Path) -> list[Path]:
    """spectra.csv, spectral_statistics.csv and the two figures per gauge."""
    with_spectrum = [r for r in rows if r["spectrum"] is not None]
    f = with_spectrum[0]["spectrum"].f
    columns = [r["spectrum"].density if r["spectrum"] is not None else np.full(f.size, np.nan) for r in rows]
    written = [out / "spectra.csv", out / "spectral_statistics.csv"]
    header = ["f [Hz]"] + [f"S {r['name']} [m^2/Hz]" for r in rows]
    write_csv(written[0], header, np.column_stack([f, *columns]))
    write_csv(written[1], SPECTRAL_COLUMNS, [_spectral_row(r, crossing) for r in rows])
    for row in with_spectrum:
        spec = row["spectrum"]
        written.append(out / f"spectrum_{slug(row['name'])}.png")
        wave_figures.plot_spectrum(spec, row["sea_state"], target_spectrum(run.case, spec.f), row["name"],
                                   written[-1])
        written.append(out / f"height_distribution_{slug(row['name'])}.png")
        wave_figures.plot_height_distribution(row["waves"]["heights"], row["waves"]["hrms"],
                                              row["sea_state"]["hm0"], row["name"], crossing, written[-1])
    return written


def write_reflection(result: dict, out: Path) -> list[Path]:
    """reflection.csv (f, incident and reflected densities), reflection_coefficient.csv, reflection.png."""
    spectra = result["spectra"]
    written = [out / "reflection.csv", out / "reflection_coefficient.csv", out / "reflection.png"]
    write_csv(written[0], ["f [Hz]", "S incident [m^2/Hz]", "S reflected [m^2/Hz]"],
              np.column_stack([spectra.f, spectra.incident, spectra.reflected]))
    x = " ".join(f"{v:g}" for v in result["x"])
    row = [" ".join(result["gauges"]), x, result["depth"], *result["window"], *result["band"],
           spectra.segments, spectra.dof, result["hm0_incident"], result["hm0_reflected"], result["kr"]]
    write_csv(written[1], REFLECTION_COLUMNS, [row])
    wave_figures.plot_reflection(result, written[2])
    return written


def gauge_transfers(run: Run) -> tuple[list, list[str]]:
    """Each elevation gauge's transfer against an irregular paddle's target over the record's last whole
    repeat period (transfer.py); none, with a note, for other wavemakers or a record too short."""
    if run.case.wavemaker.kind != "irregular":
        return [], []
    motion = target_motion(run.case)
    rate = run.case.gauges.sample_rate
    start = math.floor((run.record[1] - motion.repeat_period) * rate + 1e-6) / rate
    if start < motion.ramp_time:
        return [], [f"note: no transfer.csv: the record ends at {run.record[1]:.4g} s, before the ramp "
                    f"({motion.ramp_time:g} s) and one repeat period of the paddle ({motion.repeat_period:g} s); "
                    f"run the case to run.t_end = {math.ceil(motion.ramp_time + motion.repeat_period):g} s"]
    return [(g, component_transfer(run.time, run.eta(g["name"]), motion, g["x_m"], start, rate))
            for g in run.elevation], []


def write_transfers(transfers: list, out: Path) -> list[Path]:
    """transfer.csv: per component its frequency, then per gauge the target's amplitude, |T| and arg T."""
    header, columns = ["f [Hz]"], [transfers[0][1].f]
    for gauge, transfer in transfers:
        name = gauge["name"]
        header += [f"target {name} [m]", f"|T| {name}", f"arg T {name} [rad]"]
        columns += [np.abs(transfer.target), np.abs(transfer.ratio), np.angle(transfer.ratio)]
    path = out / "transfer.csv"
    write_csv(path, header, np.column_stack(columns))
    return [path]


def analyse_waves(args, run: Run, make_out_dir) -> tuple[list[Path], list[str]]:
    """Everything --spectra and --reflection write (into make_out_dir(), called once all is computed
    and checked, so bad input writes nothing); returns the paths written and the lines to print."""
    window = check_wave_window(run, args.window)
    segment = segment_duration(run, args)
    if not segment > 0:
        raise CaseError(f"--segment {segment:g}: give a positive segment length in seconds")
    band = tuple(args.band) if args.band else None
    if band is not None and not 0.0 <= band[0] < band[1]:
        raise CaseError(f"--band {band[0]:g} {band[1]:g}: give 0 <= F0 < F1 (Hz)")
    crossing = args.crossing or "down"
    notes, rows, reflection, transfers = [], None, None, []
    if args.spectra:
        rows, notes = gauge_spectra(run, window, segment, band, crossing)
        transfers, transfer_notes = gauge_transfers(run)
        notes += transfer_notes
    if args.reflection:
        reflection = reflection_analysis(run, args.reflection, segment, window, band)
        notes += [f"note: {n}" for n in reflection["notes"]]
        f0, f1 = reflection["band"]
        notes.append(f"reflection coefficient Kr = {reflection['kr']:.4f} over {f0:.4g} to {f1:.4g} Hz "
                     f"({', '.join(reflection['gauges'])})")
    out = make_out_dir()
    written = write_spectra(run, rows, crossing, out) if rows is not None else []
    if transfers:
        written += write_transfers(transfers, out)
    if reflection is not None:
        written += write_reflection(reflection, out)
    return written, notes
