"""Rich displays for notebooks: one-line cases, small HTML tables, and the app's figures
of a study.

``StudySpec`` (and every other spec), ``FlowSolution`` and ``StudyResult`` show
themselves in Jupyter through ``_repr_html_`` / ``_repr_pretty_`` methods that call the
renderers defined here, which this module registers in :mod:`icecore._hooks` when it is
imported (``import icecore`` does; the low layers never import this one): the case in one line, the key numbers in a small table (CL, CDi, panels; outcome
counts, footprint means and standard deviations, ingestion), and for a result the spec it
came from.  Every text that comes from the user (an airfoil name, a path) is HTML-escaped.

:class:`StudyPlots` (``StudyResult.plot``) returns the Plotly figures the Streamlit pages
draw, from the same builders in :mod:`icecore.plots` and with the same choices (study
sizes of the P(Y) / P(Z) curves, the convergence grid), so a notebook never re-writes a
figure.
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import Any

import numpy as np

from icecore import _hooks

__all__ = [
    "case_line",
    "wing_line",
    "flow_line",
    "spec_text",
    "spec_html",
    "flow_repr",
    "flow_text",
    "flow_html",
    "result_repr",
    "result_text",
    "result_html",
    "pdf_sizes",
    "convergence_sizes",
    "StudyPlots",
]

#: Units of spec fields, by field name (names are unique in meaning across the specs).
UNITS = {
    "span": "m",
    "root_chord": "m",
    "sweep_deg": "°",
    "dihedral_deg": "°",
    "twist_deg": "°",
    "speed": "m/s",
    "aoa_deg": "°",
    "gravity": "m/s²",
    "wake_length": "spans",
    "length": "m",
    "width": "m",
    "thickness": "m",
    "mass": "kg",
    "span_y": "m",
    "offset": "m",
    "angle_range_deg": "°",
    "speed_max": "m/s",
    "span_jitter": "m",
    "start": "m",
    "end": "m",
    "mode": "m",
    "sd": "m",
    "station_x": "m",
    "spin_max": "rad/s",
    "y": "m",
    "z": "m",
    "radius": "m",
    "plane_x": "m",
    "dt": "s",
    "t_end": "s",
    "contact_distance": "m",
}
_STYLE = "border-collapse:collapse;margin:0.2em 0 0.6em 0;font-size:0.92em"
_CELL = "padding:0.15em 0.7em;text-align:left;vertical-align:top;border-bottom:1px solid rgba(128,128,128,0.25)"
_NUM = "padding:0.15em 0.7em;text-align:right;border-bottom:1px solid rgba(128,128,128,0.25)"


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _num(v: float, digits: int = 4) -> str:
    if v is None:
        return "–"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f"{f:.{digits}g}" if math.isfinite(f) else "–"


def _value(name: str, v: Any) -> str:
    """A spec field's value as short text, with its unit."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if name == "coordinates":
        return f"{len(v)} points (inline)"
    if name == "cn_table":
        return f"table of {len(str(v).strip().splitlines())} lines"
    if isinstance(v, float):
        text = f"{v:g}"
    elif isinstance(v, int):
        text = f"{v:,}" if name == "n_trajectories" else str(v)
    else:
        text = str(v)
        if len(text) > 60:
            text = text[:28] + "…" + text[-28:]
    unit = UNITS.get(name)
    if unit == "°":
        return text + "°"
    if name == "density":
        return f"{text} kg/m³"
    return f"{text} {unit}" if unit else text


# ------------------------------------------------------------------ one-line descriptions
def airfoil_label(wing) -> str:
    """The wing's airfoil as a short name: a ``.dat`` path by its file name."""
    name = str(wing.airfoil)
    if name.lower().endswith(".dat") or "/" in name or "\\" in name:
        name = Path(name.replace("\\", "/")).name
    if wing.coordinates is not None:
        name += f" ({len(wing.coordinates)} points)"
    return name


