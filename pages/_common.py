"""What every page of the icecore app shares: the sidebar that builds the StudySpec, the
cached flow solutions and studies, progress bars and download buttons.

Pages only lay out widgets and figures; everything they show is computed by ``icecore``
(``solve_flow``, ``run_study``, ``simulate_batch``, ``icecore.stats``) and drawn by
``icecore.plots``.  Heavy results are cached for the whole server process:

* flow solutions with ``st.cache_resource``, keyed on the wing's and flow's TOML text;
* studies with ``st.cache_data``, keyed on the study spec's TOML text (without the inlet,
  which only changes the post-processing), so moving between pages, or coming back to a
  case already run by anyone, is instant.

The sidebar's widgets live in ``st.session_state`` (keys ``in_<section>_<field>``) and are
drawn by the entry point on every page, so every page sees the same spec
(``st.session_state["spec"]``).  A bad value never raises: the spec's own message
(``SpecError``, ``AirfoilError``) is shown right under the widget it names.
"""
from __future__ import annotations

import io
import math
import re
import threading
import time
from dataclasses import fields as dc_fields
from dataclasses import replace
from typing import Any, Callable

import numpy as np
import streamlit as st

import icecore as ic
from icecore import plots
from icecore.geometry import airfoil as af
from icecore.specs import SpecError, StudySpec, dumps_toml, loads_toml

DEFAULT = StudySpec()  # the thesis's Table 3.2 case
SPINNER_TEXT = "Compiling the flow and trajectory kernels (first start only)…"
USER_ERRORS = (SpecError, af.AirfoilError, ValueError)
UNEXPECTED = "Something went wrong on this page (the traceback is in the server log):"
MAX_TOML_UPLOAD = 100_000  # bytes; a study spec is < 2 kB (far more with inline coordinates)
SOURCE_NACA = "NACA code"
SOURCE_DAT = "Uploaded .dat"

# section -> [(field, label, step, format, help)]
FIELDS: dict[str, list[tuple[str, str, float, str | None, str]]] = {
    "wing": [
        ("span", "Span (m)", 0.5, "%.3f", "Root to tip of the modelled wing (the thesis: 5 m)."),
        ("root_chord", "Root chord (m)", 0.1, "%.3f", "Chord at the root, y = 0."),
        ("taper", "Taper ratio (tip / root chord)", 0.05, "%.3f", "1 = rectangular."),
        ("sweep_deg", "Leading-edge sweep (deg)", 5.0, "%.1f", "Sweep of the leading-edge line, positive tip aft."),
        ("n_chord", "Panels around the section", 2, None, "Upper + lower surface, even (the thesis: 18)."),
        ("n_span", "Panels along the span", 1, None, "Root to tip (the thesis: 5)."),
    ],
    "flow": [
        ("speed", "Speed U∞ (m/s)", 1.0, "%.2f", "Free-stream speed."),
        ("aoa_deg", "Angle of attack (deg)", 1.0, "%.2f", "Free stream U (cos α, 0, sin α)."),
        ("density", "Air density ρ (kg/m³)", 0.01, "%.3f", "0.77 kg/m³: about 3,000 m altitude."),
        ("gravity", "Gravity g (m/s²)", 0.01, "%.3f", "Acts along −z."),
    ],
    "plate": [
        ("length", "Length (m)", 0.01, "%.4f", "Longest side of the flat ice plate."),
        ("width", "Width (m)", 0.01, "%.4f", "Must not exceed the length."),
        ("thickness", "Thickness (m)", 0.0005, "%.4f", "Must not exceed the width."),
        ("mass", "Mass (kg)", 0.0005, "%.4f", "The thesis's plate: 7.6 g."),
    ],
    "shed": [
        ("span_y", "Shed span station y (m)", 0.1, "%.3f", "Where on the leading edge the ice breaks off."),
        ("offset", "Shed distance ahead of the leading edge (m)", 0.005, "%.3f", "Released this far upstream (−x)."),
    ],
    "study": [
        ("plane_x", "Collection plane x (m)", 0.5, "%.2f", "The engine-inlet plane, downstream of the wing."),
        ("n_trajectories", "Trajectories N", 100, None, "Pieces released (the thesis: 50 to 5,000)."),
        ("seed", "Random seed", 1, None, "Piece i always gets the same random inputs for a given seed."),
        ("dt", "Time step dt (s)", 1e-4, "%.1e", "RK4 step; 1e-4 s resolves a spinning plate."),
        ("t_end", "Time-out (s)", 0.1, "%.2f", "A piece still flying after this is a time-out."),
    ],
    "inlet": [
        ("y", "Inlet centre y (m)", 0.1, "%.2f", "On the collection plane."),
        ("z", "Inlet centre z (m)", 0.1, "%.2f", "On the collection plane."),
        ("radius", "Inlet radius (m)", 0.05, "%.3f", "Disc radius."),
    ],
}
# velocity model of the trajectories (a choice, not a number), where the spec has one
VELOCITY_MODELS = {"fast": "fast: tabulated flow field", "exact": "exact: full panel sum"}
HAS_VELOCITY_MODEL = "velocity_model" in StudySpec.model_fields

