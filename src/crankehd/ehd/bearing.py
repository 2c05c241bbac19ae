"""Journal-bearing geometry: the shell, its grooves and oil holes, the grid, surface and lining data.

Conventions (fixed; the multibody coupling relies on them): pressures are gauge (relative to ambient, Pa); shell angles
``a`` are measured from the block's +y axis, positive about +z (x toward y); the shell point at angle ``a`` is
``R * (-sin a, cos a)`` and the rigid gap there is ``h = c + x sin a - y cos a`` for a journal centre (x, y).
A journal tilted by the small angles (tilt_x, tilt_y) about the block's x and y axes has its axis at
``x(z) = x + tilt_y z``, ``y(z) = y - tilt_x z`` (z axial, from the bearing's mid-plane).

The grid is shell-fixed, finite-volume, cell-centred: ``grid = (n_circumferential, n_axial)`` cells, cell ``i`` at
angle ``(i + 1/2) 2 pi / n_circumferential``; axially uniform (cell ``j`` at ``z = -L/2 + (j + 1/2) L / n_axial``)
or graded toward both edges (:func:`graded_axial_widths`), the centre of each cell midway between its faces.
Numbering is axial-fastest, ``k = i n_axial + j``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..validate import check_positive, check_range
from .compliance import ModalCompliance

#: Default grid, chosen by measurement at eccentricity 0.9, 1600 rpm, D 80 mm, L 30 mm, c 42.5 um, against a
#: 400x64 solution: load within 0.09% (plain) / 0.07% (grooved 270-90 deg), friction within 0.4% / 0.3%; coarser
#: grids (80x12 .. 120x16) were within 0.6% in load but 0.5-0.9% in friction. Checked in
#: tests/validation/test_ehd_validation.py::test_default_grid_converged_at_eps_09.
DEFAULT_GRID = (150, 24)

#: Boundary friction coefficient of the asperity shear: 0.1, the middle of the 0.05-0.15 usually quoted for
#: boundary-lubricated metal pairs (textbook range, e.g. Hutchings & Shipway, Tribology, 2nd ed. 2017, chapter on
#: boundary lubrication; the exact table was not re-checked). A declared default: set it per bearing.
DEFAULT_BOUNDARY_FRICTION = 0.1

#: Allowed middle-to-edge ratios of the axial cell widths (``Bearing.axial_grading``, every place that takes one):
#: 1 is uniform, at 50 the edge cells are about a fiftieth of the middle ones
AXIAL_GRADING_RANGE = (1.0, 50.0)


def graded_axial_widths(width, n_axial, grading=1.0):
    """Axial cell widths (m) of a grid refined symmetrically toward both edges, shape (n_axial,).

    The faces are ``z_f = (L/2) tanh(beta s_f) / tanh(beta)`` at ``s_f = -1 + 2 f / n_axial``, f = 0..n_axial (a
    smooth one-sided-tanh stretching; Thompson, Warsi & Mastin, Numerical Grid Generation, North-Holland 1985,
    ch. VIII, "one-dimensional stretching functions"), with ``cosh(beta)^2 = grading``: the spacing's slope at the
    middle over its slope at an edge is ``grading``, so the middle cell is about ``grading`` times the edge cell.
    Why: a tilted journal and a bending block load the film at its edges, where the pressure falls from its peak to
    the ambient over a fraction of a uniform cell.

    Parameters
    ----------
    width : float
        Bearing width L (m), > 0.
    n_axial : int
        Axial cells, >= 1.
    grading : float
        Middle-to-edge spacing ratio (-), in [1, 50]; 1 gives the uniform grid exactly.

    Returns
    -------
    ndarray
        The widths (m), symmetric, summing to L.
    """
    check_positive("graded_axial_widths width", width, unit="m")
    check_range("Bearing.axial_grading", grading, *AXIAL_GRADING_RANGE)
    n = int(n_axial)
    if grading == 1.0:
        return np.full(n, width / n)
    beta = math.acosh(math.sqrt(grading))
    s = -1.0 + 2.0 * np.arange(n + 1) / n
    faces = 0.5 * width * np.tanh(beta * s) / math.tanh(beta)
    faces[0], faces[-1] = -0.5 * width, 0.5 * width
    return np.diff(faces)


def axial_cell_centres(width, n_axial, grading=1.0):
    """Axial cell-centre coordinates (m) from the mid-plane, shape (n_axial,), each midway between its cell's faces
    (:func:`graded_axial_widths`)."""
    n = int(n_axial)
    if grading == 1.0:
        return -0.5 * width + (np.arange(n) + 0.5) * (width / n)
    w = graded_axial_widths(width, n, grading)
    return -0.5 * width + np.cumsum(w) - 0.5 * w


@dataclass(frozen=True)
class Groove:
    """A circumferential (partial) groove in the shell, held at the bearing's supply pressure.

    Parameters
    ----------
    start_deg, end_deg : float
        Angular extent (deg, shell angle from +y, positive about +z); it runs from start to end in the positive
        sense and may wrap through 0 (e.g. 270 -> 90 is the upper half shell). Equal values are not allowed.
    width : float
        Axial width (m), > 0.
    axial_position : float
        Axial position of the groove centre from the mid-plane (m), default 0.
    """

    start_deg: float
    end_deg: float
    width: float
    axial_position: float = 0.0

    def __post_init__(self):
        check_range("Groove.start_deg", self.start_deg, -360.0, 720.0, unit="deg")
        check_range("Groove.end_deg", self.end_deg, -360.0, 720.0, unit="deg")
        check_positive("Groove.width", self.width, unit="m")
        check_range("Groove.axial_position", self.axial_position, unit="m")
        if math.isclose(self.start_deg % 360.0, self.end_deg % 360.0):
            raise InputError(f"Groove: start_deg = {self.start_deg} and end_deg = {self.end_deg} give an empty "
                             "extent; a full groove is e.g. start_deg=0, end_deg=359.999")

    def mask(self, angle, z):
        """Boolean mask of the cells (centres ``angle`` rad, ``z`` m) inside the groove."""
        a0 = math.radians(self.start_deg) % (2 * math.pi)
        span = (math.radians(self.end_deg) - math.radians(self.start_deg)) % (2 * math.pi)
        rel = (angle - a0) % (2 * math.pi)
        return (rel <= span) & (np.abs(z - self.axial_position) <= 0.5 * self.width + 1e-15)


@dataclass(frozen=True)
class OilHole:
    """A circular oil hole in the shell, held at the bearing's supply pressure.

    Parameters
    ----------
    angle_deg : float
        Shell angle of the hole centre (deg).
    diameter : float
        Hole diameter (m), > 0.
    axial_position : float
        Axial position of the centre from the mid-plane (m), default 0.
    """

    angle_deg: float
    diameter: float
    axial_position: float = 0.0

    def __post_init__(self):
        check_range("OilHole.angle_deg", self.angle_deg, -360.0, 720.0, unit="deg")
        check_positive("OilHole.diameter", self.diameter, unit="m")
        check_range("OilHole.axial_position", self.axial_position, unit="m")

    def mask(self, angle, z, radius):
        """Cells whose centres lie inside the hole (arc length ``radius * d_angle`` against the axial distance)."""
        da = (angle - math.radians(self.angle_deg) + math.pi) % (2 * math.pi) - math.pi
        return (radius * da) ** 2 + (z - self.axial_position) ** 2 <= (0.5 * self.diameter) ** 2 + 1e-30


@dataclass(frozen=True)
class Bearing:
    """A journal bearing: shell geometry, features, grid, surfaces and lining.

    Parameters
    ----------
    diameter, width, radial_clearance : float
        Bore diameter D, axial width L and radial clearance c (m). Valid: c/R in (0, 0.05).
    grid : (int, int)
        (circumferential, axial) cells; default :data:`DEFAULT_GRID`. At least (8, 2) (axial 1 only with
        ``sealed_ends``-type long-bearing solves, which use 1 automatically).
    axial_grading : float
        Middle-to-edge ratio of the axial cell widths (-), in [1, 50]; 1 (default) = uniform, > 1 refines toward
        both edges (:func:`graded_axial_widths`).
    grooves, oil_holes : tuple
        :class:`Groove` / :class:`OilHole` features, held at ``supply_pressure``.
    supply_pressure : float
        Gauge pressure in grooves and holes (Pa), >= cavitation pressure.
    ambient_pressure : float
        Gauge pressure at both axial edges (Pa), default 0 (the gauge reference).
    cavitation_pressure : float
        Gauge cavitation pressure (Pa), <= ambient pressure, default 0.
    roughness : float
        Composite RMS roughness sigma (m), 0 = smooth (no flow factors, no asperity contact). Given alone it means
        two equally rough surfaces (variance shares Vr_journal = Vr_shell = 1/2: no shear flow, no phi_fs).
    journal_roughness, shell_roughness : float or None
        RMS roughness of the journal (surface 1) and of the shell (surface 2), m, each >= 0: the alternative to
        ``roughness`` for unequally rough surfaces. Give both (or neither); then ``roughness`` is set to the
        composite ``sqrt(journal_roughness^2 + shell_roughness^2)`` (an explicit ``roughness`` must equal it).
        They set the Patir-Cheng variance shares Vr_i = sigma_i^2 / sigma^2 of the shear flow factor and the shear
        stress factor phi_fs (:mod:`crankehd.ehd.roughness`).
    roughness_gamma : float
        Peklenik surface-pattern parameter of the Patir-Cheng flow factors (1 = isotropic), in [1/9, 9].
    asperity_k : float
        Greenwood-Tripp factor K (-): ``p_b = K E* F_5/2(h/sigma)``; see ``contact.greenwood_tripp_K``.
    composite_modulus : float
        E* (Pa) of the Greenwood-Tripp law (convention of ``contact.composite_modulus``).
    asperity_area_coefficient : float
        Coefficient of the contact-area fraction ``A_c/A = coef * F_2(H)`` (-).
    boundary_friction : float
        Boundary friction coefficient of the asperity shear, default :data:`DEFAULT_BOUNDARY_FRICTION`.
    lining_thickness, lining_modulus, lining_poisson : float or None
        Bearing lining on a rigid housing (m, Pa, -). When thickness and modulus are given the shell deforms
        locally (Winkler): ``u = (p + p_b) t (1 + nu)(1 - 2 nu) / ((1 - nu) E)`` (the constrained-modulus
        compliance of a thin layer bonded to a rigid backing), solved inside the Reynolds Newton.
    housing_compliance : float
        Equivalent Winkler compliance of the shell's steel back and the housing behind the lining (m/Pa), >= 0,
        default 0 (rigid housing): ``u += housing_compliance (p + p_b)`` per cell, added to the lining's
        (:attr:`surface_compliance`). A column model of an elastic body: it sizes the deformation of one pressure
        patch (e.g. from Love's half-space solution for a loaded square, ``w = 1.12 p s (1 - nu^2) / E`` at its
        centre: Boussinesq's point load integrated over the square, Love 1929, Phil. Trans. R. Soc. A 228, 377;
        Johnson 1985, "Contact Mechanics", ch. 3); being local it under-predicts the deformation of wide patches and
        over-predicts it beside narrow ones. For a housing compliance matrix use ``compliance``.
    bore_profile : array or None
        Radial deviation of the bore from the circle (m, + = larger gap), shape (n_circ,) or (n_circ, n_axial)
        on the cell centres.
    compliance : ModalCompliance, array or None
        Compliance of the shell and housing (m/Pa): radial deformation (+ opens the gap) per cell from the cell
        pressures (fluid + asperity), in the grid's axial-fastest cell order (n = n_circ n_axial). A
        :class:`ModalCompliance` (k orthonormal modes and their values) is coupled with the film through its k
        modal amplitudes (a Newton on them around the film's solve, ``docs/theory.md``); the force and friction
        tangents include it. A dense (n, n) matrix is solved by a converged block iteration (``u = C p`` frozen
        inside each Newton solve, iterated to 1e-12 of the clearance; force tangent only). Either adds to the
        Winkler lining.
    """

    diameter: float
    width: float
    radial_clearance: float
    grid: tuple = DEFAULT_GRID
    axial_grading: float = 1.0
    grooves: tuple = ()
    oil_holes: tuple = ()
    supply_pressure: float = 0.0
    ambient_pressure: float = 0.0
    cavitation_pressure: float = 0.0
    roughness: float = 0.0
    roughness_gamma: float = 1.0
    journal_roughness: float | None = None
    shell_roughness: float | None = None
    asperity_k: float = 0.0
    composite_modulus: float = 0.0
    asperity_area_coefficient: float = 0.0
    boundary_friction: float = DEFAULT_BOUNDARY_FRICTION
    lining_thickness: float | None = None
    lining_modulus: float | None = None
    lining_poisson: float = 0.3
    housing_compliance: float = 0.0
    bore_profile: object = field(default=None, compare=False)
    compliance: object = field(default=None, compare=False)

    def __post_init__(self):
        check_positive("Bearing.diameter", self.diameter, unit="m")
        check_positive("Bearing.width", self.width, unit="m")
        check_positive("Bearing.radial_clearance", self.radial_clearance, unit="m")
        check_range("Bearing.radial_clearance / radius", self.radial_clearance / (0.5 * self.diameter),
                    0.0, 0.05, low_inclusive=False)
        try:
            nt, nz = (int(v) for v in self.grid)
        except (TypeError, ValueError):
            raise InputError(f"Bearing.grid = {self.grid!r} must be two integers (circumferential, axial)") from None
        if nt != self.grid[0] or nz != self.grid[1]:
            raise InputError(f"Bearing.grid = {self.grid!r} must be two integers")
        check_range("Bearing.grid[0] (circumferential cells)", nt, 8, 4000)
        check_range("Bearing.grid[1] (axial cells)", nz, 2, 1000)
        object.__setattr__(self, "grid", (nt, nz))
        object.__setattr__(self, "axial_grading",
                           check_range("Bearing.axial_grading", self.axial_grading, *AXIAL_GRADING_RANGE))
        for g in self.grooves:
            if not isinstance(g, Groove):
                raise InputError(f"Bearing.grooves must hold Groove objects, got {g!r}")
        for o in self.oil_holes:
            if not isinstance(o, OilHole):
                raise InputError(f"Bearing.oil_holes must hold OilHole objects, got {o!r}")
        object.__setattr__(self, "grooves", tuple(self.grooves))
        object.__setattr__(self, "oil_holes", tuple(self.oil_holes))
        check_range("Bearing.ambient_pressure", self.ambient_pressure, -1e6, 1e8, unit="Pa")
        check_range("Bearing.cavitation_pressure", self.cavitation_pressure, -1e6, self.ambient_pressure,
                    unit="Pa")
        check_range("Bearing.supply_pressure", self.supply_pressure, self.cavitation_pressure, 1e9, unit="Pa")
        self._set_surface_roughness()
        check_range("Bearing.roughness", self.roughness, 0.0, 0.5 * self.radial_clearance, unit="m")
        check_range("Bearing.roughness_gamma", self.roughness_gamma, 1.0 / 9.0, 9.0)
        check_range("Bearing.asperity_k", self.asperity_k, 0.0, 1.0)
        check_range("Bearing.composite_modulus", self.composite_modulus, 0.0, 1e13, unit="Pa")
        check_range("Bearing.asperity_area_coefficient", self.asperity_area_coefficient, 0.0, 100.0)
        check_range("Bearing.boundary_friction", self.boundary_friction, 0.0, 1.0)
        if (self.lining_thickness is None) != (self.lining_modulus is None):
            raise InputError("Bearing.lining_thickness and Bearing.lining_modulus must be given together "
                             f"(got {self.lining_thickness!r}, {self.lining_modulus!r})")
        if self.lining_thickness is not None:
            check_positive("Bearing.lining_thickness", self.lining_thickness, unit="m")
            check_positive("Bearing.lining_modulus", self.lining_modulus, unit="Pa")
            check_range("Bearing.lining_poisson", self.lining_poisson, 0.0, 0.5, high_inclusive=False)
        check_range("Bearing.housing_compliance", self.housing_compliance, 0.0, 1e-11, unit="m/Pa")
        if self.bore_profile is not None:
            prof = np.asarray(self.bore_profile, dtype=float)
            if prof.ndim == 1:
                prof = np.repeat(prof[:, None], nz, axis=1)
            if prof.shape != (nt, nz):
                raise InputError(f"Bearing.bore_profile has shape {np.shape(self.bore_profile)}; allowed "
                                 f"({nt},) or ({nt}, {nz}) on the cell centres")
            if not np.all(np.isfinite(prof)):
                raise InputError("Bearing.bore_profile has non-finite values")
            if prof.min() <= -self.radial_clearance:
                raise InputError(f"Bearing.bore_profile min = {prof.min():g} m closes the clearance "
                                 f"{self.radial_clearance:g} m")
            prof.setflags(write=False)
            object.__setattr__(self, "bore_profile", prof)
        if isinstance(self.compliance, ModalCompliance):
            if self.compliance.vectors.shape[0] != nt * nz:
                raise InputError(f"Bearing.compliance (ModalCompliance) has {self.compliance.vectors.shape[0]} "
                                 f"rows; allowed {nt * nz}, the cells of the grid {self.grid}")
            self._check_compliance_weights()
            factors = self.compliance.factors
            if factors is not None and (factors[0].shape[0], factors[1].shape[0]) != (nt, nz):
                raise InputError(f"Bearing.compliance (separable ModalCompliance) has {factors[0].shape[0]} x "
                                 f"{factors[1].shape[0]} circumferential x axial rows; allowed {nt} x {nz}, the "
                                 f"grid {self.grid}")
        elif self.compliance is not None:
            cm = np.array(self.compliance, dtype=float)
            if cm.shape != (nt * nz, nt * nz):
                raise InputError(f"Bearing.compliance has shape {np.shape(self.compliance)}; allowed "
                                 f"({nt * nz}, {nt * nz}) for the grid {self.grid}")
            if not np.all(np.isfinite(cm)):
                raise InputError("Bearing.compliance has non-finite values")
            cm.setflags(write=False)
            object.__setattr__(self, "compliance", cm)
        if self.grooves or self.oil_holes:
            if not self.feed_mask().any():
                raise InputError(f"Bearing: the grooves/oil holes cover no cell centre of the grid {self.grid}; "
                                 "refine the grid or widen the feature")

    def _check_compliance_weights(self):
        """A ModalCompliance's cell weights must be this grid's area weights (a uniform grid: none, or all 1)."""
        mine = self.cell_weights()
        theirs = self.compliance.weights
        theirs = np.ones_like(mine) if theirs is None else theirs
        dev = float(np.max(np.abs(theirs - mine)))
        if dev > 1e-9:
            raise InputError(f"Bearing.compliance (ModalCompliance) was built on other axial cells: its weights "
                             f"differ from this grid's (axial_grading = {self.axial_grading:g}) by up to {dev:.3g}; "
                             "build it on the bearing's cells (fem.bore_compliance.on_grid(..., axial_weights=))")

    def _set_surface_roughness(self):
        """Validate the two surface roughnesses (if given) and set the composite ``roughness`` from them."""
        s1, s2 = self.journal_roughness, self.shell_roughness
        if s1 is None and s2 is None:
            return
        if s1 is None or s2 is None:
            raise InputError(f"Bearing.journal_roughness = {s1!r} and Bearing.shell_roughness = {s2!r}: give both "
                             "(m, RMS, >= 0) or neither (then Bearing.roughness is the composite of two equally "
                             "rough surfaces)")
        s1 = check_range("Bearing.journal_roughness", s1, 0.0, 0.5 * self.radial_clearance, unit="m")
        s2 = check_range("Bearing.shell_roughness", s2, 0.0, 0.5 * self.radial_clearance, unit="m")
        composite = math.sqrt(s1 * s1 + s2 * s2)
        given = float(self.roughness)
        if given != 0.0 and not math.isclose(given, composite, rel_tol=1e-12):
            raise InputError(f"Bearing.roughness = {given!r} m contradicts journal_roughness = {s1!r} m and "
                             f"shell_roughness = {s2!r} m (composite {composite!r} m): give the composite "
                             "roughness or the two surface values, not both")
        object.__setattr__(self, "journal_roughness", s1)
        object.__setattr__(self, "shell_roughness", s2)
        object.__setattr__(self, "roughness", composite)

    @property
    def roughness_shares(self):
        """Patir-Cheng variance shares (Vr_journal, Vr_shell) = sigma_i^2 / sigma^2 (-); (1/2, 1/2) when only the
        composite ``roughness`` was given, (0, 0) for a smooth bearing."""
        if self.roughness <= 0.0:
            return 0.0, 0.0
        if self.journal_roughness is None:
            return 0.5, 0.5
        s1, s2 = self.journal_roughness, self.shell_roughness
        total = s1 * s1 + s2 * s2
        return s1 * s1 / total, s2 * s2 / total

    @property
    def shear_flow_weight(self) -> float:
        """Vr_journal - Vr_shell (-), in [-1, 1]: the weight of the Patir-Cheng shear flow factor phi_s and shear
        stress factor phi_fs of two surfaces of the same pattern gamma (exactly 0 for equal roughness)."""
        v1, v2 = self.roughness_shares
        return v1 - v2

    # --- derived geometry -------------------------------------------------------------------------------------
    @property
    def radius(self) -> float:
        """Journal/bore radius R = D/2 (m)."""
        return 0.5 * self.diameter

    @property
    def n_cells(self) -> int:
        return self.grid[0] * self.grid[1]

    def cell_angles(self):
        """Circumferential cell-centre angles (rad), shape (n_circ,)."""
        nt = self.grid[0]
        return (np.arange(nt) + 0.5) * (2 * np.pi / nt)

    def axial_widths(self):
        """Axial cell widths (m), shape (n_axial,) (:func:`graded_axial_widths`)."""
        return graded_axial_widths(self.width, self.grid[1], self.axial_grading)

    def cell_z(self):
        """Axial cell-centre coordinates (m), shape (n_axial,): midway between each cell's faces."""
        return axial_cell_centres(self.width, self.grid[1], self.axial_grading)

    def cell_weights(self):
        """Cell areas over their mean (-), shape (n_circ n_axial,) axial-fastest: 1 on a uniform grid."""
        nt, nz = self.grid
        return np.tile(self.axial_widths() * (nz / self.width), nt)

    def feed_mask(self):
        """Boolean (n_circ, n_axial): cells inside a groove or oil hole (held at the supply pressure).

        A cell is inside when its centre is; a groove that covers no axial centre (narrower than the cells
        around it, as on a coarse graded grid) feeds the cells it covers by at least a quarter of their width
        (none: the Bearing is refused, the grid too coarse for it)."""
        a, z = np.meshgrid(self.cell_angles(), self.cell_z(), indexing="ij")
        m = np.zeros(a.shape, dtype=bool)
        widths = self.axial_widths()
        faces = -0.5 * self.width + np.concatenate([[0.0], np.cumsum(widths)])
        for g in self.grooves:
            inside = g.mask(a, z)
            if not inside.any():
                lo, hi = g.axial_position - 0.5 * g.width, g.axial_position + 0.5 * g.width
                overlap = np.minimum(faces[1:], hi) - np.maximum(faces[:-1], lo)
                feeds = overlap >= 0.25 * widths
                inside = g.mask(a, np.broadcast_to(np.where(feeds, g.axial_position, np.inf), a.shape))
            m |= inside
        for o in self.oil_holes:
            m |= o.mask(a, z, self.radius)
        return m

    @property
    def lining_compliance(self) -> float:
        """Winkler compliance of the lining (m/Pa), 0 if rigid."""
        if self.lining_thickness is None:
            return 0.0
        nu = self.lining_poisson
        return self.lining_thickness * (1 + nu) * (1 - 2 * nu) / ((1 - nu) * self.lining_modulus)

    @property
    def surface_compliance(self) -> float:
        """Winkler compliance of the bearing surface (m/Pa): the lining's plus the housing's, 0 if rigid."""
        return self.lining_compliance + float(self.housing_compliance)

    def compliance_array(self):
        """Dense compliance (n, n) in m/Pa given as an array, or None (also for a :class:`ModalCompliance`)."""
        if self.compliance is None or isinstance(self.compliance, ModalCompliance):
            return None
        return np.asarray(self.compliance)

    def modal_compliance(self):
        """The :class:`ModalCompliance` given as ``compliance``, or None."""
        return self.compliance if isinstance(self.compliance, ModalCompliance) else None

    def profile_array(self):
        """Bore profile on the cells (m), zeros if none."""
        if self.bore_profile is None:
            return np.zeros(self.grid)
        return np.asarray(self.bore_profile)
