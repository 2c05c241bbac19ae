"""The cycle driver of the full multibody run: periodic-state loop, results (CycleResult), progress, interrupts.

:func:`run_cycles` builds the crank train (:mod:`crankehd.mbs.model`) with a main-bearing law
(:class:`crankehd.mbs.laws.BearingLaw`: by default :class:`crankehd.mbs.coupling.EHDBearings` on the films of
:func:`crankehd.engine.engine_bearings`), integrates cycle after cycle of 720 deg and stops when the cycle-to-cycle
change of every bearing's load is below ``tolerance`` (max over crank angle of the change of the load vector,
relative to that bearing's peak load) and the solid temperatures (journal, shell) have settled (their change by the
cycle's update below ``thermal_tolerance``, 0.5 K), or after ``max_cycles``. The film temperature follows every
step (the film solver's thermal model, at each commit); the solid temperatures are updated once per cycle from
the cycle's heat balances (``BearingLaw.thermal_cycle_update``). The numerical settings are one
:class:`CycleSettings`. Every finished cycle is written with :func:`crankehd.analysis.cycle.write_cycle_result`
(atomically) when ``out_dir`` is given, so an interrupted run keeps the last finished cycle (its summary.json then
says ``"status": "interrupted"``); with ``checkpoint=True`` also the state to continue from
(:func:`crankehd.mbs.checkpoint.write_checkpoint`, ``resume=True``). The journals start at
the centres of their shells; the first Newton residual already sees the films (see
:class:`crankehd.mbs.simulate.Integrator`), and a run-in and ``warmup_cycles`` warm-up cycles on coarser steps
(the start transient and the solids' first, largest update; not recorded, never compared) precede the first
recorded cycle.
"""

from __future__ import annotations

import math
import resource
import sys
import time
from dataclasses import dataclass, fields

from pathlib import Path

import numpy as np

from ..blas import on_one_blas_thread
from ..errors import InputError
from ..validate import check_range
from .balances import energy_balance, force_balance, model_bearings
from .checkpoint import (CHECKPOINT, checkpoint_identity, mark_interrupted, read_checkpoint, restore_checkpoint,
                         write_checkpoint)
from ..ehd.bearing import AXIAL_GRADING_RANGE
from ..engine.bearings import ENGINE_AXIAL_GRADING
from ..loads.kinematics import CYCLE_DEG
#: CycleSettings.configuration: the whole crank train, or the crankshaft alone (strip-down motoring test)
CONFIGURATIONS = ("full", "crank_only")
#: CycleSettings.thermal: the films' thermal model (crankehd.engine.thermal_model): the film energy equation
#: (FilmEnergy), the global heat balance of each film (GlobalHeatBalance), or isothermal at the supply temperature
THERMAL_MODELS = ("film", "global", "off")


