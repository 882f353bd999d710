"""Wave statistics and the seed paper's figures from mpisph run directories.

    python -m mpisph.analysis RUN_DIR [RUN_DIR ...] [--out DIR] [--window T0 T1] [--labels A B ...]
                              [--reference CSV]

For every surface-elevation gauge, over whole wave periods once the wave train is steady there:
mean level, standard deviation sigma = sqrt(<eta'^2>), skewness Sk = <eta'^3> / sigma^3 (Kennedy et
al. 2000), mean zero up-crossing height and period. Along the flume (profile.csv): crest-to-trough
height per period and its mean over the steady periods. The method, the window and the figures are
described in docs/analysis.md.

The window is estimated from linear theory: the full-height train reaches x at the end of the paddle
ramp plus integral_0^x dx' / c_g(d(x')) (Dean & Dalrymple, group velocity at the local still-water
depth); statistics use the whole periods from SETTLE_PERIODS after that to the end of the record.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import load_case
from .errors import CaseError, OneLineParser, report
from .wavemaker import group_velocity, shoaling_coefficient

# The front of a linear wave train spreads as it travels (its leading waves are dispersive and
# smaller); two periods after the estimated arrival of the full-height train it has passed.
SETTLE_PERIODS = 2.0
# Zero up-crossings count only after the signal has been below -HYSTERESIS * sigma since the last
# one: SPH surface gauges carry millimetre noise that would otherwise split one wave into two.
HYSTERESIS = 0.1
ARRIVAL_STEPS = 2000  # midpoint-rule segments of the travel-time integral along the flume
SHOWN_PERIODS = 3  # periods shown in the time-series figures
# The paper's figures: time series at sections 55 and 49 (Figs. 3, 4); statistics at 76..45 (5, 6).
TIMESERIES_GAUGES = ("section 55", "section 49")
TIME_TOL = 1e-6  # s: sample times are written with 6 decimals
# McCowan's breaking index H_b = 0.78 d (the solitary wave's limit), the usual first estimate of where
# a shoaling wave breaks; the reference notes put the seed's break at section 49.1 by it.
MCCOWAN_INDEX = 0.78


@dataclass(frozen=True)
class Window:
    """Whole wave periods [start, end] used at one gauge; steady is False before the train settles."""

    start: float
    end: float
    periods: int
    steady: bool
    settled_at: float  # estimated time from which the train is steady at this gauge


@dataclass(frozen=True)
class Run:
    """What one run directory holds, read once."""

    path: Path
    case: object
    still_water: float
    elevation: list  # dicts from gauges.json
    velocity: list
    time: np.ndarray
    series: dict  # gauges.csv column header -> values
    profile_x: np.ndarray
    profile_time: np.ndarray
    profile_eta: np.ndarray  # (samples, profile points)

    @property
    def period(self) -> float:
        return self.case.wavemaker.period

    @property
    def record(self) -> tuple[float, float]:
        return float(self.time[0]), float(self.time[-1])

    def eta(self, name: str) -> np.ndarray:
        return self.series[f"eta {name} [m]"]


# -- reading a run -------------------------------------------------------------------------------
def _read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """Header and rows of a gauge CSV; a last line cut short by a running or killed job is dropped."""
    lines = _read_text(path).splitlines()
    if not lines:
        raise CaseError(f"{path} is empty; the run wrote no header (was it started?)")
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:] if ln.strip()]
    rows = [r for r in rows if len(r) == len(header)]
    try:
        data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    except ValueError:
        raise CaseError(f"{path} holds a row that is not numbers; rewrite it or rerun the case") from None
    order = np.argsort(data[:, 0], kind="stable")
    data = data[order]
    keep = np.concatenate([[True], np.diff(data[:, 0]) > 0]) if len(rows) else np.zeros(0, bool)
    return header, data[keep]


def _read_text(path: Path) -> str:
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path} cannot be read ({exc.__class__.__name__}); check the file") from None


def _require(path: Path, what: str) -> Path:
    if not path.is_file():
        raise CaseError(f"{path.parent} is not an mpisph run directory: it has no {path.name} ({what}); "
                        f"give the --out directory of a run")
    return path


def load_run(run_dir) -> Run:
    """Read case.toml, gauges.json, gauges.csv and profile.csv of a run; CaseError if any is missing."""
    path = Path(run_dir)
    if not path.is_dir():
        raise CaseError(f"run directory '{path}' does not exist; give the --out directory of a run")
    case = load_case(_require(path / "case.toml", "the resolved case"))
    if case.wavemaker.kind == "none":
        raise CaseError(f"{path}: the case has no wavemaker (wavemaker.kind = 'none'), so there is no wave "
                        f"period to analyse over; analyse a wave run")
    try:
        meta = json.loads(_read_text(_require(path / "gauges.json", "gauge positions")))
        elevation, velocity = list(meta["elevation"]), list(meta["velocity"])
        still, profile_x = float(meta["still_water_level_m"]), np.array(meta["profile_x_m"], dtype=float)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError):
        raise CaseError(f"{path / 'gauges.json'} is not a gauge description written by mpisph; rerun the "
                        f"case") from None
    if not elevation:
        raise CaseError(f"{path}: the run has no surface-elevation gauges; set gauges.elevation_sections "
                        f"or gauges.elevation_x in the case and rerun it")
    header, data = _read_table(_require(path / "gauges.csv", "gauge records"))
    if data.shape[0] < 2:
        raise CaseError(f"{path / 'gauges.csv'} holds fewer than two samples; let the run go further")
    series = dict(zip(header, data.T))
    missing = [f"eta {g['name']} [m]" for g in elevation if f"eta {g['name']} [m]" not in series]
    if missing:
        raise CaseError(f"{path / 'gauges.csv'} lacks the column '{missing[0]}' named in gauges.json; the "
                        f"files come from different runs, rerun the case")
    ptime, peta = np.empty(0), np.empty((0, profile_x.size))
    if profile_x.size and (path / "profile.csv").is_file():
        _, pdata = _read_table(path / "profile.csv")
        if pdata.shape[1] != profile_x.size + 1:
            raise CaseError(f"{path / 'profile.csv'} has {pdata.shape[1] - 1} points but gauges.json lists "
                            f"{profile_x.size}; the files come from different runs, rerun the case")
        ptime, peta = pdata[:, 0], pdata[:, 1:]
    return Run(path, case, still, elevation, velocity, data[:, 0], series, profile_x, ptime, peta)


def _as_run(run_dir) -> Run:
    return run_dir if isinstance(run_dir, Run) else load_run(run_dir)


# -- the flume and the front's arrival -----------------------------------------------------------
def bed_polyline(case) -> tuple[np.ndarray, np.ndarray]:
    """Bottom vertices from the paddle to the end wall, the last segment run on as geometry.build does."""
    g = case.geometry
    if not g.bottom_x or len(g.bottom_x) < 2:
        return np.array([0.0, g.length]), np.zeros(2)
    bx, bz = np.array(g.bottom_x), np.array(g.bottom_z)
    if bx[-1] < g.length:
        slope = (bz[-1] - bz[-2]) / (bx[-1] - bx[-2])
        bx, bz = np.append(bx, g.length), np.append(bz, bz[-1] + slope * (g.length - bx[-1]))
    return bx, bz


def still_water_depth(case, x) -> np.ndarray:
    bx, bz = bed_polyline(case)
    return case.geometry.water_depth - np.interp(x, bx, bz)


def front_arrival_time(case, x) -> np.ndarray:
    """t at which the full-height train reaches x: ramp + integral_0^x dx' / c_g(d(x')), linear theory.

    Midpoint rule on ARRIVAL_STEPS segments; c_g = (omega/2k)(1 + 2kd / sinh 2kd) at the local depth.
    Beyond the still-water shoreline the train never arrives (inf).
    """
    x = np.asarray(x, dtype=np.float64)
    wm, gravity = case.wavemaker, case.physics.gravity
    far = max(float(np.max(x, initial=0.0)), 1e-9)
    edges = np.linspace(0.0, far, ARRIVAL_STEPS + 1)
    depth = still_water_depth(case, 0.5 * (edges[1:] + edges[:-1]))
    slowness = np.array([1.0 / group_velocity(wm.period, d, gravity) if d > 0 else np.inf for d in depth])
    travel = np.concatenate([[0.0], np.cumsum(slowness * np.diff(edges))])
    return wm.ramp_periods * wm.period + np.interp(x, edges, travel)


def linear_shoaling_height(case, x, x_from: float, height_from: float) -> np.ndarray:
    """H along x (increasing) of a wave of height_from at x_from that shoals without loss by linear
    theory (H proportional to the shoaling coefficient at the local depth); NaN from the first x where
    it would have broken by McCowan's index, and on the dry beach."""
    x = np.asarray(x, dtype=np.float64)
    wm, gravity = case.wavemaker, case.physics.gravity
    depth = still_water_depth(case, x)
    start = shoaling_coefficient(wm.period, float(still_water_depth(case, x_from)), gravity)
    wet = depth > 0
    height = np.full(x.size, np.nan)
    height[wet] = [height_from * shoaling_coefficient(wm.period, d, gravity) / start for d in depth[wet]]
    broken = np.logical_or.accumulate(~wet | (height > MCCOWAN_INDEX * depth))
    return np.where(broken, np.nan, height)


