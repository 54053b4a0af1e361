"""AOA-free flow: the panel solution as a combination of unit free streams.

With the wake along the chord (``FlowSpec.wake_direction="chord"``, the default; every
lifting surface of an aircraft sheds along +x too) the wake's geometry does not depend on
the free stream, so neither do the influence matrices C_eff and B of the Dirichlet system
(docs/physics.md section 2).  The sources are linear in the free stream,

    sigma = U vn_per_speed - n . Q_inf,    Q_inf = U (cos a, 0, sin a),

and so is the solution mu = C_eff^-1 (-B sigma).  A :class:`FlowBasis` solves the system
once per geometry (mesh and wake) for the unit free streams along x, y (direct solves only;
``FlowSpec`` has no sideslip) and z, and, for a mesh with through-flow nacelle faces, for
the face flux alone (``vn_per_speed`` at 1 m/s, no free stream; it is proportional to U
times each nacelle's mass-flow ratio, which the geometry fixes).  Any flow is then

    strengths(flow) = sum_k coefficients(flow)[k] * strengths_k,
    coefficients = {"x": Q_x, "y": Q_y, "z": Q_z, "face": U},

a few vector additions: no assembly and no solve (``FlowSolution.timings`` says so).  Density
and gravity do not enter the flow.  A free-stream wake (``wake_direction="freestream"``)
moves with the angle of attack, so :func:`icecore.flow.solver.solve_flow` solves such flows
one by one as before.

:func:`flow_basis` keeps the bases of a process in a cache bounded in bytes
(:data:`BASIS_CACHE`, ``ICECORE_BASIS_CACHE_MB``, default 500; least recently used first,
the newest always kept), keyed on the geometry (:func:`basis_key`): the body and the flow
settings that shape the system (``wake_length``, ``wake_direction``, ``far_factor``, ``solver``, ``solver_tol``),
never the speed, the angle of attack, the density or gravity.
"""

from __future__ import annotations

import hashlib
import time
import uuid
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property

import numpy as np

from icecore.cache import ByteLRU, deep_nbytes, env_budget
from icecore.flow.caches import FlowCaches
from icecore.flow.linear import MAX_DENSE, solve_doublets_many
from icecore.flow.problem import body_mesh, wake_panels
from icecore.flow.solution import FlowSolution, PanelSet
from icecore.geometry.mesh import PanelMesh
from icecore.specs import AircraftSpec, FlowSpec, WingSpec

__all__ = [
    "BASIS_CACHE",
    "GEOMETRY_FIELDS",
    "FlowBasis",
    "basis_key",
    "cached_basis",
    "clear_basis_cache",
    "flow_basis",
    "uses_basis",
]

#: The FlowSpec fields that shape the linear system (a basis is keyed on them); the rest
#: (speed, aoa_deg, density, gravity, core_ratio) are free.
GEOMETRY_FIELDS = ("wake_length", "wake_direction", "far_factor", "solver", "solver_tol")

#: The basis solutions, in the order they are combined.
AXES = ("x", "y", "z")


def uses_basis(body, flow: FlowSpec) -> bool:
    """True when ``flow`` is a combination of unit free streams on ``body``: a chordwise
    wake, or a mesh that sheds none."""
    if flow.wake_direction == "chord":
        return True
    return isinstance(body, PanelMesh) and body.trailing_edge is None


