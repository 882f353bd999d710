"""Weakly compressible SPH pair sums, as pure Numba functions over flat arrays.

Formulas: ../shared/reference/README.md section 3 (SPHysics, Gomez-Gesteira et al. 2012). Nothing
here knows about ranks: a caller passes the owned particles first and ghost copies after them.

Every neighbour sum is independent of how the particles are split over ranks: particles are
binned on one global cell grid, ordered by (cell column, cell row, global id), and each pair is
visited once in that order with its term added to both particles. The additions a particle
receives therefore come in the same order whatever else a rank holds, so 1, 2 or 3 ranks give
bitwise the same result. Fast-math reassociation is left out for the same reason.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import kernel_g, kernel_w

FLUID = 0
WALL = 1
PADDLE = 2

# everything of fast-math but reassociation, which would let the summation order vary
FASTMATH = {"nnan", "ninf", "nsz", "arcp", "contract", "afn"}


# in the sort key a boundary particle comes after every fluid particle of its cell
BOUNDARY_KEY = np.int64(1) << np.int64(48)


@nb.njit(cache=True)
def bin_particles(x, z, gid, kind, x_origin, z_origin, cell_size, col_lo, ncols, nrows):
    """Order particles by (column, row, fluid before boundary, global id) on the global grid.

    Returns (order, cell_start, fluid_end): order[k] is the k-th particle in that order; the
    particles of local cell c = column * nrows + row are order[cell_start[c]:cell_start[c + 1]],
    its fluid ones order[cell_start[c]:fluid_end[c]]. Boundary particles last in each cell let a
    boundary particle visit only the fluid of the cells around it: boundary pairs interact not.
    Counting sort by cell, then insertion sort by the key inside each (small) cell.
    """
    n = x.size
    ncell = ncols * nrows
    cell = np.empty(n, np.int64)
    key = np.empty(n, np.int64)
    for i in range(n):
        cx = int(math.floor((x[i] - x_origin) / cell_size)) - col_lo
        cz = int(math.floor((z[i] - z_origin) / cell_size))
        cx = min(max(cx, 0), ncols - 1)
        cz = min(max(cz, 0), nrows - 1)
        cell[i] = cx * nrows + cz
        key[i] = gid[i] + (BOUNDARY_KEY if kind[i] != FLUID else 0)
    cell_start = np.zeros(ncell + 1, np.int64)
    fluid_end = np.zeros(ncell, np.int64)
    for i in range(n):
        cell_start[cell[i] + 1] += 1
        if kind[i] == FLUID:
            fluid_end[cell[i]] += 1
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
        fluid_end[c] += cell_start[c]
    fill = cell_start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    for c in range(ncell):
        for k in range(cell_start[c] + 1, cell_start[c + 1]):
            item = order[k]
            item_key = key[item]
            m = k - 1
            while m >= cell_start[c] and key[order[m]] > item_key:
                order[m + 1] = order[m]
                m -= 1
            order[m + 1] = item
    return order, cell_start, fluid_end


@nb.njit(cache=True, fastmath=FASTMATH)
def tait_powers(ratio, gamma):
    """(ratio^gamma, ratio^((gamma - 1)/2)); by multiplication for the usual gamma = 7, where two
    calls of pow per particle were 7% of a pair sum."""
    if gamma == 7.0:
        cube = ratio * ratio * ratio
        return cube * cube * ratio, cube
    return ratio ** gamma, ratio ** (0.5 * (gamma - 1.0))


@nb.njit(cache=True, fastmath=FASTMATH)
def equation_of_state(rho, rho0, b_coef, gamma, c0, p, c):
    """Tait: P = B ((rho/rho0)^gamma - 1), c = c0 (rho/rho0)^((gamma-1)/2) (Monaghan 1994)."""
    for i in range(rho.size):
        power, root = tait_powers(rho[i] / rho0, gamma)
        p[i] = b_coef * (power - 1.0)
        c[i] = c0 * root


@nb.njit(cache=True, fastmath=FASTMATH)
def compute_rates(n_owned, x, z, u, w, rho, mass, kind, gid,
                  x_origin, z_origin, cell_size, col_lo, ncols, nrows,
                  kid, h, support, rho0, b_coef, gamma, c0, gravity,
                  alpha, boundary_viscosity_factor, xsph, delta, shifting,
                  drho_out, ax_out, az_out, xu_out, xw_out, mu_out, shift_out):
    """Rates of the owned particles (the first n_owned) from all pairs within the kernel support.

    continuity  d rho_a/dt = sum_b m_b v_ab . grad_a W_ab  (+ delta-SPH diffusion, fluid pairs)
    momentum    d v_a/dt   = -sum_b m_b (P_a/rho_a^2 + P_b/rho_b^2 + Pi_ab) grad_a W_ab + g
    Pi_ab = -alpha c_ab mu_ab / rho_ab for v_ab . r_ab < 0 (Monaghan 1992), alpha scaled by
    boundary_viscosity_factor between fluid and boundary particles; XSPH (Monaghan 1989)
    eps sum_b m_b / rho_ab v_ba W_ab into xu, xw; mu_out the largest |h v_ab . r_ab / (r^2 + eta^2)|
    for the Monaghan & Kos time step. Boundary particles get continuity only.
    With shifting, shift_out[a] of a fluid particle holds what particle shifting needs (Lind et
    al. 2012): the concentration gradient sum_b V_b grad_a W_ab over fluid neighbours (columns 0,
    1), the divergence of position -sum_b V_b r_ab . grad_a W_ab over all neighbours, about 2
    inside the fluid and less at the free surface (2), and 1.0 in column 3 if any neighbour is a
    boundary particle; V_b = m_b / rho_b.
    Returns the number of interacting pairs.
    """
    n = x.size
    order, cell_start, fluid_end = bin_particles(x, z, gid, kind, x_origin, z_origin, cell_size, col_lo,
                                                 ncols, nrows)
    sx = np.empty(n)
    sz = np.empty(n)
    su = np.empty(n)
    sw = np.empty(n)
    srho = np.empty(n)
    sm = np.empty(n)
    skind = np.empty(n, np.int8)
    sghost = np.empty(n, np.bool_)
    for k in range(n):
        i = order[k]
        sx[k] = x[i]
        sz[k] = z[i]
        su[k] = u[i]
        sw[k] = w[i]
        srho[k] = rho[i]
        sm[k] = mass[i]
        skind[k] = kind[i]
        sghost[k] = i >= n_owned
    sp = np.empty(n)
    sc = np.empty(n)
    equation_of_state(srho, rho0, b_coef, gamma, c0, sp, sc)
    spr2 = np.empty(n)
    svol = np.empty(n)
    for k in range(n):
        spr2[k] = sp[k] / (srho[k] * srho[k])
        svol[k] = sm[k] / srho[k]

    acc = np.zeros((n, 4))  # drho, ax, az, max mu: interleaved, as each pair writes all four
    xu = np.zeros(n)
    xw = np.zeros(n)
    shift = np.zeros((n if shifting else 0, 4))

    inv_h = 1.0 / h
    inv_h2 = inv_h * inv_h
    inv_h4 = inv_h2 * inv_h2
    support2 = (support * h) ** 2
    eta2 = 0.01 * h * h
    # delta-SPH with the linear hydrostatic density difference removed (Antuono et al. 2012)
    diffusion = 2.0 * delta * h * c0
    hydro = rho0 * gravity / (c0 * c0)
    npair = 0
    neighbour = np.empty(n, np.int64)  # the candidates of one particle inside the support

    for cx in range(ncols):
        for cz in range(nrows):
            c = cx * nrows + cz
            end_same = cell_start[c + 2] if cz + 1 < nrows else cell_start[c + 1]
            if cx + 1 < ncols:
                nb0 = cell_start[(cx + 1) * nrows + max(cz - 1, 0)]
                nb1 = cell_start[(cx + 1) * nrows + min(cz + 1, nrows - 1) + 1]
            else:
                nb0 = 0
                nb1 = 0
            for a in range(cell_start[c], cell_start[c + 1]):
                xa = sx[a]
                za = sz[a]
                ua = su[a]
                wa = sw[a]
                rhoa = srho[a]
                ma = sm[a]
                fluid_a = skind[a] == FLUID
                ghost_a = sghost[a]
                pra = spr2[a]
                ca = sc[a]
                vol_a = svol[a]
                d_a = 0.0
                ax_a = 0.0
                az_a = 0.0
                xu_a = 0.0
                xw_a = 0.0
                gcx_a = 0.0
                gcz_a = 0.0
                divr_a = 0.0
                mu_a = acc[a, 3]
                # each pair once, from the particle that comes first; a boundary particle comes
                # after the fluid of its own cell, so it only looks for the fluid of the cell above
                # and of the three cells in the next column
                for part in range(4):
                    if fluid_a:
                        if part == 0:
                            j0 = a + 1
                            j1 = end_same
                        elif part == 1:
                            j0 = nb0
                            j1 = nb1
                        else:
                            break
                    elif part == 0:
                        if cz + 1 >= nrows:
                            continue
                        j0 = cell_start[c + 1]
                        j1 = fluid_end[c + 1]
                    else:
                        row = cz + part - 2
                        if cx + 1 >= ncols or row < 0 or row >= nrows:
                            continue
                        j0 = cell_start[(cx + 1) * nrows + row]
                        j1 = fluid_end[(cx + 1) * nrows + row]
                    # collect the candidates inside the support first, without a branch: in a
                    # flowing state about a third pass, unpredictably, and the mispredicted
                    # branch cost more than the pair terms (late Test 1 state: 13.0 -> 9.4 ms)
                    inside = 0
                    for b in range(j0, j1):
                        rx = xa - sx[b]
                        rz = za - sz[b]
                        neighbour[inside] = b
                        inside += 1 if rx * rx + rz * rz < support2 else 0
                    for slot in range(inside):
                        b = neighbour[slot]
                        rx = xa - sx[b]
                        rz = za - sz[b]
                        r2 = rx * rx + rz * rz
                        fluid_b = skind[b] == FLUID
                        if not (fluid_a or fluid_b) or (ghost_a and sghost[b]):
                            continue
                        npair += 1
                        q = math.sqrt(r2) * inv_h
                        g = kernel_g(kid, q) * inv_h4  # grad_a W_ab = r_ab * g
                        mb = sm[b]
                        rhob = srho[b]
                        vx = ua - su[b]
                        vz = wa - sw[b]
                        vdotr = vx * rx + vz * rz
                        inv_r2eta = 1.0 / (r2 + eta2)
                        dcont = vdotr * g
                        d_a += mb * dcont
                        acc[b, 0] += ma * dcont
                        if delta > 0.0 and fluid_a and fluid_b:
                            dif = diffusion * ((rhob - rhoa) - hydro * rz) * (-r2 * g) * inv_r2eta
                            d_a += dif * svol[b]
                            acc[b, 0] -= dif * vol_a
                        mu_ab = h * vdotr * inv_r2eta
                        pair_coef = pra + spr2[b]
                        # approaching pairs only (v.r < 0), by min() rather than a branch that
                        # half the pairs take at random; bitwise the same as the branch
                        alpha_ab = alpha if (fluid_a and fluid_b) else alpha * boundary_viscosity_factor
                        approach = h * min(vdotr, 0.0) * inv_r2eta
                        pair_coef -= alpha_ab * (ca + sc[b]) * approach / (rhoa + rhob)
                        fx = pair_coef * g * rx
                        fz = pair_coef * g * rz
                        ax_a -= mb * fx
                        az_a -= mb * fz
                        acc[b, 1] += ma * fx
                        acc[b, 2] += ma * fz
                        amu = abs(mu_ab)
                        mu_a = max(mu_a, amu)
                        acc[b, 3] = max(acc[b, 3], amu)
                        if xsph > 0.0 and fluid_a and fluid_b:
                            wx = xsph * kernel_w(kid, q) * inv_h2 / (0.5 * (rhoa + rhob))
                            xu_a -= mb * wx * vx
                            xw_a -= mb * wx * vz
                            xu[b] += ma * wx * vx
                            xw[b] += ma * wx * vz
                        if shifting:
                            vol_b = svol[b]
                            if fluid_a:
                                divr_a -= vol_b * r2 * g
                                if fluid_b:
                                    gcx_a += vol_b * g * rx
                                    gcz_a += vol_b * g * rz
                                else:
                                    shift[a, 3] = 1.0
                            if fluid_b:
                                shift[b, 2] -= vol_a * r2 * g
                                if fluid_a:
                                    shift[b, 0] -= vol_a * g * rx
                                    shift[b, 1] -= vol_a * g * rz
                                else:
                                    shift[b, 3] = 1.0
                acc[a, 0] += d_a
                acc[a, 1] += ax_a
                acc[a, 2] += az_a
                acc[a, 3] = mu_a
                xu[a] += xu_a
                xw[a] += xw_a
                if shifting:
                    shift[a, 0] += gcx_a
                    shift[a, 1] += gcz_a
                    shift[a, 2] += divr_a

    for k in range(n):
        i = order[k]
        if i < n_owned:
            drho_out[i] = acc[k, 0]
            if skind[k] == FLUID:
                ax_out[i] = acc[k, 1]
                az_out[i] = acc[k, 2] - gravity
            else:
                ax_out[i] = 0.0
                az_out[i] = 0.0
            xu_out[i] = xu[k]
            xw_out[i] = xw[k]
            mu_out[i] = acc[k, 3]
            if shifting:
                for col in range(4):
                    shift_out[i, col] = shift[k, col]
    return npair


@nb.njit(cache=True, fastmath=FASTMATH)
def shepard_density(n_owned, x, z, rho, mass, kind, gid,
                    x_origin, z_origin, cell_size, col_lo, ncols, nrows, kid, h, support, rho_out):
    """Shepard filter of fluid density: rho_a = sum_b m_b W_ab / sum_b (m_b / rho_b) W_ab over
    fluid particles, the particle itself included (Colagrossi & Landrini 2003)."""
    n = x.size
    order, cell_start, _ = bin_particles(x, z, gid, kind, x_origin, z_origin, cell_size, col_lo, ncols, nrows)
    num = np.zeros(n)
    den = np.zeros(n)
    inv_h = 1.0 / h
    support2 = (support * h) ** 2
    w0 = kernel_w(kid, 0.0)
    for k in range(n):
        i = order[k]
        if kind[i] == FLUID:
            num[k] = mass[i] * w0
            den[k] = mass[i] / rho[i] * w0
    for cx in range(ncols):
        for cz in range(nrows):
            c = cx * nrows + cz
            end_same = cell_start[c + 2] if cz + 1 < nrows else cell_start[c + 1]
            if cx + 1 < ncols:
                nb0 = cell_start[(cx + 1) * nrows + max(cz - 1, 0)]
                nb1 = cell_start[(cx + 1) * nrows + min(cz + 1, nrows - 1) + 1]
            else:
                nb0 = 0
                nb1 = 0
            for ka in range(cell_start[c], cell_start[c + 1]):
                a = order[ka]
                if kind[a] != FLUID:
                    continue
                for part in range(2):
                    j0 = ka + 1 if part == 0 else nb0
                    j1 = end_same if part == 0 else nb1
                    for kb in range(j0, j1):
                        b = order[kb]
                        if kind[b] != FLUID or (a >= n_owned and b >= n_owned):
                            continue
                        rx = x[a] - x[b]
                        rz = z[a] - z[b]
                        r2 = rx * rx + rz * rz
                        if r2 >= support2:
                            continue
                        wab = kernel_w(kid, math.sqrt(r2) * inv_h)
                        num[ka] += mass[b] * wab
                        den[ka] += mass[b] / rho[b] * wab
                        num[kb] += mass[a] * wab
                        den[kb] += mass[a] / rho[a] * wab
    for k in range(n):
        i = order[k]
        if i < n_owned:
            rho_out[i] = num[k] / den[k] if kind[i] == FLUID else rho[i]


@nb.njit(cache=True)
def shift_particles(n, kind, u, w, shift, coefficient, h, dt, max_shift, surface_threshold, x, z):
    """Particle shifting after Lind et al. (2012) with Skillen et al.'s (2013) diffusion coefficient,
    as DualSPHysics does it: dr_a = -A h |v_a| dt grad C_a, in place on x, z.

    A fluid particle with a boundary neighbour is not shifted (DualSPHysics' "ignore bound"
    mode): the walls are denser than the fluid (staggered layers), so their concentration would
    push fluid away from the bed. Near the free surface, where div r falls below the threshold,
    no shift; above it the shift is scaled by (div r - threshold) / (2 - threshold), so it
    fades in towards the surface instead of pulling surface particles out of the water. Each
    component is capped at max_shift. Returns the largest shift applied."""
    largest = 0.0
    scale_span = 2.0 - surface_threshold
    for i in range(n):
        if kind[i] != FLUID or shift[i, 3] > 0.0:
            continue
        divr = shift[i, 2]
        if divr < surface_threshold:
            continue
        magnitude = coefficient * h * math.sqrt(u[i] * u[i] + w[i] * w[i]) * dt
        if scale_span > 0.0:
            magnitude *= (divr - surface_threshold) / scale_span
        dx = min(max(-magnitude * shift[i, 0], -max_shift), max_shift)
        dz = min(max(-magnitude * shift[i, 1], -max_shift), max_shift)
        x[i] += dx
        z[i] += dz
        largest = max(largest, math.sqrt(dx * dx + dz * dz))
    return largest


@nb.njit(cache=True)
def time_step(n, kind, ax, az, mu, rho, rho0, c0, gamma, h):
    """Monaghan & Kos (1999): min over particles of sqrt(h/|f_a|) and h / (c_a + max_b mu_ab).
    Returns (dt_force, dt_cv); inf where this rank holds no particle."""
    dt_f = np.inf
    dt_cv = np.inf
    for i in range(n):
        if kind[i] == FLUID:
            f = math.sqrt(ax[i] * ax[i] + az[i] * az[i])
            if f > 0.0:
                dt_f = min(dt_f, math.sqrt(h / f))
        c = c0 * tait_powers(rho[i] / rho0, gamma)[1]
        dt_cv = min(dt_cv, h / (c + mu[i]))
    return dt_f, dt_cv


@nb.njit(cache=True)
def state_is_bad(n, x, z, u, w, rho, rho_low, rho_high):
    """0 if every value is finite and every density inside the band; 1 for a non-finite value,
    2 for a density outside the band."""
    for i in range(n):
        if not (math.isfinite(x[i]) and math.isfinite(z[i]) and math.isfinite(u[i])
                and math.isfinite(w[i]) and math.isfinite(rho[i])):
            return 1
    for i in range(n):
        if rho[i] < rho_low or rho[i] > rho_high:
            return 2
    return 0