def wing_line(wing) -> str:
    """e.g. ``NACA0012 wing, span 5 m, root chord 1 m, taper 1, sweep 0°, 18 × 5 panels``.

    Parameters
    ----------
    wing : WingSpec
        The wing.

    Returns
    -------
    str
        Airfoil, span (m; "(mirrored)" for a mirrored wing), root chord (m), taper, sweep
        and (when not zero) dihedral and twist (degrees), and the chordwise × spanwise
        panels.
    """
    w = wing
    parts = [
        f"{airfoil_label(w)} wing, span {w.span:g} m" + (" (mirrored)" if w.mirror else ""),
        f"root chord {w.root_chord:g} m",
        f"taper {w.taper:g}",
        f"sweep {w.sweep_deg:g}°",
    ]
    if w.dihedral_deg:
        parts.append(f"dihedral {w.dihedral_deg:g}°")
    if w.twist_deg:
        parts.append(f"twist {w.twist_deg:g}°")
    parts.append(f"{w.n_chord} × {w.n_span} panels")
    return ", ".join(parts)


def flow_line(flow) -> str:
    """e.g. ``113 m/s, AOA 5°, ρ 0.77 kg/m³``.

    Parameters
    ----------
    flow : FlowSpec
        The free stream.

    Returns
    -------
    str
        Speed (m/s), angle of attack (degrees) and air density (kg/m³).
    """
    return f"{flow.speed:g} m/s, AOA {flow.aoa_deg:g}°, ρ {flow.density:g} kg/m³"


def case_line(spec) -> str:
    """A study in one line: wing · flow · plate · shed point · plane · N.

    Parameters
    ----------
    spec : StudySpec
        The study (a wing or an aircraft study).

    Returns
    -------
    str
        :func:`wing_line` (or the aircraft's name and components), :func:`flow_line`, the
        plate (mm and g), where pieces are shed (m), the plane's x (m), and the number of
        pieces and the seed, joined by middle dots (``·``).
    """
    p = spec.plate
    ac = getattr(spec, "aircraft", None)
    line = getattr(spec.shed, "line", None)
    along = (
        f" along y = {line.start:g} – {line.end:g} m ({line.distribution})"
        if line is not None
        else f" at y = {spec.shed.span_y:g} m"
    )
    if ac is None:
        body, shed = wing_line(spec.wing), "shed" + along
    else:
        body = f"aircraft {ac.name!r} ({len(ac.component_names)} components)"
        shed = (
            f"shed at {tuple(float(v) for v in spec.shed.point)} m"
            if spec.shed.point is not None
            else f"shed from {spec.shed_surface_name!r}"
            + (
                f" at x = {spec.shed.station_x:g} m, {spec.shed.angle_deg or 0.0:g}°"
                if spec.shed.station_x is not None
                else along
            )
        )
    return " · ".join(
        [
            body,
            flow_line(spec.flow),
            piece_line(p),
            shed,
            f"plane x = {spec.plane_x:g} m",
            f"N = {spec.n_trajectories:,}, seed {spec.seed}",
        ]
    )


def piece_line(piece) -> str:
    """One line for an ice piece: its shape, sizes (mm) and mass (g).

    Parameters
    ----------
    piece : PlateSpec, ChunkSpec, RodSpec or DiscSpec
        The piece.

    Returns
    -------
    str
        E.g. ``"plate 212.2 × 106.1 × 2 mm, 7.6 g"`` or ``"sphere d 30 mm, 12.7 g"``.
    """
    g = f"{1000 * piece.mass_kg:.3g} g"
    shape = piece.shape
    if shape == "chunk":
        return f"sphere d {1000 * piece.diameter:g} mm, {g}"
    if shape == "rod":
        return f"rod {1000 * piece.length:g} mm × d {1000 * piece.diameter:g} mm, {g}"
    if shape == "disc":
        return f"disc d {1000 * piece.diameter:g} × {1000 * piece.thickness:g} mm, {g}"
    return f"plate {1000 * piece.length:g} × {1000 * piece.width:g} × {1000 * piece.thickness:g} mm, {g}"


# ------------------------------------------------------------------ specs
def _fields(spec) -> list[tuple[str, Any, bool]]:
    """(name, value, differs from the default) of a spec's plain fields (sub-specs left out)."""
    from icecore.specs import _Spec

    out = []
    for name, info in type(spec).model_fields.items():
        v = getattr(spec, name)
        if isinstance(v, _Spec) or (name == "inlet" and v is None):
            continue
        default = info.get_default(call_default_factory=True)
        out.append((name, v, v != default))
    return out


