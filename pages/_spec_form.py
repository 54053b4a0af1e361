"""Spec building from the sidebar's widgets: which widget sets which spec field, and the
pure function that turns the widgets' values into a ``StudySpec`` and per-widget errors.

Nothing here draws a widget or touches ``st.session_state`` itself: :func:`build_spec`
takes any mapping with the widgets' keys (``in_<section>_<field>``, see :func:`key_of`),
so it is tested without a browser.  A bad value never raises: the spec's own message
(``SpecError``, ``AirfoilError``) is mapped to the widget it names (:func:`parse_errors`).
"""

from __future__ import annotations

import re
from typing import Any

import icecore as ic
from icecore.geometry import airfoil as af
from icecore.specs import SpecError, StudySpec, loads_toml

DEFAULT = StudySpec()  # the thesis's Table 3.2 case
USER_ERRORS = (SpecError, af.AirfoilError, ValueError)
SOURCE_NACA = "NACA code"
SOURCE_DAT = "Uploaded .dat"

# section -> [(field, label, step, format, help)]
FIELDS: dict[str, list[tuple[str, str, float, str | None, str]]] = {
    "wing": [
        ("span", "Span (m)", 0.5, "%.3f", "Root to tip of the modelled wing (the thesis: 5 m)."),
        ("root_chord", "Root chord (m)", 0.1, "%.3f", "Chord at the root, y = 0."),
        ("taper", "Taper ratio (tip / root chord)", 0.05, "%.3f", "1 = rectangular."),
        (
            "sweep_deg",
            "Leading-edge sweep (deg)",
            5.0,
            "%.1f",
            "Sweep of the leading-edge line, positive tip aft.",
        ),
        (
            "n_chord",
            "Panels around the section",
            2,
            None,
            "Upper + lower surface, even. The default 112 (dense at the nose) is converged where the pieces start, 1 cm ahead of the leading edge; the thesis's 18 is not (README, near-leading-edge flow).",
        ),
        (
            "n_span",
            "Panels along the span",
            1,
            None,
            "Root to tip. The default 6 gives the converged footprint (the thesis: 5).",
        ),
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
        (
            "span_y",
            "Shed span station y (m)",
            0.1,
            "%.3f",
            "Where on the leading edge the ice breaks off.",
        ),
        (
            "offset",
            "Shed distance ahead of the leading edge (m)",
            0.005,
            "%.3f",
            "Released this far upstream (−x).",
        ),
    ],
    "study": [
        (
            "plane_x",
            "Collection plane x (m)",
            0.5,
            "%.2f",
            "The engine-inlet plane, downstream of the wing.",
        ),
        (
            "n_trajectories",
            "Trajectories N",
            100,
            None,
            "Pieces released (the thesis: 50 to 5,000).",
        ),
        (
            "seed",
            "Random seed",
            1,
            None,
            "Piece i always gets the same random inputs for a given seed.",
        ),
        ("dt", "Time step dt (s)", 1e-4, "%.1e", "RK4 step; 1e-4 s resolves a spinning plate."),
        ("t_end", "Time-out (s)", 0.1, "%.2f", "A piece still flying after this is a time-out."),
    ],
    "inlet": [
        ("y", "Inlet centre y (m)", 0.1, "%.2f", "On the collection plane."),
        ("z", "Inlet centre z (m)", 0.1, "%.2f", "On the collection plane."),
        ("radius", "Inlet radius (m)", 0.05, "%.3f", "Disc radius."),
    ],
}
# the ice piece's shape (a choice) and each shape's numbers other than the plate's
SHAPES = {
    "plate": "Flat plate (the thesis's)",
    "chunk": "Compact chunk (sphere)",
    "rod": "Rod (short cylinder)",
    "disc": "Disc",
}
SHAPE_KEY = "in_plate_shape"
PIECE_FIELDS: dict[str, list[tuple[str, str, float, str | None, str]]] = {
    "chunk": [
        (
            "diameter",
            "Diameter (m)",
            0.005,
            "%.4f",
            "Sphere diameter; drag from the fluids package's sphere correlation.",
        ),
        (
            "mass",
            "Mass (kg)",
            0.001,
            "%.4f",
            "Default: the volume times glaze ice's 900 kg/m³ (ISO 12494).",
        ),
    ],
    "rod": [
        ("length", "Length (m)", 0.01, "%.4f", "Along the rod's axis."),
        (
            "diameter",
            "Diameter (m)",
            0.002,
            "%.4f",
            "At most the length, at least a fiftieth of it.",
        ),
        (
            "mass",
            "Mass (kg)",
            0.001,
            "%.4f",
            "Default: the volume times glaze ice's 900 kg/m³ (ISO 12494).",
        ),
    ],
    "disc": [
        ("diameter", "Diameter (m)", 0.01, "%.4f", "Disc diameter."),
        ("thickness", "Thickness (m)", 0.0005, "%.4f", "At most a quarter of the diameter."),
        (
            "mass",
            "Mass (kg)",
            0.001,
            "%.4f",
            "Default: the volume times glaze ice's 900 kg/m³ (ISO 12494).",
        ),
    ],
}


