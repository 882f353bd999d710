"""mpisph.analysis on synthetic run directories made from known signals.

Each run directory is written as the solver writes one: the resolved case.toml, gauges.json from
mpisph.gauges (so its layout is the solver's), gauges.csv and profile.csv with six-digit values
and sample times that fall up to half a millisecond after each nominal 50 Hz sample time (the
solver samples at the end of the first time step past it).
"""

import csv
import functools
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mpisph import analysis
from mpisph.config import load_case
from mpisph.errors import CaseError
from mpisph.geometry.gauges import make_gauges
from mpisph.geometry.flume import build
from mpisph.wavemaker.linear import group_velocity, shoaling_coefficient, wavenumber
from conftest import assert_bad_input_refused

ROOT = Path(__file__).resolve().parent.parent
G = 9.81
PERIOD = 2.0
RAMP_PERIODS = 2.0
DEPTH = 0.7
RATE = 50.0  # Hz, the solver's default
JITTER = 5e-4  # s: about one solver time step at dx = 0.022 m
SAMPLES_PER_PERIOD = PERIOD * RATE
# A sampled crest misses the true one by at most half a sample in phase: relative height error
# <= 1 - cos(pi / samples per period) = 4.9e-4 at 100 samples per period.
SAMPLING_HEIGHT_ERROR = 1.0 - math.cos(math.pi / SAMPLES_PER_PERIOD)

FLAT = ("[]", "[]")
BEACH = ("[0.0, 11.88, 29.88]", "[0.0, 0.0, 0.90]")  # the seed paper's flume


def make_case(length=30.0, bottom=BEACH, sections=(76.0,), velocity=(), profile=0.0, t_end=30.0,
              depth=DEPTH, period=PERIOD, dx=0.05):
    text = f"""
[case]
name = "synthetic"
[geometry]
kind = "flume"
length = {length}
height = 1.2
water_depth = {depth}
bottom_x = {bottom[0]}
bottom_z = {bottom[1]}
[particles]
dx = {dx}
[wavemaker]
kind = "piston"
period = {period}
ramp_periods = {RAMP_PERIODS}
[gauges]
elevation_sections = {list(sections)}
velocity_sections = {list(velocity)}
profile_spacing = {profile}
[run]
t_end = {t_end}
"""
    return load_case(text=text)


def sample_times(t_end, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, t_end + 1e-9, 1.0 / RATE)
    t[1:] += rng.uniform(0.0, JITTER, t.size - 1)
    return t


def _rows(path, header, t, columns):
    # as Simulation.flush_gauges writes them: time with 6 decimals, values with 6 significant digits
    lines = [",".join(header)]
    lines += [",".join([f"{ti:.6f}"] + [f"{v:.6g}" for v in row]) for ti, row in zip(t, columns)]
    path.write_text("\n".join(lines) + "\n")


def write_run(path, case, eta, t_end=None, seed=1):
    """A run directory whose gauges record eta(x, t); u, w at velocity gauges are eta's phase shifted."""
    path.mkdir(parents=True, exist_ok=True)
    _, domain = build(case)
    gauges = make_gauges(case, domain)
    t = sample_times(case.run.t_end if t_end is None else t_end, seed)
    cols = [eta(x, t) for x in gauges.elevation_x]
    for x in gauges.velocity_x:
        cols += [np.gradient(eta(x, t), t), np.gradient(eta(x, t), t) * 0.2]
    _rows(path / "gauges.csv", gauges.columns, t, np.array(cols).T)
    if gauges.profile_x.size:
        header = ["time [s]"] + [f"eta x {x:.3f} m [m]" for x in gauges.profile_x]
        _rows(path / "profile.csv", header, t, np.array([eta(x, t) for x in gauges.profile_x]).T)
    (path / "gauges.json").write_text(json.dumps(gauges.describe(domain.still_water), indent=1))
    (path / "case.toml").write_text(case.to_toml())
    return path