def _digest(h, value) -> None:
    """Feed a mesh's arrays and info values into the hash ``h`` (order-stable)."""
    if isinstance(value, np.ndarray):
        h.update(str((value.dtype.str, value.shape)).encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, dict):
        for k in sorted(value, key=str):
            h.update(repr(k).encode())
            _digest(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(f"seq{len(value)}".encode())
        for v in value:
            _digest(h, v)
    elif hasattr(value, "__dict__") and type(value).__module__.startswith("icecore"):
        _digest(h, vars(value))
    else:
        h.update(repr(value).encode())


def _mesh_digest(mesh: PanelMesh) -> str:
    h = hashlib.sha1()
    for name in ("vertices", "quads", "component"):
        _digest(h, getattr(mesh, name))
    _digest(h, tuple(mesh.component_names))
    te = mesh.trailing_edge
    if te is not None:
        _digest(
            h,
            (
                te.upper,
                te.lower,
                te.start,
                te.end,
                *(b.points for b in te.body_lines),
                *(p for d in te.detours for p in (d.start, d.end)),
            ),
        )
    _digest(h, mesh.info)
    return h.hexdigest()


def basis_key(body, flow: FlowSpec) -> str:
    """The geometry a flow basis depends on, as text: the body (a spec's JSON, a mesh's
    content digest) and the :data:`GEOMETRY_FIELDS` of ``flow``."""
    settings = ",".join(f"{k}={getattr(flow, k)!r}" for k in GEOMETRY_FIELDS)
    if isinstance(body, (WingSpec, AircraftSpec)):
        what = f"{type(body).__name__}:{body.model_dump_json()}"
    else:
        what = f"mesh:{_mesh_digest(body_mesh(body))}"
    return f"{what}|{settings}|max_dense={MAX_DENSE}"


def _geometry_flow(flow: FlowSpec) -> FlowSpec:
    """The basis's own flow: ``flow``'s geometry settings at 1 m/s along +x."""
    return flow.replace(speed=1.0, aoa_deg=0.0)


@dataclass(frozen=True, eq=False)
class FlowBasis:
    """The panel solution of one geometry for unit free streams, and every flow from it.

    Build one with :meth:`build` (or :func:`flow_basis`, cached); :meth:`solution` gives
    the :class:`~icecore.flow.solution.FlowSolution` of any flow with the same
    :data:`GEOMETRY_FIELDS` (any speed, angle of attack, density, gravity, core ratio).

    Attributes
    ----------
    mesh : PanelMesh
    flow : FlowSpec
        The geometry settings, at 1 m/s and 0 degrees.
    wing, aircraft : WingSpec, AircraftSpec or None
        The body, when it was given as a spec.
    wake : PanelSet
        The chordwise Kutta wake (the same for every flow).
    sigma, mu : dict of str to (N,) float64
        Source (m/s) and doublet (m²/s) strengths of each basis solution, per m/s of its
        coefficient: ``"x"``, ``"y"`` (direct solves), ``"z"``, and ``"face"`` on a mesh
        with through-flow faces.
    timings : dict
        ``mesh_s``, ``assemble_s``, ``solve_s`` of building the basis.
    solver_info : dict
        :func:`icecore.flow.linear.solve_doublets_many`'s ``info`` (``rhs``: basis size).
    token : str
        This basis's identity, kept by its pickled copies: the solutions a Dask worker
        receives from one basis share one copy there (:class:`~icecore.flow.caches.FlowCaches`).
    cache : FlowCaches
        The unit solutions' fast-field tabulations and node store, under its lock
        (:class:`~icecore.flow.caches.FlowCaches`); not an argument.
    """

    mesh: PanelMesh
    flow: FlowSpec
    wing: WingSpec | None
    aircraft: AircraftSpec | None
    wake: PanelSet
    sigma: dict
    mu: dict
    timings: dict = field(default_factory=dict)
    solver_info: dict = field(default_factory=dict)
    token: str = field(default_factory=lambda: uuid.uuid4().hex, repr=False, compare=False)
    cache: FlowCaches = field(default_factory=FlowCaches, init=False, repr=False, compare=False)

    # ------------------------------------------------------------------ building
    @classmethod
    def build(
        cls,
        body: WingSpec | AircraftSpec | PanelMesh | Sequence,
        flow: FlowSpec | None = None,
        axes: Sequence[str] | None = None,
    ) -> FlowBasis:
        """Solve the unit free streams (and the face flux) of ``body`` once.

        Parameters
        ----------
        body : WingSpec, AircraftSpec, PanelMesh, or a list of them
            As :func:`icecore.flow.solver.solve_flow` takes it.
        flow : FlowSpec, optional
            Only its :data:`GEOMETRY_FIELDS` matter (default: ``FlowSpec()``'s).
        axes : sequence of "x", "y", "z", optional
            The unit free streams to solve.  Default: all three for a direct solve (each
            more right-hand side is one back-substitution), ``("x", "z")`` for an iterative
            one (each is one more GMRES and near-field pass; FlowSpec has no sideslip).

        Returns
        -------
        FlowBasis

        Raises
        ------
        ValueError
            For a free-stream wake on a lifting body (its geometry moves with the flow).
        """
        flow = flow or FlowSpec()
        t0 = time.perf_counter()
        wing = body if isinstance(body, WingSpec) else None
        aircraft = body if isinstance(body, AircraftSpec) else None
        mesh = body_mesh(body)
        if flow.wake_direction != "chord" and mesh.trailing_edge is not None:
            raise ValueError(
                "a flow basis needs wake_direction='chord' (a free-stream wake moves with the "
                "angle of attack); solve such flows one by one with solve_flow"
            )
        t_mesh = time.perf_counter() - t0
        unit = _geometry_flow(flow)
        wake = PanelSet.from_corners(wake_panels(mesh, unit))
        te = mesh.trailing_edge
        n = mesh.n_panels
        method = flow.solver
        if method == "auto":
            method = "direct" if n <= MAX_DENSE or flow.far_factor <= 0.0 else "iterative"
        if axes is None:
            axes = AXES if method == "direct" else ("x", "z")
        axes = tuple(a for a in AXES if a in set(axes))
        if not axes:
            raise ValueError("axes must name at least one of 'x', 'y', 'z'")
        sigmas = {a: np.ascontiguousarray(-mesh.normals[:, AXES.index(a)]) for a in axes}
        vn = np.asarray(mesh.info.get("vn_per_speed", 0.0), dtype=np.float64)
        if np.any(vn != 0.0):
            sigmas["face"] = np.ascontiguousarray(np.broadcast_to(vn, (n,)), dtype=np.float64)
        no_te = np.empty(0, dtype=np.int64)
        mu, info = solve_doublets_many(
            mesh,
            wake,
            te.wake_upper if wake.n else no_te,
            te.wake_lower if wake.n else no_te,
            np.stack(list(sigmas.values()), axis=1),
            far_factor=flow.far_factor,
            method=method,
            tol=flow.solver_tol,
        )
        mus = {k: np.ascontiguousarray(mu[:, i]) for i, k in enumerate(sigmas)}
        return cls(
            mesh=mesh,
            flow=unit,
            wing=wing,
            aircraft=aircraft,
            wake=wake,
            sigma=sigmas,
            mu=mus,
            timings={
                "mesh_s": t_mesh,
                "assemble_s": info["assemble_s"],
                "solve_s": info["solve_s"],
            },
            solver_info=info,
        )

    @classmethod
    def of(cls, sol: FlowSolution) -> FlowBasis:
        """The (cached) basis of a solution's geometry, built if the process has none:
        what a per-basis consumer (a fast-field table) needs from a ``FlowSolution``.

        Parameters
        ----------
        sol : FlowSolution

        Returns
        -------
        FlowBasis

        Raises
        ------
        ValueError
            For a solution with a free-stream wake (it has no basis).
        """
        body = sol.wing or sol.aircraft or sol.mesh
        if not uses_basis(body, sol.flow):
            raise ValueError("a flow with wake_direction='freestream' has no flow basis")
        return flow_basis(body, sol.flow)

    def __getstate__(self):
        # what a solution shipped to another process needs of its basis: its fields, the
        # strengths (its caches, the tables with their locks and the unit solutions, are
        # rebuilt there, to the bit)
        return {f.name: self.__dict__[f.name] for f in fields(self) if f.name != "cache"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.__dict__["cache"] = FlowCaches()

    # ------------------------------------------------------------------ combining
    @property
    def keys(self) -> tuple[str, ...]:
        """The basis solutions, in the order they are combined."""
        return tuple(self.sigma)

    @property
    def nbytes(self) -> int:
        """Bytes of the arrays this basis holds (mesh, strengths, wake, and the unit
        solutions with whatever tables are cached on them)."""
        return deep_nbytes(self.__dict__, arrays_only=True)

    def accepts(self, flow: FlowSpec) -> bool:
        """True when ``flow`` has this basis's :data:`GEOMETRY_FIELDS`.

        Parameters
        ----------
        flow : FlowSpec

        Returns
        -------
        bool
        """
        return all(getattr(flow, k) == getattr(self.flow, k) for k in GEOMETRY_FIELDS)

    def coefficients(self, flow: FlowSpec) -> dict[str, float]:
        """The weights of the basis solutions in ``flow``'s solution, m/s:
        ``sol(flow) = sum_k coefficients[k] * unit_solutions[k]`` (strengths, free stream,
        face speed, and so the field velocity).  ``x``, ``y``, ``z``: the free stream's
        components (``FlowSpec.freestream``); ``face``: the speed.

        Parameters
        ----------
        flow : FlowSpec

        Returns
        -------
        dict of str to float
            Weight per basis solution (``x``, ``y``, ``z``, ``face``), m/s.

        Raises
        ------
        ValueError
            When ``flow``'s geometry settings differ from the basis's, or its free stream
            has a component along an axis the basis did not solve.
        """
        if not self.accepts(flow):
            diff = {
                k: (getattr(flow, k), getattr(self.flow, k))
                for k in GEOMETRY_FIELDS
                if getattr(flow, k) != getattr(self.flow, k)
            }
            raise ValueError(
                f"this flow basis was built for other geometry settings (flow, basis): {diff}"
            )
        q = np.asarray(flow.freestream, dtype=np.float64)
        coef = {}
        for i, axis in enumerate(AXES):
            if axis in self.sigma:
                coef[axis] = float(q[i])
            elif q[i] != 0.0:
                raise ValueError(
                    f"the free stream has a {axis} component ({q[i]:g} m/s) and this basis "
                    f"holds no unit {axis} solution (FlowBasis.build(axes=...))"
                )
        if "face" in self.sigma:
            coef["face"] = float(flow.speed)
        return coef

    def strengths(self, flow: FlowSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(sigma, mu, mu_wake) of ``flow``: body sources (N,) m/s, body doublets (N,) and
        wake doublets (S,) m²/s, combined from the basis.

        Parameters
        ----------
        flow : FlowSpec

        Returns
        -------
        sigma, mu, mu_wake : numpy.ndarray
        """
        coef = self.coefficients(flow)
        n = self.mesh.n_panels
        sigma = np.zeros(n)
        mu = np.zeros(n)
        for k, c in coef.items():
            sigma += c * self.sigma[k]
            mu += c * self.mu[k]
        te = self.mesh.trailing_edge
        mu_wake = mu[te.wake_upper] - mu[te.wake_lower] if self.wake.n else np.empty(0)
        return sigma, mu, mu_wake

    def solution(self, flow: FlowSpec | None = None) -> FlowSolution:
        """The :class:`~icecore.flow.solution.FlowSolution` of ``flow`` (default
        ``FlowSpec()``), combined from the basis: no assembly, no solve.  Its ``timings``
        hold ``mesh_s = assemble_s = solve_s = 0`` and ``basis_s`` (the combination);
        ``solver_info`` is the basis's, with ``from_basis=True``.

        Parameters
        ----------
        flow : FlowSpec, optional
            With this basis's geometry settings (default ``FlowSpec()``).

        Returns
        -------
        FlowSolution
        """
        flow = flow or FlowSpec()
        t0 = time.perf_counter()
        sigma, mu, mu_wake = self.strengths(flow)
        info = {**self.solver_info, "from_basis": True}
        sol = FlowSolution(
            mesh=self.mesh,
            flow=flow,
            wing=self.wing,
            aircraft=self.aircraft,
            sigma=sigma,
            mu=mu,
            wake=self.wake,
            mu_wake=mu_wake,
            timings={
                "mesh_s": 0.0,
                "assemble_s": 0.0,
                "solve_s": 0.0,
                "basis_s": time.perf_counter() - t0,
            },
            solver_info=info,
        )
        # the fast field's tables are combined from the unit solutions' (a weak reference:
        # a solution does not keep an evicted basis alive, nor count its bytes)
        sol.cache.basis = weakref.ref(self)
        return sol

    @cached_property
    def unit_solutions(self) -> dict[str, FlowSolution]:
        """One :class:`~icecore.flow.solution.FlowSolution` per basis solution, keyed as
        :attr:`keys`: ``"x"``, ``"y"``, ``"z"``: a 1 m/s free stream along that axis (no
        face flux); ``"face"``: the through-flow faces at 1 m/s, no free stream.  Their
        ``qinf`` and face speed are set explicitly (``FlowSolution.freestream``,
        ``face_speed``); their ``flow`` is the basis's (1 m/s, 0 degrees), so their
        velocities and strengths add up exactly (``sum coefficients[k] * unit[k]``), while
        ``cp`` and loads, quadratic in the velocity, do not.  Built once and kept."""
        out = {}
        te = self.mesh.trailing_edge
        for k in self.keys:
            mu = self.mu[k]
            q = np.zeros(3)
            if k in AXES:
                q[AXES.index(k)] = 1.0
            out[k] = FlowSolution(
                mesh=self.mesh,
                flow=self.flow,
                wing=self.wing,
                aircraft=self.aircraft,
                sigma=self.sigma[k],
                mu=mu,
                wake=self.wake,
                mu_wake=mu[te.wake_upper] - mu[te.wake_lower] if self.wake.n else np.empty(0),
                timings={"mesh_s": 0.0, "assemble_s": 0.0, "solve_s": 0.0, "basis_s": 0.0},
                solver_info={**self.solver_info, "from_basis": True},
                freestream=q,
                face_speed=1.0 if k == "face" else 0.0,
            )
        return out

    def __repr__(self) -> str:
        return (
            f"<FlowBasis: {self.mesh.n_panels} panels, {self.wake.n} wake panels, "
            f"basis {', '.join(self.keys)}>"
        )


# ---------------------------------------------------------------------- process cache
#: The bases of this process, keyed on :func:`basis_key`, bounded in bytes
#: (``ICECORE_BASIS_CACHE_MB``, default 500; least recently used first, the newest always
#: kept since its caller needs it anyway).  The app's ``BASES`` is this object.
BASIS_CACHE = ByteLRU(
    "flow bases",
    env_budget("ICECORE_BASIS_CACHE_MB", 500),
    sizeof=lambda basis: basis.nbytes,
    keep_newest=True,
)


def cached_basis(body, flow: FlowSpec) -> tuple[FlowBasis, bool]:
    """(the cached basis of ``body`` and ``flow``'s geometry, whether this call built it)."""
    built = []

    def build() -> FlowBasis:
        built.append(True)
        return FlowBasis.build(body, flow)

    # one build per geometry at a time; other geometries do not wait for it
    basis = BASIS_CACHE.get_or_compute(basis_key(body, flow), build)
    return basis, bool(built)


def flow_basis(
    body: WingSpec | AircraftSpec | PanelMesh | Sequence, flow: FlowSpec | None = None
) -> FlowBasis:
    """The :class:`FlowBasis` of ``body`` under ``flow``'s geometry settings, built once
    per process and cached (:data:`BASIS_CACHE`, bounded in bytes: ``ICECORE_BASIS_CACHE_MB``).

    Parameters
    ----------
    body : WingSpec, AircraftSpec, PanelMesh, or a list of them
        As :func:`icecore.solve_flow` takes it.
    flow : FlowSpec, optional
        Only its geometry settings count (:data:`GEOMETRY_FIELDS`: ``wake_length``,
        ``wake_direction``, ``far_factor``, ``solver``, ``solver_tol``); default
        ``FlowSpec()``.

    Returns
    -------
    FlowBasis
        The unit free-stream solutions; ``basis.solution(flow)`` gives the
        :class:`FlowSolution` of any flow with the same geometry settings, without a
        solve.
    """
    return cached_basis(body, flow or FlowSpec())[0]


def clear_basis_cache() -> None:
    """Forget every cached basis (tests; a long-lived process changing meshes)."""
    BASIS_CACHE.clear()
