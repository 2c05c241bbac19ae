"""Films on an axial grid graded toward the edges (Bearing.axial_grading) against closed forms and conservation.

References: the stretching function's own closed form (Thompson, Warsi & Mastin 1985, one-sided tanh); Ocvirk's
short bearing (Ocvirk 1952, closed_form.short_bearing_load); the rigid tilted journal's edge gap (linear in z);
the thin ring's modes (Timoshenko & Gere 1961; the area-weighted axial mean it responds to); the block's load
patterns evaluated as continuous functions (the operator the grid samples).
"""

import math

import numpy as np
import pytest

from crankehd.errors import InputError
from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant, ModalCompliance, steady_state, thin_ring_compliance
from crankehd.ehd import closed_form as cf
from crankehd.ehd.bearing import graded_axial_widths
from crankehd.ehd.contact import composite_modulus, greenwood_tripp_K
from crankehd.fem.bore_compliance import BoreOperator, axial_values, circumferential_values, on_grid
from tangent_check import assert_same_film, assert_tangent_matches, central_differences

ETA, RHO = 9.6e-3, 850.0
D, C = 0.080, 42.5e-6
R = D / 2
RPM = 1600.0
OMEGA = RPM * 2 * math.pi / 60


@pytest.fixture(scope="module")
def oil():
    return Lubricant(viscosity=ETA, density=RHO)