def flat_arrival(x, depth=DEPTH):
    """Full-height train at x on a flat bed: the ramp, then x / c_g."""
    return RAMP_PERIODS * PERIOD + x / group_velocity(PERIOD, depth)


@functools.lru_cache(maxsize=1)
def _beach_travel_table():
    xs = np.linspace(0.0, 25.0, 25001)  # to 0.04 m depth, past the last gauge
    depth = DEPTH - np.interp(xs, [0.0, 11.88, 29.88], [0.0, 0.0, 0.90])
    slowness = np.array([1.0 / group_velocity(PERIOD, d) for d in depth])
    return xs, np.concatenate([[0.0], np.cumsum(0.5 * (slowness[1:] + slowness[:-1]) * np.diff(xs))])


def beach_arrival(x):
    """The same on the seed paper's beach, by a dense trapezoid rule written apart from the module's."""
    xs, travel = _beach_travel_table()
    return RAMP_PERIODS * PERIOD + float(np.interp(x, xs, travel))


def envelope(t, arrival):
    """Zero before the front, a half-cosine rise over the ramp, then full height from `arrival`."""
    ramp = RAMP_PERIODS * PERIOD
    s = np.clip((t - (arrival - ramp)) / ramp, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(math.pi * s))


def stats_by_name(run_dir, window=None):
    return {s["name"]: s for s in analysis.gauge_statistics(run_dir, window)}


# -- statistics of known signals -----------------------------------------------------------------
def test_sinusoid_gives_its_height_period_and_sigma(tmp_path):
    height, setup = 0.11, 0.004
    omega = 2 * math.pi / PERIOD
    case = make_case(length=12.0, bottom=FLAT, t_end=30.0)
    run = write_run(tmp_path / "run", case, lambda x, t: setup + 0.5 * height * np.cos(omega * t - 1.3 * x + 0.3))
    s = stats_by_name(run)["section 76"]
    assert s["steady"] and s["periods"] >= 5
    # the trapezoid rule over whole periods integrates a sampled sinusoid's powers to rounding; what is
    # left comes from the uneven sample times (jitter 2.5% of a sample interval) and six-digit values:
    # measured below 1e-5 relative, so 1e-3 is a wide margin
    assert s["mean"] == pytest.approx(setup, abs=1e-3 * height)
    assert s["std"] == pytest.approx(height / (2 * math.sqrt(2)), rel=1e-3)
    assert abs(s["skewness"]) < 1e-3
    # crests and troughs are sampled ones: each at most SAMPLING_HEIGHT_ERROR (4.9e-4) low
    assert s["height"] == pytest.approx(height, rel=1e-3)
    assert s["height"] <= height * (1 + 1e-5)
    # up-crossing times are interpolated where the sinusoid is nearly straight (error ~ (omega dt)^3),
    # and the mean over several waves divides the jitter down further
    assert s["period"] == pytest.approx(PERIOD, rel=1e-3)


def stokes_second_order(a, depth, period):
    """eta = a cos th + (k a^2 / 2) F cos 2th, F = cosh kd (2 + cosh 2kd) / (2 sinh^3 kd) (Dean & Dalrymple)."""
    k = wavenumber(period, depth)
    kd = k * depth
    return k * a * a / 2 * math.cosh(kd) * (2 + math.cosh(2 * kd)) / (2 * math.sinh(kd) ** 3), k


