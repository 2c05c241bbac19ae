"""The ONE mapping from design factors and responses to the simulation's point functions.

``crankehd doe`` evaluates each design point with one of two functions, imported only when a run starts:

* fast mode: ``crankehd.fast.friction_power_point(engine_path, speed_rpm, viscosity_Pa_s,
  radial_clearance_m, motored=False) -> dict`` (rigid-crank bearing loads with the EHD solver alone);
* full mode: ``crankehd.mbs.cycle.friction_power_point`` with the same signature (the coupled cycle, by default
  the model ``crankehd run`` computes: ``CycleSettings()``, the flexible crankshaft on 90x24 films at 0.5 deg, in
  the flexible block with its computed bore compliance).

:func:`simulation_model` says which model a mode runs (recorded in the DoE's summary.json).

Factor names map to the keyword arguments below; each mode's function must return the responses listed for it
in :data:`MODE_RESPONSES`; a result flagged ``converged = 0`` fails its point. Unknown factors or responses, values outside the allowed ranges, and a point function that is
not installed are all reported before any point runs.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import pandas as pd

from ..errors import ConvergenceError, CrankEHDError, InputError
from ..validate import check_range

#: factor name -> (keyword argument of the point function, unit, allowed range in that unit)
FACTOR_KEYWORDS = {
    "speed": ("speed_rpm", "rpm", (50.0, 20000.0)),
    "viscosity": ("viscosity_Pa_s", "Pa s", (1e-4, 1.0)),
    "clearance": ("radial_clearance_m", "m", (1e-6, 1e-3)),
}

#: responses a point function may return -> unit and meaning
RESPONSES = {
    "friction_power": "W, cycle-mean friction power of all main bearings together",
    "friction_power_fluid": "W, its fluid-shear part",
    "friction_power_asperity": "W, its asperity-contact part",
    "min_film_thickness": "m, smallest film thickness over bearings and cycle",
    "max_film_pressure": "Pa, largest film pressure over bearings and cycle",
    "max_asperity_pressure": "Pa, largest asperity contact pressure over bearings and cycle",
}

#: mode -> the responses its point function is documented to return (checked before a run starts)
MODE_RESPONSES = {
    "fast": tuple(RESPONSES),  # crankehd.fast.friction_power_point docstring
    "full": tuple(RESPONSES),  # crankehd.mbs.cycle.friction_power_point (same responses)
}

#: mode -> (module, function) of the point function
EVALUATORS = {
    "fast": ("crankehd.fast", "friction_power_point"),
    "full": ("crankehd.mbs.cycle", "friction_power_point"),
}


def simulation_model(mode: str, options: Mapping | None = None, target: tuple | None = None) -> dict:
    """The model a DoE mode's point function runs with ``options`` (its keywords: grid, step_deg, crankshaft ...),
    as a JSON-able dict: for "full" the CycleSettings entries (``crankehd run``'s defaults where not given) and
    ``same_as_run_default``; for "fast" the screening cycle's grid and step; for a custom evaluator its name."""
    options = dict(options or {})
    if target is not None or mode not in EVALUATORS:
        return {"mode": mode, "evaluator": ":".join(target) if target else None, "options": options}
    if mode == "full":
        from ..mbs.cycle import CycleSettings, doe_settings
        from ..mbs.flexible_block import DEFAULT_BLOCK, bore_compliance_of
        from ..mbs.model import DEFAULT_FLEXIBLE_MODES

        settings = doe_settings(**{k: options.get(k) for k in ("grid", "step_deg", "crankshaft", "max_cycles",
                                                                 "tolerance")})
        default = CycleSettings()
        keys = ("crankshaft", "grid", "axial_grading", "step_deg", "max_cycles", "tolerance", "run_in_deg",
                "cycle_deg")
        model = {k: getattr(settings, k) for k in keys}
        model["grid"] = list(model["grid"])
        model["modes"] = DEFAULT_FLEXIBLE_MODES if settings.crankshaft == "flexible" else 0
        model["block"] = options.get("block") or DEFAULT_BLOCK
        model["bore_compliance"] = bore_compliance_of(model["block"])
        same = all(getattr(settings, k) == getattr(default, k) for k in keys) and model["block"] == DEFAULT_BLOCK
        return {"mode": "full", "description": "coupled multibody cycle to the periodic state (crankehd.mbs)",
                **model, "same_as_run_default": same}
    from ..engine import ENGINE_AXIAL_GRADING
    from ..fast import SCREENING_GRID, SCREENING_STEP_DEG
    return {"mode": "fast", "description": "rigid-crank bearing loads with the EHD films alone (crankehd.fast)",
            "crankshaft": "rigid (loads of the statically determinate split)",
            "grid": list(options.get("grid", SCREENING_GRID)), "axial_grading": ENGINE_AXIAL_GRADING,
            "step_deg": options.get("step_deg", SCREENING_STEP_DEG), "same_as_run_default": False}


def describe_model(model: dict) -> str:
    """One line for the user: which model the points run."""
    if model["mode"] == "full":
        grid = "x".join(str(g) for g in model["grid"])
        # (a model recorded before the block option ran the rigid block, the default then)
        text = (f"full: {model['crankshaft']} crankshaft, {model.get('block', 'rigid')} block, {grid} films"
                f"{_graded(model)}, {model['step_deg']:g} deg steps")
        return text + (" (the crankehd run default)" if model["same_as_run_default"] else
                       " (not the crankehd run default)")
    if model["mode"] == "fast":
        grid = "x".join(str(g) for g in model["grid"])
        return (f"fast: rigid-crank loads + EHD films, {grid}{_graded(model)}, {model['step_deg']:g} deg steps "
                "(screening)")
    return f"custom: {model.get('evaluator')}"


def _graded(model: dict) -> str:
    """" (axially graded R)" for a model on graded films (a model recorded before the option: uniform)."""
    grading = model.get("axial_grading") or 1.0
    return "" if grading == 1.0 else f" (axially graded {grading:g})"


class EvaluatorUnavailable(CrankEHDError, ImportError):
    """The point function of the chosen mode is not installed in this checkout."""


def resolve_evaluator(mode: str, target: tuple | None = None):
    """Import and return the point function of ``mode`` ("fast" or "full"), or ``target`` = (module, function)
    for a user's point function with the same signature (``mode`` is then only a label)."""
    if target is None and mode not in EVALUATORS:
        raise InputError(f"mode = {mode!r}, expected one of {sorted(EVALUATORS)}")
    module_name, function_name = EVALUATORS[mode] if target is None else target
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and module_name.startswith(exc.name):
            raise EvaluatorUnavailable(
                f"{mode} mode needs {module_name}.{function_name}, but module {exc.name} is not available in "
                f"this installation") from None
        raise
    function = getattr(module, function_name, None)
    if not callable(function):
        raise EvaluatorUnavailable(f"{mode} mode needs {module_name}.{function_name}, which does not exist")
    return function


def check_simulation_inputs(factors: Mapping, fixed: Mapping, responses: Sequence[str],
                            mode: str = "full") -> None:
    """Every factor / fixed value known and every keyword covered once; every response known for ``mode``
    (a custom point function may return any response: it is checked when the points come back)."""
    unknown = [name for name in list(factors) + list(fixed) if name not in FACTOR_KEYWORDS]
    if unknown:
        raise InputError(f"unknown factor(s) {unknown}; the simulation's factors are {sorted(FACTOR_KEYWORDS)}")
    both = sorted(set(factors) & set(fixed))
    if both:
        raise InputError(f"{both} given both as factor and as fixed value")
    missing = [name for name in FACTOR_KEYWORDS if name not in factors and name not in fixed]
    if missing:
        raise InputError(f"no value for {missing}: vary it with --factor NAME=LOW:HIGH or hold it with "
                         f"--fixed NAME=VALUE")
    if mode in MODE_RESPONSES:
        bad = [r for r in responses if r not in MODE_RESPONSES[mode]]
        if bad:
            raise InputError(f"unknown response(s) {bad}; the {mode} simulation produces "
                             f"{sorted(MODE_RESPONSES[mode])}")
    for name, value in fixed.items():
        _, unit, (low, high) = FACTOR_KEYWORDS[name]
        check_range(f"fixed {name}", value, low, high, unit=unit)


def check_design_values(design: pd.DataFrame) -> None:
    """Every design point inside the factor's allowed range (a circumscribed CCD can leave the given range)."""
    for name in design.columns:
        _, unit, (low, high) = FACTOR_KEYWORDS[name]
        for label, value in design[name].items():
            check_range(f"design point {label}: {name}", value, low, high, unit=unit)


@dataclass(frozen=True)
class SimulationPoint:
    """Picklable evaluator: maps a design point to the point function's keyword arguments and calls it.

    ``fixed`` holds the values of the simulation inputs that the design does not vary; ``target``
    (module, function) replaces the mode's point function by a user's one with the same signature; ``options``
    ((name, value) pairs, e.g. ``grid``, ``step_deg``) are passed on to the point function as keywords.
    """

    engine_path: str
    mode: str = "fast"
    fixed: tuple = ()
    motored: bool = False
    target: tuple | None = None
    options: tuple = ()

    def keywords(self, point: Mapping) -> dict:
        values = {**dict(self.fixed), **point}
        return {FACTOR_KEYWORDS[name][0]: float(value) for name, value in values.items()}

    def __call__(self, point: dict) -> dict:
        function = resolve_evaluator(self.mode, self.target)
        out = function(self.engine_path, motored=self.motored, **self.keywords(point), **dict(self.options))
        if not isinstance(out, Mapping):
            raise TypeError(f"the {self.mode} point function returned {type(out).__name__}, expected a dict")
        if "converged" in out and not out["converged"]:
            # a cycle that never became periodic is not a response value: fail the point (it is not retried)
            raise ConvergenceError(f"{self.mode} simulation at {point} did not reach a periodic cycle")
        return {str(k): float(v) for k, v in out.items() if _is_number(v)}


def _is_number(value) -> bool:
    """True for scalars (NaN included: the runner reports it); arrays and text are not responses."""
    if isinstance(value, (str, bytes)):
        return False
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True