SECTION_OF_MODEL = {"WingSpec": "wing", "FlowSpec": "flow", "PlateSpec": "plate", "ShedSpec": "shed",
                    "InletSpec": "inlet", "SamplingSpec": "sampling", "StudySpec": "study"}
SECTION_TITLES = {"wing": "Wing", "flow": "Flight condition", "plate": "Ice piece", "shed": "Shed point and plane",
                  "inlet": "Engine inlet", "study": "Run settings", "sampling": "Sampling", "general": "Spec"}


def key_of(section: str, field: str) -> str:
    """Session-state key of a sidebar widget."""
    return f"in_{section}_{field}"


# --------------------------------------------------------------------------------------
# state <-> spec
# --------------------------------------------------------------------------------------
def _base_value(spec: StudySpec, section: str, field: str) -> Any:
    if section == "study":
        return getattr(spec, field)
    if section == "inlet":
        return getattr(spec.inlet or ic.InletSpec(), field)
    if section == "plate" and field == "mass":
        return float(spec.plate.mass_kg)
    return getattr(getattr(spec, section), field)


def apply_spec(spec: StudySpec) -> None:
    """Put a spec into the sidebar (its widgets' values); fields without a widget are
    kept through the base spec.  Call only before the widgets are drawn or in a callback."""
    ss = st.session_state
    ss["spec_base"] = dumps_toml(spec)
    for section, rows in FIELDS.items():
        for field, *_ in rows:
            ss[key_of(section, field)] = _base_value(spec, section, field)
    ss["in_inlet_on"] = spec.inlet is not None
    if HAS_VELOCITY_MODEL:
        ss[key_of("study", "velocity_model")] = spec.velocity_model
    w = spec.wing
    if w.coordinates is not None:
        ss["in_airfoil_source"] = SOURCE_DAT
        ss["dat_coords"] = [tuple(map(float, p)) for p in w.coordinates]
        ss["dat_name"] = w.airfoil
        ss.pop("dat_error", None)
    else:
        ss["in_airfoil_source"] = SOURCE_NACA
        ss["in_naca"] = w.airfoil


def init_state() -> None:
    """Session defaults (the thesis's Table 3.2 case), once per session.  The URL query
    parameter ``n`` sets the starting number of trajectories (``/footprint?n=100``)."""
    ss = st.session_state
    if "spec_base" in ss:
        return
    spec = DEFAULT
    n = st.query_params.get("n")
    if n:
        try:
            spec = spec.replace(n_trajectories=int(n))
        except (ValueError, SpecError):
            ss["query_error"] = f"Ignored the URL parameter n = {n!r}: it must be a whole number from 1 to {ic.specs.MAX_TRAJECTORIES:,}."
    apply_spec(spec)


def _slot(section: str, field: str) -> str:
    return f"{section}.{field}"


