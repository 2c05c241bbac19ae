"""The film's extremes at the bearing edges: a tilted rigid journal's thinnest film is at an edge, where the gap
is known in closed form (the rigid-body gap, linear in the axial position)."""

import math

import numpy as np
import pytest

from crankehd.ehd import Bearing, FilmSolver, Lubricant
from crankehd.ehd.contact import asperity_pressure_np, composite_modulus, greenwood_tripp_K

D, C, L = 0.080, 42.5e-6, 0.035
SIGMA = 0.566e-6


def _bearing(grid, rough=False):
    extra = {}
    if rough:
        extra = dict(roughness=SIGMA, asperity_k=float(greenwood_tripp_K(0.04, 1e-3)[0]),
                     composite_modulus=float(composite_modulus(210e9, 0.3, 70e9, 0.33)))
    return Bearing(diameter=D, width=L, radial_clearance=C, grid=grid, **extra)


@pytest.mark.parametrize("n_axial", [4, 24])
def test_the_thinnest_film_of_a_tilted_journal_is_the_closed_form_edge_gap(n_axial):
    """Rigid journal at x = -e (the gap c + x sin(a) + tilt_y z sin(a) is thinnest at a = 90 deg, a cell centre of 90
    cells) tilted about y: h_min = c - e - tilt_y L / 2 at z = -L/2, exact for any axial grid (the gap is linear in
    z). The cell centres alone read it tilt_y dz / 2 thicker."""
    e, tilt = 0.5 * C, 0.2 * C / (L / 2)
    s = FilmSolver(_bearing((90, n_axial)), Lubricant(viscosity=9.6e-3, density=850.0))
    r = s.evaluate(-e, 0.0, 0.0, 0.0, 167.55, tilt=(0.0, tilt), tangent=False)
    expected = C - e - tilt * L / 2
    assert r.min_film_thickness == pytest.approx(expected, rel=1e-9)
    assert r.min_film_z == pytest.approx(-L / 2, rel=1e-12)
    assert math.degrees(r.min_film_angle) == pytest.approx(90.0)
    centres = s.evaluate(-e, 0.0, 0.0, 0.0, 167.55, tilt=(0.0, tilt), tangent=False, fields=True).fields["h"]
    assert centres.min() == pytest.approx(expected + tilt * L / n_axial / 2, rel=1e-9)


def test_the_peak_asperity_pressure_includes_the_edge_film():
    """A rough bearing in contact at the tilted edge: the peak asperity pressure is Greenwood-Tripp's at the closed-form
    edge gap (above every cell centre's)."""
    b = _bearing((90, 12), rough=True)
    e, tilt = 0.9 * C, 0.1 * C / (L / 2) - 1e-3 * C / L
    s = FilmSolver(b, Lubricant(viscosity=9.6e-3, density=850.0))
    r = s.evaluate(-e, 0.0, 0.0, 0.0, 5.0, tilt=(0.0, tilt), tangent=False, fields=True)
    h_edge = r.min_film_thickness
    assert h_edge == pytest.approx(C - e - tilt * L / 2, rel=1e-9)
    assert h_edge / SIGMA < 3.0
    p_edge = float(asperity_pressure_np(h_edge, SIGMA, b.asperity_k, b.composite_modulus)[0])
    assert r.max_asperity_pressure == pytest.approx(p_edge, rel=1e-12)
    assert r.max_asperity_pressure > 1.05 * float(np.max(r.fields["asperity_pressure"]))


def test_the_edge_film_on_a_compliant_shell_solves_the_local_law_at_ambient_pressure():
    """Winkler shell (housing compliance w): at the edge the film pressure is ambient (0), so the edge film is
    h = h_rigid,edge + w p_b(h) with h_rigid,edge = c - e - tilt_y L / 2 in closed form; the cells inside, loaded
    by the film pressure, stand further open."""
    w = 1e-13
    b = _bearing((90, 12), rough=True)
    b = Bearing(**{**{f: getattr(b, f) for f in ("diameter", "width", "radial_clearance", "grid", "roughness",
                                                 "asperity_k", "composite_modulus")}, "housing_compliance": w})
    e, tilt = 0.9 * C, 0.1 * C / (L / 2) - 1e-3 * C / L
    r = FilmSolver(b, Lubricant(viscosity=9.6e-3, density=850.0)).evaluate(-e, 0.0, 0.0, 0.0, 5.0,
                                                                             tilt=(0.0, tilt), tangent=False)
    h = r.min_film_thickness
    p_b = float(asperity_pressure_np(h, SIGMA, b.asperity_k, b.composite_modulus)[0])
    assert p_b > 1e6
    assert h == pytest.approx(C - e - tilt * L / 2 + w * p_b, rel=1e-9)
    assert r.max_asperity_pressure == pytest.approx(p_b, rel=1e-12)
