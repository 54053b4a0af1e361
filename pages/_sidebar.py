"""The sidebar every page shares: the study's parameters as widgets, their errors next
to them, the spec file download and upload.  Drawn by the entry point on every page, so
every page sees the same spec (``st.session_state["spec"]``)."""

from __future__ import annotations

import typing

import streamlit as st

from icecore import __version__
from icecore.geometry import airfoil as af
from icecore.specs import StudySpec, dumps_toml

from ._session import _on_dat_upload, _on_reset, _on_shape_change, _on_spec_upload, init_state
from ._spec_form import (
    FIELDS,
    PIECE_FIELDS,
    SECTION_TITLES,
    SHAPE_KEY,
    SHAPES,
    SOURCE_DAT,
    SOURCE_NACA,
    VELOCITY_MODELS,
    _slot,
    build_spec,
    key_of,
    piece_section,
)


def _show_errors(errors: dict[str, list[str]], slot: str) -> None:
    for msg in errors.get(slot, []):
        st.error(msg, icon=":material/error:")


def _number(
    section: str, field: str, label: str, step: float, fmt: str | None, help: str, errors
) -> None:
    st.number_input(label, key=key_of(section, field), step=step, format=fmt, help=help)
    _show_errors(errors, _slot(section, field))


def _section(section: str, errors, title: str | None = None, skip=()) -> None:
    rows = FIELDS[section] if section in FIELDS else PIECE_FIELDS[section[len("piece_") :]]
    for field, label, step, fmt, help in rows:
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
            st.error(
                f"{n} input{'s' if n > 1 else ''} to fix: see the messages in "
                + ", ".join(SECTION_TITLES.get(s, s) for s in sorted(sections_with_errors))
                + "."
            )
            _show_errors(errors, "general.")
        with st.expander("Wing", expanded="wing" in sections_with_errors):
            st.radio("Airfoil", [SOURCE_NACA, SOURCE_DAT], key="in_airfoil_source", horizontal=True)
            if ss["in_airfoil_source"] == SOURCE_NACA:
                st.text_input(
                    "NACA code",
                    key="in_naca",
                    help="4-digit (NACA0012, NACA2412) or 5-digit 230xx (NACA23012).",
                )
            else:
                st.file_uploader(
                    "Airfoil coordinates (.dat, Selig or Lednicer)",
                    type=["dat", "txt"],
                    key="in_dat_upload",
                    on_change=_on_dat_upload,
                    max_upload_size=1,
                    help=f"Plain text, at most {af.MAX_DAT_BYTES:,} bytes.",
                )
                if ss.get("dat_error"):
                    st.error(ss["dat_error"], icon=":material/error:")
                if ss.get("dat_coords"):
                    st.caption(f"Using **{ss.get('dat_name')}** ({len(ss['dat_coords'])} points).")
            _show_errors(errors, _slot("wing", "airfoil"))
            _section("wing", errors)
        with st.expander("Flight condition", expanded="flow" in sections_with_errors):
            _section("flow", errors)
        piece_errors = bool(
            {"plate", *(piece_section(s) for s in PIECE_FIELDS)} & sections_with_errors
        )
        with st.expander("Ice piece", expanded=piece_errors):
            st.selectbox(
                "Shape",
                list(SHAPES),
                key=SHAPE_KEY,
                on_change=_on_shape_change,
                format_func=lambda s: SHAPES.get(s, s),
                help="The flat plate flies by the thesis's laws; a chunk, rod or disc by published "
                "drag data (docs: Pieces that are not plates). A curved shell is not offered: no "
                "force and moment data for it could be found.",
            )
            shape = ss.get(SHAPE_KEY, "plate")
            _section(piece_section(shape), errors)
            if shape != "plate":
                _show_errors(errors, _slot("plate", ""))
        with st.expander(
            "Shed point and plane",
            expanded=bool({"shed", "sampling"} & sections_with_errors)
            or any(s in errors for s in ("study.plane_x",)),
        ):
            _section("shed", errors)
            _number("study", "plane_x", *FIELDS["study"][0][1:], errors)
            _show_errors(errors, _slot("sampling", ""))
        with st.expander("Engine inlet", expanded="inlet" in sections_with_errors):
            st.checkbox(
                "Show an engine inlet on the plane",
                key="in_inlet_on",
                help="A disc on the collection plane: the footprint page gives the probability that a piece enters it.",
            )
            if ss.get("in_inlet_on"):
                _section("inlet", errors)
        run_errors = any(s.startswith("study.") and s != "study.plane_x" for s in errors)
        with st.expander("Run settings", expanded=run_errors):
            for field, label, step, fmt, help in FIELDS["study"][1:]:
                _number("study", field, label, step, fmt, help, errors)
            st.selectbox(
                "Velocity model",
                list(_literal_args("velocity_model")),
                key=key_of("study", "velocity_model"),
                format_func=lambda m: VELOCITY_MODELS.get(m, m),
                help="How the trajectories sample the flow: the tabulated field (fast, built once per wing, flow and "
                "plane) or the exact panel sum everywhere (slower).",
            )
            _show_errors(errors, _slot("study", "velocity_model"))
            _show_errors(errors, _slot("study", ""))
        with st.expander("Spec file (TOML)"):
            st.download_button(
                "Download the study spec (TOML)",
                data=dumps_toml(spec) if spec else "",
                file_name="icecore_study.toml",
                mime="application/toml",
                disabled=spec is None,
                on_click="ignore",
                key="dl_spec",
                icon=":material/download:",
            )
            st.file_uploader(
                "Load a saved spec (TOML)",
                type=["toml"],
                key="in_spec_upload",
                on_change=_on_spec_upload,
                max_upload_size=1,
            )
            if ss.get("spec_upload_error"):
                st.error(ss["spec_upload_error"], icon=":material/error:")
            elif ss.get("spec_upload_ok"):
                st.caption(ss["spec_upload_ok"])
            st.button("Reset to the thesis's Table 3.2 case", on_click=_on_reset, key="btn_reset")
        st.caption(f"icecore {__version__} · MIT licence")
    ss["spec"] = spec
    ss["spec_errors"] = errors
    return spec


def _literal_args(field: str) -> tuple:
    return typing.get_args(StudySpec.model_fields[field].annotation)