def parse_errors(message: str, default_slot: str) -> dict[str, list[str]]:
    """Map a SpecError message (one or more ``Model.field = value: rule`` parts joined by
    "; ") to the widget slots they name (``section.field``), else ``default_slot``."""
    out: dict[str, list[str]] = {}
    for part in [p.strip() for p in str(message).split("; ") if p.strip()]:
        slot = default_slot
        m = re.match(r"^(\w+)\.([\w.]+)", part)
        if m and m.group(1) in SECTION_OF_MODEL:
            section = SECTION_OF_MODEL[m.group(1)]
            path = m.group(2).split(".")
            if section == "study" and path[0] in SECTION_OF_MODEL.values() and len(path) > 1:
                section, path = path[0], path[1:]
            known = {f for f, *_ in FIELDS.get(section, [])} | ({"airfoil", "coordinates"} if section == "wing" else set())
            if path[0] in known:
                slot = _slot(section, "airfoil" if path[0] == "coordinates" else path[0])
            elif section in FIELDS:
                slot = _slot(section, "")
        out.setdefault(slot, []).append(part)
    return out


def build_spec(values: Any) -> tuple[StudySpec | None, dict[str, list[str]]]:
    """The StudySpec the sidebar describes, and the errors by widget slot.

    ``values``: the session state (or any mapping with the same keys).  A widget whose
    value equals the base spec's keeps the base spec's field exactly (so the defaults give
    ``StudySpec()`` itself, and a loaded TOML's extra fields survive)."""
    base = loads_toml(values["spec_base"], StudySpec)
    data = base.model_dump()
    errors: dict[str, list[str]] = {}
    for section, rows in FIELDS.items():
        if section == "inlet":
            continue
        target = data if section == "study" else data[section]
        for field, *_ in rows:
            v = values.get(key_of(section, field))
            if v is None:
                errors.setdefault(_slot(section, field), []).append(f"{section}.{field}: enter a number")
                continue
            if v != _base_value(base, section, field):
                target[field] = v
                if section == "plate" and field == "mass":
                    target["density"] = None
    if HAS_VELOCITY_MODEL:
        v = values.get(key_of("study", "velocity_model"))
        if v is not None and v != base.velocity_model:
            data["velocity_model"] = v
    # airfoil
    w = data["wing"]
    if values.get("in_airfoil_source", SOURCE_NACA) == SOURCE_DAT:
        coords = values.get("dat_coords")
        if not coords:
            errors.setdefault(_slot("wing", "airfoil"), []).append("Upload a .dat file (Selig or Lednicer), or choose a NACA code.")
        else:
            w["airfoil"] = values.get("dat_name") or "uploaded"
            w["coordinates"] = [tuple(p) for p in coords]
    else:
        code = str(values.get("in_naca", "") or "").strip()
        if code.lower().endswith(".dat"):
            errors.setdefault(_slot("wing", "airfoil"), []).append(
                f"{code!r}: the app does not read files named in a spec; upload the .dat file instead.")
        w["airfoil"] = code
        w["coordinates"] = None
    # inlet
    if values.get("in_inlet_on"):
        data["inlet"] = {f: values.get(key_of("inlet", f)) for f, *_ in FIELDS["inlet"]}
    else:
        data["inlet"] = None

    parts: dict[str, Any] = {}
    models = {"wing": ic.WingSpec, "flow": ic.FlowSpec, "plate": ic.PlateSpec, "shed": ic.ShedSpec, "sampling": ic.SamplingSpec}
    for section, model in models.items():
        try:
            parts[section] = model(**data[section])
        except USER_ERRORS as exc:
            for slot, msgs in parse_errors(str(exc), _slot(section, "")).items():
                errors.setdefault(slot, []).extend(msgs)
    if data["inlet"] is not None:
        try:
            parts["inlet"] = ic.InletSpec(**data["inlet"])
        except USER_ERRORS as exc:
            for slot, msgs in parse_errors(str(exc), _slot("inlet", "")).items():
                errors.setdefault(slot, []).extend(msgs)
    if "wing" in parts and _slot("wing", "airfoil") not in errors:
        try:
            from icecore.geometry.wing import section_airfoil

            section_airfoil(parts["wing"])
        except USER_ERRORS as exc:
            errors.setdefault(_slot("wing", "airfoil"), []).append(str(exc))
    if errors:
        return None, errors
    top = {k: v for k, v in data.items() if k not in models and k != "inlet"}
    try:
        spec = StudySpec(**{"inlet": None, **parts}, **top)
    except USER_ERRORS as exc:
        return None, parse_errors(str(exc), "general.")
    return spec, {}


