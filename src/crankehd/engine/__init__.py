"""Model building from the engine data: the main bearings, the oil and their film solvers.

==============================  ==================================================================================
module                          job
==============================  ==================================================================================
:mod:`crankehd.engine.bearings`  the EHD main bearings (:class:`crankehd.ehd.Bearing`, MB1..MBn) and the oil
                                (:class:`crankehd.ehd.Lubricant`) of an engine TOML: :func:`engine_bearings`,
                                :func:`engine_lubricant`, the shells' edge relief :func:`edge_relief_profile`,
                                the block FE's bore compliance on the film grid :func:`engine_bore_compliance`
:mod:`crankehd.engine.films`     the one constructor of film solvers (:func:`film_solvers`) and the picklable spec
                                a film process rebuilds them from (:func:`solver_spec`, :func:`rebuild_solver`);
                                the films' thermal model from the engine file (:func:`thermal_model`)
==============================  ==================================================================================

The multibody model itself (bodies, joints, bearing connectors) is built in :mod:`crankehd.mbs.model`; results are
analysed in :mod:`crankehd.analysis`.
"""

from .bearings import (BORE_COMPLIANCES, ENGINE_AXIAL_GRADING, edge_relief_profile, engine_bearings,
                       engine_bore_compliance, engine_lubricant, with_supply_temperature)
from .films import THERMAL_KINDS, film_solvers, heat_balance, rebuild_solver, solver_spec, thermal_model

__all__ = ["BORE_COMPLIANCES", "ENGINE_AXIAL_GRADING", "THERMAL_KINDS", "edge_relief_profile", "engine_bearings",
           "engine_bore_compliance", "engine_lubricant", "film_solvers", "heat_balance", "rebuild_solver",
           "solver_spec", "thermal_model", "with_supply_temperature"]
