"""The wave generation and absorption checks of docs/waves.md: run them, analyse them, print the tables.

    python tools/wave_checks.py [--out runs/waves] [--ranks 2] [--only NAME,NAME] [--set section.key=value ...]

Each check is a case file of run/ with the overrides in CHECKS (coarser spacings and shorter flumes
than the case files, so that each runs in minutes); a check whose run directory already holds a
finished run is reused. --set overrides go after each check's own (for example a finer
particles.dx and particles.h for a resolution check, into its own --out). What each measures:
- second_order_1, second_order_2, second_order_madsen: a regular wave H = 0.10 m, T = 2 s in 0.5 m of
  water on a flat bed, first-order piston generation, second-order by full theory and by Madsen's
  long-wave form. Along the flat part the second harmonic is the bound (Stokes) wave plus, under
  first-order generation, a free wave at k(2 omega), so its amplitude beats over
  2 pi / (k(2 omega) - 2 k(omega)); under second-order generation it is the bound wave alone, flat
  along the flume at Stokes' amplitude. The measured free wave is set beside the one theory gives the
  paddle's motion (mpisph.wavemaker.second_order.free_second_harmonic). Beside it, how far each
  gauge's second harmonic can be trusted: the records' noise (what lies at no harmonic of the wave),
  the error it gives the harmonic (mpisph.analysis.harmonic_noise), the harmonic's change within the
  window, the same analysis over earlier windows of four periods, and where the noise travels.
- long_waves_1, long_waves_1_trough, long_waves_2, long_waves_2_trough: a focused NewWave group
  (A = 0.06 m, Tp = 2 s, 0.35-0.75 Hz) 5 m from the paddle in 0.51 m of water, crest- and
  trough-focused, under first- and second-order generation. The half sum of each pair of runs is the
  group's second-order part; below 0.55 Hz, its long waves, against the bound long waves of the
  paddle's linear target alone (a second-order paddle's) and with the free ones a first-order paddle
  makes (long_waves' docstring). Run a pair together: --only long_waves_2,long_waves_2_trough.
- irregular: a JONSWAP sea (Hm0 0.08 m, Tp 2 s, gamma 3.3) in 0.7 m of water over the paddle's whole
  repeat period; Hm0 and Tp at the gauge 2 m from the paddle against the target, and its spectrum
  against the target within the chi-square interval of its degrees of freedom; at gauges 0.5 to 5 m
  from the paddle the sea against the paddle's linear target band by band (mpisph.analysis.transfer),
  and each band's spatial damping rate over the gauges from 1 m on.
- closed, closed_absorbing: a regular wave in a flume closed by a vertical wall near resonance, with
  and without active absorption at the paddle: the height 0.3 m in front of the paddle and 0.15 m
  in front of the wall, period by period.
- damping_zone: a regular wave H = 0.05 m, T = 1.5 s in 0.5 m of water in front of a damping zone:
  its reflection coefficient from three gauges, at the wave frequency and by Mansard & Funke (1980).
- paddle_open, paddle_closed: that wave generated with active absorption, in front of the damping
  zone and in the same flume closed by a wall: the paddle's own reflection coefficient from three
  gauges in front of it, the difference of the two runs (paddle_closed's docstring), and from the
  runs' absorber.csv where that reflection comes from, link by link (absorber_budget).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from mpisph import analysis
from mpisph.analysis import harmonics, reflection, spectra, wave_report
from mpisph.io import gauge_csv
from mpisph.io.gauge_csv import ABSORBER
from mpisph.parallel import launch
from mpisph.wavemaker.absorption import absorption_delay, absorption_gain
from mpisph.wavemaker import pairs
from mpisph.wavemaker.linear import group_velocity, piston_height_over_stroke, wavenumber
from mpisph.wavemaker.piston import stroke_of, target_motion
from mpisph.wavemaker.second_order import free_second_harmonic

ROOT = Path(__file__).resolve().parent.parent
QUIET = ["run.snapshot_interval=0", "run.checkpoint_interval=0", "run.progress_interval=60"]
# the band of the records' noise near the second harmonic whose travel the second-order checks follow
NOISE_BAND_HZ = (0.7, 1.6)
# the second-order flume's wave has passed its farthest gauge (12 m at 1.7 m/s after a 4 s ramp) by then
SETTLED_PERIODS = 5
FLAT_PART_GAUGES = [round(2.0 + 0.5 * k, 2) for k in range(21)]  # 2 to 12 m, before the damping zone
SECOND_ORDER = ["particles.dx=0.03", "particles.h=0.05", "run.t_end=26.0", "gauges.profile_spacing=0",
                f"gauges.elevation_x={FLAT_PART_GAUGES}", "gauges.velocity_x=[]", *QUIET]
# 10 m of 0.7 m deep water at dx = 0.04 m, the last 4 m a damping zone
SHORT_FLAT = ["geometry.length=10.0", "geometry.bottom_x=[0.0]", "geometry.bottom_z=[0.0]",
              "particles.dx=0.04", "particles.h=0.066667", "gauges.elevation_sections=[]",
              "gauges.velocity_sections=[]", "gauges.profile_spacing=0", *QUIET]
SHORT_DEEP = [*SHORT_FLAT, "damping.x_start=6.0", "damping.x_end=10.0", "damping.strength=10.0"]
# the damping-zone check's wave, generated with active absorption, three gauges in front of the paddle
ABSORBED_WAVE = ["geometry.water_depth=0.5", "wavemaker.height=0.05", "wavemaker.period=1.5", "wavemaker.stroke=0",
                 "wavemaker.ramp_periods=2", "wavemaker.absorption=true", "gauges.elevation_x=[1.0, 1.35, 1.8]",
                 "run.t_end=28.0"]
CLOSED = ["geometry.length=2.4", "geometry.height=0.8", "geometry.water_depth=0.4", "geometry.bottom_x=[0.0]",
          "geometry.bottom_z=[0.0]", "particles.dx=0.04", "particles.h=0.066667", "wavemaker.kind=\"piston\"",
          "wavemaker.height=0.045", "wavemaker.period=1.4", "wavemaker.ramp_periods=1.0", "gauges.sample_rate=50",
          "gauges.elevation_sections=[]", "gauges.elevation_x=[0.3, 2.25]", "gauges.velocity_sections=[]",
          "gauges.profile_spacing=0", "run.t_end=30.0", *QUIET]
# a focused group whose difference frequencies (below 0.4 Hz) and sum frequencies (from 0.7 Hz) lie
# apart, in 0.51 m of water (17 spacings: the fill's level is the case's), focused 5 m out
LONG_WAVE_GAUGES = [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
LONG_WAVE_CUTOFF_HZ = 0.55
FOCUSED_GROUP = ["wavemaker.kind=\"focused\"", "wavemaker.absorption=false", "geometry.water_depth=0.51",
                 "wavemaker.tp=2.0", "wavemaker.f_min=0.35", "wavemaker.f_max=0.75", "wavemaker.components=64",
                 "wavemaker.focus_x=5.0", "wavemaker.focus_time=16.0", "wavemaker.focus_amplitude=0.06",
                 "wavemaker.ramp_periods=1.0", "particles.dx=0.03", "particles.h=0.05", "run.t_end=24.0",
                 "gauges.profile_spacing=0", f"gauges.elevation_x={LONG_WAVE_GAUGES}", "gauges.velocity_x=[]",
                 *QUIET]
IRREGULAR_BANDS_HZ = [0.25, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5]
# the check's gauge first, then the others of the transfer along the flume, all before the damping zone
IRREGULAR_GAUGES = [2.0, 0.5, 1.0, 3.0, 4.0, 5.0]
# the gauges of the damping rate: from 1 m on, where the near field of the shortest components is gone
IRREGULAR_DAMPING_FROM_M = 1.0
CHECKS = {
    "second_order_1": ("run/second_order_flume.toml", ["wavemaker.order=1", "wavemaker.absorption=false",
                                                        *SECOND_ORDER]),
    "second_order_2": ("run/second_order_flume.toml", ["wavemaker.order=2", "wavemaker.absorption=false",
                                                        *SECOND_ORDER]),
    "second_order_madsen": ("run/second_order_flume.toml", ["wavemaker.order=2", "wavemaker.absorption=false",
                                                             "wavemaker.second_order_theory=\"madsen\"",
                                                             *SECOND_ORDER]),
    "long_waves_1": ("run/second_order_flume.toml", ["wavemaker.order=1", *FOCUSED_GROUP]),
    "long_waves_1_trough": ("run/second_order_flume.toml", ["wavemaker.order=1", *FOCUSED_GROUP,
                                                             "wavemaker.focus_phase=180.0"]),
    "long_waves_2": ("run/second_order_flume.toml", ["wavemaker.order=2", *FOCUSED_GROUP]),
    "long_waves_2_trough": ("run/second_order_flume.toml", ["wavemaker.order=2", *FOCUSED_GROUP,
                                                             "wavemaker.focus_phase=180.0"]),
    "irregular": ("run/jonswap_flume.toml", [*SHORT_DEEP, f"gauges.elevation_x={IRREGULAR_GAUGES}",
                                             "run.t_end=168.0"]),
    "closed": ("run/depadova_test1_recommended.toml", [*CLOSED, "wavemaker.absorption=false"]),
    "closed_absorbing": ("run/depadova_test1_recommended.toml", [*CLOSED, "wavemaker.absorption=true"]),
    "paddle_open": ("run/depadova_test1_recommended.toml", [*SHORT_DEEP, *ABSORBED_WAVE]),
    "paddle_closed": ("run/depadova_test1_recommended.toml", [*SHORT_FLAT, *ABSORBED_WAVE]),
    "damping_zone": ("run/depadova_test1_recommended.toml", [*SHORT_DEEP, "geometry.water_depth=0.5",
                                                            "wavemaker.height=0.05", "wavemaker.period=1.5",
                                                            "wavemaker.stroke=0", "wavemaker.ramp_periods=2",
                                                            "gauges.elevation_x=[3.0, 3.35, 3.8]",
                                                            "run.t_end=30.0"]),
}


def run_check(name: str, out: Path, ranks: int, extra_sets=()) -> Path:
    case, sets = CHECKS[name]
    run_dir = out / name
    if (run_dir / "summary.json").is_file():
        return run_dir
    cmd = [sys.executable, "-m", "mpisph", str(ROOT / case), "--out", str(run_dir), "--overwrite", "--quiet",
           "--set", f"case.name=\"{name}\""]
    for s in [*sets, *extra_sets]:
        cmd += ["--set", s]
    start = time.perf_counter()
    proc = subprocess.run(launch.command(ranks, cmd), capture_output=True, text=True)
    (out / f"{name}.log").write_text(proc.stdout + proc.stderr + f"\nwall {time.perf_counter() - start:.0f} s\n")
    if proc.returncode != 0:
        sys.exit(f"mpisph: error: the check {name} failed: {proc.stderr.strip()[-400:]}")
    return run_dir


def second_order(run_dir: Path) -> dict:
    """First and second harmonic along the flat part over the last four periods, their bound and free
    parts, Stokes' bound amplitude and the beat length."""
    run = analysis.load_run(run_dir)
    # gauges nearer the paddle (a run may add them) stand in its near field, where the evanescent modes are
    names = [g["name"] for g in run.elevation if g["x_m"] >= FLAT_PART_GAUGES[0]]
    end = run.record[1]
    result = harmonics.harmonic_analysis(run, names, window=(end - 4 * run.period, end))
    depth, period = result["depth"], run.period
    beat = 2.0 * math.pi / (wavenumber(0.5 * period, depth) - 2.0 * wavenumber(period, depth))
    second = result["second"]
    # Stokes' bound amplitude of each gauge's own first harmonic: the SPH wave damps along the flume
    local_stokes = np.array([harmonics.stokes_bound_amplitude(a, period, depth) for a in result["first"]])
    # the free part with its wavenumber left free: does linear theory's k(2 omega) describe the record?
    scan = free_wavenumber_scan(result["x"], result["second_complex"], result["k_bound"], result["k_free"])
    steadiness = second_harmonic_steadiness(run, names, end - 4 * run.period, end)
    # the free wave full second-order theory gives the paddle's motion (at the target height)
    motion = target_motion(run.case)
    x2, phase = getattr(motion, "second", 0.0), getattr(motion, "second_phase", 0.0)
    height = stroke_of(run.case) * piston_height_over_stroke(period, depth)
    theory = free_second_harmonic(height, period, depth, x2 * math.cos(phase), x2 * math.sin(phase))
    return {"x": result["x"].tolist(), "first": result["first"].tolist(), "second": second.tolist(),
            "local_stokes": local_stokes.tolist(), "free_theory": abs(theory), **scan,
            "free_phase_deg": math.degrees(np.angle(result["free"])),
            "free_theory_phase_deg": math.degrees(np.angle(theory)),
            "second_over_local_stokes": [float((second / local_stokes).min()), float((second / local_stokes).max())],
            "bound": abs(result["bound"]), "free": abs(result["free"]), "stokes_bound": result["stokes_bound"],
            "beat_length_m": beat, "second_spread": float((second.max() - second.min()) / result["stokes_bound"]),
            "second_mean_over_stokes": float(second.mean() / result["stokes_bound"]),
            **steadiness, "second_change_over_stokes": float(np.max(steadiness["second_change"])
                                                           / result["stokes_bound"]),
            "windows": second_order_windows(run, names),
            "noise_travel": noise_travel(run, names, end - 4 * run.period, end),
            # the noise nearer the paddle, where a run adds gauges there: where it comes from
            "near_paddle_noise_rms": {f"{g['x_m']:g}": harmonics.harmonic_noise(
                run.time, run.eta(g["name"]), run.period, end - 4 * run.period, end)[0]
                for g in run.elevation if g["x_m"] < FLAT_PART_GAUGES[0]}}