# --------------------------------------------------------------------------------------
# uploads (callbacks: they run before the script, so they may set widget values)
# --------------------------------------------------------------------------------------
def decode_upload(data: bytes, limit: int, what: str) -> str:
    """Uploaded bytes as text: size-checked, UTF-8 (a BOM is allowed), never executed."""
    if len(data) > limit:
        raise ValueError(f"{what} is {len(data):,} bytes; the limit is {limit:,} bytes.")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} is not UTF-8 text (byte {exc.start}); save it as plain text.") from None


def airfoil_from_upload(name: str, data: bytes) -> tuple[str, list[tuple[float, float]]]:
    """(name, coordinates) of an uploaded Selig/Lednicer .dat (``parse_dat`` on the decoded
    text, size limited to ``MAX_DAT_BYTES``); raises ``AirfoilError``/``ValueError``."""
    text = decode_upload(data, af.MAX_DAT_BYTES, f"{name}")
    stem = re.sub(r"\.(dat|txt)$", "", name, flags=re.IGNORECASE)
    foil = af.parse_dat(text)
    label = (foil.name or stem).strip()[:60] or "uploaded"
    if label.lower().endswith(".dat"):
        label = label[:-4]
    coords = [(float(x), float(z)) for x, z in zip(foil.x, foil.z)]
    ic.WingSpec(airfoil=label, coordinates=coords)  # same checks as the spec itself
    return label, coords


def _on_dat_upload() -> None:
    ss = st.session_state
    f = ss.get("in_dat_upload")
    if f is None:
        return
    try:
        if f.size > af.MAX_DAT_BYTES:
            raise ValueError(f"{f.name} is {f.size:,} bytes; the limit is {af.MAX_DAT_BYTES:,} bytes (icecore.geometry.airfoil.MAX_DAT_BYTES).")
        name, coords = airfoil_from_upload(f.name, f.getvalue())
    except USER_ERRORS as exc:
        ss["dat_error"] = f"{f.name}: {exc}"
        return
    ss.pop("dat_error", None)
    ss["dat_coords"] = coords
    ss["dat_name"] = name
    ss["in_airfoil_source"] = SOURCE_DAT


def spec_from_upload(data: bytes) -> StudySpec:
    """A StudySpec from uploaded TOML bytes (``loads_toml``: data only, never executed)."""
    text = decode_upload(data, MAX_TOML_UPLOAD, "The spec file")
    spec = loads_toml(text, StudySpec)
    if spec.wing.coordinates is None and spec.wing.airfoil.lower().endswith(".dat"):
        raise SpecError(f"WingSpec.airfoil = {spec.wing.airfoil!r}: the app does not read files named in a spec; "
                        "put the coordinates inline (save the spec from the app) or upload the .dat")
    return spec


def _on_spec_upload() -> None:
    ss = st.session_state
    f = ss.get("in_spec_upload")
    if f is None:
        return
    try:
        spec = spec_from_upload(f.getvalue())
    except USER_ERRORS as exc:
        ss["spec_upload_error"] = f"{f.name}: {exc}"
        return
    ss.pop("spec_upload_error", None)
    apply_spec(spec)
    ss["spec_upload_ok"] = f"Loaded {f.name}."


def _on_reset() -> None:
    apply_spec(DEFAULT)
    st.session_state["spec_upload_ok"] = "Back to the thesis's Table 3.2 case."


# --------------------------------------------------------------------------------------
# the sidebar
# --------------------------------------------------------------------------------------
def _show_errors(errors: dict[str, list[str]], slot: str) -> None:
    for msg in errors.get(slot, []):
        st.error(msg, icon=":material/error:")


def _number(section: str, field: str, label: str, step: float, fmt: str | None, help: str, errors) -> None:
    st.number_input(label, key=key_of(section, field), step=step, format=fmt, help=help)
    _show_errors(errors, _slot(section, field))


def _section(section: str, errors, title: str | None = None, skip=()) -> None:
    for field, label, step, fmt, help in FIELDS[section]:
        if field not in skip:
            _number(section, field, label, step, fmt, help, errors)
    _show_errors(errors, _slot(section, ""))


