"""``crankehd run MODEL --speed RPM [--motored | --pressure FILE] [--cycles N] [--speeds 800,1600,2400] --out DIR``:
the coupled crank-train simulation (Exudyn, rigid or ``--crankshaft flexible``, five EHD main bearings) to the
periodic state.

Every input of every requested speed (engine file, speeds, pressure curves, grid, steps, output folders) is
checked before anything is computed. Each speed writes its last finished cycle to ``DIR`` (one speed) or
``DIR/<speed>rpm`` (a batch) after every cycle (atomic files: an interrupted run keeps the last finished cycle),
then the plots (a batch overlays the speeds in ``DIR``) and prints the summary table. A batch also writes
``DIR/batch_summary.json`` after every point; a point that fails is recorded there and the others still run.

Ctrl-C or SIGTERM (to this process or to a film process) stops the run after the current step chunk with one
line; the folder keeps the last finished cycle with ``"status": "interrupted"`` in summary.json and a checkpoint
(``checkpoint.pkl``) from which ``--resume`` continues. A folder holding another configuration's results is refused
unless ``--overwrite``; an earlier run's files are removed when the new run's first cycle is written.

Exit status: 0 every speed periodic, 3 a speed not periodic (or a single cycle, which cannot show it), 1 a speed
failed, 2 bad input, 130 interrupted.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..mbs.cycle import THERMAL_MODELS, CycleSettings
from ..mbs.flexible_block import (BLOCK_KINDS, DEFAULT_BLOCK, DEFAULT_MOUNT_KIND as DEFAULT_MOUNTS, MOUNT_KINDS,
                                  bore_compliance_of)
from ..mbs.model import DEFAULT_FLEXIBLE_MODES
from ..validate import check_range
from .checks import DefaultsFormatter, check_input_file, check_output_folder

# the defaults are CycleSettings' (one place, shared with the DoE's full mode): film cells per bearing (36x9 is
# too coarse axially for the edge pressures of a tilted journal), the step (halved where the films are thin), the
# Craig-Bampton crankshaft (the production model; "rigid" stays an option)
DEFAULT_GRID = CycleSettings.grid
DEFAULT_STEP_DEG = CycleSettings.step_deg
DEFAULT_CRANKSHAFT = CycleSettings.crankshaft
DEFAULT_MODES = DEFAULT_FLEXIBLE_MODES  # free-free elastic modes of the flexible crankshaft (+ 18 corrections)


EXIT_PERIODIC, EXIT_FAILED, EXIT_NOT_PERIODIC = 0, 1, 3
#: --configuration: the option's word -> CycleSettings.configuration
CONFIGURATIONS = {"full": "full", "crank-only": "crank_only"}

DESCRIPTION = """\
The coupled crank-train simulation: the Exudyn multibody crank train (flexible or rigid crankshaft) on five
EHD main-bearing films, cycle after cycle until the periodic state (bearing loads change by less than 1 % from
one cycle to the next). Writes the last cycle (loads, film, friction power per bearing; summary.json) to
--out, or to --out/<speed>rpm for each speed of --speeds with --out/batch_summary.json, and the plots.

All inputs of every speed are checked first (a second), before the crankshaft is built or a cycle runs.

