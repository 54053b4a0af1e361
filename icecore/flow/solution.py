"""The solved flow: surface velocity, Cp, loads, and the velocity anywhere in the field."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from icecore import _hooks
from icecore.cache import deep_nbytes
from icecore.flow.caches import FlowCaches
from icecore.flow.field import FieldTables, FieldTopology
from icecore.flow.kernels.velocity import solid_angle_sum
from icecore.geometry.gradient import SurfaceGradient
from icecore.geometry.mesh import PanelMesh, panel_geometry
from icecore.specs import AircraftSpec, FlowSpec, WingSpec

__all__ = ["PanelSet", "FlowSolution"]


@dataclass(frozen=True, eq=False)
class PanelSet:
    """Plain geometry arrays of a set of panels, as the kernels take them (see
    :mod:`icecore.flow.kernels.influence` for shapes and units)."""

    corners: np.ndarray
    centroids: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    sizes: np.ndarray

    @property
    def n(self) -> int:
        return int(self.corners.shape[0])

    @classmethod
    def from_corners(cls, corners: np.ndarray) -> PanelSet:
        corners = np.ascontiguousarray(corners, dtype=np.float64).reshape(-1, 4, 3)
        return cls(corners, *panel_geometry(corners))

    @classmethod
    def from_mesh(cls, mesh: PanelMesh) -> PanelSet:
        return cls(mesh.corners, mesh.centroids, mesh.normals, mesh.areas, mesh.sizes)

    @classmethod
    def concat(cls, *sets: PanelSet) -> PanelSet:
        return cls(
            *(
                np.ascontiguousarray(np.concatenate([getattr(s, f) for s in sets]))
                for f in ("corners", "centroids", "normals", "areas", "sizes")
            )
        )


@dataclass(frozen=True, eq=False)
class FlowSolution:
    """Source and doublet strengths of a solved panel problem, and what follows from them.

    Attributes
    ----------
    mesh : PanelMesh
    flow : FlowSpec
    wing : WingSpec or None
        The wing that was meshed, if the body was given as a spec.
    aircraft : AircraftSpec or None
        The aircraft that was meshed, if the body was given as one.
    sigma, mu : (N,) float64
        Body-panel source (m/s) and doublet (m²/s) strengths.
    wake : PanelSet
        Kutta wake panels (empty for a non-lifting body), with strengths ``mu_wake``.
    timings : dict
        ``mesh_s``, ``assemble_s`` and ``solve_s``.
    solver_info : dict
        How the linear system was solved (:func:`icecore.flow.linear.solve_doublets`):
        ``method``, ``iterations``, ``residual``, ``matrix_bytes``, ``peak_bytes``
        (``from_basis`` True when the strengths were combined from a
        :class:`~icecore.flow.basis.FlowBasis` rather than solved).
    freestream : (3,) float64 or None
        The free stream (m/s) when it is not ``flow.freestream``: the unit free streams and
        the face solution of a :class:`~icecore.flow.basis.FlowBasis` (which ``FlowSpec``
        cannot state: 0 m/s, straight up).
    face_speed : float or None
        The speed the through-flow faces' normal velocity (``mesh.info["vn_per_speed"]``)
        is scaled by, when it is not ``flow.speed`` (0 on a basis's unit free streams, 1 on
        its face solution).
    equivalent : FlowSolution or None
        At ``flow.mach > 0``: the equivalent incompressible solution about the body
        stretched by 1/beta along x (:mod:`icecore.flow.compressibility`), from which the
        field velocity, the fast field and the surface velocity are mapped; then ``sigma``,
        ``mu`` and ``mu_wake`` are its strengths / beta (``mu`` the physical potential
        jump) and ``wake`` its wake mapped back.  None in incompressible flow.
    incompressible : FlowSolution or None
        At ``flow.mach > 0`` with ``cp_rule`` ``"karman_tsien"`` or ``"laitone"``: the same
        body's M = 0 solution, whose Cp the rule corrects.
    cache : FlowCaches
        What this solution computed once and keeps (fast fields, field tables, the basis it
        was combined from): :class:`~icecore.flow.caches.FlowCaches`; not an argument.
    """

    mesh: PanelMesh
    flow: FlowSpec
    wing: WingSpec | None
    sigma: np.ndarray
    mu: np.ndarray
    wake: PanelSet
    mu_wake: np.ndarray
    timings: dict = field(default_factory=dict)
    aircraft: AircraftSpec | None = None
    solver_info: dict = field(default_factory=dict)
    freestream: np.ndarray | None = None
    face_speed: float | None = None
    equivalent: FlowSolution | None = None
    incompressible: FlowSolution | None = None
    # pickled without the fast fields, and with the basis it is combined from
    # (FlowCaches.__getstate__): a solution sent to a Dask worker tabulates the same
    # fast field there, to the bit
    cache: FlowCaches = field(default_factory=FlowCaches, init=False, repr=False, compare=False)

    @property
    def nbytes(self) -> int:
        """Bytes of the NumPy arrays this solution holds: mesh, strengths, wake, and the
        field tables and fast fields cached on it (what a cache bounded in bytes counts)."""
        return deep_nbytes(self.__dict__, arrays_only=True)

    # ----------------------------------------------------------------- field velocity
    @property
    def qinf(self) -> np.ndarray:
        """The free stream (3,), m/s."""
        q = self.flow.freestream if self.freestream is None else self.freestream
        return np.asarray(q, dtype=np.float64)

    @cached_property
    def panels(self) -> PanelSet:
        """Body and wake panels together, as the field-velocity kernels take them."""
        return PanelSet.concat(PanelSet.from_mesh(self.mesh), self.wake)

    @cached_property
    def strengths(self) -> tuple[np.ndarray, np.ndarray]:
        """(sigma, mu) over :attr:`panels` (the wake has no source)."""
        sigma = np.concatenate([self.sigma, np.zeros(self.wake.n)])
        mu = np.concatenate([self.mu, self.mu_wake])
        return np.ascontiguousarray(sigma), np.ascontiguousarray(mu)

    def _incompressible_only(self, what: str) -> None:
        if self.equivalent is not None:
            raise ValueError(
                f"{what} of a compressible flow (mach = {self.flow.mach}) are those of its "
                "equivalent stretched problem: use sol.equivalent (coordinates x / beta)"
            )

    def field_topology(self, core_ratio: float | None = None) -> FieldTopology:
        """Vertices, edges and cores of body and wake panels (cached per core ratio).

        Parameters
        ----------
        core_ratio : float, optional
            Regularisation core as a fraction of each panel's size, dimensionless
            (default ``flow.core_ratio``).

        Returns
        -------
        FieldTopology
        """
        self._incompressible_only("the field topology")
        core = float(self.flow.core_ratio if core_ratio is None else core_ratio)
        cache = self.cache.topology
        if core not in cache:
            cache[core] = FieldTopology.build(
                self.panels.corners, self.mesh.n_panels, core, self.mesh
            )
        return cache[core]

    def field_tables(self, core_ratio: float | None = None) -> FieldTables:
        """Edge/vertex tables for the field-velocity kernel (cached per core ratio).

        Parameters
        ----------
        core_ratio : float, optional
            Regularisation core as a fraction of each panel's size, dimensionless
            (default ``flow.core_ratio``).

        Returns
        -------
        FieldTables
            Its ``velocity(points)`` is :meth:`velocity`'s kernel.
        """
        self._incompressible_only("the field tables")
        core = float(self.flow.core_ratio if core_ratio is None else core_ratio)
        cache = self.cache.tables
        if core not in cache:
            sigma, mu = self.strengths
            cache[core] = self.field_topology(core).tables(sigma, mu, self.qinf)
        return cache[core]

    def fast_field(
        self,
        plane_x: float | None = None,
        tol: float = 1e-3,
        y_range: tuple[float, float] | None = None,
        release=None,
        release_line=None,
    ):
        """The tabulated fast field (:mod:`icecore.flow.fastfield`), built once per
        (plane_x, tol, y_range, release, release_line) and cached on this solution;
        ``y_range`` (m) is the span stations a wing's pieces are released from (None: the
        whole span), ``release`` (k, 3) m an aircraft's release points (None: everywhere),
        ``release_line`` the leading edge they leave
        (:class:`~icecore.flow.fastfield.ReleaseLine`; None: no release grids).

        Parameters
        ----------
        plane_x : float, optional
            x of the collection plane the table reaches, m (None: the default extent).
        tol : float, default 1e-3
            Largest error of the tabulated velocity, as a fraction of the free-stream
            speed, dimensionless.
        y_range : (float, float), optional
            Span stations a wing's pieces are released from, m (None: the whole span).
        release : array_like, shape (k, 3), optional
            An aircraft's release points, m (None: everywhere).
        release_line : ReleaseLine, optional
            The leading edge the pieces leave (None: no release grids).

        Returns
        -------
        FastField
            The tables the trajectory kernels interpolate (``velocity_model="fast"``).
        """
        from icecore.flow.fastfield import build_fast_field

        cache = self.cache.fast
        key = self.fast_field_key(plane_x, tol, y_range, release, release_line)
        if key not in cache and self.equivalent is not None:
            cache[key] = self._compressible_fast_field(plane_x, tol, y_range, release, release_line)
        if key not in cache:
            cache[key] = build_fast_field(
                self,
                plane_x=plane_x,
                tol=tol,
                y_range=key[2],
                release=None if key[3] is None else np.array(key[3]),
                release_line=release_line,
            )
        return cache[key]

    def _compressible_fast_field(self, plane_x, tol, y_range, release, release_line):
        """The equivalent problem's fast field, its points and its release line mapped to
        x / beta, with the kernel's compressibility map: the contract ``tol * U`` on the
        physical velocity asks ``tol beta² U / U_eq`` of the equivalent's tables (their
        perturbation is scaled by at most 1 / beta²)."""
        from icecore.flow import compressibility as cmp
        from icecore.flow.fastfield import ReleaseLine

        flow, eq = self.flow, self.equivalent
        b = flow.beta
        line = release_line
        if line is not None:
            axis = np.asarray(line.axis, dtype=np.float64) * np.array([1.0 / b, 1.0, 1.0])
            line = ReleaseLine.of(
                cmp.map_points(np.asarray(line.points), flow.mach), axis, line.chord
            )
        ff = eq.fast_field(
            None if plane_x is None else float(plane_x) / b,
            tol=float(tol) * b * b * flow.speed / eq.flow.speed,
            y_range=y_range,
            release=None if release is None else cmp.map_points(np.asarray(release), flow.mach),
            release_line=line,
        )
        return dataclasses.replace(ff, mach=cmp.field_map(flow))

    def fast_field_key(
        self, plane_x=None, tol: float = 1e-3, y_range=None, release=None, release_line=None
    ) -> tuple:
        """The key :meth:`fast_field` caches a table under (hashable, by value).  A single
        body's tables do not depend on ``release`` (only an aircraft's are planned around
        it), so it is left out of the key there: every caller finds the same table.

        Parameters
        ----------
        plane_x, tol, y_range, release, release_line
            As :meth:`fast_field` (m; ``tol`` a fraction of the free-stream speed).

        Returns
        -------
        tuple
            ``(plane_x, tol, y_range, release, release_line)``, normalised.
        """
        yr = None if y_range is None else tuple(sorted(float(v) for v in y_range))
        if int(self.mesh.component.max(initial=0)) == 0:
            release = None
        rel = (
            None
            if release is None
            else tuple(map(tuple, np.asarray(release, dtype=np.float64).reshape(-1, 3).tolist()))
        )
        return (None if plane_x is None else float(plane_x), float(tol), yr, rel, release_line)

    def has_fast_field(
        self, plane_x=None, tol: float = 1e-3, y_range=None, release=None, release_line=None
    ) -> bool:
        """Whether :meth:`fast_field` with these arguments is already built.

        Parameters
        ----------
        plane_x, tol, y_range, release, release_line
            As :meth:`fast_field` (m; ``tol`` a fraction of the free-stream speed).

        Returns
        -------
        bool
        """
        key = self.fast_field_key(plane_x, tol, y_range, release, release_line)
        return key in self.cache.fast

    def exact_field(self):
        """The exact panel sum in the fast path's layout (:func:`~icecore.flow.fastfield.exact_field`),
        what ``velocity_model="exact"`` flies through; cached on this solution.

        Returns
        -------
        FastField
            A field with no tables: every velocity is the panel sum.
        """
        from icecore.flow.fastfield import exact_field

        cache = self.cache.fast
        if "exact" not in cache and self.equivalent is not None:
            from icecore.flow.compressibility import field_map

            cache["exact"] = dataclasses.replace(
                self.equivalent.exact_field(), mach=field_map(self.flow)
            )
        if "exact" not in cache:
            cache["exact"] = exact_field(self)
        return cache["exact"]

    def velocity(self, points, core_ratio: float | None = None) -> np.ndarray:
        """Total velocity (m/s) at ``points`` (n, 3) m (or one point (3,)).

        The exact panel sum (no far-field approximation), evaluated edge by edge.  Safe
        everywhere: near edges and vertices the kernel is regularised by a core
        (``FlowSpec.core_ratio`` × the local panel size, or ``core_ratio`` here); with a
        zero core a point exactly on an edge drops that edge's singular term.  Inside a
        closed body the perturbation potential is zero, so the velocity there is close to
        the free stream.  Never NaN for finite input.

        Parameters
        ----------
        points : array_like, shape (n, 3) or (3,)
            Field points, m, in the body's frame (x downstream, y starboard, z up).
        core_ratio : float, optional
            Regularisation core as a fraction of each panel's size, dimensionless
            (default ``flow.core_ratio``; 0: the bare kernel).

        Returns
        -------
        numpy.ndarray, shape (n, 3) or (3,)
            Total velocity (free stream plus perturbation), m/s.

        Raises
        ------
        ValueError
            Points of another shape, or not finite.

        Examples
        --------
        >>> import icecore as ic
        >>> sol = ic.solve_flow(ic.WingSpec.thesis_mesh(), ic.FlowSpec())
        >>> sol.velocity([[-1.0, 2.5, 0.0]]).shape
        (1, 3)
        """
        pts = np.asarray(points, dtype=np.float64)
        single = pts.ndim == 1
        pts = np.ascontiguousarray(pts.reshape(1, -1) if single else pts)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3); got {np.shape(points)}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("points must be finite (found NaN or inf)")
        if self.equivalent is not None:  # Gothert: read the stretched problem, map back
            from icecore.flow.compressibility import map_points, map_velocity

            eq = self.equivalent
            v_eq = eq.velocity(map_points(pts, self.flow.mach), core_ratio)
            out = map_velocity(v_eq, eq.qinf, self.flow)
            return out[0] if single else out
        out = self.field_tables(core_ratio).velocity(pts)
        return out[0] if single else out

    def inside(self, points) -> np.ndarray:
        """Boolean mask: which points lie inside the closed body (solid-angle test).

        Parameters
        ----------
        points : array_like, shape (n, 3) or (3,)
            Points, m.

        Returns
        -------
        numpy.ndarray of bool, shape (n,)
            True inside the body.
        """
        pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        return solid_angle_sum(pts, self.mesh.corners) > 0.5

    # ----------------------------------------------------------------- surface values
    @cached_property
    def surface_velocity(self) -> np.ndarray:
        """Velocity on each body panel (n, 3) m/s: the tangential free stream minus the
        surface gradient of mu (plus the normal velocity on through-flow faces) (least squares over edge neighbours in the panel's tangent
        plane: central differences on a structured grid, one-sided at its edges)."""
        if self.equivalent is not None:  # the stretched body's, mapped (Gothert)
            from icecore.flow.compressibility import map_velocity

            eq = self.equivalent
            return map_velocity(eq.surface_velocity, eq.qinf, self.flow)
        m = self.mesh
        grad = SurfaceGradient.of(m)(self.mu)
        q = self.qinf
        qt = q[None, :] - (m.normals @ q)[:, None] * m.normals
        # through-flow faces (nacelle inlet and exhaust) also carry their normal velocity
        speed = self.flow.speed if self.face_speed is None else self.face_speed
        vn = np.asarray(m.info.get("vn_per_speed", 0.0)) * speed
        return qt - grad + np.asarray(vn)[..., None] * m.normals

    @cached_property
    def cp(self) -> np.ndarray:
        """Pressure coefficient on each body panel, 1 - |V|² / |Q_inf|² (incompressible);
        at ``flow.mach > 0`` by ``flow.cp_rule`` (:mod:`icecore.flow.compressibility`)."""
        if self.equivalent is not None:
            from icecore.flow import compressibility as cmp

            rule, mach = self.flow.cp_rule, self.flow.mach
            if rule == "prandtl_glauert":
                return cmp.gothert_cp(self.equivalent.cp, mach)
            if self.incompressible is None:
                raise ValueError(f"cp_rule = {rule!r} needs the body's M = 0 solution")
            fn = cmp.karman_tsien_cp if rule == "karman_tsien" else cmp.laitone_cp
            return fn(self.incompressible.cp, mach)
        return (
            1.0
            - np.einsum("ij,ij->i", self.surface_velocity, self.surface_velocity)
            / self.flow.speed**2
        )

    @cached_property
    def _reference(self) -> tuple[float, float, np.ndarray]:
        info = self.mesh.info
        area = float(info.get("area", 1.0))
        chord = float(info.get("mean_chord", 1.0))
        ref = np.asarray(info.get("moment_ref", (0.0, 0.0, 0.0)), dtype=float)
        return area, chord, ref

    @cached_property
    def force_coefficients(self) -> np.ndarray:
        """Pressure force / (q S_ref), body axes (x, y, z)."""
        area, _, _ = self._reference
        m = self.mesh
        return -(self.cp * m.areas) @ m.normals / area

    @property
    def _axes(self) -> tuple[np.ndarray, np.ndarray]:
        a = np.radians(self.flow.aoa_deg)
        drag = np.array([np.cos(a), 0.0, np.sin(a)])
        lift = np.array([-np.sin(a), 0.0, np.cos(a)])
        return lift, drag

    @property
    def cl(self) -> float:
        """Lift coefficient from integrated panel pressure, on the planform area."""
        return float(self.force_coefficients @ self._axes[0])

    @cached_property
    def _trefftz(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The wake's far cross-section: segments (start, end) and their strengths mu_s."""
        start, end, strip = self.mesh.trailing_edge.trefftz_segments()
        return start, end, self.mu_wake[strip]

    @property
    def cl_kutta_joukowski(self) -> float:
        """Lift coefficient from the wake circulation (Kutta-Joukowski,
        F = -rho sum_s mu_s (Q_inf x dl_s) over the wake's cross-section far downstream:
        every trailing-edge segment, and where a wake runs along a body, its span from the
        body line to the junction), a cross-check of :attr:`cl` that is far less
        sensitive to coarse chordwise meshes."""
        if self.wake.n == 0:
            return 0.0
        start, end, mu = self._trefftz
        area, _, _ = self._reference
        f = -(mu[:, None] * np.cross(self.qinf, end - start)).sum(axis=0)
        return float(2.0 * f @ self._axes[0] / (self.flow.speed**2 * area))

    @property
    def cdi(self) -> float:
        """Induced drag coefficient from integrated panel pressure."""
        return float(self.force_coefficients @ self._axes[1])

    @property
    def cm(self) -> float:
        """Pitching moment coefficient about ``moment_ref`` (the root quarter chord for a
        wing), positive nose-up, on planform area × mean chord."""
        area, chord, ref = self._reference
        m = self.mesh
        f = -(self.cp * m.areas)[:, None] * m.normals
        mom = np.cross(m.centroids - ref, f).sum(axis=0)
        return float(mom[1] / (area * chord))

    @property
    def cdi_trefftz(self) -> float:
        """Induced drag from the wakes' far field (Trefftz plane), a cross-check of
        :attr:`cdi`: every wake strip, projected on the y-z plane, is a pair of 2D point
        vortices (+-mu at its ends); D = (rho/2) sum_s mu_s (w_s . n_s) l_s with w_s the
        velocity all strips induce at strip s's midpoint, n_s its normal in the plane
        ((0, 1) for a strip along +y) and l_s its length.  Every lifting surface counts,
        vertical ones too."""
        if self.wake.n == 0:
            return 0.0
        start, end, mu = self._trefftz
        p1, p2 = start[:, 1:], end[:, 1:]
        mid = 0.5 * (p1 + p2)

        def kernel(r):  # a unit 2D vortex at r from the point, in (y, z)
            r2 = np.einsum("ijk,ijk->ij", r, r)
            r2 = np.where(r2 > 0, r2, np.inf)
            return np.stack([-r[..., 1], r[..., 0]], axis=-1) / r2[..., None]

        k = kernel(p2[None, :, :] - mid[:, None, :]) - kernel(p1[None, :, :] - mid[:, None, :])
        w = (mu[None, :, None] * k).sum(axis=1) / (2 * np.pi)
        t = p2 - p1
        n = np.stack([-t[:, 1], t[:, 0]], axis=1)  # length-weighted normal
        area, _, _ = self._reference
        return float(np.sum(mu * np.einsum("ij,ij->i", w, n)) / (self.flow.speed**2 * area))

    def component_loads(self):
        """Pressure loads per component and in total, as a DataFrame with one row per
        component (and ``total``): CL, CD (induced: pressure drag of the inviscid
        solution), CY (side force, +y), CM (pitching moment about ``moment_ref``, nose-up
        positive), all on the mesh's reference area and chord (``mesh.info``: the main
        wing's planform area and mean chord for an aircraft), and the panel count.  The
        nacelles' inlet and exhaust faces are left out (walls only).

        Returns
        -------
        pandas.DataFrame
            Index ``component`` (the mesh's component names, then ``total``); columns
            ``CL``, ``CD``, ``CY``, ``CM`` (dimensionless) and ``panels``; ``attrs`` hold the
            reference ``area`` (m²), ``chord`` (m) and ``moment_ref`` (m).

        Examples
        --------
        >>> import icecore as ic
        >>> sol = ic.solve_flow(ic.WingSpec.thesis_mesh(), ic.FlowSpec())
        >>> list(sol.component_loads().columns)
        ['CL', 'CD', 'CY', 'CM', 'panels']
        """
        import pandas as pd

        area, chord, ref = self._reference
        m = self.mesh
        f = -(self.cp * m.areas)[:, None] * m.normals / area
        mom = np.cross(m.centroids - ref, f)[:, 1] / chord
        lift, drag = self._axes
        rows = {}
        # walls only: a through-flow face is a plane in the stream, not a surface a
        # pressure acts on (its momentum flux is the engine's business, not the airframe's)
        wall = np.asarray(m.info.get("vn_per_speed", np.zeros(m.n_panels))) == 0.0
        groups = [(name, wall & (m.component == k)) for k, name in enumerate(m.component_names)]
        for name, sel in [*groups, ("total", wall)]:
            fc = f[sel].sum(axis=0)
            rows[name] = {
                "CL": float(fc @ lift),
                "CD": float(fc @ drag),
                "CY": float(fc[1]),
                "CM": float(mom[sel].sum()),
                "panels": int(sel.sum()),
            }
        out = pd.DataFrame.from_dict(rows, orient="index")
        out.index.name = "component"
        out.attrs.update(area=area, chord=chord, moment_ref=tuple(float(v) for v in ref))
        return out

    def section_cp(self, y: float) -> tuple[np.ndarray, np.ndarray]:
        """Chordwise Cp of the wing strip nearest span station ``y`` (m): returns
        (x/c of the collocation points, Cp), in the panel order of the section (TE over
        the upper surface to the LE, then the lower surface back to the TE).

        Parameters
        ----------
        y : float
            Span station, m (the strip whose centre is nearest is taken).

        Returns
        -------
        x_over_c, cp : numpy.ndarray
            Chordwise position of the collocation points as a fraction of the local
            chord, and the pressure coefficient there (both dimensionless).

        Raises
        ------
        ValueError
            A solution whose mesh is not a wing's (no strips).
        """
        info = self.mesh.info
        if "strip_panels" not in info:
            raise ValueError("section_cp needs a wing mesh")
        strips = np.asarray(info["strip_panels"])
        centres = np.asarray(info["strip_y"])
        s = int(np.argmin(np.abs(centres - y)))
        idx = strips[s]
        c = self.mesh.centroids[idx]
        x_le = c[:, 0].min()
        chord = float(info["strip_chord"][s])
        return (c[:, 0] - x_le) / chord, self.cp[idx]

    # ----------------------------------------------------------------- notebook display
    # renderers that icecore.ui.display registers in icecore._hooks (it sits above the flow
    # layer, which never imports it)
    def __repr__(self) -> str:
        return _hooks.render(
            "flow_repr", self, lambda s: f"<FlowSolution: {s.mesh.n_panels} panels>"
        )

    def _repr_pretty_(self, p, cycle: bool) -> None:
        p.text(repr(self) if cycle else _hooks.render("flow_text", self, repr))

    def _repr_html_(self) -> str | None:
        return _hooks.render("flow_html", self, lambda _: None)
