"""Limiting shear stress of the oil in the friction post-processing.

Sources: Bair & Winer (1979) ASME J. Lubr. Technol. 101:258 (the limiting shear stress tau_L = tau_L0 + gamma_L p
of mineral oils); Bair (2007) High pressure rheology for quantitative elastohydrodynamics (gamma_L 0.03-0.1);
Petroff (1883) (centred bearing: tau = eta omega R / c, torque = 2 pi eta omega R^3 L / c). The capped stress is
tau = tau_N / (1 + (|tau_N|/tau_L)^n)^(1/n) (module docstring of crankehd.ehd.lubricant). The references below are
computed with NumPy from the solver's own pressure / fill-fraction / gap fields: they check the capping and its
integration, not the Reynolds solution (which has its own tests).
"""

import dataclasses
import math

import numpy as np
import pytest

from crankehd.ehd import Bearing, FilmSolver, Groove, Lubricant, steady_state
from crankehd.ehd.closed_form import petroff_friction_torque
from crankehd.errors import InputError
from crankehd.ehd._kernels import postprocess

ETA, RPM, D, L, C = 9.6e-3, 1600.0, 0.080, 0.030, 42.5e-6
R, OMEGA = D / 2, 1600.0 * 2 * math.pi / 60
PETROFF_STRESS = ETA * OMEGA * R / C   # Pa, 1.51e3


def cap(tau_n, limit, n):
    """The smooth cap written directly (NumPy, no overflow guard needed for the ratios used here)."""
    return tau_n / (1.0 + (np.abs(tau_n) / limit) ** n) ** (1.0 / n)


def newtonian_wall_stress(f, oil, nt, radius, du):
    """Cell-mean Newtonian stress on the journal of a smooth bearing from the fields (postprocess.post_process form):
    -theta eta(p) du / h - h/2 dp/ds, central periodic difference, ds = 2 pi R / nt."""
    p, th, h = f["p"], f["theta"], f["h"]
    ds = 2 * math.pi * radius / nt
    dpds = (np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)) / (2 * ds)
    return -th * np.asarray(oil.eta(p)) * du / h - 0.5 * h * dpds


def test_fields_validated_with_named_errors():
    with pytest.raises(InputError, match=r"limiting_shear_stress_0 = -1 Pa .*\(0, 1e\+09\]"):
        Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0=-1.0)
    with pytest.raises(InputError, match=r"limiting_shear_pressure_coefficient = 2 .*\[0, 1\]"):
        Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0=2e6, limiting_shear_pressure_coefficient=2.0)
    with pytest.raises(InputError, match="limiting_shear_pressure_coefficient = 0.08 needs limiting_shear_stress_0"):
        Lubricant(viscosity=ETA, density=850.0, limiting_shear_pressure_coefficient=0.08)
    with pytest.raises(InputError, match=r"limiting_shear_exponent = 0.5 .*\[1, 50\]"):
        Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0=2e6, limiting_shear_exponent=0.5)
    with pytest.raises(InputError, match="limiting_shear_stress_0 = 'x' is not a number"):
        Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0="x")
    oil = Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0=2e6, limiting_shear_pressure_coefficient=0.08)
    # tau_L = tau_L0 + gamma_L max(p, 0)
    assert np.array_equal(oil.limiting_shear_stress(np.array([-1e6, 0.0, 1e8])), [2e6, 2e6, 2e6 + 0.08e8])
    assert Lubricant(viscosity=ETA, density=850.0).limiting_shear_stress(1e9) == math.inf
    # a temperature change keeps the limit (declared: tau_L0, gamma_L independent of T)
    hot = Lubricant.study_oil(ETA, 850.0, limiting_shear_stress_0=2e6).with_temperature(393.15)
    assert hot.limiting_shear_stress_0 == 2e6


def test_cap_kernel_limits():
    # small stress: Newtonian to (tau/tau_L)^n / n; large: tau_L sign(tau) to (tau_L/tau)^n / n; never overflows
    for n in (1.0, 2.0, 3.0):
        assert postprocess.limited_shear(1.0, 1e6, n) == pytest.approx(1.0, rel=1e-6 ** n)
        assert postprocess.limited_shear(-1e13, 1.0, n) == pytest.approx(-1.0, rel=1e-12)
        assert postprocess.limited_shear(3.0, 1.0, n) == pytest.approx(3.0 / (1 + 3.0 ** n) ** (1 / n), rel=1e-15)
        assert postprocess.limited_shear(0.5, 1.0, n) == pytest.approx(0.5 / (1 + 0.5 ** n) ** (1 / n), rel=1e-15)
    assert postprocess.limited_shear(1e300, 1e-300, 2.0) == 1e-300
    assert postprocess.limited_shear(5.0, 0.0, 2.0) == 0.0   # no oil in the cell: no fluid shear


