"""Every key a case file may hold, declared once: its type, unit, default and valid range.

Loading and validation (config/case.py), the resolved case written to each run directory
(config/toml.py) and the reference in docs/case-reference.md (config/reference.py) all come from
this table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

KERNELS = ("cubic_spline", "wendland_c2", "quintic_spline", "gaussian")
INTEGRATORS = ("predictor_corrector", "symplectic", "verlet")
GEOMETRIES = ("tank", "dam_break", "flume")
WAVEMAKERS = ("none", "piston", "irregular", "focused")
SPECTRA = ("jonswap", "pierson_moskowitz")  # as mpisph.wavemaker.spectra.SPECTRA
SECOND_ORDER_THEORIES = ("schaffer", "madsen")  # as mpisph.wavemaker.second_order.THEORIES
# More particles than this is a typo in dx or length, not a run this code can hold in memory.
MAX_PARTICLES = 50_000_000
NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.")


@dataclass(frozen=True)
class Key:
    """One case-file key: its type, unit, default and valid range."""

    type: type
    default: Any
    unit: str
    doc: str
    low: float | None = None  # inclusive unless low_open
    high: float | None = None
    low_open: bool = False
    choices: tuple[str, ...] | None = None
    item: type | None = None  # element type of a list


def _k(type_, default, unit, doc, **kw):
    return Key(type_, default, unit, doc, **kw)


SCHEMA: dict[str, dict[str, Key]] = {
    "case": {
        "name": _k(str, "case", "", "Name of the case; the default output directory is runs/<name>."),
        "description": _k(str, "", "", "Free text."),
    },
    "geometry": {
        "kind": _k(str, "tank", "", "What to build: a still tank, a dam break or a wave flume.",
                   choices=GEOMETRIES),
        "length": _k(float, 1.0, "m", "Inner length of the tank or flume (paddle rest position to end wall).",
                     low=0.0, low_open=True, high=1000.0),
        "height": _k(float, 1.0, "m", "Height of the side walls above z = 0.", low=0.0, low_open=True,
                     high=100.0),
        "water_depth": _k(float, 0.5, "m", "Still-water depth over the flat bottom (tank and flume).",
                          low=0.0, low_open=True, high=100.0),
        "column_width": _k(float, 0.5, "m", "Dam break: width of the water column at the left wall.",
                           low=0.0, low_open=True, high=1000.0),
        "column_height": _k(float, 0.5, "m", "Dam break: height of the water column.", low=0.0,
                            low_open=True, high=100.0),
        "bottom_x": _k(list, [], "m", "Flume bottom polyline, x of its vertices (first 0, increasing); "
                       "empty for a flat bottom.", item=float),
        "bottom_z": _k(list, [], "m", "Flume bottom polyline, z of its vertices (same count as bottom_x).",
                       item=float),
        "boundary_layers": _k(int, 2, "", "Layers of dynamic boundary particles in every wall, bottom and "
                              "paddle, dx/2 apart and staggered by dx/2 along the wall; 2 is SPHysics' "
                              "choice, more fill the kernel support behind the wall.", low=2, high=12),
    },
    "particles": {
        "dx": _k(float, 0.02, "m", "Initial particle spacing (dx = dz).", low=0.0, low_open=True, high=10.0),
        "h": _k(float, 0.0, "m", "Smoothing length; 0 means h_over_dx * dx.", low=0.0, high=10.0),
        "h_over_dx": _k(float, 1.3, "", "Smoothing length over spacing when h is 0.", low=0.5, high=4.0),
        "kernel": _k(str, "cubic_spline", "", "Smoothing kernel.", choices=KERNELS),
    },
    "physics": {
        "rho0": _k(float, 1000.0, "kg/m^3", "Reference density.", low=1.0, high=1e5),
        "gravity": _k(float, 9.81, "m/s^2", "Gravitational acceleration (pointing down).", low=0.0, high=100.0),
        "gamma": _k(float, 7.0, "", "Tait exponent.", low=1.0, high=10.0),
        "coefsound": _k(float, 10.0, "", "c0 = coefsound * sqrt(g * water depth) when c0 is 0.", low=1.0,
                        high=1000.0),
        "c0": _k(float, 0.0, "m/s", "Reference speed of sound; 0 means from coefsound.", low=0.0, high=1e5),
        "alpha": _k(float, 0.055, "", "Monaghan artificial viscosity between fluid particles.", low=0.0,
                    high=10.0),
        "boundary_viscosity_factor": _k(float, 1.0, "", "Artificial viscosity between fluid and boundary "
                                        "particles, as a multiple of alpha (DualSPHysics' ViscoBoundFactor).",
                                        low=0.0, high=100.0),
        "xsph": _k(float, 0.0, "", "XSPH velocity correction epsilon (0 = off; SPHysics uses 0.5).", low=0.0,
                   high=1.0),
        "delta": _k(float, 0.0, "", "delta-SPH density diffusion coefficient (0 = off; 0.1 typical).",
                    low=0.0, high=1.0),
        "shifting": _k(float, 0.0, "", "Particle shifting coefficient A: each step a fluid particle moves by "
                       "-A h |v| dt grad C (Lind et al. 2012, Skillen et al. 2013; DualSPHysics' ShiftCoef = -A, "
                       "2 typical; 0 = off). Particles with a boundary neighbour are not shifted.", low=0.0,
                       high=100.0),
        "shifting_surface_threshold": _k(float, 1.5, "", "div r below which a fluid particle counts as free "
                                         "surface and is not shifted (DualSPHysics' ShiftTFS; 2 inside the "
                                         "fluid in 2D).", low=0.0, high=2.0),
        "shepard_interval": _k(int, 30, "steps", "Shepard density filter every N steps (0 = off).", low=0,
                               high=100000),
        "density_band": _k(float, 0.3, "", "Stop the run if a density leaves rho0*(1 +- band).", low=0.0,
                           low_open=True, high=10.0),
        "out_of_band": _k(str, "stop", "", "A fluid particle whose density leaves the band stops the run "
                          "(stop), or is removed and counted against run.max_lost_fraction (remove: "
                          "DualSPHysics' RhopOut); a boundary particle always stops it.",
                          choices=("stop", "remove")),
        "riemann": _k(bool, False, "", "Between fluid particles, the Riemann-solver WCSPH of Zhang, Hu "
                      "& Adams (2017) with its low-dissipation limiter instead of the artificial viscosity: "
                      "the pair's pressure is the intermediate pressure P* of a linearised Riemann problem "
                      "along the pair, and the continuity equation takes its intermediate velocity "
                      "(docs/schemes.md). Fluid-boundary pairs keep the dynamic-boundary pressure and "
                      "alpha times the boundary factor."),
        "riemann_limiter": _k(float, 3.0, "", "The limiter's eta: the dissipation beta = min(eta "
                              "max(U_L - U_R, 0), c) acts only on approaching pairs (the paper: 3).",
                              low=0.0, high=1000.0),
        "viscosity": _k(str, "artificial", "", "Viscosity: Monaghan's artificial viscosity "
                        "(physics.alpha), or Lo & Shao's laminar viscosity with the SPS turbulence "
                        "closure of Dalrymple & Rogers (2006) between every pair, as SPHysics and "
                        "DualSPHysics offer it (docs/schemes.md).", choices=("artificial", "laminar_sps")),
        "kinematic_viscosity": _k(float, 1e-6, "m^2/s", "laminar_sps: the laminar kinematic viscosity "
                                  "nu0 (water: 1e-6); times boundary_viscosity_factor between fluid and "
                                  "boundary particles.", low=0.0, high=100.0),
        "sps_smagorinsky": _k(float, 0.12, "", "laminar_sps: the Smagorinsky constant C_s of the eddy "
                              "viscosity nu_t = (C_s dx)^2 |S|.", low=0.0, high=10.0),
        "sps_blin": _k(float, 0.0066, "", "laminar_sps: Blin et al.'s C_I of the isotropic SPS stress "
                       "(2/3) C_I dx^2 |S|^2.", low=0.0, high=10.0),
        "kernel_correction": _k(bool, False, "", "Bonet & Lok's (1999) kernel gradient correction in the "
                                "fluid's continuity equation and pressure and dissipation terms "
                                "(docs/schemes.md)."),
        "kernel_correction_continuity": _k(bool, True, "", "With kernel_correction: the corrected gradient "
                                           "in the continuity equation too (true), or in the momentum "
                                           "equation alone (false; docs/schemes.md)."),
        "kernel_correction_walls": _k(str, "all", "", "With kernel_correction: beside which boundaries the "
                                      "corrected gradient applies: all of them (all), the bed and slopes but "
                                      "not vertical walls such as the paddle and end wall (beds: where the "
                                      "boundary particles in the support lie more beside than below), or none "
                                      "(the plain gradient wherever a boundary particle is in the support); "
                                      "beside a vertical wall the correction drives a circulation in still "
                                      "water (docs/schemes.md).", choices=("all", "beds", "none")),
        "kernel_correction_pressure": _k(str, "total", "", "With kernel_correction: which pressure the "
                                         "corrected gradient acts on: all of it (total), or what is left of it "
                                         "after the still water's hydrostatic pressure rho0 g (d - z), d the "
                                         "level the water is filled to (water_depth; a dam break's "
                                         "column_height), which keeps the plain gradient (dynamic): beside a "
                                         "vertical wall the correction of the whole pressure drives a "
                                         "circulation (docs/schemes.md).", choices=("total", "dynamic")),
    },
    "boundary": {
        "kind": _k(str, "dbc", "", "Wall, bed and paddle treatment: the paper's dynamic boundary particles "
                   "(dbc), whose density follows the continuity equation, or mDBC (English et al. 2022, as "
                   "DualSPHysics), whose density and velocity come from the fluid around each particle's ghost "
                   "node across the boundary interface. With mdbc the boundary layers start dx/2 behind the "
                   "wall line, which is the interface.", choices=("dbc", "mdbc")),
        "velocity": _k(str, "original", "", "mDBC: the boundary particles' velocity in the pair terms: their "
                       "prescribed one (original), 2 v_wall - v_ghost (no_slip) or the ghost node's with its "
                       "normal part reversed (free_slip).", choices=("original", "no_slip", "free_slip")),
        "density": _k(str, "gradient", "", "mDBC: the boundary particle's density from its ghost node's: "
                      "extrapolated along the fluid's density gradient (gradient, English et al. 2022), or the "
                      "ghost node's pressure carried to the particle hydrostatically along the normal "
                      "(hydrostatic, DualSPHysics 5.4's mDBC2, which stays bounded where a thin swash film "
                      "makes the gradient meaningless).", choices=("gradient", "hydrostatic")),
    },
    "integrator": {
        "scheme": _k(str, "predictor_corrector", "", "Time integrator.", choices=INTEGRATORS),
        # below 0.01 the run only creeps, and soon falls under integrator.dt_min
        "cfl": _k(float, 0.2, "", "Courant number of the Monaghan & Kos time step.", low=0.01, high=1.0),
        "verlet_steps": _k(int, 40, "steps", "Verlet: every N-th step is an Euler step, which keeps the "
                           "leapfrog's odd and even steps together (DualSPHysics' VerletSteps); so is "
                           "the step after a Shepard filter.", low=1,
                           high=100000),
        "dt_min": _k(float, 1e-7, "s", "Stop the run if the time step falls below this.", low=0.0,
                     low_open=True, high=1.0),
        "dt_max": _k(float, 1e-3, "s", "Upper bound on the time step.", low=0.0, low_open=True, high=10.0),
    },
    "wavemaker": {
        "kind": _k(str, "none", "", "Wave generator at x = 0: a paddle standing still, a piston making "
                   "regular waves, irregular waves from a spectrum, or a focused (NewWave) group.",
                   choices=WAVEMAKERS),
        "height": _k(float, 0.1, "m", "Target wave height H (the stroke follows from linear piston theory).",
                     low=0.0, high=10.0),
        "period": _k(float, 2.0, "s", "Wave period T.", low=0.0, low_open=True, high=100.0),
        "stroke": _k(float, 0.0, "m", "Full piston stroke S; 0 means from the transfer function and height.",
                     low=0.0, high=10.0),
        "ramp_periods": _k(float, 2.0, "periods", "Length of the smooth start of the paddle motion, in "
                           "wave periods (of wavemaker.period, or of wavemaker.tp for irregular and focused "
                           "waves).", low=0.0, high=100.0),
        "order": _k(int, 1, "", "1 for linear (Biesel) generation, 2 to add the second-order paddle motion "
                    "that cancels the spurious free waves: a regular wave's second harmonic, an irregular "
                    "sea's or focused group's sum- and difference-frequency waves.", low=1, high=2),
        "second_order_theory": _k(str, "schaffer", "", "Piston, order 2: the second-harmonic paddle motion of "
                                  "full second-order theory (Schaffer 1996, with the evanescent modes) or of its "
                                  "long-wave form (Madsen 1971, as DualSPHysics).", choices=SECOND_ORDER_THEORIES),
        "spectrum": _k(str, "jonswap", "", "Irregular and focused waves: the spectrum's shape.",
                       choices=SPECTRA),
        "hm0": _k(float, 0.1, "m", "Irregular waves: significant wave height Hm0 = 4 sqrt(m0).", low=0.0,
                  low_open=True, high=10.0),
        "tp": _k(float, 2.0, "s", "Irregular and focused waves: peak period Tp.", low=0.0, low_open=True,
                 high=100.0),
        "gamma": _k(float, 3.3, "", "JONSWAP peak enhancement factor (1 is Pierson-Moskowitz).", low=1.0,
                    high=20.0),
        "f_min": _k(float, 0.0, "Hz", "Lowest frequency of the wave components; 0 means half the peak "
                    "frequency 1/tp.", low=0.0, high=100.0),
        "f_max": _k(float, 0.0, "Hz", "Highest frequency of the wave components; 0 means three times the "
                    "peak frequency.", low=0.0, high=100.0),
        "components": _k(int, 200, "", "Number of wave components, evenly spaced by df = (f_max - f_min) / "
                         "components; the paddle motion repeats after 1/df.", low=2, high=2000),
        "seed": _k(int, 1, "", "Seed of the random phases (and amplitudes): the same seed, the same sea.",
                   low=0, high=2**31 - 1),
        "random_amplitudes": _k(bool, False, "", "Irregular waves: Rayleigh-distributed amplitudes (the "
                                "random-amplitude model) instead of the deterministic sqrt(2 S(f) df)."),
        "focus_x": _k(float, 5.0, "m", "Focused group: distance from the paddle's rest position where every "
                      "component crests at once.", low=0.0, low_open=True, high=1000.0),
        "focus_time": _k(float, 20.0, "s", "Focused group: the time at which they crest.", low=0.0,
                         low_open=True, high=1e6),
        "focus_amplitude": _k(float, 0.1, "m", "Focused group: its linear crest elevation A at the focus "
                              "(NewWave).", low=0.0, low_open=True, high=10.0),
        "focus_phase": _k(float, 0.0, "degrees", "Focused group: the phase every component has at the focus; 0 "
                          "focuses a crest, 180 a trough (the half sum of the two runs is the group's "
                          "second-order part).", low=-360.0, high=360.0),
        "absorption": _k(bool, False, "", "Active absorption at the paddle (Schaffer & Klopman 2000, as "
                         "DualSPHysics' AWAS): the paddle also moves to cancel the waves coming back to it."),
        "absorption_tuning": _k(str, "shallow_water", "", "Absorption: shallow_water takes the gain sqrt(g/d) "
                                "and the gauge's reading as the paddle's (AWAS), exact for long waves; "
                                "wave_period takes the gain omega / (H/S) and delays the reading by the "
                                "incoming wave's travel from the gauge to the paddle, both at the wave period "
                                "(of wavemaker.period, or of tp): exact for that period in any depth; "
                                "two_gauges takes that gain and reads the incoming wave at two still gauges "
                                "(absorption_gauges), separated from the outgoing one at the wave period.",
                                choices=("shallow_water", "wave_period", "two_gauges")),
        "absorption_gauges": _k(list, [], "m", "Absorption with two_gauges: x of the two still gauges from the "
                                "paddle's rest position, nearer first; empty means one water depth out and a "
                                "quarter wavelength further.", item=float),
        "absorption_gauge_offset": _k(float, 0.0, "m", "Absorption: distance of the elevation gauge that moves "
                                      "with the paddle from its face; 0 means the kernel support plus dx/2 "
                                      "(the nearest point the paddle's wall does not cut the kernel).",
                                      low=0.0, high=10.0),
        "absorption_drift_periods": _k(float, 5.0, "periods", "Absorption: time constant of the drift "
                                       "limiter (the running mean taken out of the reflected elevation, and "
                                       "the pull of the paddle back to its target motion), in wave periods "
                                       "(of wavemaker.period, or of tp).", low=1.0, high=1000.0),
        "absorption_max_correction": _k(float, 0.0, "m", "Absorption: largest displacement the correction may "
                                        "add to the target motion; 0 means the target's full stroke.",
                                        low=0.0, high=10.0),
    },
    "damping": {
        "x_start": _k(float, 0.0, "m", "Start of the damping zone (Altomare et al. 2017): fluid velocities are "
                      "reduced each step by 1 - dt strength s^2, s rising from 0 here to 1 at x_end.", low=0.0,
                      high=1000.0),
        "x_end": _k(float, 0.0, "m", "End of the damping zone, from where to the end wall the full reduction "
                    "applies; 0 (with x_start 0) means no damping zone.", low=0.0, high=1000.0),
        "strength": _k(float, 10.0, "1/s", "Velocity reduction rate at x_end (DualSPHysics' redumax).",
                       low=0.0, low_open=True, high=1000.0),
    },
    "gauges": {
        "sample_rate": _k(float, 50.0, "Hz", "Gauge sampling rate.", low=0.0, low_open=True, high=10000.0),
        "section_spacing": _k(float, 0.44, "m", "Distance between measurement sections.", low=0.0,
                              low_open=True, high=100.0),
        "section_at_paddle": _k(float, 100.0, "", "Section number at x = 0; sections count down shorewards.",
                                low=-1e6, high=1e6),
        "elevation_sections": _k(list, [], "", "Free-surface elevation gauges by section number.",
                                 item=float),
        "elevation_x": _k(list, [], "m", "Free-surface elevation gauges by x.", item=float),
        "velocity_sections": _k(list, [], "", "Velocity gauges by section number.", item=float),
        "velocity_x": _k(list, [], "m", "Velocity gauges by x.", item=float),
        "velocity_above_bottom": _k(float, 0.1, "m", "Height of the velocity gauges above the local bottom.",
                                    low=0.0, low_open=True, high=100.0),
        "profile_spacing": _k(float, 0.0, "m", "Elevation gauges every this many metres along the whole "
                              "flume for the wave-height profile (0 = off).", low=0.0, high=100.0),
    },
    "decomposition": {
        "rebalance_interval": _k(int, 200, "steps", "Check the load balance every N steps.", low=1,
                                 high=10**9),
        "imbalance_threshold": _k(float, 0.05, "", "Move strip edges when the largest rank's work exceeds "
                                  "the mean by this fraction.", low=0.0, high=10.0),
        "boundary_weight": _k(float, 0.4, "", "Work of a boundary particle relative to a fluid particle.",
                              low=0.0, high=10.0),
        "balance_by": _k(str, "time", "", "What the strips are balanced by after the start: each rank's "
                         "measured compute time, or particle counts alone (fluid 1, boundary "
                         "boundary_weight; reproducible edges, used at the start either way).",
                         choices=("time", "count")),
    },
    "run": {
        "t_end": _k(float, 1.0, "s", "Simulated time to reach.", low=0.0, low_open=True, high=1e6),
        "snapshot_interval": _k(float, 0.0, "s", "HDF5 snapshot every this many seconds (0 = none).",
                                low=0.0, high=1e6),
        "snapshot_precision": _k(str, "float32", "", "Precision of the real-valued snapshot fields (what "
                                 "ParaView shows; DualSPHysics writes float32); checkpoints are always "
                                 "float64.", choices=("float32", "float64")),
        "checkpoint_interval": _k(float, 0.0, "s", "Restart checkpoint every this many seconds (0 = only at "
                                  "the end and on a stop).", low=0.0, high=1e6),
        "progress_interval": _k(float, 5.0, "s (wall)", "Progress line on rank 0 every this many wall-clock "
                                "seconds.", low=0.0, high=1e6),
        "max_lost_fraction": _k(float, 0.01, "", "Stop if more than this fraction of fluid particles left "
                                "the domain.", low=0.0, high=1.0),
        "stall_timeout": _k(float, 600.0, "s (wall)", "End every rank if no step finishes for this long "
                            "(a rank hangs); counted from the end of the first step, which compiles the "
                            "kernels. 0 = never.", low=0.0, high=1e6),
    },
}
