"""Finite-volume mass balance of the film (Reynolds equation): residual and Jacobians (Numba kernels).

Discretisation (shell-fixed, cell-centred finite volumes, periodic in angle, axial-fastest numbering k = i Nz + j):

* unknowns per cell: gauge pressure ``p`` and fill fraction ``theta``; mass-conserving (JFO) complementarity
  ``p - p_cav >= 0, 1 - theta >= 0, (p - p_cav)(1 - theta) = 0`` written with the Fischer-Burmeister function
  ``phi(a, b) = a + b - sqrt(a^2 + b^2)``, ``a = (p - p_cav)/P0``, ``b = 1 - theta`` (Woloszynski et al. 2015,
  Tribol. Lett. 59:44);
* mass balance of cell P (kg/s): sum of face outflows + accumulation = 0, with
  Poiseuille face flux ``-g_f dp/dn`` (``g = rho phi_x h_T^3 / (12 eta)``, face value = mean of the two cells),
  Couette face flux ``U_m h_f (rho theta)_upwind`` (``U_m = R (omega_j + omega_s)/2``, ``h_f`` the mean of the two
  cells, ``rho theta`` taken upwind) -- central (2nd order) in the full film, upwind transport of the fill
  fraction in the cavitated zone -- and accumulation ``A [rho theta dh_T/dt + h_T ((rho theta) - (rho theta)_old)/dt]``
  where ``dh_T/dt`` comes from the journal's velocity (exact squeeze) plus the lining's deformation rate, and
  ``(rho theta)_old`` the history (the caller's time discretisation, implicit Euler or BDF2, as
  ``inv_dt`` and ``rt_old``; 1/dt = 0 in steady state);
* the axial cell widths ``dz`` (nz,) may differ (a graded grid): the north face's Poiseuille flux divides by the
  distance between the two centres, the edge's by half the edge cell;
* axial edges at ambient pressure (half-cell Dirichlet), feed cells (grooves, holes, the plain bearing's supply
  line) held at their pressure with theta = 1;
* Newton: per cell the FB linearisation ``phi + phi_a da - phi_b dtheta = 0`` eliminates theta (full film,
  |phi_b| >= |phi_a|) or the pressure (cavitated) so the reduced matrix keeps the 5-point pattern (Schur).
  The reduced matrix is assembled in CSC form (:mod:`.complementarity`); the caller factorises it.

Shear flow (Patir & Cheng 1978, average flow ``q_x = -phi_x h^3/(12 eta) dp/dx + (U1 + U2)/2 h_T
+ (U1 - U2)/2 sigma phi_s``, surface 1 = the journal moving at U1 = omega_journal R, surface 2 = the shell at
U2 = omega_shell R): the face flux adds ``U_d sigma phi_s,f (rho theta)_upwind dz`` with ``U_d = R (omega_j -
omega_s)/2`` and the combined factor ``phi_s = (Vr_journal - Vr_shell) phi_s(H, gamma)`` (one gamma for both
surfaces), face value the mean of the two cells, conservative like the Couette flux. Sign: Patir & Cheng's
phi_s(H) > 0 is the flow of ONE rough surface; the combined term gives extra flow in the direction of the
rougher surface's motion relative to the smoother one (a rough journal turning in a smooth shell carries oil in
its valleys: more flow; a smooth journal over a rough fixed shell is obstructed: less). Checked against the
1-D small-roughness limit of ridges on one surface, where the exact periodic flow is ``q = (U/2) E[h^-2] /
E[h^-3] = (U/2) h (1 - 3 (sigma/h)^2 + ...)`` with U the smooth surface's speed relative to the rough one. The
shear flow is transported with the fill fraction like the Couette flux (declared choice: it is oil carried in
the roughness valleys, and in a cavitated zone only the streamers carry oil); the upwind cell is chosen by the
sign of the whole transport coefficient ``U_m h_T,f + U_d sigma phi_s,f``. Equal roughness on both surfaces
(Vr_journal = Vr_shell) makes the term exactly zero.

See ``docs/theory.md`` (discretisation).
"""

from __future__ import annotations

from numba import njit

from .nodes import D_P, F_G, F_HD, F_HT, F_RHO, F_SF, F_SF_DHR, F_SF_DP
from .lu_numeric import _U


