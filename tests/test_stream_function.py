"""The stream-function wave (mpisph/analysis/stream_function.py) against linear theory, Stokes' expansion
and its own equations, and its shoaling against linear shoaling for a small wave."""

import math

import numpy as np
import pytest

from mpisph.analysis.stream_function import (SteadyWave, StreamFunctionError, highest_wave,
                                             stream_function_shoaling_height)
from mpisph.config import load_case
from mpisph.wavemaker.linear import group_velocity, shoaling_coefficient, wavenumber

from conftest import ROOT

G = 9.81


def test_a_small_wave_is_linear_theorys():
    """H / d = 1e-3 at the seed's depth and period: the wavenumber is the linear dispersion relation's and
    the energy flux E c_g = rho g H^2 c_g / 8, both to 1e-6 (the nonlinear corrections are O((H/d)^2) =
    1e-6 of them; measured 2e-7 and 3e-7)."""
    wave = SteadyWave(0.0007, 2.0, 0.70)
    assert wave.k == pytest.approx(wavenumber(2.0, 0.70), rel=1e-6)
    assert wave.c == pytest.approx(2.0 * math.pi / (wave.k * 2.0), rel=1e-12)
    linear_flux = 1000.0 * G * 0.0007**2 / 8.0 * group_velocity(2.0, 0.70)
    assert wave.energy_flux() == pytest.approx(linear_flux, rel=1e-6)


def test_a_deep_water_wave_has_stokes_phase_speed():
    """kd = 4, ka = 0.1, no mean current at a fixed point (the criterion of Stokes' expansion): c =
    sqrt(g tanh(kd) / k) (1 + (ka)^2 / 2) with a = H/2 - 3/8 k^2 (H/2)^3 the first harmonic's amplitude
    (Stokes' third order in deep water). The next term is O((ka)^4) = 1e-4 relative, the depth's own
    correction to the (ka)^2 term 7e-6; measured 6e-5, so the tolerance is 1.5 (ka)^4."""
    depth = 4.0
    period = 2.0 * math.pi / math.sqrt(G)  # k0 = 1/m, so kd is about 4
    height = 0.2 * (1.0 + 3.0 / 8.0 * 0.01)
    wave = SteadyWave(height, period, depth, current="eulerian")
    amplitude = height / 2.0 - 3.0 / 8.0 * wave.k**2 * (height / 2.0) ** 3
    ka = wave.k * amplitude
    assert ka == pytest.approx(0.1, abs=2e-3)
    stokes = math.sqrt(G * math.tanh(wave.k * depth) / wave.k) * (1.0 + 0.5 * ka * ka)
    assert wave.c == pytest.approx(stokes, rel=1.5 * ka**4)


def test_the_surface_is_a_streamline_between_the_nodes_and_the_series_has_converged():
    """The seed's wave at section 55 (H = 0.13 m, d = 0.304 m, Ursell number 47): the equations hold at
    the N + 1 nodes by construction; halfway between them the surface of the Fourier series is a
    streamline within 1e-8 of Q (measured 6e-10 with 32 modes, 4e-8 with 24), and 48 modes give the
    same energy flux to 1e-12 (measured 1e-14): the series has converged, so its truncation is not
    what the shoaling figures measure."""
    wave = SteadyWave(0.13, 2.0, 0.304)
    n = wave.modes
    between = math.pi * (np.arange(n) + 0.5) / n
    psi = wave.stream_function(between, wave.elevation(between) + wave.depth)
    assert np.max(np.abs(psi + wave.flux)) < 1e-8 * wave.flux
    assert np.mean(wave.elevation(2.0 * math.pi * np.arange(400) / 400)) == pytest.approx(0.0, abs=1e-12)
    assert wave.elevation(0.0) - wave.elevation(math.pi) == pytest.approx(0.13, rel=1e-12)
    assert wave.c * wave.depth == pytest.approx(wave.flux, rel=1e-12)  # no net mass flux
    finer = SteadyWave(0.13, 2.0, 0.304, modes=48)
    assert finer.energy_flux() == pytest.approx(wave.energy_flux(), rel=1e-12)


def test_a_small_wave_shoals_as_linear_theory_says_and_the_seed_wave_more():
    """Up the seed's beach from section 76 to 55: a 1 mm wave keeps linear shoaling's H ~ K_s to 1e-5
    (its nonlinear part is O((H/d)^2) = 1e-5 at section 55); the laboratory's 0.11 m wave gains more
    than linear theory's 11.2%, as a steady wave of this Ursell number must (measured +18.6%; Shuto's
    rule +14.8%). The march has 30 depth steps here; each solution is exact for its depth, so the step
    count only sets where the heights are known."""
    case = load_case(ROOT / "run" / "depadova_test1_recommended.toml")
    x = np.array([10.56, 19.80])
    small = stream_function_shoaling_height(case, x, 10.56, 0.001, steps=30)
    linear_gain = shoaling_coefficient(2.0, 0.304) / shoaling_coefficient(2.0, 0.70)
    assert small[1] / small[0] == pytest.approx(linear_gain, rel=1e-5)
    seed = stream_function_shoaling_height(case, x, 10.56, 0.11, steps=30)
    assert seed[1] / 0.11 - 1.0 == pytest.approx(0.186, abs=0.002)
    assert np.isnan(stream_function_shoaling_height(case, np.array([5.0]), 10.56, 0.11, steps=2)).all()


def test_no_wave_is_sought_near_the_highest_and_bad_arguments_are_refused():
    """Beyond 95% of the highest steady wave (Fenton's fit to Williams: H_max / d = 0.710 at L / d = 10,
    0.766 at 20, the solitary wave's 0.833 in the long-wave limit) the solver refuses with a one-line
    error, and so it does for a non-positive height or an unknown current criterion; a march that
    starts from a wave higher than that has no heights at all."""
    assert highest_wave(10.0) == pytest.approx(0.710, abs=1e-3)
    assert highest_wave(20.0) == pytest.approx(0.766, abs=1e-3)
    assert highest_wave(1e6) == pytest.approx(0.0077829 / 0.0093407, rel=1e-4)
    length = 2.0 * math.pi / wavenumber(2.0, 0.2)
    with pytest.raises(StreamFunctionError, match="highest steady wave"):
        SteadyWave(0.2 * highest_wave(length / 0.2) * 0.96, 2.0, 0.2)
    with pytest.raises(StreamFunctionError, match="positive height"):
        SteadyWave(0.0, 2.0, 0.7)
    with pytest.raises(ValueError, match="choose 'mass' or 'eulerian'"):
        SteadyWave(0.1, 2.0, 0.7, current="lagrangian")
    case = load_case(ROOT / "run" / "depadova_test1_recommended.toml")
    assert np.isnan(stream_function_shoaling_height(case, np.array([10.56, 19.8]), 10.56, 0.6, steps=2)).all()