@dataclass(frozen=True)
class CycleSettings:
    """The numerical settings of a coupled cycle run (:func:`run_cycles`); checked on construction
    (:class:`crankehd.errors.InputError` naming the field, its value and the allowed range).
    ``dataclasses.replace(settings, grid=(36, 9))`` gives a variant."""

    crankshaft: str = "flexible"       # "flexible" (the CMS crankshaft of crankehd.fem) or "rigid" (TOML throw data)
    grid: tuple = (90, 24)             # film cells (circumferential [4, 2000], axial [1, 2000]) of every bearing
    axial_grading: float = ENGINE_AXIAL_GRADING  # EHD: middle-to-edge ratio of the axial cell widths, [1, 50]
                                       # (1: uniform; crankehd.ehd.Bearing.axial_grading)
    step_deg: float = 0.5              # crank-angle step (deg), [1e-3, 5]; halved where films are thin (Integrator)
    max_cycles: int = 4                # at most this many cycles, [1, 50]
    tolerance: float = 0.01            # periodic state: cycle-to-cycle load change below this, (0, 1)
    tangent_every: int = 4             # EHD: film tangent every this many accepted steps, [1, 1000]
    thermal: str = "film"              # EHD: the films' thermal model, one of THERMAL_MODELS ("off": isothermal)
    thermal_tolerance: float = 0.5     # periodic state: cycle-to-cycle change of every solid temperature below
                                       # this (K), (0, 100]; with the load change below ``tolerance``
    cycle_deg: float = CYCLE_DEG       # crank angle per recorded cycle (deg), [1, 720]; < 720 only for short checks
    run_in_deg: float = 90.0           # crank angle integrated before the first cycle, not recorded (deg), [0, 720]
    warmup_cycles: int = 1             # 720 deg cycles after the run-in on warmup_step_deg steps, with the solids'
                                       # update, not recorded, never compared, [0, 10]; none when cycle_deg < 720
    warmup_step_deg: float | None = None  # their step (deg), [step_deg, 5], halved where films are thin as
                                          # step_deg is; None: twice step_deg (at most 5)
    modal_damping_ratio: float | None = None  # flexible crank's damping at its first mode, [0, 0.5]; None: TOML's
    step_control: dict | None = None   # extra keywords of crankehd.mbs.simulate.Integrator (min_step_deg, chunk_deg...)
    film_processes: object = "auto"    # EHD: 0, 1, 2 more processes solving films, or "auto" (1 on a free core)
    viscosity: float | None = None     # EHD: oil viscosity at the supply temperature (Pa s), (1e-4, 1]; None: TOML's
    radial_clearance: float | None = None  # EHD: every main bearing's radial clearance (m), [1e-6, 1e-3]; None: TOML's
    configuration: str = "full"        # "full" crank train, or "crank_only": rods and pistons removed, no gas (a
                                       # strip-down motoring test: the crankshaft alone turns in its main bearings)
    bore_compliance: str = "winkler"   # EHD: "winkler" (the file's assumed housing compliance and edge relief) or
                                       # "computed" (the block FE's bore compliance, crankehd.engine.engine_bearings)
    bore_modes: int | None = None      # EHD, "computed": modes kept per bearing, [1, 10000]; None: all
    block_options: dict | None = None  # EHD, "computed": keywords of crankehd.fem.bore_compliance.block_bore_operators
                                       # (mesh sizes, load basis); None: its defaults

    def __post_init__(self):
        from .film_pool import check_film_processes

        def keep(name, value):
            object.__setattr__(self, name, value)

        if self.crankshaft not in ("rigid", "flexible"):
            raise InputError(f"crankshaft = {self.crankshaft!r}: allowed 'rigid' or 'flexible'")
        try:
            grid = tuple(int(g) for g in self.grid)
        except (TypeError, ValueError):
            raise InputError(f"grid = {self.grid!r}: expected two integers (circumferential, axial)") from None
        if len(grid) != 2 or any(g != float(v) for g, v in zip(grid, self.grid)):
            raise InputError(f"grid = {self.grid!r}: expected two integers (circumferential, axial)")
        for name, g in zip(("grid[0]", "grid[1]"), grid):
            check_range(name, g, 4 if name == "grid[0]" else 1, 2000)
        keep("grid", grid)
        keep("axial_grading", check_range("axial_grading", self.axial_grading, *AXIAL_GRADING_RANGE))
        check_range("step_deg", self.step_deg, 1e-3, 5.0, unit="deg")
        keep("max_cycles", int(check_range("max_cycles", self.max_cycles, 1, 50)))
        keep("tolerance", check_range("tolerance", self.tolerance, 0.0, 1.0, low_inclusive=False))
        keep("tangent_every", int(check_range("tangent_every", self.tangent_every, 1, 1000)))
        if self.thermal not in THERMAL_MODELS:
            raise InputError(f"thermal = {self.thermal!r}: allowed {', '.join(repr(m) for m in THERMAL_MODELS)}")
        check_range("thermal_tolerance", self.thermal_tolerance, 0.0, 100.0, unit="K", low_inclusive=False)
        keep("cycle_deg", check_range("cycle_deg", self.cycle_deg, 1.0, CYCLE_DEG, unit="deg"))
        keep("run_in_deg", check_range("run_in_deg", self.run_in_deg, 0.0, CYCLE_DEG, unit="deg"))
        keep("warmup_cycles", int(check_range("warmup_cycles", self.warmup_cycles, 0, 10)))
        if self.warmup_step_deg is not None:
            check_range("warmup_step_deg", self.warmup_step_deg, self.step_deg, 5.0, unit="deg")
        if self.modal_damping_ratio is not None:
            check_range("modal_damping_ratio", self.modal_damping_ratio, 0.0, 0.5)
        if self.step_control is not None and not isinstance(self.step_control, dict):
            raise InputError(f"step_control = {self.step_control!r}: expected a dict of Integrator keywords")
        if not (isinstance(self.film_processes, str) and self.film_processes.strip().lower() == "auto"):
            check_film_processes(self.film_processes)
        if self.viscosity is not None:
            check_range("viscosity", self.viscosity, 1e-4, 1.0, unit="Pa s", low_inclusive=False)
        if self.radial_clearance is not None:
            check_range("radial_clearance", self.radial_clearance, 1e-6, 1e-3, unit="m")
        if self.configuration not in CONFIGURATIONS:
            raise InputError(f"configuration = {self.configuration!r}: allowed "
                             f"{', '.join(repr(c) for c in CONFIGURATIONS)}")
        from ..engine import BORE_COMPLIANCES
        if self.bore_compliance not in BORE_COMPLIANCES:
            raise InputError(f"bore_compliance = {self.bore_compliance!r}: allowed "
                             f"{', '.join(repr(c) for c in BORE_COMPLIANCES)}")
        if self.bore_modes is not None:
            keep("bore_modes", int(check_range("bore_modes", self.bore_modes, 1, 10000)))
        if self.block_options is not None and not isinstance(self.block_options, dict):
            raise InputError(f"block_options = {self.block_options!r}: expected a dict of block_bore_operators "
                             "keywords")

    @property
    def warmups(self) -> int:
        """The warm-up cycles the run makes: ``warmup_cycles``, none for a short check (``cycle_deg`` < 720, whose
        recorded span starts where the run-in ends)."""
        return self.warmup_cycles if self.cycle_deg == CYCLE_DEG else 0

    @property
    def warmup_step(self) -> float:
        """The warm-up cycles' crank-angle step (deg): ``warmup_step_deg``, or twice ``step_deg`` (at most 5)."""
        return self.warmup_step_deg if self.warmup_step_deg is not None else min(2.0 * self.step_deg, 5.0)

    @classmethod
    def field_names(cls):
        """The names of the settings, in order."""
        return [f.name for f in fields(cls)]