def test_second_order_stokes_wave_has_its_skewness(tmp_path):
    a = 0.05
    b, k = stokes_second_order(a, DEPTH, PERIOD)
    # <cos^2 th cos 2th> = 1/4 and every other cubic term averages to zero over a period:
    # <eta^3> = 3 a^2 b / 4, <eta^2> = (a^2 + b^2) / 2
    expected = 0.75 * a * a * b / (0.5 * (a * a + b * b)) ** 1.5
    th = np.linspace(0.0, 2 * math.pi, 1_000_001)[:-1]  # dense quadrature: a check on the algebra
    eta = a * np.cos(th) + b * np.cos(2 * th)
    assert np.mean(eta**3) / np.mean(eta**2) ** 1.5 == pytest.approx(expected, rel=1e-9)
    assert 0.1 < expected < 0.5  # a skewness the analysis must get, not one near zero
    assert a / (4 * b) > 1  # the trough stays at th = pi, so the height is 2a

    omega = 2 * math.pi / PERIOD
    case = make_case(length=12.0, bottom=FLAT, t_end=30.0)
    run = write_run(tmp_path / "run", case, lambda x, t: a * np.cos(omega * t - k * x + 0.7)
                    + b * np.cos(2 * (omega * t - k * x + 0.7)))
    s = stats_by_name(run)["section 76"]
    # as for the sinusoid: whole periods, harmonics up to the 6th on 100 samples a period; the
    # remaining error is the jitter's, well below 1e-3 relative
    assert s["skewness"] == pytest.approx(expected, rel=1e-3)
    assert s["std"] == pytest.approx(math.sqrt(0.5 * (a * a + b * b)), rel=1e-3)
    assert s["height"] == pytest.approx(2 * a, rel=1e-3)  # sampled crest and trough, as above
    assert s["period"] == pytest.approx(PERIOD, rel=1e-3)


def test_statistics_are_time_means_when_samples_are_uneven():
    # ten periods sampled at 200 Hz in each crest half and 20 Hz in each trough half: a plain mean
    # over samples would be pulled up by the crests (by about 0.2 of the amplitude)
    omega, amplitude = 2 * math.pi / PERIOD, 0.05
    dense = np.arange(0.0, 20.0, 1 / 200.0)
    sparse = np.arange(0.0, 20.0, 1 / 20.0)
    t = np.union1d(dense[np.cos(omega * dense) >= 0], sparse[np.cos(omega * sparse) < 0])
    eta = amplitude * np.cos(omega * t)
    assert np.mean(eta) > 0.1 * amplitude  # the bias the time weights remove
    window = analysis.Window(0.0, t[-1] - (t[-1] % PERIOD), 9, True, 0.0)
    mean, sigma, skew = analysis.moments(t, eta, window)
    # the trapezoid rule at 20 Hz in the troughs: its error there is (omega dt)^2 / 12 = 2.1e-3 of the
    # troughs' integral, whose mean is -amplitude / pi: 6.5e-4 of the amplitude in the mean. For
    # eta^2 that leading error integrates cos 2 theta over each trough half, zero, so sigma is far
    # closer than the 2e-3 allowed; the mean's error m moves Sk by -3 m / sigma = -2.8e-3
    assert abs(mean) < 1e-3 * amplitude
    assert sigma == pytest.approx(amplitude / math.sqrt(2), rel=2e-3)
    assert abs(skew) < 5e-3


def test_noise_at_the_mean_level_does_not_split_waves():
    t = np.arange(0.0, 20.0, 1.0 / RATE)
    omega = 2 * math.pi / PERIOD
    # a flat-topped wave that lingers at its mean level, with +-1 mm of noise there
    eta = 0.05 * np.sign(np.cos(omega * t)) * np.abs(np.cos(omega * t)) ** 3
    eta += 1e-3 * np.random.default_rng(3).uniform(-1, 1, t.size)
    sigma = float(np.std(eta))
    heights, periods = analysis.zero_upcrossing_waves(t, eta, 0.0, analysis.HYSTERESIS * sigma)
    assert periods.size == 9  # ten crossings in ten periods, no extra ones from the noise
    # the wave is flat at its mean level, so the noise moves a crossing by a few samples (< 0.1 s);
    # the mean period telescopes to (last - first crossing) / 9, a ninth of that
    assert np.allclose(periods, PERIOD, atol=0.1) and periods.mean() == pytest.approx(PERIOD, abs=0.2 / 9)
    assert np.allclose(heights, 0.1, atol=2e-3)  # crest and trough each carry up to 1 mm of noise
    naive, _ = analysis.zero_upcrossing_waves(t, eta, 0.0, 0.0)
    assert naive.size > heights.size  # without the band the noise does add waves: the band matters


