"""The Aircraft page's inputs and its cached, budgeted panel solve (no widgets here
except the spinner and progress bar of a solve).

* An aircraft comes from a preset, an uploaded :class:`~icecore.specs.AircraftSpec` TOML
  (parsed as data, size limited, :class:`~icecore.specs.SpecError` on a bad value), or an
  uploaded surface mesh (written to a temporary file and read by
  :func:`icecore.geometry.read_mesh`, size and panel limited, :class:`MeshError` on a bad
  mesh).
* Its united, tagged panel mesh is built once per process and kept in
  :data:`pages._cache.RESULTS` (byte bounded), so the page can say how many panels it has
  and project the solve before anyone presses **Solve**.
* The solve runs in a background flight through the server's run gate
  (:data:`pages._cache.FLIGHTS`), is refused above the run budget
  (:func:`pages._cache.run_budget_s`), and its solution is kept in
  :data:`pages._cache.FLOWS` (byte bounded), keyed on the aircraft spec's TOML (or the
  mesh file's SHA-256 and read options) and the flow's TOML.
* :data:`pages._cache.COST` (the one :class:`icecore.ui.serve.CostModel`) projects the solve
  from its panel count and learns this server's pace from every aircraft solve.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import icecore as ic
from icecore.geometry import read_mesh
from icecore.geometry.aircraft import aircraft_mesh
from icecore.geometry.mesh import MeshError
from icecore.specs import MAX_TOML_BYTES, AircraftSpec, FlowSpec, SpecError, dumps_toml, loads_toml

from . import _cache as cache

#: The presets, by the label the page shows.
PRESETS = {
    "Aft-engine jet (Learjet 45 size, ~6,000 panels)": AircraftSpec.aft_engine_jet,
    "Thesis wing-body (Table 3.2 wing, ~7,500 panels)": AircraftSpec.thesis_wing_body,
}
#: Mesh files the page reads (the suffixes of :data:`icecore.geometry.meshfile.FORMATS`).
MESH_TYPES = ["stl", "obj", "vtk", "vtu", "msh"]
#: Largest uploaded mesh file (bytes): a 20,000-triangle ASCII STL is about 5 MB.
MAX_MESH_BYTES = 25_000_000
#: Largest uploaded mesh the page solves (panels; the run budget may refuse less).
MAX_MESH_PANELS = 20_000
USER_ERRORS = (SpecError, MeshError, ValueError)


# --------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class Body:
    """What the page solves: ``key`` identifies it in the caches, ``spec`` is the
    AircraftSpec (None for a mesh file), ``label`` says what it is."""

    key: str
    label: str
    spec: AircraftSpec | None = None
    mesh_bytes: bytes | None = None
    mesh_name: str = ""
    mesh_options: tuple = ()


def preset_body(label: str) -> Body:
    spec = PRESETS[label]()
    return Body(key=dumps_toml(spec), label=spec.name, spec=spec)


def spec_body(name: str, data: bytes) -> Body:
    """An uploaded AircraftSpec TOML (data only, never executed); raises SpecError."""
    if len(data) > MAX_TOML_BYTES:
        raise SpecError(f"the file is {len(data):,} bytes; the limit is {MAX_TOML_BYTES:,} bytes")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SpecError(f"not UTF-8 text (byte {exc.start}): save it as plain text") from None
    spec = loads_toml(text)
    if not isinstance(spec, AircraftSpec):
        raise SpecError(
            f"it holds a {type(spec).__name__}; this page needs an [AircraftSpec] table "
            "(download a preset's spec below for an example)"
        )
    return Body(key=dumps_toml(spec), label=spec.name, spec=spec)


def mesh_body(
    name: str,
    data: bytes,
    units: str = "m",
    trailing_edges: str | None = "auto",
    fix_normals: bool = False,
    area: float = 1.0,
    chord: float = 1.0,
) -> Body:
    """An uploaded surface mesh (read when first needed, by :func:`mesh_of`)."""
    if len(data) > MAX_MESH_BYTES:
        raise MeshError(f"the file is {len(data):,} bytes; the limit is {MAX_MESH_BYTES:,} bytes")
    suffix = Path(name).suffix.lower()
    if suffix.lstrip(".") not in MESH_TYPES:
        raise MeshError(
            f"unsupported mesh format {suffix or '(no suffix)'!r}; supported: {', '.join(MESH_TYPES)}"
        )
    if not (area > 0 and chord > 0):
        raise MeshError("the reference area and chord must be positive")
    options = (units, trailing_edges, bool(fix_normals), float(area), float(chord))
    digest = hashlib.sha256(data).hexdigest()
    key = f"mesh:{suffix}:{digest}:{options!r}"
    return Body(
        key=key,
        label=name,
        mesh_bytes=data,
        mesh_name=name,
        mesh_options=options,
    )


def _read_uploaded(body: Body):
    units, te, fix, area, chord = body.mesh_options
    suffix = Path(body.mesh_name).suffix.lower()
    fd, tmp = tempfile.mkstemp(suffix=suffix, prefix="icecore_upload_")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(body.mesh_bytes)
        try:
            return read_mesh(
                tmp,
                units=units,
                trailing_edges=te,
                fix_normals=fix,
                max_panels=MAX_MESH_PANELS,
                info={"area": area, "mean_chord": chord},
            )
        except MeshError as exc:
            # name the user's file, not the temporary copy
            raise MeshError(str(exc).replace(tmp, body.mesh_name)) from None
        except (OSError, ValueError, KeyError, IndexError, RuntimeError) as exc:
            raise MeshError(f"cannot read it as a mesh: {type(exc).__name__}: {exc}") from None
    finally:
        try:
            os.unlink(tmp)
        except OSError:
            pass


def mesh_of(body: Body):
    """The body's united, tagged panel mesh, built once per process (kept in RESULTS)."""
    key = ("aircraft mesh", body.key)

    def build():
        if body.spec is not None:
            return aircraft_mesh(body.spec)
        return _read_uploaded(body)

    return cache.RESULTS.get_or_compute(key, build)