@pytest.mark.parametrize("grading", [2.0, 4.0, 9.0])
def test_graded_widths_follow_the_tanh_stretching(grading):
    """Faces at (L/2) tanh(beta s)/tanh(beta), cosh(beta)^2 = grading: the widths sum to L, are symmetric, grow
    monotonically to the middle, and their middle-to-edge ratio tends to the grading as the cells shrink (the
    spacing's slope ratio; at 24 cells within 12 %)."""
    L = 0.035
    for n in (24, 96, 384):
        w = graded_axial_widths(L, n, grading)
        assert w.sum() == pytest.approx(L, rel=1e-14)
        assert np.allclose(w, w[::-1], rtol=1e-12)
        assert np.all(np.diff(w[: n // 2]) > 0.0)
    w = graded_axial_widths(L, 384, grading)
    assert w[191] / w[0] == pytest.approx(grading, rel=0.02)
    beta = math.acosh(math.sqrt(grading))
    assert w[0] == pytest.approx(0.5 * L * math.tanh(beta * (-1 + 2 / 384)) / math.tanh(beta) + 0.5 * L, rel=1e-12)
    assert np.array_equal(graded_axial_widths(L, 24, 1.0), np.full(24, L / 24))


def test_graded_grid_input_errors():
    for bad in (0.5, 60.0, float("nan")):
        with pytest.raises(InputError, match="axial_grading"):
            Bearing(diameter=D, width=0.03, radial_clearance=C, axial_grading=bad)


def test_ocvirk_short_bearing_limit_on_a_graded_grid(oil):
    """L/D = 1/8 on 16 graded axial cells: the finite JFO solution approaches Ocvirk as on the uniform grid
    (test_ehd_validation: 1 % at eps 0.1, 2 % at 0.5)."""
    L = D / 8
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(240, 16), axial_grading=4.0)
    for eps, tol_w, tol_phi in ((0.1, 0.01, 0.5), (0.5, 0.02, 0.5)):
        r = steady_state(b, oil, eps, RPM)
        assert abs(r.load / cf.short_bearing_load(ETA, OMEGA, R, L, C, eps) - 1) < tol_w
        assert abs(math.degrees(r.attitude_angle - cf.short_bearing_attitude(eps))) < tol_phi


def test_graded_grid_conserves_mass(oil):
    """Steady grooved bearing: the groove's inflow equals the side leakage (the finite volume stays conservative
    on unequal cells)."""
    b = Bearing(diameter=D, width=0.030, radial_clearance=C, grid=(90, 16), axial_grading=6.0,
                grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.5e6)
    for eps in (0.3, 0.8, 0.95):
        r = steady_state(b, oil, eps, RPM)
        assert r.supply_flow > 0
        assert abs(r.supply_flow - r.side_flow) <= 1e-9 * r.side_flow


def test_a_groove_narrower_than_its_cells_feeds_the_cells_holding_its_middle():
    """On 8 graded axial cells of a 30 mm shell the middle cells are 6.7 mm wide, their centres 3.3 mm from the
    groove's middle: a 4 mm groove covers no centre and feeds the two cells either side of it (2 mm, 30 % of
    each); over its angular extent only. Where the groove covers centres, those cells alone; a groove covering
    less than a quarter of any cell and no centre is refused."""
    b = Bearing(diameter=D, width=0.030, radial_clearance=C, grid=(36, 8), axial_grading=4.0,
                grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.5e6)
    assert np.all(np.abs(b.cell_z()[3:5]) > 0.002)
    m = b.feed_mask()
    upper = np.cos(b.cell_angles()) > 0.0
    assert np.array_equal(m[:, 3], upper) and np.array_equal(m[:, 4], upper)
    assert not m[:, [0, 1, 2, 5, 6, 7]].any()
    fine = Bearing(diameter=D, width=0.030, radial_clearance=C, grid=(36, 24), axial_grading=4.0,
                   grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.5e6)
    covered = np.abs(fine.cell_z()) <= 0.002
    assert np.array_equal(fine.feed_mask(), upper[:, None] & covered[None, :])
    with pytest.raises(InputError, match="cover no cell"):
        Bearing(diameter=D, width=0.030, radial_clearance=C, grid=(36, 8), axial_grading=4.0,
                grooves=(Groove(270.0, 90.0, 0.0015),), supply_pressure=0.5e6)


def test_tilted_journal_edge_gap_is_exact_on_a_graded_grid(oil):
    """The rigid tilted journal's thinnest film c - e - tilt L/2 at z = -L/2 is exact on any axial cells (the
    extrapolation to the edge is exact for a gap linear in z)."""
    L = 0.035
    e, tilt = 0.5 * C, 0.2 * C / (L / 2)
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(90, 12), axial_grading=5.0)
    r = FilmSolver(b, oil).evaluate(-e, 0.0, 0.0, 0.0, 167.55, tilt=(0.0, tilt), tangent=False)
    assert r.min_film_thickness == pytest.approx(C - e - tilt * L / 2, rel=1e-9)
    assert r.min_film_z == pytest.approx(-L / 2, rel=1e-12)


def test_graded_grid_resolves_an_edge_loaded_film_with_fewer_cells(oil):
    """A misaligned journal loads the film at one edge. Against a 4x finer uniform solution (96 axial cells) the
    graded 24-cell grid is closer in the peak pressure than the uniform 24-cell grid, and within 2 % in load and
    peak pressure. (Grid convergence: the reference is the same equations on a finer grid.)"""
    L = 0.035
    state = dict(x=0.0, y=-0.75 * C, vx=0.0, vy=0.0, omega_journal=OMEGA, tilt=(-0.2 * C / (L / 2), 0.0))

    def run(nz, grading):
        b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(120, nz), axial_grading=grading)
        r = FilmSolver(b, oil).evaluate(**state, tangent=False)
        return math.hypot(*r.force[:2]), r.max_pressure

    w_ref, p_ref = run(96, 1.0)
    w_u, p_u = run(24, 1.0)
    w_g, p_g = run(24, 4.0)
    assert abs(p_g / p_ref - 1) < abs(p_u / p_ref - 1)
    assert abs(w_g / w_ref - 1) < 0.02 and abs(p_g / p_ref - 1) < 0.02, (w_g / w_ref, p_g / p_ref)


def test_thin_ring_on_a_graded_grid_takes_the_area_weighted_mean():
    """The ring deforms as a whole across its width (it sees the axial mean of the pressure): a cos(2 theta)
    pressure on one edge cell only gives the closed-form w_2 = 12 p R^4 / (E t^3 9) times that cell's share of the
    width, on a graded grid as on a uniform one."""
    E, t, L = 120e9, 0.02, 0.03
    for grading in (1.0, 4.0):
        b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(72, 12), axial_grading=grading)
        ring = thin_ring_compliance(b, E, t)
        share = b.axial_widths()[0] / L
        load = np.zeros((72, 12))
        load[:, 0] = 1e6 * np.cos(2 * b.cell_angles())
        u = ring.displacement(load.reshape(-1)).reshape(72, 12)
        w2 = 12 * 1e6 * R ** 4 / (E * t ** 3 * 9)
        assert u[:, 5] == pytest.approx(share * w2 * np.cos(2 * b.cell_angles()), rel=1e-9, abs=1e-9 * w2)


