"""The irregular-wave analysis (spectra, wave-by-wave statistics, reflection, second harmonics and the
--spectra / --reflection command) against synthetic signals whose answers are known.

Records are sampled as the solver samples (test_analysis.sample_times: 50 Hz, each sample up to half
a millisecond late) and, where they go through a run directory, written with six significant
digits by test_analysis.write_run.
"""

import csv
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from test_analysis import FLAT, JITTER, RATE, make_case, run_analysis, sample_times, write_run

from mpisph import analysis
from mpisph.config import load_case
from mpisph.errors import CaseError
from mpisph.wavemaker.linear import wavenumber
from mpisph.wavemaker.spectra import spectral_moment, spectrum
from conftest import assert_bad_input_refused

DEPTH = 0.7
HM0, TP, GAMMA = 0.08, 1.5, 3.3
MAX_STEP = 1.0 / RATE + JITTER  # the longest interval between two solver samples


def six_digits(values):
    return np.array([float(f"{v:.6g}") for v in values])


def whole_record(t):
    return analysis.Window(float(t[0]), float(t[-1]), 0, True, float(t[0]))


# -- synthetic seas ------------------------------------------------------------------------------
def jonswap_components(duration, seed, f_range=(0.0, 2.5)):
    """Frequencies n / duration in (f_min, f_max], amplitudes sqrt(2 S df) of the JONSWAP target,
    random phases: the record repeats every `duration` s and its variance is sum S df = m0 exactly."""
    df = 1.0 / duration
    f = np.arange(round(f_range[0] / df) + 1, round(f_range[1] / df) + 1) * df
    s = spectrum(f, HM0, TP, GAMMA)
    phases = np.random.default_rng(seed).uniform(0.0, 2 * math.pi, f.size)
    return f, s, np.sqrt(2 * s * df), phases


def progressive(f, amplitudes, phases, direction=1.0):
    """eta(x, t) = sum a cos(2 pi f t - direction k(f) x + phase), evaluated in blocks of samples."""
    k = np.array([wavenumber(1.0 / fi, DEPTH) for fi in f])

    def eta(x, t):
        out = np.empty(t.size)
        for i in range(0, t.size, 2000):
            arg = 2 * math.pi * np.outer(t[i:i + 2000], f) - direction * k * x + phases
            out[i:i + 2000] = np.cos(arg) @ amplitudes
        return out

    return eta


# -- Welch's spectrum ----------------------------------------------------------------------------
def test_welch_spectrum_of_a_sine_holds_its_variance_at_its_frequency():
    """A sine between bins: m0 = a^2 / 2 but for each segment's plain mean, removed before the window,
    which moves m0 by its square, at most (a / (pi n))^2 for n cycles a segment: 2 / (pi n)^2 of m0
    (2.9e-3 here); resampling and rounding add < 1e-4. The peak bin is the nearest, within half a bin; the
    parabola through ln S moves it to within 0.05 bin of the true frequency: a Hann main lobe is nearly
    Gaussian, for which the estimate is exact."""
    a, frequency, segment = 0.05, 0.5 + 0.3 / 16.0, 16.0
    t = sample_times(400.0)
    eta = six_digits(a * np.cos(2 * math.pi * frequency * t + 0.3))
    spec = analysis.welch_spectrum(t, eta, segment, rate=RATE)
    assert spec.resolution == pytest.approx(1 / segment) and spec.f[-1] == pytest.approx(RATE / 2)
    stats = analysis.sea_state(spec)
    removed_mean = 2 / (math.pi * frequency * segment) ** 2
    assert stats["m0"] == pytest.approx(a * a / 2, rel=removed_mean + 1e-4)
    assert abs(1 / stats["tp"] - frequency) <= 0.5 * spec.resolution
    assert abs(1 / stats["tp_parabolic"] - frequency) <= 0.05 * spec.resolution


