"""Bearing geometry: features on the grid, lining compliance, bore profile."""

import math

import numpy as np
import pytest

from crankehd.errors import InputError
from crankehd.ehd import DEFAULT_GRID, Bearing, Groove, Lubricant, OilHole, steady_state

D, L, C = 0.080, 0.030, 42.5e-6


def test_defaults_and_groove_wraps_through_zero():
    b = Bearing(diameter=D, width=L, radial_clearance=C)
    assert b.grid == DEFAULT_GRID and b.lining_compliance == 0.0 and not b.feed_mask().any()
    g = Bearing(diameter=D, width=L, radial_clearance=C, grid=(72, 12), grooves=(Groove(270.0, 90.0, 0.005),))
    m = g.feed_mask()
    a = np.degrees(g.cell_angles())
    rows = m.any(axis=1)
    assert np.all(rows == ((a >= 270) | (a <= 90)))              # the upper half shell, through 0 deg
    z = g.cell_z()
    assert np.all(m.any(axis=0) == (np.abs(z) <= 0.0025))        # 4 of 12 cells of 2.5 mm
    h = Bearing(diameter=D, width=L, radial_clearance=C, grid=(72, 12), oil_holes=(OilHole(180.0, 0.006),))
    mh = h.feed_mask()
    ii, jj = np.nonzero(mh)
    arc = g.radius * (np.radians(a[ii]) - math.pi)
    assert np.all(arc ** 2 + z[jj] ** 2 <= 0.003 ** 2) and mh.sum() >= 4


def test_lining_compliance_formula():
    """Constrained (oedometric) modulus of a thin layer on a rigid backing: u/p = t (1+nu)(1-2nu)/((1-nu) E)."""
    b = Bearing(diameter=D, width=L, radial_clearance=C, lining_thickness=0.4e-3, lining_modulus=70e9,
                lining_poisson=0.33)
    e_oed = 70e9 * (1 - 0.33) / ((1 + 0.33) * (1 - 2 * 0.33))
    assert b.lining_compliance == pytest.approx(0.4e-3 / e_oed, rel=1e-12)
    with pytest.raises(InputError, match="lining"):
        Bearing(diameter=D, width=L, radial_clearance=C, lining_thickness=0.4e-3)


def test_uniform_bore_profile_equals_larger_clearance():
    """A uniform radial deviation d is the same bearing as clearance c + d (at the same eccentricity in m)."""
    oil = Lubricant(viscosity=9.6e-3, density=850.0)
    d = 5e-6
    b1 = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), bore_profile=np.full(60, d))
    b2 = Bearing(diameter=D, width=L, radial_clearance=C + d, grid=(60, 12))
    r1 = steady_state(b1, oil, 0.8, 1600)
    r2 = steady_state(b2, oil, 0.8 * C / (C + d), 1600)
    assert r1.load == pytest.approx(r2.load, rel=1e-9)
    with pytest.raises(InputError, match="bore_profile"):
        Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), bore_profile=np.zeros(7))


def test_soft_lining_lowers_peak_pressure():
    """EHD: at the same journal position a compliant lining opens the gap where the pressure is high."""
    oil = Lubricant(viscosity=9.6e-3, density=850.0)
    rigid = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12))
    soft = Bearing(diameter=D, width=L, radial_clearance=C, grid=(60, 12), lining_thickness=1e-3,
                   lining_modulus=20e9)
    a = steady_state(rigid, oil, 0.95, 1600, fields=True)
    b = steady_state(soft, oil, 0.95, 1600, fields=True)
    # inside the film (the cell centres); at the edges the pressure is ambient and the lining does not move
    assert b.max_pressure < a.max_pressure
    assert b.evaluation.fields["h"].min() > a.evaluation.fields["h"].min()
    assert b.min_film_thickness == pytest.approx(a.min_film_thickness, rel=1e-12)
    # the deformation is u = compliance * p at the pressure peak
    ev = steady_state(soft, oil, 0.95, 1600, fields=True).evaluation
    f = ev.fields
    k = np.unravel_index(np.argmax(f["p"]), f["p"].shape)
    rigid_gap = C + (b.position[0] * math.sin(soft.cell_angles()[k[0]])
                     - b.position[1] * math.cos(soft.cell_angles()[k[0]]))
    assert f["h"][k] - rigid_gap == pytest.approx(soft.lining_compliance * f["p"][k], rel=1e-9)


def test_housing_compliance_adds_to_the_lining_in_the_film():
    """The housing's Winkler compliance adds to the lining's: u = (C_lining + C_housing)(p + p_b) in every cell
    (closed form of the column model), and a housing of the lining's compliance is the same bearing as a lining of
    twice its thickness (u/p of the constrained layer is linear in t)."""
    oil = Lubricant(viscosity=9.6e-3, density=850.0)
    lined = dict(diameter=D, width=L, radial_clearance=C, grid=(60, 12), lining_thickness=0.3e-3,
                 lining_modulus=70e9, lining_poisson=0.33)
    c_lining = Bearing(**lined).lining_compliance
    housed = Bearing(**lined, housing_compliance=c_lining)
    assert housed.surface_compliance == pytest.approx(2.0 * c_lining, rel=1e-15)
    thick = Bearing(**{**lined, "lining_thickness": 0.6e-3})
    a = steady_state(housed, oil, 0.95, 1600, fields=True)
    b = steady_state(thick, oil, 0.95, 1600)
    assert a.load == pytest.approx(b.load, rel=1e-9) and a.max_pressure == pytest.approx(b.max_pressure, rel=1e-9)
    f = a.evaluation.fields
    ang = housed.cell_angles()[:, None]
    rigid_gap = C + a.position[0] * np.sin(ang) - a.position[1] * np.cos(ang)
    u = f["h"] - rigid_gap
    np.testing.assert_allclose(u, housed.surface_compliance * (f["p"] + f["asperity_pressure"]), rtol=1e-9,
                               atol=1e-9 * float(np.max(np.abs(u))))
    # a softer housing lowers the peak film pressure of the same journal position
    soft = steady_state(Bearing(**lined, housing_compliance=15 * c_lining), oil, 0.95, 1600)
    assert soft.max_pressure < a.max_pressure
    with pytest.raises(InputError, match="housing_compliance"):
        Bearing(**lined, housing_compliance=-1e-14)
