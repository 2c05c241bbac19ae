"""Post-processing of a converged film (Numba kernels): forces and moments, friction torques (fluid shear with
the Patir-Cheng shear-stress factors, asperity friction, optional limiting shear stress), film thickness and
pressure extremes; and the friction torque's derivatives for the friction tangent.

References: Patir, N., Cheng, H. S. (1979) Application of average flow model to lubrication between rough sliding
surfaces. ASME J. Lubr. Technol. 101:220-229 (shear-stress factors). Bair, S., Winer, W. O. (1979) A rheological
model for elastohydrodynamic contacts based on primary laboratory data. ASME J. Lubr. Technol. 101:258-265.
"""

from __future__ import annotations

import math
import numpy as np
from numba import njit

from ..contact import F52_TABLE_END, asperity_pressure
from ..lubricant import C_ROELANDS_ALPHA, C_VISCOSITY, viscosity_kernel, viscosity_kernel_at
from ..roughness import shear_stress_factor_values, shear_stress_factors
from .nodes import D_HR, D_P, F_DHDHR, F_DHDP, F_ETA, F_H, F_PB, compliant_gap


@njit(cache=True)
def limited_shear(tau_newtonian, limit, exponent):
    """Smoothly capped shear stress (Pa): ``tau_N / (1 + (|tau_N|/limit)^n)^(1/n)``, n = ``exponent``.

    ``limit`` (Pa) > 0 is the largest stress carried; ``limit <= 0`` (no oil) gives 0. Written so that it cannot
    overflow for |tau_N| >> limit (there it tends to ``limit * sign(tau_N)``).
    """
    if limit <= 0.0:
        return 0.0
    r = abs(tau_newtonian) / limit
    if exponent == 2.0:   # the default: one sqrt instead of two pow calls
        return tau_newtonian / math.sqrt(1.0 + r * r) if r <= 1.0 else (
            math.copysign(limit, tau_newtonian) / math.sqrt(1.0 + 1.0 / (r * r)))
    if r <= 1.0:
        return tau_newtonian / (1.0 + r ** exponent) ** (1.0 / exponent)
    sgn = 1.0 if tau_newtonian > 0.0 else -1.0
    return sgn * limit / (1.0 + r ** (-exponent)) ** (1.0 / exponent)


@njit(cache=True)
def wall_stresses(pk, th, h, eta, dpds, du, sigma, sfw, tau_l0, gamma_l, n_l):
    """The cell-mean viscous wall stresses (Pa) of :func:`post_process` at pressure pk (Pa), fill fraction th,
    film thickness h (m), viscosity eta (Pa s), circumferential pressure gradient dpds (Pa/m) and sliding speed
    du = U_journal - U_shell (m/s): (on the journal, on the shell, the full-film table stress), with the
    Patir-Cheng shear-stress factors and the limiting shear stress as described there. Shared by the film energy
    equation's dissipation (the same stresses as the friction)."""
    if sigma > 0.0:
        Hs = max(h / sigma, 1e-3)
        phf, phfs, phfp = shear_stress_factor_values(Hs)   # the values alone (no slopes, exp skipped)
        hh = max(h, 1e-3 * sigma)
    else:
        phf, phfs, phfp = 1.0, 0.0, 1.0
        hh = h
    cu = eta * du / hh
    couette_j = cu * (phf - sfw * phfs)
    couette_s = cu * (phf + sfw * phfs)
    pois = phfp * 0.5 * hh * dpds
    # on the journal (traction -eta du/dy at y = h), on the shell (+eta du/dy at y = 0)
    tau_j = -th * couette_j - pois
    tau_s = th * couette_s - pois
    sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
    tau_ff = eta * abs(du) / hh + 0.5 * hh * dpds * sgn
    if tau_l0 > 0.0:
        tau_lim = tau_l0 + gamma_l * max(pk, 0.0)
        tau_j = limited_shear(tau_j, th * tau_lim, n_l)
        tau_s = limited_shear(tau_s, th * tau_lim, n_l)
        tau_ff = limited_shear(tau_ff, tau_lim, n_l)
    return tau_j, tau_s, tau_ff


