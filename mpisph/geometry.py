"""Initial particles of the three case kinds: a still tank, a dam break and a wave flume.

Walls, bottom, beach and paddle are dynamic boundary particles (Dalrymple & Knio 2001; Crespo et al.
2007) in parallel layers: the first on the wall line at spacing dx, each further one half a spacing
further out and shifted half a spacing along it (staggered; SPHysics has two, geometry.boundary_layers
may give more to fill the kernel support behind the wall). Fluid sits on a square
lattice of spacing dx, at least dx/2 from every wall, at hydrostatic density.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import CaseError
from .sph import FLUID, PADDLE, WALL

FIELDS = ("x", "z", "u", "w", "rho", "mass", "kind", "gid", "x_rest")
# what the Verlet integrator keeps of the previous step, carried with the particles like FIELDS
PREVIOUS_STEP_FIELDS = ("u_prev", "w_prev", "rho_prev")


@dataclass(frozen=True)
class Domain:
    """Where particles may be: outside this box they are removed and counted."""

    x_min: float
    x_max: float
    z_min: float
    z_max: float
    bed_x: tuple  # bottom polyline
    bed_z: tuple
    still_water: float  # z of the still-water level

    def bed(self, x):
        return np.interp(x, self.bed_x, self.bed_z)


def hydrostatic_density(depth_below_surface, rho0, gravity, c0, gamma):
    """Invert Tait for P = rho0 g (d - z); zero pressure above the surface."""
    b_coef = c0 * c0 * rho0 / gamma
    p = rho0 * gravity * np.maximum(depth_below_surface, 0.0)
    return rho0 * (1.0 + p / b_coef) ** (1.0 / gamma)


def _layers(points, dx, outward, count):
    """Staggered boundary layers along a polyline.

    points: (m, 2) vertices; outward: +1 or -1, the side (left normal times outward) the layers behind
    the first go to, each dx/2 further out and shifted dx/2 along the wall from the one before.
    Returns (x, z) of all layers, a vertex shared by two segments taken once.
    """
    xs, zs = [], []
    for k in range(len(points) - 1):
        (x0, z0), (x1, z1) = points[k], points[k + 1]
        length = math.hypot(x1 - x0, z1 - z0)
        steps = max(1, int(round(length / dx)))
        tx, tz = (x1 - x0) / length, (z1 - z0) / length
        nx, nz = -tz * outward, tx * outward
        step = length / steps
        last_segment = k == len(points) - 2
        for layer in range(count):
            if layer % 2 == 0:
                s = np.arange(steps + 1 if last_segment else steps) * step
            else:
                s = (np.arange(steps) + 0.5) * step
            xs.append(x0 + tx * s + nx * 0.5 * dx * layer)
            zs.append(z0 + tz * s + nz * 0.5 * dx * layer)
    return np.concatenate(xs), np.concatenate(zs)


def _lattice(x_lo, x_hi, z_lo, z_hi, dx):
    nx = int(math.floor((x_hi - x_lo) / dx + 1e-9)) + 1
    nz = int(math.floor((z_hi - z_lo) / dx + 1e-9)) + 1
    gx, gz = np.meshgrid(x_lo + dx * np.arange(nx), z_lo + dx * np.arange(nz), indexing="ij")
    return gx.ravel(), gz.ravel()


def build(case, stroke: float = 0.0):
    """All particles of the case, in global-id order, and the domain box."""
    g, dx = case.geometry, case.particles.dx
    rho0, grav, c0, gamma = case.physics.rho0, case.physics.gravity, case.c0, case.physics.gamma
    support = case.h * 2.0
    if g.kind == "flume" and g.bottom_x:
        bed_x, bed_z = np.array(g.bottom_x), np.array(g.bottom_z)
    else:
        bed_x, bed_z = np.array([0.0]), np.array([0.0])
    if bed_x[-1] < g.length:  # the last segment runs on to the end wall
        slope = (bed_z[-1] - bed_z[-2]) / (bed_x[-1] - bed_x[-2]) if bed_x.size > 1 else 0.0
        z_at_end = bed_z[-1] + slope * (g.length - bed_x[-1])
    else:
        z_at_end = float(np.interp(g.length, bed_x, bed_z))
    inner = bed_x < g.length
    bed_x_arr = np.append(bed_x[inner], g.length)
    bed_z_arr = np.append(bed_z[inner], z_at_end)
    z_end = float(bed_z_arr[-1])
    if z_end >= g.height:
        raise CaseError(f"the bottom reaches z = {z_end:.3f} m at the end wall, above geometry.height = "
                        f"{g.height} m; raise the walls or shorten the flume")

    # the bed runs on behind the paddle's rest position far enough for its stroke and its layers
    thickness = 0.5 * dx * (g.boundary_layers - 1)  # from the first boundary layer to the last
    behind = stroke / 2.0 + thickness + 2.0 * dx if g.kind == "flume" else 0.0
    floor_pts = [(-behind, 0.0)] if behind > 0 else []
    floor_pts += list(zip(bed_x_arr, bed_z_arr))
    walls_x, walls_z = [], []
    # left wall (or paddle), bottom, right wall as one outline traced with the fluid on its left
    if g.kind == "flume":
        bx, bz = _layers(np.array(floor_pts + [(g.length, g.height)]), dx, -1, g.boundary_layers)
        # the paddle reaches down to the bed line itself: its lowest particle slides over the bed's
        # own, so no gap opens under the paddle as it moves (fluid escaped behind it otherwise)
        px, pz = _layers(np.array([(0.0, g.height), (0.0, 0.0)]), dx, -1, g.boundary_layers)
    else:
        outline = [(0.0, g.height), (0.0, 0.0), (g.length, 0.0), (g.length, g.height)]
        bx, bz = _layers(np.array(outline), dx, -1, g.boundary_layers)
        px, pz = np.empty(0), np.empty(0)
    walls_x.append(bx)
    walls_z.append(bz)

    # fluid lattice
    surface = g.column_height if g.kind == "dam_break" else g.water_depth
    right = g.column_width if g.kind == "dam_break" else g.length
    fx, fz = _lattice(0.5 * dx, right - 0.5 * dx, 0.5 * dx + min(0.0, float(bed_z_arr.min())), surface, dx)
    bed_here = np.interp(fx, bed_x_arr, bed_z_arr)
    slope = np.abs(np.gradient(bed_z_arr, bed_x_arr)) if bed_x_arr.size > 1 else np.zeros(1)
    slope_here = np.interp(fx, bed_x_arr, slope)
    clearance = (fz - bed_here) / np.sqrt(1.0 + slope_here ** 2)  # distance from the bed line
    inside = (clearance >= 0.5 * dx - 1e-9) & (fz <= surface + 1e-9) & (fx <= right - 0.5 * dx + 1e-9)
    fx, fz = fx[inside], fz[inside]
    if fx.size == 0:
        raise CaseError("the geometry leaves no fluid particle: deepen geometry.water_depth or lower the "
                        "bottom")

    wx = np.concatenate(walls_x)
    wz = np.concatenate(walls_z)
    x = np.concatenate([fx, wx, px])
    z = np.concatenate([fz, wz, pz])
    kind = np.concatenate([np.full(fx.size, FLUID), np.full(wx.size, WALL), np.full(px.size, PADDLE)])
    n = x.size
    depth = surface - z
    rho = hydrostatic_density(depth, rho0, grav, c0, gamma)
    particles = {
        "x": x.astype(np.float64),
        "z": z.astype(np.float64),
        "u": np.zeros(n),
        "w": np.zeros(n),
        "rho": rho,
        # boundary particles weigh what fluid particles do (SPHysics, DualSPHysics): with half that
        # (the area a particle of two layers dx/2 apart stands for) the wall pushed back too weakly
        # and the bottom row of 0.7 m of water sank into the bed within 0.3 s
        "mass": np.full(n, rho0 * dx * dx),
        "kind": kind.astype(np.int8),
        "gid": np.arange(n, dtype=np.int64),
        "x_rest": x.astype(np.float64).copy(),
    }
    domain = Domain(
        x_min=-behind - thickness - 2 * support, x_max=g.length + thickness + 2 * support,
        z_min=min(0.0, float(bed_z_arr.min())) - thickness - 2 * support, z_max=2.0 * g.height + 2 * support,
        bed_x=tuple(np.concatenate([[-behind], bed_x_arr]) if behind > 0 else bed_x_arr),
        bed_z=tuple(np.concatenate([[0.0], bed_z_arr]) if behind > 0 else bed_z_arr),
        still_water=surface if g.kind != "dam_break" else 0.0,
    )
    return particles, domain
