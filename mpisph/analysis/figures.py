"""The seed paper's figures from runs: time series at two sections (its Figs. 3 and 4), sigma and
skewness per section (Figs. 5 and 6), and the wave height along the flume over the bed."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..geometry.domain import still_water_depth
from .profile import breaking_point
from .run import Run
from .theory import MCCOWAN_INDEX, linear_shoaling_height, nonlinear_shoaling_height

SHOWN_PERIODS = 3  # periods shown in the time-series figures


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise CaseError("matplotlib is needed for the figures; install it (pip install mpisph[vis])") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def slug(name: str) -> str:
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
    """What the first run's wave at the toe of the slope would become without loss, by linear theory and
    by Shuto's nonlinear shoaling, up to McCowan's breaking point: the yardsticks for SPH's damping on
    the slope. Nothing on a flat flume."""
    x, mean, _ = profile
    depth = still_water_depth(run.case.geometry, x)
    wet = depth > 0
    deepest = np.flatnonzero(np.isfinite(mean) & (depth >= depth.max() - 1e-9))
    if deepest.size == 0 or not wet.any() or depth[wet].min() >= depth.max() - 1e-9:
        return
    toe = deepest[-1]
    shoreward = x[toe:]
    ax.plot(shoreward, linear_shoaling_height(run.case, shoreward, x[toe], mean[toe]), color="0.35",
            ls="-.", lw=1.1, label=f"linear shoaling of {label}'s H at the toe of the slope, to McCowan's "
                                   f"H = {MCCOWAN_INDEX:g} d")
    ax.plot(shoreward, nonlinear_shoaling_height(run.case, shoreward, x[toe], mean[toe]), color="0.35",
            ls=":", lw=1.3, label="nonlinear (Shuto 1974) shoaling of the same H")


def _draw_depth(ax, run: Run) -> None:
    """Still-water depth from the paddle to the shoreline, growing downwards like the bed; gauges marked."""
    xs = np.linspace(0.0, run.case.geometry.length, 600)
    depth = still_water_depth(run.case.geometry, xs)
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