def sidebar() -> StudySpec | None:
    """Draw the shared sidebar; returns the spec it describes (None while an input is
    wrong) and stores it in ``st.session_state["spec"]``."""
    init_state()
    ss = st.session_state
    spec, errors = build_spec(ss)
    sections_with_errors = {slot.split(".")[0] for slot in errors}
    sb = st.sidebar
    with sb:
        st.markdown("### Study parameters")
        if ss.get("query_error"):
            st.warning(ss["query_error"])
        if errors:
            n = sum(len(v) for v in errors.values())
            st.error(f"{n} input{'s' if n > 1 else ''} to fix: see the messages in "
                     + ", ".join(SECTION_TITLES.get(s, s) for s in sorted(sections_with_errors)) + ".")
            _show_errors(errors, "general.")
        with st.expander("Wing", expanded="wing" in sections_with_errors):
            st.radio("Airfoil", [SOURCE_NACA, SOURCE_DAT], key="in_airfoil_source", horizontal=True)
            if ss["in_airfoil_source"] == SOURCE_NACA:
                st.text_input("NACA code", key="in_naca", help="4-digit (NACA0012, NACA2412) or 5-digit 230xx (NACA23012).")
            else:
                st.file_uploader("Airfoil coordinates (.dat, Selig or Lednicer)", type=["dat", "txt"], key="in_dat_upload",
                                 on_change=_on_dat_upload, max_upload_size=1,
                                 help=f"Plain text, at most {af.MAX_DAT_BYTES:,} bytes.")
                if ss.get("dat_error"):
                    st.error(ss["dat_error"], icon=":material/error:")
                if ss.get("dat_coords"):
                    st.caption(f"Using **{ss.get('dat_name')}** ({len(ss['dat_coords'])} points).")
            _show_errors(errors, _slot("wing", "airfoil"))
            _section("wing", errors)
        with st.expander("Flight condition", expanded="flow" in sections_with_errors):
            _section("flow", errors)
        with st.expander("Ice piece", expanded="plate" in sections_with_errors):
            _section("plate", errors)
        with st.expander("Shed point and plane", expanded=bool({"shed", "sampling"} & sections_with_errors)
                         or any(s in errors for s in ("study.plane_x",))):
            _section("shed", errors)
            _number("study", "plane_x", *FIELDS["study"][0][1:], errors)
            _show_errors(errors, _slot("sampling", ""))
        with st.expander("Engine inlet", expanded="inlet" in sections_with_errors):
            st.checkbox("Show an engine inlet on the plane", key="in_inlet_on",
                        help="A disc on the collection plane: the footprint page gives the probability that a piece enters it.")
            if ss.get("in_inlet_on"):
                _section("inlet", errors)
        run_errors = any(s.startswith("study.") and s != "study.plane_x" for s in errors)
        with st.expander("Run settings", expanded=run_errors):
            for field, label, step, fmt, help in FIELDS["study"][1:]:
                _number("study", field, label, step, fmt, help, errors)
            if HAS_VELOCITY_MODEL:
                options = [m for m in VELOCITY_MODELS if m in _literal_args("velocity_model")] or list(VELOCITY_MODELS)
                st.selectbox("Velocity model", options, key=key_of("study", "velocity_model"), format_func=lambda m: VELOCITY_MODELS.get(m, m),
                             help="How the trajectories sample the flow: the tabulated field (fast, built once per wing, flow and "
                                  "plane) or the exact panel sum everywhere (slower).")
                _show_errors(errors, _slot("study", "velocity_model"))
            _show_errors(errors, _slot("study", ""))
        with st.expander("Spec file (TOML)"):
            st.download_button("Download the study spec (TOML)", data=dumps_toml(spec) if spec else "", file_name="icecore_study.toml",
                               mime="application/toml", disabled=spec is None, on_click="ignore", key="dl_spec",
                               icon=":material/download:")
            st.file_uploader("Load a saved spec (TOML)", type=["toml"], key="in_spec_upload", on_change=_on_spec_upload,
                             max_upload_size=1)
            if ss.get("spec_upload_error"):
                st.error(ss["spec_upload_error"], icon=":material/error:")
            elif ss.get("spec_upload_ok"):
                st.caption(ss["spec_upload_ok"])
            st.button("Reset to the thesis's Table 3.2 case", on_click=_on_reset, key="btn_reset")
    ss["spec"] = spec
    ss["spec_errors"] = errors
    return spec