def noise_travel(run, names, start: float, end: float) -> dict:
    """Where the records' noise goes: at each pair of neighbouring gauges, what they hold at no
    harmonic of the wave, band-passed to NOISE_BAND_HZ, correlated over [start, end] at lags up to
    one period of the band's lowest frequency; the lag of the largest correlation gives the speed
    (positive: travelling away from the paddle). The medians over the pairs, and each pair's."""
    t = np.arange(start, end, 1.0 / run.case.gauges.sample_rate)  # even, for the lags
    f = np.fft.rfftfreq(t.size, t[1] - t[0])

    def band_noise(name):
        samples, noise = harmonics.non_harmonic_part(run.time, run.eta(name), run.period, start, end)
        spectrum = np.fft.rfft(np.interp(t, samples, noise))
        spectrum[(f < NOISE_BAND_HZ[0]) | (f > NOISE_BAND_HZ[1])] = 0.0
        return np.fft.irfft(spectrum, t.size)

    noise = {name: band_noise(name) for name in names}
    x = {g["name"]: float(g["x_m"]) for g in run.elevation}
    most = int(round(run.case.gauges.sample_rate / NOISE_BAND_HZ[0]))
    pairs = []
    for near, far in zip(names[:-1], names[1:]):
        a, b = noise[near][most:-most], noise[far]
        correlations = [float(np.corrcoef(a, b[most + lag:b.size - most + lag])[0, 1]) for lag in range(-most, most + 1)]
        best = int(np.argmax(correlations))
        lag = (best - most) / run.case.gauges.sample_rate
        pairs.append({"x": [x[near], x[far]], "correlation": correlations[best],
                      "speed_m_per_s": (x[far] - x[near]) / lag if lag else None})  # None: no lag, standing
    speeds = [p["speed_m_per_s"] for p in pairs if p["speed_m_per_s"] is not None]
    return {"band_hz": list(NOISE_BAND_HZ), "median_correlation": float(np.median([p["correlation"] for p in pairs])),
            "median_speed_m_per_s": float(np.median(speeds)) if speeds else None, "pairs": pairs}


