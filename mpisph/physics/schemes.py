"""The pair sums with the low-dissipation levers, each off by default (docs/schemes.md):

- riemann: between fluid particles, Zhang, Hu & Adams's (2017) Riemann-solver WCSPH with its
  low-dissipation limiter instead of Monaghan's artificial viscosity (physics/terms.py has the
  formulas). Between a fluid and a boundary particle the dynamic boundary's pair terms stay: P_a /
  rho_a^2 + P_b / rho_b^2 with the artificial viscosity alpha times the boundary factor, and
  m_b v_ab . grad_a W_ab in the continuity equation (the paper's own walls are dummy particles with
  extrapolated pressures, which mpisph's DBC and mDBC walls are not).
- laminar_sps: Lo & Shao's laminar viscosity nu0 and the SPS stress of Dalrymple & Rogers (2006)
  instead of the artificial viscosity, between every pair (nu0 times the boundary factor between
  fluid and boundary particles, as DualSPHysics' ViscoBoundFactor); the stress from the pre-pass of
  physics/sps.py.
- kernel_correction: Bonet & Lok's renormalised gradient (physics/correction.py). A fluid particle's
  continuity takes L_a grad_a W_ab; its pressure term -sum_b m_b (P_a / rho_a^2 L_a + P_b / rho_b^2 L_b)
  grad_a W_ab, each particle's pressure with its own matrix (with the Riemann solver, each one's share
  of P*), and the dissipation (artificial viscosity, the limited Riemann dissipation) its matrix's
  mean (L_a + L_b) / 2. The pair's forces are equal and opposite, so momentum is conserved, and the
  pressure term is the one whose work matches the corrected continuity equation's compression, so
  the pair sums conserve energy as the uncorrected ones do; the mean (L_a + L_b) / 2 on the pressure
  too conserved momentum but not energy, and a still tank with the recommended flume's kernel blew
  up within 0.4 s. With a boundary b L_a stands for L_b (the wall particle receives no force, and its
  matrix, its support cut by the wall's far side, says nothing of the fluid). The laminar, SPS and
  delta-SPH terms keep the plain gradient; boundary particles' continuity is DBC's, plain. With
  kernel_correction_continuity = false the fluid's continuity keeps the plain gradient too, and the
  correction acts on the momentum equation alone: the density rate is then that of the particles'
  kernel sum, as without the correction (docs/propagation.md: with the corrected continuity the
  flume's water column packs down near the bed over a wave train while its density stays put). With
  kernel_correction_pressure = "dynamic" the still water's hydrostatic pressure P_h = rho0 g (d - z)
  keeps the plain gradient and L acts on P - P_h alone: beside a vertical wall L changes across the
  support, and on the whole pressure, which grows downwards, that drives a circulation
  (docs/schemes.md).

The pair terms of every lever are in physics/rates.py's fluid_sums, which this module's pair sums share
with the plain ones. A lever that is off is absent from the compiled loop, not multiplied by zero: its
argument is None and Numba prunes the branch, so each combination of levers is its own loop,
compiled when first used. With every lever off the solver calls physics/rates.py's rates_of_slice.
"""

from __future__ import annotations

import numba as nb

from .correction import correction_matrices, hydrostatic_shares
from .rates import pair_constants, prepare, rates_of_slice, slice_sums
from .sps import sps_stress
from .vector import VECTOR


def uses_pre_pass(params) -> bool:
    """Whether the pair sums need per-particle values of every neighbour's neighbourhood (the SPS stress,
    the correction matrix), so that the halo must reach a support further."""
    return bool(params.laminar_sps or params.kernel_correction)


def pair_sum_function(prepared, params):
    """The slice function of a pair sum (as physics/rates.py rates_of_slice) and the extra arguments it
    takes after out: rates_of_slice and none with every lever off, else scheme_rates_of_slice with the
    limiter (or None), the SPS stress, the correction matrices and the hydrostatic shares of the
    pressure (each None when off)."""
    if not (params.riemann or uses_pre_pass(params)):
        return rates_of_slice, ()
    riemann = float(params.riemann_limiter) if params.riemann else None
    stress = sps_stress(prepared, params) if params.laminar_sps else None
    correction = correction_matrices(prepared, params) if params.kernel_correction else None
    hydrostatic = hydrostatic_shares(prepared, params) if params.kernel_correction and params.correction_dynamic \
        else None
    return scheme_rates_of_slice, (riemann, stress, correction, hydrostatic)


def compute_scheme_rates(n_owned, particles, grid, params, shifting, out) -> int:
    """physics/rates.py compute_rates with the levers params switches on (for tests and tools)."""
    prepared = prepare(particles, grid, params)
    function, extra = pair_sum_function(prepared, params)
    return function(0, prepared.order.size, n_owned, prepared, params, shifting, out, *extra)


@nb.njit(nogil=True, **VECTOR)
def scheme_rates_of_slice(first, last, n_owned, prepared, params, shifting, out, riemann, stress, correction,
                          hydrostatic):
    """rates_of_slice with the levers: riemann the limiter eta or None, stress the SPS tau / rho^2 of the
    sorted particles (physics/sps.py) or None, correction their L and hydrostatic the share of their
    P / rho^2 that keeps the plain gradient (physics/correction.py) or None. The
    levers go down as arguments of their own: Numba prunes a branch on an argument being None, not on
    an item of a tuple."""
    return slice_sums(pair_constants(params, riemann, stress), first, last, n_owned, prepared, params, shifting,
                      out, riemann, stress, correction, hydrostatic)