def _literal_args(field: str) -> tuple:
    import typing

    return typing.get_args(StudySpec.model_fields[field].annotation)


def current_spec() -> StudySpec | None:
    """The sidebar's spec; when it is invalid, say so on the page and stop the page."""
    spec = st.session_state.get("spec")
    if spec is None:
        errors = st.session_state.get("spec_errors", {})
        msgs = [m for v in errors.values() for m in v]
        st.error("The parameters in the sidebar are not valid yet:\n\n" + "\n".join(f"* {m}" for m in msgs), icon=":material/error:")
        st.stop()
    return spec


def case_caption(spec: StudySpec) -> str:
    w, f, p = spec.wing, spec.flow, spec.plate
    return (f"{w.airfoil}, span {w.span:g} m, chord {w.root_chord:g} m, taper {w.taper:g}, sweep {w.sweep_deg:g}°, "
            f"{w.n_chord} × {w.n_span} panels · {f.speed:g} m/s, AOA {f.aoa_deg:g}°, ρ {f.density:g} kg/m³ · "
            f"plate {p.length:g} × {p.width:g} × {p.thickness:g} m, {1000 * p.mass_kg:.3g} g · shed at y = {spec.shed.span_y:g} m, "
            f"{spec.shed.offset:g} m ahead · plane x = {spec.plane_x:g} m · N = {spec.n_trajectories:,}, dt = {spec.dt:g} s")


# --------------------------------------------------------------------------------------
# kernels, flows, studies
# --------------------------------------------------------------------------------------
_READY = threading.Event()


@st.cache_resource(show_spinner=False)
def _warmup_once() -> float:
    return float(ic.warmup())


def ensure_kernels() -> float | None:
    """Compile (or load) the kernels once per process, behind a spinner that says so."""
    if _READY.is_set():
        return None
    with st.spinner(SPINNER_TEXT, show_time=True):
        secs = _warmup_once()
    _READY.set()
    return secs


@st.cache_resource(max_entries=64, show_spinner="Solving the panel flow…")
def _flow(wing_toml: str, flow_toml: str):
    return ic.solve_flow(loads_toml(wing_toml, ic.WingSpec), loads_toml(flow_toml, ic.FlowSpec))


def flow_of(spec: StudySpec, aoa_deg: float | None = None):
    """The flow solution of the spec's wing and flow (optionally at another AOA), cached
    for the process (st.cache_resource)."""
    flow = spec.flow if aoa_deg is None else spec.flow.replace(aoa_deg=float(aoa_deg))
    return _flow(dumps_toml(spec.wing), dumps_toml(flow))


def study_key(spec: StudySpec) -> str:
    """Cache key of a study: its spec's TOML without the inlet (post-processing only)."""
    return dumps_toml(spec.replace(inlet=None) if spec.inlet is not None else spec)


@st.cache_data(max_entries=32, show_spinner=False)
def _study_store(key: str, _result=None):
    """A cache slot per study key: a miss (no ``_result``) raises KeyError, a call with
    ``_result`` stores it.  (The run itself happens outside, where it can drive a progress
    bar.)"""
    if _result is None:
        raise KeyError("study not cached")
    return _result


def cached_study(spec: StudySpec):
    """The study of ``spec`` if it has been run in this process, else None."""
    try:
        return _study_store(study_key(spec))
    except KeyError:
        return None


_FIELD_LOCK = threading.Lock()
_PACE: dict[str, float] = {}  # seconds per piece per unit 1/dt of the last fresh run (for the estimate)


def prepare_field(spec: StudySpec, sol, note: Callable[[str], None] | None = None) -> None:
    """Build the tabulated flow field of the "fast" velocity model now (once per flow and
    plane, cached on the flow solution), so that its cost is announced, not hidden in
    the first chunk of trajectories."""
    if getattr(spec, "velocity_model", "exact") != "fast" or not hasattr(sol, "fast_field"):
        return
    if (float(spec.plane_x), 1e-3) in sol.__dict__.get("_fast", {}):
        return
    if note:
        note("Tabulating the flow field for the fast velocity model (once per wing, flow and plane)…")
    with _FIELD_LOCK:  # two sessions asking for the same new field build it once
        sol.fast_field(spec.plane_x)