def second_order_windows(run, names) -> list[dict]:
    """The second harmonic over successive windows of four periods back from the record's end (those
    that start after SETTLED_PERIODS): how its flatness, its free part and the records' noise change
    as the run goes on. Each row: the window, the second harmonic over Stokes' amplitude of the mean
    first harmonic (least, largest), the bound and free parts, the RMS over the gauges of the noise's
    error (harmonics.harmonic_noise) and of the distance of each gauge's a2 from the bound + free fit."""
    rows = []
    end = run.record[1]
    while end - 4 * run.period >= SETTLED_PERIODS * run.period - 1e-9:
        start = end - 4 * run.period
        result = harmonics.harmonic_analysis(run, names, window=(start, end))
        x, stokes = result["x"], result["stokes_bound"]
        fitted = (result["bound"] * np.exp(-1j * result["k_bound"] * x)
                  + result["free"] * np.exp(-1j * result["k_free"] * x))
        errors = [harmonics.harmonic_noise(run.time, run.eta(name), run.period, start, end)[1] for name in names]
        rows.append({"window": [start, end], "second_over_stokes": [float(result["second"].min() / stokes),
                                                                   float(result["second"].max() / stokes)],
                     "bound": abs(result["bound"]), "free": abs(result["free"]), "stokes_bound": stokes,
                     "noise_error_rms": float(np.sqrt(np.mean(np.square(errors)))),
                     "distance_from_fit_rms": float(np.sqrt(np.mean(np.abs(result["second_complex"] - fitted) ** 2)))})
        end = start
    return rows[::-1]


