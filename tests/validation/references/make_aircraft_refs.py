"""Whole-aircraft references for ``aft_engine_jet()`` (test-only, not run by CI).

Builds an AeroSandbox ``asb.Airplane`` from ``icecore.AircraftSpec.aft_engine_jet()``
*programmatically* (every length, angle and section read from the spec) and runs

(a) ``asb.VortexLatticeMethod`` (horseshoe vortices on the camber surfaces, trailing legs
    along +x, the same flat wake as icecore's ``wake_direction="chord"``) on the lifting
    surfaces only: wing + htail + fin, and the same with the two pylons (which icecore
    models as lifting surfaces); no fuselage, no nacelles.  Three lattices, to show the
    lattice change (the fin is modelled up to the tail's root: see ``fin_top_eta``);
(b) ``asb.AeroBuildup`` (semi-empirical build-up: each wing's lift from its NeuralFoil
    section data (viscous, thick section) turned into a finite-wing slope with a
    Helmbold / DATCOM-type correction with Mach; the fuselage and nacelles as slender
    bodies with Jorgensen-type cross-flow; profile and induced drag; *no* wing downwash at
    the tail and no wing-body interference: every component sees the free stream), with
    the fuselage, and with the nacelles modelled as ``asb.Fuselage`` bodies of revolution
    of the nacelle's outer cowl (a through-flow nacelle is not something AeroBuildup has),
    at the preset's condition (113 m/s, ISA altitude where the density is 0.77 kg/m^3,
    M = 0.35) and at M = 0.035 (11.3 m/s at the same altitude: icecore is incompressible;
    the Reynolds number is 10 times lower there).

All coefficients on the preset's reference (S = 28.95 m^2, c = S / b = 1.986 m, b =
14.58 m), moments about the preset's ``moment_ref`` (the wing-root quarter chord, x =
7.61 m, z = 0), nose-up positive.  Slopes per radian from a least-squares line through
alpha = 0, 2.5, 5 deg.  The neutral point x_np = x_ref - CM_alpha / CL_alpha * c_ref.

Geometry (icecore's conventions, icecore.specs ``WingSpec`` / ``SurfaceSpec``): a section is
twisted about its own quarter chord, linearly from the root to ``twist_deg`` at the tip;
sweep is of the leading-edge line; dihedral shears the sections up; a surface is then
pitched by ``incidence_deg`` about its root leading edge, rolled by ``roll_deg`` about x
and moved to ``position`` (the root leading edge).  Each AeroSandbox section is placed at
icecore's chord-line leading edge with the twist + incidence as its twist (AeroSandbox
twists about the leading edge, about the span direction projected on y-z: with 2.5 deg
dihedral that moves the tip trailing edge by < 2 mm); the trailing edges are checked
against icecore's to 5 mm.  The fuselage sections are icecore's own
(``icecore.geometry.components.fuselage_sections``: elliptic nose, cylinder, tail cone
rising by ``tail_upsweep``).  The wing runs through the fuselage to y = 0 in both methods
(AeroSandbox's usual wing-body idealisation; icecore's wing stops at the body).

The JSON is committed, so the tests never need AeroSandbox; it is *not* a dependency of
icecore or its test extra.  Regenerate with::

    python -m venv /tmp/asb && /tmp/asb/bin/pip install aerosandbox==4.2.10 -e .
    /tmp/asb/bin/python tests/validation/references/make_aircraft_refs.py
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import aerosandbox as asb
import aerosandbox.numpy as anp
import numpy as np

import icecore as ic
from icecore.geometry.components import fuselage_sections, nacelle_meridian
from icecore.specs import FuselageSpec, NacelleSpec, SurfaceSpec

ALPHAS_DEG = (0.0, 2.5, 5.0)
#: (a 24 x 36 lattice gives a singular wing system in AeroSandbox 4.2.10, CL ~ 500: avoided)
LATTICES = ((12, 16), (16, 24), (20, 30))  # (chordwise, spanwise per section half) rings, cosine
FUSELAGE_STATIONS = 61
#: AeroSandbox's default vortex core radius, m
CORE = 1e-8
SPEC = ic.AircraftSpec.aft_engine_jet()
REF = SPEC.reference
FLOW = ic.FlowSpec()


def comps(kind) -> list:
    return [c for c in SPEC.components if isinstance(c, kind)]


def surface(name: str) -> SurfaceSpec:
    (s,) = [c for c in comps(SurfaceSpec) if c.name == name]
    return s


def rotation(incidence_deg: float, roll_deg: float) -> np.ndarray:
    """icecore's placement: nose-up incidence about y, then the roll about x."""
    a, r = math.radians(incidence_deg), math.radians(roll_deg)
    pitch = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    roll = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    return roll @ pitch