exit status: 0 every speed periodic; 3 a speed not periodic within --cycles (or --cycles 1, which cannot
show it); 1 a speed failed (the others are kept); 2 bad input; 130 interrupted by Ctrl-C or SIGTERM (the last
finished cycle is kept, summary.json says "status": "interrupted"; --resume continues the run)"""


def register(subparsers) -> None:
    p = subparsers.add_parser("run", help="coupled multibody + EHD simulation of the crank train to the periodic "
                              "state: friction power, film thickness and pressures of every main bearing",
                              description=DESCRIPTION, formatter_class=DefaultsFormatter)
    p.add_argument("model", help="engine TOML, e.g. models/reference_engine.toml")
    speed = p.add_mutually_exclusive_group(required=True)
    speed.add_argument("--speed", type=float, help="crank speed (rpm), 50-20000")
    speed.add_argument("--speeds", help="comma-separated speeds for a batch, e.g. 800,1600,2400 (rpm)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--pressure", help="measured pressure CSV (crank_angle_deg, pressure_<unit>); default: the "
                     "bundled fired curve of the operating point at that speed")
    src.add_argument("--motored", action="store_true", help="motored cycle (no combustion)")
    p.add_argument("--cycles", type=int, default=CycleSettings.max_cycles, help="at most this many cycles, 1-50 (stops earlier at the "
                   "periodic state: cycle-to-cycle load change < 1%%)")
    p.add_argument("--grid", default=f"{DEFAULT_GRID[0]}x{DEFAULT_GRID[1]}",
                   help="film grid per bearing, circumferential x axial")
    p.add_argument("--axial-grading", type=float, default=CycleSettings.axial_grading,
                   help="middle-to-edge ratio of the films' axial cell widths, 1-50 (1: uniform; larger refines "
                        "toward the edges, where a tilted journal and the bending block load the film)")
    p.add_argument("--step-deg", type=float, default=DEFAULT_STEP_DEG,
                   help="crank-angle step (deg), 0.01-5, halved where a film is thinner than 4 composite "
                        "roughnesses (where asperity contact starts)")
    p.add_argument("--bearings", choices=["ehd", "linear"], default="ehd", help=argparse_help_bearings())
    p.add_argument("--crankshaft", choices=["rigid", "flexible"], default=DEFAULT_CRANKSHAFT,
                   help="the Craig-Bampton crankshaft of crankehd.fem (built once, then cached) or a rigid body "
                        "from the TOML throw data")
    p.add_argument("--modes", type=int, default=None,
                   help=f"flexible crankshaft: N free-free elastic modes + 18 static corrections (default "
                        f"{DEFAULT_MODES}); 0: the full Craig-Bampton basis (66 coordinates)")
    p.add_argument("--run-in-deg", type=float, default=CycleSettings.run_in_deg,
                   help="crank angle run before the first recorded cycle (journals settle into their films), "
                        "0-720 deg")
    p.add_argument("--warmup-cycles", type=int, default=CycleSettings.warmup_cycles,
                   help="cycles after the run-in on twice the step, with the solid temperatures' update, not "
                        "recorded and not compared for periodicity (the start transient and the solids' first "
                        "update), 0-10; none with --degrees below 720")
    p.add_argument("--degrees", type=float, default=720.0,
                   help="crank angle per cycle (deg); less than 720 only for a short check run")
    p.add_argument("--film-processes", choices=["auto", "0", "1", "2"], default="auto",
                   help="1: solve the films of MB2-MB4 in a second process (identical results; about a third "
                        "less wall time when a second core is free); 2: MB2-MB3 and MB4-MB5 in two more; auto: "
                        "1 when there is a second core")
    p.add_argument("--configuration", choices=list(CONFIGURATIONS), default="full",
                   help="full: the engine's crank train; crank-only: rods and pistons removed (a strip-down "
                        "motoring test: the crankshaft alone turns in its main bearings, no gas force)")
    p.add_argument("--block", choices=list(BLOCK_KINDS), default=DEFAULT_BLOCK,
                   help="the engine block carrying the shells: flexible (default: the Craig-Bampton block of "
                        "crankehd.fem, the [block] table's parametric solid or the STL its stl_file names; built "
                        "once, then cached) or rigid (the shells on ground)")
    p.add_argument("--mounts", choices=list(MOUNT_KINDS), default=None,
                   help="flexible block: its mounts fixed (default) or elastic with the engine file's "
                        "[block_mounts] stiffness")
    p.add_argument("--oil-temperature", type=float, default=None, metavar="C",
                   help="oil supply temperature (deg C), 0-200, instead of the engine file's; the viscosity "
                        "follows the oil's Walther (ASTM D341) law from the file's value at its temperature")
    p.add_argument("--thermal", choices=list(THERMAL_MODELS), default=CycleSettings.thermal,
                   help="film temperature: film = the film energy equation (the temperature field follows every "
                        "step; journal and shell temperatures are updated once per cycle, settled to 0.5 K), "
                        "global = one temperature per film from its heat balance, off = isothermal at the "
                        "supply temperature")
    p.add_argument("--bore-compliance", choices=["winkler", "computed"], default=None,
                   help="how the bores deform under the films: computed = the block FE's bore compliance "
                        "relative to the ring (modal, built once per block and cached), no housing compliance "
                        "and no edge relief (default with --block flexible); winkler = the engine file's assumed "
                        "housing compliance per cell and shell edge relief (default with --block rigid); the "
                        "lining's compliance in both")
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run in --out from its last finished cycle (the same options; "
                        "the result equals the uninterrupted run's); a batch skips its finished speeds")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the results of another run configuration in --out (without it such a folder "
                        "is refused; a rerun of the same configuration always replaces its files)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-plots", action="store_true", help="write the result files only")
    p.set_defaults(func=run)


def argparse_help_bearings() -> str:
    return "bearing law: EHD film or the linear check law"


def parse_grid(text: str) -> tuple[int, int]:
    """'36x9' -> (36, 9); InputError naming --grid otherwise."""
    try:
        nt, nz = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InputError(f"--grid = {text!r}: expected two integers like 36x9 (circumferential x axial)") from None
    check_range("--grid (circumferential)", nt, 8, 4000)
    check_range("--grid (axial)", nz, 2, 1000)
    return nt, nz


def parse_speeds(args) -> list[float]:
    if args.speeds is None:
        return [check_range("--speed", args.speed, 50.0, 20000.0, unit="rpm")]
    try:
        values = [float(v) for v in args.speeds.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--speeds = {args.speeds!r}: expected comma-separated numbers (rpm)") from None
    if not values:
        raise InputError(f"--speeds = {args.speeds!r}: no speed given; expected e.g. 800,1600,2400 (rpm)")
    speeds = [check_range("--speeds", v, 50.0, 20000.0, unit="rpm") for v in values]
    repeated = sorted({f"{v:g}" for v in speeds if speeds.count(v) > 1})
    if repeated:
        raise InputError(f"--speeds = {args.speeds!r}: {', '.join(repeated)} rpm given more than once")
    return speeds


@dataclass
class Plan:
    """Everything a run needs, checked: the engine, and per speed its pressure curve and output folder."""
    engine: object
    speeds: list
    curves: dict
    folders: dict
    settings: object
    modes: int | None
    out: Path
    replace: dict       # per speed: True when its folder holds an earlier run's files (cleared at its first cycle)
    configurations: dict  # per speed: the meta entries of its configuration (crankehd.analysis.outputs)
    resume: dict | None = None  # per speed with --resume: "resume" (its checkpoint), "done" (kept) or "fresh"


def plan_run(args) -> Plan:
    """Check every input of every requested point before anything is computed (InputError on the first bad one).

    Takes about a second: the engine file, the speeds, each speed's pressure curve (file, bundled or motored),
    the grid and steps, and the output folders. Only the FE crankshaft and the cycles come after.
    """
    from ..config import load_engine
    from ..loads import curve_for
    from ..mbs.cycle import THERMAL_MODELS, CycleSettings

    check_input_file("MODEL", args.model)
    engine = load_engine(args.model)
    if args.oil_temperature is not None:
        from ..engine import with_supply_temperature
        check_range("--oil-temperature", args.oil_temperature, 0.0, 200.0, unit="C")
        engine = with_supply_temperature(engine, args.oil_temperature + CELSIUS)
    speeds = parse_speeds(args)
    grid = parse_grid(args.grid)
    from ..ehd.bearing import AXIAL_GRADING_RANGE
    check_range("--axial-grading", args.axial_grading, *AXIAL_GRADING_RANGE)
    check_range("--step-deg", args.step_deg, 0.01, 5.0, unit="deg")
    check_range("--cycles", args.cycles, 1, 50)
    check_range("--degrees", args.degrees, 0.0, 720.0, unit="deg", low_inclusive=False)
    check_range("--run-in-deg", args.run_in_deg, 0.0, 720.0, unit="deg")
    check_range("--warmup-cycles", args.warmup_cycles, 0, 10)
    modes = None
    if args.crankshaft == "flexible":
        modes = DEFAULT_MODES if args.modes is None else int(check_range("--modes", args.modes, 0, 1000))
    elif args.modes is not None:
        raise InputError(f"--modes = {args.modes}: needs --crankshaft flexible (the rigid crank has no modes)")
    bore_compliance = args.bore_compliance or bore_compliance_of(args.block)
    if args.bearings == "ehd" and bore_compliance == "computed":
        from ..fem.bore_compliance import smallest_grid
        need = smallest_grid()
        if grid[0] < need[0] or grid[1] < need[1]:
            raise InputError(f"--grid {grid[0]}x{grid[1]}: the computed bore compliance (the default with the "
                             f"flexible block) needs at least {need[0]}x{need[1]} cells to resolve its load "
                             "patterns; give a finer --grid, or --block rigid (or --bore-compliance winkler) "
                             "for the assumed Winkler shells")
    if args.mounts is not None and args.block != "flexible":
        raise InputError(f"--mounts = {args.mounts}: needs --block flexible (the rigid block has no mounts)")
    mounts = (args.mounts or DEFAULT_MOUNTS) if args.block == "flexible" else None
    if args.pressure is not None:
        if args.configuration == "crank-only":
            raise InputError("--pressure: --configuration crank-only has no pistons, so no gas force; leave out "
                             "--pressure (or use --configuration full)")
        check_input_file("--pressure", args.pressure)
    curves = {}
    for speed in speeds:
        try:
            curves[speed] = curve_for(engine, speed, motored=args.motored, pressure_file=args.pressure)
        except InputError as exc:
            option = "--speeds" if args.speeds is not None else "--speed"
            text = str(exc).removeprefix(f"speed = {speed:g} rpm: ")
            raise InputError(f"{option} {speed:g} rpm: {text}") from None
    out = check_output_folder("--out", args.out)
    folders = {speed: out if len(speeds) == 1 else out / f"{speed:g}rpm" for speed in speeds}
    for folder in folders.values():
        if folder.exists() and not folder.is_dir():
            raise InputError(f"--out: {folder} is a file; the batch writes each speed to a folder of that name")
    settings = CycleSettings(crankshaft=args.crankshaft, grid=grid, axial_grading=args.axial_grading,
                             step_deg=args.step_deg,
                             max_cycles=args.cycles, cycle_deg=args.degrees, run_in_deg=args.run_in_deg,
                             warmup_cycles=args.warmup_cycles,
                             film_processes=args.film_processes, configuration=CONFIGURATIONS[args.configuration],
                             thermal=args.thermal, bore_compliance=bore_compliance)
    if args.block == "flexible" or (args.bearings == "ehd" and bore_compliance == "computed"):
        from ..geometry.block import load_block
        block_geometry = load_block(engine)  # the engine file's [block] table, the FE the block is built from
        if block_geometry.stl:  # the user's block STL: watertight, in metres (before any meshing)
            from ..geometry.stl import check_stl
            check_stl(block_geometry.stl, block_geometry.block_density, what="block")
    if args.bearings == "ehd" and args.thermal == "film":
        from ..engine import thermal_model
        thermal_model(engine, "film")  # the engine file has the film energy equation's data
    from ..analysis.outputs import check_folder_configuration
    configurations, replace = {}, {}
    for speed in speeds:
        configurations[speed] = {
            "model": str(args.model), "speed_rpm": float(speed), "pressure": pressure_label(args, curves[speed]),
            "crankshaft": args.crankshaft, "bearing_law": args.bearings,
            "grid": list(grid) if args.bearings == "ehd" else None,
            "axial_grading": args.axial_grading if args.bearings == "ehd" else None,
            "modes": (modes or None) if args.crankshaft == "flexible" else 0,  # None: the full basis, known later
            "step_deg": args.step_deg, "run_in_deg": args.run_in_deg, "cycle_deg": args.degrees,
            "configuration": settings.configuration, "block": args.block, "block_mounts": mounts,
            "thermal": args.thermal if args.bearings == "ehd" else None,
            "bore_compliance": bore_compliance if args.bearings == "ehd" else None,
            "oil_temperature_C": engine.main_bearings.supply_temperature - CELSIUS,
            "oil_viscosity_at_supply_Pa_s": engine.oil.viscosity_at_supply}
        option = "--out" if len(speeds) == 1 else f"--out ({speed:g} rpm)"
        if args.resume and args.overwrite:
            raise InputError("--resume and --overwrite: give one (--resume continues the run in --out, "
                             "--overwrite replaces it)")
        replace[speed] = check_folder_configuration(option, folders[speed], configurations[speed], args.overwrite)
    resume = {speed: _resume_state(folders[speed], replace[speed]) for speed in speeds} if args.resume else None
    if resume is not None and all(v == "fresh" for v in resume.values()):
        raise InputError(f"--resume: {out} holds no interrupted run (no checkpoint.pkl of a finished cycle); run "
                         "without --resume")
    if resume is not None:
        replace = {speed: False for speed in speeds}  # the kept cycle stays until the next one is written
    return Plan(engine, speeds, curves, folders, settings, modes, out, replace, configurations, resume)


def _resume_state(folder, has_results) -> str:
    """--resume of one speed: "resume" from its checkpoint, "done" (finished earlier: kept) or "fresh"."""
    from ..mbs.checkpoint import CHECKPOINT
    if (folder / CHECKPOINT).is_file():
        return "resume"
    if has_results and (folder / "summary.json").is_file():
        status = json.loads((folder / "summary.json").read_text()).get("status")
        if status in ("periodic", "not periodic"):
            return "done"
    return "fresh"


CELSIUS = 273.15  # K at 0 deg C


def pressure_label(args, curve) -> str:
    """The pressure entry of a point's meta: the curve's label, or none for the crankshaft alone."""
    return NO_GAS if args.configuration == "crank-only" else curve.label


NO_GAS = "none (crank only: no pistons, no gas)"


def _housing(plan, block, speed):
    """A new housing for one run (its Exudyn items belong to that run's system): None (the rigid block) or the
    flexible block on the planned mounts."""
    if block is None:
        return None
    from ..mbs.flexible_block import flexible_block
    return flexible_block(plan.engine, plan.configurations[speed]["block_mounts"], reduced=block)


def _meta_extra(configuration):
    """The configuration entries the run records in its meta that run_cycles does not set itself."""
    return {k: configuration[k] for k in ("configuration", "oil_temperature_C", "oil_viscosity_at_supply_Pa_s")}


def periodic_state(result, history, tolerance) -> tuple[bool, str]:
    """(periodic?, the words for it) of a finished run."""
    cycles = result.meta["cycles"]
    if not history:  # one cycle: nothing to compare it with
        return False, (f"periodic state not checked ({cycles} cycle; it needs --cycles 2 or more to compare "
                       "two cycles)")
    change = history[-1] * 100.0
    solids = result.meta.get("thermal_solids") or {}
    solid_change = (solids.get("change_K") or [0.0])[-1]
    solid_tolerance = solids.get("tolerance_K", CycleSettings.thermal_tolerance)
    load_ok, solid_ok = history[-1] < tolerance, solid_change < solid_tolerance
    solid_words = ""
    if any(v.get("during_cycle") for v in (solids.get("bearings") or {}).values()):  # films with solids
        solid_words = (f", solid temperatures changed {solid_change:.2f} K {'<' if solid_ok else '>='} "
                       f"{solid_tolerance:g} K")
    if load_ok and solid_ok:
        return True, f"periodic (load change {change:.2f}% < {tolerance * 100:g}%{solid_words})"
    return False, (f"NOT periodic after {cycles} cycles (last load change {change:.2f}% "
                   f"{'<' if load_ok else '>='} {tolerance * 100:g}%{solid_words}; more --cycles may reach it)")


def _point_summary(speed, folder, curve, result=None, info=None, periodic=None, error=None, seconds=0.0):
    row = {"speed_rpm": speed, "folder": str(folder), "pressure": curve.label, "wall_time_s": seconds}
    if error is not None:
        row.update(status="failed", error=error)
        return row
    from ..analysis.cycle import summarize
    history = info["history"]
    power = summarize(result)["friction_power_W"]["total"]
    row.update(status="periodic" if periodic else "not periodic", cycles=int(result.meta["cycles"]),
               last_load_change=history[-1] if history else None,
               friction_power_W=float(power) if math.isfinite(power) else None)
    return row


def _write_batch_summary(plan: Plan, rows) -> Path:
    from ..io import atomic_write_text
    plan.out.mkdir(parents=True, exist_ok=True)
    text = json.dumps({"model": str(plan.engine.source_path), "speeds_rpm": plan.speeds, "points": rows}, indent=2)
    return atomic_write_text(plan.out / "batch_summary.json", text + "\n")


def run(args) -> int:
    from ..errors import Interrupted

    done = []  # (speed, folder) of the finished speeds
    try:
        return _run(args, done)
    except KeyboardInterrupt as exc:
        kept = [f"{speed:g} rpm in {folder}" for speed, folder in done]
        if isinstance(exc, Interrupted) and exc.kept:
            kept.append(exc.kept)
        if isinstance(exc, Interrupted) and exc.kept:
            kept[-1] += " (--resume continues it)"
        raise Interrupted(str(exc) or "interrupted",
                          ("kept: " + "; ".join(kept)) if kept else "no results were written") from None


def _run(args, done) -> int:
    from ..analysis.cycle import print_summary
    from ..mbs.cycle import run_cycles

    plan = plan_run(args)
    batch = len(plan.speeds) > 1
    reduced = None
    if args.crankshaft == "flexible":
        from ..fem.reduced import reduced_crankshaft
        t0 = time.perf_counter()
        print("preparing the flexible crankshaft (FE mesh and Craig-Bampton reduction: minutes the first time, "
              "then read from the cache) ...", file=sys.stderr, flush=True)
        reduced = reduced_crankshaft(plan.engine, modes=plan.modes or None)
        print(f"crankshaft ready ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    block = None
    if args.block == "flexible":
        from ..fem.reduced_block import reduced_block
        t0 = time.perf_counter()
        print("preparing the flexible block (FE mesh and Craig-Bampton reduction: minutes the first time, then "
              "read from the cache) ...", file=sys.stderr, flush=True)
        block = reduced_block(plan.engine)
        print(f"block ready ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    results, rows, codes = [], [], []
    for speed in plan.speeds:
        folder, curve = plan.folders[speed], plan.curves[speed]
        t0 = time.perf_counter()
        state = plan.resume[speed] if plan.resume else "fresh"
        if state == "done":
            from ..analysis.cycle import read_cycle_result
            result = read_cycle_result(folder)
            history = result.meta.get("convergence") or []
            periodic, words = periodic_state(result, history, plan.settings.tolerance)
            print(f"{speed:g} rpm: finished earlier ({words}); kept in {folder}")
            results.append(result)
            done.append((speed, folder))
            codes.append(EXIT_PERIODIC if periodic else EXIT_NOT_PERIODIC)
            if batch:
                rows.append(_point_summary(speed, folder, curve, result, {"history": history}, periodic))
                _write_batch_summary(plan, rows)
            continue
        if state == "resume":
            print(f"{folder}: resuming after its last finished cycle", file=sys.stderr)
        try:
            if plan.replace[speed]:
                print(f"{folder}: the earlier run's result files are replaced when the first cycle is written",
                      file=sys.stderr)
            result, info = run_cycles(plan.engine, speed, curve, law=args.bearings, settings=plan.settings,
                                      out_dir=folder, progress=not args.no_progress, model_path=args.model,
                                      pressure_label=pressure_label(args, curve), reduced=reduced,
                                      housing=_housing(plan, block, speed),
                                      clear_old=plan.replace[speed], checkpoint=True, resume=state == "resume",
                                      meta_extra=_meta_extra(plan.configurations[speed]))
        except KeyboardInterrupt:
            if batch:
                rows.append(_point_summary(speed, folder, curve, error="interrupted",
                                           seconds=time.perf_counter() - t0) | {"status": "interrupted"})
                _write_batch_summary(plan, rows)
            raise
        except Exception as exc:  # noqa: BLE001 - a batch keeps its other points; one point re-raises
            if not batch:
                raise
            print(f"{speed:g} rpm, {curve.label}: FAILED: {exc}", file=sys.stderr)
            rows.append(_point_summary(speed, folder, curve, error=f"{type(exc).__name__}: {exc}",
                                       seconds=time.perf_counter() - t0))
            codes.append(EXIT_FAILED)
            _write_batch_summary(plan, rows)
            continue
        periodic, state = periodic_state(result, info["history"], plan.settings.tolerance)
        print(f"{speed:g} rpm, {curve.label}: {result.meta['cycles']} cycles, {state}, "
              f"{time.perf_counter() - t0:.0f} s")
        if args.bearings == "ehd":
            print_summary(result)
        results.append(result)
        done.append((speed, folder))
        codes.append(EXIT_PERIODIC if periodic else EXIT_NOT_PERIODIC)
        if batch:
            rows.append(_point_summary(speed, folder, curve, result, info, periodic,
                                       seconds=time.perf_counter() - t0))
            _write_batch_summary(plan, rows)
    if batch and results:
        # the batch's plots in --out are of this batch only: an earlier batch's (other speeds) go first
        from ..analysis.outputs import result_files
        for path in result_files(plan.out):
            if path.suffix == ".png":
                path.unlink(missing_ok=True)
    if args.bearings == "ehd" and not args.no_plots and results:
        from ..analysis.cycle_plots import plot_cycle_results
        files = plot_cycle_results(results, plan.out)
        print(f"wrote results and {len(files)} plots to {plan.out}")
    if batch:
        failed = [f"{r['speed_rpm']:g}" for r in rows if r["status"] == "failed"]
        print(f"batch: {len(rows) - len(failed)} of {len(rows)} speeds finished"
              + (f", failed: {', '.join(failed)} rpm" if failed else "")
              + f"; summary in {plan.out / 'batch_summary.json'}")
    if EXIT_FAILED in codes:
        return EXIT_FAILED
    return EXIT_NOT_PERIODIC if EXIT_NOT_PERIODIC in codes else EXIT_PERIODIC
