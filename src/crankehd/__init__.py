"""crankehd: flexible crank-train multibody simulation with EHD main bearings.

Packages, in the direction data flows:

=============================  ====================================================================================
package / module               job
=============================  ====================================================================================
:mod:`~.config`                the engine file -> :class:`Engine` (declared ranges, provenance)
:mod:`~.config_keys`           the engine file's schema (every table and key) and its strict reader
:mod:`~.geometry`              the crankshaft solid (netgen.occ) and STL surfaces
:mod:`~.fem`                   FE mesh and matrices, free-free modes, Craig-Bampton reduction, modal validation
:mod:`~.loads`                 cylinder pressure, slider-crank kinematics, rigid-crank bearing loads
:mod:`~.ehd`                   the film solver of one main bearing (no Exudyn import)
:mod:`~.engine`                model building from the engine file: bearings, oil, film solvers
:mod:`~.mbs`                   the Exudyn crank train, bearing laws, housing, film pool, the cycle driver
:mod:`~.fast`                  the fast (screening) cycle: rigid-crank loads driving the films, no multibody model
:mod:`~.analysis`              results only: column registry, tables, summaries, plots
:mod:`~.doe`                   designs of experiments, response surfaces, the design runner
:mod:`~.cli`                   the ``crankehd`` command
=============================  ====================================================================================

``errors``, ``validate``, ``io``, ``numba_cache`` and ``blas`` are small shared helpers (error types, input
checks, atomic writes, the Numba cache guard, the BLAS on one thread).
SI units everywhere inside; crank angles in degrees only in ``*_deg`` names.
"""

__version__ = "0.1.0"
