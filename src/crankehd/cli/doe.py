"""``crankehd doe MODEL --design box-behnken --factor speed=800:2400 ... --response friction_power --out DIR``.

Builds a design, runs every point with the cycle simulation (``--fast``: rigid-crank loads + EHD only) in local
worker processes or on a Dask cluster (``--scheduler tcp://host:8786``), saves each point as it finishes (a
rerun skips finished points), fits a response surface with ANOVA (full model and backward elimination), plots
every factor pair and compares the coefficients with the study's when the factors are the study's.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ..errors import InputError
from ..mbs.flexible_block import BLOCK_KINDS
from ..validate import check_range
from .checks import check_output_folder

# the study's factor ranges, as the example of an error message
_STUDY_RANGES = {"speed": (800.0, 2400.0), "viscosity": (7.3e-3, 11.9e-3), "clearance": (35e-6, 77e-6)}


def _parse_pairs(items, what: str, with_range: bool) -> dict:
    parsed = {}
    for item in items or []:
        name, sep, rest = item.partition("=")
        name = name.strip()
        if not sep or not name:
            form = "NAME=LOW:HIGH" if with_range else "NAME=VALUE"
            raise InputError(f"{what} {item!r}: expected {form}")
        if name in parsed:
            raise InputError(f"{what} {name!r} given twice")
        try:
            if with_range:
                low, sep2, high = rest.partition(":")
                if not sep2:
                    raise ValueError
                parsed[name] = (float(low), float(high))
            else:
                parsed[name] = float(rest)
        except ValueError:
            form = "LOW:HIGH (numbers)" if with_range else "a number"
            raise InputError(f"{what} {item!r}: the value must be {form}") from None
    return parsed


def register(subparsers) -> None:
    from ..doe.designs import DEFAULT_MAX_POINTS, DESIGNS
    from ..doe.regression import MODELS

    p = subparsers.add_parser("doe", help="design of experiments on the simulation, response surface, ANOVA",
                              description=__doc__)
    p.add_argument("model", help="engine TOML, e.g. models/reference_engine.toml")
    p.add_argument("--design", choices=sorted(DESIGNS), default="box-behnken")
    p.add_argument("--factor", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="a factor and its range in SI units (speed in rpm); repeat for each factor")
    p.add_argument("--fixed", action="append", default=[], metavar="NAME=VALUE",
                   help="value of a simulation input the design does not vary")
    p.add_argument("--response", action="append", default=[], help="response to model (default friction_power)")
    p.add_argument("--out", required=True, help="output folder (points/ holds one JSON file per finished point)")
    p.add_argument("--fast", action="store_true", help="rigid-crank loads + EHD solver only (screening); without "
                   "it every point is the coupled run of 'crankehd run' with its defaults (flexible crankshaft "
                   "and block, 90x24 films, 0.5 deg: minutes per point)")
    p.add_argument("--evaluator", metavar="MODULE:FUNCTION",
                   help="another point function with the same signature (instead of the simulation)")
    p.add_argument("--motored", action="store_true", help="motored cycle (no combustion)")
    p.add_argument("--grid", metavar="NTxNZ", help="film grid per bearing (default: the mode's own, fast 60x12, "
                   "full 90x24 as crankehd run)")
    p.add_argument("--step-deg", type=float, help="crank-angle step (deg) (default: the mode's own, fast 2, full "
                   "0.5 as crankehd run)")
    p.add_argument("--crankshaft", choices=["flexible", "rigid"],
                   help="full mode: the crankshaft (default flexible, as crankehd run)")
    p.add_argument("--block", choices=list(BLOCK_KINDS),
                   help="full mode: the engine block (default flexible with the computed bore compliance, as "
                        "crankehd run; rigid: the assumed Winkler shells)")
    p.add_argument("--model-terms", choices=MODELS, default="2fi", dest="terms",
                   help="regression model (default 2fi: linear + two-factor interactions, as the study)")
    p.add_argument("--alpha", type=float, default=0.05, help="p value above which terms are eliminated")
    p.add_argument("--center-points", type=int, default=1, help="centre runs (box-behnken, central-composite)")
    p.add_argument("--levels", type=int, default=3, help="levels per factor (full-factorial)")
    p.add_argument("--samples", type=int, default=20, help="points (latin-hypercube)")
    p.add_argument("--seed", type=int, default=0, help="random seed (latin-hypercube)")
    p.add_argument("--max-points", type=int, default=DEFAULT_MAX_POINTS, help="refuse larger designs")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (default: local cores)")
    p.add_argument("--workers", type=int, help="local worker processes (default: number of cores)")
    p.add_argument("--retries", type=int, default=2, help="extra attempts for a failed point")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.set_defaults(func=run)


def _design(args, factors):
    from ..doe.designs import make_design

    options = {"max_points": args.max_points}
    if args.design in ("box-behnken", "central-composite"):
        options["center_points"] = args.center_points
    elif args.design == "full-factorial":
        options["levels"] = args.levels
    else:
        options.update(samples=args.samples, seed=args.seed)
    return make_design(args.design, factors, **options)


def _evaluator(args, fixed, mode):
    """The picklable point evaluator; its function is imported and checked here, before any point runs."""
    from ..doe import simulation

    target = None
    if args.evaluator:
        module, sep, function = args.evaluator.partition(":")
        if not sep or not module or not function:
            raise InputError(f"--evaluator {args.evaluator!r}: expected MODULE:FUNCTION")
        target = (module, function)
    simulation.resolve_evaluator(mode, target)
    options = {}
    if args.grid is not None:
        from .run import parse_grid
        options["grid"] = parse_grid(args.grid)
    if args.step_deg is not None:
        options["step_deg"] = check_range("--step-deg", args.step_deg, 0.05, 20.0, unit="deg")
    if args.crankshaft is not None:
        if mode != "full":
            raise InputError(f"--crankshaft {args.crankshaft}: only for the full mode (the --fast screening and "
                             "an --evaluator have their own model)")
        options["crankshaft"] = args.crankshaft
    if args.block is not None:
        if mode != "full":
            raise InputError(f"--block {args.block}: only for the full mode (the --fast screening and an "
                             "--evaluator have their own model)")
        options["block"] = args.block
    return simulation.SimulationPoint(str(Path(args.model).resolve()), mode, tuple(sorted(fixed.items())),
                                      args.motored, target, tuple(sorted(options.items())))


def _check_points_model(out: Path, model: dict) -> None:
    """The points a rerun reuses (``points/``) must come from the same simulation model: ``simulation.json``
    records it when the first run starts; another model is refused (its points would be mixed in)."""
    from ..io import atomic_write_text

    path = out / "simulation.json"
    record = json.loads(json.dumps(model, default=str))
    if path.is_file():
        stored = json.loads(path.read_text())
        if stored != record:
            differ = sorted(k for k in set(stored) | set(record) if stored.get(k) != record.get(k))
            what = "; ".join(f"{k} {stored.get(k)!r} there, {record.get(k)!r} now" for k in differ)
            raise InputError(f"--out = {str(out)!r} holds design points of another simulation model ({what}); "
                             "give a new output folder")
    elif (out / "points").is_dir() and any((out / "points").iterdir()):
        raise InputError(f"--out = {str(out)!r} holds design points of an unrecorded simulation model (an older "
                         "crankehd); give a new output folder")
    else:
        atomic_write_text(path, json.dumps(record, indent=2) + "\n")


def run(args) -> int:
    from ..doe import simulation
    from ..doe.designs import check_factors
    from ..doe.regression import backward_elimination, check_estimable, fit_response_surface
    from ..doe.report import surface_plots, write_design_table, write_fit, write_text
    from ..doe.runner import run_design
    from ..doe.study import compare_coefficients, load_study


    if not Path(args.model).is_file():
        raise InputError(f"MODEL {args.model!r} is not a file")
    if not args.factor:
        from ..doe.simulation import FACTOR_KEYWORDS
        example = " ".join(f"--factor {n}={lo:g}:{hi:g}" for n, (lo, hi) in _STUDY_RANGES.items())
        raise InputError(f"no --factor given: a design varies at least one of {', '.join(FACTOR_KEYWORDS)} "
                         f"(NAME=LOW:HIGH in SI units, speed in rpm; hold the others with --fixed NAME=VALUE), "
                         f"e.g. {example}")
    check_output_folder("--out", args.out)
    factors = check_factors(_parse_pairs(args.factor, "--factor", True))
    fixed = _parse_pairs(args.fixed, "--fixed", False)
    responses = list(dict.fromkeys(args.response or ["friction_power"]))
    mode = "custom" if args.evaluator else ("fast" if args.fast else "full")
    simulation.check_simulation_inputs(factors, fixed, responses, mode)
    check_range("--alpha", args.alpha, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
    check_range("--max-points", args.max_points, 1, None)
    design = _design(args, factors)
    simulation.check_design_values(design)
    check_estimable(design, factors, args.terms)
    evaluate_point = _evaluator(args, fixed, mode)
    out = Path(args.out)
    model = simulation.simulation_model(mode, dict(evaluate_point.options), evaluate_point.target)
    _check_points_model(out, model)

    print(f"{args.design} design: {len(design)} points, factors {', '.join(factors)}; model: "
          f"{simulation.describe_model(model)}" + (f" on {args.scheduler}" if args.scheduler else ""))
    start = time.perf_counter()
    table = run_design(design, evaluate_point, out, scheduler=args.scheduler, workers=args.workers,
                       retries=args.retries, responses=responses, progress=not args.no_progress)
    wall = time.perf_counter() - start
    files = write_design_table(table, out)
    summary = {"model": str(Path(args.model).resolve()), "design": args.design, "mode": mode,
               "simulation": model,
               "factors": factors, "fixed": fixed, "points": len(table), "wall_seconds_this_run": wall,
               "seconds_per_point_mean": float(table["eval_seconds"].mean()),
               "seconds_per_point_max": float(table["eval_seconds"].max()), "responses": {}}
    study = load_study()
    same_as_study = (set(factors) == set(study.factors) and all(
        abs(factors[n][0] - study.factors[n][0]) <= 1e-9 * abs(study.factors[n][0])
        and abs(factors[n][1] - study.factors[n][1]) <= 1e-9 * abs(study.factors[n][1]) for n in factors))
    for response in responses:
        full = fit_response_surface(table, factors, response, model=args.terms)
        reduced = backward_elimination(table, factors, response, model=args.terms, alpha=args.alpha)
        files += write_fit(full, reduced, out)
        files += surface_plots(full, table, out)
        summary["responses"][response] = {"r2": full.r2, "adj_r2": full.adj_r2, "predicted_r2": full.predicted_r2,
                                          "reduced_terms": reduced.terms, "notes": full.notes + reduced.notes}
        print(f"\n{response}: full {args.terms} model")
        print(full.anova.to_string(float_format=lambda v: f"{v:.4g}", na_rep=""))
        print(f"R2 {full.r2:.4f}, adjusted {full.adj_r2:.4f}, predicted "
              + ("undefined" if full.predicted_r2 is None else f"{full.predicted_r2:.4f}"))
        print(f"reduced model terms: {', '.join(reduced.terms)}")
        if response == "friction_power" and same_as_study and args.terms == "2fi":
            compare = compare_coefficients(full, study)  # ours in W -> kW, as the study printed
            from ..doe.report import write_csv
            files.append(write_csv(compare, out / "friction_power_vs_study.csv"))
            print("\ncoded coefficients (kW), ours beside the study's:")
            print(compare.to_string(float_format=lambda v: f"{v:.4g}"))
    files.append(write_text(out / "summary.json", json.dumps(summary, indent=2, default=str)))
    print(f"\n{len(table)} points, {summary['seconds_per_point_mean']:.3g} s per point (mean); "
          f"wrote {len(files)} files to {out}")
    return 0