# -- the window ----------------------------------------------------------------------------------
SECTIONS = (76.0, 55.0, 49.0, 47.0, 45.0)


def beach_wave(height, decay=0.0):
    omega = 2 * math.pi / PERIOD
    arrivals = {}

    def eta(x, t):
        if x not in arrivals:
            arrivals[x] = beach_arrival(x)
        return 0.5 * height * np.exp(-decay * x) * envelope(t, arrivals[x]) * np.cos(omega * t - 1.36 * x)

    return eta


def test_automatic_window_starts_after_the_front_and_spans_whole_periods(tmp_path):
    height = 0.1
    case = make_case(sections=SECTIONS, t_end=24.0)
    run = write_run(tmp_path / "run", case, beach_wave(height))
    last = analysis.load_run(run).record[1]
    stats = stats_by_name(run)
    for name, s in stats.items():
        arrival = beach_arrival(s["x"])
        t0, t1 = s["window"]
        if not s["steady"]:
            continue
        assert t1 == pytest.approx(last)  # to the end of the record
        assert (t1 - t0) / PERIOD == pytest.approx(s["periods"], abs=1e-9)  # whole periods
        # after the front (and the settling periods), but not a period later than needed
        assert arrival + analysis.SETTLE_PERIODS * PERIOD - 1e-3 <= t0
        assert t0 < arrival + (analysis.SETTLE_PERIODS + 1) * PERIOD
        # the front's smaller waves are outside the window: the full train's sigma
        assert s["std"] == pytest.approx(height / (2 * math.sqrt(2)), rel=1e-3), name
    assert stats["section 76"]["periods"] >= 4
    # section 45: the train is full height there from t = 18.9 s, steady from 22.9 s; 24 s is too short
    late = stats["section 45"]
    assert beach_arrival(late["x"]) + (analysis.SETTLE_PERIODS + 1) * PERIOD > last
    assert not late["steady"] and late["periods"] == 0
    assert all(math.isnan(late[k]) for k in ("mean", "std", "skewness", "height", "period"))


def test_front_arrival_on_a_slope_matches_shallow_water_travel_time():
    # T = 30 s in 0.1 m of water: kd <= 0.021, so c_g = sqrt(g d) to (kd)^2 = 5e-4; then on a bed
    # rising at slope s, integral dx / sqrt(g (d0 - s u)) = 2 (sqrt d0 - sqrt(d0 - s u)) / (s sqrt g)
    period, d0, s = 30.0, 0.1, 0.01
    case = load_case(text=f"""
[case]
name = "slope"
[geometry]
kind = "flume"
length = 15.0
water_depth = {d0}
bottom_x = [0.0, 5.0, 15.0]
bottom_z = [0.0, 0.0, 0.1]
[particles]
dx = 0.02
[wavemaker]
kind = "piston"
period = {period}
ramp_periods = 1.0
""")
    x = 12.0
    expected = period + 5.0 / math.sqrt(G * d0) + 2 * (math.sqrt(d0) - math.sqrt(d0 - s * (x - 5.0))) / (
        s * math.sqrt(G))
    assert float(analysis.front_arrival_time(case, x)) == pytest.approx(expected, rel=2e-3)
    assert math.isinf(float(analysis.front_arrival_time(case, 15.01)))  # past the shoreline


def test_shoaling_coefficient_has_its_textbook_minimum_and_greens_law():
    """Linear theory's Ks = sqrt(c_g0 / c_g): its textbook minimum is 0.913 at d / L0 = 0.16,
    given to three figures, hence 5e-4; in shallow water Ks goes as d^(-1/4) (Green's law): at T = 20 s
    in 0.01-0.02 m of water kd <= 0.014, so the law holds to (kd)^2 = 2e-4."""
    period = 2.0
    deep_wavelength = G * period**2 / (2 * math.pi)
    depths = np.linspace(0.05, 0.3, 2501) * deep_wavelength
    ks = np.array([shoaling_coefficient(period, d) for d in depths])
    assert ks.min() == pytest.approx(0.913, abs=5e-4)
    assert depths[ks.argmin()] / deep_wavelength == pytest.approx(0.16, abs=0.005)
    ratio = shoaling_coefficient(20.0, 0.01) / shoaling_coefficient(20.0, 0.02)
    assert ratio == pytest.approx(2.0**0.25, rel=2e-4)