def piece_section(shape: str) -> str:
    """The widget section of a shape's numbers (``"plate"`` for the flat plate)."""
    return "plate" if shape == "plate" else f"piece_{shape}"


# velocity model of the trajectories (a choice, not a number)
VELOCITY_MODELS = {"fast": "fast: tabulated flow field", "exact": "exact: full panel sum"}

SECTION_OF_MODEL = {
    "WingSpec": "wing",
    "FlowSpec": "flow",
    "PlateSpec": "plate",
    "ChunkSpec": "piece_chunk",
    "RodSpec": "piece_rod",
    "DiscSpec": "piece_disc",
    "ShedSpec": "shed",
    "InletSpec": "inlet",
    "SamplingSpec": "sampling",
    "StudySpec": "study",
}
SECTION_TITLES = {
    "wing": "Wing",
    "flow": "Flight condition",
    "plate": "Ice piece",
    "piece_chunk": "Ice piece",
    "piece_rod": "Ice piece",
    "piece_disc": "Ice piece",
    "shed": "Shed point and plane",
    "inlet": "Engine inlet",
    "study": "Run settings",
    "sampling": "Sampling",
    "general": "Spec",
}


def key_of(section: str, field: str) -> str:
    """Session-state key of a sidebar widget."""
    return f"in_{section}_{field}"


def _base_value(spec: StudySpec, section: str, field: str) -> Any:
    if section == "study":
        return getattr(spec, field)
    if section == "inlet":
        return getattr(spec.inlet or ic.InletSpec(), field)
    if section.startswith("piece_"):
        shape = section[len("piece_") :]
        piece = spec.plate if spec.plate.shape == shape else ic.specs.PIECE_SPECS[shape]()
        return float(piece.mass_kg) if field == "mass" else getattr(piece, field)
    if section == "plate" and spec.plate.shape != "plate":
        piece = ic.PlateSpec()
        return float(piece.mass_kg) if field == "mass" else getattr(piece, field)
    if section == "plate" and field == "mass":
        return float(spec.plate.mass_kg)
    return getattr(getattr(spec, section), field)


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
            known = {f for f, *_ in FIELDS.get(section, [])} | (
                {"airfoil", "coordinates"} if section == "wing" else set()
            )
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
    shape = values.get(SHAPE_KEY) or base.plate.shape
    if shape != base.plate.shape:
        data["plate"] = {} if shape == "plate" else {"shape": shape}
    for section, rows in [*FIELDS.items(), (piece_section(shape), PIECE_FIELDS.get(shape, []))]:
        if section == "inlet" or (section == "plate" and shape != "plate"):
            continue
        target = (
            data
            if section == "study"
            else data["plate" if section.startswith("piece_") else section]
        )
        for field, *_ in rows:
            v = values.get(key_of(section, field))
            if v is None:
                errors.setdefault(_slot(section, field), []).append(
                    f"{section}.{field}: enter a number"
                )
                continue
            if v != _base_value(base, section, field):
                target[field] = v
                if field == "mass" and (section == "plate" or section.startswith("piece_")):
                    target["density"] = None
    v = values.get(key_of("study", "velocity_model"))
    if v is not None and v != base.velocity_model:
        data["velocity_model"] = v
    # airfoil
    w = data["wing"]
    if values.get("in_airfoil_source", SOURCE_NACA) == SOURCE_DAT:
        coords = values.get("dat_coords")
        if not coords:
            errors.setdefault(_slot("wing", "airfoil"), []).append(
                "Upload a .dat file (Selig or Lednicer), or choose a NACA code."
            )
        else:
            w["airfoil"] = values.get("dat_name") or "uploaded"
            w["coordinates"] = [tuple(p) for p in coords]
    else:
        code = str(values.get("in_naca", "") or "").strip()
        if code.lower().endswith(".dat"):
            errors.setdefault(_slot("wing", "airfoil"), []).append(
                f"{code!r}: the app does not read files named in a spec; upload the .dat file instead."
            )
        w["airfoil"] = code
        w["coordinates"] = None
    # inlet
    if values.get("in_inlet_on"):
        data["inlet"] = {f: values.get(key_of("inlet", f)) for f, *_ in FIELDS["inlet"]}
    else:
        data["inlet"] = None

    parts: dict[str, Any] = {}
    models = {
        "wing": ic.WingSpec,
        "flow": ic.FlowSpec,
        "plate": ic.specs.PIECE_SPECS[shape],
        "shed": ic.ShedSpec,
        "sampling": ic.SamplingSpec,
    }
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
