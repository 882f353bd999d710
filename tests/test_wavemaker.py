"""Wave generation beyond one regular wave: second-order, irregular and focused paddle motions,
active absorption, the damping zone, their case keys and their bad input, and short SPH runs.

The generators are checked against their theory evaluated independently (quadrature, FFTs of the
sampled paddle motion, the spectrum's autocorrelation), the absorber against the correction it
states, the damping function against its factor, and the SPH runs against what the theory says the
absorption and damping must do.
"""

import json
import math

import numpy as np
import pytest
from conftest import run_mpisph
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mpi4py import MPI

from mpisph.config import load_case, parse_override
from mpisph.config.schema import SCHEMA
from mpisph.errors import CaseError
from mpisph.io.checkpoint import complete_checkpoints, load_checkpoint
from mpisph.io.rundir import read_snapshot
from mpisph.physics.damping import damp_velocities
from mpisph.solver.loop import run_in_memory
from mpisph.solver.simulation import Simulation
from mpisph.state import FIELDS, FLUID, WALL
from mpisph.wavemaker.absorption import (ActiveAbsorber, BandPass, Separation, absorption_gain,
                                         absorption_reflection_coefficient)
from mpisph.wavemaker.irregular import component_frequencies
from mpisph.wavemaker.linear import group_velocity, piston_height_over_stroke, wavenumber
from mpisph.wavemaker.nearfield import evanescent_wavenumbers
from mpisph.wavemaker.piston import Piston, Still, make_wavemaker
from mpisph.wavemaker.focused import earliest_focus_time
from mpisph.wavemaker.motion import HarmonicMotion
from mpisph.wavemaker.pairs import Components, bound_wave, cancelling_motion, long_waves
from mpisph.wavemaker.second_order import (THEORIES, SecondOrderPiston, free_second_harmonic,
                                           madsen_second_harmonic, schaffer_second_harmonic,
                                           stokes_second_harmonic)
from mpisph.wavemaker.series import HEADER, write_paddle_series
from mpisph.wavemaker.spectra import SPECTRA, pierson_moskowitz_shape, spectrum
from mpisph.wavemaker.validity import URSELL_LIMIT, regular_wave_notes, wavemaker_notes

FLUME = "run/depadova_test1_recommended.toml"  # d = 0.70 m, 29.88 m long
IRREGULAR = ['wavemaker.kind="irregular"', "wavemaker.hm0=0.08", "wavemaker.tp=2.0", "wavemaker.f_min=0.25",
             "wavemaker.f_max=1.5", "wavemaker.components=200"]
FOCUSED = ['wavemaker.kind="focused"', "wavemaker.tp=2.0", "wavemaker.focus_x=12.0", "wavemaker.focus_time=40.0",
           "wavemaker.focus_amplitude=0.08"]
G = 9.81


def _case(*sets, path=FLUME):
    return load_case(path, overrides=[parse_override(s) for s in sets])


def _paddle_coefficients(motion, f):
    """C_j with X(t) = sum_j Re(C_j e^(i omega_j t)) after the ramp, from an FFT of the sampled paddle
    position over one repeat period (the components are whole multiples of df = 1/period, so each
    falls on one bin and nothing leaks); and the largest magnitude found in every other bin."""
    period = motion.repeat_period
    bins = np.rint(f * period).astype(int)
    samples = 4 * int(bins.max()) + 8  # well above twice the highest frequency
    t0 = motion.ramp_time + 1.0
    t = t0 + np.arange(samples) * (period / samples)
    x = np.array([motion.position(s) for s in t])
    spectrum_x = np.fft.rfft(x)
    c = 2.0 * spectrum_x[bins] / samples * np.exp(-2j * np.pi * f * t0)
    others = np.delete(np.abs(spectrum_x), bins)
    return c, 2.0 * others.max() / samples


def _elevation_from_paddle(c, f, x, t, depth):
    """The linear progressive elevation the paddle components C_j make at (x, t), through Biesel's
    transfer function: X_j sin(...) makes F_j X_j cos(... - k_j x), i.e. Re(i F_j C_j e^(i(omega t - k x)))."""
    transfer = np.array([piston_height_over_stroke(1.0 / fj, depth) for fj in f])
    k = np.array([wavenumber(1.0 / fj, depth) for fj in f])
    phase = 2.0 * np.pi * np.multiply.outer(np.atleast_1d(t), f) - k * x
    return np.real(np.exp(1j * phase) @ (1j * transfer * c))


# -- second-order regular waves (Madsen 1971) ------------------------------------------------------

@pytest.mark.parametrize("height, period, depth", [(0.11, 2.0, 0.70), (0.10, 2.0, 0.50), (0.05, 3.0, 0.30),
                                                    (0.15, 2.0, 0.66), (0.04, 1.0, 0.70)])
def test_madsen_stroke_is_the_flux_balance_at_the_paddle(height, period, depth):
    """Madsen's X2 balances the volume flux at the paddle, d dX2/dt = int u2 dz + X1 d/dx(c eta1) (the
    fluid moving with the paddle): the bound Stokes harmonic's flux and the first-order flux's change
    over the excursion, evaluated here from Stokes' second-order potential by quadrature over the depth
    and the 2 omega Fourier coefficient of the sampled product, not from Madsen's closed form. Tolerance
    1e-6: the trapezoid rule over 4001 depths of a cosh (error ~ (kd/4000)^2) and round-off."""
    a, k, omega = height / 2, wavenumber(period, depth), 2 * math.pi / period
    m1 = piston_height_over_stroke(period, depth)
    z = np.linspace(-depth, 0.0, 4001)
    # phi2 = (3/8) a^2 omega cosh 2k(d+z) / sinh^4(kd) sin 2(kx - omega t) (Dean & Dalrymple 4.2)
    u2 = 0.75 * a * a * omega * k * np.cosh(2 * k * (depth + z)) / math.sinh(k * depth) ** 4
    bound_flux = np.trapezoid(u2, z)
    t = np.arange(256) * period / 256
    x1 = a / m1 * np.sin(omega * t)
    slope = a * k * np.sin(omega * t)  # d eta1 / dx at x = 0, eta1 = a cos(omega t - kx)
    product = (omega / k) * x1 * slope
    second = 2.0 * np.mean(product * np.cos(2 * omega * t))
    expected = (bound_flux + second) / (2 * omega * depth)
    assert madsen_second_harmonic(height, period, depth) == pytest.approx(expected, rel=1e-6)


def test_madsen_stroke_in_shallow_and_deep_water():
    """Long waves: X2/X1 -> 3 U / (64 pi^2) (the leading term of the closed form as kd -> 0; U the
    Ursell number H L^2/d^3), within 2% at kd = 0.06 (the next term is O((kd)^2) smaller). Deep water
    (kd = 20): the bound harmonic's term vanishes and m1 -> 2, so X2 -> -H^2 / (32 d) against
    X1 -> H/4: X2/X1 = -H / (8 d), to 1e-9 (the neglected terms are of order e^-2kd)."""
    depth, period = 0.05, 10.0
    height = 0.002
    k = wavenumber(period, depth)
    assert k * depth < 0.07
    first = 0.5 * height / piston_height_over_stroke(period, depth)
    ursell = height * (2 * math.pi / k) ** 2 / depth ** 3
    assert madsen_second_harmonic(height, period, depth) / first == pytest.approx(3 * ursell / (64 * math.pi ** 2),
                                                                                  rel=0.02)
    deep = madsen_second_harmonic(0.05, 1.0, 5.0) / (0.5 * 0.05 / piston_height_over_stroke(1.0, 5.0))
    assert wavenumber(1.0, 5.0) * 5.0 > 20
    assert deep == pytest.approx(-0.05 / (8 * 5.0), rel=1e-9)


def test_full_second_order_theory_is_madsens_in_shallow_water():
    """Madsen's flux balance is the long-wave form of the full theory: the evanescent modes and the
    depth profiles of the bound and free harmonics differ from uniform by O((kd)^2). At kd = 0.047
    the two X2 agree to 1e-4 (measured 3e-6), at kd = 0.36 within 2% (measured 1.2%); the part in
    quadrature with Madsen's, which only the evanescent modes make, stays below 1e-4 of X2 at both
    (measured 3e-11 and 6e-5; 1.8% at kd = 0.78)."""
    for period, tolerance in ((30.0, 1e-4), (4.0, 0.02)):
        sine, cosine = schaffer_second_harmonic(0.01, period, 0.5)
        madsen = madsen_second_harmonic(0.01, period, 0.5)
        assert sine == pytest.approx(madsen, rel=tolerance)
        assert abs(cosine) < 1e-4 * abs(sine)


