"""The EHD main bearings and the oil of an engine, built from its TOML data (one place for every run).

Both the coupled multibody run (:mod:`crankehd.mbs`) and the fast EHD-only run (:mod:`crankehd.fast`)
call :func:`engine_bearings`, so they solve the same films.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import Engine, load_engine
from ..ehd import Bearing, Groove, Lubricant, ModalCompliance
from ..ehd.bearing import AXIAL_GRADING_RANGE, DEFAULT_GRID, axial_cell_centres, graded_axial_widths
from ..ehd.contact import composite_modulus, greenwood_tripp_K
from ..errors import InputError
from ..validate import check_range

CELSIUS = 273.15

#: How a main bearing's bore deforms under its film (``engine_bearings(bore_compliance=...)``): "winkler", the
#: engine file's assumed ``housing_compliance_m_per_Pa`` per cell and its shell edge relief; "computed", the
#: block FE's bore compliance relative to the ring (:func:`engine_bore_compliance`) without either
BORE_COMPLIANCES = ("winkler", "computed")

#: The axial grading of the engine's films (``Bearing.axial_grading``): middle cells about 8x the edge cells; on
#: 24 cells the edge cell is 0.26 of a uniform one and the middle 1.8x. Why: with the block's computed compliance
#: the edge extremes (thinnest film, peak film and asperity pressure) moved by 2.3-6.3 % from 24 to 48 uniform
#: axial cells; the asperity peak, where the gap falls by several roughnesses across an edge cell, converges with
#: the edge cell's width. With 4 it still moved by 2.6 %, with 8 every quantity by at most 1.5 % from 24 to 48
#: graded cells (benchmarks/RESULTS.md, grid study of the graded grid).
ENGINE_AXIAL_GRADING = 8.0


def edge_relief_profile(width, n_axial, depth, length, axial_grading=None):
    """Radial bore relief at the axial cell centres of a shell (m, + = larger gap), shape (n_axial,).

    Parabolic run-out over ``length`` m from each edge to ``depth`` m at the edge:
    ``depth * ((|z| - (width/2 - length)) / length)^2`` for ``|z| > width/2 - length``, 0 inside: an assumed
    smooth shape for a crowned shell or for the edge wear a shell takes when it runs in under a tilted journal
    (the values are declared in the engine TOML). Cells on the grid of :meth:`crankehd.ehd.Bearing.cell_z`
    (``axial_grading`` as the bearing's; None: :data:`ENGINE_AXIAL_GRADING`). ``depth`` >= 0, 0 < ``length`` <=
    width/2 (m).
    """
    width = check_range("width", width, 1e-4, 10.0, unit="m")
    depth = check_range("edge relief depth", depth, 0.0, 1e-3, unit="m")
    if depth == 0.0:
        return np.zeros(int(n_axial))
    length = check_range("edge relief length", length, 0.0, 0.5 * width, unit="m", low_inclusive=False)
    z = axial_cell_centres(width, n_axial, ENGINE_AXIAL_GRADING if axial_grading is None else axial_grading)
    run = np.clip((np.abs(z) - (0.5 * width - length)) / length, 0.0, None)
    return depth * run**2


def engine_bore_compliance(engine, grid, *, rank=None, block_options=None,
                           axial_grading=ENGINE_AXIAL_GRADING) -> dict:
    """The block FE's bore compliance of every main bearing on a film grid (name "MB1".. -> BoreCompliance).

    :func:`crankehd.fem.bore_compliance.block_bore_compliance`: the bore operators of the engine's ``[block]``
    (cached on disk) put on ``grid`` by ``on_grid``: orthonormal modes and values (m/Pa) on the cell
    vector in the film's order and sign (``docs/block.md``, ``docs/theory.md`` section 1.1).

    Parameters
    ----------
    engine : Engine
        The engine (its ``[block]`` table and main bearings).
    grid : (int, int)
        (circumferential, axial) cells of the films.
    rank : int or None
        Modes kept per bearing, the largest values first; None: every mode of the load-pattern basis.
    block_options : dict or None
        Keywords of ``block_bore_operators`` (``mesh_size``, ``bore_mesh_size`` m, ``n_harmonics``,
        ``legendre_degree``, ``cache``); None: its defaults.
    axial_grading : float
        The films' axial grading (``Bearing.axial_grading``): the compliance is put on the same cells.
    """
    from ..fem.bore_compliance import block_bore_compliance

    n_axial = int(grid[1])
    weights = None if axial_grading == 1.0 else graded_axial_widths(1.0, n_axial, axial_grading) * n_axial
    bores = block_bore_compliance(engine, tuple(grid), rank, axial_weights=weights, **(block_options or {}))
    widths = engine.main_bearings.widths
    if len(bores) != len(widths):
        raise InputError(f"[block] has {len(bores)} main-bearing bores, [main_bearings] {len(widths)} widths: the "
                         "computed bore compliance needs one bore per bearing")
    for i, w in enumerate(widths):
        bore = bores[f"MB{i + 1}"]
        if abs(bore.width - w) > 1e-9 or abs(bore.diameter - engine.main_bearings.diameter) > 1e-9:
            raise InputError(f"[block] bore MB{i + 1} is {bore.diameter:g} m in diameter, {bore.width:g} m wide; "
                             f"the bearing {engine.main_bearings.diameter:g} m, {w:g} m: the block must be built "
                             "for these bearings")
    return bores


def engine_bearings(engine, *, viscosity=None, radial_clearance=None, grid=None, edge_relief_depth=None,
                    bore_compliance="winkler", bore_rank=None, block_options=None,
                    axial_grading=ENGINE_AXIAL_GRADING):
    """The main bearings (list of :class:`crankehd.ehd.Bearing`, MB1..MBn) and the :class:`Lubricant` of an engine.

    From ``[main_bearings]``: diameter, each bearing's width, radial clearance, the partial groove in the shell
    (``groove_start_deg`` -> ``groove_end_deg``, e.g. 270 -> 90 deg = the upper shell, ``groove_width_m``, centred
    axially) fed at ``supply_pressure_Pa`` (gauge); cavitation pressure relative to the ambient pressure at the
    edges (gauge 0); journal and shell roughness (Rq) each, composite sqrt(Rq_journal^2 + Rq_shell^2), with the
    Patir-Cheng orientation gamma (equal roughness: no shear-flow term);
    Greenwood-Tripp K and area coefficient from ``summit_density_product`` and ``sigma_over_beta``
    (:func:`crankehd.ehd.contact.greenwood_tripp_K`) with E* of the crankshaft steel against the lining
    (:func:`crankehd.ehd.contact.composite_modulus`); boundary friction coefficient; the lining (thickness,
    modulus, Poisson ratio) on a housing of the equivalent compliance ``housing_compliance_m_per_Pa`` (0, a rigid
    housing, if absent); the shells' axial edge relief ``shell_edge_relief_depth_m`` over
    ``shell_edge_relief_length_m`` (:func:`edge_relief_profile`, optional, none if absent).
    From ``[oil]``: the study's oil law (Roelands piezoviscosity and Dowson-Higginson density as flagged), with the
    viscosity ``viscosity_at_supply_Pa_s`` at the supply temperature, the density at the supply temperature from
    ``density_15C`` and the thermal expansion, and the ASTM D341 temperature slope fitted through the grade's
    40 C / 100 C kinematic viscosities.

    Parameters
    ----------
    engine : Engine or str or Path
        The engine parameter set or its TOML file.
    viscosity : float, optional
        Overrides the oil's dynamic viscosity at the supply temperature (Pa s), (1e-4, 1] (the DoE factor B).
    radial_clearance : float, optional
        Overrides the radial clearance of every main bearing (m), [1e-6, 1e-3] (the DoE factor C).
    grid : (int, int), optional
        (circumferential, axial) cells of every bearing; default the solver's default grid.
    axial_grading : float
        Middle-to-edge ratio of the axial cell widths, [1, 50] (``Bearing.axial_grading``; 1: uniform); default
        :data:`ENGINE_AXIAL_GRADING`.
    edge_relief_depth : float, optional
        Overrides the shells' edge relief depth (m), [0, c/2] (0: cylindrical bores), for sensitivity studies;
        its run-out length is the TOML's, or a quarter of the narrowest width when the TOML has none.
    bore_compliance : {"winkler", "computed"}
        "winkler": the lining plus the file's assumed ``housing_compliance_m_per_Pa`` and edge relief;
        "computed": the lining plus the block FE's bore compliance (:func:`engine_bore_compliance`, as
        ``Bearing.compliance``), with no housing compliance and no edge relief (the FE holds the shell back and
        the housing; ``edge_relief_depth`` still applies when given).
    bore_rank, block_options
        With "computed": the modes kept per bearing and the block FE's options (:func:`engine_bore_compliance`).

    Returns
    -------
    (list[Bearing], Lubricant)
    """
    if isinstance(engine, (str, Path)):
        engine = load_engine(engine)
    if not isinstance(engine, Engine):
        raise InputError(f"engine must be an Engine or a TOML path, got {type(engine).__name__}")
    if bore_compliance not in BORE_COMPLIANCES:
        raise InputError(f"bore_compliance = {bore_compliance!r}: allowed "
                         f"{', '.join(repr(k) for k in BORE_COMPLIANCES)}")
    computed = bore_compliance == "computed"
    mb, oil, crank = engine.main_bearings, engine.oil, engine.crankshaft
    c = mb.radial_clearance if radial_clearance is None else check_range(
        "radial_clearance", radial_clearance, 1e-6, 1e-3, unit="m")
    k_load, k_area = greenwood_tripp_K(mb.summit_density_product, mb.sigma_over_beta)
    e_star = composite_modulus(crank.youngs_modulus, crank.poissons_ratio, mb.lining_youngs_modulus,
                               mb.lining_poissons_ratio)
    groove = Groove(start_deg=_deg(mb.groove_start_rad), end_deg=_deg(mb.groove_end_rad), width=mb.groove_width)
    common = dict(diameter=mb.diameter, radial_clearance=c, grooves=(groove,), supply_pressure=mb.supply_pressure,
                  ambient_pressure=0.0, cavitation_pressure=mb.cavitation_pressure, journal_roughness=mb.journal_roughness,
                  shell_roughness=mb.shell_roughness,
                  roughness_gamma=mb.roughness_orientation_gamma, asperity_k=k_load, composite_modulus=e_star,
                  asperity_area_coefficient=k_area, boundary_friction=mb.boundary_friction_coefficient,
                  lining_thickness=mb.lining_thickness, lining_modulus=mb.lining_youngs_modulus,
                  lining_poisson=mb.lining_poissons_ratio,
                  housing_compliance=0.0 if computed else mb.housing_compliance)
    if grid is not None:
        common["grid"] = tuple(grid)
    common["axial_grading"] = check_range("axial_grading", axial_grading, *AXIAL_GRADING_RANGE)
    depth = (0.0 if computed else mb.edge_relief_depth) if edge_relief_depth is None else check_range(
        "edge_relief_depth", edge_relief_depth, 0.0, 0.5 * c, unit="m")
    length = mb.edge_relief_length if mb.edge_relief_length > 0.0 else 0.25 * min(mb.widths)
    n_circ, n_axial = common.get("grid", DEFAULT_GRID)
    bores = (engine_bore_compliance(engine, (n_circ, n_axial), rank=bore_rank, block_options=block_options,
                                    axial_grading=common["axial_grading"]) if computed else {})
    bearings = []
    for i, w in enumerate(mb.widths):
        profile = None
        if depth > 0.0:  # the same relief at every angle: the shell's edge is relieved all round
            profile = np.repeat(edge_relief_profile(w, n_axial, depth, length, common["axial_grading"])[None, :],
                                n_circ, axis=0)
        bore = bores.get(f"MB{i + 1}")
        compliance = None
        if bore is not None:   # the patterns' product structure makes the film's products by the modes cheap
            compliance = (ModalCompliance(bore.vectors, bore.values, bore.weights) if bore.factors is None
                          else ModalCompliance.separable(*bore.factors, bore.values,
                                                         axial_weights=bore.axial_weights))
        bearings.append(Bearing(width=w, bore_profile=profile, compliance=compliance, **common))
    return bearings, engine_lubricant(engine, viscosity=viscosity)


def with_supply_temperature(engine: Engine, temperature: float) -> Engine:
    """The engine with its oil supplied at ``temperature`` (K), (273.15, 473.15]: the main bearings' supply
    temperature, and the oil's viscosity at supply moved along the oil's temperature law (Walther / ASTM D341
    slope of its grade, through the file's viscosity at the file's supply temperature; density likewise)."""
    import dataclasses

    temperature = check_range("supply temperature", temperature, 273.15, 473.15, unit="K")
    oil = engine_lubricant(engine).with_temperature(temperature)
    return dataclasses.replace(
        engine, main_bearings=dataclasses.replace(engine.main_bearings, supply_temperature=temperature),
        oil=dataclasses.replace(engine.oil, viscosity_at_supply=oil.viscosity))


def engine_lubricant(engine: Engine, *, viscosity=None) -> Lubricant:
    """The engine's oil at its supply temperature (see :func:`engine_bearings`); ``viscosity`` overrides (Pa s).

    Piezoviscous/compressible as the TOML says, with the oil's thermal conductivity (``[oil]
    thermal_conductivity_W_m_K``, when given); the limiting shear stress tau_L = tau_L0 + gamma_L p (``[oil]``
    ``limiting_shear_*``) caps the fluid shear in the friction (Bair & Winer 1979).
    """
    oil, t_supply = engine.oil, engine.main_bearings.supply_temperature
    eta = oil.viscosity_at_supply if viscosity is None else check_range(
        "viscosity", viscosity, 1e-4, 1.0, unit="Pa s", low_inclusive=False)
    grade = Lubricant.from_grade(oil.kinematic_viscosity_40C, oil.kinematic_viscosity_100C, oil.density_15C,
                                 reference_temperature=t_supply, thermal_expansion=oil.thermal_expansion)
    # the grade fixes the temperature slope (Walther A, B) and the density; the level at the supply temperature is
    # the given viscosity (the study's value or the DoE's)
    conductivity = {} if oil.thermal_conductivity is None else {"thermal_conductivity": oil.thermal_conductivity}
    return Lubricant(viscosity=eta, density=grade.density, reference_temperature=t_supply,
                     piezoviscous=oil.piezoviscous, compressible=oil.compressible, walther_A=grade.walther_A,
                     walther_B=grade.walther_B, specific_heat=oil.specific_heat,
                     thermal_expansion=oil.thermal_expansion, limiting_shear_stress_0=oil.limiting_shear_stress_0,
                     limiting_shear_pressure_coefficient=oil.limiting_shear_pressure_coefficient, **conductivity)


def _deg(angle_rad: float) -> float:
    return float(round(angle_rad * 180.0 / 3.141592653589793, 9))