def _sub_specs(spec) -> list[tuple[str, Any]]:
    from icecore.specs import _Spec

    return [
        (name, getattr(spec, name))
        for name, info in type(spec).model_fields.items()
        if isinstance(getattr(spec, name), _Spec)
        or (name == "inlet" and getattr(spec, name) is None)
    ]


def _spec_summary(spec) -> str:
    from icecore.specs import FlowSpec, StudySpec, WingSpec

    if isinstance(spec, StudySpec):
        return case_line(spec)
    if isinstance(spec, WingSpec):
        return wing_line(spec)
    if isinstance(spec, FlowSpec):
        return flow_line(spec)
    return ", ".join(f"{n} {_value(n, v)}" for n, v, _ in _fields(spec)[:4])


def spec_text(spec) -> str:
    """Plain text: the one-line case and the fields (sub-specs one line each).

    Parameters
    ----------
    spec : StudySpec or any other icecore spec
        The spec shown (``WingSpec``, ``FlowSpec``, ``PlateSpec``, ...).

    Returns
    -------
    str
        Lines: ``Name: summary``, then one line per sub-spec and one for the remaining
        fields (``name = value unit``).
    """
    name = type(spec).__name__
    lines = [f"{name}: {_spec_summary(spec)}"]
    for sub, value in _sub_specs(spec):
        if value is None:
            lines.append(f"  {sub}: none")
            continue
        lines.append(
            f"  {sub}: " + ", ".join(f"{n} = {_value(n, v)}" for n, v, _ in _fields(value))
        )
    rest = _fields(spec)
    if rest:
        lines.append(
            ("  run: " if _sub_specs(spec) else "  ")
            + ", ".join(f"{n} = {_value(n, v)}" for n, v, _ in rest)
        )
    return "\n".join(lines)


def _field_cells(fields) -> str:
    items = []
    for n, v, changed in fields:
        item = f"{_e(n)} = {_e(_value(n, v))}"
        items.append(f"<b>{item}</b>" if changed else item)
    return ", ".join(items)


def _table(rows: list[tuple[str, str]], head: tuple[str, ...] | None = None) -> str:
    out = [f'<table style="{_STYLE}">']
    if head:
        out.append("<tr>" + "".join(f'<th style="{_CELL}">{_e(h)}</th>' for h in head) + "</tr>")
    for label, cell in rows:
        out.append(f'<tr><th style="{_CELL}">{_e(label)}</th><td style="{_CELL}">{cell}</td></tr>')
    out.append("</table>")
    return "".join(out)


def _header(kind: str, line: str, extra: str = "") -> str:
    return f'<div style="margin-bottom:0.2em"><b>{_e(kind)}</b> — {_e(line)}{extra}</div>'


def spec_html(spec) -> str:
    """HTML: the one-line case and a table of the fields; values that differ from the
    defaults are bold.

    Parameters
    ----------
    spec : StudySpec or any other icecore spec
        The spec shown.

    Returns
    -------
    str
        An HTML fragment (a ``<div class="icecore-repr">``); user text is escaped.
    """
    subs = _sub_specs(spec)
    rows = []
    for sub, value in subs:
        rows.append((sub, "none" if value is None else _field_cells(_fields(value))))
    rest = _fields(spec)
    if subs:
        if rest:
            rows.append(("run", _field_cells(rest)))
        body = _table(rows)
    else:
        body = (
            f'<table style="{_STYLE}">'
            + "".join(
                f'<tr><th style="{_CELL}">{_e(n)}</th><td style="{_CELL}">{"<b>" if c else ""}{_e(_value(n, v))}{"</b>" if c else ""}</td></tr>'
                for n, v, c in rest
            )
            + "</table>"
        )
    note = (
        '<div style="font-size:0.8em;opacity:0.7">bold: not the default</div>'
        if any(c for _, v in subs if v is not None for *_, c in _fields(v))
        or any(c for *_, c in rest)
        else ""
    )
    return f'<div class="icecore-repr">{_header(type(spec).__name__, _spec_summary(spec))}{body}{note}</div>'


