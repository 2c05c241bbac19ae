"""The film energy equation of :class:`crankehd.ehd.thermal.FilmEnergy` on one film (internal):
:class:`EnergyField` assembles and solves the per-cell energy balance of a converged film state
(:mod:`crankehd.ehd._kernels.energy`, one sparse LU on the film's 5-point pattern) and returns its temperature
field and :class:`HeatBalance`. Also the lumped balances of :class:`Isothermal` and :class:`GlobalHeatBalance`
and the side outflow they use. Equations: ``docs/thermal.md``.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError, InputError
from ._kernels import energy as ek
from ._kernels.fixed_lu import FixedPatternSolver
from .results import HeatBalance
from .thermal import film_temperature_rise

__all__ = ["EnergyField", "FilmSnapshot", "side_outflow", "lumped_balance", "check_film_energy"]


class FilmSnapshot:
    """What the energy equation reads of one converged film state: pressures p (Pa), fill fractions theta, the
    node fields F (copied), the Couette and shear-flow speeds um, ud (m/s), the surface speeds uj, us (m/s), the
    feed cells (bool mask), the friction power (W), and the time step's 1/dt (1/s, 0: steady) with the previous
    state's rho theta (kg/m^3) for the storage term."""

    __slots__ = ("p", "theta", "F", "um", "ud", "uj", "us", "fixed", "friction_power", "inv_dt", "rt_old")

    def __init__(self, film, ctx, p, theta, friction_power, storage=None):
        """``storage``: (1/dt (1/s), previous rho theta) of the heat storage term; None = the film context's."""
        self.p, self.theta = p.copy(), theta.copy()
        self.F = film.F.copy()
        self.um, self.ud = float(ctx["um"]), float(ctx["ud"])
        self.uj, self.us = film.radius * ctx["omega_j"], film.radius * ctx["omega_s"]
        self.fixed = np.array(ctx["fixed"], dtype=np.bool_)
        self.friction_power = float(friction_power)
        inv_dt, rt_old = (ctx["inv_dt"], ctx["rt_old"]) if storage is None else storage
        self.inv_dt = float(inv_dt)
        self.rt_old = None if rt_old is None else np.array(rt_old, dtype=float)


def _flows(film, snap):
    n = film.n
    east, north, edge = np.empty(n), np.empty(n), np.empty(n)
    ek.face_mass_flows(snap.p, snap.theta, snap.F, film.nb, film.nz, film.ds, film.dz, snap.um, snap.ud,
                       film.b.ambient_pressure, film.sealed, east, north, edge)
    return east, north, edge


def side_outflow(film, snap) -> float:
    """The oil leaving the film across its axial edges (m^3/s at the film's reference density): the outflowing
    part only (a full film also draws oil in where its edge pressure is sub-ambient)."""
    edge = _flows(film, snap)[2]
    return float(np.sum(edge[edge > 0.0])) / film.rho0


def lumped_balance(model, snap, temperature, supply, outflow, lubricant) -> HeatBalance:
    """The :class:`HeatBalance` of a lumped model (:class:`Isothermal`: ``constant``; :class:`GlobalHeatBalance`)
    at the film temperature ``temperature`` (K) with supply temperature ``supply`` (K), the friction power of
    ``snap`` (a FilmSnapshot or an object with ``friction_power``, W) and the side ``outflow`` (m^3/s)."""
    power = float(snap.friction_power)
    if model.constant:
        return HeatBalance(friction_power=power, heat_to_side_flow=0.0, heat_to_supply=0.0, heat_to_shell=power,
                           heat_to_journal=0.0, max_temperature=supply, outflow_temperature=supply,
                           mean_temperature=supply, supply_temperature=supply, journal_temperature=supply,
                           shell_temperature=supply)
    share = model.heat_share_to_housing
    rise = 2.0 * film_temperature_rise(power, outflow, lubricant, share)
    return HeatBalance(friction_power=power, heat_to_side_flow=(1.0 - share) * max(power, 0.0), heat_to_supply=0.0,
                       heat_to_shell=share * max(power, 0.0), heat_to_journal=0.0, max_temperature=supply + rise,
                       outflow_temperature=supply + rise, mean_temperature=temperature, supply_temperature=supply,
                       journal_temperature=temperature, shell_temperature=temperature)


