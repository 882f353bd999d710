"""Second-order wavemaker theory for pairs of first-order components, by modes (Schaffer 1996,
Second-order wavemaker theory for irregular waves, Ocean Eng. 23; here computed from the
boundary-value problem rather than from his closed forms).

A piston X1(t) = sum_n Re(xi_n e^(i omega_n t)) makes at first order, for each component, Biesel's
progressive wave and the evanescent modes: phi1 = sum_n Re(Phi_n e^(i omega_n t)),
    Phi_n = sum_j c_nj cosh k_nj(d + z) e^(-i k_nj x),   c_nj = -omega_n xi_n sinh(k_nj d) / (k_nj^2 N_nj),
k_n0 = k(omega_n) real and k_nj = -i kappa_j for the evanescent modes (nearfield.py), N = int cosh^2.
At second order every pair (n, m) of components makes waves at the sum frequency omega_n + omega_m
and, for n != m, at the difference omega_n - omega_m (a difference pair is the sum pair of n and the
complex conjugate of m: frequency -omega_m, wavenumbers -conj(k_mj), coefficients conj(c_mj)). The
pair forces the free-surface condition
    phi2_tt + g phi2_z = -d/dt |grad phi1|^2 + (1/g) phi1_t d/dz (phi1_tt + g phi1_z)    at z = 0,
each pair of modes (i, j) answered by a forced (bound) potential A_ij cosh K_ij(d + z) e^(-i K_ij x),
K_ij = k_ni + k_mj; the progressive pair's is Stokes' second harmonic (n = m) or the bound long wave
under the group (a difference pair). The paddle condition at the mean paddle position,
    phi2_x(0, z) = dX2/dt - X1 phi1_xx(0, z),
is met by the free modes at the pair's frequency. The progressive free mode's amplitude is the
projection of what the forced potentials and the paddle's excursion leave on cosh K(d + z), K the
free wavenumber of the pair's frequency; the paddle motion Re(xi2 e^(i omega t)) that makes it zero
cancels the spurious free wave. The sums over the modes converge as 1/modes (the corner of the
paddle and the free surface is singular), and are extrapolated from modes and modes / 2.
"""

from __future__ import annotations

import math

import numpy as np

from .linear import wavenumber
from .nearfield import evanescent_wavenumbers

# pairs of components evaluated at once (the mode-pair arrays are pairs x (modes + 1)^2)
PAIRS_PER_CHUNK = 1024
# evanescent modes for a sea of many components: the second-order motion of run/jonswap_flume.toml's
# 200 components with 10 modes (extrapolated with 5) is within 0.08% (RMS) of 40's, 4 s against 23 s
SEA_MODES = 10


def cosh_product_integral(a, b, depth: float):
    """int_0^d cosh(a s) cosh(b s) ds for complex a, b (arrays broadcast)."""
    def sinh_over(u):
        tiny = np.abs(u) < 1e-12
        safe = np.where(tiny, 1.0, u)
        return np.where(tiny, depth, np.sinh(safe * depth) / safe)
    return 0.5 * (sinh_over(a + b) + sinh_over(a - b))