@njit(cache=True)
def post_process(p, theta, F, nz, nt, ds, dz, radius, angle, zc, uj, us, sigma, mu_b, fixed, p_cav, hr, sfw=0.0,
                 tau_l0=0.0, gamma_l=0.0, n_l=2.0, k_gt=0.0, e_star=0.0, winkler=0.0, p_edge=0.0):
    """Integrated outputs. Returns a float array:

    0 Fx, 1 Fy, 2 Mx, 3 My (pressure + asperity, on the journal), 4 journal fluid torque, 5 journal asperity
    torque, 6 shell fluid torque, 7 shell asperity torque, 8 full-film (table) friction torque magnitude,
    9 min h, 10 index of min h, 11 max p, 12 max p_b, 13 asperity load, 14 fluid load x, 15 fluid load y,
    16 asperity force x, 17 asperity force y, 18 axial position of min h (m).

    The film's extremes include the two axial edges (:func:`edge_extremes`; ``hr`` the cells' gap without the
    local deformation, ``winkler`` the local compliance (m/Pa), ``p_edge`` the edges' pressure): min h and max p_b
    are those of the cell centres and of the edges.
    Torques are about +z. Fluid shear: Couette part weighted by theta (streamers carry the shear), the
    Poiseuille part from the pressure gradient; Patir-Cheng shear stress factors phi_f, phi_fp when rough, and
    phi_fs with the weight ``sfw`` = Vr_journal - Vr_shell (combined phi_fs = Vr1 phi_fs - Vr2 phi_fs, Patir &
    Cheng 1979): the mean viscous Couette stress is ``eta (U1 - U2)/h (phi_f - phi_fs)`` on the journal (surface
    1) and ``(phi_f + phi_fs)`` on the shell. A surface's own roughness lowers its viscous shear, the other
    surface's raises it: the roughness-induced local pressure gradients add to the Couette shear on the smooth
    wall (1-D small-roughness limit, ridges on one surface: the smooth wall's stress is ``eta U E[1/h] + 3 eta U
    (E[1/h] - E[h^-2]^2/E[h^-3]) = eta U/h (1 + s^2 + 3 s^2)``, s = sigma/h, against 3/H^2 = 0.33 for the fitted
    phi_fs(3) = 0.30). This is the viscous wall stress of Patir-Cheng; the pressure on the rough surface's
    asperity flanks is not added (as in their model). Equal roughness (sfw = 0) gives phi_f on both.

    Limiting shear stress (on when ``tau_l0 > 0``; Pa, with ``gamma_l`` dimensionless and the exponent ``n_l``):
    the oil carries at most ``tau_L(p) = tau_l0 + gamma_l max(p, 0)`` (Bair & Winer 1979). Applied in this
    post-processing only -- the Reynolds flow stays Newtonian (the usual engine-bearing approximation) -- to the
    cell-mean wall stress of each surface: a cell's streamers fill the fraction theta of it and each carries at
    most tau_L, so the cell-mean stress tau_N (theta-weighted Couette + Poiseuille, as above) becomes
    ``limited_shear(tau_N, theta tau_L(p), n_l)``; theta = 1 in the full film. The full-film (table) torque is
    capped with theta = 1. ``tau_l0 <= 0``: no limit, the arithmetic of the Newtonian case unchanged.
    """
    n = p.shape[0]
    out = np.zeros(19)
    du = uj - us
    hmin = 1e300
    imin = 0
    pmax = -1e300
    pbmax = 0.0
    sin_a = np.empty(nt)     # per angle, not per cell (the sines and cosines were half of this loop's time)
    cos_a = np.empty(nt)
    for i in range(nt):
        sin_a[i] = math.sin(angle[i])
        cos_a[i] = math.cos(angle[i])
    for i in range(nt):
        for j in range(nz):
            k = i * nz + j
            z = zc[j]
            area = ds * dz[j]
            sa = sin_a[i]
            ca = cos_a[i]
            pk = p[k]
            pb = F[F_PB, k]
            ptot = pk + pb
            fx = ptot * sa * area
            fy = -ptot * ca * area
            out[0] += fx
            out[1] += fy
            out[2] += -z * fy
            out[3] += z * fx
            out[14] += pk * sa * area
            out[15] += -pk * ca * area
            out[16] += pb * sa * area
            out[17] += -pb * ca * area
            out[13] += pb * area
            h = F[F_H, k]
            if h < hmin:
                hmin = h
                imin = k
            if pk > pmax:
                pmax = pk
            if pb > pbmax:
                pbmax = pb
            # pressure gradient (central, periodic)
            kw = ((i - 1 + nt) % nt) * nz + j
            ke = ((i + 1) % nt) * nz + j
            dpds = (p[ke] - p[kw]) / (2.0 * ds)
            tau_j, tau_s, tau_ff = wall_stresses(pk, theta[k], h, F[F_ETA, k], dpds, du, sigma, sfw, tau_l0, gamma_l,
                                                 n_l)
            sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
            out[4] += radius * tau_j * area
            out[6] += radius * tau_s * area
            out[5] += -radius * mu_b * pb * sgn * area
            out[7] += radius * mu_b * pb * sgn * area
            out[8] += radius * tau_ff * area
    out[9] = hmin
    out[10] = imin
    out[11] = pmax
    out[12] = pbmax
    out[18] = zc[imin % nz]
    edge_extremes(hr, nz, nt, dz, zc, sigma, k_gt, e_star, winkler, p_edge, out)
    return out


