"""Wing + horizontal tail in one flow vs AeroSandbox's vortex lattice (issue 16, item 7).

The reference is AeroSandbox 4.2.10's ``VortexLatticeMethod`` on the same planforms
(tests/validation/references/make_tail_refs.py -> tail_vlm.json, 30 x 60 rings per
surface half; the 20 x 40 lattice is kept beside it).  Case: rectangular NACA 0012 wing,
chord 1, span 7 (AR 7); rectangular NACA 0012 tail, chord 0.5, span 2.45 (AR 4.9), root
leading edge at (4, 0, 0.4) (three chords behind the wing's trailing edge, 0.4 chord above
its plane), incidence -2 deg; alpha 5 deg.  Both methods shed flat wakes along +x
(icecore's ``wake_direction="chord"``, AeroSandbox's trailing legs along +x), so the
wing's wake passes 0.4 chord below the tail in both.

A VLM is a flat sheet.  As in ``test_wing_flow.py`` the VLM numbers are scaled for
thickness by the Helmbold-Diederich ratio (``references.thickness_lift_factor``: 1.065 for
the wing, 1.055 for the tail), uncertain by 0.8 % (Glauert's ratio instead).  The wing's
downwash scales with its lift, so with the same factor.  What the lift factor does not
hold (icecore's thickness sweep, 4 / 8 / 12 % t/c at the test mesh, extrapolated linearly
to t/c = 0): the thick wing's own displacement adds 1.3 % to the downwash at the tail per
unit wing lift (1.2 % to the tail's lift loss), and a 12 % tail loses 2.1 % more lift to
the wing's downwash, per unit wing lift, than a thin one.  Both are one-sided: more
downwash than the flat VLM's.

Lift is compared as circulation lift (Kutta-Joukowski over each surface's trailing-edge
strips, rho mu (Q_inf x dl)), the form of the VLM's free-stream lift: on the tail's 32
panels round a 0.5 chord, the pressure CL depends on the surface-gradient stencil (1.6 %
above the circulation CL on a 16 x 4 tail) and holds the thick tail's pressure force in
the wing's non-uniform field, which a flat sheet has not.  The pressure row of
``component_loads`` is checked against it.

Test mesh: wing 48 x 16 per half, tail 32 x 8 per half (2208 panels).  Mesh study (wing
n_chord x n_span per half / tail; total CL_KJ, tail CL_KJ, downwash at the tail root in
deg): 24x8/16x4 0.4276 0.01672 1.647; 36x12/24x6 0.4289 0.01631 1.689; 48x16/32x8 0.4297
0.01611 1.710; 48x32/32x8 0.4264 0.01599 1.719; 72x16/32x8 0.4329 0.01591 1.726;
64x24/48x12 0.4299 0.01599 1.728; 72x32/32x8 0.4295 0.01579 1.735.  The test mesh's total
CL is within 0.1 % of the finest; its downwash is 1.4 % low (spanwise: 16 strips per half)
and its tail CL 2 % high (less downwash).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import icecore as ic
from icecore import references as ref

DATA = json.loads((Path(__file__).parent / "references" / "tail_vlm.json").read_text())
VLM = DATA["results"][-1]  # the finer lattice
VLM_COARSE = DATA["results"][0]
ALPHA = DATA["alpha_deg"]
TAIL_ANGLE = ALPHA + DATA["tail"]["incidence_deg"]  # the tail's geometric angle, deg
PROBES = np.asarray(DATA["tail_qc_points"])

WING_AR = 2 * DATA["wing"]["semispan"] / DATA["wing"]["chord"]
TAIL_AR = 2 * DATA["tail"]["semispan"] / DATA["tail"]["chord"]
K_WING = ref.thickness_lift_factor(WING_AR, 0.0, 0.12)
K_TAIL = ref.thickness_lift_factor(TAIL_AR, 0.0, 0.12)

MESH = {"wing": (48, 16), "htail": (32, 8)}  # n_chord (around), n_span per half


def surface(name: str) -> ic.specs.SurfaceSpec:
    geom = DATA["wing" if name == "wing" else "tail"]
    n_chord, n_span = MESH[name]
    return ic.specs.SurfaceSpec(
        name=name,
        wing=ic.WingSpec(
            airfoil=geom["airfoil"],
            span=geom["semispan"],
            root_chord=geom["chord"],
            mirror=True,
            n_chord=n_chord,
            n_span=n_span,
            chord_spacing="cosine",
            span_spacing="cosine",
        ),
        position=tuple(geom["position"]),
        incidence_deg=geom["incidence_deg"],
    )


def solve(*names: str):
    r = DATA["reference"]
    aircraft = ic.specs.AircraftSpec(
        components=[surface(n) for n in names],
        reference=ic.specs.ReferenceSpec(area=r["area"], chord=r["chord"], span=r["span"]),
    )
    return ic.solve_flow(aircraft, ic.FlowSpec(speed=1.0, aoa_deg=ALPHA, wake_direction="chord"))


def circulation_lift(sol) -> dict[str, float]:
    """Each component's Kutta-Joukowski lift coefficient: -rho mu_s (Q_inf x dl_s) over the
    trailing-edge strips of that component (the terms of ``sol.cl_kutta_joukowski``)."""
    te = sol.mesh.trailing_edge
    comp = sol.mesh.component[te.upper]
    a = math.radians(sol.flow.aoa_deg)
    lift = np.array([-math.sin(a), 0.0, math.cos(a)])
    f = -(sol.mu_wake[:, None] * np.cross(sol.qinf, te.end - te.start)) @ lift
    cl = 2.0 * f / (sol.flow.speed**2 * sol.mesh.info["area"])
    return {n: float(cl[comp == k].sum()) for k, n in enumerate(sol.mesh.component_names)}


def downwash_deg(sol) -> np.ndarray:
    """Flow angle below the free stream at the tail's quarter-chord probes, deg."""
    v = sol.velocity(PROBES)
    return ALPHA - np.degrees(np.arctan2(v[:, 2], v[:, 0]))


