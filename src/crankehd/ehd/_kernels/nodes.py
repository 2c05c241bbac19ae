"""Node fields of the film and the grid pattern (Numba kernels).

Per cell, from the pressure and the rigid gap: film thickness h (with the lining's deformation), average gap h_T,
Poiseuille conductance g, density, squeeze rate, asperity pressure, viscosity, shear-flow factor and their
derivatives; stored as the rows of the node-field array F (n_fields, n), each row named by an ``F_*`` / ``D_*``
constant below (one place). Also the 5-point CSC pattern of the reduced matrix and the rigid gap of a journal
position.

Roughness (Patir & Cheng 1978): ``h_T`` is the average gap ``E[max(h + delta, 0)]`` of a Gaussian composite
roughness sigma, ``h_T = h Phi(H) + sigma pdf(H)`` (H = h/sigma), used in the Couette and accumulation terms; the
Poiseuille conductance uses ``phi_x(H) h_T^3`` (h_T = h for H > 3, so this is Patir-Cheng in their range and stays
positive into contact).

See ``docs/theory.md`` (discretisation).
"""

from __future__ import annotations

import math
import numpy as np
from numba import njit

from ..contact import F52_TABLE_END, asperity_pressure
from ..lubricant import (C_DENSITY, C_ROELANDS_ALPHA, C_VISCOSITY, density_kernel, density_kernel_at,
                         density_value, density_value_at, viscosity_kernel, viscosity_kernel_at, viscosity_value,
                         viscosity_value_at)
from ..roughness import (pressure_flow_factor, pressure_flow_factor_flat_above, pressure_flow_factor_value,
                         shear_flow_factor)
from .lu_numeric import _U


INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)


GAP_FLOOR = 1e-2  # residual gap, in units of the composite roughness sigma (see avg_gap)

# node field rows of the array F (n_fields, n)
F_H, F_HT, F_G, F_RHO, F_HD, F_PB = 0, 1, 2, 3, 4, 5


D_P = 6      # 6..10: d(hT, g, rho, hdT, pb)/dp   (total, through the lining's deformation)


D_HR = 11    # 11..15: d(hT, g, rho, hdT, pb)/dh_rigid


F_PHI, F_ETA, F_DHDP, F_DHDHR = 16, 17, 18, 19

# shear flow: sigma (Vr_journal - Vr_shell) phi_s(h/sigma) (m) and its totals d/dp, d/dh_rigid
F_SF, F_SF_DP, F_SF_DHR = 20, 21, 22


N_FIELDS = 23


def build_pattern(nt, nz, sealed):
    """CSC pattern of the 5-point periodic stencil: indptr, indices, neighbour table nb (n, 5) and positions pos.

    Slots: 0 self, 1 west (i-1), 2 east (i+1), 3 south (j-1), 4 north (j+1); -1 where absent.
    ``pos[k, s]`` is the index into the CSC data of the entry (row k, column nb[k, s]).
    """
    n = nt * nz
    nb = -np.ones((n, 5), dtype=np.int64)
    for i in range(nt):
        for j in range(nz):
            k = i * nz + j
            nb[k, 0] = k
            nb[k, 1] = ((i - 1) % nt) * nz + j
            nb[k, 2] = ((i + 1) % nt) * nz + j
            if not sealed:
                if j > 0:
                    nb[k, 3] = k - 1
                if j < nz - 1:
                    nb[k, 4] = k + 1
    # symmetric pattern: column c holds rows {c and its neighbours}
    indptr = np.zeros(n + 1, dtype=np.int64)
    cols = []
    for c in range(n):
        rows = sorted(set(int(r) for r in nb[c] if r >= 0))
        cols.append(rows)
        indptr[c + 1] = indptr[c] + len(rows)
    indices = np.concatenate([np.asarray(r, dtype=np.int64) for r in cols])
    pos = -np.ones((n, 5), dtype=np.int64)
    for k in range(n):
        for s in range(5):
            c = nb[k, s]
            if c >= 0:
                pos[k, s] = indptr[c] + cols[c].index(k)
    return indptr, indices, nb, pos