# ------------------------------------------------------------------ flow solutions
def _try(fn, default=None):
    try:
        return fn()
    except Exception:  # a display never raises
        return default


def _flow_numbers(sol) -> dict[str, Any]:
    return {
        "cl": _try(lambda: sol.cl),
        "cl_kj": _try(lambda: sol.cl_kutta_joukowski),
        "cdi": _try(lambda: sol.cdi),
        "cdi_trefftz": _try(lambda: sol.cdi_trefftz),
        "cm": _try(lambda: sol.cm),
        "panels": int(sol.mesh.n_panels),
        "wake": int(sol.wake.n),
        "solve_s": _try(
            lambda: float(sum(v for v in sol.timings.values() if isinstance(v, (int, float))))
        ),
    }


def _flow_case(sol) -> str:
    body = (
        wing_line(sol.wing)
        if sol.wing is not None
        else f"closed body of {sol.mesh.n_panels} panels"
    )
    return f"{body} · {flow_line(sol.flow)}"


def flow_repr(sol) -> str:
    """The ``repr`` of a flow solution: the case, panels, CL and CDi in one line.

    Parameters
    ----------
    sol : FlowSolution
        A solved flow (of a wing or a closed body).

    Returns
    -------
    str
        ``FlowSolution(<wing> · <flow>; N panels, CL = ..., CDi = ...)``.
    """
    k = _flow_numbers(sol)
    return f"FlowSolution({_flow_case(sol)}; {k['panels']} panels, CL = {_num(k['cl'])}, CDi = {_num(k['cdi'])})"


def flow_text(sol) -> str:
    """Plain text: the case, panels and solve time, CL, CDi and CM with their cross-checks.

    Parameters
    ----------
    sol : FlowSolution
        A solved flow.

    Returns
    -------
    str
        Four lines: the case; body and wake panels and the solve time (s); CL by pressure
        and by Kutta–Joukowski; CDi by pressure and in the Trefftz plane, and CM.
    """
    k = _flow_numbers(sol)
    return "\n".join(
        [
            f"FlowSolution: {_flow_case(sol)}",
            f"  panels {k['panels']} (+ {k['wake']} wake), solved in {_num(k['solve_s'], 3)} s",
            f"  CL {_num(k['cl'])} (pressure), {_num(k['cl_kj'])} (Kutta–Joukowski)",
            f"  CDi {_num(k['cdi'])} (pressure), {_num(k['cdi_trefftz'])} (Trefftz plane);  CM {_num(k['cm'])}",
        ]
    )


def flow_html(sol) -> str:
    """HTML: the case in one line, and panels, CL, CDi, CM with their cross-checks.

    Parameters
    ----------
    sol : FlowSolution
        A solved flow.

    Returns
    -------
    str
        An HTML fragment: the case and a table of panels, planform (area m², aspect
        ratio; wings only), CL, CDi, CM and the solve time (s).
    """
    k = _flow_numbers(sol)
    rows = [
        ("panels", f"{k['panels']:,} body + {k['wake']:,} wake"),
        (
            "CL",
            f"{_num(k['cl'])} <span style='opacity:0.7'>(pressure; Kutta–Joukowski {_num(k['cl_kj'])})</span>",
        ),
        (
            "CDi",
            f"{_num(k['cdi'])} <span style='opacity:0.7'>(pressure; Trefftz plane {_num(k['cdi_trefftz'])})</span>",
        ),
        (
            "CM",
            f"{_num(k['cm'])} <span style='opacity:0.7'>(about the root quarter chord)</span>"
            if sol.wing is not None
            else _num(k["cm"]),
        ),
        ("solved in", f"{_num(k['solve_s'], 3)} s"),
    ]
    if sol.wing is not None:
        w = sol.wing
        rows.insert(
            1, ("planform", f"area {w.area:g} m², aspect ratio {w.full_span**2 / w.area:.3g}")
        )
    return (
        f'<div class="icecore-repr">{_header("FlowSolution", _flow_case(sol))}{_table(rows)}</div>'
    )