def test_full_second_order_theory_departs_from_madsen_in_intermediate_depth():
    """At kd = 0.78 (T = 2 s, d = 0.5 m) the full theory asks 1.44 times Madsen's X2, nearly in
    phase (1.1 degrees), and Madsen's motion leaves 0.31 of a first-order paddle's free harmonic;
    X2 is quadratic in the height. The values are this implementation's, converged in the modes
    (200 against 1600 modes: 3e-6), recorded so a change of the theory shows."""
    sine, cosine = schaffer_second_harmonic(0.1, 2.0, 0.5)
    assert sine / madsen_second_harmonic(0.1, 2.0, 0.5) == pytest.approx(1.441, abs=0.002)
    assert math.degrees(math.atan2(cosine, sine)) == pytest.approx(1.06, abs=0.05)
    assert schaffer_second_harmonic(0.05, 2.0, 0.5)[0] == pytest.approx(sine / 4, rel=1e-12)
    first_order = abs(free_second_harmonic(0.1, 2.0, 0.5))
    left_by_madsen = abs(free_second_harmonic(0.1, 2.0, 0.5, madsen_second_harmonic(0.1, 2.0, 0.5)))
    assert left_by_madsen / first_order == pytest.approx(0.307, abs=0.003)
    assert abs(free_second_harmonic(0.1, 2.0, 0.5, sine, cosine)) < 1e-12 * first_order
    coarse, fine = schaffer_second_harmonic(0.1, 2.0, 0.5, modes=200), schaffer_second_harmonic(0.1, 2.0, 0.5,
                                                                                                  modes=1600)
    assert coarse[0] == pytest.approx(fine[0], rel=1e-5)


def test_second_order_sea_adds_sum_and_difference_waves_quadratic_in_the_height():
    """wavemaker.order = 2 for an irregular sea keeps the first-order motion and adds, ramped with r^2,
    components at the sums and differences of the first-order frequencies: whole multiples of df
    (so the motion repeats, with no mean), from df to 2 f_max. Halving Hm0 halves the first order and
    quarters the second (1e-12: the theory is exactly quadratic). The stroke bounds the motion."""
    few = IRREGULAR[:-1] + ["wavemaker.components=40"]
    first, second = make_wavemaker(_case(*few)), make_wavemaker(_case(*few, "wavemaker.order=2"))
    assert np.array_equal(first.amplitude, second.amplitude) and np.array_equal(first.phase, second.phase)
    df = 1.0 / second.repeat_period
    multiples = second.second_omega / (2 * math.pi * df)
    assert np.allclose(multiples, np.rint(multiples), atol=1e-9)
    assert second.second_omega.min() == pytest.approx(2 * math.pi * df, rel=1e-9)
    assert second.second_omega.max() == pytest.approx(2 * first.omega.max(), rel=1e-9)
    half = make_wavemaker(_case(*few, "wavemaker.order=2", "wavemaker.hm0=0.04"))
    assert np.allclose(half.second_amplitude, second.second_amplitude / 4, rtol=1e-12, atol=0)
    t = np.linspace(0.0, 2 * second.repeat_period, 8000, endpoint=False)
    x = np.array([second.position(s) for s in t])
    assert 2 * np.abs(x).max() <= second.stroke
    # over a whole repeat period after the ramp every component completes whole cycles: no mean
    assert abs(x[4000:].mean()) < 1e-12
    for s in (0.7, 3.1, 41.0):  # through the ramp and after it
        assert second.velocity(s) == pytest.approx((second.position(s + 1e-6) - second.position(s - 1e-6)) / 2e-6,
                                                    abs=1e-6)


def test_bound_wave_of_a_self_pair_is_stokes_harmonic():
    """The forced potential of the progressive mode with itself, through the second-order elevation
    eta2 = -(1/g)(phi2_t + |grad phi1|^2 / 2 + eta1 phi1_tz), is Stokes' bound harmonic a2, twice the
    first harmonic's phase (1e-12: the same closed form, written differently)."""
    for height, period, depth in [(0.1, 2.0, 0.5), (0.11, 2.0, 0.7), (0.05, 1.0, 2.0)]:
        stroke = height / piston_height_over_stroke(period, depth)
        wave = Components([2 * math.pi / period], [-0.5j * stroke], depth, G, 0)
        bound = bound_wave(wave, wave, [True])[0]
        first = -1j * wave.omega[0] / G * wave.surface()[0][0, 0]  # eta1 at x = 0
        assert abs(first) == pytest.approx(height / 2, rel=1e-12)
        assert bound == pytest.approx(stokes_second_harmonic(height, period, depth) * (first / abs(first)) ** 2,
                                      rel=1e-12)


def test_bound_long_wave_is_longuet_higgins_and_stewarts():
    """Two components of amplitude a at f and f (1 - eps): the difference pair's bound wave tends, as
    eps -> 0, to Longuet-Higgins & Stewart's (1962) long wave under the group, forced by the radiation
    stress, eta_b = -g a1 a2 (2 c_g / c - 1/2) / (g d - c_g^2), a trough under the highest waves.
    Within 1% at eps = 0.003 (measured 0.3%: the difference is O(eps))."""
    depth, frequency, a, eps = 0.7, 0.5, 0.01, 0.003
    frequencies = np.array([frequency, frequency * (1 - eps)])
    stroke = np.array([2 * a / piston_height_over_stroke(1 / f, depth) for f in frequencies])
    waves = Components(2 * math.pi * frequencies, -0.5j * stroke, depth, G, 0)
    bound = bound_wave(waves.take([0]), waves.conjugate().take([1]), [False])[0]
    k, cg = wavenumber(1 / frequency, depth), group_velocity(1 / frequency, depth)
    n = cg * k / (2 * math.pi * frequency)
    expected = G * a * a * (2 * n - 0.5) / (G * depth - cg * cg)
    assert abs(bound) == pytest.approx(expected, rel=0.01)
    assert abs(np.angle(bound)) == pytest.approx(math.pi, abs=1e-9)  # both components' crests at t = 0


def test_long_waves_of_a_narrow_group_are_the_set_down_under_its_envelope():
    """A narrow group (Gaussian amplitudes over f = 0.5 Hz +- 2%, 41 components): the sum of every
    difference pair's bound wave tends to Longuet-Higgins & Stewart's set-down under the local
    envelope E(t), eta_b = -g E^2 (2 c_g / c - 1/2) / (2 (g d - c_g^2)) with c_g at the carrier as the
    band narrows, less its mean over the repeat period (the zero frequency, the self pairs' steady
    set-down, is no difference pair's: a flume's mean level is set by its water's volume): within 0.1%
    of the deepest trough (measured 0.012%: the narrow-band limit's error, which shrinks with the
    band), and the series within 0.1% of it RMS (measured 0.011%). The free long waves of a first-order
    motion are of the same order (the paddle's mass flux), and none of them is bound: they lead the
    group at sqrt(g d) > c_g, so at 60 m the two troughs are apart."""
    depth, carrier = 0.7, 0.5
    f = carrier * (1 + np.linspace(-0.02, 0.02, 41))
    amplitude = 0.01 * np.exp(-0.5 * ((f - carrier) / (0.007 * carrier)) ** 2)
    repeat = 1.0 / (f[1] - f[0])
    motion = HarmonicMotion(2 * math.pi * f, amplitude, np.zeros(f.size), 0.0, depth, G, repeat)
    x = 3.0
    t = np.linspace(0.0, repeat, 4000, endpoint=False)
    bound, free = long_waves(motion, x, t, modes=0)
    linear = np.exp(1j * (np.multiply.outer(t, motion.omega) + motion.phase - motion.wavenumber * x)) @ amplitude
    k, cg = wavenumber(1 / carrier, depth), group_velocity(1 / carrier, depth)
    n = cg * k / (2 * math.pi * carrier)
    set_down = -G * np.abs(linear) ** 2 * (2 * n - 0.5) / (2 * (G * depth - cg * cg))
    set_down -= set_down.mean()
    assert bound.min() == pytest.approx(set_down.min(), rel=1e-3)
    assert np.sqrt(np.mean((bound - set_down) ** 2)) < 1e-3 * np.sqrt(np.mean(set_down ** 2))
    assert 0.1 < np.abs(free).max() / np.abs(bound).max() < 10
    far_bound, far_free = long_waves(motion, 60.0, t, modes=0)
    assert abs(t[np.argmin(far_bound)] - t[np.argmax(np.abs(far_free))]) > 5.0


def test_difference_pair_motion_supplies_the_long_wave_flux():
    """Mass conservation between the paddle and the far field: as the two frequencies close, the
    near field's storage (i delta-omega times a finite volume) vanishes and the paddle's flux,
    d dX2/dt plus d/dt (X1 eta1) at the difference frequency, must carry the bound long wave's,
    c_g eta_b; the first is O(1/eps) and the second O(1), so xi2 -> c_g eta_b / (i delta-omega d).
    At eps = 0.001 with 100 modes within 0.5% (measured 0.04% at f = 0.5 Hz, 0.09% at 1 Hz: O(eps)
    and the modes' O(1/M^2)); without the evanescent modes 16% and 440% off, which is why they are there."""
    depth, a, eps = 0.7, 0.01, 0.001
    for frequency in (0.5, 1.0):
        frequencies = np.array([frequency, frequency * (1 - eps)])
        stroke = np.array([2 * a / piston_height_over_stroke(1 / f, depth) for f in frequencies])
        waves = Components(2 * math.pi * frequencies, -0.5j * stroke, depth, G, 100)
        faster, slower = waves.take([0]), waves.conjugate().take([1])
        xi2 = cancelling_motion(faster, slower, [False])[0]
        flux = group_velocity(1 / frequency, depth) * bound_wave(faster, slower, [False])[0]
        assert xi2 == pytest.approx(flux / (1j * 2 * math.pi * frequency * eps * depth), rel=0.005)


