"""The tangent's adjoint kernels: adjoint.gap_adjoint_tangent, which forms the tangent T = -W^T dR/dq
/ r0 + direct terms from the face fluxes' gap derivatives without assembling the gap Jacobian Jhr, gives the T
of the assembled path (reynolds.assemble in its D_HR mode, then adjoint.adjoint_tangent) to round-off.

Reference: the assembled Jacobian path (itself checked against finite differences of the forces by the tangent
tests of tests/unit/test_ehd_solver.py and tests/unit/test_ehd_friction_tangent.py); the states cover what changes the
kernel's branches: squeeze (dt > 0) with a cavitated zone, unequal roughness with the shell turning (shear flow,
ud != 0, asperity contact, lining), and the sealed (long-bearing) pattern without axial faces and edges.
"""

import math

import numpy as np
import pytest

from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant
from crankehd.ehd.contact import composite_modulus, greenwood_tripp_K
from crankehd.ehd._kernels import adjoint, nodes, reynolds
from crankehd.ehd._newton import FilmNewton

D, L, C = 0.080, 0.030, 42.5e-6
OMEGA = 1600 * 2 * math.pi / 60


def _state(kind):
    """A film linearised at a solved state: (film, ctx, p, theta)."""
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270, 90, 0.004),),
                supply_pressure=0.5e6)
    omega_s = 0.0
    if kind == "rough_shear_flow":
        b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),),
                    supply_pressure=0.5e6, journal_roughness=1.5e-6, shell_roughness=0.3e-6,
                    asperity_k=float(greenwood_tripp_K(0.04, 1e-3)[0]),
                    composite_modulus=float(composite_modulus(210e9, 0.3, 70e9, 0.33)),
                    lining_thickness=0.5e-3, lining_modulus=70e9, lining_poisson=0.33)
        omega_s = -30.0
    lub = Lubricant(viscosity=9.6e-3, density=850.0)
    s = FilmSolver(b, lub)
    q, qd = np.array([5e-6, -36e-6, 0.0, 0.0]), np.array([0.004, -0.01, 0.0, 0.0])
    s.evaluate(q[0], q[1], 0.0, 0.0, OMEGA, omega_shell=omega_s)
    s.commit()
    s.evaluate(q[0], q[1], qd[0], qd[1], OMEGA, dt=1e-4, omega_shell=omega_s)
    film = s._film
    p, th, rt_old, u_old = s._p.copy(), s._th.copy(), s._rt_old, s._u_old
    if kind == "sealed":    # its own grid (one axial cell): a pressure and fill field of the same kind
        film = FilmNewton(b, lub, sealed=True)
        rng = np.random.default_rng(2)
        p = np.maximum(2e6 * np.sin(np.linspace(0.0, 2 * np.pi, film.n)), 0.0)
        th = np.where(p > 0.0, 1.0, rng.uniform(0.3, 1.0, film.n))
        rt_old, u_old = 850.0 * rng.uniform(0.3, 1.0, film.n), np.zeros(film.n)
    ctx = film.context(q, qd, OMEGA, omega_s, 1e4, rt_old, u_old)
    film._linearise(ctx, p, th)
    return film, ctx, p, th


@pytest.mark.parametrize("kind", ["squeeze_cavitated", "rough_shear_flow", "sealed"])
def test_gap_adjoint_tangent_matches_the_assembled_gap_jacobian(kind):
    film, ctx, p, th = _state(kind)
    assert (ctx["ud"] != 0.0) == (kind == "rough_shear_flow")
    rng = np.random.default_rng(11)
    W = rng.normal(size=(film.n, 4))           # feed rows too: both paths must ignore them
    Jhr, dummy, R = np.zeros_like(film.J), np.zeros_like(film.J), np.zeros(film.n)
    reynolds.assemble(p, th, film.F, nodes.D_HR, False, film.nb, film.pos, film.nz, film.ds, film.dz, ctx["um"],
               ctx["inv_dt"], ctx["rt_old"], film.b.ambient_pressure, film.sealed, R, Jhr, dummy, ctx["ud"])
    ref = np.empty((4, 8))
    adjoint.adjoint_tangent(W, Jhr, film.indptr, film.indices, ctx["fixed"], film.F, th, film.dhr_dq, film.nvec,
                      film.area, ctx["r0"], ref)
    T = np.empty((4, 8))
    adjoint.gap_adjoint_tangent(W, p, th, film.F, film.nb, film.nz, film.ds, film.dz, ctx["um"], ctx["inv_dt"],
                          ctx["rt_old"], film.b.ambient_pressure, film.sealed, ctx["fixed"], film.dhr_dq, film.nvec,
                          ctx["r0"], np.full((film.n, 12), np.nan), T, ctx["ud"])
    # per row (force rows and moment rows have different scales)
    err = np.abs(T - ref).max(axis=1) / np.abs(ref).max(axis=1)
    assert err.max() <= 1e-12, err


