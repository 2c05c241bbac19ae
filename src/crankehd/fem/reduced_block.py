"""The reduced (Craig-Bampton) engine block for the multibody model, and its disk cache.

``reduce_block(fe, interfaces)`` reduces a block FE model with RBE3 interfaces at the bore rings (MB1..MB5), the
mounts (MOUNT1..) and, optionally, the cylinder-head seats on the deck (HEAD1..) by
:func:`crankehd.fem.cms.craig_bampton` with no interface held: the basis is six constraint modes per interface
(unit translation x, y, z and rotation about x, y, z of that ring, every other ring held; Craig and Bampton
1968) and the fixed-interface vectors. So the first ``6 m`` reduced coordinates are exactly the interfaces'
RBE3 motions (translation of the weighted centre, least-squares rotation, :func:`crankehd.fem.interfaces.rbe3_constraints`)
and the rigid-body motion is in the basis. ``reduced_block(engine)`` builds the engine's block FE
(:func:`crankehd.fem.block.build_block_fe`), finds the head seats on the deck (:func:`head_interfaces`) and
reduces it, or loads the result from the cache. Frame: the crankshaft's global frame (bore axes on the z axis
at the bearings' positions).

The block sits still but for micrometres and micro-radians, so the multibody model takes it as a linear
superelement in the global frame (:mod:`crankehd.mbs.flexible_block`): constant reduced mass and stiffness
matrices, each interface a node. The cache keeps those matrices, the mass properties and the inertia
coupling of the rigid translations, nothing of the size of the mesh: a cached load reads a few hundred kB.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..blas import one_blas_thread
from ..errors import InputError
from .cms import craig_bampton, reduced_free_free_frequencies, rigid_modes
from .interfaces import Interface, make_interface
from .model import MassProperties
from .modes import CholeskyShiftInverse, free_free_modes
from .reduced import _write_npz, cache_dir

DEFAULT_FIXED_INTERFACE_MODES = 12  # load-dependent Ritz vectors of the interior (cms.craig_bampton)
N_CHECK_MODES = 5  # elastic modes compared between the full and the reduced model (within 1 %)
CACHE_VERSION = 2  # bump when the reduction or what is cached changes
HEAD_SEAT_TOLERANCE = 1e-6  # m: deck nodes lie this close to the block's top


@dataclass(frozen=True, eq=False)
class ReducedBlock:
    """Craig-Bampton model of an engine block as a linear superelement (SI; global frame, block at rest).

    Attributes: ``interfaces`` name -> :class:`~crankehd.fem.interfaces.Interface` (node indices of the full mesh,
    weights, axis point, offset) in coordinate order (mounts, bores, head seats); the reduced coordinates are
    6 per interface (translation m, rotation rad of its RBE3 ring: coordinate ``6 k + d`` of interface k) then
    ``n_interior`` fixed-interface coordinates; ``M`` (kg etc.) and ``K`` (N/m etc.), the reduced matrices
    (n x n, K with the six rigid-body null vectors); ``G`` (n x 3) the inertia coupling ``Psi^T M Phi_t`` of
    the coordinates with the rigid translations (kg: ``m a_cg = G^T q_tt``, weight ``-g G[:, 1]``);
    ``mass_properties`` of the full mesh; ``full_frequencies`` and ``reduced_frequencies`` (Hz, free-free
    elastic, ascending); ``n_full_nodes``; ``timings`` (s); ``cache_file``.
    """
    interfaces: dict
    M: np.ndarray = field(repr=False)
    K: np.ndarray = field(repr=False)
    G: np.ndarray = field(repr=False)
    n_interior: int
    mass_properties: MassProperties
    full_frequencies: np.ndarray
    reduced_frequencies: np.ndarray
    n_full_nodes: int
    timings: dict = field(default_factory=dict)
    cache_file: str = ""

    @property
    def n_modes(self) -> int:
        return int(self.M.shape[0])

    def names(self, prefix: str) -> list:
        """The interfaces whose names start with ``prefix`` ("MB", "MOUNT", "HEAD"), in number order."""
        return sorted((n for n in self.interfaces if n.startswith(prefix) and n[len(prefix):].isdigit()),
                      key=lambda n: int(n[len(prefix):]))

    @property
    def mount_names(self) -> list:
        return self.names("MOUNT")

    def coordinates(self, name: str) -> np.ndarray:
        """The six reduced coordinate indices of interface ``name``."""
        k = list(self.interfaces).index(name)
        return np.arange(6 * k, 6 * k + 6)


def _as_interfaces(fe, interfaces: dict) -> dict:
    """Interfaces (name -> Interface) from a dict of Interface or plain surface node sets.

    A bore's node set (MBi) gets the area-weighted RBE3 centred on the bore axis (x = y = 0, at the set's
    weighted axial centre); a mount's or head seat's node set is centred at its own weighted centre.
    """
    trigs3 = fe.surface_trigs3()
    out = {}
    for name, itf in interfaces.items():
        if isinstance(itf, Interface):
            out[name] = itf
            continue
        nodes = np.asarray(itf, dtype=np.int64)
        probe = make_interface(fe.nodes, trigs3, nodes, np.zeros(3))
        centre = probe.axis_point - probe.offset  # weighted centre of the kept nodes
        axis = np.array([0.0, 0.0, centre[2]]) if name.startswith("MB") else centre
        out[name] = make_interface(fe.nodes, trigs3, nodes, axis, centre_on_axis=name.startswith("MB"))
    return out


def _numbered(interfaces, prefix):
    return sorted((n for n in interfaces if n.startswith(prefix) and n[len(prefix):].isdigit()),
                  key=lambda n: int(n[len(prefix):]))


def _check_names(interfaces: dict, n_bearings: int | None) -> list:
    """The coordinate order (mounts, bores, head seats), after checking the names."""
    mounts, bores, heads = (_numbered(interfaces, p) for p in ("MOUNT", "MB", "HEAD"))
    if not mounts:
        raise InputError(f"block FE interfaces {sorted(interfaces)}: at least one MOUNTi is required")
    if n_bearings is not None and bores != [f"MB{i}" for i in range(1, n_bearings + 1)]:
        raise InputError(f"block FE interfaces {bores}: expected MB1..MB{n_bearings}")
    other = set(interfaces) - set(mounts) - set(bores) - set(heads)
    if other:
        raise InputError(f"block FE interfaces {sorted(other)}: allowed names MB<i>, MOUNT<i> and HEAD<i>")
    return mounts + bores + heads


def head_interfaces(fe, engine) -> dict:
    """The cylinder-head seats: per cylinder j the deck's top-face nodes within half a pitch of its axis.

    ``engine``: the :class:`crankehd.config.Engine` or the block's
    :class:`~crankehd.geometry.block.BlockGeometry` (both give ``cylinder_positions``, m).

    The gas force on the head reaches the block there (head bolts and gasket; :mod:`crankehd.mbs.flexible_block`
    applies it). The top face is the surface at the block's largest y (within :data:`HEAD_SEAT_TOLERANCE`).
    Returns ``{"HEAD1": node indices, ...}``; InputError if a cylinder's seat holds fewer than 3 nodes.
    """
    surf = np.unique(fe.trigs6.ravel())
    y = fe.nodes[surf, 1]
    top = surf[y >= y.max() - HEAD_SEAT_TOLERANCE]
    positions = engine.cylinder_positions
    half = 0.5 * (positions[1] - positions[0]) if len(positions) > 1 else math.inf  # one cylinder: the whole deck
    out = {}
    for j, zc in enumerate(engine.cylinder_positions):
        nodes = top[np.abs(fe.nodes[top, 2] - zc) < half]
        if nodes.size < 3:
            raise InputError(f"block deck: only {nodes.size} top-face nodes within {half} m of cylinder {j + 1} "
                             f"(z = {zc} m); is the deck the block's top?")
        out[f"HEAD{j + 1}"] = nodes
    return out


def fe_fingerprint(fe, interfaces: dict) -> str:
    """Content hash of an FE model and its interfaces (nodes, elements, matrices, node sets)."""
    h = hashlib.sha256()
    for a in (fe.nodes, fe.tets, fe.M.data, fe.M.indices, fe.K.data, fe.K.indices):
        h.update(np.ascontiguousarray(a).tobytes())
    for name in sorted(interfaces):
        itf = interfaces[name]
        h.update(name.encode())
        h.update(np.asarray(itf.nodes if isinstance(itf, Interface) else itf, dtype=np.int64).tobytes())
    return h.hexdigest()[:20]


def _cache_path(key: str, n_fixed: int) -> Path:
    return cache_dir() / f"block-{key}-cb{int(n_fixed)}-v{CACHE_VERSION}.npz"


def reduce_block(fe, interfaces: dict, *, fixed_interface_modes: int = DEFAULT_FIXED_INTERFACE_MODES,
                 n_bearings: int | None = None, cache: bool = True, key: str | None = None) -> ReducedBlock:
    """Craig-Bampton superelement of a block FE model (``crankehd.fem.model.FEModel`` with its NGsolve matrices).

    Parameters
    ----------
    fe : FEModel
        The block's FE model (m, kg, N/m), in the crankshaft's global frame.
    interfaces : dict
        name -> :class:`~crankehd.fem.interfaces.Interface` or a surface node set: "MB1".."MBn" (bore rings),
        "MOUNT1".. (at least one) and optionally "HEAD1".. (cylinder-head seats, :func:`head_interfaces`).
    fixed_interface_modes : int
        Load-dependent Ritz vectors of the interior, >= 0 (:func:`crankehd.fem.cms.craig_bampton`).
    n_bearings : int or None
        If given, the bores must be exactly MB1..MBn.
    cache : bool
        Read/write ``<cache_dir>/block-<key>-....npz``.
    key : str or None
        Cache key of the inputs (default: :func:`fe_fingerprint` of ``fe`` and ``interfaces``).

    Returns
    -------
    ReducedBlock

    Raises
    ------
    InputError
        On bad interfaces, or if the reduced model's first :data:`N_CHECK_MODES` free-free elastic frequencies
        deviate more than 1 % from the full model's.

    References
    ----------
    .. [1] Craig, R. R., Bampton, M. C. C. (1968) Coupling of substructures for dynamic analyses. AIAA J. 6(7),
       1313-1319. doi:10.2514/3.4741
    """
    if int(fixed_interface_modes) < 0:
        raise InputError(f"fixed_interface_modes = {fixed_interface_modes}: allowed >= 0")
    order = _check_names(interfaces, n_bearings)
    path = _cache_path(key or fe_fingerprint(fe, interfaces), fixed_interface_modes)
    if cache and path.is_file():
        try:
            return load_block(path)
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file is rebuilt
    with one_blas_thread():
        r = _build(fe, {n: interfaces[n] for n in order}, int(fixed_interface_modes), path if cache else None)
    if cache:
        _save(path, r)
    return r


def _build(fe, interfaces: dict, n_fixed: int, path) -> ReducedBlock:
    """The reduction (see :func:`reduce_block`)."""
    times = {}
    itfs = _as_interfaces(fe, interfaces)
    t0 = time.perf_counter()
    inverse = CholeskyShiftInverse(fe)
    full, _ = free_free_modes(fe, 6 + N_CHECK_MODES + 1, inverse=inverse, tol=1e-9)
    times["eigen_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    hcb = craig_bampton(fe, list(itfs.values()), n_fixed, inverse, n_held=0)
    basis = exact_rigid_motion(hcb.basis, fe.nodes, list(itfs.values()))
    # the first interface's six columns and the rigid fields span the same space (checked with the frequencies)
    red = reduced_free_free_frequencies(fe.M, fe.K, basis[:, 6:], fe.nodes)
    times["reduction_s"] = time.perf_counter() - t1
    full_f = full.frequencies[full.elastic]
    red_f = red[red > 1.0]
    dev = red_f[:N_CHECK_MODES] / full_f[:N_CHECK_MODES] - 1.0
    if np.max(np.abs(dev)) > 0.01:
        raise InputError(f"reduced block: first {N_CHECK_MODES} elastic frequencies deviate up to "
                         f"{100 * np.max(np.abs(dev)):.2f}% from the full model (allowed 1%); raise "
                         f"fixed_interface_modes (now {n_fixed})")
    M_psi = fe.M @ basis
    Mr, Kr = basis.T @ M_psi, basis.T @ (fe.K @ basis)
    G = M_psi.T @ rigid_modes(fe.nodes)[:, :3]
    return ReducedBlock(interfaces=itfs, M=0.5 * (Mr + Mr.T), K=0.5 * (Kr + Kr.T), G=G,
                        n_interior=basis.shape[1] - 6 * len(itfs), mass_properties=fe.mass_properties(),
                        full_frequencies=full_f, reduced_frequencies=red_f, n_full_nodes=int(fe.nodes.shape[0]),
                        timings=times, cache_file=str(path) if path else "")


def exact_rigid_motion(basis: np.ndarray, nodes: np.ndarray, interfaces) -> np.ndarray:
    """The basis with its constraint modes corrected so that they reproduce the rigid-body motions exactly.

    The constraint modes minimise the shifted energy ``u^T (K - sigma M) u`` (sigma < 0 makes the free-free K
    invertible, :func:`crankehd.fem.cms.craig_bampton`), so a rigid motion written in the interface coordinates
    comes out with a relative error of ~1e-5 and a spurious strain energy, which a stiff block on soft mounts
    cannot afford. With ``Q = C R`` (the interface coordinates of the rigid fields R) the correction
    ``Psi_c += (R - Psi_c Q) Q^+`` gives ``Psi_c Q = R`` and keeps ``C Psi_c = I`` (since ``C R = Q``); the
    fixed-interface vectors (``C u = 0``) are unchanged.
    """
    from .interfaces import rbe3_constraints

    n_c = 6 * len(interfaces)
    C = rbe3_constraints(nodes, interfaces)
    R = rigid_modes(nodes)
    Q = C @ R
    psi_c = basis[:, :n_c]
    psi_c = psi_c + (R - psi_c @ Q) @ np.linalg.pinv(Q)
    return np.hstack([psi_c, basis[:, n_c:]])


def _save(path: Path, r: ReducedBlock) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {"M": r.M, "K": r.K, "G": r.G, "full_frequencies": r.full_frequencies,
              "reduced_frequencies": r.reduced_frequencies, "mass": np.array([r.mass_properties.mass]),
              "cg": r.mass_properties.centre_of_gravity, "inertia": r.mass_properties.inertia_cg}
    for name, itf in r.interfaces.items():
        for k, v in itf._asdict().items():
            arrays[f"itf_{name}_{k}"] = v
    meta = {"interfaces": list(r.interfaces), "n_interior": r.n_interior, "n_full_nodes": r.n_full_nodes,
            "timings": r.timings}
    arrays["meta"] = np.array(json.dumps(meta))
    _write_npz(path, arrays)


def load_block(path) -> ReducedBlock:
    """A :class:`ReducedBlock` from its cache file (what :func:`reduce_block` wrote)."""
    t0 = time.perf_counter()
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        interfaces = {name: Interface(*(z[f"itf_{name}_{k}"] for k in Interface._fields))
                      for name in meta["interfaces"]}
        r = ReducedBlock(interfaces=interfaces, M=z["M"], K=z["K"], G=z["G"], n_interior=int(meta["n_interior"]),
                         mass_properties=MassProperties(float(z["mass"][0]), z["cg"], z["inertia"]),
                         full_frequencies=z["full_frequencies"], reduced_frequencies=z["reduced_frequencies"],
                         n_full_nodes=int(meta["n_full_nodes"]), timings=dict(meta["timings"]),
                         cache_file=str(path))
    r.timings["cache_load_s"] = time.perf_counter() - t0
    return r


def _builder_fingerprint() -> str:
    """Hash of the block FE builder's sources (a change of the geometry or mesh code is a new cache entry)."""
    here = Path(__file__).resolve()
    files = [here.with_name("block.py"), here.parents[1] / "geometry" / "block.py", here.with_name("block_stl.py")]
    h = hashlib.sha256()
    for f in files:
        if f.is_file():
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def reduced_block_cache_key(engine, mesh_size: float | None = None) -> str:
    """The cache key of :func:`reduced_block`: the engine file's block-related tables, the block STL's content
    (if ``[block]`` names one), the mesh size (m, None: the builder's default), the builder's source."""
    from ..geometry.block import load_block as load_block_geometry

    raw = {k: engine.raw.get(k) for k in ("block", "main_bearings", "crankshaft", "cylinder")}
    data = {"raw": raw, "mesh_size": None if mesh_size is None else round(float(mesh_size), 9),
            "builder": _builder_fingerprint(), "version": CACHE_VERSION}
    stl_sha256 = load_block_geometry(engine).stl_sha256()
    if stl_sha256:
        data["stl_sha256"] = stl_sha256
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:20]


