"""The reduced (CMS) crankshaft for the multibody model, its disk cache and its Exudyn body.

``reduced_crankshaft(engine)`` builds (or loads from the cache) the Hurty-Craig-Bampton model of the engine's
crankshaft; ``add_to_mbs(mbs, reduced)`` adds it to an Exudyn system as ``ObjectFFRFreducedOrder`` with one
``MarkerSuperElementRigid`` per interface, centred on the axis. Frame: see :mod:`crankehd.geometry`.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..blas import one_blas_thread
from ..errors import InputError
from ..io import atomic_write
from ..geometry import INTERFACE_NAMES, CrankshaftGeometry, build_solid, load_geometry
from ..geometry.stl import check_stl, mesh_stl
from . import model as _model
from .cms import craig_bampton, reduced_free_free_frequencies
from .interfaces import Interface, make_interface
from .model import FEModel, MassProperties, assemble, mesh_solid
from .modes import CholeskyShiftInverse, free_free_modes

DEFAULT_MESH_SIZE = 0.015  # m; converged to < 1% on the first five modes (benchmarks/crankshaft.py --study)
DEFAULT_FIXED_INTERFACE_MODES = 6
N_CHECK_MODES = 5  # elastic modes compared between the full and the reduced model
CACHE_VERSION = 5  # bump when the reduction or the mesh settings change
FIXED_INTERFACE_METHOD = "ritz"  # see crankehd.fem.cms.craig_bampton


def cache_dir() -> Path:
    """``$CRANKEHD_CACHE`` or ``~/.cache/crankehd``."""
    return Path(os.environ.get("CRANKEHD_CACHE") or Path.home() / ".cache" / "crankehd")


def axis_points(g: CrankshaftGeometry) -> dict:
    """Axis point (m, body frame at crank angle 0) of every interface."""
    pts = {f"MB{i}": (0.0, 0.0, g.main_bearing_z(i)) for i in range(1, g.n_main + 1)}
    pts.update({f"PIN{j}": (*g.pin_xy(j), g.pin_z(j)) for j in range(1, 5)})
    pts["NOSE"] = (0.0, 0.0, g.nose_interface_z())
    pts["FLANGE"] = (0.0, 0.0, g.flange_interface_z())
    return {k: np.array(v, float) for k, v in pts.items()}


STL_RADIAL_TOLERANCE = 2e-3  # m; a faceted STL cylinder sags inwards by r (1 - cos(pi / n)), 0.3 mm at 25 facets


def interface_node_sets_by_position(g: CrankshaftGeometry, fe: FEModel, tol: float = STL_RADIAL_TOLERANCE) -> dict:
    """Interface node sets found from positions (for a user's STL, which has no named band faces).

    An STL has no band edges for the mesh to follow, and a narrow band on an unstructured mesh catches a few
    triangles on one side of the journal (measured: weighted centres up to 36 mm off the axis with 8-24
    nodes). So each set is every surface triangle whose centroid lies on the cylindrical land of its journal,
    pin or nose (between the fillets, 0.5 mm clear of them, radius within ``tol`` m of the TOML's) with all
    its nodes; the flange set is the triangles on the rear face. Interpolating (RBE3) interfaces over the whole
    land do not stiffen the shaft (docs/coupling.md, trap 1 of the Craig-Bampton body, is about rigid ones).
    """
    trigs3 = fe.surface_trigs3()
    centroid = fe.nodes[trigs3].mean(axis=1)
    radii = {f"MB{i}": g.main_journal_diameter / 2 for i in range(1, g.n_main + 1)}
    radii.update({f"PIN{j}": g.crankpin_diameter / 2 for j in range(1, 5)})
    radii["NOSE"] = g.nose_diameter / 2
    sets = {}
    for name, pt in axis_points(g).items():
        if name == "FLANGE":
            sel = np.abs(centroid[:, 2] - pt[2]) < 1e-4
        else:
            if name.startswith("PIN"):
                half = g.crankpin_width / 2.0 - g.pin_fillet_radius
            elif name.startswith("MB"):
                half = g.journal_width(int(name[2:])) / 2.0 - g.main_fillet_radius
            else:
                half = g.nose_length / 2.0
            half -= 5e-4
            rad = np.hypot(centroid[:, 0] - pt[0], centroid[:, 1] - pt[1])
            sel = (np.abs(centroid[:, 2] - pt[2]) <= half) & (np.abs(rad - radii[name]) < tol)
        nodes = np.unique(trigs3[sel].ravel())
        if nodes.size < 12:
            raise InputError(f"{g.source}: the mesh has only {nodes.size} surface nodes at interface {name} (axis "
                             f"point {pt.tolist()} m, radius {radii.get(name, 0.0)} m); does the STL match the "
                             "TOML's dimensions?")
        sets[name] = nodes
    return sets


STL_LOCAL_SIZE_FACTOR = 0.4  # local tet size at the journal and pin ends, times mesh_size


def stl_local_sizes(g: CrankshaftGeometry, mesh_size: float) -> np.ndarray:
    """Local mesh sizes (rows x, y, z, h in m) on the circles where the journals and pins meet the webs.

    netgen's STL mesher keeps the tets at ``mesh_size`` at these fillets, where the parametric mesh follows
    the curvature; the stiffness of the throws is decided there. Measured on the coarse test geometry at
    0.02 m tets: first five modes 2.0-4.1 % above the parametric model's without, 1.2-2.6 % with h = 0.4 x
    mesh_size (24k instead of 13k nodes; uniform 0.01 m tets, 39k nodes: 1.3-2.5 %).
    """
    h = STL_LOCAL_SIZE_FACTOR * mesh_size
    rows = []
    circles = [((0.0, 0.0), g.main_journal_diameter / 2.0, g.main_bearing_z(i), g.journal_width(i))
               for i in range(1, g.n_main + 1)]
    circles += [(g.pin_xy(j), g.crankpin_diameter / 2.0, g.pin_z(j), g.crankpin_width) for j in range(1, 5)]
    for (cx, cy), radius, zc, width in circles:
        n = max(16, int(np.ceil(2.0 * np.pi * radius / h)))
        t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
        for z in (zc - width / 2.0, zc + width / 2.0):
            rows.append(np.column_stack([cx + radius * np.cos(t), cy + radius * np.sin(t), np.full(n, z),
                                         np.full(n, h)]))
    return np.vstack(rows)


def build_fe_model(g: CrankshaftGeometry, mesh_size: float, stl=None) -> tuple[FEModel, dict, dict]:
    """Mesh and assemble the crankshaft (parametric solid, or a user's STL). Returns (fe, interfaces, seconds)."""
    times = {}
    t0 = time.perf_counter()
    if stl is None:
        solid = build_solid(g)
        times["geometry_s"] = time.perf_counter() - t0
        ngmesh = mesh_solid(solid, mesh_size)
    else:
        check_stl(stl, g.density)
        times["geometry_s"] = time.perf_counter() - t0
        ngmesh = mesh_stl(stl, mesh_size, local_sizes=stl_local_sizes(g, mesh_size))
    times["mesh_s"] = time.perf_counter() - t0 - times["geometry_s"]
    fe = assemble(ngmesh, g.density, g.youngs_modulus, g.poissons_ratio, mesh_size)
    times["assembly_s"] = sum(fe.timings.values())
    named = all(n in fe.node_sets for n in INTERFACE_NAMES)
    sets = fe.node_sets if named else interface_node_sets_by_position(g, fe)
    trigs3 = fe.surface_trigs3()
    # position-found sets (STL) get area weights balanced so the ring's weighted centre is on the axis
    interfaces = {name: make_interface(fe.nodes, trigs3, sets[name], pt, centre_on_axis=not named)
                  for name, pt in axis_points(g).items()}
    return fe, interfaces, times


@dataclass(frozen=True, eq=False)
class ReducedCrankshaft:
    """Craig-Bampton model of a crankshaft (SI units; body frame = block frame at crank angle 0).

    Attributes: ``geometry``; ``mesh_size`` (m); ``nodes`` (n x 3, m); ``trigs6`` surface triangles; sparse
    full ``M`` (kg) and ``K`` (N/m) in Exudyn dof order; ``modes`` (3n x n_modes basis); ``interfaces``
    name -> :class:`~crankehd.fem.interfaces.Interface` (nodes, weights, axis_point, offset) for MB1..MB5,
    PIN1..PIN4, NOSE, FLANGE; ``mass_properties``; ``full_frequencies`` and ``reduced_frequencies`` (Hz, the
    free-free elastic ones, ascending); ``full_labels`` (mode types); ``timings`` (s); ``cache_file``;
    ``reduction`` ("craig-bampton", or "free-free modes + static correction" for ``modes=N``, whose first N
    ``reduced_frequencies`` are the kept modes and the rest the Ritz frequencies of the ``n_static_modes``
    correction vectors).
    """
    geometry: CrankshaftGeometry
    mesh_size: float
    nodes: np.ndarray
    tets: np.ndarray
    trigs6: np.ndarray
    M: sp.csr_matrix
    K: sp.csr_matrix
    modes: np.ndarray
    n_constraint_modes: int
    interfaces: dict
    mass_properties: MassProperties
    full_frequencies: np.ndarray
    full_labels: tuple
    reduced_frequencies: np.ndarray
    timings: dict = field(default_factory=dict)
    cache_file: str = ""
    ffrf_data: dict = field(default_factory=dict, repr=False)  # FFRF invariants (see ffrf_invariants)
    n_static_modes: int = 0  # static-correction vectors of a secondary reduction (see reduced_crankshaft)
    reduction: str = "craig-bampton"  # or "free-free modes + static correction" (secondary reduction)

    @property
    def n_modes(self) -> int:
        """Number of flexible (modal) coordinates of the reduced body."""
        return self.modes.shape[1]

    def fem_interface(self):
        """An ``exudyn.FEM.FEMinterface`` holding nodes, surface, M, K and the Craig-Bampton basis."""
        from exudyn.FEM import FEMinterface

        fem = FEMinterface()
        fem.nodes = {"Position": self.nodes}
        fem.elements = [{"Name": "crankshaft", "Tet4": self.tets}]
        fem.massMatrix = self.M
        fem.stiffnessMatrix = self.K
        t6 = self.trigs6
        trigs3 = np.vstack([t6[:, [0, 3, 5]], t6[:, [3, 1, 4]], t6[:, [3, 4, 5]], t6[:, [5, 4, 2]]])
        fem.surface = [{"Name": "meshSurface", "Trigs": trigs3, "Trigs6": t6}]
        fem.nodeSets = [{"Name": n, "NodeNumbers": i.nodes, "NodeWeights": i.weights, "type": "boundary"}
                        for n, i in self.interfaces.items()]
        fem.modeBasis = {"matrix": self.modes, "type": "HCBmodes"}
        fem.eigenValues = np.zeros(self.n_modes)
        fem.metaData["source"] = "crankehd.fem (NGsolve second-order tets, RBE3 Craig-Bampton)"
        return fem


def _cache_key(g: CrankshaftGeometry, mesh_size: float, n_fixed: int, stl) -> str:
    data = {"geometry": g.fingerprint(), "mesh_size": round(mesh_size, 9), "n_fixed": n_fixed,
            "mesh_settings": [_model.MESH_CURVATURE_SAFETY, _model.MESH_SEGMENTS_PER_EDGE, _model.MESH_GRADING],
            "fixed_interface_method": FIXED_INTERFACE_METHOD, "version": CACHE_VERSION}
    if stl is not None:
        data["stl"] = hashlib.sha256(Path(stl).read_bytes()).hexdigest()
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:20]


def _save(path: Path, r: ReducedCrankshaft) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {"nodes": r.nodes, "tets": r.tets, "trigs6": r.trigs6, "modes": r.modes,
              "full_frequencies": r.full_frequencies, "reduced_frequencies": r.reduced_frequencies,
              "mass": np.array([r.mass_properties.mass]), "cg": r.mass_properties.centre_of_gravity,
              "inertia": r.mass_properties.inertia_cg}
    for name, A in (("M", r.M), ("K", r.K)):
        arrays[f"{name}_data"], arrays[f"{name}_indices"], arrays[f"{name}_indptr"] = A.data, A.indices, A.indptr
    for name, itf in r.interfaces.items():
        for k, v in itf._asdict().items():
            arrays[f"itf_{name}_{k}"] = v
    for k, v in r.ffrf_data.items():
        arrays[f"ffrf_{k}"] = v
    meta = {"mesh_size": r.mesh_size, "n_constraint_modes": r.n_constraint_modes, "labels": list(r.full_labels),
            "interfaces": list(r.interfaces), "timings": r.timings, "n_static_modes": r.n_static_modes,
            "reduction": r.reduction}
    arrays["meta"] = np.array(json.dumps(meta))
    _write_npz(path, arrays)


def _write_npz(path: Path, arrays: dict) -> None:
    """Write arrays to an .npz file atomically (temp file + rename)."""
    def writer(tmp):
        with open(tmp, "wb") as fh:  # a file object: np.savez would append .npz to a name
            np.savez(fh, **arrays)

    atomic_write(path, writer)


def _load(path: Path, g: CrankshaftGeometry) -> ReducedCrankshaft:
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        n = 3 * z["nodes"].shape[0]
        mats = {m: sp.csr_matrix((z[f"{m}_data"], z[f"{m}_indices"], z[f"{m}_indptr"]), shape=(n, n))
                for m in ("M", "K")}
        interfaces = {name: Interface(*(z[f"itf_{name}_{k}"] for k in Interface._fields))
                      for name in meta["interfaces"]}
        mp = MassProperties(float(z["mass"][0]), z["cg"], z["inertia"])
        return ReducedCrankshaft(geometry=g, mesh_size=meta["mesh_size"], nodes=z["nodes"], tets=z["tets"],
                                 trigs6=z["trigs6"], M=mats["M"], K=mats["K"], modes=z["modes"],
                                 n_constraint_modes=meta["n_constraint_modes"], interfaces=interfaces,
                                 mass_properties=mp, full_frequencies=z["full_frequencies"],
                                 full_labels=tuple(meta["labels"]), reduced_frequencies=z["reduced_frequencies"],
                                 timings=meta["timings"], cache_file=str(path),
                                 ffrf_data={k: z[f"ffrf_{k}"] for k in FFRF_KEYS if f"ffrf_{k}" in z},
                                 n_static_modes=meta.get("n_static_modes", 0),
                                 reduction=meta.get("reduction", "craig-bampton"))


def reduced_crankshaft(engine, mesh_size: float | None = None, fixed_interface_modes: int | None = None,
                       cache: bool = True, stl=None, geometry: CrankshaftGeometry | None = None,
                       modes: int | None = None, static_correction: bool = True) -> ReducedCrankshaft:
    """Craig-Bampton model of the engine's crankshaft, from the disk cache when it exists.

    Parameters
    ----------
    engine : path of an engine TOML or a ``crankehd.config.Engine`` (its ``[crankshaft]`` and
        ``[crankshaft_geometry]`` tables); ignored when ``geometry`` is given.
    mesh_size : tetrahedron size (m), default :data:`DEFAULT_MESH_SIZE`; valid 0.002-0.05.
    fixed_interface_modes : interior (fixed-interface Ritz) vectors on top of the 60 constraint modes (default 6).
    cache : read/write ``cache_dir()/crankshaft-<hash>.npz`` keyed by geometry, mesh and material.
    stl : optional path of the user's own watertight STL (m) to mesh instead of the parametric solid; the
        TOML must then give its axis positions (pitch, crank radius, diameters).
    modes : optional secondary reduction for a small multibody body (default None: the Craig-Bampton basis).
        With ``modes=N`` the basis is the CB model's lowest N free-free elastic modes plus, if
        ``static_correction``, one residual-flexibility vector per unit radial force (x and y) at MB1..MB5 and
        PIN1..PIN4 (18; see :func:`crankehd.fem.cms.secondary_reduction`): N + 18 modal coordinates. It keeps
        the CB model's lowest N frequencies and its static response to radial bearing and pin forces; that
        CB model gets max(6, N) interior vectors unless ``fixed_interface_modes`` is given, so its N lowest
        modes are accurate (the interior vectors serve as many modes as there are of them). The
        body frame is then the mean-axis frame (free-free basis) instead of the MB1 ring. Valid 1 <= N <= the
        CB model's elastic modes (66 by default). Cached next to the CB model.

    Raises InputError on bad input, ConvergenceError if an eigen-solve fails. The reduced model's first five
    elastic frequencies are checked against the full model's (they must agree within 1%).
    """
    g = geometry or load_geometry(engine)
    if modes is not None:
        # the load-dependent interior vectors serve as many modes as there are vectors (measured at 0.025 m:
        # with 6, CB modes 7-20 were 0.7-20 % high; with 20, modes 1-15 within 0.01 %, 16-20 within 0.5 %)
        n_base = max(DEFAULT_FIXED_INTERFACE_MODES, int(modes)) if fixed_interface_modes is None \
            else fixed_interface_modes
        base = reduced_crankshaft(engine, mesh_size, n_base, cache, stl, g)
        return _secondary(base, int(modes), bool(static_correction), cache)
    mesh_size = DEFAULT_MESH_SIZE if mesh_size is None else float(mesh_size)
    n_fixed = DEFAULT_FIXED_INTERFACE_MODES if fixed_interface_modes is None else int(fixed_interface_modes)
    path = cache_dir() / f"crankshaft-{_cache_key(g, mesh_size, n_fixed, stl)}.npz"
    if cache and path.is_file():
        t0 = time.perf_counter()
        try:
            r = _load(path, g)
            r.timings["cache_load_s"] = time.perf_counter() - t0
            return r
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file is rebuilt
    with one_blas_thread():  # small dense products beside other processes (crankehd.blas)
        r = _build(g, mesh_size, n_fixed, stl, path if cache else None)
    if cache:
        _save(path, r)
    return r


def _build(g: CrankshaftGeometry, mesh_size: float, n_fixed: int, stl, path) -> ReducedCrankshaft:
    """Mesh, FE, full modes, Craig-Bampton basis and FFRF invariants, with the 1 % check (see reduced_crankshaft)."""
    fe, interfaces, times = build_fe_model(g, mesh_size, stl)
    t0 = time.perf_counter()
    inverse = CholeskyShiftInverse(fe)
    full, _ = free_free_modes(fe, 6 + N_CHECK_MODES + 1, inverse=inverse, tol=1e-9)
    times["eigen_s"] = time.perf_counter() - t0
    times["eigen_solves"] = inverse.n_solves
    t1 = time.perf_counter()
    hcb = craig_bampton(fe, list(interfaces.values()), n_fixed, inverse, method=FIXED_INTERFACE_METHOD)
    red = reduced_free_free_frequencies(fe.M, fe.K, hcb.basis, fe.nodes)
    times["reduction_s"] = time.perf_counter() - t1
    times["reduction_solves"] = inverse.n_solves - times["eigen_solves"]
    t1 = time.perf_counter()
    ffrf = ffrf_invariants(fe.M, fe.K, hcb.basis, fe.nodes)
    times["ffrf_invariants_s"] = time.perf_counter() - t1
    el = full.elastic
    r = ReducedCrankshaft(geometry=g, mesh_size=mesh_size, nodes=fe.nodes, tets=fe.tets, trigs6=fe.trigs6,
                          M=fe.M, K=fe.K, modes=hcb.basis, n_constraint_modes=hcb.n_constraint_modes,
                          interfaces=interfaces, mass_properties=fe.mass_properties(),
                          full_frequencies=full.frequencies[el], full_labels=tuple(full.labels[i] for i in el),
                          reduced_frequencies=red[red > 1.0], timings=times, cache_file=str(path) if path else "",
                          ffrf_data=ffrf)
    dev = r.reduced_frequencies[:N_CHECK_MODES] / r.full_frequencies[:N_CHECK_MODES] - 1.0
    if np.max(np.abs(dev)) > 0.01:
        raise InputError(f"reduced crankshaft: first {N_CHECK_MODES} elastic frequencies deviate up to "
                         f"{100 * np.max(np.abs(dev)):.2f}% from the full model (allowed 1%); raise "
                         f"fixed_interface_modes (now {n_fixed})")
    return r


STATIC_CORRECTION_INTERFACES = ("MB1", "MB2", "MB3", "MB4", "MB5", "PIN1", "PIN2", "PIN3", "PIN4")


def _secondary(base: ReducedCrankshaft, n_modes: int, static_correction: bool, cache: bool) -> ReducedCrankshaft:
    """The secondary reduction of a CB crankshaft (see :func:`reduced_crankshaft`), cached next to it."""
    import dataclasses

    from .cms import secondary_reduction
    from .interfaces import interface_force_patterns

    path = None
    if base.cache_file:
        p = Path(base.cache_file)
        path = p.with_name(f"{p.stem}-modes{n_modes}{'-static' if static_correction else ''}.npz")
    if cache and path is not None and path.is_file():
        t0 = time.perf_counter()
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                r = dataclasses.replace(base, modes=z["modes"], n_constraint_modes=0,
                                        reduced_frequencies=z["reduced_frequencies"],
                                        ffrf_data={k: z[f"ffrf_{k}"] for k in FFRF_KEYS},
                                        n_static_modes=meta["n_static_modes"], reduction=meta["reduction"],
                                        cache_file=str(path), timings=dict(base.timings))
            r.timings["secondary_cache_load_s"] = time.perf_counter() - t0
            return r
        except (OSError, KeyError, ValueError):
            pass  # rebuilt below
    t0 = time.perf_counter()
    loads = None
    if static_correction:
        loads = interface_force_patterns(base.nodes, [base.interfaces[n] for n in STATIC_CORRECTION_INTERFACES])
    with one_blas_thread():
        sec = secondary_reduction(base.M, base.K, base.modes, base.nodes, n_modes, loads)
        basis = sec.basis(base.nodes, base.modes)
        ffrf = ffrf_invariants(base.M, base.K, basis, base.nodes)
    timings = dict(base.timings, secondary_s=time.perf_counter() - t0)
    kind = "free-free modes + static correction" if sec.n_static else "free-free modes"
    r = dataclasses.replace(base, modes=basis, n_constraint_modes=0, reduced_frequencies=sec.frequencies,
                            ffrf_data=ffrf, n_static_modes=sec.n_static, reduction=kind,
                            cache_file=str(path) if (cache and path is not None) else "", timings=timings)
    if cache and path is not None:
        arrays = {"modes": basis, "reduced_frequencies": sec.frequencies,
                  "meta": np.array(json.dumps({"n_static_modes": sec.n_static, "reduction": kind}))}
        arrays.update({f"ffrf_{k}": v for k, v in ffrf.items()})
        _write_npz(path, arrays)
    return r


def _skew_columns(V: np.ndarray) -> np.ndarray:
    """Exudyn's ``ComputeSkewMatrix`` of a (3n x k) matrix, vectorised: block (node i, column j) = skew(v_ij)."""
    n3, k = V.shape
    v = V.reshape(n3 // 3, 3, k)
    x, y, z = v[:, 0, :], v[:, 1, :], v[:, 2, :]
    S = np.zeros((n3 // 3, 3, k, 3))
    S[:, 0, :, 1], S[:, 0, :, 2] = -z, y
    S[:, 1, :, 0], S[:, 1, :, 2] = z, -x
    S[:, 2, :, 0], S[:, 2, :, 1] = -y, x
    return S.reshape(n3, 3 * k)


FFRF_KEYS = ("massMatrixReduced", "stiffnessMatrixReduced", "inertiaLocal", "Mtt", "chiU", "chiUtilde",
             "mPsiTildePsi", "mPsiTildePsiTilde", "mPhitTPsi", "mPhitTPsiTilde", "mXRefTildePsi",
             "mXRefTildePsiTilde")


def ffrf_invariants(M, K, Psi, nodes) -> dict:
    """The constant matrices of Exudyn's ``ObjectFFRFreducedOrder`` (Zwoelfer and Gerstmayr 2020), vectorised.

    Same values as ``exudyn.FEM.ObjectFFRFreducedOrderInterface(fem)`` computes (checked in the tests); kept
    in the cache so that adding the body to an ``mbs`` takes milliseconds instead of tens of seconds. When M is
    a scalar mass matrix times the 3x3 identity (isotropic density: checked with a random field), the products
    with skew matrices come from the nine component Gram matrices (:func:`_skew_gram`), a third of the flops
    and no sparse product with the 3 n_modes skew columns.
    """
    n_nodes = nodes.shape[0]
    x_ref = nodes.ravel().astype(float)
    phit = np.tile(np.eye(3), (n_nodes, 1))
    M_psi = M @ Psi
    phit_M = (M @ phit).T
    Mtt = phit_M @ phit
    chiU = (phit_M @ x_ref) / Mtt[0, 0]
    out = {"massMatrixReduced": Psi.T @ M_psi, "stiffnessMatrixReduced": Psi.T @ (K @ Psi), "Mtt": Mtt,
           "chiU": chiU, "chiUtilde": _skew_columns(chiU[:, None]), "mPhitTPsi": phit.T @ M_psi}
    if _mass_commutes_with_skew(M, n_nodes):
        M_x = M @ x_ref[:, None]
        out.update({"inertiaLocal": _skew_gram(x_ref[:, None], M_x), "mPsiTildePsi": _skew_t(Psi, M_psi),
                    "mPsiTildePsiTilde": _skew_gram(Psi, M_psi),
                    "mPhitTPsiTilde": _skew_columns(M_psi.reshape(n_nodes, 3, -1).sum(axis=0)),
                    "mXRefTildePsi": _skew_t(x_ref[:, None], M_psi),
                    "mXRefTildePsiTilde": _skew_gram(x_ref[:, None], M_psi)})
        return out
    x_tilde = _skew_columns(x_ref[:, None])
    psi_tilde = _skew_columns(Psi)
    M_psi_tilde, M_x_tilde = M @ psi_tilde, M @ x_tilde
    out.update({"inertiaLocal": x_tilde.T @ M_x_tilde, "mPsiTildePsi": psi_tilde.T @ M_psi,
                "mPsiTildePsiTilde": psi_tilde.T @ M_psi_tilde, "mPhitTPsiTilde": phit.T @ M_psi_tilde,
                "mXRefTildePsi": x_tilde.T @ M_psi, "mXRefTildePsiTilde": x_tilde.T @ M_psi_tilde})
    return out


def _mass_commutes_with_skew(M, n_nodes: int, seed: int = 1) -> bool:
    """True if ``M S(v) = S(M v)`` for the node-wise skew operator S (M = M_scalar x I3), on a random field."""
    v = np.random.default_rng(seed).standard_normal((3 * n_nodes, 1))
    lhs, rhs = M @ _skew_columns(v), _skew_columns(M @ v)
    return bool(np.allclose(lhs, rhs, rtol=1e-12, atol=1e-12 * np.abs(rhs).max()))


def _component_grams(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """G[d, e] = A_d^T B_e (ka x kb) with A_d the rows of component d (x, y, z) of the node-interleaved A."""
    a = A.reshape(-1, 3, A.shape[1])
    b = B.reshape(-1, 3, B.shape[1])
    return np.array([[a[:, d, :].T @ b[:, e, :] for e in range(3)] for d in range(3)])


_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


def _skew_t(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``S(A)^T B`` (3 ka x kb) without forming S(A): S(v)[a, b] = -eps_abd v_d, so the (j b, k) entry is
    -sum_{a,d} eps_abd G[d, a]_jk."""
    G = _component_grams(A, B)
    R = -np.einsum("abd,dajk->jbk", _EPS, G)
    return R.reshape(3 * A.shape[1], B.shape[1])


def _skew_gram(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``S(A)^T S(B)`` (3 ka x 3 kb): eps_abd eps_ace = delta_bc delta_de - delta_be delta_dc gives the
    (j b, k c) entry delta_bc sum_d G[d, d]_jk - G[c, b]_jk."""
    G = _component_grams(A, B)
    ka, kb = A.shape[1], B.shape[1]
    R = -np.transpose(G, (2, 1, 3, 0))  # R[j, b, k, c] = -G[c, b, j, k]
    trace = G[0, 0] + G[1, 1] + G[2, 2]
    for b in range(3):
        R[:, b, :, b] += trace
    return R.reshape(3 * ka, 3 * kb)


def ffrf_interface(reduced: ReducedCrankshaft, rigid_body_node_type: str = "NodeType.RotationEulerParameters"):
    """``exudyn.FEM.ObjectFFRFreducedOrderInterface`` of the reduced crankshaft, from the cached invariants."""
    from exudyn.FEM import ObjectFFRFreducedOrderInterface

    inv = reduced.ffrf_data or ffrf_invariants(reduced.M, reduced.K, reduced.modes, reduced.nodes)
    rot = 4 if "EulerParameters" in str(rigid_body_node_type) else 3
    n_modes, n_nodes = reduced.n_modes, reduced.nodes.shape[0]
    data = dict(inv)
    data.update({"modeBasis": reduced.modes, "trigList": reduced.trigs6, "postProcessingModes": {},
                 "infoList": np.array([n_modes, n_nodes, 3, rot, 3 + rot, 3 + rot + n_modes]),
                 "rigidBodyNodeType": str(rigid_body_node_type), "xRef": reduced.nodes.ravel().astype(float),
                 "totalMass": float(inv["Mtt"][0, 0])})
    cms = ObjectFFRFreducedOrderInterface()
    cms.SetWithDictionary(data)
    cms.trigList = reduced.trigs6.tolist()
    return cms


@dataclass(frozen=True)
class CrankshaftBody:
    """What :func:`add_to_mbs` added: the FFRF object, its rigid and modal nodes, a marker per interface."""
    object_number: int
    rigid_node: int
    modal_node: int
    markers: dict
    ffrf_interface: object = field(repr=False, compare=False)


def add_to_mbs(mbs, reduced: ReducedCrankshaft, position=(0.0, 0.0, 0.0), rotation_matrix=None,
               velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0), gravity=(0.0, 0.0, 0.0),
               rigid_body_node_type: str = "NodeType.RotationEulerParameters",
               stiffness_proportional_damping: float = 0.0, name: str = "crankshaft") -> CrankshaftBody:
    """Add the reduced crankshaft to an Exudyn ``mbs`` as ``ObjectFFRFreducedOrder``.

    Position (m), rotation matrix (3x3, body to global; default identity = crank angle 0), velocity (m/s),
    angular velocity (rad/s, global; +z turns the shaft), gravity (m/s^2). A ``MarkerSuperElementRigid`` is
    placed at each interface with area weights and ``offset = axis point - weighted node centre``, so the
    marker sits on the journal or pin axis (docs/coupling.md, trap 3 of the Craig-Bampton body).
    Returns :class:`CrankshaftBody`.
    """
    import exudyn.itemInterface as eii

    cms = ffrf_interface(reduced, rigid_body_node_type)
    rot = [] if rotation_matrix is None else np.asarray(rotation_matrix, float).tolist()
    added = cms.AddObjectFFRFreducedOrder(mbs, positionRef=list(map(float, position)),
                                          initialVelocity=list(map(float, velocity)), rotationMatrixRef=rot,
                                          initialAngularVelocity=list(map(float, angular_velocity)),
                                          gravity=list(map(float, gravity)),
                                          stiffnessProportionalDamping=stiffness_proportional_damping, name=name)
    body = added["oFFRFreducedOrder"]
    markers = {}
    for iname, itf in reduced.interfaces.items():
        markers[iname] = mbs.AddMarker(eii.MarkerSuperElementRigid(
            name=f"{name}:{iname}", bodyNumber=body, offset=itf.offset.tolist(),
            meshNodeNumbers=itf.nodes.astype(int).tolist(), weightingFactors=itf.weights.tolist(),
            useAlternativeApproach=True, visualization={"show": False, "showMarkerNodes": False}))
    return CrankshaftBody(object_number=body, rigid_node=added["nRigidBody"], modal_node=added["nGenericODE2"],
                          markers=markers, ffrf_interface=cms)