class Components:
    """First-order components: angular frequency omega (C,), paddle amplitude xi (C,) complex with
    X1 = Re(xi e^(i omega t)), their mode wavenumbers k (C, modes + 1) and coefficients c."""

    def __init__(self, omega, xi, depth: float, gravity: float, modes: int, _modes=None):
        self.omega = np.asarray(omega, dtype=np.float64)
        self.xi = np.asarray(xi, dtype=np.complex128)
        self.depth, self.gravity = depth, gravity
        if _modes is not None:
            self.k, self.c = _modes
            return
        k = np.empty((self.omega.size, modes + 1), dtype=np.complex128)
        for n, w in enumerate(self.omega):
            k[n, 0] = wavenumber(2.0 * math.pi / w, depth, gravity)
            k[n, 1:] = -1j * evanescent_wavenumbers(w, depth, modes, gravity)
        self.k = k
        self.c = (-self.omega[:, None] * self.xi[:, None] * np.sinh(k * depth)
                  / (k * k * cosh_product_integral(k, k, depth)))

    def conjugate(self) -> Components:
        """The complex conjugate components: frequency -omega (the difference pairs' second member)."""
        return Components(-self.omega, np.conj(self.xi), self.depth, self.gravity, 0,
                          _modes=(-np.conj(self.k), np.conj(self.c)))

    def take(self, index) -> Components:
        return Components(self.omega[index], self.xi[index], self.depth, self.gravity, 0,
                          _modes=(self.k[index], self.c[index]))

    def modes(self, which: slice) -> Components:
        """The same components with only the modes `which` (the progressive one is mode 0)."""
        return Components(self.omega, self.xi, self.depth, self.gravity, 0,
                          _modes=(self.k[:, which], self.c[:, which]))

    def progressive(self) -> Components:
        """The progressive modes alone: the far field."""
        return self.modes(slice(0, 1))

    def surface(self):
        """Phi, Phi_x, Phi_z, Phi_zz of each mode at x = 0, z = 0."""
        phi = self.c * np.cosh(self.k * self.depth)
        return phi, -1j * self.k * phi, self.c * self.k * np.sinh(self.k * self.depth), self.k * self.k * phi


def _ordered_forcing(omega_pair, a: Components, b: Components, gravity: float):
    """The free-surface forcing of the ordered product of a's mode i with b's mode j (P, i, j): the
    1/2 of Re(A e^(i wa t)) Re(B e^(i wb t)) at the sum frequency."""
    phi_a, ax, az, _ = a.surface()
    _, bx, bz, bzz = b.surface()
    gradient = ax[:, :, None] * bx[:, None, :] + az[:, :, None] * bz[:, None, :]
    surface = phi_a[:, :, None] * (gravity * bzz - (b.omega ** 2)[:, None] * bz)[:, None, :]
    return (-0.5j * omega_pair[:, None, None] * gradient
            + 0.5j * (a.omega / gravity)[:, None, None] * surface)


def _pair_projections(a: Components, b: Components, same):
    """(left, per_xi2, K): for each pair (a_p, b_p) at frequency omega_a + omega_b (> 0), the projection
    on cosh K(d + z) of phi2_x(0, z) that the first-order motion leaves to the free modes, and the
    projection of a paddle motion Re(xi2 e^(i omega t)) per unit xi2. same: a_p and b_p are one
    component (a self pair: one ordered product instead of two).

    The sums over M modes converge as 1/M, left(M) = left + C / M, so `left` is extrapolated from M
    and m = M // 2 modes, (M left(M) - m left(m)) / (M - m), which leaves O(1/M^2)."""
    modes = a.k.shape[1] - 1
    left, per_xi2, big_k = _pair_projections_of(a, b, same)
    if modes >= 2:
        half = modes // 2
        coarse, _, _ = _pair_projections_of(a.modes(slice(0, half + 1)), b.modes(slice(0, half + 1)), same)
        left = (modes * left - half * coarse) / (modes - half)
    return left, per_xi2, big_k