@njit(cache=True)
def compliant_gap(hr, p, winkler, contact, sigma, k_gt, e_star, h_free):
    """The film h (m) of a Winkler surface: ``h = hr + winkler (p + p_b(h))`` (hr the gap without the local
    deformation, m; p the film pressure, Pa; winkler m/Pa; p_b Greenwood-Tripp's when ``contact``), by Newton
    (monotone in h since dp_b/dh <= 0). A gap beyond the asperity table's end (``h_free``) carries no asperity
    load, and p_b falls with h: the deflection under the film pressure alone is then the answer, no Newton needed
    (most cells of an engine film)."""
    h = hr + winkler * p
    if contact and h < h_free:
        for _ in range(50):
            pb, dpb = asperity_pressure(h, sigma, k_gt, e_star)
            dh = -(h - hr - winkler * (p + pb)) / (1.0 - winkler * dpb)
            h += dh
            if abs(dh) <= 1e-15 * (abs(h) + sigma + 1e-12):
                break
    return h


@njit(cache=True)
def rigid_gap_state(base_gap, dhr_dq, q, qd):
    """The rigid gap (m) and its rate (m/s) per cell from the journal state q = (x, y, tilt_x, tilt_y) (m, rad)
    and its rate qd, ``h = base_gap + dhr_dq q``; returns (h, h_dot, max |h_dot|) in one pass."""
    n = base_gap.shape[0]
    hr = np.empty(n)
    hr_dot = np.empty(n)
    rate_max = 0.0
    for kk in range(n):
        k = _U(kk)
        hr[k] = base_gap[k] + dhr_dq[k, 0] * q[0] + dhr_dq[k, 1] * q[1] + dhr_dq[k, 2] * q[2] + dhr_dq[k, 3] * q[3]
        r = dhr_dq[k, 0] * qd[0] + dhr_dq[k, 1] * qd[1] + dhr_dq[k, 2] * qd[2] + dhr_dq[k, 3] * qd[3]
        hr_dot[k] = r
        rate_max = max(rate_max, abs(r))
    return hr, hr_dot, rate_max


@njit(cache=True)
def masked_sum(values, mask):
    """Sum of ``values`` over the cells where ``mask`` is True (the feed cells' mass flow, kg/s)."""
    total = 0.0
    for kk in range(values.shape[0]):
        k = _U(kk)
        if mask[k]:
            total += values[k]
    return total


@njit(cache=True)
def avg_gap(h, sigma):
    """Patir-Cheng average gap h_T = E[max(h + delta, 0)], delta ~ N(0, sigma^2); returns (h_T, dh_T/dh, d2).

    The result is floored smoothly, ``sqrt(h_T^2 + h_floor^2)`` with ``h_floor = GAP_FLOOR * sigma``: where the
    surfaces penetrate by many sigma the Gaussian tail underflows, the film conductance and the Couette flow of
    the cell vanish and the Reynolds matrix becomes singular (measured: a journal pushed 1.2 c into the shell
    failed). The floor is a residual oil layer in the roughness valleys; it changes h_T by less than 2e-5
    relative wherever h_T > sigma, and the asperity contact pressure, not the film, carries the load there.
    """
    if sigma <= 0.0:
        return h, 1.0, 0.0
    H = h / sigma
    floor2 = (GAP_FLOOR * sigma) ** 2
    if H > 9.0:
        # erf(H/sqrt 2) is 1 and the Gaussian term below 1e-18 h here, but the floor still applies: returning h
        # itself left a jump of (GAP_FLOOR/H)^2/2 = 6.2e-7 relative in h_T at H = 9
        f = math.sqrt(h * h + floor2)
        return f, h / f, floor2 / (f * f * f)
    cdf = 0.5 * (1.0 + math.erf(H / math.sqrt(2.0)))
    pdf = INV_SQRT_2PI * math.exp(-0.5 * H * H)
    u, du, d2u = h * cdf + sigma * pdf, cdf, pdf / sigma
    f = math.sqrt(u * u + floor2)
    return f, u * du / f, (du * du * floor2 / (f * f) + u * d2u) / f