def ehd_law(engine, settings):
    """The default bearing law of :func:`run_cycles`: :class:`crankehd.mbs.coupling.EHDBearings` on the engine's
    films at the settings' grid (and viscosity, clearance, thermal model, film processes)."""
    from ..engine import engine_bearings, film_solvers, thermal_model
    from .coupling import EHDBearings
    from .film_pool import check_film_processes

    brgs, oil = engine_bearings(engine, grid=settings.grid, viscosity=settings.viscosity,
                                radial_clearance=settings.radial_clearance, bore_compliance=settings.bore_compliance,
                                bore_rank=settings.bore_modes, block_options=settings.block_options,
                                axial_grading=settings.axial_grading)
    # no finite-difference friction row: with the oil's limiting shear stress the cycle runs through without it,
    # and faster (benchmarks/RESULTS.md)
    thermal = thermal_model(engine, settings.thermal).cycle_start(oil)
    return EHDBearings(film_solvers(brgs, oil, thermal=thermal),
                       tangent_every=settings.tangent_every, friction_tangent=False,
                       film_processes=check_film_processes(settings.film_processes))


def bore_compliance_meta(engine, settings, has_films) -> dict:
    """The bore-compliance entries of a run's meta: ``bore_compliance`` (None without films) and, when
    "computed", per bearing the modes kept and the truncation error of the block's compliance on the grid
    (``crankehd.fem.bore_compliance.BoreCompliance.truncation_error``)."""
    if not has_films:
        return {"bore_compliance": None}
    meta = {"bore_compliance": settings.bore_compliance}
    if settings.bore_compliance == "computed":
        from ..engine import engine_bore_compliance
        bores = engine_bore_compliance(engine, settings.grid, rank=settings.bore_modes,
                                       block_options=settings.block_options, axial_grading=settings.axial_grading)
        meta["bore_compliance_modes"] = {k: int(b.values.size) for k, b in bores.items()}
        meta["bore_compliance_truncation_error"] = {k: float(b.truncation_error) for k, b in bores.items()}
    return meta


