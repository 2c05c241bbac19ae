"""The film energy equation on the shell grid (Numba kernels): face mass flows of a converged film, the
assembly of the upwind energy balance per cell, and its heat accounting. Equations and discretisation:
``docs/thermal.md``.

Unknown: the film temperature T (K) per cell, averaged across the film. Per cell P that is not a feed cell,
quasi-steady and in the non-conservative upwind form (exact in steady state, where the cell's mass balance
closes; with squeeze it leaves the accumulated oil at T_P):

    c_p sum_in m_f (T_P - T_up(f)) + theta_w A (a_P T_P - b_P) = D_P

with m_f the mass flows into P across its faces (the Reynolds finite volumes' Couette + Poiseuille + shear
flows, :func:`face_mass_flows`; oil drawn in across an axial edge enters at the supply temperature), the wall
heat flux ``q = a T - b`` (W/m^2) into shell and journal from the parabolic profile across the film, weighted by
the fill fraction (theta_w = max(theta, 1e-6): only the streamers conduct), and D_P the dissipation: the wall
shear power of the friction (:func:`.postprocess.wall_stresses`), the asperity friction power and the pressure
work ``-q . grad p`` of the face flows (half of each face to each cell). A feed cell F is a mixing zone:
``c_p (m_s + lambda m_r) T_F - c_p lambda sum_in m_f T_up + Q_wall = c_p m_s T_s + lambda D_F``, m_s its fresh
supply (its net outflow, >= 0), m_r the oil running into it, lambda the hot-oil carry-over (the zone's own
dissipation is carried over with the same share), Q_wall its wall heat flow as in a film cell.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .lu_numeric import _U
from .nodes import F_G, F_H, F_HD, F_HT, F_PB, F_RHO, F_SF, F_ETA
from .postprocess import wall_stresses

# columns of the per-cell wall coefficients W (n, N_WALL): shell a_s, b_s, journal a_j, b_j (the flux
# coefficients times the wetted area theta_w A: W/K, W), the journal conductance dQ_j/dT_j (W/K), the wetted
# area (m^2; 0 with adiabatic walls)
W_AS, W_BS, W_AJ, W_BJ, W_GJ, W_AW = 0, 1, 2, 3, 4, 5
N_WALL = 6


@njit(cache=True)
def face_mass_flows(p, theta, F, nb, nz, ds, dz, um, ud, p_amb, sealed, east, north, edge):
    """The mass flows (kg/s) of the converged film across each cell's east face (to cell nb[k, 2]), north face
    (to k + 1; 0 at the last row and when sealed) and out across the axial edges (negative = drawn in), with
    exactly the arithmetic of :func:`.reynolds.residual` (Poiseuille face conductance, upwind rho theta of the
    Couette and shear flows)."""
    n = p.shape[0]
    nfaces = 2.0 if nz == 1 else 1.0
    for i in range(n // nz):
        for j in range(nz):
            k = _U(i * nz + j)
            dzj = dz[j]
            cfc = dzj / ds
            gP = F[F_G, k]
            pk = p[k]
            q = _U(nb[k, 2])
            flux = -0.5 * (gP + F[F_G, q]) * (p[q] - pk) * cfc
            hsum = F[F_HT, k] + F[F_HT, q]
            if ud != 0.0:
                sf = 0.5 * (F[F_SF, k] + F[F_SF, q])
                up = k if 0.5 * um * hsum + ud * sf >= 0.0 else q
                rt = F[F_RHO, up] * theta[up]
                flux += um * dzj * 0.5 * hsum * rt + ud * dzj * sf * rt
            else:
                up = k if um >= 0.0 else q
                flux += um * dzj * 0.5 * hsum * (F[F_RHO, up] * theta[up])
            east[k] = flux
            north[k] = 0.0
            edge[k] = 0.0
            if not sealed:
                if j < nz - 1:
                    north[k] = -0.5 * (gP + F[F_G, k + 1]) * (p[k + 1] - pk) * (2.0 * ds / (dzj + dz[j + 1]))
                if j == 0 or j == nz - 1:
                    edge[k] = nfaces * gP * (pk - p_amb) * (2.0 * ds / dzj)
    return 0


@njit(cache=True)
def dissipation(p, theta, F, nb, nz, nt, ds, dz, uj, us, sigma, mu_b, sfw, tau_l0, gamma_l, n_l, p_amb, fixed, east,
                north, edge, D, contact_to_oil):
    """Heat generated in the oil per cell D (W): wall shear power ``-(tau_j U_j + tau_s U_s) A`` of the friction's
    stresses and the pressure work of the face flows (volume flow times the pressure drop, half to each cell; an
    edge's to its cell; a face of a feed cell's all to the feed cell: the supply's throttling heats the oil it
    feeds, not one film cell, whose share would grow without bound as the grid is refined). The asperity friction
    ``mu_b p_b |U_j - U_s| A`` is generated at the solid contacts and goes into the solids, not into D (into D
    only with ``contact_to_oil``: adiabatic walls).
    Returns (friction power with the asperity friction, pressure work, asperity friction power) (W)."""
    n = p.shape[0]
    du = uj - us
    fric = 0.0
    work = 0.0
    contact = 0.0
    for i in range(nt):
        for j in range(nz):
            k = i * nz + j
            area = ds * dz[j]
            kw = ((i - 1 + nt) % nt) * nz + j
            ke = ((i + 1) % nt) * nz + j
            pk = p[k]
            dpds = (p[ke] - p[kw]) / (2.0 * ds)
            tau_j, tau_s, _ = wall_stresses(pk, theta[k], F[F_H, k], F[F_ETA, k], dpds, du, sigma, sfw, tau_l0,
                                            gamma_l, n_l)
            d = -(tau_j * uj + tau_s * us) * area
            c = mu_b * F[F_PB, k] * abs(du) * area
            fric += d + c
            contact += c
            D[k] = d + c if contact_to_oil else d
    for kk in range(n):
        k = _U(kk)
        q = _U(nb[k, 2])
        w = -east[k] / (0.5 * (F[F_RHO, k] + F[F_RHO, q])) * (p[q] - p[k])
        _share_work(D, k, q, w, fixed)
        work += w
        if north[k] != 0.0:
            q = _U(k + 1)
            w = -north[k] / (0.5 * (F[F_RHO, k] + F[F_RHO, q])) * (p[q] - p[k])
            _share_work(D, k, q, w, fixed)
            work += w
        if edge[k] != 0.0:
            w = edge[k] / F[F_RHO, k] * (p[k] - p_amb)
            D[k] += w
            work += w
    return fric, work, contact


@njit(cache=True)
def _share_work(D, k, q, w, fixed):
    """Add the pressure work w (W) of the face between cells k and q: half each, all to a feed cell."""
    if fixed[k] == fixed[q]:
        D[k] += 0.5 * w
        D[q] += 0.5 * w
    elif fixed[k]:
        D[k] += w
    else:
        D[q] += w


@njit(cache=True)
def wall_coefficients(theta, F, area, k_oil, t_j, t_h, resistance, adiabatic, W):
    """Per-cell wall heat flow ``Q = a T - b`` (W) into shell and journal (rows of W: :data:`W_AS` ...) from the
    parabolic temperature profile across the film with mean T, journal surface at t_j (K) and the shell bore
    conducting through the resistance R'' (m^2 K/W) to t_h (K) (R'' = 0: the bore held at t_h). With
    K = k_oil / h: q_shell = alpha (3 T - 2 t_h - t_j), alpha = 2 K / (1 + 4 K R''); q_journal = 2 K (3 T - 2 t_j
    - T_bore), T_bore = t_h + R'' q_shell (``docs/thermal.md``)."""
    n = theta.shape[0]
    for kk in range(n):
        k = _U(kk)
        if adiabatic:
            for c in range(N_WALL):
                W[k, c] = 0.0
            continue
        aw = area[k] * max(theta[k], 1e-6)
        K = k_oil / F[F_HT, k]
        alpha = 2.0 * K / (1.0 + 4.0 * K * resistance)
        W[k, W_AS] = aw * 3.0 * alpha
        W[k, W_BS] = aw * alpha * (2.0 * t_h + t_j)
        W[k, W_AJ] = aw * (6.0 * K - 6.0 * K * resistance * alpha)
        W[k, W_BJ] = aw * (2.0 * K * (2.0 * t_j + t_h) - 2.0 * K * resistance * alpha * (2.0 * t_h + t_j))
        W[k, W_GJ] = aw * (-4.0 * K + 2.0 * K * resistance * alpha)
        W[k, W_AW] = aw


@njit(cache=True)
def assemble_energy(nb, pos, nz, fixed, east, north, edge, D, W, cp, lam, t_s, eps_mass, m_fix, store, t_old, A, rhs):
    """The energy balance of every cell into the CSC values A (the film's 5-point pattern, ``pos``) and the
    right-hand side rhs (W), as in the module docstring; ``eps_mass`` (kg/s) a tiny flow at the supply
    temperature added to every cell (keeps a cell without any inflow regular), ``m_fix`` (kg/s) a small one
    added to the feed cells (a mixing zone without flows holds the supply temperature); ``store`` (W/K) the heat
    capacity per step of each cell's oil at the previous state, ``c_p M_old / dt``, and ``t_old`` its temperature
    (K): the storage term of the transient balance (zeros: quasi-steady)."""
    n = D.shape[0]
    for i in range(A.shape[0]):
        A[i] = 0.0
    for kk in range(n):
        k = _U(kk)
        j = k % nz
        diag = cp * eps_mass + store[k]
        r = cp * eps_mass * t_s + D[k] + store[k] * t_old[k]
        m_in = 0.0
        m_out = 0.0
        # inflows: (slot of the neighbour, mass flow from it into k)
        for s in range(1, 5):
            nbk = nb[k, s]
            if nbk < 0:
                continue
            if s == 1:
                m = east[_U(nbk)]          # west neighbour's east face
            elif s == 2:
                m = -east[k]
            elif s == 3:
                m = north[_U(nbk)]         # south neighbour's north face
            else:
                m = -north[k]
            if m > 0.0:
                m_in += m
                coef = cp * m * (lam if fixed[k] else 1.0)
                A[_U(pos[k, s])] -= coef
                if not fixed[k]:
                    diag += cp * m
            else:
                m_out -= m
        e = edge[k]
        if e < 0.0:       # drawn in across the edge at the supply temperature
            m_in -= e
            if fixed[k]:
                r += cp * lam * (-e) * t_s
            else:
                diag += cp * (-e)
                r += cp * (-e) * t_s
        else:
            m_out += e
        if fixed[k]:
            # the zone's own dissipation is carried over like its hot oil (share lambda); a zone without flows
            # holds the supply temperature (m_fix: well above round-off against the film rows)
            m_s = max(m_out - m_in, 0.0)
            diag += cp * (m_s + lam * m_in + m_fix)
            r += cp * (m_s + m_fix) * t_s - (1.0 - lam) * D[k]
        diag += W[k, W_AS] + W[k, W_AJ]
        r += W[k, W_BS] + W[k, W_BJ]
        A[_U(pos[k, 0])] += diag
        rhs[k] = r
    return 0


@njit(cache=True)
def heat_accounts(T, theta, F, nb, fixed, east, north, edge, D, W, cp, t_s, t_h, resistance, area, out):
    """The heat balance of the solved field T into ``out`` (W, K): 0 heat to the side flow, 1 to the supply
    (feed mixing zones), 2 to the shell, 3 to the journal, 4 journal conductance (W/K), 5 max T, 6 mass-mean T,
    7 outflow (mixed-cup) T, NaN without outflow, 8 area-mean bore temperature of the film cells; ``area`` (m^2)
    per cell."""
    n = T.shape[0]
    for c in range(9):
        out[c] = 0.0
    t_max = -1e300
    mass = 0.0
    mass_t = 0.0
    out_m = 0.0
    out_mt = 0.0
    a_bore = 0.0
    for kk in range(n):
        k = _U(kk)
        tk = T[k]
        t_max = max(t_max, tk)
        w = area[k] * F[F_RHO, k] * theta[k] * F[F_HT, k]
        mass += w
        mass_t += w * tk
        e = edge[k]
        if e > 0.0:
            out[0] += cp * e * (tk - t_s)
            out_m += e
            out_mt += e * tk
        if fixed[k]:
            # heat handed to the mixing zone and not carried on: inflows' and its own heat minus all outflows'
            h = D[k]
            for s in range(1, 5):
                nbk = nb[k, s]
                if nbk < 0:
                    continue
                if s == 1:
                    m = east[_U(nbk)]
                elif s == 2:
                    m = -east[k]
                elif s == 3:
                    m = north[_U(nbk)]
                else:
                    m = -north[k]
                if m > 0.0:
                    h += cp * m * (T[_U(nbk)] - t_s)
                else:
                    h += cp * m * (tk - t_s)
            if e > 0.0:
                h -= cp * e * (tk - t_s)
            out[1] += h - (W[k, W_AS] + W[k, W_AJ]) * tk + W[k, W_BS] + W[k, W_BJ]
        qs = W[k, W_AS] * tk - W[k, W_BS]
        out[2] += qs
        out[3] += W[k, W_AJ] * tk - W[k, W_BJ]
        out[4] += W[k, W_GJ]
        if not fixed[k]:
            out[8] += area[k] * (t_h + resistance * qs / W[k, W_AW] if W[k, W_AW] > 0.0 else t_h)
            a_bore += area[k]
    out[5] = t_max
    out[6] = mass_t / mass if mass > 0.0 else t_s
    out[7] = out_mt / out_m if out_m > 0.0 else math.nan
    out[8] = out[8] / a_bore if a_bore > 0.0 else t_h
    return 0


@njit(cache=True)
def previous_heat_capacity(theta, F, fixed, rt_old, inv_dt, area, cp, store):
    """``store`` (W/K) = c_p M_old / dt per film cell (0 in feed cells): M_old = A (h_T rt_old - dt rho theta
    dh_T/dt), the previous state's oil mass exactly as the Reynolds finite volume's storage term discretises
    d(rho theta h_T)/dt (:func:`.reynolds.residual`), so that the transient energy balance conserves energy step
    by step; floored at 0. Returns the present oil mass's heat capacity sum c_p M (J/K) of the film cells."""
    total = 0.0
    for kk in range(theta.shape[0]):
        k = _U(kk)
        if fixed[k] or inv_dt <= 0.0:
            store[k] = 0.0
            continue
        rt = F[F_RHO, k] * theta[k]
        m_old = area[k] * (F[F_HT, k] * rt_old[k] - rt * F[F_HD, k] / inv_dt)
        store[k] = cp * max(m_old, 0.0) * inv_dt
        total += cp * area[k] * rt * F[F_HT, k]
    return total