# -- windows -------------------------------------------------------------------------------------
def _whole_periods(start: float, end: float, period: float) -> int:
    return max(0, math.floor((end - start) / period + 1e-9))


def steady_window(run: Run, x: float, window=None) -> Window:
    """Whole periods ending at the end of the record (or of the given window) for a gauge at x.

    Automatic: from SETTLE_PERIODS after the front's arrival; a gauge with less than one whole
    period left is not steady (periods = 0). Given (t0, t1): the whole periods back from t1.
    """
    period = run.period
    settled = float(front_arrival_time(run.case, x)) + SETTLE_PERIODS * period
    if window is None:
        end = run.record[1]
        n = _whole_periods(settled, end, period)
        return Window(end - n * period, end, n, n > 0, settled)
    t0, t1 = check_window(run, window)
    n = _whole_periods(t0, t1, period)
    return Window(t1 - n * period, t1, n, t1 - n * period >= settled - TIME_TOL, settled)


def check_window(run: Run, window) -> tuple[float, float]:
    t0, t1 = (float(v) for v in window)
    first, last = run.record
    if not t0 < t1:
        raise CaseError(f"--window {t0:g} {t1:g}: the start must come before the end")
    if t0 < first - TIME_TOL or t1 > last + TIME_TOL:
        raise CaseError(f"--window {t0:g} {t1:g} lies outside the record of {run.path} ({first:g} to "
                        f"{last:g} s); choose times within it")
    if _whole_periods(t0, t1, run.period) < 1:
        raise CaseError(f"--window {t0:g} {t1:g} is shorter than one wave period (T = {run.period:g} s); "
                        f"widen it")
    return t0, t1