def interference(cl_tail: float, cl_tail_alone: float, cl_wing: float) -> float:
    """The tail's lift lost to the wing per unit wing lift: (1 - CL_t / CL_t,alone) / CL_w;
    times the tail's angle it is the effective downwash per unit wing lift (deg)."""
    return (1.0 - cl_tail / cl_tail_alone) / cl_wing


VLM_X = interference(
    VLM["cl_tail_freestream"], VLM["cl_tail_alone_freestream"], VLM["cl_wing_freestream"]
)


def tail_reference() -> float:
    """The thick tail's lift in the thick wing's flow: its VLM lift alone times the
    thickness factor, less the fraction the wing's downwash takes, with that downwash
    scaled with the thick wing's lift: K_t CL_t,alone (1 - K_w CL_w X)."""
    return (
        K_TAIL
        * VLM["cl_tail_alone_freestream"]
        * (1.0 - K_WING * VLM["cl_wing_freestream"] * VLM_X)
    )


@pytest.fixture(scope="module")
def both():
    return solve("wing", "htail")


@pytest.fixture(scope="module")
def wing_alone():
    return solve("wing")


@pytest.fixture(scope="module")
def tail_alone():
    return solve("htail")


def test_reference_json_is_lattice_converged_and_consistent():
    for res in DATA["results"]:
        assert res["cl_wing"] + res["cl_tail"] == pytest.approx(res["cl_total"], abs=1e-9)
        # free-stream and near-field Kutta-Joukowski lift differ by the flow's tilt: < 0.5 %
        assert res["cl_tail_freestream"] == pytest.approx(res["cl_tail"], rel=5e-3)
    # 20 x 40 vs 30 x 60 rings: total CL 0.27 %, tail 0.26 %, downwash 0.16 %
    assert VLM_COARSE["cl_total"] == pytest.approx(VLM["cl_total"], rel=5e-3)
    assert VLM_COARSE["cl_tail_freestream"] == pytest.approx(VLM["cl_tail_freestream"], rel=5e-3)
    np.testing.assert_allclose(VLM_COARSE["downwash_deg"], VLM["downwash_deg"], rtol=5e-3)
    # the wing's downwash takes more than half the tail's lift: the tail's share is a
    # small difference (d CL_t / CL_t = 1.4 x d eps / eps here)
    assert 0.4 < VLM["cl_tail_freestream"] / VLM["cl_tail_alone_freestream"] < 0.5


def test_lift_per_surface_adds_up(both):
    te = both.mesh.trailing_edge
    comp = both.mesh.component[te.upper]
    assert both.mesh.component_names == ("wing", "htail")
    # one Kutta wake strip per trailing-edge panel pair of each surface
    assert np.bincount(comp).tolist() == [2 * MESH["wing"][1], 2 * MESH["htail"][1]]
    kj = circulation_lift(both)
    assert sum(kj.values()) == pytest.approx(both.cl_kutta_joukowski, abs=1e-12)
    loads = both.component_loads()
    assert loads.loc["wing", "CL"] + loads.loc["htail", "CL"] == pytest.approx(
        loads.loc["total", "CL"], abs=1e-12
    )
    assert loads.loc["total", "CL"] == pytest.approx(both.cl, abs=1e-12)