def is_new_mesh(body: Body) -> bool:
    return ("aircraft mesh", body.key) not in cache.RESULTS


# --------------------------------------------------------------------------- solve
def flow_key(body: Body, flow: FlowSpec) -> tuple[str, ...]:
    """The body's solution's key in FLOWS: for an aircraft spec, the key an aircraft study
    of it uses (``pages._cache._flow_key``: the spec's and the flow's TOML), so a study
    run from this page flies through the solution solved here."""
    if body.spec is not None:
        return (dumps_toml(body.spec), dumps_toml(flow))
    return ("aircraft", body.key, dumps_toml(flow))


def has_basis(body: Body, flow: FlowSpec) -> bool:
    """True when the body's geometry is solved on this server (its flow basis is cached),
    so that ``flow``, at any angle of attack or speed, combines from it without a solve."""
    from icecore.flow.basis import basis_key, uses_basis

    spec = body.spec
    return spec is not None and uses_basis(spec, flow) and basis_key(spec, flow) in cache.BASES


def cached_solution(body: Body, flow: FlowSpec):
    """The body's solution at ``flow`` if it is in FLOWS (a use), else None."""
    try:
        return cache.FLOWS.get(flow_key(body, flow))
    except KeyError:
        return None


def start_solve(body: Body, flow: FlowSpec, mesh):
    """Start (or join) the flight that solves ``body`` at ``flow`` and stores it in FLOWS."""
    key = flow_key(body, flow)
    spec = body.spec

    def work(flight):
        hit = cache.FLOWS.peek(key)
        if hit is not None:
            return hit
        if flight.cancel.is_set():
            return None
        flight.stage = f"solving {mesh.n_panels:,} panels"
        t0 = time.perf_counter()
        combined = has_basis(body, flow)  # no solve: nothing to learn the pace from
        # an aircraft spec is solved as a study solves it (its flow basis keyed on the
        # spec), so that its studies, at this flow or any other angle of attack or speed,
        # fly the fast field `run_study` of the same spec flies, to the bit
        sol = ic.solve_flow(mesh if spec is None else spec, flow)
        if not combined:
            cache.COST.learn_solve(mesh.n_panels, flow, time.perf_counter() - t0)
        flight.info["stored"] = cache.FLOWS.put(key, sol)
        return sol

    return cache.FLIGHTS.start(key, work, label=f"aircraft flow {body.label}"[:60])


def python_snippet(body: Body, flow: FlowSpec, spec_file: str) -> str:
    """Python that solves the same flow outside the server."""
    load = (
        f'ac = ic.load_toml("{spec_file}")'
        if body.spec is not None
        else (
            f"ac = ic.geometry.read_mesh({body.mesh_name!r}, units={body.mesh_options[0]!r}, "
            f"trailing_edges={body.mesh_options[1]!r}, fix_normals={body.mesh_options[2]!r}, "
            f'info={{"area": {body.mesh_options[3]!r}, "mean_chord": {body.mesh_options[4]!r}}})'
        )
    )
    return (
        "import icecore as ic\n"
        f"{load}\n"
        f"flow = ic.FlowSpec(**{flow.model_dump()!r})\n"
        "sol = ic.solve_flow(ac, flow)\n"
        "print(sol.component_loads())"
    )
