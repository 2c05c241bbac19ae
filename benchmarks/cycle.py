"""Wall time of the full multibody cycle (Exudyn crank train, five EHD main bearings, docs/coupling.md) at
1600 rpm, fired, reference engine.

Run: python benchmarks/cycle.py [--grid 90x24] [--step-deg 0.5] [--degrees 720]
     [--crankshaft rigid|flexible] [--modes 20] [--friction-tangent] [--newton-abs-tolerance N]
     [--tangent-every N] [--linear-solver EXUdense|EigenDense] [--film-processes auto|0|1]
     [--min-step-deg D] [--thin-film-ratio R] [--chunk-deg D] [--json FILE] [--speed RPM] [--motored]
     [--thermal film|global|off] [--block flexible|rigid] [--mounts fixed|elastic] [--bore-compliance computed|winkler]
Default: the settings of ``crankehd run`` with no options (read from its argument parser: grid, step, crankshaft,
modes, the flexible block with its computed bore compliance; the coupling and Newton settings are those of
``CycleSettings`` and ``Integrator``), one full 720 deg cycle
after a 20 deg run-in (not timed: Numba compilation, the journals settle). ``--crankshaft flexible --modes 20`` is
the ">= 20 modes" setting (20 free-free elastic modes + 18 static corrections of crankehd.fem); without
``--modes 0`` the full Craig-Bampton basis (66). ``--degrees D`` times only D deg and extrapolates (marked).
Prints: wall and CPU time (measured and per 720 deg), the share in the EHD solver (FilmSolver.evaluate), in
Exudyn and in the glue between them (state read-out, tangent/load set-up), residuals (film solves per bearing)
and tangents per step, Jacobians per step, Exudyn's own timers per step (Jacobian, factorisation, residual), the
peak memory (RSS) and the machine load (uptime) before and after: the machine is shared, so compare changes by
CPU time or by A/B runs taken back to back.
Also prints the results that a speed change must not move (the before/after of the speed brief): cycle-mean
friction power per bearing and in total, and MB5's minimum film thickness, peak film and asperity pressure with
their crank angles (of the timed span; a full cycle with the default 720 deg); ``--json FILE`` saves them with
the timings. ``--min-step-deg 0.5`` switches the thin-film step halving off (step study), ``--thin-film-ratio R``
halves below R x radial clearance instead of 4 composite roughnesses.
Target: <= 60 s per cycle, < 2 GB. Measured numbers: benchmarks/RESULTS.md.
"""

import argparse
import dataclasses
import inspect
import json
import math
import os
import resource
import time

try:
    from crankehd.engine import engine_bearings, film_solvers
except ImportError:  # a tree before crankehd.engine (A/B runs against older commits)
    from crankehd.engine import engine_bearings
    from crankehd.ehd import FilmSolver

    def film_solvers(bearings, oil):
        return [FilmSolver(b, oil) for b in bearings]
try:
    from crankehd.engine import thermal_model
except ImportError:  # a tree before the thermal option: isothermal films only
    def thermal_model(engine, kind):
        if kind != "off":
            raise SystemExit(f"--thermal {kind}: this tree has isothermal films only (--thermal off)")
        return None
from crankehd.analysis.cycle import CycleRecorder, summarize
from crankehd.cli import build_parser
from crankehd.cli import run as cli_run
from crankehd.cli.run import parse_grid
from crankehd.config import load_engine
from crankehd.errors import ConvergenceError
from crankehd.loads import curve_for
from crankehd.mbs.coupling import EHDBearings

try:
    from crankehd.mbs.film_pool import check_film_processes
except ImportError:  # a tree before "auto" (A/B runs against older commits)
    def check_film_processes(value):
        return 1 if str(value) in ("auto", "1") else int(value)
from crankehd.mbs.cycle import run_cycles, sample_rows
from crankehd.mbs.flexible_block import BLOCK_KINDS, DEFAULT_BLOCK, bore_compliance_of
from crankehd.mbs.model import build_crank_train
from crankehd.mbs.simulate import Integrator

RUN_IN_DEG = 20.0
EXUDYN_TIMERS = ("jacobianODE2", "factorization", "ODE2RHS", "massMatrix", "python")