# -- statistics of one signal --------------------------------------------------------------------
def window_weights(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """Integral over [start, end] of each sample's hat function.

    sum_i w_i y_i is then the exact integral of the piecewise-linear interpolant of y over the window
    (the trapezoid rule, cut at the window's ends): solver samples are not evenly spaced, since each
    falls at the end of the first time step past its nominal time.
    """
    a, b = np.clip(t[:-1], start, end), np.clip(t[1:], start, end)
    length = b - a
    frac = (0.5 * (a + b) - t[:-1]) / np.diff(t)
    w = np.zeros(t.size)
    w[:-1] += length * (1.0 - frac)
    w[1:] += length * frac
    return w


def moments(t: np.ndarray, eta: np.ndarray, window: Window) -> tuple[float, float, float]:
    """Time means over the window: mean, sigma = sqrt(<eta'^2>), Sk = <eta'^3> / sigma^3.

    Samples where the gauge was dry (NaN) are left out of the means.
    """
    w = window_weights(t, window.start, window.end)
    wet = np.isfinite(eta)
    w = np.where(wet, w, 0.0)
    if w.sum() <= 0.0:
        return math.nan, math.nan, math.nan
    y = np.where(wet, eta, 0.0)
    mean = float(np.sum(w * y) / w.sum())
    dev = np.where(wet, eta - mean, 0.0)
    sigma = math.sqrt(float(np.sum(w * dev**2) / w.sum()))
    skew = float(np.sum(w * dev**3) / w.sum()) / sigma**3 if sigma > 0 else math.nan
    return mean, sigma, skew


def zero_upcrossing_waves(t: np.ndarray, eta: np.ndarray, level: float, band: float):
    """Heights (crest minus trough) and periods of the waves between successive zero up-crossings.

    A crossing of `level` counts only once the signal has been below level - band since the last
    one; its time is interpolated linearly between the two samples around it.
    """
    wet = np.isfinite(eta)
    t, e = t[wet], eta[wet] - level
    crossings, armed = [], False
    for i in range(e.size - 1):
        armed = armed or e[i] < -band
        if armed and e[i] < 0.0 <= e[i + 1]:
            crossings.append((i + 1, t[i] - e[i] * (t[i + 1] - t[i]) / (e[i + 1] - e[i])))
            armed = False
    heights = [e[i:j].max() - e[i:j].min() for (i, _), (j, _) in itertools.pairwise(crossings)]
    periods = np.diff([tc for _, tc in crossings])
    return np.array(heights), np.array(periods)


def _inside(t: np.ndarray, window: Window) -> np.ndarray:
    return (t >= window.start - TIME_TOL) & (t <= window.end + TIME_TOL)


def signal_statistics(t: np.ndarray, eta: np.ndarray, window: Window) -> dict:
    """mean, std, skewness, height and period of one elevation record over a window (NaN if empty)."""
    nan = {"mean": math.nan, "std": math.nan, "skewness": math.nan, "height": math.nan,
           "period": math.nan}
    if window.periods < 1:
        return nan
    mean, sigma, skew = moments(t, eta, window)
    inside = _inside(t, window)
    heights, periods = zero_upcrossing_waves(t[inside], eta[inside], mean, HYSTERESIS * sigma)
    return {"mean": mean, "std": sigma, "skewness": skew,
            "height": float(heights.mean()) if heights.size else math.nan,
            "period": float(periods.mean()) if periods.size else math.nan}


# -- the public API ------------------------------------------------------------------------------
def gauge_statistics(run_dir, window=None) -> list[dict]:
    """One dict per elevation gauge: name, x, depth, window (t0, t1), periods, steady and the stats."""
    run = _as_run(run_dir)
    out = []
    for gauge in run.elevation:
        win = steady_window(run, gauge["x_m"], window)
        stats = signal_statistics(run.time, run.eta(gauge["name"]), win)
        out.append({"name": gauge["name"], "x": float(gauge["x_m"]),
                    "depth": float(gauge["still_water_depth_m"]), "window": (win.start, win.end),
                    "periods": win.periods, "steady": win.steady, "settled_at": win.settled_at, **stats})
    return out


def _crest_to_trough(eta: np.ndarray) -> np.ndarray:
    """max - min down each column, NaN (dry) samples ignored, NaN where a column is all dry."""
    wet = np.isfinite(eta)
    top = np.where(wet, eta, -np.inf).max(axis=0, initial=-np.inf)
    bottom = np.where(wet, eta, np.inf).min(axis=0, initial=np.inf)
    return np.where(wet.any(axis=0), top - bottom, np.nan)


def heights_per_period(t: np.ndarray, eta: np.ndarray, period: float, end: float, periods: int) -> np.ndarray:
    """Crest-to-trough height of each column of eta (samples down, places across) in each of the
    `periods` whole periods that end at `end`, earliest first: shape (periods, columns)."""
    out = np.full((periods, eta.shape[1]), np.nan)
    for j in range(periods):
        start = end - (periods - j) * period
        rows = (t >= start - TIME_TOL) & (t <= start + period + TIME_TOL)
        out[j] = _crest_to_trough(eta[rows])
    return out


def height_profile(run_dir, window=None):
    """(x, mean height, per-period heights) along the flume from profile.csv.

    Periods are whole periods counted back from the end of the record (or of the window) and shared
    by every x; per_period[j, i] is the crest-to-trough height at x[i] in period j (earliest first),
    NaN where the train is not yet steady at x[i] (automatic window). The mean is over the steady
    periods at each x; NaN where there are none.
    """
    run = _as_run(run_dir)
    if run.profile_x.size == 0 or run.profile_time.size < 2:
        raise CaseError(f"{run.path} has no surface profile (profile.csv); set gauges.profile_spacing > 0 "
                        f"in the case and rerun it")
    period, t = run.period, run.profile_time
    if window is None:
        first, end = float(t[0]), float(t[-1])
        settled = front_arrival_time(run.case, run.profile_x) + SETTLE_PERIODS * period
    else:
        first, end = check_window(run, window)
        settled = np.full(run.profile_x.size, -np.inf)
    n = _whole_periods(first, end, period)
    per_period = heights_per_period(t, run.profile_eta, period, end, n)
    starts = end - (n - np.arange(n)) * period
    per_period[starts[:, None] < settled[None, :] - TIME_TOL] = np.nan
    counted = np.isfinite(per_period).sum(axis=0)
    mean = np.where(counted > 0, np.nansum(per_period, axis=0) / np.maximum(counted, 1), np.nan)
    return run.profile_x.copy(), mean, per_period


def wave_height_at(run_dir, x: float, window=None) -> float:
    """Mean wave height at x, interpolated linearly between the profile points around it."""
    px, mean, _ = height_profile(run_dir, window)
    good = np.isfinite(mean)
    if not good.any():
        raise CaseError(f"no profile point of {Path(getattr(run_dir, 'path', run_dir))} has a steady wave "
                        f"train; run the case longer or give a window")
    px, mean = px[good], mean[good]
    if not px[0] <= x <= px[-1]:
        raise CaseError(f"x = {x:g} m is outside the steady part of the profile ({px[0]:g} to {px[-1]:g} m); "
                        f"choose x within it")
    return float(np.interp(x, px, mean))


def breaking_point(x: np.ndarray, mean_height: np.ndarray) -> tuple[float, float]:
    """(x, H) of the largest mean height: where a shoaling wave breaks; near the paddle if it only decays."""
    if not np.isfinite(mean_height).any():
        return math.nan, math.nan
    i = int(np.nanargmax(mean_height))
    return float(x[i]), float(mean_height[i])


def read_reference_profile(path) -> tuple[np.ndarray, np.ndarray]:
    """(x, mean height) of a reference CSV: '#' comments, a header x_m,H_..., one row per x."""
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"--reference {path} does not exist; give the path of a height-profile CSV")
    lines = [ln for ln in _read_text(path).splitlines() if ln.strip() and not ln.startswith("#")]
    header = lines[0].split(",") if lines else []
    heights = [i for i, name in enumerate(header) if name.startswith("H")]
    if not header or header[0] != "x_m" or not heights:
        raise CaseError(f"--reference {path} needs a header 'x_m,H_...' (x, then one height column per "
                        f"period); fix the file")
    try:
        data = np.array([ln.split(",") for ln in lines[1:]], dtype=np.float64)
    except ValueError:
        raise CaseError(f"--reference {path} holds a row that is not numbers; fix the file") from None
    return data[:, 0], data[:, heights].mean(axis=1)


