"""Bearing(compliance=ModalCompliance(...)): the bore compliance in modal form coupled with the film.

References: the thin-ring compliance against Roark's diametral change of a ring under two opposed loads; the
modal coupling against the independent dense-matrix path (full-rank basis) and the per-cell Winkler path
(identity basis); truncation against the full basis; the tangents against central finite differences of fully
converged solves (the reference the film's other tangents are checked against); bad input as InputErrors.
"""

import math
import re

import numpy as np
import pytest

from crankehd.errors import InputError
from crankehd.ehd import (Bearing, FilmSolver, Groove, Lubricant, ModalCompliance, SolverOptions,
                          thin_ring_compliance)
from crankehd.ehd.contact import composite_modulus, greenwood_tripp_K
from tangent_check import assert_same_film, assert_tangent_matches, central_differences

D, C, L = 0.080, 42.5e-6, 0.030
OMEGA = 1600 * 2 * math.pi / 60
GRID = (36, 8)
KW = dict(diameter=D, width=L, radial_clearance=C, grid=GRID, grooves=(Groove(270.0, 90.0, 0.004),),
          supply_pressure=0.5e6)
STATE = dict(x=8e-6, y=-38e-6, vx=0.01, vy=-0.004, omega_journal=OMEGA, tilt=(1e-4, -2e-4), tilt_rate=(0.02, 0.01))
# a grey-iron ring (E 120 GPa) 20 mm thick: 49 um of bore deformation under a 60 kN cosine load, the engine's size
RING = dict(modulus=120e9, thickness=0.020)


@pytest.fixture(scope="module")
def oil():
    return Lubricant(viscosity=9.6e-3, density=850.0)


def _transient(bearing, oil, state=STATE, **kw):
    """A quasi-steady solve, a commit, then the transient evaluate of ``state`` (dt 1e-4 s): the result."""
    s = FilmSolver(bearing, oil)
    s.evaluate(**state)
    s.commit()
    return s.evaluate(**state, dt=1e-4, fields=True, **kw), s


def test_thin_ring_compliance_matches_roark_ovalisation():
    """Two opposed radial loads P on a thin ring shorten its diameter along them by 0.1488 P R^3 / (E I) (Roark's
    Formulas for Stress and Strain, 7th ed., table 9.2 case 1; bending only, which the membrane mode changes by
    (t/R)^2); the ring's rigid translation (cos theta) gives no deformation; a uniform pressure expands it by
    p R^2 / (E t)."""
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(720, 2))
    E, t = 120e9, 1e-3
    ring = thin_ring_compliance(b, E, t)
    area = b.radius * 2 * math.pi / 720 * (L / 2)
    P = 1000.0
    load = np.zeros((720, 2))
    load[0, :] = load[360, :] = P / (2 * area)      # the cells at theta = 0.25 and 180.25 deg, both axial cells
    u = ring.displacement(load.reshape(-1)).reshape(720, 2)
    EI = E * L * t ** 3 / 12
    assert -(u[0, 0] + u[360, 0]) == pytest.approx(-0.1488 * P * b.radius ** 3 / EI, rel=2e-3)
    translation = np.repeat(np.cos(b.cell_angles()), 2)
    assert np.abs(ring.displacement(translation)).max() < 1e-12 * ring.values.max()
    assert ring.displacement(np.full(1440, 1e6)) == pytest.approx(1e6 * b.radius ** 2 / (E * t), rel=1e-12)


def test_full_rank_modal_equals_dense_path(oil):
    """A full-rank ModalCompliance (ring + lining modes completed to the cell space) gives the dense path's
    forces, minimum film, pressures and tangent (the dense path is a separate GMRES block iteration)."""
    modal = thin_ring_compliance(Bearing(**KW), **RING, winkler=1e-14)
    assert modal.n_modes == GRID[0] * GRID[1]
    a, _ = _transient(Bearing(**KW, compliance=modal), oil)
    d, _ = _transient(Bearing(**KW, compliance=modal.dense()), oil)
    rigid, _ = _transient(Bearing(**KW), oil)
    assert a.max_pressure < 0.2 * rigid.max_pressure        # the deformation is first order here
    np.testing.assert_allclose(np.r_[a.force, a.moment], np.r_[d.force, d.moment], rtol=1e-9,
                               atol=1e-9 * np.abs(a.force).max())
    assert a.min_film_thickness == pytest.approx(d.min_film_thickness, rel=1e-9)
    np.testing.assert_allclose(a.fields["p"], d.fields["p"], rtol=0, atol=1e-8 * a.max_pressure)
    np.testing.assert_allclose(a.fields["h"], d.fields["h"], rtol=0, atol=1e-9 * C)
    for an, ref in ((a.stiffness, d.stiffness), (a.damping, d.damping)):
        np.testing.assert_allclose(an, ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_truncated_modal_compliance_converges_with_the_modes(oil):
    """Keeping the k largest ring modes converges to the full ring's result as k grows (the ring's values fall
    as 1/(n^2 - 1)^2)."""
    ring = thin_ring_compliance(Bearing(**KW), **RING)
    full, _ = _transient(Bearing(**KW, compliance=ring), oil)
    errors = []
    for k in (3, 7, 15):
        r, _ = _transient(Bearing(**KW, compliance=ModalCompliance(ring.vectors[:, :k], ring.values[:k])), oil)
        errors.append(max(np.abs(r.force - full.force).max() / np.abs(full.force).max(),
                          abs(r.min_film_thickness - full.min_film_thickness) / full.min_film_thickness))
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] > 0.01 and errors[2] < 2e-3, errors