def test_welch_degrees_of_freedom():
    """Percival & Walden's closed form for Hann segments at 50% overlap, 36 K^2 / (19 K - 1), to
    rounding; and the scatter of white-noise estimates, nu = 2 <S>^2 / var S, over 1000 records of 9
    segments (127 bins each, adjacent ones correlated by 4/9). The sample variance of ~6e4 effectively
    independent chi-square values is within 0.6% (one standard deviation); 2.5% is four, and still
    tells the formula (17.15) from 2 K (18, 5% off) and from non-overlapping segments (9)."""
    for k in range(1, 12):
        assert analysis.welch_dof(k, 256) == pytest.approx(36 * k * k / (19 * k - 1), rel=1e-12)
    rng = np.random.default_rng(7)
    samples, segments = 256, 9
    t = np.arange(samples * (segments + 1) // 2) / RATE
    ratios = []
    for _ in range(1000):
        spec = analysis.welch_spectrum(t, rng.normal(size=t.size), samples / RATE, rate=RATE)
        ratios.append(spec.density[2:-1] / (2.0 / RATE))  # white noise of unit variance: S = 2 / fs
    assert spec.segments == segments
    ratios = np.concatenate(ratios)
    measured = 2 * ratios.mean() ** 2 / ratios.var()
    assert measured == pytest.approx(spec.dof, rel=0.025)


def test_chi_square_quantiles_match_the_tables():
    """Wilson & Hilferty against the tables (Abramowitz & Stegun 26.8): chi2 at 0.025 and 0.975 for
    nu = 10 are 3.247 and 20.483, for nu = 100 74.222 and 129.561; their error is below 1% from nu = 10."""
    z = analysis.spectra.NORMAL_QUANTILE_975
    for nu, low, high in ((10, 3.247, 20.483), (100, 74.222, 129.561)):
        assert analysis.chi_square_quantile(nu, -z) == pytest.approx(low, rel=0.01)
        assert analysis.chi_square_quantile(nu, z) == pytest.approx(high, rel=0.01)


def test_jonswap_record_gives_its_hm0_tp_and_mean_periods():
    """A JONSWAP sea (Hm0 0.08 m, Tp 1.5 s, gamma 3.3) synthesised with seed 11 over 600 s, analysed
    with 20 s segments (57 of them, fp at bin 13.3). Its variance is the target's m0 exactly, so Hm0
    differs only by how the Hann-weighted segments sample the wave groups: 0.3-0.7% over six seeds
    tried, 2% asked. Tp: within one bin of 1 / Tp. Tm01, Tm02: the Welch spectrum is the target
    smoothed by the window's main lobe, which adds m0 df^2 / 3 to m2 (0.3%), within the same 2%."""
    f, s, amplitudes, phases = jonswap_components(600.0, seed=11)
    t = sample_times(600.0, seed=11)
    eta = six_digits(progressive(f, amplitudes, phases)(3.0, t))
    spec = analysis.welch_spectrum(t, eta, 20.0, rate=RATE)
    stats = analysis.sea_state(spec)
    assert stats["hm0"] == pytest.approx(HM0, rel=0.02)
    assert abs(1 / stats["tp"] - 1 / TP) <= spec.resolution
    m0, m1, m2 = (spectral_moment(f, s, n) for n in (0, 1, 2))
    assert stats["tm01"] == pytest.approx(m0 / m1, rel=0.02)
    assert stats["tm02"] == pytest.approx(math.sqrt(m0 / m2), rel=0.02)
    # the density integrates to the record's variance, within the same group sampling
    assert stats["m0"] == pytest.approx(np.var(eta), rel=0.04)


def test_target_spectrum_only_for_an_irregular_wavemaker():
    """The target is the case's spectrum over the paddle's component range (by default 0.5 to 3 times
    1/tp), holding Hm0^2 / 16 there (to the trapezoid rule's normalisation), and zero outside it."""
    f = np.linspace(0.0, 5.0, 401)
    wavemaker = {"kind": "irregular", "spectrum": "jonswap", "hm0": 0.1, "tp": 2.0, "gamma": 2.0,
                 "f_min": 0.0, "f_max": 0.0}
    target = analysis.target_spectrum(SimpleNamespace(wavemaker=SimpleNamespace(**wavemaker)), f)
    inside = (f >= 0.25) & (f <= 1.5)
    assert np.array_equal(target[inside], spectrum(f[inside], 0.1, 2.0, 2.0, "jonswap"))
    assert np.all(target[~inside] == 0.0)
    assert spectral_moment(f[inside], target[inside], 0) == pytest.approx(0.1**2 / 16, rel=1e-12)
    assert analysis.target_spectrum(make_case(bottom=FLAT), f) is None  # a piston
    focused = SimpleNamespace(**{**wavemaker, "kind": "focused"})
    assert analysis.target_spectrum(SimpleNamespace(wavemaker=focused), f) is None
    unknown = SimpleNamespace(**{**wavemaker, "spectrum": "tma"})
    with pytest.raises(CaseError, match="wavemaker.spectrum"):
        analysis.target_spectrum(SimpleNamespace(wavemaker=unknown), f)


# -- wave by wave --------------------------------------------------------------------------------
def test_zero_crossing_waves_of_a_sine_are_exact():
    """Every wave of a sampled sine, up- or down-crossing: H = 2a less the sampled crest and trough's
    miss, at most 1 - cos(omega dt_max / 2) of each (5.2e-4 with the 20.5 ms longest step); T to 1e-5
    relative: each crossing is interpolated on a chord where the sine is straight to third order
    (error ~ omega^2 dt^3 / 24 = 1e-6 s). Mean level and set-up: the trapezoid mean over whole periods
    (test_analysis: 1e-3 of the height)."""
    a, period, setup, still = 0.05, 2.0, 0.003, 0.7
    t = sample_times(40.0)
    eta = six_digits(setup + a * np.sin(2 * math.pi * t / period + 0.4))
    window = analysis.Window(1.0, 39.0, 19, True, 1.0)
    miss = 1 - math.cos(math.pi * MAX_STEP / period)
    for direction in ("down", "up"):
        result = analysis.wave_by_wave(t, eta, window, still, direction)
        assert result["waves"] == 18, direction
        assert np.all(result["heights"] <= 2 * a * (1 + 1e-5))
        assert np.all(result["heights"] >= 2 * a * (1 - miss))
        assert np.allclose(result["periods"], period, rtol=1e-5)
        assert result["h13"] == pytest.approx(2 * a, rel=miss)
        assert result["tz"] == pytest.approx(period, rel=1e-5)
        assert result["setup"] == pytest.approx(setup, abs=1e-3 * a)
        assert result["mean_level"] == pytest.approx(still + setup, abs=1e-3 * a)


def test_down_and_up_crossings_pair_crests_with_different_troughs():
    """Worked by hand: crests 1, 3, 2 and troughs -2, -1, -3 at unit time steps. The up-crossing waves
    are the samples (0 3 0 -1) and (0 2 0 -3), heights 4 and 5; the down-crossing ones (0 -2 0 3) and
    (0 -1 0 2), heights 5 and 3. Crossings fall on whole times, four apart."""
    e = np.array([0, 1, 0, -2, 0, 3, 0, -1, 0, 2, 0, -3, 0], dtype=float)
    t = np.arange(e.size, dtype=float)
    up = analysis.zero_crossing_waves(t, e, 0.0, 0.0, "up")
    down = analysis.zero_crossing_waves(t, e, 0.0, 0.0, "down")
    assert up[0].tolist() == [4.0, 5.0] and down[0].tolist() == [5.0, 3.0]
    assert up[1].tolist() == [4.0, 4.0] and down[1].tolist() == [4.0, 4.0]
    assert np.array_equal(analysis.zero_upcrossing_waves(t, e, 0.0, 0.0)[0], up[0])


def test_height_statistics_of_known_waves():
    heights = np.array([3.0, 9.0, 1.0, 7.0, 5.0, 8.0, 2.0, 6.0, 4.0])
    periods = np.arange(1.0, 10.0)
    s = analysis.height_statistics(heights, periods)
    assert s["h13"] == 8.0 and s["t13"] == pytest.approx((2 + 6 + 4) / 3)  # the three highest: 9, 8, 7
    assert s["hmax"] == 9.0 and s["hmean"] == 5.0 and s["tz"] == 5.0 and s["waves"] == 9
    assert s["hrms"] == pytest.approx(math.sqrt(285 / 9))
    assert analysis.rayleigh_exceedance(2.0, 2.0) == pytest.approx(math.exp(-1))


def narrow_band_record(duration, seed, rate=25.0, f0=0.5, width=0.05, m0=1e-4):
    """A Gaussian spectrum about f0 of relative width 0.05, deterministic amplitudes, random phases,
    by an inverse FFT on an even grid: m0 exactly."""
    n = int(duration * rate)
    f = np.fft.rfftfreq(n, 1 / rate)
    s = np.exp(-0.5 * ((f - f0) / (width * f0)) ** 2)
    s *= m0 / (s.sum() * f[1])
    phases = np.random.default_rng(seed).uniform(0, 2 * math.pi, f.size)
    eta = np.fft.irfft(np.sqrt(2 * s * f[1]) * np.exp(1j * phases) * n / 2, n)
    return np.arange(n) / rate, eta


def test_narrow_band_heights_follow_rayleigh():
    """Rayleigh (Longuet-Higgins 1952): H1/3 = 1.416 Hrms = 4.004 sqrt(m0), P(H > Hrms) = exp(-1).
    About 5000 waves of a narrow-band sea (relative width 0.05, 25 samples a second, so a sampled crest
    is at most 2e-3 low). Bandwidth lowers the heights by 0.3% (Naess 1985: Hrms^2 = 4 m0 (1 - rho(T/2)));
    H1/3 scatters by 0.5% between seeds (twelve tried), so 2%; Hrms, tied to the record's exact
    variance, within 1%; the fraction above Hrms (binomial and group scatter 0.006) within 0.02."""
    m0 = 1e-4
    t, eta = narrow_band_record(10000.0, seed=5, m0=m0)
    result = analysis.wave_by_wave(t, eta, whole_record(t))
    assert result["waves"] > 4500
    assert analysis.RAYLEIGH_H13_OVER_HRMS == pytest.approx(1.416, abs=5e-4)  # the textbook figure
    assert result["h13"] == pytest.approx(analysis.RAYLEIGH_H13_OVER_HRMS * math.sqrt(8 * m0), rel=0.02)
    assert result["hrms"] == pytest.approx(math.sqrt(8 * m0), rel=0.01)
    assert np.mean(result["heights"] > result["hrms"]) == pytest.approx(math.exp(-1), abs=0.02)
    ordered, exceedance = analysis.empirical_exceedance(result["heights"])
    assert ordered[0] == result["hmax"] and exceedance[0] == pytest.approx(1 / (result["waves"] + 1))


# -- reflection ----------------------------------------------------------------------------------
def regular_waves(frequencies, incident, reflected):
    """eta(x, t) of incident and reflected regular waves (amplitudes given) at each frequency."""
    def eta(x, t):
        out = np.zeros(t.size)
        for j, (f, ai, ar) in enumerate(zip(frequencies, incident, reflected)):
            k = wavenumber(1 / f, DEPTH)
            out += ai * np.cos(2 * math.pi * f * t - k * x + 0.3 + j)
            out += ar * np.cos(2 * math.pi * f * t + k * x + 1.1 * j)
        return out

    return eta


def mansard_funke_gauges(period=2.0, x0=5.0):
    wavelength = 2 * math.pi / wavenumber(period, DEPTH)
    return np.array([x0, x0 + wavelength / 10, x0 + wavelength / 4]), wavelength


def separated(eta, x, segment=40.0, duration=400.0):
    t = sample_times(duration, seed=3)
    records = [six_digits(eta(xp, t)) for xp in x]
    return analysis.separate_reflection(t, records, x, DEPTH, segment, RATE, 0.0, float(t[-1]))


def test_reflection_of_a_regular_wave():
    """Incident 0.05 m and reflected 0.02 m (Kr 0.4) at T = 2 s, gauges at x12 = L/10, x13 = L/4
    (Mansard & Funke's recommendation), 40 s segments. Each bin of the Hann main lobe is separated
    with its own k: an error of order (delta x13)^2 / 3 = 0.3% (reflection.py); 1% as asked."""
    x, wavelength = mansard_funke_gauges()
    spectra = separated(regular_waves([0.5], [0.05], [0.02]), x)
    result = analysis.reflection_coefficient(spectra, (0.25, 1.0))
    assert math.sqrt(2 * result["m0_incident"]) == pytest.approx(0.05, rel=0.01)
    assert math.sqrt(2 * result["m0_reflected"]) == pytest.approx(0.02, rel=0.01)
    assert result["kr"] == pytest.approx(0.4, rel=0.01)
    assert spectra.dof == pytest.approx(analysis.welch_dof(spectra.segments, 2000))
    assert analysis.spacing_notes(x, wavelength) == []


def test_reflection_of_three_components():
    """Three frequencies 6 bins apart (0.41, 0.555, 0.705 Hz), each its own Kr; the band of +-3 bins
    about each holds its Hann main lobe (+-2 bins). Tolerances as for one wave."""
    frequencies, incident, reflected = (0.41, 0.555, 0.705), (0.03, 0.04, 0.02), (0.012, 0.008, 0.01)
    x, _ = mansard_funke_gauges()
    spectra = separated(regular_waves(frequencies, incident, reflected), x)
    df = spectra.f[1]
    for f, ai, ar in zip(frequencies, incident, reflected):
        result = analysis.reflection_coefficient(spectra, (f - 3 * df, f + 3 * df))
        assert math.sqrt(2 * result["m0_incident"]) == pytest.approx(ai, rel=0.01), f
        assert math.sqrt(2 * result["m0_reflected"]) == pytest.approx(ar, rel=0.01), f
    total = analysis.reflection_coefficient(spectra, (0.3, 0.8))["kr"]
    assert total == pytest.approx(math.sqrt(sum(a * a for a in reflected) / sum(a * a for a in incident)),
                                  rel=0.01)


def test_reflection_refuses_gauges_half_a_wavelength_apart():
    x0, wavelength = 5.0, mansard_funke_gauges()[1]
    x = np.array([x0, x0 + wavelength / 2, x0 + wavelength])
    spectra = separated(regular_waves([0.5], [0.05], [0.02]), x, duration=120.0)
    assert np.isnan(spectra.incident[np.argmin(np.abs(spectra.f - 0.5))])
    with pytest.raises(CaseError, match="half wavelengths"):
        analysis.reflection_coefficient(spectra, (0.4, 0.6))
    notes = analysis.spacing_notes(np.array([x0, x0 + wavelength / 10, x0 + wavelength / 5]), wavelength)
    assert len(notes) == 1 and "0.200 L is at L/5" in notes[0]


def test_two_wave_least_squares_separability_is_the_pair_sum():
    """The determinant identity of reflection.py: P^2 - |sum exp(i dk x)|^2 = 4 sum sin^2(dk dx / 2)."""
    x = np.array([0.0, 0.37, 1.1, 2.9])
    k1, k2 = 2.3, -0.8
    _, _, separability = analysis.two_wave_least_squares(x, np.ones((4, 1)), k1, k2)
    pairs = sum(math.sin((k1 - k2) * (b - a) / 2) ** 2 for i, a in enumerate(x) for b in x[i + 1:])
    assert float(separability) == pytest.approx(pairs, rel=1e-12)


# -- second harmonics ----------------------------------------------------------------------------
def test_stokes_bound_amplitude_has_its_deep_and_shallow_limits():
    """k a^2 / 2 in deep water (kd = 20: exact to e^-2kd); 3 a^2 / (4 k^2 d^3) in shallow water, to
    relative (2/3)(kd)^2 = 1.7e-3 at kd = 0.05 (the series of cosh and sinh), so 2 (kd)^2."""
    a = 0.02
    k = wavenumber(1.0, 12.5)
    assert analysis.stokes_bound_amplitude(a, 1.0, 12.5) == pytest.approx(k * a * a / 2, rel=1e-9)
    k = wavenumber(20.0, 0.1)
    assert k * 0.1 < 0.06
    assert analysis.stokes_bound_amplitude(a, 20.0, 0.1) == pytest.approx(3 * a * a / (4 * k * k * 0.1**3),
                                                                          rel=2 * (k * 0.1) ** 2)


def second_harmonic_wave(a1, bound, free, period=2.0):
    omega = 2 * math.pi / period
    k1, k2 = wavenumber(period, DEPTH), wavenumber(period / 2, DEPTH)

    def eta(x, t):
        theta = omega * t - k1 * x + 0.4
        return a1 * np.cos(theta) + bound * np.cos(2 * theta) + free * np.cos(2 * omega * t - k2 * x + 1.9)

    return eta


def test_free_and_bound_second_harmonics_are_separated():
    """Primary 0.05 m, bound 6 mm, free 4 mm at T = 2 s at thirteen gauges 0.5 m apart (the beat length
    is 4.7 m). Fourier integrals over 14 whole periods by trapezoid weights are exact for sampled
    harmonics on an even grid; the jitter and six digits leave ~1e-7 relative, so 1e-3 is wide.
    Complex amplitudes: the bound one is b exp(2 i phase), the free one c exp(i 1.9)."""
    a1, bound, free, period = 0.05, 0.006, 0.004, 2.0
    x = np.arange(2.0, 8.01, 0.5)
    t = sample_times(40.0)
    eta = second_harmonic_wave(a1, bound, free, period)
    amplitudes = np.array([analysis.harmonic_amplitudes(t, six_digits(eta(xp, t)), period, 10.0, 38.0)
                           for xp in x])
    assert np.allclose(np.abs(amplitudes[:, 0]), a1, rtol=1e-3)
    result = analysis.separate_second_harmonic(x, amplitudes[:, 1], period, DEPTH)
    assert abs(result["bound"] - bound * np.exp(0.8j)) < 1e-3 * bound
    assert abs(result["free"] - free * np.exp(1.9j)) < 1e-3 * free
    with pytest.raises(CaseError, match="beat length"):
        analysis.separate_second_harmonic(np.array([2.0, 2.05]), amplitudes[:2, 1], period, DEPTH)


def test_harmonic_noise_gives_the_second_harmonics_error():
    """A regular wave (0.05 m, its bound harmonic 6 mm) under white noise of 3 mm RMS at 50 Hz (one-sided
    density S = 2 sigma^2 / 50 Hz), over a window of four periods of 2 s: in 400 records the second
    harmonic's complex amplitude misses its true value by sqrt(2 S / W) RMS, and the noise's RMS and
    the estimated error of each record average to sigma and to that. |da|^2 is a chi-square of two
    degrees of freedom, so the mean of 400 has a relative scatter of 1/20 and its root 1/40: 10% is
    four of those. The noise bins within 0.3 Hz of 1 Hz are 4 a record (1600 in all), and 4% of a
    sigma lies in the eleven harmonics the fit takes out: 10% again."""
    period, sigma, window = 2.0, 0.003, (10.0, 18.0)
    t = sample_times(20.0)
    eta = second_harmonic_wave(0.05, 0.006, 0.0, period)(3.0, t)
    truth = analysis.harmonic_amplitudes(t, eta, period, *window)[1]
    expected = math.sqrt(2.0 * (2.0 * sigma**2 / RATE) / (window[1] - window[0]))
    rng = np.random.default_rng(7)
    misses, rms, errors = [], [], []
    for _ in range(400):
        noisy = eta + rng.normal(0.0, sigma, t.size)
        misses.append(abs(analysis.harmonic_amplitudes(t, noisy, period, *window)[1] - truth))
        noise_rms, error = analysis.harmonic_noise(t, noisy, period, *window)
        rms.append(noise_rms)
        errors.append(error)
    assert math.sqrt(np.mean(np.square(misses))) == pytest.approx(expected, rel=0.1)
    assert math.sqrt(np.mean(np.square(errors))) == pytest.approx(expected, rel=0.1)
    assert np.mean(rms) == pytest.approx(sigma, rel=0.1)


def test_the_divergence_of_two_runs(tmp_path):
    """tools/divergence.py on two runs of the same flat flume whose records differ from t = 10 s by a
    free second harmonic of 2 mm: RMS difference 0 before (the same six digits) and 2 mm / sqrt(2)
    after (to the six digits' 1e-6 m and the 4 s intervals' whole cycles at 1 Hz: 1e-3 relative over
    the interpolation to 50 Hz), the first harmonic unchanged and the second by the 2 mm."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("divergence", Path(__file__).resolve().parent.parent
                                                  / "tools" / "divergence.py")
    divergence = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(divergence)
    sections = (95.0, 93.0, 91.0)
    case = make_case(length=12.0, bottom=FLAT, sections=sections, t_end=30.0)
    wave = second_harmonic_wave(0.05, 0.006, 0.0)
    k2 = wavenumber(1.0, DEPTH)

    def disturbed(x, t):
        return wave(x, t) + np.where(t >= 10.0, 0.002 * np.cos(2 * math.pi * t - k2 * x), 0.0)

    run_a = analysis.load_run(write_run(tmp_path / "a", case, wave))
    run_b = analysis.load_run(write_run(tmp_path / "b", case, disturbed))
    result = divergence.compare(run_a, run_b, 4.0, (14.0, 22.0))
    rms = {row["start"]: row["rms_m"] for row in result["intervals"]}
    assert rms[0.0] == 0.0 and rms[4.0] == 0.0
    assert rms[12.0] == pytest.approx(0.002 / math.sqrt(2.0), rel=1e-3)
    assert max(result["first_difference_m"]) < 1e-5
    assert np.allclose(result["second_difference_m"], 0.002, rtol=1e-3)


def test_harmonic_analysis_of_a_run(tmp_path):
    """The same wave in a run directory on a flat flume: first harmonic per gauge, free and bound
    second harmonics (tolerances as above), and Stokes' bound amplitude of the mean first harmonic;
    gauges over the beach are refused."""
    a1, bound, free = 0.05, 0.006, 0.004
    sections = (95.0, 94.0, 93.0, 92.0, 91.0, 90.0, 89.0, 88.0)
    case = make_case(length=12.0, bottom=FLAT, sections=sections, t_end=40.0)
    run = analysis.load_run(write_run(tmp_path / "run", case, second_harmonic_wave(a1, bound, free)))
    result = analysis.harmonic_analysis(run, [f"section {s:g}" for s in sections])
    assert np.allclose(result["first"], a1, rtol=1e-3)
    assert abs(result["bound"]) == pytest.approx(bound, rel=1e-3)
    assert abs(result["free"]) == pytest.approx(free, rel=1e-3)
    assert result["stokes_bound"] == pytest.approx(analysis.stokes_bound_amplitude(a1, 2.0, DEPTH), rel=2e-3)
    beach_dir = write_run(tmp_path / "beach", make_case(sections=(76.0, 55.0)), lambda x, t: 0 * t)
    beach = analysis.load_run(beach_dir)
    with pytest.raises(CaseError, match="not on a flat stretch"):
        analysis.harmonic_analysis(beach, ["section 76", "section 55"])


def decaying_partial_standing_wave(a1, delta, k_ratio, reflected, bound=0.0, free=0.0, period=2.0):
    """An incident wave of amplitude a1 at x = 0 damping at delta (1/m) with k = k_ratio k_linear,
    the complex reflected amplitude `reflected` at x = 0 damping as it travels back, and optionally
    the beating second harmonic of second_harmonic_wave."""
    omega = 2 * math.pi / period
    k = k_ratio * wavenumber(period, DEPTH)
    second = second_harmonic_wave(0.0, bound, free, period)

    def eta(x, t):
        phase = (1j * k + delta) * x
        amplitude = a1 * np.exp(-phase) + reflected * np.exp(phase)
        return np.real(amplitude * np.exp(1j * omega * t)) + second(x, t)

    return eta


def test_flat_part_decay_separates_the_decay_from_the_reflection():
    """decay.py on exact complex amplitudes: delta = 0.004 1/m, k 1% above linear theory, 5% reflected.
    The grid, refined twice, resolves delta to 1e-5 1/m and k to 1e-4 of itself; a wave the model
    cannot describe (delta outside the grid) is refused."""
    x = np.arange(1.0, 10.01, 0.25)
    k_linear = wavenumber(2.0, DEPTH)
    delta, k = 0.004, 1.01 * k_linear
    reflected = 0.05 * 0.055 * np.exp(0.7j)
    a = 0.055 * np.exp(-(1j * k + delta) * x) + reflected * np.exp((1j * k + delta) * x)
    fit = analysis.fit_incident_and_reflected(x, a, k_linear)
    assert fit["decay_per_m"] == pytest.approx(delta, abs=1e-5)
    assert fit["k"] == pytest.approx(k, rel=1e-4)
    assert fit["reflection_ratio"] == pytest.approx(0.05 * np.exp(2 * delta * x[0]), rel=1e-3)
    with pytest.raises(CaseError, match="finds no decay"):
        analysis.fit_incident_and_reflected(x, 0.055 * np.exp(-(1j * k + 0.5) * x), k_linear)


def test_flat_part_decay_of_a_run_ignores_the_second_harmonic(tmp_path):
    """The same wave, with a free second harmonic beating against its bound one, in a run's profile:
    the first harmonic over whole periods carries none of it (tolerances as above, widened to 5e-5
    1/m for the six written digits and the sampling jitter), where a straight line through the log of
    the crest-to-trough heights misses the decay by more than 0.001 1/m."""
    case = make_case(length=12.0, bottom=FLAT, sections=(90.0,), profile=0.25, t_end=30.0)
    wave = decaying_partial_standing_wave(0.055, 0.004, 1.01, 0.0025 * np.exp(0.7j), bound=0.006, free=0.004)
    run = analysis.load_run(write_run(tmp_path / "run", case, wave))
    fit = analysis.flat_part_decay(run, 1.0, 10.0, (20.0, 28.0))
    assert fit["decay_per_m"] == pytest.approx(0.004, abs=5e-5)
    assert fit["k"] / fit["k_linear"] == pytest.approx(1.01, rel=1e-4)
    assert fit["window"] == pytest.approx((20.0, 28.0))
    x, height, _ = analysis.height_profile(run, window=(20.0, 28.0))
    flat = (x >= 1.0) & (x <= 10.0)
    assert abs(-np.polyfit(x[flat], np.log(height[flat]), 1)[0] - 0.004) > 1e-3


# -- the command ---------------------------------------------------------------------------------
REFLECTION_GAUGES = ("section 90", "section 89.25", "section 88.2")
REFLECTION_GAUGES_SECTIONS = (90.0, 89.25, 88.2)


def irregular_case(sections, t_end):
    """A flat 14 m flume, 0.7 m deep, whose paddle makes the JONSWAP sea HM0, TP, GAMMA."""
    return load_case(text=f"""
[case]
name = "irregular"
[geometry]
kind = "flume"
length = 14.0
height = 1.2
water_depth = {DEPTH}
[particles]
dx = 0.05
[wavemaker]
kind = "irregular"
hm0 = {HM0}
tp = {TP}
gamma = {GAMMA}
[gauges]
elevation_sections = {list(sections)}
[run]
t_end = {t_end}
""")


def test_purely_incident_sea_shows_a_small_spurious_reflection():
    """reflection.py: Hann leakage mixes neighbouring bins, each separated with its own k, so a purely
    incident sea shows a spurious Kr of first order in delta x13 = 2 pi x13 / (c_g T_segment) (0.18 rad
    at 20 s here). It must stay below delta x13 / 3 = 0.06 (about delta x13 / 4.5 on the seas of
    docs/wave-analysis.md) and, being of first order, fall as the segments lengthen: at four times
    the length, by more than half."""
    f, _, amplitudes, phases = jonswap_components(300.0, seed=2, f_range=(0.5 / TP, 3 / TP))
    incident = progressive(f, amplitudes, phases)
    x = np.array([4.4, 4.73, 5.192])
    t = sample_times(300.0, seed=2)
    records = [six_digits(incident(xp, t)) for xp in x]
    kr = {}
    for segment in (20.0, 80.0):
        spectra = analysis.separate_reflection(t, records, x, DEPTH, segment, RATE, 10.0, 300.0)
        kr[segment] = analysis.reflection_coefficient(spectra, (0.5 / TP, 2 / TP))["kr"]
    assert kr[20.0] < 0.06
    assert kr[80.0] < 0.5 * kr[20.0]


def test_command_writes_spectra_and_reflection(tmp_path):
    """A JONSWAP sea with a 30% reflection (its own random phases) on a flat flume, 300 s, as an
    irregular-wave case; --spectra and --reflection with 40 s segments. The statistics table holds what
    the API gives for the run (to its six digits). The separated incident Hm0 and Kr are checked
    against Welch spectra of the incident and reflected seas alone over the same window and band: the
    realisation's own sampling by the segments (up to 4% in Hm0 at this length) is then common to
    both, and what is left is the separation's error, of order (delta x13)^2 / 3 = 0.3% at
    delta x13 = 0.09 rad, and the spurious reflection (about 0.02 at these segments) adding to 0.3 in
    quadrature (+0.0007): 1% in Hm0 and 0.005 in Kr."""
    f, _, amplitudes, phases = jonswap_components(300.0, seed=2, f_range=(0.5 / TP, 3 / TP))
    incident = progressive(f, amplitudes, phases)
    reflected = progressive(f, 0.3 * amplitudes, phases[::-1], -1.0)
    run_dir = write_run(tmp_path / "run", irregular_case((90.0, 89.25, 88.2), 300.0),
                        lambda x, t: incident(x, t) + reflected(x, t))
    out = tmp_path / "out"
    done = run_analysis(run_dir, "--spectra", "--reflection", *REFLECTION_GAUGES, "--segment", 40,
                        "--out", out)
    assert done.returncode == 0, done.stderr
    names = ["spectra.csv", "spectral_statistics.csv", "reflection.csv", "reflection_coefficient.csv",
             "reflection.png"] + [f"{kind}_{g.replace(' ', '_')}.png" for g in REFLECTION_GAUGES
                                  for kind in ("spectrum", "height_distribution")]
    for name in names:
        assert (out / name).stat().st_size > 0, name
    assert all((out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names if n.endswith(".png"))
    with open(out / "spectra.csv") as fh:
        assert next(csv.reader(fh)) == ["f [Hz]"] + [f"S {g} [m^2/Hz]" for g in REFLECTION_GAUGES]

    run = analysis.load_run(run_dir)
    assert run.period == TP  # irregular waves count in peak periods
    with open(out / "spectral_statistics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["gauge"] for r in rows] == list(REFLECTION_GAUGES)
    for r in rows:
        start, end = float(r["window_start_s"]), float(r["window_end_s"])
        spec = analysis.welch_spectrum(run.time, run.eta(r["gauge"]), 40.0, start, end, RATE)
        window = analysis.steady_window(run, float(r["x_m"]))
        waves = analysis.wave_by_wave(run.time, run.eta(r["gauge"]), window, run.still_water)
        assert float(r["hm0_m"]) == pytest.approx(analysis.sea_state(spec)["hm0"], rel=1e-5)
        assert float(r["h13_m"]) == pytest.approx(waves["h13"], rel=1e-5)
        assert r["crossing"] == "down" and int(r["waves"]) == waves["waves"] > 100
        assert float(r["dof"]) == pytest.approx(spec.dof, rel=1e-5)
        # the target the figure draws: Hm0 of the case over the paddle's range
        target = analysis.target_spectrum(run.case, spec.f)
        assert 4 * math.sqrt(spectral_moment(spec.f, target, 0)) == pytest.approx(HM0, rel=0.01)

    with open(out / "reflection_coefficient.csv") as fh:
        (coefficient,) = list(csv.DictReader(fh))
    start, end = float(coefficient["window_start_s"]), float(coefficient["window_end_s"])
    band = (float(coefficient["band_f0_hz"]), float(coefficient["band_f1_hz"]))
    x0 = float(coefficient["x_m"].split()[0])
    alone = {}
    for name, sea in (("incident", incident), ("reflected", reflected)):
        spec = analysis.welch_spectrum(run.time, sea(x0, run.time), 40.0, start, end, RATE)
        alone[name] = analysis.sea_state(spec, band)
    assert float(coefficient["hm0_incident_m"]) == pytest.approx(alone["incident"]["hm0"], rel=0.01)
    expected_kr = alone["reflected"]["hm0"] / alone["incident"]["hm0"]
    assert float(coefficient["kr"]) == pytest.approx(expected_kr, abs=0.005)
    assert f"Kr = {float(coefficient['kr']):.4f}" in done.stdout


def _flat_run(tmp_path, t_end=60.0, sections=REFLECTION_GAUGES):
    numbers = [float(s.removeprefix("section ")) for s in sections]
    case = make_case(length=14.0, bottom=FLAT, sections=numbers, t_end=t_end)
    return write_run(tmp_path / "run", case, regular_waves([0.5], [0.05], [0.0]))


def _half_wavelength_run(tmp_path):
    # sections 5.25 apart are 2.31 m, half the 4.62 m wavelength at T = 2 s in 0.7 m of water
    return [_flat_run(tmp_path, sections=("section 90", "section 84.75", "section 79.5")), "--reflection",
            "section 90", "section 84.75", "section 79.5", "--segment", 20]


def _beach_run(tmp_path):
    case = make_case(sections=(76.0, 55.0, 49.0), t_end=40.0)
    run = write_run(tmp_path / "run", case, lambda x, t: 0.01 * np.sin(t))
    return [run, "--reflection", "section 76", "section 55", "section 49", "--segment", 4]


@pytest.mark.parametrize("make_args, message", [
    (lambda p: [_flat_run(p), "--reflection", "section 90", "section 9", "section 88.2"],
     "'section 9' is not an elevation gauge"),
    (lambda p: [_flat_run(p), "--spectra", "--window", 40, 50], "fewer than 6 wave periods"),
    (lambda p: [_flat_run(p), "--spectra", "--segment", 500], "shorter than one Welch segment"),
    (_beach_run, "not on a flat stretch"),
    (_half_wavelength_run, "half wavelengths"),
    (lambda p: [_flat_run(p), _flat_run(p), "--spectra"], "analyse one run"),
    (lambda p: [_flat_run(p), "--segment", 20], "--segment belongs to --spectra or --reflection"),
], ids=["unknown-gauge", "short-window", "short-record", "not-flat", "half-wavelength", "two-runs",
        "segment-alone"])
def test_bad_wave_input_is_one_line_and_exit_2(tmp_path, make_args, message):
    done = run_analysis(*make_args(tmp_path), "--out", tmp_path / "out")
    assert_bad_input_refused(done, message, tmp_path / "out")


# -- the measured sea against the paddle's target, component by component --------------------------
def paddle_sea(components=80, f_range=(0.25, 1.25), ramp_time=3.0):
    """An irregular piston motion in DEPTH of water: components at whole multiples of df, random phases,
    the amplitudes of a JONSWAP sea; it repeats after 1/df = 80 s."""
    from mpisph.wavemaker.irregular import component_frequencies, irregular_components
    from mpisph.wavemaker.motion import HarmonicMotion

    f, df = component_frequencies(*f_range, components)
    amplitude, phase = irregular_components(f, df, HM0, TP, GAMMA, "jonswap", 3, False)
    return HarmonicMotion(2.0 * np.pi * f, amplitude, phase, ramp_time, DEPTH, 9.81, 1.0 / df)


def test_the_target_itself_has_a_transfer_of_one():
    """A gauge that reads exactly what linear theory says the paddle makes, near field included (0.5 m
    from the paddle, where the evanescent modes of the short components are still present), sampled
    as the solver samples: every component's ratio is 1 within 1e-3 (the linear interpolation onto
    the nominal sample times lowers a 1.25 Hz wave by 3e-4 at most, spectra.uniform_record), wherever
    the target holds more than 1% of the largest component's amplitude."""
    motion = paddle_sea()
    x, start = 0.5, 5.0
    t = sample_times(start + motion.repeat_period + 1.0, 4)
    eta = np.array([motion.elevation(time, x) for time in t])
    transfer = analysis.component_transfer(t, eta, motion, x, start, RATE)
    assert transfer.f.size == 80
    energetic = np.abs(transfer.target) > 0.01 * np.abs(transfer.target).max()  # 70 of them; the rest is 0/0
    assert np.abs(transfer.ratio[energetic] - 1.0).max() < 1e-3
    for band in analysis.band_transfer(transfer, [0.25, 0.5, 0.75, 1.25]):
        assert abs(band["amplitude"] - 1.0) < 1e-3 and abs(band["phase"]) < 1e-3