def run_defaults():
    """The settings ``crankehd run MODEL --speed 1600 --out DIR`` uses: its parser's defaults and the keyword
    defaults of :class:`crankehd.mbs.cycle.CycleSettings` that the command does not set."""
    cli = build_parser().parse_args(["run", "MODEL", "--speed", "1600", "--out", "OUT"])
    try:
        from crankehd.mbs.cycle import CycleSettings
        kw = {f.name: getattr(CycleSettings(), f.name) for f in dataclasses.fields(CycleSettings)}
    except ImportError:  # a tree before CycleSettings: run_cycles' keyword defaults
        kw = {k: p.default for k, p in inspect.signature(run_cycles).parameters.items()
              if p.default is not inspect.Parameter.empty}
    # the command maps "no --modes" to its DEFAULT_MODES (0 = the full Craig-Bampton basis)
    modes = cli.modes if cli.modes is not None else getattr(cli_run, "DEFAULT_MODES", None)
    return {"grid": cli.grid, "step_deg": cli.step_deg, "crankshaft": cli.crankshaft, "modes": modes,
            "thermal": getattr(cli, "thermal", "off"),
            "tangent_every": kw["tangent_every"], "film_processes": str(kw.get("film_processes", 0))}


def child_usage(law):
    """(CPU s, peak RSS MB) of the film processes of ``law`` so far (/proc, summed), (0, 0) without one."""
    cpu = rss = 0.0
    for process, _ in film_processes(law):
        c, r = _process_usage(process.process.pid)
        cpu, rss = cpu + c, rss + r
    return cpu, rss


def film_processes(law):
    """[(FilmProcess, bearing indices)] of ``law`` (also on trees with a single ``law.process``)."""
    if hasattr(law, "processes"):
        return law.processes
    return [(law.process, law.remote)] if getattr(law, "process", None) is not None else []