def chord_line(s: SurfaceSpec, eta: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Leading and trailing edge (aircraft frame) of the chord line at eta = y / span of
    the placed surface, its chord and its twist (deg, nose-up, in the surface frame)."""
    w = s.wing
    y = eta * w.span
    c = w.root_chord * (1 - (1 - w.taper) * eta)
    th = math.radians(w.twist_deg * eta)
    x_le = y * math.tan(math.radians(w.sweep_deg))
    z_le = y * math.tan(math.radians(w.dihedral_deg))
    le = np.array([x_le + 0.25 * c * (1 - math.cos(th)), y, z_le + 0.25 * c * math.sin(th)])
    te = np.array([x_le + 0.25 * c + 0.75 * c * math.cos(th), y, z_le - 0.75 * c * math.sin(th)])
    rot, pos = rotation(s.incidence_deg, s.roll_deg), np.asarray(s.position)
    return le @ rot.T + pos, te @ rot.T + pos, c, math.degrees(th)


def fin_top_eta() -> float:
    """The fin's span fraction at the tail's root leading edge (the T-tail's root lies in
    the fin's plane, 4.5 cm below the fin's tip, which ends inside the tailplane)."""
    fin, tail = surface("fin"), surface("htail")
    return (tail.position[2] - fin.position[2]) / fin.wing.span


def asb_wing(s: SurfaceSpec, name: str | None = None, mirror_y: bool = False) -> asb.Wing:
    foil = asb.Airfoil(s.wing.airfoil.lower())
    xsecs = []
    etas = (0.0, fin_top_eta() if s.name == "fin" else 1.0)
    for eta in etas:
        le, te, c, th = chord_line(s, eta)
        if mirror_y:
            le, te = le * [1, -1, 1], te * [1, -1, 1]
        xsecs.append(asb.WingXSec(xyz_le=le, chord=c, twist=th + s.incidence_deg, airfoil=foil))
    wing = asb.Wing(name=name or s.name, symmetric=s.wing.mirror or s.mirror, xsecs=xsecs)
    for i, eta in enumerate(etas):  # AeroSandbox's trailing edge = icecore's
        te = chord_line(s, eta)[1] * ([1, -1, 1] if mirror_y else 1)
        err = np.linalg.norm(np.asarray(wing._compute_xyz_te_of_WingXSec(i)) - te)
        assert err < 5e-3, (s.name, eta, err)
    return wing


def asb_fuselage(f: FuselageSpec) -> asb.Fuselage:
    u = np.linspace(0.0, 1.0, FUSELAGE_STATIONS)
    x = f.length * 0.5 * (1 - np.cos(np.pi * u))
    a, b, zc = fuselage_sections(f, x)
    p = np.asarray(f.position)
    return asb.Fuselage(
        name=f.name,
        xsecs=[
            asb.FuselageXSec(xyz_c=[p[0] + xi, p[1], p[2] + zi], width=2 * ai, height=2 * bi)
            for xi, ai, bi, zi in zip(x, a, b, zc)
        ],
    )


def asb_nacelles(n: NacelleSpec) -> list[asb.Fuselage]:
    """The nacelle's outer cowl (highlight to exit) as a closed-looking body of
    revolution: AeroBuildup has no through-flow nacelle."""
    pts, label = nacelle_meridian(n)
    seg = pts[1:][label == 0]
    outer = seg[np.argsort(seg[:, 0])]
    out = []
    for sign in (1, -1) if n.mirror else (1,):
        p = np.asarray(n.position) * [1, sign, 1]
        out.append(
            asb.Fuselage(
                name=f"{n.name}_{'r' if sign > 0 else 'l'}",
                xsecs=[asb.FuselageXSec(xyz_c=[p[0] + x, p[1], p[2]], radius=r) for x, r in outer],
            )
        )
    return out


def airplane(wing_names, bodies: bool, nacelles: bool = True) -> asb.Airplane:
    wings = [asb_wing(surface(n)) for n in wing_names]
    fuses = []
    if bodies:
        fuses = [asb_fuselage(f) for f in comps(FuselageSpec)]
        if nacelles:
            for n in comps(NacelleSpec):
                fuses += asb_nacelles(n)
    return asb.Airplane(
        wings=wings,
        fuselages=fuses,
        xyz_ref=list(REF.moment_ref),
        s_ref=REF.area,
        c_ref=REF.chord,
        b_ref=REF.span,
    )


def altitude_for_density(rho: float) -> float:
    lo, hi = 0.0, 15000.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if asb.Atmosphere(altitude=mid).density() > rho else (lo, mid)
    return 0.5 * (lo + hi)


ALTITUDE = altitude_for_density(FLOW.density)


def op(alpha: float, speed: float = FLOW.speed) -> asb.OperatingPoint:
    return asb.OperatingPoint(
        atmosphere=asb.Atmosphere(altitude=ALTITUDE), velocity=speed, alpha=alpha
    )


def lift_dir(alpha: float) -> np.ndarray:
    a = math.radians(alpha)
    return np.array([-math.sin(a), 0.0, math.cos(a)])


def slope(y) -> float:
    """Least-squares d y / d alpha, per radian."""
    return float(np.polyfit(np.radians(ALPHAS_DEG), np.asarray(y, dtype=float), 1)[0])


def vlm_case(wing_names, nc: int, ns: int) -> dict:
    plane = airplane(wing_names, bodies=False)
    per = {n: {"CL": [], "CM": []} for n in wing_names}
    total = {"CL": [], "CM": []}
    # panels per wing, in AeroSandbox's meshing order: both halves of a symmetric wing
    counts = [nc * ns * (2 if w.symmetric else 1) for w in plane.wings]
    for a in ALPHAS_DEG:
        vlm = asb.VortexLatticeMethod(
            airplane=plane,
            op_point=op(a),
            chordwise_resolution=nc,
            spanwise_resolution=ns,
            chordwise_spacing_function=anp.cosspace,
            spanwise_spacing_function=anp.cosspace,
            vortex_core_radius=CORE,
        )
        res = vlm.run()
        qs = vlm.op_point.dynamic_pressure() * REF.area
        f = vlm.forces_geometry
        assert f.shape[0] == sum(counts), (f.shape, counts)
        r = vlm.vortex_centers - np.asarray(REF.moment_ref)
        m_y = np.cross(r, f)[:, 1]
        cl = f @ lift_dir(a) / qs
        cm = m_y / (qs * REF.chord)
        assert abs(cl.sum() - res["CL"]) < 1e-9 and abs(cm.sum() - res["Cm"]) < 1e-9
        start = 0
        for n, k in zip(wing_names, counts):
            per[n]["CL"].append(float(cl[start : start + k].sum()))
            per[n]["CM"].append(float(cm[start : start + k].sum()))
            start += k
        total["CL"].append(float(res["CL"]))
        total["CM"].append(float(res["Cm"]))
    return summarise(total, per)


def summarise(total: dict, per: dict) -> dict:
    cla, cma = slope(total["CL"]), slope(total["CM"])
    out = {
        "CL": total["CL"],
        "CM": total["CM"],
        "CL_alpha": cla,
        "CM_alpha": cma,
        "x_np": REF.moment_ref[0] - cma / cla * REF.chord,
        "components": {
            n: {**v, "CL_alpha": slope(v["CL"]), "CM_alpha": slope(v["CM"])} for n, v in per.items()
        },
    }
    if "htail" in per:
        out["tail_share"] = [t / c for t, c in zip(per["htail"]["CL"], total["CL"])]
        out["tail_share_alpha"] = out["components"]["htail"]["CL_alpha"] / cla
    return out


def buildup_case(bodies: bool, nacelles: bool, speed: float) -> dict:
    names = ["wing", "htail", "fin", "pylon"]
    plane = airplane(names, bodies=bodies, nacelles=nacelles)
    labels = names + [f.name for f in plane.fuselages]
    per = {n: {"CL": [], "CM": []} for n in labels}
    total = {"CL": [], "CM": [], "CD": []}
    for a in ALPHAS_DEG:
        o = op(a, speed)
        res = asb.AeroBuildup(airplane=plane, op_point=o, xyz_ref=list(REF.moment_ref)).run()
        qs = o.dynamic_pressure() * REF.area
        for n, comp in zip(labels, res["wing_aero_components"] + res["fuselage_aero_components"]):
            fg = np.asarray([float(np.sum(v)) for v in comp.F_g])
            per[n]["CL"].append(float(fg @ lift_dir(a) / qs))
            per[n]["CM"].append(float(np.sum(comp.M_g[1])) / (qs * REF.chord))
        total["CL"].append(float(np.sum(res["CL"])))
        total["CM"].append(float(np.sum(res["Cm"])))
        total["CD"].append(float(np.sum(res["CD"])))
    out = summarise(total, per)
    out["CD"] = total["CD"]
    out["mach"] = float(op(0.0, speed).mach())
    out["reynolds_per_m"] = float(op(0.0, speed).reynolds(1.0))
    return out


def mac() -> dict:
    """The wing's mean aerodynamic chord (trapezoid) and its leading edge, from the spec."""
    s = surface("wing")
    w = s.wing
    lam = w.taper
    c = 2.0 / 3.0 * w.root_chord * (1 + lam + lam**2) / (1 + lam)
    y = w.span / 3.0 * (1 + 2 * lam) / (1 + lam)
    x_le = s.position[0] + y * math.tan(math.radians(w.sweep_deg))
    return {"mac": c, "y_mac": y, "x_le_mac": x_le}


def main() -> None:
    out = {
        "source": f"AeroSandbox {asb.__version__}: VortexLatticeMethod (flat camber surfaces, "
        "cosine spacing, trailing legs along +x) and AeroBuildup, on icecore's "
        "AircraftSpec.aft_engine_jet()",
        "alphas_deg": list(ALPHAS_DEG),
        "reference": {
            "area": REF.area,
            "chord": REF.chord,
            "span": REF.span,
            "moment_ref": list(REF.moment_ref),
        },
        "wing_mac": mac(),
        "condition": {"speed": FLOW.speed, "density": FLOW.density, "isa_altitude_m": ALTITUDE},
        "vlm": {"lattices": [list(lat) for lat in LATTICES], "surfaces": [], "with_pylons": []},
        "buildup": {},
    }
    for nc, ns in LATTICES:
        for key, names in (
            ("surfaces", ["wing", "htail", "fin"]),
            ("with_pylons", ["wing", "htail", "fin", "pylon"]),
        ):
            res = vlm_case(names, nc, ns)
            out["vlm"][key].append({"lattice": [nc, ns], **res})
            print(
                f"VLM {key} {nc}x{ns}: CLa {res['CL_alpha']:.4f} CMa {res['CM_alpha']:.4f} "
                f"x_np {res['x_np']:.3f} tail share {res['tail_share_alpha']:.4f}",
                flush=True,
            )
    cases = {
        "full": (True, True, FLOW.speed),
        "full_low_mach": (True, True, 0.1 * FLOW.speed),
        "no_nacelles": (True, False, FLOW.speed),
        "surfaces_only": (False, False, FLOW.speed),
        "surfaces_only_low_mach": (False, False, 0.1 * FLOW.speed),
    }
    for key in ("surfaces", "with_pylons"):  # a lattice-converged, non-singular system
        fine, mid = out["vlm"][key][-1], out["vlm"][key][-2]
        assert abs(fine["CL_alpha"] / mid["CL_alpha"] - 1) < 0.01, key
        assert abs(fine["CM_alpha"] / mid["CM_alpha"] - 1) < 0.02, key
    if "--vlm-only" in sys.argv:
        return
    for key, (bodies, nac, speed) in cases.items():
        res = buildup_case(bodies, nac, speed)
        out["buildup"][key] = res
        print(
            f"AeroBuildup {key} M={res['mach']:.3f}: CLa {res['CL_alpha']:.4f} "
            f"CMa {res['CM_alpha']:.4f} x_np {res['x_np']:.3f} "
            f"tail share {res['tail_share_alpha']:.4f}",
            flush=True,
        )
    path = Path(__file__).with_name("aircraft_refs.json")
    path.write_text(json.dumps(out, indent=2) + "\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
