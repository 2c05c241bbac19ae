"""Full multibody cycle of the reference engine: Exudyn crank train (flexible crankshaft) on five EHD main bearings
in the rigid block (``run_cycles`` without a ``housing``).

Run: python examples/cycle.py [OUT_DIR] [--quick]
A coarse, quick setting (36 x 9 film cells, 1 deg step, at most 3 cycles to the periodic state; ``--quick``: the
first 360 deg after a 30 deg run-in, a check that it runs, as the test of the examples runs it) at 1600 rpm fired;
writes the result files and plots to OUT_DIR (default results/example_cycle) and prints the summary table.
The same from the command line:
    crankehd run models/reference_engine.toml --speed 1600 --cycles 3 --grid 36x9 --step-deg 1 --block rigid --out DIR
"""

import sys

from crankehd.analysis.cycle import print_summary
from crankehd.analysis.cycle_plots import plot_cycle_results
from crankehd.config import load_engine
from crankehd.loads import curve_for
from crankehd.mbs.cycle import CycleSettings, run_cycles


def main(out_dir="results/example_cycle", max_cycles=3, quick=False):
    engine = load_engine()
    curve = curve_for(engine, 1600.0)  # the bundled fired curve of the maximum-torque point
    span = {"max_cycles": 1, "cycle_deg": 360.0, "run_in_deg": 30.0} if quick else {"max_cycles": max_cycles}
    settings = CycleSettings(grid=(36, 9), step_deg=1.0, **span)
    result, info = run_cycles(engine, 1600.0, curve, settings=settings, out_dir=out_dir, progress=True)
    print("cycle-to-cycle load change:", ", ".join(f"{c:.2%}" for c in info["history"]))
    print("energy balance of the last cycle (J):", result.meta["energy"])
    print_summary(result)
    plot_cycle_results([result], out_dir)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--quick"]
    main(*args[:1], quick="--quick" in sys.argv[1:])