@njit(cache=True)
def assemble(p, theta, F, dbase, mode_p, nb, pos, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, R, J, Jt,
             ud=0.0):
    """Mass residual R (kg/s per cell, outflow + accumulation) and its Jacobians (CSC data, 5-point pattern).

    ``um`` = R (omega_j + omega_s)/2 and ``ud`` = R (omega_j - omega_s)/2 (m/s): Couette and shear-flow speeds.

    ``dbase`` = D_P (J = dR/dp, Jt = dR/dtheta) or D_HR (J = dR/dh_rigid; Jt unused then, mode_p False).
    Returns the side leakage mass flow (kg/s, out through both edges).
    """
    n = p.shape[0]
    for k in range(R.shape[0]):
        R[k] = 0.0
    for k in range(J.shape[0]):
        J[k] = 0.0
        Jt[k] = 0.0
    edge = 0.0
    dsf = F_SF_DP if dbase == D_P else F_SF_DHR
    for k in range(n):
        j = k % nz
        uk = _U(k)
        dzj = dz[j]
        area = ds * dzj
        cfc = dzj / ds
        gP = F[F_G, uk]
        dgP = F[dbase + 1, uk]
        # ---- east face (k -> q) ----
        q = _U(nb[uk, 2])
        gQ = F[F_G, q]
        dgQ = F[dbase + 1, q]
        gf = 0.5 * (gP + gQ)
        dpq = p[q] - p[uk]
        flux = -gf * dpq * cfc
        dfP = -0.5 * dgP * dpq * cfc
        dfQ = -0.5 * dgQ * dpq * cfc
        if mode_p:
            dfP += gf * cfc
            dfQ -= gf * cfc
        hf = 0.5 * (F[F_HT, uk] + F[F_HT, q])
        if ud != 0.0:     # shear flow sigma phi_s at the face (the caller passes ud = 0 for equal roughness)
            sf = 0.5 * (F[F_SF, uk] + F[F_SF, q])
            up = uk if um * hf + ud * sf >= 0.0 else q
        else:
            sf = 0.0
            up = uk if um >= 0.0 else q
        rt = F[F_RHO, up] * theta[up]
        flux += um * dzj * hf * rt
        dfP += um * dzj * 0.5 * F[dbase, uk] * rt
        dfQ += um * dzj * 0.5 * F[dbase, q] * rt
        drt = um * dzj * hf * F[dbase + 2, up] * theta[up]
        dth = um * dzj * hf * F[F_RHO, up]
        if ud != 0.0:
            flux += ud * dzj * sf * rt
            dfP += ud * dzj * 0.5 * F[dsf, uk] * rt
            dfQ += ud * dzj * 0.5 * F[dsf, q] * rt
            drt += ud * dzj * sf * F[dbase + 2, up] * theta[up]
            dth += ud * dzj * sf * F[F_RHO, up]
        if up == uk:
            dfP += drt
        else:
            dfQ += drt
        R[uk] += flux
        R[q] -= flux
        J[_U(pos[uk, 0])] += dfP
        J[_U(pos[uk, 2])] += dfQ
        J[_U(pos[q, 1])] -= dfP
        J[_U(pos[q, 0])] -= dfQ
        if mode_p:
            if up == uk:
                Jt[_U(pos[uk, 0])] += dth
                Jt[_U(pos[q, 1])] -= dth
            else:
                Jt[_U(pos[uk, 2])] += dth
                Jt[_U(pos[q, 0])] -= dth
        if not sealed:
            # ---- north face (k -> k+1) ----
            if j < nz - 1:
                q = _U(k + 1)
                cfa = 2.0 * ds / (dzj + dz[j + 1])     # the distance between the two centres
                gQ = F[F_G, q]
                dgQ = F[dbase + 1, q]
                gf = 0.5 * (gP + gQ)
                dpq = p[q] - p[uk]
                flux = -gf * dpq * cfa
                dfP = -0.5 * dgP * dpq * cfa
                dfQ = -0.5 * dgQ * dpq * cfa
                if mode_p:
                    dfP += gf * cfa
                    dfQ -= gf * cfa
                R[uk] += flux
                R[q] -= flux
                J[_U(pos[uk, 0])] += dfP
                J[_U(pos[uk, 4])] += dfQ
                J[_U(pos[q, 3])] -= dfP
                J[_U(pos[q, 0])] -= dfQ
            # ---- edges at ambient pressure (half-cell distance) ----
            if j == 0 or j == nz - 1:
                nfaces = 2.0 if nz == 1 else 1.0
                dpe = p[uk] - p_amb
                cfe = 2.0 * ds / dzj      # half a cell to the edge
                flux = nfaces * gP * dpe * cfe
                dfl = nfaces * dgP * dpe * cfe
                if mode_p:
                    dfl += nfaces * gP * cfe
                R[uk] += flux
                J[_U(pos[uk, 0])] += dfl
                edge += flux
        # ---- accumulation ----
        th = theta[uk]
        rho = F[F_RHO, uk]
        rtk = rho * th
        hT = F[F_HT, uk]
        R[uk] += area * (rtk * F[F_HD, uk] + hT * (rtk - rt_old[uk]) * inv_dt)
        J[_U(pos[uk, 0])] += area * (F[dbase + 2, uk] * th * F[F_HD, uk] + rtk * F[dbase + 3, uk]
                                + F[dbase, uk] * (rtk - rt_old[uk]) * inv_dt
                                + hT * F[dbase + 2, uk] * th * inv_dt)
        if mode_p:
            Jt[_U(pos[uk, 0])] += area * (rho * F[F_HD, uk] + hT * rho * inv_dt)
    return edge


@njit(cache=True)
def residual(p, theta, F, nb, nz, ds, dz, um, inv_dt, rt_old, p_amb, sealed, R, ud=0.0):
    """The mass residual R of :func:`assemble` alone (no Jacobian), for chord iterations; returns the side
    leakage mass flow (kg/s). (Indices unsigned, ``_U``: see :mod:`crankehd.ehd._kernels`.)"""
    n = p.shape[0]
    for k in range(n):
        R[_U(k)] = 0.0
    edge = 0.0
    nfaces = 2.0 if nz == 1 else 1.0
    for i in range(n // nz):
        for j in range(nz):
            k = _U(i * nz + j)
            dzj = dz[j]
            area = ds * dzj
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
            R[k] += flux
            R[q] -= flux
            if not sealed:
                if j < nz - 1:
                    q = _U(i * nz + j + 1)
                    flux = -0.5 * (gP + F[F_G, q]) * (p[q] - pk) * (2.0 * ds / (dzj + dz[j + 1]))
                    R[k] += flux
                    R[q] -= flux
                if j == 0 or j == nz - 1:
                    flux = nfaces * gP * (pk - p_amb) * (2.0 * ds / dzj)
                    R[k] += flux
                    edge += flux
            rtk = F[F_RHO, k] * theta[k]
            R[k] += area * (rtk * F[F_HD, k] + F[F_HT, k] * (rtk - rt_old[k]) * inv_dt)
    return edge