def linear_law(engine, settings):
    """The check law of :func:`run_cycles`: :class:`crankehd.mbs.check_laws.LinearBearings` (defaults)."""
    from .check_laws import LinearBearings
    return LinearBearings()


#: The bearing laws :func:`run_cycles` knows by name: factories ``(engine, settings) -> BearingLaw``.
LAWS = {"ehd": ehd_law, "linear": linear_law}


def make_law(law, engine, settings):
    """``(BearingLaw, its name)`` for the ``law`` argument of :func:`run_cycles`: a name of :data:`LAWS`, a
    BearingLaw (used as it is; a fresh one per run: a law installs into one model), or a factory
    ``(engine, settings) -> BearingLaw``."""
    from .laws import BearingLaw

    if isinstance(law, str):
        if law not in LAWS:
            raise InputError(f"law = {law!r}: allowed {', '.join(repr(k) for k in LAWS)}, a BearingLaw or a "
                             f"factory (engine, settings) -> BearingLaw")
        return LAWS[law](engine, settings), law
    if isinstance(law, BearingLaw):
        return law, type(law).__name__
    if callable(law):
        made = law(engine, settings)
        if not isinstance(made, BearingLaw):
            raise InputError(f"law factory {law!r} returned {type(made).__name__}, not a BearingLaw")
        return made, type(made).__name__
    raise InputError(f"law = {law!r}: allowed {', '.join(repr(k) for k in LAWS)}, a BearingLaw or a factory")


def _journal_angle_deg(sample, model):
    """Crank angle of a sample in [0, 720) deg (the drive's prescribed angle: the table's abscissa)."""
    return round(math.degrees(model.crank_angle(sample.t)), 6) % CYCLE_DEG


def sample_rows(recorder, sample, model, law, radial_clearance):
    """Add one sample's rows (every bearing) and the drive torque to a CycleRecorder.

    The rows' columns are the registry's (:mod:`crankehd.analysis.columns`): this passes the recorder what they
    are computed from (the film evaluation, journal position and tilt, speeds, the film's heat balance of the
    step, and the sample itself for columns computed from the multibody state)."""
    angle = _journal_angle_deg(sample, model)
    heat = law.heat_balances_at(sample.t)
    for i in range(len(model.bearing_connectors)):
        x, y, tx, ty = sample.journal[i]
        ev = sample.evaluations[i] if sample.evaluations else None
        if ev is None:
            ev = _LinearEvaluation(sample.bearing[i])
        recorder.add(angle, i + 1, ev, x, y, omega_journal=sample.omega, radial_clearance=radial_clearance,
                     tilt=(tx, ty), heat=heat[i] if heat else None, sample=sample)
    recorder.add_drive(angle, sample.drive_torque)


class _LinearEvaluation:
    """EvaluationResult-like view of a linear bearing (no film: film outputs are NaN)."""

    def __init__(self, f):
        nan = float("nan")
        self.force = -np.asarray(f[:2])
        self.friction_torque = self.friction_torque_fluid = self.friction_torque_asperity = 0.0
        self.min_film_thickness = self.min_film_angle = self.max_pressure = nan
        self.max_asperity_pressure = self.asperity_load = self.supply_flow = self.side_flow = nan
        self.fields = None


def load_change(previous, current, n_bearings):
    """Cycle-to-cycle change of the bearing loads: max over bearings of max |dF| / peak |F| (on 1 deg grid)."""
    grid = np.arange(0.0, CYCLE_DEG, 1.0)
    change = 0.0
    for b in range(1, n_bearings + 1):
        vec = []
        for frame in (previous, current):
            rows = frame[frame["bearing"] == b].sort_values("crank_angle_deg")
            a = rows["crank_angle_deg"].to_numpy()
            vec.append(np.stack([np.interp(grid, a, rows[c].to_numpy(), period=CYCLE_DEG)
                                 for c in ("Fx_N", "Fy_N")], axis=-1))
        peak = max(np.hypot(*vec[1].T).max(), 1e-9)
        change = max(change, float(np.hypot(*(vec[1] - vec[0]).T).max() / peak))
    return change


