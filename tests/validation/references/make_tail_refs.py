"""Vortex-lattice reference for the wing + horizontal tail test (test-only, not run by CI).

Runs AeroSandbox's vortex-lattice method (``aerosandbox.VortexLatticeMethod``, horseshoe
vortices on the camber surface; https://github.com/peterdsharpe/AeroSandbox) for the
wing + tail of ``tests/validation/test_wing_tail.py`` at alpha = 5 deg and writes
``tail_vlm.json`` beside this file.  The JSON is committed, so the tests never need
AeroSandbox; it is *not* a dependency of icecore or its test extra.  Regenerate with::

    python -m venv /tmp/asb && /tmp/asb/bin/pip install aerosandbox==4.2.10
    /tmp/asb/bin/python tests/validation/references/make_tail_refs.py

The case (every length in wing chords):

- wing: rectangular, chord 1, span 7 (AR 7), root leading edge at the origin, no incidence;
- horizontal tail: rectangular, chord 0.5, span 2.45 (0.35 of the wing's, AR 4.9), root
  leading edge at (4, 0, 0.4) (three chords behind the wing's trailing edge, 0.4 chord
  above the wing plane), incidence -2 deg (nose down) about its leading edge;
- NACA 0012 sections: the VLM uses their (flat) camber line, so it models zero-thickness
  plates; the test applies the thickness scaling.

The trailing vortex legs run along +x (AeroSandbox's default,
``align_trailing_vortices_with_wind=False``): a flat wake in the wing plane, the same as
icecore's ``FlowSpec(wake_direction="chord")``.  The wing's wake therefore passes 0.4 chord
below the tail instead of rising towards it along the free stream.

Recorded per lattice (chordwise x spanwise-per-semispan rings, cosine-spaced, the same
lattice on both surfaces), all coefficients on the wing's area (7) and chord (1):

- ``cl_total``, ``cl_wing``, ``cl_tail``: lift of wing + tail together and of each surface's
  share of it (the near-field force rho Gamma (V x l) on each surface's bound legs, V the
  local velocity, projected on the lift direction);
- ``cl_wing_freestream``, ``cl_tail_freestream``: each surface's share with V = the free
  stream only (rho Gamma (V_inf x l), the form of icecore's ``cl_kutta_joukowski``); it
  differs from the near-field share by the tilt of the local flow (0.2 %);
- ``cl_wing_alone``, ``cl_tail_alone``: each surface alone in the free stream (and their
  ``_freestream`` forms);
- ``downwash_deg``: the flow angle below the free stream, alpha - atan2(V_z, V_x), with
  the wing alone, at the tail's quarter-chord line (points ``tail_qc_points``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import aerosandbox as asb
import aerosandbox.numpy as anp
import numpy as np

ALPHA_DEG = 5.0
LATTICES = ((20, 40), (30, 60))  # (chordwise, spanwise per semispan) vortex rings, cosine

WING = {"chord": 1.0, "semispan": 3.5, "position": (0.0, 0.0, 0.0), "incidence_deg": 0.0}
TAIL = {"chord": 0.5, "semispan": 1.225, "position": (4.0, 0.0, 0.4), "incidence_deg": -2.0}
S_REF, C_REF, B_REF = 7.0, 1.0, 7.0
#: span stations of the downwash probes (tail quarter-chord line, y >= 0: the case is symmetric)
PROBE_Y = (0.0, 0.3, 0.6, 0.9, 1.2)


def tail_qc_points() -> np.ndarray:
    """The tail's quarter-chord line at :data:`PROBE_Y`: the point 0.25 chord aft of the
    root leading edge along the chord line, turned by the incidence about the leading edge
    (nose-up positive)."""
    i = math.radians(TAIL["incidence_deg"])
    x0, _, z0 = TAIL["position"]
    qc = 0.25 * TAIL["chord"]
    return np.array([[x0 + qc * math.cos(i), y, z0 - qc * math.sin(i)] for y in PROBE_Y])


def surface(name: str, geom: dict) -> asb.Wing:
    foil = asb.Airfoil("naca0012")  # symmetric: the VLM uses its (flat) camber line
    x, y, z = geom["position"]
    return asb.Wing(
        name=name,
        symmetric=True,
        xsecs=[
            asb.WingXSec(
                xyz_le=[x, y, z],
                chord=geom["chord"],
                twist=geom["incidence_deg"],  # about the leading edge, positive nose-up
                airfoil=foil,
            ),
            asb.WingXSec(
                xyz_le=[x, y + geom["semispan"], z],
                chord=geom["chord"],
                twist=geom["incidence_deg"],
                airfoil=foil,
            ),
        ],
    )


def run(wings: list[asb.Wing], n_chord: int, n_span: int) -> asb.VortexLatticeMethod:
    plane = asb.Airplane(wings=wings, s_ref=S_REF, c_ref=C_REF, b_ref=B_REF)
    vlm = asb.VortexLatticeMethod(
        airplane=plane,
        op_point=asb.OperatingPoint(velocity=1.0, alpha=ALPHA_DEG),
        chordwise_resolution=n_chord,
        spanwise_resolution=n_span,
        chordwise_spacing_function=anp.cosspace,
        spanwise_spacing_function=anp.cosspace,
    )
    vlm.result = vlm.run()
    return vlm


def lift_direction() -> np.ndarray:
    a = math.radians(ALPHA_DEG)
    return np.array([-math.sin(a), 0.0, math.cos(a)])


def freestream_lift(vlm: asb.VortexLatticeMethod, q: float) -> np.ndarray:
    """Each ring's lift rho Gamma (V_inf x l) . e_L / (q S): the free-stream
    Kutta-Joukowski form (icecore's ``cl_kutta_joukowski``), without the induced velocity
    the near-field force adds to V."""
    rho = vlm.op_point.atmosphere.density()
    vinf = vlm.steady_freestream_velocity
    f = rho * np.cross(vinf[None, :], vlm.vortex_bound_leg) * vlm.vortex_strengths[:, None]
    return f @ lift_direction() / (q * S_REF)


def case(n_chord: int, n_span: int) -> dict:
    both = run([surface("wing", WING), surface("htail", TAIL)], n_chord, n_span)
    rho = both.op_point.atmosphere.density()
    q = 0.5 * rho * 1.0**2
    n_wing = 2 * n_chord * n_span  # AeroSandbox meshes the wings in order, both halves each
    assert both.forces_geometry.shape[0] == 2 * n_wing, both.forces_geometry.shape
    per_panel = both.forces_geometry @ lift_direction() / (q * S_REF)
    cl_wing, cl_tail = float(per_panel[:n_wing].sum()), float(per_panel[n_wing:].sum())
    assert abs(cl_wing + cl_tail - float(both.result["CL"])) < 1e-9
    cl_inf = freestream_lift(both, q)
    cl_wing_inf, cl_tail_inf = float(cl_inf[:n_wing].sum()), float(cl_inf[n_wing:].sum())

    wing = run([surface("wing", WING)], n_chord, n_span)
    tail = run([surface("htail", TAIL)], n_chord, n_span)
    pts = tail_qc_points()
    v = wing.get_velocity_at_points(pts)
    eps = ALPHA_DEG - np.degrees(np.arctan2(v[:, 2], v[:, 0]))
    return {
        "cl_total": float(both.result["CL"]),
        "cl_wing": cl_wing,
        "cl_tail": cl_tail,
        "cl_wing_freestream": cl_wing_inf,
        "cl_tail_freestream": cl_tail_inf,
        "cl_wing_alone": float(wing.result["CL"]),
        "cl_tail_alone": float(tail.result["CL"]),
        "cl_wing_alone_freestream": float(freestream_lift(wing, q).sum()),
        "cl_tail_alone_freestream": float(freestream_lift(tail, q).sum()),
        "downwash_deg": [float(e) for e in eps],
        "velocity_at_probes": [[float(c) for c in row] for row in v],
    }


def main() -> None:
    out = {
        "source": f"AeroSandbox {asb.__version__} VortexLatticeMethod, flat camber surfaces, "
        f"cosine spacing, trailing legs along +x, alpha = {ALPHA_DEG} deg",
        "alpha_deg": ALPHA_DEG,
        "wing": {**WING, "airfoil": "NACA0012"},
        "tail": {**TAIL, "airfoil": "NACA0012"},
        "reference": {"area": S_REF, "chord": C_REF, "span": B_REF},
        "probe_y": list(PROBE_Y),
        "tail_qc_points": tail_qc_points().tolist(),
        "lattices": [list(lat) for lat in LATTICES],
        "results": [],
    }
    for nc, ns in LATTICES:
        res = case(nc, ns)
        out["results"].append({"lattice": [nc, ns], **res})
        print(
            f"{nc} x {ns}: CL total {res['cl_total']:.5f}  wing {res['cl_wing']:.5f}  "
            f"tail {res['cl_tail']:.5f} (free-stream KJ {res['cl_tail_freestream']:.5f})  "
            f"wing alone {res['cl_wing_alone']:.5f}  tail alone {res['cl_tail_alone']:.5f}  "
            f"downwash {np.round(res['downwash_deg'], 4)} deg",
            flush=True,
        )
    path = Path(__file__).with_name("tail_vlm.json")
    path.write_text(json.dumps(out, indent=2) + "\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