def _pair_projections_of(a: Components, b: Components, same):
    """_pair_projections with the modes as they are."""
    depth, gravity = a.depth, a.gravity
    omega = a.omega + b.omega
    frequencies, which = np.unique(omega, return_inverse=True)
    big_k = np.array([wavenumber(2.0 * math.pi / w, depth, gravity) for w in frequencies])[which]
    weight = np.where(same, 0.5, 1.0)
    with np.errstate(over="raise", invalid="raise"):
        try:
            forcing = weight[:, None, None] * (_ordered_forcing(omega, a, b, gravity)
                                               + _ordered_forcing(omega, b, a, gravity).transpose(0, 2, 1))
            pair_k = a.k[:, :, None] + b.k[:, None, :]
            forced = forcing / (gravity * pair_k * np.sinh(pair_k * depth)
                                - (omega ** 2)[:, None, None] * np.cosh(pair_k * depth))
            forced_flux = np.sum(-1j * pair_k * forced
                                 * cosh_product_integral(pair_k, big_k[:, None, None], depth), axis=(1, 2))
            # -X1 phi1_xx(0, z): the first-order velocity's change over the paddle's excursion
            excursion_flux = 0.5 * weight * (
                a.xi * np.sum(b.c * b.k ** 2 * cosh_product_integral(b.k, big_k[:, None], depth), axis=1)
                + b.xi * np.sum(a.c * a.k ** 2 * cosh_product_integral(a.k, big_k[:, None], depth), axis=1))
            per_xi2 = 1j * omega * np.sinh(big_k * depth) / big_k
        except FloatingPointError:
            raise OverflowError("second-order theory overflows: a component is too short for the depth") from None
    return excursion_flux - forced_flux, per_xi2, big_k


def cancelling_motion(a: Components, b: Components, same) -> np.ndarray:
    """xi2 (P,): the paddle motion Re(xi2 e^(i (omega_a + omega_b) t)) of each pair that leaves no
    free wave at its frequency."""
    xi2 = np.empty(a.omega.size, dtype=np.complex128)
    for start in range(0, a.omega.size, PAIRS_PER_CHUNK):
        part = slice(start, start + PAIRS_PER_CHUNK)
        left, per_xi2, _ = _pair_projections(a.take(part), b.take(part), np.asarray(same)[part])
        xi2[part] = -left / per_xi2
    return xi2


def free_wave(a: Components, b: Components, same, xi2=0.0) -> np.ndarray:
    """The free wave's complex elevation amplitude at the paddle, eta = Re(F e^(i(omega t - K x))),
    omega = omega_a + omega_b, that each pair makes with the paddle motion Re(xi2 e^(i omega t))."""
    left, per_xi2, big_k = _pair_projections(a, b, same)
    depth = a.depth
    # the free modes b_j cosh K_j(d + z) e^(-i K_j x): b_0 (-i K) int cosh^2 = the projection
    b0 = (left + per_xi2 * xi2) / (-1j * big_k * cosh_product_integral(big_k, big_k, depth))
    return -1j * (a.omega + b.omega) / a.gravity * b0 * np.cosh(big_k * depth)


def bound_wave(a: Components, b: Components, same) -> np.ndarray:
    """The bound wave of the progressive pair far from the paddle: its complex elevation amplitude
    at x = 0, eta = Re(B e^(i(omega t - (k_a + k_b) x))),
    eta2 = -(1/g) (phi2_t + |grad phi1|^2 / 2 + eta1 phi1_tz) at z = 0."""
    gravity, depth = a.gravity, a.depth
    pa, pb = a.progressive(), b.progressive()
    omega = a.omega + b.omega
    weight = np.where(same, 0.5, 1.0)
    forcing = weight * (_ordered_forcing(omega, pa, pb, gravity)
                        + _ordered_forcing(omega, pb, pa, gravity).transpose(0, 2, 1))[:, 0, 0]
    pair_k = pa.k[:, 0] + pb.k[:, 0]
    potential = forcing / (gravity * pair_k * np.sinh(pair_k * depth) - omega ** 2 * np.cosh(pair_k * depth))
    phi_a, ax, az, _ = pa.surface()
    phi_b, bx, bz, _ = pb.surface()
    gradient = weight * (ax * bx + az * bz)[:, 0]
    # eta1 phi1_tz: eta1 = -phi1_t / g
    tilt = 0.5 * weight * (a.omega * b.omega / gravity) * (phi_a * bz + phi_b * az)[:, 0]
    return -(1j * omega * potential * np.cosh(pair_k * depth) + 0.5 * gradient + tilt) / gravity


def difference_pairs(omega) -> tuple[np.ndarray, np.ndarray]:
    """(faster, slower): the indices of every difference pair n < m of the components, the faster
    one first, in the order of np.triu_indices."""
    n, m = np.triu_indices(omega.size, 1)
    return np.where(omega[n] > omega[m], n, m), np.where(omega[n] > omega[m], m, n)