@njit(cache=True)
def node_fields(p, hr, hr_dot, u_old, inv_dt, winkler, sigma, gamma, k_gt, e_star, lub, cell, F, sfw=0.0,
                derivs=True):
    """Fill the node fields F (N_FIELDS, n) at pressures p for the rigid gap hr and its rate hr_dot.

    ``lub`` holds the lubricant's laws (:meth:`Lubricant.kernel_params`); ``cell`` (n, 3) the per-cell reference
    state at the local film temperature (:meth:`Lubricant.cell_properties`: viscosity, Roelands exponent,
    density), or (0, 3) for the uniform state of ``lub`` (isothermal: exactly the arithmetic without it).

    ``sfw`` = Vr_journal - Vr_shell weights the shear flow factor (row F_SF = sigma sfw phi_s(h/sigma), m).
    ``derivs`` False fills only what :func:`residual` and :func:`post_process` read (F_H, F_HT, F_G, F_RHO, F_HD,
    F_PB, F_ETA, F_SF), for chord iterations: the derivative rows keep their old values (smooth surfaces without a
    lining: :func:`_lean_fields_smooth_rigid`).

    The lining (Winkler compliance ``winkler`` m/Pa) deforms under fluid plus asperity pressure:
    ``h = hr + winkler (p + p_b(h))`` solved per cell by Newton (monotone in h since dp_b/dh <= 0).
    Returns False if a gap is not positive where the surfaces are smooth.
    """
    if not derivs and sigma <= 0.0 and not winkler > 0.0:
        if cell.shape[0] == 0:
            return _lean_fields_smooth_rigid(p, hr, hr_dot, u_old, inv_dt, lub, F)
        return _lean_fields_smooth_rigid_cells(p, hr, hr_dot, u_old, inv_dt, lub, cell, F)
    n = p.shape[0]
    local = cell.shape[0] > 0
    contact = sigma > 0.0 and k_gt > 0.0 and e_star > 0.0
    h_free = F52_TABLE_END * sigma      # F_5/2 = 0 (exactly, with its slope) from there on (contact module)
    px_flat = max(pressure_flow_factor_flat_above(gamma), 10.0)   # (> 9: avg_gap's exact h_T = h there)
    ok = True
    for kk in range(n):
        k = _U(kk)
        pk = p[k]
        if local:   # the local temperature's reference state
            if derivs:
                eta, deta = viscosity_kernel_at(pk, lub, cell[k, C_VISCOSITY], cell[k, C_ROELANDS_ALPHA])
                rho, drho = density_kernel_at(pk, lub, cell[k, C_DENSITY])
            else:
                eta, deta = viscosity_value_at(pk, lub, cell[k, C_VISCOSITY], cell[k, C_ROELANDS_ALPHA]), 0.0
                rho, drho = density_value_at(pk, lub, cell[k, C_DENSITY]), 0.0
        elif derivs:
            eta, deta = viscosity_kernel(pk, lub)
            rho, drho = density_kernel(pk, lub)
        else:   # the same values, without the slopes' divisions
            eta, deta = viscosity_value(pk, lub), 0.0
            rho, drho = density_value(pk, lub), 0.0
        # gap with lining deformation
        h = hr[k]
        pb = 0.0
        dpb = 0.0
        if winkler > 0.0:
            h = compliant_gap(hr[k], pk, winkler, contact, sigma, k_gt, e_star, h_free)
        if contact and h < h_free:
            pb, dpb = asperity_pressure(h, sigma, k_gt, e_star)
        if sigma <= 0.0 and h <= 0.0:
            ok = False
            h = 1e-300
        hT, dhT, d2hT = avg_gap(h, sigma)
        if sigma > 0.0:
            H = h / sigma
            if not derivs or H >= px_flat:
                # lean: the slope is not read; past px_flat it only enters dg_dh as dphx hT^3 next to
                # 3 phx hT^2 dhT with hT = h, dhT = 1 (avg_gap, H > 9), relative size H dphx/dH / 3 < 2^-56:
                # below round-off, so 0 gives the same bits
                phx, dphx = pressure_flow_factor_value(H, gamma), 0.0
            else:
                phx, dphx = pressure_flow_factor(H, gamma)
                dphx = dphx / sigma
        else:
            phx, dphx = 1.0, 0.0
        c12 = 1.0 / (12.0 * eta)
        g = rho * phx * hT ** 3 * c12
        u_rate = (h - hr[k] - u_old[k]) * inv_dt
        w = hr_dot[k] + u_rate
        hd = dhT * w
        F[F_H, k] = h
        F[F_HT, k] = hT
        F[F_G, k] = g
        F[F_RHO, k] = rho
        F[F_HD, k] = hd
        F[F_PB, k] = pb
        F[F_ETA, k] = eta
        if not derivs:
            if sfw != 0.0 and sigma > 0.0:
                F[F_SF, k] = sigma * sfw * shear_flow_factor(h / sigma, gamma)[0]
            continue
        # slopes (the lean call stops above: it reads none of them)
        den = 1.0 - winkler * dpb
        dh_dp = winkler / den
        dh_dhr = 1.0 / den
        dg_dh = rho * c12 * (dphx * hT ** 3 + phx * 3.0 * hT * hT * dhT)
        dg_dp_direct = g * (drho / rho - deta / eta)
        # d hd / dh at fixed w, and dw/dp, dw/dhr
        dhd_dh = d2hT * w
        # totals wrt p
        F[D_P + 0, k] = dhT * dh_dp
        F[D_P + 1, k] = dg_dp_direct + dg_dh * dh_dp
        F[D_P + 2, k] = drho
        F[D_P + 3, k] = dhd_dh * dh_dp + dhT * dh_dp * inv_dt
        F[D_P + 4, k] = dpb * dh_dp
        # totals wrt rigid gap
        F[D_HR + 0, k] = dhT * dh_dhr
        F[D_HR + 1, k] = dg_dh * dh_dhr
        F[D_HR + 2, k] = 0.0
        F[D_HR + 3, k] = dhd_dh * dh_dhr + dhT * (dh_dhr - 1.0) * inv_dt
        F[D_HR + 4, k] = dpb * dh_dhr
        F[F_PHI, k] = dhT
        F[F_DHDP, k] = dh_dp
        F[F_DHDHR, k] = dh_dhr
        if sfw != 0.0 and sigma > 0.0:
            phs, dphs = shear_flow_factor(h / sigma, gamma)
            F[F_SF, k] = sigma * sfw * phs
            F[F_SF_DP, k] = sfw * dphs * dh_dp
            F[F_SF_DHR, k] = sfw * dphs * dh_dhr
        # (sfw = 0: the rows are not read, assemble/residual get ud = 0)
    return ok