def second_harmonic_steadiness(run, names, start: float, end: float) -> dict:
    """How steady the second harmonic is over [start, end] at each gauge: its amplitude over each half
    of the window and the modulus of its complex amplitude's change from one half to the other (a
    regular wave's harmonics do not change once it is steady), the RMS of what the record holds at no
    harmonic of the wave, and the RMS error that gives the second harmonic over the whole window
    (harmonics.harmonic_noise)."""
    middle = 0.5 * (start + end)
    halves, change, non_harmonic, noise_error = [], [], [], []
    for name in names:
        eta = run.eta(name)
        early = harmonics.harmonic_amplitudes(run.time, eta, run.period, start, middle)[1]
        late = harmonics.harmonic_amplitudes(run.time, eta, run.period, middle, end)[1]
        halves.append([abs(early), abs(late)])
        change.append(abs(late - early))
        rms, error = harmonics.harmonic_noise(run.time, eta, run.period, start, end)
        non_harmonic.append(rms)
        noise_error.append(error)
    return {"second_halves": halves, "second_change": change, "non_harmonic_rms": non_harmonic,
            "second_noise_error": noise_error}


def free_wavenumber_scan(x, second, k_bound: float, k_free: float) -> dict:
    """The second harmonic's complex amplitudes fitted as a bound wave at k_bound plus a free one whose
    wavenumber is scanned over 0.85-1.15 k_free (clear of the bound one, 0.75 k_free in 0.5 m of water
    at T = 2 s): the best wavenumber, its free amplitude, and the fit's residual (2-norm over the
    gauges, m) there and at k_free."""
    def residual(k):
        bound, free, _ = reflection.two_wave_least_squares(x, second[:, None], k_bound, k)
        fitted = bound[0] * np.exp(-1j * k_bound * x) + free[0] * np.exp(-1j * k * x)
        return float(np.linalg.norm(fitted - second)), abs(complex(free[0]))
    scanned = [(residual(k), k) for k in np.linspace(0.85 * k_free, 1.15 * k_free, 121)]
    (best_residual, best_free), best_k = min(scanned)
    return {"free_k_best": float(best_k), "free_at_best_k": best_free, "residual_at_best_k": best_residual,
            "residual_at_linear_k": residual(k_free)[0], "k_free_linear": k_free}


