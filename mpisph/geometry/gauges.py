"""The gauges of a case: where the surface-elevation, velocity and profile gauges stand.

Sections are numbered as in the laboratory (gauges.section_at_paddle at x = 0, counting down
shorewards every gauges.section_spacing); a gauge may also be placed by x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import CaseError


@dataclass(frozen=True)
class GaugeSet:
    """The gauges of a case: names, positions and the columns of gauges.csv."""

    elevation_names: tuple
    elevation_x: np.ndarray
    elevation_bed: np.ndarray
    velocity_names: tuple
    velocity_x: np.ndarray
    velocity_z: np.ndarray
    profile_x: np.ndarray
    profile_bed: np.ndarray

    @property
    def columns(self) -> list[str]:
        cols = ["time [s]"]
        cols += [f"eta {n} [m]" for n in self.elevation_names]
        for n in self.velocity_names:
            cols += [f"u {n} [m/s]", f"w {n} [m/s]"]
        return cols

    def describe(self, still_water: float) -> dict:
        return {
            "still_water_level_m": still_water,
            "elevation": [{"name": n, "x_m": float(x), "bed_z_m": float(b), "still_water_depth_m":
                           float(still_water - b)} for n, x, b in
                          zip(self.elevation_names, self.elevation_x, self.elevation_bed)],
            "velocity": [{"name": n, "x_m": float(x), "z_m": float(z)} for n, x, z in
                         zip(self.velocity_names, self.velocity_x, self.velocity_z)],
            "profile_x_m": [float(x) for x in self.profile_x],
        }


def _section_x(cfg, section):
    return (cfg.section_at_paddle - section) * cfg.section_spacing


def _label(section):
    return f"section {section:g}"


def _positions_and_names(cfg, sections, xs) -> tuple[list, list]:
    """x and name of gauges given by section number, then of those given by x."""
    positions = [_section_x(cfg, s) for s in sections] + list(xs)
    names = [_label(s) for s in sections] + [f"x {x:g} m" for x in xs]
    return positions, names


def make_gauges(case, domain) -> GaugeSet:
    """Gauge positions from the case; a gauge outside the flume or in air is a CaseError."""
    cfg = case.gauges
    length = case.geometry.length
    still = domain.still_water
    ex, en = _positions_and_names(cfg, cfg.elevation_sections, cfg.elevation_x)
    vx, vn = _positions_and_names(cfg, cfg.velocity_sections, cfg.velocity_x)
    for name, x in zip(en + vn, ex + vx):
        if not 0.0 < x < length:
            raise CaseError(f"gauge '{name}' at x = {x:.3f} m lies outside the flume (0 to {length} m); "
                            f"move it or lengthen geometry.length")
    ex, vx = np.array(ex, dtype=np.float64), np.array(vx, dtype=np.float64)
    vz = domain.bed(vx) + cfg.velocity_above_bottom
    for name, x, z in zip(vn, vx, vz):
        if z >= still:
            raise CaseError(f"velocity gauge '{name}' at x = {x:.3f} m, z = {z:.3f} m is above the "
                            f"still-water level ({still} m); move it offshore or lower "
                            f"gauges.velocity_above_bottom")
    for name, x in zip(en, ex):
        if domain.bed(x) >= still:
            raise CaseError(f"elevation gauge '{name}' at x = {x:.3f} m stands on dry beach (bed "
                            f"{domain.bed(x):.3f} m above z = 0); move it offshore")
    if cfg.profile_spacing > 0:
        px = np.arange(cfg.profile_spacing, length, cfg.profile_spacing)
        px = px[domain.bed(px) < still]
    else:
        px = np.empty(0)
    return GaugeSet(tuple(en), ex, domain.bed(ex), tuple(vn), vx, vz, px, domain.bed(px))