def reduced_block(engine, mesh_size: float | None = None,
                  fixed_interface_modes: int = DEFAULT_FIXED_INTERFACE_MODES, cache: bool = True) -> ReducedBlock:
    """The engine's reduced block: :func:`crankehd.fem.block.build_block_fe`, its head seats
    (:func:`head_interfaces`) and :func:`reduce_block`, cached.

    The cache key is the engine file's content that the block depends on (its ``[block]``, ``[main_bearings]``,
    ``[crankshaft]`` and ``[cylinder]`` tables), the content of the block STL if ``[block]`` names one
    (:func:`reduced_block_cache_key`), the number of interior vectors, so a cached load neither meshes nor
    assembles. ``mesh_size`` (m): None for the builder's default.
    """
    from . import block as _block  # the block FE (geometry and mesh)

    path = _cache_path(reduced_block_cache_key(engine, mesh_size), fixed_interface_modes)
    if cache and path.is_file():
        try:
            return load_block(path)
        except (OSError, KeyError, ValueError):
            pass
    t0 = time.perf_counter()
    kw = {} if mesh_size is None else {"mesh_size": float(mesh_size)}
    fe, interfaces = _block.build_block_fe(engine, **kw)[:2]
    interfaces = dict(interfaces, **head_interfaces(fe, engine))
    fe_s = time.perf_counter() - t0
    r = reduce_block(fe, interfaces, fixed_interface_modes=fixed_interface_modes,
                     n_bearings=engine.main_bearings.count, cache=False)
    r.timings["fe_build_s"] = fe_s
    if cache:
        _save(path, r)
        r = load_block(path)
    return r
