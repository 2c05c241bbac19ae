"""The coupled crank-train simulation in Exudyn with five EHD main bearings (issue 5).

Public API::

    run_cycles(engine, speed_rpm, curve, *, bearings="ehd", crankshaft="flexible", grid=(90, 24), step_deg=0.5,
               max_cycles=4, tolerance=0.01, out_dir=None, progress=False, run_in_deg=90.0, reduced=None,
               modal_damping_ratio=None, step_control=None, film_processes="auto", ...) -> (CycleResult, info)
    build_crank_train(engine, curve, speed_rpm, *, start_angle_deg=0.0, mechanism="full", crankshaft="rigid",
                      reduced=None, modal_damping_ratio=None, ...) -> CrankTrain
    add_crankshaft(mbs, reduced, ...) -> FlexibleCrankshaft   the CMS crankshaft with virtual-node ring markers
    EHDBearings(solvers, tangent_every=4, tangent_move=0.01, friction_tangent=False,
                max_friction_coefficient=0.5, film_processes=0 | 1 | 2 | "auto"), LinearBearings(...),
                UserFunctionBearings(solvers)
    friction_torque_bound(bearing, load) -> N m; check_friction_torque(name, bearing, result)  plausibility
    Integrator(model, law, *, step_deg=0.5, ...).advance(angle_deg)                 stepping with step control
    energy_balance(samples, model), force_balance(samples, model),
    coupling_cross_check(engine, curve, ...)                                        checks

``run_cycles`` defaults to the flexible crankshaft (the Craig-Bampton crankshaft of crankehd.fem as
ObjectFFRFreducedOrder, 20 free-free modes + 18 static corrections = 38 coordinates) on 90x24 films;
``crankshaft="rigid"`` is the rigid body of the TOML throw data. On the rigid block the crank's webs bend under
the firing load and tilt the journals by up to 1.2 mrad (MB1, MB5; 0.7-0.9 mrad at MB2-MB4). With the lining alone
on a rigid housing that made 0.9-1.3 GPa piezoviscous edge films whose shear sat at the oil's limiting shear
stress (4.9 kW at 1600 rpm fired); the declared housing compliance and shell edge relief of the engine TOML
([main_bearings]) bring the edge pressures to about 0.2 GPa and the total to 0.83 kW. ``build_crank_train``
itself keeps the rigid crank as its default (the model-level checks use it).
"""

from .coupling import EHDBearings, LinearBearings, UserFunctionBearings, check_friction_torque, friction_torque_bound
from .cycle import energy_balance, force_balance, run_cycles
from .flexible import FlexibleCrankshaft, add_crankshaft
from .model import CrankTrain, build_crank_train
from .simulate import Integrator

__all__ = ["CrankTrain", "EHDBearings", "FlexibleCrankshaft", "add_crankshaft", "Integrator", "LinearBearings",
           "UserFunctionBearings", "build_crank_train", "check_friction_torque", "friction_torque_bound",
           "energy_balance", "force_balance", "run_cycles"]
