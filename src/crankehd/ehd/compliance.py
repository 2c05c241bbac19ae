"""Bore compliance in reduced form: :class:`ModalCompliance` (orthonormal modes and their values, what
``Bearing(compliance=...)`` takes) and :func:`thin_ring_compliance`, the closed-form compliance of a thin elastic
ring (a stand-in for a housing bore and a reference for the tests).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..validate import check_positive

__all__ = ["ModalCompliance", "thin_ring_compliance", "ORTHONORMAL_TOL"]


#: largest deviation of ``vectors.T @ vectors`` from the identity accepted as orthonormal (round-off of an
#: eigen-solver or a QR in double precision is ~1e-13; a basis off by more was not orthonormalised)
ORTHONORMAL_TOL = 1e-8


def _orthonormal_columns(name, m, weights=None):
    """m as a float array with orthonormal columns (within ORTHONORMAL_TOL; in the inner product weighted by
    ``weights`` (n,) when given), or an InputError naming ``name``."""
    try:
        v = np.array(m, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array") from None
    if v.ndim != 2 or v.shape[1] < 1 or v.shape[1] > v.shape[0]:
        raise InputError(f"{name} has shape {v.shape}; allowed (n, k) with 1 <= k <= n")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} must be finite")
    gram = v.T @ v if weights is None else v.T @ (weights[:, None] * v)
    dev = float(np.max(np.abs(gram - np.eye(v.shape[1]))))
    if dev > ORTHONORMAL_TOL:
        inner = "V^T V" if weights is None else "V^T diag(weights) V"
        raise InputError(f"{name} are not orthonormal: max |{inner} - I| = {dev:.3g}; allowed <= "
                         f"{ORTHONORMAL_TOL:g} (orthonormalise them, e.g. by an eigen-decomposition or a QR)")
    v = np.ascontiguousarray(v)
    v.setflags(write=False)
    return v


def _cell_weights(name, weights, n):
    """The cell weights (n,) as a read-only float array (finite, > 0), or an InputError naming ``name``."""
    try:
        w = np.array(weights, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array") from None
    if w.shape != (n,):
        raise InputError(f"{name} has shape {w.shape}; allowed ({n},), one per cell")
    if not np.all(np.isfinite(w)) or w.min() <= 0.0:
        raise InputError(f"{name} must be finite and > 0 (the cells' areas over their mean); min = {w.min():g}")
    w.setflags(write=False)
    return w


class ModalCompliance:
    """A bore compliance in reduced (modal) form: ``u = vectors @ (values * (vectors.T @ (weights * (p + p_b))))``.

    Parameters
    ----------
    vectors : array (n, k)
        Orthonormal columns on the cell vector (n = n_circ n_axial cells in the grid's axial-fastest order,
        ``vectors.T @ diag(weights) @ vectors = I`` within :data:`ORTHONORMAL_TOL`), 1 <= k <= n: the
        compliance's eigenvectors (or any such basis that diagonalises it).
    values : array (k,)
        The compliance's eigenvalues (m/Pa), finite and >= 0.
    weights : array (n,) or None
        The cells' areas over their mean (-), > 0; None: a uniform grid (all 1). On a graded grid the modal loads
        are the area-weighted projections of the pressure, so that the modes see the film's forces: the operator
        is self-adjoint in the area-weighted inner product (reciprocity between cell forces and displacements).

    Notes
    -----
    The operator maps the cell pressures (Pa, fluid + asperity, pushing the bore outward) to the radial
    displacement of the bore at the cell centres (m, + opens the gap), relative to the bore ring's rigid motion.
    The cell area is inside ``values`` (a compliance from patch loads: displacement per unit pressure on a cell),
    so on a uniform grid no further weighting is applied. Symmetric and positive semi-definite by construction; a
    truncated basis (k << n, the modes of the largest values) is what the film solver couples at every Newton
    residual (``docs/theory.md``, reduced compliance). Adds to the Winkler lining and housing compliance.
    :meth:`separable` builds one whose modes are combinations of products of circumferential and axial functions
    (a block FE's load patterns): the same operator, with products by the modes at a fraction of the cost.
    """

    __slots__ = ("vectors", "values", "factors", "weights")

    def __init__(self, vectors, values, weights=None):
        n = np.shape(vectors)[0] if np.ndim(vectors) == 2 else 0
        w = None if weights is None else _cell_weights("ModalCompliance.weights", weights, n)
        v = _orthonormal_columns("ModalCompliance.vectors", vectors, w)
        try:
            s = np.array(values, dtype=float)
        except (TypeError, ValueError):
            raise InputError("ModalCompliance.values must be a numeric array") from None
        if s.shape != (v.shape[1],):
            raise InputError(f"ModalCompliance.values has shape {s.shape}; allowed ({v.shape[1]},), one per column "
                             "of vectors")
        if not np.all(np.isfinite(s)):
            raise InputError("ModalCompliance.values must be finite")
        if s.min() < 0.0:
            raise InputError(f"ModalCompliance.values min = {s.min():g} m/Pa; allowed >= 0 (a compliance is "
                             "positive semi-definite)")
        s.setflags(write=False)
        self.vectors, self.values, self.weights = v, s, w
        self.factors = None   # (circumferential, axial, rotation) of a separable basis, see separable()

    @classmethod
    def separable(cls, circumferential, axial, rotation, values, axial_weights=None):
        """A modal compliance with ``vectors = kron(circumferential, axial) @ rotation``.

        Parameters
        ----------
        circumferential : array (n_circ, m_c)
            Orthonormal columns over the grid's circumferential cells (e.g. an orthonormalised Fourier basis).
        axial : array (n_axial, m_a)
            Orthonormal columns over its axial cells (e.g. orthonormalised Legendre polynomials), in the inner
            product weighted by ``axial_weights``.
        rotation : array (m_c m_a, k)
            Orthonormal columns: the modes as combinations of the products, the circumferential index outer.
        values : array (k,)
            The eigenvalues (m/Pa), as for the constructor.
        axial_weights : array (n_axial,) or None
            The axial cells' widths over their mean (-); None: uniform. The cells' weights are these, repeated
            for every circumferential cell.

        Returns
        -------
        ModalCompliance
            With ``factors`` set: :meth:`expand` and :meth:`project` then cost O(n (m_c + m_a) + (m_c m_a) k)
            instead of O(n k).
        """
        c = _orthonormal_columns("ModalCompliance.separable circumferential", circumferential)
        wa = None
        if axial_weights is not None:
            wa = _cell_weights("ModalCompliance.separable axial_weights", axial_weights, np.shape(axial)[0])
        a = _orthonormal_columns("ModalCompliance.separable axial", axial, wa)
        r = _orthonormal_columns("ModalCompliance.separable rotation", rotation)
        if r.shape[0] != c.shape[1] * a.shape[1]:
            raise InputError(f"ModalCompliance.separable rotation has {r.shape[0]} rows; allowed "
                             f"{c.shape[1] * a.shape[1]} (circumferential columns x axial columns)")
        out = cls(np.kron(c, a) @ r, values, None if wa is None else np.tile(wa, c.shape[0]))
        out.factors = (c, a, r)
        return out

    @property
    def n_modes(self) -> int:
        """Number k of modes."""
        return self.values.shape[0]

    def expand(self, amplitudes):
        """``vectors @ amplitudes``: the cell values (n,) or (n, m) of modal amplitudes (k,) or (k, m)."""
        if self.factors is None:
            return self.vectors @ amplitudes
        c, a, r = self.factors
        b = r @ amplitudes
        if b.ndim == 1:
            return (c @ b.reshape(c.shape[1], a.shape[1]) @ a.T).ravel()
        m = b.shape[1]
        t = np.tensordot(c, b.reshape(c.shape[1], a.shape[1], m), axes=(1, 0))     # (n_circ, m_a, m)
        return np.tensordot(t, a, axes=(1, 1)).transpose(0, 2, 1).reshape(-1, m)    # (n_circ, n_axial, m)

    def project(self, cell_values):
        """``vectors.T @ (weights * cell_values)``: the modal coordinates (k,) or (k, m) of cell values (n,) or
        (n, m) (of a load: its modal loads; of a displacement ``expand(a)``: ``a``)."""
        w = np.asarray(cell_values)
        if self.weights is not None:
            w = (self.weights * w.T).T
        return self.expand_transposed(w)

    def load_directions(self):
        """``weights * vectors`` (n, k): d(modal loads)/d(cell pressures), the rows of :meth:`project`."""
        return self.vectors if self.weights is None else self.weights[:, None] * self.vectors

    def local_compliance(self):
        """The operator's diagonal (n,) (m/Pa): each cell's displacement per unit pressure on itself."""
        d = (self.vectors * self.vectors) @ self.values
        return d if self.weights is None else d * self.weights

    def expand_transposed(self, cell_values):
        """``vectors.T @ cell_values`` (the transpose of :meth:`expand`, unweighted): (k,) or (k, m)."""
        if self.factors is None:
            return self.vectors.T @ cell_values
        c, a, r = self.factors
        w = np.asarray(cell_values)
        if w.ndim == 1:
            return r.T @ (c.T @ w.reshape(c.shape[0], a.shape[0]) @ a).ravel()
        m = w.shape[1]
        t = np.tensordot(c, w.reshape(c.shape[0], a.shape[0], m), axes=(0, 0))     # (m_c, n_axial, m)
        t = np.tensordot(t, a, axes=(1, 0))                                          # (m_c, m, m_a)
        return r.T @ t.transpose(0, 2, 1).reshape(-1, m)

    def displacement(self, load):
        """Radial displacement (m) of the cells under the cell pressures ``load`` (Pa), shape (n,)."""
        return self.expand(self.values * self.project(np.asarray(load, dtype=float)))

    def dense(self):
        """The dense (n, n) compliance matrix (m/Pa) this basis represents."""
        return (self.vectors * self.values) @ self.load_directions().T

    def __repr__(self):
        return (f"ModalCompliance(n={self.vectors.shape[0]}, k={self.n_modes}, values {self.values.min():.3g}.."
                f"{self.values.max():.3g} m/Pa{', separable' if self.factors is not None else ''})")


def thin_ring_compliance(bearing, modulus, thickness, max_order=None, winkler=0.0):
    """Compliance of a thin elastic ring (the bore) on the bearing's grid, in modal form, sorted by value.

    The ring (mean radius R = the bore radius, radial wall thickness t, axial width = the bearing width) deforms
    as a whole across its width: it responds to the axial mean of the pressure. Under a radial pressure
    ``p_n cos(n theta)`` (Pa) its radial displacement (+ outward) is, for the inextensional bending modes n >= 2,

        ``w_n = 12 p_n R^4 / (E t^3 (n^2 - 1)^2)``

    (bending energy ``E I / (2 R^3) integral (w'' + w)^2 dtheta`` with I = t^3 / 12 per unit width, against the
    pressure's work), and for n = 0 the membrane expansion ``w_0 = p_0 R^2 / (E t)``; n = 1 is the ring's rigid
    translation, excluded (the compliance is relative to the ring motion). References: Timoshenko, S. P., Gere,
    J. M. (1961) Theory of Elastic Stability, 2nd ed., McGraw-Hill, sec. 7.1 (ring bending, ``d^2w/dtheta^2 + w =
    -M R^2 / (E I)``); Young, W. C., Budynas, R. G. (2002) Roark's Formulas for Stress and Strain, 7th ed.,
    McGraw-Hill, ch. 9 (thin rings) and ch. 13.

    Parameters
    ----------
    bearing : Bearing
        Grid and radius (the modes are sampled at its cell centres, axially uniform; on a graded grid the
        ring takes the area-weighted axial mean).
    modulus : float
        Young's modulus E of the ring (Pa), > 0.
    thickness : float
        Radial wall thickness t (m), > 0 (thin: t << R for the formula to hold).
    max_order : int or None
        Highest circumferential order n kept (None: all the grid resolves, n_circ / 2).
    winkler : float
        A local (Winkler) compliance added to every value (m/Pa), >= 0; with it the basis is completed to the full
        cell space (the orthogonal complement at value ``winkler``): a full-rank operator ``C_ring + winkler I``.

    Returns
    -------
    ModalCompliance
        Modes (axially uniform cos/sin of n theta, the membrane mode, and with ``winkler`` > 0 the complement),
        values in m/Pa, largest first.
    """
    check_positive("thin_ring_compliance modulus", modulus, unit="Pa")
    check_positive("thin_ring_compliance thickness", thickness, unit="m")
    if winkler < 0.0 or not math.isfinite(winkler):
        raise InputError(f"thin_ring_compliance winkler = {winkler!r} m/Pa; allowed >= 0")
    nt, nz = bearing.grid
    radius = bearing.radius
    theta = bearing.cell_angles()
    top = nt // 2 if max_order is None else int(max_order)
    cols, vals = [np.ones(nt)], [radius * radius / (modulus * thickness)]
    for n in range(2, top + 1):
        lam = 12.0 * radius ** 4 / (modulus * thickness ** 3 * (n * n - 1) ** 2)
        for f in (np.cos, np.sin):
            v = f(n * theta)
            if np.linalg.norm(v) > 1e-8 * math.sqrt(nt):    # (the Nyquist order has no cos on the grid)
                cols.append(v)
                vals.append(lam)
    # the ring responds to the area-weighted axial mean of the pressure: modes W-orthonormal (W the cells' area
    # weights, 1 on a uniform grid)
    w = bearing.cell_weights()
    root = np.sqrt(w)
    V = np.repeat(np.array(cols).T, nz, axis=0)
    V /= np.sqrt(np.sum(w[:, None] * V * V, axis=0))
    vals = np.array(vals) + winkler
    if winkler > 0.0:
        q, _ = np.linalg.qr(np.hstack([root[:, None] * V, np.eye(V.shape[0])]))
        complement = q[:, V.shape[1]:V.shape[0]] / root[:, None]
        V = np.hstack([V, complement])
        vals = np.concatenate([vals, np.full(complement.shape[1], winkler)])
    order = np.argsort(-vals, kind="stable")
    return ModalCompliance(V[:, order], vals[order], None if bearing.axial_grading == 1.0 else w)