@njit(cache=True)
def _lean_fields_smooth_rigid(p, hr, hr_dot, u_old, inv_dt, lub, F):
    """The lean fields of :func:`node_fields` for smooth surfaces (sigma <= 0) without a lining (h = hr, p_b = 0,
    h_T = h, phi_x = 1): its operations, bit for bit, in a loop short enough for the compiler to
    vectorise."""
    ok = True
    for kk in range(p.shape[0]):
        k = _U(kk)
        eta = viscosity_value(p[k], lub)
        rho = density_value(p[k], lub)
        h = hr[k]
        if h <= 0.0:
            ok = False
            h = 1e-300
        hT, dhT, phx = h, 1.0, 1.0
        c12 = 1.0 / (12.0 * eta)
        F[F_H, k] = h
        F[F_HT, k] = hT
        F[F_G, k] = rho * phx * hT ** 3 * c12
        F[F_RHO, k] = rho
        F[F_HD, k] = dhT * (hr_dot[k] + (h - hr[k] - u_old[k]) * inv_dt)
        F[F_PB, k] = 0.0
        F[F_ETA, k] = eta
    return ok


@njit(cache=True)
def _lean_fields_smooth_rigid_cells(p, hr, hr_dot, u_old, inv_dt, lub, cell, F):
    """:func:`_lean_fields_smooth_rigid` with the per-cell reference state ``cell`` (n, 3) of the local film
    temperature."""
    ok = True
    for kk in range(p.shape[0]):
        k = _U(kk)
        eta = viscosity_value_at(p[k], lub, cell[k, C_VISCOSITY], cell[k, C_ROELANDS_ALPHA])
        rho = density_value_at(p[k], lub, cell[k, C_DENSITY])
        h = hr[k]
        if h <= 0.0:
            ok = False
            h = 1e-300
        F[F_H, k] = h
        F[F_HT, k] = h
        F[F_G, k] = rho * h ** 3 * (1.0 / (12.0 * eta))
        F[F_RHO, k] = rho
        F[F_HD, k] = hr_dot[k] + (h - hr[k] - u_old[k]) * inv_dt
        F[F_PB, k] = 0.0
        F[F_ETA, k] = eta
    return ok