def test_linear_shoaling_height_on_the_seed_beach_breaks_at_section_49():
    """The seed's 0.11 m wave shoaled by linear theory from the toe of the 1:20 beach reaches McCowan's
    H = 0.78 d at section 49.1 (the reference notes' figure) and is NaN (broken) shoreward of it; on
    the flat part it keeps its height, and at section 55 it is 11.2% higher (Ks 0.7 m -> 0.304 m).
    Tolerances: 0.05 of a section, the notes giving it to one decimal (the 1 cm steps of x are 0.023
    of a section); 1e-3 on the ratio, its three figures."""
    case = make_case()
    x = np.arange(0.0, 26.0, 0.01)
    height = analysis.linear_shoaling_height(case, x, 11.88, 0.11)
    assert np.allclose(height[x <= 11.88], 0.11)
    last = x[np.flatnonzero(np.isfinite(height))[-1]]
    assert 100.0 - last / 0.44 == pytest.approx(49.1, abs=0.05)
    assert np.isnan(height[x > last + 1e-9]).all()
    assert float(np.interp(19.8, x, height)) / 0.11 == pytest.approx(1.112, abs=1e-3)


def test_nonlinear_shoaling_height_follows_shutos_three_regimes_on_the_seed_beach():
    """Shuto's nonlinear shoaling of the seed's 0.11 m wave from section 76: linear shoaling while
    U_s = g H T^2 / d^2 < 30, then H d^(2/7) constant, then H d^(5/2) (sqrt(U_s) - 2 sqrt 3) constant
    (Goda 2000, section 3.5). Tolerances: 1e-9 on the linear part and on each invariant (rounding of the
    march); a step's jump in height under 0.2% where a regime begins (the 4000 steps are 4 mm of
    x, 0.2 mm of depth: continuity, not a jump); at section 55, +14.8% (an independent 20,000-step
    march with bisection gives 0.1262 m) to 1e-3 against linear theory's +11.2%; McCowan's break at
    section 50.3, shoreward of linear theory's 49.1, to 0.05 of a section."""
    from mpisph.analysis.theory import nonlinear_shoaling_height, shuto_parameter

    case = make_case()
    x = np.linspace(10.56, 26.0, 4001)  # the march's own nodes, so no interpolation enters
    height = nonlinear_shoaling_height(case, x, 10.56, 0.11)
    linear = analysis.linear_shoaling_height(case, x, 10.56, 0.11)
    depth = 0.70 - np.clip(x - 11.88, 0.0, None) / 20.0
    u = shuto_parameter(height, depth, 2.0)
    first_transition = np.flatnonzero(u >= 30.0)[0]
    assert np.allclose(height[:first_transition - 1], linear[:first_transition - 1], rtol=1e-9)
    transition = (u >= 30.5) & (u < 49.5)
    assert transition.sum() > 10 and np.ptp(height[transition] * depth[transition] ** (2 / 7)) < 1e-9
    shallow = (u >= 51.0) & np.isfinite(height)
    invariant = height[shallow] * depth[shallow] ** 2.5 * (np.sqrt(u[shallow]) - 2 * np.sqrt(3.0))
    assert shallow.sum() > 10 and np.ptp(invariant) < 1e-9 * invariant.max()
    finite = np.isfinite(height)
    assert np.max(np.abs(np.diff(height[finite])) / height[finite][1:]) < 2e-3
    assert float(np.interp(19.8, x, height)) / 0.11 == pytest.approx(1.148, abs=1e-3)
    assert float(np.interp(19.8, x, linear)) / 0.11 == pytest.approx(1.112, abs=1e-3)
    last = x[np.flatnonzero(finite)[-1]]
    assert 100.0 - last / 0.44 == pytest.approx(50.3, abs=0.05)
    assert np.isnan(height[x > last + 1e-9]).all()
    assert np.isnan(nonlinear_shoaling_height(case, np.array([5.0]), 10.56, 0.11)).all()