def test_sum_pair_of_nearly_equal_components_is_twice_the_self_pair():
    """(a e^(i w1 t) + a e^(i w2 t))^2 holds the cross term twice: as w2 -> w1 the sum pair's
    cancelling motion tends to twice the self pair's (1e-3 at w2 = w1 (1 - 1e-5), the difference
    O(1e-5) times the frequency derivative, against the 20 modes' own error of ~1e-3)."""
    omega = 2 * math.pi * np.array([0.5, 0.5 * (1 - 1e-5)])
    waves = Components(omega, [-0.01j, -0.01j], 0.7, G, 20)
    self_pair = cancelling_motion(waves.take([0]), waves.take([0]), [True])[0]
    cross = cancelling_motion(waves.take([0]), waves.take([1]), [False])[0]
    assert cross == pytest.approx(2 * self_pair, rel=1e-4)


def test_full_theory_first_order_modes_are_bielsels_and_havelocks():
    """The first-order potential inside the full theory gives Biesel's progressive height and the
    piston's evanescent near field (nearfield.py, Havelock) at the free surface: checked through the
    free wave of a zero-height paddle motion being zero and the near field at x = 0.2 m summed from
    the same modes (1e-9: the two sums use the same wavenumbers)."""
    from mpisph.wavemaker.nearfield import evanescent_wavenumbers, piston_near_field
    period, depth = 2.0, 0.5
    omega = 2 * math.pi / period
    kn = evanescent_wavenumbers(omega, depth, 4000)
    # c_n cos(k_n d) e^(-k_n x) surface elevations per unit stroke, as the theory builds them
    xi1 = -0.5j
    k = -1j * kn
    norm = depth / 2 + np.sin(2 * kn * depth) / (4 * kn)
    c = -omega * xi1 * np.sinh(k * depth) / (k * k * norm)
    eta = -1j * omega / G * c * np.cosh(k * depth) * np.exp(-kn * 0.2)
    # Re(eta e^(i omega t)) = X0 E sin(omega t): eta = -i X0 E with X0 = 1/2
    assert np.sum(eta) == pytest.approx(-0.5j * piston_near_field(omega, depth, 0.2), rel=1e-9)


def test_stokes_bound_harmonic_is_the_textbook_one():
    """a2 = k a^2 (3 - sigma^2) / (4 sigma^3), sigma = tanh kd (Dean & Dalrymple), written differently."""
    for height, period, depth in [(0.11, 2.0, 0.7), (0.1, 1.0, 2.0), (0.02, 4.0, 0.3)]:
        k, a = wavenumber(period, depth), height / 2
        sigma = math.tanh(k * depth)
        assert stokes_second_harmonic(height, period, depth) == pytest.approx(
            k * a * a * (3 - sigma ** 2) / (4 * sigma ** 3), rel=1e-12)


@pytest.mark.parametrize("theory", ["schaffer", "madsen"])
def test_second_order_piston_moves_with_both_harmonics_and_a_squared_ramp(theory):
    period, depth, stroke = 2.0, 0.5, 0.12
    paddle = SecondOrderPiston(stroke, period, depth, ramp_time=4.0, theory=theory)
    height = stroke * piston_height_over_stroke(period, depth)
    x2s, x2c = (schaffer_second_harmonic(height, period, depth) if theory == "schaffer"
                else (madsen_second_harmonic(height, period, depth), 0.0))
    t = 6.0 + np.arange(512) * period / 512  # one period after the ramp
    x = np.array([paddle.position(s) for s in t])
    coef = np.fft.rfft(x) / 256
    # X = (S/2) sin wt + X2s sin 2wt + X2c cos 2wt: rfft gives -i S/2 at bin 1 and X2c - i X2s at bin 2
    # (t0 a whole period)
    assert coef[1] == pytest.approx(-0.5j * stroke, abs=1e-12)
    assert coef[2] == pytest.approx(x2c - 1j * x2s, abs=1e-12)
    assert np.all(np.abs(coef[3:]) < 1e-12)
    # the velocity is the derivative of the position, through the ramp too (central differences, 1e-6 s)
    for s in (0.3, 1.7, 3.9, 5.2):
        assert paddle.velocity(s) == pytest.approx((paddle.position(s + 1e-6) - paddle.position(s - 1e-6)) / 2e-6,
                                                   abs=1e-7)
    # the second harmonic grows with the square of the ramp: at a quarter ramp r = 0.1464
    r = 0.5 * (1 - math.cos(math.pi / 4))
    wt = 2 * math.pi / period * 1.0
    assert paddle.position(1.0) == pytest.approx(r * stroke / 2 * math.sin(wt)
                                                 + r * r * (x2s * math.sin(2 * wt) + x2c * math.cos(2 * wt)),
                                                 rel=1e-12)
    assert paddle.stroke >= 2 * np.abs(x).max()


def test_second_order_piston_from_the_case_and_its_notes():
    case = _case("wavemaker.order=2", "wavemaker.stroke=0")
    paddle = make_wavemaker(case)
    assert isinstance(paddle, SecondOrderPiston)
    assert paddle.height == pytest.approx(0.11, rel=1e-12)  # the stroke from Biesel, the height back
    assert wavemaker_notes(case) == []
    # the full theory by default, Madsen's on request
    x2s, x2c = schaffer_second_harmonic(paddle.height, 2.0, 0.7)
    assert paddle.second == pytest.approx(math.hypot(x2s, x2c), rel=1e-12)
    madsen = make_wavemaker(_case("wavemaker.order=2", "wavemaker.stroke=0",
                                  "wavemaker.second_order_theory=\"madsen\""))
    assert madsen.second == pytest.approx(abs(madsen_second_harmonic(paddle.height, 2.0, 0.7)), rel=1e-12)
    # the seed wave's Ursell number is 6.9: well inside the second-order range
    assert 0.11 * 4.624 ** 2 / 0.7 ** 3 < URSELL_LIMIT


def test_notes_name_the_limit_passed():
    """8 pi^2/3 = 26.3 for Ursell; Miche's 0.142 tanh(kd) and McCowan's 0.78 d for breaking."""
    assert URSELL_LIMIT == pytest.approx(26.32, abs=0.01)
    assert regular_wave_notes(0.05, 2.0, 0.7, G, 2) == []
    long_wave = regular_wave_notes(0.05, 6.0, 0.3, G, 2)  # U = 0.05 * 10.1^2 / 0.027 = 189
    assert len(long_wave) == 1 and "Ursell" in long_wave[0] and "second-order theory" in long_wave[0]
    assert regular_wave_notes(0.05, 6.0, 0.3, G, 1) == []  # not a second-order wave: no Ursell note
    steep = regular_wave_notes(0.25, 1.0, 0.7, G, 1)  # H/L = 0.25/1.56 = 0.16 > 0.142 tanh(2.8)
    assert len(steep) == 1 and "Miche" in steep[0]
    high = regular_wave_notes(0.3, 8.0, 0.35, G, 1)  # long and low: only the depth limit
    assert any("McCowan" in n for n in high)
    assert all("\n" not in n for n in long_wave + steep + high)


# -- irregular waves --------------------------------------------------------------------------------

def test_component_frequencies_are_whole_multiples_of_df():
    f, df = component_frequencies(0.25, 1.5, 200)
    assert df == pytest.approx(0.00625)
    assert np.allclose(f, np.arange(41, 241) * 0.00625, rtol=0, atol=1e-12)


def test_spectrum_shape_vanishes_towards_zero_frequency():
    """exp(-5/4 (fp/f)^4) beats f^-5 as f -> 0: the shape is 0 there, never the NaN of an overflowing
    f^-5 times an underflowed exponential; at fp it is fp^-1 exp(-5/4), exactly the formula."""
    tp = 2.0
    shape = pierson_moskowitz_shape(np.array([0.0, 1e-300, 1e-80, 1e-3, 0.5]), tp)
    assert np.all(np.isfinite(shape))
    assert np.all(shape[:4] == 0.0)
    assert shape[4] == pytest.approx(tp * math.exp(-1.25), rel=1e-14)


