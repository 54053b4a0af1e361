"""This session's state: the sidebar's widget values in ``st.session_state`` (keys
``in_<section>_<field>``), put there from a spec (defaults, the URL, an uploaded TOML or
.dat) and read back as the spec every page uses (``st.session_state["spec"]``).

Upload callbacks run before the script, so they may set widget values; uploaded bytes are
decoded as text, size-checked and parsed as data, never executed.
"""

from __future__ import annotations

import math
import re

import streamlit as st

import icecore as ic
from icecore.geometry import airfoil as af
from icecore.specs import SpecError, StudySpec, dumps_toml, loads_toml
from icecore.ui.display import piece_line

from ._spec_form import (
    DEFAULT,
    FIELDS,
    PIECE_FIELDS,
    SHAPE_KEY,
    SOURCE_DAT,
    SOURCE_NACA,
    USER_ERRORS,
    _base_value,
    key_of,
    piece_section,
)

MAX_TOML_UPLOAD = 100_000  # bytes; a study spec is < 2 kB (far more with inline coordinates)


def apply_spec(spec: StudySpec) -> None:
    """Put a spec into the sidebar (its widgets' values); fields without a widget are
    kept through the base spec.  Call only before the widgets are drawn or in a callback."""
    ss = st.session_state
    ss["spec_base"] = dumps_toml(spec)
    for section, rows in FIELDS.items():
        for field, *_ in rows:
            ss[key_of(section, field)] = _base_value(spec, section, field)
    ss[SHAPE_KEY] = spec.plate.shape
    for shape, rows in PIECE_FIELDS.items():
        for field, *_ in rows:
            ss[key_of(piece_section(shape), field)] = _base_value(spec, piece_section(shape), field)
    ss["in_inlet_on"] = spec.inlet is not None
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
            ss["query_error"] = (
                f"Ignored the URL parameter n = {n!r}: it must be a whole number from 1 to {ic.specs.MAX_TRAJECTORIES:,}."
            )
    apply_spec(spec)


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
        raise ValueError(
            f"{what} is not UTF-8 text (byte {exc.start}); save it as plain text."
        ) from None


MAX_DAT_COORDINATE = 1e6  # |x|, |z| of an uploaded .dat (chord units or metres)


def _check_magnitudes(text: str, name: str) -> None:
    """Refuse absurdly large coordinates by line, before parse_dat scales them to the
    chord (where 1e300 would turn every other point into a duplicate)."""
    for i, line in enumerate(text.splitlines(), 1):
        for tok in line.split():
            try:
                v = float(tok)
            except ValueError:
                continue
            if math.isfinite(v) and abs(v) > MAX_DAT_COORDINATE:
                raise ValueError(
                    f"line {i}: coordinate {tok!r} is out of range "
                    f"(at most {MAX_DAT_COORDINATE:g} in magnitude)"
                )


def airfoil_from_upload(name: str, data: bytes) -> tuple[str, list[tuple[float, float]]]:
    """(name, coordinates) of an uploaded Selig/Lednicer .dat (``parse_dat`` on the decoded
    text, size limited to ``MAX_DAT_BYTES``); raises ``AirfoilError``/``ValueError``."""
    text = decode_upload(data, af.MAX_DAT_BYTES, f"{name}")
    _check_magnitudes(text, name)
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
            raise ValueError(
                f"{f.name} is {f.size:,} bytes; the limit is {af.MAX_DAT_BYTES:,} bytes (icecore.geometry.airfoil.MAX_DAT_BYTES)."
            )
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
        raise SpecError(
            f"WingSpec.airfoil = {spec.wing.airfoil!r}: the app does not read files named in a spec; "
            "put the coordinates inline (save the spec from the app) or upload the .dat"
        )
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


def _on_shape_change() -> None:
    """Seed the widgets of the newly picked shape (Streamlit drops the values of widgets
    that were not drawn): the base spec's piece if it is that shape, else its defaults."""
    ss = st.session_state
    shape = ss.get(SHAPE_KEY, "plate")
    base = loads_toml(ss["spec_base"], StudySpec)
    section = piece_section(shape)
    rows = FIELDS["plate"] if shape == "plate" else PIECE_FIELDS[shape]
    for field, *_ in rows:
        ss[key_of(section, field)] = _base_value(base, section, field)


def _on_reset() -> None:
    apply_spec(DEFAULT)
    st.session_state["spec_upload_ok"] = "Back to the thesis's Table 3.2 case."


def current_spec() -> StudySpec | None:
    """The sidebar's spec; when it is invalid, say so on the page and stop the page."""
    spec = st.session_state.get("spec")
    if spec is None:
        errors = st.session_state.get("spec_errors", {})
        msgs = [m for v in errors.values() for m in v]
        st.error(
            "The parameters in the sidebar are not valid yet:\n\n"
            + "\n".join(f"* {m}" for m in msgs),
            icon=":material/error:",
        )
        st.stop()
    return spec


def case_caption(spec: StudySpec) -> str:
    w, f, p = spec.wing, spec.flow, spec.plate
    return (
        f"{w.airfoil}, span {w.span:g} m, chord {w.root_chord:g} m, taper {w.taper:g}, sweep {w.sweep_deg:g}°, "
        f"{w.n_chord} × {w.n_span} panels · {f.speed:g} m/s, AOA {f.aoa_deg:g}°, ρ {f.density:g} kg/m³ · "
        f"{piece_line(p)} · shed at y = {spec.shed.span_y:g} m, "
        f"{spec.shed.offset:g} m ahead · plane x = {spec.plane_x:g} m · N = {spec.n_trajectories:,}, dt = {spec.dt:g} s"
    )