def _operator(n_harmonics=4, degree=3, seed=3):
    """A symmetric positive definite pattern operator (m/Pa) of the block's form."""
    rng = np.random.default_rng(seed)
    m = (2 * n_harmonics + 1) * (degree + 1)
    a = rng.normal(size=(m, m))
    H = 1e-13 * (a @ a.T / m + np.eye(m))
    return BoreOperator(name="MB", H=H, n_harmonics=n_harmonics, legendre_degree=degree, width=0.03, diameter=D)


@pytest.mark.parametrize("grading", [1.0, 4.0])
def test_block_compliance_on_a_graded_grid_samples_the_continuous_operator(grading):
    """A pressure that is one load pattern phi_m (a product of a harmonic and a Legendre polynomial) displaces the
    bore by the operator's column: u = sum_l phi_l H_lm. The area-weighted projection gives it within the midpoint
    quadrature's error over the 24 axial cells (measured: worst pattern 2.7 % uniform, 1.1 % graded); projecting
    without the weights on the graded cells misses it by 39 %."""
    op = _operator()
    n_circ, n_axial = 48, 24
    weights = graded_axial_widths(1.0, n_axial, grading) * n_axial
    bore = on_grid(op, (n_circ, n_axial), axial_weights=None if grading == 1.0 else weights)
    b = Bearing(diameter=D, width=op.width, radial_clearance=C, grid=(n_circ, n_axial), axial_grading=grading)
    theta = np.repeat(b.cell_angles(), n_axial)
    zeta = np.tile(2 * b.cell_z() / op.width, n_circ)
    circ = circumferential_values(theta, op.n_harmonics)
    axial = axial_values(zeta, op.legendre_degree)
    phi = np.einsum("ki,kj->kij", circ, axial).reshape(theta.size, -1)
    mc = ModalCompliance.separable(*bore.factors, bore.values, axial_weights=bore.axial_weights)
    Bearing(diameter=D, width=op.width, radial_clearance=C, grid=(n_circ, n_axial), axial_grading=grading,
            compliance=mc)   # accepted: built on the bearing's cells
    unweighted = ModalCompliance(mc.vectors * np.sqrt(b.cell_weights())[:, None], mc.values)
    worst_unweighted = 0.0
    for m in range(phi.shape[1]):
        expected = phi @ op.H[:, m]
        u = mc.displacement(phi[:, m])
        assert np.linalg.norm(u - expected) < 0.03 * np.linalg.norm(expected), m
        assert np.allclose(bore.apply(phi[:, m]), u, rtol=1e-10, atol=1e-12 * np.abs(u).max())
        miss = np.linalg.norm(unweighted.displacement(phi[:, m]) - expected) / np.linalg.norm(expected)
        worst_unweighted = max(worst_unweighted, miss)
    if grading != 1.0:
        assert worst_unweighted > 0.1
    # reciprocity in the work of the cell forces: f_a . u_b = f_b . u_a with f = area p
    rng = np.random.default_rng(0)
    pa, pb = rng.normal(size=(2, theta.size))
    area = b.cell_weights()
    assert float((area * pa) @ mc.displacement(pb)) == pytest.approx(float((area * pb) @ mc.displacement(pa)),
                                                                      rel=1e-10)


def test_a_compliance_built_on_other_cells_is_refused():
    op = _operator()
    bore = on_grid(op, (48, 24))
    mc = ModalCompliance.separable(*bore.factors, bore.values)
    with pytest.raises(InputError, match="other axial cells"):
        Bearing(diameter=D, width=op.width, radial_clearance=C, grid=(48, 24), axial_grading=4.0, compliance=mc)


