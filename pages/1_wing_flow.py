"""Wing & flow: the panel mesh coloured by Cp, chordwise Cp at span stations, the
coefficients, and a CL-alpha curve on demand (thesis 3.1)."""

from __future__ import annotations

import math

import numpy as np
import streamlit as st

from icecore import plots, references
from icecore.geometry.wing import section_airfoil
from icecore.montecarlo.sampling import shed_point
from icecore.specs import dumps_toml
from icecore.ui.serve import format_duration
from pages import _cache as cache
from pages import _display as display
from pages import _run as run
from pages import _session as session
from pages import _spec_form as spec_form

st.title("Wing and flow")
spec = session.current_spec()
st.caption(session.case_caption(spec))

if cache.is_new_flow(spec) and run.over_budget(
    spec,
    cache.COST.solve(spec),
    "wing",
    what="this wing's panel solve",
):
    st.stop()
try:
    sol = cache.flow_of(spec)
except spec_form.USER_ERRORS as exc:
    display.user_error(exc)
    st.stop()

w = spec.wing
cols = st.columns(5)
cols[0].metric(
    "CL (pressure)",
    f"{sol.cl:.4f}",
    help="Lift coefficient from the integrated panel pressures, on the planform area.",
)
cols[1].metric(
    "CDi (pressure)",
    f"{sol.cdi:.5f}",
    help="Induced drag coefficient from the integrated panel pressures.",
)
cols[2].metric(
    "CM (root ¼ chord)",
    f"{sol.cm:.4f}",
    help="Pitching moment about the root quarter chord, positive nose-up.",
)
cols[3].metric(
    "CL (Kutta–Joukowski)",
    f"{sol.cl_kutta_joukowski:.4f}",
    help="Lift from the wake circulation: a cross-check.",
)
cols[4].metric(
    "CDi (Trefftz plane)",
    f"{sol.cdi_trefftz:.5f}",
    help="Induced drag from the far wake: a cross-check.",
)
st.caption(
    f"{sol.mesh.n_panels} panels · planform area {w.area:g} m² · aspect ratio {w.full_span**2 / w.area:.3g} · "
    f"solved in {sum(sol.timings.values()):.3f} s"
)

display.show_figure(
    plots.wing_figure(sol, shed_point=shed_point(spec)), key="fig_wing", download_name="wing_cp"
)

st.subheader("Chordwise pressure at span stations")
strip_y = [float(v) for v in np.asarray(sol.mesh.info["strip_y"])]
near = lambda y: min(strip_y, key=lambda s: abs(s - y))  # noqa: E731
default = list(dict.fromkeys([strip_y[0], near(spec.shed.span_y), strip_y[-1]]))
stations = st.multiselect(
    "Span stations (panel strip centres)",
    strip_y,
    default=default,
    format_func=lambda y: f"y = {y:.3g} m",
    key="wing_stations",
)
if stations:
    display.show_figure(
        plots.section_cp_figure(sol, sorted(stations)),
        key="fig_section_cp",
        download_name="section_cp",
    )
else:
    st.info("Pick at least one span station.")

with st.expander("CL–α curve", expanded=bool(st.session_state.get("cla"))):
    c = st.columns(3)
    a0 = c[0].number_input("from α (deg)", value=-2.0, step=1.0, key="cla_from")
    a1 = c[1].number_input("to α (deg)", value=14.0, step=1.0, key="cla_to")
    da = c[2].number_input("step (deg)", value=2.0, step=0.5, key="cla_step")
    clicked = st.button("Compute the CL–α curve", key="btn_cla", icon=":material/show_chart:")
    wing_key = dumps_toml(spec.wing) + dumps_toml(spec.flow.replace(aoa_deg=0.0))
    if clicked:
        if not (da > 0 and a1 > a0):
            st.error("Need 'to α' greater than 'from α' and a positive step.")
        elif (a1 - a0) / da > 60:
            st.error(f"{int((a1 - a0) / da) + 1} angles is too many for one curve: use at most 61.")
        elif (budget := cache.run_budget_s()) is not None and cache.COST.flow_s(spec) * sum(
            cache.is_new_flow(spec, float(a)) for a in np.round(np.arange(a0, a1 + 0.5 * da, da), 6)
        ) > budget:
            st.warning(
                f"Not started: the new flows of this curve are projected to take about "
                f"{format_duration(cache.COST.flow_s(spec) * len(np.arange(a0, a1 + 0.5 * da, da)))}, "
                f"over this server's cap of {format_duration(budget)} a run: use fewer angles or a coarser mesh.",
                icon=":material/timer_off:",
            )
        else:
            alphas = np.round(np.arange(a0, a1 + 0.5 * da, da), 6)
            bar = st.progress(0.0, text="Solving the flow at each angle…")
            cls = []
            try:
                for k, a in enumerate(alphas):
                    cls.append(cache.flow_of(spec, aoa_deg=float(a)).cl)
                    bar.progress(
                        (k + 1) / len(alphas),
                        text=f"Solving the flow at each angle: α = {a:g}° ({k + 1} of {len(alphas)})",
                    )
            except spec_form.USER_ERRORS as exc:
                display.user_error(exc)
            bar.empty()
            if len(cls) == len(alphas):
                st.session_state["cla"] = {"key": wing_key, "alphas": alphas.tolist(), "cls": cls}
    cla = st.session_state.get("cla")
    if cla and cla["key"] == wing_key:
        reference = None
        foil = section_airfoil(w)
        if (
            np.allclose(foil.z, -foil.z[::-1], atol=1e-9)
            and w.dihedral_deg == 0
            and w.twist_deg == 0
        ):
            ar = w.full_span**2 / w.area
            a2d = references.thick_airfoil_lift_slope(foil.thickness_max)
            ref_a = np.array([cla["alphas"][0], cla["alphas"][-1]])
            if w.taper == 1 and w.sweep_deg == 0:
                name = f"lifting line, AR {ar:.3g}"
                ref_c = [references.lifting_line_cl(ar, a, a0=a2d) for a in ref_a]
            else:
                half_span = w.span
                tan_half = (
                    math.tan(math.radians(w.sweep_deg))
                    - 0.5 * w.root_chord * (1 - w.taper) / half_span
                )
                name = f"Helmbold–Diederich, AR {ar:.3g}"
                ref_c = list(
                    references.helmbold_lift_slope(ar, math.degrees(math.atan(tan_half)), a0=a2d)
                    * np.radians(ref_a)
                )
            reference = {name: (ref_a, ref_c)}
        display.show_figure(
            plots.cl_alpha_figure(cla["alphas"], cla["cls"], reference=reference),
            key="fig_cla",
            download_name="cl_alpha",
        )
        if reference is None:
            st.caption(
                "No closed-form reference is drawn for a cambered, twisted or dihedral wing."
            )