def run_study(spec: StudySpec, progress: Callable[[int, int], None] | None = None, note: Callable[[str], None] | None = None):
    """``ic.run_study`` through the cache: returns (StudyResult, from_cache)."""
    hit = cached_study(spec)
    if hit is not None:
        return hit, True
    key = study_key(spec)
    run_spec = loads_toml(key, StudySpec)
    t0 = time.perf_counter()
    sol = flow_of(spec)
    prepare_field(run_spec, sol, note)
    t_field = time.perf_counter() - t0
    res = ic.run_study(run_spec, progress=progress, flow=sol)
    if res.complete and spec.n_trajectories:
        _PACE["s_per_step"] = res.timings.get("trajectories_s", 0.0) * spec.dt / spec.n_trajectories
    timings = dict(res.timings)
    timings["field_s"] = t_field
    timings["total_s"] = timings.get("total_s", 0.0) + t_field
    res = replace(res, flow=None, timings=timings)
    _study_store(key, _result=res)
    return res, False


def run_with_bar(spec: StudySpec, label: str = "Flying ice pieces"):
    """Run (or fetch) a study with a progress bar; remembers it as this session's last."""
    t0 = time.perf_counter()
    bar = st.progress(0.0, text=f"{label}: solving the flow…")

    def cb(done: int, total: int) -> None:
        frac = done / total if total else 1.0
        bar.progress(min(1.0, frac), text=f"{label}: {done:,} of {total:,} ({time.perf_counter() - t0:.1f} s)")

    res, hit = run_study(spec, cb, note=lambda text: bar.progress(0.0, text=f"{label}: {text}"))
    bar.empty()
    st.session_state["last_study"] = study_key(spec)
    runs = st.session_state.setdefault("session_runs", [])
    if study_key(spec) not in runs:
        runs.append(study_key(spec))
    st.session_state["last_run_s"] = 0.0 if hit else res.timings.get("total_s", time.perf_counter() - t0)
    return res


def study_to_show(spec: StudySpec):
    """(result, is_current): the study of the current spec if this session has run it,
    else this session's last study (stale), else (None, False)."""
    ss = st.session_state
    key = study_key(spec)
    for k in ([key] if key in ss.get("session_runs", ()) else []) + ([ss["last_study"]] if ss.get("last_study") else []):
        try:
            return _study_store(k), k == key
        except KeyError:
            continue
    return None, False


def run_controls(spec: StudySpec, key: str):
    """The "Run study" button with its progress bar, and the result to show (or None)."""
    cols = st.columns([1, 3])
    with cols[0]:
        clicked = st.button("Run study", type="primary", key=key, icon=":material/play_arrow:")
    with cols[1]:
        pace = _PACE.get("s_per_step")
        est = "" if pace is None else f" (about {max(0.1, pace * spec.n_trajectories / spec.dt):.1f} s at this server's last pace)"
        st.caption(f"Releases {spec.n_trajectories:,} pieces{est}. A case that has been run before comes back at once; "
                   "the first run of a new wing, flow or plane also tabulates the flow field.")
    if clicked:
        res = run_with_bar(spec)
        secs = st.session_state.get("last_run_s", 0.0)
        st.toast(f"{res.spec.n_trajectories:,} pieces " + (f"in {secs:.1f} s" if secs else "from the cache"), icon=":material/check:")
    res, current = study_to_show(spec)
    if res is None:
        st.info("Press **Run study** to release the pieces and collect their footprints on the plane.", icon=":material/info:")
    elif not current:
        st.warning("The results below are for the previous parameters: press **Run study** to update them.", icon=":material/history:")
    return res


@st.cache_data(max_entries=32, show_spinner="Fitting the distributions…")
def study_stats(key: str, ns: tuple[int, ...]) -> dict:
    """``StudyResult.stats`` of a cached study (KeyError if it was evicted)."""
    return _study_store(key).stats(ns=ns)