def low_pass(series: np.ndarray, sample_rate: float, cutoff: float) -> np.ndarray:
    """The series without its frequencies above cutoff (Hz): an FFT over twice its length, zero-padded,
    so that the wrap-around lands in the padding."""
    spectrum = np.fft.rfft(series, 2 * series.size)
    spectrum[np.fft.rfftfreq(2 * series.size, 1.0 / sample_rate) > cutoff] = 0.0
    return np.fft.irfft(spectrum, 2 * series.size)[:series.size]


def long_waves(trough_dir: Path) -> dict:
    """The focused group's long waves from its crest- and trough-focused runs: the half sum of the two
    gauges' records is the second-order part (the linear part changes sign with the focus phase, the
    second-order part does not), and below LONG_WAVE_CUTOFF_HZ its difference-frequency (long) waves,
    against the two theories (mpisph.wavemaker.pairs.long_waves, filtered alike): the bound long waves
    alone, which a second-order paddle makes, and those plus the free long waves of a first-order
    paddle. Over a window of 11 s around the group at each gauge, the RMS difference from each theory
    over the bound waves' RMS, and the deepest set-down; the half difference's highest crest against
    linear theory's."""
    crest = analysis.load_run(trough_dir.parent / trough_dir.name.removesuffix("_trough"))
    trough = analysis.load_run(trough_dir)
    motion = target_motion(crest.case)
    wm, rate = crest.case.wavemaker, crest.case.gauges.sample_rate
    t = crest.time
    still = t < 1.0  # the paddle is within 5% of its stroke during the ramp: the gauge's rest level
    rows = []
    for gauge in crest.elevation:
        x = float(gauge["x_m"])
        even = 0.5 * (crest.eta(gauge["name"]) + trough.eta(gauge["name"]))
        odd = 0.5 * (crest.eta(gauge["name"]) - trough.eta(gauge["name"]))
        measured = low_pass(even - even[still].mean(), rate, LONG_WAVE_CUTOFF_HZ)
        bound, free = (low_pass(series, rate, LONG_WAVE_CUTOFF_HZ) for series in pairs.long_waves(motion, x, t))
        centre = wm.focus_time + (x - wm.focus_x) / group_velocity(wm.tp, crest.case.geometry.water_depth)
        window = (t >= centre - 6.0) & (t <= centre + 5.0)
        if t[-1] < centre + 5.0:
            sys.exit(f"mpisph: error: the long-wave check's record ends at {t[-1]:g} s, before the group has "
                     f"passed {x:g} m; raise run.t_end")
        rms_bound = float(np.sqrt(np.mean(bound[window] ** 2)))
        def misfit(theory):
            return float(np.sqrt(np.mean((measured - theory)[window] ** 2)) / rms_bound)
        rows.append({"x_m": x, "window_s": [float(centre - 6.0), float(centre + 5.0)],
                     "misfit_to_bound": misfit(bound), "misfit_to_bound_and_free": misfit(bound + free),
                     "set_down_m": float(measured[window].min()), "bound_set_down_m": float(bound[window].min()),
                     "bound_and_free_set_down_m": float((bound + free)[window].min()),
                     "linear_crest_m": float(odd[window].max()),
                     "linear_crest_theory_m": float(motion.far_field_elevation(t[window], x).max()),
                     "series": {"t": t[window][::5].tolist(), "measured": measured[window][::5].tolist(),
                                "bound": bound[window][::5].tolist(), "free": free[window][::5].tolist()}})
    mean = {key: float(np.mean([row[key] for row in rows])) for key in ("misfit_to_bound", "misfit_to_bound_and_free")}
    return {"paddle_order": crest.case.wavemaker.order, **{f"mean_{key}": value for key, value in mean.items()},
            "gauges": rows}


def record_start(run) -> float:
    """Where the irregular check's record starts: after the ramp and the front's travel past 2 m."""
    return run.case.wavemaker.ramp_periods * run.case.wavemaker.tp + 4.0