# ------------------------------------------------------------------ study results
def _result_numbers(res) -> dict[str, Any]:
    f = res.footprints
    counts = res.outcome_counts()
    crossed = res.crossed
    y = crossed["y"].to_numpy(dtype=float)
    z = crossed["z"].to_numpy(dtype=float)

    def std(a):
        return float(a.std(ddof=1)) if a.size > 1 else math.nan

    ing = None
    inlet = res.spec.inlet
    if inlet is not None and len(f):
        from icecore.stats import ingestion_probability

        yy, zz = res.plane_coordinates()
        ing = _try(lambda: ingestion_probability(yy, zz, inlet.y, inlet.z, inlet.radius))
    return {
        "n": len(f),
        "counts": counts,
        "mean_y": float(y.mean()) if y.size else math.nan,
        "std_y": std(y),
        "mean_z": float(z.mean()) if z.size else math.nan,
        "std_z": std(z),
        "ingestion": ing,
    }


def _status(res) -> str:
    n_spec = res.spec.n_trajectories
    return (
        "complete"
        if res.complete
        else f"cancelled: {len(res.footprints):,} of {n_spec:,} pieces flew"
    )


def _ingestion_text(res, ing) -> str:
    inlet = res.spec.inlet
    if inlet is None:
        return "no inlet in the spec (set StudySpec.inlet)"
    where = f"inlet at (y, z) = ({inlet.y:g}, {inlet.z:g}) m, r = {inlet.radius:g} m"
    if ing is None:
        return f"{where}: –"
    return (
        f"P = {100 * ing.p:.1f} % (95 % {ing.method.capitalize()} {100 * ing.low:.1f}–{100 * ing.high:.1f} %, "
        f"{ing.k} of {ing.n} pieces) into the {where}"
    )


def result_repr(res) -> str:
    """The ``repr`` of a study result: the case, the outcome counts and the status in one
    line.

    Parameters
    ----------
    res : StudyResult
        A finished (or cancelled) study.

    Returns
    -------
    str
        ``StudyResult(<case>; N pieces: k crossed, ...; complete)``.
    """
    k = _result_numbers(res)
    c = k["counts"]
    outcomes = ", ".join(f"{v:,} {name}" for name, v in c.items())
    return f"StudyResult({case_line(res.spec)}; {k['n']:,} pieces: {outcomes}; {_status(res)})"


def _timing_line(res) -> str:
    t = res.timings or {}
    names = [
        ("flow_s", "flow"),
        ("field_s", "field"),
        ("trajectories_s", "trajectories"),
        ("total_s", "total"),
    ]
    return " · ".join(
        f"{label} {t[key]:.2f} s" for key, label in names if isinstance(t.get(key), (int, float))
    )


def result_text(res) -> str:
    """Plain text: the case and status, outcome counts and shares, the footprint's means
    and standard deviations, the ingestion probability and the timings.

    Parameters
    ----------
    res : StudyResult
        A finished (or cancelled) study.

    Returns
    -------
    str
        Lines: the status and case; outcomes (count and %); crossing y and z, mean ± std
        (ddof = 1), m; ingestion (with its 95 % interval, or why there is none); timings
        (s), when recorded.
    """
    k = _result_numbers(res)
    n = max(k["n"], 1)
    lines = [
        f"StudyResult ({_status(res)}): {case_line(res.spec)}",
        "  outcomes: "
        + ", ".join(f"{name} {v:,} ({100 * v / n:.1f} %)" for name, v in k["counts"].items()),
        f"  footprint (crossed): y {_num(k['mean_y'])} ± {_num(k['std_y'])} m, z {_num(k['mean_z'])} ± {_num(k['std_z'])} m (mean ± std)",
        f"  ingestion: {_ingestion_text(res, k['ingestion'])}",
    ]
    if _timing_line(res):
        lines.append(f"  timings: {_timing_line(res)}")
    return "\n".join(lines)