class EnergyField:
    """The energy equation of one film's grid: its sparse factoriser (the film's pattern) and work arrays.

    Parameters
    ----------
    film : FilmNewton
        The film whose grid, pattern and feed cells are used.
    """

    def __init__(self, film):
        self.n = film.n
        self.lin = FixedPatternSolver(film.nt, film.nz, film.sealed, film.indptr, film.indices)
        self.A = np.zeros(film.indices.shape[0])
        self.rhs = np.zeros(film.n)
        self.D = np.zeros(film.n)
        self.W = np.zeros((film.n, ek.N_WALL))
        self.out = np.zeros(9)
        self.store = np.zeros(film.n)
        self.t_old = np.zeros(film.n)
        self.no_store = np.zeros(film.n)   # the quasi-steady matrix's (zero) storage, for the conductances
        self.forget()

    def forget(self):
        """Drop the conductances carried between transient commits (a restored film history: what follows is
        then the same whatever was solved before)."""
        self._carried = None       # (g_j, g_sj, g_js, g_s) of the last transient solve of them
        self._since = 0            # transient commits since

    def solve(self, film, snap, model, lubricant, journal_temperature=None, previous=None):
        """The film temperature field (n,) K of the state ``snap`` and its :class:`HeatBalance`.

        Parameters
        ----------
        film : FilmNewton
        snap : FilmSnapshot
        model : FilmEnergy
            Resolved (supply, journal and housing temperatures set).
        lubricant : LubricantModel
            The oil (specific heat J/(kg K), thermal conductivity W/(m K)).
        previous : ndarray or None
            The previous committed temperature field (n,) K: the balance is then transient (the oil's heat
            storage over the step ``1/snap.inv_dt``, conservative with the Reynolds mass balance); None, or a
            steady snapshot: quasi-steady.
        journal_temperature : float, "adiabatic" or None
            K; None = the model's; "adiabatic": the journal temperature with zero net heat into the journal (the
            field is linear in it: from the two solves that give the conductance).

        Returns
        -------
        (ndarray, HeatBalance)
        """
        b = film.b
        east, north, edge = _flows(film, snap)
        cp = float(lubricant.specific_heat)
        k_oil = float(lubricant.thermal_conductivity)
        fric, work, contact = ek.dissipation(snap.p, snap.theta, snap.F, film.nb, film.nz, film.nt, film.ds, film.dz,
                                    snap.uj, snap.us, b.roughness, b.boundary_friction, film.sfw, film.tau_l0,
                                    film.gamma_l, film.n_l, b.ambient_pressure, snap.fixed, east, north, edge,
                                    self.D, model.adiabatic_walls)
        t_s = model.supply_temperature
        area = film.area
        transient = previous is not None and snap.inv_dt > 0.0 and snap.rt_old is not None
        heat_capacity = 0.0
        if transient:
            heat_capacity = ek.previous_heat_capacity(snap.theta, snap.F, snap.fixed, snap.rt_old, snap.inv_dt, area,
                                                      cp, self.store)
            self.t_old[:] = previous
        else:
            self.store[:] = 0.0
        if model.shell_temperature is None:
            t_h, res = model.housing_temperature, model.shell_resistance
        else:
            t_h, res = model.shell_temperature, 0.0
        m_ref = film.rho0 * max(abs(snap.um), 1e-3) * b.radial_clearance * film.dz_mean     # a cell's Couette flow
        flows = (east, north, edge, 1e-12 * m_ref, 1e-6 * m_ref)
        t_j = (model.journal_temperature if journal_temperature in (None, "adiabatic")
               else float(journal_temperature))
        g_j = g_sj = g_s = g_js = 0.0
        lu = base = None
        if not model.adiabatic_walls:
            if transient and self._carried is not None and self._since < model.conductance_every - 1:
                (g_j, g_sj, g_js, g_s), self._since = self._carried, self._since + 1
            else:
                g_j, g_sj, g_js, g_s, lu, base = self._conductances(film, snap, flows, model, cp, k_oil, t_j, t_h,
                                                                    res, transient)
                self._carried, self._since = ((g_j, g_sj, g_js, g_s), 0) if transient else (None, 0)
        # the base solve last: the heat accounts below read its wall coefficients
        T, q_a, qs_a, lu = base or self._field(film, snap, flows, model, cp, k_oil, t_j, t_h, res, lu)
        if not model.adiabatic_walls:
            if journal_temperature == "adiabatic":
                t_j = t_j - (q_a + (1.0 - model.contact_heat_to_shell) * contact) / g_j
                T, _, _, _ = self._field(film, snap, flows, model, cp, k_oil, t_j, t_h, res, lu)
        o = self.out
        ek.heat_accounts(T, snap.theta, snap.F, film.nb, snap.fixed, east, north, edge, self.D, self.W, cp, t_s, t_h,
                         res, film.area, o)
        storage = 0.0
        if transient:   # heat stored in the oil over the step, relative to the supply temperature (W)
            now = float(np.sum(area * snap.F[ek.F_RHO] * snap.theta * snap.F[ek.F_HT] * (T - t_s) * ~snap.fixed))
            storage = cp * now * snap.inv_dt - float(np.sum(self.store * (self.t_old - t_s)))
        if not model.adiabatic_walls:     # the asperity friction heat goes into the solids (Blok's partition)
            o[2] += model.contact_heat_to_shell * contact
            o[3] += (1.0 - model.contact_heat_to_shell) * contact
        bal = HeatBalance(friction_power=float(fric), heat_to_side_flow=float(o[0]), heat_to_supply=float(o[1]),
                          heat_to_shell=float(o[2]), heat_to_journal=float(o[3]), max_temperature=float(o[5]),
                          outflow_temperature=float(o[7]), mean_temperature=float(o[6]), supply_temperature=t_s,
                          journal_temperature=float(t_j), shell_temperature=float(o[8]), pressure_work=float(work),
                          journal_conductance=float(g_j), shell_area=float(film.area.sum()),
                          shell_conductance=float(g_s), journal_shell_conductance=float(g_js),
                          shell_journal_conductance=float(g_sj), heat_to_storage=storage)
        return T, bal

    def _conductances(self, film, snap, flows, model, cp, k_oil, t_j, t_h, res, transient):
        """The solids' conductances (W/K) dQ_j/dT_j, dQ_s/dT_j, dQ_j/dT_b, dQ_s/dT_b (the last two 0 unless the
        shell is held) of the periodic state; on a steady step also the LU and the base solve (T, Q_j, Q_s, LU),
        its last solve, which the caller then need not repeat (both None after a transient step).

        The matrix does not depend on the wall temperatures, the right-hand side linearly: solves at T_j + 10 K
        and at a held shell's T_b + 10 K against one at T_j, T_b give them with the film's response. They are
        taken from the quasi-steady matrix (no storage) also on a transient step: in the periodic state the
        previous field moves with the walls, so the storage cancels from the response; the step's own matrix would
        give the film's instantaneous response, up to some ten times larger at 0.5 deg steps, and the cycle
        update's Newton step on the solids would then creep toward its root (0.4-0.9 per cycle)."""
        store = self.no_store if transient else self.store
        kind = (film, snap, flows, model, cp, k_oil)
        _, qj_b, qs_b, lu = self._field(*kind, t_j + 10.0, t_h, res, None, store)
        g_js = g_s = 0.0
        if model.shell_temperature is not None:
            _, qj_c, qs_c, _ = self._field(*kind, t_j, t_h + 10.0, res, lu, store)
        base = self._field(*kind, t_j, t_h, res, lu, store)
        _, q_a, qs_a, _ = base
        if model.shell_temperature is not None:
            g_js, g_s = (qj_c - q_a) / 10.0, (qs_c - qs_a) / 10.0
        steady = not transient
        return ((qj_b - q_a) / 10.0, (qs_b - qs_a) / 10.0, g_js, g_s, lu if steady else None,
                base if steady else None)

    def _field(self, film, snap, flows, model, cp, k_oil, t_j, t_h, res, lu, store=None):
        """Assemble and solve at journal temperature t_j (K) (with the factorisation ``lu`` of this state's matrix
        when given; ``store``: the storage per cell, W/K, default the step's); returns (T, heat into the journal
        and into the shell (W), the LU)."""
        ek.wall_coefficients(snap.theta, snap.F, film.area, k_oil, t_j, t_h, res, model.adiabatic_walls,
                             self.W)
        east, north, edge, eps, m_fix = flows
        ek.assemble_energy(film.nb, film.pos, film.nz, snap.fixed, east, north, edge, self.D, self.W, cp,
                           model.mixing_coefficient, model.supply_temperature, eps, m_fix,
                           self.store if store is None else store, self.t_old,
                           self.A, self.rhs)
        if lu is None:
            try:
                lu = self.lin.factorize(self.A)
            except RuntimeError as exc:
                raise ConvergenceError(f"film energy matrix singular: {exc}") from None
        T = lu.solve(self.rhs)
        if not np.all(np.isfinite(T)):
            raise ConvergenceError("film energy solve gave non-finite temperatures")
        q_j = float(np.sum(self.W[:, ek.W_AJ] * T - self.W[:, ek.W_BJ]))
        q_s = float(np.sum(self.W[:, ek.W_AS] * T - self.W[:, ek.W_BS]))
        return T, q_j, q_s, lu


def check_film_energy(model, lubricant):
    """The resolved FilmEnergy for ``lubricant`` (InputError when the oil cannot follow it)."""
    model.check_lubricant(lubricant)
    if not lubricant.thermal_conductivity > 0.0:
        raise InputError(f"lubricant thermal_conductivity = {lubricant.thermal_conductivity!r} must be > 0 W/(m K)")
    return model.resolved(lubricant)