@pytest.mark.parametrize("kind", SPECTRA)
def test_irregular_paddle_motion_makes_the_target_spectrum(kind):
    """The spectrum of the elevation the sampled paddle motion makes through Biesel's transfer
    function, |F_j C_j|^2 / (2 df), is the target S(f_j) to 1e-8 (round-off of an FFT over one repeat
    period, in which every component completes whole cycles: no leakage, no window), nothing lies
    between the components, and 4 sqrt(m0) is Hm0 to 0.1% (the spectrum is normalised by the trapezoid
    rule over the components, the sea sums them: the difference is half the two end components'
    energy, here below 1e-4 of m0)."""
    case = _case(*IRREGULAR, f'wavemaker.spectrum="{kind}"')
    motion = make_wavemaker(case)
    f, df = component_frequencies(0.25, 1.5, 200)
    c, leak = _paddle_coefficients(motion, f)
    transfer = np.array([piston_height_over_stroke(1.0 / fj, 0.70) for fj in f])
    estimated = np.abs(transfer * c) ** 2 / (2 * df)
    target = spectrum(f, 0.08, 2.0, 3.3, kind)
    assert np.allclose(estimated, target, rtol=1e-8, atol=1e-10 * target.max())
    assert leak < 1e-9 * np.abs(c).max()
    assert 4 * math.sqrt(np.sum(estimated) * df) == pytest.approx(0.08, rel=1e-3)
    # the same sea read off the progressive field the motion states
    eta = motion.far_field_elevation(np.arange(4096) * motion.repeat_period / 4096, 0.0)
    assert 4 * np.std(eta) == pytest.approx(4 * math.sqrt(np.sum(estimated) * df), rel=1e-9)


def test_random_amplitudes_are_rayleigh_with_the_same_phases():
    """a_j^2 / (2 S df) is exponential with mean 1 under the random-amplitude model: over 2000
    components its mean is 1 within 4 standard errors (4 / sqrt(2000) = 0.09), and its median ln 2
    (half below) within 4 sqrt(0.25 / 2000) = 0.045. The phases are the seed's either way."""
    sets = IRREGULAR[:-1] + ["wavemaker.components=2000", "wavemaker.seed=7"]
    plain, rand = make_wavemaker(_case(*sets)), make_wavemaker(_case(*sets, "wavemaker.random_amplitudes=true"))
    ratio = (rand.wave_amplitude / plain.wave_amplitude) ** 2
    assert abs(ratio.mean() - 1) < 4 / math.sqrt(2000)
    assert abs(np.mean(ratio < math.log(2)) - 0.5) < 4 * math.sqrt(0.25 / 2000)
    assert np.array_equal(plain.phase, rand.phase)
    again = make_wavemaker(_case(*sets))
    other = make_wavemaker(_case(*sets[:-1], "wavemaker.seed=8"))
    assert np.array_equal(again.phase, plain.phase) and not np.allclose(other.phase, plain.phase)


def test_irregular_paddle_repeats_without_drift_within_its_stroke():
    """Drift bound: the motion repeats after 1/df (to 1e-12 m), its mean over a repeat period is 0
    (to 1e-12 of the stroke: every component completes whole cycles), and the stroke the geometry
    gets bounds every excursion over three periods sampled independently (position() at 100 points
    per period of the fastest component, 1.5 Hz), and is no more than 0.5% above the largest of them:
    the search's margin for what lies between its samples, sum |X_j| omega_j^2 dt^2 / 8 with 128
    samples per period, is 0.03% of the stroke here, and this sampling misses at most
    (2 pi / 100)^2 / 8 = 0.05% of a peak."""
    motion = make_wavemaker(_case(*IRREGULAR))
    period = motion.repeat_period
    t = motion.ramp_time + np.linspace(0, 3 * period, int(3 * period * 1.5 * 100))
    x = np.array([motion.position(s) for s in t])
    assert np.abs(x).max() <= 0.5 * motion.stroke
    assert np.abs(x).max() >= 0.995 * 0.5 * motion.stroke
    for s in (5.0, 17.3, 101.0):
        assert motion.position(s + period) == pytest.approx(motion.position(s), abs=1e-12)
    one = motion.ramp_time + np.arange(8192) * period / 8192
    assert abs(np.mean([motion.position(s) for s in one])) < 1e-12 * motion.stroke
    # the ramp: the paddle starts at rest
    assert motion.position(0.0) == 0.0 and motion.velocity(0.0) == 0.0
    h = 1e-6
    for s in (0.5, 2.5, 30.0):
        assert motion.velocity(s) == pytest.approx((motion.position(s + h) - motion.position(s - h)) / (2 * h),
                                                   abs=1e-7)


def test_paddle_series_file(tmp_path):
    motion = make_wavemaker(_case(*IRREGULAR))
    path = tmp_path / "paddle.csv"
    write_paddle_series(path, motion, t_end=3.0, sample_rate=50.0)
    lines = path.read_text().splitlines()
    assert lines[0] + "\n" == HEADER and len(lines) == 1 + 151
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    assert rows[:, 0] == pytest.approx(np.arange(151) / 50.0)
    assert rows[:, 1] == pytest.approx([motion.position(s) for s in rows[:, 0]], rel=1e-8, abs=1e-12)
    assert rows[:, 2] == pytest.approx([motion.velocity(s) for s in rows[:, 0]], rel=1e-8, abs=1e-12)
    assert not list(tmp_path.glob("*.part"))


# -- focused group (NewWave) ------------------------------------------------------------------------

def test_focused_group_crests_at_the_focus_point_and_time():
    """Through the paddle and Biesel's transfer function the linear elevation at (x_f, t_f) is the
    crest A to 1e-7 (FFT round-off), it is the highest elevation along the flume and in time around
    it, and the time series there is A times the spectrum's autocorrelation rho(tau) (integrated on a
    fine grid): the components sum it by the rectangle rule with df = 0.00625 Hz, which by
    Euler-Maclaurin errs only by the end terms (df/2) S(f_end) / m0 for an integrand as smooth as
    this (its numerator and its normalisation one each), 1.3e-4 A here: the bound is twice that."""
    case = _case(*FOCUSED, "wavemaker.f_min=0.25", "wavemaker.f_max=1.5", "wavemaker.components=200")
    motion = make_wavemaker(case)
    f, _ = component_frequencies(0.25, 1.5, 200)
    c, _ = _paddle_coefficients(motion, f)
    assert _elevation_from_paddle(c, f, 12.0, 40.0, 0.70)[0] == pytest.approx(0.08, rel=1e-7)
    along = np.array([_elevation_from_paddle(c, f, x, 40.0, 0.70)[0] for x in np.linspace(0.5, 29.0, 300)])
    assert along.max() <= 0.08 * (1 + 1e-9)
    tau = np.linspace(-5.0, 5.0, 201)
    series = _elevation_from_paddle(c, f, 12.0, 40.0 + tau, 0.70)
    assert series.max() == pytest.approx(0.08, rel=1e-7) and np.argmax(series) == 100
    fine = np.linspace(0.25, 1.5, 20001)
    s = spectrum(fine, 1.0, 2.0, 3.3, "jonswap")
    m0 = np.trapezoid(s, fine)
    rho = np.trapezoid(s * np.cos(2 * np.pi * np.multiply.outer(tau, fine)), fine, axis=1) / m0
    end_terms = 0.5 * 0.00625 * (s[0] + s[-1]) / m0
    assert np.abs(series - 0.08 * rho).max() < 2 * end_terms * 0.08


def test_trough_focused_group_turns_the_linear_part_and_keeps_the_second_order_part():
    """focus_phase = 180 degrees: every component's paddle motion changes sign (its phase moves by pi,
    1e-12), so the linear elevation at the focus is the trough -A (1e-7, the FFT's round-off); the
    second-order motion, a product of two first-order ones, is the crest-focused group's (1e-9 of its
    largest term: the mode sums' round-off)."""
    sets = (*FOCUSED, "wavemaker.f_min=0.3", "wavemaker.f_max=0.8", "wavemaker.components=40")
    crest = make_wavemaker(_case(*sets, "wavemaker.order=2"))
    trough = make_wavemaker(_case(*sets, "wavemaker.order=2", "wavemaker.focus_phase=180.0"))
    assert trough.amplitude == pytest.approx(crest.amplitude, rel=1e-12)
    turned = np.exp(1j * trough.phase) / np.exp(1j * crest.phase)
    assert turned == pytest.approx(-np.ones(turned.size), abs=1e-12)
    assert trough.second_omega == pytest.approx(crest.second_omega, rel=1e-12)
    terms = np.abs(crest.second_amplitude).max()
    assert np.abs(trough.second_amplitude * np.exp(1j * trough.second_phase)
                  - crest.second_amplitude * np.exp(1j * crest.second_phase)).max() < 1e-9 * terms
    f, _ = component_frequencies(0.3, 0.8, 40)
    c, _ = _paddle_coefficients(make_wavemaker(_case(*sets, "wavemaker.focus_phase=180.0")), f)
    assert _elevation_from_paddle(c, f, 12.0, 40.0, 0.70)[0] == pytest.approx(-0.08, rel=1e-7)