def test_a_given_window_is_cut_to_whole_periods_and_checked(tmp_path):
    case = make_case(length=12.0, bottom=FLAT, t_end=20.0)
    run = write_run(tmp_path / "run", case, lambda x, t: 0.05 * np.cos(math.pi * t))
    s = stats_by_name(run, window=(3.5, 19.0))["section 76"]
    assert s["window"] == pytest.approx((5.0, 19.0)) and s["periods"] == 7
    assert not s["steady"]  # 5 s is before the train has settled at section 76 (13.8 s)
    with pytest.raises(CaseError, match="outside the record"):
        analysis.gauge_statistics(run, window=(10.0, 25.0))
    with pytest.raises(CaseError, match="shorter than one wave period"):
        analysis.gauge_statistics(run, window=(10.0, 11.5))


# -- the height profile --------------------------------------------------------------------------
def test_height_profile_recovers_a_linear_decay(tmp_path):
    h0, decay = 0.1, 0.05  # 1/m, about SPHysics' damping on this flume
    omega, k = 2 * math.pi / PERIOD, wavenumber(PERIOD, DEPTH)
    case = make_case(length=12.0, bottom=FLAT, profile=0.25, t_end=20.0)

    def eta(x, t):
        return 0.5 * h0 * math.exp(-decay * x) * envelope(t, flat_arrival(x)) * np.cos(k * x - omega * t)

    run = write_run(tmp_path / "run", case, eta)
    x, mean, per_period = analysis.height_profile(run)
    assert x[0] == pytest.approx(0.25) and x[-1] == pytest.approx(11.75)
    assert np.isfinite(mean).all()  # every x has at least one steady period in 20 s
    # each x counts the whole periods after its own settling time: 5 near the paddle, 2 at the far end
    last = analysis.load_run(run).record[1]
    settled = np.array([flat_arrival(xi) for xi in x]) + analysis.SETTLE_PERIODS * PERIOD
    assert (np.isfinite(per_period).sum(axis=0) == np.floor((last - settled) / PERIOD)).all()
    # crest-to-trough of sampled values: at most 2 x 4.9e-4 low (crest and trough each off by half a
    # sample), plus six-digit rounding; 1e-3 relative leaves a small margin and is 10x the 1% asked
    expected = h0 * np.exp(-decay * x)
    assert np.max(np.abs(mean / expected - 1)) < 2 * SAMPLING_HEIGHT_ERROR + 1e-4
    fitted = -np.polyfit(x, np.log(mean), 1)[0]
    assert fitted == pytest.approx(decay, rel=1e-2)
    # between profile points the exponential's curvature costs (0.25 m)^2 decay^2 / 8 = 2e-5
    assert analysis.wave_height_at(run, 5.1) == pytest.approx(h0 * math.exp(-decay * 5.1), rel=2e-3)
    with pytest.raises(CaseError, match="outside the steady part"):
        analysis.wave_height_at(run, 20.0)


def test_height_profile_needs_a_profile(tmp_path):
    case = make_case(length=12.0, bottom=FLAT, t_end=10.0)
    run = write_run(tmp_path / "run", case, lambda x, t: 0.05 * np.cos(math.pi * t))
    with pytest.raises(CaseError, match="profile_spacing"):
        analysis.height_profile(run)


# -- the command ---------------------------------------------------------------------------------
def run_analysis(*args):
    return subprocess.run([sys.executable, "-m", "mpisph.analysis", *map(str, args)], check=False,
                          capture_output=True, text=True, timeout=180, cwd=ROOT)


