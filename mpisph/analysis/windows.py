"""The window of whole wave periods a gauge is analysed over, once the wave train is steady there.

The window is estimated from linear theory: the full-height train reaches x at the end of the paddle
ramp plus integral_0^x dx' / c_g(d(x')) (theory.front_arrival_time); statistics use the whole
periods from SETTLE_PERIODS after that to the end of the record (or of a given window).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import CaseError
from .run import Run, elevation_gauges
from .theory import flat_depth, front_arrival_time

# The front of a linear wave train spreads as it travels (its leading waves are dispersive and
# smaller); two periods after the estimated arrival of the full-height train it has passed.
SETTLE_PERIODS = 2.0
TIME_TOL = 1e-6  # s: sample times are written with 6 decimals


@dataclass(frozen=True)
class Window:
    """Whole wave periods [start, end] used at one gauge; steady is False before the train settles."""

    start: float
    end: float
    periods: int
    steady: bool
    settled_at: float  # estimated time from which the train is steady at this gauge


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


def _inside(t: np.ndarray, window: Window) -> np.ndarray:
    return (t >= window.start - TIME_TOL) & (t <= window.end + TIME_TOL)


def steady_flat_gauges(run: Run, names, flag: str, window=None):
    """(gauges, x, depth, window) of named elevation gauges analysed together: their gauges.json
    entries, positions, the depth of the flat stretch they stand on, and the steady window of the one
    farthest from the paddle (the last to settle), shared by all. CaseError naming the flag if a gauge
    is unknown, off the flat stretch, or the train is steady there only after the record ends."""
    gauges = elevation_gauges(run, list(names), flag)
    x = np.array([g["x_m"] for g in gauges], dtype=np.float64)
    depth = flat_depth(run.case, x, flag)
    win = steady_window(run, float(x.max()), window)
    if win.periods < 1:
        raise CaseError(f"{flag}: the wave train is steady at these gauges only from t = "
                        f"{win.settled_at:.2f} s, after the record ends; run the case longer or give "
                        f"--window")
    return gauges, x, depth, win
