"""Initial particles of the three case kinds: a still tank, a dam break and a wave flume.

Walls, bottom, beach and paddle are dynamic boundary particles (Dalrymple & Knio 2001; Crespo et al.
2007) in parallel layers: the first on the wall line at spacing dx, each further one half a spacing
further out and shifted half a spacing along it (staggered; SPHysics has two, geometry.boundary_layers
may give more to fill the kernel support behind the wall). Fluid sits on a square
lattice of spacing dx, at least dx/2 from every wall, at hydrostatic density.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import CaseError
from ..physics.eos import hydrostatic_density
from ..physics.kernels import KERNELS
from ..state import BOUNDARY_FIELDS, FLUID, PADDLE, WALL
from .domain import Domain, bed_polyline
from .normals import mirror_through, nearest_on_polyline, offset_polyline

# mDBC's boundary interface lies this far (in dx) in front of the first boundary layer, on the fluid side
INTERFACE_DISTANCE = 0.5


def _layers(points, dx, outward, count, first_offset=0.0):
    """Staggered boundary layers along a polyline.

    points: (m, 2) vertices; outward: +1 or -1, the side (left normal times outward) the layers go to:
    the first first_offset from the polyline, each further one dx/2 further out and shifted dx/2 along
    the wall from the one before. Returns (x, z) of all layers, a vertex shared by two segments taken once.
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
            xs.append(x0 + tx * s + nx * (first_offset + 0.5 * dx * layer))
            zs.append(z0 + tz * s + nz * (first_offset + 0.5 * dx * layer))
    return np.concatenate(xs), np.concatenate(zs)


def _lattice(x_lo, x_hi, z_lo, z_hi, dx):
    nx = int(math.floor((x_hi - x_lo) / dx + 1e-9)) + 1
    nz = int(math.floor((z_hi - z_lo) / dx + 1e-9)) + 1
    gx, gz = np.meshgrid(x_lo + dx * np.arange(nx), z_lo + dx * np.arange(nz), indexing="ij")
    return gx.ravel(), gz.ravel()


def _outlines(g, bed_x, bed_z, behind):
    """The wall line and the paddle's (None without one), traced with the fluid on their left."""
    if g.kind != "flume":
        return np.array([(0.0, g.height), (0.0, 0.0), (g.length, 0.0), (g.length, g.height)]), None
    # the bed runs on behind the paddle's rest position far enough for its stroke and its layers
    floor = [(-behind, 0.0)] if behind > 0 else []
    floor += list(zip(bed_x, bed_z))
    return np.array(floor + [(g.length, g.height)]), np.array([(0.0, g.height), (0.0, 0.0)])


def _boundaries(g, dx, bed_x, bed_z, behind, first_offset):
    """(x, z) of the wall and of the paddle particles: left wall (or paddle), bottom and right wall
    traced as one outline with the fluid on its left, in g.boundary_layers staggered layers, the
    first first_offset behind the outline."""
    wall_line, paddle_line = _outlines(g, bed_x, bed_z, behind)
    wx, wz = _layers(wall_line, dx, -1, g.boundary_layers, first_offset)
    if paddle_line is None:
        return wx, wz, np.empty(0), np.empty(0)
    # the paddle reaches down to the bed line itself: its lowest particle slides over the bed's
    # own, so no gap opens under the paddle as it moves (fluid escaped behind it otherwise)
    px, pz = _layers(paddle_line, dx, -1, g.boundary_layers, first_offset)
    return wx, wz, px, pz


def _boundary_geometry(g, dx, bed_x, bed_z, behind, first_offset, x, z, kind):
    """mDBC's BOUNDARY_FIELDS of every particle (zero for fluid): the unit normal of the boundary
    interface into the fluid and the offset from the particle to its ghost node, its mirror image
    through the interface, which lies INTERFACE_DISTANCE * dx in front of the first layer.

    Wall particles mirror through the wall line's interface, a corner particle (nearest to a vertex
    where the interface turns: behind the tank's bottom corners, the toe of a slope, where a beach
    meets the end wall) through that vertex. Paddle particles mirror through the paddle's interface,
    those below the bed's interface through the corner where the two meet: offsets in the paddle's
    frame, which stay right as it moves as long as the bed is level over the stroke (it is flat in
    every flume case). The bed's own particles ignore the paddle: the corner moves over them.
    first_offset is how far behind the outline the first layer lies (dx/2 with mDBC: the interface is
    then the outline itself).
    """
    distance = INTERFACE_DISTANCE * dx - first_offset
    wall_line, paddle_line = _outlines(g, bed_x, bed_z, behind)
    qx, qz = np.zeros_like(x), np.zeros_like(z)
    wall = kind == WALL
    interface = offset_polyline(wall_line, distance)
    qx[wall], qz[wall], _ = nearest_on_polyline(x[wall], z[wall], interface)
    paddle = kind == PADDLE
    if paddle_line is not None and paddle.any():
        face_x = paddle_line[0, 0] + distance
        corner_z = float(np.interp(face_x, interface[:, 0], interface[:, 1]))
        qx[paddle] = face_x
        qz[paddle] = np.maximum(z[paddle], corner_z)
    boundary = wall | paddle
    fields = {name: np.zeros_like(x) for name in BOUNDARY_FIELDS}
    for name, values in zip(BOUNDARY_FIELDS, mirror_through(x[boundary], z[boundary], qx[boundary],
                                                            qz[boundary])):
        fields[name][boundary] = values
    return fields