def _separable_ring(bearing):
    """The thin-ring compliance's modes as a separable ModalCompliance: circumferential cos/sin (orthonormal over
    the cells), the uniform axial function, rotation = identity; and the same as plain vectors."""
    ring = thin_ring_compliance(bearing, **RING)
    nt, nz = bearing.grid
    circ = ring.vectors[::nz] * math.sqrt(nz)          # the axially uniform modes, one row per angle
    axial = np.full((nz, 1), 1.0 / math.sqrt(nz))
    return ModalCompliance.separable(circ, axial, np.eye(circ.shape[1]), ring.values), ring


def test_separable_modal_compliance_equals_its_dense_vectors(oil):
    """ModalCompliance.separable: the products by the modes (expand, project, one vector or many) and a coupled
    transient solve equal those of the same modes given as plain vectors (Kronecker identity
    ``kron(C, A) vec(B) = vec(C B A^T)``, row-major)."""
    sep, ring = _separable_ring(Bearing(**KW))
    np.testing.assert_allclose(sep.vectors, ring.vectors, rtol=0, atol=1e-14)
    rng = np.random.default_rng(7)
    a, A = rng.normal(size=sep.n_modes), rng.normal(size=(sep.n_modes, 3))
    w, W = rng.normal(size=sep.vectors.shape[0]), rng.normal(size=(sep.vectors.shape[0], 3))
    np.testing.assert_allclose(sep.expand(a), ring.vectors @ a, rtol=0, atol=1e-13)
    np.testing.assert_allclose(sep.expand(A), ring.vectors @ A, rtol=0, atol=1e-13)
    np.testing.assert_allclose(sep.project(w), ring.vectors.T @ w, rtol=0, atol=1e-13)
    np.testing.assert_allclose(sep.project(W), ring.vectors.T @ W, rtol=0, atol=1e-13)
    r_sep, _ = _transient(Bearing(**KW, compliance=sep), oil)
    r_vec, _ = _transient(Bearing(**KW, compliance=ring), oil)
    np.testing.assert_allclose(np.r_[r_sep.force, r_sep.moment], np.r_[r_vec.force, r_vec.moment], rtol=1e-9,
                               atol=1e-9 * np.abs(r_vec.force).max())
    np.testing.assert_allclose(r_sep.stiffness, r_vec.stiffness, rtol=0, atol=1e-7 * np.abs(r_vec.stiffness).max())


def test_separable_modal_compliance_input_errors():
    sep, _ = _separable_ring(Bearing(**KW))
    circ, axial, rotation = sep.factors
    with pytest.raises(InputError, match=re.escape("rotation has 34 rows; allowed 18")):
        ModalCompliance.separable(circ[:, :18], axial, rotation, sep.values)
    with pytest.raises(InputError, match="separable axial are not orthonormal"):
        ModalCompliance.separable(circ, 2.0 * axial, rotation, sep.values)
    # the right number of cells, the wrong grid (72 x 4 against 36 x 8)
    other, _ = np.linalg.qr(np.random.default_rng(2).normal(size=(72, 18)))
    wrong = ModalCompliance.separable(other, np.full((4, 1), 0.5), rotation[:18, :18], sep.values[:18])
    with pytest.raises(InputError, match=re.escape("has 72 x 4 circumferential x axial rows; allowed 36 x 8")):
        Bearing(**KW, compliance=wrong)