def irregular(run_dir: Path) -> dict:
    """Hm0, Tp and the spectrum at the 2 m gauge over the paddle's repeat period, against the target."""
    run = analysis.load_run(run_dir)
    name = next(g["name"] for g in run.elevation if abs(g["x_m"] - IRREGULAR_GAUGES[0]) < 1e-9)
    start = record_start(run)
    spec = spectra.welch_spectrum(run.time, run.eta(name), 32.0, start, run.record[1], run.case.gauges.sample_rate)
    # (the 95% chi-square interval of each bin's true density, for spec.dof degrees of freedom)
    state = spectra.sea_state(spec)
    target = spectra.target_spectrum(run.case, spec.f)
    lower, upper = spectra.confidence_interval(spec.density, spec.dof)
    energetic = target > 0.1 * target.max()
    inside = np.mean((target[energetic] >= lower[energetic]) & (target[energetic] <= upper[energetic]))
    # where the energy goes missing: components a fraction of dx long lose more of it
    band_ratio = {}
    for f0, f1 in zip(IRREGULAR_BANDS_HZ[:-1], IRREGULAR_BANDS_HZ[1:]):
        band = (spec.f >= f0) & (spec.f < f1)
        band_ratio[f"{f0:g}-{f1:g} Hz"] = float(spec.density[band].sum() / target[band].sum())
    return {"hm0": state["hm0"], "hm0_target": run.case.wavemaker.hm0, "tp": state["tp"],
            "tp_parabolic": state["tp_parabolic"], "tp_target": run.case.wavemaker.tp, "dof": spec.dof,
            "share_of_energetic_bins_within_95_percent_interval": float(inside), "record_s": run.record[1] - start,
            "energy_over_target_by_band": band_ratio, "mean_level_m": float(np.nanmean(run.eta(name)[run.time >= start])),
            **transfer_along_the_flume(run)}


def transfer_along_the_flume(run) -> dict:
    """Each gauge's Hm0 and its transfer against the paddle's linear target, band by band, over the
    record's last repeat period (the check's record, 8-168 s); each band's spatial damping rate over
    the gauges from 1 m on."""
    transfers, notes = wave_report.gauge_transfers(run)
    if notes:
        sys.exit(f"mpisph: error: the irregular check: {notes[0]}")
    transfers.sort(key=lambda item: item[0]["x_m"])
    x = [float(gauge["x_m"]) for gauge, _ in transfers]
    rows = []
    for gauge, transfer in transfers:
        spec = spectra.welch_spectrum(run.time, run.eta(gauge["name"]), 32.0, record_start(run), run.record[1],
                                      run.case.gauges.sample_rate)
        rows.append({"x_m": float(gauge["x_m"]), "hm0": spectra.sea_state(spec)["hm0"],
                     "bands": analysis.band_transfer(transfer, IRREGULAR_BANDS_HZ)})
    far = [k for k, xk in enumerate(x) if xk >= IRREGULAR_DAMPING_FROM_M]
    damping = {}
    if len(far) >= 2:
        for b, band in enumerate(rows[0]["bands"]):
            mu, error = analysis.spatial_damping([x[k] for k in far], [rows[k]["bands"][b]["amplitude"] for k in far])
            damping[f"{band['f0']:g}-{band['f1']:g} Hz"] = {"per_m": mu, "standard_error": error}
    return {"transfer_along_the_flume": rows, "damping_by_band": damping}


def closed(run_dir: Path) -> dict:
    """Crest-to-trough height period by period at the gauge 0.3 m in front of the paddle and at the one
    0.15 m in front of the wall (a kernel support, 0.133 m, clear of it: closer, the wall's particles
    take their share of the fluid fraction the surface search looks for, physics/interpolation.py,
    and a gauge 0.04 m from the wall read -0.006 m in still water and -0.15 m on average under the
    standing wave)."""
    run = analysis.load_run(run_dir)
    period = run.period
    starts = np.arange(0.0, run.record[1] - period, period)
    heights = {}
    for key, gauge in (("paddle_gauge", run.elevation[0]), ("wall_gauge", run.elevation[1])):
        eta = run.eta(gauge["name"])
        windows = [eta[(run.time >= t) & (run.time < t + period)] for t in starts]
        heights[key] = [float(np.nanmax(w) - np.nanmin(w)) for w in windows]
    return heights


def damping_zone(run_dir: Path) -> dict:
    """The zone's reflection coefficient two ways: at the wave frequency from the three gauges' first
    harmonics over the last six periods (a regular wave has one frequency, so whole periods leave no
    leakage between frequencies), and as the irregular-wave analysis gives it (Mansard & Funke over
    Welch segments of 8 periods in the last 12), whose short segments add spurious reflection."""
    run = analysis.load_run(run_dir)
    names = [g["name"] for g in run.elevation]
    end = run.record[1]
    result = reflection.reflection_analysis(run, names, 8 * run.period, window=(end - 12 * run.period, end))
    away, towards = _incident_and_reflected(run, (end - 6 * run.period, end))
    return {"kr_at_wave_frequency": abs(towards) / abs(away), "incident_amplitude_m": abs(away),
            "reflected_amplitude_m": abs(towards), "kr_mansard_funke": result["kr"],
            "hm0_incident": result["hm0_incident"], "hm0_reflected": result["hm0_reflected"],
            "band_hz": result["band"], "notes": result["notes"]}