def result_html(res) -> str:
    """HTML: the case in one line, outcome counts, footprint means and standard
    deviations, the ingestion probability, timings, and the spec (folded).

    Parameters
    ----------
    res : StudyResult
        A finished (or cancelled) study.

    Returns
    -------
    str
        An HTML fragment (a ``<div class="icecore-repr">``; means and standard deviations
        in m), with :func:`spec_html` of the study's spec in a ``<details>`` element.
    """
    k = _result_numbers(res)
    n = max(k["n"], 1)
    counts = k["counts"]
    names = list(counts)
    outcome = (
        f'<table style="{_STYLE}"><tr><th style="{_CELL}">outcome</th>'
        + "".join(f'<th style="{_NUM}">{_e(x)}</th>' for x in names)
        + f'<th style="{_NUM}">all</th></tr>'
        + f'<tr><th style="{_CELL}">pieces</th>'
        + "".join(f'<td style="{_NUM}">{counts[x]:,}</td>' for x in names)
        + f'<td style="{_NUM}">{k["n"]:,}</td></tr>'
        + f'<tr><th style="{_CELL}">share</th>'
        + "".join(f'<td style="{_NUM}">{100 * counts[x] / n:.1f} %</td>' for x in names)
        + f'<td style="{_NUM}">100 %</td></tr></table>'
    )
    foot = (
        f'<table style="{_STYLE}"><tr><th style="{_CELL}">footprint of the {counts.get("crossed", 0):,} crossed pieces</th>'
        f'<th style="{_NUM}">mean (m)</th><th style="{_NUM}">std (m)</th></tr>'
        f'<tr><th style="{_CELL}">Y, spanwise</th><td style="{_NUM}">{_num(k["mean_y"])}</td><td style="{_NUM}">{_num(k["std_y"])}</td></tr>'
        f'<tr><th style="{_CELL}">Z, vertical</th><td style="{_NUM}">{_num(k["mean_z"])}</td><td style="{_NUM}">{_num(k["std_z"])}</td></tr></table>'
    )
    rows = [("ingestion", _e(_ingestion_text(res, k["ingestion"])))]
    if _timing_line(res):
        rows.append(("timings", _e(_timing_line(res))))
    spec = f"<details><summary>spec</summary>{spec_html(res.spec)}</details>"
    head = _header("StudyResult", case_line(res.spec), f" <i>({_e(_status(res))})</i>")
    return f'<div class="icecore-repr">{head}{outcome}{foot}{_table(rows)}{spec}</div>'


# ------------------------------------------------------------------ figures of a study
THESIS_NS = (50, 200, 500, 1000, 5000)


def pdf_sizes(n: int) -> list[int]:
    """Study sizes the app's Statistics page compares by default: the largest three of the
    thesis's N (50, 200, 500, 1000, 5000) up to ``n``, and ``n``.

    Parameters
    ----------
    n : int
        Pieces in the study.

    Returns
    -------
    list of int
        Up to three sizes, increasing, the last ``n`` (e.g. ``[500, 1000, 2000]`` for
        2000).
    """
    choices = sorted({m for m in THESIS_NS if m <= n} | {int(n)})
    return choices[-3:]


def convergence_sizes(n: int) -> tuple[int, ...]:
    """Study sizes of the convergence curves (as the app's Statistics page): the thesis's
    N plus a log-spaced grid up to ``n``.

    Parameters
    ----------
    n : int
        Pieces in the study.

    Returns
    -------
    tuple of int
        Distinct sizes, increasing: 30 log-spaced values from ``min(20, n)`` to ``n``
        (rounded down), the thesis's N up to ``n``, and ``n``.
    """
    grid = np.unique(np.geomspace(min(20, n), n, 30).astype(int)) if n >= 2 else np.array([n])
    thesis = [m for m in THESIS_NS if m <= n]
    return tuple(sorted({int(v) for v in grid} | set(thesis) | {int(n)}))


def _check_axis(axis: str) -> str:
    if axis not in ("y", "z"):
        raise ValueError(f"axis must be 'y' or 'z', got {axis!r}")
    return axis