def test_a_damped_and_delayed_sea_gives_back_its_damping_rate_and_phase():
    """Far from the paddle (4 to 6 m: the first evanescent mode, k1 > pi / d, is down by e^-18), a sea
    whose every component has lost exp(-mu x) of its amplitude and gained a phase dk x: each band's
    |T| is exp(-mu x) and its phase dk x, and the damping rate from the three gauges is mu, to 1e-6
    (uniform samples: the transform is exact but for round-off)."""
    motion = paddle_sea()
    mu, dk, start = 0.03, 0.05, 4.0
    t = start + np.arange(int(motion.repeat_period * RATE) + 1) / RATE
    gauges = {}
    for x in (4.0, 5.0, 6.0):
        angle = np.multiply.outer(t, motion.omega) + motion.phase - motion.wavenumber * x + dk * x
        eta = np.cos(angle) @ (motion.wave_amplitude * math.exp(-mu * x))
        transfer = analysis.component_transfer(t, eta, motion, x, start, RATE)
        gauges[x] = analysis.band_transfer(transfer, [0.25, 0.6, 1.25])
        for band in gauges[x]:
            assert band["amplitude"] == pytest.approx(math.exp(-mu * x), rel=1e-6)
            assert band["phase"] == pytest.approx(dk * x, abs=1e-6)
    for k in range(2):
        rate, error = analysis.spatial_damping([4.0, 5.0, 6.0], [gauges[x][k]["amplitude"] for x in gauges])
        assert rate == pytest.approx(mu, rel=1e-6) and error < 1e-6
    # a gauge reading 2% high at 5 m: the line's slope stays, its standard error shows the scatter
    rate, error = analysis.spatial_damping([4.0, 5.0, 6.0], [math.exp(-mu * x) * (1.02 if x == 5.0 else 1.0)
                                                             for x in (4.0, 5.0, 6.0)])
    assert rate == pytest.approx(mu, rel=1e-6)
    assert error == pytest.approx(math.log(1.02) / math.sqrt(3.0), rel=1e-6)