def _orbit_tangents(monkeypatch, steps=12):
    """Tangents along a short loaded orbit (eccentricity 0.5 -> 0.9, 3 perturbed trial states per step, as in
    benchmarks/ehd_solver.py), each compared with the
    adjoint of a fresh SciPy factorisation of the converged matrix (refined to 1e-13). Returns (largest relative
    error of a 2x2 block of stiffness or damping, refinement sweeps)."""
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla
    worst = [0.0]
    orig = FilmNewton.tangent

    def checked(self, ctx, p, th, lu, friction=False):
        Kst, Dmp, extra = orig(self, ctx, p, th, lu, friction)
        n = self.n
        G = np.empty((n, 4))
        adjoint.adjoint_rhs(self.prim, self.phia, self.phib, ctx["fixed"], ctx["cavitation"], ctx["p0"], self.F,
                      self.nvec, G)
        At = sps.csc_matrix((self.A, self.indices, self.indptr), shape=(n, n)).T.tocsc()
        slu = spla.splu(At)
        W = slu.solve(G)
        for _ in range(3):
            W += slu.solve(G - At @ W)
        T = np.empty((4, 8))
        adjoint.gap_adjoint_tangent(W, p, th, self.F, self.nb, self.nz, self.ds, self.dz, ctx["um"], ctx["inv_dt"],
                              ctx["rt_old"], self.b.ambient_pressure, self.sealed, ctx["fixed"], self.dhr_dq,
                              self.nvec, ctx["r0"], np.empty((n, 12)), T, ctx["ud"])
        for got, ref in ((Kst, T[:, :4]), (Dmp, T[:, 4:])):
            for i in (slice(0, 2), slice(2, 4)):
                for j in (slice(0, 2), slice(2, 4)):
                    scale = np.abs(ref[i, j]).max()
                    if scale > 1e-6 * np.abs(ref).max():     # the force-moment blocks vanish here (no tilt)
                        worst[0] = max(worst[0], np.abs(got[i, j] - ref[i, j]).max() / scale)
        return Kst, Dmp, extra

    monkeypatch.setattr(FilmNewton, "tangent", checked)
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270, 90, 0.004),),
                supply_pressure=0.5e6)
    s = FilmSolver(b, Lubricant(viscosity=9.6e-3, density=850.0))
    period = 60 / 1600 * 2
    dt = period / 40
    rng = np.random.default_rng(0)
    s.evaluate(0.0, -0.5 * C, 0.0, 0.0, OMEGA)
    s.commit()
    for k in range(1, steps + 1):
        eps, ang = 0.5 + 0.4 * k / steps, 2 * math.pi * k / 40
        x, y = eps * C * math.sin(ang), -eps * C * math.cos(ang)
        for trial in range(3):
            d = rng.normal(size=4) * (1e-3 * C if trial < 2 else 0.0)
            s.evaluate(x + d[0], y + d[1], d[2] / dt * 0.01, d[3] / dt * 0.01, OMEGA, dt=dt)
        s.commit()
    return worst[0], s._film.n_refine


def test_row_scaled_adjoint_refinement_keeps_the_tangent(monkeypatch):
    """The row-scaled chord matrix D A1 in the adjoint's refinement (D the diagonal ratio of
    lowrank.chord_row_scale): the tangent stays within 1e-7 of a fresh SciPy factorisation's refined to 1e-13
    (the solver's refine_tol rule; 1e-6 is asked), and the refinement ran."""
    err, sweeps = _orbit_tangents(monkeypatch)
    assert err <= 1e-7, err
    assert sweeps > 0