def test_command_writes_table_and_figures(tmp_path):
    case = make_case(sections=SECTIONS, velocity=(55.0, 49.0), profile=0.25, t_end=24.0)
    runs = [write_run(tmp_path / name, case, beach_wave(h, decay=0.02), seed=i)
            for i, (name, h) in enumerate((("r1", 0.10), ("r2", 0.12)))]
    reference = ROOT / "docs" / "data" / "sphysics-test1-height-profile.csv"
    out = tmp_path / "out"
    done = run_analysis(*runs, "--out", out, "--labels", "test A", "test B", "--reference", reference)
    assert done.returncode == 0, done.stderr
    names = ["gauge_statistics.csv", "gauge_statistics.md", "timeseries_section_55.png",
             "timeseries_section_49.png", "std.png", "skewness.png", "height_profile.png"]
    for name in names:
        assert (out / name).stat().st_size > 0, name
    for name in names[2:]:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    with open(out / "gauge_statistics.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["run"], r["gauge"]) for r in rows] == [(lb, f"section {s:g}") for lb in ("test A", "test B")
                                                       for s in SECTIONS]
    by_key = {(r["run"], r["gauge"]): r for r in rows}
    # numbers survive the table: the stats of the API, to the table's six digits
    sigma = float(by_key[("test B", "section 76")]["std_m"])
    assert sigma == pytest.approx(0.12 * math.exp(-0.02 * 10.56) / (2 * math.sqrt(2)), rel=1e-3)
    assert by_key[("test A", "section 45")]["steady"] == "no"
    table = (out / "gauge_statistics.md").read_text()
    assert "## test A" in table and "## test B" in table
    assert "not steady" in table.split("section 45")[1].splitlines()[0]


def _not_a_run(tmp_path):
    (tmp_path / "empty").mkdir()
    return [tmp_path / "empty"]


def _no_gauges(tmp_path):
    run = write_run(tmp_path / "run", make_case(length=12.0, bottom=FLAT, t_end=4.0),
                    lambda x, t: 0 * t)
    text = (run / "gauges.json").read_text()
    meta = json.loads(text)
    meta["elevation"] = []
    (run / "gauges.json").write_text(json.dumps(meta))
    return [run]


def _outside_window(tmp_path):
    run = write_run(tmp_path / "run", make_case(length=12.0, bottom=FLAT, t_end=4.0), lambda x, t: 0 * t)
    return [run, "--window", "2", "9"]


def _wrong_labels(tmp_path):
    run = write_run(tmp_path / "run", make_case(length=12.0, bottom=FLAT, t_end=4.0), lambda x, t: 0 * t)
    return [run, "--labels", "a", "b"]


@pytest.mark.parametrize("make_args, message", [
    (lambda p: [p / "missing"], "does not exist"),
    (_not_a_run, "not an mpisph run directory"),
    (_no_gauges, "no surface-elevation gauges"),
    (_outside_window, "outside the record"),
    (_wrong_labels, "one per run"),
], ids=["missing", "not-a-run", "no-gauges", "window", "labels"])
def test_bad_input_is_one_line_and_exit_2(tmp_path, make_args, message):
    done = run_analysis(*make_args(tmp_path), "--out", tmp_path / "out")
    assert_bad_input_refused(done, message, tmp_path / "out")


def test_reference_profile_is_read_as_the_mean_of_its_periods(tmp_path):
    x, mean = analysis.read_reference_profile(ROOT / "docs" / "data" / "sphysics-test1-height-profile.csv")
    assert x[0] == 0.5 and x.size == 98  # its first row, and one row per 0.25 m to 24.75 m
    assert mean[0] == pytest.approx((0.10222 + 0.10177 + 0.10197) / 3, abs=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("# a comment\nx,height\n0.5,0.1\n")
    with pytest.raises(CaseError, match="x_m,H_"):
        analysis.read_reference_profile(bad)
