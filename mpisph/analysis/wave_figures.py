"""Figures of the irregular-wave analysis: a gauge's spectrum (with its 95% confidence band and the
case's target), its wave-height distribution against Rayleigh's, and incident and reflected spectra."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .figures import _pyplot
from .spectra import Spectrum, confidence_interval
from .wave_by_wave import empirical_exceedance, rayleigh_exceedance

SHOWN_PEAK_FREQUENCIES = 4.0  # spectra are drawn from 0 to this many peak frequencies


def _frequency_limit(f: np.ndarray, density: np.ndarray) -> float:
    finite = np.isfinite(density) & (f > 0)
    if not finite.any():
        return float(f[-1])
    return min(float(f[-1]), SHOWN_PEAK_FREQUENCIES * float(f[finite][np.argmax(density[finite])]))


def _finish(plt, fig, ax, path: Path, which: str = "major") -> None:
    """Grid, legend, layout; written to path and closed."""
    ax.grid(alpha=0.3, which=which)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_spectrum(spec: Spectrum, stats: dict, target, name: str, path: Path) -> None:
    """S(f) at one gauge, its 95% band (Welch's dof) shaded, the target dashed when there is one."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    lower, upper = confidence_interval(spec.density, spec.dof)
    ax.fill_between(spec.f, lower, upper, color="tab:blue", alpha=0.2,
                    label=f"95% interval ({spec.dof:.0f} degrees of freedom)")
    ax.plot(spec.f, spec.density, color="tab:blue", lw=1.4, label="measured (Welch)")
    if target is not None:
        ax.plot(spec.f, target, "k--", lw=1.2, label="target spectrum of the case")
    ax.set_xlim(0.0, _frequency_limit(spec.f, spec.density))
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel("S (m$^2$/Hz)")
    ax.set_title(f"{name}: Hm0 = {stats['hm0']:.4f} m, Tp = {stats['tp']:.3f} s, Tm01 = {stats['tm01']:.3f} "
                 f"s, Tm02 = {stats['tm02']:.3f} s\n{spec.segments} segments of {spec.segment_duration:g} s, "
                 f"df = {spec.resolution:.4g} Hz", fontsize=9)
    _finish(plt, fig, ax, path)


def plot_height_distribution(heights: np.ndarray, hrms: float, hm0: float, name: str, crossing: str,
                             path: Path) -> None:
    """P(H > h) of the record's waves (points) on a log scale, against Rayleigh by the record's Hrms
    and by Hm0 / sqrt 2 (the narrow-band limit); h is scaled by Hrms."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    if heights.size and math.isfinite(hrms) and hrms > 0:
        ordered, exceedance = empirical_exceedance(heights)
        h = np.linspace(0.0, 1.1 * ordered[0], 200)
        ax.semilogy(ordered / hrms, exceedance, "o", ms=3.5,
                    label=f"{heights.size} zero {crossing}-crossing waves")
        ax.semilogy(h / hrms, rayleigh_exceedance(h, hrms), "k-", lw=1.2,
                    label="Rayleigh, exp(-(h/Hrms)$^2$), Hrms of the waves")
        if math.isfinite(hm0) and hm0 > 0:
            ax.semilogy(h / hrms, rayleigh_exceedance(h, hm0 / math.sqrt(2.0)), "k--", lw=1.0,
                        label="Rayleigh by the spectrum, exp(-2 (h/Hm0)$^2$)")
        ax.set_ylim(0.5 / (heights.size + 1), 1.0)
    ax.set_xlabel("h / Hrms")
    ax.set_ylabel("P(H > h)")
    ax.set_title(f"{name}: wave heights against Rayleigh's distribution", fontsize=9)
    _finish(plt, fig, ax, path, which="both")


def plot_reflection(result: dict, path: Path) -> None:
    """Incident and reflected spectra, the band of Kr shaded."""
    plt = _pyplot()
    spectra = result["spectra"]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.axvspan(*result["band"], color="0.9", label="band of Kr")
    ax.plot(spectra.f, spectra.incident, lw=1.4, label=f"incident, Hm0 = {result['hm0_incident']:.4f} m")
    ax.plot(spectra.f, spectra.reflected, lw=1.4, label=f"reflected, Hm0 = {result['hm0_reflected']:.4f} m")
    ax.set_xlim(0.0, _frequency_limit(spectra.f, spectra.incident))
    ax.set_xlabel("f (Hz)")
    ax.set_ylabel("S (m$^2$/Hz)")
    f0, f1 = result["band"]
    ax.set_title(f"Incident and reflected spectra (Mansard & Funke): Kr = {result['kr']:.3f} over {f0:.3g}-"
                 f"{f1:.3g} Hz\nfrom {', '.join(result['gauges'])}; {spectra.dof:.0f} degrees of freedom; "
                 f"gaps: inseparable", fontsize=9)
    _finish(plt, fig, ax, path)