class ProgressBar:
    """One-line progress on stderr: cycle, crank angle, time used and left (estimated)."""

    def __init__(self, max_cycles, stream=None, *, run_in_deg=0.0, cycle_deg=CYCLE_DEG):
        self.max_cycles = max_cycles
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.cycle = 1
        self.run_in_deg = float(run_in_deg)
        self.cycle_deg = float(cycle_deg)

    def text(self, elapsed_deg: float, used: float) -> str:
        """The bar after ``elapsed_deg`` of crank angle since the start (run-in included) and ``used`` s."""
        total = self.run_in_deg + self.cycle_deg * self.max_cycles
        frac = min(max(elapsed_deg / total, 0.0), 1.0)
        left = used * (1.0 - frac) / max(frac, 1e-9)
        width = 30
        bar = "#" * int(width * frac)
        into_cycles = elapsed_deg - self.run_in_deg
        if into_cycles < 0.0:  # the run-in is not a cycle: its angle is shown apart
            where = f"run-in {elapsed_deg:5.1f}/{self.run_in_deg:g} deg"
        else:
            # the angle within the current cycle, counted from the cycle's start, not from the run-in's
            within = into_cycles - (self.cycle - 1) * self.cycle_deg
            where = f"cycle {self.cycle}/{self.max_cycles} {min(max(within, 0.0), self.cycle_deg):6.1f} deg"
        return f"\r[{bar:<{width}}] {where}  {used:6.0f} s used, <= {left:6.0f} s left "

    def __call__(self, integrator):
        now = time.perf_counter()
        if now - getattr(self, "_last", 0.0) < 1.0:
            return
        self._last = now
        elapsed_deg = math.degrees(integrator.model.omega * integrator.t)
        self.stream.write(self.text(elapsed_deg, now - self.t0))
        self.stream.flush()

    def close(self):
        self.stream.write("\n")
        self.stream.flush()