def test_second_order_focused_group_starts_at_rest_and_holds_still_after_the_group():
    """The difference pairs have no zero frequency: their motion Y stands at Y(0) at the start (here
    7.6 mm) and creeps at Y'(0) away from the group, and ramped in, that step would send a
    free long wave down the flume. A focused group's second order is Y(t) - Y(0) - Y'(0) t: at rest
    while the ramp acts (within 1e-3 of its excursion: the group's tails, which the focus time's
    check keeps within 5% of the stroke at first order, so 0.25% at second), moving while the group
    passes the paddle, at rest again long after it, where it holds the set-down's volume. The stroke
    bounds the sampled motion. An irregular sea keeps the periodic form (no drift over its repeat
    period)."""
    sets = (*FOCUSED, "wavemaker.f_min=0.3", "wavemaker.f_max=0.8", "wavemaker.components=40", "wavemaker.order=2")
    motion = make_wavemaker(_case(*sets))
    first_order = make_wavemaker(_case(*sets, "wavemaker.order=1"))
    assert abs(float(motion.second_amplitude @ np.sin(motion.second_phase))) > 0.005  # the step taken off
    t = np.linspace(0.0, 100.0, 2001)
    second = np.array([motion.position(s) - first_order.position(s) for s in t])
    excursion = np.abs(second).max()
    assert np.abs(second[t <= motion.ramp_time]).max() < 1e-3 * excursion
    assert np.abs(np.diff(second[(t > 80.0)])).max() < 1e-3 * excursion  # long after the group
    assert abs(second[-1]) > 0.3 * excursion  # displaced by the set-down's volume
    assert motion.stroke >= 2 * np.abs([motion.position(s) for s in np.linspace(0, motion.repeat_period, 20001)]).max()
    irregular = make_wavemaker(_case(*IRREGULAR, "wavemaker.order=2", "wavemaker.components=40",
                                     "wavemaker.f_min=0.3", "wavemaker.f_max=0.8"))
    assert irregular.second_offset == 0.0 and irregular.second_drift == 0.0


def test_focused_group_needs_a_late_enough_focus():
    """A focus too early is refused with the earliest that passes: 0.1 s before it is refused too."""
    with pytest.raises(CaseError, match="raise focus_time to "):
        make_wavemaker(_case(*FOCUSED[:3], "wavemaker.focus_time=6.0"))
    case = _case(*FOCUSED[:3], "wavemaker.focus_time=40.0")
    earliest = earliest_focus_time(make_wavemaker(case), 40.0)
    assert 6.0 < earliest < 40.0
    make_wavemaker(_case(*FOCUSED[:3], f"wavemaker.focus_time={earliest:.1f}"))
    with pytest.raises(CaseError, match=f"raise focus_time to {earliest:.1f} s"):
        make_wavemaker(_case(*FOCUSED[:3], f"wavemaker.focus_time={earliest - 0.1:.1f}"))
    with pytest.raises(CaseError, match="repeat period"):
        make_wavemaker(_case(*FOCUSED[:3], "wavemaker.focus_time=90.0", "wavemaker.components=100"))


# -- the near field -----------------------------------------------------------------------------------

def test_near_field_modes_carry_the_rest_of_the_paddle_volume():
    """The uniform paddle profile is the sum of its modes: F/k + sum_n E_n/k_n = d (the volume the
    paddle displaces per metre of stroke is the progressive wave's plus the evanescent modes'), to
    1e-6 with 20000 modes (the tail falls as 1/n^3); and each k_n solves omega^2 = -g k tan(kd)."""
    depth = 0.7
    for period in (0.8, 2.0, 5.0):
        omega = 2 * math.pi / period
        kn = evanescent_wavenumbers(omega, depth, 20000)
        e = 4 * np.sin(kn * depth) ** 2 / (2 * kn * depth + np.sin(2 * kn * depth))
        total = piston_height_over_stroke(period, depth) / wavenumber(period, depth) + np.sum(e / kn)
        assert total == pytest.approx(depth, rel=1e-6)
        assert np.allclose(omega ** 2 + G * kn[:5] * np.tan(kn[:5] * depth), 0, atol=1e-9)


# -- the absorber -----------------------------------------------------------------------------------

def _absorber(target=None, **kw):
    target = target or Piston(0.1, 2.0, 2.0, depth=0.7)
    args = {"gain": math.sqrt(G / 0.7), "gauge_offset": 0.08, "drift_time": 10.0, "max_correction": 0.05} | kw
    return ActiveAbsorber(target, **args)


@pytest.mark.parametrize("bias", [0.0, 0.004])
def test_absorber_leaves_the_target_when_it_measures_the_target(bias):
    """Measured == target: the paddle follows the target exactly; with a constant gauge bias (its
    reading in still water, taken as its zero) to the round-off of subtracting it, 1e-17 m."""
    absorber = _absorber()
    dt = 1e-3
    for n in range(1, 6001):
        t = n * dt
        velocity, position = absorber.update(t, dt, [bias + absorber.target.elevation(t, 0.08)])
        if bias == 0.0:
            assert position == absorber.target.position(t) and velocity == absorber.target.velocity(t)
        assert position == pytest.approx(absorber.target.position(t), abs=1e-15)
        assert velocity == pytest.approx(absorber.target.velocity(t), abs=1e-15)
    assert abs(absorber.correction) < 1e-15


def test_absorber_correction_of_a_synthetic_reflected_wave():
    """An incoming wave eta_R = A cos(omega t) on top of the target after the ramp: each update gives
    U_c = -sqrt(g/d) (eta_R - m) - D / tau, m the running mean of eta_R and D the integral of the
    previous U_c (to round-off), the paddle moves by the target plus D, and D settles to the
    oscillation that moves with the incoming wave's water, amplitude sqrt(g/d) A / omega, to 2% (the
    limiter's high-passes take 1 / (omega tau)^2 / 2 = 0.5% off it, and its transient has decayed
    by e^-4 after 2 tau)."""
    absorber = _absorber(drift_time=10.0)
    gain, dt, a, omega = math.sqrt(G / 0.7), 1e-3, 0.01, 2 * math.pi / 2.0
    integral, previous, mean = 0.0, 0.0, 0.0
    corrections = []
    for n in range(1, 30001):
        t = n * dt
        reflected = a * math.cos(omega * t) if t >= 2.0 else 0.0
        velocity, position = absorber.update(t, dt, [absorber.target.elevation(t, 0.08) + reflected])
        integral += dt * previous
        if t >= 2.0:
            mean += dt / 10.0 * (reflected - mean)
        expected = -gain * (reflected - mean) - integral / 10.0
        assert velocity - absorber.target.velocity(t) == pytest.approx(expected, abs=1e-12)
        assert position - absorber.target.position(t) == pytest.approx(integral, abs=1e-12)
        previous = expected
        corrections.append(integral)
    late = np.array(corrections[24000:])  # the last three periods
    assert np.ptp(late) / 2 == pytest.approx(gain * a / omega, rel=0.02)


def test_wave_period_tuning_moves_the_paddle_with_the_incoming_wave_at_its_face():
    """absorption_tuning = "wave_period": an incoming wave of the case's period read at the gauge
    moves the paddle by D with (H/S) D, the wave a piston radiates by Biesel's transfer function, equal
    to the incoming amplitude, and with the phase of the wave at the paddle's face, k x_g behind the
    gauge's; with "shallow_water" D radiates G/G0 of it in the gauge's phase. To 2% and 0.01 rad, the
    limiter's high-passes and transient as in the synthetic test above (the same in both)."""
    period, depth, a, dt = 2.0, 0.7, 0.01, 1e-3
    omega = 2 * math.pi / period
    exact_gain = absorption_gain("wave_period", period, depth, G)
    phases = {}
    for tuning in ("wave_period", "shallow_water"):
        case = load_case("run/depadova_test1.toml", overrides=[parse_override("wavemaker.absorption=true"),
                                                               parse_override(f"wavemaker.absorption_tuning={tuning}")])
        absorber = make_wavemaker(case)
        times, corrections = [], []
        for n in range(1, 40001):
            t = n * dt
            reflected = a * math.cos(omega * t) if t >= absorber.start else 0.0
            absorber.update(t, dt, [absorber.target.elevation(t, absorber.gauge_offset) + reflected])
            times.append(t)
            corrections.append(absorber.correction)
        late = slice(-4000, None)  # the last two periods
        t, d = np.array(times[late]), np.array(corrections[late])
        amplitude = 2 * np.mean(d * np.exp(-1j * omega * t))  # d = Re(amplitude exp(i omega t))
        phases[tuning] = np.angle(amplitude)
        radiated = piston_height_over_stroke(period, depth) * abs(amplitude)
        if tuning == "wave_period":
            assert radiated == pytest.approx(a, rel=0.02)
        else:
            assert radiated / a == pytest.approx(math.sqrt(G / depth) / exact_gain, rel=0.02)
    lag = wavenumber(period, depth) * absorber.gauge_offset
    assert (phases["shallow_water"] - phases["wave_period"]) % (2 * math.pi) == pytest.approx(lag, abs=0.01)