def test_modal_compliance_on_a_graded_grid_equals_its_dense_operator(oil):
    """The weighted modal coupling (amplitudes, their Newton) against the independent dense path with the same
    operator C = V S V^T W (block iteration): the same forces and thinnest film."""
    op = _operator()
    grid = (48, 12)
    weights = graded_axial_widths(1.0, grid[1], 4.0) * grid[1]
    bore = on_grid(op, grid, axial_weights=weights)
    mc = ModalCompliance.separable(*bore.factors, bore.values, axial_weights=bore.axial_weights)
    kw = dict(diameter=D, width=op.width, radial_clearance=C, grid=grid, axial_grading=4.0)
    state = dict(x=5e-6, y=-0.8 * C, vx=0.0, vy=0.0, omega_journal=OMEGA, tilt=(-3e-4, 0.0))
    modal = FilmSolver(Bearing(**kw, compliance=mc), oil).evaluate(**state, tangent=False)
    dense = FilmSolver(Bearing(**kw, compliance=mc.dense()), oil).evaluate(**state, tangent=False)
    assert np.allclose(modal.force, dense.force, rtol=1e-6, atol=1e-6 * np.abs(dense.force).max())
    assert modal.min_film_thickness == pytest.approx(dense.min_film_thickness, rel=1e-6)


def test_weighted_identity_basis_equals_winkler_compliance_in_contact(oil):
    """On graded cells, V = W^(-1/2) with all values c is C = V S V^T W = c I: the Winkler housing compliance
    of the per-cell scalar Newton (an independent code path). With asperity contact its modal loads V^T W (p + p_b)
    carry the cells' area weights in the contact term too: forces, film and every tangent agree."""
    grid = (36, 10)
    kw = dict(diameter=D, width=0.030, radial_clearance=C, grid=grid, axial_grading=4.0,
              grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.5e6, roughness=0.566e-6,
              asperity_k=float(greenwood_tripp_K(0.04, 1e-3)[0]),
              composite_modulus=float(composite_modulus(210e9, 0.3, 70e9, 0.33)))
    c = 4.4e-14
    weights = Bearing(**kw).cell_weights()
    modal = ModalCompliance(np.diag(weights ** -0.5), np.full(weights.size, c), weights=weights)
    state = dict(x=8e-6, y=-50e-6, vx=0.01, vy=-0.004, omega_journal=OMEGA, tilt=(1e-4, -2e-4),
                 tilt_rate=(0.02, 0.01))     # 7.5 um beyond the clearance: the asperities carry load
    out = []
    for b in (Bearing(**kw, housing_compliance=c), Bearing(**kw, compliance=modal)):
        s = FilmSolver(b, oil)
        s.evaluate(**state)
        s.commit()
        out.append(s.evaluate(**state, dt=1e-4, fields=True, friction_tangent=True))
    w, m = out
    assert w.asperity_load > 100.0
    assert_same_film(m, w, C)


@pytest.mark.parametrize("with_block", [False, True])
def test_graded_grid_tangent_matches_finite_differences(oil, with_block):
    """Stiffness, damping, friction row and spin column on graded cells, without and with an axially varying
    block compliance (the weighted modes), against central differences of converged transient solves (steps as
    tests/unit/test_ehd_modal_compliance.py; the spin step 3e-2 rad/s: at 1e-2 the amplitude iteration's
    tolerance shows, 1.4e-6 on uniform and graded cells alike, at 3e-2 and 1e-1 both agree within 5e-10)."""
    grid = (36, 10)
    kw = dict(diameter=D, width=0.030, radial_clearance=C, grid=grid, axial_grading=4.0,
              grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.5e6)
    if with_block:
        bore = on_grid(_operator(), grid, axial_weights=graded_axial_widths(1.0, grid[1], 4.0) * grid[1])
        kw["compliance"] = ModalCompliance.separable(*bore.factors, bore.values, axial_weights=bore.axial_weights)
    state = dict(x=8e-6, y=-38e-6, vx=0.01, vy=-0.004, omega_journal=OMEGA, tilt=(1e-4, -2e-4),
                 tilt_rate=(0.02, 0.01))
    s = FilmSolver(Bearing(**kw), oil)
    s.evaluate(**state)
    s.commit()
    ref = s.evaluate(**state, dt=1e-4, friction_tangent=True)
    steps = {"x": 3e-10, "y": 3e-10, "tilt0": 3e-8, "tilt1": 3e-8, "vx": 1e-7, "vy": 1e-7, "rate0": 1e-5,
             "rate1": 1e-5, "omega_journal": 3e-2}
    assert_tangent_matches(ref, central_differences(s, dict(state, dt=1e-4), steps), 1e-6)