def second_order_components(omega, amplitude, phase, depth: float, gravity: float, repeat_period: float,
                            modes: int):
    """(omega2, amplitude2, phase2): the paddle's second-order motion sum_j A_j sin(omega_j t + phi_j)
    that cancels the free waves of every sum pair (n <= m) and difference pair (n != m) of the
    first-order motion sum_n X_n sin(omega_n t + phi_n), gathered by frequency (every pair's is a whole
    multiple of 2 pi / repeat_period when the components' are)."""
    omega = np.asarray(omega, dtype=np.float64)
    # X_n sin(omega t + phi) = Re(xi e^(i omega t)), xi = -i X_n e^(i phi)
    components = Components(omega, -1j * np.asarray(amplitude) * np.exp(1j * np.asarray(phase)), depth,
                            gravity, modes)
    n, m = np.triu_indices(omega.size)
    sums = cancelling_motion(components.take(n), components.take(m), n == m)
    faster, slower = difference_pairs(omega)
    differences = cancelling_motion(components.take(faster), components.conjugate().take(slower),
                                    np.zeros(faster.size, dtype=bool))
    pair_omega = np.concatenate([omega[n] + omega[m], omega[faster] - omega[slower]])
    base = 2.0 * math.pi / repeat_period
    bins = np.rint(pair_omega / base).astype(np.int64)
    gathered = np.zeros(bins.max() + 1, dtype=np.complex128)
    np.add.at(gathered, bins, np.concatenate([sums, differences]))
    present = np.flatnonzero(np.abs(gathered) > 0.0)
    xi2 = gathered[present]
    # Re(xi2 e^(i omega t)) = |xi2| sin(omega t + arg xi2 + pi / 2)
    return present * base, np.abs(xi2), np.angle(xi2) + 0.5 * math.pi


def long_waves(motion, x: float, t, modes: int = SEA_MODES) -> tuple[np.ndarray, np.ndarray]:
    """(bound, free): the difference-frequency (long) waves of a first- or second-order piston motion
    (motion.HarmonicMotion) at x (m) over the times t (s), their progressive parts without the ramp.
    bound sums every pair's wave locked to the group, Re(B e^(i((omega_n - omega_m) t - (k_n - k_m) x)));
    free sums the free long waves Re(F e^(i((omega_n - omega_m) t - K x))) that the motion's first-order
    part makes, K the free wavenumber of the difference frequency: Longuet-Higgins & Stewart's set-down
    and the spurious long waves that run ahead of the group. A motion with its second order
    (second_order_components) cancels every pair's free wave, so what it makes is bound alone."""
    t = np.asarray(t, dtype=np.float64)
    omega = motion.omega
    components = Components(omega, -1j * motion.amplitude * np.exp(1j * motion.phase), motion.depth,
                            motion.gravity, modes)
    faster, slower = difference_pairs(omega)
    bound = np.zeros(t.size)
    free = np.zeros(t.size)
    for start in range(0, faster.size, PAIRS_PER_CHUNK):
        fast, slow = faster[start:start + PAIRS_PER_CHUNK], slower[start:start + PAIRS_PER_CHUNK]
        a, b = components.take(fast), components.conjugate().take(slow)
        same = np.zeros(fast.size, dtype=bool)
        difference = omega[fast] - omega[slow]
        turning = np.exp(1j * np.multiply.outer(t, difference))
        locked_k = motion.wavenumber[fast] - motion.wavenumber[slow]
        bound += np.real(turning @ (bound_wave(a, b, same) * np.exp(-1j * locked_k * x)))
        free_k = np.array([wavenumber(2.0 * math.pi / w, motion.depth, motion.gravity) for w in difference])
        free += np.real(turning @ (free_wave(a, b, same) * np.exp(-1j * free_k * x)))
    return bound, free