def test_total_lift_vs_vortex_lattice(both):
    reference = K_WING * VLM["cl_wing_freestream"] + tail_reference()
    # The wing's 1.5 % of test_wing_flow.py (thickness factor 0.8 %, lattice 0.3 %, panel
    # mesh: the total moves < 0.1 % from this mesh to the finest of the study, and +-0.8 %
    # between its meshes); the tail is 4 % of the total, so its own 6 % adds 0.25 %.
    # Measured: +0.00 % (test mesh), -0.05 % (72 x 32 / 32 x 8).
    assert both.cl_kutta_joukowski == pytest.approx(reference, rel=0.0175)
    # pressure and circulation lift of the whole aircraft agree: 3 %, as for the wing alone
    assert both.cl == pytest.approx(both.cl_kutta_joukowski, rel=0.03)
    assert both.cl_kutta_joukowski == pytest.approx(0.42975, rel=2e-3)  # pin
    assert both.cl == pytest.approx(0.42807, rel=2e-3)  # pin


def test_tail_alone_vs_vortex_lattice(tail_alone):
    # the isolated tail (AR 4.9): the same 1.5 % as the wings of test_wing_flow.py.
    # Measured: -0.2 % (and -0.3 % on a 48 x 12 tail).
    reference = K_TAIL * VLM["cl_tail_alone_freestream"]
    assert tail_alone.cl_kutta_joukowski == pytest.approx(reference, rel=0.015)
    assert tail_alone.cl_kutta_joukowski == pytest.approx(0.038756, rel=2e-3)  # pin


def test_tail_lift_in_the_wing_flow_vs_vortex_lattice(both, tail_alone):
    kj = circulation_lift(both)
    x = interference(kj["htail"], tail_alone.cl_kutta_joukowski, kj["wing"])
    # The lift the wing's downwash takes from the tail, per unit wing lift (k_w drops out).
    # Thickness adds what the flat VLM has not (upward only): the wing's displacement
    # +1.2 %, the tail's own thickness +2.1 % (icecore's 4 / 8 / 12 % sweep, extrapolated
    # to t/c = 0); the test mesh's 16 wing strips per half read 1.4 % low (vs 32 strips);
    # VLM lattice 0.5 %.  Range -1.9 ... +3.8 %: 4 %.
    # Measured: +0.8 % (test mesh), +2.2 % (72 x 32 / 32 x 8).
    assert x == pytest.approx(VLM_X, rel=0.04)
    # The tail's share CL_t = CL_t,alone (1 - CL_w X): 1.5 % (alone) plus 1.4 times (the
    # downwash takes 58 % of the tail's lift) the interference's 4 % and the wing's 1.5 %,
    # added in quadrature (independent): 6 %.
    # Measured: -1.3 % (test mesh), -3.3 % (72 x 32 / 32 x 8).
    assert kj["htail"] == pytest.approx(tail_reference(), rel=0.06)
    # the tail's pressure row of component_loads agrees with its circulation lift: 3 %
    # (measured -0.2 %)
    tail_p = both.component_loads().loc["htail", "CL"]
    assert tail_p == pytest.approx(kj["htail"], rel=0.03)
    assert kj["htail"] == pytest.approx(0.016108, rel=2e-3)  # pin
    assert tail_p == pytest.approx(0.016078, rel=2e-3)  # pin
    assert x == pytest.approx(1.4128, rel=2e-3)  # pin


def test_downwash_at_the_tail_vs_vortex_lattice(wing_alone):
    eps = downwash_deg(wing_alone)
    reference = K_WING * np.asarray(VLM["downwash_deg"])
    # Wing alone, at the tail's quarter-chord line: the thickness factor 0.8 % (the
    # downwash scales with the wing's lift), the wing's displacement +1.3 % (not in a flat
    # VLM), VLM lattice 0.2 %, this mesh's 16 strips per half -1.4 % (vs 32).  Range
    # -2.4 ... +2.3 %: 3 %.
    # Measured: -1.1 % (root) to -1.5 % (y = 1.2) here; +0.3 % to -0.1 % at 72 x 32.
    np.testing.assert_allclose(eps, reference, rtol=0.03)
    # It grows towards the wing's tip vortex: +5.4 % from the root to y = 1.2 in the VLM,
    # +4.9 % here and +5.0 % at 72 x 32 (the thick wing's displacement downwash is nearly
    # even across the tail's span and lowers the relative rise).  One point: a fifth of it.
    rise = eps[-1] / eps[0] - 1.0
    vlm_rise = VLM["downwash_deg"][-1] / VLM["downwash_deg"][0] - 1.0
    assert rise == pytest.approx(vlm_rise, abs=0.01)
    np.testing.assert_allclose(eps, [1.7102, 1.7150, 1.7304, 1.7570, 1.7946], rtol=2e-3)  # pin