def test_two_gauges_read_the_incoming_wave_at_the_paddle_whatever_leaves_it():
    """absorption_tuning = "two_gauges": a field A exp(i(omega t - k x)) + R exp(i(omega t + k x)) at the
    case's period, read at the two still gauges, gives eta_R = Re(R exp(i omega t)), the incoming wave
    at x = 0, for any outgoing A (zero reading for R = 0), and the paddle's displacement then radiates
    the incoming amplitude back in antiphase, -i (H/S) D = R, but for the drift limiter's phase lead.
    To 2e-4 of the wave once the band-pass has settled: the readings are kept 200 a period and
    interpolated linearly, whose error is (pi/200)^2 / 2 = 1.2e-4 of it; the radiated wave to 2% and
    0.01 rad, as for the wave_period tuning above."""
    period, depth, dt = 2.0, 0.7, 1e-3
    omega, k = 2 * math.pi / period, wavenumber(period, depth)
    case = load_case("run/depadova_test1.toml", overrides=[parse_override(s) for s in (
        "wavemaker.absorption=true", 'wavemaker.absorption_tuning="two_gauges"')])
    for outgoing, incoming in ((0.02 * np.exp(0.7j), 0.011 * np.exp(-1.9j)), (0.02 * np.exp(0.7j), 0.0),
                               (0.0, 0.008 * np.exp(2.5j))):
        absorber = make_wavemaker(case)
        x1, x2 = absorber.gauge_positions()
        assert x1 == pytest.approx(depth) and x2 - x1 == pytest.approx(0.5 * math.pi / k)
        errors, times, corrections = [], [], []
        for n in range(0, 40001):
            t = n * dt
            wave = [(outgoing * np.exp(1j * (omega * t - k * x)) + incoming * np.exp(1j * (omega * t + k * x))).real
                    if n else 0.0 for x in (x1, x2)]  # still water at the first reading, the gauges' zero
            absorber.update(t, dt, wave)
            if t > 30.0:  # the band-pass settled (its transient decays as exp(-omega t / 2 Q), 2 s here)
                errors.append(absorber.reflected - (incoming * np.exp(1j * omega * t)).real)
            times.append(t)
            corrections.append(absorber.correction)
        assert np.abs(errors).max() < 2e-4 * max(abs(outgoing), abs(incoming))
        if incoming:
            t, d = np.array(times[-4000:]), np.array(corrections[-4000:])
            amplitude = 2 * np.mean(d * np.exp(-1j * omega * t))
            radiated = 1j * piston_height_over_stroke(period, depth) * amplitude
            assert abs(radiated) == pytest.approx(abs(incoming), rel=0.02)
            # the drift limiter's two high-passes lead by 2 atan(1 / (omega tau))
            lead = 2 * math.atan(1 / (omega * absorber.drift_time))
            assert np.angle(-radiated / incoming) == pytest.approx(lead, abs=0.01)
    assert len(absorber.history) <= 202  # a period of samples, 200 a period
    assert absorber.record_columns[-2:] == ("second gauge x [m]", "second measured eta [m]")


def test_the_separations_band_pass_passes_the_wave_and_damps_other_frequencies():
    """The band-pass of the two-gauge reading: gain 1 and phase 0 at its frequency, and
    1 / sqrt(1 + Q^2 (r - 1/r)^2) at r times it (the second-order resonator's response), to 1e-4 at
    steps of 1e-3 of a 2 s period (the trapezoidal rule's phase error is (omega dt)^2 / 12 = 1e-6), over
    whole periods after its transient."""
    omega = math.pi
    for ratio in (1.0, 1.5, 2.0, 0.5):
        band = BandPass(omega, Separation.BAND_QUALITY)
        t = np.arange(0, 60001) * 1e-3
        y = np.array([band.step(ti, math.cos(ratio * omega * ti)) for ti in t])
        late = (t >= 60.0 - 4 * 2.0 / ratio) & (t < 60.0)  # four whole periods of the input
        response = 2 * np.mean(y[late] * np.exp(-1j * ratio * omega * t[late]))
        expected = 1 / math.sqrt(1 + Separation.BAND_QUALITY**2 * (ratio - 1 / ratio) ** 2)
        assert abs(response) == pytest.approx(expected, abs=1e-3)
        if ratio == 1.0:
            assert abs(response) == pytest.approx(1.0, abs=1e-4) and abs(np.angle(response)) < 1e-4


def test_absorption_reflection_coefficient_of_the_gain_and_the_gauge_phase():
    """The shallow-water gain reflects nothing of long waves (kd = 0.1: under 0.01%), 5.5% of the
    seed's T = 2 s in 0.70 m (kd = 1.1) and 6.7% of T = 1.5 s in 0.5 m; the wave-period gain nothing;
    a phase error phi alone tan(phi / 2)."""
    def shallow(period, depth):
        return absorption_reflection_coefficient(absorption_gain("shallow_water", period, depth, G), period, depth)
    assert shallow(20.0, 0.1) < 1e-4
    assert shallow(2.0, 0.7) == pytest.approx(0.055, abs=0.001)
    assert shallow(1.5, 0.5) == pytest.approx(0.067, abs=0.001)
    exact = absorption_gain("wave_period", 1.5, 0.5, G)
    assert absorption_reflection_coefficient(exact, 1.5, 0.5) < 1e-12
    assert absorption_reflection_coefficient(exact, 1.5, 0.5, phase_error=0.34) == pytest.approx(math.tan(0.17))


def test_absorber_drift_limiter_returns_the_paddle_after_a_step_in_the_level():
    """A step b in the measured level (the water settling by 1 mm) is no wave: the limiter's answer is
    D(t) = -sqrt(g/d) b t e^(-t/tau), which peaks at sqrt(g/d) b tau / e and returns the paddle to its
    target; the discrete update (explicit, dt / tau = 5e-4) follows it to 1% of that peak."""
    absorber = _absorber(target=Still(), drift_time=2.0)
    gain, b, tau = math.sqrt(G / 0.7), 0.001, 2.0
    absorber.update(1e-3, 1e-3, [0.0])  # still water: the gauge's zero
    worst = 0.0
    for n in range(2, 20001):
        t = n * 1e-3
        absorber.update(t, 1e-3, [b])
        step_age = t - 1e-3
        worst = max(worst, abs(absorber.correction + gain * b * step_age * math.exp(-step_age / tau)))
    peak = gain * b * tau / math.e
    assert worst < 0.01 * peak
    assert abs(absorber.correction) < 2e-3 * peak  # back: at t = 10 tau the answer is e 10 e^-10 = 1.2e-3 of the peak


def test_absorber_drift_limiter_bounds_the_correction():
    """A gauge that reads 1 cm high for ever, with a limiter too slow to help (tau = 1000 s), would push
    the paddle away at sqrt(g/d) 0.01 = 3.7 cm/s; the correction stops at D_max = 5 cm and pushes no further."""
    absorber = _absorber(target=Still(), drift_time=1000.0)
    absorber.update(1e-3, 1e-3, [0.0])
    for n in range(2, 20001):
        absorber.update(n * 1e-3, 1e-3, [0.01])
        assert abs(absorber.correction) <= 0.05
    assert absorber.correction == pytest.approx(-0.05) and absorber.correction_velocity == 0.0
    assert absorber.stroke == pytest.approx(0.1)  # the geometry lays the bed for the bound


@pytest.mark.parametrize("delay", [0.0, 0.05])
def test_absorber_state_restores_exactly_through_json(delay):
    """A restart continues bitwise, the delayed readings of the wave-period tuning included."""
    first, second = _absorber(delay=delay), _absorber(delay=delay)
    rng = np.random.default_rng(3)
    measured = rng.normal(0.0, 0.01, 6000)
    for n in range(1, 3001):
        first.update(n * 1e-3, 1e-3, [measured[n - 1]])
    second.restore(json.loads(json.dumps(first.state())))
    assert second.state() == first.state()
    for n in range(3001, 6001):
        a = first.update(n * 1e-3, 1e-3, [measured[n - 1]])
        b = second.update(n * 1e-3, 1e-3, [measured[n - 1]])
        assert a == b  # bitwise
    assert first.position(6.0004) == second.position(6.0004)


# -- the damping function ---------------------------------------------------------------------------

def test_damping_reduces_velocities_by_the_stated_factor_inside_the_zone_only():
    x = np.array([0.5, 3.0, 3.5, 4.0, 4.5, 5.0, 6.0, 3.9, 4.2])
    kind = np.array([FLUID] * 7 + [WALL, WALL], dtype=np.int8)
    rng = np.random.default_rng(0)
    u, w = rng.normal(size=9), rng.normal(size=9)
    x0, u0, w0, kind0 = x.copy(), u.copy(), w.copy(), kind.copy()
    mass = np.full(9, 0.4)
    damp_velocities(x.size, kind, x, u, w, 3.0, 5.0, 10.0, 0.01)
    s = np.clip((x - 3.0) / 2.0, 0.0, 1.0)
    factor = np.where(kind == FLUID, np.maximum(0.0, 1.0 - 0.01 * 10.0 * s * s), 1.0)
    assert np.allclose(u, u0 * factor, rtol=1e-15, atol=0) and np.allclose(w, w0 * factor, rtol=1e-15, atol=0)
    assert u[0] == u0[0] and u[1] == u0[1]  # before and at the zone's start: untouched
    assert factor[5] == factor[6] == pytest.approx(0.9)  # full strength from x_end to the wall
    assert np.array_equal(u[7:], u0[7:]) and np.array_equal(w[7:], w0[7:])  # walls untouched
    assert np.array_equal(x, x0) and np.array_equal(kind, kind0) and np.all(mass == 0.4)