def _incident_and_reflected(run, window):
    """Complex amplitudes (towards +x, towards the paddle) of the wave frequency at the run's three
    gauges over window: each gauge's first harmonic, then a = A exp(-ikx) + R exp(ikx) in least squares."""
    names = [g["name"] for g in run.elevation]
    x = np.array([g["x_m"] for g in run.elevation])
    first = np.array([harmonics.harmonic_amplitudes(run.time, run.eta(n), run.period, *window, orders=(1,))[0]
                      for n in names])
    k = wavenumber(run.period, run.case.geometry.water_depth)
    away, towards, _ = reflection.two_wave_least_squares(x, first[:, None], k, -k)
    return complex(away[0]), complex(towards[0])


def paddle_closed(run_dir: Path) -> dict:
    """The absorbing paddle's own reflection coefficient, from the closed flume and the open one
    (paddle_open, the same paddle and wave in front of a damping zone) over the same window. In both
    runs the wave leaving the paddle is the generated wave plus the paddle's reflection of the wave
    arriving at it, so the difference between the runs leaves the reflection alone:
    K = |A_closed - A_open| / |R_closed - R_open|, A leaving and R arriving, at the wave frequency.
    The window is the last six periods, after the wall's reflection reaches the gauges (some 16 s)."""
    closed_run = analysis.load_run(run_dir)
    open_run = analysis.load_run(run_dir.parent / "paddle_open")
    end = min(closed_run.record[1], open_run.record[1])
    window = (end - 6 * closed_run.period, end)
    closed_away, closed_towards = _incident_and_reflected(closed_run, window)
    open_away, open_towards = _incident_and_reflected(open_run, window)
    result = {"window_s": window, "leaving_open": abs(open_away), "arriving_open": abs(open_towards),
              "leaving_closed": abs(closed_away), "arriving_closed": abs(closed_towards),
              "paddle_kr": abs(closed_away - open_away) / abs(closed_towards - open_towards),
              "wall_kr_seen_at_gauges": abs(closed_towards) / abs(closed_away)}
    if (run_dir / ABSORBER).is_file() and (open_run.path / ABSORBER).is_file():
        result["absorber"] = absorber_budget(closed_run, open_run, window, closed_away - open_away,
                                             closed_towards - open_towards)
    return result


def _absorber_harmonics(run, window) -> dict:
    """First-harmonic complex amplitudes a (y ~ Re(a exp(i omega t))) of absorber.csv's columns over
    window, each fitted beside a mean and a linear trend: the correction drifts by centimetres over a
    window, which would leak some 10% into a plain Fourier coefficient; and the gauge's mean x."""
    header, data = gauge_csv.read_table(run.path / ABSORBER)
    table = dict(zip(header, data.T))
    t = table["time [s]"]
    used = (t >= window[0]) & (t <= window[1])
    tw = t[used]
    omega = 2.0 * math.pi / run.period
    basis = np.column_stack([np.ones_like(tw), tw - tw.mean(), np.cos(omega * tw), -np.sin(omega * tw)])
    first = {}
    for name in ("correction [m]", "measured eta [m]", "target eta [m]", "reflected eta [m]"):
        coefficients = np.linalg.lstsq(basis, table[name][used], rcond=None)[0]
        first[name] = complex(coefficients[2], coefficients[3])
    first["gauge_x"] = float(table["gauge x [m]"][used].mean())
    return first


def absorber_budget(closed_run, open_run, window, leaving, arriving) -> dict:
    """Where the absorbing paddle's reflection comes from, link by link, at the wave frequency, from the
    closed run less the open one (leaving and arriving: the two waves' differences from the gauges,
    complex, at x = 0). Each link's ratio is 1 for a paddle that absorbs exactly:
    - reading: the eta_R the correction took, against what a perfect gauge at the absorber's gauge
      would have read of the wave field the gauges measured, held back by the tuning's delay
      (arriving + leaving exp(-2 i k x_g) for the wave-period delay x_g / c), or against the arriving
      wave alone for the two still gauges' separation;
    - correction: the correction's displacement D against -G eta_R / (i omega) (the drift limiter's
      high-passes and its bound are the difference);
    - paddle: the wave the correction made, leaving - arriving (a still paddle at x = 0 sends back
      what arrives), against Biesel's i (H/S) D, the progressive wave of a piston moved by D;
    - needed: the correction's wave that absorbs, -arriving, against i (H/S) D."""
    period, depth = closed_run.period, closed_run.case.geometry.water_depth
    gravity = closed_run.case.physics.gravity
    closed, opened = _absorber_harmonics(closed_run, window), _absorber_harmonics(open_run, window)
    k, omega = wavenumber(period, depth, gravity), 2.0 * math.pi / period
    wm = closed_run.case.wavemaker
    x_g = closed["gauge_x"]
    gain = absorption_gain(wm.absorption_tuning, period, depth, gravity)
    delay = absorption_delay(wm.absorption_tuning, period, depth, x_g, gravity)
    if wm.absorption_tuning == "two_gauges":  # the separation reads the arriving wave at x = 0 alone
        ideal = arriving
    else:
        ideal = (arriving * np.exp(1j * k * x_g) + leaving * np.exp(-1j * k * x_g)) * np.exp(-1j * omega * delay)
    read = closed["reflected eta [m]"] - opened["reflected eta [m]"]
    moved = closed["correction [m]"] - opened["correction [m]"]
    made = 1j * piston_height_over_stroke(period, depth, gravity) * moved

    def ratio(z):
        return {"magnitude": abs(z), "phase_rad": float(np.angle(z))}

    return {"gauge_x_m": x_g, "gain": gain, "delay_s": delay,
            "reading_over_ideal": ratio(read / ideal),
            "correction_over_gain_reading": ratio(moved / (-gain * read / (1j * omega))),
            "paddle_wave_over_biesel": ratio((leaving - arriving) / made),
            "absorbing_wave_over_biesel": ratio(-arriving / made),
            "reading_m": abs(read), "ideal_reading_m": abs(ideal), "correction_m": abs(moved)}