class StudyPlots:
    """The figures of one study, as the app draws them (``StudyResult.plot``).

    Each method returns a ``plotly.graph_objects.Figure`` from :mod:`icecore.plots`.
    """

    def __init__(self, result):
        self.result = result

    def __repr__(self) -> str:
        return "StudyPlots: footprint(), density(), pdf(), ecdf(), convergence(), trajectories()"

    def _coords(self) -> tuple[np.ndarray, np.ndarray]:
        return self.result.plane_coordinates()

    def footprint(self, inlet=None, wing=None):
        """Crossings on the plane with the wing and the inlet
        (:func:`~icecore.plots.footprint_figure`); ``inlet=None`` draws the spec's inlet
        with its ingestion probability, ``False`` none.

        Parameters
        ----------
        inlet : InletSpec, (y, z, radius), mapping, None or False, optional
            The inlet drawn as a circle (m); None: the spec's inlet (if any); False: none.
        wing : WingSpec, FlowSolution, None or False, optional
            The wing drawn at the plane; None: the study spec's wing; False: none.

        Returns
        -------
        plotly.graph_objects.Figure
            The crossed pieces on the plane (y across, z up, m, equal scale), the wing and
            the inlet.
        """
        from icecore import plots

        return plots.footprint_figure(self.result, wing=wing, inlet=inlet)

    def density(self, kind: str = "heatmap", grid_shape: tuple[int, int] = (80, 80)):
        """P(Y, Z) by a 2D KDE as a heat map (with the wing) or a surface
        (:func:`~icecore.plots.density_figure`).

        Parameters
        ----------
        kind : {"heatmap", "surface"}, default "heatmap"
            A heat map with the study spec's wing, or a 3D surface (no wing).
        grid_shape : (int, int), default (80, 80)
            KDE grid points along y and z.

        Returns
        -------
        plotly.graph_objects.Figure
            The density, 1/m², over the crossing y and z, m.

        Raises
        ------
        ValueError
            Fewer than 3 crossings, or crossings on a line.
        """
        from icecore import plots

        y, z = self._coords()
        wing = self.result.spec.wing if kind == "heatmap" else None
        return plots.density_figure(y, z, kind, wing=wing, grid_shape=grid_shape)

    def pdf(self, axis: str = "y", ns=None, fit: bool = True):
        """P(Y) or P(Z) of the first N pieces for each N in ``ns`` (default
        :func:`pdf_sizes`), with the fit of the largest (:func:`~icecore.plots.pdf_figure`).

        Parameters
        ----------
        axis : {"y", "z"}, default "y"
            Which crossing coordinate: Y with a normal fit, Z with the split binormal.
        ns : sequence of int, optional
            Study sizes (the first N pieces each; default :func:`pdf_sizes`).
        fit : bool, default True
            Draw the fit of the largest sample.

        Returns
        -------
        plotly.graph_objects.Figure
            One KDE line (1/m, over the coordinate in m) per size, plus the fit.

        Raises
        ------
        ValueError
            ``axis`` is not ``"y"`` or ``"z"``.
        """
        from icecore import plots

        axis = _check_axis(axis)
        y, z = self._coords()
        x = y if axis == "y" else z
        ns = pdf_sizes(len(x)) if ns is None else sorted(int(m) for m in ns)
        return plots.pdf_figure({f"N = {m:,}": x[:m] for m in ns}, axis=axis, fit=fit)

    def ecdf(self, axis: str = "y"):
        """Empirical against fitted CDF with the Kolmogorov–Smirnov test: the normal fit of
        Y, the split binormal of Z (:func:`~icecore.plots.ecdf_figure`).

        Parameters
        ----------
        axis : {"y", "z"}, default "y"
            Which crossing coordinate (all crossed pieces).

        Returns
        -------
        plotly.graph_objects.Figure
            The empirical CDF, the fitted CDF and the KS result (for Z, of function 1 and
            function 2), over the coordinate in m.

        Raises
        ------
        ValueError
            ``axis`` is not ``"y"`` or ``"z"``.
        """
        from icecore import plots
        from icecore.stats import fit_binormal, fit_normal, ks_components, ks_test

        axis = _check_axis(axis)
        y, z = self._coords()
        x = y if axis == "y" else z
        xc = x[np.isfinite(x)]
        if axis == "y":
            fit = fit_normal(xc)
            return plots.ecdf_figure(x, fit, ks_test(xc, fit), "Y, spanwise (m)")
        fit = fit_binormal(xc)
        return plots.ecdf_figure(x, fit, ks_components(xc, fit), "Z, vertical (m)")

    def convergence(self, axis: str = "y", quantity: str = "mean", ns=None, eps: float = 0.01):
        """Mean or variance of Y or Z against N with 95 % bands (Z: function 1 and 2
        separately) (:func:`~icecore.plots.convergence_figure`); ``ns`` defaults to
        :func:`convergence_sizes`.

        Parameters
        ----------
        axis : {"y", "z"}, default "y"
            Which crossing coordinate; Z is split at z = 0 into function 1 and 2.
        quantity : {"mean", "var"}, default "mean"
            The estimate drawn (m, or m² for the variance).
        ns : sequence of int, optional
            Study sizes (the first N pieces each; default :func:`convergence_sizes`).
        eps : float, default 0.01
            Tolerance of the thesis's convergence rule, m on the mean and m² on the
            variance (:func:`icecore.stats.convergence_table`).

        Returns
        -------
        plotly.graph_objects.Figure
            Per component, the estimate against N with its 95 % band.

        Raises
        ------
        ValueError
            ``axis`` is not ``"y"`` or ``"z"``.
        """
        from icecore import plots
        from icecore.stats import component_convergence, convergence_table

        axis = _check_axis(axis)
        y, z = self._coords()
        ns = convergence_sizes(len(y)) if ns is None else tuple(sorted(int(m) for m in ns))
        table = (
            convergence_table(y, ns, eps)
            if axis == "y"
            else component_convergence(z, ns, split=0.0, eps=eps)
        )
        return plots.convergence_figure(table, quantity, coordinate=axis.upper())

    def paths(self, n_paths: int = 30, flow=None):
        """Fly the study's first ``n_paths`` pieces again (the same initial conditions)
        with their paths recorded every ~0.5 ms, through the study's flow and fast field,
        as the app's Trajectories page does: a
        :class:`~icecore.particle.trajectory.BatchResult`.

        Parameters
        ----------
        n_paths : int, default 30
            Pieces to fly (clipped to 1 ... ``spec.n_trajectories``).
        flow : FlowSolution, optional
            The flow to fly through (default: the result's flow, else the study spec's,
            solved or taken from the cache).

        Returns
        -------
        BatchResult
            The pieces' outcomes and their paths, a point every ``round(5e-4 / dt)`` steps
            (about 0.5 ms).
        """
        from icecore.montecarlo.runner import flow_for, fly_pieces

        spec = self.result.spec
        n = int(max(1, min(n_paths, spec.n_trajectories)))
        flow = flow or self.result.flow or flow_for(spec)
        every = max(1, int(round(5e-4 / spec.dt)))
        # the study's own fast field (release stations), so no new table for the paths
        return fly_pieces(spec, 0, n, flow, paths=True, record_every=every)[1]

    def trajectories(self, n_paths: int = 30, view: str = "3d", batch=None, flow=None):
        """The first ``n_paths`` pieces' trajectories in 3D or the ``"xz"`` / ``"yz"`` view
        (:func:`~icecore.plots.trajectories_figure`); pass ``batch`` from :meth:`paths` to
        draw several views of one flight.

        Parameters
        ----------
        n_paths : int, default 30
            Pieces drawn (and flown, when ``batch`` is None).
        view : {"3d", "xz", "yz"}, default "3d"
            3D, side (x downstream, z up) or front (y spanwise, z up) view; all but the
            front view also draw the collection plane.
        batch : BatchResult, optional
            Paths already flown (:meth:`paths`); default: fly them now.
        flow : FlowSolution, optional
            The flow (default: the result's flow, else the study spec's).

        Returns
        -------
        plotly.graph_objects.Figure
            One line per piece (m), coloured by outcome, and the wing.
        """
        from icecore import plots
        from icecore.montecarlo.runner import flow_for

        spec = self.result.spec
        flow = flow or self.result.flow or flow_for(spec)
        batch = self.paths(n_paths, flow) if batch is None else batch
        return plots.trajectories_figure(
            flow, batch, view, max_paths=n_paths, plane_x=spec.plane_x if view != "yz" else None
        )


# The low layers' objects (specs, FlowSolution, StudyResult) look these up by name
# (icecore._hooks) instead of importing this module: layers import downward only.
_hooks.register(
    spec_text=spec_text,
    spec_html=spec_html,
    flow_repr=flow_repr,
    flow_text=flow_text,
    flow_html=flow_html,
    result_repr=result_repr,
    result_text=result_text,
    result_html=result_html,
    study_plots=StudyPlots,
)
