"""Case files: one schema, typed frozen dataclasses, command-line overrides.

Every key a case file may hold is declared once in SCHEMA with its type, unit, default and valid
range; loading, validation, the resolved case written to each run directory and the reference in
docs/case-reference.md all come from that table.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .errors import CaseError

KERNELS = ("cubic_spline", "wendland_c2", "quintic_spline", "gaussian")
INTEGRATORS = ("predictor_corrector", "symplectic", "verlet")
GEOMETRIES = ("tank", "dam_break", "flume")
WAVEMAKERS = ("none", "piston")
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
        "kind": _k(str, "none", "", "Wave generator at x = 0.", choices=WAVEMAKERS),
        "height": _k(float, 0.1, "m", "Target wave height H (the stroke follows from linear piston theory).",
                     low=0.0, high=10.0),
        "period": _k(float, 2.0, "s", "Wave period T.", low=0.0, low_open=True, high=100.0),
        "stroke": _k(float, 0.0, "m", "Full piston stroke S; 0 means from the transfer function and height.",
                     low=0.0, high=10.0),
        "ramp_periods": _k(float, 2.0, "periods", "Length of the smooth start of the paddle motion.",
                           low=0.0, high=100.0),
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


def _section_class(section: str, keys: dict[str, Key]):
    fields = [(name, key.type, dataclasses.field(default=_freeze(key.default))) for name, key in keys.items()]
    return dataclasses.make_dataclass(section.capitalize(), fields, frozen=True)


def _freeze(value):
    return tuple(value) if isinstance(value, list) else value


SECTION_CLASSES = {section: _section_class(section, keys) for section, keys in SCHEMA.items()}


@dataclass(frozen=True)
class Case:
    """A resolved case: every section filled, every value checked."""

    sections: dict = field(compare=False)
    source: str = ""

    def __getattr__(self, name):
        try:
            return self.__dict__["sections"][name]
        except KeyError:
            raise AttributeError(name) from None

    def as_dict(self) -> dict:
        return {name: {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(sec).items()}
                for name, sec in self.sections.items()}

    def to_toml(self) -> str:
        return dumps_toml(self.as_dict())

    def keys_differing_from(self, other: "Case", sections) -> list[str]:
        """'section.key' for each key of the given sections whose value differs in other."""
        ours, theirs = self.as_dict(), other.as_dict()
        return [f"{sec}.{key}" for sec in sections for key in ours[sec] if ours[sec][key] != theirs[sec].get(key)]

    # derived quantities used throughout
    @property
    def h(self) -> float:
        p = self.particles
        return p.h if p.h > 0 else p.h_over_dx * p.dx

    @property
    def c0(self) -> float:
        ph = self.physics
        if ph.c0 > 0:
            return ph.c0
        depth = self.geometry.column_height if self.geometry.kind == "dam_break" else self.geometry.water_depth
        return ph.coefsound * math.sqrt(ph.gravity * depth)


def _suggest(name: str, options) -> str:
    close = difflib.get_close_matches(name, list(options), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _check_value(where: str, key: Key, value):
    """Return the value converted to the key's type, or raise CaseError naming the fix."""
    if key.type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise CaseError(f"{where} must be a number in {key.unit or 'no unit'}, got {value!r}")
        try:
            value = float(value)
        except OverflowError:  # an integer too large for a float
            digits = int(value.bit_length() * math.log10(2)) + 1  # str() of it may be refused too
            raise CaseError(f"{where} is an integer of about {digits} digits, out of range; give a smaller "
                            f"number") from None
        if not math.isfinite(value):
            raise CaseError(f"{where} must be finite, got {value!r}")
    elif key.type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise CaseError(f"{where} must be a whole number, got {value!r}")
    elif key.type is str:
        if not isinstance(value, str):
            raise CaseError(f"{where} must be a string, got {value!r}")
        if key.choices and value not in key.choices:
            raise CaseError(f"{where} = {value!r} is not one of {', '.join(key.choices)}"
                            f"{_suggest(value, key.choices)}")
    elif key.type is list:
        if not isinstance(value, list):
            raise CaseError(f"{where} must be a list like [1.0, 2.0], got {value!r}")
        return tuple(_check_value(f"{where}[{i}]", Key(key.item, None, key.unit, ""), v)
                     for i, v in enumerate(value))
    if key.type in (float, int):
        if key.low is not None and (value < key.low or (key.low_open and value == key.low)):
            bound = ">" if key.low_open else ">="
            raise CaseError(f"{where} = {value} is out of range: it must be {bound} {key.low}"
                            + (f" and <= {key.high}" if key.high is not None else ""))
        if key.high is not None and value > key.high:
            raise CaseError(f"{where} = {value} is out of range: it must be <= {key.high}")
    return value


