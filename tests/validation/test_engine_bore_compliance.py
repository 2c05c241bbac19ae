"""The block FE's bore compliance in the engine's main bearings (``bore_compliance="computed"``).

The conventions of the two sides are checked against each other, not against themselves: the film's cell angles
and axial positions (``Bearing.cell_angles`` / ``cell_z``) against the FE side's (``fem.bore_compliance``), the
deformation the film solver puts into its gap against ``BoreCompliance.apply`` of the solver's own converged
pressures, and the sign by physics: a pressure on the lower half of the bore (the cap) pushes the bore
outward there (the gap opens; docs/block.md, the contract in docs/theory.md section 1.1). A short coupled run
with the computed compliance gives other films than with the assumed Winkler housing and edge relief.

Coarse block (walls 25 mm, caps and backs 12 mm, 8 harmonics x Legendre degree 3: the mesh of
tests/validation/test_block_compliance.py), cached like the default block; slow (meshes the block when the cache
is cold).
"""

import dataclasses
import math

import numpy as np
import pytest

from crankehd.config import REFERENCE_ENGINE, load_engine
from crankehd.ehd import FilmSolver
from crankehd.engine import engine_bearings, engine_bore_compliance, engine_lubricant
from crankehd.fem import bore_compliance as bc

pytestmark = pytest.mark.slow

COARSE = {"mesh_size": 0.025, "bore_mesh_size": 0.012, "n_harmonics": 8, "legendre_degree": 3}
GRID = (36, 9)


@pytest.fixture(scope="module")
def engine():
    return load_engine(REFERENCE_ENGINE)


@pytest.fixture(scope="module")
def computed(engine):
    brgs, oil = engine_bearings(engine, grid=GRID, bore_compliance="computed", block_options=COARSE)
    return brgs, oil, engine_bore_compliance(engine, GRID, block_options=COARSE)


def test_computed_bearings_take_the_block_compliance_without_the_assumed_housing(engine, computed):
    """Each bearing's ModalCompliance is its bore's BoreCompliance (same operator on any load), the film's cells
    are the FE's cells, the assumed housing compliance and edge relief are off, the lining stays."""
    brgs, _, bores = computed
    winkler, _ = engine_bearings(engine, grid=GRID)
    assert engine.main_bearings.housing_compliance > 0.0 and winkler[4].bore_profile is not None
    rng = np.random.default_rng(3)
    for i, (b, w) in enumerate(zip(brgs, winkler)):
        bore = bores[f"MB{i + 1}"]
        theta, zeta = bc.cell_centres(GRID, b.width, bore.axial_weights)
        assert np.allclose(np.repeat(b.cell_angles(), GRID[1]), theta, atol=1e-12)
        assert np.allclose(np.tile(b.cell_z(), GRID[0]), 0.5 * b.width * zeta, atol=1e-12)
        p = rng.uniform(0.0, 1e8, GRID[0] * GRID[1])
        u_fem = bore.apply(p)
        assert np.allclose(b.modal_compliance().displacement(p), u_fem, rtol=0, atol=1e-12 * np.abs(u_fem).max())
        # the patterns' product structure: the bearing's separable modes are the FE's vectors
        circ, axial, rotation = bore.factors
        assert b.modal_compliance().factors is not None
        assert np.allclose(np.kron(circ, axial) @ rotation, bore.vectors, rtol=0, atol=1e-12)
        assert b.housing_compliance == 0.0 and b.bore_profile is None
        assert b.lining_compliance == pytest.approx(w.lining_compliance) and b.lining_compliance > 0.0


def test_lower_half_pressure_opens_the_bore_there(computed):
    """10 MPa on the lower half (theta in (pi, 2 pi), the cap) moves the bore outward at the bottom, by more than
    at the top (relative to the ring, the loaded half bulges out)."""
    brgs, _, _ = computed
    for b in brgs:
        theta = np.repeat(b.cell_angles(), GRID[1])
        lower = np.sin(theta) < 0.0
        u = b.modal_compliance().displacement(np.where(lower, 10e6, 0.0)).reshape(GRID)
        bottom = u[np.argmin(np.abs(b.cell_angles() - 1.5 * math.pi))].mean()
        top = u[np.argmin(np.abs(b.cell_angles() - 0.5 * math.pi))].mean()
        assert bottom > 0.0 and bottom > top and bottom > 1e-7


def test_film_gap_holds_the_fe_deformation_of_its_own_pressure(engine, computed):
    """MB3 loaded downward (journal at -0.7 c): the solver's gap minus the rigid gap equals the lining's
    Winkler term plus BoreCompliance.apply of its own converged fluid + asperity pressure, and opens at the
    load."""
    brgs, oil, bores = computed
    b = brgs[2]
    c = b.radial_clearance
    omega = 1600.0 * math.pi / 30.0
    solver = FilmSolver(b, oil)
    rigid = FilmSolver(dataclasses.replace(b, compliance=None, lining_thickness=None, lining_modulus=None), oil)
    ev = solver.evaluate(0.0, -0.7 * c, 0.0, 0.0, omega, tangent=False, fields=True)
    ev0 = rigid.evaluate(0.0, -0.7 * c, 0.0, 0.0, omega, tangent=False, fields=True)
    load = (ev.fields["p"] + ev.fields["asperity_pressure"]).ravel()
    u = (ev.fields["h"] - ev0.fields["h"]).ravel()
    expected = bores["MB3"].apply(load) + b.lining_compliance * load
    assert ev.max_pressure > 1e6
    assert np.allclose(u, expected, rtol=0, atol=2e-3 * np.abs(expected).max())
    at_peak = np.argmax(load)
    assert u[at_peak] > 0.0 and bores["MB3"].apply(load)[at_peak] > 0.0


def test_short_coupled_run_with_computed_compliance_differs_from_winkler(engine):
    """Rigid crank, 36 x 9 cells, 2 deg steps over 20 deg after firing TDC of cylinder 1 at 1600 rpm: both runs
    finish, the computed one records its modes, and MB1's and MB2's minimum film, peak
    pressure and friction differ from Winkler's."""
    from crankehd.analysis.cycle import summarize
    from crankehd.loads import curve_for
    from crankehd.mbs.cycle import CycleSettings, run_cycles

    curve = curve_for(engine, 1600.0)
    out = {}
    for kind in ("winkler", "computed"):
        settings = CycleSettings(crankshaft="rigid", grid=GRID, step_deg=2.0, max_cycles=1, cycle_deg=20.0,
                                 run_in_deg=10.0, film_processes=0, thermal="off", bore_compliance=kind,
                                 block_options=COARSE if kind == "computed" else None)
        result, _ = run_cycles(engine, 1600.0, curve, settings=settings)
        out[kind] = (summarize(result)["bearings"], result.meta)
    (w, wm), (c, cm) = out["winkler"], out["computed"]
    assert wm["bore_compliance"] == "winkler" and cm["bore_compliance"] == "computed"
    assert set(cm["bore_compliance_modes"]) == {f"MB{i}" for i in range(1, 6)}
    assert all(0.0 <= e < 0.5 for e in cm["bore_compliance_truncation_error"].values())
    for brg in ("1", "2"):  # the bearings beside cylinder 1, loaded by its firing
        for key in ("min_film_thickness_m", "max_film_pressure_Pa", "mean_friction_power_W"):
            a, b = float(w[brg][key]), float(c[brg][key])
            assert math.isfinite(a) and math.isfinite(b)
            assert abs(a - b) > 1e-3 * abs(a), (brg, key, a, b)
        assert w[brg]["max_film_pressure_Pa"] > 10e6