@njit(cache=True)
def edge_extremes(hr, nz, nt, dz, zc, sigma, k_gt, e_star, winkler, p_edge, out):
    """The film at the two axial edges z = -L/2, +L/2 into the extremes of :func:`post_process`'s ``out`` (min h,
    its index and z; max p_b).

    At an edge the film pressure is the ambient ``p_edge`` (the boundary condition), so the edge film solves the
    cell's local law there: ``h = hr_e + winkler (p_edge + p_b(h))``, with the gap without the local deformation
    ``hr_e`` (rigid gap, bore profile, non-local bore deformation: smooth) extrapolated quadratically from the
    three cells next to the edge (linearly from two when there are only two; exact for a tilted rigid journal and
    for a parabolic edge relief reaching over the three cells) and p_b Greenwood-Tripp's (when ``sigma``, ``k_gt``
    and ``e_star`` are > 0). Why: a tilted journal's thinnest film is at an edge; the cell centre half a cell
    inside reads it tilt dz / 2 too thick (24 uniform axial cells of a 35 mm bearing at 1.2 mrad: 0.9 um). Fewer
    than two axial cells: nothing."""
    if nz < 2:
        return
    half = 0.0
    for j in range(nz):
        half += 0.5 * dz[j]
    contact = sigma > 0.0 and k_gt > 0.0 and e_star > 0.0
    h_free = F52_TABLE_END * sigma
    # Lagrange weights of the extrapolation to the edge from the centres next to it (distances x1 < x2 < x3 from
    # the edge; on a uniform grid 0.5, 1.5, 2.5 cells: 15/8, -10/8, 3/8)
    wlo = np.zeros(3)
    whi = np.zeros(3)
    m = 3 if nz >= 3 else 2
    for side in range(2):
        w = wlo if side == 0 else whi
        for a in range(m):
            xa = half + zc[a] if side == 0 else half - zc[nz - 1 - a]
            wa = 1.0
            for b in range(m):
                if b != a:
                    xb = half + zc[b] if side == 0 else half - zc[nz - 1 - b]
                    wa *= xb / (xb - xa)
            w[a] = wa
    for i in range(nt):
        for side in range(2):
            w = wlo if side == 0 else whi
            j0 = 0 if side == 0 else nz - 1
            j1 = 1 if side == 0 else nz - 2
            hr_e = w[0] * hr[i * nz + j0] + w[1] * hr[i * nz + j1]
            if m == 3:   # quadratic through the three cells next to the edge
                j2 = 2 if side == 0 else nz - 3
                hr_e += w[2] * hr[i * nz + j2]
            h = compliant_gap(hr_e, p_edge, winkler, contact, sigma, k_gt, e_star, h_free)
            pb = asperity_pressure(h, sigma, k_gt, e_star)[0] if contact else 0.0
            if h < out[9]:
                out[9] = h
                out[10] = i * nz + j0
                out[18] = -half if side == 0 else half
            if pb > out[12]:
                out[12] = pb


@njit(cache=True)
def limited_shear_slopes(tau_newtonian, limit, exponent):
    """d/d tau_N and d/d limit of :func:`limited_shear` ``tau_N (1 + r^n)^(-1/n)``, r = |tau_N|/limit:
    ``(1 + r^n)^(-1/n - 1)`` and ``tau_N r^n (1 + r^n)^(-1/n - 1) / limit``; at limit <= 0 (no oil, the
    function is 0 and tends to limit * sign(tau_N)) 0 and sign(tau_N)."""
    if limit <= 0.0:
        return 0.0, (1.0 if tau_newtonian > 0.0 else (-1.0 if tau_newtonian < 0.0 else 0.0))
    r = abs(tau_newtonian) / limit
    if r == 0.0:
        return 1.0, 0.0
    if r <= 1.0:
        rn = r ** exponent
        c = (1.0 + rn) ** (-1.0 / exponent - 1.0)
        return c, tau_newtonian * rn * c / limit
    # r > 1: written with r^-n so that it cannot overflow; (1 + r^n)^(-1/n-1) = r^(-1-n) (1 + r^-n)^(-1/n-1)
    rm = r ** (-exponent)
    c = (1.0 + rm) ** (-1.0 / exponent - 1.0)
    sgn = 1.0 if tau_newtonian > 0.0 else -1.0
    return c * rm / r, sgn * c


