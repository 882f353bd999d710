"""The measured sea against the paddle's linear target, component by component.

An irregular paddle motion (wavemaker.kind = "irregular", mpisph.wavemaker.motion.HarmonicMotion) is
a sum of components at whole multiples of df, so it repeats after 1/df. Over one whole repeat period
every component completes a whole number m_j of cycles, and the discrete Fourier transform of a
record sampled uniformly over that period holds component j in bin m_j alone: no leakage, no window,
no segment averaging. At a gauge at x the ratio of the record's coefficient to the target's,

    T_j(x) = E_j(x) / Eta_j(x),   Eta_j the linear elevation the paddle aims at (progressive wave and
                                  evanescent near field, HarmonicMotion.elevation),

is what paddle, flume and scheme together make of the component: |T_j| the amplitude against
Biesel's theory, arg T_j the phase it has gathered. With gauges at several x the two parts separate.
Near the paddle |T_j| is the generation; beyond it the decay of |T_j| along x is the flume's spatial
damping, mu = -d ln|T| / dx (1/m; the wave's amplitude falls as exp(-mu x)), and a phase that grows
along x is a phase speed error, d arg T / dx = k - k_sph. Bands of components are summarised by
their energy: |T|_band = sqrt(sum |E_j|^2 / sum |Eta_j|^2) and the phase of sum T_j |Eta_j|^2.

The record must cover [start, start + 1/df] after the ramp; components still on their way to a far
gauge at start (a short wave in deep water travels at g / (4 pi f), 0.52 m/s at 1.5 Hz) lower that
gauge's ratio by the share of the period they miss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError
from .spectra import uniform_record


@dataclass(frozen=True)
class ComponentTransfer:
    """The record's coefficients against the target's at one gauge, one entry per component."""

    f: np.ndarray  # Hz
    measured: np.ndarray  # complex amplitude of the record, m
    target: np.ndarray  # complex amplitude of the linear target, m

    @property
    def ratio(self) -> np.ndarray:
        return self.measured / self.target


def repeat_samples(repeat_period: float, rate: float) -> int:
    """Samples in one repeat period at rate; CaseError unless that is a whole number."""
    samples = repeat_period * rate
    if not abs(samples - round(samples)) < 1e-6 * samples:
        raise CaseError(f"the paddle's repeat period ({repeat_period:g} s) is not a whole number of samples at "
                        f"gauges.sample_rate = {rate:g} Hz; choose a sample rate that divides it")
    return int(round(samples))


def component_transfer(t: np.ndarray, eta: np.ndarray, motion, x: float, start: float, rate: float
                       ) -> ComponentTransfer:
    """T_j at the gauge at x from its record (t, eta) over [start, start + motion.repeat_period)."""
    samples = repeat_samples(motion.repeat_period, rate)
    end = start + motion.repeat_period
    if start < motion.ramp_time - 1e-9 or t[0] > start + 1e-9 or t[-1] < end - 0.5 / rate:
        raise CaseError(f"the transfer needs the record from {start:g} to {end:g} s, after the ramp "
                        f"({motion.ramp_time:g} s); the record holds {t[0]:g} to {t[-1]:g} s, so run the case to "
                        f"run.t_end = {math.ceil(end):g} s at least")
    record = uniform_record(t, eta, start, end, rate)[:samples]
    grid = math.ceil(start * rate - 1e-6) / rate + np.arange(samples) / rate
    target = np.array([motion.elevation(time, x) for time in grid])
    cycles = np.rint(motion.omega * motion.repeat_period / (2.0 * math.pi)).astype(np.int64)
    if cycles.max() >= samples // 2:
        raise CaseError(f"components above the Nyquist frequency of gauges.sample_rate = {rate:g} Hz; raise "
                        f"the sample rate")
    # a cosine of amplitude a on bin m is a N / 2 there; the record's mean (its offset) sits on bin 0
    scale = 2.0 / samples
    return ComponentTransfer(motion.omega / (2.0 * math.pi), np.fft.rfft(record)[cycles] * scale,
                             np.fft.rfft(target)[cycles] * scale)


def band_transfer(transfer: ComponentTransfer, bands) -> list[dict]:
    """Each band [f0, f1) of consecutive edges: its components, |T|_band and its energy-weighted phase."""
    rows = []
    for f0, f1 in zip(bands[:-1], bands[1:]):
        inside = (transfer.f >= f0) & (transfer.f < f1)
        target_energy = float(np.sum(np.abs(transfer.target[inside]) ** 2))
        if not inside.any() or target_energy == 0.0:
            rows.append({"f0": f0, "f1": f1, "components": int(inside.sum()), "amplitude": math.nan,
                         "phase": math.nan})
            continue
        amplitude = math.sqrt(float(np.sum(np.abs(transfer.measured[inside]) ** 2)) / target_energy)
        weighted = np.sum(transfer.ratio[inside] * np.abs(transfer.target[inside]) ** 2)
        rows.append({"f0": f0, "f1": f1, "components": int(inside.sum()), "amplitude": amplitude,
                     "phase": float(np.angle(weighted))})
    return rows


def spatial_damping(x, amplitude) -> tuple[float, float]:
    """(mu, its standard error), 1/m: the least-squares slope of -ln|T| over the gauges' x (at least
    two; the error from the scatter about the line, NaN with two gauges)."""
    x = np.asarray(x, dtype=np.float64)
    amplitude = np.asarray(amplitude, dtype=np.float64)
    if x.size < 2:
        raise ValueError("the damping rate needs two gauges or more")
    log_amplitude = np.log(amplitude)
    slope, intercept = np.polyfit(x, log_amplitude, 1)
    if x.size == 2:
        return float(-slope), math.nan
    residual = log_amplitude - (slope * x + intercept)
    error = math.sqrt(float(residual @ residual) / (x.size - 2) / float(np.sum((x - x.mean()) ** 2)))
    return float(-slope), error