def _grooved_bearing():
    return Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), grooves=(Groove(270.0, 90.0, 0.004),),
                   supply_pressure=0.5e6)


def test_off_is_bitwise_newtonian():
    """(a) Off (default None) = the previous arithmetic: every output bitwise equal to the post-processing called
    without the new arguments; and the Newtonian journal torque equals its NumPy reconstruction from the fields."""
    b = _grooved_bearing()
    oil = Lubricant.study_oil(ETA, 850.0)
    assert oil.limiting_shear_stress_0 is None
    s = FilmSolver(b, oil)
    out = s.evaluate(8e-6, -30e-6, 0.003, -0.002, OMEGA, dt=1e-4, omega_shell=20.0, tangent=False, fields=True)
    film = s._film   # its node fields F hold the evaluated state
    p = out.fields["p"].ravel()
    th = out.fields["theta"].ravel()
    fixed = np.zeros(p.size, dtype=bool)
    hr = film.F[0].copy()   # (smooth and rigid: the gap is the film, only the edge extremes read it)
    old = postprocess.post_process(p, th, film.F, film.nz, film.nt, film.ds, film.dz, film.radius, film.angle, film.zc,
                         R * OMEGA, R * 20.0, b.roughness, b.boundary_friction, fixed, b.cavitation_pressure, hr,
                         film.sfw)
    new = postprocess.post_process(p, th, film.F, film.nz, film.nt, film.ds, film.dz, film.radius, film.angle, film.zc,
                         R * OMEGA, R * 20.0, b.roughness, b.boundary_friction, fixed, b.cavitation_pressure, hr,
                         film.sfw, film.tau_l0, film.gamma_l, film.n_l)
    assert np.array_equal(old, new)
    assert out.friction_torque_fluid == old[4] and out.friction_torque_shell_fluid == old[6]
    tau = newtonian_wall_stress(out.fields, oil, 60, R, R * (OMEGA - 20.0))
    ref = np.sum(R * tau) * (2 * math.pi * R / 60) * (L / 12)
    assert out.friction_torque_fluid == pytest.approx(ref, rel=1e-12)


def test_centred_bearing_far_below_limit_is_petroff():
    """(b) Low pressure, tau_L >> tau_N (tau_L0 = 1e4 x the Petroff stress): journal torque = Petroff to 1e-9
    (the cap changes it by (tau_N/tau_L)^2 / 2 = 5e-9 ... with n = 3 by 3e-13)."""
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12))
    petroff = petroff_friction_torque(ETA, OMEGA, R, L, C)
    newt = steady_state(b, Lubricant(viscosity=ETA, density=850.0), 0.0, RPM)
    lim = steady_state(b, Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0=1e4 * PETROFF_STRESS,
                                    limiting_shear_pressure_coefficient=0.08, limiting_shear_exponent=3.0), 0.0, RPM)
    assert abs(newt.friction_torque / petroff - 1) < 1e-12
    assert abs(lim.friction_torque / petroff - 1) < 1e-9
    assert abs(lim.friction_torque_full_film / petroff - 1) < 1e-9


@pytest.mark.parametrize("tau_l0, exponent, tol", [(1e-6 * PETROFF_STRESS, 2.0, 1e-9),   # far above: = tau_L
                                                    (0.5 * PETROFF_STRESS, 2.0, 1e-12)])  # transition: the formula
def test_centred_bearing_at_uniform_high_pressure(tau_l0, exponent, tol):
    """(c) Centred journal, edges and feed line at 100 MPa: the film pressure is uniform (no wedge), every cell
    carries tau_L(p) = tau_L0 + gamma_L p. Far above the limit the torque is the integral of tau_L(p) R over the
    journal area (to (tau_L/tau_N)^2/2 = 5e-13); in the transition it is the integral of the capped Petroff stress
    (closed form above)."""
    b = Bearing(diameter=D, width=L, radial_clearance=C, grid=(48, 8), ambient_pressure=1e8)
    gamma = 1e-3 * tau_l0 / 1e8     # the pressure term is 0.1 % of tau_L: visible, and exactly integrated
    oil = Lubricant(viscosity=ETA, density=850.0, limiting_shear_stress_0=tau_l0,
                    limiting_shear_pressure_coefficient=gamma, limiting_shear_exponent=exponent)
    r = steady_state(b, oil, 0.0, RPM)
    ev = FilmSolver(b, oil).evaluate(0.0, 0.0, 0.0, 0.0, OMEGA, fields=True)
    f = ev.fields
    assert np.allclose(f["p"], 1e8, rtol=1e-9, atol=0) and np.all(f["theta"] == 1.0)
    tau_l = oil.limiting_shear_stress(f["p"])
    area = (2 * math.pi * R / 48) * (L / 8)
    if tau_l0 < PETROFF_STRESS * 1e-2:
        ref = np.sum(tau_l * R) * area
    else:
        ref = np.sum(cap(ETA * OMEGA * R / f["h"], tau_l, exponent) * R) * area
    assert abs(r.friction_torque / ref - 1) < tol
    assert abs(-ev.friction_torque_fluid / ref - 1) < tol
    assert abs(ev.friction_torque_shell_fluid / ref - 1) < tol