def test_damping_is_the_friction_rate_beyond_the_zone():
    """Per unit time the factor is dv/dt = -beta v: 2 s at beta = 2/s and dt = 1e-4 s leaves e^-4 of the
    velocity, to 1e-3 relative ((1 - beta dt)^n against the exponential: n (beta dt)^2 / 2 = 4e-4)."""
    x, kind = np.array([10.0]), np.array([FLUID], dtype=np.int8)
    u, w = np.array([1.0]), np.array([-0.5])
    for _ in range(20000):
        damp_velocities(1, kind, x, u, w, 2.0, 5.0, 2.0, 1e-4)
    assert u[0] == pytest.approx(math.exp(-4.0), rel=1e-3) and w[0] == pytest.approx(-0.5 * math.exp(-4.0), rel=1e-3)


# -- bad input --------------------------------------------------------------------------------------

BAD_INPUT = [
    ("no-energy-in-range", IRREGULAR[:3] + ["wavemaker.f_min=0.49", "wavemaker.f_max=0.51"], "hold only"),
    ("tp-outside-range", IRREGULAR[:3] + ["wavemaker.f_min=0.6", "wavemaker.f_max=1.5"], "move the range"),
    ("range-reversed", IRREGULAR[:3] + ["wavemaker.f_min=1.0", "wavemaker.f_max=0.8"], "widen the frequency range"),
    ("too-few-components", IRREGULAR[:5] + ["wavemaker.components=3"], "raise wavemaker.components"),
    ("f-max-beyond-piston-theory", IRREGULAR[:4] + ["wavemaker.f_max=15.0", "wavemaker.components=2000"],
     "lower wavemaker.f_max"),
    ("stroke-beyond-the-flume", IRREGULAR + ["wavemaker.hm0=0.5", "geometry.length=1.5",
                                             "geometry.bottom_x=[0.0]", "geometry.bottom_z=[0.0]"], "lower the waves"),
    ("madsen-irregular", IRREGULAR + ["wavemaker.order=2", 'wavemaker.second_order_theory="madsen"'],
     "use second_order_theory = 'schaffer'"),
    ("second-order-still-paddle", ['wavemaker.kind="none"', "wavemaker.order=2"], "use wavemaker.order = 1"),
    ("second-order-sea-absorbing", IRREGULAR + ["wavemaker.order=2", "wavemaker.absorption=true"],
     "use wavemaker.order = 1 or absorption = false"),
    ("second-order-too-short", ["wavemaker.order=2", "wavemaker.period=0.05", "wavemaker.stroke=0"],
     "use a longer period"),
    ("focus-beyond-the-wall", FOCUSED[:2] + ["wavemaker.focus_x=40.0"], "focus the group inside the flume"),
    ("focus-too-early", FOCUSED[:3] + ["wavemaker.focus_time=6.0"], "raise focus_time"),
    ("absorbing-still-paddle", ['wavemaker.kind="none"', "wavemaker.absorption=true"],
     "set wavemaker.absorption_max_correction"),
    ("absorption-gauge-far", ["wavemaker.absorption=true", "wavemaker.absorption_gauge_offset=9.0",
                              "geometry.length=12.0", "geometry.bottom_x=[0.0]", "geometry.bottom_z=[0.0]"],
     "lower wavemaker.absorption_gauge_offset"),
    ("switch-not-boolean", ['wavemaker.absorption="yes"'], "must be true or false"),
    ("two-gauges-three-values", ["wavemaker.absorption=true", 'wavemaker.absorption_tuning="two_gauges"',
                                 "wavemaker.absorption_gauges=[1.0, 1.5, 2.0]"], "give two x"),
    ("two-gauges-out-of-order", ["wavemaker.absorption=true", 'wavemaker.absorption_tuning="two_gauges"',
                                 "wavemaker.absorption_gauges=[2.0, 1.5]"], "give x1 < x2"),
    ("two-gauges-in-the-paddles-reach", ["wavemaker.absorption=true", 'wavemaker.absorption_tuning="two_gauges"',
                                         "wavemaker.absorption_gauges=[0.05, 1.0]"], "beyond the paddle's reach"),
    ("two-gauges-half-a-wavelength-apart", ["wavemaker.absorption=true", 'wavemaker.absorption_tuning="two_gauges"',
                                            "wavemaker.absorption_gauges=[1.0, 3.5]"], "space them about a quarter"),
    ("gauges-without-two-gauges", ["wavemaker.absorption=true", "wavemaker.absorption_gauges=[1.0, 1.5]"],
     "set the tuning or remove the gauges"),
    ("damping-start-after-end", ["damping.x_start=25.0", "damping.x_end=20.0"], "give the zone's start"),
    ("damping-beyond-the-wall", ["damping.x_start=25.0", "damping.x_end=31.0"], "end the zone at the wall"),
]


@pytest.mark.parametrize("sets, fix", [c[1:] for c in BAD_INPUT], ids=[c[0] for c in BAD_INPUT])
def test_bad_wave_input_is_a_case_error_naming_the_fix(sets, fix):
    with pytest.raises(CaseError) as info:
        make_wavemaker(_case(*sets))
    assert fix in str(info.value) and "\n" not in str(info.value)


def test_bad_wave_input_on_the_command_line_exits_2_writing_nothing(tmp_path, capfd):
    from mpisph.cli import main

    out = tmp_path / "out"
    sets = [arg for s in BAD_INPUT[0][1] for arg in ("--set", s)]
    code = main([FLUME, "--out", str(out), "--quiet", *sets])
    err = capfd.readouterr().err
    assert code == 2 and err.startswith("mpisph: error: ") and len(err.strip().splitlines()) == 1
    assert "hold only" in err and not out.exists()


def test_defaults_keep_every_case_in_run_as_it_was():
    """The new keys' defaults: no damping zone, first order, no absorption; the seed's Test 1 piston."""
    wm, damping = SCHEMA["wavemaker"], SCHEMA["damping"]
    assert wm["kind"].default == "none" and wm["order"].default == 1 and wm["absorption"].default is False
    assert damping["x_start"].default == 0.0 and damping["x_end"].default == 0.0
    assert tuple(wm["spectrum"].choices) == SPECTRA
    assert tuple(wm["second_order_theory"].choices) == THEORIES
    paddle = make_wavemaker(_case(path="run/depadova_test1.toml"))
    assert type(paddle) is Piston and paddle.stroke == pytest.approx(0.1174, abs=5e-4)
    sim = Simulation(_case(path="run/still_water.toml"), MPI.COMM_SELF, log=lambda m: None)
    assert sim.absorber is None and sim.damping is None


# -- short SPH runs ---------------------------------------------------------------------------------

# A 2.4 m flat flume closed by a wall, 0.4 m deep, dx = 0.04 m: T = 1.4 s makes L = 2.39 m, so the
# flume is one wavelength long, the second sloshing mode, and a wave re-reflected at the paddle
# returns in phase: the standing wave grows unless the paddle absorbs it. The group velocity
# (1.30 m/s) brings the reflection back to the paddle after 3.7 s.
CLOSED_FLUME = """
[case]
name = "closed_flume"
[geometry]
kind = "flume"
length = 2.4
height = 0.8
water_depth = 0.4
bottom_x = [0.0]
bottom_z = [0.0]
boundary_layers = 6
[particles]
dx = 0.04
[physics]
alpha = 0.01
[integrator]
scheme = "symplectic"
[wavemaker]
kind = "piston"
height = 0.04
period = 1.4
ramp_periods = 1.0
[gauges]
sample_rate = 25.0
elevation_x = [0.3, 2.3]
"""


def _closed_flume_run(t_end, *sets):
    case = load_case(text=CLOSED_FLUME, overrides=[parse_override(s) for s in (f"run.t_end={t_end}", *sets)])
    sim = Simulation(case, MPI.COMM_WORLD, log=lambda m: None)
    return sim, np.array(run_in_memory(sim).gauge_rows)


def _height(rows, column, start, end):
    window = (rows[:, 0] >= start) & (rows[:, 0] < end)
    return float(np.ptp(rows[window, column]))


@pytest.fixture(scope="module")
def closed_flume_without_absorption():
    return _closed_flume_run(10.0)


