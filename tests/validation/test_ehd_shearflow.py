"""Patir-Cheng shear flow factor in the Reynolds flux and shear stress factor phi_fs in the friction.

Sources: Patir & Cheng (1978) ASME J. Lubr. Technol. 100:12-17 (average flow
``q_x = -phi_x h^3/(12 eta) dp/dx + (U1 + U2)/2 h_T + (U1 - U2)/2 sigma phi_s``, combined
``phi_s = Vr1 phi_s(H, g1) - Vr2 phi_s(H, g2)``, Vr_i = sigma_i^2/sigma^2); Patir & Cheng (1979) ASME J. Lubr.
Technol. 101:220-230 (shear stress factors: ``phi_fs = 11.1 H^2.31 exp(-2.38 H + 0.11 H^2)``, combined likewise,
Couette stress ``eta (U1 - U2)/h (phi_f -+ phi_fs)``); Petroff (1883) for the centred bearing's torque.
Surface 1 is the journal, surface 2 the shell.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from crankehd.errors import InputError
from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant, SolverOptions, steady_state
from crankehd.ehd import closed_form as cf
from crankehd.ehd.roughness import pressure_flow_factor, shear_flow_factor, shear_stress_factors
from crankehd.ehd._newton import FilmNewton
from crankehd.ehd._kernels import nodes, reynolds

ETA, RHO = 9.6e-3, 850.0
D, L, C = 0.080, 0.030, 42.5e-6
R = D / 2
RPM = 1600.0
OMEGA = RPM * 2 * math.pi / 60


@pytest.fixture(scope="module")
def oil():
    return Lubricant(viscosity=ETA, density=RHO)


def _bearing(s_journal, s_shell, **kw):
    base = dict(diameter=D, width=L, radial_clearance=C, grid=(60, 8))
    base.update(kw)
    return Bearing(journal_roughness=s_journal, shell_roughness=s_shell, **base)


# ---------------------------------------------------------------------------------------------------- input
def test_surface_roughness_input():
    b = _bearing(0.3e-6, 0.4e-6)
    assert b.roughness == pytest.approx(0.5e-6, rel=1e-15)
    assert b.roughness_shares == pytest.approx((0.36, 0.64), rel=1e-14)
    assert b.shear_flow_weight == pytest.approx(-0.28, rel=1e-13)
    # the composite alone means equal roughness; equal surface values give exactly zero weight
    assert Bearing(diameter=D, width=L, radial_clearance=C, roughness=0.5e-6).roughness_shares == (0.5, 0.5)
    assert _bearing(0.4e-6, 0.4e-6).shear_flow_weight == 0.0
    assert Bearing(diameter=D, width=L, radial_clearance=C).shear_flow_weight == 0.0
    # a consistent explicit composite is accepted (dataclasses.replace passes it back)
    moved = dataclasses.replace(b, width=0.02)
    assert (moved.journal_roughness, moved.shell_roughness, moved.roughness) == (0.3e-6, 0.4e-6, b.roughness)
    with pytest.raises(InputError, match="shell_roughness"):
        Bearing(diameter=D, width=L, radial_clearance=C, journal_roughness=0.3e-6)
    with pytest.raises(InputError, match="contradicts"):
        Bearing(diameter=D, width=L, radial_clearance=C, roughness=1e-6, journal_roughness=0.3e-6,
                shell_roughness=0.4e-6)
    with pytest.raises(InputError, match="journal_roughness = -1e-07"):
        _bearing(-1e-7, 0.4e-6)
    with pytest.raises(InputError, match="shell_roughness"):
        _bearing(0.4e-6, 30e-6)     # above half the clearance


# ------------------------------------------------------------------------------------ (a) equal roughness
def test_equal_surface_roughness_equals_the_composite(oil):
    """Two equally rough surfaces (Vr1 = Vr2 = 1/2): the shear flow and phi_fs vanish, so the results are those
    of the composite roughness alone, to the last bit (the reference engine: 0.4/0.4 um)."""
    kw = dict(grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.5e6, asperity_k=1e-3,
              composite_modulus=1.2e11, lining_thickness=0.5e-3, lining_modulus=70e9)
    pair = _bearing(0.4e-6, 0.4e-6, **kw)
    comp = Bearing(diameter=D, width=L, radial_clearance=C, roughness=pair.roughness, **kw)
    state = dict(x=6e-6, y=-41e-6, vx=0.01, vy=-0.004, omega_journal=OMEGA, omega_shell=20.0, tilt=(1e-4, -2e-4))
    out = []
    for b in (pair, comp):
        s = FilmSolver(b, oil)
        s.evaluate(**state)
        s.commit()
        r = s.evaluate(**state, dt=1e-4, fields=True)
        out.append(np.r_[r.force, r.moment, r.friction_torque, r.friction_torque_shell, r.side_flow,
                         r.stiffness.ravel(), r.damping.ravel(), r.fields["p"].ravel(), r.fields["theta"].ravel()])
    assert np.array_equal(out[0], out[1])


# ------------------------------------------------------------------------------- (b) flux, closed forms
def _face_throughput(b, oil, omega_j, omega_s, H):
    """The solver's circumferential mass flux through one face of a uniform film h = H sigma at zero pressure,
    divided by rho dz (m^2/s): the assembled residual of the cell downstream of an empty (theta = 0) column."""
    film = FilmNewton(b, oil)
    n, nz = film.n, film.nz
    ctx = film.context(np.zeros(4), np.zeros(4), omega_j, omega_s, 0.0, np.zeros(n), np.zeros(n),
                       cavitation=True)
    hr = np.full(n, H * b.roughness)
    p = np.zeros(n)
    th = np.ones(n)
    i_empty = 10
    th[i_empty * nz:(i_empty + 1) * nz] = 0.0
    assert nodes.node_fields(p, hr, np.zeros(n), np.zeros(n), 0.0, 0.0, b.roughness, b.roughness_gamma, 0.0, 0.0,
                         film.lub_params, film.cell_lub, film.F, film.sfw)
    reynolds.assemble(p, th, film.F, nodes.D_P, True, film.nb, film.pos, nz, film.ds, film.dz, ctx["um"], 0.0,
               np.zeros(n), b.ambient_pressure, False, film.R, film.J, film.Jt, ctx["ud"])
    downstream = (i_empty + 1) * nz
    q = film.R[downstream:downstream + nz] / (RHO * film.dz)
    assert np.ptp(q) <= 1e-12 * abs(q[0])
    return q[0]


@pytest.mark.parametrize("omega_s", [0.0, 0.3 * OMEGA])
def test_shear_flow_throughput_and_mirror(oil, omega_s):
    """Uniform film H = 3 at zero pressure: the throughput per unit width is (U1 + U2)/2 h_T + (U1 - U2)/2 sigma
    (Vr1 - Vr2) phi_s(H) (Patir & Cheng 1978); the extra flow follows the rougher surface's motion, and swapping
    which surface is rough flips its sign (mirror)."""
    sigma, H = 4e-6, 3.0
    phi_s_pc = 1.899 * H ** 0.98 * math.exp(-0.92 * H + 0.05 * H * H)   # Patir & Cheng 1979 Table 2, gamma = 1
    u1, u2 = OMEGA * R, omega_s * R
    equal = _face_throughput(_bearing(sigma / math.sqrt(2), sigma / math.sqrt(2)), oil, OMEGA, omega_s, H)
    journal = _face_throughput(_bearing(sigma, 0.0), oil, OMEGA, omega_s, H)      # rough journal, smooth shell
    shell = _face_throughput(_bearing(0.0, sigma), oil, OMEGA, omega_s, H)        # smooth journal, rough shell
    h_T = nodes.avg_gap(H * sigma, sigma)[0]
    assert equal == pytest.approx(0.5 * (u1 + u2) * h_T, rel=1e-13)
    extra = 0.5 * (u1 - u2) * sigma * phi_s_pc
    assert journal - equal == pytest.approx(extra, rel=1e-9)
    assert shell - equal == pytest.approx(-extra, rel=1e-9)
    assert extra > 0.0       # the journal turns faster than the shell: a rough journal carries more oil


def _long_bearing_force_by_quadrature(b, pos, omega):
    """Full-Sommerfeld long bearing (no axial flow) with the average flow model, by quadrature of the 1-D
    equation: q = -g/R dp/da + U/2 h_T + U/2 sigma phi_s = Q (const), g = phi_x h_T^3 / (12 eta), periodic p,
    so Q = int(F/g) / int(1/g), F = U/2 (h_T + sigma phi_s). Returns the film force on the journal (N)."""
    a = np.linspace(0.0, 2 * np.pi, 40001)
    h = C + pos[0] * np.sin(a) - pos[1] * np.cos(a)
    sig = b.roughness
    hT = np.array([nodes.avg_gap(v, sig)[0] for v in h])
    phx = np.array([pressure_flow_factor(v / sig, 1.0)[0] for v in h])
    phs = np.array([shear_flow_factor(v / sig, 1.0)[0] for v in h])
    U = omega * R
    g = phx * hT ** 3 / (12 * ETA)
    F = 0.5 * U * hT + 0.5 * U * sig * b.shear_flow_weight * phs
    Q = np.trapezoid(F / g, a) / np.trapezoid(1.0 / g, a)
    p = R * cumulative_trapezoid((F - Q) / g, a, initial=0.0)
    return np.array([np.trapezoid(p * np.sin(a), a), -np.trapezoid(p * np.cos(a), a)]) * R * b.width


def test_long_bearing_shear_flow_force_against_quadrature(oil):
    """The shear flow's contribution to the film force of an eccentric long bearing (eps 0.8, sigma 4 um: H 2.1
    to 19) against the quadrature of the 1-D average Reynolds equation; and the mirror: a rough shell instead of
    a rough journal gives the opposite contribution (the full film is linear in it)."""
    sigma = 4e-6
    forces = {}
    for name, (s1, s2) in {"equal": (sigma / math.sqrt(2), sigma / math.sqrt(2)), "journal": (sigma, 0.0),
                           "shell": (0.0, sigma)}.items():
        b = _bearing(s1, s2, grid=(720, 2))
        r = steady_state(b, oil, 0.8, RPM, long_bearing=True, cavitation=False)
        forces[name] = (r.evaluation.force, _long_bearing_force_by_quadrature(b, r.position, OMEGA))
    d_solver = forces["journal"][0] - forces["equal"][0]
    d_quad = forces["journal"][1] - forces["equal"][1]
    assert np.linalg.norm(forces["equal"][0] - forces["equal"][1]) < 2e-4 * np.linalg.norm(forces["equal"][1])
    assert np.linalg.norm(d_quad) > 0.02 * np.linalg.norm(forces["equal"][1])      # the effect is not small
    assert np.linalg.norm(d_solver - d_quad) < 5e-4 * np.linalg.norm(d_quad)   # measured 1.1e-4, order 2
    d_shell = forces["shell"][0] - forces["equal"][0]
    assert np.linalg.norm(d_shell + d_solver) < 1e-8 * np.linalg.norm(d_solver)


# ----------------------------------------------------------------------------------------- (c) friction
@pytest.mark.parametrize("s_journal,s_shell", [(10.625e-6, 0.0), (0.0, 10.625e-6), (6e-6, 8.769e-6)])
def test_centred_bearing_friction_with_phi_fs(oil, s_journal, s_shell):
    """Centred bearing (uniform h = c, p = 0, full film): journal torque = Petroff x (phi_f - phi_fs) and shell
    torque = Petroff x (phi_f + phi_fs), phi_fs = (Vr1 - Vr2) 11.1 H^2.31 exp(-2.38 H + 0.11 H^2) (Patir &
    Cheng 1979) at H = c/sigma (4 for the single rough surfaces)."""
    b = _bearing(s_journal, s_shell)
    H = C / b.roughness
    vr1, vr2 = b.roughness_shares
    phi_fs = (vr1 - vr2) * 11.1 * H ** 2.31 * math.exp(-2.38 * H + 0.11 * H * H)
    phi_f = shear_stress_factors(H)[0]
    petroff = cf.petroff_friction_torque(ETA, OMEGA, R, L, C)
    r = steady_state(b, oil, 0.0, RPM)
    ev = r.evaluation
    assert abs(r.friction_torque / (petroff * (phi_f - phi_fs)) - 1) < 1e-12
    assert abs(ev.friction_torque_shell / (petroff * (phi_f + phi_fs)) - 1) < 1e-12
    assert abs(ev.side_flow) < 1e-15 and ev.max_pressure < 1e-6



@pytest.mark.parametrize("scheme, order", [("euler", 1), ("bdf2", 2)])
def test_mass_conservation_with_shear_flow(oil, scheme, order):
    """The shear-flow flux is conservative. Steady (rough journal 3 um in a 0.5 um shell, both turning, e = 0.8 c,
    H down to 2.8): groove inflow = side leakage to round-off. Transient (circular orbit): over one cycle, oil fed
    minus oil leaked equals the change of oil held in the film up to the time discretisation error of the
    accumulation term, of the history scheme's order in dt (halving dt divides it by 2 with implicit Euler, by 4
    with BDF2; a leaking flux would leave a dt-independent error)."""
    w = 2000 * 2 * math.pi / 60
    b = _bearing(3e-6, 0.5e-6, grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),), supply_pressure=0.3e6)
    r = FilmSolver(b, oil).evaluate(0.0, -0.8 * C, 0.0, 0.0, w, omega_shell=-0.2 * w)
    assert abs(r.supply_flow / r.side_flow - 1) < 1e-12

    def cycle_imbalance(n):
        s = FilmSolver(b, oil, options=SolverOptions(history_scheme=scheme))
        whirl = 0.5 * w
        period = 2 * math.pi / whirl
        dt = period / n
        e = 0.8 * C

        def step(t):
            r = s.evaluate(e * math.sin(whirl * t), -e * math.cos(whirl * t), e * whirl * math.cos(whirl * t),
                           e * whirl * math.sin(whirl * t), w, dt=dt, tangent=False)
            s.commit()
            return r

        for k in range(1, n + 1):   # spin-up cycle
            step(k * dt)
        m0 = s.oil_mass
        net = fed = 0.0
        for k in range(1, n + 1):
            r = step(period + k * dt)
            net += (r.supply_flow - r.side_flow) * dt * RHO
            fed += abs(r.supply_flow) * dt * RHO
        assert fed > 0
        return abs(net - (s.oil_mass - m0)) / fed

    coarse, fine = cycle_imbalance(120), cycle_imbalance(240)
    assert fine < 1e-3                      # measured 7.6e-4 Euler (1.38e-3 at 120 steps), 8.4e-6 BDF2
    # measured 1.81 Euler (1.90 from 240 to 480 steps), 4.12 BDF2
    assert 0.8 * 2 ** order < coarse / fine < 1.2 * 2 ** order


def test_average_gap_is_continuous_where_its_gaussian_branch_ends():
    # h_T = E[max(h + delta, 0)] (Patir & Cheng 1978; Wu & Zheng 1989) with the residual-gap floor
    # sqrt(h_T^2 + (GAP_FLOOR sigma)^2) of nodes.avg_gap: its closed branch for H > 9 must meet the Gaussian one
    # (value and slope to round-off); it used to drop the floor there, a jump of 6.2e-7 relative.
    sigma = 0.4e-6
    h = 9.0 * sigma
    below = nodes.avg_gap(h * (1 - 1e-15), sigma)
    above = nodes.avg_gap(h * (1 + 1e-15), sigma)
    assert abs(above[0] - below[0]) <= 1e-14 * below[0]
    assert abs(above[1] - below[1]) <= 1e-14
    assert abs(above[0] - math.hypot(h, nodes.GAP_FLOOR * sigma)) <= 1e-14 * h