def test_loaded_piezoviscous_film_capped_cell_by_cell():
    """(c) Loaded grooved bearing, piezoviscous oil (peak 11 MPa), shell turning: the journal torque equals the
    NumPy integral of cap(tau_N, theta tau_L(p)) R dA, tau_N rebuilt from the fields (Couette theta-weighted +
    Poiseuille), with a limit that caps part of the film (and with tau_L tiny: tau = theta tau_L sign(tau_N))."""
    b = _grooved_bearing()
    base = Lubricant.study_oil(ETA, 850.0)
    omega_s = -30.0
    for tau_l0, gamma in ((3e3, 2e-4), (1e-3, 1e-12)):
        oil = dataclasses.replace(base, limiting_shear_stress_0=tau_l0, limiting_shear_pressure_coefficient=gamma)
        ev = FilmSolver(b, oil).evaluate(5e-6, -36e-6, 0.0, 0.0, OMEGA, omega_shell=omega_s, fields=True)
        f = ev.fields
        assert ev.max_pressure > 1e7
        tau_n = newtonian_wall_stress(f, oil, 60, R, R * (OMEGA - omega_s))
        limit = f["theta"] * oil.limiting_shear_stress(f["p"])
        area = (2 * math.pi * R / 60) * (L / 12)
        ref = np.sum(R * cap(tau_n, np.where(limit > 0, limit, np.inf), 2.0) * (limit > 0)) * area
        capped = np.mean(np.abs(tau_n) > limit)
        assert 0.05 < capped
        assert abs(ev.friction_torque_fluid / ref - 1) < 1e-9
        bound = np.sum(R * limit) * area
        assert abs(ev.friction_torque_fluid) <= bound * (1 + 1e-12)


def test_deep_penetration_torque_is_bounded():
    """(d) The engine bearing (its lining on a rigid housing) pushed 1.2 c into its shell (36x9, c = 32.5 um, shell
    turning): viscosity ~ 1e10
    Pa s at ~ 2.8 GPa made the Newtonian torque 6e10 N m. With tau_L0 = 2 MPa, gamma_L = 0.08 the torque is finite
    and |T| <= (tau_L0 + gamma_L p_max) R A + |asperity torque|."""
    from crankehd.engine import engine_bearings
    from crankehd.config import load_engine

    bearings, engine_oil = engine_bearings(load_engine(), grid=(36, 9), radial_clearance=32.5e-6)
    b0 = dataclasses.replace(bearings[0], housing_compliance=0.0)   # the housing's compliance would relieve it
    oil = dataclasses.replace(engine_oil, limiting_shear_stress_0=None, limiting_shear_pressure_coefficient=0.0)
    lim = dataclasses.replace(oil, limiting_shear_stress_0=2e6, limiting_shear_pressure_coefficient=0.08)
    state = (0.0, -1.2 * 32.5e-6, 0.0, 0.0, 83.78)
    newt = FilmSolver(b0, oil).evaluate(*state, dt=1e-4, omega_shell=125.67)
    ev = FilmSolver(b0, lim).evaluate(*state, dt=1e-4, omega_shell=125.67)
    assert abs(newt.friction_torque) > 1e8          # the defect this guards against
    radius = b0.diameter / 2
    bound = (2e6 + 0.08 * ev.max_pressure) * radius * (math.pi * b0.diameter * b0.width)
    for torque, asperity in ((ev.friction_torque, ev.friction_torque_asperity),
                             (ev.friction_torque_shell, ev.friction_torque_shell_asperity)):
        assert math.isfinite(torque)
        assert abs(torque) <= bound + abs(asperity)
    # the pressure field and the forces are those of the Newtonian film (friction post-processing only)
    assert np.array_equal(ev.force, newt.force) and ev.max_pressure == newt.max_pressure
