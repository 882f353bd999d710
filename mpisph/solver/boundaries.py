"""What the boundary treatment does to a rank's particles before each pair sum.

DBC (the paper's dynamic boundary particles): nothing; their density follows the continuity
equation in the pair sums. mDBC (physics/mdbc.py): after a halo exchange that brings the fluid
around every owned boundary particle's ghost node, the owned boundary particles take the density
extrapolated from it, and, in the slip modes, a velocity for the pair terms only (their motion stays
prescribed); the pair sum's own exchange then carries those values to the neighbours' ghosts.
"""

from __future__ import annotations

import numpy as np

from ..physics.eos import tait_b
from ..physics.mdbc import BRANCH_NAMES, GhostNodes, empty_result, mdbc_correction, mdbc_parameters
from ..state import BOUNDARY_FIELDS, FLUID, particles_of


class DynamicBoundary:
    """DBC: boundary particles are left to the pair sums."""

    reach = 0.0  # how far beyond a boundary particle, in x, what it needs of the fluid goes

    def fields_for_pairs(self, sim, fields: dict) -> dict:
        return fields


class ModifiedDynamicBoundary:
    """mDBC: each owned boundary particle's density (and slip velocity) from its ghost node."""

    def __init__(self, case, particles: dict, kernel, h: float):
        # the ghost-node offsets and normals by global id (build's order), on every rank: they are
        # fixed in each particle's frame, so they need not travel with the particles
        self.geometry_by_gid = {name: particles[name] for name in BOUNDARY_FIELDS}
        ph = case.physics
        self.parameters = mdbc_parameters(kernel.kid, h, kernel.support, ph.rho0, case.boundary.velocity,
                                          density_mode=case.boundary.density, gravity=ph.gravity,
                                          b_coef=tait_b(case.c0, ph.rho0, ph.gamma), gamma=ph.gamma,
                                          dx=case.particles.dx)
        self.slip = case.boundary.velocity != "original"
        boundary = particles["kind"] != FLUID
        # a ghost node this far from its particle in x, plus a support, is what the halo must cover
        self.reach = float(np.abs(particles["ghost_dx"][boundary]).max()) if boundary.any() else 0.0
        self.branch_counts = np.zeros(len(BRANCH_NAMES), np.int64)

    def fields_for_pairs(self, sim, fields: dict) -> dict:
        local, n_owned, grid = sim.local_particles(fields)
        gid = fields["gid"]
        geometry = {name: values[gid] for name, values in self.geometry_by_gid.items()}
        nodes = GhostNodes(fields["x"] + geometry["ghost_dx"], fields["z"] + geometry["ghost_dz"],
                           geometry["normal_x"], geometry["normal_z"], fields["u"], fields["w"])
        result = empty_result(n_owned)
        self.branch_counts += mdbc_correction(n_owned, particles_of(local), nodes, grid, self.parameters, result)
        boundary = fields["kind"] != FLUID
        fields["rho"][boundary] = result.rho[boundary]
        if not self.slip:
            return fields
        for_pairs = dict(fields)
        for_pairs["u"] = np.where(boundary, result.u, fields["u"])
        for_pairs["w"] = np.where(boundary, result.w, fields["w"])
        return for_pairs


def make_boundary(case, particles: dict, kernel, h: float):
    if case.boundary.kind == "mdbc":
        return ModifiedDynamicBoundary(case, particles, kernel, h)
    return DynamicBoundary()
