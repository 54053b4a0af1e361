"""Flow-solver validation cases: each compares icecore with a reference nobody here wrote.

``icecore validate`` runs them at full resolution and prints the table; the tests in
``tests/validation`` call the same functions on smaller meshes with stated tolerances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icecore import references as ref
from icecore.flow.solver import solve_flow
from icecore.geometry import bodies
from icecore.geometry.components import fuselage_mesh
from icecore.geometry.wing import section_airfoil
from icecore.specs import (
    AircraftSpec,
    FlowSpec,
    FuselageSpec,
    NacelleSpec,
    ReferenceSpec,
    SurfaceSpec,
    WingSpec,
)

__all__ = [
    "Row",
    "sphere_case",
    "ar100_cp_case",
    "ar100_lift_case",
    "rectangular_cl_case",
    "sweep_case",
    "program14_case",
    "tip_linearity_case",
    "munk_case",
    "nacelle_flux_case",
    "wing_body_case",
    "run_all",
]

UNIT = FlowSpec(speed=1.0, aoa_deg=0.0)


@dataclass
class Row:
    case: str
    reference: float
    icecore: float
    source: str

    @property
    def error(self) -> float:
        """Relative error where the reference is not ~0, else absolute."""
        if abs(self.reference) > 1e-9:
            return (self.icecore - self.reference) / abs(self.reference)
        return self.icecore - self.reference


def sphere_case(n_theta: int = 32) -> list[Row]:
    """Max surface-Cp error and relative surface-speed error on a sphere (Lamb)."""
    mesh = bodies.sphere(1.0, n_theta, 2 * n_theta)
    sol = solve_flow(mesh, UNIT)
    c = mesh.centroids
    theta = np.arccos(np.clip(c[:, 0] / np.linalg.norm(c, axis=1), -1, 1))
    cp_err = float(np.abs(sol.cp - (1 - 2.25 * np.sin(theta) ** 2)).max())
    v_err = float(
        np.abs(np.linalg.norm(sol.surface_velocity, axis=1) - 1.5 * np.sin(theta)).max() / 1.5
    )
    return [
        Row(
            f"sphere {mesh.n_panels} panels: max |Cp - exact|",
            0.0,
            cp_err,
            "Lamb: Cp = 1 - 9/4 sin^2(theta)",
        ),
        Row(
            f"sphere {mesh.n_panels} panels: max |V - exact| / Vmax",
            0.0,
            v_err,
            "Lamb: V = 3/2 U sin(theta)",
        ),
    ]


def _ar100(n_chord: int, n_span: int, aoa: float):
    wing = WingSpec(
        span=100.0,
        root_chord=1.0,
        n_chord=n_chord,
        n_span=n_span,
        chord_spacing="cosine",
        span_spacing="cosine",
    )
    return solve_flow(wing, FlowSpec(speed=10.0, aoa_deg=aoa))


def ar100_cp_case(n_chord: int = 80, n_span: int = 12) -> list[Row]:
    """AR = 100 NACA 0012, alpha = 0: mid-span Cp vs Abbott & von Doenhoff's 2D values."""
    sol = _ar100(n_chord, n_span, 0.0)
    x, cp = sol.section_cp(50.0)
    upper = slice(0, n_chord // 2)
    xs, cps = x[upper], cp[upper]
    keep = (xs > 0.02) & (xs < 0.95)
    cp_ref = 1.0 - ref.naca0012_speed_ratio_sq(xs[keep])
    return [
        Row(
            "AR100 NACA0012 a=0: mid-span Cp min",
            float(1 - ref.NACA0012_VV2[:, 1].max()),
            float(cps.min()),
            "Abbott & von Doenhoff App. I",
        ),
        Row(
            "AR100 NACA0012 a=0: max |Cp - 2D| (0.02<x/c<0.95)",
            0.0,
            float(np.abs(cps[keep] - cp_ref).max()),
            "Abbott & von Doenhoff App. I",
        ),
    ]


def ar100_lift_case(n_chord: int = 80, n_span: int = 12, aoa: float = 5.86) -> list[Row]:
    """AR = 100 NACA 0012 at 5.86 deg: CL vs lifting line with the 2D thick-airfoil slope."""
    sol = _ar100(n_chord, n_span, aoa)
    a0 = ref.thick_airfoil_lift_slope(0.12)
    return [
        Row(
            f"AR100 NACA0012 a={aoa}: CL",
            ref.lifting_line_cl(100.0, aoa, a0),
            sol.cl,
            "lifting line, a0 = 2pi(1+0.77t/c)",
        )
    ]


def rectangular_cl_case(
    aspect_ratio: float, n_chord: int = 48, n_span: int = 24, aoa: float = 5.0
) -> Row:
    """Rectangular NACA 0012 wing at 5 deg: CL vs the vortex-lattice CL of the same
    planform, scaled for thickness (:func:`icecore.references.vlm_thick_wing_cl`)."""
    wing = WingSpec(
        span=aspect_ratio,
        root_chord=1.0,
        n_chord=n_chord,
        n_span=n_span,
        chord_spacing="cosine",
        span_spacing="cosine",
    )
    sol = solve_flow(wing, FlowSpec(speed=1.0, aoa_deg=aoa))
    if aoa != 5.0:
        raise ValueError("the vortex-lattice references are at alpha = 5 deg")
    return Row(
        f"rect AR{aspect_ratio:g} a={aoa:g}: CL",
        ref.vlm_thick_wing_cl(aspect_ratio, 0.0),
        sol.cl,
        "VLM (AeroSandbox) x thickness factor",
    )


def sweep_case(
    sweeps=(0.0, 15.0, 30.0, 45.0),
    aspect_ratio: float = 5.0,
    n_chord: int = 36,
    n_span: int = 16,
    aoa: float = 5.0,
) -> list[Row]:
    """Swept untapered wings (mirrored, so the sweep is a real sweep-back): CL vs the
    vortex-lattice CL of the same planform, scaled for thickness."""
    if aoa != 5.0:
        raise ValueError("the vortex-lattice references are at alpha = 5 deg")
    rows = []
    for s in sweeps:
        # chord 1 measured streamwise; semi-span AR/2 each side
        wing = WingSpec(
            span=aspect_ratio / 2,
            root_chord=1.0,
            sweep_deg=s,
            n_chord=n_chord,
            n_span=n_span,
            mirror=True,
            chord_spacing="cosine",
            span_spacing="cosine",
        )
        sol = solve_flow(wing, FlowSpec(speed=1.0, aoa_deg=aoa))
        rows.append(
            Row(
                f"AR{aspect_ratio:g} sweep {s:g} deg: CL",
                ref.vlm_thick_wing_cl(aspect_ratio, s),
                sol.cl,
                "VLM (AeroSandbox) x thickness factor",
            )
        )
    return rows


def program14_case() -> list[Row]:
    """Katz & Plotkin program 14's printed case: AR 10, symmetry, 18 x 3 semispan, 5 deg.

    The pressure-integrated CL depends on the surface-gradient stencil at 18 chordwise
    panels (edge neighbours: +3.6 %; the vertex stencil used before: +8.4 %); the
    circulation (Kutta-Joukowski) CL does not, so both are shown."""
    wing = WingSpec(
        span=5.0, root_chord=1.0, n_chord=18, n_span=3, mirror=True, chord_spacing="cosine"
    )
    sol = solve_flow(wing, FlowSpec(speed=1.0, aoa_deg=5.0))
    return [
        Row(
            "K&P program 14 (AR10, 18x3 semispan, a=5): CL pressure",
            ref.KATZ_PLOTKIN_PROGRAM14_CL,
            sol.cl,
            "Katz & Plotkin 2001, program 14",
        ),
        Row(
            "K&P program 14 (AR10, 18x3 semispan, a=5): CL circulation",
            ref.KATZ_PLOTKIN_PROGRAM14_CL,
            sol.cl_kutta_joukowski,
            "Katz & Plotkin 2001, program 14",
        ),
    ]


def tip_linearity(
    close_tips: bool, alphas=(1.0, 5.0, 10.0, 13.0), span: float = 10.0
) -> np.ndarray:
    """CL / alpha (per degree) of the thesis's 3.1.1 wing (AR 10, 18 x 5) at several alphas."""
    wing = WingSpec(
        span=span,
        root_chord=1.0,
        n_chord=18,
        n_span=5,
        close_tips=close_tips,
        chord_spacing="cosine",
    )
    return np.array([solve_flow(wing, FlowSpec(speed=1.0, aoa_deg=a)).cl / a for a in alphas])


def tip_linearity_case() -> list[Row]:
    rows = []
    for closed in (True, False):
        slope = tip_linearity(closed)
        spread = float((slope.max() - slope.min()) / slope.mean())
        rows.append(
            Row(
                f"AR10 18x5 {'closed' if closed else 'open'} tips: spread of CL/alpha, 1-13 deg",
                0.0,
                spread,
                "linear CL (thesis 3.1.1)",
            )
        )
    return rows


def nose_probe_points(wing: WingSpec, stations=(1.5, 2.5, 3.0, 3.5)) -> np.ndarray:
    """(44, 3) points 5 mm - 10 cm from the nose, where the pieces start: 5, 10, 20, 50 and
    100 mm ahead of it (along -x), and 5, 10 and 30 mm off the surface along its normal at
    x/c = 0.02, above and below, at four span stations (m)."""
    foil = section_airfoil(wing.model_copy(update={"n_chord": 400, "chord_spacing": "cosine"}))
    x = np.asarray(foil.x) * wing.root_chord
    z = np.asarray(foil.z) * wing.root_chord
    pts = []
    for y in stations:
        pts += [(-d, y, 0.0) for d in (0.005, 0.01, 0.02, 0.05, 0.1)]
        for side in (1.0, -1.0):
            k = np.flatnonzero(np.sign(z) == side)
            k = k[np.argmin(np.abs(x[k] - 0.02 * wing.root_chord))]
            t = np.array([x[k + 1] - x[k - 1], z[k + 1] - z[k - 1]])
            nrm = np.array([-t[1], t[0]]) / np.hypot(*t)
            nrm *= np.sign(nrm[1] * side)
            pts += [(x[k] + d * nrm[0], y, z[k] + d * nrm[1]) for d in (0.005, 0.01, 0.03)]
    return np.array(pts)


#: the converged reference of the near-nose flow: bare kernel, 256 x 21 cosine panels
#: (it agrees with 192 x 21 to 0.02 % U median, 0.16 % max)
NOSE_REFERENCE_MESH = {
    "n_chord": 256,
    "n_span": 21,
    "chord_spacing": "cosine",
    "span_spacing": "cosine",
}


def near_nose_case(quick: bool = False) -> list[Row]:
    """Field velocity 5 mm - 10 cm from the nose of the Table 3.2 wing (AOA 5) against the
    bare panel solution on a fine mesh; max and median error over the probe points, in U."""
    flow = FlowSpec()
    ref_wing = WingSpec(**(NOSE_REFERENCE_MESH if not quick else {"n_chord": 192, "n_span": 6}))
    pts = nose_probe_points(ref_wing)
    ref = solve_flow(ref_wing, flow.model_copy(update={"core_ratio": 0.0})).velocity(
        pts, core_ratio=0.0
    )
    rows = []
    for label, wing in (
        ("default mesh 112x6 nose", WingSpec()),
        ("thesis mesh 18x5 cosine", WingSpec.thesis_mesh()),
    ):
        err = np.linalg.norm(solve_flow(wing, flow).velocity(pts) - ref, axis=1) / flow.speed
        src = f"bare panels {ref_wing.n_chord}x{ref_wing.n_span}"
        rows.append(Row(f"near nose, {label}: max |V - V_ref|/U", 0.0, float(err.max()), src))
        rows.append(
            Row(f"near nose, {label}: median |V - V_ref|/U", 0.0, float(np.median(err)), src)
        )
    return rows


def lamb_coefficients(a: float, b: float) -> tuple[float, float]:
    """Apparent-mass coefficients k1 (axial) and k2 (transverse) of a prolate spheroid of
    semi-axes a > b (Lamb, Hydrodynamics, section 373)."""
    e = np.sqrt(1.0 - (b / a) ** 2)
    log = np.log((1 + e) / (1 - e))
    alpha0 = 2 * (1 - e * e) / e**3 * (0.5 * log - e)
    beta0 = 1 / e**2 - (1 - e * e) / (2 * e**3) * log
    return float(alpha0 / (2 - alpha0)), float(beta0 / (2 - beta0))


def munk_case(n_theta: int = 24, n_phi: int = 32, aoa: float = 10.0) -> list[Row]:
    """Pitching moment of a 2:1 prolate spheroid at incidence: the Munk moment
    M = (k2 - k1) rho U^2 V sin(a) cos(a), nose up, on S = c = 1 m."""
    a, b = 2.0, 1.0
    k1, k2 = lamb_coefficients(a, b)
    volume = 4.0 / 3.0 * np.pi * a * b * b
    sol = solve_flow(bodies.spheroid(a, b, n_theta, n_phi), FlowSpec(aoa_deg=aoa))
    cm = float(sol.component_loads().loc["total", "CM"])
    exact = (k2 - k1) * volume * np.sin(2 * np.radians(aoa))
    return [
        Row(
            f"spheroid 2:1 at {aoa:g} deg, {sol.mesh.n_panels} panels: Munk CM",
            float(exact),
            cm,
            "Munk (1924), Lamb's k1, k2",
        )
    ]


def nacelle_flux_case(n_meridian: int = 72, n_around: int = 40, mfr: float = 0.7) -> list[Row]:
    """Volume flux across a through-flow nacelle's duct 0.1 m ahead of its fan face,
    integrated from the field velocity, over the specified Q = MFR A_highlight U."""
    spec = NacelleSpec(position=(0.0, 0.0, 0.0), n_meridian=n_meridian, n_around=n_around, mfr=mfr)
    unit = ReferenceSpec(area=1.0, chord=1.0, span=1.0)
    sol = solve_flow(AircraftSpec(components=[spec], reference=unit), FlowSpec(aoa_deg=0.0))
    x = spec.fan_depth - 0.1
    h, f = spec.highlight_radius, spec.fan_radius
    wall = h - (h - f) * np.sqrt(x / spec.fan_depth)  # the inner lip's radius there
    nr, nth = 30, 48
    edges = np.linspace(0.0, 0.999 * wall, nr + 1)
    rm = 0.5 * (edges[1:] + edges[:-1])
    d_area = np.pi * np.diff(edges**2) / nth
    th = (np.arange(nth) + 0.5) * 2 * np.pi / nth
    r, t = np.meshgrid(rm, th, indexing="ij")
    pts = np.stack([np.full(r.size, x), (r * np.cos(t)).ravel(), (r * np.sin(t)).ravel()], 1)
    u = sol.velocity(pts)[:, 0].reshape(nr, nth)
    flux = float((u * d_area[:, None]).sum())
    target = spec.mfr * spec.highlight_area * sol.flow.speed
    return [
        Row(
            f"nacelle MFR {mfr:g}, {sol.mesh.n_panels} panels: duct flux / Q",
            1.0,
            flux / target,
            "mass balance: Q = MFR A_hl U",
        )
    ]


def slender_kw(tau: float) -> float:
    """K_W(B) of slender-body theory (Pitts, Nielsen & Kaattari, NACA Report 1307),
    tau = body radius / semispan."""
    t = tau
    return float(
        (2 / np.pi)
        * (
            (1 + t**4) * (0.5 * np.arctan(0.5 * (1 / t - t)) + np.pi / 4)
            - t**2 * ((1 / t - t) + 2 * np.arctan(t))
        )
        / (1 - t) ** 2
    )


def slender_kb(tau: float) -> float:
    """K_B(W) of slender-body theory (NACA Report 1307): the lift the wing carries over onto
    the body, over the wing alone's; with K_W(B) it sums to the combination's (1 + tau)^2."""
    return float((1 + tau) ** 2 - slender_kw(tau))


def wing_body_case(tau: float = 0.2, n_chord: int = 32, n_span: int = 10) -> list[Row]:
    """K_W(B) and K_B(W) of a mid wing on a long cylinder, against slender-body theory
    (exposed semispan 2 m, chord 1 m, AR 4; the body 15 m long, its cylinder from 4 m ahead
    of the wing to 5 m behind it).

    K_W(B): the wing panels' lift over the lift of the exposed panels joined (the wing
    alone).  K_B(W): the lift the wing adds to the body's cylinder, the body alone's lift
    there subtracted, over the wing alone's.  The nose and the closing tail cone are left
    out, as the theory does: it gives their lift as separate terms (the nose's is the body
    alone's; the tail cone in the wing's wake carries a share of its own, reported by
    :func:`wing_body_loads`)."""
    loads = wing_body_loads(tau, n_chord, n_span)
    n = loads["panels"]
    source = "slender-body theory, NACA Report 1307"
    return [
        Row(
            f"mid wing on a cylinder, a/s = {tau:.2g}, {n} panels: K_W(B)",
            slender_kw(tau),
            loads["k_wb"],
            source,
        ),
        Row(
            f"mid wing on a cylinder, a/s = {tau:.2g}, {n} panels: K_B(W)",
            slender_kb(tau),
            loads["k_bw"],
            source,
        ),
    ]


def wing_body_loads(tau: float, n_chord: int, n_span: int) -> dict:
    """The lifts of :func:`wing_body_case` over the wing alone's: ``k_wb``, ``k_bw`` (the
    cylinder), ``nose``, ``tail`` (the body's nose and tail cone, the body alone's
    subtracted), ``body`` (the whole body), ``panels``."""
    exposed, chord = 2.0, 1.0
    radius = tau * exposed / (1 - tau)
    flow = FlowSpec(aoa_deg=5.0)
    wing = WingSpec(
        span=radius + exposed, root_chord=chord, n_chord=n_chord, n_span=2 * n_span, mirror=True
    )
    body = FuselageSpec(
        position=(-6.0, 0.0, 0.0),
        length=15.0,
        width=2 * radius,
        height=2 * radius,
        nose_length=2.0,
        tail_length=3.0,
        n_axial=60 if n_chord <= 24 else 80,
        n_around=32 if n_chord <= 24 else 48,
    )
    unit = ReferenceSpec(area=1.0, chord=1.0, span=1.0)
    combo = AircraftSpec(components=[SurfaceSpec(name="wing", wing=wing), body], reference=unit)
    wb = solve_flow(combo, flow)
    alone = solve_flow(
        WingSpec(span=exposed, root_chord=chord, n_chord=n_chord, n_span=n_span, mirror=True), flow
    )
    body_alone = solve_flow(fuselage_mesh(body), flow)
    l_alone = float(alone.cl * alone.mesh.info["area"])
    lift_dir = np.array([-np.sin(np.radians(flow.aoa_deg)), 0.0, np.cos(np.radians(flow.aoa_deg))])

    def lift(sol, lo, hi, component=None) -> float:
        m = sol.mesh
        sel = (m.centroids[:, 0] >= lo) & (m.centroids[:, 0] < hi)
        if component is not None:
            sel &= m.component == m.component_names.index(component)
        return float(-(sol.cp[sel] * m.areas[sel]) @ m.normals[sel] @ lift_dir)

    x_nose, x_tail = -4.0, 6.0  # where the cylinder starts and ends
    parts = {"nose": (-np.inf, x_nose), "cylinder": (x_nose, x_tail), "tail": (x_tail, np.inf)}
    inc = {
        k: (lift(wb, lo, hi, "fuselage") - lift(body_alone, lo, hi)) / l_alone
        for k, (lo, hi) in parts.items()
    }
    return {
        "k_wb": float(wb.component_loads().loc["wing", "CL"] / l_alone),
        "k_bw": inc["cylinder"],
        "nose": inc["nose"],
        "tail": inc["tail"],
        "body": float(wb.component_loads().loc["fuselage", "CL"] / l_alone),
        "panels": wb.mesh.n_panels,
    }


def run_all(quick: bool = False) -> list[Row]:
    """Every case, at full resolution (``quick``: the test-suite sizes)."""
    rows = []
    rows += sphere_case(16 if quick else 32)
    rows += ar100_cp_case(*((40, 6) if quick else (80, 12)))
    rows += ar100_lift_case(*((40, 6) if quick else (80, 12)))
    for ar in (5.0, 10.0):
        rows.append(rectangular_cl_case(ar, *((24, 8) if quick else (48, 24))))
    rows += sweep_case(n_chord=18 if quick else 36, n_span=6 if quick else 16)
    rows += program14_case()
    rows += tip_linearity_case()
    rows += near_nose_case(quick)
    rows += munk_case(*((16, 24) if quick else (32, 48)))
    rows += nacelle_flux_case(*((36, 24) if quick else (72, 40)))
    for tau in (0.2, 1 / 3):
        rows += wing_body_case(tau, *((24, 6) if quick else (32, 10)))
    return rows


def format_table(rows: list[Row]) -> str:
    head = f"| {'case':<58} | {'reference':>10} | {'icecore':>10} | {'error':>9} | source |\n|{'-' * 60}|{'-' * 12}|{'-' * 12}|{'-' * 11}|--------|"
    lines = [head]
    for r in rows:
        err = f"{100 * r.error:+.2f}%" if abs(r.reference) > 1e-9 else f"{r.error:.2e}"
        lines.append(
            f"| {r.case:<58} | {r.reference:>10.4f} | {r.icecore:>10.4f} | {err:>9} | {r.source} |"
        )
    return "\n".join(lines)
