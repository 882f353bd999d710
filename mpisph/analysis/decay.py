"""The decay rate of a regular wave along the flat part of a flume, from its first harmonic, with the
wave that the beach sends back fitted beside it.

A straight line through the log of the crest-to-trough heights H(x) mixes two things into the
decay. H carries the second harmonic, and a first-order piston sheds a free second harmonic that
beats against the bound one along the flume (harmonics.py): on the seed paper's flume the second
harmonic swings between 0.003 and 0.011 m every 4 m under a 0.056 m first harmonic, which moves the
line's slope by up to 0.01 1/m from one 4 s window to the next of the same run. And the incident wave and the one reflected
from the beach make a partial standing wave whose height swings with x over half a wavelength, by
2 |R / A| of itself. Here the complex first-harmonic amplitude a(x) at each point (over whole
periods, harmonics.harmonic_amplitudes) is fitted in least squares by an incident wave that damps
as it travels shoreward and a reflected one that damps as it travels back:

    a(x) = A exp(-(i k + delta) (x - x0)) + R exp((i k + delta) (x - x0)),

A and R complex (linear least squares for each k and delta), k and delta the pair of least residual
(a grid around linear theory's k, refined twice). Both waves lose the same share per metre
travelled. delta is then the incident wave's amplitude decay rate (1/m), k the SPH wave's own
wavenumber (k / k_linear - 1 is its phase-speed error, with the sign reversed) and |R / A| the
reflection seen on the flat part.
"""

from __future__ import annotations

import numpy as np

from ..errors import CaseError
from ..wavemaker.linear import wavenumber
from .harmonics import harmonic_amplitudes
from .run import as_run
from .theory import flat_depth
from .windows import steady_window

DECAY_RANGE = (-0.05, 0.15)  # 1/m: the grid's span; a fit on an edge is refused
WAVENUMBER_RANGE = (0.85, 1.15)  # times linear theory's


def _residuals(x, a, k, delta):
    """Least-squares residual (sum |.|^2) of the two-wave model for every (k, delta) of the grids."""
    phase = (1j * k[:, None, None] + delta[None, :, None]) * x[None, None, :]
    incident = np.exp(-phase)
    reflected = np.exp(phase)
    # normal equations of the 2 x 2 complex system, one per grid point
    g11 = np.sum(np.abs(incident) ** 2, axis=-1)
    g22 = np.sum(np.abs(reflected) ** 2, axis=-1)
    g12 = np.sum(np.conj(incident) * reflected, axis=-1)
    b1 = np.sum(np.conj(incident) * a, axis=-1)
    b2 = np.sum(np.conj(reflected) * a, axis=-1)
    det = g11 * g22 - np.abs(g12) ** 2
    amp_a = (g22 * b1 - g12 * b2) / det
    amp_r = (g11 * b2 - np.conj(g12) * b1) / det
    fitted = amp_a[..., None] * incident + amp_r[..., None] * reflected
    return np.sum(np.abs(a - fitted) ** 2, axis=-1), amp_a, amp_r


def fit_incident_and_reflected(x, amplitudes, k_linear: float) -> dict:
    """delta (1/m), k (rad/m) and the complex A, R at x0 = x[0] of the two-wave model (module doc)
    fitted to the complex amplitudes at x (m); CaseError if the best fit sits on the grid's edge."""
    x = np.asarray(x, dtype=np.float64)
    a = np.asarray(amplitudes, dtype=np.complex128)
    x0 = float(x[0])
    xs = x - x0
    k_grid = k_linear * np.linspace(*WAVENUMBER_RANGE, 121)
    d_grid = np.linspace(*DECAY_RANGE, 201)
    for refinement in range(3):
        residual, amp_a, amp_r = _residuals(xs, a, k_grid, d_grid)
        i, j = np.unravel_index(np.argmin(residual), residual.shape)
        dk, dd = k_grid[1] - k_grid[0], d_grid[1] - d_grid[0]
        k_best, d_best = k_grid[i], d_grid[j]
        if i in (0, k_grid.size - 1) or j in (0, d_grid.size - 1):
            if refinement == 0:  # on the widest grid's edge: the model does not describe the wave
                raise CaseError(f"the two-wave fit on the flat part (x = {x.min():g} to {x.max():g} m) "
                                f"finds no decay in {DECAY_RANGE} 1/m and wavenumber within "
                                f"{WAVENUMBER_RANGE} of linear theory's: is the wave regular and steady there?")
        k_grid = np.linspace(k_best - 2 * dk, k_best + 2 * dk, 41)
        d_grid = np.linspace(d_best - 2 * dd, d_best + 2 * dd, 41)
    total = float(np.sum(np.abs(a) ** 2))
    return {"decay_per_m": float(d_best), "k": float(k_best), "k_linear": float(k_linear),
            "incident": complex(amp_a[i, j]), "reflected": complex(amp_r[i, j]), "x0": x0,
            "reflection_ratio": float(abs(amp_r[i, j]) / abs(amp_a[i, j])),
            "relative_residual": float(np.sqrt(residual[i, j] / total))}


def flat_part_decay(run, x_from: float, x_to: float, window) -> dict:
    """fit_incident_and_reflected on the first harmonic of the surface profile (profile.csv) at the
    profile points from x_from to x_to (m), over the whole periods of window (s); run a Run or its
    directory."""
    run = as_run(run)
    x = run.profile_x
    chosen = (x >= x_from - 1e-9) & (x <= x_to + 1e-9)
    if chosen.sum() < 4:
        raise CaseError(f"{run.path}: fewer than four profile points between x = {x_from:g} and {x_to:g} m; "
                        f"set gauges.profile_spacing smaller and rerun the case")
    win = steady_window(run, x_to, window)
    if win.periods < 1:
        raise CaseError(f"{run.path}: the wave train is steady at x = {x_to:g} m only from "
                        f"t = {win.settled_at:.2f} s, after the record ends; run the case longer or give --window")
    start, end = win.start, win.end
    amplitudes = np.array([harmonic_amplitudes(run.profile_time, run.profile_eta[:, c], run.period, start, end,
                                               orders=(1,))[0] for c in np.flatnonzero(chosen)])
    if not np.isfinite(amplitudes).all():
        raise CaseError(f"{run.path}: the surface is dry at some profile point between x = {x_from:g} and "
                        f"{x_to:g} m over {start:g}-{end:g} s; choose points on the flat part")
    depth = flat_depth(run.case, x[chosen], f"the flat part's decay between x = {x_from:g} and {x_to:g} m")
    k_linear = wavenumber(run.period, depth, run.case.physics.gravity)
    return {**fit_incident_and_reflected(x[chosen], amplitudes, k_linear), "window": (start, end)}