def test_identity_basis_equals_winkler_housing_compliance(oil):
    """u = c (p + p_b) per cell as a ModalCompliance (identity basis, all values c) is the Winkler housing
    compliance of the per-cell scalar Newton (an independent code path): forces, film, tangents, friction
    tangent, with asperity contact and a transient history."""
    k_gt = greenwood_tripp_K(0.04, 1e-3)[0]
    rough = dict(KW, roughness=0.566e-6, asperity_k=float(k_gt),
                 composite_modulus=float(composite_modulus(210e9, 0.3, 70e9, 0.33)))
    c = 4.4e-14
    n = GRID[0] * GRID[1]
    state = dict(STATE, y=-50e-6)      # 8 um beyond the clearance: 376 N on the asperities
    w, _ = _transient(Bearing(**rough, housing_compliance=c), oil, state, friction_tangent=True)
    m, _ = _transient(Bearing(**rough, compliance=ModalCompliance(np.eye(n), np.full(n, c))), oil, state,
                      friction_tangent=True)
    assert w.asperity_load > 100.0
    assert m.friction_torque == pytest.approx(w.friction_torque, rel=1e-9)
    assert_same_film(m, w, C)


def test_modal_tangent_matches_finite_differences(oil):
    """Stiffness, damping, friction row and spin column with an engine-size ring compliance (k = all ring modes,
    transient: the deformation's rate enters the squeeze term) against central differences of converged
    solves (steps as tests/unit/test_ehd_friction_tangent.py)."""
    b = Bearing(**KW, compliance=thin_ring_compliance(Bearing(**KW), **RING))
    ref, s = _transient(b, oil, friction_tangent=True)
    steps = {"x": 3e-10, "y": 3e-10, "tilt0": 3e-8, "tilt1": 3e-8, "vx": 1e-7, "vy": 1e-7, "rate0": 1e-5,
             "rate1": 1e-5, "omega_journal": 1e-2}
    assert_tangent_matches(ref, central_differences(s, dict(STATE, dt=1e-4), steps), 1e-6)
    # the deformation matters for the tangent: at frozen amplitudes it would be far off
    rigid, _ = _transient(Bearing(**KW), oil)
    assert np.abs(rigid.stiffness[:2, :2]).max() > 3 * np.abs(ref.stiffness[:2, :2]).max()


def test_modal_compliance_input_errors():
    n = GRID[0] * GRID[1]
    q, _ = np.linalg.qr(np.random.default_rng(1).normal(size=(n, 5)))
    with pytest.raises(InputError, match=re.escape("ModalCompliance.vectors has shape (288,)")):
        ModalCompliance(q[:, 0], [1e-13])
    with pytest.raises(InputError, match=re.escape("ModalCompliance.values has shape (4,); allowed (5,)")):
        ModalCompliance(q, np.ones(4) * 1e-13)
    with pytest.raises(InputError, match="values min = -1e-13 m/Pa; allowed >= 0"):
        ModalCompliance(q, [1e-13, 1e-13, -1e-13, 0.0, 1e-13])
    with pytest.raises(InputError, match="not orthonormal"):
        ModalCompliance(2.0 * q, np.ones(5) * 1e-13)
    with pytest.raises(InputError, match="finite"):
        ModalCompliance(q, [1e-13, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="k <= n"):
        ModalCompliance(np.eye(3, 4), np.ones(4))
    modal = ModalCompliance(q, np.full(5, 1e-13))
    with pytest.raises(InputError, match=re.escape("has 288 rows; allowed 160")):
        Bearing(**dict(KW, grid=(20, 8)), compliance=modal)
    with pytest.raises(InputError, match=re.escape("SolverOptions.compliance_tol = 0.0")):
        SolverOptions(compliance_tol=0.0)
    with pytest.raises(InputError, match="thickness"):
        thin_ring_compliance(Bearing(**KW), 120e9, -0.01)
    assert Bearing(**KW, compliance=modal).compliance is modal


def test_modal_history_restore_and_repeat(oil):
    """A history snapshot restored gives the same transient answer (the deformation is part of the history), and
    the same state evaluated twice is answered from the last solve."""
    b = Bearing(**KW, compliance=thin_ring_compliance(Bearing(**KW), **RING))
    s = FilmSolver(b, oil)
    s.evaluate(**STATE)
    s.commit()
    snap = s.history()
    first = s.evaluate(**STATE, dt=1e-4)
    s.commit()
    s.evaluate(**dict(STATE, y=-40e-6), dt=1e-4)
    s.commit()
    s.restore(snap)
    again = s.evaluate(**STATE, dt=1e-4)
    np.testing.assert_allclose(again.force, first.force, rtol=1e-9)
    cached = s.n_cached
    s.evaluate(**STATE, dt=1e-4)
    assert s.n_cached == cached + 1
