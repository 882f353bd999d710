"""Checks across the keys of a case: what no single key's range can express."""

from __future__ import annotations

from ..errors import CaseError
from .schema import MAX_PARTICLES, NAME_CHARS, SCHEMA


def check_consistency(case) -> None:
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
    check_switches(case)
    check_waves(case)
    check_damping(case)
    if case.c0 <= 0:
        raise CaseError("the speed of sound is zero (physics.gravity = 0 and physics.c0 = 0); set physics.c0")
    if case.integrator.dt_min >= case.integrator.dt_max:
        raise CaseError("integrator.dt_min must be below integrator.dt_max")
    if not case.c0 ** 2 > 0:  # squared: a c0 of 1e-200 underflows to 0 in the equation of state
        raise CaseError(f"the speed of sound c0 = {case.c0:g} m/s is zero or vanishingly small "
                        f"(physics.c0, or physics.gravity for coefsound); set physics.c0")
    deepest = fluid_layers - min([0.0] + list(g.bottom_z) if g.kind == "flume" else [0.0])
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


def check_switches(case) -> None:
    """The on/off keys are true or false (TOML booleans), not strings or numbers."""
    for section, keys in SCHEMA.items():
        for name, key in keys.items():
            value = getattr(getattr(case, section), name)
            if key.type is bool and not isinstance(value, bool):
                raise CaseError(f"{section}.{name} must be true or false, got {value!r}")


def frequency_range(wavemaker) -> tuple[float, float]:
    """(f_min, f_max) of the wave components, Hz: the keys, or half and three times 1/tp for a 0."""
    wm = wavemaker
    return (wm.f_min if wm.f_min > 0 else 0.5 / wm.tp), (wm.f_max if wm.f_max > 0 else 3.0 / wm.tp)


def check_waves(case) -> None:
    """What the wavemaker keys say of each other and of the flume (the physics is checked where the
    paddle motion is built, mpisph.wavemaker.piston.make_wavemaker)."""
    wm, g = case.wavemaker, case.geometry
    if wm.order == 2 and wm.kind == "none":
        raise CaseError("wavemaker.order = 2 needs a moving paddle; set wavemaker.kind or use wavemaker.order = 1")
    if wm.order == 2 and wm.second_order_theory == "madsen" and wm.kind != "piston":
        raise CaseError(f"wavemaker.second_order_theory = 'madsen' is for regular waves (wavemaker.kind = "
                        f"'piston'), not '{wm.kind}'; use second_order_theory = 'schaffer'")
    if wm.order == 2 and wm.absorption and wm.kind != "piston":
        # the absorber's target is the linear sea: it would read the bound waves as reflected ones
        raise CaseError(f"wavemaker.absorption = true with wavemaker.order = 2 is for regular waves; the "
                        f"'{wm.kind}' target holds no bound waves: use wavemaker.order = 1 or absorption = false")
    if wm.absorption and g.kind != "flume":
        raise CaseError("wavemaker.absorption = true needs the paddle of geometry.kind = 'flume'")
    if wm.kind in ("irregular", "focused"):
        f_min, f_max = frequency_range(wm)
        if not f_min < f_max:
            raise CaseError(f"wavemaker.f_min ({f_min:g} Hz) must be below wavemaker.f_max ({f_max:g} Hz); "
                            f"widen the frequency range")
        if not f_min < 1.0 / wm.tp < f_max:
            raise CaseError(f"the peak frequency 1/tp = {1.0 / wm.tp:g} Hz is outside wavemaker.f_min .. f_max "
                            f"({f_min:g} .. {f_max:g} Hz); move the range to include it, or set both to 0")
    if wm.kind == "focused" and not wm.focus_x < g.length:
        raise CaseError(f"wavemaker.focus_x = {wm.focus_x:g} m is beyond the end wall (geometry.length = "
                        f"{g.length:g} m); focus the group inside the flume")


def check_damping(case) -> None:
    """The damping zone lies inside the tank or flume, its start before its end; both 0 is no zone."""
    d, length = case.damping, case.geometry.length
    if d.x_start == 0.0 and d.x_end == 0.0:
        return
    if not d.x_start < d.x_end:
        raise CaseError(f"damping.x_start = {d.x_start:g} m is not before damping.x_end = {d.x_end:g} m; "
                        f"give the zone's start, then its end further along the flume (or both 0 for none)")
    if d.x_end > length:
        raise CaseError(f"damping.x_end = {d.x_end:g} m is beyond the end wall (geometry.length = {length:g} "
                        f"m); end the zone at the wall or before it")