def _process_usage(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    rss = 0.0
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                rss = int(line.split()[1]) / 1024.0
    return cpu, rss


def uptime():
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def exudyn_timers(solver):
    """Exudyn's accumulated solver timers (s); zeros in exudynCPPfast, which has no timers."""
    t = solver.timer
    return {k: float(getattr(t, k)) for k in EXUDYN_TIMERS}


def main():
    d = run_defaults()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default=d["grid"])
    ap.add_argument("--step-deg", type=float, default=d["step_deg"])
    ap.add_argument("--degrees", type=float, default=720.0)
    ap.add_argument("--crankshaft", choices=["rigid", "flexible"], default=d["crankshaft"])
    ap.add_argument("--modes", type=int, default=d["modes"])
    ap.add_argument("--tangent-every", type=int, default=d["tangent_every"])
    ap.add_argument("--newton-abs-tolerance", type=float, default=None,
                    help="Newton residual tolerance (N), default that of Integrator")
    ap.add_argument("--linear-solver", default=None, help="Exudyn linear solver, default that of Integrator")
    ap.add_argument("--film-processes", choices=["auto", "0", "1", "2"], default=d["film_processes"],
                    help="1: the films of MB2-MB4 in a second process (crankehd.mbs.film_pool); auto: "
                         "1 on a second core (the default of crankehd run)")
    ap.add_argument("--thermal", choices=["film", "global", "off"], default=d["thermal"],
                    help="the films' thermal model (crankehd.engine.thermal_model), default that of crankehd run")
    ap.add_argument("--min-step-deg", type=float, default=None, help="smallest step (deg), Integrator default")
    ap.add_argument("--thin-film-ratio", type=float, default=None,
                    help="halve the step below this x radial clearance (Integrator default: 4 roughnesses)")
    ap.add_argument("--json", default=None, help="write timings and results to this file")
    ap.add_argument("--speed", type=float, default=1600.0, help="crank speed (rpm); the benchmark is 1600")
    ap.add_argument("--chunk-deg", type=float, default=None, help="step-control chunk (deg), Integrator default")
    ap.add_argument("--halvings", type=int, default=None,
                    help="step halvings below the thin-film threshold, its half, ... (Integrator default 1)")
    ap.add_argument("--motored", action="store_true", help="motored instead of fired (step studies)")
    ap.add_argument("--friction-tangent", action="store_true",
                    help="add the finite-difference friction row and spin column to the connector tangent")
    ap.add_argument("--block", choices=list(BLOCK_KINDS), default=DEFAULT_BLOCK,
                    help="the Craig-Bampton block (crankehd.fem.reduced_block, cached; the default of crankehd "
                         "run), or the shells on ground")
    ap.add_argument("--bore-compliance", choices=["winkler", "computed"], default=None,
                    help="the bores' compliance (default: the one that goes with --block, as in crankehd run)")
    ap.add_argument("--mounts", choices=["fixed", "elastic"], default="fixed", help="the flexible block's mounts")
    args = ap.parse_args()
    grid = parse_grid(args.grid)
    engine = load_engine()
    curve = curve_for(engine, args.speed, motored=args.motored)
    reduced = None
    if args.crankshaft == "flexible":
        from crankehd.fem.reduced import reduced_crankshaft
        reduced = reduced_crankshaft(engine, modes=args.modes or None)
    bearings, oil = engine_bearings(engine, grid=grid,
                                    bore_compliance=args.bore_compliance or bore_compliance_of(args.block))
    housing = None
    if args.block == "flexible":
        from crankehd.mbs.flexible_block import flexible_block
        housing = flexible_block(engine, args.mounts)
    model = build_crank_train(engine, curve, args.speed, start_angle_deg=-RUN_IN_DEG, crankshaft=args.crankshaft,
                              reduced=reduced, housing=housing)
    thermal = {} if args.thermal == "off" else {"thermal": thermal_model(engine, args.thermal)}
    law = EHDBearings(film_solvers(bearings, oil, **thermal), friction_tangent=args.friction_tangent,
                      tangent_every=args.tangent_every, film_processes=check_film_processes(args.film_processes))
    options = {}
    if args.newton_abs_tolerance is not None:
        options["newton_abs_tolerance"] = args.newton_abs_tolerance
    if args.linear_solver is not None:
        options["linear_solver"] = args.linear_solver
    if args.min_step_deg is not None:
        options["min_step_deg"] = args.min_step_deg
    if args.thin_film_ratio is not None:
        options["thin_film_ratio"] = args.thin_film_ratio
    if args.chunk_deg is not None:
        options["chunk_deg"] = args.chunk_deg
    if args.halvings is not None:
        options["halvings"] = args.halvings
    integ = Integrator(model, law, step_deg=args.step_deg, **options)
    try:
        integ.advance(RUN_IN_DEG)  # run-in (Numba compilation, the journals settle), not timed
    except ConvergenceError as exc:
        print("  FAILED in the 20 deg run-in:", str(exc).replace("\n", " ")[:900])
        return 1
    e0, g0, x0, c0, s0 = law.time_ehd, law.time_glue, integ.time_exudyn, law.calls, len(integ.samples)
    qw0 = getattr(law, "quiet_wait", 0.0)
    tg0, j0, tm0 = law.tangents, integ.solver.it.newtonJacobiCount, exudyn_timers(integ.solver)
    load0 = uptime()
    t0, cpu0, child0 = time.perf_counter(), time.process_time(), child_usage(law)[0]
    failed = None
    try:
        integ.advance(args.degrees)
    except ConvergenceError as exc:  # report what ran
        failed = str(exc).split(" (")[0]
        print("  error:", str(exc).replace("\n", " ")[:900])
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    # load-independent estimate of the wall time on a quiet machine: this process's CPU time plus the waits for
    # the film processes that their measured CPU times imply (EHDBearings.quiet_wait)
    quiet = cpu + getattr(law, "quiet_wait", 0.0) - qw0
    child_cpu, child_mem = child_usage(law)
    child_cpu -= child0
    cpu += child_cpu
    ehd, glue = law.time_ehd - e0, law.time_glue - g0
    exudyn = (integ.time_exudyn - x0) - ehd - glue
    other = wall - (integ.time_exudyn - x0)
    steps = max(len(integ.samples) - s0, 1)
    tm = {k: (v - tm0[k]) / steps * 1e3 for k, v in exudyn_timers(integ.solver).items()}
    n = len(bearings)
    done_deg = math.degrees(integ.t * model.omega) - RUN_IN_DEG
    partial = done_deg < 720.0 - 1e-6
    scale = 720.0 / max(done_deg, 1e-9)
    mem = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0 + child_mem
    modes = model.flexible[0].n_modes if model.flexible is not None else 0
    print(f"full cycle, {args.speed:g} rpm {'motored' if args.motored else 'fired'}, {args.crankshaft} crank ({modes} modal coordinates), grid "
          f"{grid[0]}x{grid[1]}, step {args.step_deg:g} deg, tangent every {law.tangent_every} steps, Newton "
          f"tolerance {integ.settings.timeIntegration.newton.absoluteTolerance:g} N, linear solver "
          f"{integ.settings.linearSolver.solverType}, friction tangent {'on' if law.friction_tangent else 'off'}, "
          f"block {args.block}{' (' + args.mounts + ' mounts)' if args.block == 'flexible' else ''}, bore "
          f"compliance {args.bore_compliance or bore_compliance_of(args.block)}, "
          f"thermal {args.thermal}, film processes {args.film_processes}: "
          + (f"{1 + len(film_processes(law))} ("
             + "; ".join("MB" + ", MB".join(str(i + 1) for i in g) for _, g in film_processes(law))
             + " in the others; CPU and memory: all)" if film_processes(law) else "1"))
    if failed:
        print(f"  FAILED after {done_deg:.0f} deg: {failed}")
    print(f"  measured {done_deg:g} deg: {wall:.1f} s wall, {cpu:.1f} s CPU, {steps} steps "
          f"({wall / steps * 1e3:.1f} ms/step), {(law.calls - c0) / n / steps:.2f} residuals (film solves per "
          f"bearing) per step, {(law.tangents - tg0) / n / steps:.2f} tangents per bearing per step, "
          f"{(integ.solver.it.newtonJacobiCount - j0) / steps:.2f} Jacobians per step")
    if done_deg >= 10.0:
        print(f"  per 720 deg cycle{' (extrapolated)' if partial else ''}: {wall * scale:.1f} s wall, "
              f"{cpu * scale:.1f} s CPU   (target 60 s: ratio {wall * scale / 60.0:.2f} wall, "
              f"{cpu * scale / 60.0:.2f} CPU)")
        print(f"  quiet-machine estimate (this process's CPU + the waits the film processes' CPU times imply): "
              f"{quiet * scale:.1f} s per cycle (ratio {quiet * scale / 60.0:.2f})")
    print(f"  shares: EHD solver {ehd / wall:.1%}, Exudyn {exudyn / wall:.1%}, glue {glue / wall:.1%}, "
          f"recording/other {other / wall:.1%}")
    # Exudyn's "python" timer holds every user function: the coupling (EHD + glue) and the rest (recording and
    # film commit in the post-step function, gas loads, drive law), which is inside the "Exudyn" share above
    user = max(tm["python"] - (ehd + glue) / steps * 1e3, 0.0)
    print(f"  per step: EHD {ehd / steps * 1e3:.1f} ms ({ehd / max(law.calls - c0, 1) * 1e3:.2f} ms per film "
          f"solve), Exudyn {exudyn / steps * 1e3:.1f} ms (of it by Exudyn's timers: Jacobian "
          f"{tm['jacobianODE2']:.1f}, factorisation {tm['factorization']:.1f}, residuals {tm['ODE2RHS']:.1f}, "
          f"mass matrix {tm['massMatrix']:.1f}, Python recording/commit/loads {user:.1f}), glue "
          f"{glue / steps * 1e3:.1f} ms")
    print(f"  peak memory (RSS{', both processes' if child_mem else ''}) {mem:.0f} MB   (target < 2048 MB)")
    print(f"  chunks repeated with a smaller step: {integ.chunks_repeated}")
    print(f"  machine load (uptime 1/5/15 min): before {load0}, after {uptime()}  (2 cores, shared)")
    summary = results(integ, model, law, engine, s0)
    law.close()
    p = summary["friction_power_W"]
    b5 = summary["bearings"][str(n)]
    print(f"  results of the timed span: friction power (W) total {p['total']:.2f}, "
          + ", ".join(f"MB{b} {p[str(b)]:.2f}" for b in range(1, n + 1)))
    print(f"  MB{n}: h_min {b5['min_film_thickness_m'] * 1e6:.4f} \u00b5m "
          f"at {b5['min_film_thickness_crank_angle_deg']:.1f} deg, "
          f"p_max {b5['max_film_pressure_Pa'] / 1e6:.2f} MPa at {b5['max_film_pressure_crank_angle_deg']:.1f} deg, "
          f"p_asp {b5['max_asperity_pressure_Pa'] / 1e6:.2f} MPa "
          f"at {b5['max_asperity_pressure_crank_angle_deg']:.1f} deg")
    if args.json:
        out = {"args": vars(args), "wall_s": wall, "cpu_s": cpu, "quiet_estimate_s": quiet, "steps": steps, "ehd_s": ehd, "glue_s": glue,
               "exudyn_s": exudyn, "degrees": done_deg, "peak_memory_MB": mem, "summary": summary,
               "load_before": load0, "load_after": uptime()}
        with open(args.json + ".tmp", "w") as f:
            json.dump(out, f, indent=1, default=float)
        os.replace(args.json + ".tmp", args.json)
    return 0


def results(integ, model, law, engine, first):
    """crankehd.analysis.cycle.summarize of the samples from index ``first`` on (the timed span)."""
    recorder = CycleRecorder(model.speed_rpm if hasattr(model, "speed_rpm") else 1600.0)
    for sample in integ.samples[first:]:
        sample_rows(recorder, sample, model, law, engine.main_bearings.radial_clearance)
    return summarize(recorder.result({"mode": "full"}))


if __name__ == "__main__":
    raise SystemExit(main())