# -- tables --------------------------------------------------------------------------------------
TABLE_COLUMNS = ("run", "gauge", "x_m", "still_water_depth_m", "window_start_s", "window_end_s", "periods",
                 "steady", "mean_m", "std_m", "skewness", "height_m", "period_s")


def _table_rows(results: dict) -> list[list]:
    rows = []
    for label, stats in results.items():
        for s in stats:
            rows.append([label, s["name"], s["x"], s["depth"], s["window"][0], s["window"][1], s["periods"],
                         "yes" if s["steady"] else "no", s["mean"], s["std"], s["skewness"], s["height"],
                         s["period"]])
    return rows


def write_csv_table(results: dict, path: Path) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TABLE_COLUMNS)
        for row in _table_rows(results):
            writer.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])


def _md_window(s: dict) -> str:
    if s["periods"] == 0:
        return (f"**not steady**: steady from t = {s['settled_at']:.2f} s + one period, the record ends at "
                f"{s['window'][1]:.2f} s")
    note = "" if s["steady"] else ", before the train is steady"
    return f"{s['window'][0]:.2f}-{s['window'][1]:.2f} s ({s['periods']} periods{note})"


def markdown_table(results: dict, breaking: dict) -> str:
    lines = ["# Gauge statistics", "",
             ("Over whole wave periods once the wave train is steady at each gauge (docs/analysis.md). "
              "sigma: standard deviation of the elevation; Sk = <eta'^3>/sigma^3; H, T: mean zero "
              "up-crossing height and period."), ""]
    for label, stats in results.items():
        lines += [f"## {label}", "",
                  "| gauge | x (m) | depth (m) | window | mean (m) | sigma (m) | Sk | H (m) | T (s) |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for s in stats:
            if s["periods"] == 0:
                values = ["n/a"] * 5
            else:
                values = [_fmt(s["mean"], 4), _fmt(s["std"], 4), _fmt(s["skewness"], 3), _fmt(s["height"], 4),
                          _fmt(s["period"], 3)]
            lines.append(f"| {s['name']} | {s['x']:.2f} | {s['depth']:.3f} | {_md_window(s)} | "
                         + " | ".join(values) + " |")
        if label in breaking:
            xb, hb = breaking[label]
            lines += ["", (f"Largest mean wave height along the flume: {_fmt(hb, 4)} m at x = {_fmt(xb, 2)} "
                           "m (the breaking point if the wave shoals and breaks; near the paddle if it only "
                           "decays).")]
        lines.append("")
    return "\n".join(lines)


def _fmt(v: float, digits: int) -> str:
    if not math.isfinite(v):
        return "n/a"
    text = f"{v:.{digits}f}"
    return text.lstrip("-") if float(text) == 0.0 else text  # no "-0.000" for a tiny negative


# -- figures -------------------------------------------------------------------------------------
def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise CaseError("matplotlib is needed for the figures; install it (pip install mpisph[vis])") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _slug(name: str) -> str:
    return re.sub(r"[^0-9A-Za-z.]+", "_", name).strip("_")


def plot_timeseries(runs: list[Run], labels: list[str], name: str, window, path: Path) -> None:
    """Elevation, u and w at one gauge over the last SHOWN_PERIODS periods, runs overlaid (Figs. 3, 4)."""
    plt = _pyplot()
    end = min(float(window[1]) if window else r.record[1] for r in runs)
    start = end - SHOWN_PERIODS * runs[0].period
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    quantities = ((f"eta {name} [m]", "surface elevation (m)"), (f"u {name} [m/s]", "u (m/s)"),
                  (f"w {name} [m/s]", "w (m/s)"))
    for ax, (column, ylabel) in zip(axes, quantities):
        for run, label in zip(runs, labels):
            if column in run.series:
                shown = (run.time >= start) & (run.time <= end)
                ax.plot(run.time[shown], run.series[column][shown], lw=1.2, label=label)
        ax.set_ylabel(ylabel)
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{name}: elevation, and velocity {_velocity_height(runs[0]):g} m above the bottom")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _velocity_height(run: Run) -> float:
    return run.case.gauges.velocity_above_bottom


def _section_gauges(stats: list[dict]) -> list[dict]:
    """The gauges at numbered sections (the paper's Figs. 5 and 6); all of them if none is."""
    sections = [s for s in stats if s["name"].startswith("section ")]
    return sorted(sections or stats, key=lambda s: s["x"])


def plot_section_statistic(results: dict, key: str, ylabel: str, path: Path) -> None:
    """One statistic per section, runs overlaid, sections from the paddle (left) to the shore."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ticks = {}
    for label, stats in results.items():
        chosen = _section_gauges(stats)
        ax.plot([s["x"] for s in chosen], [s[key] for s in chosen], "o-", label=label)
        ticks.update({round(s["x"], 3): s["name"].removeprefix("section ") for s in chosen})
    ax.set_xticks(list(ticks), list(ticks.values()))
    ax.set_xlabel("section (numbered down towards the shore; spaced by distance from the paddle)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_height_profile(runs: list[Run], profiles: list, labels: list[str], reference, path: Path) -> None:
    """Wave height along the flume (mean and per period) above the still-water depth (damping,
    shoaling and breaking at a glance), with the largest height marked."""
    plt = _pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                     gridspec_kw={"height_ratios": (2.2, 1)})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (profile, label) in enumerate(zip(profiles, labels)):
        _draw_heights(top, *profile, label, colours[k % len(colours)])
    _draw_linear_shoaling(top, runs[0], profiles[0], labels[0])
    if reference is not None:
        rx, rh, rlabel = reference
        top.plot(rx, rh, "k--", lw=1.4, label=f"{rlabel} (mean)")
    top.set_ylabel("wave height H (m)")
    top.set_title("Wave height along the flume: crest to trough per period (faint) and its mean.\n"
                  "Marked: the largest mean height, the breaking point when the wave shoals and breaks "
                  "(near the paddle if it only decays)", fontsize=9)
    top.grid(alpha=0.3)
    top.legend(fontsize=8, loc="lower left")
    _draw_depth(bottom, runs[0])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _draw_heights(ax, x, mean, per_period, label, colour) -> None:
    for row in per_period:
        ax.plot(x, row, color=colour, lw=0.6, alpha=0.3)
    ax.plot(x, mean, color=colour, lw=1.8, label=f"{label}: mean of the steady periods")
    xb, hb = breaking_point(x, mean)
    if math.isfinite(xb):
        ax.plot([xb], [hb], "v", color=colour, ms=8, label=f"{label}: largest mean H = {hb:.3f} m at x = "
                                                           f"{xb:.2f} m")
        ax.axvline(xb, color=colour, ls=":", lw=1.0)


def _draw_linear_shoaling(ax, run: Run, profile, label: str) -> None:
    """What the first run's wave at the toe of the slope would become without loss, up to McCowan's
    breaking point: the yardstick for SPH's damping on the slope. Nothing on a flat flume."""
    x, mean, _ = profile
    depth = still_water_depth(run.case, x)
    wet = depth > 0
    deepest = np.flatnonzero(np.isfinite(mean) & (depth >= depth.max() - 1e-9))
    if deepest.size == 0 or not wet.any() or depth[wet].min() >= depth.max() - 1e-9:
        return
    toe = deepest[-1]
    shoreward = x[toe:]
    ax.plot(shoreward, linear_shoaling_height(run.case, shoreward, x[toe], mean[toe]), color="0.35",
            ls="-.", lw=1.1, label=f"linear shoaling of {label}'s H at the toe of the slope, to McCowan's "
                                   f"H = {MCCOWAN_INDEX:g} d")


def _draw_depth(ax, run: Run) -> None:
    """Still-water depth from the paddle to the shoreline, growing downwards like the bed; gauges marked."""
    xs = np.linspace(0.0, run.case.geometry.length, 600)
    depth = still_water_depth(run.case, xs)
    wet = depth > 0
    ax.fill_between(xs[wet], depth[wet], 0.0, color="tab:blue", alpha=0.25)
    ax.plot(xs[wet], depth[wet], color="0.3", lw=1.2)
    ax.set_ylim(1.05 * depth.max(), -0.12 * depth.max())
    for g in run.elevation:
        ax.axvline(g["x_m"], color="0.6", lw=0.6)
        ax.text(g["x_m"], -0.06 * depth.max(), g["name"].removeprefix("section "), fontsize=7, ha="center")
    ax.set_ylabel("still-water depth (m)")
    ax.set_xlabel("x from the paddle (m)")
    ax.set_xlim(0.0, xs[wet][-1] if wet.any() else run.case.geometry.length)


# -- command line --------------------------------------------------------------------------------
def make_parser() -> argparse.ArgumentParser:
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


def _out_dir(args) -> Path:
    out = Path(args.out) if args.out else (Path(args.runs[0]) / "analysis" if len(args.runs) == 1
                                           else Path("analysis"))
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CaseError(f"cannot create the output directory {out} ({exc.strerror}); choose another --out")
    return out


def analyse(args) -> tuple[list[Path], dict]:
    """Everything the command writes; returns the paths written and the statistics by run label."""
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
            written.append(out / f"timeseries_{_slug(name)}.png")
            plot_timeseries(runs, labels, name, window, written[-1])
    written += [out / "std.png", out / "skewness.png"]
    plot_section_statistic(results, "std", "standard deviation of elevation (m)", written[-2])
    plot_section_statistic(results, "skewness", "skewness of elevation", written[-1])
    if profiled:
        written.append(out / "height_profile.png")
        plot_height_profile([r for r, _ in profiled], profiles, [lb for _, lb in profiled], reference,
                            written[-1])
    return written, results


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    try:
        written, results = analyse(args)
    except CaseError as exc:
        return report(exc)
    for path in written:
        print(f"mpisph.analysis: wrote {path}")
    for label, stats in results.items():
        late = [s["name"] for s in stats if s["periods"] == 0]
        if late:
            print(f"mpisph.analysis: note: {label}: no whole steady period at {', '.join(late)}; run the case "
                  f"longer or give --window")
    return 0


if __name__ == "__main__":
    sys.exit(main())