@pytest.mark.timeout(300)
def test_absorption_stops_the_standing_wave_growing(closed_flume_without_absorption):
    """The incident height H_i at x = 0.3 m before the reflection is back (1.5-3.5 s): with no
    re-reflection at the paddle the wall sees at most 2 H_i (one reflection, less the SPH's damping
    on the way). Without absorption the resonant flume piles the re-reflections up beyond that by
    8-10 s; with it the wall stays below 2 H_i, and below 0.8 of the unabsorbed height (a paddle that
    absorbed nothing would give the same height, to the few per cent the SPH heights scatter)."""
    _, plain = closed_flume_without_absorption
    sim, absorbing = _closed_flume_run(10.0, "wavemaker.absorption=true")
    incident = _height(absorbing, 1, 1.5, 3.5)
    assert incident == pytest.approx(_height(plain, 1, 1.5, 3.5), rel=0.05)  # the same wave comes out
    grown, absorbed = _height(plain, 2, 8.0, 10.0), _height(absorbing, 2, 8.0, 10.0)
    assert grown > 2 * incident > absorbed
    assert absorbed < 0.8 * grown
    assert sim.removed == 0 and abs(sim.absorber.correction) < sim.absorber.max_correction


@pytest.mark.timeout(300)
def test_damping_zone_conserves_particles_and_mass_and_damps(closed_flume_without_absorption):
    """The last metre of the closed flume as a damping zone: no particle lost or added, the mass to
    round-off, and the standing wave at the wall (inside the zone) lower than in the undamped flume."""
    _, plain = closed_flume_without_absorption
    sim, damped = _closed_flume_run(6.0, "damping.x_start=1.4", "damping.x_end=2.4", "damping.strength=10.0")
    assert sim.removed == 0
    assert np.array_equal(np.bincount(sim.fields["kind"], minlength=3), sim.initial_counts)
    assert float(sim.fields["mass"].sum()) == pytest.approx(sim.initial_mass, rel=1e-15)
    assert _height(damped, 2, 4.0, 6.0) < 0.8 * _height(plain, 2, 4.0, 6.0)


# 1.5 m of 0.3 m deep water at dx = 0.05 m, absorbing from 0.1 s on, a damping zone over its last half metre
TINY_FLUME = """
[case]
name = "tiny_absorbing_flume"
[geometry]
kind = "flume"
length = 1.5
height = 0.6
water_depth = 0.3
bottom_x = [0.0]
bottom_z = [0.0]
boundary_layers = 6
[particles]
dx = 0.05
[integrator]
scheme = "symplectic"
[wavemaker]
kind = "piston"
height = 0.03
period = 1.0
ramp_periods = 0.1
absorption = true
absorption_tuning = "wave_period"
[damping]
x_start = 1.0
x_end = 1.5
[gauges]
elevation_x = [0.5]
[run]
checkpoint_interval = 0.2
progress_interval = 0.0
"""


def _final(run_dir):
    state, _ = load_checkpoint(run_dir)
    _, fields = read_snapshot(complete_checkpoints(run_dir)[-1])
    order = np.argsort(fields["gid"])
    return state, {k: fields[k][order] for k in FIELDS}


@pytest.mark.mpi
@pytest.mark.timeout(400)
@pytest.mark.parametrize("tuning", ["wave_period", "two_gauges"])
def test_absorbing_damped_run_is_bitwise_on_1_and_2_ranks_and_through_a_restart(tmp_path, tuning):
    """The absorber's gauge is read in global-id order and summed, so 1 and 2 ranks give bitwise the
    same run; its state (the delayed readings of either tuning too) is in the checkpoint, so a restart
    continues bitwise. paddle.csv holds the
    target motion at the gauges' rate, absorber.csv the paddle's actual motion and readings at every
    gauge sample; the run keeps every particle and its mass."""
    case = tmp_path / "tiny.toml"
    case.write_text(TINY_FLUME.replace('absorption_tuning = "wave_period"', f'absorption_tuning = "{tuning}"'))
    runs = {}
    for name, ranks, t_end in (("one", 1, 0.4), ("two", 2, 0.4), ("restarted", 2, 0.2)):
        proc = run_mpisph([case, "--out", tmp_path / name, "--t-end", t_end, "--quiet"], ranks=ranks, timeout=150)
        assert proc.returncode == 0, proc.stderr
    proc = run_mpisph(["--restart", tmp_path / "restarted", "--t-end", 0.4, "--quiet"], ranks=2, timeout=150)
    assert proc.returncode == 0, proc.stderr
    for name in ("one", "two", "restarted"):
        runs[name] = _final(tmp_path / name)
    state, fields = runs["one"]
    assert state["step"] > 400 and state["absorber"]["correction_velocity"] != 0.0
    assert len(state["absorber"]["history"]) > 1
    for name in ("two", "restarted"):
        assert runs[name][0] == state, name
        for key in FIELDS:
            assert np.array_equal(runs[name][1][key], fields[key]), f"{key} differs in the {name} run"
    rows = np.loadtxt(tmp_path / "restarted" / "paddle.csv", delimiter=",", skiprows=1)
    paddle = make_wavemaker(load_case(tmp_path / "one" / "case.toml")).target
    assert rows.shape == (21, 3) and rows[-1, 0] == pytest.approx(0.4)
    # written with 9 significant digits
    assert rows[:, 1] == pytest.approx([paddle.position(t) for t in rows[:, 0]], rel=1e-8, abs=1e-15)
    # absorber.csv: a row at every gauge sample, the same bits on 1 and 2 ranks and through the restart
    # (which drops the rows after its checkpoint and writes them again)
    record = (tmp_path / "one" / "absorber.csv").read_text()
    for name in ("two", "restarted"):
        assert (tmp_path / name / "absorber.csv").read_text() == record, name
    header, *lines = record.splitlines()
    assert header.split(",") == list(make_wavemaker(load_case(tmp_path / "one" / "case.toml")).record_columns)
    absorbed = np.array([line.split(",") for line in lines], dtype=float)
    gauge_times = np.loadtxt(tmp_path / "one" / "gauges.csv", delimiter=",", skiprows=1)[:, 0]
    assert np.array_equal(absorbed[:, 0], gauge_times)
    # the paddle stands at its target plus the correction, the gauge the offset in front of it (6 digits;
    # the times' 6 decimals put the target up to 5e-7 s times its 0.1 m/s off)
    assert absorbed[:, 1] == pytest.approx([paddle.position(t) for t in absorbed[:, 0]] + absorbed[:, 3],
                                           rel=1e-5, abs=1e-7)
    if tuning == "two_gauges":  # the two gauges stand still, a water depth and a quarter wavelength further out
        assert np.all(absorbed[:, 4] == 0.3) and np.all(absorbed[:, 9] > 0.3)
    else:  # the gauge moves with the paddle
        offset = absorbed[:, 4] - absorbed[:, 1]
        assert offset == pytest.approx(np.full(offset.size, offset[0]), abs=1e-6) and offset[0] > 0.0
    # after the ramp the correction takes eta_R = measured - target, held back by the tuning's delay
    assert np.any(absorbed[:, 7] != 0.0) and np.all(absorbed[absorbed[:, 0] < 0.1, 7] == 0.0)
    summary = json.loads((tmp_path / "two" / "summary.json").read_text())
    assert summary["fluid_particles_removed"] == 0
    assert summary["mass_end_kg_per_m"] == pytest.approx(summary["mass_start_kg_per_m"], rel=1e-15)


WAVE_KEYS = [k for k in SCHEMA["wavemaker"] if k != "kind"]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["piston", "irregular", "focused", "none"]), st.data())
def test_any_in_range_wave_keys_give_a_motion_or_a_case_error(kind, data):
    """Every in-range value of the wavemaker keys, and the damping zone's, ends in a paddle motion
    (with its notes, and a stroke the flume holds) or in a one-line CaseError: never anything else."""
    sets = [f'wavemaker.kind="{kind}"']
    for key in data.draw(st.lists(st.sampled_from(WAVE_KEYS), max_size=5, unique=True)):
        spec = SCHEMA["wavemaker"][key]
        if spec.type is bool:
            value = data.draw(st.booleans())
        elif spec.choices:
            value = data.draw(st.sampled_from(spec.choices))
        elif spec.type is int:
            value = data.draw(st.integers(int(spec.low), int(min(spec.high, 3000))))
        elif spec.type is list:  # the two-gauge absorber's x, any count, order and place
            value = data.draw(st.lists(st.floats(0.0, 20.0), max_size=3))
        else:
            low = spec.low + (1e-6 if spec.low_open else 0.0)
            value = data.draw(st.one_of(st.floats(low, spec.high), st.floats(low, min(spec.high, 3.0))))
        sets.append(f"wavemaker.{key}={json.dumps(value)}")
    sets += [f"damping.x_start={data.draw(st.floats(0.0, 35.0))}", f"damping.x_end={data.draw(st.floats(0.0, 35.0))}"]
    try:
        case = _case(*sets, "geometry.length=12.0", "geometry.bottom_x=[0.0]", "geometry.bottom_z=[0.0]")
        paddle = make_wavemaker(case)
    except CaseError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert all("\n" not in note for note in wavemaker_notes(case))
    assert 0 <= paddle.stroke < 6.0 and math.isfinite(paddle.position(7.3)) and math.isfinite(paddle.velocity(7.3))