@njit(cache=True)
def friction_derivatives(p, theta, F, nz, nt, ds, dz, radius, uj, us, sigma, mu_b, lub, cell, sfw, tau_l0, gamma_l,
                         n_l, gp, gth, ghr):
    """Partial derivatives of the journal friction torque of :func:`post_process` (out[4] + out[5], N m) at a
    fixed film: d/dp per cell (gp, N m/Pa; through the pressure gradient of the neighbours, the viscosity, the
    lining's deformation and the asperity pressure, the limiting shear stress), d/dtheta (gth, N m) and d/d h_rigid
    (ghr, N m/m) per cell, into the arrays (``cell``: the per-cell lubricant state, as in
    :func:`.nodes.node_fields`); returns d/d omega_journal (N m s) at fixed p, theta. Same
    discretisation and branches as post_process (the clamps ``max(h/sigma, 1e-3)`` and ``max(h, 1e-3 sigma)``
    have zero slope below them)."""
    n = p.shape[0]
    du = uj - us
    dw = 0.0
    sgn = 1.0 if du > 0.0 else (-1.0 if du < 0.0 else 0.0)
    for k in range(n):
        gp[k] = 0.0
        gth[k] = 0.0
        ghr[k] = 0.0
    for i in range(nt):
        for j in range(nz):
            k = i * nz + j
            c0 = radius * ds * dz[j]
            kw = ((i - 1 + nt) % nt) * nz + j
            ke = ((i + 1) % nt) * nz + j
            pk = p[k]
            h = F[F_H, k]
            eta = F[F_ETA, k]
            if cell.shape[0] > 0:
                _eta, deta = viscosity_kernel_at(pk, lub, cell[k, C_VISCOSITY], cell[k, C_ROELANDS_ALPHA])
            else:
                _eta, deta = viscosity_kernel(pk, lub)
            dpds = (p[ke] - p[kw]) / (2.0 * ds)
            if sigma > 0.0:
                dHs = 1.0 / sigma if h / sigma > 1e-3 else 0.0
                phf, dphf, phfs, dphfs, phfp, dphfp = shear_stress_factors(max(h / sigma, 1e-3))
                hh = max(h, 1e-3 * sigma)
                dhh = 1.0 if h > 1e-3 * sigma else 0.0
            else:
                dHs, phf, dphf, phfs, dphfs, phfp, dphfp = 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0
                hh, dhh = h, 1.0
            th = theta[k]
            fac = phf - sfw * phfs
            couette_j = eta * du / hh * fac
            tau_n = -th * couette_j - phfp * 0.5 * hh * dpds
            # slopes of tau_n
            dcou_dh = eta * du * (-dhh / (hh * hh) * fac + (dphf - sfw * dphfs) * dHs / hh)
            dpois_dh = 0.5 * dpds * (dphfp * dHs * hh + phfp * dhh)
            dtau_dh = -th * dcou_dh - dpois_dh
            dtau_deta = -th * couette_j / eta
            dtau_dgrad = -phfp * 0.5 * hh / (2.0 * ds)       # per unit of p[ke], minus that for p[kw]
            dtau_ddu = -th * eta / hh * fac
            s1, s2 = 1.0, 0.0
            tau_lim = 0.0
            if tau_l0 > 0.0:
                tau_lim = tau_l0 + gamma_l * max(pk, 0.0)
                s1, s2 = limited_shear_slopes(tau_n, th * tau_lim, n_l)
            gth[k] += c0 * (s1 * (-couette_j) + s2 * tau_lim)
            gp[k] += c0 * (s1 * (dtau_dh * F[F_DHDP, k] + dtau_deta * deta)
                           + (s2 * th * gamma_l if pk > 0.0 else 0.0))
            gp[ke] += c0 * s1 * dtau_dgrad
            gp[kw] -= c0 * s1 * dtau_dgrad
            ghr[k] += c0 * s1 * dtau_dh * F[F_DHDHR, k]
            dw += c0 * s1 * dtau_ddu * radius
            # asperity shear -radius mu_b p_b sgn(du) area
            gp[k] -= c0 * mu_b * sgn * F[D_P + 4, k]
            ghr[k] -= c0 * mu_b * sgn * F[D_HR + 4, k]
    return dw