def test_the_transfer_needs_one_whole_repeat_period_after_the_ramp():
    motion = paddle_sea()
    t = sample_times(60.0, 5)
    eta = np.zeros_like(t)
    with pytest.raises(CaseError, match="run.t_end = 84"):
        analysis.component_transfer(t, eta, motion, 2.0, 4.0, RATE)
    with pytest.raises(CaseError, match="after the ramp"):
        analysis.component_transfer(t, eta, motion, 2.0, 1.0, RATE)
    longer = sample_times(100.0, 5)
    with pytest.raises(CaseError, match="whole number of samples"):
        analysis.component_transfer(longer, np.zeros_like(longer), motion, 2.0, 4.0, 33.33)


def test_spectra_of_an_irregular_run_write_each_components_transfer(tmp_path):
    """--spectra on an irregular-wave run whose gauges read the paddle's own target sea (far from the
    paddle: the near field at 4.4 m is below 1e-8 of it), written to six digits and sampled as the solver
    samples: transfer.csv holds |T| = 1 and arg T = 0 within 1e-3 at every component above 1% of the
    largest (interpolation onto the nominal times lowers a 2 Hz wave by 8e-4 at most). A record
    shorter than the ramp and one repeat period (120 s here) gets a note and no transfer.csv."""
    from mpisph.wavemaker.piston import target_motion

    case = irregular_case(REFLECTION_GAUGES_SECTIONS, 200.0)
    motion = target_motion(case)
    run_dir = write_run(tmp_path / "run", case, lambda x, t: motion.far_field_elevation(t, x))
    out = tmp_path / "out"
    done = run_analysis(run_dir, "--spectra", "--segment", 40, "--out", out)
    assert done.returncode == 0, done.stderr
    with open(out / "transfer.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == motion.omega.size
    for gauge in REFLECTION_GAUGES:
        target = np.array([float(r[f"target {gauge} [m]"]) for r in rows])
        energetic = target > 0.01 * target.max()
        assert energetic.sum() > 100
        assert np.abs(np.array([float(r[f"|T| {gauge}"]) for r in rows])[energetic] - 1.0).max() < 1e-3
        assert np.abs(np.array([float(r[f"arg T {gauge} [rad]"]) for r in rows])[energetic]).max() < 1e-3

    short = write_run(tmp_path / "short", irregular_case(REFLECTION_GAUGES_SECTIONS, 100.0),
                      lambda x, t: motion.far_field_elevation(t, x))
    done = run_analysis(short, "--spectra", "--segment", 40, "--out", tmp_path / "short_out")
    assert done.returncode == 0, done.stderr
    assert "note: no transfer.csv" in done.stdout + done.stderr
    assert not (tmp_path / "short_out" / "transfer.csv").exists()


def test_the_flow_that_does_not_repeat():
    """tools/periodicity.py's non_periodic_flow on a fixed lattice whose velocity is a wave of period 2 s
    everywhere and, in one box, a drift growing by eps per cycle: the phase means take the wave out
    exactly, so the box's cells hold eps sqrt((N^2 - 1) / 12) over N cycles (the RMS of eps times
    0..N-1 about its mean, to round-off 1e-12) and the cells outside it nothing; the mean flow per
    cycle near the paddle is the box's drift, eps n, over the box's share of that region."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("periodicity", Path(__file__).resolve().parent.parent
                                                  / "tools" / "periodicity.py")
    periodicity = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(periodicity)
    spacing, cell, period, per_period, cycles, eps = 0.02, 0.06, 2.0, 8, 5, 0.01
    x, z = (a.ravel() for a in np.meshgrid(np.arange(0.01, 1.2, spacing), np.arange(0.01, 0.6, spacing),
                                           indexing="ij"))
    box = (x > 0.06) & (x < 0.30) & (z > 0.06) & (z < 0.42)
    frames = []
    for n in range(cycles):
        for j in range(per_period):
            t = 10.0 + (n + j / per_period) * period
            wave = 0.2 * np.cos(2 * math.pi * t / period - 1.5 * x) * np.exp(z)
            frames.append((t, x, z, wave + np.where(box, eps * n, 0.0), 0.5 * wave))
    result = periodicity.non_periodic_flow(frames, period, per_period, cell, (1.2, 0.6))
    xs, zs, rms = result["x"], result["z"], result["rms"]
    # the cells whose cloud-in-cell reach (one cell either way) lies inside the box
    inner = ((xs > 0.06 + cell) & (xs < 0.30 - cell))[:, None] & ((zs > 0.06 + cell) & (zs < 0.42 - cell))[None, :]
    far = ((xs > 0.4) & (xs < 1.1))[:, None] & ((zs > 0.06) & (zs < 0.5))[None, :]
    assert inner.sum() > 0 and far.sum() > 50
    assert np.allclose(rms[inner], eps * math.sqrt((cycles ** 2 - 1) / 12.0), rtol=1e-12, atol=0)
    assert np.nanmax(rms[far]) < 1e-12
    drift = result["cycle_mean_near_paddle"]
    assert sorted(drift) == list(range(cycles)) and drift[0] < 1e-12 < drift[1] < drift[2]
    assert drift[3] == pytest.approx(3 * drift[1], rel=1e-9)
    still = periodicity.non_periodic_flow([(t, x, z, np.full(x.size, 0.003), 0.0 * x) for t in (1.0, 2.0, 3.0)],
                                          None, None, cell, (1.2, 0.6))
    wet = np.isfinite(still["rms"])
    assert wet.sum() > 100 and np.allclose(still["rms"][wet], 0.003, rtol=1e-12)