ANALYSES = {"second_order_1": second_order, "second_order_2": second_order, "second_order_madsen": second_order,
            "long_waves_1": lambda run_dir: {}, "long_waves_1_trough": long_waves,
            "long_waves_2": lambda run_dir: {}, "long_waves_2_trough": long_waves,
            "irregular": irregular,
            "closed": closed, "closed_absorbing": closed, "damping_zone": damping_zone,
            "paddle_open": lambda run_dir: {}, "paddle_closed": paddle_closed}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="runs/waves")
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--only", default="")
    p.add_argument("--set", action="append", default=[], metavar="section.key=value",
                   help="an override for every check, after its own")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = [n for n in CHECKS if not args.only or n in args.only.split(",")]
    results = {}
    for name in names:
        run_dir = run_check(name, out, args.ranks, args.set)
        results[name] = ANALYSES[name](run_dir)
        summary = json.loads((run_dir / "summary.json").read_text())  # of a run reused, its own ranks
        print(f"{name} ({summary['wall_time_s']:.0f} s on {summary['ranks']} ranks): "
              f"{json.dumps(results[name], default=float)[:600]}", flush=True)
    # merged into the checks run before, so that running them one --only at a time builds one file
    previous = out / "wave_checks.json"
    merged = json.loads(previous.read_text()) if previous.is_file() else {}
    merged.update(results)
    previous.write_text(json.dumps(merged, indent=1, default=float))
    if "second_order_1" in merged and "second_order_2" in merged:
        second_order_figure(merged, out / "second_order.png")
    if "long_waves_1_trough" in merged and "long_waves_2_trough" in merged:
        long_wave_figure(merged, out / "long_waves.png")


def second_order_figure(results: dict, path: Path) -> None:
    """The second harmonic's amplitude along the flat part under first- and second-order generation
    (full theory, and Madsen's form where it was run), against Stokes' bound amplitude of each run's
    local first harmonic."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.6))
    for name, colour, label in (("second_order_1", "C0", "first-order paddle"),
                                ("second_order_madsen", "C2", "second-order paddle, Madsen"),
                                ("second_order_2", "C1", "second-order paddle, full theory")):
        if name not in results:
            continue
        r = results[name]
        ax.plot(r["x"], r["second"], "o-", color=colour, ms=3, label=f"{label}: second harmonic")
        ax.plot(r["x"], r["local_stokes"], "--", color=colour, lw=1, label=f"{label}: Stokes' bound amplitude")
    ax.set_xlabel("x from the paddle (m)")
    ax.set_ylabel("amplitude (m)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def long_wave_figure(results: dict, path: Path, at=(2.0, 5.0, 7.0)) -> None:
    """The focused group's long waves at three gauges under first- and second-order generation: the
    half sum of the crest- and trough-focused runs below the cutoff, against the bound long waves and
    the bound plus the first-order paddle's free ones."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(at), figsize=(10, 5), sharey=True)
    for row, (name, label) in enumerate((("long_waves_1_trough", "first-order paddle"),
                                         ("long_waves_2_trough", "second-order paddle"))):
        for column, x in enumerate(at):
            ax = axes[row, column]
            series = next(g for g in results[name]["gauges"] if abs(g["x_m"] - x) < 1e-9)["series"]
            t = np.array(series["t"])
            ax.plot(t, 1e3 * np.array(series["measured"]), "k-", lw=1.4, label="SPH, half sum below 0.55 Hz")
            ax.plot(t, 1e3 * np.array(series["bound"]), "C1--", lw=1.2, label="bound long waves (theory)")
            if name == "long_waves_1_trough":
                ax.plot(t, 1e3 * (np.array(series["bound"]) + np.array(series["free"])), "C0:", lw=1.4,
                        label="bound + the paddle's free long waves (theory)")
            ax.set_title(f"{label}, x = {x:g} m", fontsize=9)
            ax.set_xlabel("t (s)")
            if column == 0:
                ax.set_ylabel("long-wave elevation (mm)")
            ax.legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