def parse_override(text: str) -> tuple[str, str, Any]:
    """'section.key=value' with the value read as TOML (a bare word is taken as a string)."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise CaseError(f"--set '{text}' is not of the form section.key=value (for example --set run.t_end=2)")
    path, raw = text.split("=", 1)
    section, key = path.strip().split(".", 1)
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return section, key, value


def load_case(path: str | Path | None = None, text: str | None = None, overrides=()) -> Case:
    """Read a case file (or text), apply overrides, check everything; raise CaseError on any problem."""
    if text is None:
        path = Path(path)
        if path.is_dir():
            raise CaseError(f"case file '{path}' is a directory; give the path of a .toml file (see run/)")
        if not path.is_file():
            raise CaseError(f"case file '{path}' does not exist; give the path of a .toml file (see run/)")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise CaseError(f"case file '{path}' cannot be read ({exc.__class__.__name__}); check the file")
    where = str(path) if path is not None else "case"
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{where} is not valid TOML: {exc}; fix the syntax at that line") from None
    for section, key, value in overrides:
        raw.setdefault(section, {})
        if not isinstance(raw[section], dict):
            raise CaseError(f"[{section}] in {where} must be a table")
        raw[section][key] = value
    return resolve(raw, where, text)


def resolve(raw: dict, where: str = "case", source: str = "") -> Case:
    for section, body in raw.items():
        owners = [s for s, keys in SCHEMA.items() if section in keys]
        if not isinstance(body, dict) and section not in SCHEMA and owners:
            # a key written above its section header, or with the header left out
            raise CaseError(f"key {section!r} in {where} is outside any section; put it under "
                            f"[{owners[0]}]")
        if section not in SCHEMA:
            raise CaseError(f"unknown section [{section!r}] in {where}{_suggest(section, SCHEMA)}; "
                            f"sections are {', '.join(SCHEMA)}")
        if not isinstance(body, dict):
            raise CaseError(f"'{section}' in {where} must be a table [{section}], not a value")
        for key in body:
            if key not in SCHEMA[section]:
                name = f"{section}.{key}"
                raise CaseError(f"unknown key {name!r} in {where}{_suggest(key, SCHEMA[section])}; "
                                f"see docs/case-reference.md or python -m mpisph --case-reference")
    sections = {}
    for section, keys in SCHEMA.items():
        body = raw.get(section, {})
        values = {name: _check_value(f"{section}.{name}", key, body[name]) if name in body
                  else _freeze(key.default) for name, key in keys.items()}
        sections[section] = SECTION_CLASSES[section](**values)
    case = Case(sections=sections, source=source)
    check_consistency(case)
    return case


def check_consistency(case: Case) -> None:
    """Checks across keys: things no single range can express."""
    g, p = case.geometry, case.particles
    h = case.h
    name = case.case.name
    # the name becomes the directory runs/<name>: one plain path component
    if not name or name.startswith(".") or not set(name) <= NAME_CHARS:
        raise CaseError(f"case.name = {name!r} cannot name a run directory; use letters, digits, '_', '-' "
                        f"and '.' only, not starting with '.'")
    if h / p.dx < 0.5 or h / p.dx > 4.0:
        raise CaseError(f"particles.h / particles.dx = {h / p.dx:.3f} is outside 0.5..4; choose h between "
                        f"{0.5 * p.dx:.4g} and {4 * p.dx:.4g} m")
    if g.kind == "flume" and g.length > 0 and g.length / p.dx > 2e5:
        raise CaseError("particles.dx is too small for the flume length; increase dx")
    if len(g.bottom_x) != len(g.bottom_z):
        raise CaseError(f"geometry.bottom_x has {len(g.bottom_x)} points but geometry.bottom_z has "
                        f"{len(g.bottom_z)}; give one z per x")
    if g.bottom_x:
        if g.bottom_x[0] != 0.0 or any(b <= a for a, b in zip(g.bottom_x, g.bottom_x[1:])):
            raise CaseError("geometry.bottom_x must start at 0 and increase strictly; fix the polyline")
    fluid_layers = {"tank": g.water_depth, "flume": g.water_depth, "dam_break": g.column_height}[g.kind]
    if fluid_layers < 2 * p.dx:
        raise CaseError(f"the water is less than two particles deep ({fluid_layers} m with dx = {p.dx} m); "
                        f"reduce particles.dx or deepen the water")
    if fluid_layers >= g.height:
        raise CaseError(f"the water ({fluid_layers} m) reaches the top of the walls (geometry.height = "
                        f"{g.height} m); raise geometry.height")
    if g.kind == "dam_break" and g.column_width >= g.length:
        raise CaseError(f"geometry.column_width = {g.column_width} m fills the tank (length {g.length} m); "
                        f"make the column narrower")
    if g.length < 4 * p.dx:
        raise CaseError(f"geometry.length = {g.length} m holds fewer than four particles; reduce particles.dx")
    if case.wavemaker.kind != "none" and g.kind != "flume":
        raise CaseError(f"wavemaker.kind = '{case.wavemaker.kind}' needs geometry.kind = 'flume'")
    if case.c0 <= 0:
        raise CaseError("the speed of sound is zero (physics.gravity = 0 and physics.c0 = 0); set physics.c0")
    if case.integrator.dt_min >= case.integrator.dt_max:
        raise CaseError("integrator.dt_min must be below integrator.dt_max")
    if not case.c0 ** 2 > 0:  # squared: a c0 of 1e-200 underflows to 0 in the equation of state
        raise CaseError(f"the speed of sound c0 = {case.c0:g} m/s is zero or vanishingly small "
                        f"(physics.c0, or physics.gravity for coefsound); set physics.c0")
    # the still water at rest starts denser at the bottom (Tait, hydrostatic); a band narrower than
    # that would stop the run at step 0 with a message about instability
    deepest = fluid_layers - min([0.0] + list(g.bottom_z) if g.kind == "flume" else [0.0])
    ph = case.physics
    start = (1.0 + ph.gamma * ph.gravity * deepest / case.c0 ** 2) ** (1.0 / ph.gamma) - 1.0
    if start >= ph.density_band:
        raise CaseError(f"physics.density_band = {ph.density_band:g} is narrower than the hydrostatic "
                        f"density range of the water at rest ({start:.3g}); widen the band or raise "
                        f"physics.coefsound")
    width = g.column_width if g.kind == "dam_break" else g.length
    # (width / dx) * (depth / dx), not / dx**2, which underflows to 0 for a tiny dx
    estimate = (width / p.dx) * (deepest / p.dx) + 4 * (g.length + 2 * g.height) / p.dx
    if estimate > MAX_PARTICLES:
        raise CaseError(f"the case would hold about {estimate:.2g} particles, more than {MAX_PARTICLES:.0e}; "
                        f"increase particles.dx or shrink the geometry")
    # the run advances its next snapshot and checkpoint time by the interval until it passes t:
    # an interval far below any time step would loop for ever within one step
    for key in ("snapshot_interval", "checkpoint_interval"):
        interval, shortest = getattr(case.run, key), 1e-3 * case.integrator.dt_max
        if 0 < interval < shortest:
            raise CaseError(f"run.{key} = {interval:g} s is far shorter than any time step; use at least "
                            f"{shortest:g} s (that already means every step), or 0")
    if 0 < case.gauges.profile_spacing < p.dx:  # finer than the particles measures nothing new
        raise CaseError(f"gauges.profile_spacing = {case.gauges.profile_spacing:g} m is finer than "
                        f"particles.dx; use at least {p.dx:g} m, or 0 to turn the profile off")
    if case.wavemaker.kind == "piston":
        from .wavemaker import piston_stroke

        wm = case.wavemaker
        if case.physics.gravity <= 0:
            raise CaseError("wavemaker.kind = 'piston' needs physics.gravity > 0 (waves need gravity)")
        try:
            stroke = wm.stroke if wm.stroke > 0 else piston_stroke(wm.height, wm.period, g.water_depth,
                                                                    case.physics.gravity)
        except (OverflowError, ZeroDivisionError):  # cosh(2kd) overflows for very short waves
            raise CaseError(f"wavemaker.period = {wm.period:g} s is too short for piston theory in "
                            f"{g.water_depth:g} m of water; use a longer period") from None
        if not stroke < 0.5 * g.length:  # the paddle would sweep through half the flume
            raise CaseError(f"the piston stroke ({stroke:.3g} m) is more than half geometry.length; lower "
                            f"wavemaker.height or wavemaker.stroke, or shorten wavemaker.period")


def dumps_toml(data: dict) -> str:
    """Write a two-level dict of scalars and lists as TOML (the resolved case)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            # TOML basic strings take no raw control characters: escape them all, as \uXXXX
            return '"' + "".join("\\\\" if c == "\\" else '\\"' if c == '"' else
                                 f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7f else c
                                 for c in v) + '"'
        if isinstance(v, float):
            return repr(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return str(v)

    out = []
    for section, body in data.items():
        out.append(f"[{section}]")
        out.extend(f"{k} = {value(v)}" for k, v in body.items())
        out.append("")
    return "\n".join(out)


def reference_markdown() -> str:
    """The case-file reference, generated from SCHEMA (docs/case-reference.md is checked against it)."""
    lines = ["# Case-file reference", "",
             "Generated from `mpisph/config.py` by `python -m mpisph --case-reference`; a test checks that "
             "this file matches.", ""]
    for section, keys in SCHEMA.items():
        lines += [f"## [{section}]", "", "| key | type | unit | default | valid | meaning |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for name, key in keys.items():
            if key.choices:
                valid = " / ".join(key.choices)
            elif key.low is not None or key.high is not None:
                lo = "" if key.low is None else (f"> {key.low:g}" if key.low_open else f">= {key.low:g}")
                hi = "" if key.high is None else f"<= {key.high:g}"
                valid = ", ".join(x for x in (lo, hi) if x)
            else:
                valid = ""
            tname = f"list of {key.item.__name__}" if key.type is list else key.type.__name__
            default = dumps_toml({"x": {"v": key.default}}).splitlines()[1][4:]
            lines.append(f"| {name} | {tname} | {key.unit} | {default} | {valid} | {key.doc} |")
        lines.append("")
    return "\n".join(lines)
