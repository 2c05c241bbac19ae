"""Output records of the film solver: :class:`EvaluationResult` (one dynamic evaluation) and
:class:`SteadyResult` (one steady state). SI units; signs as in :mod:`crankehd.ehd.film_solver`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["EvaluationResult", "SteadyResult", "HeatBalance"]


@dataclass
class EvaluationResult:
    """Outputs of one film evaluation (SI units; see the module docstring for signs).

    force (2,) N and moment (2,) N m on the journal; friction_torque (N m, about +z, on the journal, fluid +
    asperity) and its parts friction_torque_fluid / friction_torque_asperity; friction_torque_shell and parts;
    friction_torque_full_film (N m, MAGNITUDE, the classical table convention: Couette shear over the whole
    circumference + the journal-side Poiseuille term, no fill-fraction weighting); friction_power (W,
    dissipated, -(T_journal omega_journal + T_shell omega_shell)); fluid_force, asperity_force (2,) N;
    min_film_thickness (m) with min_film_angle (rad) and min_film_z (m), the thinnest of the cell centres and of
    the two axial edges (there extrapolated linearly from the two edge cells: a tilted journal's thinnest film is
    at an edge); max_pressure (Pa, gauge film pressure, cell centres); max_asperity_pressure (Pa, cell centres and
    the edges' films); asperity_load (N, magnitude of the
    asperity force); supply_flow (m^3/s into the film from feed cells) and side_flow (m^3/s out of both edges);
    stiffness (4, 4) and damping (4, 4) (see module docstring); iterations (Newton); fields (dict of (n_circ,
    n_axial) arrays p (Pa), theta, h (m), asperity_pressure (Pa) and deformation (m: the bore surface's radial
    displacement, lining and housing compliance, positive opening the film) when requested, else None).
    With ``friction_tangent=True`` also (else None): friction_stiffness (4,) d friction_torque / d(x, y, tilt_x,
    tilt_y) (N m/m, N m/rad), friction_damping (4,) d friction_torque / d(vx, vy, tilt rates) (N m s/m, N m s/rad)
    and spin_derivative (5,) d(Fx, Fy, Mx, My, friction_torque) / d omega_journal (N s, N m s), from the same
    adjoint as the force tangent (a fifth column) and the torque's own partial derivatives.
    """

    force: np.ndarray
    moment: np.ndarray
    friction_torque: float
    friction_torque_fluid: float
    friction_torque_asperity: float
    friction_torque_shell: float
    friction_torque_shell_fluid: float
    friction_torque_shell_asperity: float
    friction_torque_full_film: float
    friction_power: float
    min_film_thickness: float
    min_film_angle: float
    min_film_z: float
    max_pressure: float
    max_asperity_pressure: float
    asperity_load: float
    fluid_force: np.ndarray
    asperity_force: np.ndarray
    supply_flow: float
    side_flow: float
    iterations: int
    stiffness: np.ndarray | None = None
    damping: np.ndarray | None = None
    fields: dict | None = None
    friction_stiffness: np.ndarray | None = None
    friction_damping: np.ndarray | None = None
    spin_derivative: np.ndarray | None = None


# ------------------------------------------------------------------------------------------------------------------
@dataclass
class SteadyResult:
    """Steady-state solution of a bearing with the journal turning and the shell fixed, no tilt.

    load (N, magnitude of the film + asperity force), attitude_angle (rad, from the load line to the line of
    centres, in [0, pi]), friction_torque (N m, resisting torque on the journal, fluid shear weighted by the fill
    fraction + asperity, > 0), friction_torque_full_film (N m, classical table convention), side_flow and
    supply_flow (m^3/s), max_pressure (Pa), min_film_thickness (m), eccentricity_ratio, sommerfeld_number
    (Raimondi-Boyd S = (R/c)^2 eta N / P, N rev/s, P = W/(L D)), friction_power (W), film_temperature (K),
    position (m, journal centre), evaluation (the full :class:`EvaluationResult`).
    Thermal outputs: max_temperature, outflow_temperature (K), temperature ((n_circ, n_axial) K, the film
    temperature on the shell grid; uniform for the lumped models), heat_to_shell, heat_to_journal (W),
    journal_temperature (K) and heat_balance (the :class:`HeatBalance`), as defined there.
    """

    load: float
    attitude_angle: float
    friction_torque: float
    friction_torque_full_film: float
    side_flow: float
    supply_flow: float
    max_pressure: float
    min_film_thickness: float
    eccentricity_ratio: float
    sommerfeld_number: float
    friction_power: float
    film_temperature: float
    position: np.ndarray
    evaluation: EvaluationResult = field(repr=False)
    max_temperature: float = float("nan")
    outflow_temperature: float = float("nan")
    heat_to_shell: float = float("nan")
    heat_to_journal: float = float("nan")
    journal_temperature: float = float("nan")
    temperature: np.ndarray | None = field(default=None, repr=False)
    heat_balance: "HeatBalance | None" = field(default=None, repr=False)


# ------------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HeatBalance:
    """Heat balance of one committed film state (W, K), from its thermal model.

    ``friction_power`` = ``heat_to_side_flow + heat_to_supply + heat_to_shell + heat_to_journal`` up to the
    pressure work (``pressure_work``, W: the supply pump's work on the film and the compression work, zero
    for an incompressible film fed at ambient pressure) and the round-off of the linear solve; the heat carried by
    oil is counted relative to the supply temperature.

    friction_power (W, journal + shell shear and asperity friction); heat_to_side_flow (W, enthalpy above supply
    of the oil leaving the axial edges); heat_to_supply (W, carried back into the groove / hole mixing zones and
    not returned to the film, may be negative); heat_to_shell, heat_to_journal (W, conducted into them);
    pressure_work (W); max_temperature, mean_temperature (K, film mean weighted by the oil mass per cell),
    outflow_temperature (K, mixed-cup temperature of the side outflow, NaN without any); supply_temperature,
    journal_temperature (K, the journal's uniform temperature), shell_temperature (K, mean of the shell bore);
    journal_conductance (W/K, d heat_to_journal / d journal_temperature at this state, < 0; 0 for the lumped
    models), shell_conductance (W/K, d heat_to_shell / d shell_temperature, with the shell bore held uniform;
    else 0), journal_shell_conductance (d heat_to_journal / d shell_temperature), shell_journal_conductance
    (d heat_to_shell / d journal_temperature) and shell_area (m^2) for the cycle update of the solids;
    heat_to_storage (W, the heat the film's oil stored over the step, relative to the supply temperature; 0 for a
    steady state: over a periodic cycle it sums to zero).

    Lumped models: :class:`Isothermal` -- every temperature the supply one, the oil carries no heat, the walls
    take all of it (``heat_to_shell = friction_power``); :class:`GlobalHeatBalance` -- the side outflow carries
    ``(1 - s) friction_power`` at the outflow temperature ``T_in + dT``, the shell takes ``s friction_power``;
    the mean, journal and shell temperatures are its effective film temperature.
    """

    friction_power: float
    heat_to_side_flow: float
    heat_to_supply: float
    heat_to_shell: float
    heat_to_journal: float
    max_temperature: float
    outflow_temperature: float
    mean_temperature: float
    supply_temperature: float
    journal_temperature: float
    shell_temperature: float
    pressure_work: float = 0.0
    journal_conductance: float = 0.0
    shell_area: float = 0.0
    shell_conductance: float = 0.0
    journal_shell_conductance: float = 0.0
    shell_journal_conductance: float = 0.0
    heat_to_storage: float = 0.0