@on_one_blas_thread
def run_cycles(engine, speed_rpm, curve, *, law="ehd", settings=None, out_dir=None, progress=False,
               model_path="", pressure_label="", on_cycle=None, reduced=None, housing=None, clear_old=False,
               meta_extra=None, checkpoint=False, resume=False):
    """Run the coupled crank-train simulation to the periodic state; return (CycleResult, info dict).

    Parameters
    ----------
    engine : Engine
    speed_rpm : float
        Crank speed held by the drive (rpm).
    curve : PressureCurve
        Cylinder pressure (fired, motored or measured).
    law : "ehd" (default), "linear", a BearingLaw, or a factory ``(engine, settings) -> BearingLaw``
        The main-bearing law (:func:`make_law`): the EHD films (:func:`ehd_law`), the linear check law, or any
        :class:`crankehd.mbs.laws.BearingLaw`. The run closes it at the end.
    settings : CycleSettings or None
        The numerical settings (default ``CycleSettings()``: flexible crank, 90x24 films, 0.5 deg).
    out_dir : path or None
        Write every finished cycle there (crankehd.analysis.cycle.write_cycle_result); only for a law with
        films (:attr:`crankehd.mbs.laws.BearingLaw.has_films`).
    progress : bool
        A one-line progress bar on stderr.
    model_path, pressure_label : str
        Recorded in the result's meta (default the engine's file and the curve's label).
    on_cycle : callable or None
        Called with the CycleResult of every finished cycle.
    reduced : ReducedCrankshaft or None
        The flexible crankshaft's CMS model (default: ``crankehd.fem.reduced_crankshaft(engine, modes=20)``,
        38 coordinates; ``modes=None`` gives the full Craig-Bampton basis, 66).
    housing : Housing or None
        The support of the shells (:mod:`crankehd.mbs.housing`; default the rigid block).
    clear_old : bool
        Remove an earlier run's result files from ``out_dir`` (:func:`crankehd.analysis.outputs.clear_results`)
        just before the first cycle is written, so the folder never mixes two runs.
    meta_extra : dict or None
        More entries for the result's meta (and so summary.json), e.g. the CLI's configuration.
    checkpoint : bool
        After every finished cycle also write ``out_dir/checkpoint.pkl`` (:func:`write_checkpoint`: the
        multibody state, every film's history, the law's state, the cycle bookkeeping), removed when the run ends.
    resume : bool
        Continue from ``out_dir/checkpoint.pkl`` (a run of the same settings stopped after a finished cycle)
        instead of from the centred start; the result is that of the uninterrupted run.

    Ctrl-C or SIGTERM stops the run after the current step chunk with :class:`crankehd.errors.Interrupted`
    (a KeyboardInterrupt); the summary.json of the last finished cycle then says ``"status": "interrupted"``.
    """
    from ..analysis.cycle import CycleRecorder, write_cycle_result
    from ..analysis.validity import validity_limits
    from .model import build_crank_train
    from .simulate import Integrator

    settings = CycleSettings() if settings is None else settings
    if not isinstance(settings, CycleSettings):
        raise InputError(f"settings = {settings!r}: expected a CycleSettings")
    wall0 = time.perf_counter()
    max_cycles, cycle_deg, run_in_deg = settings.max_cycles, settings.cycle_deg, settings.run_in_deg
    tolerance, crankshaft, grid, step_deg = settings.tolerance, settings.crankshaft, settings.grid, settings.step_deg
    clearance = (engine.main_bearings.radial_clearance if settings.radial_clearance is None
                 else settings.radial_clearance)
    law, law_name = make_law(law, engine, settings)
    try:
        # crank-only: the crank_only mechanism without its crankpin loads, i.e. no rods, pistons or gas
        model = build_crank_train(engine, curve, speed_rpm, start_angle_deg=-run_in_deg, crankshaft=crankshaft,
                                  reduced=reduced, modal_damping_ratio=settings.modal_damping_ratio,
                                  housing=housing, mechanism=settings.configuration,
                                  pin_loads=settings.configuration == "full")
    except BaseException:
        law.close()
        raise
    warmup_deg = settings.warmups * cycle_deg
    # the bar shows the warm-up cycles as part of the run-in: they are not cycles of the result
    bar = ProgressBar(max_cycles, run_in_deg=run_in_deg + warmup_deg, cycle_deg=cycle_deg) if progress else None
    try:
        integ = Integrator(model, law, step_deg=step_deg, progress=bar, **(settings.step_control or {}))
    except BaseException:
        law.close()
        raise
    recorder = CycleRecorder(speed_rpm)
    history, previous, result = [], None, None
    restore = _catch_interrupt(integ)
    meta = {"model": str(model_path or engine.source_path), "speed_rpm": float(speed_rpm),
            "pressure": pressure_label or curve.label, "mode": "full", "crankshaft": crankshaft,
            "bearing_law": law_name, "grid": list(grid) if law.has_films else None,
            "axial_grading": settings.axial_grading if law.has_films else None,
            # None for a rigid crank: 0 would read as --modes 0, which means the full basis
            "modes": model.flexible[0].n_modes if model.flexible is not None else None,
            "step_deg": step_deg, "run_in_deg": run_in_deg, "warmup_cycles": settings.warmups,
            "warmup_step_deg": settings.warmup_step if settings.warmups else None, "start": "centred",
            "bearing_coupling": "the films are solved before each Newton iteration of the multibody step; each "
                                "bearing connector gets the film load and its stiffness and damping",
            "cycle_deg": cycle_deg, "configuration": settings.configuration,
            "thermal": settings.thermal if law.has_films else None, "model_limits": validity_limits(engine),
            **model.housing.meta(), **bore_compliance_meta(engine, settings, law.has_films),
            **(meta_extra or {})}
    written = 0  # cycles written to out_dir
    first = 1
    solid_history = []  # per cycle: the largest change of a solid temperature by its cycle update (K)
    identity = checkpoint_identity(engine, speed_rpm, curve, law_name, settings)
    try:
        if resume:
            saved = read_checkpoint(out_dir, identity)
            first, history, previous, written = restore_checkpoint(saved, integ, law, meta)
            solid_history = list(saved["solid_history"])
            result = previous
        else:
            if run_in_deg > 0.0:
                integ.advance(run_in_deg)
            # the largest solid change by each warm-up cycle's update (K), kept in the checkpoint with the meta
            meta["warmup_change_K"] = warm_up(integ, law, settings)
            law.reset_maps()
        for cycle in range(first, max_cycles + 1):
            if bar is not None:
                bar.cycle = cycle
            recorder.clear()
            law.reset_maps()
            start = len(integ.samples)
            t_start = integ.t
            integ.advance(cycle_deg)
            for sample in integ.samples[start:]:
                sample_rows(recorder, sample, model, law, clearance)
            for b, (t, p, theta, z, _) in law.maps.items():
                recorder.add_pressure_map(b, math.degrees(model.crank_angle(t)) % CYCLE_DEG, p, theta, z)
            for b, (t, u, theta, z) in law.deformation_maps.items():
                recorder.add_deformation_map(b, math.degrees(model.crank_angle(t)) % CYCLE_DEG, u, theta, z)
            for b, (t, field, theta, z) in law.temperature_maps().items():
                recorder.add_temperature_map(b, math.degrees(model.crank_angle(t)) % CYCLE_DEG, field, theta, z)
            # the solids follow the cycle: their temperatures for the next one from this one's heat balances
            # (after the maps, which solve states of this cycle again with its thermal model)
            solids = law.thermal_cycle_update(t_start, integ.t)
            solid_history.append(solid_change(solids))
            thermal_local, thermal_remote = law.thermal_seconds()
            meta.update(cycles=cycle, cycles_run=cycle, convergence=list(history), wall_time_s=time.perf_counter() - wall0,
                        ehd_calls=int(law.calls), steps=len(integ.samples), tangents=int(law.tangents),
                        jacobians=int(integ.jacobians), steps_total=int(integ.steps_accepted),
                        time_ehd_s=float(law.time_ehd),
                        time_glue_s=float(law.time_glue),
                        time_thermal_s=float(thermal_local), time_thermal_film_processes_s=float(thermal_remote),
                        time_exudyn_s=float(integ.time_exudyn - law.time_ehd - law.time_glue - thermal_local),
                        chunks_repeated=integ.chunks_repeated,
                        peak_memory_MB=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
            if law.has_films:
                meta["thermal_solids"] = {
                    "tolerance_K": settings.thermal_tolerance, "change_K": list(solid_history),
                    "bearings": {str(b): {"during_cycle": v["before"], "next_cycle": v["after"]}
                                 for b, v in solids.items()}}
            current = recorder.result(meta)
            settled = solid_history[-1] < settings.thermal_tolerance
            if previous is not None:
                history.append(load_change(previous.bearings, current.bearings, model_bearings(model)))
                current.meta["convergence"] = list(history)
                current.meta["converged"] = history[-1] < tolerance and settled
            result = current
            result.meta["energy"] = energy_balance(integ.samples[max(start - 1, 0):], model)
            result.meta["force_balance"] = force_balance(integ.samples[start:], model)
            if out_dir is not None and law.has_films:  # a law without films has no film columns
                if clear_old and written == 0:
                    from ..analysis.outputs import clear_results
                    clear_results(out_dir)
                write_cycle_result(result, out_dir)
                written = cycle
                if checkpoint:
                    write_checkpoint(out_dir, identity, cycle, history, current, integ, law, meta,
                                     solid_history)
            # a finished cycle is where a resumed run starts: the uninterrupted run restarts there too (the
            # films' warm starts dropped, Exudyn's solver initialised afresh), so both continue identically
            integ.restart()
            law.restart()
            if on_cycle is not None:
                on_cycle(result)
            previous = current
            if history and history[-1] < tolerance and settled:
                break
            del integ.samples[:start]  # keep only the last cycle's samples
        if checkpoint and out_dir is not None:  # finished: the files are the run's result
            (Path(out_dir) / CHECKPOINT).unlink(missing_ok=True)
    except KeyboardInterrupt as exc:
        from ..errors import Interrupted
        kept = ""
        if written:
            mark_interrupted(out_dir, written)
            kept = f"cycle {written} (the last finished one) is kept in {out_dir}, status interrupted"
        raise Interrupted(str(exc) or "interrupted", kept) from None
    finally:
        restore()
        if bar is not None:
            bar.close()
        law.close()   # the film processes, if any
    info = {"model": model, "law": law, "integrator": integ, "history": history, "settings": settings}
    return result, info


def warm_up(integ, law, settings) -> list:
    """Run ``settings.warmups`` cycles on the warm-up step, each ended by the solids' cycle update, and drop
    their samples; returns the largest solid change of each update (K). They carry the start transient and the
    first, largest solid update (several K from the supply temperature), across which no recorded cycle could be
    compared, at about half a recorded cycle's cost."""
    changes = []
    for _ in range(settings.warmups):
        law.reset_maps()
        t_start = integ.t
        integ.advance(settings.cycle_deg, step_deg=settings.warmup_step)
        changes.append(solid_change(law.thermal_cycle_update(t_start, integ.t)))
        # the last sample stays: it tells the integrator that a chunk's initialisation is no new step
        del integ.samples[:-1]
    return changes


def _catch_interrupt(integ):
    """First Ctrl-C or SIGTERM: finish the current chunk, then stop (KeyboardInterrupt); the finished cycles are
    on disk. A second one stops at once. Returns the function that restores the previous handlers."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def put_back():
        for sig, old in previous.items():
            signal.signal(sig, old)

    def handler(signum, frame):
        integ.stop_requested = True
        put_back()
        name = "Ctrl-C" if signum == signal.SIGINT else "SIGTERM"
        sys.stderr.write(f"\n{name}: stopping after the current step chunk ({name} again to stop now)\n")

    for sig in previous:
        signal.signal(sig, handler)
    return put_back


#: The values of ``status`` in a run's summary.json: the last cycle-to-cycle load change below the tolerance,
#: not (or a single cycle, which cannot show it), or the run stopped by Ctrl-C / SIGTERM (the files hold its
#: last finished cycle).
STATUS_VALUES = ("periodic", "not periodic", "interrupted")


def solid_change(solids) -> float:
    """The largest change of a solid temperature (K) by a cycle update (``thermal_cycle_update``'s answer); 0
    when there are no solids (isothermal or global films, a law without films)."""
    change = 0.0
    for entry in solids.values():
        for name, before in entry["before"].items():
            before, after = float(before), float(entry["after"][name])
            if math.isnan(before) and math.isnan(after):  # a solid the model does not carry (yet)
                continue
            # a solid that gets its first value (NaN: per cell until then) has not settled
            diff = abs(after - before)
            change = max(change, diff if math.isfinite(diff) else math.inf)
    return change


def friction_power_point(engine_path, speed_rpm, viscosity_Pa_s, radial_clearance_m, motored=False, *,
                         grid=None, step_deg=None, crankshaft=None, max_cycles=None, tolerance=None,
                         block=None) -> dict:
    """The DoE's full-mode point function: one coupled multibody run to the periodic state, its responses as a
    flat dict (see :func:`crankehd.analysis.cycle.point_responses`; ``friction_power`` in W).

    Uses the bundled fired curve at ``speed_rpm`` (an operating point of the engine) or the motored curve, and
    the model ``crankehd run`` computes by default: every setting left None is that of ``CycleSettings()``
    (:func:`doe_settings`: the flexible crankshaft, 90x24 films, 0.5 deg) and ``block`` None is the run's
    (:data:`crankehd.mbs.flexible_block.DEFAULT_BLOCK`, on its default mounts, with the bore compliance that goes
    with it), so a response surface is fitted to the results users see. ``grid``, ``step_deg``, ``crankshaft``,
    ``block`` etc. give a cheaper variant on purpose.
    """
    from ..analysis.cycle import point_responses
    from ..config import load_engine
    from ..loads import curve_for
    from . import flexible_block as blocks

    engine = load_engine(engine_path)
    curve = curve_for(engine, speed_rpm, motored=motored)
    block = blocks.DEFAULT_BLOCK if block is None else block
    settings = doe_settings(grid=grid, step_deg=step_deg, crankshaft=crankshaft, max_cycles=max_cycles,
                            tolerance=tolerance, viscosity=viscosity_Pa_s, radial_clearance=radial_clearance_m,
                            bore_compliance=blocks.bore_compliance_of(block))
    housing = blocks.flexible_block(engine, blocks.DEFAULT_MOUNT_KIND) if block == "flexible" else None
    result, _ = run_cycles(engine, speed_rpm, curve, settings=settings, model_path=str(engine_path),
                           housing=housing)
    out = point_responses(result)
    out["run_in_deg"] = float(settings.run_in_deg)
    return out


def doe_settings(**given) -> CycleSettings:
    """The CycleSettings of a full-mode DoE point: ``CycleSettings()`` (the defaults of ``crankehd run``) with
    the given entries that are not None."""
    import dataclasses
    return dataclasses.replace(CycleSettings(), **{k: v for k, v in given.items() if v is not None})
