"""Analysis of mpisph runs as a coastal laboratory analyses its gauges (docs/analysis.md,
docs/wave-analysis.md).

    python -m mpisph.analysis RUN_DIR [RUN_DIR ...]    the statistics table and the paper's figures
    python -m mpisph.analysis RUN_DIR --spectra         spectra and wave-by-wave statistics per gauge
    python -m mpisph.analysis RUN_DIR --reflection G1 G2 G3    incident and reflected spectra, Kr
"""

from .decay import fit_incident_and_reflected, flat_part_decay
from .harmonics import (
    harmonic_amplitudes,
    harmonic_analysis,
    harmonic_noise,
    separate_second_harmonic,
    stokes_bound_amplitude,
)
from .profile import (
    breaking_point,
    height_profile,
    heights_per_period,
    read_reference_profile,
    wave_height_at,
)
from .reflection import (
    MIN_SEPARABILITY,
    ReflectionSpectra,
    reflection_analysis,
    reflection_coefficient,
    separate_reflection,
    spacing_notes,
    two_wave_least_squares,
)
from .run import Run, load_run
from .spectra import (
    Spectrum,
    chi_square_quantile,
    confidence_interval,
    peak_frequency,
    sea_state,
    target_spectrum,
    uniform_record,
    welch_dof,
    welch_spectrum,
)
from .statistics import (
    HYSTERESIS,
    gauge_statistics,
    moments,
    signal_statistics,
    zero_crossing_waves,
    zero_upcrossing_waves,
)
from .theory import (MCCOWAN_INDEX, flat_depth, front_arrival_time, linear_shoaling_height,
                     nonlinear_shoaling_height)
from .stream_function import SteadyWave, stream_function_shoaling_height
from .transfer import ComponentTransfer, band_transfer, component_transfer, spatial_damping
from .wave_by_wave import (
    RAYLEIGH_H13_OVER_HRMS,
    empirical_exceedance,
    height_statistics,
    individual_waves,
    rayleigh_exceedance,
    wave_by_wave,
)
from .windows import SETTLE_PERIODS, Window, steady_window

__all__ = [
    "HYSTERESIS",
    "MCCOWAN_INDEX",
    "MIN_SEPARABILITY",
    "RAYLEIGH_H13_OVER_HRMS",
    "SETTLE_PERIODS",
    "ComponentTransfer",
    "ReflectionSpectra",
    "Run",
    "Spectrum",
    "SteadyWave",
    "Window",
    "band_transfer",
    "breaking_point",
    "chi_square_quantile",
    "component_transfer",
    "confidence_interval",
    "empirical_exceedance",
    "fit_incident_and_reflected",
    "flat_part_decay",
    "flat_depth",
    "front_arrival_time",
    "gauge_statistics",
    "harmonic_amplitudes",
    "harmonic_analysis",
    "harmonic_noise",
    "height_profile",
    "height_statistics",
    "heights_per_period",
    "individual_waves",
    "linear_shoaling_height",
    "nonlinear_shoaling_height",
    "stream_function_shoaling_height",
    "load_run",
    "moments",
    "peak_frequency",
    "rayleigh_exceedance",
    "read_reference_profile",
    "reflection_analysis",
    "reflection_coefficient",
    "sea_state",
    "separate_reflection",
    "separate_second_harmonic",
    "signal_statistics",
    "spacing_notes",
    "spatial_damping",
    "steady_window",
    "stokes_bound_amplitude",
    "target_spectrum",
    "two_wave_least_squares",
    "uniform_record",
    "wave_by_wave",
    "wave_height_at",
    "welch_dof",
    "welch_spectrum",
    "zero_crossing_waves",
    "zero_upcrossing_waves",
]