def convergence_ns(n: int) -> tuple[int, ...]:
    """Study sizes for convergence curves: the thesis's N plus a log-spaced grid up to n."""
    grid = np.unique(np.geomspace(min(20, n), n, 30).astype(int)) if n >= 2 else np.array([n])
    thesis = [m for m in (50, 200, 500, 1000, 5000) if m <= n]
    return tuple(sorted({int(v) for v in grid} | set(thesis) | {int(n)}))


# --------------------------------------------------------------------------------------
# trajectory samples
# --------------------------------------------------------------------------------------
@st.cache_data(max_entries=16, show_spinner=False)
def _paths_store(key: str, _value=None):
    if _value is None:
        raise KeyError("paths not cached")
    return _value


def _concat_batches(parts: list):
    """One BatchResult from chunks (paths padded to the longest)."""
    from icecore.particle.trajectory import BatchResult

    m = max(int(p.paths.shape[1]) for p in parts)
    out = {}
    for f in dc_fields(BatchResult):
        vals = [getattr(p, f.name) for p in parts]
        if f.name == "paths":
            vals = [np.pad(v, ((0, 0), (0, m - v.shape[1]), (0, 0)), constant_values=np.nan) for v in vals]
        out[f.name] = np.concatenate(vals, axis=0)
    return BatchResult(**out)


def _batch_options(spec: StudySpec) -> dict:
    """Keyword arguments that make ``simulate_batch`` fly exactly as the study does."""
    import inspect

    params = inspect.signature(ic.simulate_batch).parameters
    return {"velocity_model": spec.velocity_model} if "velocity_model" in params and hasattr(spec, "velocity_model") else {}


def trajectory_sample(spec: StudySpec, n_paths: int, chunk: int = 10):
    """Paths of the study's first ``n_paths`` pieces (the same initial conditions as the
    study), every ~0.5 ms, with a progress bar; cached on the spec and n_paths."""
    from icecore.montecarlo.sampling import sample

    every = max(1, int(round(5e-4 / spec.dt)))
    key = study_key(spec.replace(n_trajectories=max(1, int(n_paths))) if spec.n_trajectories != n_paths else spec) + f"#paths{every}"
    try:
        return _paths_store(key)
    except KeyError:
        pass
    sol = flow_of(spec)
    bar = st.progress(0.0, text="Flying the sample of trajectories…")
    prepare_field(spec, sol, note=lambda text: bar.progress(0.0, text=text))
    extra = _batch_options(spec)
    parts = []
    for start in range(0, n_paths, chunk):
        stop = min(n_paths, start + chunk)
        c = sample(spec, start, stop)
        b = ic.simulate_batch(sol, spec.plate, c.position, c.velocity, c.euler_deg, c.omega, dt=spec.dt, t_end=spec.t_end,
                              plane_x=spec.plane_x, contact_distance=spec.contact_distance, sizes=c.sizes, masses=c.masses,
                              paths=True, record_every=every, **extra)
        used = int(b.path_length.max()) if b.n else 0
        parts.append(replace(b, paths=np.ascontiguousarray(b.paths[:, :used])))
        bar.progress(stop / n_paths, text=f"Flying the sample of trajectories: {stop} of {n_paths}")
    bar.empty()
    batch = _concat_batches(parts)
    _paths_store(key, _value=batch)
    return batch


# --------------------------------------------------------------------------------------
# figures and downloads
# --------------------------------------------------------------------------------------
def show_figure(fig, key: str, download_name: str | None = None) -> None:
    """A Plotly figure at full width, with a download button for it as standalone HTML."""
    st.plotly_chart(fig, key=key, config={"displaylogo": False})
    if download_name:
        st.download_button("Figure (HTML)", data=lambda: plots.figure_html(fig), file_name=f"{download_name}.html", mime="text/html",
                           on_click="ignore", key=f"dl_{key}", icon=":material/download:")


def parquet_bytes(frame) -> bytes:
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    return buf.getvalue()


def user_error(exc: BaseException) -> None:
    """Show an input problem as a message (never a traceback)."""
    st.error(str(exc), icon=":material/error:")


def finite(values) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def fmt_pct(p: float) -> str:
    return "–" if p is None or not math.isfinite(p) else f"{100 * p:.1f} %"
