"""2D smoothing kernels, W(r, h) = w(q) / h^2 with q = r / h.

Each kernel is a pair of Numba functions of q: w(q), the dimensionless kernel, and g(q) =
(dw/dq) / q, so that grad_a W_ab = r_ab * g(q) / h^4 without dividing by r. The seed paper prints
15 / (pi h^2) for the 2D cubic spline; the correct factor is 15 / (7 pi h^2) (Monaghan & Lattanzio
1985), written here in the equivalent SPHysics form 10 / (7 pi) (1 - 1.5 q^2 + 0.75 q^3).

Adding a kernel: write its w and g below, give it the next id in `kernel_w`/`kernel_g`, and add one
line to KERNELS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

# kernel ids, the order of KERNELS below
CUBIC, WENDLAND, QUINTIC, GAUSSIAN = 0, 1, 2, 3

_CUBIC = 10.0 / (7.0 * math.pi)
_WENDLAND = 7.0 / (4.0 * math.pi)
_QUINTIC = 7.0 / (478.0 * math.pi)
_GAUSS_TAIL = math.exp(-9.0)
_GAUSS = 1.0 / (math.pi * (1.0 - 10.0 * _GAUSS_TAIL))  # shifted to vanish at q = 3, renormalised


@nb.njit(cache=True, inline="always")
def cubic_w(q):
    """Cubic B-spline, Monaghan & Lattanzio (1985), support 2h."""
    if q < 1.0:
        return _CUBIC * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return _CUBIC * 0.25 * t * t * t
    return 0.0


@nb.njit(cache=True, inline="always")
def cubic_g(q):
    if q < 1.0:
        return _CUBIC * (-3.0 + 2.25 * q)
    if q < 2.0:
        t = 2.0 - q
        return -_CUBIC * 0.75 * t * t / q
    return 0.0


@nb.njit(cache=True, inline="always")
def wendland_w(q):
    """Wendland C2 (Wendland 1995), support 2h: 7/(4 pi) (1 - q/2)^4 (2q + 1)."""
    if q < 2.0:
        t = 1.0 - 0.5 * q
        t2 = t * t
        return _WENDLAND * t2 * t2 * (2.0 * q + 1.0)
    return 0.0


@nb.njit(cache=True, inline="always")
def wendland_g(q):
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * _WENDLAND * t * t * t
    return 0.0


@nb.njit(cache=True, inline="always")
def quintic_w(q):
    """Quintic spline (Morris 1997), support 3h, each piece as max(0, k - q)^5 so that it is branch-free."""
    t3 = max(3.0 - q, 0.0)
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    return _QUINTIC * (_fifth(t3) - 6.0 * _fifth(t2) + 15.0 * _fifth(t1))


@nb.njit(cache=True, inline="always")
def quintic_g(q):
    t3 = max(3.0 - q, 0.0)
    t2 = max(2.0 - q, 0.0)
    t1 = max(1.0 - q, 0.0)
    s = _fourth(t3) - 6.0 * _fourth(t2) + 15.0 * _fourth(t1)
    # dw/dq vanishes linearly at 0; the quotient's limit there (-5 * (-108 + 192 - 60)) avoids 0/0
    return -5.0 * _QUINTIC * (s / q if q > 1e-6 else -4.0 * 27.0 + 6.0 * 4.0 * 8.0 - 15.0 * 4.0)


@nb.njit(cache=True, inline="always")
def _fourth(t):
    t2 = t * t
    return t2 * t2


@nb.njit(cache=True, inline="always")
def _fifth(t):
    t2 = t * t
    return t2 * t2 * t


@nb.njit(cache=True, inline="always")
def gaussian_w(q):
    """Gaussian truncated at 3h, shifted to vanish there and renormalised."""
    if q < 3.0:
        return _GAUSS * (math.exp(-q * q) - _GAUSS_TAIL)
    return 0.0


@nb.njit(cache=True, inline="always")
def gaussian_g(q):
    if q < 3.0:
        return -2.0 * _GAUSS * math.exp(-q * q)
    return 0.0


@nb.njit(cache=True, inline="always")
def kernel_w(kid, q):
    if kid == 0:
        return cubic_w(q)
    if kid == 1:
        return wendland_w(q)
    if kid == 2:
        return quintic_w(q)
    return gaussian_w(q)


@nb.njit(cache=True, inline="always")
def kernel_g(kid, q):
    if kid == 0:
        return cubic_g(q)
    if kid == 1:
        return wendland_g(q)
    if kid == 2:
        return quintic_g(q)
    return gaussian_g(q)


@dataclass(frozen=True)
class Kernel:
    name: str
    kid: int
    support: float  # in units of h

    def w(self, q):
        """W * h^2 at q (numpy arrays welcome)."""
        return _vector_w(self.kid, np.asarray(q, dtype=np.float64).ravel()).reshape(np.shape(q))

    def g(self, q):
        """(dw/dq) / q at q."""
        return _vector_g(self.kid, np.asarray(q, dtype=np.float64).ravel()).reshape(np.shape(q))


KERNELS = {
    "cubic_spline": Kernel("cubic_spline", 0, 2.0),
    "wendland_c2": Kernel("wendland_c2", 1, 2.0),
    "quintic_spline": Kernel("quintic_spline", 2, 3.0),
    "gaussian": Kernel("gaussian", 3, 3.0),
}


@nb.njit(cache=True)
def _vector_w(kid, q):
    out = np.empty_like(q)
    for i in range(q.size):
        out[i] = kernel_w(kid, q[i])
    return out


@nb.njit(cache=True)
def _vector_g(kid, q):
    out = np.empty_like(q)
    for i in range(q.size):
        out[i] = kernel_g(kid, q[i])
    return out