def _fluid(g, dx, bed_x, bed_z, surface):
    """(x, z) of the fluid lattice: spacing dx, at least dx/2 from the bed line and the walls."""
    right = g.column_width if g.kind == "dam_break" else g.length
    fx, fz = _lattice(0.5 * dx, right - 0.5 * dx, 0.5 * dx + min(0.0, float(bed_z.min())), surface, dx)
    above = fz > np.interp(fx, bed_x, bed_z)
    if bed_x.size > 1:
        qx, qz, _ = nearest_on_polyline(fx, fz, np.column_stack([bed_x, bed_z]))
        clearance = np.hypot(fx - qx, fz - qz)
    else:
        clearance = fz - float(bed_z[0])
    inside = (above & (clearance >= 0.5 * dx - 1e-9) & (fz <= surface + 1e-9)
              & (fx <= right - 0.5 * dx + 1e-9))
    if not inside.any():
        raise CaseError("the geometry leaves no fluid particle: deepen geometry.water_depth or lower the "
                        "bottom")
    return fx[inside], fz[inside]


def fill_level(geometry) -> float:
    """The level the builder fills the water to, whose hydrostatic pressure the initial densities hold."""
    return geometry.column_height if geometry.kind == "dam_break" else geometry.water_depth


def build(case, stroke: float = 0.0):
    """All particles of the case, in global-id order, and the domain box."""
    g, dx = case.geometry, case.particles.dx
    rho0 = case.physics.rho0
    support = KERNELS[case.particles.kernel].support * case.h
    bed_x, bed_z = bed_polyline(g)
    if float(bed_z[-1]) >= g.height:
        raise CaseError(f"the bottom reaches z = {float(bed_z[-1]):.3f} m at the end wall, above "
                        f"geometry.height = {g.height} m; raise the walls or shorten the flume")
    # mDBC's interface lies dx/2 in front of the first layer: with the layers dx/2 behind the
    # outline it is the outline, and the fluid keeps its dx/2 from it
    first_offset = 0.5 * dx if case.boundary.kind == "mdbc" else 0.0
    thickness = first_offset + 0.5 * dx * (g.boundary_layers - 1)  # from the outline to the last layer
    behind = stroke / 2.0 + thickness + 2.0 * dx if g.kind == "flume" else 0.0
    wx, wz, px, pz = _boundaries(g, dx, bed_x, bed_z, behind, first_offset)
    surface = fill_level(g)
    fx, fz = _fluid(g, dx, bed_x, bed_z, surface)

    x = np.concatenate([fx, wx, px])
    z = np.concatenate([fz, wz, pz])
    kind = np.concatenate([np.full(fx.size, FLUID), np.full(wx.size, WALL), np.full(px.size, PADDLE)])
    n = x.size
    particles = {
        "x": x.astype(np.float64),
        "z": z.astype(np.float64),
        "u": np.zeros(n),
        "w": np.zeros(n),
        "rho": hydrostatic_density(surface - z, rho0, case.physics.gravity, case.c0, case.physics.gamma),
        # boundary particles weigh what fluid particles do (SPHysics, DualSPHysics): with half that
        # (the area a particle of two layers dx/2 apart stands for) the wall pushed back too weakly
        # and the bottom row of 0.7 m of water sank into the bed within 0.3 s (with mDBC too: the
        # fluid leaked through the tank's bed within 8 s)
        "mass": np.full(n, rho0 * dx * dx),
        "kind": kind.astype(np.int8),
        "gid": np.arange(n, dtype=np.int64),
        "x_rest": x.astype(np.float64).copy(),
    }
    particles.update(_boundary_geometry(g, dx, bed_x, bed_z, behind, first_offset, particles["x"], particles["z"],
                                        kind))
    # (x_min, z_min) is the origin of the neighbour grid: the same expressions since the first
    # runs, so that every run with the same case keeps its bits
    domain = Domain(
        x_min=-behind - thickness - 2 * support, x_max=g.length + thickness + 2 * support,
        z_min=min(0.0, float(bed_z.min())) - thickness - 2 * support, z_max=2.0 * g.height + 2 * support,
        bed_x=tuple(np.concatenate([[-behind], bed_x]) if behind > 0 else bed_x),
        bed_z=tuple(np.concatenate([[0.0], bed_z]) if behind > 0 else bed_z),
        still_water=surface if g.kind != "dam_break" else 0.0,
    )
    return particles, domain
